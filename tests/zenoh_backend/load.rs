//! `hodyn serve` on Zenoh at 1 kHz (docs/benchmarks.md#zenoh-at-1-khz): a ros2-client Zenoh peer
//! publishes a paced JointAccelerations stream through a router inside this test, reliable
//! QoS, 7 joints with full dynamics; every sample must reach the node and come back as one
//! `joint_higher_derivatives` (all but the last, spline.lag_samples 1), none rejected. Prints
//! sample published → output received p50/p99. All on 127.0.0.1, scouting off (the network
//! rule, docs/testing.md). `HODYN_LOAD_SECONDS` (default 5) sets the length.

use std::time::{Duration, Instant};

use crate::ros_support::*;
use crate::zenoh_support::*;
use hodyn::msgs::hodyn_msgs::msg::{JointAccelerations, JointHigherDerivatives};

const PERIOD_NS: i64 = 1_000_000;

#[test]
fn the_node_on_zenoh_keeps_up_with_1_khz() {
    let seconds: i64 = std::env::var("HODYN_LOAD_SECONDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(5);
    let samples = seconds * 1000;
    let (_router, endpoint) = loopback_router();
    let dds_env = loopback_env(64);
    let ns = "/zload";
    let (_context, peer) = zenoh_peer(&endpoint, dds_env.domain_id, "zload_peer");
    let outputs = zenoh_subscription::<JointHigherDerivatives>(
        &peer,
        &format!("{ns}/joint_higher_derivatives"),
    );
    let input = zenoh_publisher::<JointAccelerations>(&peer, &format!("{ns}/joint_accelerations"));
    let node = spawn_zenoh_node(&dds_env, ns, &endpoint);
    let names = joint_names();

    // Warm-up at 50 Hz until the first output comes back (the node's entities are up).
    let deadline = Instant::now() + Duration::from_secs(20);
    let mut k = 0;
    let mut up = false;
    while !up && Instant::now() < deadline {
        input
            .publish(sample(k, PERIOD_NS, &names))
            .expect("publish");
        k += 1;
        std::thread::sleep(Duration::from_millis(20));
        while let Ok(Some(_)) = outputs.try_take() {
            up = true;
        }
    }
    assert!(up, "no output over Zenoh after {k} warm-up samples");
    std::thread::sleep(Duration::from_millis(200));
    while let Ok(Some(_)) = outputs.try_take() {}

    // The measured stream: samples first..first + samples, one per ms (tests/ros_support's
    // pacing); outputs taken on a thread of their own.
    let first = k;
    let base = Instant::now();
    // Send instants by sample number (the warm-up's stay 0).
    let sent_ns: Vec<std::sync::atomic::AtomicU64> = (0..first + samples)
        .map(|_| std::sync::atomic::AtomicU64::new(0))
        .collect();
    let sent_ns = std::sync::Arc::new(sent_ns);
    let receiver = {
        let sent_ns = std::sync::Arc::clone(&sent_ns);
        std::thread::spawn(move || {
            let runtime = tokio::runtime::Builder::new_current_thread()
                .enable_time()
                .build()
                .expect("runtime");
            let mut latencies_us = Vec::with_capacity(samples as usize);
            let mut seen = vec![false; samples as usize];
            // Until no output came for 2 s (after the stream, or if it broke off).
            loop {
                let next = async {
                    tokio::time::timeout(Duration::from_secs(2), outputs.async_take()).await
                };
                match runtime.block_on(next) {
                    Ok(Ok((msg, _))) => {
                        let rx = base.elapsed().as_nanos() as u64;
                        // Outputs at knot j are published when sample j + 1 arrives (lag 1).
                        let k = index_of(msg.header.stamp.as_nanos(), PERIOD_NS) + 1;
                        let Some(slot) = usize::try_from(k - first)
                            .ok()
                            .filter(|&slot| slot < seen.len())
                        else {
                            continue;
                        };
                        seen[slot] = true;
                        let tx = sent_ns[k as usize].load(std::sync::atomic::Ordering::Acquire);
                        if tx > 0 && rx >= tx {
                            latencies_us.push((rx - tx) as f64 / 1e3);
                        }
                    }
                    Ok(Err(_)) => {}
                    Err(_) => break,
                }
            }
            (seen, latencies_us)
        })
    };
    let pacing = Pacing {
        rate_hz: 1000.0,
        period_ns: PERIOD_NS,
        base,
    };
    let publish = |m: JointAccelerations| input.publish(m).is_ok();
    let failures = publish_paced_with(publish, first, samples, pacing, &names, &sent_ns);
    let sending_s = base.elapsed().as_secs_f64();
    let (seen, mut latencies_us) = receiver.join().expect("receiver");
    let report = stop_node(node);
    remove_node_binary_copy();

    latencies_us.sort_by(f64::total_cmp);
    let at = |q: f64| latencies_us[((latencies_us.len() - 1) as f64 * q).round() as usize];
    let outputs_back = seen.iter().filter(|&&s| s).count();
    println!(
        "Zenoh load: {seconds} s at 1 kHz, 7 joints, reliable: {samples} sent in {sending_s:.1} s \
         ({failures} publish failures), {outputs_back} outputs back; first output p50 {:.0} µs, \
         p99 {:.0} µs, max {:.0} µs",
        at(0.5),
        at(0.99),
        at(1.0)
    );
    println!("node: {}", report.summary);
    println!("node: {}", report.stages);
    assert_eq!(failures, 0, "publish failures");
    // Each sample of the stream publishes the outputs of the knot before it (lag 1).
    let missing: Vec<usize> = (0..samples as usize).filter(|&s| !seen[s]).collect();
    assert!(
        missing.is_empty(),
        "{} of {samples} outputs missing, first at sample {:?}: {}",
        missing.len(),
        missing.first(),
        report.summary
    );
    // The stream's samples all arrived (each output above is one); warm-up samples sent
    // before the node's subscription was up may not have.
    let received = report.received().unwrap_or(0);
    assert!(
        (samples as u64..=(first + samples) as u64).contains(&received),
        "{}",
        report.summary
    );
    assert!(report.summary.contains(" 0 rejected"), "{}", report.summary);
    assert!(report.exited_cleanly, "{}", report.summary);
}
