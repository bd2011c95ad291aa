//! Kinetic energy and acceleration energies of any order from jet kinematics
//! (acceleration-energies paper, eq. (81); docs/design.md#energies):
//! `E^(p) = ½ Σ_i [ M_i |c_i^(p+1)|² + tr(R_i^(p+1) · Ip_i · R_i^(p+1)ᵀ) ]`.

use super::error::DynamicsError;
use super::jet::{Jet, factorial};
use super::kinematics::{BodyPose, forward_kinematics};
use super::model::Model;

/// `E^(p)` of one body from its pose jet; needs `p + 1 < K` (callers check).
#[inline]
pub(crate) fn body_energy<const K: usize>(
    pose: &BodyPose<Jet<K>>,
    mass: f64,
    planar_inertia: &[[f64; 3]; 3],
    order: usize,
) -> f64 {
    let k = order + 1;
    let scale = factorial(k);
    let c = &pose.com;
    let (cx, cy, cz) = (c.x.coeffs[k], c.y.coeffs[k], c.z.coeffs[k]);
    let translational = mass * (cx * cx + cy * cy + cz * cz);
    // tr(X Ip Xᵀ) = Σ_rows r · Ip · rᵀ with X = R^(k) / k!.
    let mut rotational = 0.0;
    for row in &pose.rotation.m {
        let r = [row[0].coeffs[k], row[1].coeffs[k], row[2].coeffs[k]];
        for (a, ip_row) in planar_inertia.iter().enumerate() {
            rotational += r[a] * (ip_row[0] * r[0] + ip_row[1] * r[1] + ip_row[2] * r[2]);
        }
    }
    0.5 * scale * scale * (translational + rotational)
}

/// Workspace for [`acceleration_energies`] with jets of `K` coefficients (energies up to order `K − 2`).
#[derive(Clone, Debug)]
pub struct EnergyWorkspace<const K: usize> {
    q: Vec<Jet<K>>,
    poses: Vec<BodyPose<Jet<K>>>,
    per_body: Vec<f64>,
}

impl<const K: usize> EnergyWorkspace<K> {
    pub fn new(model: &Model) -> Self {
        Self {
            q: vec![Jet::from_coeffs([0.0; K]); model.nq()],
            poses: vec![BodyPose::identity(); model.bodies.len()],
            per_body: vec![0.0; model.bodies.len()],
        }
    }
    /// The per-body energies of the last call, in body order.
    pub fn per_body(&self) -> &[f64] {
        &self.per_body
    }
}

/// The acceleration energy of order `order` (0 = kinetic energy) for any order the jet and the
/// supplied derivatives allow: `derivatives[k]` is `q^(k)` for every joint, and
/// `order + 2 ≤ min(derivatives.len(), K)`. Returns the total; the per-body values are in
/// [`EnergyWorkspace::per_body`]. Allocates nothing.
pub fn acceleration_energies<const K: usize>(
    model: &Model,
    ws: &mut EnergyWorkspace<K>,
    derivatives: &[&[f64]],
    order: usize,
) -> Result<f64, DynamicsError> {
    let needed = order + 2;
    if needed > derivatives.len() || needed > K {
        return Err(DynamicsError::OrderTooHigh {
            order,
            needed,
            order_plus_one: order + 1,
            got: derivatives.len(),
            jet: K,
        });
    }
    if ws.poses.len() != model.bodies.len() || ws.q.len() != model.nq() {
        return Err(DynamicsError::WorkspaceMismatch {
            got: ws.poses.len(),
            expected: model.bodies.len(),
        });
    }
    const FIELDS: [&str; 8] = ["q", "qd", "qdd", "qddd", "qdddd", "q5", "q6", "q7"];
    for (k, d) in derivatives.iter().enumerate().take(needed) {
        let field = FIELDS.get(k).copied().unwrap_or("q^(k)");
        if d.len() != model.nq() {
            return Err(DynamicsError::Length {
                field,
                got: d.len(),
                expected: model.nq(),
            });
        }
        if let Some((index, &value)) = d.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(DynamicsError::NonFinite {
                field,
                index,
                value,
            });
        }
    }
    for (j, q) in ws.q.iter_mut().enumerate() {
        let mut inv_factorial = 1.0;
        for (k, c) in q.coeffs.iter_mut().enumerate() {
            if k > 0 {
                inv_factorial /= k as f64;
            }
            *c = if k < needed {
                derivatives[k][j] * inv_factorial
            } else {
                0.0
            };
        }
    }
    forward_kinematics(model, &ws.q, &mut ws.poses)?;
    let mut total = 0.0;
    for ((pose, body), e) in ws.poses.iter().zip(&model.bodies).zip(&mut ws.per_body) {
        *e = body_energy(pose, body.mass, &body.planar_inertia_about_com.m, order);
        total += *e;
    }
    Ok(total)
}
