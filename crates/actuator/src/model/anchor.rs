//! Evaluation near a reference sample: `sin`, `cos` of `theta2` and `G`
//! from short series instead of `sin_cos` and `sqrt`.

/// A reference sample near which the plant is evaluated: its knee angle
/// and the `sin`, `cos` of its `theta2`. An RK4 stage state stays within the
/// tracking error plus `O(h^2)` of the reference, so `sin`, `cos` of the
/// stage's `theta2 = theta2_ref - eps` follow by angle addition with a short
/// Taylor series in `eps = phi_k - phi_k,ref` (no `sin_cos` call).
///
/// `G` itself comes from its cubic Taylor polynomial at the sample when the
/// stage is within the polynomial's radius (typically 1e-4 rad; RK4 stages
/// are ~3e-5 rad from the sample at the BBO step): no `sqrt`, no division
/// on the stage chain, equal to the direct formula to ~1e-16 relative
/// (test `taylor_modulus_matches_the_direct_one`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Anchor {
    /// Reference knee angle (rad).
    pub(crate) knee_angle_rad: f64,
    /// `sin(theta2)`, `cos(theta2)` at that angle.
    pub(crate) sin_theta2: f64,
    pub(crate) cos_theta2: f64,
    /// `(G, dG/dphi, d2G/dphi2 / 2, d3G/dphi3 / 6)` at the sample.
    pub(crate) g_taylor: [f64; 4],
    /// Radius (rad) of the Taylor polynomial; 0 disables it.
    pub(crate) g_taylor_radius_rad: f64,
}

/// Largest `|phi_k - phi_k,ref|` (rad) for which [`Anchor::sin_cos_theta2`]
/// uses its series: at 1e-2 the first omitted terms, `eps^9/9!` and
/// `eps^10/10!`, are below 3e-24, far under one rounding of `sin_cos`.
const ANCHOR_MAX_EPS_RAD: f64 = 1e-2;

impl Anchor {
    /// `G` at knee angle `phi` from the Taylor cubic, or `None` outside its
    /// radius (or for NaN).
    #[inline(always)]
    pub(crate) fn g_near(&self, phi: f64) -> Option<f64> {
        let eps = phi - self.knee_angle_rad;
        if eps.abs() <= self.g_taylor_radius_rad {
            let [g0, g1, g2, g3] = self.g_taylor;
            Some(g0 + eps * (g1 + eps * (g2 + eps * g3)))
        } else {
            None
        }
    }

    /// `(sin, cos)` of `theta2` at knee angle `phi`, or `None` if `phi` is
    /// farther than [`ANCHOR_MAX_EPS_RAD`] from the anchor.
    #[inline]
    pub(crate) fn sin_cos_theta2(&self, phi: f64) -> Option<(f64, f64)> {
        let eps = phi - self.knee_angle_rad;
        if eps.is_nan() || eps.abs() > ANCHOR_MAX_EPS_RAD {
            return None;
        }
        let e2 = eps * eps;
        // sin(eps) to eps^7, cos(eps) to eps^8 (Horner).
        let sin_eps =
            eps * (1.0 - e2 * (1.0 / 6.0) * (1.0 - e2 * (1.0 / 20.0) * (1.0 - e2 * (1.0 / 42.0))));
        let cos_eps = 1.0
            - e2 * 0.5
                * (1.0 - e2 * (1.0 / 12.0) * (1.0 - e2 * (1.0 / 30.0) * (1.0 - e2 * (1.0 / 56.0))));
        // theta2 = theta2_ref - eps.
        Some((
            self.sin_theta2 * cos_eps - self.cos_theta2 * sin_eps,
            self.cos_theta2 * cos_eps + self.sin_theta2 * sin_eps,
        ))
    }
}
