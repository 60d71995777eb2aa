//! A C3D trial read as one leg's sagittal trial: marker roles, substitutes,
//! plate stances and the phases off the plates.

use super::*;

/// Whether `path` names a C3D file (extension `.c3d`, any case).
pub fn is_c3d(path: &Path) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("c3d"))
}

/// Trunk markers tried for a C3D trial, `{S}` the side letter: the shoulder
/// (acromion) marker that `leg2d.m`'s trunk segment runs to.
const C3D_TRUNK_NAMES: [&str; 3] = ["{S}SHO", "{S}.SHO", "{S}SHOULDER"];

/// The C3D route: the marker set (map file, `--markers`, or detected), the
/// substitutes asked for, [`read_leg`] on the side (given, or the first of
/// right and left whose roles resolve), the trunk marker projected beside
/// the five roles, and the diagnostics of the substitutes used.
pub(super) fn load_c3d(
    spec: &TrialSpec,
    path: &Path,
) -> Result<(Trial2d, C3dLeg, Vec<Diagnostic>, LegNames), StudyError> {
    let c3d = read_c3d(path)?;
    let mut set = if let Some(map) = &spec.marker_map {
        MarkerSet::from_json_file(map)?
    } else if let Some(m) = &spec.markers {
        MarkerSet {
            name: "--markers".into(),
            names: std::array::from_fn(|i| vec![m[i].clone()]),
            hip_substitute: None,
            heel_substitute: None,
        }
    } else {
        MarkerSet::detect(&c3d).ok_or_else(|| StudyError::Trial {
            path: path.to_owned(),
            reason: "its marker names are neither the CSU set (RLEK/LLEK) nor Plug-in Gait (RKNE/LKNE); give a JSON map with --marker-map FILE.json".into(),
        })?
    };
    if let Some(HipSubstituteSpec::Harrington2007) = spec.hip_substitute {
        set = set.with_hip_substitute(HipSubstitute::Harrington2007);
    }
    if let Some(h) = spec.heel_substitute {
        set = set
            .with_heel_substitute(HeelSubstitute::FootFrame { along_m: h.along_m, up_m: h.up_m });
    }
    let sides: Vec<Side> = match spec.side.as_deref() {
        Some("R") => vec![Side::Right],
        Some("L") => vec![Side::Left],
        _ => vec![Side::Right, Side::Left],
    };
    let mut diagnostics = Vec::new();
    let mut first_err = None;
    let mut found = None;
    for side in sides {
        match read_leg_with_phases(&c3d, spec.body_mass_kg, side, &set, &mut diagnostics) {
            Ok(leg) => {
                found = Some(leg);
                break;
            }
            Err(e) => {
                first_err.get_or_insert(e);
            }
        }
    }
    let Some(leg) = found else {
        return Err(match first_err {
            Some(e) => with_flag_hint(e).into(),
            None => StudyError::Trial { path: path.to_owned(), reason: "no side to read".into() },
        });
    };
    let s = leg.side.letter();
    let mut trial = leg.trial;
    let trunk = format!("{s}SHO");
    let found_trunk = match &spec.trunk_marker {
        Some(name) => {
            let (full, m) = c3d.marker(name).ok_or_else(|| StudyError::Trial {
                path: path.to_owned(),
                reason: format!("no marker `{name}` (named with --trunk-marker)"),
            })?;
            if !C3D_TRUNK_NAMES.iter().any(|p| p.replace("{S}", s) == name.as_str()) {
                diagnostics.push(Diagnostic::new(
                    Severity::Warning,
                    "trunk_substitute",
                    format!(
                        "{}: the trunk segment of the inverse dynamics runs from the hip to {full}, not to a shoulder marker: the hip angle and hip power are relative to that line; the knee and ankle kinetics do not depend on it",
                        path.display()
                    ),
                ));
            }
            Some(m)
        }
        None => {
            C3D_TRUNK_NAMES.iter().find_map(|p| c3d.marker(&p.replace("{S}", s)).map(|(_, m)| m))
        }
    };
    if let Some(m) = found_trunk {
        let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        trial.markers.insert(
            trunk.clone(),
            gait_data::table::Marker2d {
                x_m: m.xyz_m.iter().map(|p| dot(*p, leg.plane.forward)).collect(),
                y_m: m.xyz_m.iter().map(|p| dot(*p, leg.plane.up)).collect(),
            },
        );
    }
    for (role, source) in Role::ALL.iter().zip(&leg.sources) {
        if let RoleSource::Substitute(what) = source {
            diagnostics.push(Diagnostic::new(
                Severity::Warning,
                "marker_substitute",
                format!(
                    "{}: the {} {} is not a marker of the file but a substitute: {what}",
                    path.display(),
                    leg.side.name(),
                    role.name()
                ),
            ));
        }
    }
    let names = (s.to_owned(), Role::ALL.map(|r| format!("{s}{}", r.csu_name())), trunk);
    let info = C3dLeg {
        marker_set: set.name.clone(),
        grf_known: leg.grf_known,
        events: leg.events,
        phase_source: leg.phase_source,
        plate_stances: leg.plate_stances,
        known_toe_off_strides: leg.known_toe_off_strides,
        sources: leg.sources,
    };
    Ok((trial, info, diagnostics, names))
}

/// [`read_leg`] with the file's events or kinematics off the plates
/// ([`PhaseSource::Auto`]); when that gives no toe-off stride with the GRF
/// known throughout and the marker kinematics
/// ([`PhaseSource::Kinematics`], Zeni et al. 2008) do, the latter, with a
/// note: a file's `EVENT` group often lacks the foot off before a plate
/// stance.
pub(super) fn read_leg_with_phases(
    c3d: &gait_data::c3d::C3dTrial,
    mass_kg: f64,
    side: Side,
    set: &MarkerSet,
    diagnostics: &mut Vec<Diagnostic>,
) -> Result<gait_data::c3d::overground::LegTrial, gait_data::error::GaitDataError> {
    let auto = read_leg(c3d, mass_kg, side, set, &LegOptions::default())?;
    if !auto.known_toe_off_strides.is_empty() || auto.phase_source == PhaseSource::Kinematics {
        return Ok(auto);
    }
    let opts = LegOptions { phases: PhaseSource::Kinematics, ..LegOptions::default() };
    match read_leg(c3d, mass_kg, side, set, &opts) {
        Ok(kin) if !kin.known_toe_off_strides.is_empty() => {
            diagnostics.push(Diagnostic::new(
                Severity::Note,
                "phases_from_kinematics",
                format!(
                    "{}: the file's EVENT group gives the {} foot no toe-off to toe-off stride with the GRF known throughout; the phases off the plates come from the markers (Zeni et al. 2008)",
                    c3d.source.display(),
                    side.name()
                ),
            ));
            Ok(kin)
        }
        _ => Ok(auto),
    }
}

/// A missing marker role, with the command-line flag that supplies a
/// substitute (or a map) added to its hint.
pub(super) fn with_flag_hint(
    e: gait_data::error::GaitDataError,
) -> gait_data::error::GaitDataError {
    use gait_data::error::GaitDataError;
    match e {
        GaitDataError::MarkerRoleMissing { path, role, side, looked_for, hint } => {
            let flag = match role {
                "hip" => {
                    "--hip-substitute harrington2007 (or name the marker in --marker-map FILE.json)"
                }
                "heel" => {
                    "--heel-substitute ALONG_M,UP_M with the subject's measured offsets (or name the marker in --marker-map FILE.json)"
                }
                _ => "--marker-map FILE.json naming the lab's marker",
            };
            GaitDataError::MarkerRoleMissing {
                path,
                role,
                side,
                looked_for,
                hint: format!("{hint}; on the command line: {flag}"),
            }
        }
        other => other,
    }
}
