//! The two heel/toe contact force laws of thesis Ch. IV.
//!
//! Point kinematics in, forces out: every function takes a contact point's
//! height, vertical velocity and horizontal velocity (from data or from a
//! simulation) and returns the ground's force **on the foot** at that point.
//! Vertical forces are positive upward (the ground pushes the foot up);
//! horizontal forces are positive in the direction of the horizontal velocity
//! axis.
//!
//! # Frames
//! - [`InitialModel`] (eqs. (4.1)-(4.3), Table VI) is written in the hip robot's
//!   original **z-down** frame: the point's vertical coordinate `z_down` is
//!   measured downward from the robot's world origin, which stands `standoff`
//!   (1.03 m) above the belt, so `delta = standoff - z_down` (4.2) is the
//!   point's height above the belt and `F = -k delta` (4.1), `k > 0`, pushes up
//!   when the point is below the belt. [`z_down_from_height`] converts.
//! - [`NovelModel`] (eqs. (4.4)-(4.7), Table VIII) uses the processed data's
//!   **z-up** frame: `delta = threshold - z` (4.4) and `F = -k delta (1 -
//!   sat(b delta'^2, 0, 1))` (4.6) with `k < 0` (Table VIII's signs; Table IX
//!   prints magnitudes), so the force is positive when the point is below the
//!   threshold and zero above it.
//!
//! In both, a spring cannot pull: the force is zero when the point is above
//! its contact level (the thesis: "extension past the spring's equilibrium is
//! not possible").
//!
//! # Horizontal force
//! (4.3) `F_h = -|mu F_v| sign(v_point - v_belt)`: Coulomb friction against the
//! point's slip relative to the belt surface. [`BeltFriction`] holds `mu`, the
//! belt surface velocity in the same frame as the point's horizontal velocity
//! (on a treadmill with x forward the surface moves backward: `-speed`), and an
//! optional smoothing velocity that replaces `sign` by `tanh(v/v_s)` for
//! integrators (0 keeps the thesis' discontinuous `sign`, with `sign(0) = 0`).
//!
//! # Finite output
//! For finite inputs the forces are finite: the spring force saturates at
//! [`MAX_POINT_FORCE_N`] and the valve is evaluated without `0 * inf`.

use crate::error::ContactError;
use crate::filter::DerivativeFilter;

/// Numerical ceiling on the magnitude of one point force (N).
///
/// Never reached by physical inputs (it is ~1e300 body weights); it keeps
/// sums of a few point forces finite when a caller passes absurd (but finite)
/// positions.
pub const MAX_POINT_FORCE_N: f64 = f64::MAX / 16.0;

/// Which contact point of the triangular foot (thesis Fig. 8).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ContactPoint {
    /// The heel point.
    Heel,
    /// The toe (fifth metatarsal head) point.
    Toe,
}

/// The contact point's kinematics and the forces on it are the shared
/// vocabulary of `leg-geometry`: the model reads a point's height `z_m`
/// (z up, in the frame the threshold refers to), its vertical velocity
/// `vz_m_per_s` (up positive) and its horizontal velocity `vx_m_per_s`
/// (the belt's axis); `x_m` does not enter it.
pub use leg_geometry::{FootForces, PointForce, PointKinematics};

fn check_finite(parameter: &'static str, value: f64) -> Result<(), ContactError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ContactError::InvalidParameter { parameter, value, reason: "must be finite" })
    }
}

fn check_non_negative(parameter: &'static str, value: f64) -> Result<(), ContactError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ContactError::InvalidParameter { parameter, value, reason: "must be finite and >= 0" })
    }
}

/// Coulomb friction against the belt, thesis eq. (4.3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeltFriction {
    mu: f64,
    belt_surface_velocity_m_per_s: f64,
    smoothing_velocity_m_per_s: f64,
}

impl BeltFriction {
    /// Friction coefficient `mu` (>= 0), belt surface velocity (m/s, signed, in
    /// the frame of the points' horizontal velocity) and smoothing velocity
    /// (m/s, >= 0; 0 = the thesis' exact `sign`).
    ///
    /// # Example
    /// ```
    /// use contact::model::BeltFriction;
    /// // mu = 0.2 (Table VI), treadmill at 1 m/s with x forward.
    /// let f = BeltFriction::new(0.2, -1.0, 0.0).unwrap();
    /// assert!((f.horizontal_force(500.0, -0.5) + 100.0).abs() < 1e-12);
    /// assert!(BeltFriction::new(-0.1, 0.0, 0.0).is_err());
    /// ```
    pub fn new(
        mu: f64,
        belt_surface_velocity_m_per_s: f64,
        smoothing_velocity_m_per_s: f64,
    ) -> Result<Self, ContactError> {
        check_non_negative("mu", mu)?;
        check_finite("belt_surface_velocity_m_per_s", belt_surface_velocity_m_per_s)?;
        check_non_negative("smoothing_velocity_m_per_s", smoothing_velocity_m_per_s)?;
        Ok(Self { mu, belt_surface_velocity_m_per_s, smoothing_velocity_m_per_s })
    }

    /// The thesis' friction: `mu = 0.2` (Table VI, kept in §4.2.2), exact `sign`.
    pub fn thesis(belt_surface_velocity_m_per_s: f64) -> Result<Self, ContactError> {
        Self::new(0.2, belt_surface_velocity_m_per_s, 0.0)
    }

    /// Friction coefficient.
    pub fn mu(&self) -> f64 {
        self.mu
    }

    /// Belt surface velocity (m/s).
    pub fn belt_surface_velocity_m_per_s(&self) -> f64 {
        self.belt_surface_velocity_m_per_s
    }

    /// Smoothing velocity of the sign function (m/s; 0 = exact sign).
    pub fn smoothing_velocity_m_per_s(&self) -> f64 {
        self.smoothing_velocity_m_per_s
    }

    /// `sign` (or its smoothed `tanh(v/v_s)`) of the slip velocity.
    fn slip_sign(&self, slip_m_per_s: f64) -> f64 {
        if self.smoothing_velocity_m_per_s > 0.0 {
            (slip_m_per_s / self.smoothing_velocity_m_per_s).tanh()
        } else if slip_m_per_s > 0.0 {
            1.0
        } else if slip_m_per_s < 0.0 {
            -1.0
        } else {
            0.0
        }
    }

    /// Thesis eq. (4.3): `F_h = -|mu F_v| sign(v_point - v_belt)` (N).
    pub fn horizontal_force(&self, vertical_force_n: f64, horizontal_velocity_m_per_s: f64) -> f64 {
        let slip = horizontal_velocity_m_per_s - self.belt_surface_velocity_m_per_s;
        let magnitude = (self.mu * vertical_force_n).abs().min(MAX_POINT_FORCE_N);
        -magnitude * self.slip_sign(slip)
    }
}

/// Converts a height above the belt (z up) into the initial model's z-down
/// coordinate measured from the hip robot's world origin: `z_down = standoff - height`.
pub fn z_down_from_height(height_above_belt_m: f64, standoff_m: f64) -> f64 {
    standoff_m - height_above_belt_m
}

/// The initial hip-robot contact model, thesis eqs. (4.1)-(4.3) (z-down frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InitialModel {
    k_heel_n_per_m: f64,
    k_toe_n_per_m: f64,
    standoff_m: f64,
    friction: BeltFriction,
}

impl InitialModel {
    /// Stiffnesses (N/m, >= 0 in this z-down frame), standoff (m, finite) and friction.
    pub fn new(
        k_heel_n_per_m: f64,
        k_toe_n_per_m: f64,
        standoff_m: f64,
        friction: BeltFriction,
    ) -> Result<Self, ContactError> {
        check_non_negative("k_heel_n_per_m", k_heel_n_per_m)?;
        check_non_negative("k_toe_n_per_m", k_toe_n_per_m)?;
        check_finite("standoff_m", standoff_m)?;
        Ok(Self { k_heel_n_per_m, k_toe_n_per_m, standoff_m, friction })
    }

    /// Table VI: `k_heel = 30000 N/m`, `k_toe = 50000 N/m`, standoff 1.03 m,
    /// `mu = 0.2`, with the given belt surface velocity.
    ///
    /// # Example
    /// ```
    /// use contact::model::{ContactPoint, InitialModel, z_down_from_height};
    /// let m = InitialModel::table_vi(-1.0).unwrap();
    /// // 1 cm below the belt: 30000 N/m * 0.01 m = 300 N at the heel.
    /// let f = m.vertical_force(ContactPoint::Heel, z_down_from_height(-0.01, 1.03));
    /// assert!((f - 300.0).abs() < 1e-9);
    /// ```
    pub fn table_vi(belt_surface_velocity_m_per_s: f64) -> Result<Self, ContactError> {
        Self::new(30_000.0, 50_000.0, 1.03, BeltFriction::thesis(belt_surface_velocity_m_per_s)?)
    }

    /// Standoff (m): height of the robot's world origin above the belt.
    pub fn standoff_m(&self) -> f64 {
        self.standoff_m
    }

    /// Stiffness of a point (N/m).
    pub fn stiffness_n_per_m(&self, point: ContactPoint) -> f64 {
        match point {
            ContactPoint::Heel => self.k_heel_n_per_m,
            ContactPoint::Toe => self.k_toe_n_per_m,
        }
    }

    /// The friction law.
    pub fn friction(&self) -> &BeltFriction {
        &self.friction
    }

    /// Thesis eqs. (4.1)-(4.2): `delta = standoff - z_down`, `F = -k delta`,
    /// clipped at zero (no pull) (N, up positive).
    pub fn vertical_force(&self, point: ContactPoint, z_down_m: f64) -> f64 {
        let delta = self.standoff_m - z_down_m;
        spring_force(self.stiffness_n_per_m(point), -delta)
    }

    /// Vertical (4.1)-(4.2) and horizontal (4.3) force at one point.
    pub fn point_force(
        &self,
        point: ContactPoint,
        z_down_m: f64,
        horizontal_velocity_m_per_s: f64,
    ) -> PointForce {
        let vertical_n = self.vertical_force(point, z_down_m);
        PointForce {
            vertical_n,
            horizontal_n: self.friction.horizontal_force(vertical_n, horizontal_velocity_m_per_s),
        }
    }
}

/// `F = stiffness * compression` for compression > 0, else 0, saturated at
/// [`MAX_POINT_FORCE_N`]. `stiffness` >= 0 (magnitude).
fn spring_force(stiffness_magnitude: f64, compression_m: f64) -> f64 {
    if compression_m > 0.0 {
        (stiffness_magnitude * compression_m).min(MAX_POINT_FORCE_N)
    } else {
        0.0
    }
}

/// Unchecked parameters of the novel contact model (Table VIII's decision
/// variables), in the z-up frame with Table VIII's signs.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NovelParams {
    /// Contact threshold height (m): a point is loaded when below it (4.4).
    pub threshold_m: f64,
    /// Heel belt stiffness (N/m, <= 0 per Table VIII).
    pub k_heel_n_per_m: f64,
    /// Toe belt stiffness (N/m, <= 0 per Table VIII).
    pub k_toe_n_per_m: f64,
    /// Heel damping of the quadratic valve (s^2/m^2, >= 0).
    pub b_heel: f64,
    /// Toe damping of the quadratic valve (s^2/m^2, >= 0); Table VIII's "b_knee".
    pub b_toe: f64,
}

impl NovelParams {
    /// Table IX, Subject AB01 trial 003 (the thesis' best-documented fit):
    /// threshold -0.0597 m, |k_heel| 6752, |k_toe| 36058 N/m, b_heel 101.49,
    /// b_toe 5.31 s^2/m^2 (stiffness signs per Table VIII). Its threshold
    /// refers to the thesis' own (unpublished) data frame.
    pub fn table_ix_ab01_003() -> Self {
        Self {
            threshold_m: -0.0597,
            k_heel_n_per_m: -6752.0,
            k_toe_n_per_m: -36058.0,
            b_heel: 101.49,
            b_toe: 5.31,
        }
    }
}

/// The novel contact model, thesis eqs. (4.4)-(4.7) (z-up frame), validated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NovelModel {
    params: NovelParams,
    sqrt_b_heel: f64,
    sqrt_b_toe: f64,
    friction: BeltFriction,
    filter: DerivativeFilter,
}

/// State of the novel model in a dynamic simulation: the filtered penetration
/// rate `delta'` (m/s) of eq. (4.7) at each point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FilterState {
    /// Filtered `d(delta)/dt` at the heel (m/s; positive while sinking).
    pub heel_m_per_s: f64,
    /// Filtered `d(delta)/dt` at the toe (m/s).
    pub toe_m_per_s: f64,
}

impl NovelModel {
    /// Validates the parameters: threshold finite; stiffnesses finite and
    /// `<= 0` (Table VIII's sign convention); dampings finite and `>= 0`.
    ///
    /// # Example
    /// ```
    /// use contact::filter::DerivativeFilter;
    /// use contact::model::{BeltFriction, NovelModel, NovelParams};
    /// let p = NovelParams::table_ix_ab01_003();
    /// let m = NovelModel::new(p, BeltFriction::thesis(-1.0).unwrap(), DerivativeFilter::thesis());
    /// assert!(m.is_ok());
    /// let bad = NovelParams { k_heel_n_per_m: 6752.0, ..p };
    /// assert!(NovelModel::new(bad, BeltFriction::thesis(-1.0).unwrap(), DerivativeFilter::thesis()).is_err());
    /// ```
    pub fn new(
        params: NovelParams,
        friction: BeltFriction,
        filter: DerivativeFilter,
    ) -> Result<Self, ContactError> {
        check_finite("threshold_m", params.threshold_m)?;
        for (name, k) in
            [("k_heel_n_per_m", params.k_heel_n_per_m), ("k_toe_n_per_m", params.k_toe_n_per_m)]
        {
            if !(k.is_finite() && k <= 0.0) {
                return Err(ContactError::InvalidParameter {
                    parameter: name,
                    value: k,
                    reason: "must be finite and <= 0 (Table VIII: z up, F = -k delta)",
                });
            }
        }
        check_non_negative("b_heel", params.b_heel)?;
        check_non_negative("b_toe", params.b_toe)?;
        Ok(Self {
            params,
            sqrt_b_heel: params.b_heel.sqrt(),
            sqrt_b_toe: params.b_toe.sqrt(),
            friction,
            filter,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &NovelParams {
        &self.params
    }

    /// The friction law.
    pub fn friction(&self) -> &BeltFriction {
        &self.friction
    }

    /// The derivative filter (4.7).
    pub fn filter(&self) -> &DerivativeFilter {
        &self.filter
    }

    /// Thesis eqs. (4.4) and (4.6): vertical force at one point given its
    /// height and the filtered penetration rate `delta'` (from (4.7)):
    /// `delta = threshold - z`, `F = -k delta (1 - sat(b delta'^2, 0, 1))` for
    /// `delta > 0`, else 0 (N, up positive).
    pub fn vertical_force(
        &self,
        point: ContactPoint,
        height_m: f64,
        filtered_rate_m_per_s: f64,
    ) -> f64 {
        let (k, sqrt_b) = match point {
            ContactPoint::Heel => (self.params.k_heel_n_per_m, self.sqrt_b_heel),
            ContactPoint::Toe => (self.params.k_toe_n_per_m, self.sqrt_b_toe),
        };
        vertical_force_raw(self.params.threshold_m, k, sqrt_b, height_m, filtered_rate_m_per_s)
    }

    /// Vertical (4.6) and horizontal (4.3) force at one point.
    pub fn point_force(
        &self,
        point: ContactPoint,
        kinematics: &PointKinematics,
        filtered_rate_m_per_s: f64,
    ) -> PointForce {
        let vertical_n = self.vertical_force(point, kinematics.z_m, filtered_rate_m_per_s);
        PointForce {
            vertical_n,
            horizontal_n: self.friction.horizontal_force(vertical_n, kinematics.vx_m_per_s),
        }
    }

    /// Forces at both points for the given filter state (dynamic simulation).
    pub fn forces(
        &self,
        state: &FilterState,
        heel: &PointKinematics,
        toe: &PointKinematics,
    ) -> FootForces {
        FootForces {
            heel: self.point_force(ContactPoint::Heel, heel, state.heel_m_per_s),
            toe: self.point_force(ContactPoint::Toe, toe, state.toe_m_per_s),
        }
    }

    /// Time derivative of the filter state (4.7) for a plant simulation:
    /// `d/dt y = (delta' - y)/tau` with `delta' = -z'` (4.4).
    pub fn state_derivative(
        &self,
        state: &FilterState,
        heel: &PointKinematics,
        toe: &PointKinematics,
    ) -> FilterState {
        FilterState {
            heel_m_per_s: self.filter.state_derivative(state.heel_m_per_s, -heel.vz_m_per_s),
            toe_m_per_s: self.filter.state_derivative(state.toe_m_per_s, -toe.vz_m_per_s),
        }
    }

    /// Steady-state filter state for the current velocities (use as the
    /// initial state when a simulation starts from a steady motion).
    pub fn steady_state(heel: &PointKinematics, toe: &PointKinematics) -> FilterState {
        FilterState { heel_m_per_s: -heel.vz_m_per_s, toe_m_per_s: -toe.vz_m_per_s }
    }
}

/// Eq. (4.6) on raw numbers; `k <= 0`, `sqrt_b = sqrt(b) >= 0`.
///
/// The valve `1 - sat(b delta'^2, 0, 1)` is computed as `1 - min((sqrt(b)
/// delta')^2, 1)`, so `b = 0` with a huge rate gives 1 (not `0 * inf`), and a
/// closed valve returns 0 without multiplying it by a saturated spring force.
#[inline]
pub(crate) fn vertical_force_raw(
    threshold_m: f64,
    k_n_per_m: f64,
    sqrt_b: f64,
    height_m: f64,
    filtered_rate_m_per_s: f64,
) -> f64 {
    let delta = threshold_m - height_m;
    if delta <= 0.0 {
        return 0.0;
    }
    let s = sqrt_b * filtered_rate_m_per_s;
    let b_rate_sq = s * s;
    if b_rate_sq >= 1.0 {
        return 0.0;
    }
    spring_force(-k_n_per_m, delta) * (1.0 - b_rate_sq)
}

#[cfg(test)]
mod tests {
    //! Hand-derived values of (4.1)-(4.6); sign errors flip forces and fail.

    use super::*;
    use approx::assert_abs_diff_eq;

    fn novel(p: NovelParams) -> NovelModel {
        NovelModel::new(p, BeltFriction::thesis(-1.0).unwrap(), DerivativeFilter::thesis()).unwrap()
    }

    fn params() -> NovelParams {
        NovelParams {
            threshold_m: 0.05,
            k_heel_n_per_m: -20_000.0,
            k_toe_n_per_m: -40_000.0,
            b_heel: 100.0,
            b_toe: 4.0,
        }
    }

    #[test]
    fn initial_model_table_vi_by_hand() {
        let m = InitialModel::table_vi(-1.0).unwrap();
        // Toe 2 mm below the belt: 50000 * 0.002 = 100 N; heel 5 mm above: 0.
        assert_abs_diff_eq!(m.vertical_force(ContactPoint::Toe, 1.032), 100.0, epsilon = 1e-9);
        assert_abs_diff_eq!(m.vertical_force(ContactPoint::Heel, 1.025), 0.0);
        assert_abs_diff_eq!(z_down_from_height(0.005, 1.03), 1.025, epsilon = 1e-15);
        // Point moving forward at 0.5 m/s over a belt moving back at 1 m/s:
        // slip +1.5 m/s, friction -0.2 * 100 = -20 N.
        let f = m.point_force(ContactPoint::Toe, 1.032, 0.5);
        assert_abs_diff_eq!(f.horizontal_n, -20.0, epsilon = 1e-9);
        // Sticking to the belt: sign(0) = 0.
        assert_abs_diff_eq!(m.point_force(ContactPoint::Toe, 1.032, -1.0).horizontal_n, 0.0);
        // Foot slower than the belt backward (slip < 0): force forward.
        assert_abs_diff_eq!(
            m.point_force(ContactPoint::Toe, 1.032, -1.2).horizontal_n,
            20.0,
            epsilon = 1e-9
        );
    }

    #[test]
    fn novel_model_by_hand() {
        let m = novel(params());
        // 1 cm below threshold, at rest: F = 20000 * 0.01 = 200 N.
        assert_abs_diff_eq!(m.vertical_force(ContactPoint::Heel, 0.04, 0.0), 200.0, epsilon = 1e-9);
        // Sinking at 0.05 m/s: valve 1 - 100 * 0.0025 = 0.75 -> 150 N.
        assert_abs_diff_eq!(
            m.vertical_force(ContactPoint::Heel, 0.04, 0.05),
            150.0,
            epsilon = 1e-9
        );
        // The valve is even in delta' (rising at 0.05 m/s gives the same).
        assert_abs_diff_eq!(
            m.vertical_force(ContactPoint::Heel, 0.04, -0.05),
            150.0,
            epsilon = 1e-9
        );
        // 0.1 m/s: b delta'^2 = 1, valve closed.
        assert_abs_diff_eq!(m.vertical_force(ContactPoint::Heel, 0.04, 0.1), 0.0);
        // Toe: 40000 * 0.01 * (1 - 4 * 0.25) at 0.5 m/s = 0.
        assert_abs_diff_eq!(m.vertical_force(ContactPoint::Toe, 0.04, 0.5), 0.0);
        assert_abs_diff_eq!(m.vertical_force(ContactPoint::Toe, 0.04, 0.25), 300.0, epsilon = 1e-9);
        // Above the threshold: no force, whatever the rate.
        assert_abs_diff_eq!(m.vertical_force(ContactPoint::Toe, 0.06, 0.0), 0.0);
    }

    /// With b = 0 the novel model is the initial model with the threshold as
    /// the (z-up) contact level and |k| as stiffness: two derivations agree.
    #[test]
    fn novel_without_damping_equals_initial_model_shifted() {
        let p = NovelParams { b_heel: 0.0, b_toe: 0.0, ..params() };
        let novel = novel(p);
        let initial =
            InitialModel::new(20_000.0, 40_000.0, 1.03, BeltFriction::thesis(-1.0).unwrap())
                .unwrap();
        for i in 0..200 {
            let z = -0.05 + 0.0007 * i as f64;
            for point in [ContactPoint::Heel, ContactPoint::Toe] {
                let a = novel.vertical_force(point, z, 3.0);
                let b = initial.vertical_force(point, z_down_from_height(z - p.threshold_m, 1.03));
                assert_abs_diff_eq!(a, b, epsilon = 1e-9);
            }
        }
    }

    #[test]
    fn parameter_validation_names_the_parameter() {
        let cases: [(NovelParams, &str); 6] = [
            (NovelParams { threshold_m: f64::NAN, ..params() }, "threshold_m"),
            (NovelParams { k_heel_n_per_m: 1.0, ..params() }, "k_heel_n_per_m"),
            (NovelParams { k_toe_n_per_m: f64::NEG_INFINITY, ..params() }, "k_toe_n_per_m"),
            (NovelParams { b_heel: -1e-9, ..params() }, "b_heel"),
            (NovelParams { b_toe: f64::INFINITY, ..params() }, "b_toe"),
            (NovelParams { b_toe: f64::NAN, ..params() }, "b_toe"),
        ];
        for (p, name) in cases {
            let r =
                NovelModel::new(p, BeltFriction::thesis(0.0).unwrap(), DerivativeFilter::thesis());
            assert!(
                matches!(r, Err(ContactError::InvalidParameter { parameter, .. }) if parameter == name),
                "{name}"
            );
        }
        assert!(matches!(
            InitialModel::new(-1.0, 1.0, 1.03, BeltFriction::thesis(0.0).unwrap()),
            Err(ContactError::InvalidParameter { parameter: "k_heel_n_per_m", .. })
        ));
        assert!(matches!(
            BeltFriction::new(0.2, f64::NAN, 0.0),
            Err(ContactError::InvalidParameter { parameter: "belt_surface_velocity_m_per_s", .. })
        ));
        assert!(matches!(
            BeltFriction::new(0.2, 0.0, -1.0),
            Err(ContactError::InvalidParameter { parameter: "smoothing_velocity_m_per_s", .. })
        ));
    }

    /// Forces are finite (and >= 0 vertically) for extreme finite inputs and
    /// extreme valid parameters.
    #[test]
    fn forces_finite_for_extreme_finite_inputs() {
        let extremes = [
            0.0,
            -0.0,
            1e-300,
            -1e-300,
            1.0,
            -1.0,
            1e200,
            -1e200,
            f64::MAX,
            -f64::MAX,
            f64::MIN_POSITIVE,
        ];
        let param_sets = [
            params(),
            NovelParams {
                threshold_m: f64::MAX,
                k_heel_n_per_m: -f64::MAX,
                k_toe_n_per_m: 0.0,
                b_heel: 0.0,
                b_toe: f64::MAX,
            },
            NovelParams {
                threshold_m: -f64::MAX,
                k_heel_n_per_m: -1e6,
                k_toe_n_per_m: -f64::MAX,
                b_heel: f64::MAX,
                b_toe: 0.0,
            },
        ];
        for p in param_sets {
            for smoothing in [0.0, 0.01] {
                let m = NovelModel::new(
                    p,
                    BeltFriction::new(f64::MAX, -1.0, smoothing).unwrap(),
                    DerivativeFilter::thesis(),
                )
                .unwrap();
                for &z in &extremes {
                    for &v in &extremes {
                        for &r in &extremes {
                            let kin =
                                PointKinematics { x_m: 0.0, z_m: z, vz_m_per_s: v, vx_m_per_s: v };
                            let state = FilterState { heel_m_per_s: r, toe_m_per_s: r };
                            let f = m.forces(&state, &kin, &kin);
                            assert!(
                                f.total_vertical_n().is_finite() && f.total_vertical_n() >= 0.0,
                                "{p:?} {z} {v} {r}"
                            );
                            assert!(f.total_horizontal_n().is_finite(), "{p:?} {z} {v} {r}");
                        }
                    }
                }
            }
        }
        let initial =
            InitialModel::new(f64::MAX, 0.0, 1.03, BeltFriction::new(f64::MAX, 0.0, 0.0).unwrap())
                .unwrap();
        for &z in &extremes {
            for &v in &extremes {
                let f = initial.point_force(ContactPoint::Heel, z, v);
                assert!(f.vertical_n.is_finite() && f.horizontal_n.is_finite(), "{z} {v}");
            }
        }
    }

    #[test]
    fn smoothed_friction_tends_to_sign() {
        let exact = BeltFriction::new(0.2, -1.0, 0.0).unwrap();
        let smooth = BeltFriction::new(0.2, -1.0, 1e-3).unwrap();
        for v in [-3.0, -1.1, -0.9, 0.5] {
            assert_abs_diff_eq!(
                exact.horizontal_force(100.0, v),
                smooth.horizontal_force(100.0, v),
                epsilon = 1e-9
            );
        }
        assert_abs_diff_eq!(smooth.horizontal_force(100.0, -1.0), 0.0);
    }
}
