//! Fitting the contact model to a measured vertical GRF (thesis §4.2.2).
//!
//! Plain slices in: sample times, heel and toe heights and horizontal
//! velocities, and the measured vertical GRF of the same foot, over one stride
//! (the thesis: toe-off to toe-off) plus optional lead-in samples that only
//! warm up the derivative filter. [`PreparedStride`] validates them once and
//! precomputes the filtered penetration rates: since `delta = threshold - z`
//! (4.4), `delta' = -z'` does not depend on any decision variable, so the
//! filter (4.7) runs once per stride and one cost evaluation is a single
//! allocation-free pass over the samples.
//!
//! The cost is thesis eq. (4.10), the RMS of the total vertical force error
//! over the stride; the decision variables and their ranges are Table VIII
//! ([`ParameterRanges`]). [`ModelVariant::Initial`] fits the §4.1.2 starting
//! point (threshold and stiffnesses, no damping) for comparison.

use std::ops::Range;

use crate::error::ContactError;
use crate::filter::DerivativeFilter;
use crate::model::{
    BeltFriction, ContactPoint, FootForces, NovelModel, NovelParams, PointKinematics,
    vertical_force_raw,
};

/// One stride of point kinematics and measured vertical GRF (plain slices).
#[derive(Debug, Clone)]
pub struct StrideInput<'a> {
    /// Sample times (s), strictly increasing.
    pub time_s: &'a [f64],
    /// Heel point height (m, z up, same frame as the threshold).
    pub heel_height_m: &'a [f64],
    /// Toe point height (m, z up).
    pub toe_height_m: &'a [f64],
    /// Heel horizontal velocity (m/s), in the frame of the belt velocity.
    pub heel_horizontal_velocity_m_per_s: &'a [f64],
    /// Toe horizontal velocity (m/s).
    pub toe_horizontal_velocity_m_per_s: &'a [f64],
    /// Measured vertical GRF of the same foot (N, up positive).
    pub measured_vertical_grf_n: &'a [f64],
    /// Samples over which the cost is evaluated (the stride); samples before
    /// it only warm up the derivative filter.
    pub cost_window: Range<usize>,
}

/// A validated stride with the filtered penetration rates precomputed.
#[derive(Debug, Clone)]
pub struct PreparedStride {
    time_s: Vec<f64>,
    heel_height_m: Vec<f64>,
    toe_height_m: Vec<f64>,
    heel_vx: Vec<f64>,
    toe_vx: Vec<f64>,
    heel_rate: Vec<f64>,
    toe_rate: Vec<f64>,
    measured_n: Vec<f64>,
    window: Range<usize>,
}

/// Model outputs over a stride (one entry per sample of the whole input).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StrideForces {
    /// Sample times (s).
    pub time_s: Vec<f64>,
    /// Forces at heel and toe per sample.
    pub forces: Vec<FootForces>,
    /// Filtered heel penetration rate (m/s), eq. (4.7).
    pub heel_filtered_rate_m_per_s: Vec<f64>,
    /// Filtered toe penetration rate (m/s).
    pub toe_filtered_rate_m_per_s: Vec<f64>,
}

impl PreparedStride {
    /// Validates the input (equal lengths, finite samples, increasing time, a
    /// window of at least 3 samples inside the data) and runs the derivative
    /// filter on `delta = -z` with the exact first-order-hold step.
    pub fn new(input: &StrideInput<'_>, filter: DerivativeFilter) -> Result<Self, ContactError> {
        let n = input.time_s.len();
        let series: [(&'static str, &[f64]); 6] = [
            ("time_s", input.time_s),
            ("heel_height_m", input.heel_height_m),
            ("toe_height_m", input.toe_height_m),
            ("heel_horizontal_velocity_m_per_s", input.heel_horizontal_velocity_m_per_s),
            ("toe_horizontal_velocity_m_per_s", input.toe_horizontal_velocity_m_per_s),
            ("measured_vertical_grf_n", input.measured_vertical_grf_n),
        ];
        for (name, s) in series {
            if s.len() != n {
                return Err(ContactError::LengthMismatch {
                    series: name,
                    expected: n,
                    found: s.len(),
                });
            }
            if let Some((index, &value)) = s.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(ContactError::NonFiniteSample { series: name, index, value });
            }
        }
        for (index, w) in input.time_s.windows(2).enumerate() {
            if w[1] <= w[0] {
                return Err(ContactError::NonIncreasingTime {
                    index: index + 1,
                    previous: w[0],
                    current: w[1],
                });
            }
        }
        let window = input.cost_window.clone();
        if window.end > n || window.start >= window.end || window.len() < 3 {
            return Err(ContactError::TooFewSamples {
                found: window.end.min(n).saturating_sub(window.start),
                minimum: 3,
            });
        }
        let penetration = |z: &[f64]| z.iter().map(|v| -v).collect::<Vec<f64>>();
        let mut heel_rate = vec![0.0; n];
        let mut toe_rate = vec![0.0; n];
        filter.filter_signal(input.time_s, &penetration(input.heel_height_m), &mut heel_rate);
        filter.filter_signal(input.time_s, &penetration(input.toe_height_m), &mut toe_rate);
        Ok(Self {
            time_s: input.time_s.to_vec(),
            heel_height_m: input.heel_height_m.to_vec(),
            toe_height_m: input.toe_height_m.to_vec(),
            heel_vx: input.heel_horizontal_velocity_m_per_s.to_vec(),
            toe_vx: input.toe_horizontal_velocity_m_per_s.to_vec(),
            heel_rate,
            toe_rate,
            measured_n: input.measured_vertical_grf_n.to_vec(),
            window,
        })
    }

    /// Number of samples in the cost window.
    pub fn window_len(&self) -> usize {
        self.window.len()
    }

    /// The cost window (indices into the input).
    pub fn window(&self) -> Range<usize> {
        self.window.clone()
    }

    /// Sample times of the whole input (s).
    pub fn time_s(&self) -> &[f64] {
        &self.time_s
    }

    /// Measured vertical GRF of the whole input (N).
    pub fn measured_vertical_grf_n(&self) -> &[f64] {
        &self.measured_n
    }

    /// Heel height of the whole input (m).
    pub fn heel_height_m(&self) -> &[f64] {
        &self.heel_height_m
    }

    /// Toe height of the whole input (m).
    pub fn toe_height_m(&self) -> &[f64] {
        &self.toe_height_m
    }

    /// Filtered heel penetration rate `delta'` (m/s), eq. (4.7).
    pub fn heel_filtered_rate_m_per_s(&self) -> &[f64] {
        &self.heel_rate
    }

    /// Thesis eq. (4.10): RMS of the total vertical force error over the cost
    /// window (N). `params` are used as given (no validation: this is the
    /// optimizer's inner loop; [`ContactFitProblem`] only passes parameters
    /// inside Table VIII's box, which are valid). Negative dampings are
    /// treated as 0.
    pub fn cost(&self, params: &NovelParams) -> f64 {
        let sqrt_bh = params.b_heel.max(0.0).sqrt();
        let sqrt_bt = params.b_toe.max(0.0).sqrt();
        let (kh, kt, th) = (params.k_heel_n_per_m, params.k_toe_n_per_m, params.threshold_m);
        let w = self.window.clone();
        let mut sum_sq = 0.0;
        for (((&zh, &rh), (&zt, &rt)), &measured) in self.heel_height_m[w.clone()]
            .iter()
            .zip(&self.heel_rate[w.clone()])
            .zip(self.toe_height_m[w.clone()].iter().zip(&self.toe_rate[w.clone()]))
            .zip(&self.measured_n[w.clone()])
        {
            let model = vertical_force_raw(th, kh, sqrt_bh, zh, rh)
                + vertical_force_raw(th, kt, sqrt_bt, zt, rt);
            let e = measured - model;
            sum_sq += e * e;
        }
        (sum_sq / w.len() as f64).sqrt()
    }

    /// Forces of a validated model at every sample (vertical (4.6) and
    /// horizontal (4.3)), with the precomputed filtered rates.
    pub fn simulate(&self, model: &NovelModel) -> StrideForces {
        let forces = (0..self.time_s.len())
            .map(|i| {
                let heel = PointKinematics {
                    x_m: 0.0,
                    z_m: self.heel_height_m[i],
                    vz_m_per_s: 0.0,
                    vx_m_per_s: self.heel_vx[i],
                };
                let toe = PointKinematics {
                    x_m: 0.0,
                    z_m: self.toe_height_m[i],
                    vz_m_per_s: 0.0,
                    vx_m_per_s: self.toe_vx[i],
                };
                FootForces {
                    heel: model.point_force(ContactPoint::Heel, &heel, self.heel_rate[i]),
                    toe: model.point_force(ContactPoint::Toe, &toe, self.toe_rate[i]),
                }
            })
            .collect();
        StrideForces {
            time_s: self.time_s.clone(),
            forces,
            heel_filtered_rate_m_per_s: self.heel_rate.clone(),
            toe_filtered_rate_m_per_s: self.toe_rate.clone(),
        }
    }
}

/// Closed interval `[lower, upper]` for one decision variable.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Bound {
    /// Lower bound.
    pub lower: f64,
    /// Upper bound.
    pub upper: f64,
}

/// Box of the decision variables (Table VIII).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ParameterRanges {
    /// Threshold (m).
    pub threshold_m: Bound,
    /// Heel stiffness (N/m, <= 0).
    pub k_heel_n_per_m: Bound,
    /// Toe stiffness (N/m, <= 0).
    pub k_toe_n_per_m: Bound,
    /// Heel damping (s^2/m^2, >= 0).
    pub b_heel: Bound,
    /// Toe damping (s^2/m^2, >= 0) — Table VIII's "b_knee".
    pub b_toe: Bound,
}

impl ParameterRanges {
    /// Table VIII: threshold [-0.1, -0.03] m, k_heel and k_toe [-1e6, -1e3]
    /// N/m, b_heel [0, 2000], b_toe [0, 100] s^2/m^2.
    ///
    /// The threshold range refers to the thesis' data frame; for heights in
    /// another frame use [`ParameterRanges::with_threshold`].
    pub fn table_viii() -> Self {
        Self {
            threshold_m: Bound { lower: -0.1, upper: -0.03 },
            k_heel_n_per_m: Bound { lower: -1.0e6, upper: -1.0e3 },
            k_toe_n_per_m: Bound { lower: -1.0e6, upper: -1.0e3 },
            b_heel: Bound { lower: 0.0, upper: 2000.0 },
            b_toe: Bound { lower: 0.0, upper: 100.0 },
        }
    }

    /// The same box with another threshold range (m).
    pub fn with_threshold(self, lower: f64, upper: f64) -> Self {
        Self { threshold_m: Bound { lower, upper }, ..self }
    }

    /// Checks every bound: finite, lower <= upper, stiffness bounds <= 0,
    /// damping bounds >= 0 (so every point of the box is a valid model).
    pub fn validate(&self) -> Result<(), ContactError> {
        let entries = [
            ("threshold_m", self.threshold_m, None),
            ("k_heel_n_per_m", self.k_heel_n_per_m, Some(false)),
            ("k_toe_n_per_m", self.k_toe_n_per_m, Some(false)),
            ("b_heel", self.b_heel, Some(true)),
            ("b_toe", self.b_toe, Some(true)),
        ];
        for (parameter, b, sign) in entries {
            let err = |reason| {
                Err(ContactError::InvalidBound {
                    parameter,
                    lower: b.lower,
                    upper: b.upper,
                    reason,
                })
            };
            if !(b.lower.is_finite() && b.upper.is_finite()) {
                return err("bounds must be finite");
            }
            if b.lower > b.upper {
                return err("lower bound above upper bound");
            }
            match sign {
                Some(false) if b.upper > 0.0 => {
                    return err("stiffness bounds must be <= 0 (Table VIII)");
                }
                Some(true) if b.lower < 0.0 => return err("damping bounds must be >= 0"),
                _ => {}
            }
        }
        Ok(())
    }
}

/// Which model the fit adjusts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum ModelVariant {
    /// §4.1.2's first attempt: threshold and the two stiffnesses, no damping
    /// (the initial spring model of §4.1.1 with a fitted level). 3 variables.
    Initial,
    /// The novel model (4.6): threshold, stiffnesses and dampings. 5 variables.
    Novel,
}

impl ModelVariant {
    /// Number of decision variables.
    pub fn dimension(self) -> usize {
        match self {
            Self::Initial => 3,
            Self::Novel => 5,
        }
    }

    /// Name used in messages and output files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Initial => "initial",
            Self::Novel => "novel",
        }
    }
}

/// The contact-model fit of one stride: decision vector in, cost (4.10) out.
///
/// Decision vector order: `[threshold_m, k_heel, k_toe, b_heel, b_toe]`
/// (the first three for [`ModelVariant::Initial`]).
///
/// # Example
/// A stride whose "measured" force is the model's own at known parameters:
/// the cost (4.10) is zero there and positive elsewhere, so an optimizer of
/// `evo-opt` (the thesis' PSO, Table VII) can recover them.
/// ```
/// use contact::filter::DerivativeFilter;
/// use contact::fit::{ContactFitProblem, ModelVariant, ParameterRanges, PreparedStride, StrideInput};
/// use contact::model::{BeltFriction, NovelModel, NovelParams};
/// use evo_opt::Problem;
/// let n = 101;
/// let time: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
/// let heel: Vec<f64> = time.iter().map(|&t| 0.06 - 0.02 * (std::f64::consts::PI * t).sin()).collect();
/// let toe: Vec<f64> = time.iter().map(|&t| 0.065 - 0.02 * (std::f64::consts::PI * t).sin()).collect();
/// let (belt, zeros) = (vec![-1.0; n], vec![0.0; n]);
/// let truth = NovelParams { threshold_m: 0.055, k_heel_n_per_m: -40_000.0, k_toe_n_per_m: -60_000.0, b_heel: 100.0, b_toe: 0.0 };
/// let filter = DerivativeFilter::thesis();
/// let model = NovelModel::new(truth, BeltFriction::thesis(-1.0)?, filter)?;
/// let probe = StrideInput {
///     time_s: &time, heel_height_m: &heel, toe_height_m: &toe,
///     heel_horizontal_velocity_m_per_s: &belt, toe_horizontal_velocity_m_per_s: &belt,
///     measured_vertical_grf_n: &zeros, cost_window: 0..n,
/// };
/// let measured: Vec<f64> = PreparedStride::new(&probe, filter)?.simulate(&model).forces.iter().map(|f| f.total_vertical_n()).collect();
/// let input = StrideInput { measured_vertical_grf_n: &measured, ..probe };
/// let problem = ContactFitProblem::new(PreparedStride::new(&input, filter)?, ModelVariant::Novel, ParameterRanges::table_viii().with_threshold(0.03, 0.08))?;
/// let at = |x: [f64; 5]| problem.cost(&problem.param(&x)).expect("a cost");
/// assert!(at([0.055, -40_000.0, -60_000.0, 100.0, 0.0]) < 1e-9);
/// assert!(at([0.050, -40_000.0, -60_000.0, 100.0, 0.0]) > 10.0);
/// # Ok::<(), contact::ContactError>(())
/// ```
#[derive(Debug, Clone)]
pub struct ContactFitProblem {
    stride: PreparedStride,
    variant: ModelVariant,
    ranges: ParameterRanges,
    space: evo_opt::SearchSpace,
}

impl ContactFitProblem {
    /// A fit of `variant` over `stride` within `ranges` (validated).
    pub fn new(
        stride: PreparedStride,
        variant: ModelVariant,
        ranges: ParameterRanges,
    ) -> Result<Self, ContactError> {
        ranges.validate()?;
        let names = ["threshold_m", "k_heel_n_per_m", "k_toe_n_per_m", "b_heel", "b_toe"];
        let all = [
            ranges.threshold_m,
            ranges.k_heel_n_per_m,
            ranges.k_toe_n_per_m,
            ranges.b_heel,
            ranges.b_toe,
        ];
        let variables = names
            .iter()
            .zip(all)
            .take(variant.dimension())
            .map(|(name, b)| evo_opt::Variable::continuous(*name, b.lower, b.upper))
            .collect();
        let space = evo_opt::SearchSpace::new(variables)?;
        Ok(Self { stride, variant, ranges, space })
    }

    /// The prepared stride.
    pub fn stride(&self) -> &PreparedStride {
        &self.stride
    }

    /// The model variant.
    pub fn variant(&self) -> ModelVariant {
        self.variant
    }

    /// Lower and upper bounds of the decision vector, in order.
    pub fn bounds(&self) -> Vec<Bound> {
        let s = &self.ranges;
        let all = [s.threshold_m, s.k_heel_n_per_m, s.k_toe_n_per_m, s.b_heel, s.b_toe];
        all[..self.variant.dimension()].to_vec()
    }

    /// Names of the decision variables, in order.
    pub fn variable_names(&self) -> &'static [&'static str] {
        let all: &'static [&'static str] =
            &["threshold_m", "k_heel_n_per_m", "k_toe_n_per_m", "b_heel", "b_toe"];
        &all[..self.variant.dimension()]
    }

    /// Decision vector to model parameters (dampings 0 for the initial variant).
    pub fn decode(&self, x: &[f64]) -> Result<NovelParams, ContactError> {
        let expected = self.variant.dimension();
        if x.len() != expected {
            return Err(ContactError::DecisionVectorLength {
                variant: self.variant.name(),
                expected,
                found: x.len(),
            });
        }
        let damping = |i: usize| if expected > i { x[i] } else { 0.0 };
        Ok(NovelParams {
            threshold_m: x[0],
            k_heel_n_per_m: x[1],
            k_toe_n_per_m: x[2],
            b_heel: damping(3),
            b_toe: damping(4),
        })
    }

    /// Cost (4.10) of a decision vector (N). A vector outside the box or
    /// giving an invalid model costs `+inf`.
    pub fn cost_of(&self, x: &[f64]) -> Result<f64, ContactError> {
        let p = self.decode(x)?;
        let inside = x.iter().zip(self.bounds()).all(|(v, b)| *v >= b.lower && *v <= b.upper);
        if !inside {
            return Ok(f64::INFINITY);
        }
        Ok(self.stride.cost(&p))
    }

    /// The validated model of a decision vector, with the given friction.
    pub fn model(
        &self,
        x: &[f64],
        friction: BeltFriction,
        filter: DerivativeFilter,
    ) -> Result<NovelModel, ContactError> {
        NovelModel::new(self.decode(x)?, friction, filter)
    }
}

/// Result of [`ContactFitProblem::polish`].
#[derive(Debug, Clone, PartialEq)]
pub struct PolishedFit {
    /// Decision vector after the local search.
    pub values: Vec<f64>,
    /// Its cost (4.10) (N); never above the starting cost.
    pub cost_n: f64,
    /// Cost evaluations used.
    pub evaluations: usize,
}

impl ContactFitProblem {
    /// Nelder-Mead iteration limit of each polish round.
    pub const POLISH_ROUND_ITERATIONS: usize = 2000;
    /// Nelder-Mead evaluation limit of each polish round.
    pub const POLISH_ROUND_EVALUATIONS: usize = 4000;

    /// Local refinement of a decision vector (not in the thesis):
    /// [`evo_opt::polish()`], Nelder-Mead (`fminsearch` rules, `TolX = TolFun
    /// = 1e-7`) in coordinates scaled to `[0, 1]` per variable, the box
    /// enforced by a `+inf` cost outside it, restarted until a round no
    /// longer improves the cost by 1e-6 N (at most `restarts` rounds, each of
    /// at most [`Self::POLISH_ROUND_ITERATIONS`] iterations and
    /// [`Self::POLISH_ROUND_EVALUATIONS`] evaluations).
    ///
    /// The thesis' PSO (Table VII, `kappa = 0.45`) contracts its swarm within
    /// a few dozen generations; this tells whether the point it stopped at is
    /// a local minimum.
    ///
    /// # Errors
    /// [`ContactError::DecisionVectorLength`] for a vector of the wrong
    /// length; [`ContactError::Optimizer`] for one outside the box.
    pub fn polish(&self, x0: &[f64], restarts: usize) -> Result<PolishedFit, ContactError> {
        let expected = self.variant.dimension();
        if x0.len() != expected {
            return Err(ContactError::DecisionVectorLength {
                variant: self.variant.name(),
                expected,
                found: x0.len(),
            });
        }
        let p = evo_opt::polish(self, x0, &Self::polish_options(restarts))?;
        Ok(PolishedFit { values: p.values, cost_n: p.cost, evaluations: p.evaluations })
    }

    /// The [`evo_opt::PolishOptions`] of [`ContactFitProblem::polish`] with
    /// at most `restarts` rounds, for [`evo_opt::multi_start`]. The budget
    /// leaves every round its full [`Self::POLISH_ROUND_EVALUATIONS`] (plus
    /// the `n + 1` a last simplex iteration may add).
    pub fn polish_options(restarts: usize) -> evo_opt::PolishOptions {
        let rounds = restarts.max(1);
        let per_round_worst = Self::POLISH_ROUND_EVALUATIONS + ModelVariant::Novel.dimension() + 1;
        evo_opt::PolishOptions {
            nelder_mead: evo_opt::nelder_mead::NelderMeadOptions {
                tol_x: 1e-7,
                tol_fun: 1e-7,
                max_iterations: Some(Self::POLISH_ROUND_ITERATIONS),
                max_evaluations: Some(Self::POLISH_ROUND_EVALUATIONS),
            },
            scaling: evo_opt::PolishScaling::UnitBox,
            max_rounds: rounds,
            min_round_improvement: 1e-6,
            max_evaluations: 1 + rounds * per_round_worst,
        }
    }
}

impl evo_opt::Problem for ContactFitProblem {
    type Param = NovelParams;
    type Error = ContactError;

    fn space(&self) -> &evo_opt::SearchSpace {
        &self.space
    }

    fn param(&self, values: &[f64]) -> NovelParams {
        let damping = |i: usize| {
            values.get(i).copied().filter(|_| self.variant.dimension() > i).unwrap_or(0.0)
        };
        NovelParams {
            threshold_m: values[0],
            k_heel_n_per_m: values[1],
            k_toe_n_per_m: values[2],
            b_heel: damping(3),
            b_toe: damping(4),
        }
    }

    /// Cost (4.10) in N (the optimizer keeps candidates inside the box).
    fn cost(&self, param: &NovelParams) -> Result<f64, ContactError> {
        Ok(self.stride.cost(param))
    }

    /// `contact-fit {variant} {hash}`: the hash covers this crate's version
    /// (a changed model changes the cost), everything the cost reads
    /// (heights, filtered penetration rates, measured force, cost window) and
    /// the box, so a checkpoint of another stride, filter, variant or program
    /// version is refused.
    fn tag(&self) -> String {
        let mut h = evo_opt::TagHasher::new();
        h.write_str(concat!("contact ", env!("CARGO_PKG_VERSION")));
        h.write_str(self.variant.name());
        let s = &self.stride;
        for series in [&s.heel_height_m, &s.toe_height_m, &s.heel_rate, &s.toe_rate, &s.measured_n]
        {
            h.write_f64s(series);
        }
        h.write_u64(s.window.start as u64);
        h.write_u64(s.window.end as u64);
        h.write_f64s(&self.bounds().iter().flat_map(|b| [b.lower, b.upper]).collect::<Vec<_>>());
        format!("contact-fit {} {}", self.variant.name(), h.finish_hex())
    }
}

/// A level crossing of a force series.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossing {
    /// Index of the first sample past the level.
    pub index: usize,
    /// Linearly interpolated crossing time (s).
    pub time_s: f64,
    /// `true` when the force rises through the level (contact onset, e.g.
    /// heel strike), `false` when it falls (e.g. toe off).
    pub rising: bool,
}

/// Crossings of `level_n` by `force_n` (equal-length slices; extra samples
/// of the longer one are ignored). Used to compare modelled and measured
/// heel strike / toe off with the same detector.
pub fn level_crossings(time_s: &[f64], force_n: &[f64], level_n: f64) -> Vec<Crossing> {
    let n = time_s.len().min(force_n.len());
    let mut out = Vec::new();
    for i in 1..n {
        let (a, b) = (force_n[i - 1] - level_n, force_n[i] - level_n);
        let rising = a < 0.0 && b >= 0.0;
        let falling = a >= 0.0 && b < 0.0;
        if rising || falling {
            let frac = a / (a - b);
            out.push(Crossing {
                index: i,
                time_s: time_s[i - 1] + frac * (time_s[i] - time_s[i - 1]),
                rising,
            });
        }
    }
    out
}

#[cfg(test)]
mod tests;
