//! Dynamics per sample: full output (Q, Q', Q'', E^(0..3) total and per body) for the 7-DOF
//! fixture arm and the 2TR robot, and the f64 RNEA alone. Set HODYN_BENCH_PANDA to a Panda URDF
//! (e.g. from example-robot-data) to add the 7-DOF Panda arm, fingers locked.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use hodyn::dynamics::{self, Data, JointDerivatives, Model, ModelConfig};

fn load(path: &str, config: &ModelConfig) -> Model {
    let text = std::fs::read_to_string(path).expect("read URDF");
    Model::from_urdf_str(&text, config).expect("model")
}

fn bench_model(c: &mut Criterion, label: &str, model: &Model) {
    let n = model.nq();
    let q: Vec<f64> = (0..n).map(|i| 0.3 + 0.1 * i as f64).collect();
    let qd: Vec<f64> = (0..n).map(|i| 0.5 - 0.07 * i as f64).collect();
    let qdd: Vec<f64> = (0..n).map(|i| -1.0 + 0.3 * i as f64).collect();
    let qddd: Vec<f64> = (0..n).map(|i| 2.0 - 0.5 * i as f64).collect();
    let qdddd: Vec<f64> = (0..n).map(|i| -3.0 + 0.9 * i as f64).collect();
    let mut data = Data::new(model);
    c.bench_function(&format!("{label}/full_output"), |b| {
        b.iter(|| {
            let x = JointDerivatives {
                q: black_box(&q),
                qd: black_box(&qd),
                qdd: black_box(&qdd),
                qddd: black_box(&qddd),
                qdddd: black_box(&qdddd),
            };
            let out = dynamics::evaluate(model, &mut data, &x).unwrap();
            black_box(out.energy[3] + out.effort_second_derivative[0]);
        })
    });
    c.bench_function(&format!("{label}/rnea_f64"), |b| {
        b.iter(|| {
            let tau = dynamics::rnea(
                model,
                &mut data,
                black_box(&q),
                black_box(&qd),
                black_box(&qdd),
            )
            .unwrap();
            black_box(tau[0]);
        })
    });
}

fn benches(c: &mut Criterion) {
    let root = env!("CARGO_MANIFEST_DIR");
    let arm7 = load(
        &format!("{root}/tests/fixtures/dynamics/arm7.urdf"),
        &ModelConfig::default(),
    );
    bench_model(c, "arm7", &arm7);
    let two_tr = load(
        &format!("{root}/robots/two_tr.urdf"),
        &ModelConfig::default(),
    );
    bench_model(c, "two_tr", &two_tr);
    if let Ok(path) = std::env::var("HODYN_BENCH_PANDA") {
        let joints = (1..=7).map(|i| format!("panda_joint{i}")).collect();
        let panda = load(
            &path,
            &ModelConfig {
                joints: Some(joints),
                ..ModelConfig::default()
            },
        );
        bench_model(c, "panda", &panda);
    }
}

criterion_group!(dynamics_benches, benches);
criterion_main!(dynamics_benches);
