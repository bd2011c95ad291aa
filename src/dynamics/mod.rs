//! Rigid-body dynamics on jets: URDF model, kinematics, RNEA, acceleration energies
//! (docs/design.md#dynamics-on-jets).
//!
//! [`Model`] (what the robot is, immutable, from a URDF) is separate from [`Data`] (the
//! preallocated workspace of one evaluation), as in Pinocchio. The algorithms are written once,
//! generic over [`Scalar`] (`f64` or a Taylor [`Jet`]):
//!
//! - [`evaluate`]: from `q, q', q'', q''', q''''` at one instant, the efforts `Q, Q', Q''` (RNEA on
//!   order-2 jets of `q(t), q'(t), q''(t)`) and the energies `E^(0..=3)`, total and per body
//!   (forward kinematics on order-4 jets of `q(t)`). Allocates nothing.
//! - [`rnea()`]: plain `f64` inverse dynamics.
//! - [`effort_parts`]: `Q, Q', Q''` split into inertial, gravity and external parts.
//! - [`acceleration_energies`]: `E^(p)` for any order `p` the jet size and the supplied
//!   derivatives allow.

pub mod energy;
pub mod error;
pub mod jet;
pub mod kinematics;
pub mod model;
pub mod rnea;
pub mod spatial;

pub use energy::{EnergyWorkspace, acceleration_energies};
pub use error::{DynamicsError, ModelError};
pub use jet::{Jet, Scalar};
pub use kinematics::{BodyPose, forward_kinematics};
pub use model::{Body, ExternalWrench, JointKind, Model, ModelConfig};
pub use rnea::{RneaWorkspace, Terms, rnea_in, rnea_terms_in};

/// Joint path derivatives at one instant, each with one entry per coordinate (model order).
#[derive(Clone, Copy, Debug)]
pub struct JointDerivatives<'a> {
    pub q: &'a [f64],
    pub qd: &'a [f64],
    pub qdd: &'a [f64],
    pub qddd: &'a [f64],
    pub qdddd: &'a [f64],
}

/// Results of [`evaluate`], owned by [`Data`].
#[derive(Clone, Debug, PartialEq)]
pub struct Output {
    /// `Q` per coordinate (N·m or N).
    pub effort: Vec<f64>,
    /// `Q'` per coordinate.
    pub effort_first_derivative: Vec<f64>,
    /// `Q''` per coordinate.
    pub effort_second_derivative: Vec<f64>,
    /// `[E0, E1, E2, E3]`: kinetic energy (J) and acceleration energies (J/s², J/s⁴, J/s⁶).
    pub energy: [f64; 4],
    /// The same per body, in [`Model::bodies`] order.
    pub energy_per_body: Vec<[f64; 4]>,
}

/// `Q, Q', Q''` of one part of the effort, per coordinate.
#[derive(Clone, Debug, PartialEq)]
pub struct EffortSeries {
    pub effort: Vec<f64>,
    pub first_derivative: Vec<f64>,
    pub second_derivative: Vec<f64>,
}

impl EffortSeries {
    fn zeros(n: usize) -> Self {
        Self {
            effort: vec![0.0; n],
            first_derivative: vec![0.0; n],
            second_derivative: vec![0.0; n],
        }
    }
    fn fill(&mut self, jets: &[Jet<RNEA_COEFFS>]) {
        for (j, e) in jets.iter().enumerate() {
            self.effort[j] = e.coeffs[0];
            self.first_derivative[j] = e.coeffs[1];
            self.second_derivative[j] = 2.0 * e.coeffs[2];
        }
    }
}

/// The effort split as `Q = inertial + gravity + external`: inertial `M q'' + C q'`, gravity
/// `g(q)`, external `−Jᵀ F_ext`, each with its first two time derivatives. From [`effort_parts`].
#[derive(Clone, Debug, PartialEq)]
pub struct EffortParts {
    pub inertial: EffortSeries,
    pub gravity: EffortSeries,
    pub external: EffortSeries,
}

/// Number of Taylor coefficients of the kinematics jets in [`evaluate`]: order 4 → `E^(0..=3)`.
const KINEMATICS_COEFFS: usize = 5;
/// Number of Taylor coefficients of the RNEA jets in [`evaluate`]: order 2 → `Q, Q', Q''`.
const RNEA_COEFFS: usize = 3;

/// The preallocated workspace of a model: `Data::new(&model)` once, then evaluate at will.
#[derive(Clone, Debug)]
pub struct Data {
    rnea_f64: RneaWorkspace<f64>,
    rnea_jet: RneaWorkspace<Jet<RNEA_COEFFS>>,
    q_jet: Vec<Jet<RNEA_COEFFS>>,
    v_jet: Vec<Jet<RNEA_COEFFS>>,
    a_jet: Vec<Jet<RNEA_COEFFS>>,
    path_jet: Vec<Jet<KINEMATICS_COEFFS>>,
    poses: Vec<BodyPose<Jet<KINEMATICS_COEFFS>>>,
    zero_jet: Vec<Jet<RNEA_COEFFS>>,
    output: Output,
    parts: EffortParts,
}

impl Data {
    pub fn new(model: &Model) -> Self {
        let n = model.nq();
        let bodies = model.bodies.len();
        let zero3 = Jet::from_coeffs([0.0; RNEA_COEFFS]);
        Self {
            rnea_f64: RneaWorkspace::new(model),
            rnea_jet: RneaWorkspace::new(model),
            q_jet: vec![zero3; n],
            v_jet: vec![zero3; n],
            a_jet: vec![zero3; n],
            path_jet: vec![Jet::from_coeffs([0.0; KINEMATICS_COEFFS]); n],
            poses: vec![BodyPose::identity(); bodies],
            zero_jet: vec![zero3; n],
            parts: EffortParts {
                inertial: EffortSeries::zeros(n),
                gravity: EffortSeries::zeros(n),
                external: EffortSeries::zeros(n),
            },
            output: Output {
                effort: vec![0.0; n],
                effort_first_derivative: vec![0.0; n],
                effort_second_derivative: vec![0.0; n],
                energy: [0.0; 4],
                energy_per_body: vec![[0.0; 4]; bodies],
            },
        }
    }

    /// The output of the last [`evaluate`].
    pub fn output(&self) -> &Output {
        &self.output
    }

    fn check(&self, model: &Model) -> Result<(), DynamicsError> {
        if self.rnea_f64.fits(model) && self.poses.len() == model.bodies.len() {
            Ok(())
        } else {
            Err(DynamicsError::WorkspaceMismatch {
                got: self.poses.len(),
                expected: model.bodies.len(),
            })
        }
    }
}

/// Checks the five arrays (length, finiteness).
fn check_derivatives(x: &JointDerivatives, nq: usize) -> Result<(), DynamicsError> {
    check_input("q", x.q, nq)?;
    check_input("qd", x.qd, nq)?;
    check_input("qdd", x.qdd, nq)?;
    check_input("qddd", x.qddd, nq)?;
    check_input("qdddd", x.qdddd, nq)
}

/// The Taylor jets of `q(t)` (order 4) and of `q, q', q''` (order 2) from the derivatives.
fn fill_jets(data: &mut Data, x: &JointDerivatives) {
    for j in 0..x.q.len() {
        let (q, qd, qdd, qddd, qdddd) = (x.q[j], x.qd[j], x.qdd[j], x.qddd[j], x.qdddd[j]);
        data.q_jet[j] = Jet::from_coeffs([q, qd, 0.5 * qdd]);
        data.v_jet[j] = Jet::from_coeffs([qd, qdd, 0.5 * qddd]);
        data.a_jet[j] = Jet::from_coeffs([qdd, qddd, 0.5 * qdddd]);
        data.path_jet[j] = Jet::from_coeffs([q, qd, 0.5 * qdd, qddd / 6.0, qdddd / 24.0]);
    }
}

fn check_input(field: &'static str, values: &[f64], nq: usize) -> Result<(), DynamicsError> {
    if values.len() != nq {
        return Err(DynamicsError::Length {
            field,
            got: values.len(),
            expected: nq,
        });
    }
    match values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        Some((index, &value)) => Err(DynamicsError::NonFinite {
            field,
            index,
            value,
        }),
        None => Ok(()),
    }
}

/// `f64` inverse dynamics `Q = M(q) q'' + C(q, q') q' + g(q) − Jᵀ F_ext`. Allocates nothing.
pub fn rnea<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
) -> Result<&'d [f64], DynamicsError> {
    data.check(model)?;
    let nq = model.nq();
    check_input("q", q, nq)?;
    check_input("qd", v, nq)?;
    check_input("qdd", a, nq)?;
    rnea_in(model, &mut data.rnea_f64, q, v, a)
}

/// Efforts `Q, Q', Q''` and energies `E^(0..=3)` (total and per body) at one instant.
/// Allocates nothing.
pub fn evaluate<'d>(
    model: &Model,
    data: &'d mut Data,
    x: &JointDerivatives,
) -> Result<&'d Output, DynamicsError> {
    data.check(model)?;
    check_derivatives(x, model.nq())?;
    fill_jets(data, x);
    let effort = rnea_in(
        model,
        &mut data.rnea_jet,
        &data.q_jet,
        &data.v_jet,
        &data.a_jet,
    )?;
    let out = &mut data.output;
    for (j, e) in effort.iter().enumerate() {
        out.effort[j] = e.coeffs[0];
        out.effort_first_derivative[j] = e.coeffs[1];
        out.effort_second_derivative[j] = 2.0 * e.coeffs[2];
    }
    forward_kinematics(model, &data.path_jet, &mut data.poses)?;
    out.energy = [0.0; 4];
    for ((pose, body), per_body) in data
        .poses
        .iter()
        .zip(&model.bodies)
        .zip(&mut out.energy_per_body)
    {
        for (order, e) in per_body.iter_mut().enumerate() {
            *e = energy::body_energy(pose, body.mass, &body.planar_inertia_about_com.m, order);
            out.energy[order] += *e;
        }
    }
    Ok(&data.output)
}

/// The effort split into its inertial, gravity and external parts, each with `Q'` and `Q''`
/// (three RNEA passes on jets; [`evaluate`] does one for the total). Allocates nothing.
pub fn effort_parts<'d>(
    model: &Model,
    data: &'d mut Data,
    x: &JointDerivatives,
) -> Result<&'d EffortParts, DynamicsError> {
    data.check(model)?;
    check_derivatives(x, model.nq())?;
    fill_jets(data, x);
    let inertial_only = Terms {
        gravity: false,
        external: false,
    };
    let jets = rnea_terms_in(
        model,
        &mut data.rnea_jet,
        &data.q_jet,
        &data.v_jet,
        &data.a_jet,
        inertial_only,
    )?;
    data.parts.inertial.fill(jets);
    // With q' = q'' = 0 only the chosen field term is left (the path q(t) still moves).
    let gravity_only = Terms {
        gravity: true,
        external: false,
    };
    let jets = rnea_terms_in(
        model,
        &mut data.rnea_jet,
        &data.q_jet,
        &data.zero_jet,
        &data.zero_jet,
        gravity_only,
    )?;
    data.parts.gravity.fill(jets);
    let external_only = Terms {
        gravity: false,
        external: true,
    };
    let jets = rnea_terms_in(
        model,
        &mut data.rnea_jet,
        &data.q_jet,
        &data.zero_jet,
        &data.zero_jet,
        external_only,
    )?;
    data.parts.external.fill(jets);
    Ok(&data.parts)
}
