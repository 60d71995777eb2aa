//! One closed-loop stride of the Chapter V system and its cost (5.21), and
//! the 50-gain optimization problem of §5.5.
//!
//! [`StrideSetup`] holds everything but the gains: the simulated robot, the
//! controller's nominal model (Θ0), the treadmill contact, the reference
//! stride (q1..q4 with derivatives at uniform samples), the measured vertical
//! GRF at the same samples, the reference knee energy, the FSM table and the
//! robust term. [`StrideSetup::simulate`] runs the `hiprobot-dynamics`
//! closed-loop system with the linearly implicit ROS2 method
//! ([`ode::AdaptiveRosenbrock`] with error control by default, or fixed steps: the
//! loop is too stiff for RK4), the FSM updated after every step, from the
//! reference's first sample, and returns everything recorded at the
//! reference's sample times.
//! [`GainProblem`] is the `evo-opt` problem over the 50 gains.

use evo_opt::{Problem, SearchSpace, Variable};
use hiprobot_dynamics::RobotModel;
use hiprobot_dynamics::contact::GroundContact;
use hiprobot_dynamics::kinematics::foot_kinematics;
use nalgebra::Vector4;

use crate::cost::{StrideCost, StrideSamples, StrideTargets, stride_cost};
use crate::error::ControlError;
use crate::fsm::{GaitState, TransitionTable};
use crate::hip::{
    HipSensing, Integration, LoopSettings, LoopStats, SwitchedController, TreadmillContact,
    simulate_closed_loop,
};
use crate::physics::{
    KneeEnergyReport, KneeEnergySplit, LimitViolation, LoopPhysics, RobotReferenceEnergy,
    SwitchRecord, ToeOffTimes,
};
use crate::reference::SampledReference;
use crate::robust::{ControlLaw, RobustTerm};
use crate::sim::Reference;
use crate::switched::{
    GAIN_COUNT, HipGains, STATE_GAIN_NAMES, SwitchedGains, table_xiii_bounds_50,
};

/// Everything of a Chapter V stride simulation except the 50 gains.
///
/// A set-up from a gait trial comes from `studies::chapter5::stride_from_trial`
/// (reference, fitted contact, GRF, reference knee energy); [`demo_setup`]
/// is a closed-form one for tests. The same gains on the same set-up give
/// the same stride to the bit, and [`StrideSetup::cost`] is the cost (5.21)
/// of [`StrideSetup::simulate`]'s run:
/// ```
/// use controllers::stride::demo_setup;
/// use controllers::switched::{SwitchedGains, TABLE_XIV_CANDIDATES, TABLE_XV_HIP};
/// let setup = demo_setup(None)?;
/// let gains = SwitchedGains::repeated(TABLE_XIV_CANDIDATES[1], TABLE_XV_HIP)?;
/// let run = setup.simulate(&gains)?;
/// assert!(run.failure.is_none(), "{:?}", run.failure);
/// assert_eq!(setup.cost(&gains)?.cost.to_bits(), run.cost.cost.to_bits());
/// # Ok::<(), controllers::ControlError>(())
/// ```
#[derive(Debug, Clone)]
pub struct StrideSetup {
    /// The simulated robot (true plant).
    pub plant: RobotModel,
    /// The controller's model: its Θ is Θ0 of (5.18).
    pub nominal: RobotModel,
    /// Ground contact (novel model of Ch. IV).
    pub contact: TreadmillContact,
    /// Reference q1..q4 over one stride, uniformly sampled.
    pub reference: SampledReference,
    /// Measured vertical GRF at the reference samples (N).
    pub grf_reference_n: Vec<f64>,
    /// Reference energy absorbed at the knee, `-∫ P_knee dt` (J).
    pub reference_energy_j: f64,
    /// FSM transitions.
    pub table: TransitionTable,
    /// Robot coordinates -> FSM signals.
    pub sensing: HipSensing,
    /// ρ, ε of (5.19).
    pub robust: RobustTerm,
    /// Fixed hip gains (Table XV).
    pub hip: HipGains,
    /// How the closed loop is integrated (default
    /// [`Integration::chapter5`]: error-controlled ROS34PW2).
    pub integration: Integration,
    /// FSM state at the first sample; `None` classifies the first sample.
    pub initial_state: Option<GaitState>,
    /// Switching rule, `T_IC` rows and drive limits (default
    /// [`LoopPhysics::chapter5`]; [`LoopPhysics::as_built`] is the loop of
    /// the first Chapter V runs).
    pub physics: LoopPhysics,
}

/// What the knee energy term of (5.21) is compared with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum E3Target {
    /// The human's knee energy from gait-lab inverse dynamics (what the
    /// thesis' (5.21) means; the default).
    #[default]
    HumanInverseDynamics,
    /// The robot's own inverse dynamics along the reference, no ground force.
    RobotWithoutGround,
    /// The robot's inverse dynamics along the reference with the contact
    /// model's force along the reference kinematics.
    RobotWithContactModel,
}

/// Why a closed-loop stride failed (its cost is then `+inf`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize, thiserror::Error)]
#[non_exhaustive]
pub enum StrideFailure {
    /// The thesis' divergence rule (§5.5): q4 moved more than 10° between
    /// consecutive samples.
    #[error("ankle jumped more than 10 degrees between samples at t = {t_s:.3} s")]
    AnkleJump {
        /// Time of the sample after the jump (s).
        t_s: f64,
    },
    /// A recorded sample or the knee energy is not finite.
    #[error("a recorded sample is not finite")]
    NonFiniteSample,
    /// The state became NaN or infinite inside the integrator.
    #[error("the closed loop diverged (state {index} not finite) at t = {t_s} s")]
    Diverged {
        /// Time (s).
        t_s: f64,
        /// Index of the first non-finite state.
        index: usize,
    },
    /// The adaptive step size underflowed.
    #[error("step size {step_s} s too small at t = {t_s} s")]
    StepUnderflow {
        /// Time (s).
        t_s: f64,
        /// The step (s).
        step_s: f64,
    },
    /// The step budget ran out.
    #[error("more than {max_steps} steps needed; stopped at t = {t_s} s")]
    StepBudget {
        /// Time reached (s).
        t_s: f64,
        /// The budget.
        max_steps: usize,
    },
    /// Another integrator failure (an invalid option reaching the solver).
    #[error("the integrator failed at t = {t_s} s")]
    Integrator {
        /// Time (s).
        t_s: f64,
    },
    /// The measured GRF has a stance (above the FSM's heel threshold) but the
    /// FSM never left the swing states: the controller never switched to
    /// its stance gains.
    #[error("the FSM never left swing although the measured GRF shows a stance")]
    NeverLeftSwing,
    /// A drive limit was exceeded ([`crate::physics::LimitPolicy`]).
    #[error(
        "joint {} {} limit exceeded at t = {:.4} s: {} > {}",
        .0.joint, .0.quantity, .0.t_s, .0.value, .0.limit
    )]
    LimitExceeded(LimitViolation),
}

impl StrideFailure {
    fn from_ode(e: &ode::OdeError, t_s: f64) -> Self {
        match *e {
            ode::OdeError::NonFiniteState { t, index } => Self::Diverged { t_s: t, index },
            ode::OdeError::StepSizeTooSmall { t, step_s } => Self::StepUnderflow { t_s: t, step_s },
            ode::OdeError::TooManySteps { t, max_steps } => Self::StepBudget { t_s: t, max_steps },
            _ => Self::Integrator { t_s },
        }
    }
}

/// Everything recorded over one stride, at the reference's sample times.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StrideRun {
    /// Sample times (s).
    pub time_s: Vec<f64>,
    /// Simulated q1..q4 (m, rad, rad, rad), `[joint][sample]`.
    pub q: Vec<Vec<f64>>,
    /// Control u1..u4 (N, N m, N m, N m), `[joint][sample]`.
    pub u: Vec<Vec<f64>>,
    /// Vertical heel force (N).
    pub heel_vertical_n: Vec<f64>,
    /// Vertical toe force (N).
    pub toe_vertical_n: Vec<f64>,
    /// Total vertical GRF (N).
    pub grf_vertical_n: Vec<f64>,
    /// Energy absorbed at the knee since the start, `-∫ u3 q3' dt` (J).
    pub knee_absorbed_j: Vec<f64>,
    /// FSM state at each sample (thesis state number).
    pub state: Vec<usize>,
    /// FSM switches `(t, state)`, the first being the initial state.
    pub switches: Vec<(f64, GaitState)>,
    /// Integrator work (steps, right-hand sides, smallest step).
    pub stats: LoopStats,
    /// The cost terms (5.21).
    pub cost: StrideCost,
    /// Why the simulation failed, if it did (cost is then `+inf`).
    pub failure: Option<StrideFailure>,
    /// Every FSM switch with the command before and after it.
    #[serde(default)]
    pub switch_log: Vec<SwitchRecord>,
    /// `max |u_i|` over the accepted steps (N, N m, N m, N m): the
    /// peak command, switching transients included.
    #[serde(default)]
    pub peak_torque_nm: [f64; 4],
    /// Per joint, the largest share of the drive's torque cap the command
    /// used, `max |u_drive(q)| / cap(q)` over the accepted steps (1 = at the
    /// cap; 0 without [`LoopPhysics::limits`]).
    #[serde(default)]
    pub peak_limit_use: [f64; 4],
    /// Where the knee's absorbed energy comes from (`None` for a failed run
    /// or without [`LoopPhysics::knee_energy_split`]).
    #[serde(default)]
    pub knee_energy: Option<KneeEnergyReport>,
}

impl StrideRun {
    /// The simulated total vertical load's and the measured GRF's last
    /// falling crossings of `level_n` (the stride's toe off; linear
    /// interpolation between samples).
    pub fn toe_off_times(&self, grf_measured_n: &[f64], level_n: f64) -> ToeOffTimes {
        let last_fall = |y: &[f64]| {
            let n = y.len().min(self.time_s.len());
            (1..n).rev().find(|&k| y[k - 1] >= level_n && y[k] < level_n).map(|k| {
                let (t0, t1) = (self.time_s[k - 1], self.time_s[k]);
                t0 + (t1 - t0) * (y[k - 1] - level_n) / (y[k - 1] - y[k])
            })
        };
        // The measured stride runs toe off to toe off: its last crossing is at
        // (or just after) the last sample; the simulated one may come earlier.
        let measured = last_fall(grf_measured_n).or_else(|| {
            grf_measured_n.last().filter(|&&g| g <= level_n).and(self.time_s.last().copied())
        });
        ToeOffTimes { simulated_s: last_fall(&self.grf_vertical_n), measured_s: measured, level_n }
    }
}

impl StrideSetup {
    /// Checks the setup: uniform reference sampling, GRF length, substeps.
    ///
    /// # Errors
    /// [`ControlError::InvalidReference`] or [`ControlError::InvalidParameter`].
    pub fn validate(&self) -> Result<f64, ControlError> {
        let t = self.reference.time_s();
        crate::error::check_len("grf_reference_n", t.len(), self.grf_reference_n.len())?;
        let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
        if let Some(k) = t.windows(2).position(|w| ((w[1] - w[0]) - dt).abs() > 1e-6 * dt) {
            return Err(ControlError::InvalidReference {
                reason: format!(
                    "reference samples are not uniform at sample {} (dt = {dt} s)",
                    k + 1
                ),
            });
        }
        if let Integration::Fixed { substeps: 0, .. }
        | Integration::Fixed { jacobian_every: 0, .. } = self.integration
        {
            return Err(ControlError::InvalidParameter {
                parameter: "substeps / jacobian_every".into(),
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        if let Integration::Adaptive(crate::hip::Tolerances {
            switch_location_s: Some(tau), ..
        }) = self.integration
            && !(tau.is_finite() && tau > 0.0)
        {
            return Err(ControlError::InvalidParameter {
                parameter: "switch_location_s".into(),
                value: tau,
                reason: "must be finite and > 0",
            });
        }
        if !self.reference_energy_j.is_finite() {
            return Err(ControlError::InvalidReference {
                reason: "reference energy is not finite".into(),
            });
        }
        Ok(dt)
    }

    /// Reference knee and ankle angles at the samples.
    pub fn q_reference(&self, joint: usize) -> &[f64] {
        self.reference.positions(joint)
    }

    /// The FSM state matching the first reference sample (ground forces from
    /// the contact model at the reference posture and velocity).
    pub fn classify_first_sample(&self) -> GaitState {
        let t0 = self.reference.time_s()[0];
        let (mut q, mut qd, mut qdd) = ([0.0; 4], [0.0; 4], [0.0; 4]);
        self.reference.sample(t0, &mut q, &mut qd, &mut qdd);
        let foot = foot_kinematics(self.plant.params(), &Vector4::from(q), &Vector4::from(qd));
        let mut s = [0.0; 2];
        self.contact.initial_state(&foot, &mut s);
        let mut sd = [0.0; 2];
        let forces = self.contact.forces(t0, &foot, &s, &mut sd);
        self.table.classify(&self.sensing.signals(&q, &qd, &forces))
    }

    /// Simulates one stride with `gains`. A diverging simulation is not an
    /// error: it returns a run with `cost = +inf` and `failure` set. A run
    /// whose ROS34PW2 step underflows is integrated again with
    /// [`crate::hip::Tolerances::ros2_fallback`] (`stats.fell_back_to_ros2`); the fallback
    /// lives here, not in [`crate::hip::simulate_closed_loop`], because only
    /// here is the controller built afresh for a second run.
    ///
    /// # Errors
    /// Only for an invalid setup (see [`StrideSetup::validate`]).
    pub fn simulate(&self, gains: &SwitchedGains) -> Result<StrideRun, ControlError> {
        let (first, failure) = self.simulate_with(gains, self.integration)?;
        let fallback = match (failure, self.integration) {
            (Some(ode::OdeError::StepSizeTooSmall { .. }), Integration::Adaptive(tol)) => {
                tol.ros2_fallback()
            }
            _ => None,
        };
        match fallback {
            Some(tol) => {
                let (mut run, _) = self.simulate_with(gains, Integration::Adaptive(tol))?;
                run.stats.fell_back_to_ros2 = true;
                Ok(run)
            }
            None => Ok(first),
        }
    }

    /// [`Self::simulate`] with `integration`, without the ROS2 fallback;
    /// also the integrator's error if that is why the run failed.
    fn simulate_with(
        &self,
        gains: &SwitchedGains,
        integration: Integration,
    ) -> Result<(StrideRun, Option<ode::OdeError>), ControlError> {
        let dt = self.validate()?;
        let t = self.reference.time_s();
        let n = t.len();
        let t0 = t[0];
        let initial = self.initial_state.unwrap_or_else(|| self.classify_first_sample());
        let law = ControlLaw::new(4, 2, self.nominal.theta().0.to_vec(), self.robust.clone())?;
        let mut controller = SwitchedController::new(
            law,
            self.nominal,
            gains.gain_sets(),
            &self.reference,
            self.sensing,
            self.table.clone(),
            initial,
            t0,
        )?
        .with_physics(self.physics)?;
        let (mut q0, mut qd0, mut qdd0) = ([0.0; 4], [0.0; 4], [0.0; 4]);
        self.reference.sample(t0, &mut q0, &mut qd0, &mut qdd0);
        let settings = LoopSettings {
            record_interval_s: dt,
            records: n - 1,
            integration,
            stop_on_ankle_jump_rad: Some(crate::cost::MAX_ANKLE_JUMP_RAD),
        };
        let result = simulate_closed_loop(
            &self.plant,
            &self.contact,
            &mut controller,
            t0,
            &Vector4::from(q0),
            &Vector4::from(qd0),
            &settings,
        );
        let switches = controller.fsm().switches().to_vec();
        let (record, stats) = match result {
            Ok((r, stats)) if r.len() == n => (r, stats),
            Ok((r, stats)) if r.len() < n => {
                let t_s = r.last().map_or(t0, |s| s.t_s);
                let why = match controller.violation() {
                    Some(v) => StrideFailure::LimitExceeded(v),
                    None => StrideFailure::AnkleJump { t_s },
                };
                let mut run = self.failed_run(stats, switches, why);
                run.switch_log = controller.switch_log().to_vec();
                run.peak_torque_nm = controller.peak_abs_u();
                run.peak_limit_use = controller.peak_limit_use();
                return Ok((run, None));
            }
            Ok((r, _)) => {
                return Err(ControlError::InvalidReference {
                    reason: format!("recorded {} samples for {n} reference samples", r.len()),
                });
            }
            Err(ControlError::Simulation { t_s, source }) => {
                let why = StrideFailure::from_ode(&source, t_s);
                return Ok((self.failed_run(LoopStats::default(), switches, why), Some(source)));
            }
            Err(e) => return Err(e),
        };
        let mut q: Vec<Vec<f64>> = (0..4).map(|_| Vec::with_capacity(n)).collect();
        let mut u: Vec<Vec<f64>> = (0..4).map(|_| Vec::with_capacity(n)).collect();
        let mut heel = Vec::with_capacity(n);
        let mut toe = Vec::with_capacity(n);
        let mut grf = Vec::with_capacity(n);
        let mut absorbed = Vec::with_capacity(n);
        let mut state = Vec::with_capacity(n);
        for s in &record {
            for j in 0..4 {
                q[j].push(s.q[j]);
                u[j].push(s.u[j]);
            }
            heel.push(s.heel_vertical_n);
            toe.push(s.toe_vertical_n);
            grf.push(s.heel_vertical_n + s.toe_vertical_n);
            absorbed.push(-s.actuator_work_j[2]);
            state.push(s.state.index());
        }
        let delta_e3 = absorbed[n - 1] - absorbed[0];
        let cost = stride_cost(
            &StrideSamples {
                q3_rad: &q[2],
                q4_rad: &q[3],
                grf_vertical_n: &grf,
                delta_e3_j: delta_e3,
            },
            &StrideTargets {
                q3_rad: self.reference.positions(2),
                q4_rad: self.reference.positions(3),
                grf_vertical_n: &self.grf_reference_n,
                reference_energy_j: self.reference_energy_j,
            },
        )?;
        let never_left_swing =
            self.grf_reference_n.iter().any(|&g| g > crate::fsm::HEEL_LOAD_THRESHOLD_N)
                && switches
                    .iter()
                    .all(|(_, s)| matches!(s, GaitState::SwingFlexion | GaitState::SwingExtension));
        let failure = if cost.diverged {
            let jump =
                q[3].windows(2).position(|w| (w[1] - w[0]).abs() > crate::cost::MAX_ANKLE_JUMP_RAD);
            Some(match jump {
                Some(k) => StrideFailure::AnkleJump { t_s: t[k + 1] },
                None => StrideFailure::NonFiniteSample,
            })
        } else if never_left_swing {
            Some(StrideFailure::NeverLeftSwing)
        } else {
            None
        };
        let cost = if failure.is_some() { StrideCost::diverged() } else { cost };
        let switch_log = controller.switch_log().to_vec();
        let knee_energy = (failure.is_none() && self.physics.knee_energy_split).then(|| {
            let last = &record[n - 1];
            let total = -(last.actuator_work_j[2] - record[0].actuator_work_j[2]);
            self.knee_energy_report(initial, &switch_log, last.knee_split_j, total, t0, t[n - 1])
        });
        let run = StrideRun {
            time_s: t.to_vec(),
            q,
            u,
            heel_vertical_n: heel,
            toe_vertical_n: toe,
            grf_vertical_n: grf,
            knee_absorbed_j: absorbed,
            state,
            switches,
            stats,
            failure,
            cost,
            peak_torque_nm: controller.peak_abs_u(),
            peak_limit_use: controller.peak_limit_use(),
            switch_log,
            knee_energy,
        };
        Ok((run, None))
    }

    /// The split of [`KneeEnergyReport`] from the accumulators at every switch
    /// and at the end, and the reference part by quadrature.
    fn knee_energy_report(
        &self,
        initial: GaitState,
        log: &[SwitchRecord],
        end_accumulators_j: [f64; 4],
        total_j: f64,
        t0_s: f64,
        t_end_s: f64,
    ) -> KneeEnergyReport {
        let windows: Vec<(f64, f64)> = log.iter().map(|r| (r.t_s, r.window_end_s)).collect();
        let mut per_state = vec![KneeEnergySplit::default(); crate::fsm::STATE_COUNT];
        let mut stride = KneeEnergySplit::default();
        let mut state = initial;
        let mut start = (t0_s, [0.0; 4]);
        let ends = log.iter().map(|r| (r.t_s, r.knee_accumulators_j, Some(r.to)));
        for (t_s, acc, next) in ends.chain(std::iter::once((t_end_s, end_accumulators_j, None))) {
            let d = [0, 1, 2, 3].map(|k| acc[k] - start.1[k]);
            let reference = self.reference_knee_energy_outside(start.0, t_s, &windows);
            let part = KneeEnergySplit {
                reference_tracking_j: reference,
                inertia_gravity_deviation_j: d[0] - reference,
                vertical_ground_j: d[1],
                horizontal_friction_j: d[2],
                switching_transient_j: d[3],
                total_j: d[0] + d[1] + d[2] + d[3],
                residual_j: 0.0,
            };
            for (into, p) in [(&mut per_state[state.index()], part), (&mut stride, part)] {
                into.reference_tracking_j += p.reference_tracking_j;
                into.inertia_gravity_deviation_j += p.inertia_gravity_deviation_j;
                into.vertical_ground_j += p.vertical_ground_j;
                into.horizontal_friction_j += p.horizontal_friction_j;
                into.switching_transient_j += p.switching_transient_j;
                into.total_j += p.total_j;
            }
            start = (t_s, acc);
            if let Some(to) = next {
                state = to;
            }
        }
        for p in &mut per_state {
            p.residual_j = p.total_j - p.parts_sum_j();
        }
        // The stride's total is the plant's own knee work state.
        stride.total_j = total_j;
        stride.residual_j = total_j - stride.parts_sum_j();
        KneeEnergyReport { stride, per_state }
    }

    /// Knee power of the robot's inverse dynamics along the reference
    /// (without ground force), `-u3(q_d, q_d', q_d'') q_d3'` (W), at `t_s`.
    fn reference_knee_power_w(&self, t_s: f64, q_ext: &Vector4<f64>) -> f64 {
        let (mut q, mut qd, mut qdd) = ([0.0; 4], [0.0; 4], [0.0; 4]);
        self.reference.sample(t_s, &mut q, &mut qd, &mut qdd);
        let u = self.plant.inverse_dynamics(
            &Vector4::from(q),
            &Vector4::from(qd),
            &Vector4::from(qdd),
            q_ext,
        );
        -u[2] * qd[2]
    }

    /// `∫ reference_knee_power_w dt` over `[a, b]` minus the parts inside
    /// `windows` (composite Simpson, panels of at most 0.1 ms).
    fn reference_knee_energy_outside(&self, a: f64, b: f64, windows: &[(f64, f64)]) -> f64 {
        let zero = Vector4::zeros();
        let simpson = |a: f64, b: f64| {
            if b <= a {
                return 0.0;
            }
            let m = (((b - a) / 1e-4).ceil() as usize).max(1) * 2;
            let h = (b - a) / m as f64;
            let mut s =
                self.reference_knee_power_w(a, &zero) + self.reference_knee_power_w(b, &zero);
            for k in 1..m {
                let w = if k % 2 == 1 { 4.0 } else { 2.0 };
                s += w * self.reference_knee_power_w(a + k as f64 * h, &zero);
            }
            s * h / 3.0
        };
        let inside: f64 = windows.iter().map(|&(w0, w1)| simpson(w0.max(a), w1.min(b))).sum();
        simpson(a, b) - inside
    }

    /// Walks the reference on a grid of at most 0.1 ms (an even number of
    /// panels, for Simpson's rule) with the contact model's filter states
    /// integrated along the reference kinematics by RK4 from their steady
    /// state; calls `f(k, panels, t, q_ext, forces)` at every grid point.
    fn walk_reference_contact(
        &self,
        mut f: impl FnMut(usize, usize, f64, &Vector4<f64>, &hiprobot_dynamics::contact::FootForces),
    ) {
        use hiprobot_dynamics::contact::generalized_contact_force;
        let t = self.reference.time_s();
        let (a, b) = (t[0], t[t.len() - 1]);
        let m = (((b - a) / 1e-4).ceil() as usize).max(1) * 2;
        let h = (b - a) / m as f64;
        let kin = |t_s: f64| {
            let (mut q, mut qd, mut qdd) = ([0.0; 4], [0.0; 4], [0.0; 4]);
            self.reference.sample(t_s, &mut q, &mut qd, &mut qdd);
            let q = Vector4::from(q);
            let trig = hiprobot_dynamics::kinematics::LegTrig::new(&q);
            hiprobot_dynamics::kinematics::foot_kinematics_from_trig(
                self.plant.params(),
                &q,
                &Vector4::from(qd),
                &trig,
            )
        };
        let filter_rate = |t_s: f64, s: &[f64; 2]| {
            let (foot, _) = kin(t_s);
            let mut d = [0.0; 2];
            self.contact.forces(t_s, &foot, s, &mut d);
            d
        };
        let mut s = [0.0; 2];
        self.contact.initial_state(&kin(a).0, &mut s);
        for k in 0..=m {
            let tk = a + k as f64 * h;
            let (foot, jac) = kin(tk);
            let mut d = [0.0; 2];
            let forces = self.contact.forces(tk, &foot, &s, &mut d);
            f(k, m, tk, &generalized_contact_force(&jac, &forces), &forces);
            if k < m {
                let k1 = filter_rate(tk, &s);
                let s2 = [s[0] + 0.5 * h * k1[0], s[1] + 0.5 * h * k1[1]];
                let k2 = filter_rate(tk + 0.5 * h, &s2);
                let s3 = [s[0] + 0.5 * h * k2[0], s[1] + 0.5 * h * k2[1]];
                let k3 = filter_rate(tk + 0.5 * h, &s3);
                let s4 = [s[0] + h * k3[0], s[1] + h * k3[1]];
                let k4 = filter_rate(tk + h, &s4);
                for i in 0..2 {
                    s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                }
            }
        }
    }

    /// The robot model's knee energy along the reference, with and without
    /// the ground force (see [`RobotReferenceEnergy`]): Simpson's rule with
    /// panels of at most 0.1 ms on the interpolated reference; the contact
    /// model's force is the one along the reference kinematics (its filter
    /// states integrated by RK4 on the same grid from their steady state).
    pub fn reference_energy_robot(&self) -> RobotReferenceEnergy {
        let (mut without, mut with, mut h) = (0.0, 0.0, 0.0);
        let zero = Vector4::zeros();
        let t = self.reference.time_s();
        self.walk_reference_contact(|k, m, tk, q_ext, _| {
            h = (t[t.len() - 1] - t[0]) / m as f64;
            let w = if k == 0 || k == m {
                1.0
            } else if k % 2 == 1 {
                4.0
            } else {
                2.0
            };
            without += w * self.reference_knee_power_w(tk, &zero);
            with += w * self.reference_knee_power_w(tk, q_ext);
        });
        RobotReferenceEnergy {
            without_ground_j: without * h / 3.0,
            with_contact_model_j: with * h / 3.0,
        }
    }

    /// The contact model's total vertical force along the reference
    /// kinematics at the reference's sample times (N): what the Chapter IV
    /// fit compares with the measured GRF, here on the plant's foot (heel
    /// offset included).
    pub fn reference_contact_vertical_n(&self) -> Vec<f64> {
        let t = self.reference.time_s();
        let mut out = Vec::with_capacity(t.len());
        let mut next = 0;
        self.walk_reference_contact(|_, _, tk, _, f| {
            while next < t.len() && t[next] <= tk + 1e-9 {
                out.push(f.heel.vertical_n + f.toe.vertical_n);
                next += 1;
            }
        });
        out.resize(t.len(), f64::NAN);
        out
    }

    /// The same setup with the E3 target of (5.21) set to `target`;
    /// `human_reference_energy_j` is the human inverse dynamics' value
    /// (the bundled stride's `reference_energy_j`, which (5.21) means: the
    /// thesis' `∫ P3,ref dt` is the reference subject's knee power).
    pub fn with_e3_target(mut self, target: E3Target, human_reference_energy_j: f64) -> Self {
        self.reference_energy_j = match target {
            E3Target::HumanInverseDynamics => human_reference_energy_j,
            E3Target::RobotWithoutGround => self.reference_energy_robot().without_ground_j,
            E3Target::RobotWithContactModel => self.reference_energy_robot().with_contact_model_j,
        };
        self
    }

    fn failed_run(
        &self,
        stats: LoopStats,
        switches: Vec<(f64, GaitState)>,
        why: StrideFailure,
    ) -> StrideRun {
        StrideRun {
            time_s: self.reference.time_s().to_vec(),
            q: vec![Vec::new(); 4],
            u: vec![Vec::new(); 4],
            heel_vertical_n: Vec::new(),
            toe_vertical_n: Vec::new(),
            grf_vertical_n: Vec::new(),
            knee_absorbed_j: Vec::new(),
            state: Vec::new(),
            switches,
            stats,
            cost: StrideCost::diverged(),
            failure: Some(why),
            switch_log: Vec::new(),
            peak_torque_nm: [0.0; 4],
            peak_limit_use: [0.0; 4],
            knee_energy: None,
        }
    }

    /// The cost terms of one stride (`+inf` when diverged).
    ///
    /// # Errors
    /// As [`StrideSetup::simulate`].
    pub fn cost(&self, gains: &SwitchedGains) -> Result<StrideCost, ControlError> {
        Ok(self.simulate(gains)?.cost)
    }
}

/// The 50-gain optimization of Thesis §5.5 as an `evo-opt` problem: Table
/// XIII bounds per state, cost (5.21).
#[derive(Debug, Clone)]
pub struct GainProblem<'a> {
    setup: &'a StrideSetup,
    space: SearchSpace,
}

impl<'a> GainProblem<'a> {
    /// The problem over `setup`; variable names `state{s}.{gain}`.
    ///
    /// # Errors
    /// [`ControlError::InvalidParameter`] if the search space cannot be
    /// built (not expected for Table XIII).
    pub fn new(setup: &'a StrideSetup) -> Result<Self, ControlError> {
        let vars = table_xiii_bounds_50()
            .into_iter()
            .enumerate()
            .map(|(i, (lo, hi))| {
                Variable::continuous(
                    format!("state{}.{}", i / 10, STATE_GAIN_NAMES[i % 10]),
                    lo,
                    hi,
                )
            })
            .collect();
        let space = SearchSpace::new(vars).map_err(|e| ControlError::InvalidParameter {
            parameter: "search space".into(),
            value: GAIN_COUNT as f64,
            reason: if e.to_string().is_empty() {
                "invalid"
            } else {
                "evo-opt rejected Table XIII bounds"
            },
        })?;
        Ok(Self { setup, space })
    }

    /// The setup.
    pub fn setup(&self) -> &StrideSetup {
        self.setup
    }
}

impl Problem for GainProblem<'_> {
    type Param = Vec<f64>;
    type Error = ControlError;

    fn space(&self) -> &SearchSpace {
        &self.space
    }

    fn param(&self, values: &[f64]) -> Vec<f64> {
        values.to_vec()
    }

    fn cost(&self, param: &Vec<f64>) -> Result<f64, ControlError> {
        match SwitchedGains::from_vector(param, self.setup.hip) {
            Ok(g) => Ok(self.setup.cost(&g)?.cost),
            // A gain outside (0, inf) cannot be drawn from Table XIII; treat
            // as infeasible rather than aborting the run.
            Err(_) => Ok(f64::INFINITY),
        }
    }

    /// `chapter5-gains {hash}`: an [`evo_opt::TagHasher`] hash over
    /// everything the cost (5.21) reads, so that a checkpoint of another
    /// stride or setting is refused: the reference samples (times,
    /// positions, velocities, accelerations), the measured GRF, the
    /// reference energy (the E3 target), the plant and nominal models, the
    /// contact parameters, friction (coefficient, belt speed, smoothing),
    /// derivative filter and heel offset, the FSM table, sensing, robust
    /// term, hip gains, integration settings, initial state, loop physics
    /// and the gain bounds. Numbers held in structs are hashed through their
    /// JSON form (shortest round-trip decimals, exact for finite values;
    /// infinite drive limits are `null`, the only non-finite value a valid
    /// setup holds); the data series bit for bit.
    fn tag(&self) -> String {
        let s = self.setup;
        let mut h = evo_opt::TagHasher::new();
        let r = &s.reference;
        h.write_f64s(r.time_s());
        for j in 0..r.joints() {
            h.write_f64s(r.positions(j));
            h.write_f64s(r.velocities(j));
            h.write_f64s(r.accelerations(j));
        }
        h.write_f64s(&s.grf_reference_n);
        let m = s.contact.model();
        let f = m.friction();
        h.write_f64s(&[
            s.reference_energy_j,
            s.contact.heel_offset_m(),
            f.mu(),
            f.belt_surface_velocity_m_per_s(),
            f.smoothing_velocity_m_per_s(),
            m.filter().time_constant_s(),
        ]);
        let json = |h: &mut evo_opt::TagHasher, v: Result<String, serde_json::Error>| {
            h.write_str(&v.unwrap_or_else(|e| format!("unserializable: {e}")));
        };
        json(&mut h, serde_json::to_string(&s.plant));
        json(&mut h, serde_json::to_string(&s.nominal));
        json(&mut h, serde_json::to_string(m.params()));
        json(&mut h, serde_json::to_string(&s.table));
        json(&mut h, serde_json::to_string(&s.sensing));
        json(&mut h, serde_json::to_string(&s.robust));
        json(&mut h, serde_json::to_string(&s.hip));
        json(&mut h, serde_json::to_string(&s.integration));
        json(&mut h, serde_json::to_string(&s.initial_state));
        json(&mut h, serde_json::to_string(&s.physics));
        json(&mut h, serde_json::to_string(&self.space));
        format!("chapter5-gains {}", h.finish_hex())
    }
}

/// The demonstration reference of [`demo_setup`]: 1 Hz sinusoids in all four
/// joints (amplitudes 0.02 m, 0.3, 0.4, 0.2 rad about 0.95 m, -π/2, -0.5,
/// π/2, phases 0.7 rad apart), as `[q, q', q'']` at `t_s`, in closed form.
pub fn demo_trajectory(t_s: f64) -> [[f64; 4]; 3] {
    let w = 2.0 * std::f64::consts::PI;
    let half_pi = std::f64::consts::FRAC_PI_2;
    let amp = [0.02, 0.3, 0.4, 0.2];
    let mid = [0.95, -half_pi, -0.5, half_pi];
    let mut out = [[0.0; 4]; 3];
    for j in 0..4 {
        let ph = j as f64 * 0.7;
        out[0][j] = mid[j] + amp[j] * (w * t_s + ph).sin();
        out[1][j] = amp[j] * w * (w * t_s + ph).cos();
        out[2][j] = -amp[j] * w * w * (w * t_s + ph).sin();
    }
    out
}

/// A self-contained demonstration setup (for examples, benches and tests):
/// the Table X robot with illustrative link lengths
/// ([`hiprobot_dynamics::HipRobotParams::table_x_example`]) tracking 1 Hz sinusoids in all four
/// joints over 1 s sampled at 100 Hz, Table IX's AB01 contact stiffnesses
/// with the contact threshold at `threshold_m` (`None`: 5 m below, no
/// contact), and the knee energy of the reference from inverse dynamics
/// (Simpson's rule, 1e-4 s panels). The GRF reference is zero.
///
/// # Errors
/// Only if the constants were invalid (they are not).
///
/// # Example
/// ```
/// use controllers::stride::demo_setup;
/// use controllers::switched::{SwitchedGains, TABLE_XIV_CANDIDATES, TABLE_XV_HIP};
/// let setup = demo_setup(None)?;
/// let gains = SwitchedGains::repeated(TABLE_XIV_CANDIDATES[0], TABLE_XV_HIP)?;
/// let run = setup.simulate(&gains)?;
/// assert!(run.cost.q3_rms_rad < 1e-4);
/// # Ok::<(), controllers::ControlError>(())
/// ```
pub fn demo_setup(threshold_m: Option<f64>) -> Result<StrideSetup, ControlError> {
    use contact::filter::DerivativeFilter;
    use contact::model::{Friction, NovelModel, NovelParams};
    use hiprobot_dynamics::{HipRobotParams, SlideFriction};
    let bad = |e: &dyn std::fmt::Display| ControlError::InvalidReference { reason: e.to_string() };
    let model =
        RobotModel::new(HipRobotParams::table_x_example(), SlideFriction::smoothed_default())
            .map_err(|e| bad(&e))?;
    let analytic = demo_trajectory;
    let times: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
    let reference = SampledReference::from_fn(times.clone(), analytic)?;
    let p3 = |t: f64| {
        let a = analytic(t);
        let u = model.inverse_dynamics(
            &Vector4::from(a[0]),
            &Vector4::from(a[1]),
            &Vector4::from(a[2]),
            &Vector4::zeros(),
        );
        -u[2] * a[1][2]
    };
    let m = 10_000;
    let h = 1.0 / m as f64;
    let mut e = p3(0.0) + p3(1.0);
    for k in 1..m {
        e += if k % 2 == 1 { 4.0 } else { 2.0 } * p3(k as f64 * h);
    }
    let params = NovelParams {
        threshold_m: threshold_m.unwrap_or(-5.0),
        ..NovelParams::table_ix_ab01_003()
    };
    let friction = Friction::thesis(-1.0).map_err(|e| bad(&e))?;
    let contact =
        NovelModel::new(params, friction, DerivativeFilter::thesis()).map_err(|e| bad(&e))?;
    Ok(StrideSetup {
        plant: model,
        nominal: model,
        contact: TreadmillContact::new(contact),
        reference,
        grf_reference_n: vec![0.0; times.len()],
        reference_energy_j: e * h / 3.0,
        table: TransitionTable::table_xi(),
        sensing: HipSensing::robot_frame(),
        robust: RobustTerm::relative_to(model.theta().0.as_slice(), 0.1)?,
        hip: crate::switched::TABLE_XV_HIP,
        integration: Integration::chapter5(),
        initial_state: None,
        physics: LoopPhysics::chapter5(),
    })
}

#[cfg(test)]
mod tests {
    //! End-to-end check of the stride pipeline on a reference the exact
    //! closed loop can follow: the hip robot in the air (contact threshold far
    //! below the foot) tracking smooth sinusoids. Then the GRF error is exactly
    //! 0, the tracking errors are integration errors, and the knee energy
    //! must equal the one from inverse dynamics of the reference,
    //! `-∫ u3 q3' dt` with `u = M q'' + C q' + G + R` (computed here by
    //! Simpson's rule on the analytic trajectory, independently of the
    //! simulation).
    use super::*;
    use crate::switched::{TABLE_XIV_CANDIDATES, TABLE_XV_HIP};
    use hiprobot_dynamics::{HipRobotParams, SlideFriction};

    fn setup() -> StrideSetup {
        demo_setup(None).unwrap()
    }

    #[test]
    fn exact_loop_in_the_air_reproduces_reference_energy_and_zero_grf() {
        let setup = setup();
        let gains = SwitchedGains::repeated(TABLE_XIV_CANDIDATES[0], TABLE_XV_HIP).unwrap();
        let run = setup.simulate(&gains).unwrap();
        assert!(run.failure.is_none(), "{:?}", run.failure);
        let c = run.cost;
        assert!(c.q3_rms_rad < 5e-5 && c.q4_rms_rad < 5e-5, "{c:?}");
        approx::assert_abs_diff_eq!(c.grf_rms_n, 0.0);
        // The knee works hard on this reference (|E| = 6.7 J); the simulated
        // energy must match inverse dynamics to 0.01 J (the printed scalar
        // robust term with ε = 1 misses by 0.16 J: its high-gain effort on
        // integration-level errors; see the robust docs).
        assert!(
            setup.reference_energy_j.abs() > 0.5,
            "reference energy {}",
            setup.reference_energy_j
        );
        assert!(c.e3_cost_j < 0.01, "{c:?} vs {}", setup.reference_energy_j);
        // Unloaded all along: the FSM starts in a swing state and never
        // reaches stance.
        assert!(run.state.iter().all(|&s| s >= 3), "{:?}", run.switches);
        approx::assert_abs_diff_eq!(
            c.cost,
            c.q3_rms_rad + c.q4_rms_rad + c.e3_cost_j / 100.0 + c.grf_rms_n / 200.0,
            epsilon = 1e-12
        );
    }

    #[test]
    fn drive_limits_saturate_torque_and_reject_speed() {
        // In the air the exact loop needs the reference's inverse-dynamics
        // torques; the unlimited run's peaks set the limits here.
        use crate::physics::{ActuatorLimits, JointLimit, LimitPolicy, LimitQuantity};
        let gains = SwitchedGains::repeated(TABLE_XIV_CANDIDATES[0], TABLE_XV_HIP).unwrap();
        let free = setup().simulate(&gains).unwrap();
        let knee_peak = free.peak_torque_nm[2];
        assert!(knee_peak > 1.0, "{:?}", free.peak_torque_nm);
        let cap = 0.95 * knee_peak;
        let knee = JointLimit { peak_torque: cap, ..JointLimit::UNLIMITED };
        let limits = ActuatorLimits {
            joints: [JointLimit::UNLIMITED, JointLimit::UNLIMITED, knee, JointLimit::UNLIMITED],
            policy: LimitPolicy::Saturate,
        };
        let mut limited = setup();
        limited.physics = limited.physics.with_limits(limits);
        let run = limited.simulate(&gains).unwrap();
        // The command never exceeds the cap, and with the default
        // anti-windup the loop survives it (see the anti-windup test).
        assert!(run.peak_torque_nm[2] <= cap * (1.0 + 1e-12), "{} > {cap}", run.peak_torque_nm[2]);
        assert!(run.failure.is_none(), "{:?}", run.failure);
        // The same limit as infeasible, and a speed limit below the
        // reference's knee speed: typed failures, infinite cost.
        let mut strict = setup();
        strict.physics = strict
            .physics
            .with_limits(ActuatorLimits { policy: LimitPolicy::Infeasible, ..limits });
        let run = strict.simulate(&gains).unwrap();
        assert!(
            matches!(run.failure, Some(StrideFailure::LimitExceeded(v)) if v.joint == 2 && v.quantity == LimitQuantity::Torque),
            "{:?}",
            run.failure
        );
        assert!(run.cost.cost.is_infinite());
        let knee_speed =
            limited.reference.velocities(2).iter().fold(0.0, |m: f64, v| m.max(v.abs()));
        let slow = JointLimit { peak_speed: 0.5 * knee_speed, ..JointLimit::UNLIMITED };
        let mut slow_setup = setup();
        slow_setup.physics = slow_setup.physics.with_limits(ActuatorLimits {
            joints: [JointLimit::UNLIMITED, JointLimit::UNLIMITED, slow, JointLimit::UNLIMITED],
            policy: LimitPolicy::Saturate,
        });
        let run = slow_setup.simulate(&gains).unwrap();
        assert!(
            matches!(run.failure, Some(StrideFailure::LimitExceeded(v)) if v.quantity == LimitQuantity::Speed),
            "{:?}",
            run.failure
        );
    }

    #[test]
    fn an_angle_dependent_knee_drive_saturates_its_share_and_bounds_the_angle() {
        // A knee drive behind a transmission whose torque cap falls with the
        // angle, sized so the unlimited run needs more than it can give, and
        // a parallel spring: the delivered command keeps the drive's share
        // within the cap at every step end; a table that does not cover the
        // stride's knee angles makes the stride infeasible by angle.
        use crate::physics::{
            ActuatorLimits, AngleEnvelope, JointLimit, LimitPolicy, LimitQuantity,
        };
        let gains = SwitchedGains::repeated(TABLE_XIV_CANDIDATES[0], TABLE_XV_HIP).unwrap();
        let free = setup().simulate(&gains).unwrap();
        let q3 = &free.q[2];
        let (lo, hi) =
            q3.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &q| (a.min(q), b.max(q)));
        let knee_peak = free.peak_torque_nm[2];
        let spring = 5.0;
        let rest = 0.5 * (lo + hi);
        let envelope = AngleEnvelope::tabulate(lo - 0.2, hi + 0.2, spring, rest, |q| {
            // 0.9 of the peak at the low end down to 0.6 at the high end.
            let w = (q - lo + 0.2) / (hi - lo + 0.4);
            ((0.9 - 0.3 * w) * knee_peak, 1e3)
        })
        .unwrap();
        let knee = JointLimit { envelope: Some(envelope), ..JointLimit::UNLIMITED };
        let limits = ActuatorLimits {
            joints: [JointLimit::UNLIMITED, JointLimit::UNLIMITED, knee, JointLimit::UNLIMITED],
            policy: LimitPolicy::Saturate,
        };
        let mut limited = setup();
        limited.physics = limited.physics.with_limits(limits);
        let run = limited.simulate(&gains).unwrap();
        assert!(run.failure.is_none(), "{:?}", run.failure);
        assert!(run.peak_limit_use[2] <= 1.0 + 1e-12, "{:?}", run.peak_limit_use);
        assert!(run.peak_limit_use[2] > 0.999, "the cap was reached: {:?}", run.peak_limit_use);
        // The recorded samples: |u3 - spring(q3)| within the cap at q3.
        for k in 0..run.time_s.len() {
            let (q, u) = (run.q[2][k], run.u[2][k]);
            let share = knee.drive_torque(u, q).abs() / knee.caps_at(q).0;
            assert!(share <= 1.0 + 1e-9, "t {} share {share}", run.time_s[k]);
        }
        // Unlimited joints report no use.
        assert!(run.peak_limit_use[0].abs() < 1e-15);
        // A table that stops short of the stride's largest knee angle.
        let short =
            AngleEnvelope::tabulate(lo - 0.2, 0.5 * (lo + hi), 0.0, 0.0, |_| (1e4, 1e3)).unwrap();
        let mut narrow = setup();
        narrow.physics = narrow.physics.with_limits(ActuatorLimits {
            joints: [
                JointLimit::UNLIMITED,
                JointLimit::UNLIMITED,
                JointLimit { envelope: Some(short), ..JointLimit::UNLIMITED },
                JointLimit::UNLIMITED,
            ],
            policy: LimitPolicy::Saturate,
        });
        let run = narrow.simulate(&gains).unwrap();
        assert!(
            matches!(run.failure, Some(StrideFailure::LimitExceeded(v)) if v.joint == 2 && v.quantity == LimitQuantity::Angle),
            "{:?}",
            run.failure
        );
        assert!(run.cost.cost.is_infinite());
    }

    /// Largest `|q4 - q4_ref|` (rad) and largest q4 step between samples
    /// (rad) of a run.
    fn ankle_excursion(setup: &StrideSetup, run: &StrideRun) -> (f64, f64) {
        let reference = setup.q_reference(3);
        let err = run.q[3].iter().zip(reference).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let step = run.q[3].windows(2).map(|w| (w[1] - w[0]).abs()).fold(0.0, f64::max);
        (err, step)
    }

    #[test]
    fn anti_windup_keeps_the_ankle_when_the_knee_is_capped_below_need() {
        use crate::physics::{ActuatorLimits, AntiWindup, JointLimit, LimitPolicy};
        let gains = SwitchedGains::repeated(TABLE_XIV_CANDIDATES[0], TABLE_XV_HIP).unwrap();
        let free = setup().simulate(&gains).unwrap();
        let (free_err, free_step) = ankle_excursion(&setup(), &free);
        let knee_peak = free.peak_torque_nm[2];
        let capped = |fraction: f64, anti_windup: AntiWindup| {
            let knee = JointLimit { peak_torque: fraction * knee_peak, ..JointLimit::UNLIMITED };
            let mut s = setup();
            s.physics = s
                .physics
                .with_limits(ActuatorLimits {
                    joints: [
                        JointLimit::UNLIMITED,
                        JointLimit::UNLIMITED,
                        knee,
                        JointLimit::UNLIMITED,
                    ],
                    policy: LimitPolicy::Saturate,
                })
                .with_anti_windup(anti_windup);
            let run = s.simulate(&gains).unwrap();
            let excursion = if run.failure.is_none() {
                ankle_excursion(&s, &run)
            } else {
                (f64::NAN, f64::NAN)
            };
            (run, excursion)
        };
        // Without anti-windup the knee's compensator winds up and, through
        // the knee terms of the ankle row of Y(v, a), throws the ankle more
        // than 10° between samples (measured: at 0.07 s with the knee capped
        // 5 % below need, at 0.01 s 20 % below). Held, the ankle stays within
        // 1 mrad of its reference (measured 0.03 / 0.39 mrad; 1e-6 mrad
        // unlimited) and moves no more between samples than unlimited.
        for fraction in [0.95, 0.8] {
            let (wound, _) = capped(fraction, AntiWindup::None);
            assert!(
                matches!(wound.failure, Some(StrideFailure::AnkleJump { .. })),
                "x{fraction}: {:?}",
                wound.failure
            );
            let (held, (err, step)) = capped(fraction, AntiWindup::ConditionalIntegration);
            assert!(held.failure.is_none(), "x{fraction}: {:?}", held.failure);
            assert!(held.peak_torque_nm[2] <= fraction * knee_peak * (1.0 + 1e-12));
            assert!(err < 1e-3, "x{fraction}: ankle {err} rad off (unlimited {free_err})");
            assert!(step < 1.001 * free_step, "x{fraction}: step {step} vs {free_step} rad");
            // The knee cannot follow: its error is what the cost sees.
            assert!(held.cost.q3_rms_rad > free.cost.q3_rms_rad);
        }
    }

    #[test]
    fn without_saturation_anti_windup_is_bit_identical() {
        // Limits ten times the unlimited run's peaks never saturate: with or
        // without anti-windup, and without limits, the runs are equal bit for
        // bit (the saturated branch is never taken).
        use crate::physics::{ActuatorLimits, AntiWindup, JointLimit, LimitPolicy};
        let gains = SwitchedGains::repeated(TABLE_XIV_CANDIDATES[1], TABLE_XV_HIP).unwrap();
        let mut base = demo_setup(Some(0.16)).unwrap();
        base.physics = LoopPhysics::as_built();
        let free = base.simulate(&gains).unwrap();
        assert!(free.failure.is_none(), "{:?}", free.failure);
        let joints = [0, 1, 2, 3].map(|j| JointLimit {
            peak_torque: 10.0 * free.peak_torque_nm[j],
            ..JointLimit::UNLIMITED
        });
        let limits = ActuatorLimits { joints, policy: LimitPolicy::Saturate };
        for anti_windup in [AntiWindup::None, AntiWindup::ConditionalIntegration] {
            let mut s = base.clone();
            s.physics = s.physics.with_limits(limits).with_anti_windup(anti_windup);
            let mut run = s.simulate(&gains).unwrap();
            // The limited run reports its use of the caps (a tenth of each,
            // at the peak); everything else equals the unlimited run.
            for j in 0..4 {
                assert!((run.peak_limit_use[j] - 0.1).abs() < 1e-12, "{:?}", run.peak_limit_use);
            }
            run.peak_limit_use = free.peak_limit_use;
            assert_eq!(run, free, "{anti_windup:?}");
            assert_eq!(run.cost.cost.to_bits(), free.cost.cost.to_bits());
        }
    }

    #[test]
    fn the_tag_changes_with_everything_the_cost_reads() {
        use contact::filter::DerivativeFilter;
        use contact::model::{Friction, NovelModel, NovelParams};
        let base = demo_setup(Some(0.16)).unwrap();
        let tag = |s: &StrideSetup| GainProblem::new(s).unwrap().tag();
        let t0 = tag(&base);
        assert!(t0.starts_with("chapter5-gains "), "{t0}");
        assert_eq!(tag(&base.clone()), t0, "deterministic");
        let contact_with = |params: NovelParams, friction: Friction, tau: f64| {
            TreadmillContact::new(
                NovelModel::new(params, friction, DerivativeFilter::new(tau).unwrap()).unwrap(),
            )
        };
        let m = *base.contact.model();
        let (p, f, tau) = (*m.params(), *m.friction(), m.filter().time_constant_s());
        let mut changes: Vec<(&str, StrideSetup)> = Vec::new();
        let mut push = |name, change: &dyn Fn(&mut StrideSetup)| {
            let mut s = base.clone();
            change(&mut s);
            changes.push((name, s));
        };
        push("reference sample", &|s| {
            let t = s.reference.time_s().to_vec();
            s.reference = SampledReference::from_fn(t, |t| {
                let mut a = demo_trajectory(t);
                a[0][2] += 1e-9;
                a
            })
            .unwrap();
        });
        push("GRF reference", &|s| s.grf_reference_n[7] += 1e-9);
        push("reference energy", &|s| s.reference_energy_j += 1e-12);
        push("plant", &|s| {
            let p = HipRobotParams::table_x_example().with_mass_scale(0.9);
            s.plant = RobotModel::new(p, SlideFriction::smoothed_default()).unwrap();
        });
        push("nominal", &|s| {
            let p = HipRobotParams::table_x_example().with_mass_scale(1.1);
            s.nominal = RobotModel::new(p, SlideFriction::smoothed_default()).unwrap();
        });
        push("contact threshold", &|s| {
            s.contact = contact_with(NovelParams { threshold_m: 0.161, ..p }, f, tau);
        });
        push("heel offset", &|s| s.contact = s.contact.with_heel_offset(0.03).unwrap());
        push("friction smoothing", &|s| {
            let smooth = Friction::new(f.mu(), f.belt_surface_velocity_m_per_s(), 0.01).unwrap();
            s.contact = contact_with(p, smooth, tau);
        });
        push("friction coefficient", &|s| {
            let g = Friction::new(
                0.25,
                f.belt_surface_velocity_m_per_s(),
                f.smoothing_velocity_m_per_s(),
            );
            s.contact = contact_with(p, g.unwrap(), tau);
        });
        push("derivative filter", &|s| s.contact = contact_with(p, f, 0.02));
        push("FSM table", &|s| {
            s.table = TransitionTable::with_thresholds(30.0, 25.0, -1.75, 0.04).unwrap();
        });
        push("FSM dwell", &|s| {
            s.table = TransitionTable::new(s.table.transitions().to_vec(), 0.05).unwrap();
        });
        push("sensing", &|s| s.sensing.ankle_offset_rad += 1e-3);
        push("robust term", &|s| s.robust = RobustTerm::off());
        push("hip gains", &|s| s.hip.k[0] *= 1.01);
        push("integration", &|s| {
            s.integration = Integration::Adaptive(crate::hip::Tolerances::ros2())
        });
        push("initial state", &|s| s.initial_state = Some(GaitState::SwingExtension));
        push("switch rule", &|s| s.physics.switching = crate::physics::SwitchRule::AsBuilt);
        push("compensation", &|s| s.physics = LoopPhysics::as_built());
        push("limits", &|s| {
            use crate::physics::{ActuatorLimits, JointLimit};
            s.physics = s.physics.with_limits(ActuatorLimits::rig_with_knee(JointLimit::UNLIMITED));
        });
        push("anti-windup", &|s| {
            s.physics = s.physics.with_anti_windup(crate::physics::AntiWindup::None);
        });
        push("E3 target", &|s| {
            *s = s.clone().with_e3_target(E3Target::RobotWithoutGround, s.reference_energy_j);
        });
        let mut seen = std::collections::HashSet::from([t0.clone()]);
        for (name, s) in &changes {
            let t = tag(s);
            assert!(seen.insert(t.clone()), "{name}: tag {t} not new");
        }
        // Gain bounds: the space is Table XIII's; a problem over another
        // space hashes differently.
        let mut p2 = GainProblem::new(&base).unwrap();
        p2.space = SearchSpace::new(
            (0..GAIN_COUNT).map(|i| Variable::continuous(format!("x{i}"), 0.1, 2.0)).collect(),
        )
        .unwrap();
        assert_ne!(p2.tag(), t0);
    }

    #[test]
    fn divergent_gains_give_infinite_cost_not_an_error() {
        // Through GainProblem: a gain vector out of (0, inf) is infeasible.
        let setup = setup();
        let problem = GainProblem::new(&setup).unwrap();
        let mut x =
            SwitchedGains::repeated(TABLE_XIV_CANDIDATES[0], TABLE_XV_HIP).unwrap().to_vector();
        x[3] = -1.0;
        assert_eq!(problem.cost(&x).map(f64::is_infinite), Ok(true));
        assert_eq!(problem.space().dim(), 50);
    }
}

#[cfg(test)]
mod integration_tests {
    //! Error-controlled vs fixed-step integration of a stride with ground
    //! contact (demonstration setup, contact threshold at 0.16 m so the foot
    //! strikes during the cycle).
    use super::*;
    use crate::hip::Tolerances;
    use crate::switched::{TABLE_XIV_CANDIDATES, TABLE_XV_HIP};

    /// The integrator studies were made on the as-built loop (all-joint
    /// feedforward, `z` carried unchanged), whose hard impacts they need.
    fn run(integration: Integration) -> StrideRun {
        let mut setup = demo_setup(Some(0.16)).unwrap();
        setup.integration = integration;
        setup.physics = LoopPhysics::as_built();
        let gains = SwitchedGains::repeated(TABLE_XIV_CANDIDATES[1], TABLE_XV_HIP).unwrap();
        setup.simulate(&gains).unwrap()
    }

    #[test]
    fn error_control_matches_a_very_fine_fixed_step_at_a_fraction_of_the_steps() {
        // Reference: fixed ROS2 at 1/64 ms (64 000 steps; 1/16 ms differs by
        // 0.011 J, so this one is within ~1e-3 J). Measured when written:
        // ΔE3 -75.634 J there; adaptive at 10x the Chapter V tolerances
        // -75.650 J in about 1700 steps; fixed 0.25 ms -75.704 J in 4000
        // steps.
        let fine = run(Integration::Fixed { substeps: 640, jacobian_every: 1 });
        let coarse_fixed = run(Integration::Fixed { substeps: 40, jacobian_every: 1 });
        let loose = run(Integration::Adaptive(Tolerances::ros2().scaled(10.0)));
        let default = run(Integration::Adaptive(Tolerances::ros2()));
        let tight = run(Integration::Adaptive(Tolerances::ros2().scaled(0.1)));
        for r in [&fine, &coarse_fixed, &loose, &default, &tight] {
            assert!(r.failure.is_none(), "{:?}", r.failure);
        }
        // The foot does strike: kilonewtons of GRF, tens of joules at the knee.
        assert!(fine.grf_vertical_n.iter().copied().fold(0.0, f64::max) > 1000.0);
        assert!(fine.cost.delta_e3_j.abs() > 10.0);
        let f = fine.cost;
        // Every tolerance level stays close to the fine fixed step (the FSM
        // is updated at step ends, so switch instants, and with them ΔE3,
        // carry an error of the order of the step near a switch).
        for (name, r) in [("loose", &loose), ("default", &default), ("tight", &tight)] {
            let c = r.cost;
            assert!((c.delta_e3_j - f.delta_e3_j).abs() < 0.05, "{name}: {c:?} vs {f:?}");
            assert!((c.q3_rms_rad - f.q3_rms_rad).abs() < 1e-5, "{name}: {c:?} vs {f:?}");
            assert!((c.q4_rms_rad - f.q4_rms_rad).abs() < 1e-5, "{name}: {c:?} vs {f:?}");
            assert!((c.cost - f.cost).abs() < 2e-3, "{name}: {c:?} vs {f:?}");
        }
        // Even the loose adaptive run beats the 0.25 ms fixed step in
        // accuracy with fewer steps; tighter tolerances take more steps.
        assert!(
            (loose.cost.delta_e3_j - f.delta_e3_j).abs()
                < (coarse_fixed.cost.delta_e3_j - f.delta_e3_j).abs()
        );
        assert!(loose.stats.accepted_steps < coarse_fixed.stats.accepted_steps);
        assert!(loose.stats.accepted_steps < default.stats.accepted_steps);
        assert!(default.stats.accepted_steps < tight.stats.accepted_steps);
        assert!(loose.stats.rejected_steps > 0 && loose.stats.min_step_s < 2.5e-4);
    }

    #[test]
    fn third_order_error_control_matches_the_fine_fixed_step_too() {
        // ROS34PW2 at 10x looser, default and 10x tighter Chapter V
        // tolerances against the same 1/64 ms fixed ROS2 reference, within
        // the bounds of the ROS2 test above; tighter tolerances take more
        // steps, and the steps grow more slowly with the tolerance than
        // ROS2's (third order: ~2.15x per decade against ~3.2x).
        use crate::hip::Method;
        let fine = run(Integration::Fixed { substeps: 640, jacobian_every: 1 });
        let third = |scale: f64| {
            run(Integration::Adaptive(
                Tolerances::ros2().scaled(scale).with_method(Method::Ros34pw2),
            ))
        };
        let (loose, default, tight) = (third(10.0), third(1.0), third(0.1));
        let f = fine.cost;
        for (name, r) in [("loose", &loose), ("default", &default), ("tight", &tight)] {
            assert!(r.failure.is_none(), "{name}: {:?}", r.failure);
            let c = r.cost;
            assert!((c.delta_e3_j - f.delta_e3_j).abs() < 0.05, "{name}: {c:?} vs {f:?}");
            assert!((c.q3_rms_rad - f.q3_rms_rad).abs() < 1e-5, "{name}: {c:?} vs {f:?}");
            assert!((c.q4_rms_rad - f.q4_rms_rad).abs() < 1e-5, "{name}: {c:?} vs {f:?}");
            assert!((c.cost - f.cost).abs() < 2e-3, "{name}: {c:?} vs {f:?}");
        }
        assert!(loose.stats.accepted_steps < default.stats.accepted_steps);
        assert!(default.stats.accepted_steps < tight.stats.accepted_steps);
        let ros2_tight = run(Integration::Adaptive(Tolerances::ros2().scaled(0.1)));
        assert!(
            tight.stats.accepted_steps < ros2_tight.stats.accepted_steps,
            "ROS34PW2 {:?} vs ROS2 {:?}",
            tight.stats,
            ros2_tight.stats
        );
    }

    #[test]
    fn third_order_with_a_jacobian_every_second_step_converges_on_hard_impacts() {
        // ROS34PW2's embedded estimate can miss the error of a step whose
        // W holds a Jacobian from before an impact: with one reused for 8
        // steps, ΔE3 was 0.03-0.27 J off the 1/64 ms run at 1/20-1/500 of the
        // Chapter V tolerances on this stride (measured when written), with
        // one every 2 steps within 1e-3 J at every level from x1 to x0.01.
        use crate::hip::Method;
        let fine = run(Integration::Fixed { substeps: 640, jacobian_every: 1 });
        for scale in [1.0, 0.1, 0.02] {
            let tol = Tolerances {
                jacobian_every: 2,
                ..Tolerances::ros2().scaled(scale).with_method(Method::Ros34pw2)
            };
            let r = run(Integration::Adaptive(tol));
            let error = r.cost.delta_e3_j - fine.cost.delta_e3_j;
            assert!(error.abs() < 2e-3, "x{scale}: ΔE3 {error:+.4} J off ({:?})", r.stats);
        }
        // The Chapter V default (ROS34PW2 at x0.01, Jacobian every 2 steps,
        // switches located) is as close. On this stride's kilonewton impacts
        // it is not cheap (measured when written: 41 778 accepted and 19 302
        // rejected steps, against 26 246 / 13 209 for ROS2 at x0.1); on the
        // Chapter V strides it takes 5.5x fewer steps than ROS2 at x1
        // (`docs/chapter5.md`).
        let default = run(Integration::chapter5());
        let error = default.cost.delta_e3_j - fine.cost.delta_e3_j;
        assert!(error.abs() < 2e-3, "default: ΔE3 {error:+.4} J off ({:?})", default.stats);
        assert!(default.failure.is_none(), "{:?}", default.failure);
    }

    #[test]
    fn located_switches_match_the_fine_fixed_step_switch_times() {
        // Without location a switch is taken at the end of the step that
        // crosses it (ROS34PW2 at 10x looser tolerances takes steps of up
        // to 1 ms); located to 1e-5 s, every switch is within 1e-5 s plus
        // the 1/64 ms reference step of the fine fixed-step run's (measured
        // when written: 0.98 ms plain, 4.4 µs located).
        use crate::hip::Method;
        let fine = run(Integration::Fixed { substeps: 640, jacobian_every: 1 });
        let loose = Tolerances::ros2().scaled(10.0).with_method(Method::Ros34pw2);
        let plain = run(Integration::Adaptive(loose));
        let located =
            run(Integration::Adaptive(Tolerances { switch_location_s: Some(1e-5), ..loose }));
        let worst = |r: &StrideRun| {
            assert_eq!(
                r.switches.len(),
                fine.switches.len(),
                "{:?} vs {:?}",
                r.switches,
                fine.switches
            );
            r.switches
                .iter()
                .zip(&fine.switches)
                .map(|((t, s), (tf, sf))| {
                    assert_eq!(s, sf);
                    (t - tf).abs()
                })
                .fold(0.0, f64::max)
        };
        assert!(fine.switches.len() >= 3, "{:?}", fine.switches);
        let (w_plain, w_located) = (worst(&plain), worst(&located));
        assert!(w_located < 1e-5 + 1.0 / 64_000.0 + 1e-9, "located: {w_located} s");
        assert!(w_plain > 2.0 * w_located, "plain {w_plain} s vs located {w_located} s");
        let bad = Tolerances { switch_location_s: Some(0.0), ..loose };
        let mut setup = demo_setup(Some(0.16)).unwrap();
        setup.integration = Integration::Adaptive(bad);
        let gains = SwitchedGains::repeated(TABLE_XIV_CANDIDATES[1], TABLE_XV_HIP).unwrap();
        assert!(matches!(setup.simulate(&gains), Err(ControlError::InvalidParameter { .. })));
    }

    #[test]
    fn zero_substeps_is_a_typed_error() {
        let mut setup = demo_setup(None).unwrap();
        setup.integration = Integration::Fixed { substeps: 0, jacobian_every: 1 };
        let gains = SwitchedGains::repeated(TABLE_XIV_CANDIDATES[0], TABLE_XV_HIP).unwrap();
        assert!(matches!(setup.simulate(&gains), Err(ControlError::InvalidParameter { .. })));
    }
}
