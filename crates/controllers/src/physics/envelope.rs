//! A drive whose torque and speed caps depend on the joint angle: a motor
//! behind a position-dependent transmission, with a passive spring in
//! parallel (the Chapter III knee: ballscrew through the crank-slider
//! modulus `G(φ)`, thesis (3.6), beside the parallel spring `K`).
//!
//! Through a transmission of modulus `G = dφ/db` (rad/m) a screw force `F`
//! gives the joint torque `F / G` (power `F b' = τ φ'`) and a screw speed
//! `b'` the joint speed `G b'`; so a ballscrew rated `F_max` and a motor
//! rated `ω_max` through the lead `l` (m/rad) cap the drive's torque at
//! `F_max / G(φ)` and the joint speed at `G(φ) l ω_max`, both varying along
//! the stroke. The spring's torque `-K (q - q_rest)` acts whatever the drive
//! does, so only the remainder `u + K (q - q_rest)` of a torque command `u`
//! is the drive's and is capped.
//!
//! The caps are tabulated at [`ENVELOPE_POINTS`] equally spaced joint angles
//! and interpolated linearly (a table keeps the type `Copy` and this crate
//! free of the transmission's geometry, which the caller's actuator model
//! owns). Outside the table the transmission cannot go
//! ([`AngleEnvelope::caps_at`] is `None`).

/// Number of tabulated angles of an [`AngleEnvelope`].
pub const ENVELOPE_POINTS: usize = 32;

/// Torque and speed caps of a drive along its joint-angle range, and the
/// parallel spring (all in the joint's coordinate).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AngleEnvelope {
    /// Joint angle of the first tabulated point (rad).
    pub angle_min_rad: f64,
    /// Joint angle of the last tabulated point (rad).
    pub angle_max_rad: f64,
    /// Drive torque cap at each tabulated angle (N m), without the spring.
    pub drive_torque_cap_nm: [f64; ENVELOPE_POINTS],
    /// Joint speed cap at each tabulated angle (rad/s).
    pub speed_cap_rad_per_s: [f64; ENVELOPE_POINTS],
    /// Parallel spring stiffness (N m/rad); its torque on the joint is
    /// `-K (q - q_rest)`.
    pub spring_stiffness_nm_per_rad: f64,
    /// Joint angle at which the spring is relaxed (rad).
    pub spring_rest_rad: f64,
}

impl AngleEnvelope {
    /// Tabulates `caps(q) -> (drive torque cap N m, speed cap rad/s)` at
    /// [`ENVELOPE_POINTS`] angles from `angle_min_rad` to `angle_max_rad`.
    ///
    /// # Errors
    /// [`crate::ControlError::InvalidParameter`] (naming `envelope.field`)
    /// if the range is empty or not finite, the spring is negative or not
    /// finite, or a cap is not finite and positive.
    pub fn tabulate(
        angle_min_rad: f64,
        angle_max_rad: f64,
        spring_stiffness_nm_per_rad: f64,
        spring_rest_rad: f64,
        mut caps: impl FnMut(f64) -> (f64, f64),
    ) -> Result<Self, crate::ControlError> {
        Self::try_tabulate(
            angle_min_rad,
            angle_max_rad,
            spring_stiffness_nm_per_rad,
            spring_rest_rad,
            |q| Ok(caps(q)),
        )
    }

    /// [`Self::tabulate`] with a transmission model that can fail at an
    /// angle (e.g. a linkage that cannot reach it): its first error is
    /// returned.
    ///
    /// # Errors
    /// The first error of `caps`, or as [`Self::tabulate`].
    pub fn try_tabulate<E: From<crate::ControlError>>(
        angle_min_rad: f64,
        angle_max_rad: f64,
        spring_stiffness_nm_per_rad: f64,
        spring_rest_rad: f64,
        mut caps: impl FnMut(f64) -> Result<(f64, f64), E>,
    ) -> Result<Self, E> {
        let mut envelope = Self {
            angle_min_rad,
            angle_max_rad,
            drive_torque_cap_nm: [0.0; ENVELOPE_POINTS],
            speed_cap_rad_per_s: [0.0; ENVELOPE_POINTS],
            spring_stiffness_nm_per_rad,
            spring_rest_rad,
        };
        envelope.check_range("envelope")?;
        for k in 0..ENVELOPE_POINTS {
            let (torque, speed) = caps(envelope.angle_at(k))?;
            envelope.drive_torque_cap_nm[k] = torque;
            envelope.speed_cap_rad_per_s[k] = speed;
        }
        envelope.check("envelope")?;
        Ok(envelope)
    }

    /// The `k`-th tabulated angle (rad).
    pub fn angle_at(&self, k: usize) -> f64 {
        self.angle_min_rad
            + (self.angle_max_rad - self.angle_min_rad) * k as f64 / (ENVELOPE_POINTS - 1) as f64
    }

    /// The spring's torque on the joint at angle `q` (N m).
    #[inline]
    pub fn spring_torque_nm(&self, q_rad: f64) -> f64 {
        -self.spring_stiffness_nm_per_rad * (q_rad - self.spring_rest_rad)
    }

    /// Drive torque cap and speed cap at angle `q`, linearly interpolated;
    /// `None` outside the tabulated range.
    #[inline]
    pub fn caps_at(&self, q_rad: f64) -> Option<(f64, f64)> {
        if !(q_rad >= self.angle_min_rad && q_rad <= self.angle_max_rad) {
            return None;
        }
        let x = (q_rad - self.angle_min_rad) / (self.angle_max_rad - self.angle_min_rad)
            * (ENVELOPE_POINTS - 1) as f64;
        let k = (x.floor() as usize).min(ENVELOPE_POINTS - 2);
        let w = x - k as f64;
        let lerp = |t: &[f64; ENVELOPE_POINTS]| t[k] + w * (t[k + 1] - t[k]);
        Some((lerp(&self.drive_torque_cap_nm), lerp(&self.speed_cap_rad_per_s)))
    }

    /// The largest drive torque cap over the range (N m).
    pub fn max_drive_torque_nm(&self) -> f64 {
        self.drive_torque_cap_nm.iter().copied().fold(0.0, f64::max)
    }

    /// Checks the range, the spring and every cap of joint `joint`.
    ///
    /// # Errors
    /// [`crate::ControlError::InvalidParameter`] naming
    /// `limits[joint].envelope.field`.
    pub fn validate(&self, joint: usize) -> Result<(), crate::ControlError> {
        self.check(&format!("limits[{joint}].envelope"))
    }

    /// The range and the spring, with parameters named `{prefix}.field`.
    fn check_range(&self, prefix: &str) -> Result<(), crate::ControlError> {
        let bad = |field: &str, value: f64, reason: &'static str| {
            Err(crate::ControlError::InvalidParameter {
                parameter: format!("{prefix}.{field}"),
                value,
                reason,
            })
        };
        if !(self.angle_min_rad.is_finite()
            && self.angle_max_rad.is_finite()
            && self.angle_max_rad > self.angle_min_rad)
        {
            return bad("angle_max_rad", self.angle_max_rad, "must be finite and > angle_min_rad");
        }
        if !(self.spring_stiffness_nm_per_rad.is_finite()
            && self.spring_stiffness_nm_per_rad >= 0.0)
        {
            return bad(
                "spring_stiffness_nm_per_rad",
                self.spring_stiffness_nm_per_rad,
                "must be finite and >= 0",
            );
        }
        if !self.spring_rest_rad.is_finite() {
            return bad("spring_rest_rad", self.spring_rest_rad, "must be finite");
        }
        Ok(())
    }

    /// Everything, with parameters named `{prefix}.field`.
    fn check(&self, prefix: &str) -> Result<(), crate::ControlError> {
        self.check_range(prefix)?;
        for k in 0..ENVELOPE_POINTS {
            let (t, s) = (self.drive_torque_cap_nm[k], self.speed_cap_rad_per_s[k]);
            for (field, v) in [("drive_torque_cap_nm", t), ("speed_cap_rad_per_s", s)] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(crate::ControlError::InvalidParameter {
                        parameter: format!("{prefix}.{field}[{k}]"),
                        value: v,
                        reason: "must be finite and > 0",
                    });
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A transmission `G(q) = 18 + 2 q` (rad/m) behind a 1000 N screw and a
    /// 0.4 m/s screw speed, with a 40 N m/rad spring relaxed at 0.1 rad.
    fn envelope() -> AngleEnvelope {
        AngleEnvelope::tabulate(0.0, 1.5, 40.0, 0.1, |q| {
            let g = 18.0 + 2.0 * q;
            (1000.0 / g, g * 0.4)
        })
        .unwrap()
    }

    #[test]
    fn interpolation_is_exact_at_the_table_and_close_between() {
        let e = envelope();
        for k in 0..ENVELOPE_POINTS {
            let q = e.angle_at(k);
            let (t, s) = e.caps_at(q).unwrap();
            assert!((t - 1000.0 / (18.0 + 2.0 * q)).abs() < 1e-12, "k {k}");
            assert!((s - (18.0 + 2.0 * q) * 0.4).abs() < 1e-12, "k {k}");
        }
        // Speed is linear in q: exact everywhere; torque is convex in q: the
        // chord lies above, within the second-order bound h^2/8 max|f''|.
        let h = 1.5 / (ENVELOPE_POINTS - 1) as f64;
        let bound = h * h / 8.0 * 2.0 * 1000.0 * 4.0 / 18.0f64.powi(3);
        for i in 0..=300 {
            let q = 1.5 * i as f64 / 300.0;
            let (t, s) = e.caps_at(q).unwrap();
            let exact = 1000.0 / (18.0 + 2.0 * q);
            assert!(t >= exact - 1e-12 && t - exact <= bound + 1e-12, "q {q}: {t} vs {exact}");
            assert!((s - (18.0 + 2.0 * q) * 0.4).abs() < 1e-12);
        }
        assert_eq!(e.caps_at(-1e-9), None);
        assert_eq!(e.caps_at(1.5 + 1e-9), None);
        assert_eq!(e.caps_at(f64::NAN), None);
    }

    #[test]
    fn spring_torque_restores_towards_rest() {
        let e = envelope();
        assert!(e.spring_torque_nm(0.1).abs() < 1e-15);
        assert!((e.spring_torque_nm(0.6) + 20.0).abs() < 1e-12);
        assert!((e.spring_torque_nm(0.0) - 4.0).abs() < 1e-12);
    }

    #[test]
    fn bad_envelopes_are_named() {
        let err = AngleEnvelope::tabulate(1.0, 1.0, 40.0, 0.0, |_| (1.0, 1.0)).unwrap_err();
        assert!(err.to_string().contains("envelope.angle_max_rad"), "{err}");
        let err = AngleEnvelope::tabulate(0.0, 1.0, -1.0, 0.0, |_| (1.0, 1.0)).unwrap_err();
        assert!(err.to_string().contains("spring_stiffness"), "{err}");
        let err = AngleEnvelope::tabulate(0.0, 1.0, 1.0, 0.0, |q| {
            (if q > 0.5 { f64::NAN } else { 1.0 }, 1.0)
        })
        .unwrap_err();
        assert!(err.to_string().contains("drive_torque_cap_nm[16]"), "{err}");
    }
}
