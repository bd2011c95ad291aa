//! `Pipeline::recycle` (reusing spent output messages) changes no output: every message equals
//! the one built from scratch, over the paths that build messages — per-sample and grid output,
//! dynamics, a gap restart, a frame_id change, segments through a small ring (outbox path),
//! smoothing and the end of the input.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod pipeline_support;

use hodyn::config::ParameterValue as P;
use hodyn::msgs::hodyn_msgs::msg::JointAccelerations;
use hodyn::pipeline::{Output, Pipeline};
use hodyn::synth::Scenario;
use pipeline_support::*;

/// The two-tr inputs with a gap (stamps shifted by 10 s from the middle on) and the frame_id
/// changing after the gap, plus one rejected sample (the gap's outputs include a restart).
fn inputs() -> Vec<JointAccelerations> {
    let mut inputs = scenario_messages(Scenario::TwoTr);
    let middle = inputs.len() / 2;
    for input in &mut inputs[middle..] {
        let stamp = input.header.stamp.as_nanos() + 10_000_000_000;
        input.header.stamp = hodyn::msgs::builtin_interfaces::msg::Time::from_nanos(stamp);
        input.header.frame_id = "world".to_owned();
    }
    let mut bad = inputs[middle + 3].clone();
    bad.acceleration[1] = f64::NAN;
    inputs.insert(middle + 4, bad);
    inputs
}

/// Every output, one `process` at a time; `recycle` hands each sample's outputs back before
/// the next call instead of dropping them.
fn outputs(pipeline: &mut Pipeline, inputs: &[JointAccelerations], recycle: bool) -> Vec<Output> {
    let mut all = Vec::new();
    let mut out = Vec::new();
    for input in inputs {
        let _ = pipeline.process(input, &mut out);
        all.extend(out.iter().cloned());
        if recycle {
            pipeline.recycle(&mut out);
            assert!(out.is_empty());
        } else {
            out.clear();
        }
    }
    pipeline.finish(&mut out);
    all.extend(out);
    all
}

fn check(pairs: &[(&str, P)], with_model: bool) {
    let cfg = config(pairs);
    let inputs = inputs();
    let build = || Pipeline::new(&cfg, with_model.then(|| model("robots/two_tr.urdf"))).unwrap();
    let fresh = outputs(&mut build(), &inputs, false);
    let reused = outputs(&mut build(), &inputs, true);
    assert!(
        fresh.len() > inputs.len(),
        "{pairs:?}: {} outputs",
        fresh.len()
    );
    assert_eq!(fresh.len(), reused.len(), "{pairs:?}");
    for (i, (a, b)) in fresh.iter().zip(&reused).enumerate() {
        assert_eq!(a, b, "{pairs:?}: output {i}");
    }
    // Every kind that this configuration emits was reused at least once (else the test
    // would not exercise the fill path of that kind).
    let kinds: Vec<usize> = if with_model {
        vec![0, 1, 2, 3, 4]
    } else {
        vec![0, 3, 4]
    };
    for kind in kinds {
        assert!(of_kind(&fresh, kind).len() > 2, "{pairs:?}: kind {kind}");
    }
}

#[test]
fn recycled_outputs_equal_fresh_ones() {
    check(&[], true);
    check(&[], false);
    // A ring of 2 segments: settled segments leave through the outbox.
    check(&[("spline.window", P::Integer(2))], true);
    check(&[("output.rate_hz", P::Double(170.0))], true);
    check(
        &[
            ("spline.smoothing", P::String("auto".to_owned())),
            ("spline.lag_samples", P::Integer(5)),
        ],
        true,
    );
}
