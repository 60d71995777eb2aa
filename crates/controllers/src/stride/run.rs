//! What one stride recorded, and why a stride failed.

use crate::cost::StrideCost;
use crate::fsm::GaitState;
use crate::hip::LoopStats;
use crate::physics::{KneeEnergyReport, LimitViolation, SwitchRecord, ToeOffTimes};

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
    pub(super) fn from_ode(e: &ode::OdeError, t_s: f64) -> Self {
        match *e {
            ode::OdeError::NonFiniteState { t, index } => Self::Diverged { t_s: t, index },
            ode::OdeError::StepSizeTooSmall { t, step_s } => Self::StepUnderflow { t_s: t, step_s },
            ode::OdeError::TooManySteps { t, max_steps } => Self::StepBudget { t_s: t, max_steps },
            _ => Self::Integrator { t_s },
        }
    }

    /// The same failure with its time moved by `offset_s`.
    pub(super) fn shifted(self, offset_s: f64) -> Self {
        match self {
            Self::AnkleJump { t_s } => Self::AnkleJump { t_s: t_s + offset_s },
            Self::Diverged { t_s, index } => Self::Diverged { t_s: t_s + offset_s, index },
            Self::StepUnderflow { t_s, step_s } => {
                Self::StepUnderflow { t_s: t_s + offset_s, step_s }
            }
            Self::StepBudget { t_s, max_steps } => {
                Self::StepBudget { t_s: t_s + offset_s, max_steps }
            }
            Self::Integrator { t_s } => Self::Integrator { t_s: t_s + offset_s },
            Self::LimitExceeded(v) => {
                Self::LimitExceeded(LimitViolation { t_s: v.t_s + offset_s, ..v })
            }
            Self::NonFiniteSample | Self::NeverLeftSwing => self,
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
    /// cap; 0 without [`LoopPhysics::limits`](crate::physics::LoopPhysics::limits)).
    #[serde(default)]
    pub peak_limit_use: [f64; 4],
    /// Where the knee's absorbed energy comes from (`None` for a failed run
    /// or without [`LoopPhysics::knee_energy_split`](crate::physics::LoopPhysics::knee_energy_split)).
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
