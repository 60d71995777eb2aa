//! Pareto dominance for minimisation: dominance tests, non-dominated
//! filtering, fast non-dominated sorting and crowding distance.
//!
//! A point `a` *dominates* `b` when `a` is no worse in every objective and
//! strictly better in at least one (all objectives minimised). Two equal
//! points do not dominate each other.
//!
//! [`non_dominated_sort`] and [`crowding_distance`] are the two building
//! blocks of NSGA-II (Deb et al. 2002, sections III-A and III-B); they are
//! public so that a front found by any method can be ranked and thinned the
//! same way.
//!
//! # Example
//! ```
//! use evo_opt::pareto::{dominates, non_dominated, non_dominated_sort};
//! let points = vec![vec![1.0, 4.0], vec![2.0, 2.0], vec![3.0, 3.0], vec![4.0, 1.0]];
//! assert!(dominates(&points[1], &points[2]));
//! assert_eq!(non_dominated(&points), vec![0, 1, 3]);
//! assert_eq!(non_dominated_sort(&points), vec![vec![0, 1, 3], vec![2]]);
//! ```
//!
//! # References
//! - K. Deb, A. Pratap, S. Agarwal, T. Meyarivan, "A fast and elitist
//!   multiobjective genetic algorithm: NSGA-II", IEEE Trans. Evol. Comput.
//!   6(2), 2002, pp. 182-197.

/// `true` if `a` Pareto-dominates `b` (minimisation): `a[k] <= b[k]` for
/// every objective and `a[k] < b[k]` for at least one. NaN compares false,
/// so a point with a NaN neither dominates nor is dominated through that
/// objective.
#[must_use]
pub fn dominates(a: &[f64], b: &[f64]) -> bool {
    let mut strictly = false;
    for (x, y) in a.iter().zip(b) {
        if x > y || x.is_nan() || y.is_nan() {
            return false;
        }
        if x < y {
            strictly = true;
        }
    }
    strictly
}

/// Indices, in increasing order, of the points that no other point
/// dominates. Duplicated points are all kept.
#[must_use]
pub fn non_dominated(points: &[Vec<f64>]) -> Vec<usize> {
    (0..points.len()).filter(|&i| !points.iter().any(|q| dominates(q, &points[i]))).collect()
}

/// Fast non-dominated sorting (Deb et al. 2002, section III-A) of `points`:
/// front 0 holds the non-dominated points, front 1 those dominated only by
/// front 0, and so on. Each front lists indices in increasing order.
#[must_use]
pub fn non_dominated_sort(points: &[Vec<f64>]) -> Vec<Vec<usize>> {
    sort_by_dominance(points.len(), |i, j| dominates(&points[i], &points[j]))
}

/// Fast non-dominated sorting over any dominance relation `dom(i, j)`
/// ("`i` dominates `j`"), which must be irreflexive and asymmetric. Each
/// front lists indices in increasing order, so the result depends only on
/// the relation, not on iteration details.
pub(crate) fn sort_by_dominance(n: usize, dom: impl Fn(usize, usize) -> bool) -> Vec<Vec<usize>> {
    let mut dominated_by_count = vec![0usize; n];
    let mut dominates_list: Vec<Vec<usize>> = vec![Vec::new(); n];
    for i in 0..n {
        for j in (i + 1)..n {
            if dom(i, j) {
                dominates_list[i].push(j);
                dominated_by_count[j] += 1;
            } else if dom(j, i) {
                dominates_list[j].push(i);
                dominated_by_count[i] += 1;
            }
        }
    }
    let mut fronts = Vec::new();
    let mut current: Vec<usize> = (0..n).filter(|&i| dominated_by_count[i] == 0).collect();
    while !current.is_empty() {
        let mut next = Vec::new();
        for &i in &current {
            for &j in &dominates_list[i] {
                dominated_by_count[j] -= 1;
                if dominated_by_count[j] == 0 {
                    next.push(j);
                }
            }
        }
        next.sort_unstable();
        fronts.push(std::mem::replace(&mut current, next));
    }
    fronts
}

/// Crowding distance (Deb et al. 2002, section III-B) of the members of one
/// front, in the order of `front` (indices into `points`).
///
/// For every objective the front is sorted by that objective (stable, so ties
/// keep the order of `front`); the two extreme members get `+inf`, and each
/// other member adds the normalised gap between its two neighbours,
/// `(f[next] - f[previous]) / (f_max - f_min)`. An objective whose range over
/// the front is zero or not finite (infeasible members may carry `+inf`)
/// contributes nothing. Fronts of one or two members are all `+inf`.
#[must_use]
#[expect(
    clippy::needless_range_loop,
    reason = "k is the objective index into every point, not an index into one slice"
)]
pub fn crowding_distance(points: &[Vec<f64>], front: &[usize]) -> Vec<f64> {
    let n = front.len();
    if n <= 2 {
        return vec![f64::INFINITY; n];
    }
    let objectives = points[front[0]].len();
    let mut distance = vec![0.0; n];
    let mut order: Vec<usize> = (0..n).collect();
    let mut column = vec![0.0; n];
    for k in 0..objectives {
        for (c, &i) in column.iter_mut().zip(front) {
            *c = points[i][k];
        }
        order.sort_by(|&a, &b| column[a].total_cmp(&column[b]));
        let lo = column[order[0]];
        let hi = column[order[n - 1]];
        let range = hi - lo;
        if !(range.is_finite() && range > 0.0) {
            continue;
        }
        distance[order[0]] = f64::INFINITY;
        distance[order[n - 1]] = f64::INFINITY;
        for w in 1..n - 1 {
            let gap = column[order[w + 1]] - column[order[w - 1]];
            distance[order[w]] += gap / range;
        }
    }
    distance
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dominance_is_strict_in_one_objective() {
        assert!(dominates(&[1.0, 2.0], &[1.0, 3.0]));
        assert!(!dominates(&[1.0, 2.0], &[1.0, 2.0]));
        assert!(!dominates(&[1.0, 3.0], &[2.0, 2.0]));
        assert!(!dominates(&[f64::NAN, 0.0], &[1.0, 1.0]));
        assert!(!dominates(&[0.0, 0.0], &[f64::NAN, 1.0]));
        assert!(dominates(&[0.0, 0.0, 0.0], &[0.0, 0.0, f64::INFINITY]));
    }

    /// Hand-sorted set: (1,5) (2,3) (4,1) are mutually non-dominated; (3,4)
    /// is dominated by (2,3) only; (5,5) by everything before it; (2,3)
    /// appears twice and both copies are in front 0.
    #[test]
    fn fronts_by_hand() {
        let p = vec![
            vec![5.0, 5.0],
            vec![2.0, 3.0],
            vec![3.0, 4.0],
            vec![1.0, 5.0],
            vec![4.0, 1.0],
            vec![2.0, 3.0],
        ];
        assert_eq!(non_dominated_sort(&p), vec![vec![1, 3, 4, 5], vec![2], vec![0]]);
        assert_eq!(non_dominated(&p), vec![1, 3, 4, 5]);
    }

    /// Five points on the line f2 = 4 - f1 at f1 = 0, 1, 1.5, 3, 4 (given out
    /// of order): ends +inf, interior (f[next] - f[prev]) / 4 per objective,
    /// twice (both objectives have range 4).
    #[test]
    fn crowding_by_hand() {
        let p =
            vec![vec![1.5, 2.5], vec![0.0, 4.0], vec![4.0, 0.0], vec![1.0, 3.0], vec![3.0, 1.0]];
        let d = crowding_distance(&p, &[0, 1, 2, 3, 4]);
        assert!(d[1].is_infinite() && d[2].is_infinite(), "{d:?}");
        assert!((d[3] - 2.0 * (1.5 - 0.0) / 4.0).abs() < 1e-15, "{d:?}");
        assert!((d[0] - 2.0 * (3.0 - 1.0) / 4.0).abs() < 1e-15, "{d:?}");
        assert!((d[4] - 2.0 * (4.0 - 1.5) / 4.0).abs() < 1e-15, "{d:?}");
        assert!(crowding_distance(&p, &[3, 4]).iter().all(|x| x.is_infinite()));
        // Infinite objectives: no contribution from that objective.
        let q = vec![vec![0.0, f64::INFINITY], vec![1.0, 1.0], vec![2.0, 0.0]];
        let d = crowding_distance(&q, &[0, 1, 2]);
        assert!(d[0].is_infinite() && d[2].is_infinite(), "{d:?}");
        assert_eq!(d[1].to_bits(), 1.0f64.to_bits(), "{d:?}");
    }
}
