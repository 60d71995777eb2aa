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
//! ```no_run
//! use gait_data::c3d::{self, markerset::{MarkerSet, Side}, overground::LegOptions};
//! let trial = c3d::read_c3d("gait-pig.c3d".as_ref())?;
//! let leg = c3d::overground::read_leg(&trial, 75.0, Side::Right, &MarkerSet::plug_in_gait(), &LegOptions::default())?;
//! // Markers renamed RGTRO, RLEK, RLM, RHEE, RMT5: the rest of the crate reads them as usual.
//! let markers = gait_data::subject::LegMarkers::from_trial(&leg.trial.slice_frames(0..10)?, "R");
//! for stride in &leg.known_toe_off_strides { println!("{:?}", stride.samples()); }
//! # Ok::<(), gait_data::error::GaitDataError>(())
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::error::{GaitDataError, Result};
use crate::events::GaitEventKind;
use crate::table::{ForcePlate2d, Marker2d, Trial2d};

pub mod markerset;
pub mod overground;
mod params;
mod write;

pub use write::write_trial2d_c3d;

use markerset::Side;
use params::ParamSection;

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

/// The sagittal plane of a trial: forward (walking direction) and up, unit lab vectors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sagittal {
    /// Walking direction, horizontal, lab frame.
    pub forward: [f64; 3],
    /// Upward vertical, lab frame.
    pub up: [f64; 3],
}

impl Sagittal {
    /// Axis to the walker's right: `forward × up` (the 2-D `z`, out of the x-y plane).
    pub fn right(&self) -> [f64; 3] {
        cross(self.forward, self.up)
    }
}

pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

fn unit(a: [f64; 3]) -> Option<[f64; 3]> {
    let n = norm(a);
    (n > 0.0 && n.is_finite()).then(|| scale(a, 1.0 / n))
}

/// `R v` for a matrix given by its columns.
fn mat_vec(cols: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    add(add(scale(cols[0], v[0]), scale(cols[1], v[1])), scale(cols[2], v[2]))
}

/// `Rᵀ v` for a matrix given by its columns.
fn mat_t_vec(cols: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [dot(cols[0], v), dot(cols[1], v), dot(cols[2], v)]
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

/// A plate's parameters before its analog channels are converted.
struct PlateSpec {
    number: usize,
    plate_type: PlateType,
    corners_m: [[f64; 3]; 4],
    origin_m: [f64; 3],
    /// 1-based analog channels Fx, Fy, Fz, Mx, My, Mz (TYPE-2) or the six raw channels (TYPE-4).
    channels: [usize; 6],
    /// Row-major calibration matrix (TYPE-4).
    cal: Option<[[f64; 6]; 6]>,
}

fn plate_specs(prm: &ParamSection, unit_m: f64) -> Result<Vec<PlateSpec>> {
    let Some(group) = prm.groups.get("FORCE_PLATFORM") else { return Ok(Vec::new()) };
    let used = match group.get("USED") {
        Some(_) => prm.numbers("FORCE_PLATFORM", "USED")?.first().copied().unwrap_or(0.0) as usize,
        None => 0,
    };
    if used == 0 {
        return Ok(Vec::new());
    }
    let types = prm.numbers("FORCE_PLATFORM", "TYPE")?;
    if types.len() < used {
        return Err(prm.bad(
            "FORCE_PLATFORM",
            "TYPE",
            format!("{} types for {used} plates", types.len()),
        ));
    }
    let corners = prm.numbers("FORCE_PLATFORM", "CORNERS")?;
    if corners.len() < 12 * used {
        return Err(prm.bad(
            "FORCE_PLATFORM",
            "CORNERS",
            format!("{} values for {used} plates (12 each)", corners.len()),
        ));
    }
    let origin = prm.numbers("FORCE_PLATFORM", "ORIGIN")?;
    if origin.len() < 3 * used {
        return Err(prm.bad(
            "FORCE_PLATFORM",
            "ORIGIN",
            format!("{} values for {used} plates (3 each)", origin.len()),
        ));
    }
    let chan_prm = prm.require("FORCE_PLATFORM", "CHANNEL")?;
    let per_plate = chan_prm.dims.first().copied().unwrap_or(6);
    let channels = prm.numbers("FORCE_PLATFORM", "CHANNEL")?;
    if per_plate < 6 || channels.len() < per_plate * used {
        return Err(prm.bad(
            "FORCE_PLATFORM",
            "CHANNEL",
            format!("{} channels of {per_plate} per plate for {used} plates", channels.len()),
        ));
    }
    let mut specs = Vec::with_capacity(used);
    let mut n_type4 = 0usize;
    for p in 0..used {
        let plate_type = match types[p] as i64 {
            2 => PlateType::Type2,
            4 => PlateType::Type4,
            other => {
                return Err(GaitDataError::C3dUnsupportedPlateType {
                    path: prm.path.clone(),
                    plate: p + 1,
                    plate_type: other,
                });
            }
        };
        let mut c = [[0.0; 3]; 4];
        for (k, ck) in c.iter_mut().enumerate() {
            for (a, v) in ck.iter_mut().enumerate() {
                *v = corners[12 * p + 3 * k + a] * unit_m;
            }
        }
        let o = [0, 1, 2].map(|a| origin[3 * p + a] * unit_m);
        let mut ch = [0usize; 6];
        for (k, v) in ch.iter_mut().enumerate() {
            let x = channels[per_plate * p + k];
            if x < 1.0 {
                return Err(prm.bad(
                    "FORCE_PLATFORM",
                    "CHANNEL",
                    format!("plate {}: channel {} is {x}", p + 1, k + 1),
                ));
            }
            *v = x as usize;
        }
        let cal = if plate_type == PlateType::Type4 {
            let m = prm.numbers("FORCE_PLATFORM", "CAL_MATRIX")?;
            // Stored as (6, 6, n) with the first index fastest: element (row i,
            // column j) of plate k at i + 6 j + 36 k, i.e. column by column
            // (pinned by the TYPE-2 vs TYPE-4 test).
            let k = n_type4;
            n_type4 += 1;
            if m.len() < 36 * (k + 1) {
                return Err(prm.bad(
                    "FORCE_PLATFORM",
                    "CAL_MATRIX",
                    format!("{} values for {} TYPE-4 plates (36 each)", m.len(), k + 1),
                ));
            }
            let mut cal = [[0.0; 6]; 6];
            for (i, row) in cal.iter_mut().enumerate() {
                for (j, v) in row.iter_mut().enumerate() {
                    *v = m[36 * k + i + 6 * j];
                }
            }
            Some(cal)
        } else {
            None
        };
        specs.push(PlateSpec {
            number: p + 1,
            plate_type,
            corners_m: c,
            origin_m: o,
            channels: ch,
            cal,
        });
    }
    Ok(specs)
}

/// Newton metres per unit of an analog moment channel.
fn moment_unit_nm(prm: &ParamSection, unit: &str, channel: usize) -> Result<f64> {
    match unit.trim().to_ascii_lowercase().replace(['.', ' ', '*'], "").as_str() {
        "nmm" => Ok(1e-3),
        "nm" => Ok(1.0),
        other => Err(prm.bad(
            "ANALOG",
            "UNITS",
            format!("channel {channel}: `{other}`, expected Nmm or Nm for a plate moment"),
        )),
    }
}

impl PlateSpec {
    fn convert(
        &self,
        prm: &ParamSection,
        analog: &c3dio::Analog,
        up: [f64; 3],
    ) -> Result<C3dPlate> {
        let n_ch = analog.cols();
        let units = &analog.units;
        for &ch in &self.channels {
            if ch > n_ch {
                return Err(prm.bad(
                    "FORCE_PLATFORM",
                    "CHANNEL",
                    format!(
                        "plate {}: channel {ch}, but the file has {n_ch} analog channels",
                        self.number
                    ),
                ));
            }
        }
        let unit_of = |ch: usize| units.get(ch - 1).map(String::as_str).unwrap_or("");
        for k in 0..3 {
            let u = unit_of(self.channels[k]).trim().to_ascii_uppercase();
            if self.plate_type == PlateType::Type2 && u != "N" {
                return Err(prm.bad(
                    "ANALOG",
                    "UNITS",
                    format!(
                        "plate {} force channel {}: `{u}`, expected N",
                        self.number, self.channels[k]
                    ),
                ));
            }
        }
        let m_unit = moment_unit_nm(prm, unit_of(self.channels[3]), self.channels[3])?;
        // Plate axes (C3D user guide): x from corner 2 to corner 1, y from corner 4 to corner 1.
        let c = &self.corners_m;
        let bad_corners = || {
            prm.bad(
                "FORCE_PLATFORM",
                "CORNERS",
                format!("plate {}: corners do not span a plane", self.number),
            )
        };
        let x = unit(sub(c[0], c[1])).ok_or_else(bad_corners)?;
        let y0 = sub(c[0], c[3]);
        let z = unit(cross(x, y0)).ok_or_else(bad_corners)?;
        let y = cross(z, x);
        let axes = [x, y, z];
        let centre = scale(add(add(c[0], c[1]), add(c[2], c[3])), 0.25);
        // The transducer origin lies below the working surface. ORIGIN is the
        // surface centre seen from the transducer origin (plate axes); files
        // that give it with the opposite sign (the Vicon 370 samples) are
        // reversed and flagged.
        let mut o = self.origin_m;
        let origin_sign_reversed = dot(mat_vec(&axes, o), up) < 0.0;
        if origin_sign_reversed {
            o = scale(o, -1.0);
        }
        let transducer = sub(centre, mat_vec(&axes, o));
        let labelled = self.wrench(analog, &axes, centre, transducer, m_unit, up);
        // The centre of pressure must lie on the plate. Some files (the Vicon 370
        // samples) label their moment channels `Nm` but store N mm; when the
        // COP is off the plate with the label's unit and on it with 1/1000 of
        // it, the latter is used and flagged.
        let (w, moment_unit_corrected) = if self.cop_on_plate(&labelled.2) {
            (labelled, false)
        } else {
            let milli = self.wrench(analog, &axes, centre, transducer, m_unit * 1e-3, up);
            if (m_unit - 1.0).abs() < 1e-12 && self.cop_on_plate(&milli.2) {
                (milli, true)
            } else {
                return Err(prm.bad(
                    "ANALOG",
                    "UNITS",
                    format!(
                        "plate {}: with moment unit `{}` the centre of pressure falls off the plate",
                        self.number,
                        unit_of(self.channels[3])
                    ),
                ));
            }
        };
        let (f_lab, m_lab, cop, free, load_sign_reversed) = w;
        Ok(C3dPlate {
            number: self.number,
            plate_type: self.plate_type,
            corners_m: self.corners_m,
            centre_m: centre,
            axes,
            origin_m: o,
            origin_sign_reversed,
            load_sign_reversed,
            moment_unit_corrected,
            force_n: f_lab,
            moment_origin_nm: m_lab,
            cop_m: cop,
            free_moment_nm: free,
        })
    }
    /// Force, moment about the lab origin, COP and free moment per analog sample, and the load-sign flag.
    #[allow(clippy::type_complexity, reason = "one private tuple of the five per-sample series")]
    fn wrench(
        &self,
        analog: &c3dio::Analog,
        axes: &[[f64; 3]; 3],
        centre: [f64; 3],
        transducer: [f64; 3],
        m_unit: f64,
        up: [f64; 3],
    ) -> (Vec<[f64; 3]>, Vec<[f64; 3]>, Vec<[f64; 3]>, Vec<f64>, bool) {
        let axes = *axes;
        let z = axes[2];
        let rows = analog.rows();
        let mut f_lab = Vec::with_capacity(rows);
        let mut m_lab = Vec::with_capacity(rows);
        for r in 0..rows {
            let s: [f64; 6] = std::array::from_fn(|k| analog[r][self.channels[k] - 1]);
            let w: [f64; 6] = match &self.cal {
                None => s,
                Some(cal) => std::array::from_fn(|i| (0..6).map(|j| cal[i][j] * s[j]).sum()),
            };
            let f = mat_vec(&axes, [w[0], w[1], w[2]]);
            let m_o = mat_vec(&axes, [w[3] * m_unit, w[4] * m_unit, w[5] * m_unit]);
            f_lab.push(f);
            m_lab.push(add(m_o, cross(transducer, f)));
        }
        // The subject can only push down on a plate: the ground reaction on the
        // subject points up. Files whose channels give the load on the plate are negated.
        let vertical_sum: f64 = f_lab.iter().map(|f| dot(*f, up)).sum();
        let load_sign_reversed = vertical_sum < 0.0;
        if load_sign_reversed {
            for (f, m) in f_lab.iter_mut().zip(m_lab.iter_mut()) {
                *f = scale(*f, -1.0);
                *m = scale(*m, -1.0);
            }
        }
        let z_up = dot(z, up).signum();
        let mut cop = Vec::with_capacity(rows);
        let mut free = Vec::with_capacity(rows);
        for (f, m0) in f_lab.iter().zip(&m_lab) {
            if dot(*f, up) < COP_MIN_VERTICAL_N {
                cop.push([f64::NAN; 3]);
                free.push(f64::NAN);
                continue;
            }
            // Moment about the surface centre in plate axes; the COP q (in the
            // surface plane) is where the moment has no in-plane part:
            // M_S = q × F + T z.
            let ms = mat_t_vec(&axes, sub(*m0, cross(centre, *f)));
            let fp = mat_t_vec(&axes, *f);
            let qx = -ms[1] / fp[2];
            let qy = ms[0] / fp[2];
            let t = ms[2] - (qx * fp[1] - qy * fp[0]);
            cop.push(add(centre, mat_vec(&axes, [qx, qy, 0.0])));
            free.push(t * z_up);
        }
        (f_lab, m_lab, cop, free, load_sign_reversed)
    }

    /// Median horizontal distance of the loaded COP from the plate centre within the half-diagonal + 5 cm.
    fn cop_on_plate(&self, cop: &[[f64; 3]]) -> bool {
        let c = &self.corners_m;
        let centre = [0, 1, 2].map(|k| 0.25 * (c[0][k] + c[1][k] + c[2][k] + c[3][k]));
        let half_diag = 0.5 * norm(sub(c[0], c[2]));
        let mut d: Vec<f64> =
            cop.iter().filter(|p| p[0].is_finite()).map(|p| norm(sub(*p, centre))).collect();
        if d.is_empty() {
            return true;
        }
        d.sort_by(f64::total_cmp);
        d[d.len() / 2] <= half_diag + 0.05
    }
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

    /// The sagittal plane: [`C3dTrial::up`] and the walking direction.
    ///
    /// The walking direction is the lab horizontal axis (±X or ±Y, whichever is
    /// horizontal) along which the pelvis/hip markers (`SACR`, `*ASI`, `*PSI`,
    /// `*GTRO`, `*GT`) travel farthest when they travel at least 0.5 m
    /// (overground); otherwise (a treadmill) the axis of the mean horizontal
    /// heel- or ankle-to-toe vector of the feet, whose sign says which way the
    /// feet point.
    ///
    /// # Errors
    /// [`GaitDataError::MarkerRoleMissing`] when neither pelvis/hip nor foot markers are present.
    pub fn sagittal(&self) -> Result<Sagittal> {
        let up = self.up;
        let horizontal: Vec<[f64; 3]> = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
            .into_iter()
            .filter(|a| dot(*a, up).abs() < 0.5)
            .collect();
        let pelvis: Vec<&Marker3d> = self
            .markers
            .iter()
            .filter(|(k, _)| {
                let b = k.rsplit_once(':').map_or(k.as_str(), |(_, b)| b).to_ascii_uppercase();
                let b = b.trim_start_matches(['R', 'L', '.']);
                matches!(b, "SACR" | "ASI" | "ASIS" | "PSI" | "PSIS" | "GTRO" | "GT")
            })
            .map(|(_, m)| m)
            .collect();
        let travel = |m: &Marker3d| -> Option<[f64; 3]> {
            let first = m.xyz_m.iter().find(|p| p[0].is_finite())?;
            let last = m.xyz_m.iter().rev().find(|p| p[0].is_finite())?;
            Some(sub(*last, *first))
        };
        let mut d = [0.0; 3];
        let mut n = 0.0;
        for m in &pelvis {
            if let Some(t) = travel(m) {
                d = add(d, t);
                n += 1.0;
            }
        }
        let pelvis_dir = (n > 0.0).then(|| scale(d, 1.0 / n));
        let best_axis = |v: [f64; 3]| -> Option<[f64; 3]> {
            let a =
                horizontal.iter().max_by(|a, b| dot(**a, v).abs().total_cmp(&dot(**b, v).abs()))?;
            let s = dot(*a, v);
            (s != 0.0 && s.is_finite()).then(|| scale(*a, s.signum()))
        };
        if let Some(v) = pelvis_dir {
            let h = sub(v, scale(up, dot(v, up)));
            if norm(h) >= 0.5
                && let Some(f) = best_axis(h)
            {
                return Ok(Sagittal { forward: f, up });
            }
        }
        let mut foot = [0.0; 3];
        for side in ["R", "L"] {
            let back = ["HEE", "HEEL", "ANK", "LM"]
                .iter()
                .find_map(|b| self.marker(&format!("{side}{b}")));
            let front = ["TOE", "MT5", "MT2", "TOE1"]
                .iter()
                .find_map(|b| self.marker(&format!("{side}{b}")));
            if let (Some((_, b)), Some((_, f))) = (back, front) {
                for (p, q) in b.xyz_m.iter().zip(&f.xyz_m) {
                    let v = sub(*q, *p);
                    if v.iter().all(|x| x.is_finite()) {
                        foot = add(foot, sub(v, scale(up, dot(v, up))));
                    }
                }
            }
        }
        best_axis(foot).map(|f| Sagittal { forward: f, up }).ok_or_else(|| {
            GaitDataError::MarkerRoleMissing {
                path: self.source.clone(),
                role: "walking direction",
                side: "either",
                looked_for: vec![
                    "SACR, *ASI, *PSI, *GTRO (pelvis travel)".into(),
                    "*HEE/*ANK/*LM with *TOE/*MT5 (foot direction)".into(),
                ],
                hint: "the walking direction cannot be found from these markers".into(),
            }
        })
    }

    /// Project onto `plane`: every marker as `x = p·forward`, `y = p·up` (m); the
    /// force plate of the [`Trial2d`] is the sum of all plates, averaged over
    /// the analog samples of each frame: `Fx = F·forward`, `Fy = F·up`,
    /// `Mz = M_origin·(forward × up)`, the moment about the lab origin about the
    /// axis to the walker's right (counter-clockwise seen from the right, as
    /// [`ForcePlate2d`]). `None` without plates.
    ///
    /// # Errors
    /// [`GaitDataError::InvalidParameter`] for a non-positive mass.
    pub fn to_trial2d(&self, body_mass_kg: f64, plane: &Sagittal) -> Result<Trial2d> {
        if !(body_mass_kg.is_finite() && body_mass_kg > 0.0) {
            return Err(GaitDataError::InvalidParameter {
                parameter: "body_mass_kg",
                value: body_mass_kg,
                reason: "must be finite and positive".into(),
            });
        }
        let markers = self
            .markers
            .iter()
            .map(|(k, m)| {
                let x_m = m.xyz_m.iter().map(|p| dot(*p, plane.forward)).collect();
                let y_m = m.xyz_m.iter().map(|p| dot(*p, plane.up)).collect();
                (k.clone(), Marker2d { x_m, y_m })
            })
            .collect();
        let force_plate = (!self.plates.is_empty()).then(|| {
            let (fx, fy, mz) = self.frame_mean_2d(plane, |_| true);
            ForcePlate2d { fx_n: fx, fy_n: fy, mz_nm: mz }
        });
        Ok(Trial2d {
            source: self.source.clone(),
            time_s: self.time_s.clone(),
            row_lines: Vec::new(),
            markers,
            force_plate,
            body_mass_kg,
        })
    }

    /// Sagittal Fx, Fy, Mz of the plates selected by `use_plate(plate index)`,
    /// averaged over the analog samples of each marker frame.
    pub(crate) fn frame_mean_2d(
        &self,
        plane: &Sagittal,
        use_plate: impl Fn(usize) -> bool,
    ) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let r = plane.right();
        let n = self.len();
        let spc = self.analog_per_frame.max(1);
        let mut fx = vec![0.0; n];
        let mut fy = vec![0.0; n];
        let mut mz = vec![0.0; n];
        for (p, plate) in self.plates.iter().enumerate() {
            if !use_plate(p) {
                continue;
            }
            for i in 0..n {
                let samples = (i * spc..(i + 1) * spc).filter(|&k| k < plate.force_n.len());
                let (mut a, mut b, mut c, mut cnt) = (0.0, 0.0, 0.0, 0.0);
                for k in samples {
                    a += dot(plate.force_n[k], plane.forward);
                    b += dot(plate.force_n[k], plane.up);
                    c += dot(plate.moment_origin_nm[k], r);
                    cnt += 1.0;
                }
                if cnt > 0.0 {
                    fx[i] += a / cnt;
                    fy[i] += b / cnt;
                    mz[i] += c / cnt;
                }
            }
        }
        (fx, fy, mz)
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A wrench built forward (force F at COP p with free moment T about the
    /// vertical, seen from a plate whose axes are x = -X, y = +Y, z = -Z, like
    /// the Vicon samples' plates, transducer 40 mm below the surface) and
    /// turned into TYPE-2 channels by hand; the reader must give back F, p, T
    /// and the moment about the lab origin p × F + T up.
    #[test]
    fn type2_channels_give_back_the_wrench_that_made_them() {
        let up = [0.0, 0.0, 1.0];
        // Corners: c1 - c2 along -X, c1 - c4 along +Y; surface centre (0.7, 0.6, 0).
        let corners = [[0.5, 0.8, 0.0], [0.9, 0.8, 0.0], [0.9, 0.4, 0.0], [0.5, 0.4, 0.0]];
        let centre = [0.7, 0.6, 0.0];
        let axes = [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]];
        // Surface centre seen from the transducer, plate axes: 40 mm "up" = -z_p, plus a small offset.
        let origin = [0.001, -0.002, -0.04];
        let transducer = sub(centre, mat_vec(&axes, origin));
        let f = [35.0, -12.0, 680.0];
        let p = [0.76, 0.55, 0.0];
        let t = 1.5;
        let m_o_lab = add(cross(sub(p, transducer), f), scale(up, t));
        let fp = mat_t_vec(&axes, f);
        let mp = mat_t_vec(&axes, m_o_lab);
        let mut analog = c3dio::Analog::default();
        // Moments in N mm, as the channel units say.
        analog.push_row(vec![fp[0], fp[1], fp[2], mp[0] * 1e3, mp[1] * 1e3, mp[2] * 1e3]);
        analog.units = ["N", "N", "N", "Nmm", "Nmm", "Nmm"].map(String::from).to_vec();
        let spec = PlateSpec {
            number: 1,
            plate_type: PlateType::Type2,
            corners_m: corners,
            origin_m: origin,
            channels: [1, 2, 3, 4, 5, 6],
            cal: None,
        };
        let prm = ParamSection {
            path: "mem.c3d".into(),
            groups: BTreeMap::new(),
            header_points: 0,
            header_analog_per_frame: 6,
            first_frame: 1,
            last_frame: 1,
            header_scale: -1.0,
            data_start_block: 3,
        };
        let plate = spec.convert(&prm, &analog, up).unwrap();
        assert!(
            !plate.origin_sign_reversed
                && !plate.load_sign_reversed
                && !plate.moment_unit_corrected
        );
        let close = |a: [f64; 3], b: [f64; 3], tol: f64| (0..3).all(|k| (a[k] - b[k]).abs() < tol);
        assert!(close(plate.force_n[0], f, 1e-9));
        assert!(close(plate.cop_m[0], p, 1e-12), "{:?}", plate.cop_m[0]);
        assert!((plate.free_moment_nm[0] - t).abs() < 1e-9);
        let m0 = add(cross(p, f), scale(up, t));
        assert!(close(plate.moment_origin_nm[0], m0, 1e-9));
        // The same wrench with the origin vector's sign reversed (transducer "above"):
        // flagged and read the same.
        let spec = PlateSpec { origin_m: scale(origin, -1.0), ..spec };
        let plate = spec.convert(&prm, &analog, up).unwrap();
        assert!(plate.origin_sign_reversed);
        assert!(close(plate.cop_m[0], p, 1e-12));
    }
}
