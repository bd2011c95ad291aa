//! The position path's segment window as the services see it (`~/evaluate`,
//! `~/get_segments`, `~/reset` on joint-state input).

use super::position_path::PositionPath;
use super::*;
use crate::spline::position::{Span, Start, State};
use crate::spline::segment::evaluate_local;
use crate::spline::stream::SpanRef;

impl PositionPath {
    /// The emitted segments (final), oldest first, as the services give them.
    pub fn spans(&self) -> impl Iterator<Item = SpanRef<'_>> {
        self.estimator
            .iter()
            .flat_map(|e| e.segments())
            .map(|span| span_ref(&span))
    }

    /// [first start, last end] of the emitted segments in the window.
    pub fn range_ns(&self) -> Option<(i64, i64)> {
        let estimator = self.estimator.as_ref()?;
        let first = estimator.segments().next()?;
        let last = estimator.segments().next_back()?;
        Some((first.start_ns, last.start_ns + last.duration_ns))
    }

    /// q … q''''' of every joint at `stamp_ns` from the emitted segment holding it (the one
    /// ending there at a knot); false outside them.
    pub fn evaluate(&self, stamp_ns: i64, out: &mut [crate::spline::Derivatives]) -> bool {
        let Some(estimator) = &self.estimator else {
            return false;
        };
        // At a knot, the segment that ends there: the outputs at knots come from it.
        let Some(span) = estimator
            .segments()
            .rev()
            .find(|s| s.start_ns < stamp_ns && stamp_ns <= s.start_ns + s.duration_ns)
            .or_else(|| {
                estimator
                    .segments()
                    .next()
                    .filter(|s| s.start_ns == stamp_ns)
            })
        else {
            return false;
        };
        let s = (stamp_ns - span.start_ns) as f64 * 1e-9;
        for (d, c) in out.iter_mut().zip(span.coefficients) {
            *d = evaluate_local(c, s);
        }
        true
    }
}

impl Pipeline {
    /// `~/reset` on the position path: the estimate ends (its remaining outputs go to `out`)
    /// and restarts at the next sample from known states: the named joints at (position,
    /// velocity, 0), the others at their latest output state (zeros before any).
    pub(super) fn position_reset(&mut self, targets: &[(usize, f64, f64)], out: &mut Vec<Output>) {
        let Some(mut path) = self.position.take() else {
            return;
        };
        if let Some(held) = path.held.take()
            && let Err(rejection) = self.position_restart(&mut path, &held, out)
        {
            self.count_rejection(&rejection);
        }
        self.position_end_fit(&mut path, out);
        self.counters.resets += 1;
        if let Some(estimator) = path.estimator.as_mut() {
            let mut states: Vec<State> = match estimator.lagged() {
                Some((_, d)) => d.iter().map(|d| [d[0], d[1], d[2]]).collect(),
                None => vec![[0.0; 3]; estimator.joint_count()],
            };
            for &(joint, position, velocity) in targets {
                if let Some(state) = states.get_mut(joint) {
                    *state = [position, velocity, 0.0];
                }
            }
            // Values checked by the service; states of the estimate are finite.
            let _ = estimator.restart(Start::Known(&states));
        }
        self.position = Some(path);
    }
}

/// The estimator's span as the stream's (the same fields).
pub(super) fn span_ref<'a>(span: &Span<'a>) -> SpanRef<'a> {
    SpanRef {
        start_ns: span.start_ns,
        duration_ns: span.duration_ns,
        coefficients: span.coefficients,
    }
}
