//! The live node's input path: how a sample gets from the DDS reader to the driver. An OS
//! thread blocks on the reader (RustDDS readers are mio sources) and processes and publishes
//! each sample itself, so no async runtime sits between RustDDS's event loop and the core.
//! `input.wait: spin` makes that thread poll instead of sleeping (lower latency, one core
//! busy); `input.wait: adaptive` polls only around each sample's expected arrival
//! ([`super::arrival`]) and sleeps in between.
//!
//! The reader decodes each sample in place into one reused message of the configured
//! `input.type` (`JointAccelerations` or `sensor_msgs/JointState`) under hodyn's CDR policy
//! ([`crate::msgs::cdr::InPlaceBody`]; RustDDS picks the byte order by the encapsulation
//! header), so the per-sample path allocates nothing once the message's vectors have grown to
//! the robot's joint count.

use std::cell::RefCell;
use std::os::fd::{AsFd, AsRawFd};
use std::sync::atomic::{AtomicBool, Ordering as AtomicOrdering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use nix::sys::time::TimeSpec;
use nix::sys::timerfd::{ClockId, Expiration, TimerFd, TimerFlags, TimerSetTimeFlags};

use ros2_client::Subscription;
use rustdds::mio1;
use rustdds::mio1::unix::SourceFd;
use serde::de::{DeserializeSeed, Deserializer};

use super::arrival::{ArrivalPredictor, SpinWindow};
use super::error::NodeError;
pub(super) use super::live_sample::LiveSample;
use super::processing::{FromInput, Processing, lock};
use super::timing::wall_clock_ns;
use crate::config::{InputType, InputWait};
use crate::msgs::cdr::InPlaceBody;

/// The input subscription: samples are decoded by [`InPlaceSeed`], the value is `()`.
pub(super) type InputSubscription = Subscription<()>;

/// How the input thread waits: the `input.wait` parameter; `HODYN_INPUT_PATH` (`thread`,
/// `spin`) overrides it, for benches/latency.rs to compare both side by side.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputPath {
    /// Blocks on the DDS reader (mio) and processes and publishes there.
    Thread,
    /// Polls the reader without ever blocking (yielding between empty takes): saves the
    /// thread wake-up, burns a core (`input.wait: spin`).
    Spin,
    /// Blocks, but a timer wakes the thread shortly before the next sample is due and it
    /// polls until the sample is in (`input.wait: adaptive`).
    Adaptive,
}

impl InputPath {
    pub const ENV: &'static str = "HODYN_INPUT_PATH";

    /// `HODYN_INPUT_PATH` if set to a known path, else what `input.wait` says.
    pub fn choose(wait: InputWait) -> Self {
        match std::env::var(Self::ENV).as_deref().map(str::trim) {
            Ok("spin") => Self::Spin,
            Ok("thread") => Self::Thread,
            Ok("adaptive") => Self::Adaptive,
            _ => match wait {
                InputWait::Block => Self::Thread,
                InputWait::Spin => Self::Spin,
                InputWait::Adaptive => Self::Adaptive,
            },
        }
    }

    pub(super) fn describe(self) -> &'static str {
        match self {
            Self::Thread => "input thread",
            Self::Spin => "spinning input thread (input.wait: spin)",
            Self::Adaptive => {
                "input thread polling around each expected sample (input.wait: adaptive)"
            }
        }
    }
}

/// Decodes a sample in place into the input thread's message (a seed must be `Clone`: the
/// message sits in a `RefCell` the thread owns).
#[derive(Clone, Copy)]
struct InPlaceSeed<'a>(&'a RefCell<LiveSample>);

impl<'de> DeserializeSeed<'de> for InPlaceSeed<'_> {
    type Value = ();

    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<(), D::Error> {
        let mut sample = self
            .0
            .try_borrow_mut()
            .map_err(|_| serde::de::Error::custom("the input message is in use"))?;
        match &mut *sample {
            LiveSample::Accelerations(m) => InPlaceBody(m).deserialize(deserializer),
            LiveSample::JointState(m) => InPlaceBody(m).deserialize(deserializer),
        }
    }
}

/// The running input thread; [`stop`](Self::stop) ends it after the sample in hand.
pub(super) struct InputHandle {
    stop: Arc<AtomicBool>,
    waker: mio1::Waker,
    thread: std::thread::JoinHandle<()>,
}

const INPUT_TOKEN: mio1::Token = mio1::Token(0);
const STOP_TOKEN: mio1::Token = mio1::Token(1);
const TIMER_TOKEN: mio1::Token = mio1::Token(2);

impl InputHandle {
    pub(super) fn start(
        path: InputPath,
        input_type: InputType,
        mut input: InputSubscription,
        state: Arc<Mutex<Processing>>,
        to_node: tokio::sync::mpsc::UnboundedSender<FromInput>,
    ) -> Result<Self, NodeError> {
        let failed = |what: &str| {
            let what = what.to_owned();
            move |e: std::io::Error| NodeError::Create {
                what,
                message: e.to_string(),
            }
        };
        let poll = mio1::Poll::new().map_err(failed("the input thread's poll"))?;
        poll.registry()
            .register(&mut input, INPUT_TOKEN, mio1::Interest::READABLE)
            .map_err(failed("the input reader's registration"))?;
        let waker = mio1::Waker::new(poll.registry(), STOP_TOKEN)
            .map_err(failed("the input thread's waker"))?;
        let timer = match path {
            InputPath::Adaptive => {
                let timer = TimerFd::new(ClockId::CLOCK_REALTIME, TimerFlags::TFD_NONBLOCK)
                    .map_err(|e| failed("the input thread's timer")(e.into()))?;
                poll.registry()
                    .register(
                        &mut SourceFd(&timer.as_fd().as_raw_fd()),
                        TIMER_TOKEN,
                        mio1::Interest::READABLE,
                    )
                    .map_err(failed("the input thread's timer registration"))?;
                Some(timer)
            }
            InputPath::Thread | InputPath::Spin => None,
        };
        let stop = Arc::new(AtomicBool::new(false));
        let stop_flag = Arc::clone(&stop);
        let thread = std::thread::Builder::new()
            .name("hodyn-input".into())
            .spawn(move || {
                let mut waiting = Waiting {
                    path,
                    poll,
                    events: mio1::Events::with_capacity(4),
                    timer,
                    predictor: ArrivalPredictor::new(),
                    armed: None,
                    poll_until_ns: None,
                };
                let sample = RefCell::new(LiveSample::for_input(input_type));
                if let Err(e) = input_thread(&input, &mut waiting, &sample, &state, &stop_flag) {
                    let _ = to_node.send(FromInput::Failed(e));
                }
            })
            .map_err(failed("the input thread"))?;
        Ok(Self {
            stop,
            waker,
            thread,
        })
    }

    pub(super) fn stop(self) {
        self.stop.store(true, AtomicOrdering::Release);
        // If the wake fails the thread still sees the flag after its next sample.
        let _ = self.waker.wake();
        // Never blocks for longer than one sample (the thread does no async work).
        let _ = self.thread.join();
    }
}

/// How the input thread waits between samples, and what it needs for that.
struct Waiting {
    path: InputPath,
    poll: mio1::Poll,
    events: mio1::Events,
    /// `adaptive` only: wakes the thread at the start of the next sample's window.
    timer: Option<TimerFd>,
    predictor: ArrivalPredictor,
    /// The window the timer is armed for.
    armed: Option<SpinWindow>,
    /// Poll the reader (without sleeping) until this wall-clock stamp.
    poll_until_ns: Option<i64>,
}

impl Waiting {
    /// Whether an empty take should be followed by another take rather than a sleep.
    fn keep_polling(&mut self) -> bool {
        match self.path {
            InputPath::Spin => true,
            InputPath::Thread => false,
            InputPath::Adaptive => match self.poll_until_ns {
                Some(until) if wall_clock_ns() < until => true,
                _ => {
                    self.poll_until_ns = None;
                    false
                }
            },
        }
    }

    /// Notes a sample taken at `now_ns`; whether the thread was polling when it came.
    fn sample_arrived(&mut self, info: &ros2_client::MessageInfo, now_ns: i64) -> bool {
        match self.path {
            InputPath::Spin => true,
            InputPath::Thread => false,
            InputPath::Adaptive => {
                let arrival_ns = info.received_timestamp().map_or(now_ns, |t| t.to_nanos());
                self.predictor.record_arrival(arrival_ns);
                self.poll_until_ns.take().is_some()
            }
        }
    }

    /// Sleeps until the reader signals (or the stop waker); `adaptive`: arms the timer for
    /// the next sample's window first, and if the timer is what woke the thread, polls until
    /// the window ends. A failed timer call only costs the early wake-up.
    fn sleep(&mut self) -> std::io::Result<()> {
        if let Some(timer) = &self.timer {
            self.armed = None;
            if let Some(window) = self.predictor.window() {
                let now = wall_clock_ns();
                if now < window.start_ns {
                    let delay = Duration::from_nanos((window.start_ns - now) as u64);
                    let armed = timer.set(
                        Expiration::OneShot(TimeSpec::from_duration(delay)),
                        TimerSetTimeFlags::empty(),
                    );
                    self.armed = armed.is_ok().then_some(window);
                } else if now < window.end_ns {
                    self.poll_until_ns = Some(window.end_ns);
                    return Ok(());
                }
            }
        }
        match self.poll.poll(&mut self.events, None) {
            Err(e) if e.kind() != std::io::ErrorKind::Interrupted => return Err(e),
            _ => {}
        }
        let timer_fired = self.events.iter().any(|e| e.token() == TIMER_TOKEN);
        if let (true, Some(timer)) = (timer_fired, &self.timer) {
            // Clears the expiry (non-blocking: nothing to read is fine).
            let _ = timer.wait();
            if let Some(window) = self.armed.take() {
                self.predictor
                    .record_timer_wake(window.start_ns, wall_clock_ns());
                self.poll_until_ns = Some(window.end_ns);
            }
        }
        Ok(())
    }
}

/// The input thread: takes every sample there is, then waits as `input.wait` says until the
/// reader (or the stop waker, or the adaptive timer) signals. Processing and publishing happen
/// here, so a sample never waits for the async runtime to schedule a task.
fn input_thread(
    input: &InputSubscription,
    waiting: &mut Waiting,
    sample: &RefCell<LiveSample>,
    state: &Mutex<Processing>,
    stop: &AtomicBool,
) -> Result<(), NodeError> {
    loop {
        // `take` drains the reader's notification before it looks, so a sample that arrives
        // after an empty take wakes the poll below.
        loop {
            if stop.load(AtomicOrdering::Acquire) {
                return Ok(());
            }
            match input.take_seed(InPlaceSeed(sample)) {
                Ok(Some(((), info))) => {
                    let started = Instant::now();
                    let started_wall_ns = wall_clock_ns();
                    let polled = waiting.sample_arrived(&info, started_wall_ns);
                    let mut sample = sample.borrow_mut();
                    let mut state = lock(state);
                    state.taken_while_polling += u64::from(polled);
                    state.handle_sample(&mut sample, &info, started, started_wall_ns)?;
                }
                Ok(None) if waiting.keep_polling() => std::thread::yield_now(),
                Ok(None) => break,
                Err(e) => lock(state).handle_undecodable(&format!("{e:?}")),
            }
        }
        waiting.sleep().map_err(|e| NodeError::Create {
            what: "the input thread's poll (waiting for samples)".into(),
            message: e.to_string(),
        })?;
    }
}
