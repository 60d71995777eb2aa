//! Morris elementary effects of the terms of (5.21) to the 50 gains, with
//! [`evo_opt::sensitivity::morris`], grouped per FSM state and per gain
//! kind, and bootstrap intervals over the trajectories.
//!
//! Each sample point is simulated once: the first Morris pass (on the
//! weighted cost) stores every point's terms in a cache keyed by the gains'
//! bits, and the passes on the other terms read it. The per-trajectory
//! effects the bootstrap needs are rebuilt from the same design (the crate's
//! trajectory construction, seeded alike); the rebuilt `mu*` must equal the
//! crate's to rounding, or the study fails.

use std::collections::HashMap;
use std::sync::Mutex;

use controllers::fsm::GaitState;
use controllers::stride::StrideSetup;
use controllers::switched::STATE_GAIN_NAMES;
use evo_opt::{MorrisResult, Problem, Rng, SearchSpace, Variable, morris};
use serde::Serialize;

use super::{Config, Terms, evaluate_gains};
use crate::StudyError;

/// The terms analysed, with their units.
pub(crate) const TERMS: [(&str, &str); 5] = [
    ("q3 RMS", "rad"),
    ("q4 RMS", "rad"),
    ("GRF RMS", "N"),
    ("|dE3 - ref|", "J"),
    ("weighted cost (5.21)", "-"),
];

fn term_value(t: &Terms, term: usize) -> f64 {
    match term {
        0 => t.q3_rms_rad,
        1 => t.q4_rms_rad,
        2 => t.grf_rms_n,
        3 => t.e3_cost_j,
        _ => t.cost,
    }
}

type Cache = HashMap<Vec<u64>, Option<Terms>>;

/// One Morris trajectory: its `k + 1` unit points and the
/// `(variable, signed step)` of each move.
type Trajectory = (Vec<Vec<f64>>, Vec<(usize, f64)>);

fn key(values: &[f64]) -> Vec<u64> {
    values.iter().map(|v| v.to_bits()).collect()
}

/// Simulates and caches; the cost is one term (`+inf` for a failed stride).
struct Sampling<'a> {
    setup: &'a StrideSetup,
    space: &'a SearchSpace,
    cache: Mutex<Cache>,
    term: usize,
}

impl Problem for Sampling<'_> {
    type Param = Vec<f64>;
    type Error = StudyError;

    fn space(&self) -> &SearchSpace {
        self.space
    }

    fn param(&self, values: &[f64]) -> Vec<f64> {
        values.to_vec()
    }

    fn cost(&self, values: &Vec<f64>) -> Result<f64, StudyError> {
        let k = key(values);
        let cached =
            self.cache.lock().unwrap_or_else(std::sync::PoisonError::into_inner).get(&k).copied();
        let terms = match cached {
            Some(t) => t,
            None => {
                let t = evaluate_gains(self.setup, values)?;
                self.cache.lock().unwrap_or_else(std::sync::PoisonError::into_inner).insert(k, t);
                t
            }
        };
        Ok(terms.map_or(f64::INFINITY, |t| term_value(&t, self.term)))
    }
}

/// One group's summed `mu*` with its bootstrap interval.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupEffect {
    /// The group (an FSM state or a gain kind).
    pub group: String,
    /// Sum of the members' `mu*` (term units per normalised range).
    pub mu_star_sum: f64,
    /// Percentile bootstrap interval (95 %) over trajectories.
    pub ci95: [f64; 2],
}

/// One gain's Morris indices for one term.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VariableEffect {
    /// `state{s}.{gain}`.
    pub name: String,
    /// Mean effect.
    pub mu: f64,
    /// Mean absolute effect.
    pub mu_star: f64,
    /// Standard deviation of the effects.
    pub sigma: f64,
    /// Effects with both ends feasible.
    pub effects: usize,
    /// Percentile bootstrap interval (95 %) of `mu_star`.
    pub mu_star_ci95: [f64; 2],
}

/// Morris indices of one term.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TermMorris {
    /// The term.
    pub term: String,
    /// Its unit (the indices are in this unit per normalised gain range).
    pub unit: String,
    /// Per gain, Table XIII order per state.
    pub variables: Vec<VariableEffect>,
    /// Summed per FSM state.
    pub per_state: Vec<GroupEffect>,
    /// Summed per gain kind over the five states.
    pub per_kind: Vec<GroupEffect>,
    /// The five gains of largest `mu*`, largest first.
    pub top: Vec<String>,
    /// Effects dropped (an end infeasible).
    pub dropped_effects: usize,
}

/// The Morris analysis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MorrisOut {
    /// The box sampled.
    pub sampled_box: String,
    /// Trajectories `r`.
    pub trajectories: usize,
    /// Grid levels `p`.
    pub levels: usize,
    /// Sampling seed.
    pub seed: u64,
    /// Strides simulated, `r (k + 1)`.
    pub evaluations: usize,
    /// Failed strides among them.
    pub infeasible_evaluations: usize,
    /// Bootstrap resamples of the intervals.
    pub bootstrap_resamples: usize,
    /// What the indices are.
    pub note: String,
    /// Per term.
    pub terms: Vec<TermMorris>,
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = (q * (sorted.len() - 1) as f64).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

/// Runs the analysis on `problem`'s space and stride.
///
/// # Errors
/// The simulation's errors; [`StudyError::Option`] if the rebuilt design's
/// `mu*` differs from the crate's.
pub(crate) fn analyse(
    config: &Config,
    setup: &StrideSetup,
    space: &SearchSpace,
    sampled_box: &str,
) -> Result<MorrisOut, StudyError> {
    let settings = config.morris;
    let sampling = Sampling { setup, space, cache: Mutex::new(HashMap::new()), term: 4 };
    let mut results: Vec<MorrisResult> = Vec::new();
    eprintln!(
        "chapter5-front: Morris over {sampled_box}, r = {} trajectories, {} levels ...",
        settings.trajectories, settings.levels
    );
    let first = morris(&sampling, &settings, config.morris_seed)?;
    let cache = sampling.cache.into_inner().unwrap_or_else(std::sync::PoisonError::into_inner);
    let evaluations = first.evaluations;
    let infeasible = first.infeasible_evaluations;
    for term in 0..TERMS.len() {
        if term == 4 {
            results.push(first.clone());
            continue;
        }
        let lookup = Sampling { setup, space, cache: Mutex::new(cache.clone()), term };
        results.push(morris(&lookup, &settings, config.morris_seed)?);
    }
    let k = space.dim();
    // The trajectories `morris` evaluated, to bootstrap their effects.
    let plan: Vec<Trajectory> = evo_opt::morris_trajectories(k, &settings, config.morris_seed)
        .into_iter()
        .map(|t| (t.points, t.moves))
        .collect();
    let mut rng = Rng::seed_from_u64(config.morris_seed.wrapping_add(0x9e37_79b9));
    let resamples: Vec<Vec<usize>> = (0..config.bootstrap_resamples)
        .map(|_| (0..plan.len()).map(|_| rng.below(plan.len())).collect())
        .collect();
    let names: Vec<String> = space.variables().iter().map(|v| v.name().to_owned()).collect();
    let mut terms = Vec::new();
    for (term, result) in results.iter().enumerate() {
        // effects[t][i]: the effect of variable i in trajectory t, if feasible.
        let mut effects = vec![vec![None; k]; plan.len()];
        for (t, (points, moves)) in plan.iter().enumerate() {
            let value = |u: &[f64]| -> Result<f64, StudyError> {
                let v =
                    cache.get(&key(&evo_opt::morris_point_values(space, u))).ok_or_else(|| {
                        StudyError::Option {
                            option: "morris",
                            reason: "a rebuilt design point was not sampled by evo_opt::morris"
                                .into(),
                        }
                    })?;
                Ok(v.map_or(f64::INFINITY, |t| term_value(&t, term)))
            };
            for (s, &(i, step)) in moves.iter().enumerate() {
                let (a, b) = (value(&points[s])?, value(&points[s + 1])?);
                if a.is_finite() && b.is_finite() {
                    effects[t][i] = Some((b - a) / step);
                }
            }
        }
        let mu_star = |rows: &mut dyn Iterator<Item = usize>| -> Vec<f64> {
            let mut sum = vec![0.0; k];
            let mut n = vec![0usize; k];
            for t in rows {
                for i in 0..k {
                    if let Some(e) = effects[t][i] {
                        sum[i] += e.abs();
                        n[i] += 1;
                    }
                }
            }
            sum.iter().zip(&n).map(|(s, &n)| if n > 0 { s / n as f64 } else { 0.0 }).collect()
        };
        let full = mu_star(&mut (0..plan.len()));
        for (i, idx) in result.indices.iter().enumerate() {
            let (a, b) = (full[i], if idx.mu_star.is_finite() { idx.mu_star } else { 0.0 });
            if (a - b).abs() > 1e-9 * a.abs().max(b.abs()).max(1e-300) {
                return Err(StudyError::Option {
                    option: "morris",
                    reason: format!("rebuilt mu* of {} is {a}, evo_opt's {b}", idx.name),
                });
            }
        }
        let boot: Vec<Vec<f64>> =
            resamples.iter().map(|r| mu_star(&mut r.iter().copied())).collect();
        let interval = |f: &dyn Fn(&[f64]) -> f64| -> [f64; 2] {
            let mut v: Vec<f64> = boot.iter().map(|m| f(m)).collect();
            v.sort_by(f64::total_cmp);
            [percentile(&v, 0.025), percentile(&v, 0.975)]
        };
        let group = |label: String, members: Vec<usize>| GroupEffect {
            group: label,
            mu_star_sum: members.iter().map(|&i| full[i]).sum(),
            ci95: interval(&|m: &[f64]| members.iter().map(|&i| m[i]).sum()),
        };
        let per_state = (0..5)
            .map(|s| {
                let name = format!("{s} {}", GaitState::ALL[s].name());
                group(name, (0..10).map(|j| 10 * s + j).collect())
            })
            .collect();
        let per_kind = (0..10)
            .map(|j| group(STATE_GAIN_NAMES[j].to_owned(), (0..5).map(|s| 10 * s + j).collect()))
            .collect();
        let variables: Vec<VariableEffect> = result
            .indices
            .iter()
            .enumerate()
            .map(|(i, idx)| VariableEffect {
                name: names[i].clone(),
                mu: idx.mu,
                mu_star: idx.mu_star,
                sigma: idx.sigma,
                effects: idx.effects,
                mu_star_ci95: interval(&|m: &[f64]| m[i]),
            })
            .collect();
        let mut order: Vec<usize> = (0..k).collect();
        order.sort_by(|&a, &b| full[b].total_cmp(&full[a]).then(a.cmp(&b)));
        terms.push(TermMorris {
            term: TERMS[term].0.into(),
            unit: TERMS[term].1.into(),
            variables,
            per_state,
            per_kind,
            top: order.iter().take(5).map(|&i| names[i].clone()).collect(),
            dropped_effects: result.dropped_effects,
        });
    }
    Ok(MorrisOut {
        sampled_box: sampled_box.to_owned(),
        trajectories: settings.trajectories,
        levels: settings.levels,
        seed: config.morris_seed,
        evaluations,
        infeasible_evaluations: infeasible,
        bootstrap_resamples: config.bootstrap_resamples,
        note: "mu* = mean |elementary effect| in the term's unit per normalised Table XIII range of the gain (Morris 1991, Campolongo et al. 2007); a group's value is the sum of its members' mu*; intervals: 95 % percentile bootstrap over trajectories".into(),
        terms,
    })
}

/// The box `[(1 - f) g, (1 + f) g]` around `gains`, within `bounds`' box
/// (same variable names): a local analysis around an optimum.
///
/// # Errors
/// [`StudyError::Optimizer`] if a variable's interval is empty.
pub(crate) fn local_box(
    bounds: &SearchSpace,
    gains: &[f64],
    fraction: f64,
) -> Result<SearchSpace, StudyError> {
    let vars = bounds
        .variables()
        .iter()
        .zip(gains)
        .map(|(v, &g)| match v {
            Variable::Continuous { lower, upper, .. } => Variable::continuous(
                v.name(),
                ((1.0 - fraction) * g).max(*lower),
                ((1.0 + fraction) * g).min(*upper),
            ),
            other => other.clone(),
        })
        .collect();
    Ok(SearchSpace::new(vars)?)
}
