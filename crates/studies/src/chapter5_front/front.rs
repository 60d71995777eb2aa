//! Pareto geometry of the Chapter V front: dominance, the sorted
//! non-dominated set of an archive, and the ideal point.

use super::FrontPoint;
use super::output::ExtremeOut;

/// `a` dominates `b` (all objectives minimised): no worse in every one and
/// better in at least one.
#[must_use]
pub fn dominates(a: &[f64; 3], b: &[f64; 3]) -> bool {
    evo_opt::pareto::dominates(a, b)
}

/// Lexicographic order of two number lists (`total_cmp`).
fn lexicographic(a: &[f64], b: &[f64]) -> std::cmp::Ordering {
    a.iter()
        .zip(b)
        .map(|(x, y)| x.total_cmp(y))
        .find(|o| o.is_ne())
        .unwrap_or_else(|| a.len().cmp(&b.len()))
}

/// Sorts `points` by objectives, then gains, and keeps each gain vector
/// once: the archive's canonical order, independent of evaluation order.
pub(crate) fn canonical(points: &mut Vec<FrontPoint>) {
    points.sort_by(|a, b| {
        lexicographic(&a.objectives, &b.objectives).then_with(|| lexicographic(&a.gains, &b.gains))
    });
    points.dedup_by(|a, b| a.gains == b.gains);
}

/// The points of `points` that no other dominates, in the canonical order
/// (sorted by objectives, then gains, each gain vector once); it depends
/// only on the set of points.
#[must_use]
pub fn non_dominated(mut points: Vec<FrontPoint>) -> Vec<FrontPoint> {
    canonical(&mut points);
    // Sorted lexicographically, a point can be dominated only by an earlier
    // one, and an earlier dominated point's dominator is kept before it.
    let mut front: Vec<FrontPoint> = Vec::new();
    for p in points {
        if !front.iter().any(|q| dominates(&q.objectives, &p.objectives)) {
            front.push(p);
        }
    }
    front
}

/// Each objective's minimum over `points` (`+inf` for none).
pub(crate) fn ideal(points: &[FrontPoint]) -> [f64; 3] {
    let mut out = [f64::INFINITY; 3];
    for p in points {
        for (o, v) in out.iter_mut().zip(p.objectives) {
            *o = o.min(v);
        }
    }
    out
}

/// For each objective, the front point that minimises it (ties: the
/// first in canonical order).
pub(crate) fn extremes(front: &[FrontPoint]) -> Vec<ExtremeOut> {
    (0..3)
        .filter_map(|k| {
            front.iter().min_by(|a, b| a.objectives[k].total_cmp(&b.objectives[k])).map(|p| {
                ExtremeOut {
                    minimised: super::OBJECTIVE_NAMES[k].to_owned(),
                    objectives: p.objectives,
                    q3_rms_rad: p.detail[0],
                    q4_rms_rad: p.detail[1],
                    delta_e3_j: p.detail[2],
                    weighted_cost: p.cost(),
                }
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(o: [f64; 3], g: f64) -> FrontPoint {
        FrontPoint { gains: vec![g], objectives: o, detail: [0.0; 4] }
    }

    #[test]
    fn the_front_of_hand_made_points() {
        // (1,1,1) dominates (2,2,2) and (1,1,2); (0,5,5) and (5,0,5) are
        // incomparable with it; (1,1,1) appears twice with the same gains.
        let points = vec![
            p([2.0, 2.0, 2.0], 1.0),
            p([0.0, 5.0, 5.0], 2.0),
            p([1.0, 1.0, 1.0], 3.0),
            p([5.0, 0.0, 5.0], 4.0),
            p([1.0, 1.0, 2.0], 5.0),
            p([1.0, 1.0, 1.0], 3.0),
        ];
        let front = non_dominated(points.clone());
        let g: Vec<f64> = front.iter().map(|q| q.gains[0]).collect();
        assert_eq!(g, vec![2.0, 3.0, 4.0]);
        let mut reversed = points;
        reversed.reverse();
        assert_eq!(non_dominated(reversed), front);
        assert_eq!(ideal(&front).map(f64::to_bits), [0.0, 0.0, 1.0].map(f64::to_bits));
        assert!(dominates(&[1.0, 1.0, 1.0], &[1.0, 1.0, 2.0]));
        assert!(!dominates(&[1.0, 1.0, 1.0], &[1.0, 1.0, 1.0]));
    }
}
