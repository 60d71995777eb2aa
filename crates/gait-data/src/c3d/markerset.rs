//! Marker sets: which of a lab's markers stand for the five points of the
//! thesis' leg (§2.2.1): hip (greater trochanter), knee (lateral epicondyle),
//! ankle (lateral malleolus), heel, toe (fifth metatarsal head or toe).
//!
//! [`MarkerSet::csu`] (`RGTRO`, `RLEK`, `RLM`, `RHEE`, `RMT5`, also with a dot:
//! `R.GTRO`) and [`MarkerSet::plug_in_gait`] (Vicon Plug-in Gait: `RKNE`,
//! `RANK`, `RHEE`, `RTOE`) are built in; [`MarkerSet::from_json_file`] reads a
//! lab's own names, e.g. `{"hip": "RGT", "knee": ["RKNE", "RLFE"], "ankle":
//! "RANK", "heel": "RHEE", "toe": "RTOE"}` (`{S}` in a name stands for the side
//! letter `R`/`L`). A marker is found with or without a subject prefix
//! (`A22:RKNE`) and counts only if it has at least one valid sample.
//!
//! Where a set lacks a marker, [`resolve_leg`] fails with
//! [`GaitDataError::MarkerRoleMissing`] naming the role and every name tried.
//! Two substitutes exist and are used only when asked for, and the result
//! says so ([`RoleSource::Substitute`]):
//!
//! * [`HipSubstitute::Harrington2007`]: the hip joint centre from the pelvis
//!   markers (`RASI`, `LASI` and `RPSI`+`LPSI` or `SACR`) by the regression of
//!   Harrington et al. (2007, J. Biomech. 40:595-602): in the pelvis frame
//!   (origin mid-ASIS, x anterior, y superior, z right),
//!   `x = -0.24 PD - 9.9 mm`, `y = -0.30 PW - 10.9 mm`, `z = ±(0.33 PW + 7.3 mm)`
//!   with PW the inter-ASIS and PD the mid-ASIS to mid-PSIS distance (medians
//!   over the trial). It is the joint centre, not the trochanter: in the
//!   sagittal plane the two differ by a few centimetres, so thigh length
//!   (2.1) and hip angle change accordingly. Plug-in Gait has no trochanter
//!   marker; this is its usual hip.
//! * [`HeelSubstitute::FootFrame`]: a heel point fixed in the foot line
//!   through the ankle and toe markers, `heel = ankle + a u + b w`, `u` the unit
//!   ankle→toe vector and `w` the unit vector perpendicular to it in the plane
//!   of `u` and the vertical, with the offsets `a`, `b` measured by the user
//!   (a standing trial, or the shoe): for files without a dynamic heel marker
//!   (`gait-raw.c3d`).

use std::path::Path;

use serde_json::Value;

use super::{C3dTrial, Marker3d, cross, dot};
use crate::error::{GaitDataError, Result};

/// Left or right leg.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
pub enum Side {
    /// Left.
    Left,
    /// Right.
    Right,
}

impl Side {
    /// `"L"` or `"R"`, the prefix of marker names.
    pub fn letter(self) -> &'static str {
        match self {
            Side::Left => "L",
            Side::Right => "R",
        }
    }

    /// `"left"` or `"right"`.
    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }

    /// The other side.
    pub fn other(self) -> Side {
        match self {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        }
    }

    /// `L`/`Left`/`R`/`Right` in any case; `None` otherwise.
    pub fn parse(text: &str) -> Option<Side> {
        match text.trim().to_ascii_lowercase().as_str() {
            "l" | "left" => Some(Side::Left),
            "r" | "right" => Some(Side::Right),
            _ => None,
        }
    }
}

/// The five points of the leg model, in model order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
pub enum Role {
    /// Hip (greater trochanter).
    Hip,
    /// Knee (lateral femoral epicondyle).
    Knee,
    /// Ankle (lateral malleolus).
    Ankle,
    /// Heel.
    Heel,
    /// Toe (fifth metatarsal head or toe).
    Toe,
}

impl Role {
    /// All roles in model order (the order of [`crate::subject::MARKER_NAMES`]).
    pub const ALL: [Role; 5] = [Role::Hip, Role::Knee, Role::Ankle, Role::Heel, Role::Toe];

    /// Lower-case name, as in the JSON map.
    pub fn name(self) -> &'static str {
        match self {
            Role::Hip => "hip",
            Role::Knee => "knee",
            Role::Ankle => "ankle",
            Role::Heel => "heel",
            Role::Toe => "toe",
        }
    }

    /// The CSU name without side letter (`GTRO`, `LEK`, `LM`, `HEE`, `MT5`),
    /// under which [`super::overground::read_leg`] stores the track.
    pub fn csu_name(self) -> &'static str {
        crate::subject::MARKER_NAMES[self as usize]
    }
}

/// Substitute for a missing hip (trochanter) marker.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum HipSubstitute {
    /// Hip joint centre by Harrington et al. (2007) from ASIS and PSIS/SACR markers.
    Harrington2007,
}

/// Substitute for a missing heel marker.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum HeelSubstitute {
    /// `heel = ankle + along_m u + up_m w` in the ankle–toe foot line (see the module docs).
    FootFrame {
        /// Offset along the ankle→toe direction (m; negative = behind the ankle).
        along_m: f64,
        /// Offset perpendicular to it, toward the vertical (m; negative = below the line).
        up_m: f64,
    },
}

/// Names of the five roles (patterns with `{S}` for the side letter) and the substitutes allowed.
#[derive(Debug, Clone, PartialEq)]
pub struct MarkerSet {
    /// Name of the set, for messages.
    pub name: String,
    /// Candidate names per role, in [`Role::ALL`] order, tried in turn.
    pub names: [Vec<String>; 5],
    /// Substitute for the hip, if the user asked for one.
    pub hip_substitute: Option<HipSubstitute>,
    /// Substitute for the heel, if the user asked for one.
    pub heel_substitute: Option<HeelSubstitute>,
}

fn pats(p: &[&str]) -> Vec<String> {
    p.iter().map(|s| (*s).to_owned()).collect()
}

impl MarkerSet {
    /// The CSU / Motek names of the thesis: `{S}GTRO`, `{S}LEK`, `{S}LM`, `{S}HEE`, `{S}MT5` (also `{S}.GTRO`, ...).
    pub fn csu() -> Self {
        let both = |n: &str| vec![format!("{{S}}{n}"), format!("{{S}}.{n}")];
        Self {
            name: "CSU".into(),
            names: Role::ALL.map(|r| both(r.csu_name())),
            hip_substitute: None,
            heel_substitute: None,
        }
    }

    /// Vicon Plug-in Gait lower body: no trochanter marker (hip: `{S}GTRO`/`{S}GT`
    /// if a lab added one), knee `{S}KNE`, ankle `{S}ANK`, heel `{S}HEE`, toe `{S}TOE`.
    pub fn plug_in_gait() -> Self {
        Self {
            name: "Plug-in Gait".into(),
            names: [
                pats(&["{S}GTRO", "{S}GT"]),
                pats(&["{S}KNE"]),
                pats(&["{S}ANK"]),
                pats(&["{S}HEE"]),
                pats(&["{S}TOE"]),
            ],
            hip_substitute: None,
            heel_substitute: None,
        }
    }

    /// The built-in set whose names the trial uses: [`MarkerSet::csu`] when it
    /// has a CSU knee marker (`RLEK`, `LLEK`, `R.LEK`, `L.LEK`),
    /// [`MarkerSet::plug_in_gait`] when it has `RKNE` or `LKNE`, `None` otherwise
    /// (give a JSON map). No substitute is allowed in the result.
    pub fn detect(trial: &C3dTrial) -> Option<Self> {
        let has =
            |names: &[&str]| names.iter().any(|n| trial.marker(n).is_some_and(|(_, m)| valid(m)));
        if has(&["RLEK", "LLEK", "R.LEK", "L.LEK"]) {
            Some(Self::csu())
        } else if has(&["RKNE", "LKNE"]) {
            Some(Self::plug_in_gait())
        } else {
            None
        }
    }

    /// This set with a hip substitute allowed.
    pub fn with_hip_substitute(mut self, s: HipSubstitute) -> Self {
        self.hip_substitute = Some(s);
        self
    }

    /// This set with a heel substitute allowed.
    pub fn with_heel_substitute(mut self, s: HeelSubstitute) -> Self {
        self.heel_substitute = Some(s);
        self
    }

    /// A user map from a JSON file: an object with keys `hip`, `knee`, `ankle`,
    /// `heel`, `toe` (each a name or a list of names, `{S}` = side letter; a
    /// missing key means "no marker"), and optionally `"hip_substitute":
    /// "harrington2007"` and `"heel_substitute": {"along_m": -0.06, "up_m": -0.02}`.
    ///
    /// # Errors
    /// [`GaitDataError::Io`], [`GaitDataError::MarkerMap`] for invalid JSON or keys.
    pub fn from_json_file(path: &Path) -> Result<Self> {
        let text = crate::readers::read_text(path)?;
        Self::from_json_str(&text, path)
    }

    /// [`MarkerSet::from_json_file`] on text; `path` names it in errors.
    ///
    /// # Errors
    /// [`GaitDataError::MarkerMap`].
    pub fn from_json_str(text: &str, path: &Path) -> Result<Self> {
        let err = |reason: String| GaitDataError::MarkerMap { path: path.to_owned(), reason };
        let v: Value = serde_json::from_str(text).map_err(|e| {
            err(format!("not JSON (line {}, column {}): {e}", e.line(), e.column()))
        })?;
        let obj = v.as_object().ok_or_else(|| err("expected an object {\"hip\": ...}".into()))?;
        let mut set = Self {
            name: path.display().to_string(),
            names: Default::default(),
            hip_substitute: None,
            heel_substitute: None,
        };
        for (key, val) in obj {
            if let Some(r) = Role::ALL.iter().find(|r| r.name() == key) {
                let names = match val {
                    Value::String(s) => vec![s.clone()],
                    Value::Array(a) => a
                        .iter()
                        .map(|x| {
                            x.as_str().map(str::to_owned).ok_or_else(|| {
                                err(format!("`{key}`: list entries must be marker names"))
                            })
                        })
                        .collect::<Result<_>>()?,
                    _ => {
                        return Err(err(format!(
                            "`{key}`: expected a marker name or a list of names"
                        )));
                    }
                };
                set.names[*r as usize] = names;
            } else if key == "hip_substitute" {
                match val.as_str().map(str::to_ascii_lowercase).as_deref() {
                    Some("harrington2007") => {
                        set.hip_substitute = Some(HipSubstitute::Harrington2007)
                    }
                    _ => {
                        return Err(err(format!(
                            "`hip_substitute`: {val}, expected \"harrington2007\""
                        )));
                    }
                }
            } else if key == "heel_substitute" {
                let num = |k: &str| {
                    val.get(k)
                        .and_then(Value::as_f64)
                        .ok_or_else(|| err(format!("`heel_substitute`: needs a number `{k}` (m)")))
                };
                set.heel_substitute = Some(HeelSubstitute::FootFrame {
                    along_m: num("along_m")?,
                    up_m: num("up_m")?,
                });
            } else {
                return Err(err(format!(
                    "unknown key `{key}` (expected hip, knee, ankle, heel, toe, hip_substitute, heel_substitute)"
                )));
            }
        }
        Ok(set)
    }

    fn candidates(&self, role: Role, side: Side) -> Vec<String> {
        self.names[role as usize].iter().map(|p| p.replace("{S}", side.letter())).collect()
    }
}

/// Where a role's track came from.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub enum RoleSource {
    /// A marker of the file, by its full label.
    Marker(String),
    /// A substitute; the text says which and from what.
    Substitute(String),
}

/// The five tracks of one leg (lab frame, m), in [`Role::ALL`] order.
#[derive(Debug, Clone, PartialEq)]
pub struct LegTracks {
    /// Side.
    pub side: Side,
    /// Tracks per role.
    pub tracks: [Marker3d; 5],
    /// Source of each track.
    pub sources: [RoleSource; 5],
}

impl LegTracks {
    /// True when any role is a substitute.
    pub fn uses_substitute(&self) -> bool {
        self.sources.iter().any(|s| matches!(s, RoleSource::Substitute(_)))
    }
}

fn valid(m: &Marker3d) -> bool {
    m.xyz_m.iter().any(|p| p.iter().all(|v| v.is_finite()))
}

/// Find a marker by any of `names`; also report names present without valid samples.
fn find<'a>(
    trial: &'a C3dTrial,
    names: &[String],
    tried: &mut Vec<String>,
) -> Option<(String, &'a Marker3d)> {
    for n in names {
        match trial.marker(n) {
            Some((full, m)) if valid(m) => return Some((full.to_owned(), m)),
            Some((full, _)) => tried.push(format!("{full} (present, no valid sample)")),
            None => tried.push(n.clone()),
        }
    }
    None
}

/// The five tracks of `side` under `set`, with the substitutes the set allows.
///
/// # Errors
/// [`GaitDataError::MarkerRoleMissing`] naming the role, the side and every
/// name tried, with a hint about the substitute when one exists.
pub fn resolve_leg(trial: &C3dTrial, set: &MarkerSet, side: Side) -> Result<LegTracks> {
    let mut tracks: Vec<Marker3d> = Vec::with_capacity(5);
    let mut sources = Vec::with_capacity(5);
    let missing = |role: Role, tried: Vec<String>, hint: &str| GaitDataError::MarkerRoleMissing {
        path: trial.source.clone(),
        role: role.name(),
        side: side.name(),
        looked_for: tried,
        hint: hint.to_owned(),
    };
    for role in [Role::Hip, Role::Knee, Role::Ankle, Role::Toe] {
        let mut tried = Vec::new();
        match find(trial, &set.candidates(role, side), &mut tried) {
            Some((name, m)) => {
                tracks.push(m.clone());
                sources.push(RoleSource::Marker(name));
            }
            None if role == Role::Hip && set.hip_substitute.is_some() => {
                let (m, what) = harrington_hjc(trial, side)?;
                tracks.push(m);
                sources.push(RoleSource::Substitute(what));
            }
            None => {
                let hint = if role == Role::Hip {
                    "the hip joint centre can stand in for the trochanter: allow HipSubstitute::Harrington2007 (needs RASI, LASI and RPSI+LPSI or SACR)"
                } else {
                    "give the lab's name in a marker map"
                };
                if tried.is_empty() {
                    tried.push(format!("(the {} set names no {} marker)", set.name, role.name()));
                }
                return Err(missing(role, tried, hint));
            }
        }
    }
    // Heel last: its substitute needs ankle and toe.
    let mut tried = Vec::new();
    let heel = match find(trial, &set.candidates(Role::Heel, side), &mut tried) {
        Some((name, m)) => (m.clone(), RoleSource::Marker(name)),
        None => match set.heel_substitute {
            Some(HeelSubstitute::FootFrame { along_m, up_m }) => {
                let (ankle, toe) = (&tracks[2], &tracks[3]);
                let xyz_m = ankle
                    .xyz_m
                    .iter()
                    .zip(&toe.xyz_m)
                    .map(|(a, t)| foot_frame_point(*a, *t, trial.up, along_m, up_m))
                    .collect();
                (
                    Marker3d { xyz_m },
                    RoleSource::Substitute(format!(
                        "heel in the ankle-toe foot line: {along_m} m along, {up_m} m up"
                    )),
                )
            }
            None => {
                if tried.is_empty() {
                    tried.push(format!("(the {} set names no heel marker)", set.name));
                }
                return Err(missing(
                    Role::Heel,
                    tried,
                    "a heel point fixed in the ankle-toe line can stand in: allow HeelSubstitute::FootFrame with measured offsets",
                ));
            }
        },
    };
    let [hip, knee, ankle, toe]: [Marker3d; 4] =
        tracks.try_into().map_err(|_| missing(Role::Hip, Vec::new(), ""))?;
    let [s_hip, s_knee, s_ankle, s_toe]: [RoleSource; 4] =
        sources.try_into().map_err(|_| missing(Role::Hip, Vec::new(), ""))?;
    Ok(LegTracks {
        side,
        tracks: [hip, knee, ankle, heel.0, toe],
        sources: [s_hip, s_knee, s_ankle, heel.1, s_toe],
    })
}

fn foot_frame_point(a: [f64; 3], t: [f64; 3], up: [f64; 3], along: f64, upo: f64) -> [f64; 3] {
    let d = [t[0] - a[0], t[1] - a[1], t[2] - a[2]];
    let n = dot(d, d).sqrt();
    if !(n.is_finite() && n > 0.0) {
        return [f64::NAN; 3];
    }
    let u = d.map(|v| v / n);
    let w0 = [up[0] - dot(up, u) * u[0], up[1] - dot(up, u) * u[1], up[2] - dot(up, u) * u[2]];
    let wn = dot(w0, w0).sqrt();
    let w = w0.map(|v| v / wn);
    [0, 1, 2].map(|k| a[k] + along * u[k] + upo * w[k])
}

fn median(mut v: Vec<f64>) -> f64 {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Hip joint centre of `side` by Harrington et al. (2007).
fn harrington_hjc(trial: &C3dTrial, side: Side) -> Result<(Marker3d, String)> {
    let need = |names: &[&str], role: &'static str| -> Result<(String, &Marker3d)> {
        let mut tried = Vec::new();
        find(trial, &pats(names), &mut tried).ok_or_else(|| GaitDataError::MarkerRoleMissing {
            path: trial.source.clone(),
            role,
            side: side.name(),
            looked_for: tried,
            hint: "needed by the Harrington (2007) hip joint centre".into(),
        })
    };
    let (rn, rasi) = need(&["RASI", "RASIS", "R.ASIS"], "right ASIS (hip substitute)")?;
    let (ln, lasi) = need(&["LASI", "LASIS", "L.ASIS"], "left ASIS (hip substitute)")?;
    let psis: Vec<(String, &Marker3d)> = {
        let mut tried = Vec::new();
        match (
            find(trial, &pats(&["RPSI", "RPSIS"]), &mut tried),
            find(trial, &pats(&["LPSI", "LPSIS"]), &mut tried),
        ) {
            (Some(r), Some(l)) => vec![r, l],
            _ => vec![need(&["SACR", "V.Sacral", "VSAC"], "sacrum or both PSIS (hip substitute)")?],
        }
    };
    let n = trial.len();
    let mid_psis = |i: usize| -> [f64; 3] {
        let mut s = [0.0; 3];
        for (_, m) in &psis {
            for (v, x) in s.iter_mut().zip(m.xyz_m[i]) {
                *v += x / psis.len() as f64;
            }
        }
        s
    };
    let dist = |a: [f64; 3], b: [f64; 3]| {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    };
    let mid = |a: [f64; 3], b: [f64; 3]| [0, 1, 2].map(|k| 0.5 * (a[k] + b[k]));
    let pw = median((0..n).map(|i| dist(rasi.xyz_m[i], lasi.xyz_m[i])).collect());
    let pd = median((0..n).map(|i| dist(mid(rasi.xyz_m[i], lasi.xyz_m[i]), mid_psis(i))).collect());
    let (pw_mm, pd_mm) = (pw * 1000.0, pd * 1000.0);
    let x = (-0.24 * pd_mm - 9.9) / 1000.0;
    let y = (-0.30 * pw_mm - 10.9) / 1000.0;
    let zr = (0.33 * pw_mm + 7.3) / 1000.0;
    let z = match side {
        Side::Right => zr,
        Side::Left => -zr,
    };
    let xyz_m = (0..n)
        .map(|i| {
            let (r, l) = (rasi.xyz_m[i], lasi.xyz_m[i]);
            let o = mid(r, l);
            let zr_ax = [r[0] - l[0], r[1] - l[1], r[2] - l[2]];
            let zn = dot(zr_ax, zr_ax).sqrt();
            let ez = zr_ax.map(|v| v / zn);
            let p = mid_psis(i);
            let a = [o[0] - p[0], o[1] - p[1], o[2] - p[2]];
            let ax = [0, 1, 2].map(|k| a[k] - dot(a, ez) * ez[k]);
            let xn = dot(ax, ax).sqrt();
            let ex = ax.map(|v| v / xn);
            let ey = cross(ez, ex);
            let q = [0, 1, 2].map(|k| o[k] + x * ex[k] + y * ey[k] + z * ez[k]);
            if q.iter().all(|v| v.is_finite()) { q } else { [f64::NAN; 3] }
        })
        .collect();
    let psis_names: Vec<&str> = psis.iter().map(|(n, _)| n.as_str()).collect();
    Ok((
        Marker3d { xyz_m },
        format!(
            "hip joint centre, Harrington et al. 2007, from {rn}, {ln}, {} (PW {:.1} mm, PD {:.1} mm)",
            psis_names.join("+"),
            pw_mm,
            pd_mm
        ),
    ))
}
