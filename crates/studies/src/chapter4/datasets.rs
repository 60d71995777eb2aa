//! The trials a Chapter IV run fits: the bundled CSU trial, Winter's
//! Appendix A and OpenSim subject01 from the shared data, or a user's trial,
//! reduced to heel and toe heights, GRF and events, and cut into strides.

use std::path::Path;

use gait_data::data_dirs::BUNDLED_CSU_BODY_MASS_KG;
use gait_data::events::{GaitEvent, GaitEvents};
use gait_data::table::Trial2d;

use super::fit::index_at;
use super::{Config, EVENT_MATCH_S, FILTER_LEAD_IN_S, G, MIN_SEGMENT_FRAMES, OPENSIM_BODY_MASS_KG};
use crate::events::{EVENT_LEVEL_N, labelled_events};
use crate::trial::TrialSpec;
use crate::{Diagnostic, Severity, StudyError};

/// One trial reduced to what the contact fit needs.
#[derive(Debug, Clone)]
pub(super) struct Dataset {
    pub(super) name: String,
    pub(super) source: String,
    pub(super) kinematics: String,
    pub(super) time_s: Vec<f64>,
    pub(super) heel_z_m: Vec<f64>,
    pub(super) toe_z_m: Vec<f64>,
    pub(super) heel_vx: Vec<f64>,
    pub(super) toe_vx: Vec<f64>,
    pub(super) grf_vertical_n: Vec<f64>,
    pub(super) grf_horizontal_n: Vec<f64>,
    pub(super) body_mass_kg: f64,
    pub(super) belt_surface_velocity_m_per_s: f64,
    pub(super) treadmill: bool,
    /// Events labelled in the file (Winter's TOR/HCR), used instead of the
    /// GRF events when the force plate saw only one stance.
    pub(super) labelled_events: Option<GaitEvents>,
    /// Unfilled marker gaps behind missing samples: (marker, frames, why).
    gaps: Vec<(String, std::ops::Range<usize>, String)>,
    /// What reading the trial reported (substitute markers), for the report.
    pub(super) trial_diagnostics: Vec<Diagnostic>,
    /// Which of its strides are fitted, and their numbers.
    pub(super) numbers: StrideNumbers,
}

/// How a dataset's strides are numbered and which are fitted: all of a
/// whole record, numbered from 1; or those of a `--strides` selection in a
/// part of the record, with the record's numbers.
#[derive(Debug, Clone)]
pub(super) struct StrideNumbers {
    /// The record's number of the first toe-off stride of the dataset.
    pub(super) first_toe_off: usize,
    /// The record's number of the first heel-strike stride of the dataset.
    pub(super) first_heel_strike: usize,
    /// The heel-strike strides selected (number, start and end time, s);
    /// `None`: every stride.
    selected: Option<Vec<(usize, f64, f64)>>,
    /// Whether a selection holding the record's first heel-strike stride
    /// also fits the toe-off window that starts before it (a block of a
    /// whole-record run, which fits what the whole record fits).
    leading_toe_off: bool,
    /// The record's frames of the part read (`None`: the whole record).
    pub(super) frames: Option<[usize; 2]>,
}

impl StrideNumbers {
    /// Every stride of a whole record.
    pub(super) fn all() -> Self {
        Self {
            first_toe_off: 1,
            first_heel_strike: 1,
            selected: None,
            leading_toe_off: false,
            frames: None,
        }
    }

    /// Whether the stride is fitted: with a selection, a selected
    /// heel-strike stride's HS-HS window, and the TO-TO window that starts
    /// at its toe off (and, with [`Self::leading_toe_off`], the one before
    /// the record's first heel strike).
    pub(super) fn wanted(&self, s: &StrideSpec) -> bool {
        let Some(selected) = &self.selected else { return true };
        let t = s.start.time_s;
        match s.window {
            "HS-HS" => selected.iter().any(|(k, _, _)| *k == s.stride),
            _ => selected
                .iter()
                .any(|(k, a, b)| (*a < t && t < *b) || (self.leading_toe_off && *k == 1 && t < *a)),
        }
    }
}

/// Which stride of a dataset.
pub(super) struct StrideSpec {
    pub(super) window: &'static str,
    pub(super) stride: usize,
    pub(super) start: GaitEvent,
    pub(super) end: GaitEvent,
}

/// Sample ranges of a stride: `(lead-in start .. tail end, cost window
/// relative to it, first and last stride sample)`. The stride runs from the
/// sample at its first event to the sample at the next one, both included;
/// the filter starts [`FILTER_LEAD_IN_S`] earlier, and a tail of
/// [`EVENT_MATCH_S`] after it lets the event matcher see a late modelled
/// event; both are cut short by a missing sample.
pub(super) fn stride_ranges(
    ds: &Dataset,
    s: &StrideSpec,
) -> (std::ops::Range<usize>, std::ops::Range<usize>, usize, usize) {
    let (i0, i1) = (s.start.index, s.end.index.min(ds.time_s.len() - 1));
    let mut lead = index_at(&ds.time_s, ds.time_s[i0] - FILTER_LEAD_IN_S);
    let mut tail = index_at(&ds.time_s, ds.time_s[i1] + EVENT_MATCH_S).max(i1);
    // Lead-in and tail stop short of a missing sample (an unfilled gap).
    let complete = |k: usize| {
        [
            &ds.heel_z_m,
            &ds.toe_z_m,
            &ds.heel_vx,
            &ds.toe_vx,
            &ds.grf_vertical_n,
            &ds.grf_horizontal_n,
        ]
        .iter()
        .all(|v| v[k].is_finite())
    };
    if let Some(k) = (lead..i0).rev().find(|&k| !complete(k)) {
        lead = k + 1;
    }
    if let Some(k) = (i1 + 1..=tail).find(|&k| !complete(k)) {
        tail = k - 1;
    }
    (lead..tail + 1, (i0 - lead)..(i1 + 1 - lead), i0, i1)
}

/// The diagnostic leaving the stride out, if a series it needs has a
/// missing (non-finite) sample in its range.
pub(super) fn missing_sample(ds: &Dataset, s: &StrideSpec) -> Option<Diagnostic> {
    let (_, _, i0, i1) = stride_ranges(ds, s);
    let r = i0..i1 + 1;
    let series = [
        ("heel height", &ds.heel_z_m),
        ("toe height", &ds.toe_z_m),
        ("heel velocity", &ds.heel_vx),
        ("toe velocity", &ds.toe_vx),
        ("vertical GRF", &ds.grf_vertical_n),
        ("horizontal GRF", &ds.grf_horizontal_n),
    ];
    series.iter().find_map(|(what, v)| {
        let k = r.clone().find(|&k| !v[k].is_finite())?;
        let t = &ds.time_s;
        let gaps: Vec<String> = ds
            .gaps
            .iter()
            .map(|(marker, f, why)| {
                format!(
                    "marker {marker} missing for {} frames ({:.3}-{:.3} s): {why}",
                    f.len(),
                    t[f.start],
                    t[f.end - 1]
                )
            })
            .collect();
        let grf_unknown = what.contains("GRF") && crate::trial::is_c3d(Path::new(&ds.source));
        let cause = if grf_unknown {
            " (the foot's GRF is not known there: a stance off the force plates, or one shared with the other foot or partly off the plate)".to_owned()
        } else if gaps.is_empty() {
            String::new()
        } else {
            format!(" (unfilled gaps of the trial, IK only on complete segments of at least {MIN_SEGMENT_FRAMES} frames: {})", gaps.join("; "))
        };
        Some(Diagnostic::new(
            Severity::Excluded,
            "stride_excluded_missing_sample",
            format!(
                "{} {} stride {} ({:.2}-{:.2} s) left out: {what} is missing at {:.3} s{cause}",
                ds.name, s.window, s.stride, s.start.time_s, s.end.time_s, t[k]
            ),
        ))
    })
}

/// Whether a trial file is a treadmill trial: CSU and OpenSim files are;
/// Winter's Appendix A and C3D lab trials are overground.
pub fn is_treadmill(path: &Path) -> bool {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    !(name.starts_with("winter_A1") || ext == "c3d")
}

/// What [`load_datasets`] returns: the datasets, the data left out (one
/// line each) and the strides left out for a marker gap.
pub(super) type LoadedDatasets = (Vec<Dataset>, Vec<String>, Vec<Diagnostic>);

/// The datasets of a run, the data left out (one line each) and the
/// strides of a `block` left out for a marker gap. With `block` (a block of
/// a whole-record run, on its record scanned once) only the record around
/// those heel-strike strides is read, as with [`Config::strides`], but a stride left out is a diagnostic
/// rather than an error.
pub(super) fn load_datasets(
    config: &Config,
    block: Option<(&crate::trial::ScannedRecord, &[usize])>,
) -> Result<LoadedDatasets, StudyError> {
    let mut skipped = Vec::new();
    if let Some(spec) = &config.trial {
        let (selected, left_out) = match (block, &config.strides) {
            (Some((record, numbers)), _) => record.load_stride_block(spec, numbers)?,
            (None, Some(numbers)) => (crate::trial::load_strides(spec, numbers)?, Vec::new()),
            (None, None) => {
                let loaded = crate::trial::load(spec)?;
                let labelled = match &loaded.c3d {
                    // A C3D leg: plate events on the plates, the file's or the
                    // markers' events off them; strides whose GRF is unknown
                    // anywhere (a stance off the plates) are left out as holding a
                    // missing sample, so the fits are on clean plate stances.
                    Some(c3d) => Some(c3d.events.clone()),
                    None => labelled_events(&loaded.trial)?,
                };
                let (ik, markers) = trial_datasets(&loaded, labelled)?;
                return Ok((vec![ik, markers], skipped, Vec::new()));
            }
        };
        let mut out = Vec::with_capacity(2 * selected.windows.len());
        for (w, part) in selected.windows.iter().enumerate() {
            let numbers = StrideNumbers {
                first_toe_off: part.first_toe_off_stride(),
                first_heel_strike: part.first_heel_strike_stride(),
                selected: Some(
                    selected
                        .strides
                        .iter()
                        .filter(|s| s.window == w)
                        .map(|s| (s.number, s.stride.start.time_s, s.stride.end.time_s))
                        .collect(),
                ),
                leading_toe_off: block.is_some(),
                frames: Some([part.first_frame(), part.first_frame() + part.trial.len()]),
            };
            // The record's events, detected on its whole force plate.
            let (mut ik, mut markers) = trial_datasets(part, crate::trial::gait_events(part)?)?;
            ik.numbers = numbers.clone();
            markers.numbers = numbers;
            out.extend([ik, markers]);
        }
        return Ok((out, skipped, left_out));
    }
    let spec = TrialSpec::bundled();
    let bundled = spec.resolved_path();
    let csu_raw = gait_data::readers::csu::read_csu_trial(&bundled, BUNDLED_CSU_BODY_MASS_KG)?;
    let csu_markers = dataset_from_trial("csu-bundled-markers", &csu_raw, true, ("RHEE", "RMT5"))?;
    let mut csu = csu_raw;
    gait_data::gaps::fill_trial_gaps(
        &mut csu,
        &[],
        &gait_data::gaps::GapPolicy::default_for_markers(),
    )?;
    let csu_ik = with_ik_kinematics(
        &csu_markers,
        "csu-bundled",
        &crate::pipeline::robot_reference(&csu, "R")?,
    )?;
    let csu_leveled = leveled_heel(&csu_ik, "csu-bundled-leveled");
    let mut datasets = vec![csu_ik, csu_leveled, csu_markers];
    match gait_data::data_dirs::shared_data_dir_checked()? {
        None => skipped.push(format!(
            "shared data: {} is not set, only the bundled trial is fitted",
            gait_data::data_dirs::SHARED_DATA_ENV
        )),
        Some(dir) => {
            let shared_csu = dir.join("csu-leg2d").join("rawdata.txt");
            if std::fs::read(&shared_csu).ok() == std::fs::read(&bundled).ok() {
                skipped
                    .push(format!("{}: byte-identical to the bundled trial", shared_csu.display()));
            } else {
                let t =
                    gait_data::readers::csu::read_csu_trial(&shared_csu, BUNDLED_CSU_BODY_MASS_KG)?;
                datasets.push(dataset_from_trial(
                    "csu-shared-markers",
                    &t,
                    true,
                    ("RHEE", "RMT5"),
                )?);
            }
            let w = dir.join("winter");
            let winter = gait_data::readers::winter::read_winter_trial(
                &w.join("winter_A1_raw_marker_coordinates_cm.csv"),
                &w.join("winter_A5_reaction_forces_moments.csv"),
            )?;
            let mut wm =
                dataset_from_trial("winter-appendix-a-markers", &winter, false, ("heel", "mt5"))?;
            // One force plate: the second right stance (from HCR 97) is not
            // recorded, so strides come from Winter's own event labels.
            wm.labelled_events = labelled_events(&winter)?;
            let names = ["gtro_hip", "lek_knee", "lm_ankle", "heel", "mt5"].map(String::from);
            let winter_ik = with_ik_kinematics(
                &wm,
                "winter-appendix-a",
                &crate::pipeline::robot_reference_named(&winter, &names)?,
            )?;
            let winter_leveled = leveled_heel(&winter_ik, "winter-appendix-a-leveled");
            datasets.extend([winter_ik, winter_leveled, wm]);
            datasets.push(load_opensim(&dir.join("opensim-subject01"))?);
            skipped.push(
                "opensim-subject01 IK path: the walking trial has no trochanter, knee or ankle markers; heel/toe markers used directly"
                    .into(),
            );
            skipped.push("ccf-orthotrak: no heel or MT5 markers".into());
            skipped.push("csu-leg2d/example_vertical_grf.csv: no markers".into());
        }
    }
    Ok((datasets, skipped, Vec::new()))
}

/// The two datasets of a user's trial: heel and toe from the IK pipeline
/// (on each complete marker segment when gaps were left unfilled), and the
/// measured heel and toe markers; `labelled` events replace the GRF events.
fn trial_datasets(
    loaded: &crate::trial::LoadedTrial,
    labelled: Option<GaitEvents>,
) -> Result<(Dataset, Dataset), StudyError> {
    let name = loaded
        .path
        .file_stem()
        .map_or_else(|| "input".to_owned(), |s| s.to_string_lossy().into_owned());
    let treadmill = is_treadmill(&loaded.path);
    let heel_toe = (loaded.leg_markers[3].as_str(), loaded.leg_markers[4].as_str());
    let mut markers =
        dataset_from_trial(&format!("{name}-markers"), &loaded.trial, treadmill, heel_toe)?;
    markers.labelled_events = labelled;
    markers.trial_diagnostics = loaded.diagnostics.clone();
    let ik = if loaded.is_complete() {
        with_ik_kinematics(&markers, &name, &crate::pipeline::robot_reference_of(loaded)?)?
    } else {
        // Unfilled marker gaps: the pipeline on each complete segment.
        let (series, longest) =
            crate::pipeline::segmented_foot_kinematics(loaded, MIN_SEGMENT_FRAMES)?;
        let [hz, tz, hvx, tvx] = series;
        let reference = crate::pipeline::RobotReference {
            heel_z_m: hz,
            toe_z_m: tz,
            heel_vx_m_per_s: hvx,
            toe_vx_m_per_s: tvx,
            reference: gait_data::alignment::ReferenceTrajectories {
                time_s: markers.time_s.clone(),
                ..longest.reference.clone()
            },
            ..longest
        };
        let mut ik = with_ik_kinematics(&markers, &name, &reference)?;
        ik.gaps = loaded
            .gaps
            .unfilled
            .iter()
            .map(|u| (u.gap.column.clone(), u.frames(), u.reason.to_string()))
            .collect();
        ik.kinematics.push_str(
            "; unfilled marker gaps: IK on each complete marker segment separately (IK RMS of the longest)",
        );
        ik
    };
    Ok((ik, markers))
}

/// Heel and toe from the thesis pipeline ([`crate::pipeline`]): subject
/// dimensions from the walking trial, 2-D IK, §2.2.3 alignment with the lab
/// origin as datum, §2.2.4 resampling, then the hip-robot foot kinematics
/// (2.19)-(2.22) and `v = J q'`.
fn with_ik_kinematics(
    base: &Dataset,
    name: &str,
    robot: &crate::pipeline::RobotReference,
) -> Result<Dataset, StudyError> {
    let crate::pipeline::RobotReference {
        ik,
        reference,
        heel_z_m: hz,
        toe_z_m: tz,
        heel_vx_m_per_s: hvx,
        toe_vx_m_per_s: tvx,
        ..
    } = robot;
    if reference.time_s.len() != base.time_s.len() {
        return Err(StudyError::Trial {
            path: base.source.clone().into(),
            reason: format!(
                "the IK reference has {} samples, the force plate {}",
                reference.time_s.len(),
                base.time_s.len()
            ),
        });
    }
    let body_weight = base.body_mass_kg * G;
    let belt = if base.treadmill {
        crate::pipeline::belt_surface_velocity(
            hz,
            tz,
            hvx,
            tvx,
            &base.grf_vertical_n,
            0.5 * body_weight,
        )
    } else {
        0.0
    };
    let [_, _, _, rms_heel, rms_toe] = ik.rms_per_marker_m;
    Ok(Dataset {
        name: name.to_owned(),
        kinematics: format!(
            "heel/toe of the triangular foot (2.19)-(2.22) from the aligned reference q (IK RMS {:.1} mm; heel {:.1} mm, toe {:.1} mm), heights above the walking surface",
            1e3 * ik.rms_m,
            1e3 * rms_heel,
            1e3 * rms_toe
        ),
        heel_z_m: hz.clone(),
        toe_z_m: tz.clone(),
        heel_vx: hvx.clone(),
        toe_vx: tvx.clone(),
        belt_surface_velocity_m_per_s: belt,
        time_s: reference.time_s.clone(),
        ..base.clone()
    })
}

/// OpenSim subject01: markers at 60 Hz, right-foot GRF at 600 Hz linearly
/// interpolated to the marker times. Toe marker: R.Toe.Lat (lateral toe,
/// the closest to the thesis' fifth metatarsal head).
fn load_opensim(dir: &Path) -> Result<Dataset, StudyError> {
    let trc = gait_data::readers::trc::read_trc(&dir.join("subject01_walk1.trc"))?;
    let mut trial = gait_data::readers::trc::trc_to_trial2d(&trc, OPENSIM_BODY_MASS_KG)?;
    let mot = gait_data::readers::mot::read_mot(&dir.join("subject01_walk1_grf.mot"))?;
    let plate = gait_data::readers::mot::grf_to_force_plate2d(&mot, "")?;
    let grf_t = mot.table.time_s();
    let interp =
        |v: &[f64]| trial.time_s.iter().map(|&t| interpolate(grf_t, v, t)).collect::<Vec<f64>>();
    trial.force_plate = Some(gait_data::table::ForcePlate2d {
        fx_n: interp(&plate.fx_n),
        fy_n: interp(&plate.fy_n),
        mz_nm: interp(&plate.mz_nm),
    });
    let mut ds =
        dataset_from_trial("opensim-subject01-markers", &trial, true, ("R.Heel", "R.Toe.Lat"))?;
    ds.source = format!(
        "{} + {} (right foot, 600 Hz interpolated to 60 Hz)",
        dir.join("subject01_walk1.trc").display(),
        "subject01_walk1_grf.mot"
    );
    Ok(ds)
}

fn interpolate(t: &[f64], v: &[f64], x: f64) -> f64 {
    let i = t.partition_point(|&s| s < x);
    if i == 0 {
        return v[0];
    }
    if i >= t.len() {
        return v[t.len() - 1];
    }
    let f = (x - t[i - 1]) / (t[i] - t[i - 1]);
    v[i - 1] + f * (v[i] - v[i - 1])
}

/// A dataset of measured heel and toe markers (named heel, toe). A
/// missing sample stays NaN: the strides that hold one are left out.
fn dataset_from_trial(
    name: &str,
    trial: &Trial2d,
    treadmill: bool,
    (heel_name, toe_name): (&str, &str),
) -> Result<Dataset, StudyError> {
    let heel = trial.marker(heel_name)?;
    let toe = trial.marker(toe_name)?;
    let plate = trial.force_plate()?;
    let t = &trial.time_s;
    let heel_vx = central_difference(t, &heel.x_m);
    let toe_vx = central_difference(t, &toe.x_m);
    let body_weight = trial.body_mass_kg * G;
    let belt = if treadmill {
        crate::pipeline::belt_surface_velocity(
            &heel.y_m,
            &toe.y_m,
            &heel_vx,
            &toe_vx,
            &plate.fy_n,
            0.5 * body_weight,
        )
    } else {
        0.0
    };
    Ok(Dataset {
        name: name.to_owned(),
        source: trial.source.display().to_string(),
        kinematics: format!(
            "measured markers {heel_name} (heel) and {toe_name} (toe), height above lab y = 0"
        ),
        time_s: t.clone(),
        heel_z_m: heel.y_m.clone(),
        toe_z_m: toe.y_m.clone(),
        heel_vx,
        toe_vx,
        grf_vertical_n: plate.fy_n.clone(),
        grf_horizontal_n: plate.fx_n.clone(),
        body_mass_kg: trial.body_mass_kg,
        belt_surface_velocity_m_per_s: belt,
        treadmill,
        labelled_events: None,
        gaps: Vec::new(),
        trial_diagnostics: Vec::new(),
        numbers: StrideNumbers::all(),
    })
}

/// Thesis §4.4's proposed remedy for non-level marker sets
/// ([`crate::pipeline::heel_leveling_offset`]): the heel shifted down by
/// its median heel-over-toe height in mid-stance.
fn leveled_heel(base: &Dataset, name: &str) -> Dataset {
    let offset = crate::pipeline::heel_leveling_offset(
        &base.heel_z_m,
        &base.toe_z_m,
        &base.grf_vertical_n,
        EVENT_LEVEL_N,
    );
    Dataset {
        name: name.to_owned(),
        kinematics: format!(
            "{}; heel lowered by {:.1} mm to level it with the toe in foot-flat stance (thesis §4.4)",
            base.kinematics,
            1e3 * offset
        ),
        heel_z_m: base.heel_z_m.iter().map(|z| z - offset).collect(),
        ..base.clone()
    }
}

/// Central differences (one-sided at the ends), any sample spacing.
fn central_difference(t: &[f64], x: &[f64]) -> Vec<f64> {
    let n = t.len();
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            (x[b] - x[a]) / (t[b] - t[a])
        })
        .collect()
}
