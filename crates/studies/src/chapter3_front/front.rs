//! Pareto-front geometry of the study: dominance, the non-dominated set,
//! the charge-force staircase, its knee and the lighter-screw reading.

use super::*;

/// `a` dominates `b` (minimisation) in the first `k` coordinates.
pub(super) fn dominates(a: &[f64; 3], b: &[f64; 3], k: usize) -> bool {
    evo_opt::pareto::dominates(&a[..k], &b[..k])
}

/// Lexicographic order of two number lists.
pub(super) fn lexicographic(a: &[f64], b: &[f64]) -> std::cmp::Ordering {
    a.iter()
        .zip(b)
        .map(|(x, y)| x.total_cmp(y))
        .find(|o| o.is_ne())
        .unwrap_or_else(|| a.len().cmp(&b.len()))
}

/// The subset of `points` that no other point dominates in the first `k`
/// minimised objectives, sorted by those objectives (then the rest, then
/// the design), each design once. It depends only on the set of points,
/// not on their order.
pub(super) fn non_dominated_front(mut points: Vec<FrontPoint>, k: usize) -> Vec<FrontPoint> {
    let key = |p: &FrontPoint| {
        let m = p.objectives.minimized();
        let mut key = m[..k].to_vec();
        key.extend_from_slice(&m[k..]);
        key.extend_from_slice(&p.design);
        key
    };
    points.sort_by(|a, b| lexicographic(&key(a), &key(b)));
    points.dedup_by(|a, b| a.design == b.design);
    // Sorted lexicographically, a point can be dominated only by an earlier
    // one, and a dominated earlier point's dominator is kept before it.
    let mut front: Vec<FrontPoint> = Vec::new();
    for p in points {
        let m = p.objectives.minimized();
        if !front.iter().any(|q| dominates(&q.objectives.minimized(), &m, k)) {
            front.push(p);
        }
    }
    front
}

/// Distinct designs among `points`.
pub(super) fn distinct_designs(points: &[FrontPoint]) -> usize {
    let mut d: Vec<&Vec<f64>> = points.iter().map(|p| &p.design).collect();
    d.sort_by(|a, b| lexicographic(a, b));
    d.dedup();
    d.len()
}

/// The charge-force front sorted by increasing force: each point gains
/// more charge than every lighter one.
pub(super) fn by_increasing_force(mut front: Vec<FrontPoint>) -> Vec<FrontPoint> {
    front.sort_by(|a, b| {
        a.objectives.peak_axial_force_n.total_cmp(&b.objectives.peak_axial_force_n)
    });
    front
}

/// `q*(F)`: the design of largest charge with peak force `<= force_n` on a
/// charge-force front sorted by increasing force.
pub(super) fn best_at_force(staircase: &[FrontPoint], force_n: f64) -> Option<&FrontPoint> {
    staircase.iter().take_while(|p| p.objectives.peak_axial_force_n <= force_n).last()
}

/// The knee of a charge-force front sorted by increasing force (module
/// docs): its index and distance.
pub(super) fn knee(staircase: &[FrontPoint]) -> (usize, f64) {
    let (Some(lo), Some(hi)) = (staircase.first(), staircase.last()) else {
        return (0, 0.0);
    };
    let p = |x: &FrontPoint| (x.objectives.charge_gain_c, x.objectives.peak_axial_force_n);
    let (q_lo, f_lo) = p(lo);
    let (q_hi, f_hi) = p(hi);
    let (dq, df) = (q_hi - q_lo, f_hi - f_lo);
    if !(dq > 0.0 && df > 0.0) {
        return (0, 0.0);
    }
    // Range-scaled coordinates: the chord runs from (0, 0) to (1, 1); a
    // point above it (more charge for its force) has x > y, at distance
    // (x - y) / sqrt(2).
    let distance = |x: &FrontPoint| {
        let (q, f) = p(x);
        ((q - q_lo) / dq - (f - f_lo) / df) / std::f64::consts::SQRT_2
    };
    staircase
        .iter()
        .map(distance)
        .enumerate()
        .fold((0, 0.0), |best, c| if c.1 > best.1 { c } else { best })
}

pub(super) fn lighter_screw(
    staircase: &[FrontPoint],
    reference: String,
    reference_force_n: f64,
    fraction: f64,
) -> LighterScrew {
    let charge = |f: f64| best_at_force(staircase, f).map_or(0.0, |p| p.objectives.charge_gain_c);
    let lighter_force_n = (1.0 - fraction) * reference_force_n;
    let (q_ref, q_light) = (charge(reference_force_n), charge(lighter_force_n));
    LighterScrew {
        reference,
        reference_force_n,
        charge_at_reference_c: q_ref,
        lighter_force_n,
        charge_at_lighter_c: q_light,
        charge_cost_c: q_ref - q_light,
        charge_cost_fraction: if q_ref > 0.0 { (q_ref - q_light) / q_ref } else { 0.0 },
        lighter_design: best_at_force(staircase, lighter_force_n).cloned(),
    }
}
