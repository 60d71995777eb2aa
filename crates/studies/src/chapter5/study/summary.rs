//! The typed `summary.json` of a Chapter V study: per BBO trial its gains
//! and cost terms, the baselines, the FSM and robustness checks, the data
//! and controller set-up, the thesis' values and the integration rows.

use controllers::cost::StrideCost;
use controllers::hip::Integration;
use controllers::physics::{KneeEnergyReport, LoopPhysics, RobotReferenceEnergy};
use evo_opt::BboSettings;
use serde::Serialize;

use super::PhysicsChoice;
use crate::Diagnostic;

/// The (5.21) terms of one simulated stride as `summary.json` names them;
/// one definition for the trials, baselines, robustness and fine-step rows.
#[derive(Debug, Serialize, Clone, Copy)]
pub struct CostTerms {
    /// Knee tracking RMS (rad).
    pub q3_rms_rad: f64,
    /// Ankle tracking RMS (rad).
    pub q4_rms_rad: f64,
    /// Knee-energy term (J).
    #[serde(rename = "e3_cost_J")]
    pub e3_cost_j: f64,
    /// GRF RMS error (N).
    #[serde(rename = "grf_rms_N")]
    pub grf_rms_n: f64,
    /// Cost (5.21).
    pub cost: f64,
    /// Energy absorbed at the knee (J).
    #[serde(rename = "delta_e3_J")]
    pub delta_e3_j: f64,
    /// The simulation diverged.
    pub diverged: bool,
}

impl From<StrideCost> for CostTerms {
    fn from(c: StrideCost) -> Self {
        Self {
            q3_rms_rad: c.q3_rms_rad,
            q4_rms_rad: c.q4_rms_rad,
            e3_cost_j: c.e3_cost_j,
            grf_rms_n: c.grf_rms_n,
            cost: c.cost,
            delta_e3_j: c.delta_e3_j,
            diverged: c.diverged,
        }
    }
}

/// One BBO trial.
#[derive(Debug, Clone, Serialize)]
pub struct TrialOut {
    /// Its seed.
    pub seed: u64,
    /// Cost terms of the optimum.
    #[serde(flatten)]
    pub terms: CostTerms,
    /// ΔE3 minus the reference knee energy (J).
    #[serde(rename = "delta_e3_minus_reference_J")]
    pub delta_e3_minus_reference_j: f64,
    /// Wall time (s).
    pub wall_time_s: f64,
    /// Cost evaluations.
    pub evaluations: usize,
    /// Infeasible evaluations.
    pub infeasible_evaluations: usize,
    /// The 50 optimized gains (state-major, Table XIII order).
    pub gains: Vec<f64>,
    /// The FSM of the optimized run.
    pub fsm: FsmCheck,
    /// Cost with plant masses and inertias scaled.
    pub robustness: Vec<RobustnessOut>,
    /// The same gains re-simulated more finely (adaptive: tolerances / 10;
    /// fixed steps: a quarter of the step): the integration sensitivity of
    /// each term.
    pub fine_step: RobustnessOut,
    /// What the loop did physically (peak torques, limit use, switch
    /// jumps, knee energy split).
    #[serde(flatten)]
    pub physics: LoopPhysicsOut,
}

/// What one simulated stride did physically, as `summary.json` names it
/// (flattened into each trial and baseline).
#[derive(Debug, Serialize, Clone)]
pub struct LoopPhysicsOut {
    /// Peak commanded torque (force) per joint: slide (N), hip, knee, ankle (N m).
    #[serde(rename = "peak_torque_Nm")]
    pub peak_torque_nm: [f64; 4],
    /// Per joint, the largest share of its drive's torque cap the command
    /// used (1 = at the cap; 0 without drive limits).
    pub peak_limit_use: [f64; 4],
    /// Per joint, the largest torque jump at an FSM switch (the deviation
    /// from the pre-switch command within the 5 ms after it; N, N m).
    #[serde(rename = "largest_switch_jump_Nm")]
    pub largest_switch_jump_nm: [f64; 4],
    /// Where the absorbed knee energy comes from, per stride and FSM state (J).
    #[serde(rename = "knee_energy_split_J")]
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub knee_energy_split_j: Option<KneeEnergyReport>,
}

/// The FSM over one simulated stride.
#[derive(Debug, Serialize, Clone)]
pub struct FsmCheck {
    /// States entered, in order (thesis numbers).
    pub sequence: Vec<usize>,
    /// Simulated time (s) at which each state of `sequence` was entered.
    pub entered_at_s: Vec<f64>,
    /// Every state visited exactly once, in ring order from the first
    /// ([`once_per_stride`](super::once_per_stride)); a final return to the first state, the next
    /// cycle's start at the stride's closing toe off, is allowed.
    pub once_in_order: bool,
    /// The sequence ends with that return to the first state.
    pub closes_cycle: bool,
    /// Shortest dwell (s) among completed states.
    pub min_dwell_s: f64,
    /// No dwell shorter than the table's minimum.
    pub no_chattering: bool,
}

impl FsmCheck {
    /// The FSM never entered a stance state (thesis states 0-2): the foot
    /// never took the ground, whatever the cost says.
    pub fn stuck_in_swing(&self) -> bool {
        !self.sequence.iter().any(|&s| s <= 2)
    }
}

/// Cost terms on a scaled plant.
#[derive(Debug, Clone, Serialize)]
pub struct RobustnessOut {
    /// Scale of the plant's masses and inertias.
    pub mass_inertia_scale: f64,
    /// Cost terms.
    #[serde(flatten)]
    pub terms: CostTerms,
}

/// A baseline gain set simulated once.
#[derive(Debug, Clone, Serialize)]
pub struct BaselineOut {
    /// Which gains.
    pub name: String,
    /// Cost terms.
    #[serde(flatten)]
    pub terms: CostTerms,
    /// Why the closed loop failed, if it did (an FSM that never leaves
    /// swing is a failure).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub failure: Option<String>,
    /// Integrated again with ROS2 after ROS34PW2 failed (`Tolerances::ros2_fallback`).
    pub fell_back_to_ros2: bool,
    /// The FSM.
    pub fsm: FsmCheck,
    /// What the loop did physically (peak torques, limit use, switch
    /// jumps, knee energy split).
    #[serde(flatten)]
    pub physics: LoopPhysicsOut,
}

/// What `summary.json` holds.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Reference knee energy over the stride (J).
    #[serde(rename = "reference_energy_J")]
    pub reference_energy_j: f64,
    /// The robot model's own knee energy along the reference (its inverse
    /// dynamics without ground force and with the contact model's), beside
    /// the human's `reference_energy_J` (J).
    #[serde(rename = "reference_energy_robot_J")]
    pub reference_energy_robot_j: RobotReferenceEnergy,
    /// The BBO trials.
    pub trials: Vec<TrialOut>,
    /// The baselines.
    pub baselines: Vec<BaselineOut>,
    /// The stride.
    pub data: DataOut,
    /// BBO settings.
    pub bbo: BboSettings,
    /// Controller settings.
    pub controller: ControllerOut,
    /// The thesis' Table XVI ranges.
    pub thesis: ThesisOut,
    /// Wall time of the run (s).
    pub wall_time_s: f64,
    /// What the run found doubtful.
    pub diagnostics: Vec<Diagnostic>,
}

/// The stride and its set-up.
#[derive(Debug, Clone, Serialize)]
pub struct DataOut {
    /// Trial, leg and stride.
    pub source: String,
    /// Stride start (s).
    pub stride_start_s: f64,
    /// Stride end (s).
    pub stride_end_s: f64,
    /// Reference samples.
    pub samples: usize,
    /// Body weight (N).
    #[serde(rename = "body_weight_N")]
    pub body_weight_n: f64,
    /// Thigh, shank, foot (m).
    pub link_lengths_m: [f64; 3],
    /// Belt surface velocity (m/s; 0 overground).
    pub belt_surface_velocity_m_per_s: f64,
    /// RMS error of the stride's contact fit (N).
    #[serde(rename = "contact_fit_cost_N")]
    pub contact_fit_cost_n: f64,
    /// The fitted contact model.
    pub contact_params: contact::model::NovelParams,
    /// Thesis §4.4 heel leveling: the heel contact point is this much lower
    /// than the IK heel point, in the contact fit and in the plant (m).
    pub heel_leveling_offset_m: f64,
    /// FSM state of the first sample.
    pub initial_fsm_state: usize,
}

/// Controller settings.
#[derive(Debug, Clone, Serialize)]
pub struct ControllerOut {
    /// Robust term ρ.
    pub rho: f64,
    /// Robust term ε.
    pub epsilon: f64,
    /// Compensator rate (1/s).
    pub compensator_rate_per_s: f64,
    /// FSM minimum dwell (s).
    pub fsm_min_dwell_s: f64,
    /// Table XV hip gains.
    pub hip_gains: controllers::switched::HipGains,
    /// The integrator, in words.
    pub integrator: &'static str,
    /// Its settings.
    pub integration: Integration,
    /// The loop's physics (switch rule, T_IC rows, drive limits).
    pub physics_choice: PhysicsChoice,
    /// Its settings.
    pub physics: LoopPhysics,
    /// The knee drive of [`PhysicsChoice::Limited`] (`None` otherwise).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub knee_drive: Option<crate::chapter5::KneeDrive>,
}

/// The thesis' Table XVI ranges.
#[derive(Debug, Clone, Serialize)]
pub struct ThesisOut {
    /// q3 RMS (rad).
    pub q3_rms_rad: [f64; 2],
    /// q4 RMS (rad).
    pub q4_rms_rad: [f64; 2],
    /// GRF RMS (N).
    #[serde(rename = "grf_rms_N")]
    pub grf_rms_n: [f64; 2],
    /// ΔE3 tolerance (J).
    #[serde(rename = "delta_e3_tolerance_J")]
    pub delta_e3_tolerance_j: f64,
    /// AB01's reference knee energy (J).
    #[serde(rename = "reference_energy_J")]
    pub reference_energy_j: f64,
}

/// The integration study's result (`Config::check_integration`).
#[derive(Debug, Clone, Serialize)]
pub struct IntegrationRow {
    /// Which gains.
    pub gains: String,
    /// Which integration setting.
    pub integration: String,
    /// Knee tracking RMS (rad).
    pub q3_rms_rad: f64,
    /// Ankle tracking RMS (rad).
    pub q4_rms_rad: f64,
    /// GRF RMS (N).
    #[serde(rename = "grf_rms_N")]
    pub grf_rms_n: f64,
    /// ΔE3 (J).
    #[serde(rename = "delta_e3_J")]
    pub delta_e3_j: f64,
    /// Cost (5.21).
    pub cost: f64,
    /// Accepted steps.
    pub accepted_steps: usize,
    /// Rejected steps.
    pub rejected_steps: usize,
    /// Right-hand-side calls.
    pub rhs_calls: usize,
    /// Smallest step (s).
    pub min_step_s: f64,
    /// Wall time (s).
    pub wall_time_s: f64,
    /// Why it failed, if it did.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub failure: Option<String>,
}
