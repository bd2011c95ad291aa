//! What a [`QuinticStream`] answers between pushes: evaluation anywhere in the buffered range,
//! the ranges, the segments (settled, dropped, provisional) and the counters.

use super::QuinticStream;
use super::config::{S_PER_NS, SegmentStatus};
use super::ring::SpanRef;
use crate::spline::cubic::AccelerationSpline;
use crate::spline::error::StreamError;
use crate::spline::segment::{Derivatives, LocalCoefficients, evaluate_local, position_velocity};

impl<S: AccelerationSpline> QuinticStream<S> {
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
}
