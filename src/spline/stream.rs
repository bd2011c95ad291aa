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

use super::boundary::EndCondition;
use super::cubic::{AccelerationSpline, CubicConfig, InterpolatingSpline};
use super::error::StreamError;
use super::segment::{
    Basis, Derivatives, LocalCoefficients, Segment, evaluate_local, local_coefficients,
    position_velocity,
};

/// Seconds per nanosecond.
const S_PER_NS: f64 = 1e-9;
/// Largest accepted `window` (segments).
const MAX_WINDOW: usize = 1 << 24;
/// Largest accepted `max_unsettled` and `lag_samples`.
const MAX_UNSETTLED: usize = 1 << 16;

/// Settings of a [`QuinticStream`]. [`StreamConfig::new`] gives the defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct StreamConfig {
    /// Condition at the first knot (after construction or a reset). Default `Jerk(0.0)`.
    pub start: EndCondition,
    /// Condition at the newest knot, re-applied at every push. Default not-a-knot (a natural
    /// leading edge forces the newest snap to its value: badly biased at small lag).
    pub leading_edge: EndCondition,
    /// Relative settle tolerance (default 1e-10): a knot settles when a change X of the newest
    /// knot snap could move its snap by at most `settle_tolerance · X`.
    pub settle_tolerance: f64,
    /// Hard cap on unsettled knots (default 64); the oldest beyond it is settled by force
    /// and counted ([`QuinticStream::forced_settle_count`]). With |c'| < 1/2 the tolerance
    /// 1e-10 is always reached within 34 knots, so the cap only bites for smaller tolerances.
    pub max_unsettled: usize,
    /// Settled segments kept for queries (default 1024); older ones are handed out through
    /// [`QuinticStream::dropped_segments`].
    pub window: usize,
    /// Output knot lag in samples behind the newest (default 1).
    pub lag_samples: usize,
    /// q at the first knot, per joint (default zeros).
    pub initial_position: Vec<f64>,
    /// q' at the first knot, per joint (default zeros).
    pub initial_velocity: Vec<f64>,
}

impl StreamConfig {
    /// Defaults for `joints` joints (see the field docs).
    pub fn new(joints: usize) -> Self {
        Self {
            start: EndCondition::Jerk(0.0),
            leading_edge: EndCondition::NotAKnot,
            settle_tolerance: 1e-10,
            max_unsettled: 64,
            window: 1024,
            lag_samples: 1,
            initial_position: vec![0.0; joints],
            initial_velocity: vec![0.0; joints],
        }
    }

    /// The matching settings of the exact interpolating cubic.
    pub fn cubic(&self) -> CubicConfig {
        CubicConfig {
            start: self.start,
            leading_edge: self.leading_edge,
            settle_tolerance: self.settle_tolerance,
            max_unsettled: self.max_unsettled,
        }
    }
}

/// Whether a segment is final or may still move with later samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SegmentStatus {
    /// Settled: in the ring, final within the settle tolerance.
    Settled,
    /// Between the last settled knot and the newest: recomputed at every push.
    Provisional,
}

/// What one push did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PushOutcome {
    /// Whether the fit exists yet (enough knots for the end conditions).
    pub ready: bool,
    /// Segments that settled in this push (the newest ones in the ring).
    pub newly_settled: usize,
    /// Segments that left the ring in this push ([`QuinticStream::dropped_segments`]).
    pub dropped: usize,
}

/// One settled time interval with the local coefficients of every joint.
#[derive(Debug, Clone, Copy)]
pub struct SpanRef<'a> {
    /// Stamp of the segment start, ns.
    pub start_ns: i64,
    /// Length, ns.
    pub duration_ns: i64,
    /// Local coefficients (ascending powers of seconds since start), one per joint.
    pub coefficients: &'a [LocalCoefficients],
}

impl SpanRef<'_> {
    /// The segment of `joint` with times in seconds (start = start_ns · 1e-9; for display
    /// and export — evaluate through the stream for full stamp precision).
    pub fn segment(&self, joint: usize) -> Segment {
        let start = self.start_ns as f64 * S_PER_NS;
        Segment {
            start,
            end: start + self.duration_ns as f64 * S_PER_NS,
            coefficients: self.coefficients[joint],
            basis: Basis::Local,
        }
    }
}

/// A fixed-capacity FIFO of spans (stamps + per-joint coefficients), allocation-free.
#[derive(Debug, Clone)]
struct SpanRing {
    joints: usize,
    capacity: usize,
    head: usize,
    len: usize,
    start_ns: Vec<i64>,
    duration_ns: Vec<i64>,
    coefficients: Vec<LocalCoefficients>,
}

impl SpanRing {
    fn new(joints: usize, capacity: usize) -> Self {
        Self {
            joints,
            capacity,
            head: 0,
            len: 0,
            start_ns: vec![0; capacity],
            duration_ns: vec![0; capacity],
            coefficients: vec![[0.0; 6]; capacity * joints],
        }
    }

    fn physical(&self, logical: usize) -> usize {
        (self.head + logical) % self.capacity
    }

    fn get(&self, logical: usize) -> SpanRef<'_> {
        let p = self.physical(logical);
        SpanRef {
            start_ns: self.start_ns[p],
            duration_ns: self.duration_ns[p],
            coefficients: &self.coefficients[p * self.joints..(p + 1) * self.joints],
        }
    }

    /// Appends; when full, the oldest is overwritten and returned by slot to copy first.
    fn push_slot(&mut self) -> usize {
        debug_assert!(self.len < self.capacity);
        let p = self.physical(self.len);
        self.len += 1;
        p
    }

    fn pop_front_into(&mut self, other: &mut SpanRing) -> bool {
        if self.len == 0 || other.len == other.capacity {
            return false;
        }
        let from = self.head;
        let to = other.push_slot();
        other.start_ns[to] = self.start_ns[from];
        other.duration_ns[to] = self.duration_ns[from];
        let j = self.joints;
        other.coefficients[to * j..(to + 1) * j]
            .copy_from_slice(&self.coefficients[from * j..(from + 1) * j]);
        self.head = (self.head + 1) % self.capacity;
        self.len -= 1;
        true
    }

    fn clear(&mut self) {
        self.head = 0;
        self.len = 0;
    }

    /// Logical index of the span holding `stamp_ns` (right-continuous at span boundaries).
    fn find(&self, stamp_ns: i64) -> Option<usize> {
        let (mut low, mut high) = (0, self.len);
        while low < high {
            let mid = (low + high) / 2;
            if self.start_ns[self.physical(mid)] <= stamp_ns {
                low = mid + 1;
            } else {
                high = mid;
            }
        }
        let index = low.checked_sub(1)?;
        let p = self.physical(index);
        (stamp_ns <= self.start_ns[p] + self.duration_ns[p]).then_some(index)
    }
}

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
            self.provisional_knot_derivatives(knot, &mut out);
            self.lag_stamp_ns = Some(stamp_ns);
        } else if self.evaluate(stamp_ns, &mut out).is_ok() {
            self.lag_stamp_ns = Some(stamp_ns);
        }
        self.lag_output = out;
    }

    /// Derivatives at a knot of the provisional tail (the per-push output path): q and q'
    /// by closed-form segment increments from the last settled knot, joints innermost.
    fn provisional_knot_derivatives(&self, knot: usize, out: &mut [Derivatives]) {
        let s = &self.solver;
        for (j, d) in out.iter_mut().enumerate() {
            d[0] = self.carry_position[j];
            d[1] = self.carry_velocity[j];
        }
        for segment in self.finalized_knot + 1..=knot {
            let h = s.spacing(segment);
            let (h2, h3_24) = (h * h, h * h * h / 24.0);
            let h4_360 = h2 * h2 / 360.0;
            let (a0, a1) = (s.values_at(segment - 1), s.values_at(segment));
            let (m0, m1) = (s.snaps_at(segment - 1), s.snaps_at(segment));
            for (j, d) in out.iter_mut().enumerate() {
                // q(h) − q(0) and q'(h) − q'(0) of the segment quintic
                // (docs/design.md#the-acceleration-spline).
                d[0] += d[1] * h + h2 * (2.0 * a0[j] + a1[j]) / 6.0
                    - h4_360 * (8.0 * m0[j] + 7.0 * m1[j]);
                d[1] += h * (a0[j] + a1[j]) / 2.0 - h3_24 * (m0[j] + m1[j]);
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

    /// Derivatives 0..5 of every joint at the knot `lag_samples` behind the newest, with its
    /// stamp; `None` before the fit is ready or while fewer knots than the lag exist.
    pub fn lagged(&self) -> Option<(i64, &[Derivatives])> {
        self.lag_stamp_ns
            .map(|stamp| (stamp, self.lag_output.as_slice()))
    }

    /// Derivatives 0..5 of every joint at `stamp_ns` anywhere in the buffered range (the
    /// settled ring and the provisional tail), into `out` (one entry per joint). At a knot
    /// the segment starting there is used, at the newest knot the last segment.
    pub fn evaluate(
        &self,
        stamp_ns: i64,
        out: &mut [Derivatives],
    ) -> Result<SegmentStatus, StreamError> {
        if out.len() != self.joints {
            return Err(StreamError::WrongJointCount {
                expected: self.joints,
                found: out.len(),
            });
        }
        if let Some((segment, start_ns)) = self.provisional_segment_at(stamp_ns) {
            let s = (stamp_ns - start_ns) as f64 * S_PER_NS;
            for (j, d) in out.iter_mut().enumerate() {
                *d = evaluate_local(&self.provisional_segment(segment, j), s);
            }
            return Ok(SegmentStatus::Provisional);
        }
        if let Some(index) = self.ring.find(stamp_ns) {
            let span = self.ring.get(index);
            let s = (stamp_ns - span.start_ns) as f64 * S_PER_NS;
            for (d, c) in out.iter_mut().zip(span.coefficients) {
                *d = evaluate_local(c, s);
            }
            return Ok(SegmentStatus::Settled);
        }
        let (start_ns, end_ns) = self.buffered_range_ns().unwrap_or((0, 0));
        Err(StreamError::OutOfRange {
            stamp_ns,
            start_ns,
            end_ns,
        })
    }

    /// The provisional segment (right knot number) holding `stamp_ns`, and its start stamp.
    fn provisional_segment_at(&self, stamp_ns: i64) -> Option<(usize, i64)> {
        let knots = self.solver.knot_count();
        if knots < self.solver.min_knots() || self.finalized_knot + 1 >= knots {
            return None;
        }
        let newest = knots - 1;
        if stamp_ns < self.stamp(self.finalized_knot) || stamp_ns > self.stamp(newest) {
            return None;
        }
        // K is small: scan back from the newest.
        let mut segment = newest;
        while segment > self.finalized_knot + 1 && self.stamp(segment - 1) > stamp_ns {
            segment -= 1;
        }
        Some((segment, self.stamp(segment - 1)))
    }

    /// Stamps of the settled segments in the ring, `(start, end)`.
    pub fn settled_range_ns(&self) -> Option<(i64, i64)> {
        if self.ring.len == 0 {
            return None;
        }
        let (first, last) = (self.ring.get(0), self.ring.get(self.ring.len - 1));
        Some((first.start_ns, last.start_ns + last.duration_ns))
    }

    /// Stamps of the provisional tail `(last settled knot, newest knot)`, if it has segments.
    pub fn provisional_range_ns(&self) -> Option<(i64, i64)> {
        let knots = self.solver.knot_count();
        (knots >= self.solver.min_knots() && self.finalized_knot + 1 < knots)
            .then(|| (self.stamp(self.finalized_knot), self.stamp(knots - 1)))
    }

    /// Everything that can be evaluated, `(oldest settled start, newest knot)`.
    pub fn buffered_range_ns(&self) -> Option<(i64, i64)> {
        match (self.settled_range_ns(), self.provisional_range_ns()) {
            (Some((a, _)), Some((_, b))) => Some((a, b)),
            (Some(r), None) | (None, Some(r)) => Some(r),
            (None, None) => None,
        }
    }

    /// Settled segments in the ring, oldest first.
    pub fn settled_segments(
        &self,
    ) -> impl ExactSizeIterator<Item = SpanRef<'_>> + DoubleEndedIterator + '_ {
        (0..self.ring.len).map(move |i| self.ring.get(i))
    }

    /// Segments the last push (or finish/reset) dropped from the ring, oldest first: record
    /// them before the next call.
    pub fn dropped_segments(
        &self,
    ) -> impl ExactSizeIterator<Item = SpanRef<'_>> + DoubleEndedIterator + '_ {
        (0..self.outbox.len).map(move |i| self.outbox.get(i))
    }

    /// Provisional segments, oldest first, as `(start_ns, duration_ns, joint, coefficients)`
    /// through `visit` (computed on demand, O(K · joints)).
    pub fn visit_provisional(&self, mut visit: impl FnMut(i64, i64, usize, &LocalCoefficients)) {
        let Some(_) = self.provisional_range_ns() else {
            return;
        };
        let newest = self.solver.knot_count() - 1;
        for j in 0..self.joints {
            let (mut position, mut velocity) = (self.carry_position[j], self.carry_velocity[j]);
            for s in self.finalized_knot + 1..=newest {
                let c = self.segment_from(s, j, position, velocity);
                let start_ns = self.stamp(s - 1);
                visit(start_ns, self.stamp(s) - start_ns, j, &c);
                (position, velocity) = position_velocity(&c, self.solver.spacing(s));
            }
        }
    }

    /// Knots received since construction or the last reset.
    pub fn knot_count(&self) -> usize {
        self.solver.knot_count()
    }

    /// Knots since the last reset that are settled.
    pub fn settled_knot_count(&self) -> usize {
        self.solver.settled_count()
    }

    /// Knots settled by the hard cap rather than the tolerance (since construction).
    pub fn forced_settle_count(&self) -> u64 {
        self.solver.forced_settle_count()
    }

    /// Segments dropped from the ring since construction.
    pub fn dropped_count(&self) -> u64 {
        self.dropped_total
    }

    /// The acceleration-spline solver (for diagnostics).
    pub fn solver(&self) -> &S {
        &self.solver
    }

    /// Segments that left the ring without being handed out (only when one call settles more
    /// segments than the hand-out buffer holds: `max_unsettled + 4`; 0 with the exact solver).
    pub fn lost_count(&self) -> u64 {
        self.lost_total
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
