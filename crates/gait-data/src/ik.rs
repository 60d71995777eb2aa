//! 2-D inverse kinematics by optimization (thesis §2.2.2, eqs. (2.7)-(2.18)).
//!
//! # Model
//! Five coordinates `q = [hip_x, hip_z, hip_rot, knee_rot, foot_rot]`
//! (m, m, rad, rad, rad) in the lab's sagittal frame (x along the walkway,
//! z up). With `T(Tx, Tz, θ)` the planar homogeneous transform (2.7):
//!
//! ```text
//! T_thigh = T(hip_x, hip_z, hip_rot)              (2.8)
//! T_shank = T_thigh T(l2, 0, knee_rot)             (2.9), (2.10)
//! T_foot  = T_shank T(l3, 0, foot_rot)             (2.11), (2.12)
//! hip   = T_thigh [0 0 1]'                         (2.13)
//! knee  = T_thigh [l2 0 1]'                        (2.14)
//! ankle = T_shank [l3 0 1]'                        (2.15)
//! heel  = T_foot  [-sqrt(aH^2 - ah^2)  ∓ah  1]'    (2.16)
//! toe   = T_foot  [ sqrt(aT^2 - ah^2)  ∓ah  1]'    (2.17)
//! ```
//!
//! The model markers are GTRO, LEK, LM, HEE and MT5. The sign in front of
//! `ah` is the walking direction ([`WalkingDirection`]): `-ah` for a subject
//! walking toward +x (the thesis' Subject AB01), `+ah` toward -x (the
//! "reversed foot" of the thesis' other subjects).
//!
//! # Cost and solvers
//! `cost_IK = Σ_i |marker_i - f_i(q)|²` (2.18), in m², over the five markers.
//! Two solvers ([`IkMethod`]):
//! - [`IkMethod::NelderMead`]: the thesis' method, `fminsearch`
//!   (`evo_opt::nelder_mead`).
//! - [`IkMethod::LevenbergMarquardt`]: damped Gauss-Newton on the 10
//!   residuals with the analytic 10×5 Jacobian ([`MarkerModel::jacobian`]).
//!   Both minimize the same cost; LM needs a handful of iterations per frame.
//!
//! Frames are solved in order with a warm start from the previous frame's
//! solution (thesis: "the solution of the previous time step was used as the
//! initial guess"). The first frame starts from [`InitialGuess`]: the
//! thesis' "approximately standing" `q = [0 1 -π/2 0 π/2]` or a guess built
//! from the markers' segment directions.
//!
//! # References
//! - Thesis §2.2.2 eqs. (2.7)-(2.18).
//! - K. Madsen, H. B. Nielsen, O. Tingleff, *Methods for non-linear least
//!   squares problems*, 2nd ed., DTU 2004, §3.2 (the Levenberg-Marquardt
//!   damping update used here).

use std::f64::consts::FRAC_PI_2;

use evo_opt::nelder_mead::{self, NelderMeadOptions};
use nalgebra::{SMatrix, SVector};
use serde::Serialize;

use crate::error::GaitDataError;
use crate::subject::{LegMarkerFrame, LegMarkers, MARKER_NAMES, Point2, SubjectDimensions};

/// The five IK coordinates `[hip_x (m), hip_z (m), hip_rot, knee_rot,
/// foot_rot (rad)]` of thesis (2.8)-(2.11).
pub type IkCoordinates = [f64; 5];

/// The ten marker residuals `[hip x, hip z, knee x, knee z, …, toe z]` (m).
pub type Residuals = SVector<f64, 10>;

/// The Jacobian of the ten model-marker coordinates with respect to `q`.
pub type MarkerJacobian = SMatrix<f64, 10, 5>;

/// Direction of walking along the lab's x axis, which fixes the sign of
/// `ah` in (2.16)-(2.17).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum WalkingDirection {
    /// Toward +x (the thesis' Subject AB01): the foot markers sit at `-ah`.
    PositiveX,
    /// Toward -x: the foot markers sit at `+ah` ("reverses the vertical
    /// orientation of the foot").
    NegativeX,
}

impl WalkingDirection {
    /// The sign in front of `ah` in (2.16)-(2.17): -1 toward +x, +1 toward -x.
    pub fn ah_sign(self) -> f64 {
        match self {
            Self::PositiveX => -1.0,
            Self::NegativeX => 1.0,
        }
    }

    /// Detects the direction from the markers: the toe (MT5) is ahead of the
    /// heel in the direction of walking, so the sign of the median of
    /// `MT5x - HEEx` over the frames is the direction.
    pub fn detect(markers: &LegMarkers) -> Self {
        let mut d: Vec<f64> = markers.frames.iter().map(|m| m.mt5[0] - m.hee[0]).collect();
        d.sort_by(f64::total_cmp);
        if d.get(d.len() / 2).copied().unwrap_or(1.0) >= 0.0 {
            Self::PositiveX
        } else {
            Self::NegativeX
        }
    }
}

/// The forward-kinematics marker model of thesis (2.7)-(2.17).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MarkerModel {
    /// Thigh length `l2` (m).
    pub thigh_length_m: f64,
    /// Shank length `l3` (m).
    pub shank_length_m: f64,
    /// Heel marker in the foot frame, `[-sqrt(aH² - ah²), ∓ah]` (m).
    pub heel_in_foot_m: Point2,
    /// Toe marker in the foot frame, `[sqrt(aT² - ah²), ∓ah]` (m).
    pub toe_in_foot_m: Point2,
    /// The walking direction that chose the sign of `ah`.
    pub direction: WalkingDirection,
}

impl MarkerModel {
    /// The model of a subject walking in `direction`.
    ///
    /// # Errors
    /// [`GaitDataError::InvalidParameter`] when the dimensions are not a valid
    /// leg ([`SubjectDimensions::validate`]).
    pub fn new(
        dims: &SubjectDimensions,
        direction: WalkingDirection,
    ) -> Result<Self, GaitDataError> {
        dims.validate()?;
        let ah = dims.ankle_height_m;
        let s = direction.ah_sign();
        Ok(Self {
            thigh_length_m: dims.thigh_length_m,
            shank_length_m: dims.shank_length_m,
            heel_in_foot_m: [-(dims.ankle_to_heel_m.powi(2) - ah * ah).sqrt(), s * ah],
            toe_in_foot_m: [(dims.ankle_to_toe_m.powi(2) - ah * ah).sqrt(), s * ah],
            direction,
        })
    }

    /// Model marker positions `[hip, knee, ankle, heel, toe]` (m), thesis
    /// (2.13)-(2.17).
    pub fn forward_kinematics(&self, q: &IkCoordinates) -> [Point2; 5] {
        let hip = [q[0], q[1]];
        let (s2, c2) = q[2].sin_cos();
        let knee = [hip[0] + self.thigh_length_m * c2, hip[1] + self.thigh_length_m * s2];
        let (s3, c3) = (q[2] + q[3]).sin_cos();
        let ankle = [knee[0] + self.shank_length_m * c3, knee[1] + self.shank_length_m * s3];
        let (s4, c4) = (q[2] + q[3] + q[4]).sin_cos();
        let in_world =
            |p: Point2| [ankle[0] + c4 * p[0] - s4 * p[1], ankle[1] + s4 * p[0] + c4 * p[1]];
        [hip, knee, ankle, in_world(self.heel_in_foot_m), in_world(self.toe_in_foot_m)]
    }

    /// The literal homogeneous-transform product (2.7)-(2.17), for checking
    /// [`MarkerModel::forward_kinematics`].
    pub fn forward_kinematics_by_transforms(&self, q: &IkCoordinates) -> [Point2; 5] {
        type M3 = SMatrix<f64, 3, 3>;
        let t = |tx: f64, ty: f64, th: f64| {
            let (s, c) = th.sin_cos();
            M3::new(c, -s, tx, s, c, ty, 0.0, 0.0, 1.0) // (2.7)
        };
        let t_thigh = t(q[0], q[1], q[2]); // (2.8)
        let t_shank = t_thigh * t(self.thigh_length_m, 0.0, q[3]); // (2.9), (2.10)
        let t_foot = t_shank * t(self.shank_length_m, 0.0, q[4]); // (2.11), (2.12)
        let apply = |m: &M3, p: Point2| {
            let v = m * nalgebra::Vector3::new(p[0], p[1], 1.0);
            [v[0], v[1]]
        };
        [
            apply(&t_thigh, [0.0, 0.0]),                 // (2.13)
            apply(&t_thigh, [self.thigh_length_m, 0.0]), // (2.14)
            apply(&t_shank, [self.shank_length_m, 0.0]), // (2.15)
            apply(&t_foot, self.heel_in_foot_m),         // (2.16)
            apply(&t_foot, self.toe_in_foot_m),          // (2.17)
        ]
    }

    /// Residuals `f_i(q) - marker_i` stacked as `[x0, z0, x1, z1, …]` (m).
    pub fn residuals(&self, q: &IkCoordinates, markers: &LegMarkerFrame) -> Residuals {
        let f = self.forward_kinematics(q);
        let m = markers.as_array();
        Residuals::from_fn(|r, _| f[r / 2][r % 2] - m[r / 2][r % 2])
    }

    /// The IK cost (2.18): `Σ_i |marker_i - f_i(q)|²` (m²).
    pub fn cost(&self, q: &IkCoordinates, markers: &LegMarkerFrame) -> f64 {
        self.residuals(q, markers).norm_squared()
    }

    /// Analytic Jacobian `d f / d q` (10×5): columns 0 and 1 translate every
    /// marker; the rotation of joint `j` moves each distal point `p` by
    /// `(-(p_z - o_z), p_x - o_x)` per radian, with `o` the joint's position
    /// (hip for `hip_rot`, knee for `knee_rot`, ankle for `foot_rot`).
    pub fn jacobian(&self, q: &IkCoordinates) -> MarkerJacobian {
        let p = self.forward_kinematics(q);
        let mut j = MarkerJacobian::zeros();
        for (i, point) in p.iter().enumerate() {
            j[(2 * i, 0)] = 1.0;
            j[(2 * i + 1, 1)] = 1.0;
            // Joint k (column 2 + k) has its origin at point k (hip, knee, ankle)
            // and moves every point distal to it (indices > k).
            for k in 0..3 {
                if i > k {
                    let o = p[k];
                    j[(2 * i, 2 + k)] = -(point[1] - o[1]);
                    j[(2 * i + 1, 2 + k)] = point[0] - o[0];
                }
            }
        }
        j
    }

    /// The thesis' first-frame guess `q = [0 1 -π/2 0 π/2]` ("approximately
    /// standing"), with the foot turned around (`foot_rot = -π/2`) for a
    /// subject walking toward -x so that the sole is down in either case.
    pub fn thesis_standing_guess(&self) -> IkCoordinates {
        let foot = match self.direction {
            WalkingDirection::PositiveX => FRAC_PI_2,
            WalkingDirection::NegativeX => -FRAC_PI_2,
        };
        [0.0, 1.0, -FRAC_PI_2, 0.0, foot]
    }

    /// A guess from the markers of one frame: the hip at GTRO, the thigh and
    /// shank along GTRO→LEK and LEK→LM, the foot along HEE→MT5 (corrected
    /// for the angle of the heel–toe line in the foot frame).
    pub fn geometric_guess(&self, m: &LegMarkerFrame) -> IkCoordinates {
        let angle = |a: Point2, b: Point2| (b[1] - a[1]).atan2(b[0] - a[0]);
        let thigh = angle(m.gtro, m.lek);
        let shank = angle(m.lek, m.lm);
        let foot_line = angle(m.hee, m.mt5);
        let model_line = angle(self.heel_in_foot_m, self.toe_in_foot_m);
        let foot = foot_line - model_line;
        let wrap = |a: f64| {
            (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
        };
        [m.gtro[0], m.gtro[1], thigh, wrap(shank - thigh), wrap(foot - shank)]
    }
}

/// Options of the Levenberg-Marquardt solver.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LevenbergMarquardtOptions {
    /// Iteration limit.
    pub max_iterations: usize,
    /// Stop when the largest step component is below this (m or rad).
    pub step_tolerance: f64,
    /// Stop when the largest gradient component `|J' r|` is below this (m²).
    pub gradient_tolerance: f64,
    /// Initial damping `λ` relative to `diag(J'J)`.
    pub initial_damping: f64,
}

impl LevenbergMarquardtOptions {
    /// Tight defaults for marker IK: 100 iterations, steps below 1e-10
    /// (relative to `1 + max|q|`, so about 1e-10 m or rad), gradient below
    /// 1e-15 m², initial damping 1e-3. With skin-marker residuals of a few
    /// millimetres Gauss-Newton converges linearly (about a factor 50 per
    /// iteration), so a warm-started frame takes 5 to 8 iterations.
    pub fn precise() -> Self {
        Self {
            max_iterations: 100,
            step_tolerance: 1e-10,
            gradient_tolerance: 1e-15,
            initial_damping: 1e-3,
        }
    }
}

/// How the Nelder-Mead simplex is placed around the starting point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum SimplexPlacement {
    /// `fminsearch` on the raw coordinates, as the thesis ran it: each
    /// nonzero coordinate of the start is moved by 5 % of its value. A
    /// coordinate that is nearly zero at the start (a knee angle of 1e-9 rad
    /// after a warm start) then gets a vanishing edge and cannot move: the
    /// simplex is degenerate and "converges" away from the minimum.
    Relative,
    /// `fminsearch` on the shifted coordinates `u = q - q0 + 1`: every edge of
    /// the initial simplex is 0.05 (m or rad), whatever `q0` is. `TolX` is then
    /// in the units of `q`.
    Absolute,
}

/// Which optimizer solves (2.18) frame by frame.
#[derive(Debug, Clone, PartialEq)]
pub enum IkMethod {
    /// The thesis' `fminsearch` Nelder-Mead with these options.
    NelderMead {
        /// `fminsearch` options.
        options: NelderMeadOptions,
        /// Initial simplex placement.
        simplex: SimplexPlacement,
    },
    /// Levenberg-Marquardt with the analytic Jacobian.
    LevenbergMarquardt(LevenbergMarquardtOptions),
}

impl IkMethod {
    /// Nelder-Mead as the thesis ran it: `fminsearch` defaults (`TolX =
    /// TolFun = 1e-4`, 1000 evaluations for 5 unknowns).
    pub fn thesis_nelder_mead() -> Self {
        Self::NelderMead {
            options: NelderMeadOptions::fminsearch_defaults(),
            simplex: SimplexPlacement::Relative,
        }
    }

    /// Nelder-Mead with tolerances tight enough to reach the least-squares
    /// minimum to ~1e-9 (TolX 1e-10, TolFun 1e-16 m², 20 000 evaluations),
    /// with the [`SimplexPlacement::Absolute`] simplex.
    pub fn precise_nelder_mead() -> Self {
        Self::NelderMead {
            options: NelderMeadOptions {
                tol_x: 1e-10,
                tol_fun: 1e-16,
                max_iterations: Some(20_000),
                max_evaluations: Some(20_000),
            },
            simplex: SimplexPlacement::Absolute,
        }
    }

    /// Levenberg-Marquardt with [`LevenbergMarquardtOptions::precise`].
    pub fn levenberg_marquardt() -> Self {
        Self::LevenbergMarquardt(LevenbergMarquardtOptions::precise())
    }
}

/// First-frame starting point of [`solve_trial`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InitialGuess {
    /// [`MarkerModel::thesis_standing_guess`].
    ThesisStanding,
    /// [`MarkerModel::geometric_guess`] of the first frame.
    FromMarkers,
    /// A given `q`.
    Given(IkCoordinates),
}

/// The IK solution of one frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FrameSolution {
    /// The coordinates found.
    pub q: IkCoordinates,
    /// Cost (2.18) at `q` (m²).
    pub cost_m2: f64,
    /// Distance between each model marker and its measured marker (m), in
    /// the order hip, knee, ankle, heel, toe.
    pub marker_residuals_m: [f64; 5],
    /// Cost evaluations (Nelder-Mead) or residual evaluations (LM).
    pub evaluations: usize,
    /// Iterations of the solver.
    pub iterations: usize,
    /// Whether the solver's stopping test was met (rather than a limit).
    pub converged: bool,
}

/// Solves (2.18) for one frame from `q0`.
///
/// # Errors
/// [`GaitDataError::NonFiniteValue`] when a marker or `q0` is not finite and
/// [`GaitDataError::InvalidParameter`] for invalid Nelder-Mead options.
pub fn solve_frame(
    model: &MarkerModel,
    markers: &LegMarkerFrame,
    q0: &IkCoordinates,
    method: &IkMethod,
) -> Result<FrameSolution, GaitDataError> {
    for (i, p) in markers.as_array().iter().enumerate() {
        if let Some(c) = p.iter().position(|v| !v.is_finite()) {
            return Err(GaitDataError::NonFiniteValue {
                what: format!("marker {} ({})", MARKER_NAMES[i], ["x", "z"][c]),
                index: 0,
                value: p[c],
            });
        }
    }
    if let Some(index) = q0.iter().position(|v| !v.is_finite()) {
        return Err(GaitDataError::NonFiniteValue { what: "q0".into(), index, value: q0[index] });
    }
    let (q, evaluations, iterations, converged) = match method {
        IkMethod::NelderMead { options, simplex } => {
            // Absolute placement: optimize u = q - q0 + 1 (see SimplexPlacement).
            let offset: [f64; 5] = match simplex {
                SimplexPlacement::Relative => [0.0; 5],
                SimplexPlacement::Absolute => std::array::from_fn(|k| q0[k] - 1.0),
            };
            let start: [f64; 5] = std::array::from_fn(|k| q0[k] - offset[k]);
            let cost = |x: &[f64]| {
                let q: IkCoordinates = std::array::from_fn(|k| x[k] + offset[k]);
                model.cost(&q, markers)
            };
            let r = nelder_mead::minimize(cost, &start, options).map_err(|e| {
                GaitDataError::InvalidParameter {
                    parameter: "nelder_mead_options",
                    value: f64::NAN,
                    reason: e.to_string(),
                }
            })?;
            let q: IkCoordinates = std::array::from_fn(|k| r.x[k] + offset[k]);
            (q, r.evaluations, r.iterations, r.converged)
        }
        IkMethod::LevenbergMarquardt(options) => levenberg_marquardt(model, markers, q0, options),
    };
    let r = model.residuals(&q, markers);
    let marker_residuals_m = std::array::from_fn(|i| r[2 * i].hypot(r[2 * i + 1]));
    Ok(FrameSolution {
        q,
        cost_m2: r.norm_squared(),
        marker_residuals_m,
        evaluations,
        iterations,
        converged,
    })
}

/// Levenberg-Marquardt on the 10 residuals (Madsen et al. §3.2 damping,
/// Marquardt's scaling by `diag(J'J)`). Returns `(q, evaluations,
/// iterations, converged)`.
fn levenberg_marquardt(
    model: &MarkerModel,
    markers: &LegMarkerFrame,
    q0: &IkCoordinates,
    options: &LevenbergMarquardtOptions,
) -> (IkCoordinates, usize, usize, bool) {
    let mut q = SVector::<f64, 5>::from_column_slice(q0);
    let as_array = |v: &SVector<f64, 5>| [v[0], v[1], v[2], v[3], v[4]];
    let mut r = model.residuals(q0, markers);
    let mut cost = r.norm_squared();
    let mut evaluations = 1;
    let mut lambda = options.initial_damping;
    let mut nu = 2.0;
    for iteration in 1..=options.max_iterations {
        let j = model.jacobian(&as_array(&q));
        let g = j.transpose() * r;
        if g.amax() <= options.gradient_tolerance {
            return (as_array(&q), evaluations, iteration - 1, true);
        }
        let a = j.transpose() * j;
        let mut damped = a;
        for k in 0..5 {
            damped[(k, k)] += lambda * a[(k, k)].max(1e-12);
        }
        let Some(chol) = damped.cholesky() else {
            lambda *= nu;
            nu *= 2.0;
            continue;
        };
        let step = -chol.solve(&g);
        let q_new = q + step;
        let r_new = model.residuals(&as_array(&q_new), markers);
        evaluations += 1;
        let cost_new = r_new.norm_squared();
        // Gain ratio: actual over predicted reduction of the cost.
        let predicted = -(step.dot(&g) * 2.0 + (j * step).norm_squared());
        let rho = if predicted > 0.0 { (cost - cost_new) / predicted } else { -1.0 };
        if cost_new <= cost && rho > 0.0 {
            q = q_new;
            r = r_new;
            cost = cost_new;
            lambda *= (1.0_f64 / 3.0).max(1.0 - (2.0 * rho - 1.0).powi(3));
            nu = 2.0;
            if step.amax() <= options.step_tolerance * (1.0 + q.amax()) {
                return (as_array(&q), evaluations, iteration, true);
            }
        } else {
            if step.amax() <= options.step_tolerance * (1.0 + q.amax()) {
                // No better point exists at machine precision: a minimum.
                return (as_array(&q), evaluations, iteration, true);
            }
            lambda *= nu;
            nu *= 2.0;
        }
    }
    (as_array(&q), evaluations, options.max_iterations, false)
}

/// The IK solution of a whole recording.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IkSolution {
    /// Time of each frame (s).
    pub time_s: Vec<f64>,
    /// One solution per frame.
    pub frames: Vec<FrameSolution>,
    /// RMS over frames of each marker's residual distance (m), hip, knee,
    /// ankle, heel, toe.
    pub rms_per_marker_m: [f64; 5],
    /// RMS residual distance over all markers and frames (m).
    pub rms_m: f64,
    /// Frames whose solver stopped at a limit instead of converging.
    pub unconverged_frames: usize,
}

impl IkSolution {
    /// The coordinates of every frame.
    pub fn coordinates(&self) -> Vec<IkCoordinates> {
        self.frames.iter().map(|f| f.q).collect()
    }
}

/// Solves every frame in order, warm-starting each from the previous
/// solution (thesis §2.2.2).
///
/// # Errors
/// [`GaitDataError::TooFewSamples`] for an empty recording, and those of
/// [`solve_frame`].
pub fn solve_trial(
    model: &MarkerModel,
    markers: &LegMarkers,
    method: &IkMethod,
    initial: InitialGuess,
) -> Result<IkSolution, GaitDataError> {
    let Some(first) = markers.frames.first() else {
        return Err(GaitDataError::TooFewSamples {
            what: "IK marker frames".into(),
            required: 1,
            found: 0,
        });
    };
    let mut q = match initial {
        InitialGuess::ThesisStanding => model.thesis_standing_guess(),
        InitialGuess::FromMarkers => model.geometric_guess(first),
        InitialGuess::Given(q) => q,
    };
    let mut frames = Vec::with_capacity(markers.len());
    for m in &markers.frames {
        let s = solve_frame(model, m, &q, method)?;
        q = s.q;
        frames.push(s);
    }
    let n = frames.len() as f64;
    let rms_per_marker_m: [f64; 5] = std::array::from_fn(|i| {
        (frames.iter().map(|f| f.marker_residuals_m[i].powi(2)).sum::<f64>() / n).sqrt()
    });
    let rms_m = (rms_per_marker_m.iter().map(|r| r * r).sum::<f64>() / 5.0).sqrt();
    let unconverged_frames = frames.iter().filter(|f| !f.converged).count();
    Ok(IkSolution {
        time_s: markers.time_s.clone(),
        frames,
        rms_per_marker_m,
        rms_m,
        unconverged_frames,
    })
}
