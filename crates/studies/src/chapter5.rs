//! Chapter V: the switched robust controller on the hip robot with the
//! novel contact model, on any trial (thesis Ch. V; `docs/chapter5.md`).
//!
//! The set-up of the closed-loop stride is a chain of public steps, which
//! [`stride_from_trial`] runs in order on a [`LoadedTrial`]:
//!
//! 1. [`crate::pipeline::robot_reference_of`]: IK, alignment and the robot
//!    reference q, q', q'' with heel and toe kinematics (Chapter II);
//! 2. [`reference_knee_power`]: 2-D inverse dynamics of the trial (the
//!    reference knee power);
//! 3. [`toe_off_stride`]: the K-th toe-off to toe-off stride (events by
//!    [`crate::events`], or the trial's own labels), whose GRF must be known
//!    (its stance on the force plate); for a C3D trial, the K-th of
//!    [`crate::trial::C3dLeg::known_toe_off_strides`] (swing plus a clean
//!    plate stance), and the set-up runs on the stretch of the record
//!    around it where the GRF is known;
//! 4. [`crate::pipeline::heel_leveling_offset`]: thesis §4.4 heel leveling;
//! 5. [`fit_stride_contact`]: the novel contact model fitted to the stride
//!    (Table VII PSO, best of 3 seeds + Nelder-Mead);
//! 6. [`reference_knee_energy_j`]: `-∫ P_knee dt` over the stride.
//!
//! On a treadmill trial the contact's friction moves with the belt (its
//! surface velocity estimated from the feet in stance); overground the
//! ground is still. [`study`] is the whole Chapter V study (BBO of the 50
//! gains, baselines, tables, figures) on such a stride.
//!
//! ```no_run
//! use studies::chapter5::{StrideOptions, stride_from_trial};
//! use studies::trial::{TrialSpec, load};
//! let trial = load(&TrialSpec::bundled())?;
//! let stride = stride_from_trial(&trial, &StrideOptions::default())?;
//! println!("reference knee energy {:.3} J", stride.setup.reference_energy_j);
//! # Ok::<(), studies::StudyError>(())
//! ```

pub mod knee_drive;
pub mod study;

pub use knee_drive::{KneeDrive, drive_limits, knee_drive};
pub use study::{Config, PhysicsChoice, Report, run};

use std::ops::Range;

use contact::filter::DerivativeFilter;
use contact::fit::{ContactFitProblem, ModelVariant, ParameterRanges, PreparedStride, StrideInput};
use contact::model::{BeltFriction, NovelModel, NovelParams};
use controllers::fsm::TransitionTable;
use controllers::hip::{HipSensing, Integration, TreadmillContact};
use controllers::reference::SampledReference;
use controllers::robust::RobustTerm;
use controllers::stride::StrideSetup;
use controllers::switched::TABLE_XV_HIP;
use evo_opt::{Pso, PsoSettings};
use gait_data::events::{GaitEventKind, GaitEvents};
use gait_data::inverse_dynamics::{
    InverseDynamics, InverseDynamicsConfig, LEG2D_CUTOFF_HZ, inverse_dynamics_2d,
};
use hiprobot_dynamics::{RobotModel, SlideFriction};
use serde::{Deserialize, Serialize};

use crate::events::{EVENT_LEVEL_N, grf_events, labelled_events};
use crate::trial::{LoadedTrial, TrialSpec};
use crate::{Diagnostic, StudyError};

/// Filter warm-up before the stride for the contact fit (s), as Chapter IV.
pub const FILTER_LEAD_IN_S: f64 = 0.3;
/// Smoothing velocity of the Coulomb friction's sign in the closed loop
/// (m/s); see `docs/chapter5.md`.
pub const FRICTION_SMOOTHING_M_PER_S: f64 = 0.01;
/// Seeds of the stride's contact fit (PSO runs 1..=3, each polished).
pub const CONTACT_FIT_SEEDS: u64 = 3;
/// A stance event found from the force plate farther than this from the
/// stride's labelled event does not close the stride (s).
const PLATE_EVENT_MATCH_S: f64 = 0.05;
/// Gravity for body weight (m/s²).
const G: f64 = 9.806_65;

/// What the trial lacks for a Chapter V stride.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SetupError {
    /// The Chapter III crank-slider cannot reach a knee angle the loop's
    /// knee drive needs.
    #[error(
        "the Chapter III crank-slider cannot reach the knee flexion angle {knee_flexion_rad:.3} rad its drive needs (the stride's knee angles and a margin of 20 degrees): {reason}"
    )]
    KneeLinkage {
        /// Knee flexion angle (rad).
        knee_flexion_rad: f64,
        /// Why the linkage fails there.
        reason: actuator::Infeasibility,
    },
    /// The trial has fewer toe-off to toe-off strides than asked for.
    #[error(
        "--stride {stride}: the trial has {available} toe-off to toe-off stride(s) ({toe_offs} toe off(s) at {level} N)"
    )]
    NoSuchStride {
        /// The stride asked for (1-based).
        stride: usize,
        /// Strides the trial has.
        available: usize,
        /// Toe offs found.
        toe_offs: usize,
        /// The event level (N).
        level: f64,
    },
    /// The stance of the stride is not on the force plate, so its GRF is
    /// unknown (overground: the foot stepped beside the plate).
    #[error(
        "toe-off to toe-off stride {stride} ({start_s:.3}-{end_s:.3} s): no force-plate stance of this foot closes it (a stride for Chapter V needs its swing and a stance on a plate); pick another with --stride"
    )]
    NoPlateStance {
        /// The stride (1-based).
        stride: usize,
        /// Its start (s).
        start_s: f64,
        /// Its end (s).
        end_s: f64,
    },
    /// Series of the set-up differ in length.
    #[error(
        "the robot reference has {reference} samples, the force plate {plate}, the inverse dynamics {inverse_dynamics}"
    )]
    LengthMismatch {
        /// Reference samples.
        reference: usize,
        /// Force-plate samples.
        plate: usize,
        /// Inverse-dynamics frames.
        inverse_dynamics: usize,
    },
    /// The stride holds an unfilled marker gap.
    #[error(
        "toe-off to toe-off stride {stride} ({start_s:.3}-{end_s:.3} s) holds an unfilled marker gap; pick another with --stride or allow longer gaps with --max-gap"
    )]
    StrideHasGap {
        /// The stride (1-based).
        stride: usize,
        /// Its start (s).
        start_s: f64,
        /// Its end (s).
        end_s: f64,
    },
    /// An overground (C3D) trial has no such toe-off to toe-off stride with
    /// the foot's GRF known at every frame (swing plus a clean plate stance).
    #[error(
        "toe-off to toe-off stride {stride} with the GRF known throughout does not exist: the trial has {available} (swing plus a clean plate stance of this foot); pick one with --stride, or the other foot with --side"
    )]
    NoKnownGrfStride {
        /// The stride asked for (1-based).
        stride: usize,
        /// Strides with the GRF known throughout.
        available: usize,
    },
    /// Inverse dynamics needs a trunk marker (the hip angle's upper segment).
    #[error(
        "the trial has no trunk marker for the inverse dynamics of the reference knee power; name it as the sixth of --markers"
    )]
    NoTrunkMarker,
}

/// How to build the stride.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct StrideOptions {
    /// Which toe-off to toe-off stride (1-based; 1 is the first).
    pub stride: usize,
    /// Thesis §4.4 heel leveling in the contact fit and the plant.
    pub heel_leveling: bool,
    /// Smoothing velocity of the contact's Coulomb friction sign (m/s; 0:
    /// the thesis' `sign`).
    pub friction_smoothing_m_per_s: f64,
    /// Overground (`true`: the ground is still) or treadmill (`false`: it
    /// moves with the belt); `None` from the file ([`is_overground`]).
    pub overground: Option<bool>,
}

impl Default for StrideOptions {
    fn default() -> Self {
        Self {
            stride: 1,
            heel_leveling: true,
            friction_smoothing_m_per_s: FRICTION_SMOOTHING_M_PER_S,
            overground: None,
        }
    }
}

/// Whether a trial file is an overground recording: Winter's Appendix A
/// and C3D lab trials are; CSU and OpenSim trials are on a treadmill.
pub fn is_overground(path: &std::path::Path) -> bool {
    !crate::chapter4::is_treadmill(path)
}

/// The Chapter V stride of a trial and everything derived from the data.
#[derive(Debug, Clone)]
pub struct TrialStride {
    /// The closed loop: plant, nominal model, contact, reference, GRF, knee energy, FSM, controller settings.
    pub setup: StrideSetup,
    /// RMS vertical-GRF error of the contact fit on this stride (N).
    pub contact_cost_n: f64,
    /// The fitted novel contact model's parameters.
    pub contact_params: NovelParams,
    /// How far the heel contact point is lowered (m; 0 without leveling).
    pub heel_offset_m: f64,
    /// The subject's body weight (N).
    pub body_weight_n: f64,
    /// Start and end of the stride (s, trial time).
    pub stride_s: (f64, f64),
    /// Thigh, shank and foot lengths of the subject (m).
    pub link_lengths_m: [f64; 3],
    /// Treadmill belt surface velocity (m/s; 0 overground).
    pub belt_surface_velocity_m_per_s: f64,
    /// Reference knee power from inverse dynamics over the stride (W).
    pub knee_power_w: Vec<f64>,
    /// The subject's knee flexion angle over the stride (rad, flexion
    /// positive; the robot's `q3` is its negative, see [`knee_drive()`]).
    pub knee_flexion_rad: Vec<f64>,
    /// The subject's internal knee moment over the stride (N m, extensor
    /// positive: `M_k` of Chapter III).
    pub knee_moment_nm: Vec<f64>,
    /// Overground trial (still ground).
    pub overground: bool,
    /// Which stride (1-based).
    pub stride: usize,
    /// What the set-up found doubtful (a contact fit that never touches the
    /// ground).
    pub diagnostics: Vec<Diagnostic>,
}

/// The former name of [`TrialStride`].
pub type BundledStride = TrialStride;

/// Step 2: 2-D inverse dynamics of the trial with its own leg and trunk
/// markers (`leg2d.m`'s model, thesis §3.1's knee power), low-passed at
/// [`LEG2D_CUTOFF_HZ`].
///
/// # Errors
/// [`SetupError::NoTrunkMarker`]; the inverse dynamics' errors.
pub fn reference_knee_power(loaded: &LoadedTrial) -> Result<InverseDynamics, StudyError> {
    let trunk = loaded.trunk_marker.as_deref().ok_or(SetupError::NoTrunkMarker)?;
    let m = &loaded.leg_markers;
    let config = InverseDynamicsConfig::leg2d(
        LEG2D_CUTOFF_HZ,
        [trunk, m[0].as_str(), m[1].as_str(), m[2].as_str(), m[3].as_str(), m[4].as_str()],
    );
    Ok(inverse_dynamics_2d(&loaded.trial, &config)?)
}

/// Step 3: the sample range (both ends included) of the `stride`-th
/// (1-based) toe-off to toe-off stride of `events`, checked to end with a
/// stance on the force plate: the vertical force `fy_n` has a heel strike
/// inside the stride and falls at its closing toe off (within 50 ms), so
/// the GRF of the whole stride, swing then stance, is known.
///
/// # Errors
/// [`SetupError::NoSuchStride`], [`SetupError::NoPlateStance`].
pub fn toe_off_stride(
    source: &std::path::Path,
    time_s: &[f64],
    fy_n: &[f64],
    events: &GaitEvents,
    stride: usize,
) -> Result<Range<usize>, StudyError> {
    let to = events.toe_offs();
    let available = to.len().saturating_sub(1);
    if stride == 0 || stride > available {
        return Err(SetupError::NoSuchStride {
            stride,
            available,
            toe_offs: to.len(),
            level: EVENT_LEVEL_N,
        }
        .into());
    }
    let (a, b) = (to[stride - 1], to[stride]);
    let plate = grf_events(source, time_s, fy_n)?;
    let on_plate =
        plate.events.iter().any(|e| {
            e.kind == GaitEventKind::HeelStrike && e.time_s > a.time_s && e.time_s < b.time_s
        }) && plate.events.iter().any(|e| {
            e.kind == GaitEventKind::ToeOff && (e.time_s - b.time_s).abs() <= PLATE_EVENT_MATCH_S
        });
    if !on_plate {
        return Err(SetupError::NoPlateStance { stride, start_s: a.time_s, end_s: b.time_s }.into());
    }
    Ok(a.index..b.index.min(time_s.len() - 1) + 1)
}

/// Step 5: the novel contact model fitted to the stride `window` of the
/// series (Chapter IV's method: Table VIII's ranges with the threshold
/// range from 1 cm below the stride's lowest point, Table VII PSO seeds
/// 1..=[`CONTACT_FIT_SEEDS`], each polished by Nelder-Mead, the best kept),
/// the filter warmed up over [`FILTER_LEAD_IN_S`] before it. Returns the
/// parameters and the RMS error (N).
///
/// # Errors
/// The contact fit's or optimizer's errors.
pub fn fit_stride_contact(
    input_series: &ContactSeries<'_>,
    window: Range<usize>,
) -> Result<(NovelParams, f64), StudyError> {
    let ContactSeries { time_s: t, heel_z_m, toe_z_m, heel_vx_m_per_s, toe_vx_m_per_s, fy_n } =
        *input_series;
    let (i0, i1) = (window.start, window.end - 1);
    let lead = t.iter().position(|&x| x >= t[i0] - FILTER_LEAD_IN_S).unwrap_or(0);
    let r = lead..i1 + 1;
    let cost_window = (i0 - lead)..(i1 + 1 - lead);
    let input = StrideInput {
        time_s: &t[r.clone()],
        heel_height_m: &heel_z_m[r.clone()],
        toe_height_m: &toe_z_m[r.clone()],
        heel_horizontal_velocity_m_per_s: &heel_vx_m_per_s[r.clone()],
        toe_horizontal_velocity_m_per_s: &toe_vx_m_per_s[r.clone()],
        measured_vertical_grf_n: &fy_n[r.clone()],
        cost_window: cost_window.clone(),
    };
    let prepared = PreparedStride::new(&input, DerivativeFilter::thesis())?;
    let low = cost_window
        .map(|i| input.heel_height_m[i].min(input.toe_height_m[i]))
        .fold(f64::INFINITY, f64::min);
    let ranges = ParameterRanges::table_viii().with_threshold(low - 0.01, low + 0.06);
    let problem = ContactFitProblem::new(prepared, ModelVariant::Novel, ranges)?;
    let pso = Pso::new(PsoSettings::thesis_contact())?;
    let options = evo_opt::MultiStartOptions {
        polish: Some(ContactFitProblem::polish_options(5)),
        ..evo_opt::MultiStartOptions::first_seeds(CONTACT_FIT_SEEDS)
    };
    let best = evo_opt::multi_start(&pso, &problem, &options)?;
    let (cost, x) = (best.best().best_cost(), best.best().best_values().to_vec());
    Ok((problem.decode(&x)?, cost))
}

/// Heel and toe kinematics with the vertical GRF, sample by sample (the
/// robot reference's samples).
#[derive(Debug, Clone, Copy)]
pub struct ContactSeries<'a> {
    /// Times (s).
    pub time_s: &'a [f64],
    /// Heel height above the walking surface (m).
    pub heel_z_m: &'a [f64],
    /// Toe height (m).
    pub toe_z_m: &'a [f64],
    /// Heel horizontal velocity (m/s).
    pub heel_vx_m_per_s: &'a [f64],
    /// Toe horizontal velocity (m/s).
    pub toe_vx_m_per_s: &'a [f64],
    /// Measured vertical GRF (N).
    pub fy_n: &'a [f64],
}

/// Step 6: the energy absorbed at the knee over the stride, `-∫ P dt` by
/// the trapezoid rule (J; thesis ΔE3 of the reference, §5.5).
pub fn reference_knee_energy_j(time_s: &[f64], knee_power_w: &[f64]) -> f64 {
    -(1..time_s.len().min(knee_power_w.len()))
        .map(|k| 0.5 * (knee_power_w[k] + knee_power_w[k - 1]) * (time_s[k] - time_s[k - 1]))
        .sum::<f64>()
}

/// The frames of stride `options.stride` of the trial (step 3) and the
/// stretch of the record the set-up runs on: the whole record, or with
/// unfilled marker gaps or a GRF known only on part of the record (an
/// overground C3D trial) the stretch around the stride where every marker
/// and the GRF are known.
fn stride_window(
    loaded: &LoadedTrial,
    options: &StrideOptions,
) -> Result<(Range<usize>, Range<usize>), StudyError> {
    let n_all = loaded.trial.len();
    let window = if let Some(c3d) = &loaded.c3d {
        // A C3D trial: the toe-off strides whose GRF is known throughout.
        let known = &c3d.known_toe_off_strides;
        let s = options.stride.checked_sub(1).and_then(|k| known.get(k)).ok_or(
            SetupError::NoKnownGrfStride { stride: options.stride, available: known.len() },
        )?;
        s.samples().start..s.samples().end.min(n_all)
    } else {
        // The stride, from the whole trial's force plate and events.
        let whole = loaded.trial.force_plate()?;
        let events = match labelled_events(&loaded.trial)? {
            Some(e) => e,
            None => grf_events(&loaded.path, &loaded.trial.time_s, &whole.fy_n)?,
        };
        toe_off_stride(&loaded.path, &loaded.trial.time_s, &whole.fy_n, &events, options.stride)?
    };
    // With unfilled marker gaps, or a GRF known only on part of the record
    // (an overground C3D trial), the set-up runs on the stretch around the
    // stride where every marker and the GRF are known.
    let mut seg = 0..n_all;
    if !loaded.is_complete() {
        let t = &loaded.trial.time_s;
        seg = crate::trial::complete_segments(loaded)
            .into_iter()
            .find(|s| s.start <= window.start && window.end <= s.end)
            .ok_or(SetupError::StrideHasGap {
                stride: options.stride,
                start_s: t[window.start],
                end_s: t[window.end - 1],
            })?;
    }
    if let Some(c3d) = &loaded.c3d {
        let known = &c3d.grf_known;
        let mut a = window.start;
        while a > seg.start && known[a - 1] {
            a -= 1;
        }
        let mut b = window.end;
        while b < seg.end && known[b] {
            b += 1;
        }
        seg = a..b;
    }
    Ok((window, seg))
}

/// The Chapter V stride of a loaded trial: the steps of the module docs in
/// order, then the closed loop ([`StrideSetup`]) with the subject's robot
/// (Table X with its link lengths and foot) as plant and nominal model, the
/// fitted contact (heel offset in the plant as in the fit), the stride's
/// reference and GRF, Table XI's FSM, the Table XV hip gains, a robust term
/// of 10 % of Θ0 and `Integration::chapter5`.
///
/// # Errors
/// [`StudyError`] naming the step that failed.
pub fn stride_from_trial(
    loaded: &LoadedTrial,
    options: &StrideOptions,
) -> Result<TrialStride, StudyError> {
    let n_all = loaded.trial.len();
    let (window, seg) = stride_window(loaded, options)?;
    let segment;
    let (loaded, offset) = if seg == (0..n_all) {
        (loaded, 0)
    } else {
        segment = LoadedTrial {
            trial: crate::pipeline::slice_trial(&loaded.trial, seg.clone()),
            ..loaded.clone()
        };
        (&segment, seg.start)
    };
    let trial = &loaded.trial;
    let id = reference_knee_power(loaded)?;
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
    } = crate::pipeline::robot_reference_of(loaded)?;
    let robot = RobotModel::new(params, SlideFriction::smoothed_default())?;
    let t = &reference.time_s;
    let n = t.len();
    let plate = trial.force_plate()?;
    if plate.fy_n.len() != n || id.time_s.len() != n {
        return Err(SetupError::LengthMismatch {
            reference: n,
            plate: plate.fy_n.len(),
            inverse_dynamics: id.time_s.len(),
        }
        .into());
    }
    let grf = plate.fy_n.clone();
    let overground = options.overground.unwrap_or_else(|| is_overground(&loaded.path));
    let window = window.start - offset..window.end - offset;
    let (i0, i1) = (window.start, window.end - 1);
    // Belt surface velocity: median horizontal velocity of the lower contact
    // point while the foot carries more than half the body weight.
    let body_weight_n = trial.body_mass_kg * G;
    let belt = if overground {
        0.0
    } else {
        crate::pipeline::belt_surface_velocity(&hz, &tz, &hvx, &tvx, &grf, 0.5 * body_weight_n)
    };
    // Thesis §4.4: a heel point that sits above the toe point in foot-flat
    // stance cannot be loaded by one contact threshold. Lower the heel by the
    // median mid-stance heel-over-toe height over the whole trial, both in
    // the contact fit and in the plant's heel contact point, so the fitted
    // model and the simulated foot agree.
    let heel_offset_m = if options.heel_leveling {
        crate::pipeline::heel_leveling_offset(&hz, &tz, &grf, EVENT_LEVEL_N)
    } else {
        0.0
    };
    let hz: Vec<f64> = hz.iter().map(|z| z - heel_offset_m).collect();
    let series = ContactSeries {
        time_s: t,
        heel_z_m: &hz,
        toe_z_m: &tz,
        heel_vx_m_per_s: &hvx,
        toe_vx_m_per_s: &tvx,
        fy_n: &grf,
    };
    let (contact_params, contact_cost_n) = fit_stride_contact(&series, window.clone())?;
    let mut diagnostics = loaded.diagnostics.clone();
    if let Some(d) = never_touches(&series, window.clone(), contact_params, belt, contact_cost_n)? {
        diagnostics.push(d);
    }
    let friction = BeltFriction::new(
        BeltFriction::thesis(belt)?.mu(),
        belt,
        options.friction_smoothing_m_per_s,
    )?;
    let contact = NovelModel::new(contact_params, friction, DerivativeFilter::thesis())?;
    // Reference trajectories over the stride.
    let slice = |v: &[f64]| v[i0..=i1].to_vec();
    let q: Vec<Vec<f64>> = (0..4).map(|j| slice(&reference.joints[j].position)).collect();
    let qd: Vec<Vec<f64>> = (0..4).map(|j| slice(&reference.joints[j].velocity)).collect();
    let qdd: Vec<Vec<f64>> = (0..4).map(|j| slice(&reference.joints[j].acceleration)).collect();
    let time = uniform_time(slice(t), &mut diagnostics);
    let knee_power_w: Vec<f64> =
        id.knee.power_w_per_kg[i0..=i1].iter().map(|p| p * trial.body_mass_kg).collect();
    let reference_energy_j = reference_knee_energy_j(&time, &knee_power_w);
    let knee_flexion_rad = id.knee.angle_rad[i0..=i1].to_vec();
    let knee_moment_nm: Vec<f64> =
        id.knee.moment_nm_per_kg[i0..=i1].iter().map(|m| -m * trial.body_mass_kg).collect();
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
    Ok(TrialStride {
        setup,
        contact_cost_n,
        contact_params,
        heel_offset_m,
        body_weight_n,
        stride_s: (time[0], time[time.len() - 1]),
        link_lengths_m: [leg.thigh_length_m, leg.shank_length_m, dims.foot_length_m],
        belt_surface_velocity_m_per_s: belt,
        knee_power_w,
        knee_flexion_rad,
        knee_moment_nm,
        overground,
        stride: options.stride,
        diagnostics,
    })
}

/// The Chapter V stride `options.stride` of the trial of `spec`, on a trial
/// of any length: [`crate::trial::load_toe_off_stride`] reads only the
/// record around it, then [`stride_from_trial`] builds the set-up there.
/// Returns the stride (numbered as in the record) and the part of the
/// record it was built on. A record no longer than the stride and
/// [`crate::trial::TOE_OFF_STRIDE_MARGIN_S`] on each side is read whole,
/// so the set-up is then that of [`stride_from_trial`] on [`load`]`(spec)`.
///
/// [`load`]: crate::trial::load
///
/// # Errors
/// As [`crate::trial::load_toe_off_stride`] and [`stride_from_trial`]; a
/// stride number in an error is the record's.
pub fn trial_stride(
    spec: &TrialSpec,
    options: &StrideOptions,
) -> Result<(TrialStride, LoadedTrial), StudyError> {
    let part = crate::trial::load_toe_off_stride(spec, options.stride)?;
    let in_part = StrideOptions { stride: part.stride_in_part, ..options.clone() };
    let renumber = |e: StudyError| match e {
        StudyError::Setup(SetupError::StrideHasGap { start_s, end_s, .. }) => {
            SetupError::StrideHasGap { stride: options.stride, start_s, end_s }.into()
        }
        StudyError::Setup(SetupError::NoPlateStance { start_s, end_s, .. }) => {
            SetupError::NoPlateStance { stride: options.stride, start_s, end_s }.into()
        }
        other => other,
    };
    let mut stride = stride_from_trial(&part.loaded, &in_part).map_err(renumber)?;
    stride.stride = part.record_stride;
    Ok((stride, part.loaded))
}

/// Time stamps rounded to the millisecond (Winter's Appendix A: 69.9
/// frames/s written as steps of 0.014 and 0.015 s) are put back on their
/// uniform frame clock (least squares), which the closed loop's sampled reference needs,
/// with a note; times off the uniform clock by more than 0.5 ms are kept
/// (and the set-up rejects them).
fn uniform_time(time: Vec<f64>, diagnostics: &mut Vec<Diagnostic>) -> Vec<f64> {
    let n = time.len();
    if n < 2 {
        return time;
    }
    // Least-squares clock t0 + k dt through the stamps.
    let k_mean = (n - 1) as f64 / 2.0;
    let t_mean = time.iter().sum::<f64>() / n as f64;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (k, t) in time.iter().enumerate() {
        sxy += (k as f64 - k_mean) * (t - t_mean);
        sxx += (k as f64 - k_mean).powi(2);
    }
    let dt = sxy / sxx;
    let t0 = t_mean - dt * k_mean;
    let clock = |k: usize| t0 + k as f64 * dt;
    let off = (0..n).map(|k| (time[k] - clock(k)).abs()).fold(0.0, f64::max);
    if off <= 1e-6 * dt || off > ROUNDED_TIME_S {
        return time;
    }
    diagnostics.push(Diagnostic::new(
        crate::Severity::Note,
        "time_stamps_rounded",
        format!(
            "the stride's time stamps are off a uniform {:.4} s clock by up to {:.2} ms (rounded in the file); the reference uses the uniform clock",
            dt,
            1e3 * off
        ),
    ));
    (0..n).map(clock).collect()
}

/// Largest rounding of a time stamp taken for a uniform clock (s).
const ROUNDED_TIME_S: f64 = 0.5e-3 + 1e-12;

/// A `contact_never_touches` warning when the fitted model's vertical force
/// stays below the event level over the whole stride.
fn never_touches(
    s: &ContactSeries<'_>,
    window: Range<usize>,
    params: NovelParams,
    belt: f64,
    cost_n: f64,
) -> Result<Option<Diagnostic>, StudyError> {
    let r = window.start.saturating_sub(1)..window.end;
    let input = StrideInput {
        time_s: &s.time_s[r.clone()],
        heel_height_m: &s.heel_z_m[r.clone()],
        toe_height_m: &s.toe_z_m[r.clone()],
        heel_horizontal_velocity_m_per_s: &s.heel_vx_m_per_s[r.clone()],
        toe_horizontal_velocity_m_per_s: &s.toe_vx_m_per_s[r.clone()],
        measured_vertical_grf_n: &s.fy_n[r.clone()],
        cost_window: 0..r.len(),
    };
    let filter = DerivativeFilter::thesis();
    let prepared = PreparedStride::new(&input, filter)?;
    let model = NovelModel::new(params, BeltFriction::thesis(belt)?, filter)?;
    let peak = prepared
        .simulate(&model)
        .forces
        .iter()
        .map(|f| f.total_vertical_n())
        .fold(f64::NEG_INFINITY, f64::max);
    Ok((peak < EVENT_LEVEL_N).then(|| {
        Diagnostic::new(
            crate::Severity::Warning,
            "contact_never_touches",
            format!(
                "the stride's fitted contact model never touches the ground (peak {peak:.1} N below the {EVENT_LEVEL_N} N event level; fit {cost_n:.1} N RMS): the closed loop walks in the air"
            ),
        )
    }))
}

/// [`stride_from_trial`] on the bundled CSU trial (right leg,
/// [`gait_data::data_dirs::BUNDLED_CSU_BODY_MASS_KG`]), its
/// first stride, with `heel_leveling` and `friction_smoothing_m_per_s`.
///
/// # Errors
/// As [`stride_from_trial`].
pub fn bundled_stride(
    heel_leveling: bool,
    friction_smoothing_m_per_s: f64,
) -> Result<TrialStride, StudyError> {
    let loaded = crate::trial::load(&TrialSpec::bundled())?;
    stride_from_trial(
        &loaded,
        &StrideOptions { heel_leveling, friction_smoothing_m_per_s, ..StrideOptions::default() },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use gait_data::events::GaitEvent;

    /// Toe offs at samples 0 and 70 (labels); the plate loads the foot from
    /// sample 30 to 69 (1000 N) or never (the stance fell beside it).
    fn case(on_plate: bool) -> Result<Range<usize>, StudyError> {
        let t: Vec<f64> = (0..100).map(|k| k as f64 * 0.01).collect();
        let fy: Vec<f64> = (0..100)
            .map(|k| if on_plate && (30..70).contains(&k) { 1000.0 } else { 0.0 })
            .collect();
        let to = |index: usize| GaitEvent { kind: GaitEventKind::ToeOff, time_s: t[index], index };
        let events = GaitEvents { events: vec![to(0), to(70)] };
        toe_off_stride(std::path::Path::new("case"), &t, &fy, &events, 1)
    }

    #[test]
    fn a_stride_needs_its_stance_on_the_plate() {
        assert_eq!(case(true).unwrap(), 0..71);
        let err = case(false).unwrap_err();
        assert!(
            matches!(err, StudyError::Setup(SetupError::NoPlateStance { stride: 1, .. })),
            "{err}"
        );
    }

    #[test]
    fn rounded_time_stamps_go_back_on_their_clock() {
        // 69.9 Hz frames written to the millisecond, as Winter's file does.
        let exact: Vec<f64> = (0..70).map(|k| k as f64 / 69.9).collect();
        let rounded: Vec<f64> = exact.iter().map(|t| (t * 1e3).round() / 1e3).collect();
        let mut notes = Vec::new();
        let clock = uniform_time(rounded, &mut notes);
        assert_eq!(notes.len(), 1);
        for (c, e) in clock.iter().zip(&exact) {
            assert!((c - e).abs() < 2e-5, "{c} vs {e}");
        }
        let dt: Vec<f64> = clock.windows(2).map(|w| w[1] - w[0]).collect();
        assert!(dt.iter().all(|d| (d - dt[0]).abs() < 1e-12));
        // Stamps 2 ms off a clock are not rounding: kept as they are.
        let mut jittered = exact.clone();
        jittered[10] += 2e-3;
        assert_eq!(uniform_time(jittered.clone(), &mut notes), jittered);
        assert_eq!(notes.len(), 1);
    }
}
