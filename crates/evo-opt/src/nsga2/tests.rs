//! Unit tests of NSGA-II's building blocks: constraint violation, constrained domination, crowding selection, operators and settings.

use super::population::{Individual, constrained_dominates, select};
use super::*;
use crate::{EvoOptError, Rng, Variable};

fn individual(objectives: Vec<f64>, violation: f64) -> Individual {
    Individual { genome: vec![0.0], objectives, violation }
}

/// Violation of g = (-1, 0.5, 2) is 0 + 0.5 + 2; a NaN constraint makes it NaN.
#[test]
fn violation_sums_the_positive_parts() {
    let e = Evaluation::with_constraints(vec![1.0], &[-1.0, 0.5, 2.0]);
    assert_eq!(e.constraint_violation.to_bits(), 2.5f64.to_bits());
    for none_violated in [&[-1.0, -3.0][..], &[]] {
        let e = Evaluation::with_constraints(vec![1.0], none_violated);
        assert_eq!(e.constraint_violation.to_bits(), 0.0f64.to_bits());
    }
    assert!(
        Evaluation::with_constraints(vec![1.0], &[f64::NAN, 1.0]).constraint_violation.is_nan()
    );
}

/// Deb's rule on four candidates: feasible beats infeasible whatever the
/// objectives; infeasible ones by violation; feasible ones by dominance.
#[test]
fn constrained_domination_by_hand() {
    let feasible_bad = individual(vec![9.0, 9.0], 0.0);
    let feasible_good = individual(vec![1.0, 1.0], 0.0);
    let slightly = individual(vec![0.0, 0.0], 0.1);
    let badly = individual(vec![0.0, 0.0], 2.0);
    assert!(constrained_dominates(&feasible_bad, &slightly));
    assert!(!constrained_dominates(&slightly, &feasible_bad));
    assert!(constrained_dominates(&slightly, &badly));
    assert!(!constrained_dominates(&badly, &slightly));
    assert!(constrained_dominates(&feasible_good, &feasible_bad));
    assert!(!constrained_dominates(&badly, &badly));
    let pop = select(vec![badly, feasible_bad, slightly, feasible_good], 3);
    assert_eq!(pop.rank, vec![0, 1, 2]);
    assert_eq!(pop.members[0].objectives, vec![1.0, 1.0]);
    assert_eq!(pop.members[2].violation.to_bits(), 0.1f64.to_bits());
}

/// The last front is cut by crowding distance: of five points on a line,
/// keeping 3 keeps both ends and the most isolated interior point.
#[test]
fn selection_keeps_the_least_crowded() {
    let line = [0.0, 0.1, 0.2, 0.6, 1.0];
    let pool: Vec<Individual> = line.iter().map(|&f| individual(vec![f, 1.0 - f], 0.0)).collect();
    let pop = select(pool, 3);
    let kept: Vec<f64> = pop.members.iter().map(|x| x.objectives[0]).collect();
    assert_eq!(kept, vec![0.0, 1.0, 0.6]);
}

/// SBX children stay in bounds, are symmetric about the parents' mean
/// (c1 + c2 = p1 + p2 when not clamped) and, with eta = 20, stay close to
/// the parents; discrete genes stay integer indices in their set.
#[test]
fn operators_respect_bounds_and_sets() {
    let space = SearchSpace::new(vec![
        Variable::continuous("x", 0.0, 10.0),
        Variable::discrete("lead", vec![1.0, 2.0, 5.0, 5.08, 6.35]),
    ])
    .unwrap();
    let nsga2 =
        Nsga2::new(Nsga2Settings { crossover_probability: 1.0, ..Nsga2Settings::deb2002(4, 1) })
            .unwrap();
    let mut rng = Rng::seed_from_u64(5);
    let mut crossed = 0;
    let mut near = 0;
    for _ in 0..2000 {
        let (c1, c2) = nsga2.crossover(&[4.0, 0.0], &[6.0, 4.0], &space, &mut rng);
        for c in [&c1, &c2] {
            assert!((0.0..=10.0).contains(&c[0]));
            assert!(c[1].fract() == 0.0 && (0.0..=4.0).contains(&c[1]), "{c:?}");
        }
        if c1[0].to_bits() != 4.0f64.to_bits() {
            crossed += 1;
            assert!((c1[0] + c2[0] - 10.0).abs() < 1e-12);
            let gap = (c1[0] - 4.0).abs().min((c1[0] - 6.0).abs());
            near += usize::from(gap < 0.5);
        }
        let mut g = c1.clone();
        nsga2.mutate(&mut g, 1.0, &space, &mut rng);
        assert!((0.0..=10.0).contains(&g[0]));
        assert!(g[1].fract() == 0.0 && (0.0..=4.0).contains(&g[1]), "{g:?}");
    }
    // Each variable is crossed with probability 1/2.
    assert!((800..1200).contains(&crossed), "{crossed}");
    // eta_c = 20: a child of parents 2 apart lands 0.5 or more from both
    // parents only if beta_q <= 0.5 (u below about 0.5^21 / 2) or
    // beta_q >= 1.5 (u within about 1.5^-21 of 1 / alpha's mirror), far
    // rarer than the 5 % allowed.
    assert!(near * 100 >= 95 * crossed, "{near} of {crossed}");
}

#[test]
fn settings_are_validated() {
    let d = || Nsga2Settings::deb2002(100, 10);
    assert!(Nsga2::new(d()).is_ok());
    for (s, name) in [
        (Nsga2Settings { population_size: 10, ..d() }, "population_size"),
        (Nsga2Settings { generations: 0, ..d() }, "generations"),
        (Nsga2Settings { crossover_probability: 1.5, ..d() }, "crossover_probability"),
        (
            Nsga2Settings { crossover_distribution_index: -1.0, ..d() },
            "crossover_distribution_index",
        ),
        (
            Nsga2Settings { mutation_distribution_index: f64::NAN, ..d() },
            "mutation_distribution_index",
        ),
        (Nsga2Settings { mutation_probability: Some(-0.1), ..d() }, "mutation_probability"),
        (
            Nsga2Settings { reference_point: Some(vec![1.0, f64::INFINITY]), ..d() },
            "reference_point",
        ),
    ] {
        assert!(
            matches!(Nsga2::new(s), Err(EvoOptError::InvalidSetting { setting, .. }) if setting == name),
            "{name}"
        );
    }
}
