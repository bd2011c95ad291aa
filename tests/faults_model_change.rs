//! A robot model changing while running (`Pipeline::set_model`, what the live node does when
//! its `robot_description` topic is republished): every output built after the change equals that of a
//! pipeline that had the new model from the start, every one before equals the old model's; a
//! model with other joints is refused with a reason naming them and changes nothing. The
//! end-to-end version with a real node and rclpy is `tests/interop/test_faults.py`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod pipeline_support;

use hodyn::dynamics::{Model, ModelConfig};
use hodyn::pipeline::{Output, Pipeline, PipelineError};
use hodyn::synth::Scenario;
use pipeline_support::*;

fn heavier_fanuc() -> Model {
    let path = format!("{}/robots/fanuc_arm.urdf", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).expect("robot file");
    // Every link twice as heavy: efforts and energies change, the kinematics do not.
    let heavy = text
        .replace(r#"<mass value="6.0"/>"#, r#"<mass value="12.0"/>"#)
        .replace(r#"<mass value="4.1"/>"#, r#"<mass value="8.2"/>"#);
    assert_ne!(heavy, text, "the fixture's masses changed");
    Model::from_urdf_str(&heavy, &ModelConfig::default()).expect("heavy model")
}

/// Every output (diagnostics left out) of `inputs`, with `change` applied right before sample
/// `before_sample`; and how many outputs were emitted before the change.
fn with_change(
    pipeline: &mut Pipeline,
    inputs: &[hodyn::msgs::hodyn_msgs::msg::JointAccelerations],
    before_sample: usize,
    mut change: impl FnMut(&mut Pipeline),
) -> (Vec<Output>, usize) {
    let mut all = Vec::new();
    let mut out = Vec::new();
    let mut emitted_before = 0;
    for (i, input) in inputs.iter().enumerate() {
        if i == before_sample {
            emitted_before = without_diagnostics(&all).len();
            change(pipeline);
        }
        out.clear();
        pipeline.process(input, &mut out).expect("valid sample");
        all.append(&mut out);
    }
    pipeline.finish(&mut out);
    all.append(&mut out);
    (without_diagnostics(&all), emitted_before)
}

#[test]
fn a_new_model_applies_to_every_output_built_after_the_change() {
    let inputs = scenario_messages(Scenario::FanucRotation);
    let cfg = config(&[]);
    let old_only = run(
        &mut Pipeline::new(&cfg, Some(model("robots/fanuc_arm.urdf"))).unwrap(),
        &inputs,
    );
    let new_only = run(
        &mut Pipeline::new(&cfg, Some(heavier_fanuc())).unwrap(),
        &inputs,
    );
    let (old_only, new_only) = (
        without_diagnostics(&old_only),
        without_diagnostics(&new_only),
    );
    assert_eq!(old_only.len(), new_only.len());

    let mut pipeline = Pipeline::new(&cfg, Some(model("robots/fanuc_arm.urdf"))).unwrap();
    let (switched, emitted_before) = with_change(&mut pipeline, &inputs, 20, |p| {
        p.set_model(heavier_fanuc()).expect("same joints");
    });
    assert_eq!(switched.len(), old_only.len());
    let mut differing = 0;
    for (i, got) in switched.iter().enumerate() {
        let want = if i < emitted_before {
            &old_only[i]
        } else {
            &new_only[i]
        };
        assert_eq!(
            got, want,
            "output {i} (the change came before output {emitted_before})"
        );
        differing += usize::from(old_only[i] != new_only[i]);
    }
    // The check could not pass by accident: the two models give different efforts.
    assert!(differing > 0 && emitted_before > 0);
}

#[test]
fn a_model_with_other_joints_is_refused_and_changes_nothing() {
    let inputs = scenario_messages(Scenario::FanucRotation);
    let cfg = config(&[]);
    let reference = without_diagnostics(&run(
        &mut Pipeline::new(&cfg, Some(model("robots/fanuc_arm.urdf"))).unwrap(),
        &inputs,
    ));
    let mut pipeline = Pipeline::new(&cfg, Some(model("robots/fanuc_arm.urdf"))).unwrap();
    let mut refusal = None;
    let (outputs, _) = with_change(&mut pipeline, &inputs, 20, |p| {
        refusal = Some(p.set_model(model("robots/two_tr.urdf")));
    });
    let Some(Err(err)) = refusal else {
        panic!("the two_tr model was accepted for the Fanuc's joint: {refusal:?}");
    };
    assert!(matches!(err, PipelineError::ModelJoints { .. }), "{err:?}");
    let text = err.to_string();
    assert!(text.contains("j3") && text.contains("q1"), "{text}");
    assert_eq!(outputs, reference, "the old model stays");
}

#[test]
fn a_spline_only_pipeline_takes_a_model_later() {
    let inputs = scenario_messages(Scenario::FanucRotation);
    let cfg = config(&[]);
    let mut pipeline = Pipeline::new(&cfg, None).unwrap();
    let (outputs, _) = with_change(&mut pipeline, &inputs, 10, |p| {
        p.set_model(model("robots/fanuc_arm.urdf"))
            .expect("the joints the first message gave match");
    });
    assert!(pipeline.has_model());
    let torques = outputs
        .iter()
        .filter(|o| matches!(o, Output::Torques(_)))
        .count();
    // From the change on (sample 10, lag 1: knot 9's output is built with it) every sample has
    // its efforts.
    assert_eq!(torques, inputs.len() - 9);
}
