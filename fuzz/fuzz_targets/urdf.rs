//! The URDF loader on arbitrary text, then one evaluation of whatever loads.
//!
//! Must hold: no panic; a loaded model evaluates a small fixed state (errors allowed) and its
//! outputs have one entry per coordinate and per body.

#![no_main]

use hodyn::dynamics::{Data, JointDerivatives, Model, ModelConfig, evaluate};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(model) = Model::from_urdf_str(text, &ModelConfig::default()) else {
        return;
    };
    let nq = model.nq();
    // A state that is not special (no zeros that would hide terms), the same for every model.
    let state =
        |scale: f64| -> Vec<f64> { (0..nq).map(|i| scale * (0.3 + 0.1 * i as f64)).collect() };
    let (q, qd, qdd, qddd, qdddd) = (state(1.0), state(-0.5), state(2.0), state(-4.0), state(8.0));
    let mut workspace = Data::new(&model);
    let x = JointDerivatives {
        q: &q,
        qd: &qd,
        qdd: &qdd,
        qddd: &qddd,
        qdddd: &qdddd,
    };
    if let Ok(out) = evaluate(&model, &mut workspace, &x) {
        assert_eq!(out.effort.len(), nq);
        assert_eq!(out.effort_first_derivative.len(), nq);
        assert_eq!(out.effort_second_derivative.len(), nq);
        assert_eq!(out.energy_per_body.len(), model.bodies().len());
    }
});
