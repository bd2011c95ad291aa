//! The live node's input path: how a sample gets from the DDS reader to the driver. An OS
//! thread blocks on the reader (RustDDS readers are mio sources) and processes and publishes
//! each sample itself, so no async runtime sits between RustDDS's event loop and the core.
//! `input.wait: spin` makes that thread poll instead of sleeping (lower latency, one core
//! busy).
//!
//! The reader decodes each sample in place into one reused message of the configured
//! `input.type` (`JointAccelerations` or `sensor_msgs/JointState`) under hodyn's CDR policy
//! ([`crate::msgs::cdr::InPlaceBody`]; RustDDS picks the byte order by the encapsulation
//! header), so the per-sample path allocates nothing once the message's vectors have grown to
//! the robot's joint count.

use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, Ordering as AtomicOrdering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use ros2_client::Subscription;
use rustdds::mio1;
use serde::de::{DeserializeSeed, Deserializer};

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
}

impl InputPath {
    pub const ENV: &'static str = "HODYN_INPUT_PATH";

    /// `HODYN_INPUT_PATH` if set to a known path, else what `input.wait` says.
    pub fn choose(wait: InputWait) -> Self {
        match std::env::var(Self::ENV).as_deref().map(str::trim) {
            Ok("spin") => Self::Spin,
            Ok("thread") => Self::Thread,
            _ => match wait {
                InputWait::Block => Self::Thread,
                InputWait::Spin => Self::Spin,
            },
        }
    }

    pub(super) fn describe(self) -> &'static str {
        match self {
            Self::Thread => "input thread",
            Self::Spin => "spinning input thread (input.wait: spin)",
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
        let mut poll = mio1::Poll::new().map_err(failed("the input thread's poll"))?;
        poll.registry()
            .register(&mut input, INPUT_TOKEN, mio1::Interest::READABLE)
            .map_err(failed("the input reader's registration"))?;
        let waker = mio1::Waker::new(poll.registry(), STOP_TOKEN)
            .map_err(failed("the input thread's waker"))?;
        let stop = Arc::new(AtomicBool::new(false));
        let stop_flag = Arc::clone(&stop);
        let spin = path == InputPath::Spin;
        let thread = std::thread::Builder::new()
            .name("hodyn-input".into())
            .spawn(move || {
                let sample = RefCell::new(LiveSample::for_input(input_type));
                if let Err(e) = input_thread(&input, &mut poll, &sample, &state, &stop_flag, spin) {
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

/// The input thread: takes every sample there is, then blocks until the reader (or the stop
/// waker) signals. Processing and publishing happen here, so a sample never waits for the
/// async runtime to schedule a task.
fn input_thread(
    input: &InputSubscription,
    poll: &mut mio1::Poll,
    sample: &RefCell<LiveSample>,
    state: &Mutex<Processing>,
    stop: &AtomicBool,
    spin: bool,
) -> Result<(), NodeError> {
    let mut events = mio1::Events::with_capacity(4);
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
                    let mut sample = sample.borrow_mut();
                    lock(state).handle_sample(&mut sample, &info, started, started_wall_ns)?;
                }
                Ok(None) if spin => std::thread::yield_now(),
                Ok(None) => break,
                Err(e) => lock(state).handle_undecodable(&format!("{e:?}")),
            }
        }
        match poll.poll(&mut events, None) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => {
                return Err(NodeError::Create {
                    what: "the input thread's poll (waiting for samples)".into(),
                    message: e.to_string(),
                });
            }
        }
    }
}
