//! Evaluated candidates, constrained domination and environmental
//! selection.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{Evaluation, InvalidEvaluation, MultiObjectiveProblem};
use crate::EvoOptError;
use crate::pareto::{crowding_distance, dominates, sort_by_dominance};

/// One evaluated candidate.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(super) struct Individual {
    pub(super) genome: Vec<f64>,
    #[serde(with = "crate::checkpoint::f64_json::vec")]
    pub(super) objectives: Vec<f64>,
    #[serde(with = "crate::checkpoint::f64_json")]
    pub(super) violation: f64,
}

impl Individual {
    pub(super) fn is_feasible(&self) -> bool {
        self.violation == 0.0
    }
}

/// Constrained domination (Deb et al. 2002, section VI).
pub(super) fn constrained_dominates(a: &Individual, b: &Individual) -> bool {
    match (a.is_feasible(), b.is_feasible()) {
        (true, false) => true,
        (false, true) => false,
        (false, false) => a.violation < b.violation,
        (true, true) => dominates(&a.objectives, &b.objectives),
    }
}

/// A ranked population: members front by front, with rank and crowding.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(super) struct Population {
    pub(super) members: Vec<Individual>,
    pub(super) rank: Vec<usize>,
    #[serde(with = "crate::checkpoint::f64_json::vec")]
    pub(super) crowding: Vec<f64>,
}

/// Environmental selection: the best `n` of `pool` by front, the last front
/// cut by decreasing crowding distance (stable).
pub(super) fn select(pool: Vec<Individual>, n: usize) -> Population {
    let fronts = sort_by_dominance(pool.len(), |i, j| constrained_dominates(&pool[i], &pool[j]));
    let objectives: Vec<Vec<f64>> = pool.iter().map(|x| x.objectives.clone()).collect();
    let mut chosen: Vec<(usize, usize, f64)> = Vec::with_capacity(n);
    for (rank, front) in fronts.iter().enumerate() {
        if chosen.len() == n {
            break;
        }
        let distance = crowding_distance(&objectives, front);
        let mut order: Vec<usize> = (0..front.len()).collect();
        if chosen.len() + front.len() > n {
            order.sort_by(|&a, &b| distance[b].total_cmp(&distance[a]));
            order.truncate(n - chosen.len());
        }
        chosen.extend(order.into_iter().map(|w| (front[w], rank, distance[w])));
    }
    let mut slots: Vec<Option<Individual>> = pool.into_iter().map(Some).collect();
    let mut population = Population {
        members: Vec::with_capacity(n),
        rank: Vec::with_capacity(n),
        crowding: Vec::with_capacity(n),
    };
    for (i, rank, distance) in chosen {
        if let Some(x) = slots[i].take() {
            population.members.push(x);
            population.rank.push(rank);
            population.crowding.push(distance);
        }
    }
    population
}

/// Counts of one batch of evaluations.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Counts {
    pub(super) evaluations: usize,
    pub(super) infeasible: usize,
    pub(super) nan: usize,
}

/// Evaluates genomes in order (with rayon if `parallel`); an error names the
/// first failing candidate, whatever the thread count.
pub(super) fn evaluate<P: MultiObjectiveProblem>(
    problem: &P,
    genomes: Vec<Vec<f64>>,
    generation: usize,
    parallel: bool,
) -> Result<(Vec<Individual>, Counts), EvoOptError> {
    let one = |g: &Vec<f64>| problem.evaluate(&problem.space().decode(g));
    let raw: Vec<Result<Evaluation, P::Error>> = if parallel {
        genomes.par_iter().map(one).collect()
    } else {
        genomes.iter().map(one).collect()
    };
    let m = problem.objective_count();
    let mut counts = Counts { evaluations: genomes.len(), ..Counts::default() };
    let mut members = Vec::with_capacity(genomes.len());
    for (candidate, (genome, r)) in genomes.into_iter().zip(raw).enumerate() {
        let fail = |source: Box<dyn std::error::Error + Send + Sync>| EvoOptError::Objectives {
            generation,
            candidate,
            source,
        };
        let e = r.map_err(|e| fail(Box::new(e)))?;
        if e.objectives.len() != m {
            return Err(fail(Box::new(InvalidEvaluation::ObjectiveCount {
                expected: m,
                found: e.objectives.len(),
            })));
        }
        if let Some(objective) = e.objectives.iter().position(|f| *f == f64::NEG_INFINITY) {
            return Err(fail(Box::new(InvalidEvaluation::UnboundedObjective { objective })));
        }
        if e.constraint_violation < 0.0 {
            return Err(fail(Box::new(InvalidEvaluation::NegativeViolation {
                value: e.constraint_violation,
            })));
        }
        let nan = e.constraint_violation.is_nan() || e.objectives.iter().any(|f| f.is_nan());
        let objectives: Vec<f64> =
            e.objectives.iter().map(|&f| if f.is_nan() { f64::INFINITY } else { f }).collect();
        let violation =
            if e.constraint_violation.is_nan() || objectives.iter().any(|f| f.is_infinite()) {
                f64::INFINITY
            } else {
                e.constraint_violation
            };
        counts.nan += usize::from(nan);
        counts.infeasible += usize::from(violation > 0.0);
        members.push(Individual { genome, objectives, violation });
    }
    Ok((members, counts))
}
