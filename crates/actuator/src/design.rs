//! The BBO design problem of thesis §3.3.1 and §3.3.3: choose
//! `C, K, a, d, gamma, phi_l, l, q_C0` (Table III) to maximise the charge
//! gained over the reference stride.
//!
//! Cost (3.23): `-(q_C,final - q_C,initial)`. Infeasible designs (b or G not
//! real, inverted `u` not real or `|u| > 1`, a parameter on a range bound
//! such as `a = 0`, or a diverging simulation) cost `+inf`, the thesis'
//! penalty.
//!
//! # How a design is evaluated
//! One evaluation is the u-inversion plus the open-loop RK4 simulation of
//! [`crate::simulate::charge_gain`], as the thesis did (Simulink); no heap
//! allocation. The simulation is needed, not only the inversion's charge
//! quadrature ([`crate::simulate::inverted_charge_gain`], the same number to
//! the plant's RK4 error): an open-loop `u` cannot hold a design whose plant
//! is unstable along the stride, and only the simulation sees that
//! (`docs/chapter3.md`, departure 11).
//!
//! # The complex-friction model in a design loop
//! The thesis evaluates the complex model only at the basic optimum, with a
//! ballscrew sized for it (preload 10 % of the peak axial force (3.25)).
//! [`DesignProblem::complex_sized`] sizes the screw for every candidate the
//! same way, from the candidate's own reference axial force, so that the
//! complex model can be designed like the other two.

use std::convert::Infallible;
use std::f64::consts::PI;

use evo_opt::{EvoOptError, Problem, SearchSpace, Variable};

use crate::model::{Actuator, Friction, ModelKind};
use crate::params::{ComplexFrictionParams, DesignParams, FixedParams, LEADS_MM_PER_REV};
use crate::reference::StrideReference;
use crate::simulate::{charge_gain, sized_complex_actuator, sized_complex_charge_gain};

/// Names of the decision variables, in search-space order.
pub const VARIABLE_NAMES: [&str; 8] = [
    "capacitance_f",
    "spring_stiffness_nm_per_rad",
    "link_a_m",
    "link_d_m",
    "gamma_rad",
    "phi_l_rad",
    "lead_mm_per_rev",
    "initial_charge_c",
];

/// Thesis Table III as an `evo-opt` search space (lead discrete, §3.3.1).
///
/// # Errors
/// Never in practice; the bounds are constants.
pub fn table_iii_space() -> Result<SearchSpace, EvoOptError> {
    SearchSpace::new(vec![
        Variable::continuous(VARIABLE_NAMES[0], 0.0, 500.0),
        Variable::continuous(VARIABLE_NAMES[1], 0.0, 100.0),
        Variable::continuous(VARIABLE_NAMES[2], 0.0, 0.15),
        Variable::continuous(VARIABLE_NAMES[3], 0.0, 0.3),
        Variable::continuous(VARIABLE_NAMES[4], 0.0, PI),
        Variable::continuous(VARIABLE_NAMES[5], 0.0, PI),
        Variable::discrete(VARIABLE_NAMES[6], LEADS_MM_PER_REV.to_vec()),
        Variable::continuous(VARIABLE_NAMES[7], 0.0, 8000.0),
    ])
}

/// Decision values (search-space order) to design parameters.
pub fn design_from_values(values: &[f64]) -> DesignParams {
    DesignParams {
        capacitance_f: values[0],
        spring_stiffness_nm_per_rad: values[1],
        link_a_m: values[2],
        link_d_m: values[3],
        gamma_rad: values[4],
        phi_l_rad: values[5],
        lead_mm_per_rev: values[6],
        initial_charge_c: values[7],
    }
}

/// Design parameters to decision values (search-space order).
pub fn values_from_design(d: &DesignParams) -> Vec<f64> {
    vec![
        d.capacitance_f,
        d.spring_stiffness_nm_per_rad,
        d.link_a_m,
        d.link_d_m,
        d.gamma_rad,
        d.phi_l_rad,
        d.lead_mm_per_rev,
        d.initial_charge_c,
    ]
}

/// The design problem for one model on one reference stride.
///
/// # Example
/// Its cost (3.23) is minus the charge gain, `+inf` for an infeasible
/// design; it is an `evo_opt::Problem`, so any optimizer of `evo-opt` runs
/// on it (the thesis' BBO: `evo_opt::BboSettings::thesis_actuator`).
/// ```
/// use actuator::design::DesignProblem;
/// use actuator::model::{Actuator, Friction};
/// use actuator::params::DesignParams;
/// use actuator::reference::{KneeSample, StrideReference};
/// // A smooth stand-in knee stride (1 s, 50 samples); real studies take the
/// // knee stride of a trial (`studies::knee_stride`).
/// let w = 2.0 * std::f64::consts::PI;
/// let stride = StrideReference::from_fn(0.0, 1.0, 50, 8, |t| KneeSample {
///     knee_angle_rad: 0.6 + 0.45 * (w * t).sin(),
///     knee_velocity_rad_per_s: 0.45 * w * (w * t).cos(),
///     knee_acceleration_rad_per_s2: -0.45 * w * w * (w * t).sin(),
///     knee_moment_nm: 35.0 * (w * t + 0.6).sin() - 8.0,
/// })?;
/// let design = DesignParams { initial_charge_c: 12000.0, ..DesignParams::table_iv() };
/// let problem = DesignProblem::new(stride.clone(), Friction::None).expect("Table III space");
/// let gain = actuator::simulate::charge_gain(&Actuator::basic(design)?, &stride)?;
/// assert_eq!(problem.design_cost(&design), -gain);
/// # Ok::<(), actuator::ActuatorError>(())
/// ```
#[derive(Debug, Clone)]
pub struct DesignProblem {
    space: SearchSpace,
    reference: StrideReference,
    fixed: FixedParams,
    friction: Friction,
    /// Complex model: preload from each candidate's peak axial force.
    size_screw: bool,
}

impl DesignProblem {
    /// The Table III problem for `friction` (basic: [`Friction::None`];
    /// generalized: [`Friction::Generalized`]) on `reference`.
    ///
    /// # Errors
    /// [`EvoOptError`] from building the search space.
    pub fn new(reference: StrideReference, friction: Friction) -> Result<Self, EvoOptError> {
        Ok(Self {
            space: table_iii_space()?,
            reference,
            fixed: FixedParams::table_i(),
            friction,
            size_screw: false,
        })
    }

    /// The Table III problem for the complex-friction model with the screw
    /// sized per candidate (not in the thesis, which simulated this model
    /// only at the basic optimum): the Nook PowerTrac 0631 data of §3.3.2
    /// (ball-circle radius 8.01 mm, mu 0.005, 45 deg) with the preload of the
    /// thesis' selection rule, 10 % of the candidate's peak axial force
    /// (3.25) on the reference
    /// ([`crate::simulate::peak_reference_axial_force`]).
    ///
    /// # Errors
    /// [`EvoOptError`] from building the search space.
    pub fn complex_sized(reference: StrideReference) -> Result<Self, EvoOptError> {
        let mut problem = Self::new(
            reference,
            Friction::Complex(ComplexFrictionParams::nook_powertrac_0631(0.0)),
        )?;
        problem.size_screw = true;
        Ok(problem)
    }

    /// The reference stride.
    pub fn reference(&self) -> &StrideReference {
        &self.reference
    }

    /// The model this problem designs, for `design` (for
    /// [`DesignProblem::complex_sized`], with the screw sized for it).
    ///
    /// # Errors
    /// [`crate::ActuatorError`] for an invalid parameter or, when the screw
    /// is sized, a geometrically infeasible reference motion.
    pub fn actuator(&self, design: DesignParams) -> Result<Actuator, crate::ActuatorError> {
        match self.friction {
            Friction::Complex(screw) if self.size_screw => {
                sized_complex_actuator(self.fixed, design, screw, &self.reference)
            }
            friction => Actuator::new(self.fixed, design, friction),
        }
    }

    /// Which model.
    pub fn kind(&self) -> Result<ModelKind, crate::ActuatorError> {
        Ok(Actuator::new(self.fixed, DesignParams::table_iv(), self.friction)?.kind())
    }

    /// Cost (3.23) of one design, `+inf` if infeasible.
    pub fn design_cost(&self, design: &DesignParams) -> f64 {
        if let (Friction::Complex(screw), true) = (self.friction, self.size_screw) {
            return match sized_complex_charge_gain(self.fixed, *design, screw, &self.reference) {
                Ok((gain, _)) if gain.is_finite() => -gain,
                _ => f64::INFINITY,
            };
        }
        match self.actuator(*design) {
            Ok(act) => match charge_gain(&act, &self.reference) {
                Ok(gain) if gain.is_finite() => -gain,
                _ => f64::INFINITY,
            },
            Err(_) => f64::INFINITY,
        }
    }
}

impl Problem for DesignProblem {
    type Param = DesignParams;
    type Error = Infallible;

    fn space(&self) -> &SearchSpace {
        &self.space
    }

    fn param(&self, values: &[f64]) -> DesignParams {
        design_from_values(values)
    }

    fn cost(&self, param: &DesignParams) -> Result<f64, Infallible> {
        Ok(self.design_cost(param))
    }

    /// `actuator-design {hash}`: the hash covers this crate's version (a
    /// changed model changes the cost), the reference stride, the fixed
    /// parameters, the friction model and the screw sizing (their `Debug`
    /// forms, which print every `f64` in shortest round-trip form), so a
    /// checkpoint of another stride, model or program version is refused.
    fn tag(&self) -> String {
        let mut h = evo_opt::TagHasher::new();
        h.write_str(concat!("actuator ", env!("CARGO_PKG_VERSION")));
        h.write_str(&format!(
            "{:?} {:?} {:?} {}",
            self.reference, self.fixed, self.friction, self.size_screw
        ));
        format!("actuator-design {}", h.finish_hex())
    }
}

/// Result of [`DesignProblem::polish`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolishedDesign {
    /// The refined design (same lead as the start).
    pub design: DesignParams,
    /// Its cost (3.23) (C).
    pub cost: f64,
    /// Cost evaluations spent.
    pub evaluations: usize,
}

impl DesignProblem {
    /// Local refinement of a design (not in the thesis): [`evo_opt::polish()`],
    /// MATLAB-`fminsearch` Nelder-Mead over the seven continuous variables of
    /// Table III in problem units with the lead frozen, `+inf` outside the
    /// Table III ranges, `TolX = 1e-9`, `TolFun = 1e-7` C, one round of at
    /// most `max_evaluations` simplex evaluations (plus the evaluation of the
    /// start, counted in [`PolishedDesign::evaluations`]). BBO finds the basin; the
    /// optimum lies on the `|u| <= 1` boundary along a narrow ridge
    /// (`q_C0 / C` just above the voltage the stride needs), which migration
    /// and 2 % mutation approach slowly.
    ///
    /// # Errors
    /// [`EvoOptError::InvalidStart`] for a start outside Table III or with a
    /// lead not in the list; [`EvoOptError::InvalidSetting`] for
    /// `max_evaluations = 0`.
    pub fn polish(
        &self,
        start: &DesignParams,
        max_evaluations: usize,
    ) -> Result<PolishedDesign, EvoOptError> {
        let p = evo_opt::polish(
            self,
            &values_from_design(start),
            &Self::polish_options(max_evaluations),
        )?;
        Ok(PolishedDesign {
            design: design_from_values(&p.values),
            cost: p.cost,
            evaluations: p.evaluations,
        })
    }

    /// The [`evo_opt::PolishOptions`] of [`DesignProblem::polish`], for
    /// [`evo_opt::multi_start`].
    #[must_use]
    pub fn polish_options(max_evaluations: usize) -> evo_opt::PolishOptions {
        evo_opt::PolishOptions {
            nelder_mead: evo_opt::nelder_mead::NelderMeadOptions {
                tol_x: 1e-9,
                tol_fun: 1e-7,
                max_iterations: Some(max_evaluations),
                max_evaluations: Some(max_evaluations),
            },
            scaling: evo_opt::PolishScaling::ProblemUnits,
            max_rounds: 1,
            min_round_improvement: 0.0,
            max_evaluations: max_evaluations.saturating_add(1),
        }
    }
}
