//! `use_sim_time` on Zenoh, as rclcpp's time source does it (the DDS node gets the same from
//! ros2-client's spinner): while the parameter is true the node subscribes to `/clock`
//! (rosgraph_msgs/msg/Clock, best effort keep last 1) and its time is the latest stamp
//! received there (0 until the first arrives, the last one kept after the parameter was off);
//! false drops the subscription and the time is the system clock again (docs/zenoh.md).
//!
//! The time is read on the output path (diagnostics stamps), so it is two atomics: the
//! subscription's task stores each stamp, readers never wait on a lock.

use std::sync::atomic::{AtomicBool, AtomicI64, Ordering};
use std::sync::{Arc, Mutex};

use ros2_client::{Name, ReadError};

use super::timing::wall_clock_ns;

pub use crate::msgs::rosgraph_msgs::msg::Clock;

/// The topic, absolute as in ROS (not remapped into the node's namespace).
pub const CLOCK_TOPIC: &str = "/clock";

/// What readers of the time see.
#[derive(Debug, Default)]
struct ClockState {
    use_sim_time: AtomicBool,
    /// The latest `/clock` stamp, ns (0 before the first).
    latest_ns: AtomicI64,
}

impl ClockState {
    fn now_ns(&self) -> i64 {
        if self.use_sim_time.load(Ordering::Acquire) {
            self.latest_ns.load(Ordering::Acquire)
        } else {
            wall_clock_ns()
        }
    }
}

/// The Zenoh node's clock.
#[derive(Default)]
pub(super) struct SimClock {
    state: Arc<ClockState>,
    /// The task reading `/clock` (it owns the subscription) while `use_sim_time` is true.
    /// Locked only when the parameter changes.
    reader: Mutex<Option<tokio::task::JoinHandle<()>>>,
}

impl SimClock {
    /// ns since the epoch: the latest `/clock` stamp with `use_sim_time`, else the system clock.
    pub(super) fn now_ns(&self) -> i64 {
        self.state.now_ns()
    }

    /// Sets `use_sim_time`: true subscribes `node` to `/clock` (on the current tokio runtime)
    /// unless it already is; false unsubscribes. The error says why the subscription could not
    /// be made (the setting is then unchanged).
    pub(super) fn set_use_sim_time(
        &self,
        node: &ros2_client::zenoh::Node,
        on: bool,
    ) -> Result<(), String> {
        let mut reader = self.reader.lock().unwrap_or_else(|e| e.into_inner());
        if !on {
            self.state.use_sim_time.store(false, Ordering::Release);
            if let Some(task) = reader.take() {
                task.abort();
            }
            return Ok(());
        }
        if reader.as_ref().is_none_or(|task| task.is_finished()) {
            let runtime = tokio::runtime::Handle::try_current()
                .map_err(|e| format!("reading {} needs a tokio runtime: {e}", CLOCK_TOPIC))?;
            let name = Name::parse(CLOCK_TOPIC).map_err(|e| format!("{}: {e:?}", CLOCK_TOPIC))?;
            let topic = node.create_topic(
                &name,
                super::dds::message_type_name::<Clock>(),
                &super::dds::clock_qos(),
            );
            let subscription = node
                .create_subscription::<Clock>(&topic, None)
                .map_err(|e| format!("subscribing to {}: {e:?}", CLOCK_TOPIC))?;
            *reader = Some(runtime.spawn(read_clock(subscription, Arc::clone(&self.state))));
        }
        self.state.use_sim_time.store(true, Ordering::Release);
        Ok(())
    }
}

impl Drop for SimClock {
    fn drop(&mut self) {
        let reader = self.reader.get_mut().unwrap_or_else(|e| e.into_inner());
        if let Some(task) = reader.take() {
            task.abort();
        }
    }
}

/// Stores each `/clock` stamp until the subscription closes; an undecodable message is
/// skipped (said once: a peer publishing another type under the name would say it at its
/// rate).
async fn read_clock(subscription: ros2_client::zenoh::Subscription<Clock>, state: Arc<ClockState>) {
    let mut said = false;
    loop {
        match subscription.async_take().await {
            Ok((message, _)) => state
                .latest_ns
                .store(message.clock.as_nanos(), Ordering::Release),
            Err(ReadError::Closed) => break,
            Err(e) if !said => {
                said = true;
                tracing::warn!(
                    "{}: a message could not be read, ignored: {e:?}",
                    CLOCK_TOPIC
                );
            }
            Err(_) => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::msgs::builtin_interfaces::msg::Time;
    use std::time::{Duration, Instant};

    use zenoh::Wait;

    use super::*;

    #[test]
    fn sim_time_is_the_latest_clock_and_zero_before_it() {
        let state = ClockState::default();
        let before = wall_clock_ns();
        let now = state.now_ns();
        assert!(
            before <= now && now <= wall_clock_ns(),
            "system clock when off"
        );
        state.use_sim_time.store(true, Ordering::Release);
        assert_eq!(state.now_ns(), 0, "no /clock yet");
        state.latest_ns.store(42_000_000_007, Ordering::Release);
        assert_eq!(state.now_ns(), 42_000_000_007);
        state.use_sim_time.store(false, Ordering::Release);
        assert!(state.now_ns() >= before);
    }

    #[test]
    fn the_clock_hash_is_rosidls() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/fixtures/bag/expected_type_hashes.json"
        );
        let text = std::fs::read_to_string(path).expect("hash fixture");
        let json: serde_json::Value = serde_json::from_str(&text).expect("json");
        assert_eq!(
            json["type_hashes"][<Clock as crate::msgs::RosMessage>::TYPE_NAME].as_str(),
            Some(<Clock as crate::msgs::RosMessage>::TYPE_HASH)
        );
    }

    /// A session on its own (listening on loopback, connected to nothing, no scouting): its
    /// publications reach its own subscriptions.
    fn lone_session() -> ros2_client::zenoh::Context {
        let mut config = zenoh::Config::default();
        for (key, value) in [
            ("mode", "\"peer\""),
            ("listen/endpoints", "[\"tcp/127.0.0.1:0\"]"),
            ("connect/endpoints", "[]"),
            ("scouting/multicast/enabled", "false"),
            ("scouting/gossip/enabled", "false"),
        ] {
            config.insert_json5(key, value).expect("config");
        }
        ros2_client::zenoh::Context::with_options(
            ros2_client::zenoh::ContextOptions::new()
                .domain_id(0)
                .zenoh_config(config),
        )
        .expect("session")
    }

    fn wait_for(clock: &SimClock, publish: impl Fn(), want: i64) -> bool {
        let deadline = Instant::now() + Duration::from_secs(10);
        while Instant::now() < deadline {
            publish();
            std::thread::sleep(Duration::from_millis(20));
            if clock.now_ns() == want {
                return true;
            }
        }
        false
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn use_sim_time_follows_clock_on_zenoh() {
        let context = lone_session();
        assert!(
            context
                .session()
                .info()
                .routers_zid()
                .wait()
                .next()
                .is_none()
        );
        let node = context
            .new_node(
                ros2_client::NodeName::new("/", "sim_time_unit").expect("name"),
                ros2_client::NodeOptions::new()
                    .enable_rosout(false)
                    .start_parameter_services(false),
            )
            .expect("node");
        let topic = node.create_topic(
            &Name::parse(CLOCK_TOPIC).expect("name"),
            crate::ros::dds::message_type_name::<Clock>(),
            &super::super::dds::clock_qos(),
        );
        let clock_pub = node
            .create_publisher::<Clock>(&topic, None)
            .expect("publisher");
        let clock_pub = &clock_pub;
        let publish = |ns: i64| {
            move || {
                clock_pub
                    .publish(Clock {
                        clock: Time::from_nanos(ns),
                    })
                    .expect("publish");
            }
        };
        let clock = SimClock::default();
        clock.set_use_sim_time(&node, true).expect("on");
        assert_eq!(clock.now_ns(), 0, "no /clock yet");
        assert!(wait_for(
            &clock,
            publish(1_000_500_000_000),
            1_000_500_000_000
        ));
        // Setting it again keeps the one subscription.
        clock.set_use_sim_time(&node, true).expect("still on");
        assert!(wait_for(
            &clock,
            publish(1_000_600_000_000),
            1_000_600_000_000
        ));

        clock.set_use_sim_time(&node, false).expect("off");
        let before = wall_clock_ns();
        publish(5)();
        std::thread::sleep(Duration::from_millis(100));
        let now = clock.now_ns();
        assert!(
            before <= now && now <= wall_clock_ns(),
            "system clock when off"
        );
        // Unsubscribed while off: back on, the last stamp seen while on until a new one.
        clock.set_use_sim_time(&node, true).expect("on again");
        assert_eq!(clock.now_ns(), 1_000_600_000_000);
        assert!(wait_for(
            &clock,
            publish(2_000_000_000_000),
            2_000_000_000_000
        ));
    }
}
