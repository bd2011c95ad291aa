//! The sample sequence: validation of one sample, the stamp-jump (gap) rule, knots pushed into
//! the fit, smoothing's initial block and the end of a fit (docs/design.md#gaps-and-validation,
//! docs/design.md#output-timing).

use super::*;

impl Pipeline {
    pub(super) fn process_valid(
        &mut self,
        input: &JointAccelerations,
        out: &mut Vec<Output>,
    ) -> Result<(), Rejection> {
        let stamp_ns = validate::stamp_ns(input.header.stamp.sec, input.header.stamp.nanosec)?;
        if self.joints.is_empty() {
            // The first valid message names the joints: they must be distinct (map_joints
            // assumes distinct tracked names).
            if let Some(joint) = input
                .name
                .iter()
                .enumerate()
                .find_map(|(i, n)| input.name[..i].contains(n).then(|| n.clone()))
                && input.name.len() == input.acceleration.len()
            {
                return Err(Rejection::DuplicateJoint { joint });
            }
            validate::map_joints(
                &input.name,
                &input.name,
                &input.acceleration,
                self.config.input_max_abs_acceleration,
                &mut self.order,
            )?;
            self.adopt_joints(input.name.clone());
        }
        validate::map_joints(
            &self.joints,
            &input.name,
            &input.acceleration,
            self.config.input_max_abs_acceleration,
            &mut self.order,
        )?;
        self.after_last_stamp(stamp_ns)?;
        self.accelerations.clear();
        self.accelerations
            .extend(self.order.iter().map(|&i| input.acceleration[i]));

        if let Some(held) = self.held.take()
            && self.held_jump_is_real(held.stamp_ns, stamp_ns)
        {
            self.accept_jump(held, out)?;
            self.after_last_stamp(stamp_ns)?;
        }
        if self.beyond_max_gap(stamp_ns) {
            self.held = Some(Held {
                stamp_ns,
                accelerations: self.accelerations.clone(),
                frame_id: input.header.frame_id.clone(),
            });
            return Ok(());
        }
        if self.frame_id != input.header.frame_id {
            self.frame_id.clone_from(&input.header.frame_id);
        }
        let accelerations = std::mem::take(&mut self.accelerations);
        let result = self.accept(stamp_ns, &accelerations, out);
        self.accelerations = accelerations;
        result
    }

    /// A held jump turned out real: end the old fit, start a new one at the held sample.
    pub(super) fn accept_jump(
        &mut self,
        held: Held,
        out: &mut Vec<Output>,
    ) -> Result<(), Rejection> {
        self.end_fit(out);
        self.counters.gap_restarts += 1;
        self.frame_id = held.frame_id;
        self.accept(held.stamp_ns, &held.accelerations, out)
    }

    pub(super) fn accept(
        &mut self,
        stamp_ns: i64,
        accelerations: &[f64],
        out: &mut Vec<Output>,
    ) -> Result<(), Rejection> {
        if self.smoothing != Smoothing::Off && self.lambdas.is_none() {
            self.block.push((stamp_ns, accelerations.to_vec()));
            self.counters.accepted += 1;
            self.last_stamp_ns = Some(stamp_ns);
            if self.block.len() >= fit::SMOOTHING_BLOCK_SAMPLES {
                self.start_smoothing(out);
            }
            self.diagnostics_due(stamp_ns, out);
            return Ok(());
        }
        self.push_knot(stamp_ns, accelerations, out)?;
        self.counters.accepted += 1;
        self.last_stamp_ns = Some(stamp_ns);
        self.diagnostics_due(stamp_ns, out);
        Ok(())
    }

    /// Chooses λ from the block and fits the block's samples.
    pub(super) fn start_smoothing(&mut self, out: &mut Vec<Output>) {
        let block = std::mem::take(&mut self.block);
        let Some(&(first_ns, _)) = block.first() else {
            return;
        };
        let knots_s: Vec<f64> = block
            .iter()
            .map(|(t, _)| (t - first_ns) as f64 * 1e-9)
            .collect();
        let per_joint: Vec<Vec<f64>> = (0..self.joints.len())
            .map(|j| block.iter().map(|(_, a)| a[j]).collect())
            .collect();
        let lambdas = lambda_from_initial_block(&knots_s, &per_joint, self.smoothing)
            .unwrap_or_else(|_| vec![0.0; self.joints.len()]);
        self.counters.smoothing_lambdas.clone_from(&lambdas);
        self.lambdas = Some(lambdas);
        for (stamp_ns, accelerations) in &block {
            if let Err(rejection) = self.push_knot(*stamp_ns, accelerations, out) {
                self.count_rejection(&rejection);
            }
        }
    }

    pub(super) fn push_knot(
        &mut self,
        stamp_ns: i64,
        accelerations: &[f64],
        out: &mut Vec<Output>,
    ) -> Result<(), Rejection> {
        let fit_error = |message: String| Rejection::FitError { message };
        if self.fit.is_none() {
            let stream = fit::stream_config(
                &self.config,
                self.smoothing,
                &self.start_position,
                &self.start_velocity,
            );
            self.fit = Some(fit::new_fit(stream, self.lambdas.as_deref()).map_err(fit_error)?);
        }
        let Some(fit) = self.fit.as_mut() else {
            return Ok(());
        };
        let outcome = fit
            .push(stamp_ns, accelerations)
            .map_err(|e| fit_error(e.to_string()))?;
        if self.grid_period_ns > 0 && self.next_grid_ns.is_none() {
            self.next_grid_ns = Some(ceil_to_grid(stamp_ns, self.grid_period_ns));
        }
        self.knot_stamps.push_back(stamp_ns);
        self.counters.settle_lag_knots =
            fit.knot_count() - fit.settled_knot_count().min(fit.knot_count());
        self.counters.forced_settles = fit.forced_settle_count();
        if let fit::Solver::Smoothed(s) = fit.solver() {
            self.counters.fit_residual_rms = s.residual_rms();
        }
        if outcome.ready {
            let lag = self.config.spline_lag_samples;
            if self.grid_period_ns == 0 {
                while self.knot_stamps.len() > lag {
                    if let Some(stamp) = self.knot_stamps.pop_front() {
                        self.emit_at(stamp, out);
                    }
                }
            } else if self.knot_stamps.len() > lag {
                let lagged_ns = self.knot_stamps[self.knot_stamps.len() - 1 - lag];
                self.emit_grid_upto(lagged_ns, out);
                while self.knot_stamps.len() > lag + 1 {
                    self.knot_stamps.pop_front();
                }
            }
        }
        self.emit_segments(outcome.newly_settled, out);
        Ok(())
    }

    /// Ends the current fit: emits its held-back outputs and segments, takes q, q' of its last
    /// knot as the start of the next fit, and readies the stream for it.
    pub(super) fn end_fit(&mut self, out: &mut Vec<Output>) {
        if self.smoothing != Smoothing::Off && self.lambdas.is_none() && !self.block.is_empty() {
            self.start_smoothing(out);
        }
        let Some(fit) = self.fit.as_mut() else {
            return;
        };
        let ready = fit.knot_count() >= fit.solver().min_knots();
        let knots = fit.knot_count();
        let newest_ns = self.last_stamp_ns;
        let settled = fit.finish();
        if ready {
            if self.grid_period_ns == 0 {
                while let Some(stamp) = self.knot_stamps.pop_front() {
                    self.emit_at(stamp, out);
                }
            } else if let Some(newest) = newest_ns {
                self.emit_grid_upto(newest, out);
            }
            self.emit_segments(settled, out);
            if let (Some(fit), Some(newest)) = (&self.fit, newest_ns)
                && fit.evaluate(newest, &mut self.derivatives).is_ok()
            {
                for (j, d) in self.derivatives.iter().enumerate() {
                    self.start_position[j] = d[0];
                    self.start_velocity[j] = d[1];
                }
            }
        } else {
            self.counters.unfitted_samples += knots as u64;
        }
        self.knot_stamps.clear();
        self.next_grid_ns = None;
        if let Some(fit) = self.fit.as_mut() {
            // Lengths match by construction and values are finite (they came from the fit).
            let _ = fit.reset(&self.start_position, &self.start_velocity);
        }
    }
}

impl Pipeline {
    /// Judges a held stamp by the next valid sample's `stamp_ns` (the rule of
    /// docs/design.md#gaps-and-validation, the same for both input types): `true` if the jump
    /// was real (the caller restarts at the held sample); `false` if the held stamp was an
    /// outlier, counted and deferred here.
    pub(super) fn held_jump_is_real(&mut self, held_ns: i64, stamp_ns: i64) -> bool {
        let previous_ns = self.last_stamp_ns.unwrap_or(held_ns);
        let confirms = stamp_ns > held_ns && stamp_ns - held_ns <= self.max_gap_ns;
        let continues_old = stamp_ns - previous_ns <= self.max_gap_ns;
        if !confirms && continues_old {
            let outlier = Rejection::StampOutlier {
                stamp_ns: held_ns,
                previous_ns,
            };
            self.count_rejection(&outlier);
            self.deferred = Some(outlier);
            return false;
        }
        true
    }

    /// A sample's stamp must come after the last accepted one.
    pub(super) fn after_last_stamp(&self, stamp_ns: i64) -> Result<(), Rejection> {
        match self.last_stamp_ns {
            Some(previous_ns) if stamp_ns <= previous_ns => Err(Rejection::StampNotIncreasing {
                stamp_ns,
                previous_ns,
            }),
            _ => Ok(()),
        }
    }

    /// Whether `stamp_ns` lies more than `input.max_gap` after the last accepted stamp (such a
    /// sample is held until the next one tells whether the jump was real).
    pub(super) fn beyond_max_gap(&self, stamp_ns: i64) -> bool {
        self.last_stamp_ns
            .is_some_and(|previous_ns| stamp_ns - previous_ns > self.max_gap_ns)
    }
}

/// The first multiple of `period_ns` at or after `stamp_ns`.
pub(super) fn ceil_to_grid(stamp_ns: i64, period_ns: i64) -> i64 {
    let floor = stamp_ns.div_euclid(period_ns) * period_ns;
    if floor == stamp_ns {
        floor
    } else {
        floor + period_ns
    }
}
