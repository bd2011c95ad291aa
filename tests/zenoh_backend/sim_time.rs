//! `use_sim_time` on Zenoh (docs/zenoh.md): `hodyn serve` with `-p use_sim_time:=true`
//! through a router inside this test, a ros2-client Zenoh peer publishing `/clock` as a
//! simulator or `ros2 bag play --clock` does (best effort), and the node's clock seen where it
//! shows: the stamps of its `/diagnostics`. Before any `/clock` the time is 0; then each stamp
//! is one of the published clock times; `use_sim_time` set false over `~/set_parameters` gives
//! the system clock; set true again, the last clock time until new ones arrive. The router
//! listens on 127.0.0.1 only; every session connects to it alone, with multicast and gossip
//! scouting off (the network rule, docs/testing.md).

use std::collections::BTreeSet;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use crate::ros_support::*;
use crate::zenoh_support::*;
use hodyn::config::ParameterValue;
use hodyn::msgs::builtin_interfaces::msg::Time;
use hodyn::msgs::diagnostic_msgs::msg::DiagnosticArray;
use hodyn::ros::dds;
use hodyn::ros::params::to_raw;
use hodyn::ros::zenoh_clock::{CLOCK_TOPIC, Clock};
use ros2_client::parameters::raw;
use ros2_client::rcl_interfaces as rcl;
use ros2_client::zenoh::{Node, Publisher, Subscription};
use ros2_client::{Name, ServiceTypeName};

const NS: &str = "/zclock";
/// Simulated time far from the wall clock (1970-01-12), so that either is told from the other.
const SIM_START_NS: i64 = 1_000_000_250_000_000;
/// The simulated clock's step, as a 10 Hz simulator publishes it.
const SIM_STEP_NS: i64 = 100_000_000;

fn wall_ns() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as i64)
        .unwrap_or(0)
}

/// Publishes the simulated time and remembers every value sent.
struct SimClock {
    publisher: Publisher<Clock>,
    next_ns: i64,
    sent: BTreeSet<i64>,
}

impl SimClock {
    fn new(peer: &Node) -> Self {
        let topic = peer.create_topic(
            &Name::parse(CLOCK_TOPIC).expect("name"),
            dds::message_type_name::<Clock>(),
            &dds::clock_qos(),
        );
        Self {
            publisher: peer.create_publisher(&topic, None).expect("publisher"),
            next_ns: SIM_START_NS,
            sent: BTreeSet::new(),
        }
    }

    fn tick(&mut self) {
        let ns = self.next_ns;
        self.publisher
            .publish(Clock {
                clock: Time::from_nanos(ns),
            })
            .expect("publish /clock");
        self.sent.insert(ns);
        self.next_ns += SIM_STEP_NS;
    }
}

/// The node's diagnostics arrays as they arrive, with the wall time each was taken.
struct Diagnostics {
    subscription: Subscription<DiagnosticArray>,
    node_status: String,
}

impl Diagnostics {
    /// The next of the node's arrays within `timeout` (its stamp, ns, and the wall time it was
    /// received), calling `between` while waiting.
    fn next(&self, timeout: Duration, mut between: impl FnMut()) -> Option<(i64, i64)> {
        let deadline = Instant::now() + timeout;
        while Instant::now() < deadline {
            match self.subscription.try_take() {
                Ok(Some((array, _))) => {
                    if array.status.iter().any(|s| s.name == self.node_status) {
                        return Some((array.header.stamp.as_nanos(), wall_ns()));
                    }
                }
                _ => {
                    between();
                    std::thread::sleep(Duration::from_millis(100));
                }
            }
        }
        None
    }
}

fn set_use_sim_time(peer: &Node, on: bool) {
    let client = peer
        .create_client::<rcl::SetParametersRequest, rcl::SetParametersResponse>(
            &Name::parse(&format!("{NS}/hodyn/set_parameters")).expect("name"),
            &ServiceTypeName::new("rcl_interfaces", "SetParameters"),
        )
        .expect("client");
    let response = client
        .call(rcl::SetParametersRequest {
            parameter: vec![raw::Parameter {
                name: "use_sim_time".into(),
                value: to_raw(Some(&ParameterValue::Bool(on))),
            }],
        })
        .expect("~/set_parameters answers");
    assert!(response.results[0].successful, "{:?}", response.results);
}

#[test]
fn use_sim_time_on_zenoh_reads_clock() {
    let (_router, endpoint) = loopback_router();
    let env = loopback_env(100);
    let (_context, peer) = zenoh_peer(&endpoint, env.domain_id, "zclock_peer");
    let diagnostics = Diagnostics {
        subscription: zenoh_subscription::<DiagnosticArray>(&peer, "/diagnostics"),
        node_status: format!("hodyn: node {NS}/hodyn"),
    };
    let mut clock = SimClock::new(&peer);
    let node = spawn_zenoh_node_with(&env, NS, &endpoint, &["use_sim_time:=true"]);
    let tick = Duration::from_secs(5);

    // Simulated time before any /clock: 0, as rclcpp's.
    let (first, _) = diagnostics
        .next(Duration::from_secs(30), || {})
        .expect("the node's diagnostics");
    assert_eq!(first, 0, "use_sim_time without /clock");

    // With /clock: every stamp is a published clock time (one more 0 may be on its way).
    let mut sim_stamps = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(20);
    while sim_stamps.len() < 2 {
        let (stamp, _) = diagnostics
            .next(tick, || clock.tick())
            .expect("diagnostics while /clock runs");
        if stamp == 0 && sim_stamps.is_empty() {
            assert!(Instant::now() < deadline, "no /clock time in 20 s");
            continue;
        }
        assert!(
            clock.sent.contains(&stamp),
            "stamp {stamp} is not a /clock time ({} sent from {SIM_START_NS})",
            clock.sent.len()
        );
        sim_stamps.push(stamp);
    }
    assert!(sim_stamps[1] > sim_stamps[0], "{sim_stamps:?}");
    let last_sim = sim_stamps[1];

    // Off: the system clock, though /clock keeps coming (an array stamped before the change
    // may still be on its way).
    let sent_while_on = clock.sent.clone();
    let before_off = wall_ns();
    set_use_sim_time(&peer, false);
    let mut wall_stamps = 0;
    let mut in_flight = 0;
    while wall_stamps < 2 {
        let (stamp, received) = diagnostics
            .next(tick, || clock.tick())
            .expect("diagnostics with use_sim_time false");
        if clock.sent.contains(&stamp) && in_flight == 0 && wall_stamps == 0 {
            in_flight += 1;
            continue;
        }
        assert!(
            before_off <= stamp && stamp <= received,
            "stamp {stamp} outside the wall-clock window [{before_off}, {received}]"
        );
        wall_stamps += 1;
    }

    // On again at run time: before the next /clock the time is the last clock time received
    // while on (none was received while off: no subscription then), then the new ones.
    set_use_sim_time(&peer, true);
    let (stamp, received) = diagnostics
        .next(tick, || {})
        .expect("diagnostics with use_sim_time true again");
    let in_flight_wall = before_off <= stamp && stamp <= received;
    let (stamp, _) = if in_flight_wall {
        diagnostics.next(tick, || {}).expect("diagnostics")
    } else {
        (stamp, received)
    };
    assert!(
        stamp >= last_sim && sent_while_on.contains(&stamp),
        "stamp {stamp}: not the last /clock time received while on (≥ {last_sim})"
    );
    clock.next_ns += 1_000 * SIM_STEP_NS;
    let resumed_from = clock.next_ns;
    let deadline = Instant::now() + Duration::from_secs(20);
    let (stamp, _) = loop {
        assert!(Instant::now() < deadline, "no new /clock time in 20 s");
        let next = diagnostics
            .next(tick, || clock.tick())
            .expect("diagnostics while /clock runs again");
        if next.0 >= resumed_from {
            break next;
        }
        assert!(sent_while_on.contains(&next.0), "stamp {}", next.0);
    };
    assert!(clock.sent.contains(&stamp), "stamp {stamp}");
    eprintln!(
        "use_sim_time on Zenoh: stamps 0, then /clock {sim_stamps:?}, the wall clock when off, \
         {stamp} after /clock resumed ({} /clock messages sent)",
        clock.sent.len()
    );

    let report = stop_node(node);
    assert!(report.exited_cleanly, "{report:?}");
    remove_node_binary_copy();
}
