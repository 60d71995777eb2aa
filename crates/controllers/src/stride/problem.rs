//! The 50-gain optimization problem of Thesis §5.5.

use evo_opt::{Problem, SearchSpace, Variable};

use super::StrideSetup;
use crate::error::ControlError;
use crate::switched::{
    GAIN_COUNT, SAMPLED_POLE_STEP, STATE_GAIN_NAMES, SwitchedGains, TABLE_XIII_BOUNDS,
    capped_for_sampling, table_xiii_bounds_50,
};

/// The 50-gain optimization of Thesis §5.5 as an `evo-opt` problem: Table
/// XIII bounds per state, cost (5.21).
///
/// For a sampled controller ([`crate::physics::ControllerTiming::Sampled`])
/// the space leaves out the gains its rate cannot hold, by the rule of
/// [`crate::switched::capped_for_sampling`]: the upper bounds of `K_j` and
/// `Λ_j` are capped, and a candidate with `b_j / I_j` above its cap is
/// infeasible (`+inf`, the thesis' penalty). Without the caps the
/// optimization drifts to the edge of the held loop's stability, where the
/// FSM's switch instants, and so the cost, change with an integrator
/// tolerance.
#[derive(Debug, Clone)]
pub struct GainProblem<'a> {
    setup: &'a StrideSetup,
    pub(super) space: SearchSpace,
    /// The sample period (s) of a sampled controller.
    sample_period_s: Option<f64>,
}

impl<'a> GainProblem<'a> {
    /// The problem over `setup`; variable names `state{s}.{gain}`.
    ///
    /// # Errors
    /// [`ControlError::InvalidParameter`] if the search space cannot be
    /// built (not expected for Table XIII).
    pub fn new(setup: &'a StrideSetup) -> Result<Self, ControlError> {
        let sample_period_s = setup.physics.timing.period_s();
        let mut bounds = table_xiii_bounds_50();
        if let Some(period_s) = sample_period_s {
            let inverse = setup.largest_inverse_inertia()?;
            let upper: Vec<f64> = (0..10).map(|i| TABLE_XIII_BOUNDS[i].1).collect();
            let upper: [f64; 10] = upper.try_into().expect("ten gains");
            let capped = capped_for_sampling(upper, [inverse[2], inverse[3]], period_s);
            for (i, b) in bounds.iter_mut().enumerate() {
                // b's cap depends on I: checked per candidate in `cost`.
                if i % 5 != 3 {
                    b.1 = capped[i % 10];
                }
                if b.1 <= b.0 {
                    return Err(ControlError::InvalidParameter {
                        parameter: "controller rate (Hz)".into(),
                        value: 1.0 / period_s,
                        reason: "too low: a gain's cap falls to its Table XIII lower bound",
                    });
                }
            }
        }
        let vars = bounds
            .into_iter()
            .enumerate()
            .map(|(i, (lo, hi))| {
                Variable::continuous(
                    format!("state{}.{}", i / 10, STATE_GAIN_NAMES[i % 10]),
                    lo,
                    hi,
                )
            })
            .collect();
        let space = SearchSpace::new(vars).map_err(|e| ControlError::InvalidParameter {
            parameter: "search space".into(),
            value: GAIN_COUNT as f64,
            reason: if e.to_string().is_empty() {
                "invalid"
            } else {
                "evo-opt rejected Table XIII bounds"
            },
        })?;
        Ok(Self { setup, space, sample_period_s })
    }

    /// The setup.
    pub fn setup(&self) -> &StrideSetup {
        self.setup
    }
}

impl Problem for GainProblem<'_> {
    type Param = Vec<f64>;
    type Error = ControlError;

    fn space(&self) -> &SearchSpace {
        &self.space
    }

    fn param(&self, values: &[f64]) -> Vec<f64> {
        values.to_vec()
    }

    fn cost(&self, param: &Vec<f64>) -> Result<f64, ControlError> {
        if let Some(period_s) = self.sample_period_s {
            // b_j / I_j within its cap in every state (see the type's doc).
            let too_damped = param.chunks(5).any(|joint| {
                joint.len() == 5 && joint[3] * period_s > SAMPLED_POLE_STEP * joint[2]
            });
            if too_damped {
                return Ok(f64::INFINITY);
            }
        }
        match SwitchedGains::from_vector(param, self.setup.hip) {
            Ok(g) => Ok(self.setup.cost(&g)?.cost),
            // A gain outside (0, inf) cannot be drawn from Table XIII; treat
            // as infeasible rather than aborting the run.
            Err(_) => Ok(f64::INFINITY),
        }
    }

    /// `chapter5-gains {hash}`: an [`evo_opt::TagHasher`] hash over
    /// everything the cost (5.21) reads, so that a checkpoint of another
    /// stride, setting or version of this crate is refused: the crate's
    /// version, the reference samples (times,
    /// positions, velocities, accelerations), the measured GRF, the
    /// reference energy (the E3 target), the plant and nominal models, the
    /// contact parameters, friction (coefficient, belt speed, smoothing),
    /// derivative filter and heel offset, the FSM table, sensing, robust
    /// term, hip gains, integration settings, initial state, loop physics
    /// and the gain bounds. Numbers held in structs are hashed through their
    /// JSON form (shortest round-trip decimals, exact for finite values;
    /// infinite drive limits are `null`, the only non-finite value a valid
    /// setup holds); the data series bit for bit.
    fn tag(&self) -> String {
        let s = self.setup;
        let mut h = evo_opt::TagHasher::new();
        // The program: a checkpoint of another version of this crate (whose
        // closed loop may compute another cost) is refused too.
        h.write_str(concat!("controllers ", env!("CARGO_PKG_VERSION")));
        let r = &s.reference;
        h.write_f64s(r.time_s());
        for j in 0..r.joints() {
            h.write_f64s(r.positions(j));
            h.write_f64s(r.velocities(j));
            h.write_f64s(r.accelerations(j));
        }
        h.write_f64s(&s.grf_reference_n);
        let m = s.contact.model();
        let f = m.friction();
        h.write_f64s(&[
            s.reference_energy_j,
            s.contact.heel_offset_m(),
            f.mu(),
            f.belt_surface_velocity_m_per_s(),
            f.smoothing_velocity_m_per_s(),
            m.filter().time_constant_s(),
        ]);
        let json = |h: &mut evo_opt::TagHasher, v: Result<String, serde_json::Error>| {
            h.write_str(&v.unwrap_or_else(|e| format!("unserializable: {e}")));
        };
        json(&mut h, serde_json::to_string(&s.plant));
        json(&mut h, serde_json::to_string(&s.nominal));
        json(&mut h, serde_json::to_string(m.params()));
        json(&mut h, serde_json::to_string(&s.table));
        json(&mut h, serde_json::to_string(&s.sensing));
        json(&mut h, serde_json::to_string(&s.robust));
        json(&mut h, serde_json::to_string(&s.hip));
        json(&mut h, serde_json::to_string(&s.integration));
        json(&mut h, serde_json::to_string(&s.initial_state));
        json(&mut h, serde_json::to_string(&s.physics));
        json(&mut h, serde_json::to_string(&self.space));
        format!("chapter5-gains {}", h.finish_hex())
    }
}
