//! The papers' closed forms (interpolation paper, eqs. (58)–(64); acceleration-energies paper,
//! eqs. (88)–(90)) against the engine, on the project's URDFs
//! (robots/two_tr.urdf, robots/fanuc_arm.urdf), at 200+ random states each.
//! Tolerance 1e-12 relative (absolute near zero).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod dynamics_support;

use dynamics_support::{Rng, assert_close, load};
use hodyn::dynamics::{self, Data, JointDerivatives, ModelConfig, acceleration_energies};

const TOL: f64 = 1e-12;
const STATES: usize = 250;

// Parameters stated in robots/two_tr.urdf.
const M1: f64 = 12.0;
const M2: f64 = 6.5;
const M3: f64 = 3.2;
const A2: f64 = 0.28;
const IZ: f64 = 0.045;
const G: f64 = 9.81;

struct State {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    qddd: Vec<f64>,
    qdddd: Vec<f64>,
}

impl State {
    fn derivatives(&self) -> JointDerivatives<'_> {
        JointDerivatives {
            q: &self.q,
            qd: &self.qd,
            qdd: &self.qdd,
            qddd: &self.qddd,
            qdddd: &self.qdddd,
        }
    }
}

fn random_state(rng: &mut Rng, n: usize) -> State {
    State {
        q: rng.vec(n, -3.2, 3.2),
        qd: rng.vec(n, -3.0, 3.0),
        qdd: rng.vec(n, -6.0, 6.0),
        qddd: rng.vec(n, -20.0, 20.0),
        qdddd: rng.vec(n, -60.0, 60.0),
    }
}

#[test]
fn two_tr_efforts_and_appell_function_match_the_seed() {
    let model = load("robots/two_tr.urdf", &ModelConfig::default());
    assert_eq!(model.joint_names(), ["q1", "q2", "q3"]);
    let mut data = Data::new(&model);
    let mut rng = Rng::new(0x2712);
    let m = M1 + M2 + M3;
    let m23 = M2 + M3;
    let j3 = M3 * A2 * A2 + IZ;
    let k = M3 * A2;
    for _ in 0..STATES {
        let x = random_state(&mut rng, 3);
        let out = dynamics::evaluate(&model, &mut data, &x.derivatives()).unwrap();
        let (s, c) = x.q[2].sin_cos();
        let (d1, d2, d3) = (x.qd[0], x.qd[1], x.qd[2]);
        let _ = (d1, d2);
        let (a1, a2, a3) = (x.qdd[0], x.qdd[1], x.qdd[2]);
        let (j1, j2, j3d) = (x.qddd[0], x.qddd[1], x.qddd[2]);
        let (s1, s2, s3) = (x.qdddd[0], x.qdddd[1], x.qdddd[2]);

        let q1 = m * a1 - k * s * a3 - k * c * d3 * d3;
        let q2 = m23 * (a2 + G);
        let q3 = j3 * a3 - k * s * a1;
        let q1d = m * j1 - k * s * j3d - 3.0 * k * c * d3 * a3 + k * s * d3.powi(3);
        let q2d = m23 * j2;
        let q3d = j3 * j3d - k * s * j1 - k * c * d3 * a1;
        // Q'' by differentiating Q' once more by hand (not in the paper; checked with the jets).
        let q1dd = m * s1
            - k * (s * s3 + 4.0 * c * d3 * j3d + 3.0 * c * a3 * a3
                - 6.0 * s * d3 * d3 * a3
                - c * d3.powi(4));
        let q2dd = m23 * s2;
        let q3dd = j3 * s3 - k * (s * s1 + 2.0 * c * d3 * j1 + (c * a3 - s * d3 * d3) * a1);
        let e1 = 0.5
            * (m * a1 * a1 + m23 * a2 * a2 + j3 * (a3 * a3 + d3.powi(4))
                - 2.0 * k * a1 * (s * a3 + c * d3 * d3));

        for (j, (got, want)) in out.effort.iter().zip([q1, q2, q3]).enumerate() {
            assert_close(*got, want, TOL, &format!("Q{}", j + 1));
        }
        for (j, (got, want)) in out
            .effort_first_derivative
            .iter()
            .zip([q1d, q2d, q3d])
            .enumerate()
        {
            assert_close(*got, want, TOL, &format!("Q{}'", j + 1));
        }
        for (j, (got, want)) in out
            .effort_second_derivative
            .iter()
            .zip([q1dd, q2dd, q3dd])
            .enumerate()
        {
            assert_close(*got, want, TOL, &format!("Q{}''", j + 1));
        }
        assert_close(out.energy[1], e1, TOL, "E1");
        // The split: gravity acts on q2 only, (M2 + M3)·g, constant in time.
        let parts = dynamics::effort_parts(&model, &mut data, &x.derivatives()).unwrap();
        for (j, want) in [0.0, m23 * G, 0.0].into_iter().enumerate() {
            assert_close(parts.gravity.effort[j], want, TOL, "gravity part");
            assert_close(parts.gravity.first_derivative[j], 0.0, TOL, "gravity part'");
            assert_close(
                parts.gravity.second_derivative[j],
                0.0,
                TOL,
                "gravity part''",
            );
            assert_eq!(parts.external.effort[j], 0.0);
        }
        assert_close(
            parts.inertial.effort[1],
            m23 * a2,
            TOL,
            "inertial part of Q2",
        );
    }
}

// Parameters stated in robots/fanuc_arm.urdf: forearm plus the merged transducer.
fn fanuc_inertia_about_axis() -> f64 {
    4.1 * (0.16 * 0.16 + 0.025 * 0.025) + 0.052 + 0.06 * 0.30 * 0.30 + 2e-5
}

#[test]
fn fanuc_single_rotation_energies_match_the_seed() {
    let model = load("robots/fanuc_arm.urdf", &ModelConfig::default());
    assert_eq!(model.joint_names(), ["j3"]);
    assert_eq!(
        model.bodies().len(),
        1,
        "the transducer merges into the forearm"
    );
    assert_eq!(model.bodies()[0].link_name, "forearm");
    let j = fanuc_inertia_about_axis();
    let mut data = Data::new(&model);
    let mut energy_ws = hodyn::dynamics::EnergyWorkspace::<6>::new(&model);
    let mut rng = Rng::new(0xFA0C);
    for _ in 0..STATES {
        let x = random_state(&mut rng, 1);
        let out = dynamics::evaluate(&model, &mut data, &x.derivatives()).unwrap();
        let (w, a, jk, sn) = (x.qd[0], x.qdd[0], x.qddd[0], x.qdddd[0]);
        let e0 = 0.5 * j * w * w;
        let e1 = 0.5 * j * (a * a + w.powi(4));
        let e2 = 0.5 * j * (jk * jk - 2.0 * w.powi(3) * jk + 9.0 * w * w * a * a + w.powi(6));
        let e3 = 0.5
            * j
            * (sn * sn - 12.0 * w * w * a * sn + 16.0 * w * w * jk * jk + 24.0 * w * a * a * jk
                - 8.0 * w.powi(5) * jk
                + 9.0 * a.powi(4)
                + 30.0 * w.powi(4) * a * a
                + w.powi(8));
        for (p, want) in [e0, e1, e2, e3].into_iter().enumerate() {
            assert_close(out.energy[p], want, TOL, &format!("E{p}"));
            assert_close(
                out.energy_per_body[0][p],
                want,
                TOL,
                &format!("forearm E{p}"),
            );
            // The order-general entry point agrees with the fixed-order pipeline.
            let derivs: [&[f64]; 5] = [&x.q, &x.qd, &x.qdd, &x.qddd, &x.qdddd];
            let general = acceleration_energies(&model, &mut energy_ws, &derivs, p).unwrap();
            assert_close(general, want, TOL, &format!("acceleration_energies E{p}"));
        }
    }
}

#[test]
fn order_general_energy_needs_enough_derivatives() {
    let model = load("robots/fanuc_arm.urdf", &ModelConfig::default());
    let mut ws = hodyn::dynamics::EnergyWorkspace::<6>::new(&model);
    let d: [&[f64]; 3] = [&[0.1], &[0.2], &[0.3]];
    // q, q', q'' allow E0 and E1, not E2.
    assert!(acceleration_energies(&model, &mut ws, &d, 1).is_ok());
    let err = acceleration_energies(&model, &mut ws, &d, 2).unwrap_err();
    assert!(err.to_string().contains("order 2"), "{err}");
    // E4 from q … q''''' with a jet of 6 coefficients: J/2·|z⁽⁵⁾|² for a pure spin (q' only):
    // z⁽⁵⁾ = (i q')⁵ z0 → E4 = ½ J q'¹⁰.
    let w = 1.3;
    let d: [&[f64]; 6] = [&[0.4], &[w], &[0.0], &[0.0], &[0.0], &[0.0]];
    let e4 = acceleration_energies(&model, &mut ws, &d, 4).unwrap();
    assert_close(
        e4,
        0.5 * fanuc_inertia_about_axis() * w.powi(10),
        TOL,
        "E4 spin",
    );
}
