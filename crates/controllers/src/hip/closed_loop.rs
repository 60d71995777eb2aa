//! The closed-loop run: integration, FSM updates between steps, records.

use std::ops::Range;

use hiprobot_dynamics::RobotModel;
use hiprobot_dynamics::ground::GroundContact;
use hiprobot_dynamics::simulate::{ClosedLoopSystem, ControlLaw, SensedState, StateLayout};
use nalgebra::Vector4;

use crate::fsm::GaitState;

use super::controller::{SwitchedController, UNCONTROLLED_ATOL};
use super::integration::{Integration, Tolerances};
use crate::knee_drive::DriveSample;

/// One recorded instant of [`simulate_closed_loop`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LoopSample {
    /// Time (s).
    pub t_s: f64,
    /// q1..q4 (m, rad, rad, rad).
    pub q: [f64; 4],
    /// q1'..q4'.
    pub qd: [f64; 4],
    /// Control u1..u4 (N, N m, N m, N m).
    pub u: [f64; 4],
    /// Vertical ground force on the heel (N).
    pub heel_vertical_n: f64,
    /// Vertical ground force on the toe (N).
    pub toe_vertical_n: f64,
    /// Actuator work per joint since the start, `∫ u_i q_i' dt` (J).
    pub actuator_work_j: [f64; 4],
    /// FSM state.
    pub state: GaitState,
    /// The controller's knee energy split accumulators (J): robot dynamics,
    /// vertical ground force, horizontal ground force, switching windows.
    pub knee_split_j: [f64; 4],
    /// What the knee drive did (`None` with the ideal torque source).
    #[serde(default)]
    pub drive: Option<DriveSample>,
}

/// Integration and recording settings of [`simulate_closed_loop`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LoopSettings {
    /// Time between recorded samples (s); the integrator lands on every one.
    pub record_interval_s: f64,
    /// Number of record intervals (samples recorded: this + 1).
    pub records: usize,
    /// Fixed ROS2 steps or an error-controlled W-method.
    pub integration: Integration,
    /// Stop early (returning the samples so far) when q4 moves more than
    /// this between consecutive recorded samples: the thesis' divergence rule
    /// (§5.5), checked during the run so a diverged candidate costs little.
    pub stop_on_ankle_jump_rad: Option<f64>,
}

/// Integrator work of one [`simulate_closed_loop`] run.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LoopStats {
    /// Accepted steps.
    pub accepted_steps: usize,
    /// Rejected steps (adaptive only).
    pub rejected_steps: usize,
    /// Right-hand-side evaluations (including Jacobian columns).
    pub rhs_calls: usize,
    /// Jacobian evaluations.
    pub jacobians: usize,
    /// Smallest accepted step (s).
    pub min_step_s: f64,
    /// The stride was integrated again with ROS2 after ROS34PW2 failed
    /// ([`Tolerances::ros2_fallback`]); the other fields count that run.
    #[serde(default)]
    pub fell_back_to_ros2: bool,
}

/// Simulates the robot `model` on `contact` under `controller` with a
/// linearly implicit W-method ([`ode::Ros2`], [`ode::AdaptiveRosenbrock`]) on
/// the `hiprobot-dynamics` closed-loop system (robot, contact states, energy
/// accumulators, compensator `z`), recording every
/// [`LoopSettings::record_interval_s`]. The FSM is updated after every
/// accepted step; an FSM switch refreshes the Jacobian. The Jacobian skips
/// the energy accumulators' columns (they feed nothing back, so those
/// columns are zero).
///
/// # Errors
/// [`crate::ControlError::Simulation`] when the state becomes non-finite
/// (divergence), the adaptive step budget runs out or the step collapses, or
/// a setting is invalid.
pub fn simulate_closed_loop<C: GroundContact>(
    model: &RobotModel,
    contact: &C,
    controller: &mut SwitchedController<'_>,
    t0_s: f64,
    q0: &Vector4<f64>,
    qd0: &Vector4<f64>,
    settings: &LoopSettings,
) -> Result<(Vec<LoopSample>, LoopStats), crate::ControlError> {
    validate_settings(settings)?;
    let (mut y, layout) = {
        let sys = ClosedLoopSystem::new(model, contact, &*controller);
        let y = sys.initial_state(t0_s, q0, qd0).map_err(|e| {
            crate::ControlError::InvalidReference { reason: format!("initial state: {e}") }
        })?;
        (y, sys.layout())
    };
    if controller.physics().timing.period_s().is_some()
        && matches!(settings.integration, Integration::Fixed { .. })
    {
        return Err(invalid_setting(
            "integration",
            0.0,
            "a sampled-data controller needs error-controlled integration between samples",
        ));
    }
    let sampled = controller.physics().timing.period_s().is_some();
    let mut run = LoopRun::new(model, contact, layout, settings, sampled, controller);
    // A sampled controller's first tick is at t0.
    let first = if sampled { Update::Sample } else { Update::None };
    if let (Some(s), _) = run.observe(t0_s, &y, controller, first, true) {
        run.out.push(s);
    }
    let stats = match settings.integration {
        Integration::Fixed { substeps, jacobian_every } => {
            run.fixed(controller, t0_s, &mut y, substeps, jacobian_every)?
        }
        Integration::Adaptive(tol) => run.adaptive(controller, t0_s, &y, tol)?,
    };
    Ok((run.out, stats))
}

/// The typed error for an invalid [`LoopSettings`] field.
fn invalid_setting(parameter: &str, value: f64, reason: &'static str) -> crate::ControlError {
    crate::ControlError::InvalidParameter { parameter: parameter.into(), value, reason }
}

/// The integrator's error at `t_s` as the loop's error.
fn sim_err(t_s: f64, source: ode::OdeError) -> crate::ControlError {
    crate::ControlError::Simulation { t_s, source }
}

/// Checks the record interval, the fixed-step counts and the switch location.
fn validate_settings(settings: &LoopSettings) -> Result<(), crate::ControlError> {
    let dt = settings.record_interval_s;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(invalid_setting("record_interval_s", dt, "must be finite and > 0"));
    }
    if let Integration::Fixed { substeps, jacobian_every } = settings.integration
        && (substeps == 0 || jacobian_every == 0)
    {
        return Err(invalid_setting("substeps / jacobian_every", 0.0, "must be >= 1"));
    }
    if let Integration::Adaptive(Tolerances { switch_location_s: Some(tau), .. }) =
        settings.integration
        && !(tau.is_finite() && tau > 0.0)
    {
        return Err(invalid_setting("switch_location_s", tau, "must be finite and > 0"));
    }
    Ok(())
}

/// What [`LoopRun::observe`] does to the controller at a step end.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Update {
    /// Nothing: a look or a record only.
    None,
    /// [`ControlLaw::after_step`] (the continuous controller's FSM update).
    AfterStep,
    /// [`SwitchedController::on_sample`]: a sampled controller's tick.
    Sample,
}

/// One closed-loop run in progress: the plant, the state layout, the
/// Jacobian columns that feed back, the recorded samples and scratch space
/// for the controller's view between steps.
struct LoopRun<'a, C: GroundContact> {
    model: &'a RobotModel,
    contact: &'a C,
    settings: &'a LoopSettings,
    layout: StateLayout,
    /// The controller's knee-split accumulators (empty without the split).
    split: Range<usize>,
    /// The knee drive's states (empty without a drive).
    drive: Range<usize>,
    /// States outside the error norm: the knee-split accumulators.
    uncontrolled: Range<usize>,
    /// Jacobian columns evaluated: states that feed back.
    columns: Vec<bool>,
    scratch: Vec<f64>,
    out: Vec<LoopSample>,
}

impl<'a, C: GroundContact> LoopRun<'a, C> {
    fn new(
        model: &'a RobotModel,
        contact: &'a C,
        layout: StateLayout,
        settings: &'a LoopSettings,
        sampled: bool,
        controller: &SwitchedController<'_>,
    ) -> Self {
        let at = |r: Range<usize>| {
            if r.is_empty() {
                layout.dim()..layout.dim()
            } else {
                layout.controller_start + r.start..layout.controller_start + r.end
            }
        };
        // The controller's knee-split accumulators feed nothing back either;
        // of the drive's states only the charge does. The split stays out of
        // the error norm; the drive's states are in it (its energy ledger
        // closes to the integrator's tolerance).
        let split = at(controller.knee_split_states());
        let drive = at(controller.knee_drive_states());
        let uncontrolled = split.clone();
        let drive_outputs =
            if drive.is_empty() { drive.clone() } else { drive.start + 1..drive.end };
        // A sampled controller's states feed nothing back between samples.
        let sampled_controller = if sampled {
            layout.controller_start..layout.dim()
        } else {
            layout.dim()..layout.dim()
        };
        let columns: Vec<bool> = (0..layout.dim())
            .map(|i| {
                layout.feeds_back(i)
                    && !split.contains(&i)
                    && !drive_outputs.contains(&i)
                    && !sampled_controller.contains(&i)
            })
            .collect();
        Self {
            model,
            contact,
            settings,
            layout,
            split,
            drive,
            uncontrolled,
            columns,
            scratch: vec![0.0; layout.contact_len.max(layout.controller_len)],
            out: Vec::with_capacity(settings.records + 1),
        }
    }

    /// Evaluates the controller's view at `(t, y)`: forces, `u`; `update`
    /// says what the controller does with it, with `record` returns the
    /// sample. Neither: a peek, whether the FSM would switch here. Also
    /// returns whether the FSM state changed.
    fn observe(
        &mut self,
        t: f64,
        y: &[f64],
        controller: &mut SwitchedController<'_>,
        update: Update,
        record: bool,
    ) -> (Option<LoopSample>, bool) {
        let layout = &self.layout;
        let (ce, ke) = (layout.controller_start, layout.dim());
        let sensed = SensedState::at(
            self.model,
            self.contact,
            layout,
            t,
            y,
            &mut self.scratch[..layout.contact_len],
        );
        let forces = sensed.forces;
        let input = sensed.input(t);
        let before = controller.fsm().state();
        if update == Update::None && !record {
            return (None, controller.would_switch(&input));
        }
        match update {
            Update::None => {}
            Update::AfterStep => {
                let _ = controller.after_step(&input, &y[ce..ke]);
            }
            Update::Sample => {
                let _ = controller.on_sample(&input, &y[ce..ke]);
            }
        }
        let sample = record.then(|| {
            let u =
                controller.torque(&input, &y[ce..ke], &mut self.scratch[..layout.controller_len]);
            let w = StateLayout::ACTUATOR_WORK;
            LoopSample {
                t_s: t,
                q: [y[0], y[1], y[2], y[3]],
                qd: [y[4], y[5], y[6], y[7]],
                u: [u[0], u[1], u[2], u[3]],
                heel_vertical_n: forces.heel.vertical_n,
                toe_vertical_n: forces.toe.vertical_n,
                actuator_work_j: [y[w], y[w + 1], y[w + 2], y[w + 3]],
                state: controller.fsm().state(),
                knee_split_j: if self.split.is_empty() {
                    [0.0; 4]
                } else {
                    let a = self.split.start;
                    [y[a], y[a + 1], y[a + 2], y[a + 3]]
                },
                drive: if self.drive.is_empty() {
                    None
                } else {
                    controller.knee_drive_sample(&input, &y[ce..ke])
                },
            }
        });
        (sample, controller.fsm().state() != before)
    }

    /// Pushes a recorded sample; true when the ankle rule says stop.
    fn push(&mut self, s: LoopSample) -> bool {
        let jumped = match (self.settings.stop_on_ankle_jump_rad, self.out.last()) {
            (Some(max), Some(prev)) => (s.q[3] - prev.q[3]).abs() > max,
            _ => false,
        };
        self.out.push(s);
        jumped
    }

    /// [`Integration::Fixed`]: `substeps` equal ROS2 steps per record
    /// interval, the FSM stepped after each.
    fn fixed(
        &mut self,
        controller: &mut SwitchedController<'_>,
        t0_s: f64,
        y: &mut [f64],
        substeps: usize,
        jacobian_every: usize,
    ) -> Result<LoopStats, crate::ControlError> {
        let (model, contact) = (self.model, self.contact);
        let mut stepper = ode::Ros2::new(y.len(), jacobian_every)
            .with_jacobian_columns(&self.columns)
            .map_err(|e| sim_err(t0_s, e))?;
        let h = self.settings.record_interval_s / substeps as f64;
        'records: for k in 0..self.settings.records {
            for m in 0..substeps {
                let t = t0_s + (k * substeps + m) as f64 * h;
                {
                    let sys = ClosedLoopSystem::new(model, contact, &*controller);
                    stepper.step(&sys, t, y, h).map_err(|e| sim_err(t, e))?;
                }
                let t_next = t0_s + (k * substeps + m + 1) as f64 * h;
                let record = m + 1 == substeps;
                let (sample, switched) =
                    self.observe(t_next, y, controller, Update::AfterStep, record);
                if switched {
                    stepper.invalidate();
                }
                if let Some(s) = sample
                    && self.push(s)
                {
                    break 'records;
                }
                if controller.violation().is_some() {
                    break 'records;
                }
            }
        }
        Ok(LoopStats {
            accepted_steps: self.out.len().saturating_sub(1) * substeps,
            rhs_calls: stepper.rhs_calls(),
            jacobians: stepper.jacobian_evaluations(),
            min_step_s: h,
            ..LoopStats::default()
        })
    }

    /// The integrator options of [`Integration::Adaptive`] for this loop.
    ///
    /// The integrator's RMS error norm averages over every state; the
    /// knee-split accumulators contribute zero to it (tolerance
    /// `UNCONTROLLED_ATOL`), so the tolerances are scaled by
    /// sqrt(controlled / all) to keep the norm over the controlled states,
    /// and the step sequence, what they give without them.
    fn adaptive_options(&self, tol: &Tolerances) -> ode::RosenbrockOptions {
        let layout = &self.layout;
        let controlled = layout.dim() - self.uncontrolled.len();
        let norm_scale = (controlled as f64 / layout.dim() as f64).sqrt();
        let atol: Vec<f64> = tol
            .atol(layout, &self.uncontrolled)
            .into_iter()
            .map(|a| if a < UNCONTROLLED_ATOL { a * norm_scale } else { a })
            .collect();
        ode::RosenbrockOptions {
            rtol: tol.rtol * norm_scale,
            atol,
            initial_step_s: (self.settings.record_interval_s / 10.0).min(tol.max_step_s),
            max_step_s: tol.max_step_s,
            max_steps: tol.max_steps,
            jacobian_every: tol.jacobian_every,
        }
    }

    /// [`Integration::Adaptive`]: error-controlled steps landing on every
    /// record time and, with [`Tolerances::switch_location_s`], on every
    /// dwell end, a step that crosses a switch redone in short steps.
    fn adaptive(
        &mut self,
        controller: &mut SwitchedController<'_>,
        t0_s: f64,
        y: &[f64],
        tol: Tolerances,
    ) -> Result<LoopStats, crate::ControlError> {
        let (model, contact) = (self.model, self.contact);
        let dt = self.settings.record_interval_s;
        let mut stats = LoopStats { min_step_s: f64::INFINITY, ..LoopStats::default() };
        let options = self.adaptive_options(&tol);
        let mut ros = {
            let sys = ClosedLoopSystem::new(model, contact, &*controller);
            ode::AdaptiveRosenbrock::new(&sys, t0_s, y, tol.method.ode(), options)
                .map_err(|e| sim_err(t0_s, e))?
                .with_jacobian_columns(&self.columns)
                .map_err(|e| sim_err(t0_s, e))?
        };
        // While a switch is being located: the end of the undone step.
        let mut locating_until: Option<f64> = None;
        // A sampled controller: its period and the index of its next tick.
        let period = controller.physics().timing.period_s();
        let mut next_sample = 1usize;
        let switch_location_s = if period.is_some() { None } else { tol.switch_location_s };
        'records: for k in 1..=self.settings.records {
            let t_record = t0_s + k as f64 * dt;
            while ros.t() < t_record {
                let mut target = t_record;
                let t_sample = period.map(|p| t0_s + next_sample as f64 * p);
                if let Some(ts) = t_sample {
                    target = target.min(ts);
                }
                if switch_location_s.is_some() {
                    let dwell_end = controller.fsm().dwell_ends_at_s();
                    if dwell_end > ros.t() && dwell_end < target {
                        target = dwell_end;
                    }
                }
                {
                    let sys = ClosedLoopSystem::new(model, contact, &*controller);
                    let t = ros.t();
                    ros.step(&sys, target).map_err(|e| sim_err(t, e))?;
                }
                stats.min_step_s = stats.min_step_s.min(ros.last_step_s());
                // (Once locating, steps are <= tau, or up to 1.1 tau when
                // stretched to land on a record time: never undone again.)
                if let Some(tau) = switch_location_s
                    && locating_until.is_none()
                    && ros.last_step_s() > tau
                    && self.observe(ros.t(), ros.y(), controller, Update::None, false).1
                {
                    // The step crossed a switch: redo it in steps <= tau.
                    locating_until = Some(ros.t());
                    ros.undo_last_step();
                    ros.set_max_step_s(tau).map_err(|e| sim_err(ros.t(), e))?;
                    continue;
                }
                let record = ros.t() >= t_record;
                // A tick when the step ended on the sample instant (or
                // within rounding of it: it may coincide with a record time).
                let update = match t_sample {
                    Some(ts) if ros.t() >= ts - ode::roundoff_s(ts) => {
                        next_sample += 1;
                        Update::Sample
                    }
                    Some(_) => Update::AfterStep,
                    None => Update::AfterStep,
                };
                let (sample, switched) = self.observe(ros.t(), ros.y(), controller, update, record);
                if switched {
                    ros.invalidate_jacobian();
                }
                if let Some(until) = locating_until
                    && (switched || ros.t() >= until)
                {
                    locating_until = None;
                    ros.set_max_step_s(tol.max_step_s).map_err(|e| sim_err(ros.t(), e))?;
                }
                if let Some(s) = sample
                    && self.push(s)
                {
                    break 'records;
                }
                if controller.violation().is_some() {
                    break 'records;
                }
            }
        }
        stats.accepted_steps = ros.accepted_steps();
        stats.rejected_steps = ros.rejected_steps();
        stats.rhs_calls = ros.rhs_calls();
        stats.jacobians = ros.jacobian_evaluations();
        Ok(stats)
    }
}
