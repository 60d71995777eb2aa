//! The switched robust tracking/impedance controller of Thesis §5.4: the
//! knee and ankle gains `(Λ, K, I, b, k)` switch with the gait state, the hip
//! gains are fixed (Table XV).
//!
//! [`SwitchedGains`] is the thesis' 50-gain parameterization (5 states x 2
//! joints x 5 gains) for a plant with two MC joints (hip slide q1, hip q2)
//! followed by two IC joints (knee q3, ankle q4). The 50-vector order, used
//! by the optimizer, is state-major and, within a state, Table XIII's order:
//! `Λ3, K3, I3, b3, k3, Λ4, K4, I4, b4, k4`.

use crate::error::ControlError;
use crate::fsm::{GaitState, STATE_COUNT};
use crate::robust::{GainSet, Impedance};

/// Gains per state (10) times states (5).
pub const GAIN_COUNT: usize = 10 * STATE_COUNT;

/// Names of the 10 gains of one state, Table XIII order.
pub const STATE_GAIN_NAMES: [&str; 10] =
    ["Lambda3", "K3", "I3", "b3", "k3", "Lambda4", "K4", "I4", "b4", "k4"];

/// Table XIII: `(min, max)` of the 10 gains of one state, in
/// [`STATE_GAIN_NAMES`] order (Λ in 1/s, K in N m s/rad, I in kg m², b in
/// N m s/rad, k in N m/rad).
pub const TABLE_XIII_BOUNDS: [(f64, f64); 10] = [
    (1.0, 4000.0),
    (1.0, 4000.0),
    (0.01, 6.0),
    (1.0, 6000.0),
    (1.0, 75000.0),
    (1.0, 4000.0),
    (1.0, 4000.0),
    (0.01, 6.0),
    (1.0, 3000.0),
    (1.0, 75000.0),
];

/// Table XIV: the two initial candidates (high- and low-impedance cases of
/// the thesis' ref. \[28\]), one state's 10 gains each, repeated over the five
/// states to seed the population.
pub const TABLE_XIV_CANDIDATES: [[f64; 10]; 2] = [
    [230.0, 350.0, 0.1, 150.0, 1000.0, 300.0, 550.0, 0.1, 30.0, 400.0],
    [230.0, 350.0, 0.9, 500.0, 3000.0, 300.0, 550.0, 0.9, 250.0, 2000.0],
];

/// Table XV: hip gains `Λ1, Λ2` (1/s) and `K1` (N s/m), `K2` (N m s/rad).
pub const TABLE_XV_HIP: HipGains = HipGains { lambda: [155.0, 155.0], k: [155.0, 150.0] };

/// Table XVII (Appendix J): the thesis' optimized gains of its five trials,
/// `[trial][state][gain]` in [`STATE_GAIN_NAMES`] order.
pub const TABLE_XVII: [[[f64; 10]; 5]; 5] = {
    // Columns of the printed table, transposed to [trial][state][gain].
    const S: [[[f64; 5]; 10]; 5] = [
        [
            [2104.55, 2072.13, 1074.12, 2897.02, 3887.34],
            [3510.48, 339.96, 635.97, 3600.80, 3627.69],
            [0.60, 0.44, 5.49, 3.99, 3.30],
            [2859.94, 5041.61, 2975.51, 2212.36, 1559.57],
            [46428.67, 55453.93, 42016.98, 36983.24, 24394.90],
            [1289.75, 2711.00, 953.03, 2786.35, 2603.17],
            [2760.94, 3884.77, 3350.25, 1124.62, 990.47],
            [3.08, 1.34, 0.92, 2.04, 5.75],
            [201.52, 289.06, 1353.91, 2976.18, 1195.37],
            [662.00, 51525.59, 57692.63, 6193.19, 63314.20],
        ],
        [
            [840.20, 1180.68, 847.62, 2608.33, 895.00],
            [1642.72, 249.16, 2388.50, 3012.43, 2293.19],
            [5.05, 3.63, 1.13, 2.73, 2.48],
            [476.70, 507.42, 264.99, 190.86, 3431.62],
            [5517.38, 8505.50, 7792.28, 2529.88, 8554.47],
            [411.44, 1484.58, 1799.74, 3528.20, 2487.95],
            [2349.47, 3086.26, 853.52, 3939.37, 467.45],
            [5.52, 3.72, 4.75, 1.07, 2.51],
            [1240.47, 2994.85, 2640.80, 522.91, 2245.83],
            [3715.36, 3848.21, 4190.58, 74395.32, 1903.05],
        ],
        [
            [3926.98, 1314.79, 935.32, 1578.02, 44.21],
            [283.15, 999.83, 1309.65, 2286.33, 3958.97],
            [1.13, 0.63, 0.55, 4.15, 1.88],
            [4009.22, 1712.07, 613.32, 4104.68, 3074.07],
            [19596.31, 20026.24, 64006.87, 58063.54, 66237.25],
            [37.17, 810.28, 248.95, 2782.64, 728.87],
            [3389.48, 447.92, 987.10, 239.33, 889.69],
            [2.36, 1.55, 1.33, 3.65, 2.75],
            [1588.69, 1494.52, 1933.04, 548.65, 2036.18],
            [42832.44, 41845.03, 47102.95, 68449.88, 34863.64],
        ],
        [
            [695.70, 488.79, 1261.56, 1062.97, 1677.96],
            [3911.88, 2989.00, 1206.15, 1052.94, 3860.55],
            [1.90, 2.36, 2.10, 0.70, 2.89],
            [1267.55, 1043.15, 3530.01, 500.00, 707.29],
            [38853.24, 3000.00, 51825.81, 68264.84, 24772.57],
            [3477.74, 2961.47, 495.94, 3868.01, 278.95],
            [671.86, 2503.44, 1390.67, 824.59, 1338.31],
            [3.32, 1.35, 3.87, 3.17, 1.89],
            [2741.74, 1354.73, 1306.85, 2865.91, 1453.44],
            [58165.57, 47725.56, 49530.21, 61164.89, 19111.19],
        ],
        [
            [1294.74, 2431.33, 1499.49, 1153.22, 2967.92],
            [816.46, 2962.23, 2162.88, 1960.42, 167.88],
            [1.00, 1.23, 2.97, 2.09, 0.95],
            [150.00, 4903.62, 3037.19, 772.85, 2137.13],
            [55066.01, 72544.84, 69714.07, 72281.89, 53811.24],
            [3540.41, 994.05, 329.88, 2417.60, 3032.79],
            [310.32, 757.90, 2741.41, 550.00, 3572.16],
            [2.07, 1.17, 5.71, 3.00, 1.63],
            [2195.18, 1245.47, 1350.52, 1110.14, 2538.19],
            [59146.21, 13357.86, 73791.00, 48473.00, 69428.06],
        ],
    ];
    // S is [state][gain][trial]; transpose.
    let mut out = [[[0.0; 10]; 5]; 5];
    let mut trial = 0;
    while trial < 5 {
        let mut state = 0;
        while state < 5 {
            let mut gain = 0;
            while gain < 10 {
                out[trial][state][gain] = S[state][gain][trial];
                gain += 1;
            }
            state += 1;
        }
        trial += 1;
    }
    out
};

/// Fixed gains of the two motion-controlled hip joints.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HipGains {
    /// `Λ1` (slide, 1/s) and `Λ2` (hip, 1/s).
    pub lambda: [f64; 2],
    /// `K1` (slide, N s/m) and `K2` (hip, N m s/rad).
    pub k: [f64; 2],
}

/// The 50 switched gains plus the fixed hip gains.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SwitchedGains {
    hip: HipGains,
    states: [[f64; 10]; STATE_COUNT],
}

impl SwitchedGains {
    /// From the optimizer's 50-vector (order in the module docs).
    ///
    /// # Errors
    /// [`ControlError::DimensionMismatch`] unless 50 values;
    /// [`ControlError::InvalidParameter`] naming `state2.k3` etc. for a value
    /// that is not finite and positive.
    pub fn from_vector(x: &[f64], hip: HipGains) -> Result<Self, ControlError> {
        crate::error::check_len("gains", GAIN_COUNT, x.len())?;
        let mut states = [[0.0; 10]; STATE_COUNT];
        for (s, row) in states.iter_mut().enumerate() {
            row.copy_from_slice(&x[10 * s..10 * s + 10]);
        }
        Self::new(hip, states)
    }

    /// From one state's 10 gains repeated over all five states (how the
    /// thesis turned the Table XIV candidates into 50-gain seeds).
    ///
    /// # Errors
    /// As [`SwitchedGains::from_vector`].
    pub fn repeated(state_gains: [f64; 10], hip: HipGains) -> Result<Self, ControlError> {
        Self::new(hip, [state_gains; STATE_COUNT])
    }

    /// From a `[state][gain]` table.
    ///
    /// # Errors
    /// As [`SwitchedGains::from_vector`].
    ///
    /// # Example
    /// ```
    /// use controllers::switched::{SwitchedGains, TABLE_XV_HIP, TABLE_XVII};
    /// let trial1 = SwitchedGains::new(TABLE_XV_HIP, TABLE_XVII[0])?;
    /// assert_eq!(trial1.to_vector().len(), 50);
    /// # Ok::<(), controllers::ControlError>(())
    /// ```
    pub fn new(hip: HipGains, states: [[f64; 10]; STATE_COUNT]) -> Result<Self, ControlError> {
        for (i, &g) in hip.lambda.iter().chain(&hip.k).enumerate() {
            crate::error::check_positive(format!("hip[{i}]"), g)?;
        }
        for (s, row) in states.iter().enumerate() {
            for (g, &v) in row.iter().enumerate() {
                crate::error::check_positive(format!("state{s}.{}", STATE_GAIN_NAMES[g]), v)?;
            }
        }
        Ok(Self { hip, states })
    }

    /// The 50-vector.
    pub fn to_vector(&self) -> Vec<f64> {
        self.states.iter().flatten().copied().collect()
    }

    /// The hip gains.
    pub fn hip(&self) -> HipGains {
        self.hip
    }

    /// The 10 gains of `state`.
    pub fn state(&self, state: GaitState) -> &[f64; 10] {
        &self.states[state.index()]
    }

    /// The [`GainSet`] of `state` for the 4-joint plant (q1, q2 MC; q3, q4 IC).
    pub fn gain_set(&self, state: GaitState) -> GainSet {
        let g = &self.states[state.index()];
        GainSet {
            lambda: vec![self.hip.lambda[0], self.hip.lambda[1], g[0], g[5]],
            k: vec![self.hip.k[0], self.hip.k[1], g[1], g[6]],
            impedance: vec![
                Impedance { inertia: g[2], damping: g[3], stiffness: g[4] },
                Impedance { inertia: g[7], damping: g[8], stiffness: g[9] },
            ],
        }
    }

    /// All five gain sets, indexed by [`GaitState::index`].
    pub fn gain_sets(&self) -> Vec<GainSet> {
        GaitState::ALL.iter().map(|&s| self.gain_set(s)).collect()
    }
}

/// Share of the zero-order-hold stability limit a sampled controller's
/// gains are held to by [`capped_for_sampling`]: a pole `p` (1/s) of the
/// held loop is stable for `p T < 2`; the cap keeps `p T <= 1/2`.
pub const SAMPLED_POLE_STEP: f64 = 0.5;

/// One state's 10 gains ([`STATE_GAIN_NAMES`] order) reduced so that a
/// controller sampled every `period_s` can hold them: the three fast poles
/// of the law are kept at `p T <= SAMPLED_POLE_STEP`:
/// - the velocity feedback `-K_j r_j` on the apparent inertia
///   `1 / (M^-1)_jj` (pole `K_j (M^-1)_jj`; `inverse_inertia` holds the
///   largest `(M^-1)_jj` of the knee and ankle over the stride,
///   [`crate::stride::StrideSetup::largest_inverse_inertia`]);
/// - the error filter `r = q~' + Λ q~` (pole `Λ_j`);
/// - the target impedance's damping `b_j / I_j`.
///
/// For a held command `u_k` the first is the forward-Euler step of
/// `r' = -K (M^-1)_jj r`, stable for `K (M^-1)_jj T < 2`; the margin of 4
/// leaves room for the coupling the scalar bound ignores. Gains already
/// below their cap are unchanged; none goes below Table XIII's lower bound.
/// A rule for seeding a sampled-data optimization, not a stability proof.
pub fn capped_for_sampling(
    gains: [f64; 10],
    inverse_inertia: [f64; 2],
    period_s: f64,
) -> [f64; 10] {
    let mut out = gains;
    for (j, &inv) in inverse_inertia.iter().enumerate() {
        let (lambda, k, inertia, damping) = (5 * j, 5 * j + 1, 5 * j + 2, 5 * j + 3);
        let cap = |value: f64, pole_per_unit: f64, index: usize| {
            let bound = SAMPLED_POLE_STEP / (period_s * pole_per_unit);
            value.min(bound).max(TABLE_XIII_BOUNDS[index].0)
        };
        out[k] = cap(gains[k], inv, k);
        out[lambda] = cap(gains[lambda], 1.0, lambda);
        out[damping] = cap(gains[damping], 1.0 / gains[inertia], damping);
    }
    out
}

/// Table XIII bounds for all 50 gains (the per-state bounds repeated).
pub fn table_xiii_bounds_50() -> Vec<(f64, f64)> {
    (0..STATE_COUNT).flat_map(|_| TABLE_XIII_BOUNDS).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vector_round_trip_and_layout() {
        let x: Vec<f64> = (0..50).map(|i| 1.0 + i as f64).collect();
        let g = SwitchedGains::from_vector(&x, TABLE_XV_HIP).unwrap();
        assert_eq!(g.to_vector(), x);
        // State 2 (late stance), k4 is the 10th gain: x[2*10 + 9] = 30.
        let set = g.gain_set(GaitState::LateStance);
        approx::assert_abs_diff_eq!(set.impedance[1].stiffness, 30.0);
        approx::assert_abs_diff_eq!(set.lambda[2], 21.0);
        approx::assert_abs_diff_eq!(set.k[3], 27.0);
        approx::assert_abs_diff_eq!(set.lambda[0], 155.0);
        approx::assert_abs_diff_eq!(set.k[1], 150.0);
        set.validate(4, 2).unwrap();
    }

    #[test]
    fn printed_tables_are_inside_table_xiii() {
        // Table XIV seeds and every Table XVII gain lie within Table XIII's
        // ranges (a transcription error would likely break this).
        let within = |row: &[f64; 10]| {
            row.iter().zip(TABLE_XIII_BOUNDS).all(|(v, (lo, hi))| *v >= lo && *v <= hi)
        };
        assert!(TABLE_XIV_CANDIDATES.iter().all(within));
        for trial in &TABLE_XVII {
            assert!(trial.iter().all(within));
        }
        // Spot checks against the printed Appendix J: trial 1 state 0 k3, trial
        // 5 state 4 k4, trial 3 state 2 Λ4.
        approx::assert_abs_diff_eq!(TABLE_XVII[0][0][4], 46428.67);
        approx::assert_abs_diff_eq!(TABLE_XVII[4][4][9], 69428.06);
        approx::assert_abs_diff_eq!(TABLE_XVII[2][2][5], 248.95);
    }

    #[test]
    fn sampling_caps_the_three_fast_poles_only() {
        // Table XIV candidate 1 at 1 kHz with (M^-1)_33 = 8.56, (M^-1)_44 =
        // 44.6 1/(kg m^2): K3 <= 0.5 / (1e-3 * 8.56) = 58.4, K4 <= 11.2,
        // b3 <= 0.5 * 0.1 / 1e-3 = 50, b4 = 30 <= 50 kept, Λ <= 500 kept.
        let capped = capped_for_sampling(TABLE_XIV_CANDIDATES[0], [8.56, 44.6], 1e-3);
        approx::assert_relative_eq!(capped[1], 0.5 / (1e-3 * 8.56), max_relative = 1e-12);
        approx::assert_relative_eq!(capped[6], 0.5 / (1e-3 * 44.6), max_relative = 1e-12);
        approx::assert_relative_eq!(capped[3], 50.0, max_relative = 1e-12);
        for i in [0, 2, 4, 5, 7, 8, 9] {
            approx::assert_abs_diff_eq!(capped[i], TABLE_XIV_CANDIDATES[0][i]);
        }
        // At 500 Hz Λ4 = 300 > 0.5 / 2e-3 = 250 is capped too; at 10 Hz
        // every cap falls to Table XIII's lower bound at most.
        approx::assert_abs_diff_eq!(
            capped_for_sampling(TABLE_XIV_CANDIDATES[0], [8.56, 44.6], 2e-3)[5],
            250.0
        );
        let slow = capped_for_sampling(TABLE_XIV_CANDIDATES[1], [8.56, 44.6], 0.1);
        assert!(slow.iter().zip(TABLE_XIII_BOUNDS).all(|(v, (lo, hi))| *v >= lo && *v <= hi));
    }

    #[test]
    fn bad_gain_names_its_place() {
        let mut x = vec![1.0; 50];
        x[23] = -2.0; // state 2, gain 3 = b3
        let res = SwitchedGains::from_vector(&x, TABLE_XV_HIP);
        assert!(
            matches!(res, Err(ControlError::InvalidParameter { parameter, .. }) if parameter == "state2.b3")
        );
        assert!(matches!(
            SwitchedGains::from_vector(&x[..49], TABLE_XV_HIP),
            Err(ControlError::DimensionMismatch { .. })
        ));
    }
}
