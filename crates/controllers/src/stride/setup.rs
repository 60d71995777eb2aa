//! The stride set-up and its closed-loop run.

use hiprobot_dynamics::RobotModel;
use hiprobot_dynamics::ground::GroundContact;
use hiprobot_dynamics::kinematics::foot_kinematics;
use nalgebra::Vector4;

use super::{StrideFailure, StrideRun};
use crate::cost::{StrideCost, StrideSamples, StrideTargets, stride_cost};
use crate::error::ControlError;
use crate::fsm::{GaitState, TransitionTable};
use crate::hip::{
    HipSensing, Integration, LoopSample, LoopSettings, LoopStats, SwitchedController,
    TreadmillContact, simulate_closed_loop,
};
use crate::knee_drive::{DriveSample, KneeActuatorDrive};
use crate::physics::{LoopPhysics, SwitchRecord};
use crate::reference::SampledReference;
use crate::robust::{RobustControlLaw, RobustTerm};
use crate::sim::Reference;
use crate::switched::{HipGains, SwitchedGains};

/// Everything of a Chapter V stride simulation except the 50 gains.
///
/// A set-up from a gait trial comes from `studies::chapter5::stride_from_trial`
/// (reference, fitted contact, GRF, reference knee energy); [`demo_setup`](super::demo_setup)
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
    /// [`LoopPhysics::chapter5`]; [`LoopPhysics::as_built`] is the as-built
    /// loop).
    pub physics: LoopPhysics,
}

/// Where a stride starts: joint positions and velocities and the FSM state
/// (the controller's `z` starts on its manifold, the contact's states from
/// the foot's kinematics, as at every stride's start).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LoopStart {
    /// q1..q4 (m, rad, rad, rad).
    pub q: [f64; 4],
    /// q1'..q4'.
    pub qd: [f64; 4],
    /// FSM state.
    pub state: GaitState,
}

/// What a run with a knee drive recorded besides its [`StrideRun`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DrivenRun {
    /// The drive at every recorded sample (empty for a failed run).
    pub samples: Vec<DriveSample>,
    /// Where the stride ended (`None` for a failed run).
    pub end: Option<LoopStart>,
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

    /// The largest `(M^-1)_jj` of the controller's nominal model at the
    /// reference samples, per joint (1/kg for the slide, 1/(kg m^2) for
    /// the hip, knee and ankle): the inverse of the smallest inertia a
    /// joint's feedback acts on, what bounds its gains under sampling
    /// ([`crate::switched::capped_for_sampling`]).
    ///
    /// # Errors
    /// [`ControlError::InvalidReference`] if `M` is singular at a sample.
    pub fn largest_inverse_inertia(&self) -> Result<[f64; 4], ControlError> {
        let r = &self.reference;
        let mut out = [0.0f64; 4];
        for k in 0..r.time_s().len() {
            let q = Vector4::from([0, 1, 2, 3].map(|j| r.positions(j)[k]));
            let m = hiprobot_dynamics::dynamics::mass_matrix(self.nominal.theta(), &q);
            let inverse = m.try_inverse().ok_or_else(|| ControlError::InvalidReference {
                reason: format!("the nominal mass matrix is singular at reference sample {k}"),
            })?;
            for (j, o) in out.iter_mut().enumerate() {
                *o = o.max(inverse[(j, j)]);
            }
        }
        Ok(out)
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
        Ok(self.simulate_driven(gains, None, None)?.0)
    }

    /// [`Self::simulate`] with the knee command realized by `drive`
    /// ([`crate::knee_drive`]); also what the drive did at every recorded
    /// sample (empty for a failed run).
    ///
    /// # Errors
    /// As [`Self::simulate`] and [`KneeActuatorDrive::validate`].
    pub fn simulate_with_knee_drive(
        &self,
        gains: &SwitchedGains,
        drive: &KneeActuatorDrive,
    ) -> Result<(StrideRun, Vec<DriveSample>), ControlError> {
        let (run, driven) = self.simulate_driven(gains, Some(drive), None)?;
        Ok((run, driven.samples))
    }

    /// [`Self::simulate_with_knee_drive`] from `start` instead of the
    /// reference's first sample and the classified FSM state (`None`: from
    /// there), so that consecutive strides continue one another; also where
    /// the stride ended.
    ///
    /// # Errors
    /// As [`Self::simulate_with_knee_drive`].
    pub fn simulate_knee_drive_from(
        &self,
        gains: &SwitchedGains,
        drive: &KneeActuatorDrive,
        start: Option<&LoopStart>,
    ) -> Result<(StrideRun, DrivenRun), ControlError> {
        self.simulate_driven(gains, Some(drive), start)
    }

    /// [`Self::simulate`] with an optional knee drive.
    fn simulate_driven(
        &self,
        gains: &SwitchedGains,
        drive: Option<&KneeActuatorDrive>,
        start: Option<&LoopStart>,
    ) -> Result<(StrideRun, DrivenRun), ControlError> {
        let (first, samples, failure) =
            self.simulate_with(gains, self.integration, drive, start)?;
        let fallback = match (failure, self.integration) {
            (Some(ode::OdeError::StepSizeTooSmall { .. }), Integration::Adaptive(tol)) => {
                tol.ros2_fallback()
            }
            _ => None,
        };
        match fallback {
            Some(tol) => {
                let (mut run, samples, _) =
                    self.simulate_with(gains, Integration::Adaptive(tol), drive, start)?;
                run.stats.fell_back_to_ros2 = true;
                Ok((run, samples))
            }
            None => Ok((first, samples)),
        }
    }

    /// [`Self::simulate`] with `integration`, without the ROS2 fallback;
    /// also the drive's samples and the integrator's error if that is why
    /// the run failed.
    #[allow(clippy::type_complexity, reason = "a private triple")]
    fn simulate_with(
        &self,
        gains: &SwitchedGains,
        integration: Integration,
        drive: Option<&KneeActuatorDrive>,
        start: Option<&LoopStart>,
    ) -> Result<(StrideRun, DrivenRun, Option<ode::OdeError>), ControlError> {
        let dt = self.validate()?;
        let t = self.reference.time_s();
        let n = t.len();
        let t0 = t[0];
        let initial = match start {
            Some(s) => s.state,
            None => self.initial_state.unwrap_or_else(|| self.classify_first_sample()),
        };
        // The loop runs on the stride's own clock: sample k at k dt, dt
        // rounded to the nanosecond. Its arithmetic (step ends, record and
        // dwell times, reference lookups) is then the same bits wherever the
        // stride sits on the trial's clock, so a stride shifted in time gives
        // the same run; the times it reports are moved back by t0.
        let dt = (dt * 1e9).round() / 1e9;
        let local_reference = self.reference.retimed((0..n).map(|k| k as f64 * dt).collect())?;
        let law =
            RobustControlLaw::new(4, 2, self.nominal.theta().0.to_vec(), self.robust.clone())?;
        let mut controller = SwitchedController::new(
            law,
            self.nominal,
            gains.gain_sets(),
            &local_reference,
            self.sensing,
            self.table.clone(),
            initial,
            0.0,
        )?
        .with_physics(self.physics)?;
        if let Some(d) = drive {
            controller = controller.with_knee_drive(d.clone())?;
        }
        let (mut q0, mut qd0, mut qdd0) = ([0.0; 4], [0.0; 4], [0.0; 4]);
        local_reference.sample(0.0, &mut q0, &mut qd0, &mut qdd0);
        if let Some(s) = start {
            (q0, qd0) = (s.q, s.qd);
        }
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
            0.0,
            &Vector4::from(q0),
            &Vector4::from(qd0),
            &settings,
        );
        let switches: Vec<(f64, GaitState)> =
            controller.fsm().switches().iter().map(|&(ts, s)| (t0 + ts, s)).collect();
        let switch_log: Vec<SwitchRecord> = controller
            .switch_log()
            .iter()
            .map(|r| SwitchRecord { t_s: t0 + r.t_s, window_end_s: t0 + r.window_end_s, ..*r })
            .collect();
        let (record, stats) = match result {
            Ok((r, stats)) if r.len() == n => (r, stats),
            Ok((r, stats)) if r.len() < n => {
                let t_s = r.last().map_or(0.0, |s| s.t_s);
                let why = match controller.violation() {
                    Some(v) => StrideFailure::LimitExceeded(v),
                    None => StrideFailure::AnkleJump { t_s },
                }
                .shifted(t0);
                let mut run = self.failed_run(stats, switches, why);
                run.switch_log = switch_log;
                run.peak_torque_nm = controller.peak_abs_u();
                run.peak_limit_use = controller.peak_limit_use();
                return Ok((run, DrivenRun::default(), None));
            }
            Ok((r, _)) => {
                return Err(ControlError::InvalidReference {
                    reason: format!("recorded {} samples for {n} reference samples", r.len()),
                });
            }
            Err(ControlError::Simulation { t_s, source }) => {
                let why = StrideFailure::from_ode(&source, t_s).shifted(t0);
                let run = self.failed_run(LoopStats::default(), switches, why);
                return Ok((run, DrivenRun::default(), Some(source)));
            }
            Err(e) => return Err(e),
        };
        let RecordColumns { q, u, heel, toe, grf, absorbed, state, drive_samples } =
            record_columns(&record, t0);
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
        let failure = self.completed_run_failure(&cost, &q[3], &switches);
        let cost = if failure.is_some() { StrideCost::diverged() } else { cost };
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
        let end = record.last().map(|s| LoopStart { q: s.q, qd: s.qd, state: s.state });
        Ok((run, DrivenRun { samples: drive_samples, end }, None))
    }

    /// Why a run that recorded every sample failed, if it did: a diverged
    /// cost (an ankle jump at the first jump of `q4_rad`, a non-finite
    /// sample otherwise), or a loaded stride whose FSM (`switches`) never
    /// left swing.
    fn completed_run_failure(
        &self,
        cost: &StrideCost,
        q4_rad: &[f64],
        switches: &[(f64, GaitState)],
    ) -> Option<StrideFailure> {
        let t = self.reference.time_s();
        let never_left_swing =
            self.grf_reference_n.iter().any(|&g| g > crate::fsm::HEEL_LOAD_THRESHOLD_N)
                && switches
                    .iter()
                    .all(|(_, s)| matches!(s, GaitState::SwingFlexion | GaitState::SwingExtension));
        if cost.diverged {
            let jump = q4_rad
                .windows(2)
                .position(|w| (w[1] - w[0]).abs() > crate::cost::MAX_ANKLE_JUMP_RAD);
            Some(match jump {
                Some(k) => StrideFailure::AnkleJump { t_s: t[k + 1] },
                None => StrideFailure::NonFiniteSample,
            })
        } else if never_left_swing {
            Some(StrideFailure::NeverLeftSwing)
        } else {
            None
        }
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

/// The columns of a run's record: joint angles and torques, heel, toe and
/// total vertical GRF, the knee energy absorbed and the FSM state per
/// sample, and the knee drive's samples on the trial's clock.
struct RecordColumns {
    q: Vec<Vec<f64>>,
    u: Vec<Vec<f64>>,
    heel: Vec<f64>,
    toe: Vec<f64>,
    grf: Vec<f64>,
    absorbed: Vec<f64>,
    state: Vec<usize>,
    drive_samples: Vec<DriveSample>,
}

/// The columns of `record`, a run on the stride's own clock; the drive's
/// sample times are moved by `t0` (s) onto the trial's.
fn record_columns(record: &[LoopSample], t0: f64) -> RecordColumns {
    let n = record.len();
    let mut q: Vec<Vec<f64>> = (0..4).map(|_| Vec::with_capacity(n)).collect();
    let mut u: Vec<Vec<f64>> = (0..4).map(|_| Vec::with_capacity(n)).collect();
    let mut heel = Vec::with_capacity(n);
    let mut toe = Vec::with_capacity(n);
    let mut grf = Vec::with_capacity(n);
    let mut absorbed = Vec::with_capacity(n);
    let mut state = Vec::with_capacity(n);
    let mut drive_samples = Vec::new();
    for s in record {
        if let Some(mut d) = s.drive {
            d.t_s += t0;
            drive_samples.push(d);
        }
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
    RecordColumns { q, u, heel, toe, grf, absorbed, state, drive_samples }
}
