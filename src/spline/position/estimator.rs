//! The streaming estimator: a fixed-lag smoother per joint, consistent-pass Hermite segments.

use nalgebra::Matrix3;

use super::super::segment::{Derivatives, evaluate_local};
use super::config::PositionConfig;
use super::error::PositionError;
use super::lagged::{LaggedJoint, Prepared};
use super::model::{JointModel, State, hermite};
use super::start::{BlockPosterior, BlockSamples, StartKind, block_knots, solve_block};
use super::window::{Span, SpanWindow};

/// Seconds per nanosecond.
const S_PER_NS: f64 = 1e-9;

/// How a (re)start conditions the first knot after it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Start<'a> {
    /// Nothing known (the smoothing spline; velocity-only joints start at position 0).
    Diffuse,
    /// The state (q, q', q'') of every joint at the first knot, known exactly.
    Known(&'a [State]),
}

/// What one push did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PushOutcome {
    /// Whether the estimate exists yet (the start block is complete).
    pub ready: bool,
    /// Segments emitted by this push (the newest in the window): 0 or 1, more only when the
    /// start block completes with a lag shorter than the block.
    pub emitted: usize,
}

/// Quintic smoothing spline through joint positions and/or velocities, streaming.
///
/// Each push costs O(L · joints) multiply-adds (L the lag in samples) and allocates nothing.
/// A segment [t_{e−1}, t_e] is emitted when knot e is `lag_samples` behind the newest: the
/// quintic Hermite of the smoothed (q, q', q'') of both knots from that one pass, so its jerk
/// and snap are those of that pass's smoothing spline. Emitted segments never change.
#[derive(Debug, Clone)]
pub struct PositionEstimator {
    config: PositionConfig,
    models: Vec<JointModel>,
    capacity: usize,
    joints: Vec<LaggedJoint>,
    stamps_ns: Vec<i64>,
    /// Knots since the last (re)start.
    knots: usize,
    /// Knots the start block needs.
    block_knots: usize,
    starts: Vec<StartKind>,
    block: Vec<BlockSamples>,
    prepared: Vec<Option<Prepared>>,
    posteriors: Vec<Option<BlockPosterior>>,
    window: SpanWindow,
    emitted_now: usize,
    /// Knot index of the newest emitted segment's end.
    emitted_to: usize,
    lagged: Vec<Derivatives>,
    lagged_stamp_ns: Option<i64>,
    last_stamp_ns: Option<i64>,
    finished: bool,
}

impl PositionEstimator {
    /// A validated estimator, started diffuse.
    pub fn new(config: PositionConfig) -> Result<Self, PositionError> {
        config.validate()?;
        let joints = config.joints();
        let models: Vec<JointModel> = (0..joints).map(|j| config.model(j)).collect();
        let capacity = (config.lag_samples + 2).max(super::start::MAX_BLOCK);
        let mut estimator = Self {
            window: SpanWindow::new(joints, config.window),
            models,
            capacity,
            joints: (0..joints).map(|_| LaggedJoint::new(capacity)).collect(),
            stamps_ns: vec![0; capacity],
            knots: 0,
            block_knots: 0,
            starts: vec![StartKind::Diffuse; joints],
            block: vec![BlockSamples::default(); joints],
            prepared: vec![None; joints],
            posteriors: vec![None; joints],
            emitted_now: 0,
            emitted_to: 0,
            lagged: vec![[0.0; 6]; joints],
            lagged_stamp_ns: None,
            last_stamp_ns: None,
            finished: false,
            config,
        };
        estimator.restart(Start::Diffuse)?;
        Ok(estimator)
    }

    /// The configuration.
    pub fn config(&self) -> &PositionConfig {
        &self.config
    }

    /// Joints estimated.
    pub fn joint_count(&self) -> usize {
        self.models.len()
    }

    /// The model (σ, Q_c) of `joint`.
    pub fn model(&self, joint: usize) -> Option<&JointModel> {
        self.models.get(joint)
    }

    /// Starts afresh at the next sample (after a gap: the caller decides when). Emitted
    /// segments stay in the window; stamps must still increase. On error nothing changes.
    pub fn restart(&mut self, start: Start<'_>) -> Result<(), PositionError> {
        if let Start::Known(states) = start {
            if states.len() != self.joint_count() {
                return Err(PositionError::WrongCount {
                    what: "start states",
                    expected: self.joint_count(),
                    found: states.len(),
                });
            }
            if let Some((joint, state)) = states
                .iter()
                .enumerate()
                .find(|(_, s)| s.iter().any(|v| !v.is_finite()))
            {
                return Err(PositionError::NonFiniteStart {
                    joint,
                    state: *state,
                });
            }
        }
        for (j, kind) in self.starts.iter_mut().enumerate() {
            *kind = match start {
                Start::Diffuse => StartKind::Diffuse,
                Start::Known(states) => StartKind::Known(states[j]),
            };
        }
        self.block_knots = block_knots(&self.models[0], &self.starts[0]);
        self.knots = 0;
        self.emitted_to = 0;
        self.emitted_now = 0;
        self.lagged_stamp_ns = None;
        self.finished = false;
        Ok(())
    }

    /// Adds one sample: `stamp_ns` strictly after the previous sample (also across restarts);
    /// `positions` with one value per joint if positions are measured, else empty; the same for
    /// `velocities`. On error nothing changes.
    pub fn push(
        &mut self,
        stamp_ns: i64,
        positions: &[f64],
        velocities: &[f64],
    ) -> Result<PushOutcome, PositionError> {
        self.validate_sample(stamp_ns, positions, velocities)?;
        let sample = |values: &[f64], j: usize| values.get(j).copied().unwrap_or(0.0);
        let index = self.knots;
        let interval_s = match self.last_stamp_ns {
            Some(previous) if index > 0 => {
                (i128::from(stamp_ns) - i128::from(previous)) as f64 * S_PER_NS
            }
            _ => 0.0,
        };
        if index < self.block_knots {
            for (j, block) in self.block.iter_mut().enumerate() {
                block.knots = index + 1;
                block.positions[index] = sample(positions, j);
                block.velocities[index] = sample(velocities, j);
                if index > 0 {
                    block.intervals_s[index - 1] = interval_s;
                }
            }
            if index + 1 == self.block_knots {
                self.complete_block(stamp_ns)?;
            }
        } else {
            for j in 0..self.joint_count() {
                let prepared = self.joints[j].prepare(
                    &self.models[j],
                    interval_s,
                    sample(positions, j),
                    sample(velocities, j),
                );
                if prepared.is_none() {
                    return Err(PositionError::NumericalOverflow {
                        joint: j,
                        stamp_ns,
                        interval_s,
                    });
                }
                self.prepared[j] = prepared;
            }
            let slot = index % self.capacity;
            for (joint, prepared) in self.joints.iter_mut().zip(&self.prepared) {
                if let Some(prepared) = prepared {
                    joint.commit(prepared, slot);
                }
            }
        }
        self.stamps_ns[index % self.capacity] = stamp_ns;
        self.last_stamp_ns = Some(stamp_ns);
        self.knots += 1;
        self.emitted_now = 0;
        if self.knots >= self.block_knots {
            let newest = self.knots - 1;
            while newest > self.config.lag_samples + self.emitted_to {
                self.emit(self.emitted_to + 1);
            }
        }
        Ok(PushOutcome {
            ready: self.ready(),
            emitted: self.emitted_now,
        })
    }

    /// Emits every segment up to the newest knot from the current pass (the end of a record:
    /// with no later samples these are final too), then refuses pushes until a restart.
    /// Returns the number of segments emitted.
    pub fn finish(&mut self) -> usize {
        self.emitted_now = 0;
        if self.ready() {
            while self.emitted_to + 1 < self.knots {
                self.emit(self.emitted_to + 1);
            }
        }
        self.finished = true;
        self.emitted_now
    }

    /// Whether the estimate exists (the start block is complete).
    pub fn ready(&self) -> bool {
        self.knots >= self.block_knots && self.knots > 0
    }

    /// Knots since the last (re)start.
    pub fn knot_count(&self) -> usize {
        self.knots
    }

    /// Stamp and derivatives q … q''''' of every joint at the end of the newest emitted
    /// segment (the knot `lag_samples` behind the newest sample).
    pub fn lagged(&self) -> Option<(i64, &[Derivatives])> {
        self.lagged_stamp_ns.map(|stamp| (stamp, &self.lagged[..]))
    }

    /// The emitted segments in the window, oldest first.
    pub fn segments(&self) -> impl DoubleEndedIterator<Item = Span<'_>> + ExactSizeIterator {
        self.window.iter()
    }

    /// The segments emitted by the last push or finish, oldest first.
    pub fn newly_emitted(&self) -> impl Iterator<Item = Span<'_>> {
        let skip = self.window.len() - self.emitted_now.min(self.window.len());
        self.window.iter().skip(skip)
    }

    /// The current smoothed state of `joint` at the knot `lag` samples behind the newest
    /// (0 = the filter estimate), if it is still held.
    pub fn state_at_lag(&self, joint: usize, lag: usize) -> Option<State> {
        let j = self.joints.get(joint)?;
        let held = self.ready() && lag < self.knots && lag < self.capacity;
        held.then(|| j.mean((self.knots - 1 - lag) % self.capacity))
    }

    /// Cross-covariance of the state `lag` samples back with the newest state (diagnostics).
    pub fn cross_covariance_at_lag(&self, joint: usize, lag: usize) -> Option<Matrix3<f64>> {
        let j = self.joints.get(joint)?;
        let held = self.ready() && lag < self.knots && lag < self.capacity;
        held.then(|| j.cross((self.knots - 1 - lag) % self.capacity))
    }

    fn validate_sample(
        &self,
        stamp_ns: i64,
        positions: &[f64],
        velocities: &[f64],
    ) -> Result<(), PositionError> {
        let measured = self.config.measured;
        let joints = self.joint_count();
        for (what, values, used) in [
            ("positions", positions, measured.position()),
            ("velocities", velocities, measured.velocity()),
        ] {
            let expected = if used { joints } else { 0 };
            if values.len() != expected {
                return Err(PositionError::WrongCount {
                    what,
                    expected,
                    found: values.len(),
                });
            }
            if let Some((joint, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(PositionError::NonFiniteSample {
                    what,
                    joint,
                    stamp_ns,
                    value,
                });
            }
        }
        if self.finished {
            return Err(PositionError::Finished);
        }
        if let Some(previous_ns) = self.last_stamp_ns
            && stamp_ns <= previous_ns
        {
            return Err(PositionError::NonIncreasingStamp {
                previous_ns,
                stamp_ns,
            });
        }
        Ok(())
    }

    /// Solves the start block of every joint; stores the states only if all succeed.
    fn complete_block(&mut self, stamp_ns: i64) -> Result<(), PositionError> {
        let last = self.block_knots - 1;
        for j in 0..self.joint_count() {
            self.posteriors[j] = solve_block(&self.models[j], &self.starts[j], &self.block[j]);
            if self.posteriors[j].is_none() {
                let min_interval_s = self.block[j].intervals_s[..last]
                    .iter()
                    .copied()
                    .fold(f64::INFINITY, f64::min);
                return Err(PositionError::SingularStart {
                    joint: j,
                    stamp_ns,
                    min_interval_ns: (min_interval_s / S_PER_NS).round() as i64,
                });
            }
        }
        for (joint, posterior) in self.joints.iter_mut().zip(&self.posteriors) {
            if let Some(posterior) = posterior {
                for k in 0..=last {
                    joint.set_slot(k, &posterior.means[k], &posterior.cross[k]);
                }
                joint.set_newest(&posterior.means[last], &posterior.cross[last]);
            }
        }
        Ok(())
    }

    /// Emits segment [t_{e−1}, t_e] of every joint from the current pass.
    fn emit(&mut self, end_knot: usize) {
        let (a, b) = ((end_knot - 1) % self.capacity, end_knot % self.capacity);
        let (start_ns, end_ns) = (self.stamps_ns[a], self.stamps_ns[b]);
        let h = (i128::from(end_ns) - i128::from(start_ns)) as f64 * S_PER_NS;
        let coefficients = self.window.push(start_ns, end_ns - start_ns);
        for ((joint, c), lagged) in self
            .joints
            .iter()
            .zip(coefficients.iter_mut())
            .zip(self.lagged.iter_mut())
        {
            *c = hermite(&joint.mean(a), &joint.mean(b), h);
            *lagged = evaluate_local(c, h);
        }
        self.emitted_to = end_knot;
        self.emitted_now += 1;
        self.lagged_stamp_ns = Some(end_ns);
    }
}
