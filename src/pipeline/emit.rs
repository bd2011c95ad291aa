//! Building the output messages of a knot or grid point, the settled segments and the
//! pipeline's diagnostics (docs/design.md#output-timing), into recycled messages.

use super::{NS_PER_S, Output, Pipeline, Spares, messages, validate};
use crate::config::InputType;
use crate::msgs::diagnostic_msgs::msg::{DiagnosticArray, DiagnosticStatus};
use crate::spline::smoothing::Smoothing;

impl Pipeline {
    pub(super) fn emit_grid_upto(&mut self, upto_ns: i64, out: &mut Vec<Output>) {
        let period = self.grid_period_ns;
        while let Some(next) = self.next_grid_ns
            && next <= upto_ns
        {
            self.emit_at(next, out);
            self.next_grid_ns = next.checked_add(period);
        }
    }

    /// Derivatives (+ energies, torques), JointState at `stamp_ns`.
    pub(super) fn emit_at(&mut self, stamp_ns: i64, out: &mut Vec<Output>) {
        let Some(fit) = &self.fit else { return };
        // The stream evaluated its lagged knot in this push already: reuse it.
        match fit.lagged() {
            Some((lagged_ns, lagged)) if lagged_ns == stamp_ns => {
                self.derivatives.copy_from_slice(lagged);
            }
            _ => {
                if fit.evaluate(stamp_ns, &mut self.derivatives).is_err() {
                    return;
                }
            }
        }
        self.emit_derivatives(stamp_ns, out);
    }

    /// The output group of the derivatives in `self.derivatives` at `stamp_ns`.
    pub(super) fn emit_derivatives(&mut self, stamp_ns: i64, out: &mut Vec<Output>) {
        if !validate::derivatives_finite(&self.derivatives) {
            // Never published; counted (reachable only with input.max_abs_acceleration raised).
            self.counters.non_finite_outputs += 1;
            return;
        }
        let (frame_id, joints, d) = (&self.frame_id, &self.joints, &self.derivatives);
        let spares = &mut self.spares;
        let mut derivatives = spares.derivatives.pop().unwrap_or_default();
        messages::fill_derivatives(&mut derivatives, stamp_ns, frame_id, joints, d);
        out.push(Output::Derivatives(derivatives));
        let mut joint_state = spares.joint_states.pop().unwrap_or_default();
        messages::fill_joint_state(&mut joint_state, stamp_ns, frame_id, joints, d);
        if let Some(robot) = &mut self.robot
            && robot.evaluate(d)
            && validate::dynamics_finite(robot.output())
        {
            let dynamics = robot.output();
            let mut energies = spares.energies.pop().unwrap_or_default();
            robot.fill_energies(&mut energies, stamp_ns, frame_id, dynamics);
            out.push(Output::Energies(energies));
            let mut torques = spares.torques.pop().unwrap_or_default();
            robot.fill_torques(&mut torques, stamp_ns, frame_id, joints, dynamics);
            joint_state.effort.extend_from_slice(&torques.effort);
            out.push(Output::Torques(torques));
        } else if self.robot.is_some() {
            self.counters.non_finite_outputs += 1;
        }
        out.push(Output::JointState(joint_state));
    }

    /// The SegmentArray of the `settled` newest segments.
    pub(super) fn emit_segments(&mut self, settled: usize, out: &mut Vec<Output>) {
        let Some(fit) = &self.fit else { return };
        if settled == 0 {
            return;
        }
        // The newest `settled` spans: the ring's tail, and (if the ring overflowed in this
        // push) the outbox's tail before it, oldest first.
        let in_ring = fit.settled_segments().len();
        let from_ring = settled.min(in_ring);
        let from_outbox = (settled - from_ring).min(fit.dropped_segments().len());
        let spans = from_outbox + from_ring;
        let joints = self.joints.len();
        let mut array = self.spares.segments.pop().unwrap_or_default();
        array.segments.truncate(spans * joints);
        array.segments.resize_with(spans * joints, Default::default);
        // Walk both from the newest (the ring holds up to `window`: never skip through it).
        let newest_first = fit
            .settled_segments()
            .rev()
            .take(from_ring)
            .chain(fit.dropped_segments().rev().take(from_outbox));
        let mut end_ns = 0;
        for (age, span) in newest_first.enumerate() {
            let first = (spans - 1 - age) * joints;
            for (j, name) in self.joints.iter().enumerate() {
                messages::fill_segment(&mut array.segments, first + j, name, &span, j);
            }
            end_ns = end_ns.max(span.start_ns + span.duration_ns);
        }
        if spans == 0 || joints == 0 {
            Spares::keep(&mut self.spares.segments, array);
            return;
        }
        // Overwritten, not rebuilt: a recycled array keeps its frame id's allocation.
        array.header.stamp = crate::msgs::builtin_interfaces::msg::Time::from_nanos(end_ns);
        array.header.frame_id.clone_from(&self.frame_id);
        out.push(Output::Segments(array));
    }

    pub(super) fn diagnostics_due(&mut self, stamp_ns: i64, out: &mut Vec<Output>) {
        let next_second = (stamp_ns.div_euclid(NS_PER_S) + 1).saturating_mul(NS_PER_S);
        match self.next_diagnostics_ns {
            None => self.next_diagnostics_ns = Some(next_second),
            Some(due) if stamp_ns >= due => {
                let status = self.diagnostic_status();
                self.rejected_at_last_report = self.counters.rejected_total();
                out.push(Output::Diagnostics(DiagnosticArray {
                    header: messages::header(stamp_ns, ""),
                    status: vec![status],
                }));
                self.next_diagnostics_ns = Some(next_second);
            }
            Some(_) => {}
        }
    }

    /// The counters as key/values, name "hodyn: pipeline"; WARN if samples were rejected since
    /// the last diagnostics message.
    pub fn diagnostic_status(&self) -> DiagnosticStatus {
        // By the configured input, not by `self.position`: the joint-state path is taken out of
        // `self` while it processes a sample, which is when periodic diagnostics are emitted.
        let joint_states = self.config.input_type == InputType::JointStates;
        let mode = match (&self.lambdas, self.smoothing) {
            _ if joint_states => "joint states (position estimator)".to_owned(),
            (_, Smoothing::Off) => "interpolation".to_owned(),
            (None, _) => format!("smoothing {} (choosing λ)", self.config.spline_smoothing),
            (Some(l), _) => format!("smoothing {} λ={l:?}", self.config.spline_smoothing),
        };
        let model = if self.robot.is_some() {
            "dynamics"
        } else {
            "spline-only"
        };
        self.counters.status(
            self.rejected_at_last_report,
            &self.joints,
            &format!("{mode}, {model}"),
            joint_states,
        )
    }
}
