//! Same-host discovery among many participants, loopback only, private domain (docs/testing.md, the network rule).
//!
//! 1. `a_wait_created_before_the_match_resolves_behind_other_events`: the cause of the latency
//!    bench's "discovery did not complete within 20 s: … not matched". ros2-client 0.12.1's
//!    `wait_for_subscription` / `wait_for_publisher` futures take their wake-ups from a
//!    per-wait `async_channel::bounded(8)` that the spinner fills with `try_send`, dropping
//!    events when it is full (ros2-client src/node.rs:399-415, channel at :860), and re-check
//!    the match only on an `EntityDeclared` event of the right kind (:1560-1600). A wait created
//!    early but polled late (the bench built all its waits first and awaited them one after
//!    another) can find its channel full of `ParticipantEntities` events (one per
//!    ros_discovery_info update of any peer, :338) with the match event dropped: it never
//!    resolves although the node has matched. The scenario makes that happen deterministically
//!    and checks that [`wait_matched`] (which polls the spinner's match table) does resolve.
//! 2. `a_ring_of_participants_on_one_host_is_fully_matched`: every endpoint of a ring of nodes,
//!    each on its own participant (HODYN_DISCOVERY_PARTICIPANTS, default 14: more than RustDDS's
//!    12 localhost SPDP ports), is matched within 20 s.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod ros_support;

use std::time::{Duration, Instant};

use hodyn::msgs::hodyn_msgs::msg::JointAccelerations;
use ros_support::*;

/// Generous for loopback discovery (typically < 0.1 s here), well under the 60 s test bound.
const DISCOVERY_BOUND: Duration = Duration::from_secs(20);

fn log_from_env() {
    // RUST_LOG (e.g. `rustdds=warn`, `ros2_client=debug`) to see what discovery does; off by
    // default (ros2-client logs an error for every match count asked before the first match).
    if std::env::var_os("RUST_LOG").is_none() {
        return;
    }
    let _ = tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .with_thread_names(true)
        .with_ansi(false)
        .try_init();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_wait_created_before_the_match_resolves_behind_other_events() {
    log_from_env();
    let dds = loopback_env(110);
    let (_ca, mut a) = peer(&dds, "probe_reader");
    let probe = subscription::<JointAccelerations>(&mut a, "/probe");
    let (_cc, mut chatter) = peer(&dds, "chatter");
    let mut chatter_publishers = vec![publisher::<JointAccelerations>(
        &mut chatter,
        "/chatter_0",
        10,
    )];
    // Let `a` and `chatter` discover each other: their ros_discovery_info endpoints match now,
    // not after the wait below exists.
    tokio::time::sleep(Duration::from_millis(1500)).await;

    // Created now, polled only at the end (as the bench did).
    let early_wait = probe.wait_for_publisher(&a);
    // More than 8 ros_discovery_info updates from `chatter` reach `a`'s spinner.
    // HODYN_PROBE_CHATTER: how many (default 16; 0 for the control run where nothing is dropped).
    let chatter_count: usize = std::env::var("HODYN_PROBE_CHATTER")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(16);
    for k in 1..=chatter_count {
        chatter_publishers.push(publisher::<JointAccelerations>(
            &mut chatter,
            &format!("/chatter_{k}"),
            10,
        ));
    }
    tokio::time::sleep(Duration::from_millis(1000)).await;
    let (_cb, mut b) = peer(&dds, "probe_writer");
    let _probe_writer = publisher::<JointAccelerations>(&mut b, "/probe", 10);

    let deadline = Instant::now() + DISCOVERY_BOUND;
    let matched = wait_matched(deadline, || probe.get_publisher_count(&a) > 0).await;
    assert!(
        matched,
        "/probe: no publisher matched within {DISCOVERY_BOUND:?}"
    );
    // Not asserted (upstream behaviour, see the module comment): whether ros2-client's own wait,
    // created before the match, notices it.
    let early = tokio::time::timeout(Duration::from_secs(3), early_wait).await;
    eprintln!(
        "ros2-client wait_for_publisher created before the match: {}",
        if early.is_ok() {
            "resolved"
        } else {
            "still pending 3 s after the match"
        }
    );
}

fn participant_count() -> usize {
    std::env::var("HODYN_DISCOVERY_PARTICIPANTS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(14)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_ring_of_participants_on_one_host_is_fully_matched() {
    log_from_env();
    let count = participant_count();
    let dds = loopback_env(140);
    let mut peers = Vec::new();
    let mut publishers = Vec::new();
    let mut subscriptions = Vec::new();
    for i in 0..count {
        let (context, mut node) = peer(&dds, &format!("ring_{i}"));
        publishers.push(publisher::<JointAccelerations>(
            &mut node,
            &format!("/ring_{i}"),
            10,
        ));
        subscriptions.push(subscription::<JointAccelerations>(
            &mut node,
            &format!("/ring_{}", (i + 1) % count),
        ));
        peers.push((context, node));
    }
    let start = Instant::now();
    let deadline = start + DISCOVERY_BOUND;
    let mut missing = Vec::new();
    for i in 0..count {
        let node = &peers[i].1;
        if !wait_matched(deadline, || publishers[i].get_subscription_count(node) > 0).await {
            missing.push(format!("publisher /ring_{i} of ring_{i}"));
        }
        if !wait_matched(deadline, || subscriptions[i].get_publisher_count(node) > 0).await {
            missing.push(format!(
                "subscription /ring_{} of ring_{i}",
                (i + 1) % count
            ));
        }
    }
    eprintln!(
        "{count} participants: discovery took {:.2} s, {} unmatched",
        start.elapsed().as_secs_f64(),
        missing.len()
    );
    assert!(
        missing.is_empty(),
        "not matched within {DISCOVERY_BOUND:?}: {missing:?}"
    );
}
