//! Streaming fit: samples arrive one at a time (integer nanosecond stamps), the quintic
//! grows at its leading edge, and segments that later samples can no longer move
//! (*settled*) go to a ring buffer of fixed capacity for queries and recording.
//!
//! Two layers: an [`AccelerationSpline`] (the cubic of q'', by default the exact
//! [`InterpolatingSpline`]; a streaming smoother plugs in here) decides the knot values and
//! snaps and which knots are settled; [`QuinticStream`] integrates them into q', q, carries
//! q and q' across settled segments and keeps the ring.
//!
//! Per push the cost is O(K · joints), K the number of unsettled knots (about 18 for uniform
//! spacing at the default tolerance), independent of history length and of `window`; after
//! construction a push allocates nothing.

mod config;
mod query;
mod ring;

pub use config::{PushOutcome, SegmentStatus, StreamConfig};
pub use ring::SpanRef;

use config::{MAX_UNSETTLED, MAX_WINDOW, S_PER_NS};
use ring::SpanRing;

use super::cubic::{AccelerationSpline, InterpolatingSpline};
use super::error::StreamError;
use super::segment::{Derivatives, LocalCoefficients, local_coefficients, position_velocity};

/// The streaming C4 quintic fit of several joints (see the module docs).
#[derive(Debug, Clone)]
pub struct QuinticStream<S: AccelerationSpline = InterpolatingSpline> {
    config: StreamConfig,
    solver: S,
    joints: usize,
    /// Stamps of recent knots, by knot number modulo capacity.
    stamps_ns: Vec<i64>,
    last_stamp_ns: Option<i64>,
    /// Segments up to this knot are in the ring; q, q' at it are `carry_*`.
    finalized_knot: usize,
    carry_position: Vec<f64>,
    carry_velocity: Vec<f64>,
    ring: SpanRing,
    outbox: SpanRing,
    lag_output: Vec<Derivatives>,
    /// Per segment (right knot number modulo the stamp ring) and joint, the parts of the q
    /// and q' increments that depend on values and spacing only (`fill_value_terms`); kept
    /// from the push on when the solver's values are final, else refilled per output.
    value_terms: Vec<[f64; 2]>,
    lag_stamp_ns: Option<i64>,
    dropped_total: u64,
    lost_total: u64,
    finished: bool,
}

impl QuinticStream<InterpolatingSpline> {
    /// An exact-interpolation stream for `joints` joints.
    pub fn new(joints: usize, config: StreamConfig) -> Result<Self, StreamError> {
        let solver = InterpolatingSpline::new(
            joints,
            InterpolatingSpline::capacity_for(config.max_unsettled),
            config.cubic(),
        )?;
        Self::with_solver(solver, config)
    }
}

impl<S: AccelerationSpline> QuinticStream<S> {
    /// A stream over any acceleration-spline solver (exact or smoothing). The solver must
    /// keep at most `config.max_unsettled` knots unsettled; its own end conditions apply.
    pub fn with_solver(solver: S, config: StreamConfig) -> Result<Self, StreamError> {
        let joints = solver.joint_count();
        // Bounds keep the preallocated storage sane for parameters from outside.
        for (name, value, low, high, expected) in [
            (
                "window",
                config.window,
                1,
                MAX_WINDOW,
                "1 ..= 16777216 segments",
            ),
            (
                "max_unsettled",
                config.max_unsettled,
                2,
                MAX_UNSETTLED,
                "2 ..= 65536 knots",
            ),
            (
                "lag_samples",
                config.lag_samples,
                0,
                MAX_UNSETTLED,
                "0 ..= 65536 samples",
            ),
        ] {
            if !(low..=high).contains(&value) {
                return Err(StreamError::BadParameter {
                    name,
                    value,
                    expected,
                });
            }
        }
        for (what, values) in [
            ("initial position", &config.initial_position),
            ("initial velocity", &config.initial_velocity),
        ] {
            if values.len() != joints {
                return Err(super::error::SplineError::LengthMismatch {
                    what,
                    expected: joints,
                    found: values.len(),
                }
                .into());
            }
            if let Some(&value) = values.iter().find(|v| !v.is_finite()) {
                return Err(super::error::SplineError::NonFiniteParameter { what, value }.into());
            }
        }
        let stamp_capacity = (config.max_unsettled + config.lag_samples + 4).next_power_of_two();
        Ok(Self {
            solver,
            joints,
            stamps_ns: vec![0; stamp_capacity],
            last_stamp_ns: None,
            finalized_knot: 0,
            carry_position: config.initial_position.clone(),
            carry_velocity: config.initial_velocity.clone(),
            ring: SpanRing::new(joints, config.window),
            outbox: SpanRing::new(joints, config.max_unsettled + 4),
            lag_output: vec![[0.0; 6]; joints],
            value_terms: vec![[0.0; 2]; stamp_capacity * joints],
            lag_stamp_ns: None,
            dropped_total: 0,
            lost_total: 0,
            finished: false,
            config,
        })
    }

    /// The settings.
    pub fn config(&self) -> &StreamConfig {
        &self.config
    }

    /// Joints in the stream.
    pub fn joint_count(&self) -> usize {
        self.joints
    }

    fn stamp(&self, knot: usize) -> i64 {
        self.stamps_ns[knot & (self.stamps_ns.len() - 1)]
    }

    /// Adds one sample: `stamp_ns` strictly after the previous sample (also across resets),
    /// one acceleration per joint. Segments dropped from the ring by this push are readable
    /// through [`dropped_segments`](Self::dropped_segments) until the next push, finish or reset.
    pub fn push(
        &mut self,
        stamp_ns: i64,
        accelerations: &[f64],
    ) -> Result<PushOutcome, StreamError> {
        if accelerations.len() != self.joints {
            return Err(StreamError::WrongJointCount {
                expected: self.joints,
                found: accelerations.len(),
            });
        }
        if let Some((joint, &value)) = accelerations
            .iter()
            .enumerate()
            .find(|(_, a)| !a.is_finite())
        {
            return Err(StreamError::NonFiniteSample {
                joint,
                stamp_ns,
                value,
            });
        }
        if self.finished {
            return Err(StreamError::Finished);
        }
        if let Some(previous_ns) = self.last_stamp_ns
            && stamp_ns <= previous_ns
        {
            return Err(StreamError::NonIncreasingStamp {
                previous_ns,
                stamp_ns,
            });
        }
        self.outbox.clear();
        let knot = self.solver.knot_count();
        // Spacing from the integer difference: exact however long the run.
        let spacing_s = if knot == 0 {
            0.0
        } else {
            (i128::from(stamp_ns) - i128::from(self.stamp(knot - 1))) as f64 * S_PER_NS
        };
        self.solver.push(spacing_s, accelerations)?;
        let slot = knot & (self.stamps_ns.len() - 1);
        self.stamps_ns[slot] = stamp_ns;
        self.last_stamp_ns = Some(stamp_ns);
        if self.solver.values_are_final() && knot > 0 {
            self.fill_value_terms(knot);
        }
        let mut outcome = PushOutcome::default();
        if self.solver.knot_count() < self.solver.min_knots() {
            self.lag_stamp_ns = None;
            return Ok(outcome);
        }
        self.solver.solve()?;
        outcome.ready = true;
        let dropped_before = self.dropped_total;
        outcome.newly_settled = self.finalize_settled();
        outcome.dropped = (self.dropped_total - dropped_before) as usize;
        // A solver that keeps more than `max_unsettled` knots open would outrun the stamp
        // ring: refuse rather than mislabel segments (never happens with the exact solver).
        if knot - self.finalized_knot >= self.stamps_ns.len() - self.config.lag_samples {
            return Err(super::error::SplineError::CapacityExceeded {
                capacity: self.stamps_ns.len(),
            }
            .into());
        }
        self.update_lag_output();
        Ok(outcome)
    }

    /// Moves every segment whose two knots are settled into the ring, carrying q and q'.
    fn finalize_settled(&mut self) -> usize {
        let settled = self.solver.settled_count();
        let mut count = 0;
        while self.finalized_knot + 1 < settled {
            let segment = self.finalized_knot + 1;
            if self.ring.len == self.ring.capacity {
                if !self.ring.pop_front_into(&mut self.outbox) {
                    // Outbox full (more settled in one call than its capacity): the oldest
                    // leaves without being handed out; counted apart.
                    self.ring.head = (self.ring.head + 1) % self.ring.capacity;
                    self.ring.len -= 1;
                    self.lost_total += 1;
                }
                self.dropped_total += 1;
            }
            let slot = self.ring.push_slot();
            let start_ns = self.stamp(segment - 1);
            self.ring.start_ns[slot] = start_ns;
            self.ring.duration_ns[slot] = self.stamp(segment) - start_ns;
            let h = self.solver.spacing(segment);
            for j in 0..self.joints {
                let c =
                    self.segment_from(segment, j, self.carry_position[j], self.carry_velocity[j]);
                self.ring.coefficients[slot * self.joints + j] = c;
                (self.carry_position[j], self.carry_velocity[j]) = position_velocity(&c, h);
            }
            self.finalized_knot = segment;
            count += 1;
        }
        self.solver.release_before(self.finalized_knot);
        count
    }

    /// Local coefficients of `segment` (right knot number) of `joint` from q, q' at its start.
    fn segment_from(
        &self,
        segment: usize,
        joint: usize,
        position: f64,
        velocity: f64,
    ) -> LocalCoefficients {
        let s = &self.solver;
        local_coefficients(
            position,
            velocity,
            s.value(segment - 1, joint),
            s.value(segment, joint),
            s.snap(segment - 1, joint),
            s.snap(segment, joint),
            s.spacing(segment),
        )
    }

    /// Coefficients of provisional `segment` of `joint`, integrating from the last settled knot.
    fn provisional_segment(&self, segment: usize, joint: usize) -> LocalCoefficients {
        let (mut position, mut velocity) = (self.carry_position[joint], self.carry_velocity[joint]);
        let mut c = [0.0; 6];
        for s in self.finalized_knot + 1..=segment {
            c = self.segment_from(s, joint, position, velocity);
            if s < segment {
                (position, velocity) = position_velocity(&c, self.solver.spacing(s));
            }
        }
        c
    }

    fn update_lag_output(&mut self) {
        let newest = self.solver.knot_count() - 1;
        self.lag_stamp_ns = None;
        let Some(knot) = newest.checked_sub(self.config.lag_samples) else {
            return;
        };
        let stamp_ns = self.stamp(knot);
        let mut out = std::mem::take(&mut self.lag_output);
        if knot >= self.finalized_knot {
            if !self.solver.values_are_final() {
                for segment in self.finalized_knot + 1..=knot {
                    self.fill_value_terms(segment);
                }
            }
            self.provisional_knot_derivatives(knot, &mut out);
            self.lag_stamp_ns = Some(stamp_ns);
        } else if self.evaluate(stamp_ns, &mut out).is_ok() {
            self.lag_stamp_ns = Some(stamp_ns);
        }
        self.lag_output = out;
    }

    /// The value terms of `segment` (right knot number) for every joint: h²(2a₀ + a₁)/6 of
    /// the q increment and h(a₀ + a₁)/2 of the q' increment
    /// (docs/design.md#the-acceleration-spline), evaluated as the increments always were, so
    /// keeping them changes no bit of the output.
    fn fill_value_terms(&mut self, segment: usize) {
        let s = &self.solver;
        let h = s.spacing(segment);
        let h2 = h * h;
        let (a0, a1) = (s.values_at(segment - 1), s.values_at(segment));
        let row = (segment & (self.stamps_ns.len() - 1)) * self.joints;
        let terms = &mut self.value_terms[row..row + self.joints];
        for (t, (&a0, &a1)) in terms.iter_mut().zip(a0.iter().zip(a1)) {
            // (× 0.5 is ÷ 2 exactly, bit for bit, without a division.)
            *t = [h2 * (2.0 * a0 + a1) / 6.0, h * (a0 + a1) * 0.5];
        }
    }

    /// Derivatives at a knot of the provisional tail (the per-push output path): q and q'
    /// by closed-form segment increments from the last settled knot, joints innermost; the
    /// value terms of each segment are in `value_terms`.
    fn provisional_knot_derivatives(&self, knot: usize, out: &mut [Derivatives]) {
        let s = &self.solver;
        for (j, d) in out.iter_mut().enumerate() {
            d[0] = self.carry_position[j];
            d[1] = self.carry_velocity[j];
        }
        for segment in self.finalized_knot + 1..=knot {
            let h = s.spacing(segment);
            let h3_24 = h * h * h / 24.0;
            let h4_360 = h * h * (h * h) / 360.0;
            let (m0, m1) = (s.snaps_at(segment - 1), s.snaps_at(segment));
            let row = (segment & (self.stamps_ns.len() - 1)) * self.joints;
            let terms = &self.value_terms[row..row + self.joints];
            // (Zipped rows: no bounds check per joint on this per-push path.)
            let knots = terms.iter().zip(m0.iter().zip(m1));
            for (d, (&[value_q, value_v], (&m0, &m1))) in out.iter_mut().zip(knots) {
                // q(h) − q(0) and q'(h) − q'(0) of the segment quintic
                // (docs/design.md#the-acceleration-spline).
                d[0] += d[1] * h + value_q - h4_360 * (8.0 * m0 + 7.0 * m1);
                d[1] += value_v - h3_24 * (m0 + m1);
            }
        }
        let newest = s.knot_count() - 1;
        let (a_k, m_k) = (s.values_at(knot), s.snaps_at(knot));
        if knot < newest {
            // The segment starting at the knot.
            let h = s.spacing(knot + 1);
            let (a1, m1) = (s.values_at(knot + 1), s.snaps_at(knot + 1));
            for (j, d) in out.iter_mut().enumerate() {
                d[2] = a_k[j];
                d[3] = (a1[j] - a_k[j]) / h - h * (2.0 * m_k[j] + m1[j]) / 6.0;
                d[4] = m_k[j];
                d[5] = (m1[j] - m_k[j]) / h;
            }
        } else {
            // The newest knot: the end of the last segment.
            let h = s.spacing(knot);
            let (a0, m0) = (s.values_at(knot - 1), s.snaps_at(knot - 1));
            for (j, d) in out.iter_mut().enumerate() {
                d[2] = a_k[j];
                d[3] = (a_k[j] - a0[j]) / h + h * (m0[j] + 2.0 * m_k[j]) / 6.0;
                d[4] = m_k[j];
                d[5] = (m_k[j] - m0[j]) / h;
            }
        }
    }

    /// Ends the current fit: the leading-edge condition becomes its end condition and every
    /// provisional segment settles into the ring. Returns how many settled. Pushing again
    /// needs a [`reset`](Self::reset) (with the state to start from).
    pub fn finish(&mut self) -> usize {
        self.outbox.clear();
        self.finished = true;
        if self.solver.knot_count() < self.solver.min_knots() {
            return 0;
        }
        self.solver.settle_all();
        let count = self.finalize_settled();
        self.lag_stamp_ns = None;
        count
    }

    /// Restarts the fit after [`finish`](Self::finish)ing the current one: the next sample
    /// is a new first knot with q = `position`, q' = `velocity` (e.g. the last q, q' before a
    /// gap) and the start condition. The ring is kept; stamps must still increase. Knots too
    /// few to have formed a fit are discarded.
    pub fn reset(&mut self, position: &[f64], velocity: &[f64]) -> Result<usize, StreamError> {
        for (what, values) in [("reset position", position), ("reset velocity", velocity)] {
            if values.len() != self.joints {
                return Err(super::error::SplineError::LengthMismatch {
                    what,
                    expected: self.joints,
                    found: values.len(),
                }
                .into());
            }
            if let Some(&value) = values.iter().find(|v| !v.is_finite()) {
                return Err(super::error::SplineError::NonFiniteParameter { what, value }.into());
            }
        }
        let settled = self.finish();
        self.solver.reset();
        self.finished = false;
        self.finalized_knot = 0;
        self.carry_position.copy_from_slice(position);
        self.carry_velocity.copy_from_slice(velocity);
        self.lag_stamp_ns = None;
        Ok(settled)
    }
}
