//! NSGA-II against problems whose Pareto fronts are known in closed form:
//! ZDT1, ZDT2, ZDT3 (30 variables), DTLZ2 (3 objectives, 12 variables),
//! Deb's constrained CONSTR and a mixed continuous/discrete problem. Each
//! test compares the hypervolume of the front NSGA-II returns with the exact
//! hypervolume of the true front at the same reference point, derived here
//! (not computed by the code under test). Then determinism across thread
//! counts, checkpoint/resume, the observer and evaluation errors.
//!
//! Budgets: population 100, generations as stated per test, fixed seeds,
//! `Nsga2Settings::deb2002` (pc 0.9, pm 1/n, eta_c = eta_m = 20).
//!
//! References: E. Zitzler, K. Deb, L. Thiele, "Comparison of multiobjective
//! evolutionary algorithms: empirical results", Evol. Comput. 8(2), 2000
//! (ZDT); K. Deb, L. Thiele, M. Laumanns, E. Zitzler, "Scalable test problems
//! for evolutionary multiobjective optimization", 2005 (DTLZ); K. Deb,
//! *Multi-objective optimization using evolutionary algorithms*, Wiley, 2001,
//! section 14.1 (CONSTR).

use std::f64::consts::PI;
use std::ops::ControlFlow;
use std::path::PathBuf;

use evo_opt::nsga2::InvalidEvaluation;
use evo_opt::{
    Checkpoint, Evaluation, EvoOptError, FnMultiObjectiveProblem, FrontRecord,
    MultiObjectiveOptions, MultiObjectiveProblem, Nsga2, Nsga2Result, Nsga2Settings, SearchSpace,
    Variable, hypervolume,
};

fn nsga2(population: usize, generations: usize, reference: &[f64]) -> Nsga2 {
    Nsga2::new(Nsga2Settings {
        reference_point: Some(reference.to_vec()),
        ..Nsga2Settings::deb2002(population, generations)
    })
    .unwrap()
}

/// Hypervolume of the returned front, checked against the last history record.
fn front_hypervolume(r: &Nsga2Result, reference: &[f64]) -> f64 {
    let hv = hypervolume(&r.front_objectives(), reference).unwrap();
    assert_eq!(r.history.last().and_then(|h| h.hypervolume), Some(hv));
    hv
}

/// ZDT `g` over variables 2..n: `1 + 9 sum x_i / (n - 1)`.
fn zdt_g(x: &[f64]) -> f64 {
    1.0 + 9.0 * x[1..].iter().sum::<f64>() / (x.len() - 1) as f64
}

fn zdt(h: fn(f64, f64) -> f64) -> FnMultiObjectiveProblem<impl Fn(&[f64]) -> Vec<f64> + Sync> {
    FnMultiObjectiveProblem::new(
        SearchSpace::uniform(30, 0.0, 1.0).unwrap(),
        2,
        move |x: &[f64]| {
            let g = zdt_g(x);
            vec![x[0], g * h(x[0], g)]
        },
    )
}

/// Runs `problem` and returns (hypervolume, exact, ratio), printing them.
fn ratio<P: MultiObjectiveProblem>(
    name: &str,
    problem: &P,
    generations: usize,
    seed: u64,
    reference: &[f64],
    exact: f64,
) -> (Nsga2Result, f64) {
    let start = std::time::Instant::now();
    let r = nsga2(100, generations, reference)
        .minimize(problem, MultiObjectiveOptions::seeded(seed))
        .unwrap();
    let hv = front_hypervolume(&r, reference);
    eprintln!(
        "{name}: 100 x {generations}, seed {seed}: front of {} points, HV {hv:.6}, exact {exact:.6}, ratio {:.4} ({:.2} s)",
        r.front.len(),
        hv / exact,
        start.elapsed().as_secs_f64()
    );
    (r, hv / exact)
}

/// ZDT1: front `f2 = 1 - sqrt(f1)`, f1 in [0, 1]; with reference (1, 1),
/// HV = int_0^1 sqrt(f1) df1 = 2/3. 250 generations (Deb et al. 2002's
/// 25 000 evaluations).
#[test]
fn zdt1_front() {
    let exact = 2.0 / 3.0;
    let (r, q) = ratio("ZDT1", &zdt(|f1, g| 1.0 - (f1 / g).sqrt()), 250, 1, &[1.0, 1.0], exact);
    // Measured 0.990 (seed 1); 100 points cannot reach 1 (the staircase
    // between them is lost), so the margin is 2 %.
    assert!(q > 0.98 && q <= 1.0, "ratio {q}");
    assert!(r.front.len() >= 90, "{}", r.front.len());
    // Every front point is close to the true front (g close to 1).
    for s in &r.front {
        assert!(s.objectives[1] - (1.0 - s.objectives[0].sqrt()) < 0.01, "{:?}", s.objectives);
    }
}

/// ZDT2: front `f2 = 1 - f1^2`; HV w.r.t. (1, 1) = int_0^1 f1^2 df1 = 1/3.
#[test]
fn zdt2_front() {
    let exact = 1.0 / 3.0;
    let (_, q) = ratio("ZDT2", &zdt(|f1, g| 1.0 - (f1 / g).powi(2)), 250, 1, &[1.0, 1.0], exact);
    // Measured 0.979 (seed 1): margin 3 %.
    assert!(q > 0.97 && q <= 1.0, "ratio {q}");
}

/// ZDT3's front function `h(f1) = 1 - sqrt(f1) - f1 sin(10 pi f1)` and its
/// antiderivative `H`: d/dx [x cos(a x) / a - sin(a x) / a^2] = -x sin(a x).
fn zdt3_h(x: f64) -> f64 {
    1.0 - x.sqrt() - x * (10.0 * PI * x).sin()
}
fn zdt3_antiderivative(x: f64) -> f64 {
    let a = 10.0 * PI;
    x - 2.0 / 3.0 * x.powf(1.5) + x * (a * x).cos() / a - (a * x).sin() / (a * a)
}
fn zdt3_dh(x: f64) -> f64 {
    let a = 10.0 * PI;
    -0.5 / x.sqrt() - (a * x).sin() - a * x * (a * x).cos()
}

fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let flo = f(lo) > 0.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (f(mid) > 0.0) == flo {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Exact HV of ZDT3's front w.r.t. (1, 1). The attained set is bounded by
/// the running minimum `m(x) = min_{t <= x} h(t)`, so HV = int_0^1 (1 - m).
/// `m` equals `h` on the front's pieces `[a_k, b_k]` (b_k a local minimum of
/// `h` below all earlier values; a_k where the descending `h` crosses the
/// previous minimum) and is constant in the gaps. Local minima and maxima
/// come from sign changes of `h'` on a grid of 10^5 cells, refined by
/// bisection; the pieces integrate in closed form through `H`.
/// Returns (HV, pieces).
fn zdt3_exact() -> (f64, Vec<(f64, f64)>) {
    let cells = 100_000;
    let mut minima = Vec::new();
    let mut maxima = Vec::new();
    for i in 1..cells {
        let (x0, x1) = (i as f64 / cells as f64, (i + 1) as f64 / cells as f64);
        let (d0, d1) = (zdt3_dh(x0), zdt3_dh(x1));
        if d0 < 0.0 && d1 >= 0.0 {
            minima.push(bisect(zdt3_dh, x0, x1));
        } else if d0 > 0.0 && d1 <= 0.0 {
            maxima.push(bisect(zdt3_dh, x0, x1));
        }
    }
    let mut pieces: Vec<(f64, f64)> = Vec::new();
    let mut level = 1.0; // m(0) = h(0) = 1, and h decreases from x = 0
    let mut end_of_last = 0.0;
    let mut hv = 0.0;
    for &b in &minima {
        let hb = zdt3_h(b);
        if hb >= level {
            continue;
        }
        let a = if pieces.is_empty() {
            0.0
        } else {
            // h falls monotonically from the last local maximum before b.
            let peak = *maxima.iter().rev().find(|&&m| m < b).unwrap();
            let a = bisect(|x| zdt3_h(x) - level, peak, b);
            hv += (1.0 - level) * (a - end_of_last);
            a
        };
        hv += (b - a) - (zdt3_antiderivative(b) - zdt3_antiderivative(a));
        pieces.push((a, b));
        level = hb;
        end_of_last = b;
    }
    hv += (1.0 - level) * (1.0 - end_of_last);
    (hv, pieces)
}

/// The ZDT3 derivation checked twice: its pieces match the published
/// disconnected Pareto-optimal ranges of f1 (to 1e-8), and a Riemann sum of
/// `1 - running min of h` on 2 * 10^6 cells agrees to 1e-5.
#[test]
fn zdt3_exact_hypervolume_is_derived_correctly() {
    let (hv, pieces) = zdt3_exact();
    let published = [
        (0.0, 0.083_001_534_9),
        (0.182_228_728_0, 0.257_762_363_4),
        (0.409_313_674_8, 0.453_882_104_1),
        (0.618_396_794_4, 0.652_511_703_8),
        (0.823_331_798_3, 0.851_832_865_4),
    ];
    assert_eq!(pieces.len(), published.len(), "{pieces:?}");
    for ((a, b), (pa, pb)) in pieces.iter().zip(published) {
        assert!((a - pa).abs() < 1e-8 && (b - pb).abs() < 1e-8, "{pieces:?}");
    }
    let n = 2_000_000;
    let mut running = f64::INFINITY;
    let mut sum = 0.0;
    for i in 0..n {
        let x = (i as f64 + 0.5) / n as f64;
        running = running.min(zdt3_h(x));
        sum += (1.0 - running) / n as f64;
    }
    assert!((sum - hv).abs() < 1e-5, "{sum} vs {hv}");
}

/// ZDT3 (disconnected front) against its exact hypervolume.
#[test]
fn zdt3_front() {
    let (exact, _) = zdt3_exact();
    let problem = zdt(|f1, g| 1.0 - (f1 / g).sqrt() - f1 / g * (10.0 * PI * f1).sin());
    let (_, q) = ratio("ZDT3", &problem, 250, 1, &[1.0, 1.0], exact);
    // Measured 0.996 (seed 1): margin 1 %.
    assert!(q > 0.99 && q <= 1.0, "ratio {q}");
}

fn dtlz2() -> FnMultiObjectiveProblem<impl Fn(&[f64]) -> Vec<f64> + Sync> {
    FnMultiObjectiveProblem::new(SearchSpace::uniform(12, 0.0, 1.0).unwrap(), 3, |x: &[f64]| {
        let g: f64 = x[2..].iter().map(|v| (v - 0.5).powi(2)).sum();
        let (a, b) = (x[0] * PI / 2.0, x[1] * PI / 2.0);
        vec![(1.0 + g) * a.cos() * b.cos(), (1.0 + g) * a.cos() * b.sin(), (1.0 + g) * a.sin()]
    })
}

/// DTLZ2 with 3 objectives and 12 variables (k = 10): the front is the
/// positive octant of the unit sphere, so with reference (1, 1, 1) the
/// dominated volume is the unit cube minus the octant of the unit ball,
/// 1 - pi / 6.
#[test]
fn dtlz2_front() {
    let problem = dtlz2();
    let exact = 1.0 - PI / 6.0;
    let (r, q) = ratio("DTLZ2", &problem, 250, 1, &[1.0, 1.0, 1.0], exact);
    // Measured 0.782 (seed 1). The reference point touches the front's
    // corners, so much of the volume lies in thin gaps between points: a
    // uniform lattice of 105 points on the octant (Das-Dennis, 13
    // divisions, projected on the sphere) reaches only 0.878 here, and
    // NSGA-II's crowding distance spreads points less evenly in 3 objectives.
    // Margin: ratio above 0.75.
    assert!(q > 0.75 && q <= 1.0, "ratio {q}");
    // Convergence: every point within 5 % of the unit sphere (1 + g), the
    // mean within 1 %.
    let norms: Vec<f64> =
        r.front.iter().map(|s| s.objectives.iter().map(|f| f * f).sum::<f64>().sqrt()).collect();
    assert!(norms.iter().all(|n| (1.0 - 1e-12..1.05).contains(n)), "{norms:?}");
    let mean = norms.iter().sum::<f64>() / norms.len() as f64;
    assert!(mean < 1.01, "{mean}");
}

/// Deb's CONSTR: f1 = x1, f2 = (1 + x2) / x1, x1 in [0.1, 1], x2 in [0, 5],
/// subject to x2 + 9 x1 >= 6 and -x2 + 9 x1 >= 1. To make some evaluations
/// fail as a diverged simulation would, the objectives are NaN for x1 < 0.2
/// and f2 is +inf for x2 > 4.5; both regions hold no Pareto-optimal point
/// (below).
struct Constr;

impl MultiObjectiveProblem for Constr {
    type Error = std::convert::Infallible;
    fn space(&self) -> &SearchSpace {
        static SPACE: std::sync::OnceLock<SearchSpace> = std::sync::OnceLock::new();
        SPACE.get_or_init(|| {
            SearchSpace::new(vec![
                Variable::continuous("x1", 0.1, 1.0),
                Variable::continuous("x2", 0.0, 5.0),
            ])
            .unwrap()
        })
    }
    fn objective_count(&self) -> usize {
        2
    }
    fn evaluate(&self, x: &[f64]) -> Result<Evaluation, Self::Error> {
        let (x1, x2) = (x[0], x[1]);
        let objectives = if x1 < 0.2 {
            vec![f64::NAN, f64::NAN]
        } else if x2 > 4.5 {
            vec![x1, f64::INFINITY]
        } else {
            vec![x1, (1.0 + x2) / x1]
        };
        // g_j <= 0 form, the first scaled by its right-hand side 6.
        Ok(Evaluation::with_constraints(
            objectives,
            &[(6.0 - x2 - 9.0 * x1) / 6.0, 1.0 + x2 - 9.0 * x1],
        ))
    }
}

/// CONSTR's front: for a given f1 = x1 the smallest f2 takes the smallest
/// feasible x2 = max(0, 6 - 9 x1), which satisfies the second constraint iff
/// x1 >= 7/18. So f2 = 7 / f1 - 9 on [7/18, 2/3] (x2 = 6 - 9 x1 in [0, 2.5])
/// and f2 = 1 / f1 on [2/3, 1] (x2 = 0); f2 runs from 9 down to 1. With
/// reference (1, 10):
/// HV = int_{7/18}^{2/3} (19 - 7/f) df + int_{2/3}^1 (10 - 1/f) df
///    = 19 (5/18) - 7 ln(12/7) + 10/3 - ln(3/2).
#[test]
fn constr_front_is_approached_from_infeasible_starts() {
    let exact = 19.0 * 5.0 / 18.0 - 7.0 * (12.0_f64 / 7.0).ln() + 10.0 / 3.0 - 1.5_f64.ln();
    let (r, q) = ratio("CONSTR", &Constr, 250, 3, &[1.0, 10.0], exact);
    // Measured 0.992 (seed 3): margin 2 %.
    assert!(q > 0.98 && q <= 1.0, "ratio {q}");
    let first = &r.history[0];
    assert!(first.nan > 0 && first.infeasible > first.nan, "{first:?}");
    for s in &r.front {
        assert_eq!(s.constraint_violation.to_bits(), 0.0f64.to_bits());
        let (x1, x2) = (s.values[0], s.values[1]);
        assert!(x2 + 9.0 * x1 >= 6.0 && 9.0 * x1 - x2 >= 1.0, "{:?}", s.values);
        // Near the front: within 0.01 of a point of the true front in the
        // distance max(|d f1|, |d f2| / 8) (f1 spans 0.61 and f2 spans 8 on
        // the front), the true front sampled at 20 001 values of f1.
        let distance = (0..=20_000)
            .map(|i| {
                let f1 = 7.0 / 18.0 + (1.0 - 7.0 / 18.0) * f64::from(i) / 20_000.0;
                let f2 = if f1 < 2.0 / 3.0 { 7.0 / f1 - 9.0 } else { 1.0 / f1 };
                (s.objectives[0] - f1).abs().max((s.objectives[1] - f2).abs() / 8.0)
            })
            .fold(f64::INFINITY, f64::min);
        assert!(distance < 0.01, "{:?} is {distance} from the front", s.objectives);
    }
    // Failed evaluations are infeasible members, never in the front.
    assert!(r.population.iter().all(|s| s.objectives.iter().all(|f| !f.is_nan())));
}

const LEADS: [f64; 10] = [1.0, 1.25, 2.0, 2.5, 3.0, 4.0, 5.0, 5.08, 6.0, 6.35];

fn mixed() -> FnMultiObjectiveProblem<impl Fn(&[f64]) -> Vec<f64> + Sync> {
    let space = SearchSpace::new(vec![
        Variable::continuous("x", -1.0, 3.0),
        Variable::discrete("lead_mm_per_rev", LEADS.to_vec()),
    ])
    .unwrap();
    FnMultiObjectiveProblem::new(space, 2, |v: &[f64]| {
        assert!(LEADS.iter().any(|l| l.to_bits() == v[1].to_bits()), "lead {}", v[1]);
        vec![v[0] * v[0], (v[0] - 2.0).powi(2) + (v[1] - 5.08).powi(2)]
    })
}

/// Mixed variables: x in [-1, 3] and a ballscrew lead from the thesis' set;
/// f1 = x^2, f2 = (x - 2)^2 + (lead - 5.08)^2. For any x the lead 5.08 is
/// strictly better in f2 and equal in f1, so every Pareto-optimal point has
/// lead 5.08 (60 generations), and the front is Schaffer's, f2 = (sqrt(f1) - 2)^2 on
/// f1 in [0, 4]: HV w.r.t. (4, 4) = int_0^4 (4 sqrt(f) - f) df = 40/3.
#[test]
fn mixed_variables_find_the_best_lead() {
    let problem = mixed();
    let (r, q) = ratio("mixed", &problem, 60, 2, &[4.0, 4.0], 40.0 / 3.0);
    // Measured 0.994 (seed 2): margin 1 %.
    assert!(q > 0.99 && q <= 1.0, "ratio {q}");
    // In a finite population a near miss (lead 5.0, f2 worse by 0.0064) can
    // be non-dominated where no 5.08 point has a close enough x. Most of the
    // front has the best lead, the others only the nearest value, and the
    // best-lead points alone hold the hypervolume.
    let best: Vec<Vec<f64>> = r
        .front
        .iter()
        .filter(|s| s.values[1].to_bits() == 5.08f64.to_bits())
        .map(|s| s.objectives.clone())
        .collect();
    assert!(best.len() * 100 >= 85 * r.front.len(), "{} of {}", best.len(), r.front.len());
    assert!(
        r.front.iter().all(|s| [5.0f64, 5.08].iter().any(|l| l.to_bits() == s.values[1].to_bits()))
    );
    let hv_best = hypervolume(&best, &[4.0, 4.0]).unwrap();
    assert!(hv_best / (40.0 / 3.0) > 0.99, "{hv_best}");
}

fn small_zdt1() -> impl MultiObjectiveProblem {
    zdt(|f1, g| 1.0 - (f1 / g).sqrt())
}

/// Serial, 1-thread and 4-thread runs are bit-identical (compared through
/// their JSON, which distinguishes every bit, including the sign of zero).
#[test]
fn results_do_not_depend_on_thread_count() {
    let problem = small_zdt1();
    let opt = nsga2(40, 30, &[1.0, 1.0]);
    let in_pool = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| opt.minimize(&problem, MultiObjectiveOptions::seeded(9)).unwrap())
    };
    let serial = opt
        .minimize(
            &problem,
            MultiObjectiveOptions { parallel: false, ..MultiObjectiveOptions::seeded(9) },
        )
        .unwrap();
    let one = in_pool(1);
    let four = in_pool(4);
    let json = |r: &Nsga2Result| serde_json::to_string(r).unwrap();
    assert_eq!(json(&serial), json(&one));
    assert_eq!(json(&one), json(&four));
    assert_eq!(one, four);
    let other = opt.minimize(&problem, MultiObjectiveOptions::seeded(10)).unwrap();
    assert_ne!(one.history, other.history);
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("evo-opt-nsga2-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// A run stopped at generation 7 and resumed from its checkpoint equals the
/// uninterrupted run bit for bit, on CONSTR (so +inf violations and
/// objectives go through the file); resuming the finished run evaluates
/// nothing; no temporary file is left.
#[test]
fn resume_is_bit_identical() {
    let opt = nsga2(24, 20, &[1.0, 10.0]);
    let whole = opt.minimize(&Constr, MultiObjectiveOptions::seeded(5)).unwrap();
    assert!(whole.infeasible_evaluations() > 0);
    let path = scratch("constr.json");
    let cp = Checkpoint { path: path.clone(), every_generations: 3 };
    let mut stopper = |r: &FrontRecord| {
        if r.generation == 7 { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
    };
    let first = opt
        .minimize(
            &Constr,
            MultiObjectiveOptions {
                checkpoint: Some(cp.clone()),
                observer: Some(&mut stopper),
                ..MultiObjectiveOptions::seeded(5)
            },
        )
        .unwrap();
    assert!(first.stopped_early);
    assert_eq!(first.generations, 7);
    let mut seen = Vec::new();
    let mut watcher = |r: &FrontRecord| {
        seen.push(r.generation);
        ControlFlow::Continue(())
    };
    let resumed = opt
        .minimize(
            &Constr,
            MultiObjectiveOptions {
                checkpoint: Some(cp.clone()),
                observer: Some(&mut watcher),
                ..MultiObjectiveOptions::seeded(5)
            },
        )
        .unwrap();
    assert_eq!(seen, (8..=20).collect::<Vec<_>>());
    let json = |r: &Nsga2Result| serde_json::to_string(r).unwrap();
    assert_eq!(json(&resumed), json(&whole));
    assert_eq!(resumed, whole);
    let again = opt
        .minimize(
            &Constr,
            MultiObjectiveOptions {
                checkpoint: Some(cp.clone()),
                ..MultiObjectiveOptions::seeded(5)
            },
        )
        .unwrap();
    assert_eq!(json(&again), json(&whole));
    let leftovers: Vec<_> = std::fs::read_dir(path.parent().unwrap())
        .unwrap()
        .filter_map(Result::ok)
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");

    // Another seed, other settings or another problem are refused.
    let refused = |e: EvoOptError, word: &str| {
        assert!(
            matches!(&e, EvoOptError::Checkpoint { reason, .. } if reason.contains(word)),
            "{e}"
        );
    };
    let e = opt
        .minimize(
            &Constr,
            MultiObjectiveOptions {
                checkpoint: Some(cp.clone()),
                ..MultiObjectiveOptions::seeded(6)
            },
        )
        .unwrap_err();
    refused(e, "seed");
    let e = nsga2(28, 20, &[1.0, 10.0])
        .minimize(
            &Constr,
            MultiObjectiveOptions {
                checkpoint: Some(cp.clone()),
                ..MultiObjectiveOptions::seeded(5)
            },
        )
        .unwrap_err();
    refused(e, "settings");
    let other = FnMultiObjectiveProblem::new(Constr.space().clone(), 2, |x: &[f64]| x.to_vec());
    let e = opt
        .minimize(
            &other,
            MultiObjectiveOptions { checkpoint: Some(cp), ..MultiObjectiveOptions::seeded(5) },
        )
        .unwrap_err();
    refused(e, "problem tag");
}

/// Evaluation errors abort with the failing candidate and a typed source.
#[test]
fn evaluation_errors_are_typed() {
    #[derive(Debug, thiserror::Error)]
    #[error("missing data file")]
    struct Missing;
    struct Failing;
    impl MultiObjectiveProblem for Failing {
        type Error = Missing;
        fn space(&self) -> &SearchSpace {
            Constr.space()
        }
        fn objective_count(&self) -> usize {
            2
        }
        fn evaluate(&self, x: &[f64]) -> Result<Evaluation, Missing> {
            if x[0] > 0.9 { Err(Missing) } else { Ok(Evaluation::feasible(vec![x[0], x[1]])) }
        }
    }
    let opt = nsga2(40, 5, &[1.0, 10.0]);
    let source_of = |e: &EvoOptError| match e {
        EvoOptError::Objectives { generation: 0, source, .. } => source.to_string(),
        other => panic!("{other}"),
    };
    let e = opt.minimize(&Failing, MultiObjectiveOptions::seeded(1)).unwrap_err();
    assert!(
        matches!(&e, EvoOptError::Objectives { source, .. } if source.downcast_ref::<Missing>().is_some())
    );
    assert_eq!(source_of(&e), "missing data file");

    let wrong_count =
        FnMultiObjectiveProblem::new(Constr.space().clone(), 2, |x: &[f64]| vec![x[0]]);
    let e = opt.minimize(&wrong_count, MultiObjectiveOptions::seeded(1)).unwrap_err();
    assert!(matches!(&e, EvoOptError::Objectives { candidate: 0, source, .. }
        if source.downcast_ref::<InvalidEvaluation>() == Some(&InvalidEvaluation::ObjectiveCount { expected: 2, found: 1 })));

    let unbounded = FnMultiObjectiveProblem::new(Constr.space().clone(), 2, |x: &[f64]| {
        vec![x[0], if x[1] > 4.0 { f64::NEG_INFINITY } else { x[1] }]
    });
    let e = opt.minimize(&unbounded, MultiObjectiveOptions::seeded(1)).unwrap_err();
    assert!(matches!(&e, EvoOptError::Objectives { source, .. }
        if source.downcast_ref::<InvalidEvaluation>() == Some(&InvalidEvaluation::UnboundedObjective { objective: 1 })));

    // A reference point of the wrong length is a setting error.
    let e = nsga2(40, 5, &[1.0, 1.0, 1.0])
        .minimize(&Constr, MultiObjectiveOptions::seeded(1))
        .unwrap_err();
    assert!(matches!(e, EvoOptError::InvalidSetting { setting: "reference_point", .. }), "{e}");
}

/// The observer sees generations 0, 1, 2 and stops the run; initial
/// candidates are in generation 0.
#[test]
fn observer_and_initial_candidates() {
    let problem = small_zdt1();
    let mut seen = Vec::new();
    let mut obs = |r: &FrontRecord| {
        seen.push(r.generation);
        if r.generation == 2 { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
    };
    let mut optimum = vec![0.0; 30];
    optimum[0] = 0.25;
    let r = nsga2(20, 50, &[1.0, 1.0])
        .minimize(
            &problem,
            MultiObjectiveOptions {
                observer: Some(&mut obs),
                initial_candidates: vec![optimum],
                ..MultiObjectiveOptions::seeded(1)
            },
        )
        .unwrap();
    assert!(r.stopped_early);
    assert_eq!(r.generations, 2);
    assert_eq!(seen, vec![0, 1, 2]);
    assert_eq!(r.evaluations, 60);
    // The seeded point (0.25, 0.5) is Pareto-optimal, so nothing dominates
    // it, and after 2 generations the first front is far smaller than the
    // population, so crowding cannot drop it: it is in the front.
    assert!(r.front.iter().any(|s| s.objectives == vec![0.25, 0.5]), "{:?}", r.front_objectives());
}

/// The hypervolume ratios of the front tests over seeds 1 to 10, for
/// `docs/evo-opt-benchmarks.md`:
/// `cargo test --release -p evo-opt --test nsga2_fronts -- --ignored --nocapture`.
#[test]
#[ignore = "a measurement (10 seeds x 6 problems), run on demand"]
fn ratios_over_seeds() {
    fn summary(name: &str, mut qs: Vec<f64>) {
        qs.sort_by(f64::total_cmp);
        eprintln!(
            "| {name} | {:.4} | {:.4} | {:.4} |",
            qs[0],
            0.5 * (qs[4] + qs[5]),
            qs[qs.len() - 1]
        );
        assert!(qs.iter().all(|q| *q > 0.0 && *q <= 1.0));
    }
    let seeds = 1..=10u64;
    let zdt1 = zdt(|f1, g| 1.0 - (f1 / g).sqrt());
    let zdt2 = zdt(|f1, g| 1.0 - (f1 / g).powi(2));
    let zdt3 = zdt(|f1, g| 1.0 - (f1 / g).sqrt() - f1 / g * (10.0 * PI * f1).sin());
    let (zdt3_hv, _) = zdt3_exact();
    let constr_hv = 19.0 * 5.0 / 18.0 - 7.0 * (12.0_f64 / 7.0).ln() + 10.0 / 3.0 - 1.5_f64.ln();
    let (dtlz2, mixed) = (dtlz2(), mixed());
    let mut rows: Vec<(&str, Vec<f64>)> = Vec::new();
    let run = |name, p: &dyn Fn(u64) -> f64| (name, seeds.clone().map(p).collect::<Vec<f64>>());
    rows.push(run("ZDT1 (100 x 250)", &|s| ratio("ZDT1", &zdt1, 250, s, &[1.0, 1.0], 2.0 / 3.0).1));
    rows.push(run("ZDT2 (100 x 250)", &|s| ratio("ZDT2", &zdt2, 250, s, &[1.0, 1.0], 1.0 / 3.0).1));
    rows.push(run("ZDT3 (100 x 250)", &|s| ratio("ZDT3", &zdt3, 250, s, &[1.0, 1.0], zdt3_hv).1));
    rows.push(run("DTLZ2 (100 x 250)", &|s| {
        ratio("DTLZ2", &dtlz2, 250, s, &[1.0; 3], 1.0 - PI / 6.0).1
    }));
    rows.push(run("CONSTR (100 x 250)", &|s| {
        ratio("CONSTR", &Constr, 250, s, &[1.0, 10.0], constr_hv).1
    }));
    rows.push(run("mixed (100 x 60)", &|s| {
        ratio("mixed", &mixed, 60, s, &[4.0, 4.0], 40.0 / 3.0).1
    }));
    eprintln!("| problem | min | median | max |\n|---|---|---|---|");
    for (name, qs) in rows {
        summary(name, qs);
    }
}
