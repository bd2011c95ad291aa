//! Output messages from fitted derivatives and the dynamics: one builder per message type,
//! arrays in the tracked joint order. The `fill_*` forms overwrite a spent message of the same
//! type (see [`super::Pipeline::recycle`]) so the per-sample path reuses its buffers; they give
//! exactly the values of the allocating forms.

use crate::dynamics::{self, Data, JointDerivatives, Model};
use crate::msgs::builtin_interfaces::msg::Time;
use crate::msgs::hodyn_msgs::msg::{
    AccelerationEnergies, HigherOrderTorques, JointHigherDerivatives, Segment as SegmentMsg,
};
use crate::msgs::sensor_msgs::msg::JointState;
use crate::msgs::std_msgs::msg::Header;
use crate::spline::Derivatives;
use crate::spline::stream::SpanRef;

pub(super) fn header(stamp_ns: i64, frame_id: &str) -> Header {
    Header {
        stamp: Time::from_nanos(stamp_ns),
        frame_id: frame_id.to_owned(),
    }
}

fn fill_header(header: &mut Header, stamp_ns: i64, frame_id: &str) {
    header.stamp = Time::from_nanos(stamp_ns);
    header.frame_id.clear();
    header.frame_id.push_str(frame_id);
}

/// `out` ← `values`, reusing its buffer.
fn fill(out: &mut Vec<f64>, values: impl Iterator<Item = f64>) {
    out.clear();
    out.extend(values);
}

pub(super) fn fill_derivatives(
    m: &mut JointHigherDerivatives,
    stamp_ns: i64,
    frame_id: &str,
    joints: &[String],
    d: &[Derivatives],
) {
    fill_header(&mut m.header, stamp_ns, frame_id);
    fill_names(&mut m.name, joints);
    fill(&mut m.position, d.iter().map(|x| x[0]));
    fill(&mut m.velocity, d.iter().map(|x| x[1]));
    fill(&mut m.acceleration, d.iter().map(|x| x[2]));
    fill(&mut m.jerk, d.iter().map(|x| x[3]));
    fill(&mut m.snap, d.iter().map(|x| x[4]));
    fill(&mut m.crackle, d.iter().map(|x| x[5]));
}

/// JointState without effort; the caller fills `effort` (empty when spline-only).
pub(super) fn fill_joint_state(
    m: &mut JointState,
    stamp_ns: i64,
    frame_id: &str,
    joints: &[String],
    d: &[Derivatives],
) {
    fill_header(&mut m.header, stamp_ns, frame_id);
    fill_names(&mut m.name, joints);
    fill(&mut m.position, d.iter().map(|x| x[0]));
    fill(&mut m.velocity, d.iter().map(|x| x[1]));
    m.effort.clear();
}

/// Entry `index` of `out` ← the segment of `joint` in `span`: overwrites a spent entry or
/// appends (the caller truncates to the entries used).
pub(super) fn fill_segment(
    out: &mut Vec<SegmentMsg>,
    index: usize,
    joint: &str,
    span: &SpanRef<'_>,
    joint_index: usize,
) {
    let start = Time::from_nanos(span.start_ns);
    let duration = span.duration_ns as f64 * 1e-9;
    let coefficients = span.coefficients[joint_index];
    match out.get_mut(index) {
        Some(m) => {
            m.joint.clear();
            m.joint.push_str(joint);
            m.start = start;
            m.duration = duration;
            m.coefficients = coefficients;
        }
        None => out.push(SegmentMsg {
            joint: joint.to_owned(),
            start,
            duration,
            coefficients,
        }),
    }
}

/// `out` ← `names`, reusing the buffers of the strings already there.
fn fill_names(out: &mut Vec<String>, names: &[String]) {
    out.truncate(names.len());
    let reused = out.len();
    for (o, name) in out.iter_mut().zip(names) {
        o.clone_from(name);
    }
    out.extend_from_slice(&names[reused..]);
}

pub(super) fn derivatives(
    header: Header,
    joints: &[String],
    d: &[Derivatives],
) -> JointHigherDerivatives {
    let order = |k: usize| d.iter().map(|x| x[k]).collect::<Vec<f64>>();
    JointHigherDerivatives {
        header,
        name: joints.to_vec(),
        position: order(0),
        velocity: order(1),
        acceleration: order(2),
        jerk: order(3),
        snap: order(4),
        crackle: order(5),
    }
}

pub(super) fn segment(joint: &str, span: &SpanRef<'_>, joint_index: usize) -> SegmentMsg {
    SegmentMsg {
        joint: joint.to_owned(),
        start: Time::from_nanos(span.start_ns),
        duration: span.duration_ns as f64 * 1e-9,
        coefficients: span.coefficients[joint_index],
    }
}

/// The robot model, its workspace and the map between tracked and model joint order.
pub(super) struct Robot {
    pub model: Model,
    data: Data,
    /// Model coordinate of tracked joint k.
    pub model_index: Vec<usize>,
    pub link_names: Vec<String>,
    /// q, q', q'', q''', q'''' in model order.
    scratch: [Vec<f64>; 5],
}

impl Robot {
    pub fn new(model: Model, tracked: &[String]) -> Result<Self, (Vec<String>, Vec<String>)> {
        let names = model.joint_names().to_vec();
        let model_index: Option<Vec<usize>> = tracked
            .iter()
            .map(|j| names.iter().position(|n| n == j))
            .collect();
        let model_index = match model_index {
            Some(index) if index.len() == names.len() => index,
            _ => return Err((tracked.to_vec(), names)),
        };
        let nq = model.nq();
        Ok(Self {
            data: Data::new(&model),
            link_names: model.bodies().iter().map(|b| b.link_name.clone()).collect(),
            model_index,
            scratch: std::array::from_fn(|_| vec![0.0; nq]),
            model,
        })
    }

    /// Efforts and energies at one instant from the tracked joints' derivatives, into
    /// [`output`](Self::output); false if the dynamics refused them (non-finite values).
    pub fn evaluate(&mut self, d: &[Derivatives]) -> bool {
        for (k, x) in d.iter().enumerate() {
            let m = self.model_index[k];
            for (order, column) in self.scratch.iter_mut().enumerate() {
                column[m] = x[order];
            }
        }
        let [q, qd, qdd, qddd, qdddd] = &self.scratch;
        let x = JointDerivatives {
            q,
            qd,
            qdd,
            qddd,
            qdddd,
        };
        dynamics::evaluate(&self.model, &mut self.data, &x).is_ok()
    }

    /// The last [`evaluate`](Self::evaluate)'s results.
    pub fn output(&self) -> &dynamics::Output {
        self.data.output()
    }

    /// A copy with its own workspace, for queries that must not touch the live one.
    pub fn clone_for_query(&self) -> Self {
        Self {
            model: self.model.clone(),
            data: Data::new(&self.model),
            model_index: self.model_index.clone(),
            link_names: self.link_names.clone(),
            scratch: self.scratch.clone(),
        }
    }

    pub fn tracked(&self, model_order: &[f64]) -> Vec<f64> {
        self.model_index.iter().map(|&m| model_order[m]).collect()
    }

    pub fn energies(&self, header: Header, out: &dynamics::Output) -> AccelerationEnergies {
        let per = |k: usize| {
            out.energy_per_body
                .iter()
                .map(|e| e[k])
                .collect::<Vec<f64>>()
        };
        AccelerationEnergies {
            header,
            kinetic: out.energy[0],
            first_order: out.energy[1],
            second_order: out.energy[2],
            third_order: out.energy[3],
            link_name: self.link_names.clone(),
            kinetic_per_link: per(0),
            first_order_per_link: per(1),
            second_order_per_link: per(2),
            third_order_per_link: per(3),
        }
    }

    pub fn torques(
        &self,
        header: Header,
        joints: &[String],
        out: &dynamics::Output,
    ) -> HigherOrderTorques {
        HigherOrderTorques {
            header,
            name: joints.to_vec(),
            effort: self.tracked(&out.effort),
            effort_first_derivative: self.tracked(&out.effort_first_derivative),
            effort_second_derivative: self.tracked(&out.effort_second_derivative),
        }
    }

    /// [`energies`](Self::energies) into a spent message.
    pub fn fill_energies(
        &self,
        m: &mut AccelerationEnergies,
        stamp_ns: i64,
        frame_id: &str,
        out: &dynamics::Output,
    ) {
        fill_header(&mut m.header, stamp_ns, frame_id);
        m.kinetic = out.energy[0];
        m.first_order = out.energy[1];
        m.second_order = out.energy[2];
        m.third_order = out.energy[3];
        fill_names(&mut m.link_name, &self.link_names);
        let per = &out.energy_per_body;
        fill(&mut m.kinetic_per_link, per.iter().map(|e| e[0]));
        fill(&mut m.first_order_per_link, per.iter().map(|e| e[1]));
        fill(&mut m.second_order_per_link, per.iter().map(|e| e[2]));
        fill(&mut m.third_order_per_link, per.iter().map(|e| e[3]));
    }

    /// [`torques`](Self::torques) into a spent message.
    pub fn fill_torques(
        &self,
        m: &mut HigherOrderTorques,
        stamp_ns: i64,
        frame_id: &str,
        joints: &[String],
        out: &dynamics::Output,
    ) {
        fill_header(&mut m.header, stamp_ns, frame_id);
        fill_names(&mut m.name, joints);
        for (to, from) in [
            (&mut m.effort, &out.effort),
            (&mut m.effort_first_derivative, &out.effort_first_derivative),
            (
                &mut m.effort_second_derivative,
                &out.effort_second_derivative,
            ),
        ] {
            fill(to, self.model_index.iter().map(|&k| from[k]));
        }
    }
}
