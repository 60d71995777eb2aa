//! C3D files: 3-D markers, analog force plates and events, their sagittal
//! projection, marker-set mapping and per-foot ground reaction forces of
//! overground trials.
//!
//! * [`read_c3d`] reads a file into a [`C3dTrial`] (lab frame, SI): markers
//!   in metres (`POINT:UNITS` and `POINT:SCALE` honoured; invalid samples,
//!   residual < 0, are NaN), force plates of TYPE-2 and TYPE-4 (with its
//!   `CAL_MATRIX`) as ground reaction force on the subject, moment about the
//!   lab origin, centre of pressure and free moment ([`C3dPlate`]), and the
//!   `EVENT` group's foot strikes and foot offs ([`C3dEvent`]).
//! * [`C3dTrial::sagittal`] picks the sagittal plane ([`Sagittal`]): the
//!   vertical axis from `POINT:Y_SCREEN` (`+Z` by default), the walking
//!   direction from the pelvis/hip travel (overground) or the heel→toe
//!   direction of the feet (treadmill). [`C3dTrial::to_trial2d`] projects onto
//!   it: `x` forward, `y` up, `Mz` about the axis to the walker's right.
//! * [`markerset`] maps the lab's marker names onto the five roles of the
//!   thesis' leg (hip, knee, ankle, heel, toe), with explicit, flagged
//!   substitutes where a marker set lacks one.
//! * [`overground`] assigns plate stances to feet, marks where each foot's
//!   force is known, and finds the stances and toe-off strides the Chapter IV
//!   and V studies can use.
//!
//! The conventions (axes, units, plate assignment, what "known" means) are
//! written out in `docs/c3d.md`.
//!
//! `read_trial2d` in [`crate::readers`] dispatches `.c3d` files here.
//!
//! # Example
//! One leg of a Plug-in Gait trial, with the hip joint centre standing in
//! for the trochanter and a heel fixed in the ankle–toe line (offsets measured
//! for the subject), down to the Chapter V stride:
//! ```no_run
//! use gait_data::c3d::{self, markerset::{HeelSubstitute, HipSubstitute, MarkerSet, Side}};
//! use gait_data::c3d::overground::{LegOptions, read_leg};
//! let trial = c3d::read_c3d("gait-pig.c3d".as_ref())?;
//! let set = MarkerSet::plug_in_gait()
//!     .with_hip_substitute(HipSubstitute::Harrington2007)
//!     .with_heel_substitute(HeelSubstitute::FootFrame { along_m: -0.07, up_m: -0.03 });
//! let leg = read_leg(&trial, 60.0, Side::Right, &set, &LegOptions::default())?;
//! // Markers are renamed RGTRO, RLEK, RLM, RHEE, RMT5: the rest of the crate reads them as usual.
//! for stride in &leg.known_toe_off_strides {
//!     let stride_trial = leg.trial.slice_frames(stride.samples())?;
//!     let markers = gait_data::subject::LegMarkers::from_trial(&stride_trial, "R")?;
//!     println!("{} frames, GRF known throughout", markers.len());
//! }
//! # Ok::<(), gait_data::error::GaitDataError>(())
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::error::{GaitDataError, Result};
use crate::events::GaitEventKind;
use crate::table::Trial2d;

pub mod markerset;
pub mod overground;
mod params;
mod plates;
mod sagittal;
mod vec3;
mod write;

pub use sagittal::Sagittal;
pub use write::write_trial2d_c3d;

use markerset::Side;
use params::ParamSection;
use plates::plate_specs;
pub(crate) use vec3::{cross, dot};

/// Vertical ground reaction force (N) below which the centre of pressure is NaN.
pub const COP_MIN_VERTICAL_N: f64 = 20.0;

/// A 3-D point track in the lab frame (m); NaN marks a missing sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Marker3d {
    /// Lab coordinates of each frame (m).
    pub xyz_m: Vec<[f64; 3]>,
}

/// Type of a force plate, as `FORCE_PLATFORM:TYPE`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum PlateType {
    /// Six channels Fx, Fy, Fz, Mx, My, Mz in plate axes.
    Type2,
    /// Six raw channels and a 6×6 calibration matrix giving Fx ... Mz.
    Type4,
}

/// One force plate of a C3D file, converted to the lab frame (SI) at the analog rate.
#[derive(Debug, Clone, PartialEq)]
pub struct C3dPlate {
    /// 1-based plate number in the file.
    pub number: usize,
    /// Plate type.
    pub plate_type: PlateType,
    /// `FORCE_PLATFORM:CORNERS` in the lab frame (m).
    pub corners_m: [[f64; 3]; 4],
    /// Centre of the working surface (mean of the corners), lab frame (m).
    pub centre_m: [f64; 3],
    /// Plate axes in the lab frame (columns x, y, z of the plate).
    pub axes: [[f64; 3]; 3],
    /// `FORCE_PLATFORM:ORIGIN` as used (m, plate axes): the surface centre seen from the transducer origin.
    pub origin_m: [f64; 3],
    /// True when the file's `ORIGIN` put the transducer above the surface and its sign was reversed.
    pub origin_sign_reversed: bool,
    /// True when the channels gave the load of the subject on the plate (downward) and were negated.
    pub load_sign_reversed: bool,
    /// True when the moment channels, labelled N m, held N mm (found from the COP, see `docs/c3d.md`).
    pub moment_unit_corrected: bool,
    /// Ground reaction force on the subject, lab frame (N), one per analog sample.
    pub force_n: Vec<[f64; 3]>,
    /// Moment of that force about the lab origin, lab frame (N m).
    pub moment_origin_nm: Vec<[f64; 3]>,
    /// Centre of pressure on the surface, lab frame (m); NaN where the vertical force < [`COP_MIN_VERTICAL_N`].
    pub cop_m: Vec<[f64; 3]>,
    /// Free moment about the upward vertical through the COP (N m); NaN with the COP.
    pub free_moment_nm: Vec<f64>,
}

/// A gait event stored in the file (`EVENT` group).
#[derive(Debug, Clone, PartialEq)]
pub struct C3dEvent {
    /// Time (s) on the trial's clock ([`C3dTrial::time_s`]).
    pub time_s: f64,
    /// `EVENT:LABELS` entry (e.g. `Foot Strike`).
    pub label: String,
    /// `EVENT:CONTEXTS` entry (e.g. `Left`).
    pub context: String,
    /// Heel strike for `Foot Strike`, toe off for `Foot Off`, `None` otherwise.
    pub kind: Option<GaitEventKind>,
    /// Side from the context, if it is `Left`/`Right`.
    pub side: Option<Side>,
}

/// A C3D recording in the lab frame, SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct C3dTrial {
    /// File.
    pub source: PathBuf,
    /// Marker frame rate (Hz).
    pub frame_rate_hz: f64,
    /// Time of each marker frame (s): `(first_frame - 1 + i) / rate`, so frame 1 is at 0 s.
    pub time_s: Vec<f64>,
    /// Markers by label as in the file (subject prefixes such as `A22:` kept).
    pub markers: BTreeMap<String, Marker3d>,
    /// Analog rate (Hz); 0 without analog data.
    pub analog_rate_hz: f64,
    /// Analog samples per marker frame.
    pub analog_per_frame: usize,
    /// Time of each analog sample (s).
    pub analog_time_s: Vec<f64>,
    /// Force plates.
    pub plates: Vec<C3dPlate>,
    /// Events of the `EVENT` group, sorted by time.
    pub events: Vec<C3dEvent>,
    /// Lab vertical axis (unit vector, upward), from `POINT:Y_SCREEN` or `+Z`.
    pub up: [f64; 3],
}

/// Read a C3D file.
///
/// # Errors
/// [`GaitDataError::Io`]; [`GaitDataError::C3dTruncated`] when the header,
/// parameter or data section runs past the end of the file;
/// [`GaitDataError::C3dMissingGroup`] / [`GaitDataError::C3dMissingParameter`]
/// (e.g. no `POINT` group, no `POINT:UNITS`, a plate without `CORNERS`);
/// [`GaitDataError::C3dBadParameter`] for a value the reader cannot use;
/// [`GaitDataError::C3dUnsupportedPlateType`] for plates other than TYPE-2/4;
/// [`GaitDataError::C3dParse`] when `c3dio` rejects the data.
pub fn read_c3d(path: &Path) -> Result<C3dTrial> {
    let bytes = std::fs::read(path)
        .map_err(|source| GaitDataError::Io { path: path.to_owned(), source })?;
    read_c3d_bytes(path, &bytes)
}

/// [`read_c3d`] on bytes already in memory; `path` names them in errors.
///
/// # Errors
/// As [`read_c3d`].
pub fn read_c3d_bytes(path: &Path, bytes: &[u8]) -> Result<C3dTrial> {
    let prm = ParamSection::parse(path, bytes)?;
    prm.group("POINT")?;
    let point_scale_m = point_unit_m(&prm)?;
    let float_data = prm.header_scale < 0.0;
    let n_points = prm.header_points;
    let analog_per_frame = prm.header_analog_per_frame;
    if prm.last_frame < prm.first_frame {
        return Err(prm.bad(
            "HEADER",
            "first/last frame",
            format!("last frame {} before first frame {}", prm.last_frame, prm.first_frame),
        ));
    }
    let mut n_frames = prm.last_frame - prm.first_frame + 1;
    if let Some(f) = prm.get("POINT", "FRAMES").and_then(|_| prm.numbers("POINT", "FRAMES").ok())
        && let Some(&f) = f.first()
    {
        let f = if f < 0.0 { f + 65536.0 } else { f } as usize;
        if f > n_frames {
            n_frames = f;
        }
    }
    let word = if float_data { 4 } else { 2 };
    let frame_bytes = n_points * 4 * word + analog_per_frame * word;
    let data_start = (prm.data_start_block - 1) * 512;
    let needed = data_start + n_frames * frame_bytes;
    if bytes.len() < needed {
        return Err(GaitDataError::C3dTruncated {
            path: path.to_owned(),
            section: "data section",
            needed_bytes: needed,
            found_bytes: bytes.len(),
        });
    }
    let plate_specs = plate_specs(&prm, point_scale_m)?;
    let up = vertical_axis(&prm)?;
    let events = read_events(&prm)?;

    let c3d = std::panic::catch_unwind(|| c3dio::C3d::from_bytes(bytes).map_err(Box::new))
        .map_err(|_| {
            prm.bad("DATA", "section", "the c3dio parser failed on this file's layout".into())
        })?
        .map_err(|source| GaitDataError::C3dParse { path: path.to_owned(), source })?;
    let frame_rate_hz = f64::from(c3d.points.frame_rate);
    if !(frame_rate_hz.is_finite() && frame_rate_hz > 0.0) {
        return Err(prm.bad("POINT", "RATE", format!("frame rate {frame_rate_hz} Hz")));
    }
    if c3d.points.rows() != n_frames && n_points > 0 {
        return Err(GaitDataError::C3dTruncated {
            path: path.to_owned(),
            section: "data section",
            needed_bytes: needed,
            found_bytes: data_start + c3d.points.rows() * frame_bytes,
        });
    }
    let t0 = (prm.first_frame as f64 - 1.0) / frame_rate_hz;
    let time_s: Vec<f64> = (0..n_frames).map(|i| t0 + i as f64 / frame_rate_hz).collect();
    let mut markers = BTreeMap::new();
    for (j, label) in c3d.points.labels.iter().enumerate().take(c3d.points.cols()) {
        let xyz_m = (0..c3d.points.rows())
            .map(|i| {
                let p = &c3d.points[i][j];
                let invalid = p.residual < 0.0 || p.point.iter().all(|&v| v == 0.0);
                if invalid { [f64::NAN; 3] } else { p.point.map(|v| f64::from(v) * point_scale_m) }
            })
            .collect();
        let name = label.trim().to_owned();
        if name.is_empty() || markers.contains_key(&name) {
            // A second point with the same label (TYPE-2a repeats RANK, RKNE, ...) keeps the first.
            continue;
        }
        markers.insert(name, Marker3d { xyz_m });
    }

    let spc = usize::from(c3d.analog.samples_per_channel_per_frame);
    let analog_rate_hz = f64::from(c3d.analog.rate);
    let n_analog = c3d.analog.rows();
    let analog_time_s: Vec<f64> = if spc > 0 && analog_rate_hz > 0.0 {
        (0..n_analog).map(|k| time_s[0] + k as f64 / analog_rate_hz).collect()
    } else {
        Vec::new()
    };
    let mut plates = Vec::new();
    for spec in plate_specs {
        plates.push(spec.convert(&prm, &c3d.analog, up)?);
    }
    Ok(C3dTrial {
        source: path.to_owned(),
        frame_rate_hz,
        time_s,
        markers,
        analog_rate_hz,
        analog_per_frame: spc,
        analog_time_s,
        plates,
        events,
        up,
    })
}

/// Metres per unit of `POINT:UNITS`.
fn point_unit_m(prm: &ParamSection) -> Result<f64> {
    let units = prm.strings("POINT", "UNITS")?.concat();
    match units.trim().to_ascii_lowercase().as_str() {
        "mm" => Ok(1e-3),
        "cm" => Ok(1e-2),
        "m" => Ok(1.0),
        other => Err(prm.bad("POINT", "UNITS", format!("`{other}`: expected mm, cm or m"))),
    }
}

/// Upward axis from `POINT:Y_SCREEN` (`+Z` when absent): the axis shown upward on screen.
fn vertical_axis(prm: &ParamSection) -> Result<[f64; 3]> {
    let Some(_) = prm.get("POINT", "Y_SCREEN") else { return Ok([0.0, 0.0, 1.0]) };
    let s = prm.strings("POINT", "Y_SCREEN")?.concat().to_ascii_uppercase();
    let s = s.trim();
    let (sign, axis) = match s.as_bytes() {
        [b'-', a] => (-1.0, *a),
        [b'+', a] | [a] => (1.0, *a),
        _ => {
            return Err(prm.bad(
                "POINT",
                "Y_SCREEN",
                format!("`{s}`: expected +X, +Y, +Z, -X ..."),
            ));
        }
    };
    let mut up = [0.0; 3];
    match axis {
        b'X' => up[0] = sign,
        b'Y' => up[1] = sign,
        b'Z' => up[2] = sign,
        _ => {
            return Err(prm.bad(
                "POINT",
                "Y_SCREEN",
                format!("`{s}`: expected +X, +Y, +Z, -X ..."),
            ));
        }
    }
    Ok(up)
}

fn read_events(prm: &ParamSection) -> Result<Vec<C3dEvent>> {
    let Some(_) = prm.get("EVENT", "TIMES") else { return Ok(Vec::new()) };
    let used = prm
        .get("EVENT", "USED")
        .and_then(|_| prm.numbers("EVENT", "USED").ok())
        .and_then(|v| v.first().copied())
        .unwrap_or(0.0) as usize;
    let times = prm.numbers("EVENT", "TIMES")?;
    if times.len() < 2 * used {
        return Err(prm.bad(
            "EVENT",
            "TIMES",
            format!("{} values for {used} events (need minutes, seconds per event)", times.len()),
        ));
    }
    let labels = if prm.get("EVENT", "LABELS").is_some() {
        prm.strings("EVENT", "LABELS")?
    } else {
        Vec::new()
    };
    let contexts = if prm.get("EVENT", "CONTEXTS").is_some() {
        prm.strings("EVENT", "CONTEXTS")?
    } else {
        Vec::new()
    };
    let mut events: Vec<C3dEvent> = (0..used)
        .map(|i| {
            let label = labels.get(i).cloned().unwrap_or_default();
            let context = contexts.get(i).cloned().unwrap_or_default();
            let kind = match label.to_ascii_lowercase().as_str() {
                "foot strike" | "heel strike" | "foot contact" => Some(GaitEventKind::HeelStrike),
                "foot off" | "toe off" => Some(GaitEventKind::ToeOff),
                _ => None,
            };
            C3dEvent {
                time_s: 60.0 * times[2 * i] + times[2 * i + 1],
                side: Side::parse(&context),
                label,
                context,
                kind,
            }
        })
        .collect();
    events.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    Ok(events)
}

impl C3dTrial {
    /// Number of marker frames.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// True without frames.
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// The marker called `name`, also found without a subject prefix (`A22:RKNE` for `RKNE`).
    pub fn marker(&self, name: &str) -> Option<(&str, &Marker3d)> {
        if let Some((k, m)) = self.markers.get_key_value(name) {
            return Some((k.as_str(), m));
        }
        self.markers
            .iter()
            .find(|(k, _)| k.rsplit_once(':').is_some_and(|(_, base)| base == name))
            .map(|(k, m)| (k.as_str(), m))
    }
}

/// Read a C3D file as a sagittal [`Trial2d`] (all markers projected, the plates summed):
/// [`read_c3d`], [`C3dTrial::sagittal`], [`C3dTrial::to_trial2d`].
///
/// # Errors
/// Those of the three steps.
pub fn read_c3d_trial2d(path: &Path, body_mass_kg: f64) -> Result<Trial2d> {
    let trial = read_c3d(path)?;
    let plane = trial.sagittal()?;
    trial.to_trial2d(body_mass_kg, &plane)
}
