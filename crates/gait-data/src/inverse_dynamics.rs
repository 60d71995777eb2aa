//! 2-D (sagittal) inverse dynamics of the leg: Winter's method as
//! implemented by the CSU lab's `leg2d.m`.
//!
//! Pipeline ([`inverse_dynamics_2d`]):
//! 1. **Filtering.** Each marker is filtered on its valid frames only with
//!    [`crate::filter::filtfilt_rt`] (2nd-order "real-time" Butterworth,
//!    backward then forward, each pass at f/0.802), which also gives its
//!    velocity and acceleration from the filter states; the filtered position,
//!    velocity and acceleration are then linearly interpolated to every frame
//!    (so gaps are bridged *after* filtering). The force-plate load, divided
//!    by body mass, is filtered the same way.
//! 2. **Segment kinematics.** For a segment from marker P to marker D,
//!    `R = D − P`; centre of mass `P + c R`; angle `θ = unwrap(atan2(R_y, R_x))`;
//!    `ω = (R_x Ṙ_y − R_y Ṙ_x)/|R|²`;
//!    `α = (R_x R̈_y − R_y R̈_x)/|R|² − 2 (R_x Ṙ_y − R_y Ṙ_x)(R_x Ṙ_x + R_y Ṙ_y)/|R|⁴`;
//!    the segment length is the mean of `|R|` over the trial.
//! 3. **Newton–Euler from the foot up** (per kg of body mass; m = mass
//!    fraction, I = m (k L)², g = 9.81 m/s²). With P and D the vectors from
//!    the segment's centre of mass to its proximal joint and distal load point,
//!    and F_D, M_D the load on the segment at its distal end (the force plate
//!    load about the lab origin for the foot; minus the proximal load of the
//!    segment below otherwise):
//!    `F_P = m a − F_D + m g ŷ`,
//!    `M_P = I α − M_D − D × F_D − P × F_P`.
//! 4. **Joint variables**: hip = θ_thigh − θ_trunk, knee = θ_thigh − θ_shank,
//!    ankle = θ_shank − θ_foot (the foot axis is heel → MT5, so the ankle sits
//!    near −90° at neutral); moments with the same signs as the angles: **hip
//!    flexion, knee flexion, ankle plantarflexion positive**, internal; joint
//!    power = moment × angular velocity (W/kg, positive = generation). Angles
//!    and moments are measured in the walker's frame: for a subject walking
//!    toward −x (the heel → toe axis pointing along −x on average) they are
//!    mirrored back, so the conventions hold whichever way the lab's x points;
//!    the joint forces stay in the lab frame.
//!
//! **Known properties, kept for fidelity to `leg2d.m`.**
//! * The filter starts from rest at the first sample (ẏ = 0), so the first
//!   and last ~0.1 s carry start-up transients in velocities, accelerations
//!   and hence moments (on Winter's trial, which starts in swing, the hip
//!   moment is off by up to 2 N m/kg in the first 5 frames). Analyse strides
//!   away from the record's ends.
//! * Inside bridged marker gaps, filtered position, velocity and acceleration
//!   are interpolated independently, so they are not mutually consistent there.
//! * The force plate is low-passed at the marker cutoff (set
//!   [`InverseDynamicsConfig::filter_force_plate`] to `false` for Winter's
//!   unfiltered practice); this smears the heel-strike impact over ~0.1 s.
//!
//! # References
//! * `leg2d.m` in GaitAnalysisToolKit 0.2.0
//!   (`gaitanalysis/octave/2d_inverse_dynamics/`), Apache-2.0, CSU Human
//!   Motion and Control lab (A. J. van den Bogert); our own Rust code
//!   following its algorithm.
//! * Winter, D.A. (2009), *Biomechanics and Motor Control of Human Movement*,
//!   4th ed., Wiley: Table 4.1 (segment parameters), chapter 5 (link-segment
//!   inverse dynamics).

use crate::error::{GaitDataError, Result};
use crate::filter::filtfilt_rt;
use crate::readers::orthotrak::KneeStrideRecord;
use crate::table::Trial2d;

/// Winter's anthropometric parameters of one segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentParameters {
    /// Segment mass / body mass.
    pub mass_fraction: f64,
    /// Centre of mass from the proximal marker, as a fraction of the marker distance.
    pub com_fraction: f64,
    /// Radius of gyration about the centre of mass, as a fraction of length.
    pub gyration_fraction: f64,
}

/// Winter (2009) Table 4.1, thigh (greater trochanter → femoral condyles).
pub const WINTER_THIGH: SegmentParameters =
    SegmentParameters { mass_fraction: 0.100, com_fraction: 0.433, gyration_fraction: 0.323 };
/// Winter (2009) Table 4.1, leg (femoral condyles → medial malleolus).
pub const WINTER_SHANK: SegmentParameters =
    SegmentParameters { mass_fraction: 0.0465, com_fraction: 0.433, gyration_fraction: 0.302 };
/// Winter (2009) Table 4.1, foot (lateral malleolus → head of metatarsal II);
/// `leg2d` applies it along the heel → MT5 line.
pub const WINTER_FOOT: SegmentParameters =
    SegmentParameters { mass_fraction: 0.0145, com_fraction: 0.500, gyration_fraction: 0.475 };

/// One segment: the markers that define its axis and the marker of its proximal joint.
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentDefinition {
    /// Marker at the proximal end of the segment axis.
    pub proximal_marker: String,
    /// Marker at the distal end of the segment axis.
    pub distal_marker: String,
    /// Marker of the proximal joint (where the joint load acts).
    pub joint_marker: String,
    /// Mass, centre of mass and radius of gyration.
    pub parameters: SegmentParameters,
}

/// Low-pass cutoff (Hz) of markers and force plate at which the CSU lab's
/// test script runs `leg2d.m` on its trials: the cutoff the studies give
/// [`InverseDynamicsConfig::leg2d`].
pub const LEG2D_CUTOFF_HZ: f64 = 6.0;

/// Settings of the analysis. No `Default`: the marker names belong to a lab.
#[derive(Debug, Clone, PartialEq)]
pub struct InverseDynamicsConfig {
    /// Nominal low-pass cutoff (Hz) of markers and force plate.
    pub cutoff_hz: f64,
    /// Gravitational acceleration magnitude (m/s²), acting along −y.
    pub gravity_m_per_s2: f64,
    /// Trunk axis (shoulder → hip markers), for the hip angle only.
    pub trunk: (String, String),
    /// Thigh, with its joint (hip) marker.
    pub thigh: SegmentDefinition,
    /// Shank, with its joint (knee) marker.
    pub shank: SegmentDefinition,
    /// Foot, with its joint (ankle) marker; it carries the force plate load.
    pub foot: SegmentDefinition,
    /// Longest run of missing marker frames bridged after filtering.
    pub max_gap_samples: usize,
    /// Low-pass the force-plate load at the same cutoff as the markers
    /// (`leg2d.m` does: consistent filtering avoids impact artefacts in the
    /// joint moments; Winter's Appendix A used unfiltered ground forces).
    pub filter_force_plate: bool,
}

impl InverseDynamicsConfig {
    /// `leg2d.m`'s model with the CSU right-leg markers RSHO, RGTRO, RLEK,
    /// RLM, RHEE, RMT5, Winter's segment table, g = 9.81 m/s², force plate
    /// filtered like the markers, and gaps of up to 10 frames bridged.
    pub fn leg2d_csu_right(cutoff_hz: f64) -> Self {
        Self::leg2d(cutoff_hz, ["RSHO", "RGTRO", "RLEK", "RLM", "RHEE", "RMT5"])
    }

    /// `leg2d.m`'s model with the markers `[shoulder, greater trochanter,
    /// lateral knee, lateral malleolus, heel, 5th metatarsal]` named by the caller.
    pub fn leg2d(cutoff_hz: f64, markers: [&str; 6]) -> Self {
        let [sho, gtro, lek, lm, hee, mt5] = markers.map(str::to_owned);
        let seg = |p: &str, d: &str, j: &str, parameters| SegmentDefinition {
            proximal_marker: p.to_owned(),
            distal_marker: d.to_owned(),
            joint_marker: j.to_owned(),
            parameters,
        };
        Self {
            cutoff_hz,
            gravity_m_per_s2: 9.81,
            thigh: seg(&gtro, &lek, &gtro, WINTER_THIGH),
            shank: seg(&lek, &lm, &lek, WINTER_SHANK),
            foot: seg(&hee, &mt5, &lm, WINTER_FOOT),
            trunk: (sho, gtro),
            max_gap_samples: 10,
            filter_force_plate: true,
        }
    }
}

/// Results at one joint, one value per frame.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct JointResult {
    /// Joint angle (rad; hip/knee flexion, ankle plantarflexion positive — see module doc).
    pub angle_rad: Vec<f64>,
    /// Angular velocity (rad/s).
    pub velocity_rad_per_s: Vec<f64>,
    /// Internal joint moment per kg (N m/kg), same sign convention as the angle.
    pub moment_nm_per_kg: Vec<f64>,
    /// Joint power per kg, moment × velocity (W/kg; positive = generation).
    pub power_w_per_kg: Vec<f64>,
    /// Force at the joint on the distal segment, lab x (N/kg).
    pub force_x_n_per_kg: Vec<f64>,
    /// Force at the joint on the distal segment, lab y (N/kg).
    pub force_y_n_per_kg: Vec<f64>,
}

/// Mean length of each segment over the trial and its largest deviation.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SegmentLength {
    /// Mean marker distance (m).
    pub mean_m: f64,
    /// Largest |length − mean| (m); `leg2d` warns above 0.1 m.
    pub max_deviation_m: f64,
}

/// Output of [`inverse_dynamics_2d`].
#[derive(Debug, Clone, PartialEq)]
pub struct InverseDynamics {
    /// Frame times (s).
    pub time_s: Vec<f64>,
    /// Hip.
    pub hip: JointResult,
    /// Knee.
    pub knee: JointResult,
    /// Ankle.
    pub ankle: JointResult,
    /// Lengths of trunk, thigh, shank and foot axes.
    pub segment_lengths: [SegmentLength; 4],
}

impl InverseDynamics {
    /// The knee of frames `frames` as a [`KneeStrideRecord`] in the convention of
    /// the thesis' CC stride (what Chapters III and V consume): time from the
    /// first frame (s), knee flexion angle (rad, flexion positive), knee moment
    /// M_k in N m **extensor positive** (= −flexion moment × mass), and knee
    /// power in W (× mass; the sign of power does not depend on the convention).
    ///
    /// # Errors
    /// [`GaitDataError::InvalidParameter`] for an empty or out-of-range
    /// frame range or a bad mass.
    ///
    /// # Example
    /// ```
    /// use gait_data::data_dirs::{BUNDLED_CSU_BODY_MASS_KG, bundled_csu_trial};
    /// use gait_data::readers::csu::read_csu_trial;
    /// use gait_data::events::{EventConfig, StrideBoundary, detect_events, strides};
    /// use gait_data::inverse_dynamics::{
    ///     InverseDynamicsConfig, LEG2D_CUTOFF_HZ, inverse_dynamics_2d,
    /// };
    /// let trial = read_csu_trial(&bundled_csu_trial(), BUNDLED_CSU_BODY_MASS_KG)?;
    /// let config = InverseDynamicsConfig::leg2d_csu_right(LEG2D_CUTOFF_HZ);
    /// let id = inverse_dynamics_2d(&trial, &config)?;
    /// let fy = &trial.force_plate()?.fy_n;
    /// let events = detect_events(&trial.source, &trial.time_s, fy, &EventConfig::default_50n())?;
    /// let stride = strides(&events, StrideBoundary::HeelStrike)[0];
    /// let knee = id.knee_stride(stride.samples(), trial.body_mass_kg, &trial.source)?;
    /// assert_eq!(knee.time_s.len(), stride.samples().len());
    /// # Ok::<(), gait_data::error::GaitDataError>(())
    /// ```
    pub fn knee_stride(
        &self,
        frames: std::ops::Range<usize>,
        body_mass_kg: f64,
        source: &std::path::Path,
    ) -> Result<KneeStrideRecord> {
        crate::readers::csu::check_mass(body_mass_kg)?;
        if frames.is_empty() || frames.end > self.time_s.len() {
            return Err(GaitDataError::InvalidParameter {
                parameter: "frames.end",
                value: frames.end as f64,
                reason: format!("need a non-empty range within 0..{}", self.time_s.len()),
            });
        }
        let t0 = self.time_s[frames.start];
        Ok(KneeStrideRecord {
            source: source.to_owned(),
            time_s: self.time_s[frames.clone()].iter().map(|t| t - t0).collect(),
            knee_angle_rad: self.knee.angle_rad[frames.clone()].to_vec(),
            knee_moment_nm: self.knee.moment_nm_per_kg[frames.clone()]
                .iter()
                .map(|m| -m * body_mass_kg)
                .collect(),
            knee_power_w: self.knee.power_w_per_kg[frames]
                .iter()
                .map(|p| p * body_mass_kg)
                .collect(),
            body_mass_kg,
        })
    }
}

/// Filtered marker: positions, velocities and accelerations at every frame.
struct FilteredMarker {
    x: [Vec<f64>; 3],
    y: [Vec<f64>; 3],
}

/// Segment kinematics at every frame.
struct SegmentKinematics {
    com_x: Vec<f64>,
    com_y: Vec<f64>,
    com_xdd: Vec<f64>,
    com_ydd: Vec<f64>,
    angle: Vec<f64>,
    omega: Vec<f64>,
    alpha: Vec<f64>,
    length: SegmentLength,
}

/// Linear interpolation of (tv, v) at t; tv strictly increasing and covering t.
fn interp_linear(tv: &[f64], v: &[f64], t: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(t.len());
    let mut k = 0;
    for &ti in t {
        while k + 2 < tv.len() && tv[k + 1] < ti {
            k += 1;
        }
        if tv.len() == 1 {
            out.push(v[0]);
            continue;
        }
        let s = (ti - tv[k]) / (tv[k + 1] - tv[k]);
        out.push(v[k] + s * (v[k + 1] - v[k]));
    }
    out
}

fn filter_marker(
    trial: &Trial2d,
    name: &str,
    config: &InverseDynamicsConfig,
) -> Result<FilteredMarker> {
    let m = trial.marker(name)?;
    let n = trial.len();
    let valid: Vec<usize> =
        (0..n).filter(|&i| m.x_m[i].is_finite() && m.y_m[i].is_finite()).collect();
    let column = |axis: &str| format!("{name}.{axis}");
    if valid.first() != Some(&0) || valid.last() != Some(&(n - 1)) {
        let (edge, first_missing) = if valid.first() != Some(&0) {
            ("start", 0)
        } else {
            ("end", valid.last().map_or(0, |l| l + 1))
        };
        return Err(GaitDataError::GapAtEdge {
            path: trial.source.clone(),
            line: trial.line_of_frame(first_missing),
            column: column("x/y"),
            edge,
            gap_samples: if edge == "start" {
                valid.first().copied().unwrap_or(n)
            } else {
                n - first_missing
            },
        });
    }
    for w in valid.windows(2) {
        let gap = w[1] - w[0] - 1;
        if gap > config.max_gap_samples {
            return Err(GaitDataError::GapTooLong {
                path: trial.source.clone(),
                line: trial.line_of_frame(w[0] + 1),
                column: column("x/y"),
                start_time_s: trial.time_s[w[0] + 1],
                gap_samples: gap,
                max_samples: config.max_gap_samples,
            });
        }
    }
    let tv: Vec<f64> = valid.iter().map(|&i| trial.time_s[i]).collect();
    let filt = |v: &[f64]| -> Result<[Vec<f64>; 3]> {
        let vv: Vec<f64> = valid.iter().map(|&i| v[i]).collect();
        let f = filtfilt_rt(&tv, &vv, config.cutoff_hz)?;
        Ok([
            interp_linear(&tv, &f.y, &trial.time_s),
            interp_linear(&tv, &f.yd, &trial.time_s),
            interp_linear(&tv, &f.ydd, &trial.time_s),
        ])
    };
    Ok(FilteredMarker { x: filt(&m.x_m)?, y: filt(&m.y_m)? })
}

/// MATLAB `unwrap` (tolerance π): each raw step `d` larger than π in magnitude
/// is replaced by its equivalent in [−π, π] (`mod(d + π, 2π) − π`, with −π
/// mapped to π for positive `d`), and the correction accumulates.
fn unwrap(angles: &mut [f64]) {
    use std::f64::consts::PI;
    let mut offset = 0.0;
    let mut previous_raw = angles.first().copied().unwrap_or(0.0);
    for a in angles.iter_mut().skip(1) {
        let raw = *a;
        let d = raw - previous_raw;
        previous_raw = raw;
        if d.abs() >= PI {
            let mut dps = (d + PI).rem_euclid(2.0 * PI) - PI;
            if dps <= -PI && d > 0.0 {
                dps = PI;
            }
            offset += dps - d;
        }
        *a = raw + offset;
    }
}

fn segment_kinematics(
    p: &FilteredMarker,
    d: &FilteredMarker,
    com_fraction: f64,
) -> SegmentKinematics {
    let n = p.x[0].len();
    let mut s = SegmentKinematics {
        com_x: vec![0.0; n],
        com_y: vec![0.0; n],
        com_xdd: vec![0.0; n],
        com_ydd: vec![0.0; n],
        angle: vec![0.0; n],
        omega: vec![0.0; n],
        alpha: vec![0.0; n],
        length: SegmentLength { mean_m: 0.0, max_deviation_m: 0.0 },
    };
    let mut lengths = vec![0.0; n];
    for (i, length) in lengths.iter_mut().enumerate() {
        let (rx, rxd, rxdd) = (d.x[0][i] - p.x[0][i], d.x[1][i] - p.x[1][i], d.x[2][i] - p.x[2][i]);
        let (ry, ryd, rydd) = (d.y[0][i] - p.y[0][i], d.y[1][i] - p.y[1][i], d.y[2][i] - p.y[2][i]);
        s.com_x[i] = p.x[0][i] + com_fraction * rx;
        s.com_xdd[i] = p.x[2][i] + com_fraction * rxdd;
        s.com_y[i] = p.y[0][i] + com_fraction * ry;
        s.com_ydd[i] = p.y[2][i] + com_fraction * rydd;
        s.angle[i] = ry.atan2(rx);
        let r2 = rx * rx + ry * ry;
        let cross = rx * ryd - ry * rxd;
        s.omega[i] = cross / r2;
        s.alpha[i] = (rx * rydd - ry * rxdd) / r2 - 2.0 * cross * (ry * ryd + rx * rxd) / (r2 * r2);
        *length = r2.sqrt();
    }
    unwrap(&mut s.angle);
    let mean = lengths.iter().sum::<f64>() / n as f64;
    let dev = lengths.iter().fold(0.0f64, |a, l| a.max((l - mean).abs()));
    s.length = SegmentLength { mean_m: mean, max_deviation_m: dev };
    s
}

/// Run the 2-D inverse dynamics of `trial` (markers in m, force plate in N and
/// N m about the lab origin, body mass from the trial).
///
/// # Errors
/// [`GaitDataError::MissingColumn`] (a marker or the force plate is absent),
/// [`GaitDataError::GapAtEdge`] / [`GaitDataError::GapTooLong`] (marker
/// gaps that cannot be bridged), [`GaitDataError::MissingSample`] (NaN in the
/// force plate), [`GaitDataError::InvalidParameter`] (cutoff, gravity, mass),
/// [`GaitDataError::TooFewSamples`] (fewer than 2 frames).
///
/// # Example
/// ```
/// use gait_data::data_dirs::{BUNDLED_CSU_BODY_MASS_KG, bundled_csu_trial};
/// use gait_data::readers::csu::read_csu_trial;
/// use gait_data::inverse_dynamics::{
///     InverseDynamicsConfig, LEG2D_CUTOFF_HZ, inverse_dynamics_2d,
/// };
/// let trial = read_csu_trial(&bundled_csu_trial(), BUNDLED_CSU_BODY_MASS_KG)?;
/// let config = InverseDynamicsConfig::leg2d_csu_right(LEG2D_CUTOFF_HZ);
/// let id = inverse_dynamics_2d(&trial, &config)?;
/// let peak_knee_extensor = id.knee.moment_nm_per_kg.iter().fold(0.0f64, |a, &m| a.min(m));
/// assert!(peak_knee_extensor < -0.5); // knee flexion positive: extensor moments are negative
/// # Ok::<(), gait_data::error::GaitDataError>(())
/// ```
pub fn inverse_dynamics_2d(
    trial: &Trial2d,
    config: &InverseDynamicsConfig,
) -> Result<InverseDynamics> {
    if !(config.gravity_m_per_s2.is_finite() && config.gravity_m_per_s2 >= 0.0) {
        return Err(GaitDataError::InvalidParameter {
            parameter: "gravity_m_per_s2",
            value: config.gravity_m_per_s2,
            reason: "must be finite and non-negative".into(),
        });
    }
    crate::readers::csu::check_mass(trial.body_mass_kg)?;
    let n = trial.len();
    if n < 2 {
        return Err(GaitDataError::TooFewSamples { what: "frames".into(), required: 2, found: n });
    }
    let fp = trial.force_plate()?;
    let mass = trial.body_mass_kg;
    let filter_load = |v: &[f64], what: &str| -> Result<Vec<f64>> {
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(GaitDataError::MissingSample {
                path: trial.source.clone(),
                line: trial.line_of_frame(i),
                column: what.to_owned(),
                time_s: trial.time_s[i],
            });
        }
        let per_kg: Vec<f64> = v.iter().map(|x| x / mass).collect();
        if config.filter_force_plate {
            Ok(filtfilt_rt(&trial.time_s, &per_kg, config.cutoff_hz)?.y)
        } else {
            Ok(per_kg)
        }
    };
    let fpx = filter_load(&fp.fx_n, "force plate Fx")?;
    let fpy = filter_load(&fp.fy_n, "force plate Fy")?;
    let fpm = filter_load(&fp.mz_nm, "force plate Mz")?;

    // Filter every marker that is used once.
    let names = [
        &config.trunk.0,
        &config.trunk.1,
        &config.thigh.proximal_marker,
        &config.thigh.distal_marker,
        &config.thigh.joint_marker,
        &config.shank.proximal_marker,
        &config.shank.distal_marker,
        &config.shank.joint_marker,
        &config.foot.proximal_marker,
        &config.foot.distal_marker,
        &config.foot.joint_marker,
    ];
    let mut filtered: std::collections::BTreeMap<&str, FilteredMarker> = Default::default();
    for name in names {
        if !filtered.contains_key(name.as_str()) {
            filtered.insert(name, filter_marker(trial, name, config)?);
        }
    }
    let fm = |name: &String| &filtered[name.as_str()];
    let trunk = segment_kinematics(fm(&config.trunk.0), fm(&config.trunk.1), 0.0);
    let segs = [&config.thigh, &config.shank, &config.foot];
    let kin: Vec<SegmentKinematics> = segs
        .iter()
        .map(|s| {
            segment_kinematics(
                fm(&s.proximal_marker),
                fm(&s.distal_marker),
                s.parameters.com_fraction,
            )
        })
        .collect();

    let walking_sign = walking_direction_sign(
        trial,
        &config.foot,
        fm(&config.foot.proximal_marker),
        fm(&config.foot.distal_marker),
    )?;

    // Newton–Euler from the foot up. `prox` holds the proximal load of the
    // segment below (F_Px, F_Py, M_P).
    let g = config.gravity_m_per_s2;
    let mut joints: [JointResult; 3] = Default::default();
    let mut prox: Option<(Vec<f64>, Vec<f64>, Vec<f64>)> = None;
    for i in (0..3).rev() {
        let seg = segs[i];
        let k = &kin[i];
        let m = seg.parameters.mass_fraction;
        let inertia = m * (seg.parameters.gyration_fraction * k.length.mean_m).powi(2);
        let joint = fm(&seg.joint_marker);
        let distal_joint = if i < 2 { Some(fm(&segs[i + 1].joint_marker)) } else { None };
        let (mut fx, mut fy, mut mp) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for f in 0..n {
            let (px, py) = (joint.x[0][f] - k.com_x[f], joint.y[0][f] - k.com_y[f]);
            let (dx, dy, fdx, fdy, md) = match (&distal_joint, &prox) {
                (Some(dj), Some((pfx, pfy, pm))) => {
                    (dj.x[0][f] - k.com_x[f], dj.y[0][f] - k.com_y[f], -pfx[f], -pfy[f], -pm[f])
                }
                // The foot: the force plate load acts about the lab origin.
                _ => (-k.com_x[f], -k.com_y[f], fpx[f], fpy[f], fpm[f]),
            };
            fx[f] = m * k.com_xdd[f] - fdx;
            fy[f] = m * k.com_ydd[f] - fdy + m * g;
            mp[f] = inertia * k.alpha[f] - md - (dx * fdy - dy * fdx) - (px * fy[f] - py * fx[f]);
        }
        // Joint angle sign: +1 for the hip (thigh vs trunk), −1 for knee and
        // ankle, times the walking direction so that a walker toward −x has
        // the same conventions as one toward +x.
        let (sign, upper) =
            if i == 0 { (walking_sign, &trunk) } else { (-walking_sign, &kin[i - 1]) };
        let j = &mut joints[i];
        j.angle_rad = (0..n).map(|f| sign * (k.angle[f] - upper.angle[f])).collect();
        j.velocity_rad_per_s = (0..n).map(|f| sign * (k.omega[f] - upper.omega[f])).collect();
        j.moment_nm_per_kg = mp.iter().map(|v| sign * v).collect();
        j.power_w_per_kg =
            (0..n).map(|f| j.moment_nm_per_kg[f] * j.velocity_rad_per_s[f]).collect();
        j.force_x_n_per_kg = fx.clone();
        j.force_y_n_per_kg = fy.clone();
        prox = Some((fx, fy, mp));
    }
    let [hip, knee, ankle] = joints;
    Ok(InverseDynamics {
        time_s: trial.time_s.clone(),
        hip,
        knee,
        ankle,
        segment_lengths: [trunk.length, kin[0].length, kin[1].length, kin[2].length],
    })
}

/// `+1` for a subject walking toward the lab's +x, `-1` toward −x: the sign of
/// the foot axis' (heel → toe marker) mean x component over the trial. The
/// sagittal angles and moments are measured counter-clockwise in the lab's
/// x-y plane, so a walk toward −x mirrors them; multiplying by this sign keeps
/// hip and knee flexion and ankle plantarflexion positive either way (the
/// joint power, a product of two mirrored values, does not change).
///
/// A foot axis whose mean x component is under 2 cm cannot tell the direction
/// (a foot is 15-20 cm long and mostly level over a stride): an error naming
/// the foot's markers, not a guess.
fn walking_direction_sign(
    trial: &Trial2d,
    foot: &SegmentDefinition,
    heel: &FilteredMarker,
    toe: &FilteredMarker,
) -> Result<f64> {
    const MIN_MEAN_FOOT_X_M: f64 = 0.02;
    let n = heel.x[0].len();
    let mean_foot_x_m = (0..n).map(|f| toe.x[0][f] - heel.x[0][f]).sum::<f64>() / n as f64;
    if mean_foot_x_m.abs() >= MIN_MEAN_FOOT_X_M {
        Ok(mean_foot_x_m.signum())
    } else {
        Err(GaitDataError::Implausible {
            path: trial.source.clone(),
            line: 0,
            column: format!("{} - {} (x)", foot.distal_marker, foot.proximal_marker),
            value: mean_foot_x_m,
            detail: format!(
                "mean foot axis x component {mean_foot_x_m:.4} m: under {MIN_MEAN_FOOT_X_M} m in \
                 magnitude, so the walking direction along x cannot be told (is the lab's \
                 walking axis y, or are the foot markers swapped?)"
            ),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unwrap_removes_2pi_jumps() {
        let mut a = [3.0, -3.0, -2.9, 3.1];
        unwrap(&mut a);
        let two_pi = 2.0 * std::f64::consts::PI;
        assert!((a[1] - (-3.0 + two_pi)).abs() < 1e-12);
        assert!((a[2] - (-2.9 + two_pi)).abs() < 1e-12);
        assert!((a[3] - 3.1).abs() < 1e-12);
    }

    #[test]
    fn interp_linear_hits_nodes_and_midpoints() {
        let tv = [0.0, 1.0, 3.0];
        let v = [0.0, 2.0, 6.0];
        let out = interp_linear(&tv, &v, &[0.0, 0.5, 1.0, 2.0, 3.0]);
        for (o, e) in out.iter().zip([0.0, 1.0, 2.0, 4.0, 6.0]) {
            assert!((o - e).abs() < 1e-12);
        }
    }
}
