//! The live checks of the rclpy interop tests (test_node_rclpy.py, test_node_namespaces.py,
//! test_reliability_dds.py), run on Zenoh (`RMW_IMPLEMENTATION=rmw_zenoh_cpp`, docs/zenoh.md)
//! against a ros2-client Zenoh peer through a router inside this test: `~/get_segments`,
//! `~/evaluate` and `~/reset`, the parameter services, two namespaces on one router, and bad
//! input (rejected samples, and undecodable payloads put raw on the input's key). The router
//! listens on 127.0.0.1 only; every session connects to it alone, with multicast and gossip
//! scouting off (the network rule, docs/testing.md).

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use crate::ros_support::*;
use crate::zenoh_support::*;
use hodyn::config::ParameterValue;
use hodyn::msgs::builtin_interfaces::msg::Time;
use hodyn::msgs::diagnostic_msgs::msg::DiagnosticArray;
use hodyn::msgs::hodyn_msgs::msg::JointAccelerations;
use hodyn::msgs::hodyn_msgs::srv::{
    Evaluate_Request, Evaluate_Response, GetSegments_Request, GetSegments_Response, Reset_Request,
    Reset_Response,
};
use hodyn::ros::params::to_raw;
use ros2_client::parameters::raw;
use ros2_client::rcl_interfaces as rcl;
use ros2_client::zenoh::Client;
use zenoh::Wait;

/// Derivatives 0..4 of the local quintic Σ c[k] sᵏ at s.
fn derivatives_at(c: &[f64], s: f64) -> [f64; 5] {
    std::array::from_fn(|order| {
        (order..6)
            .map(|k| {
                let falling: f64 = (0..order).map(|m| (k - m) as f64).product();
                falling * c[k] * s.powi((k - order) as i32)
            })
            .sum()
    })
}

/// Equal to 1e-9 relative (floor 1): far above the rounding of the solver and of a quintic
/// evaluated in doubles, far below any real difference (another fit, another input).
fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(1.0)
}

/// Every node stopped cleanly, having rejected `rejected[i]` samples.
fn assert_stopped(live: &mut Live, rejected: &[usize]) {
    for (report, n) in live.stop().iter().zip(rejected) {
        let counted = report.summary.contains(&format!(" {n} rejected"));
        assert!(report.exited_cleanly && counted, "{n} rejected: {report:?}");
    }
}

#[test]
fn segments_evaluate_and_reset_over_zenoh() {
    let ns = "/zsvc";
    let mut live = Live::new(61, &[ns]);
    let (names, outputs) = (live.names.clone(), &live.outputs[0]);
    send(&live.inputs[0], 0..60, 1.0);
    let mut got = Outputs::new();
    // Outputs lag the input by one sample (spline.lag_samples 1): all but the last come back.
    expect_outputs(outputs, &mut got, 0..59);

    // ~/get_segments: contiguous, C4-continuous quintics of every joint over the span.
    let segments: Client<GetSegments_Request, GetSegments_Response> = node_client(
        &live.peer,
        ns,
        "get_segments",
        ("hodyn_msgs", "GetSegments"),
    );
    let span = GetSegments_Request {
        joints: vec![],
        start: stamp(20),
        end: stamp(25),
    };
    let reply = call(&segments, &span);
    assert!(reply.success, "{}", reply.message);
    for joint in &names {
        let mine: Vec<_> = reply
            .segments
            .iter()
            .filter(|s| &s.joint == joint)
            .collect();
        assert!(mine.len() >= 5, "{joint}: {} segments", mine.len());
        for pair in mine.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            let end_ns = a.start.as_nanos() + (a.duration * 1e9).round() as i64;
            assert!(
                (end_ns - b.start.as_nanos()).abs() <= 1_000,
                "{joint}: a hole"
            );
            let end_a = derivatives_at(&a.coefficients, a.duration);
            let start_b = derivatives_at(&b.coefficients, 0.0);
            for (x, y) in end_a.iter().zip(&start_b) {
                assert!(
                    close(*x, *y),
                    "{joint}: not C4 at {:?}: {x} vs {y}",
                    b.start
                );
            }
        }
    }

    // ~/evaluate at knots: the derivatives of the segment starting there. A stamp outside the
    // buffer refuses the whole request, naming it.
    let evaluate: Client<Evaluate_Request, Evaluate_Response> =
        node_client(&live.peer, ns, "evaluate", ("hodyn_msgs", "Evaluate"));
    let knots = Evaluate_Request {
        stamps: (20..25).map(stamp).collect(),
    };
    let before = call(&evaluate, &knots);
    assert!(
        before.success && before.derivatives.len() == 5,
        "{before:?}"
    );
    for d in &before.derivatives {
        for (j, joint) in names.iter().enumerate() {
            let seg = reply
                .segments
                .iter()
                .find(|s| &s.joint == joint && s.start == d.header.stamp);
            let want = derivatives_at(&seg.expect("a segment per knot").coefficients, 0.0);
            let have = [
                d.position[j],
                d.velocity[j],
                d.acceleration[j],
                d.jerk[j],
                d.snap[j],
            ];
            let equal = have.iter().zip(&want).all(|(h, w)| close(*w, *h));
            assert!(equal, "{joint}: {have:?} vs {want:?}");
        }
    }
    let outside = Evaluate_Request {
        stamps: vec![stamp(20), Time::from_nanos(START_NS - 1_000_000_000)],
    };
    let refused = call(&evaluate, &outside);
    assert!(
        !refused.success && refused.derivatives.is_empty(),
        "{refused:?}"
    );
    let named = refused.message.contains("stamps[1]");
    assert!(
        named && refused.message.contains("outside the buffered range"),
        "{}",
        refused.message
    );

    // ~/reset: mismatched arrays refused with the sizes, the fit untouched; a good one ends the
    // fit (its held-back knot still comes) and starts the next at the next sample from the given
    // q (q' = 0), the unnamed joints carrying theirs (test_reliability_services.py,
    // tests/pipeline_core.rs).
    let reset: Client<Reset_Request, Reset_Response> =
        node_client(&live.peer, ns, "reset", ("hodyn_msgs", "Reset"));
    let bad = Reset_Request {
        name: names[..2].to_vec(),
        position: vec![0.0],
        velocity: vec![],
    };
    let answer = call(&reset, &bad);
    let sizes = answer.message.contains("2 names but 1 positions");
    assert!(!answer.success && sizes, "{}", answer.message);
    let again = call(&evaluate, &knots).derivatives;
    assert_eq!(again, before.derivatives, "a refused reset changed the fit");
    let good = Reset_Request {
        name: vec![names[1].clone()],
        position: vec![0.75],
        velocity: vec![],
    };
    let answer = call(&reset, &good);
    assert!(answer.success, "{}", answer.message);
    send(&live.inputs[0], 60..70, 1.0);
    expect_outputs(outputs, &mut got, 0..69);
    let (last, first) = (&got[&59], &got[&60]);
    assert_eq!(
        (first.position[1], first.velocity[1]),
        (0.75, 0.0),
        "q, q' of the reset"
    );
    for j in (0..names.len()).filter(|&j| j != 1) {
        let (carried, had) = (
            (first.position[j], first.velocity[j]),
            (last.position[j], last.velocity[j]),
        );
        assert_eq!(carried, had, "{} carried", names[j]);
    }
    assert_stopped(&mut live, &[0]);
}

fn param(name: &str, value: ParameterValue) -> raw::Parameter {
    raw::Parameter {
        name: name.into(),
        value: to_raw(Some(&value)),
    }
}

#[test]
fn parameters_over_zenoh() {
    let ns = "/zpar";
    let mut live = Live::new(62, &[ns]);
    let (peer, outputs, input) = (&live.peer, &live.outputs[0], &live.inputs[0]);
    let types = |t| ("rcl_interfaces", t);
    let list: Client<rcl::ListParametersRequest, rcl::ListParametersResponse> =
        node_client(peer, ns, "list_parameters", types("ListParameters"));
    let get: Client<rcl::GetParametersRequest, rcl::GetParametersResponse> =
        node_client(peer, ns, "get_parameters", types("GetParameters"));
    let describe: Client<rcl::DescribeParametersRequest, rcl::DescribeParametersResponse> =
        node_client(peer, ns, "describe_parameters", types("DescribeParameters"));
    let set: Client<rcl::SetParametersRequest, rcl::SetParametersResponse> =
        node_client(peer, ns, "set_parameters", types("SetParameters"));
    let names = |n: &[&str]| n.iter().map(|s| s.to_string()).collect::<Vec<_>>();

    let everything = rcl::ListParametersRequest {
        prefixes: vec![],
        depth: 0,
    };
    let listed = call(&list, &everything).result.names;
    for name in [
        "spline.lag_samples",
        "input.max_gap",
        "use_sim_time",
        "robot_description_file",
    ] {
        assert!(listed.iter().any(|n| n == name), "{name} not in {listed:?}");
    }
    let request = rcl::GetParametersRequest {
        names: names(&["spline.lag_samples", "input.qos", "nope"]),
    };
    let values = call(&get, &request).values;
    assert_eq!(
        (values[0].int_value, values[1].string_value.as_str()),
        (1, "reliable")
    );
    assert_eq!(values[2].ptype, raw::ParameterType::NOT_SET);
    let request = rcl::GetParametersRequest {
        names: names(&["input.max_gap"]),
    };
    let max_gap = || call(&get, &request).values[0].double_value;
    let request = rcl::DescribeParametersRequest {
        names: names(&["input.max_gap", "spline.lag_samples"]),
    };
    let described = call(&describe, &request).values;
    assert!(
        !described[0].read_only && described[1].read_only,
        "{described:?}"
    );
    assert!(
        described.iter().all(|d| !d.description.is_empty()),
        "{described:?}"
    );

    // Refused, each with its reason: a wrong type, an out-of-range value, a read-only parameter.
    let request = rcl::SetParametersRequest {
        parameter: vec![
            param("input.max_gap", ParameterValue::String("long".into())),
            param("input.max_gap", ParameterValue::Double(-1.0)),
            param("spline.lag_samples", ParameterValue::Integer(3)),
        ],
    };
    let refused = call(&set, &request).results;
    let reasons = ["is a double, got a string", "must be positive", "read-only"];
    assert_eq!(refused.len(), reasons.len(), "{refused:?}");
    for (result, reason) in refused.iter().zip(reasons) {
        assert!(
            !result.successful && result.reason.contains(reason),
            "{reason}: {refused:?}"
        );
    }
    assert_eq!(max_gap(), 0.5, "refused sets changed nothing");

    // The node keeps serving with the old max gap: a 110 ms gap (< 0.5 s) is inside one fit.
    send(input, 0..30, 1.0);
    send(input, 40..60, 1.0);
    let mut got = Outputs::new();
    expect_outputs(outputs, &mut got, (0..30).chain(40..59));
    assert_ne!(
        got[&40].position, got[&29].position,
        "one fit across the gap moves on"
    );

    // input.max_gap 0.05 s applies from the next sample: the same gap now restarts the fit,
    // from the old fit's last q, q' (docs/design.md, gaps).
    let request = rcl::SetParametersRequest {
        parameter: vec![param("input.max_gap", ParameterValue::Double(0.05))],
    };
    let accepted = call(&set, &request).results;
    assert!(accepted[0].successful, "{accepted:?}");
    assert_eq!(max_gap(), 0.05);
    send(input, 70..90, 1.0);
    expect_outputs(outputs, &mut got, (0..30).chain(40..60).chain(70..89));
    let (after, before) = (&got[&70], &got[&59]);
    assert_eq!(
        (&after.position, &after.velocity),
        (&before.position, &before.velocity),
        "carried"
    );
    assert_stopped(&mut live, &[0]);
}

#[test]
fn two_namespaces_on_one_router_do_not_cross_talk() {
    // Both warmed up with zeros: B = −2 A holds for the measured stream too.
    let mut live = Live::new(63, &["/za", "/zb"]);
    // A gets the motion, B the same motion times −2 (so each output shows whose input it is).
    send(&live.inputs[0], 0..50, 1.0);
    send(&live.inputs[1], 0..50, -2.0);
    let mut got = [Outputs::new(), Outputs::new()];
    for (sub, got) in live.outputs.iter().zip(&mut got) {
        // Exactly one output per knot (collect fails on a second one at a stamp), also after a
        // pause in which anything extra (cross-talk) would land.
        expect_outputs(sub, got, 0..49);
        collect(sub, got, Duration::from_millis(200), |_| false);
        expect_outputs(sub, got, 0..49);
    }
    for (i, a) in &got[0] {
        let b = &got[1][i];
        // The fit is linear in the samples (same stamps, zero initial state).
        for (fa, fb) in [
            (&a.position, &b.position),
            (&a.acceleration, &b.acceleration),
            (&a.jerk, &b.jerk),
            (&a.snap, &b.snap),
        ] {
            let scaled = fa.iter().zip(fb).all(|(x, y)| close(-2.0 * x, *y));
            assert!(scaled, "sample {i}: {fa:?} vs {fb:?}");
        }
    }
    // Samples from the other namespace (the same stamps) would be rejected as not increasing.
    assert_stopped(&mut live, &[0, 0]);
}

/// The pipeline status values in the latest 1 Hz wall-clock report of node `fqn` on
/// /diagnostics (it carries the node's status and the pipeline's).
fn pipeline_status(
    diagnostics: &ros2_client::zenoh::Subscription<DiagnosticArray>,
    fqn: &str,
    latest: &mut BTreeMap<String, String>,
) {
    while let Ok(Some((array, _))) = diagnostics.try_take() {
        let of_node = array
            .status
            .iter()
            .any(|s| s.name == format!("hodyn: node {fqn}"));
        if let Some(p) = array
            .status
            .iter()
            .find(|s| of_node && s.name == "hodyn: pipeline")
        {
            *latest = p
                .values
                .iter()
                .map(|kv| (kv.key.clone(), kv.value.clone()))
                .collect();
        }
    }
}

#[test]
fn bad_input_is_rejected_and_counted_over_zenoh() {
    let mut live = Live::new(64, &["/zclean", "/zdirty"]);
    let names = live.names.clone();
    let diagnostics = zenoh_subscription::<DiagnosticArray>(&live.peer, "/diagnostics");
    // The input's data key, as the peer's publisher puts on it: a wildcard subscription sees it
    // (on more warm-up samples, to both nodes alike).
    let raw = raw_session(&live.endpoint);
    let wildcard = format!("{}/zdirty/joint_accelerations/**", live.domain);
    let keys = raw.declare_subscriber(wildcard).wait().expect("subscriber");
    let deadline = Instant::now() + Duration::from_secs(10);
    let key = loop {
        assert!(Instant::now() < deadline, "nothing seen on the input's key");
        for input in &live.inputs {
            input
                .publish(warmup_sample(live.warmed, &names))
                .expect("publish");
        }
        live.warmed += 1;
        if let Ok(Some(seen)) = keys.recv_timeout(Duration::from_millis(100)) {
            break seen.key_expr().to_string();
        }
    };
    keys.undeclare().wait().expect("undeclared");
    assert!(key.contains("JointAccelerations_/RIHS01_"), "{key}");

    // /zclean gets the clean stream, /zdirty the same with bad samples before samples 10 and
    // 30, each counted by reason (the catalogue of test_reliability_dds.py, docs/reliability.md).
    let cdr = hodyn::msgs::encode_cdr(&sample(5, PERIOD_NS, &names)).expect("cdr");
    let mut huge_string = cdr.clone();
    huge_string[12..16].copy_from_slice(&0x8000_0000u32.to_le_bytes()); // a 2³¹-byte frame_id
    let undecodable: [&[u8]; 4] = [&[], &cdr[..3], &cdr[..cdr.len() / 2], &huge_string];
    let mut want = BTreeMap::<&str, usize>::new();
    for i in 0..60 {
        let good = sample(i, PERIOD_NS, &names);
        if i == 10 || i == 30 {
            let previous = good.header.stamp.as_nanos() - PERIOD_NS;
            let variant = |change: &dyn Fn(&mut JointAccelerations)| {
                let mut bad = good.clone();
                change(&mut bad);
                bad
            };
            let at = |ns| Time::from_nanos(ns);
            for (bad, reason) in [
                (
                    variant(&|b| {
                        b.acceleration.pop();
                    }),
                    "length_mismatch",
                ),
                (
                    variant(&|b| {
                        b.name.pop();
                        b.acceleration.pop();
                    }),
                    "missing_joint",
                ),
                (variant(&|b| b.acceleration[0] = f64::NAN), "non_finite"),
                (
                    variant(&|b| b.acceleration[3] = f64::INFINITY),
                    "non_finite",
                ),
                (
                    variant(&|b| b.header.stamp = at(previous - 5_000_000)),
                    "stamp_not_increasing",
                ),
                (
                    variant(&|b| {
                        b.header.stamp = at(previous);
                        b.acceleration[0] += 1.0;
                    }),
                    "stamp_not_increasing",
                ),
            ] {
                live.inputs[1].publish(bad).expect("publish");
                *want.entry(reason).or_default() += 1;
            }
            for payload in undecodable {
                raw.put(key.as_str(), payload.to_vec())
                    .wait()
                    .expect("raw put");
                *want.entry("malformed_cdr").or_default() += 1;
            }
        }
        for input in &live.inputs {
            input.publish(good.clone()).expect("publish");
        }
    }
    let total: usize = want.values().sum();

    // Every valid sample, before and after the bad ones, has its output, equal to /zclean's.
    let mut got = [Outputs::new(), Outputs::new()];
    for (sub, got) in live.outputs.iter().zip(&mut got) {
        expect_outputs(sub, got, 0..59);
    }
    assert!(got[0] == got[1], "/zdirty's outputs differ from /zclean's");

    // Counted by reason in the node's 1 Hz /diagnostics report.
    let mut latest = BTreeMap::new();
    let counted = |p: &BTreeMap<String, String>| {
        let by_reason = want
            .iter()
            .all(|(r, n)| p.get(&format!("rejected.{r}")) == Some(&n.to_string()));
        by_reason && p.get("rejected") == Some(&total.to_string())
    };
    let deadline = Instant::now() + Duration::from_secs(10);
    while !counted(&latest) && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(50));
        pipeline_status(&diagnostics, "/zdirty/hodyn", &mut latest);
    }
    assert!(counted(&latest), "want {want:?} ({total}), got {latest:?}");
    assert_stopped(&mut live, &[0, total]);
}
