//! Overground trials with one or two force plates: per-foot ground reaction
//! force, where it is known, and the stances and strides that can be used.
//!
//! **Plate stances.** On each plate, heel strike and toe off are the 50 N
//! crossings of the vertical force at the analog rate ([`crate::events`]).
//! Each stance goes to the foot whose heel/toe midpoint is nearest (horizontally)
//! to the mean centre of pressure. It is *clean* when it is complete inside the
//! record, the other foot's midpoint is at least twice as far from the COP,
//! and the foot's heel and toe lie inside the plate outline (3 cm margin) at
//! mid-stance: one contiguous stance fully on one plate, the Chapter IV contact fit input.
//!
//! **Phases off the plates** come from the file's `EVENT` group when it has
//! foot strikes and foot offs for the side ([`PhaseSource::C3dEvents`]),
//! otherwise from the markers ([`PhaseSource::Kinematics`]): Zeni et al. (2008,
//! Gait & Posture 27:710-714), heel strike at the maxima and toe off at the
//! minima of the forward heel and toe positions relative to the pelvis.
//! A source stance that overlaps a plate stance of the same foot is replaced
//! by the plate's (its timing is the force's own).
//!
//! **Known GRF.** A frame's force of the foot is *known* when the foot is on a
//! clean plate stance (the plate's force) or in swing between a toe off and
//! the next heel strike (zero). It is unknown in a stance off the plates,
//! on a shared or partial plate stance, and before the first / after the last
//! event. The [`LegTrial`]'s force plate is NaN where unknown, so nothing
//! consumes it silently; a toe-off to toe-off stride whose every frame is
//! known (swing plus a clean plate stance) is the Chapter V input.

use std::ops::Range;

use super::markerset::{LegTracks, MarkerSet, Role, RoleSource, Side, resolve_leg};
use super::{C3dTrial, Marker3d, Sagittal, dot};
use crate::error::{GaitDataError, Result};
use crate::events::{
    EventConfig, GaitEvent, GaitEventKind, GaitEvents, Stride, StrideBoundary, detect_events,
    strides,
};
use crate::table::{ForcePlate2d, Marker2d, Trial2d};

/// Where the foot's phases off the plates come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum PhaseSource {
    /// The `EVENT` group when it has foot strikes and foot offs of the side, otherwise kinematics.
    Auto,
    /// The `EVENT` group.
    C3dEvents,
    /// Zeni et al. (2008) from heel, toe and pelvis markers.
    Kinematics,
}

/// Options of [`read_leg`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegOptions {
    /// Plate event detector (50 N, ±20 N hysteresis by default).
    pub plate_events: EventConfig,
    /// Phase source off the plates.
    pub phases: PhaseSource,
    /// Sagittal plane; `None`: [`C3dTrial::sagittal`].
    pub plane: Option<Sagittal>,
}

impl Default for LegOptions {
    fn default() -> Self {
        Self { plate_events: EventConfig::default_50n(), phases: PhaseSource::Auto, plane: None }
    }
}

/// One stance of one foot on one plate.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PlateStance {
    /// 0-based index into [`C3dTrial::plates`].
    pub plate: usize,
    /// Foot.
    pub side: Side,
    /// Heel strike on the plate (`index` = first marker frame of the stance).
    pub heel_strike: GaitEvent,
    /// Toe off (`index` = first marker frame of the swing).
    pub toe_off: GaitEvent,
    /// Horizontal distance of this foot's heel/toe midpoint from the mean COP (m).
    pub distance_m: f64,
    /// Same for the other foot (m; infinite when its markers are missing).
    pub other_distance_m: f64,
    /// Complete, unshared and fully on the plate (see the module docs).
    pub clean: bool,
}

impl PlateStance {
    /// Marker frames of the stance.
    pub fn frames(&self) -> Range<usize> {
        self.heel_strike.index..self.toe_off.index
    }
}

/// One leg of a C3D trial, ready for the chapter studies.
#[derive(Debug, Clone, PartialEq)]
pub struct LegTrial {
    /// Sagittal trial of the leg: markers `{S}GTRO`, `{S}LEK`, `{S}LM`, `{S}HEE`,
    /// `{S}MT5` (the roles, whatever their names in the file), and this foot's
    /// GRF as the force plate (`Mz` about the lab origin), NaN where unknown.
    pub trial: Trial2d,
    /// Side.
    pub side: Side,
    /// Where each role came from (marker or flagged substitute), in [`Role::ALL`] order.
    pub sources: [RoleSource; 5],
    /// Sagittal plane used.
    pub plane: Sagittal,
    /// Per frame: is the foot's GRF known?
    pub grf_known: Vec<bool>,
    /// The foot's events: plate events for plate stances, the phase source elsewhere.
    pub events: GaitEvents,
    /// Phase source used off the plates.
    pub phase_source: PhaseSource,
    /// Every plate stance of this foot.
    pub plate_stances: Vec<PlateStance>,
    /// Toe-off to toe-off strides whose GRF is known at every frame (swing + a clean plate stance).
    pub known_toe_off_strides: Vec<Stride>,
}

/// Heel strikes and toe offs of plate `plate` (analog rate; `index` = analog sample).
///
/// # Errors
/// [`GaitDataError::InvalidParameter`] for a bad plate index, and those of [`detect_events`].
pub fn plate_events(trial: &C3dTrial, plate: usize, config: &EventConfig) -> Result<GaitEvents> {
    let p = trial.plates.get(plate).ok_or_else(|| GaitDataError::InvalidParameter {
        parameter: "plate",
        value: plate as f64,
        reason: format!("the trial has {} plates", trial.plates.len()),
    })?;
    let fz: Vec<f64> = p.force_n.iter().map(|f| dot(*f, trial.up)).collect();
    let t = &trial.analog_time_s[..fz.len().min(trial.analog_time_s.len())];
    detect_events(&trial.source, t, &fz[..t.len()], config)
}

/// First marker frame at or after `time_s`.
fn frame_at(trial: &C3dTrial, time_s: f64) -> usize {
    trial.time_s.partition_point(|&t| t < time_s - 1e-9)
}

/// Foot strikes and foot offs of `side` from the `EVENT` group (`index` = marker frame).
pub fn c3d_events(trial: &C3dTrial, side: Side) -> GaitEvents {
    let events = trial
        .events
        .iter()
        .filter(|e| e.side == Some(side))
        .filter_map(|e| {
            e.kind.map(|kind| GaitEvent {
                kind,
                time_s: e.time_s,
                index: frame_at(trial, e.time_s),
            })
        })
        .collect();
    GaitEvents { events }
}

/// Pelvis reference track: `SACR`, else the mean of the ASIS/PSIS markers, else the hips.
fn pelvis_track(trial: &C3dTrial) -> Option<Vec<[f64; 3]>> {
    let groups: [&[&str]; 3] = [
        &["SACR", "V.Sacral"],
        &["RASI", "LASI", "RPSI", "LPSI"],
        &["RGTRO", "LGTRO", "RGT", "LGT"],
    ];
    for names in groups {
        let ms: Vec<&Marker3d> =
            names.iter().filter_map(|n| trial.marker(n).map(|(_, m)| m)).collect();
        if ms.is_empty() {
            continue;
        }
        return Some(
            (0..trial.len())
                .map(|i| {
                    let mut s = [0.0; 3];
                    for m in &ms {
                        for (k, v) in s.iter_mut().enumerate() {
                            *v += m.xyz_m[i][k] / ms.len() as f64;
                        }
                    }
                    s
                })
                .collect(),
        );
    }
    None
}

/// Zeni et al. (2008) events of one foot: heel strike at the maxima of
/// `(heel - pelvis)·forward`, toe off at the minima of `(toe - pelvis)·forward`,
/// each an extremum over ±0.25 s that lies wholly inside the record.
///
/// # Errors
/// [`GaitDataError::MarkerRoleMissing`] without a pelvis reference (`SACR`, ASIS/PSIS or hip markers).
pub fn kinematic_events(
    trial: &C3dTrial,
    plane: &Sagittal,
    heel: &Marker3d,
    toe: &Marker3d,
) -> Result<GaitEvents> {
    let pelvis = pelvis_track(trial).ok_or_else(|| GaitDataError::MarkerRoleMissing {
        path: trial.source.clone(),
        role: "pelvis (event detection)",
        side: "either",
        looked_for: vec!["SACR".into(), "RASI, LASI, RPSI, LPSI".into(), "RGTRO, LGTRO".into()],
        hint: "Zeni et al. (2008) events need a pelvis reference".into(),
    })?;
    let rel = |m: &Marker3d| -> Vec<f64> {
        m.xyz_m
            .iter()
            .zip(&pelvis)
            .map(|(p, q)| dot([p[0] - q[0], p[1] - q[1], p[2] - q[2]], plane.forward))
            .collect()
    };
    let (h, t) = (rel(heel), rel(toe));
    let half = ((0.25 * trial.frame_rate_hz).round() as usize).max(1);
    let n = trial.len();
    let mut events = Vec::new();
    for i in half..n.saturating_sub(half) {
        let win = i - half..=i + half;
        let is_ext = |s: &[f64], max: bool| {
            s[i].is_finite()
                && win
                    .clone()
                    .all(|j| s[j].is_finite() && if max { s[j] <= s[i] } else { s[j] >= s[i] })
                && win.clone().any(|j| (s[j] - s[i]).abs() > 0.0)
        };
        if is_ext(&h, true) {
            events.push(GaitEvent {
                kind: GaitEventKind::HeelStrike,
                time_s: trial.time_s[i],
                index: i,
            });
        }
        if is_ext(&t, false) {
            events.push(GaitEvent {
                kind: GaitEventKind::ToeOff,
                time_s: trial.time_s[i],
                index: i,
            });
        }
    }
    events.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    Ok(GaitEvents { events })
}

/// Horizontal midpoint of heel and toe of a leg at frame `i` (NaN if missing).
fn foot_mid(leg: &LegTracks, i: usize) -> [f64; 3] {
    let h = leg.tracks[Role::Heel as usize].xyz_m[i];
    let t = leg.tracks[Role::Toe as usize].xyz_m[i];
    [0, 1, 2].map(|k| 0.5 * (h[k] + t[k]))
}

fn horizontal_distance(a: [f64; 3], b: [f64; 3], up: [f64; 3]) -> f64 {
    let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let v = dot(d, up);
    (dot(d, d) - v * v).max(0.0).sqrt()
}

/// Is the horizontal position of `p` inside plate `plate`'s outline grown by `margin_m`?
fn on_plate(trial: &C3dTrial, plate: usize, p: [f64; 3], margin_m: f64) -> bool {
    let pl = &trial.plates[plate];
    let c = &pl.corners_m;
    let half = |a: [f64; 3], b: [f64; 3]| {
        0.5 * ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    };
    let (hx, hy) = (half(c[0], c[1]), half(c[0], c[3]));
    let d = [p[0] - pl.centre_m[0], p[1] - pl.centre_m[1], p[2] - pl.centre_m[2]];
    dot(d, pl.axes[0]).abs() <= hx + margin_m && dot(d, pl.axes[1]).abs() <= hy + margin_m
}

/// All plate stances of the trial, assigned to the nearer foot.
fn assign_plate_stances(
    trial: &C3dTrial,
    legs: &[Option<&LegTracks>; 2],
    config: &EventConfig,
) -> Result<Vec<PlateStance>> {
    let mut out = Vec::new();
    for p in 0..trial.plates.len() {
        let ev = plate_events(trial, p, config)?;
        let list = &ev.events;
        for (k, hs) in list.iter().enumerate() {
            if hs.kind != GaitEventKind::HeelStrike {
                continue;
            }
            let Some(to) = list[k + 1..].iter().find(|e| e.kind == GaitEventKind::ToeOff) else {
                continue;
            };
            let plate = &trial.plates[p];
            let mut cop = [0.0; 3];
            let mut cnt = 0.0;
            for c in &plate.cop_m[hs.index..to.index] {
                if c[0].is_finite() {
                    for a in 0..3 {
                        cop[a] += c[a];
                    }
                    cnt += 1.0;
                }
            }
            if cnt == 0.0 {
                continue;
            }
            let cop = cop.map(|v| v / cnt);
            let (f0, f1) = (frame_at(trial, hs.time_s), frame_at(trial, to.time_s));
            let mid = ((f0 + f1) / 2).min(trial.len().saturating_sub(1));
            let dist = |leg: Option<&LegTracks>| -> f64 {
                let Some(leg) = leg else { return f64::INFINITY };
                let mut s = 0.0;
                let mut m = 0.0;
                for i in f0..f1.min(trial.len()) {
                    let d = horizontal_distance(foot_mid(leg, i), cop, trial.up);
                    if d.is_finite() {
                        s += d;
                        m += 1.0;
                    }
                }
                if m > 0.0 { s / m } else { f64::INFINITY }
            };
            let d = [dist(legs[0]), dist(legs[1])];
            let (mine, other) = if d[0] <= d[1] { (0, 1) } else { (1, 0) };
            if !d[mine].is_finite() {
                continue;
            }
            let leg = legs[mine].expect("finite distance implies the leg is present");
            let inside = [Role::Heel, Role::Toe]
                .iter()
                .all(|r| on_plate(trial, p, leg.tracks[*r as usize].xyz_m[mid], 0.03));
            let complete = hs.index > 0 && to.index < plate.force_n.len();
            out.push(PlateStance {
                plate: p,
                side: leg.side,
                heel_strike: GaitEvent { index: f0, ..*hs },
                toe_off: GaitEvent { index: f1, ..*to },
                distance_m: d[mine],
                other_distance_m: d[other],
                clean: complete && inside && d[other] >= 2.0 * d[mine],
            });
        }
    }
    Ok(out)
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    Unknown,
    Swing,
    Stance,
    OnPlate(usize),
}

/// Read one leg of an overground (or treadmill) C3D trial: the five role
/// tracks under `set`, projected on the sagittal plane, this foot's GRF from
/// the plates with its known mask, its events and usable stances and strides.
///
/// # Errors
/// [`GaitDataError::MarkerRoleMissing`] from [`resolve_leg`] or the phase
/// source, [`GaitDataError::NoGaitEvents`] when [`PhaseSource::C3dEvents`] is
/// asked for and the file has none for the side, [`GaitDataError::InvalidParameter`] for the mass.
pub fn read_leg(
    trial: &C3dTrial,
    body_mass_kg: f64,
    side: Side,
    set: &MarkerSet,
    opts: &LegOptions,
) -> Result<LegTrial> {
    let plane = match opts.plane {
        Some(p) => p,
        None => trial.sagittal()?,
    };
    let leg = resolve_leg(trial, set, side)?;
    let other = resolve_leg(trial, set, side.other()).ok();
    let legs: [Option<&LegTracks>; 2] = [Some(&leg), other.as_ref()];
    let all_stances = assign_plate_stances(trial, &legs, &opts.plate_events)?;
    let stances: Vec<PlateStance> =
        all_stances.iter().filter(|s| s.side == side).copied().collect();

    let (phase_source, source_events) = phase_source_events(trial, &plane, &leg, side, opts)?;
    let n = trial.len();
    let (phase, events) = phases_and_events(n, &source_events, &stances);
    let FootGrf { fx, fy, mz, known } = foot_grf(trial, &plane, &phase);

    let known_toe_off_strides = strides(&events, StrideBoundary::ToeOff)
        .into_iter()
        .filter(|s| {
            let on_plate = s.inner.is_some_and(|hs| {
                stances.iter().any(|p| p.clean && (p.heel_strike.time_s - hs.time_s).abs() < 1e-9)
            });
            on_plate && s.samples().end <= n && known[s.samples()].iter().all(|k| *k)
        })
        .collect();

    let markers = sagittal_markers(&leg, side, &plane);
    if !(body_mass_kg.is_finite() && body_mass_kg > 0.0) {
        return Err(GaitDataError::InvalidParameter {
            parameter: "body_mass_kg",
            value: body_mass_kg,
            reason: "must be finite and positive".into(),
        });
    }
    let trial2d = Trial2d {
        source: trial.source.clone(),
        time_s: trial.time_s.clone(),
        row_lines: Vec::new(),
        markers,
        force_plate: (!trial.plates.is_empty()).then_some(ForcePlate2d {
            fx_n: fx,
            fy_n: fy,
            mz_nm: mz,
        }),
        body_mass_kg,
    };
    Ok(LegTrial {
        trial: trial2d,
        side,
        sources: leg.sources,
        plane,
        grf_known: known,
        events,
        phase_source,
        plate_stances: stances,
        known_toe_off_strides,
    })
}

/// The phase source of `opts` ([`PhaseSource::Auto`] resolved: the file's
/// events when it has foot strikes and foot offs for `side`, the markers
/// otherwise) and its events for the leg.
fn phase_source_events(
    trial: &C3dTrial,
    plane: &Sagittal,
    leg: &LegTracks,
    side: Side,
    opts: &LegOptions,
) -> Result<(PhaseSource, GaitEvents)> {
    let file_events = c3d_events(trial, side);
    let has_file_events =
        !file_events.heel_strikes().is_empty() && !file_events.toe_offs().is_empty();
    let phase_source = match opts.phases {
        PhaseSource::Auto if has_file_events => PhaseSource::C3dEvents,
        PhaseSource::Auto => PhaseSource::Kinematics,
        p => p,
    };
    let source_events = match phase_source {
        PhaseSource::C3dEvents => {
            if !has_file_events {
                return Err(GaitDataError::NoGaitEvents {
                    path: trial.source.clone(),
                    reason: format!(
                        "the EVENT group has no foot strike and foot off for the {} side",
                        side.name()
                    ),
                });
            }
            file_events
        }
        _ => kinematic_events(
            trial,
            plane,
            &leg.tracks[Role::Heel as usize],
            &leg.tracks[Role::Toe as usize],
        )?,
    };
    Ok((phase_source, source_events))
}

/// The phase of each of the `n` frames, from the source events then the
/// plate stances over them, and the foot's events: the plate's for plate
/// stances, the source's elsewhere.
fn phases_and_events(
    n: usize,
    source_events: &GaitEvents,
    stances: &[PlateStance],
) -> (Vec<Phase>, GaitEvents) {
    // Phases from the source, then plate stances over them.
    let mut phase = vec![Phase::Unknown; n];
    let ev = &source_events.events;
    let mut replaced = vec![false; ev.len()];
    for k in 0..ev.len().saturating_sub(1) {
        let (a, b) = (ev[k], ev[k + 1]);
        let fill = match (a.kind, b.kind) {
            (GaitEventKind::ToeOff, GaitEventKind::HeelStrike) => Phase::Swing,
            (GaitEventKind::HeelStrike, GaitEventKind::ToeOff) => Phase::Stance,
            _ => continue,
        };
        let overlaps_plate = fill == Phase::Stance
            && stances
                .iter()
                .any(|s| s.heel_strike.time_s < b.time_s && s.toe_off.time_s > a.time_s);
        let fill = if overlaps_plate {
            replaced[k] = true;
            replaced[k + 1] = true;
            Phase::Swing
        } else {
            fill
        };
        for ph in &mut phase[a.index.min(n)..b.index.min(n)] {
            *ph = fill;
        }
    }
    for s in stances {
        for ph in &mut phase[s.frames()] {
            *ph = if s.clean { Phase::OnPlate(s.plate) } else { Phase::Unknown };
        }
    }
    // Source events of a contact that a plate timed are dropped: those of a
    // replaced stance, and any within 0.1 s of a plate stance of this foot (a
    // stance whose partner event lies outside the record). 0.1 s is far
    // shorter than a swing, so no event of another contact is lost.
    let near_plate = |e: &GaitEvent| {
        stances
            .iter()
            .any(|s| e.time_s > s.heel_strike.time_s - 0.1 && e.time_s < s.toe_off.time_s + 0.1)
    };
    let mut events: Vec<GaitEvent> =
        ev.iter().zip(&replaced).filter(|(e, r)| !**r && !near_plate(e)).map(|(e, _)| *e).collect();
    for s in stances {
        events.push(s.heel_strike);
        events.push(s.toe_off);
    }
    events.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    (phase, GaitEvents { events })
}

/// The foot's GRF per frame (NaN where unknown) and where it is known.
struct FootGrf {
    fx: Vec<f64>,
    fy: Vec<f64>,
    mz: Vec<f64>,
    known: Vec<bool>,
}

/// The foot's GRF from its phases: zero in swing, the plate's on a clean
/// plate stance, unknown elsewhere.
fn foot_grf(trial: &C3dTrial, plane: &Sagittal, phase: &[Phase]) -> FootGrf {
    let n = trial.len();
    let mut fx = vec![f64::NAN; n];
    let mut fy = vec![f64::NAN; n];
    let mut mz = vec![f64::NAN; n];
    let mut known = vec![false; n];
    let mut per_plate = Vec::new();
    for p in 0..trial.plates.len() {
        per_plate.push(trial.frame_mean_2d(plane, |q| q == p));
    }
    for i in 0..n {
        match phase[i] {
            Phase::Swing => {
                (fx[i], fy[i], mz[i]) = (0.0, 0.0, 0.0);
                known[i] = true;
            }
            Phase::OnPlate(p) => {
                let (a, b, c) = &per_plate[p];
                (fx[i], fy[i], mz[i]) = (a[i], b[i], c[i]);
                known[i] = true;
            }
            Phase::Stance | Phase::Unknown => {}
        }
    }
    FootGrf { fx, fy, mz, known }
}

/// The leg's five role tracks projected on the sagittal plane, named by
/// side letter and CSU marker name.
fn sagittal_markers(
    leg: &LegTracks,
    side: Side,
    plane: &Sagittal,
) -> std::collections::BTreeMap<String, Marker2d> {
    let mut markers = std::collections::BTreeMap::new();
    for role in Role::ALL {
        let m = &leg.tracks[role as usize];
        markers.insert(
            format!("{}{}", side.letter(), role.csu_name()),
            Marker2d {
                x_m: m.xyz_m.iter().map(|p| dot(*p, plane.forward)).collect(),
                y_m: m.xyz_m.iter().map(|p| dot(*p, plane.up)).collect(),
            },
        );
    }
    markers
}
