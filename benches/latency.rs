//! End-to-end latency of the live node, all on loopback in a private domain (docs/benchmarks.md),
//! bounded in time: sample published → its outputs received, 1 kHz, 7 joints
//! (tests/fixtures/dynamics/arm7.urdf, full dynamics), through the real `hodyn serve` binary;
//! side by side, in the same run, the raw pub→sub latency of the same message
//! (JointAccelerations, 7 joints) between two ros2-client/RustDDS participants.
//!
//! A third path is the node's shape without its work: a relay process that republishes each
//! sample (two DDS hops, like sample → node → output), so the node's own cost is the
//! difference to it. Two nodes run: the default input wait (`/bench`, `input.wait: adaptive`)
//! and, for comparison, a variant (`/bench_task`): the blocking input thread
//! (`HODYN_INPUT_PATH=thread`, the default; `HODYN_BENCH_COMPARE=thread|spin|adaptive`), with
//! e.g. `HODYN_BENCH_COMPARE_PARAMS="cpu_affinity:=[1]"`. Each node's input thread's CPU
//! (share of one core while its own rounds run) is printed too: the price of the latency.
//! The paths alternate in 1 s rounds (raw, relay, node, compared node, raw, …) so all see
//! the same machine load. Each sample's send instant is stored before it is published; a publishing
//! thread paces the stream (sleep, then spin the last 150 µs), receivers are tokio tasks.
//! Outputs measured: `joint_higher_derivatives` (the node's first output for a sample) and
//! `estimated_joint_states` (its last per-sample estimate, published after the torques);
//! `segments` are left out: a segment is published when it settles, ~18 samples later by design.
//!
//! With `--features zenoh` a third node runs on Zenoh (`RMW_IMPLEMENTATION=rmw_zenoh_cpp`,
//! through a router in the bench process, all on 127.0.0.1, scouting off), fed by a
//! ros2-client Zenoh peer in rounds of its own: the same measurement over the other transport.
//!
//! `cargo bench --bench latency` (5 rounds; HODYN_BENCH_SHORT=1: 1 round; HODYN_BENCH_ROUNDS=N).
//! The sustained 10 kHz load test is tests/ros_load.rs.
#![allow(clippy::unwrap_used, clippy::expect_used)]

#[path = "../tests/ros_support/mod.rs"]
mod ros_support;
#[cfg(feature = "zenoh")]
#[path = "../tests/zenoh_support/mod.rs"]
mod zenoh_support;

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use futures::StreamExt;
use hodyn::msgs::hodyn_msgs::msg::{JointAccelerations, JointHigherDerivatives};
use hodyn::msgs::sensor_msgs::msg::JointState;
use ros_support::*;
use ros2_client::Subscription;

/// Whether one endpoint of the bench has been matched.
type Matched<'a> = Box<dyn Fn() -> bool + 'a>;

const PERIOD_NS: i64 = 1_000_000;
const PER_ROUND: i64 = 1000;

/// Collects (sample index, receive ns since `base`) until `stop` flips; `index` maps a message
/// to the sample that caused it.
fn spawn_receiver<T: ros2_client::Message + Send + Sync + 'static>(
    subscription: Subscription<T>,
    base: Instant,
    mut stop: tokio::sync::watch::Receiver<bool>,
    index: fn(&T) -> i64,
) -> tokio::task::JoinHandle<Vec<(i64, u64)>> {
    tokio::spawn(async move {
        let mut got = Vec::with_capacity(16_384);
        let mut stream = Box::pin(subscription.async_stream());
        loop {
            tokio::select! {
                m = stream.next() => match m {
                    Some(Ok((m, _))) => got.push((index(&m), base.elapsed().as_nanos() as u64)),
                    Some(Err(_)) => {}
                    None => break,
                },
                _ = stop.changed() => break,
            }
        }
        got
    })
}

/// Sorted latencies (µs) of the received messages whose sample was sent.
fn latencies_us(received: &[(i64, u64)], sent: &[AtomicU64]) -> Vec<f64> {
    let mut lat: Vec<f64> = received
        .iter()
        .filter_map(|&(k, rx)| {
            let tx = sent.get(usize::try_from(k).ok()?)?.load(Ordering::Acquire);
            (tx > 0 && rx >= tx).then(|| (rx - tx) as f64 / 1e3)
        })
        .collect();
    lat.sort_by(f64::total_cmp);
    lat
}

fn row(path: &str, lat: &[f64], expected: usize) -> String {
    format!(
        "| {path} | {} / {expected} | {:.0} | {:.0} | {:.0} | {:.0} |",
        lat.len(),
        quantile(lat, 0.5),
        quantile(lat, 0.9),
        quantile(lat, 0.99),
        lat.last().copied().unwrap_or(f64::NAN)
    )
}

/// A minimal two-hop baseline: a separate process (this binary with HODYN_BENCH_RELAY set,
/// on the same runtime as `hodyn serve`) that republishes every JointAccelerations it gets on
/// /relay/in to /relay/out (reliable, keep last 10, as the node's outputs). Runs until killed.
async fn relay(domain_id: u16) {
    let dds = hodyn::ros::dds::DdsEnvironment {
        domain_id,
        discovery: hodyn::ros::dds::DiscoveryRange::Localhost,
    };
    let (_c, mut n) = peer(&dds, "relay");
    let sub = subscription::<JointAccelerations>(&mut n, "/relay/in");
    let out = publisher::<JointAccelerations>(&mut n, "/relay/out", 10);
    let mut stream = Box::pin(sub.async_stream());
    while let Some(m) = stream.next().await {
        if let Ok((m, _)) = m {
            let _ = out.publish(m);
        }
    }
}

fn spawn_relay(domain_id: u16) -> std::process::Child {
    let me = std::env::current_exe().expect("bench executable");
    std::process::Command::new(me)
        .env("HODYN_BENCH_RELAY", domain_id.to_string())
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("relay process")
}

fn main() {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("runtime");
    match std::env::var("HODYN_BENCH_RELAY")
        .ok()
        .and_then(|d| d.parse().ok())
    {
        Some(domain_id) => runtime.block_on(relay(domain_id)),
        None => runtime.block_on(bench()),
    }
}

async fn bench() {
    // `cargo bench` passes `--bench`; nothing else is accepted.
    let short = std::env::var("HODYN_BENCH_SHORT").is_ok_and(|v| v == "1");
    let rounds: i64 = std::env::var("HODYN_BENCH_ROUNDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(if short { 1 } else { 5 });
    let dds = loopback_env(200);
    let names = joint_names();
    let size = cdr_len(&sample(0, PERIOD_NS, &names));
    println!(
        "latency bench: {} joints, JointAccelerations {size} bytes CDR, 1 kHz, {rounds} × \
         ({PER_ROUND} raw, relayed, through the node, through the compared node), domain {}, loopback",
        names.len(),
        dds.domain_id
    );

    let (_ca, mut a) = peer(&dds, "raw_pub");
    let (_cb, mut b) = peer(&dds, "raw_sub");
    let raw_pub = publisher::<JointAccelerations>(&mut a, "/raw_bench", 100);
    let raw_sub = subscription::<JointAccelerations>(&mut b, "/raw_bench");

    let mut relay_process = spawn_relay(dds.domain_id);
    let relay_in = publisher::<JointAccelerations>(&mut a, "/relay/in", 100);
    let relay_out = subscription::<JointAccelerations>(&mut b, "/relay/out");

    let node = spawn_node(&dds, "/bench", None);
    // The second node: its input path (HODYN_BENCH_COMPARE: `thread`, the default, `spin` or
    // `adaptive`) and extra parameters (HODYN_BENCH_COMPARE_PARAMS, e.g. "cpu_affinity:=[1]").
    let compare_path = std::env::var("HODYN_BENCH_COMPARE").unwrap_or_else(|_| "thread".into());
    let compare_params: Vec<String> = std::env::var("HODYN_BENCH_COMPARE_PARAMS")
        .map(|v| v.split_whitespace().map(String::from).collect())
        .unwrap_or_default();
    let compare = if compare_params.is_empty() {
        format!("input path `{compare_path}`")
    } else {
        format!("input path `{compare_path}`, {}", compare_params.join(" "))
    };
    let compare_params: Vec<&str> = compare_params.iter().map(String::as_str).collect();
    let node_task = spawn_node_with(
        &dds,
        "/bench_task",
        None,
        &[(hodyn::ros::input::InputPath::ENV, &compare_path)],
        &compare_params,
    );
    let (_cs, mut s) = peer(&dds, "bench_sensor");
    let input = publisher::<JointAccelerations>(&mut s, "/bench/joint_accelerations", 100);
    let states = subscription::<JointState>(&mut s, "/bench/estimated_joint_states");
    let derivatives =
        subscription::<JointHigherDerivatives>(&mut s, "/bench/joint_higher_derivatives");
    let input_t = publisher::<JointAccelerations>(&mut s, "/bench_task/joint_accelerations", 100);
    let states_t = subscription::<JointState>(&mut s, "/bench_task/estimated_joint_states");
    let derivatives_t =
        subscription::<JointHigherDerivatives>(&mut s, "/bench_task/joint_higher_derivatives");
    let discovery = Instant::now() + Duration::from_secs(20);
    // Match counts from the spinners' tables, polled: ros2-client 0.12.1's wait_for_subscription /
    // wait_for_publisher futures, created here and awaited one after another, could miss their
    // match for good (their wake-up channel holds 8 events and drops the rest; tests/ros_discovery.rs).
    let matched: [(&str, Matched<'_>); 9] = [
        (
            "raw_bench subscriber",
            Box::new(|| raw_pub.get_subscription_count(&a) > 0),
        ),
        (
            "relay input",
            Box::new(|| relay_in.get_subscription_count(&a) > 0),
        ),
        (
            "relay output",
            Box::new(|| relay_out.get_publisher_count(&b) > 0),
        ),
        (
            "/bench input",
            Box::new(|| input.get_subscription_count(&s) > 0),
        ),
        (
            "/bench states",
            Box::new(|| states.get_publisher_count(&s) > 0),
        ),
        (
            "/bench derivatives",
            Box::new(|| derivatives.get_publisher_count(&s) > 0),
        ),
        (
            "/bench_task input",
            Box::new(|| input_t.get_subscription_count(&s) > 0),
        ),
        (
            "/bench_task states",
            Box::new(|| states_t.get_publisher_count(&s) > 0),
        ),
        (
            "/bench_task derivatives",
            Box::new(|| derivatives_t.get_publisher_count(&s) > 0),
        ),
    ];
    for (what, is_matched) in matched {
        while !is_matched() {
            if Instant::now() >= discovery {
                let _ = relay_process.kill();
                let _ = stop_node(node);
                let _ = stop_node(node_task);
                panic!("discovery did not complete within 20 s: {what} not matched");
            }
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
    }
    #[cfg(feature = "zenoh")]
    let zenoh = tokio::task::block_in_place(|| ZenohPath::start(dds.domain_id, &names));
    tokio::time::sleep(Duration::from_millis(500)).await;

    let total = (rounds * PER_ROUND) as usize;
    let base = Instant::now();
    let sent_raw: Arc<Vec<AtomicU64>> = Arc::new((0..total).map(|_| AtomicU64::new(0)).collect());
    let sent_node: Arc<Vec<AtomicU64>> = Arc::new((0..total).map(|_| AtomicU64::new(0)).collect());
    let sent_relay: Arc<Vec<AtomicU64>> = Arc::new((0..total).map(|_| AtomicU64::new(0)).collect());
    let sent_task: Arc<Vec<AtomicU64>> = Arc::new((0..total).map(|_| AtomicU64::new(0)).collect());
    let (stop, stopped) = tokio::sync::watch::channel(false);
    #[cfg(feature = "zenoh")]
    let (zenoh_input, zenoh_node, sent_zenoh, zenoh_rx) = {
        let ZenohPath {
            _router,
            _context,
            node,
            input,
            derivatives,
        } = zenoh;
        let sent: Arc<Vec<AtomicU64>> = Arc::new((0..total).map(|_| AtomicU64::new(0)).collect());
        let rx = spawn_zenoh_receiver(derivatives, base, stopped.clone());
        (input, (node, _router, _context), sent, rx)
    };
    let raw_rx = spawn_receiver(raw_sub, base, stopped.clone(), |m: &JointAccelerations| {
        index_of(m.header.stamp.as_nanos(), PERIOD_NS)
    });
    let relay_rx = spawn_receiver(
        relay_out,
        base,
        stopped.clone(),
        |m: &JointAccelerations| index_of(m.header.stamp.as_nanos(), PERIOD_NS),
    );
    // The outputs at knot j are published when sample j + 1 arrives (lag 1).
    let states_rx = spawn_receiver(states, base, stopped.clone(), |m: &JointState| {
        index_of(m.header.stamp.as_nanos(), PERIOD_NS) + 1
    });
    let derivatives_rx = spawn_receiver(
        derivatives,
        base,
        stopped.clone(),
        |m: &JointHigherDerivatives| index_of(m.header.stamp.as_nanos(), PERIOD_NS) + 1,
    );
    let states_t_rx = spawn_receiver(states_t, base, stopped.clone(), |m: &JointState| {
        index_of(m.header.stamp.as_nanos(), PERIOD_NS) + 1
    });
    let derivatives_t_rx = spawn_receiver(
        derivatives_t,
        base,
        stopped.clone(),
        |m: &JointHigherDerivatives| index_of(m.header.stamp.as_nanos(), PERIOD_NS) + 1,
    );

    let pacing = Pacing {
        rate_hz: 1000.0,
        period_ns: PERIOD_NS,
        base,
    };
    let mut failures = 0;
    // Input-thread CPU of each node during its own rounds: (ticks, seconds).
    let (node_pid, task_pid) = (node.id(), node_task.id());
    let mut input_cpu = [(0u64, 0.0f64); 2];
    for r in 0..rounds {
        let first = r * PER_ROUND;
        for (publisher, sent, pid) in [
            (&raw_pub, &sent_raw, None),
            (&relay_in, &sent_relay, None),
            (&input, &sent_node, Some((0, node_pid))),
            (&input_t, &sent_task, Some((1, task_pid))),
        ] {
            let before = pid.map(|(_, pid)| (input_thread_ticks(pid), Instant::now()));
            failures += tokio::task::block_in_place(|| {
                publish_paced(publisher, first, PER_ROUND, pacing, &names, sent)
            });
            if let (Some((k, pid)), Some((ticks, at))) = (pid, before) {
                input_cpu[k].0 += input_thread_ticks(pid).saturating_sub(ticks);
                input_cpu[k].1 += at.elapsed().as_secs_f64();
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
        #[cfg(feature = "zenoh")]
        {
            let publish = |m: JointAccelerations| zenoh_input.publish(m).is_ok();
            failures += tokio::task::block_in_place(|| {
                publish_paced_with(publish, first, PER_ROUND, pacing, &names, &sent_zenoh)
            });
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    }
    let cpu_share = |k: usize| input_cpu[k].0 as f64 / 100.0 / input_cpu[k].1.max(1e-9);
    tokio::time::sleep(Duration::from_secs(1)).await;
    let _ = stop.send(true);
    let raw = latencies_us(&raw_rx.await.expect("raw receiver"), &sent_raw);
    let relayed = latencies_us(&relay_rx.await.expect("relay receiver"), &sent_relay);
    let _ = relay_process.kill();
    let _ = relay_process.wait();
    let e2e_states = latencies_us(&states_rx.await.expect("states receiver"), &sent_node);
    let e2e_first = latencies_us(
        &derivatives_rx.await.expect("derivatives receiver"),
        &sent_node,
    );
    let task_states = latencies_us(&states_t_rx.await.expect("states receiver"), &sent_task);
    let task_first = latencies_us(
        &derivatives_t_rx.await.expect("derivatives receiver"),
        &sent_task,
    );
    let report = stop_node(node);
    let report_task = stop_node(node_task);
    #[cfg(feature = "zenoh")]
    let (zenoh_first, zenoh_report) = {
        let first = latencies_us(&zenoh_rx.await.expect("zenoh receiver"), &sent_zenoh);
        let (node, router, context) = zenoh_node;
        let report = stop_node(node);
        drop((context, router));
        (first, report)
    };

    println!(
        "| path (1 kHz, {} joints, {size} B input) | received / sent | p50 µs | p90 µs | p99 µs | max µs |",
        names.len()
    );
    println!("|---|---|---|---|---|---|");
    println!(
        "{}",
        row("raw ros2-client/RustDDS pub→sub (one hop)", &raw, total)
    );
    println!(
        "{}",
        row(
            "raw pub → relay process → sub (two hops, the node's shape)",
            &relayed,
            total
        )
    );
    println!(
        "{}",
        row(
            "sample → hodyn serve → joint_higher_derivatives (first output)",
            &e2e_first,
            total - 1
        )
    );
    println!(
        "{}",
        row(
            "sample → hodyn serve → estimated_joint_states (last estimate)",
            &e2e_states,
            total - 1
        )
    );
    println!(
        "{}",
        row(
            &format!("… same through a node with {compare} (first output)"),
            &task_first,
            total - 1
        )
    );
    println!(
        "{}",
        row(
            &format!("… same through a node with {compare} (last estimate)"),
            &task_states,
            total - 1
        )
    );
    #[cfg(feature = "zenoh")]
    println!(
        "{}",
        row(
            "sample → hodyn serve on Zenoh (router in this process) → joint_higher_derivatives (first output)",
            &zenoh_first,
            total - 1
        )
    );
    let (raw50, raw99) = (quantile(&raw, 0.5), quantile(&raw, 0.99));
    let (r50, r99) = (quantile(&relayed, 0.5), quantile(&relayed, 0.99));
    let (n50, n99) = (quantile(&e2e_states, 0.5), quantile(&e2e_states, 0.99));
    println!(
        "estimated_joint_states vs raw one hop: p50 {:.2}× (+{:.0} µs), p99 {:.2}× (+{:.0} µs)",
        n50 / raw50,
        n50 - raw50,
        n99 / raw99,
        n99 - raw99
    );
    println!(
        "estimated_joint_states vs raw relay (two hops): p50 {:.2}× (+{:.0} µs), p99 {:.2}× \
         (+{:.0} µs); {failures} publish failures",
        n50 / r50,
        n50 - r50,
        n99 / r99,
        n99 - r99
    );
    println!("node: {}", report.summary);
    println!("node: {}", report.stages);
    println!(
        "input thread CPU during its rounds (share of one core): default {:.0} %, {compare} {:.0} %",
        cpu_share(0) * 100.0,
        cpu_share(1) * 100.0
    );
    let (t50, t99) = (quantile(&task_states, 0.5), quantile(&task_states, 0.99));
    println!(
        "estimated_joint_states, default vs {compare}: p50 {:.2}× ({:+.0} µs), \
         p99 {:.2}× ({:+.0} µs)",
        n50 / t50,
        n50 - t50,
        n99 / t99,
        n99 - t99
    );
    println!("node ({compare}): {}", report_task.summary);
    println!("node ({compare}): {}", report_task.stages);
    #[cfg(feature = "zenoh")]
    {
        println!("node (Zenoh): {}", zenoh_report.summary);
        println!("node (Zenoh): {}", zenoh_report.stages);
    }
    if let Ok(load) = std::fs::read_to_string("/proc/loadavg") {
        println!("load average at the end: {}", load.trim());
    }
    remove_node_binary_copy();
}

/// The CDR size of a message (the table states the payload size).
fn cdr_len<T: hodyn::msgs::RosMessage>(msg: &T) -> usize {
    hodyn::msgs::encode_cdr(msg).map(|v| v.len()).unwrap_or(0)
}

/// The node on Zenoh, its peer's input publisher and the receiver of its first output.
#[cfg(feature = "zenoh")]
struct ZenohPath {
    _router: zenoh::Session,
    _context: ros2_client::zenoh::Context,
    node: std::process::Child,
    input: ros2_client::zenoh::Publisher<JointAccelerations>,
    derivatives: ros2_client::zenoh::Subscription<JointHigherDerivatives>,
}

#[cfg(feature = "zenoh")]
impl ZenohPath {
    /// Router, peer and node up, and one output back from a warm-up sample (stamped before the
    /// measured ones: the node's subscription exists once its session is up).
    fn start(domain_id: u16, names: &[String]) -> Self {
        use zenoh_support::*;
        let (router, endpoint) = loopback_router();
        let (context, peer) = zenoh_peer(&endpoint, domain_id, "bench_zenoh_peer");
        let input =
            zenoh_publisher::<JointAccelerations>(&peer, "/bench_zenoh/joint_accelerations");
        let derivatives = zenoh_subscription::<JointHigherDerivatives>(
            &peer,
            "/bench_zenoh/joint_higher_derivatives",
        );
        let env = hodyn::ros::dds::DdsEnvironment {
            domain_id,
            discovery: hodyn::ros::dds::DiscoveryRange::Localhost,
        };
        let node = spawn_zenoh_node(&env, "/bench_zenoh", &endpoint);
        let deadline = Instant::now() + Duration::from_secs(20);
        let mut warmup = -1000;
        let mut up = false;
        while !up {
            assert!(
                Instant::now() < deadline,
                "no output over Zenoh within 20 s"
            );
            input
                .publish(sample(warmup, PERIOD_NS, names))
                .expect("publish");
            warmup += 1;
            std::thread::sleep(Duration::from_millis(20));
            while let Ok(Some(_)) = derivatives.try_take() {
                up = true;
            }
        }
        Self {
            _router: router,
            _context: context,
            node,
            input,
            derivatives,
        }
    }
}

/// (sample index, receive ns since `base`) of each first output, until `stop` flips.
#[cfg(feature = "zenoh")]
fn spawn_zenoh_receiver(
    derivatives: ros2_client::zenoh::Subscription<JointHigherDerivatives>,
    base: Instant,
    mut stop: tokio::sync::watch::Receiver<bool>,
) -> tokio::task::JoinHandle<Vec<(i64, u64)>> {
    tokio::spawn(async move {
        let mut got = Vec::with_capacity(16_384);
        loop {
            tokio::select! {
                m = derivatives.async_take() => if let Ok((m, _)) = m {
                    // Outputs at knot j are published when sample j + 1 arrives (lag 1).
                    got.push((index_of(m.header.stamp.as_nanos(), PERIOD_NS) + 1,
                        base.elapsed().as_nanos() as u64));
                },
                _ = stop.changed() => break,
            }
        }
        got
    })
}
