//! The live node's input path: how a sample gets from the DDS reader to the processing core.
//! By default an OS thread blocks on the reader (RustDDS readers are mio sources) and processes
//! and publishes each sample itself, so no async runtime sits between RustDDS's event loop and
//! the core. `input.wait: spin` makes that thread poll instead of sleeping (lower latency, one
//! core busy); the former tokio task stays selectable for side-by-side benchmarks
//! (`HODYN_INPUT_PATH`, benches/latency.rs).

use std::sync::atomic::{AtomicBool, Ordering as AtomicOrdering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use futures::StreamExt;
use ros2_client::Subscription;
use rustdds::mio1;

use super::node::{FromInput, NodeError, Processing, lock, wall_clock_ns};
use crate::config::InputWait;
use crate::msgs::hodyn_msgs::msg::JointAccelerations;

/// How the input samples reach the processing: the `input.wait` parameter picks the thread's
/// way of waiting; `HODYN_INPUT_PATH` (`thread`, `task`, `spin`) overrides it, for
/// benches/latency.rs to compare the paths side by side.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputPath {
    /// An OS thread that blocks on the DDS reader (mio) and processes and publishes there.
    Thread,
    /// A tokio task on the node's runtime, woken by the reader's async stream (the design
    /// before the input thread, kept for comparison).
    Task,
    /// The input thread, polling the reader without ever blocking (yielding between empty
    /// takes): saves the thread wake-up, burns a core (`input.wait: spin`).
    Spin,
}

impl InputPath {
    pub const ENV: &'static str = "HODYN_INPUT_PATH";

    /// `HODYN_INPUT_PATH` if set to a known path, else what `input.wait` says.
    pub fn choose(wait: InputWait) -> Self {
        match std::env::var(Self::ENV).as_deref().map(str::trim) {
            Ok("task") => Self::Task,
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
            Self::Task => "input task",
            Self::Spin => "spinning input thread (input.wait: spin)",
        }
    }
}

/// The running input path; [`stop`](Self::stop) ends it after the sample in hand.
pub(super) enum InputHandle {
    Thread {
        stop: Arc<AtomicBool>,
        waker: mio1::Waker,
        thread: std::thread::JoinHandle<()>,
    },
    Task {
        stop: tokio::sync::oneshot::Sender<()>,
        task: tokio::task::JoinHandle<()>,
    },
}

const INPUT_TOKEN: mio1::Token = mio1::Token(0);
const STOP_TOKEN: mio1::Token = mio1::Token(1);

impl InputHandle {
    pub(super) fn start(
        path: InputPath,
        input: Subscription<JointAccelerations>,
        state: Arc<Mutex<Processing>>,
        to_node: tokio::sync::mpsc::UnboundedSender<FromInput>,
    ) -> Result<Self, NodeError> {
        match path {
            InputPath::Thread => Self::start_thread(input, state, to_node, false),
            InputPath::Spin => Self::start_thread(input, state, to_node, true),
            InputPath::Task => {
                let (stop, stopped) = tokio::sync::oneshot::channel();
                let task = tokio::spawn(input_task(input, state, to_node, stopped));
                Ok(Self::Task { stop, task })
            }
        }
    }

    fn start_thread(
        mut input: Subscription<JointAccelerations>,
        state: Arc<Mutex<Processing>>,
        to_node: tokio::sync::mpsc::UnboundedSender<FromInput>,
        spin: bool,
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
        let thread = std::thread::Builder::new()
            .name("hodyn-input".into())
            .spawn(move || {
                if let Err(e) = input_thread(&mut input, &mut poll, &state, &stop_flag, spin) {
                    let _ = to_node.send(FromInput::Failed(e));
                }
            })
            .map_err(failed("the input thread"))?;
        Ok(Self::Thread {
            stop,
            waker,
            thread,
        })
    }

    pub(super) async fn stop(self) {
        match self {
            Self::Thread {
                stop,
                waker,
                thread,
            } => {
                stop.store(true, AtomicOrdering::Release);
                // If the wake fails the thread still sees the flag after its next sample.
                let _ = waker.wake();
                // Never blocks for longer than one sample (the thread does no async work).
                let _ = thread.join();
            }
            Self::Task { stop, task } => {
                let _ = stop.send(());
                // Awaited, so no sample is handled after the finish below.
                let _ = task.await;
            }
        }
    }
}

/// The input thread: takes every sample there is, then blocks until the reader (or the stop
/// waker) signals. Processing and publishing happen here, so a sample never waits for the
/// async runtime to schedule a task.
fn input_thread(
    input: &mut Subscription<JointAccelerations>,
    poll: &mut mio1::Poll,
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
            match input.take() {
                Ok(Some((msg, info))) => {
                    let started = Instant::now();
                    let started_wall_ns = wall_clock_ns();
                    lock(state).handle_sample(&msg, &info, started, started_wall_ns)?;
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

/// The input path as a tokio task (the design before the input thread, kept for comparison).
async fn input_task(
    input: Subscription<JointAccelerations>,
    state: Arc<Mutex<Processing>>,
    to_node: tokio::sync::mpsc::UnboundedSender<FromInput>,
    mut stopped: tokio::sync::oneshot::Receiver<()>,
) {
    let mut stream = Box::pin(input.async_stream());
    loop {
        tokio::select! {
            biased;
            _ = &mut stopped => return,
            sample = stream.next() => {
                let result = match sample {
                    None => return,
                    Some(Ok((msg, info))) => {
                        let started = Instant::now();
                        let started_wall_ns = wall_clock_ns();
                        lock(&state).handle_sample(&msg, &info, started, started_wall_ns)
                    }
                    Some(Err(e)) => {
                        lock(&state).handle_undecodable(&format!("{e:?}"));
                        Ok(())
                    }
                };
                if let Err(e) = result {
                    let _ = to_node.send(FromInput::Failed(e));
                    return;
                }
            }
        }
    }
}
