//! The Chapter V closed-loop stride on the bundled CSU trial (thesis Ch. V;
//! `docs/chapter5.md`): one place that builds it for `reproduce chapter5`,
//! the criterion bench of a real stride and users' own studies.
//!
//! ```no_run
//! let stride = studies::chapter5::bundled_stride(true, studies::chapter5::FRICTION_SMOOTHING_M_PER_S)?;
//! println!("reference knee energy {:.3} J", stride.setup.reference_energy_j);
//! # Ok::<(), studies::chapter5::SetupError>(())
//! ```

use contact::filter::DerivativeFilter;
use contact::fit::{
    ContactFitProblem, ModelVariant, ParameterRanges, PreparedStride, StrideInput, level_crossings,
};
use contact::model::{Friction, NovelModel};
use controllers::fsm::TransitionTable;
use controllers::hip::{HipSensing, Integration, TreadmillContact};
use controllers::reference::SampledReference;
use controllers::robust::RobustTerm;
use controllers::stride::StrideSetup;
use controllers::switched::TABLE_XV_HIP;
use evo_opt::{Pso, PsoSettings, RunOptions};
use hiprobot_dynamics::{RobotModel, SlideFriction};

/// Body mass of the bundled CSU subject (kg), as in Chapters III and IV.
pub const CSU_BODY_MASS_KG: f64 = 67.2;
/// Vertical GRF level that defines heel strike / toe off (N), as Chapter IV.
pub const EVENT_LEVEL_N: f64 = 50.0;
/// Filter warm-up before the stride for the contact fit (s), as Chapter IV.
const FILTER_LEAD_IN_S: f64 = 0.3;
/// Inverse-dynamics low-pass cutoff (Hz), as Chapter III.
const ID_CUTOFF_HZ: f64 = 6.0;
/// Smoothing velocity of the Coulomb friction's sign in the closed loop
/// (m/s); see `docs/chapter5.md`.
pub const FRICTION_SMOOTHING_M_PER_S: f64 = 0.01;
/// Gravity for body weight (m/s²).
const G: f64 = 9.806_65;

/// Why the bundled stride could not be built.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    /// Reading or processing the trial.
    #[error("gait data: {0}")]
    GaitData(#[from] gait_data::error::GaitDataError),
    /// IK and alignment.
    #[error("pipeline: {0}")]
    Pipeline(#[from] crate::pipeline::PipelineError),
    /// The robot model.
    #[error("robot: {0}")]
    Robot(#[from] hiprobot_dynamics::DynamicsError),
    /// The contact fit or model.
    #[error("contact: {0}")]
    Contact(#[from] contact::ContactError),
    /// The optimizer of the contact fit.
    #[error("optimizer: {0}")]
    Optimizer(#[from] evo_opt::EvoOptError),
    /// The controller setup.
    #[error("controller: {0}")]
    Control(#[from] controllers::ControlError),
    /// The data do not have what the stride needs.
    #[error("{0}")]
    Data(String),
}

/// The Chapter V stride of the bundled CSU trial and everything derived
/// from the data (`docs/chapter5.md`, "`reproduce chapter5`").
#[derive(Debug, Clone)]
pub struct BundledStride {
    /// The closed loop: plant, nominal model, contact, reference, GRF, knee energy, FSM, controller settings.
    pub setup: StrideSetup,
    /// RMS vertical-GRF error of the contact fit on this stride (N).
    pub contact_cost_n: f64,
    /// The fitted novel contact model's parameters.
    pub contact_params: contact::model::NovelParams,
    /// How far the heel contact point is lowered (m; 0 without leveling).
    pub heel_offset_m: f64,
    /// The subject's body weight (N).
    pub body_weight_n: f64,
    /// Start and end of the stride (s, trial time).
    pub stride_s: (f64, f64),
    /// Thigh, shank and foot lengths of the subject (m).
    pub link_lengths_m: [f64; 3],
    /// Treadmill belt surface velocity (m/s).
    pub belt_surface_velocity_m_per_s: f64,
    /// Reference knee power from inverse dynamics over the stride (W).
    pub knee_power_w: Vec<f64>,
}

/// The Chapter V setup on the bundled CSU trial, as `reproduce chapter5`
/// runs it: IK and alignment (`crate::pipeline::robot_reference`), 2-D
/// inverse dynamics for the reference knee energy, the first toe-off to
/// toe-off stride, the novel contact model fitted to it by PSO (Table VII,
/// best of 3 seeds + Nelder-Mead), optionally with the heel leveled
/// (thesis §4.4), the closed loop's Coulomb friction smoothed by
/// `friction_smoothing_m_per_s` (0: the thesis' `sign`), and
/// `Integration::chapter5`.
///
/// # Errors
/// [`SetupError`] naming the step that failed.
pub fn bundled_stride(
    heel_leveling: bool,
    friction_smoothing_m_per_s: f64,
) -> Result<BundledStride, SetupError> {
    use gait_data::inverse_dynamics::{InverseDynamicsConfig, inverse_dynamics_2d};

    let bundled = gait_data::data_dirs::bundled_csu_trial();
    let mut trial = gait_data::readers::csu::read_csu_trial(&bundled, CSU_BODY_MASS_KG)?;
    gait_data::gaps::fill_trial_gaps(
        &mut trial,
        &[],
        &gait_data::gaps::GapPolicy::default_for_markers(),
    )?;
    let id = inverse_dynamics_2d(&trial, &InverseDynamicsConfig::leg2d_csu_right(ID_CUTOFF_HZ))?;
    let crate::pipeline::RobotReference {
        dimensions: dims,
        reference,
        leg,
        params,
        heel_z_m: hz,
        toe_z_m: tz,
        heel_vx_m_per_s: hvx,
        toe_vx_m_per_s: tvx,
        ..
    } = crate::pipeline::robot_reference(&trial, "R")?;
    let robot = RobotModel::new(params, SlideFriction::smoothed_default())?;
    let t = &reference.time_s;
    let n = t.len();
    let plate = trial.force_plate()?;
    if plate.fy_n.len() != n || id.time_s.len() != n {
        return Err(SetupError::Data(format!(
            "reference has {n} samples, force plate {}, inverse dynamics {}",
            plate.fy_n.len(),
            id.time_s.len()
        )));
    }
    let grf = plate.fy_n.clone();
    // First toe-off to toe-off stride.
    let to: Vec<_> =
        level_crossings(t, &grf, EVENT_LEVEL_N).into_iter().filter(|c| !c.rising).collect();
    let [a, b, ..] = to.as_slice() else {
        return Err(SetupError::Data("the bundled trial has fewer than two toe offs".into()));
    };
    let (i0, i1) = (a.index, b.index.min(n - 1));
    // Belt surface velocity: median horizontal velocity of the lower contact
    // point while the foot carries more than half the body weight.
    let body_weight_n = CSU_BODY_MASS_KG * G;
    let belt =
        crate::pipeline::belt_surface_velocity(&hz, &tz, &hvx, &tvx, &grf, 0.5 * body_weight_n);
    // Thesis §4.4: the CSU heel point sits ~3 cm above the toe point in
    // foot-flat stance, so one contact threshold cannot load the heel. Lower
    // the heel by the median mid-stance heel-over-toe height over the whole
    // trial (Chapter IV's `csu-bundled-leveled` rule), both in the contact fit
    // and in the plant's heel contact point, so the fitted model and the
    // simulated foot agree.
    let heel_offset_m = if heel_leveling {
        crate::pipeline::heel_leveling_offset(&hz, &tz, &grf, EVENT_LEVEL_N)
    } else {
        0.0
    };
    let hz: Vec<f64> = hz.iter().map(|z| z - heel_offset_m).collect();
    // Contact fit on this stride (Chapter IV method).
    let lead = t.iter().position(|&x| x >= t[i0] - FILTER_LEAD_IN_S).unwrap_or(0);
    let r = lead..i1 + 1;
    let window = (i0 - lead)..(i1 + 1 - lead);
    let input = StrideInput {
        time_s: &t[r.clone()],
        heel_height_m: &hz[r.clone()],
        toe_height_m: &tz[r.clone()],
        heel_horizontal_velocity_m_per_s: &hvx[r.clone()],
        toe_horizontal_velocity_m_per_s: &tvx[r.clone()],
        measured_vertical_grf_n: &grf[r.clone()],
        cost_window: window.clone(),
    };
    let filter = DerivativeFilter::thesis();
    let prepared = PreparedStride::new(&input, filter)?;
    let low = window
        .clone()
        .map(|i| input.heel_height_m[i].min(input.toe_height_m[i]))
        .fold(f64::INFINITY, f64::min);
    let ranges = ParameterRanges::table_viii().with_threshold(low - 0.01, low + 0.06);
    let problem = ContactFitProblem::new(prepared, ModelVariant::Novel, ranges)?;
    let mut best: Option<(f64, Vec<f64>)> = None;
    for seed in 1..=3 {
        let pso = Pso::new(PsoSettings::thesis_contact())?;
        let res =
            pso.minimize(&problem, RunOptions { parallel: false, ..RunOptions::seeded(seed) })?;
        let polished = problem.polish(&res.best_values, 5)?;
        if best.as_ref().is_none_or(|(c, _)| polished.cost_n < *c) {
            best = Some((polished.cost_n, polished.values));
        }
    }
    let (contact_cost_n, x) = best.ok_or_else(|| SetupError::Data("no contact fit".into()))?;
    let contact_params = problem.decode(&x)?;
    let friction = Friction::new(Friction::thesis(belt)?.mu(), belt, friction_smoothing_m_per_s)?;
    let contact = NovelModel::new(contact_params, friction, filter)?;
    // Reference trajectories over the stride.
    let slice = |v: &[f64]| v[i0..=i1].to_vec();
    let q: Vec<Vec<f64>> = (0..4).map(|j| slice(&reference.joints[j].position)).collect();
    let qd: Vec<Vec<f64>> = (0..4).map(|j| slice(&reference.joints[j].velocity)).collect();
    let qdd: Vec<Vec<f64>> = (0..4).map(|j| slice(&reference.joints[j].acceleration)).collect();
    let time = slice(t);
    let knee_power_w: Vec<f64> =
        id.knee.power_w_per_kg[i0..=i1].iter().map(|p| p * CSU_BODY_MASS_KG).collect();
    // Trapezoid: the energy absorbed at the knee, -∫ P dt.
    let reference_energy_j = -(1..time.len())
        .map(|k| 0.5 * (knee_power_w[k] + knee_power_w[k - 1]) * (time[k] - time[k - 1]))
        .sum::<f64>();
    let setup = StrideSetup {
        plant: robot,
        nominal: robot,
        contact: TreadmillContact::new(contact).with_heel_offset(heel_offset_m)?,
        reference: SampledReference::new(time.clone(), q, qd, qdd)?,
        grf_reference_n: slice(&grf),
        reference_energy_j,
        table: TransitionTable::table_xi(),
        sensing: HipSensing::robot_frame(),
        robust: RobustTerm::relative_to(robot.theta().0.as_slice(), 0.1)?,
        hip: TABLE_XV_HIP,
        integration: Integration::chapter5(),
        initial_state: None,
        physics: controllers::physics::LoopPhysics::as_built(),
    };
    Ok(BundledStride {
        setup,
        contact_cost_n,
        contact_params,
        heel_offset_m,
        body_weight_n,
        stride_s: (time[0], time[time.len() - 1]),
        link_lengths_m: [leg.thigh_length_m, leg.shank_length_m, dims.foot_length_m],
        belt_surface_velocity_m_per_s: belt,
        knee_power_w,
    })
}
