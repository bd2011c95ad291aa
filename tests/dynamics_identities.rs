//! Exact identities on random states of the irregular 7-DOF fixture
//! (tests/fixtures/dynamics/arm7.urdf): Gibbs–Appell, power, the time derivatives of Q against
//! finite differences along the polynomial path, locking = fixing, mimic = dependent coordinate,
//! and the external wrench's power.
#![allow(clippy::unwrap_used, clippy::expect_used)]
#![allow(clippy::needless_range_loop)]

mod dynamics_support;

use dynamics_support::{Rng, assert_close, load, repo_path};
use hodyn::dynamics::{
    self, BodyPose, Data, ExternalWrench, Jet, JointDerivatives, Model, ModelConfig, Scalar,
    forward_kinematics,
};

const ARM: &str = "tests/fixtures/dynamics/arm7.urdf";
const STATES: usize = 200;

fn no_gravity() -> ModelConfig {
    ModelConfig {
        gravity: [0.0, 0.0, 0.0],
        ..ModelConfig::default()
    }
}

#[derive(Clone)]
struct State {
    d: [Vec<f64>; 5],
}

impl State {
    fn random(rng: &mut Rng, n: usize, scale: f64) -> Self {
        Self {
            d: [
                rng.vec(n, -2.5, 2.5),
                rng.vec(n, -2.0 * scale, 2.0 * scale),
                rng.vec(n, -4.0 * scale, 4.0 * scale),
                rng.vec(n, -8.0 * scale, 8.0 * scale),
                rng.vec(n, -16.0 * scale, 16.0 * scale),
            ],
        }
    }
    fn x(&self) -> JointDerivatives<'_> {
        JointDerivatives {
            q: &self.d[0],
            qd: &self.d[1],
            qdd: &self.d[2],
            qddd: &self.d[3],
            qdddd: &self.d[4],
        }
    }
    /// The state at time `h` along the degree-4 polynomial path through this state.
    fn shifted(&self, h: f64) -> Self {
        let mut d = self.d.clone();
        for (k, out) in d.iter_mut().enumerate() {
            for (j, v) in out.iter_mut().enumerate() {
                let mut term = 1.0;
                let mut sum = 0.0;
                for (m, deriv) in self.d.iter().enumerate().skip(k) {
                    if m > k {
                        term *= h / (m - k) as f64;
                    }
                    sum += deriv[j] * term;
                }
                *v = sum;
            }
        }
        Self { d }
    }
}

fn evaluate(model: &Model, data: &mut Data, s: &State) -> dynamics::Output {
    dynamics::evaluate(model, data, &s.x()).unwrap().clone()
}

#[test]
fn fixture_has_the_intended_structure() {
    let model = load(ARM, &ModelConfig::default());
    assert_eq!(
        model.joint_names(),
        ["j1", "j2", "j3", "j4", "j5", "j6", "j7"]
    );
    let names: Vec<&str> = model
        .bodies()
        .iter()
        .map(|b| b.link_name.as_str())
        .collect();
    assert_eq!(
        names,
        [
            "link1", "link2", "link3", "link4", "link5", "link6", "link7"
        ]
    );
    // link5_cover merged into link5, the tool into link7.
    assert!((model.bodies()[4].mass - (1.2 + 0.45)).abs() < 1e-15);
    assert!((model.bodies()[6].mass - (0.5 + 0.3)).abs() < 1e-15);
}

/// ∂E1/∂q'' = Q without gravity and load. E1 is exactly quadratic in q'' (q, q' fixed), so the
/// central difference is exact for any step: with h = 1 only rounding remains, about
/// ε·|E1|/h ≲ 1e-13 here; the tolerance 1e-11 (relative, absolute below 1) leaves a margin of 100.
#[test]
fn gibbs_appell_gradient_of_appell_function_is_the_effort() {
    let model = load(ARM, &no_gravity());
    let mut data = Data::new(&model);
    let mut rng = Rng::new(0xA99E11);
    let h = 1.0;
    for _ in 0..STATES {
        let s = State::random(&mut rng, 7, 1.0);
        let q = evaluate(&model, &mut data, &s).effort;
        for j in 0..7 {
            let mut plus = s.clone();
            plus.d[2][j] += h;
            let mut minus = s.clone();
            minus.d[2][j] -= h;
            let e_plus = evaluate(&model, &mut data, &plus).energy[1];
            let e_minus = evaluate(&model, &mut data, &minus).energy[1];
            assert_close(
                (e_plus - e_minus) / (2.0 * h),
                q[j],
                1e-11,
                &format!("dE1/dq''{j}"),
            );
        }
    }
}

/// `E0(t)` as a jet from the jet kinematics; its first coefficient is `dE0/dt` exactly.
fn kinetic_energy_rate(model: &Model, s: &State) -> f64 {
    let path: Vec<Jet<5>> = (0..model.nq())
        .map(|j| Jet::from_derivatives(&[s.d[0][j], s.d[1][j], s.d[2][j], s.d[3][j], s.d[4][j]]))
        .collect();
    let mut poses = vec![BodyPose::<Jet<5>>::identity(); model.bodies().len()];
    forward_kinematics(model, &path, &mut poses).unwrap();
    let mut e0 = Jet::<5>::zero();
    for (pose, body) in poses.iter().zip(model.bodies()) {
        let cd = [
            pose.com.x.differentiate(),
            pose.com.y.differentiate(),
            pose.com.z.differentiate(),
        ];
        e0 += (cd[0] * cd[0] + cd[1] * cd[1] + cd[2] * cd[2]) * (0.5 * body.mass);
        let ip = &body.planar_inertia_about_com.m;
        for row in &pose.rotation.m {
            let r = [
                row[0].differentiate(),
                row[1].differentiate(),
                row[2].differentiate(),
            ];
            for a in 0..3 {
                e0 += r[a] * (r[0] * ip[a][0] + r[1] * ip[a][1] + r[2] * ip[a][2]) * 0.5;
            }
        }
    }
    e0.coeffs[1]
}

/// d/dt E0 = q'ᵀ Q without gravity (and without load).
#[test]
fn power_identity_without_gravity() {
    let model = load(ARM, &no_gravity());
    let mut data = Data::new(&model);
    let mut rng = Rng::new(0x90E7);
    for _ in 0..STATES {
        let s = State::random(&mut rng, 7, 1.0);
        let q = evaluate(&model, &mut data, &s).effort;
        let power: f64 = q.iter().zip(&s.d[1]).map(|(a, b)| a * b).sum();
        let scale: f64 = q.iter().zip(&s.d[1]).map(|(a, b)| (a * b).abs()).sum();
        let rate = kinetic_energy_rate(&model, &s);
        // Both sides are sums of terms of size `scale`; rounding ≲ 1e-14·scale.
        assert_close(rate, power, 1e-12 * scale.max(1.0), "dE0/dt vs q'ᵀQ");
    }
}

/// Q' and Q'' against Richardson-extrapolated central differences of Q and Q' along the
/// polynomial path q(t) through the state. After extrapolation the truncation error is O(h⁴)
/// (measured on these states: worst 4.5e-6 relative at h = 1e-2, 2.8e-7 at 5e-3 — the factor 16
/// per halving — so ≈ 7e-9 at h = 2e-3); rounding ≈ ε·|Q|/h ≈ 1e-11. Tolerance 1e-7 relative,
/// the bound for Richardson-extrapolated Q'' (docs/validation.md).
#[test]
fn effort_derivatives_match_finite_differences_along_the_path() {
    let model = load(ARM, &ModelConfig::default());
    let mut data = Data::new(&model);
    let mut rng = Rng::new(0xD1FF);
    let h = 2e-3;
    for _ in 0..STATES {
        let s = State::random(&mut rng, 7, 0.5);
        let out = evaluate(&model, &mut data, &s);
        let central = |data: &mut Data, step: f64, field: fn(&dynamics::Output) -> Vec<f64>| {
            let p = field(&evaluate(&model, data, &s.shifted(step)));
            let m = field(&evaluate(&model, data, &s.shifted(-step)));
            p.iter()
                .zip(&m)
                .map(|(a, b)| (a - b) / (2.0 * step))
                .collect::<Vec<f64>>()
        };
        for (which, field, want) in [
            (
                "Q'",
                (|o: &dynamics::Output| o.effort.clone()) as fn(&dynamics::Output) -> Vec<f64>,
                &out.effort_first_derivative,
            ),
            (
                "Q''",
                |o: &dynamics::Output| o.effort_first_derivative.clone(),
                &out.effort_second_derivative,
            ),
        ] {
            let d_h = central(&mut data, h, field);
            let d_h2 = central(&mut data, h / 2.0, field);
            for j in 0..7 {
                let richardson = (4.0 * d_h2[j] - d_h[j]) / 3.0;
                assert_close(richardson, want[j], 1e-7, &format!("{which}[{j}]"));
            }
        }
    }
}

/// Locking a joint at v (it becomes fixed and merges) equals the full model held at q = v with
/// all its derivatives zero: the efforts of the other joints and all energies.
#[test]
fn locked_joint_equals_joint_held_still() {
    let full = load(ARM, &ModelConfig::default());
    for (locked, value) in [("j5", 0.7), ("j4", 0.05), ("j2", -0.4)] {
        let reduced = load(
            ARM,
            &ModelConfig {
                locked: vec![(locked.to_owned(), value)],
                ..ModelConfig::default()
            },
        );
        assert_eq!(reduced.nq(), 6);
        let k = full.joint_names().iter().position(|n| n == locked).unwrap();
        let mut data_full = Data::new(&full);
        let mut data_reduced = Data::new(&reduced);
        let mut rng = Rng::new(0x10C4);
        for _ in 0..STATES {
            let s = State::random(&mut rng, 6, 1.0);
            let mut f = State { d: s.d.clone() };
            for (order, d) in f.d.iter_mut().enumerate() {
                d.insert(k, if order == 0 { value } else { 0.0 });
            }
            let a = evaluate(&full, &mut data_full, &f);
            let b = evaluate(&reduced, &mut data_reduced, &s);
            let mut full_others: Vec<usize> = (0..7).collect();
            full_others.remove(k);
            for (i, &j) in full_others.iter().enumerate() {
                assert_close(
                    b.effort[i],
                    a.effort[j],
                    1e-12,
                    &format!("{locked} locked: Q[{j}]"),
                );
                assert_close(
                    b.effort_first_derivative[i],
                    a.effort_first_derivative[j],
                    1e-12,
                    "Q'",
                );
                assert_close(
                    b.effort_second_derivative[i],
                    a.effort_second_derivative[j],
                    1e-12,
                    "Q''",
                );
            }
            for p in 0..4 {
                assert_close(
                    b.energy[p],
                    a.energy[p],
                    1e-12,
                    &format!("{locked} locked: E{p}"),
                );
            }
        }
    }
}

/// A `<mimic>` joint is a dependent coordinate: its effort folds into the source's with the
/// multiplier, and everything equals the independent model moved consistently.
#[test]
fn mimic_joint_is_a_dependent_coordinate() {
    let text = std::fs::read_to_string(repo_path(ARM)).unwrap();
    let (mult, offset) = (-1.5, 0.2);
    let mimic_text = text.replace(
        "<parent link=\"link5_cover\"/><child link=\"link6\"/>",
        &format!(
            "<parent link=\"link5_cover\"/><child link=\"link6\"/><mimic joint=\"j5\" multiplier=\"{mult}\" offset=\"{offset}\"/>"
        ),
    );
    assert_ne!(text, mimic_text);
    let free = Model::from_urdf_str(&text, &ModelConfig::default()).unwrap();
    let mimic = Model::from_urdf_str(&mimic_text, &ModelConfig::default()).unwrap();
    assert_eq!(mimic.joint_names(), ["j1", "j2", "j3", "j4", "j5", "j7"]);
    let mut data_free = Data::new(&free);
    let mut data_mimic = Data::new(&mimic);
    let mut rng = Rng::new(0x313C);
    for _ in 0..STATES {
        let s = State::random(&mut rng, 6, 1.0);
        let mut f = State { d: s.d.clone() };
        for (order, d) in f.d.iter_mut().enumerate() {
            let v = mult * d[4] + if order == 0 { offset } else { 0.0 };
            d.insert(5, v);
        }
        let a = evaluate(&free, &mut data_free, &f);
        let b = evaluate(&mimic, &mut data_mimic, &s);
        for (i, j) in [(0, 0), (1, 1), (2, 2), (3, 3), (5, 6)] {
            assert_close(b.effort[i], a.effort[j], 1e-12, &format!("Q[{j}]"));
        }
        assert_close(
            b.effort[4],
            a.effort[4] + mult * a.effort[5],
            1e-12,
            "Q[j5] + m·Q[j6]",
        );
        assert_close(
            b.effort_second_derivative[4],
            a.effort_second_derivative[4] + mult * a.effort_second_derivative[5],
            1e-12,
            "Q''[j5] + m·Q''[j6]",
        );
        for p in 0..4 {
            assert_close(b.energy[p], a.energy[p], 1e-12, &format!("E{p}"));
        }
    }
}

/// An external wrench (world-constant force at a link point, plus a torque) enters as −Jᵀ F:
/// the external part of Q (loaded minus unloaded) has the power q'ᵀ(−Jᵀ F) = −(F·v_point + T·ω),
/// with v_point and ω from the jet kinematics of the loaded link.
#[test]
fn external_wrench_enters_as_minus_jacobian_transpose() {
    let force = [3.0, -7.0, 11.0];
    let torque = [0.4, 0.9, -0.6];
    let config = ModelConfig {
        external_wrench: Some(ExternalWrench {
            link: "tool".into(),
            force,
            torque,
        }),
        ..no_gravity()
    };
    let model = load(ARM, &config);
    let bare = load(ARM, &no_gravity());
    let w = model.external_wrench().expect("on a moving body");
    assert_eq!(model.bodies()[w.body].link_name, "link7");
    let point = w.point_in_body;
    let mut data = Data::new(&model);
    let mut data_bare = Data::new(&bare);
    let mut rng = Rng::new(0x3E7C);
    for _ in 0..STATES {
        let s = State::random(&mut rng, 7, 1.0);
        let loaded = evaluate(&model, &mut data, &s);
        let free = evaluate(&bare, &mut data_bare, &s);
        // The external part −Jᵀ F from the difference; its power is −(F·v + T·ω).
        let ext_power: f64 = loaded
            .effort
            .iter()
            .zip(&free.effort)
            .zip(&s.d[1])
            .map(|((a, b), v)| (a - b) * v)
            .sum();
        let path: Vec<Jet<3>> = (0..7)
            .map(|j| Jet::from_derivatives(&[s.d[0][j], s.d[1][j], s.d[2][j]]))
            .collect();
        let mut poses = vec![BodyPose::<Jet<3>>::identity(); model.bodies().len()];
        forward_kinematics(&model, &path, &mut poses).unwrap();
        let pose = &poses[w.body];
        let p = pose.origin + pose.rotation.mul_const_vec(&point);
        let v = [p.x.coeffs[1], p.y.coeffs[1], p.z.coeffs[1]];
        // [ω]× = Ṙ Rᵀ.
        let r = |i: usize, j: usize| pose.rotation.m[i][j].coeffs[0];
        let rd = |i: usize, j: usize| pose.rotation.m[i][j].coeffs[1];
        let omega_skew = |i: usize, j: usize| (0..3).map(|k| rd(i, k) * r(j, k)).sum::<f64>();
        let omega = [omega_skew(2, 1), omega_skew(0, 2), omega_skew(1, 0)];
        let wrench_power: f64 = (0..3).map(|i| force[i] * v[i] + torque[i] * omega[i]).sum();
        let scale: f64 = (0..3)
            .map(|i| (force[i] * v[i]).abs() + (torque[i] * omega[i]).abs())
            .sum();
        assert_close(
            ext_power,
            -wrench_power,
            1e-12 * scale.max(1.0),
            "external power",
        );
    }
}

/// The jet RNEA's value part equals the f64 RNEA (same operations on the order-0 coefficient).
#[test]
fn jet_rnea_value_equals_f64_rnea() {
    for config in [ModelConfig::default(), no_gravity()] {
        let model = load(ARM, &config);
        let mut data = Data::new(&model);
        let mut rng = Rng::new(0x0F64);
        let mut ws1 = hodyn::dynamics::RneaWorkspace::<Jet<1>>::new(&model);
        for _ in 0..STATES {
            let s = State::random(&mut rng, 7, 1.0);
            let out = evaluate(&model, &mut data, &s);
            let plain = dynamics::rnea(&model, &mut data, &s.d[0], &s.d[1], &s.d[2])
                .unwrap()
                .to_vec();
            let j = |v: &Vec<f64>| v.iter().map(|&x| Jet::<1>::constant(x)).collect::<Vec<_>>();
            let order0 =
                hodyn::dynamics::rnea_in(&model, &mut ws1, &j(&s.d[0]), &j(&s.d[1]), &j(&s.d[2]))
                    .unwrap()
                    .iter()
                    .map(|x| x.coeffs[0])
                    .collect::<Vec<_>>();
            for i in 0..7 {
                assert_eq!(order0[i].to_bits(), plain[i].to_bits(), "Jet<1> RNEA [{i}]");
                assert_close(out.effort[i], plain[i], 1e-14, "Jet<3> value part");
            }
        }
    }
}

#[test]
fn wrong_sizes_are_errors_not_panics() {
    let model = load(ARM, &ModelConfig::default());
    let other = load("robots/two_tr.urdf", &ModelConfig::default());
    let mut data = Data::new(&model);
    let six = [0.0; 6];
    let seven = [0.0; 7];
    let err = dynamics::rnea(&model, &mut data, &seven, &six, &seven).unwrap_err();
    assert_eq!(err.to_string(), "qd has 6 values, the model has 7 joints");
    let mut ws = hodyn::dynamics::RneaWorkspace::<Jet<3>>::new(&other);
    let z = [Jet::<3>::zero(); 7];
    assert!(hodyn::dynamics::rnea_in(&model, &mut ws, &z, &z, &z).is_err());
    let mut poses = vec![BodyPose::<f64>::identity(); 3];
    assert!(
        dynamics::effort_parts(
            &model,
            &mut Data::new(&other),
            &JointDerivatives {
                q: &seven,
                qd: &seven,
                qdd: &seven,
                qddd: &seven,
                qdddd: &seven
            }
        )
        .is_err()
    );
    assert!(forward_kinematics(&model, &seven, &mut poses).is_err());
    let mut other_data = Data::new(&other);
    let x = JointDerivatives {
        q: &seven,
        qd: &seven,
        qdd: &seven,
        qddd: &seven,
        qdddd: &seven,
    };
    assert!(dynamics::evaluate(&model, &mut other_data, &x).is_err());
    let nan = [0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0];
    let err =
        dynamics::evaluate(&model, &mut data, &JointDerivatives { qddd: &nan, ..x }).unwrap_err();
    assert!(err.to_string().contains("qddd[2]"), "{err}");
}

/// Q = inertial + gravity + external, each part with its own derivatives; the inertial part is
/// the effort without gravity and load, the gravity part is RNEA(q, 0, 0) with gravity.
#[test]
fn effort_parts_sum_to_the_effort() {
    let loaded = ModelConfig {
        external_wrench: Some(ExternalWrench {
            link: "link5_cover".into(),
            force: [-4.0, 2.0, 9.0],
            torque: [0.3, -0.2, 0.5],
        }),
        ..ModelConfig::default()
    };
    let model = load(ARM, &loaded);
    let bare = load(ARM, &no_gravity());
    let gravity_only = load(ARM, &ModelConfig::default());
    let mut data = Data::new(&model);
    let mut data_bare = Data::new(&bare);
    let mut data_g = Data::new(&gravity_only);
    let mut rng = Rng::new(0x9A27);
    for _ in 0..STATES {
        let s = State::random(&mut rng, 7, 1.0);
        let total = evaluate(&model, &mut data, &s);
        let parts = dynamics::effort_parts(&model, &mut data, &s.x())
            .unwrap()
            .clone();
        let inertial = evaluate(&bare, &mut data_bare, &s);
        let zero = [0.0; 7];
        let g = dynamics::rnea(&gravity_only, &mut data_g, &s.d[0], &zero, &zero)
            .unwrap()
            .to_vec();
        for j in 0..7 {
            let series = [
                (
                    &total.effort,
                    &parts.inertial.effort,
                    &parts.gravity.effort,
                    &parts.external.effort,
                ),
                (
                    &total.effort_first_derivative,
                    &parts.inertial.first_derivative,
                    &parts.gravity.first_derivative,
                    &parts.external.first_derivative,
                ),
                (
                    &total.effort_second_derivative,
                    &parts.inertial.second_derivative,
                    &parts.gravity.second_derivative,
                    &parts.external.second_derivative,
                ),
            ];
            for (k, (t, i, gr, e)) in series.into_iter().enumerate() {
                let scale = i[j].abs() + gr[j].abs() + e[j].abs();
                assert_close(
                    i[j] + gr[j] + e[j],
                    t[j],
                    1e-12 * scale.max(1.0),
                    &format!("sum of parts, order {k}, joint {j}"),
                );
            }
            assert_close(
                parts.inertial.effort[j],
                inertial.effort[j],
                1e-12,
                "inertial Q",
            );
            assert_close(
                parts.inertial.second_derivative[j],
                inertial.effort_second_derivative[j],
                1e-12,
                "inertial Q''",
            );
            assert_close(parts.gravity.effort[j], g[j], 1e-12, "gravity Q");
        }
    }
}
