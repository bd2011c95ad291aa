//! The node's input on Zenoh (docs/zenoh.md).

use std::sync::{Arc, Mutex};
use std::time::Instant;

use super::error::NodeError;
use super::live_sample::LiveSample;
use super::processing::{FromInput, Processing, lock};
use super::timing::wall_clock_ns;

/// The input on Zenoh: a thread awaits each sample and processes and publishes it itself, as
/// the DDS input thread does (samples are decoded into a new message each; the in-place
/// decoding of the DDS path is not available through this backend).
pub struct ZenohInput {
    stop: Option<futures::channel::oneshot::Sender<()>>,
    thread: std::thread::JoinHandle<()>,
}

impl ZenohInput {
    /// `wrap` puts the backend's decoded message into the input thread's sample type.
    pub(super) fn start<M: serde::de::DeserializeOwned + Send + 'static>(
        input: ros2_client::zenoh::Subscription<M>,
        wrap: fn(M) -> LiveSample,
        state: Arc<Mutex<Processing>>,
        to_node: tokio::sync::mpsc::UnboundedSender<FromInput>,
    ) -> Result<Self, NodeError> {
        let (stop, mut stopped) = futures::channel::oneshot::channel::<()>();
        let thread = std::thread::Builder::new()
            .name("hodyn-input".into())
            .spawn(move || {
                let result = futures::executor::block_on(async {
                    loop {
                        let next = std::pin::pin!(input.async_take());
                        let item = match futures::future::select(next, &mut stopped).await {
                            futures::future::Either::Left((item, _)) => item,
                            futures::future::Either::Right(_) => return Ok(()),
                        };
                        match item {
                            Ok((sample, info)) => {
                                let (started, wall_ns) = (Instant::now(), wall_clock_ns());
                                let mut sample = wrap(sample);
                                lock(&state).handle_sample(&mut sample, &info, started, wall_ns)?;
                            }
                            Err(e) => lock(&state).handle_undecodable(&format!("{e:?}")),
                        }
                    }
                });
                if let Err(e) = result {
                    let _ = to_node.send(FromInput::Failed(e));
                }
            })
            .map_err(|e| NodeError::Create {
                what: "the input thread".into(),
                message: e.to_string(),
            })?;
        Ok(Self {
            stop: Some(stop),
            thread,
        })
    }

    pub(super) fn stop(mut self) {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
        let _ = self.thread.join();
    }
}
