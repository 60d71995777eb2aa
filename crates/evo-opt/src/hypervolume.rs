//! The hypervolume indicator of a point set (minimisation) with respect to a
//! reference point: the Lebesgue measure of the region that the set
//! dominates and that dominates the reference point,
//! `HV(S, r) = vol( union over p in S of [p_1, r_1] x ... x [p_m, r_m] )`.
//!
//! Larger is better; a front that reaches the true Pareto front and covers it
//! evenly gets close to the hypervolume of the true front.
//!
//! # Algorithm
//! Exact in every dimension:
//! - points that do not strictly dominate the reference point (some
//!   `p_k >= r_k`, `+inf` included) contribute nothing and are dropped,
//!   then dominated points are dropped;
//! - 1 objective: `r_1 - min p_1`;
//! - 2 objectives: sort by the first objective and sweep, adding one
//!   rectangle per point that lowers the staircase;
//! - 3 or more: the HSO slicing of While et al. (2006): sort by the last
//!   objective; between consecutive values of it, the slab's cross-section is
//!   the hypervolume, one dimension lower, of the points below the slab,
//!   computed recursively down to the 2-D sweep.
//!
//! The cost is `O(n^(m-1) log n)` for `n` points and `m >= 2` objectives:
//! instant for fronts of a few hundred points in 2 or 3 objectives, usable in
//! 4 or 5.
//!
//! # Example
//! ```
//! use evo_opt::hypervolume::hypervolume;
//! // The staircase (1, 3), (2, 2), (3, 1) and the dominated (3, 3), reference
//! // (4, 4): the sweep adds 3 x 1, 2 x 1 and 1 x 1.
//! let points = vec![vec![1.0, 3.0], vec![2.0, 2.0], vec![3.0, 1.0], vec![3.0, 3.0]];
//! let hv = hypervolume(&points, &[4.0, 4.0])?;
//! assert_eq!(hv, 6.0);
//! # Ok::<(), evo_opt::EvoOptError>(())
//! ```
//!
//! # References
//! - L. While, P. Hingston, L. Barone, S. Huband, "A faster algorithm for
//!   calculating hypervolume", IEEE Trans. Evol. Comput. 10(1), 2006,
//!   pp. 29-38 (HSO, the slicing algorithm).
//! - E. Zitzler, L. Thiele, "Multiobjective evolutionary algorithms: a
//!   comparative case study and the strength Pareto approach", IEEE Trans.
//!   Evol. Comput. 3(4), 1999, pp. 257-271 (the indicator).

use crate::EvoOptError;
use crate::pareto::non_dominated;

/// Exact hypervolume of `points` with respect to `reference` (minimisation).
///
/// Points that do not strictly dominate `reference` in every objective
/// contribute nothing (a point on the reference's boundary spans zero volume);
/// dominated and duplicated points add nothing. An empty set has
/// hypervolume 0.
///
/// # Errors
/// [`EvoOptError::HypervolumeInput`] if `reference` is empty or not finite,
/// a point has another number of objectives than `reference`, or a point has
/// a NaN or `-inf` coordinate (which would make the volume undefined or
/// infinite).
pub fn hypervolume(points: &[Vec<f64>], reference: &[f64]) -> Result<f64, EvoOptError> {
    let bad = |what: String, reason: String| EvoOptError::HypervolumeInput { what, reason };
    if reference.is_empty() {
        return Err(bad("reference point".into(), "has no objectives".into()));
    }
    if let Some(k) = reference.iter().position(|r| !r.is_finite()) {
        return Err(bad(
            format!("reference point, objective {k}"),
            format!("{} is not finite", reference[k]),
        ));
    }
    let m = reference.len();
    let mut inside = Vec::new();
    for (i, p) in points.iter().enumerate() {
        if p.len() != m {
            return Err(bad(
                format!("point {i}"),
                format!("has {} objectives, the reference point has {m}", p.len()),
            ));
        }
        if let Some(k) = p.iter().position(|x| x.is_nan() || *x == f64::NEG_INFINITY) {
            return Err(bad(format!("point {i}, objective {k}"), format!("{} is unusable", p[k])));
        }
        if p.iter().zip(reference).all(|(x, r)| x < r) {
            inside.push(p.clone());
        }
    }
    // The slicing is exact for any set; dropping dominated points first only
    // saves slices (the 2-D sweep skips them by itself).
    let inside = if m >= 3 { filter(inside) } else { inside };
    Ok(volume(inside, reference))
}

/// The non-dominated points of `points`, without exact duplicates.
fn filter(points: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
    let keep = non_dominated(&points);
    let mut out: Vec<Vec<f64>> = Vec::with_capacity(keep.len());
    for i in keep {
        if !out.iter().any(|q| q == &points[i]) {
            out.push(points[i].clone());
        }
    }
    out
}

/// Hypervolume of points that all strictly dominate `reference` (same
/// dimension). Dominated points give the same result, only more slices.
fn volume(mut points: Vec<Vec<f64>>, reference: &[f64]) -> f64 {
    let m = reference.len();
    if points.is_empty() {
        return 0.0;
    }
    match m {
        1 => reference[0] - points.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min),
        2 => sweep_2d(&mut points, reference),
        _ => {
            let last = m - 1;
            points.sort_by(|a, b| a[last].total_cmp(&b[last]));
            let mut total = 0.0;
            for i in 0..points.len() {
                let z_lo = points[i][last];
                let z_hi = if i + 1 < points.len() { points[i + 1][last] } else { reference[last] };
                let depth = z_hi - z_lo;
                if depth <= 0.0 {
                    continue;
                }
                let slice: Vec<Vec<f64>> =
                    points[..=i].iter().map(|p| p[..last].to_vec()).collect();
                let slice = if last >= 3 { filter(slice) } else { slice };
                total += volume(slice, &reference[..last]) * depth;
            }
            total
        }
    }
}

/// 2-D sweep: sorted by the first objective (ties by the second), each point
/// below the current staircase adds the rectangle from its first coordinate
/// to the reference, between its second coordinate and the staircase.
fn sweep_2d(points: &mut [Vec<f64>], reference: &[f64]) -> f64 {
    points.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let mut area = 0.0;
    let mut level = reference[1];
    for p in points.iter() {
        if p[1] < level {
            area += (reference[0] - p[0]) * (level - p[1]);
            level = p[1];
        }
    }
    area
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Rng;

    #[track_caller]
    fn assert_exactly(a: f64, b: f64) {
        assert_eq!(a.to_bits(), b.to_bits(), "{a} vs {b}");
    }

    /// Inclusion-exclusion over all subsets: the volume of a union of boxes
    /// `[p, r]` is the alternating sum of the volumes of their intersections,
    /// and the intersection of the boxes of a subset is the box of its
    /// component-wise maximum. Independent of the slicing code; exponential,
    /// so only for a dozen points.
    fn inclusion_exclusion(points: &[Vec<f64>], r: &[f64]) -> f64 {
        let n = points.len();
        let mut total = 0.0;
        for mask in 1u32..(1 << n) {
            let mut corner = vec![f64::NEG_INFINITY; r.len()];
            for (i, p) in points.iter().enumerate() {
                if mask & (1 << i) != 0 {
                    for (c, x) in corner.iter_mut().zip(p) {
                        *c = c.max(*x);
                    }
                }
            }
            let vol: f64 = corner.iter().zip(r).map(|(c, rk)| (rk - c).max(0.0)).product();
            total += if mask.count_ones() % 2 == 1 { vol } else { -vol };
        }
        total
    }

    /// 2-D by hand, reference (4, 4): (1, 3), (2, 2), (3, 1) make a staircase
    /// of area 3 x 1 + 2 x 1 + 1 x 1 = 6; the dominated (3, 3), the point
    /// (5, 0) outside the reference and (4, 0.5) on its boundary add nothing.
    #[test]
    fn two_objectives_by_hand() {
        let r = [4.0, 4.0];
        let base = vec![vec![1.0, 3.0], vec![2.0, 2.0], vec![3.0, 1.0]];
        assert_exactly(hypervolume(&base, &r).unwrap(), 6.0);
        let mut noisy = base.clone();
        noisy.extend([vec![3.0, 3.0], vec![5.0, 0.0], vec![4.0, 0.5], vec![2.0, 2.0]]);
        noisy.push(vec![f64::INFINITY, 0.0]);
        assert_exactly(hypervolume(&noisy, &r).unwrap(), 6.0);
        // One point: the box (4 - 1) x (4 - 3).
        assert_exactly(hypervolume(&[vec![1.0, 3.0]], &r).unwrap(), 3.0);
        assert_exactly(hypervolume(&[], &r).unwrap(), 0.0);
        assert_exactly(hypervolume(&[vec![5.0, 5.0]], &r).unwrap(), 0.0);
    }

    /// 3-D by hand, reference (2, 2, 2): (0, 1, 1), (1, 0, 1), (1, 1, 0).
    /// Each box is 2 x 1 x 1 = 2; pairwise intersections are the unit cube
    /// [1, 2]^3 (volume 1), as is the triple one: 3 x 2 - 3 x 1 + 1 = 4.
    /// Adding (1, 1, 1) (dominated by each) and (0.5, 0.5, 3) (outside the
    /// reference in z) changes nothing; adding (0, 0, 1.5) adds the box
    /// [0, 2] x [0, 2] x [1.5, 2] minus what is already covered there:
    /// at z in [1.5, 2] the three points cover the 2-D area of
    /// {(0,1), (1,0), (1,1)} w.r.t. (2, 2), i.e. 2 + 2 - 1 = 3, so the new
    /// point adds (4 - 3) x 0.5 = 0.5.
    #[test]
    fn three_objectives_by_hand() {
        let r = [2.0, 2.0, 2.0];
        let base = vec![vec![0.0, 1.0, 1.0], vec![1.0, 0.0, 1.0], vec![1.0, 1.0, 0.0]];
        assert_exactly(hypervolume(&base, &r).unwrap(), 4.0);
        let mut more = base.clone();
        more.extend([vec![1.0, 1.0, 1.0], vec![0.5, 0.5, 3.0]]);
        assert_exactly(hypervolume(&more, &r).unwrap(), 4.0);
        more.push(vec![0.0, 0.0, 1.5]);
        assert_exactly(hypervolume(&more, &r).unwrap(), 4.5);
        // A single point: the box volume.
        assert_exactly(hypervolume(&[vec![0.5, 1.0, 1.5]], &r).unwrap(), 1.5 * 1.0 * 0.5);
    }

    /// One and four objectives by hand.
    #[test]
    fn other_dimensions_by_hand() {
        assert_exactly(hypervolume(&[vec![3.0], vec![1.0], vec![7.0]], &[5.0]).unwrap(), 4.0);
        // 4-D: (0, 1, 1, 0) and (1, 0, 1, 0) w.r.t. (2, 2, 2, 2): boxes
        // 2 x 1 x 1 x 2 = 4 each, intersection (corner (1, 1, 1, 0))
        // 1 x 1 x 1 x 2 = 2, union 6.
        let p = vec![vec![0.0, 1.0, 1.0, 0.0], vec![1.0, 0.0, 1.0, 0.0]];
        assert_exactly(hypervolume(&p, &[2.0; 4]).unwrap(), 6.0);
    }

    /// Random sets of 10 points in 2, 3 and 4 objectives, some outside the
    /// reference: the slicing result equals inclusion-exclusion to rounding.
    #[test]
    fn matches_inclusion_exclusion_on_random_sets() {
        let mut rng = Rng::seed_from_u64(17);
        for m in 2..=4 {
            for _ in 0..20 {
                let points: Vec<Vec<f64>> =
                    (0..10).map(|_| (0..m).map(|_| rng.uniform(0.0, 1.1)).collect()).collect();
                let r = vec![1.0; m];
                let inside: Vec<Vec<f64>> =
                    points.iter().filter(|p| p.iter().all(|x| *x < 1.0)).cloned().collect();
                let expected = inclusion_exclusion(&inside, &r);
                let hv = hypervolume(&points, &r).unwrap();
                assert!((hv - expected).abs() < 1e-12, "m = {m}: {hv} vs {expected}");
            }
        }
    }

    #[test]
    fn bad_input_is_named() {
        let e = hypervolume(&[vec![1.0, f64::NAN]], &[2.0, 2.0]).unwrap_err();
        assert!(e.to_string().contains("point 0, objective 1"), "{e}");
        let e = hypervolume(&[vec![1.0]], &[2.0, 2.0]).unwrap_err();
        assert!(e.to_string().contains("point 0"), "{e}");
        let e = hypervolume(&[], &[2.0, f64::INFINITY]).unwrap_err();
        assert!(e.to_string().contains("reference point, objective 1"), "{e}");
        assert!(hypervolume(&[vec![f64::NEG_INFINITY, 0.0]], &[1.0, 1.0]).is_err());
        assert!(hypervolume(&[], &[]).is_err());
    }
}
