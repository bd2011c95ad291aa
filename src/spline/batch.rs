//! Batch fit: the C4 quintic through the acceleration samples of several joints that share
//! their knots, in O(n) (tridiagonal sweep, then running sums for q' and q).

use super::boundary::{EndCondition, min_intervals};
use super::cubic::{AccelerationSpline, CubicConfig, InterpolatingSpline};
use super::error::SplineError;
use super::segment::{
    Basis, Derivatives, LocalCoefficients, Segment, evaluate_local, local_coefficients,
    position_velocity, to_global,
};

/// Settings of a batch fit. [`BatchConfig::new`] gives the defaults: rest start (jerk 0),
/// not-a-knot end (no assumption about how the data ends), q = q' = 0 at t_0.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchConfig {
    /// Condition at t_0.
    pub start: EndCondition,
    /// Condition at t_n.
    pub end: EndCondition,
    /// q(t_0) per joint.
    pub initial_position: Vec<f64>,
    /// q'(t_0) per joint; ignored for joints when `end_position` is given.
    pub initial_velocity: Vec<f64>,
    /// q(t_n) per joint: when given, q'(t_0) is solved for instead of taken from
    /// `initial_velocity`.
    pub end_position: Option<Vec<f64>>,
}

impl BatchConfig {
    /// Defaults for `joints` joints (see the type docs).
    pub fn new(joints: usize) -> Self {
        Self {
            start: EndCondition::Jerk(0.0),
            end: EndCondition::NotAKnot,
            initial_position: vec![0.0; joints],
            initial_velocity: vec![0.0; joints],
            end_position: None,
        }
    }
}

/// A fitted C4 quintic spline for several joints over shared knots t_0 < … < t_n (seconds).
///
/// Segment `i` (0-based) covers [t_i, t_(i+1)]. Evaluation is defined on [t_0, t_n] only:
/// times outside are an error ([`SplineError::OutOfRange`]), never extrapolated. At an
/// interior knot the segment starting there is used (derivatives 0..4 are continuous, the
/// crackle q''''' is right-continuous); at t_n the last segment.
#[derive(Debug, Clone, PartialEq)]
pub struct QuinticSpline {
    knots: Vec<f64>,
    joints: usize,
    /// Local coefficients, joint-major: `joint · segments + segment`.
    coefficients: Vec<LocalCoefficients>,
}

/// Checks that knot times are finite and strictly increasing.
pub fn validate_knots(knots: &[f64]) -> Result<(), SplineError> {
    for (index, &value) in knots.iter().enumerate() {
        if !value.is_finite() {
            return Err(SplineError::NonFiniteKnot { index, value });
        }
        if index > 0 && value <= knots[index - 1] {
            return Err(SplineError::NonIncreasingKnot {
                index,
                previous: knots[index - 1],
                value,
            });
        }
    }
    Ok(())
}

fn check_lengths<T: AsRef<[f64]>>(
    what: &'static str,
    per_joint: &[T],
    joints: usize,
    knots: usize,
) -> Result<(), SplineError> {
    if per_joint.len() != joints {
        return Err(SplineError::LengthMismatch {
            what,
            expected: joints,
            found: per_joint.len(),
        });
    }
    for values in per_joint {
        if values.as_ref().len() != knots {
            return Err(SplineError::LengthMismatch {
                what,
                expected: knots,
                found: values.as_ref().len(),
            });
        }
    }
    Ok(())
}

fn check_vector(what: &'static str, values: &[f64], joints: usize) -> Result<(), SplineError> {
    if values.len() != joints {
        return Err(SplineError::LengthMismatch {
            what,
            expected: joints,
            found: values.len(),
        });
    }
    if let Some(&value) = values.iter().find(|v| !v.is_finite()) {
        return Err(SplineError::NonFiniteParameter { what, value });
    }
    Ok(())
}

impl QuinticSpline {
    /// Fits the exact interpolant: q''(t_i) = `accelerations[joint][i]` for every knot.
    /// `accelerations` holds one slice per joint, each as long as `knots`.
    pub fn fit<T: AsRef<[f64]>>(
        knots: &[f64],
        accelerations: &[T],
        config: &BatchConfig,
    ) -> Result<Self, SplineError> {
        let joints = accelerations.len();
        if joints == 0 {
            return Err(SplineError::NoJoints);
        }
        validate_knots(knots)?;
        check_lengths("accelerations", accelerations, joints, knots.len())?;
        for (joint, values) in accelerations.iter().enumerate() {
            if let Some((index, &value)) = values
                .as_ref()
                .iter()
                .enumerate()
                .find(|(_, v)| !v.is_finite())
            {
                return Err(SplineError::NonFiniteSample {
                    joint,
                    index,
                    value,
                });
            }
        }
        let needed = min_intervals(config.start, config.end) + 1;
        if knots.len() < needed {
            return Err(SplineError::TooFewKnots {
                knots: knots.len(),
                needed,
                start: config.start,
                end: config.end,
            });
        }
        // The same incremental sweep as the streaming fit, run once over all knots with
        // nothing settling early, so batch and streaming share their arithmetic.
        let mut solver = InterpolatingSpline::new(
            joints,
            knots.len(),
            CubicConfig {
                start: config.start,
                leading_edge: config.end,
                settle_tolerance: 0.0,
                max_unsettled: knots.len().max(2) + 1,
            },
        )?;
        let mut row = vec![0.0; joints];
        for (i, &t) in knots.iter().enumerate() {
            for (j, values) in accelerations.iter().enumerate() {
                row[j] = values.as_ref()[i];
            }
            let spacing = if i == 0 { 0.0 } else { t - knots[i - 1] };
            solver.push(spacing, &row)?;
        }
        solver.solve()?;
        let snaps: Vec<Vec<f64>> = (0..joints)
            .map(|j| (0..knots.len()).map(|k| solver.snap(k, j)).collect())
            .collect();
        Self::from_acceleration_spline(
            knots,
            accelerations,
            &snaps,
            &config.initial_position,
            &config.initial_velocity,
            config.end_position.as_deref(),
        )
    }

    /// The quintic of a batch smoothing fit: its knot values and snaps integrated from
    /// (q0, q'0), or solving q'0 from `end_position`.
    pub fn from_smoothed(
        smoothed: &super::smoothing::SmoothedSpline,
        initial_position: &[f64],
        initial_velocity: &[f64],
        end_position: Option<&[f64]>,
    ) -> Result<Self, SplineError> {
        let values: Vec<&[f64]> = smoothed
            .joints
            .iter()
            .map(|j| j.solution.values.as_slice())
            .collect();
        let snaps: Vec<&[f64]> = smoothed
            .joints
            .iter()
            .map(|j| j.solution.second_derivatives.as_slice())
            .collect();
        Self::from_acceleration_spline(
            &smoothed.knots_s,
            &values,
            &snaps,
            initial_position,
            initial_velocity,
            end_position,
        )
    }

    /// The quintic whose second derivative is the given cubic spline of the accelerations:
    /// knot values `values[joint][i]` = q''(t_i) and knot snaps `snaps[joint][i]` = q''''(t_i)
    /// (e.g. a smoothing spline's fitted values and second derivatives). q and q' start from
    /// `initial_position`, `initial_velocity`; with `end_position`, q(t_n) is met by solving
    /// for q'(t_0) instead (q(t_n) is affine in q'(t_0) with slope t_n − t_0).
    pub fn from_acceleration_spline<T: AsRef<[f64]>, U: AsRef<[f64]>>(
        knots: &[f64],
        values: &[T],
        snaps: &[U],
        initial_position: &[f64],
        initial_velocity: &[f64],
        end_position: Option<&[f64]>,
    ) -> Result<Self, SplineError> {
        let joints = values.len();
        if joints == 0 {
            return Err(SplineError::NoJoints);
        }
        validate_knots(knots)?;
        if knots.len() < 2 {
            return Err(SplineError::LengthMismatch {
                what: "knots (at least 2)",
                expected: 2,
                found: knots.len(),
            });
        }
        check_lengths("knot values", values, joints, knots.len())?;
        check_lengths("knot snaps", snaps, joints, knots.len())?;
        check_vector("initial position", initial_position, joints)?;
        check_vector("initial velocity", initial_velocity, joints)?;
        if let Some(end) = end_position {
            check_vector("end position", end, joints)?;
        }
        let segments = knots.len() - 1;
        let duration = knots[segments] - knots[0];
        let mut coefficients = vec![[0.0; 6]; joints * segments];
        for j in 0..joints {
            let (a, m) = (values[j].as_ref(), snaps[j].as_ref());
            let out = &mut coefficients[j * segments..(j + 1) * segments];
            let velocity = match end_position {
                None => initial_velocity[j],
                Some(end) => {
                    // q(t_n) = q0 + v0·(t_n − t0) + F with F the fit from q0 = v0 = 0.
                    let free = integrate(knots, a, m, 0.0, 0.0, out);
                    (end[j] - initial_position[j] - free) / duration
                }
            };
            integrate(knots, a, m, initial_position[j], velocity, out);
        }
        Ok(Self {
            knots: knots.to_vec(),
            joints,
            coefficients,
        })
    }

    /// Knot times, s.
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// Joints in the fit.
    pub fn joint_count(&self) -> usize {
        self.joints
    }

    /// Segments per joint (knots − 1).
    pub fn segment_count(&self) -> usize {
        self.knots.len() - 1
    }

    /// Index of the segment that holds `t` (binary search; see the type docs for knots).
    pub fn segment_index(&self, t: f64) -> Result<usize, SplineError> {
        let (start, end) = (self.knots[0], self.knots[self.knots.len() - 1]);
        if !(start..=end).contains(&t) {
            return Err(SplineError::OutOfRange { t, start, end });
        }
        // Number of knots ≤ t, minus one, capped at the last segment.
        let above = self.knots.partition_point(|&k| k <= t);
        Ok((above - 1).min(self.segment_count() - 1))
    }

    fn check_joint(&self, joint: usize) -> Result<(), SplineError> {
        if joint >= self.joints {
            return Err(SplineError::NoSuchJoint {
                joint,
                joints: self.joints,
            });
        }
        Ok(())
    }

    /// Local coefficients (ascending powers of t − t_segment) of one segment.
    pub fn local_coefficients(&self, joint: usize, segment: usize) -> &LocalCoefficients {
        &self.coefficients[joint * self.segment_count() + segment]
    }

    /// Derivatives 0..5 of `joint` at `t`.
    pub fn evaluate(&self, joint: usize, t: f64) -> Result<Derivatives, SplineError> {
        self.check_joint(joint)?;
        let i = self.segment_index(t)?;
        Ok(evaluate_local(
            self.local_coefficients(joint, i),
            t - self.knots[i],
        ))
    }

    /// Derivatives 0..5 of every joint at `t` into `out` (one entry per joint).
    pub fn evaluate_joints(&self, t: f64, out: &mut [Derivatives]) -> Result<(), SplineError> {
        if out.len() != self.joints {
            return Err(SplineError::LengthMismatch {
                what: "output joints",
                expected: self.joints,
                found: out.len(),
            });
        }
        let i = self.segment_index(t)?;
        for (j, d) in out.iter_mut().enumerate() {
            *d = evaluate_local(self.local_coefficients(j, i), t - self.knots[i]);
        }
        Ok(())
    }

    /// Derivatives of `joint` at ascending `times` into `out`: walks the segments forward
    /// instead of searching each time (O(times + segments)). Unsorted times are evaluated
    /// correctly too (the walk restarts with a search), only slower.
    pub fn evaluate_sorted(
        &self,
        joint: usize,
        times: &[f64],
        out: &mut [Derivatives],
    ) -> Result<(), SplineError> {
        self.check_joint(joint)?;
        if out.len() != times.len() {
            return Err(SplineError::LengthMismatch {
                what: "output times",
                expected: times.len(),
                found: out.len(),
            });
        }
        let last = self.segment_count() - 1;
        let mut i = 0;
        for (&t, d) in times.iter().zip(out.iter_mut()) {
            let (start, end) = (self.knots[0], self.knots[last + 1]);
            if !(start..=end).contains(&t) {
                return Err(SplineError::OutOfRange { t, start, end });
            }
            if t < self.knots[i] {
                i = self.segment_index(t)?;
            }
            while i < last && self.knots[i + 1] <= t {
                i += 1;
            }
            *d = evaluate_local(self.local_coefficients(joint, i), t - self.knots[i]);
        }
        Ok(())
    }

    /// Segment `segment` of `joint` in the chosen basis.
    pub fn segment(&self, joint: usize, segment: usize, basis: Basis) -> Segment {
        let local = *self.local_coefficients(joint, segment);
        let start = self.knots[segment];
        Segment {
            start,
            end: self.knots[segment + 1],
            coefficients: match basis {
                Basis::Local => local,
                Basis::Global => to_global(&local, start),
            },
            basis,
        }
    }

    /// All segments of `joint`, oldest first, in the chosen basis.
    pub fn segments(&self, joint: usize, basis: Basis) -> impl Iterator<Item = Segment> + '_ {
        (0..self.segment_count()).map(move |i| self.segment(joint, i, basis))
    }
}

/// Builds the local coefficients of one joint segment by segment, carrying q and q';
/// returns q(t_n).
fn integrate(
    knots: &[f64],
    values: &[f64],
    snaps: &[f64],
    initial_position: f64,
    initial_velocity: f64,
    out: &mut [LocalCoefficients],
) -> f64 {
    let (mut position, mut velocity) = (initial_position, initial_velocity);
    for (i, c) in out.iter_mut().enumerate() {
        let h = knots[i + 1] - knots[i];
        *c = local_coefficients(
            position,
            velocity,
            values[i],
            values[i + 1],
            snaps[i],
            snaps[i + 1],
            h,
        );
        (position, velocity) = position_velocity(c, h);
    }
    position
}
