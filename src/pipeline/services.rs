//! The services' logic (`~/evaluate`, `~/get_segments`, `~/reset`), bounded and never failing
//! on bad requests: those get `success = false` and a message naming the problem.
//!
//! Reply size: a reply must stay below DDS fragmentation trouble (docs/reliability.md: samples
//! over 64 KB have had bugs), so a request whose reply would exceed [`MAX_REPLY_BYTES`] of CDR is
//! refused; [`Pipeline::reply_limits`] says how many stamps / segments that allows for the
//! tracked joints (the 7-joint fixture arm with a model: 50–51 stamps, depending on the
//! frame_id length, and 702 segments).

use super::{Output, Pipeline, messages};
use crate::msgs::builtin_interfaces::msg::Time;
use crate::msgs::encode_cdr;
use crate::msgs::hodyn_msgs::msg::{HigherOrderTorques, Segment};
use crate::msgs::hodyn_msgs::srv::{
    Evaluate_Request, Evaluate_Response, GetSegments_Request, GetSegments_Response, Reset_Request,
    Reset_Response,
};

/// Largest CDR size of a service reply, bytes.
pub const MAX_REPLY_BYTES: usize = 60_000;

/// How much one request may ask for with the tracked joints.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReplyLimits {
    pub max_evaluate_stamps: usize,
    pub max_segments: usize,
}

/// Room for the reply's own fields (success, message, sequence lengths).
const REPLY_OVERHEAD_BYTES: usize = 1_024;

fn encoded_len<T: crate::msgs::RosMessage>(msg: &T) -> usize {
    // Encoding a plain message into memory cannot fail; count a failure as "too big".
    encode_cdr(msg).map_or(MAX_REPLY_BYTES, |b| b.len()) + 8
}

impl Pipeline {
    /// The request bounds for the current joints and model.
    pub fn reply_limits(&self) -> ReplyLimits {
        let n = self.joints.len().max(1);
        let header = messages::header(i64::MAX / 2, &self.frame_id);
        let d = vec![[0.0; 6]; n];
        let mut per_stamp = encoded_len(&messages::derivatives(header.clone(), &self.joints, &d));
        if let Some(robot) = &self.robot {
            let nb = robot.link_names.len();
            let energy = crate::dynamics::Output {
                effort: vec![0.0; robot.model.nq()],
                effort_first_derivative: vec![0.0; robot.model.nq()],
                effort_second_derivative: vec![0.0; robot.model.nq()],
                energy: [0.0; 4],
                energy_per_body: vec![[0.0; 4]; nb],
            };
            per_stamp += encoded_len(&robot.energies(header.clone(), &energy));
            per_stamp += encoded_len(&HigherOrderTorques {
                header: header.clone(),
                name: self.joints.clone(),
                effort: vec![0.0; n],
                effort_first_derivative: vec![0.0; n],
                effort_second_derivative: vec![0.0; n],
            });
        }
        let longest = self.joints.iter().map(String::len).max().unwrap_or(0);
        let per_segment = encoded_len(&Segment {
            joint: "x".repeat(longest),
            ..Segment::default()
        });
        let room = MAX_REPLY_BYTES - REPLY_OVERHEAD_BYTES;
        ReplyLimits {
            max_evaluate_stamps: room / per_stamp,
            max_segments: room / per_segment,
        }
    }

    /// `~/evaluate`: derivatives (+ energies, torques with a model) at every requested stamp
    /// (any order), each within the buffered range (settled window + provisional tail).
    /// Refused whole when a stamp is outside it or the reply would be too big.
    pub fn evaluate(&self, request: &Evaluate_Request) -> Evaluate_Response {
        let fail = |message: String| Evaluate_Response {
            success: false,
            message,
            ..Evaluate_Response::default()
        };
        let limits = self.reply_limits();
        if request.stamps.len() > limits.max_evaluate_stamps {
            return fail(format!(
                "{} stamps requested; at most {} per request for {} joints (replies stay under {} bytes)",
                request.stamps.len(),
                limits.max_evaluate_stamps,
                self.joints.len(),
                MAX_REPLY_BYTES
            ));
        }
        let position = self.position.as_ref();
        let range = match (position, &self.fit) {
            (Some(path), _) => path
                .range_ns()
                .ok_or("no segments yet: the estimate emits its first at the lag"),
            (None, Some(fit)) => fit
                .buffered_range_ns()
                .ok_or("no fit yet: too few samples for the end conditions"),
            (None, None) => Err("no fit yet: no samples accepted"),
        };
        let (start_ns, end_ns) = match range {
            Ok(range) => range,
            Err(message) => return fail(message.to_owned()),
        };
        let evaluate = |stamp_ns: i64, derivatives: &mut [crate::spline::Derivatives]| match (
            position, &self.fit,
        ) {
            (Some(path), _) => path.evaluate(stamp_ns, derivatives),
            (None, Some(fit)) => fit.evaluate(stamp_ns, derivatives).is_ok(),
            (None, None) => false,
        };
        let mut derivatives = vec![[0.0; 6]; self.joints.len()];
        let mut response = Evaluate_Response {
            success: true,
            ..Evaluate_Response::default()
        };
        // The model workspace is mutable; evaluate on a copy to keep `&self` (bounded: ≤ the
        // stamp limit evaluations per request).
        let mut robot = self.robot.as_ref().map(|r| r.clone_for_query());
        for (index, stamp) in request.stamps.iter().enumerate() {
            let stamp_ns = match super::validate::stamp_ns(stamp.sec, stamp.nanosec) {
                Ok(ns) => ns,
                Err(err) => return fail(format!("stamps[{index}]: {err}")),
            };
            if !evaluate(stamp_ns, &mut derivatives) {
                return fail(format!(
                    "stamps[{index}] = {} s is outside the buffered range [{}, {}] s",
                    seconds(stamp_ns),
                    seconds(start_ns),
                    seconds(end_ns)
                ));
            }
            if !super::validate::derivatives_finite(&derivatives) {
                return fail(format!("stamps[{index}]: the fit is not finite there"));
            }
            let header = messages::header(stamp_ns, &self.frame_id);
            response.derivatives.push(messages::derivatives(
                header.clone(),
                &self.joints,
                &derivatives,
            ));
            if let Some(robot) = robot.as_mut() {
                if !(robot.evaluate(&derivatives)
                    && super::validate::dynamics_finite(robot.output()))
                {
                    return fail(format!("stamps[{index}]: the dynamics refused the state"));
                }
                let dynamics = robot.output();
                response
                    .energies
                    .push(robot.energies(header.clone(), dynamics));
                response
                    .torques
                    .push(robot.torques(header, &self.joints, dynamics));
            }
        }
        response.message = format!("{} stamps", request.stamps.len());
        response
    }

    /// `~/get_segments`: the settled segments (final; the provisional tail is not included)
    /// overlapping [start, end] of the named joints (empty: all), oldest first, joints in
    /// tracked order within an interval.
    pub fn get_segments(&self, request: &GetSegments_Request) -> GetSegments_Response {
        let fail = |message: String| GetSegments_Response {
            success: false,
            message,
            segments: Vec::new(),
        };
        let (start_ns, end_ns) = match (
            super::validate::stamp_ns(request.start.sec, request.start.nanosec),
            super::validate::stamp_ns(request.end.sec, request.end.nanosec),
        ) {
            (Ok(a), Ok(b)) => (a, b),
            (Err(err), _) => return fail(format!("start: {err}")),
            (_, Err(err)) => return fail(format!("end: {err}")),
        };
        if end_ns < start_ns {
            return fail(format!(
                "end {} s is before start {} s",
                seconds(end_ns),
                seconds(start_ns)
            ));
        }
        let mut selected = Vec::with_capacity(request.joints.len());
        for name in &request.joints {
            match self.joints.iter().position(|j| j == name) {
                Some(index) if !selected.contains(&index) => selected.push(index),
                Some(_) => return fail(format!("joint `{name}` is requested twice")),
                None => {
                    return fail(format!(
                        "unknown joint `{name}` (tracked: {})",
                        self.joints.join(", ")
                    ));
                }
            }
        }
        if selected.is_empty() {
            selected = (0..self.joints.len()).collect();
        }
        selected.sort_unstable();
        let spans: Vec<crate::spline::stream::SpanRef<'_>> = match (&self.position, &self.fit) {
            (Some(path), _) => path.spans().collect(),
            (None, Some(fit)) => fit.settled_segments().collect(),
            (None, None) => Vec::new(),
        };
        if spans.is_empty() {
            return GetSegments_Response {
                success: true,
                message: "no segments yet".to_owned(),
                segments: Vec::new(),
            };
        }
        let overlapping = || {
            spans
                .iter()
                .filter(move |s| s.start_ns <= end_ns && s.start_ns + s.duration_ns >= start_ns)
        };
        let count = overlapping().count() * selected.len();
        let limit = self.reply_limits().max_segments;
        if count > limit {
            return fail(format!(
                "{count} segments in [{}, {}] s; at most {limit} per request (replies stay under {} bytes): ask for a shorter range",
                seconds(start_ns),
                seconds(end_ns),
                MAX_REPLY_BYTES
            ));
        }
        let mut segments = Vec::with_capacity(count);
        for span in overlapping() {
            for &j in &selected {
                segments.push(messages::segment(&self.joints[j], span, j));
            }
        }
        GetSegments_Response {
            success: true,
            message: format!("{} segments", segments.len()),
            segments,
        }
    }

    /// `~/reset`: ends the current fit (its held-back outputs come with the next `process` or
    /// `finish`) and starts the next one from the given positions and velocities. `name` maps to
    /// tracked joints (any order, a subset: unnamed joints carry their current q, q');
    /// `velocity` may be empty (zeros for the named joints).
    pub fn reset(&mut self, request: &Reset_Request) -> Reset_Response {
        let fail = |message: String| Reset_Response {
            success: false,
            message,
        };
        if self.joints.is_empty() {
            return fail("joints not known yet (no sample received and none configured)".into());
        }
        if request.position.len() != request.name.len() {
            return fail(format!(
                "{} names but {} positions",
                request.name.len(),
                request.position.len()
            ));
        }
        if !request.velocity.is_empty() && request.velocity.len() != request.name.len() {
            return fail(format!(
                "{} names but {} velocities (give none for zeros)",
                request.name.len(),
                request.velocity.len()
            ));
        }
        let mut targets = Vec::with_capacity(request.name.len());
        for (i, name) in request.name.iter().enumerate() {
            let Some(index) = self.joints.iter().position(|j| j == name) else {
                return fail(format!(
                    "unknown joint `{name}` (tracked: {})",
                    self.joints.join(", ")
                ));
            };
            if targets.iter().any(|&(k, _, _)| k == index) {
                return fail(format!("joint `{name}` appears twice"));
            }
            let position = request.position[i];
            let velocity = request.velocity.get(i).copied().unwrap_or(0.0);
            if !(position.is_finite() && velocity.is_finite()) {
                return fail(format!(
                    "joint `{name}`: position {position}, velocity {velocity} must be finite"
                ));
            }
            targets.push((index, position, velocity));
        }
        let mut pending = std::mem::take(&mut self.pending);
        let before = pending.len();
        if self.position.is_some() {
            self.position_reset(&targets, &mut pending);
            self.counters.outputs += (pending.len() - before) as u64;
            self.pending = pending;
            return Reset_Response {
                success: true,
                message: format!(
                    "estimate restarts at the next sample ({} joints set)",
                    request.name.len()
                ),
            };
        }
        self.end_fit(&mut pending);
        for (index, position, velocity) in targets {
            self.start_position[index] = position;
            self.start_velocity[index] = velocity;
        }
        if let Some(fit) = self.fit.as_mut() {
            // Values checked above; lengths match the tracked joints.
            let _ = fit.reset(&self.start_position, &self.start_velocity);
        }
        self.counters.resets += 1;
        // A sample held for a stamp jump becomes the first knot of the new fit.
        if let Some(held) = self.held.take() {
            self.frame_id = held.frame_id;
            if let Err(rejection) = self.accept(held.stamp_ns, &held.accelerations, &mut pending) {
                self.count_rejection(&rejection);
            }
        }
        self.counters.outputs += (pending.len() - before) as u64;
        self.pending = pending;
        Reset_Response {
            success: true,
            message: format!(
                "fit restarts at the next sample ({} joints set)",
                request.name.len()
            ),
        }
    }

    /// Outputs waiting for the next `process`/`finish` (after a reset).
    pub fn pending_outputs(&self) -> &[Output] {
        &self.pending
    }
}

/// A stamp as `sec.nanosec` for messages.
fn seconds(stamp_ns: i64) -> String {
    let t = Time::from_nanos(stamp_ns);
    format!("{}.{:09}", t.sec, t.nanosec)
}
