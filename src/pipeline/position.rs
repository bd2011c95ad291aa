//! The pipeline on `sensor_msgs/JointState` input (`input.type: joint_states`): encoder
//! positions (and velocities) through the position estimator
//! (docs/design.md#the-joint-state-estimator), with the same outputs as the acceleration path.
//!
//! - The first [`block_samples`](super::position_start::block_samples) accepted samples are held: their spacing sets the estimator's
//!   nominal interval (and so Q_c and a lag given in seconds) and, with `position.noise: auto`,
//!   their positions give σ per joint ([`estimate_sigma`]). A record shorter than that uses
//!   what it has.
//! - Per sample, when a segment is emitted at the lag (final: emitted segments never change),
//!   one output group at its end knot (and at its start for the first segment of a fit); on a
//!   grid (`output.rate_hz` > 0) at every grid stamp the emitted segments cover. Each emitted
//!   segment goes out in a `SegmentArray`.
//! - Gaps and stamp jumps follow the acceleration path's rule (a held sample, confirmed or
//!   contradicted by the next): a confirmed gap finishes the estimate (its remaining segments
//!   are emitted) and restarts it at the held sample.
//! - Outliers: see [`gate`](super::position_gate).

use super::position_gate::OUTLIER_RESTART;
pub(super) use super::position_path::{PositionPath, PositionSample};
use super::position_query::span_ref;
use super::position_start::block_samples;
use super::*;
use crate::config::{InputType, UseVelocity};
use crate::spline::position::{PositionEstimator, Span, Start, State};
use crate::spline::segment::evaluate_local;
use joint_state::{Fields, map_joint_state, untracked_names};

impl Pipeline {
    /// One `JointState` sample; appends every output it causes to `out`. `receive_time_ns`:
    /// when it arrived (or was logged), the stamp of a zero-stamped sample if
    /// `input.stamp_fallback` is on. An invalid sample returns `Err(Rejection)`, is counted by
    /// reason and changes nothing else.
    pub fn process_joint_state(
        &mut self,
        input: &JointState,
        receive_time_ns: Option<u64>,
        out: &mut Vec<Output>,
    ) -> Result<(), Rejection> {
        out.append(&mut self.pending);
        let before = out.len();
        let result = match self.position.take() {
            Some(mut path) => {
                let result = self.position_sample(&mut path, input, receive_time_ns, out);
                self.position = Some(path);
                result
            }
            None => Err(Rejection::WrongInputType {
                expected: self.config.input_type.message_type(),
                found: InputType::JointStates.message_type(),
            }),
        };
        if let Err(rejection) = &result {
            self.count_rejection(rejection);
        }
        self.counters.outputs += (out.len() - before) as u64;
        result
    }

    /// A one-time notice raised by the last sample (see [`Notice`]), for the adapter's log.
    pub fn take_notice(&mut self) -> Option<Notice> {
        self.notices.pop_front()
    }

    fn position_sample(
        &mut self,
        path: &mut PositionPath,
        input: &JointState,
        receive_time_ns: Option<u64>,
        out: &mut Vec<Output>,
    ) -> Result<(), Rejection> {
        let stamp = &input.header.stamp;
        let stamp_ns = match (stamp.sec, stamp.nanosec, receive_time_ns) {
            (0, 0, Some(received)) if self.config.position.stamp_fallback => {
                if !path.reported_fallback {
                    path.reported_fallback = true;
                    self.notices.push_back(Notice::StampFallback {
                        receive_time_ns: received,
                    });
                }
                i64::try_from(received)
                    .map_err(|_| Rejection::InvalidStamp { sec: 0, nanosec: 0 })?
            }
            (0, 0, _) => return Err(Rejection::ZeroStamp),
            (sec, nanosec, _) => validate::stamp_ns(sec, nanosec)?,
        };
        if self.joints.is_empty() {
            // No model and no `joints`: the first valid message names them (distinct).
            let names = &input.name;
            if let Some(joint) = names
                .iter()
                .enumerate()
                .find_map(|(i, n)| names[..i].contains(n).then(|| n.clone()))
            {
                return Err(Rejection::DuplicateJoint { joint });
            }
            if names.is_empty() {
                return Err(Rejection::Empty);
            }
            let fields = self.choose_fields(input);
            map_joint_state(names, input, fields, &mut path.order)?;
            self.adopt_joints(names.clone());
        }
        let fields = path.fields.unwrap_or_else(|| self.choose_fields(input));
        let mapped = map_joint_state(&self.joints, input, fields, &mut path.order)?;
        self.after_last_stamp(stamp_ns)?;
        path.fields = Some(fields);
        if mapped.untracked && !path.reported_untracked {
            path.reported_untracked = true;
            let joints = untracked_names(&self.joints, input);
            self.counters.ignored_joints = joints.len() as u64;
            self.notices.push_back(Notice::IgnoredJoints { joints });
        }
        let sample = &mut path.sample;
        sample.stamp_ns = stamp_ns;
        sample.positions.clear();
        sample.velocities.clear();
        if fields.position {
            let values = path.order.iter().map(|&i| input.position[i]);
            sample.positions.extend(values);
        }
        if fields.velocity {
            let values = path.order.iter().map(|&i| input.velocity[i]);
            sample.velocities.extend(values);
        }
        if sample.frame_id != input.header.frame_id {
            sample.frame_id.clone_from(&input.header.frame_id);
        }
        if (stamp.sec, stamp.nanosec) == (0, 0) {
            self.counters.stamp_fallbacks += 1;
        }
        let sample = std::mem::take(&mut path.sample);
        let result = self.position_sequence(path, &sample, out);
        path.sample = sample;
        result
    }

    /// The fields the estimator uses: positions when the message has them (velocities too as
    /// `position.use_velocity` says), else velocities only.
    fn choose_fields(&self, input: &JointState) -> Fields {
        let has_velocity = !input.velocity.is_empty();
        let position = !input.position.is_empty();
        let velocity = match self.config.position.use_velocity {
            UseVelocity::Yes => true,
            UseVelocity::No => !position,
            UseVelocity::Auto => has_velocity || !position,
        };
        Fields {
            position: position || !velocity,
            velocity,
        }
    }

    /// The stamp-jump rule, then the block or the estimator.
    fn position_sequence(
        &mut self,
        path: &mut PositionPath,
        sample: &PositionSample,
        out: &mut Vec<Output>,
    ) -> Result<(), Rejection> {
        let stamp_ns = sample.stamp_ns;
        if let Some(held) = path.held.take()
            && self.held_jump_is_real(held.stamp_ns, stamp_ns)
        {
            self.position_restart(path, &held, out)?;
            self.after_last_stamp(stamp_ns)?;
        }
        if self.beyond_max_gap(stamp_ns) {
            path.held = Some(sample.clone());
            return Ok(());
        }
        self.position_accept(path, sample, out)
    }

    /// A confirmed gap: the estimate ends and restarts at `first`.
    pub(super) fn position_restart(
        &mut self,
        path: &mut PositionPath,
        first: &PositionSample,
        out: &mut Vec<Output>,
    ) -> Result<(), Rejection> {
        self.position_end_fit(path, out);
        self.counters.gap_restarts += 1;
        self.position_accept(path, first, out)
    }

    /// A valid sample in sequence: into the start block, or through the outlier gate into the
    /// estimator.
    fn position_accept(
        &mut self,
        path: &mut PositionPath,
        sample: &PositionSample,
        out: &mut Vec<Output>,
    ) -> Result<(), Rejection> {
        if path.estimator.is_none() {
            path.block.push(sample.clone());
            self.accepted_at(sample.stamp_ns, out);
            if path.block.len() >= block_samples(self.config.position.noise) {
                self.position_start(path, out);
            }
            return Ok(());
        }
        if let Some(estimator) = &path.estimator
            && let Err(rejection) =
                path.gate
                    .check(estimator, &self.joints, self.last_stamp_ns, sample)
        {
            path.outliers_in_a_row += 1;
            if path.outliers_in_a_row < OUTLIER_RESTART {
                return Err(rejection);
            }
            // Several samples in a row agree with each other and not with the estimate: the
            // joint really is there (a re-homed encoder, a wrapped angle). Start afresh.
            drop(rejection);
            self.counters.outlier_restarts += 1;
            self.position_end_fit(path, out);
        }
        path.outliers_in_a_row = 0;
        self.counters.max_innovation_sigmas = path.gate.max_ratio;
        self.position_push(path, sample, out)?;
        self.accepted_at(sample.stamp_ns, out);
        Ok(())
    }

    fn accepted_at(&mut self, stamp_ns: i64, out: &mut Vec<Output>) {
        self.counters.accepted += 1;
        self.last_stamp_ns = Some(stamp_ns);
        self.diagnostics_due(stamp_ns, out);
    }

    /// One sample into the estimator, and the outputs of the segments it emits.
    pub(super) fn position_push(
        &mut self,
        path: &mut PositionPath,
        sample: &PositionSample,
        out: &mut Vec<Output>,
    ) -> Result<(), Rejection> {
        let Some(estimator) = path.estimator.as_mut() else {
            return Ok(());
        };
        let outcome = estimator
            .push(sample.stamp_ns, &sample.positions, &sample.velocities)
            .map_err(|e| Rejection::FitError {
                message: e.to_string(),
            })?;
        if self.frame_id != sample.frame_id {
            self.frame_id.clone_from(&sample.frame_id);
        }
        self.counters.settle_lag_knots = estimator.knot_count().min(estimator.config().lag_samples);
        self.position_emit(path, outcome.emitted, out);
        Ok(())
    }

    /// The outputs of the `emitted` newest segments.
    fn position_emit(&mut self, path: &mut PositionPath, emitted: usize, out: &mut Vec<Output>) {
        if emitted == 0 {
            return;
        }
        let Some(estimator) = path.estimator.take() else {
            return;
        };
        let emitted = emitted.min(estimator.segments().len());
        // From the newest end (the window's iterator skips forward one span at a time).
        for age in (0..emitted).rev() {
            let Some(span) = estimator.segments().rev().nth(age) else {
                continue;
            };
            let duration_s = span.duration_ns as f64 * 1e-9;
            let end_ns = span.start_ns + span.duration_ns;
            if self.grid_period_ns == 0 {
                if path.fit_start {
                    self.position_output(&span, 0.0, span.start_ns, out);
                }
                self.position_output(&span, duration_s, end_ns, out);
            } else {
                let first = self
                    .next_grid_ns
                    .unwrap_or_else(|| sequence::ceil_to_grid(span.start_ns, self.grid_period_ns));
                let mut next = first;
                while next <= end_ns {
                    let s = (next - span.start_ns) as f64 * 1e-9;
                    self.position_output(&span, s, next, out);
                    next += self.grid_period_ns;
                }
                self.next_grid_ns = Some(next);
            }
            path.fit_start = false;
        }
        self.position_segments(&estimator, emitted, out);
        path.estimator = Some(estimator);
    }

    fn position_output(&mut self, span: &Span<'_>, s: f64, stamp_ns: i64, out: &mut Vec<Output>) {
        for (d, c) in self.derivatives.iter_mut().zip(span.coefficients) {
            *d = evaluate_local(c, s);
        }
        self.emit_derivatives(stamp_ns, out);
    }

    /// The SegmentArray of the `emitted` newest segments.
    fn position_segments(
        &mut self,
        estimator: &PositionEstimator,
        emitted: usize,
        out: &mut Vec<Output>,
    ) {
        let joints = self.joints.len();
        let spans = emitted.min(estimator.segments().len());
        if spans == 0 || joints == 0 {
            return;
        }
        let mut array = self.spares.segments.pop().unwrap_or_default();
        array.segments.truncate(spans * joints);
        array.segments.resize_with(spans * joints, Default::default);
        let mut end_ns = 0;
        for (index, age) in (0..spans).rev().enumerate() {
            let Some(span) = estimator.segments().rev().nth(age) else {
                continue;
            };
            let span = span_ref(&span);
            for (j, name) in self.joints.iter().enumerate() {
                messages::fill_segment(&mut array.segments, index * joints + j, name, &span, j);
            }
            end_ns = span.start_ns + span.duration_ns;
        }
        array.header.stamp = crate::msgs::builtin_interfaces::msg::Time::from_nanos(end_ns);
        array.header.frame_id.clone_from(&self.frame_id);
        out.push(Output::Segments(array));
    }

    /// Ends the estimate (gap, reset, outlier restart, end of input): the block (if still
    /// held) starts it, its remaining segments are emitted, and the next sample starts afresh.
    pub(super) fn position_end_fit(&mut self, path: &mut PositionPath, out: &mut Vec<Output>) {
        if path.estimator.is_none() && !path.block.is_empty() {
            self.position_start(path, out);
        }
        let Some(estimator) = path.estimator.as_mut() else {
            return;
        };
        let knots = estimator.knot_count();
        let ready = estimator.ready();
        let emitted = estimator.finish();
        if ready {
            self.position_emit(path, emitted, out);
        } else {
            self.counters.unfitted_samples += knots as u64;
        }
        let Some(estimator) = path.estimator.as_mut() else {
            return;
        };
        // Positions are measured: a fresh (diffuse) start. Velocity-only joints carry their
        // state (position is the integral of the velocities from it).
        let carried: Option<Vec<State>> = (!estimator.config().measured.position())
            .then(|| estimator.lagged())
            .flatten()
            .map(|(_, d)| d.iter().map(|d| [d[0], d[1], d[2]]).collect());
        let start = carried.as_deref().map_or(Start::Diffuse, Start::Known);
        // Finite by construction (they came from the estimate).
        let _ = estimator.restart(start);
        path.fit_start = true;
        self.next_grid_ns = None;
    }

    /// End of input on the position path: a held stamp jump is accepted, then the estimate ends.
    pub(super) fn position_finish(&mut self, out: &mut Vec<Output>) {
        let Some(mut path) = self.position.take() else {
            return;
        };
        if let Some(held) = path.held.take()
            && let Err(rejection) = self.position_restart(&mut path, &held, out)
        {
            self.count_rejection(&rejection);
        }
        self.position_end_fit(&mut path, out);
        self.position = Some(path);
    }
}
