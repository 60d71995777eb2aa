//! Unit tests of the actuator model's fast paths: the anchored, Taylor and fast modulus and the grid reference terms against the direct computations.

use super::*;
use crate::reference::KneeSample;

/// The grid path of the reference side (sin/cos of `theta2` by angle
/// addition from the stored sin/cos of the knee angle) equals the
/// off-grid path (`sin_cos` of `theta2`) to 1e-12 relative in every term,
/// for the three models, at every half-step sample of a stride sweeping
/// the knee from -0.1 to 1.3 rad.
#[test]
fn grid_reference_terms_match_the_direct_ones() {
    let r = crate::reference::StrideReference::from_fn(0.0, 1.0, 20, 4, |t| KneeSample {
        knee_angle_rad: 0.6 - 0.7 * (6.0 * t).cos(),
        knee_velocity_rad_per_s: 4.2 * (6.0 * t).sin(),
        knee_acceleration_rad_per_s2: 25.2 * (6.0 * t).cos(),
        knee_moment_nm: 30.0 * (6.0 * t + 0.4).sin(),
    })
    .unwrap();
    let d = DesignParams::table_iv();
    let models = [
        Actuator::basic(d).unwrap(),
        Actuator::complex(d, 142.1).unwrap(),
        Actuator::generalized(d).unwrap(),
    ];
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1e-300);
    for act in &models {
        for (s, &sc) in r.samples().iter().zip(r.sin_cos_knee_angle()) {
            let (grid, direct) =
                (act.reference_terms_on_grid(s, sc).unwrap(), act.reference_terms(s).unwrap());
            assert!(close(grid.omega, direct.omega) && close(grid.accel, direct.accel));
            assert!(close(grid.axial, direct.axial), "{grid:?} {direct:?}");
            assert!(close(grid.sin_theta2, direct.sin_theta2));
            match (grid.switching_factors, direct.switching_factors) {
                (None, None) => {}
                (Some(g), Some(d)) => assert!(close(g.0, d.0) && close(g.1, d.1)),
                other => panic!("{other:?}"),
            }
        }
    }
}

/// Angle addition with the short series of [`Anchor::sin_cos_theta2`]
/// equals `sin_cos` of `theta2 = theta2_ref - eps` to 4e-16 (two
/// roundings of values of magnitude <= 1) for `|eps| <= 1e-2`, over
/// reference angles all around the circle; beyond that, or for NaN, it
/// declines.
#[test]
fn anchored_sin_cos_matches_libm() {
    for i in 0..64 {
        let theta_ref = -3.1 + 6.2 * f64::from(i) / 63.0;
        let phi_ref = 0.3 + 0.01 * f64::from(i);
        let (sin_theta2, cos_theta2) = theta_ref.sin_cos();
        let anchor = Anchor {
            knee_angle_rad: phi_ref,
            sin_theta2,
            cos_theta2,
            g_taylor: [0.0; 4],
            g_taylor_radius_rad: 0.0,
        };
        for k in -50..=50 {
            let eps = 0.99e-2 * f64::from(k) / 50.0;
            let (s, c) = anchor.sin_cos_theta2(phi_ref + eps).unwrap();
            let (s0, c0) = (theta_ref - eps).sin_cos();
            assert!((s - s0).abs() <= 4e-16 && (c - c0).abs() <= 4e-16, "{theta_ref} {eps}");
        }
        assert_eq!(anchor.sin_cos_theta2(phi_ref + 1.1e-2), None);
        assert_eq!(anchor.sin_cos_theta2(f64::NAN), None);
    }
}

/// The Taylor cubic of `G` at a reference sample ([`Anchor::g_near`])
/// equals the direct formula within its radius to a few roundings
/// (2e-16 (4 + 1/|sin theta2| + (s0 + 2 a d)/S) relative: near a dead
/// centre or a short screw the direct formula's own rounding grows so),
/// for designs across Table III and
/// angles up to near the dead centres, and
/// declines beyond the radius; its first coefficient matches `dG/dphi`.
#[test]
fn taylor_modulus_matches_the_direct_one() {
    let mut worst: f64 = 0.0;
    let mut used = 0;
    for (a_m, d_m, phi_l_rad) in [(0.055, 0.25, 1.17), (0.03, 0.3, 1.2), (0.12, 0.15, 2.5)] {
        let design =
            DesignParams { link_a_m: a_m, link_d_m: d_m, phi_l_rad, ..DesignParams::table_iv() };
        let act = Actuator::basic(design).unwrap();
        for i in 0..400 {
            let phi_ref = -0.3 + 2.2 * f64::from(i) / 399.0;
            let theta2 = act.k.pi_minus_phi_l - phi_ref;
            let Ok(m) = act.g_slope_from(phi_ref, theta2.sin_cos()) else {
                continue;
            };
            let (g, slope, sn, cs) = (m.g, m.dg_dphi, m.sin_theta2, m.cos_theta2);
            let (g_taylor, g_taylor_radius_rad) = act.g_taylor(&m);
            assert!((g_taylor[1] - slope).abs() <= 1e-12 * (g.abs() + slope.abs()));
            let anchor = Anchor {
                knee_angle_rad: phi_ref,
                sin_theta2: sn,
                cos_theta2: cs,
                g_taylor,
                g_taylor_radius_rad,
            };
            for k in -20..=20 {
                let eps = 0.999 * g_taylor_radius_rad * f64::from(k) / 20.0;
                let Ok(direct) = act.g_only(phi_ref + eps, None) else { continue };
                let near = anchor.g_near(phi_ref + eps).unwrap();
                // The direct formula itself loses ~1e-16 / |sin(theta2)|
                // relative near a dead centre (theta2 rounded) and
                // ~1e-16 (s0 + 2 a d) / S where `S = b^2` cancels.
                let s = act.k.s_const - act.k.two_ad * cs;
                let conditioning = 4.0 + 1.0 / sn.abs() + (act.k.s_const.abs() + act.k.two_ad) / s;
                worst = worst.max((near - direct).abs() / direct / conditioning);
                used += 1;
            }
            assert_eq!(anchor.g_near(phi_ref + 1.01 * g_taylor_radius_rad), None);
            assert_eq!(anchor.g_near(f64::NAN), None);
        }
    }
    assert!(used > 20_000, "{used}");
    assert!(worst <= 2e-16, "worst scaled relative difference {worst:e}");
}

/// The fast `G`, `dG/dphi` of the reference side equal the geometry's
/// [`CrankSlider::modulus`] (an independent formula, with `sin`/`cos` of
/// `gamma` recomputed) to 1e-12 relative, with and without the offset `c`,
/// and report the same infeasibility past a dead centre.
#[test]
fn fast_modulus_matches_geometry() {
    for c_m in [0.0, 0.02] {
        let fixed = FixedParams { link_c_m: c_m, ..FixedParams::table_i() };
        let act = Actuator::new(fixed, DesignParams::table_iv(), Friction::None).unwrap();
        for i in 0..200 {
            let phi = -0.2 + 1.6 * f64::from(i) / 199.0;
            let (g, slope) = act.g_and_slope(phi).unwrap();
            let m = act.modulus(phi).unwrap();
            assert!((g - m.g_rad_per_m).abs() <= 1e-12 * m.g_rad_per_m, "phi {phi}");
            assert!(
                (slope - m.dg_dphi_per_m).abs() <= 1e-12 * (1.0 + m.dg_dphi_per_m.abs()),
                "phi {phi}: {slope} vs {}",
                m.dg_dphi_per_m
            );
        }
        // theta2 = pi - phi_l - phi = 0: a dead centre.
        let dead = std::f64::consts::PI - DesignParams::table_iv().phi_l_rad;
        assert_eq!(act.g_and_slope(dead).err(), act.modulus(dead).err());
    }
}
