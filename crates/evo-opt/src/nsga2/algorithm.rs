//! The generational loop of NSGA-II and its variation operators (binary
//! tournament, SBX crossover, polynomial mutation).

use super::checkpoint::{Header, NAME, RunState, load};
use super::population::{Counts, Population, evaluate, select};
use super::{
    FrontRecord, MultiObjectiveOptions, MultiObjectiveProblem, Nsga2Result, Nsga2Settings,
    ParetoSolution,
};
use crate::checkpoint::save;
use crate::hypervolume::hypervolume;
use crate::{EvoOptError, Rng, SearchSpace};

/// An NSGA-II optimizer with checked settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Nsga2 {
    settings: Nsga2Settings,
}

impl Nsga2 {
    /// Checks the settings.
    ///
    /// # Errors
    /// [`EvoOptError::InvalidSetting`] naming the first bad setting.
    pub fn new(settings: Nsga2Settings) -> Result<Self, EvoOptError> {
        let bad = |setting, value: String, reason| {
            Err(EvoOptError::InvalidSetting { setting, value, reason })
        };
        let n = settings.population_size;
        if n < 4 || !n.is_multiple_of(4) {
            return bad("population_size", n.to_string(), "must be a multiple of 4, at least 4");
        }
        if settings.generations == 0 {
            return bad("generations", "0".into(), "must be at least 1");
        }
        let pc = settings.crossover_probability;
        if !(0.0..=1.0).contains(&pc) {
            return bad("crossover_probability", pc.to_string(), "must be in [0, 1]");
        }
        for (name, eta) in [
            ("crossover_distribution_index", settings.crossover_distribution_index),
            ("mutation_distribution_index", settings.mutation_distribution_index),
        ] {
            if !(eta.is_finite() && eta >= 0.0) {
                return bad(name, eta.to_string(), "must be finite and >= 0");
            }
        }
        if let Some(pm) = settings.mutation_probability
            && !(0.0..=1.0).contains(&pm)
        {
            return bad("mutation_probability", pm.to_string(), "must be in [0, 1]");
        }
        if let Some(r) = &settings.reference_point
            && (r.is_empty() || r.iter().any(|x| !x.is_finite()))
        {
            return bad("reference_point", format!("{r:?}"), "must be non-empty and finite");
        }
        Ok(Self { settings })
    }

    /// The checked settings.
    #[must_use]
    pub fn settings(&self) -> &Nsga2Settings {
        &self.settings
    }

    /// Approximates the Pareto front of `problem`.
    ///
    /// # Errors
    /// [`EvoOptError::InvalidSetting`] if the reference point's length differs
    /// from the problem's objective count or the problem declares no
    /// objective; [`EvoOptError::InvalidStart`] for a bad initial candidate;
    /// [`EvoOptError::Objectives`] if an evaluation fails;
    /// [`EvoOptError::Checkpoint`] for checkpoint I/O or a checkpoint of
    /// another run.
    pub fn minimize<P: MultiObjectiveProblem>(
        &self,
        problem: &P,
        mut options: MultiObjectiveOptions<'_>,
    ) -> Result<Nsga2Result, EvoOptError> {
        let m = problem.objective_count();
        if m == 0 {
            return Err(EvoOptError::InvalidSetting {
                setting: "objective_count",
                value: "0".into(),
                reason: "the problem must declare at least one objective",
            });
        }
        if let Some(r) = &self.settings.reference_point
            && r.len() != m
        {
            return Err(EvoOptError::InvalidSetting {
                setting: "reference_point",
                value: format!("{r:?}"),
                reason: "must have one value per objective of the problem",
            });
        }
        let n = self.settings.population_size;
        let space = problem.space();
        let settings_json = serde_json::to_value(&self.settings).unwrap_or_default();
        let tag = problem.tag();
        let resumed = match &options.checkpoint {
            Some(cp) => {
                let expected = Header {
                    algorithm: NAME.to_owned(),
                    settings: settings_json.clone(),
                    space: space.clone(),
                    objective_count: m,
                    problem_tag: tag.clone(),
                    seed: options.seed,
                };
                load(cp, &expected)?
            }
            None => None,
        };
        let mut run = match resumed {
            Some(run) => run,
            None => {
                let mut genomes =
                    space.encode_initial_candidates(&options.initial_candidates, n)?;
                let mut rng = Rng::seed_from_u64(options.seed);
                while genomes.len() < n {
                    genomes.push(space.random_genome(&mut rng, true));
                }
                let (members, counts) = evaluate(problem, genomes, 0, options.parallel)?;
                let population = select(members, n);
                let rec = self.record(&population, 0, counts.evaluations, counts)?;
                let run = RunState {
                    algorithm: NAME.to_owned(),
                    settings: settings_json,
                    space: space.clone(),
                    objective_count: m,
                    problem_tag: tag,
                    seed: options.seed,
                    generation: 0,
                    evaluations: counts.evaluations,
                    rng,
                    history: vec![rec],
                    population,
                };
                let stop = notify(&mut options, &run);
                if let Some(cp) = &options.checkpoint
                    && (stop || cp.every_generations > 0)
                {
                    save(cp, &run)?;
                }
                if stop {
                    return Ok(finish(space, run, true));
                }
                run
            }
        };
        let generations = self.settings.generations;
        while run.generation < generations {
            let generation = run.generation + 1;
            let children = self.offspring(&run.population, space, &mut run.rng);
            let (kids, counts) = evaluate(problem, children, generation, options.parallel)?;
            let mut pool = std::mem::take(&mut run.population.members);
            pool.extend(kids);
            run.population = select(pool, n);
            run.generation = generation;
            run.evaluations += counts.evaluations;
            let rec = self.record(&run.population, generation, run.evaluations, counts)?;
            run.history.push(rec);
            let stop = notify(&mut options, &run);
            if let Some(cp) = &options.checkpoint {
                let due = cp.every_generations > 0 && generation % cp.every_generations == 0;
                if due || stop || generation == generations {
                    save(cp, &run)?;
                }
            }
            if stop && generation < generations {
                return Ok(finish(space, run, true));
            }
        }
        Ok(finish(space, run, false))
    }

    fn record(
        &self,
        population: &Population,
        generation: usize,
        evaluations: usize,
        counts: Counts,
    ) -> Result<FrontRecord, EvoOptError> {
        let front: Vec<Vec<f64>> = population
            .members
            .iter()
            .zip(&population.rank)
            .filter(|(x, r)| **r == 0 && x.is_feasible())
            .map(|(x, _)| x.objectives.clone())
            .collect();
        let hypervolume = match &self.settings.reference_point {
            Some(r) => Some(hypervolume(&front, r)?),
            None => None,
        };
        Ok(FrontRecord {
            generation,
            evaluations,
            front_size: front.len(),
            feasible: population.members.iter().filter(|x| x.is_feasible()).count(),
            hypervolume,
            infeasible: counts.infeasible,
            nan: counts.nan,
        })
    }

    /// Selection, crossover and mutation: `N` child genomes. The random
    /// numbers are drawn in this order: the two permutations, then per pair of
    /// tournaments the tie coins and the crossover draws, then the mutation
    /// draws child by child, gene by gene.
    fn offspring(&self, pop: &Population, space: &SearchSpace, rng: &mut Rng) -> Vec<Vec<f64>> {
        let n = pop.members.len();
        let first = permutation(n, rng);
        let second = permutation(n, rng);
        let mut children = Vec::with_capacity(n);
        for perm in [&first, &second] {
            for i in (0..n).step_by(4) {
                let a = tournament(pop, perm[i], perm[i + 1], rng);
                let b = tournament(pop, perm[i + 2], perm[i + 3], rng);
                let (c1, c2) =
                    self.crossover(&pop.members[a].genome, &pop.members[b].genome, space, rng);
                children.push(c1);
                children.push(c2);
            }
        }
        let pm = self.settings.mutation_probability.unwrap_or(1.0 / space.dim() as f64);
        for child in &mut children {
            self.mutate(child, pm, space, rng);
        }
        children
    }

    /// SBX of two parent genomes (bounded form of the reference code).
    pub(super) fn crossover(
        &self,
        p1: &[f64],
        p2: &[f64],
        space: &SearchSpace,
        rng: &mut Rng,
    ) -> (Vec<f64>, Vec<f64>) {
        let mut c1 = p1.to_vec();
        let mut c2 = p2.to_vec();
        if rng.next_f64() > self.settings.crossover_probability {
            return (c1, c2);
        }
        let eta = self.settings.crossover_distribution_index;
        for k in 0..space.dim() {
            if rng.next_f64() > 0.5 || (p1[k] - p2[k]).abs() <= 1e-14 {
                continue;
            }
            let (lo, hi) = space.gene_bounds(k);
            let (y1, y2) = if p1[k] < p2[k] { (p1[k], p2[k]) } else { (p2[k], p1[k]) };
            let u = rng.next_f64();
            let spread = |beta: f64| {
                let alpha = 2.0 - beta.powf(-(eta + 1.0));
                if u <= 1.0 / alpha {
                    (u * alpha).powf(1.0 / (eta + 1.0))
                } else {
                    (1.0 / (2.0 - u * alpha)).powf(1.0 / (eta + 1.0))
                }
            };
            let beta_q = spread(1.0 + 2.0 * (y1 - lo) / (y2 - y1));
            let low = (0.5 * ((y1 + y2) - beta_q * (y2 - y1))).clamp(lo, hi);
            let beta_q = spread(1.0 + 2.0 * (hi - y2) / (y2 - y1));
            let high = (0.5 * ((y1 + y2) + beta_q * (y2 - y1))).clamp(lo, hi);
            if rng.next_f64() <= 0.5 {
                c1[k] = high;
                c2[k] = low;
            } else {
                c1[k] = low;
                c2[k] = high;
            }
            snap(space, k, &mut c1[k]);
            snap(space, k, &mut c2[k]);
        }
        (c1, c2)
    }

    /// Polynomial mutation (bounded form of the reference code).
    pub(super) fn mutate(&self, genome: &mut [f64], pm: f64, space: &SearchSpace, rng: &mut Rng) {
        let eta = self.settings.mutation_distribution_index;
        for (k, gene) in genome.iter_mut().enumerate() {
            if rng.next_f64() > pm {
                continue;
            }
            let (lo, hi) = space.gene_bounds(k);
            if hi <= lo {
                continue;
            }
            let y = *gene;
            let delta1 = (y - lo) / (hi - lo);
            let delta2 = (hi - y) / (hi - lo);
            let u = rng.next_f64();
            let power = 1.0 / (eta + 1.0);
            let delta_q = if u <= 0.5 {
                let v = 2.0 * u + (1.0 - 2.0 * u) * (1.0 - delta1).powf(eta + 1.0);
                v.powf(power) - 1.0
            } else {
                let v = 2.0 * (1.0 - u) + 2.0 * (u - 0.5) * (1.0 - delta2).powf(eta + 1.0);
                1.0 - v.powf(power)
            };
            *gene = (y + delta_q * (hi - lo)).clamp(lo, hi);
            snap(space, k, gene);
        }
    }
}

/// Rounds a discrete gene to the nearest index in `0..m`.
fn snap(space: &SearchSpace, k: usize, gene: &mut f64) {
    if let Some(m) = space.discrete_len(k) {
        *gene = gene.round().clamp(0.0, m as f64 - 1.0);
    }
}

/// A uniformly random permutation of `0..n` (Fisher-Yates).
fn permutation(n: usize, rng: &mut Rng) -> Vec<usize> {
    let mut p: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = rng.below(i + 1);
        p.swap(i, j);
    }
    p
}

/// Binary tournament on the crowded comparison: lower rank, then larger
/// crowding distance, then a fair coin.
fn tournament(pop: &Population, a: usize, b: usize, rng: &mut Rng) -> usize {
    match pop.rank[a].cmp(&pop.rank[b]) {
        std::cmp::Ordering::Less => a,
        std::cmp::Ordering::Greater => b,
        std::cmp::Ordering::Equal => {
            if pop.crowding[a] > pop.crowding[b] {
                a
            } else if pop.crowding[a] < pop.crowding[b] {
                b
            } else if rng.next_f64() <= 0.5 {
                a
            } else {
                b
            }
        }
    }
}

fn notify(options: &mut MultiObjectiveOptions<'_>, run: &RunState) -> bool {
    match (&mut options.observer, run.history.last()) {
        (Some(obs), Some(rec)) => obs.observe(rec).is_break(),
        _ => false,
    }
}

fn finish(space: &SearchSpace, run: RunState, stopped_early: bool) -> Nsga2Result {
    let pop = &run.population;
    let population: Vec<ParetoSolution> = pop
        .members
        .iter()
        .enumerate()
        .map(|(i, x)| ParetoSolution {
            values: space.decode(&x.genome),
            objectives: x.objectives.clone(),
            constraint_violation: x.violation,
            rank: pop.rank[i],
            crowding_distance: pop.crowding[i],
        })
        .collect();
    let mut front: Vec<ParetoSolution> = population
        .iter()
        .filter(|s| s.rank == 0 && s.constraint_violation == 0.0)
        .cloned()
        .collect();
    front.sort_by(|a, b| {
        a.objectives
            .iter()
            .zip(&b.objectives)
            .map(|(x, y)| x.total_cmp(y))
            .find(|o| o.is_ne())
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    Nsga2Result {
        front,
        population,
        generations: run.generation,
        evaluations: run.evaluations,
        stopped_early,
        history: run.history,
    }
}
