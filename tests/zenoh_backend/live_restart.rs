//! `hodyn serve` on Zenoh (docs/zenoh.md) through a router that is stopped and started again
//! on the same endpoint mid-run: the node stays up while no router answers, the node and its
//! peer reconnect by themselves (Zenoh retries the configured `connect/endpoints`), and every
//! valid sample published after the reconnect produces its output; `~/evaluate` answers again.
//! Prints how long the first output took to come back after the restart. The router listens on
//! 127.0.0.1 only; every session connects to it alone, with multicast and gossip scouting off
//! (the network rule, docs/testing.md).

use std::time::{Duration, Instant};

use crate::zenoh_support::*;
use hodyn::msgs::hodyn_msgs::msg::{JointAccelerations, JointHigherDerivatives};
use hodyn::msgs::hodyn_msgs::srv::{Evaluate_Request, Evaluate_Response};
use hodyn::ros::zenoh_node::start_router;
use ros2_client::zenoh::{Client, Publisher, Subscription};
use zenoh::Wait;

/// How long the router stays down: longer than Zenoh's first reconnect period (1 s, the
/// default `connect/retry/period_init_ms`), so that reconnecting takes a retry.
const DOWN: Duration = Duration::from_millis(1500);

/// Publishes samples `k, k + 1, …` 10 ms apart in wall-clock time while `keep_on(got)`, taking
/// outputs into `got`; returns the next index.
fn stream(
    input: &Publisher<JointAccelerations>,
    outputs: &Subscription<JointHigherDerivatives>,
    got: &mut Outputs,
    mut k: i64,
    mut keep_on: impl FnMut(&Outputs) -> bool,
) -> i64 {
    while keep_on(got) {
        send(input, k..k + 1, 1.0);
        k += 1;
        collect(outputs, got, Duration::from_millis(10), |_| false);
    }
    k
}

/// A router on `endpoint` again, once the old one's port is free (retried for 5 s).
fn restart_router(endpoint: &str) -> zenoh::Session {
    let deadline = Instant::now() + Duration::from_secs(5);
    loop {
        match start_router(endpoint) {
            Ok(router) => return router,
            Err(e) if Instant::now() >= deadline => panic!("no router on {endpoint} again: {e}"),
            Err(_) => std::thread::sleep(Duration::from_millis(50)),
        }
    }
}

#[test]
fn the_node_and_its_peer_reconnect_after_a_router_restart() {
    let ns = "/zrestart";
    let mut live = Live::new(66, &[ns]);
    let evaluate: Client<Evaluate_Request, Evaluate_Response> =
        node_client(&live.peer, ns, "evaluate", ("hodyn_msgs", "Evaluate"));
    let (input, outputs) = (&live.inputs[0], &live.outputs[0]);
    let before = 30;
    send(input, 0..before, 1.0);
    let mut got = Outputs::new();
    expect_outputs(outputs, &mut got, 0..before - 1);

    // The router goes away: the node stays up, nothing flows (an output needs the next sample
    // at the node, and every sample from here on is published after the close).
    let router = live.router.take().expect("the router");
    router.close().wait().expect("router closed");
    drop(router);
    let down = Instant::now();
    let k = stream(input, outputs, &mut got, before, |_| down.elapsed() < DOWN);
    assert!(
        live.nodes[0].is_running(),
        "the node exited while the router was down"
    );
    let without: Vec<_> = got.keys().filter(|&&i| i >= before).collect();
    assert!(without.is_empty(), "outputs without a router: {without:?}");

    // A new router on the same endpoint: the first output of a sample published after it is up.
    live.router = Some(restart_router(&live.endpoint));
    let restarted = Instant::now();
    let first_after = k;
    let deadline = restarted + Duration::from_secs(20);
    let k = stream(input, outputs, &mut got, first_after, |g| {
        Instant::now() < deadline && g.keys().all(|&i| i < first_after)
    });
    let reconnect = restarted.elapsed();
    let running = live.nodes[0].is_running();
    let back = got.keys().any(|&i| i >= first_after);
    assert!(
        back,
        "no output within 20 s of the restart ({k} sent; node running: {running})"
    );
    eprintln!(
        "router down {:.1} s: first output back {:.2} s after the new router was up",
        DOWN.as_secs_f64(),
        reconnect.as_secs_f64()
    );

    // From here on nothing valid is lost: 100 samples, all but the last (lag 1) come back.
    send(input, k..k + 100, 1.0);
    let want: Vec<i64> = (k..k + 99).collect();
    let done = |g: &Outputs| want.iter().all(|i| g.contains_key(i));
    collect(outputs, &mut got, Duration::from_secs(10), done);
    let missing: Vec<_> = want.iter().filter(|i| !got.contains_key(i)).collect();
    assert!(missing.is_empty(), "lost after the reconnect: {missing:?}");

    // The services are back too.
    let at = Evaluate_Request {
        stamps: vec![stamp(k + 50)],
    };
    let reply = call(&evaluate, &at);
    assert!(reply.success, "{}", reply.message);
    assert_eq!(reply.derivatives[0].header.stamp, stamp(k + 50));
    // The outage is a gap in the stamps (the fit restarts), not a rejection.
    let report = &live.stop()[0];
    let clean = report.exited_cleanly && report.summary.contains(" 0 rejected");
    assert!(clean, "{report:?}");
}
