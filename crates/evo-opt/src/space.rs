//! Search spaces: continuous bounded variables mixed with discrete sets.
//!
//! Optimizers work on a *genome*, one `f64` per variable:
//! - a continuous variable's gene is its value, kept in `[lower, upper]`;
//! - a discrete variable's gene is a position in its value list. BBO keeps it
//!   an integer; PSO and CMA-ES move it continuously in `[-0.5, m - 0.5]` and
//!   it decodes to the nearest index (so each of the `m` values owns an
//!   interval of equal width).
//!
//! [`SearchSpace::decode`] turns a genome into values in problem units, which
//! is what [`crate::Problem::param`] receives.

use serde::{Deserialize, Serialize};

use crate::EvoOptError;

/// One decision variable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum Variable {
    /// A real variable in the closed interval `[lower, upper]` (problem units).
    Continuous {
        /// Name, used in error messages and reports.
        name: String,
        /// Lower bound (problem units).
        lower: f64,
        /// Upper bound (problem units), `>= lower`.
        upper: f64,
    },
    /// A variable taking one of a finite, strictly increasing list of values
    /// (for example ballscrew leads in mm/rev).
    Discrete {
        /// Name, used in error messages and reports.
        name: String,
        /// Allowed values, strictly increasing (problem units).
        values: Vec<f64>,
    },
}

impl Variable {
    /// A continuous variable in `[lower, upper]`.
    #[must_use]
    pub fn continuous(name: impl Into<String>, lower: f64, upper: f64) -> Self {
        Self::Continuous { name: name.into(), lower, upper }
    }

    /// A discrete variable over `values` (strictly increasing).
    #[must_use]
    pub fn discrete(name: impl Into<String>, values: Vec<f64>) -> Self {
        Self::Discrete { name: name.into(), values }
    }

    /// The variable's name.
    #[must_use]
    pub fn name(&self) -> &str {
        match self {
            Self::Continuous { name, .. } | Self::Discrete { name, .. } => name,
        }
    }
}

/// A validated list of variables.
///
/// # Example
/// ```
/// use evo_opt::{SearchSpace, Variable};
/// // Two of Table III's actuator variables and the discrete ballscrew lead.
/// let space = SearchSpace::new(vec![
///     Variable::continuous("capacitance_f", 0.0, 500.0),
///     Variable::continuous("spring_nm_per_rad", 0.0, 100.0),
///     Variable::discrete("lead_mm_per_rev", vec![1.0, 1.25, 2.0, 2.5, 3.0, 4.0, 5.0, 5.08, 6.0, 6.35]),
/// ])?;
/// assert_eq!(space.dim(), 3);
/// assert_eq!(space.decode(&[100.0, 50.0, 7.0]), vec![100.0, 50.0, 5.08]);
/// # Ok::<(), evo_opt::EvoOptError>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SearchSpace {
    variables: Vec<Variable>,
}

impl SearchSpace {
    /// Checks and wraps the variables.
    ///
    /// # Errors
    /// [`EvoOptError::InvalidSearchSpace`] if the list is empty, a bound is not
    /// finite, `lower > upper`, or a discrete list is empty, not finite or not
    /// strictly increasing.
    pub fn new(variables: Vec<Variable>) -> Result<Self, EvoOptError> {
        if variables.is_empty() {
            return Err(EvoOptError::InvalidSearchSpace {
                index: 0,
                name: String::new(),
                reason: "the space has no variables".into(),
            });
        }
        for (index, v) in variables.iter().enumerate() {
            let bad = |reason: String| EvoOptError::InvalidSearchSpace {
                index,
                name: v.name().to_owned(),
                reason,
            };
            match v {
                Variable::Continuous { lower, upper, .. } => {
                    if !lower.is_finite() || !upper.is_finite() {
                        return Err(bad(format!("bounds [{lower}, {upper}] are not finite")));
                    }
                    if lower > upper {
                        return Err(bad(format!(
                            "lower bound {lower} exceeds upper bound {upper}"
                        )));
                    }
                }
                Variable::Discrete { values, .. } => {
                    if values.is_empty() {
                        return Err(bad("empty list of values".into()));
                    }
                    if let Some(x) = values.iter().find(|x| !x.is_finite()) {
                        return Err(bad(format!("value {x} is not finite")));
                    }
                    if let Some(w) = values.windows(2).find(|w| w[0] >= w[1]) {
                        return Err(bad(format!(
                            "values not strictly increasing ({} then {})",
                            w[0], w[1]
                        )));
                    }
                }
            }
        }
        Ok(Self { variables })
    }

    /// `dim` continuous variables `x0, x1, ...`, all in `[lower, upper]`.
    ///
    /// # Errors
    /// As [`SearchSpace::new`].
    pub fn uniform(dim: usize, lower: f64, upper: f64) -> Result<Self, EvoOptError> {
        Self::new((0..dim).map(|i| Variable::continuous(format!("x{i}"), lower, upper)).collect())
    }

    /// Number of variables.
    #[must_use]
    pub fn dim(&self) -> usize {
        self.variables.len()
    }

    /// The variables.
    #[must_use]
    pub fn variables(&self) -> &[Variable] {
        &self.variables
    }

    /// Genome to values in problem units (discrete genes rounded to the
    /// nearest index, clamped into the list; continuous genes clamped into
    /// their bounds).
    #[must_use]
    pub fn decode(&self, genome: &[f64]) -> Vec<f64> {
        self.variables.iter().zip(genome).map(|(v, &g)| decode_gene(v, g)).collect()
    }

    /// The genomes of a run's initial candidates (values in problem units),
    /// at most `population_size` of them, each checked by [`Self::encode`].
    pub(crate) fn encode_initial_candidates(
        &self,
        candidates: &[Vec<f64>],
        population_size: usize,
    ) -> Result<Vec<Vec<f64>>, EvoOptError> {
        if candidates.len() > population_size {
            return Err(EvoOptError::InvalidStart {
                what: "initial_candidates".into(),
                reason: format!(
                    "{} candidates for a population of {population_size}",
                    candidates.len()
                ),
            });
        }
        candidates
            .iter()
            .enumerate()
            .map(|(i, c)| self.encode(c, &format!("initial candidate {i}")))
            .collect()
    }

    /// Values in problem units to a genome, checking bounds and set membership.
    pub(crate) fn encode(&self, values: &[f64], what: &str) -> Result<Vec<f64>, EvoOptError> {
        if values.len() != self.dim() {
            return Err(EvoOptError::InvalidStart {
                what: what.to_owned(),
                reason: format!("has {} values, the search space has {}", values.len(), self.dim()),
            });
        }
        let mut genome = Vec::with_capacity(values.len());
        for (i, (v, &x)) in self.variables.iter().zip(values).enumerate() {
            let bad = |reason: String| EvoOptError::InvalidStart {
                what: format!("{what}, variable {i} (`{}`)", v.name()),
                reason,
            };
            match v {
                Variable::Continuous { lower, upper, .. } => {
                    if !(x >= *lower && x <= *upper) {
                        return Err(bad(format!("value {x} outside [{lower}, {upper}]")));
                    }
                    genome.push(x);
                }
                Variable::Discrete { values: set, .. } => {
                    let Some(k) = set.iter().position(|s| s.total_cmp(&x).is_eq()) else {
                        return Err(bad(format!("value {x} is not one of {set:?}")));
                    };
                    genome.push(k as f64);
                }
            }
        }
        Ok(genome)
    }

    /// Bounds of gene `i` for continuous-moving optimizers (PSO, CMA-ES).
    /// Bounds of gene `i` for continuous-moving optimizers (PSO, CMA-ES):
    /// the variable's bounds, or `[-0.5, m - 0.5]` for a discrete one.
    pub(crate) fn gene_bounds(&self, i: usize) -> (f64, f64) {
        match &self.variables[i] {
            Variable::Continuous { lower, upper, .. } => (*lower, *upper),
            Variable::Discrete { values, .. } => (-0.5, values.len() as f64 - 0.5),
        }
    }

    /// Number of values of variable `i` if it is discrete.
    pub(crate) fn discrete_len(&self, i: usize) -> Option<usize> {
        match &self.variables[i] {
            Variable::Continuous { .. } => None,
            Variable::Discrete { values, .. } => Some(values.len()),
        }
    }

    /// A uniformly random gene for variable `i`: continuous uniform in the
    /// bounds; discrete a uniform index (integer if `integer_discrete`, else
    /// uniform in `[-0.5, m - 0.5)`).
    pub(crate) fn random_gene(
        &self,
        i: usize,
        rng: &mut crate::Rng,
        integer_discrete: bool,
    ) -> f64 {
        match &self.variables[i] {
            Variable::Continuous { lower, upper, .. } => rng.uniform(*lower, *upper),
            Variable::Discrete { values, .. } => {
                if integer_discrete {
                    rng.below(values.len()) as f64
                } else {
                    rng.uniform(-0.5, values.len() as f64 - 0.5)
                }
            }
        }
    }

    /// A uniformly random genome.
    pub(crate) fn random_genome(&self, rng: &mut crate::Rng, integer_discrete: bool) -> Vec<f64> {
        (0..self.dim()).map(|i| self.random_gene(i, rng, integer_discrete)).collect()
    }
}

fn decode_gene(v: &Variable, g: f64) -> f64 {
    match v {
        Variable::Continuous { lower, upper, .. } => g.clamp(*lower, *upper),
        Variable::Discrete { values, .. } => {
            let k = g.round().clamp(0.0, values.len() as f64 - 1.0) as usize;
            values[k]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leads() -> Vec<f64> {
        vec![1.0, 1.25, 2.0, 2.5, 3.0, 4.0, 5.0, 5.08, 6.0, 6.35]
    }

    #[test]
    fn encode_decode_round_trip() {
        let space = SearchSpace::new(vec![
            Variable::continuous("a_m", 0.0, 0.15),
            Variable::discrete("lead_mm_per_rev", leads()),
        ])
        .unwrap();
        for (k, &lead) in leads().iter().enumerate() {
            let g = space.encode(&[0.055, lead], "c").unwrap();
            assert_eq!(g[1].to_bits(), (k as f64).to_bits());
            assert_eq!(space.decode(&g), vec![0.055, lead]);
        }
        // Continuous relaxation: each value owns [k - 0.5, k + 0.5).
        assert_eq!(space.decode(&[0.0, -0.5])[1].to_bits(), 1.0f64.to_bits());
        assert_eq!(space.decode(&[0.0, 7.49])[1].to_bits(), 5.08f64.to_bits());
        assert_eq!(space.decode(&[0.0, 9.5])[1].to_bits(), 6.35f64.to_bits());
    }

    #[test]
    fn bad_candidates_are_named() {
        let space = SearchSpace::new(vec![
            Variable::continuous("a_m", 0.0, 0.15),
            Variable::discrete("lead_mm_per_rev", leads()),
        ])
        .unwrap();
        let e = space.encode(&[0.2, 2.0], "initial candidate 1").unwrap_err();
        assert!(e.to_string().contains("`a_m`"), "{e}");
        let e = space.encode(&[0.1, 2.2], "initial candidate 1").unwrap_err();
        assert!(e.to_string().contains("lead_mm_per_rev"), "{e}");
        assert!(matches!(space.encode(&[0.1], "c"), Err(EvoOptError::InvalidStart { .. })));
    }

    #[test]
    fn invalid_spaces_are_rejected() {
        assert!(matches!(SearchSpace::new(vec![]), Err(EvoOptError::InvalidSearchSpace { .. })));
        assert!(matches!(
            SearchSpace::new(vec![Variable::continuous("x", 1.0, 0.0)]),
            Err(EvoOptError::InvalidSearchSpace { index: 0, .. })
        ));
        assert!(matches!(
            SearchSpace::new(vec![
                Variable::continuous("x", 0.0, 1.0),
                Variable::continuous("y", 0.0, f64::INFINITY)
            ]),
            Err(EvoOptError::InvalidSearchSpace { index: 1, .. })
        ));
        assert!(matches!(
            SearchSpace::new(vec![Variable::discrete("l", vec![2.0, 1.0])]),
            Err(EvoOptError::InvalidSearchSpace { .. })
        ));
        assert!(matches!(
            SearchSpace::new(vec![Variable::discrete("l", vec![])]),
            Err(EvoOptError::InvalidSearchSpace { .. })
        ));
    }
}
