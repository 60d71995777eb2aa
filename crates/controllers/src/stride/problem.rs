//! The 50-gain optimization problem of Thesis §5.5.

use evo_opt::{Problem, SearchSpace, Variable};

use super::StrideSetup;
use crate::error::ControlError;
use crate::switched::{GAIN_COUNT, STATE_GAIN_NAMES, SwitchedGains, table_xiii_bounds_50};

/// The 50-gain optimization of Thesis §5.5 as an `evo-opt` problem: Table
/// XIII bounds per state, cost (5.21).
#[derive(Debug, Clone)]
pub struct GainProblem<'a> {
    setup: &'a StrideSetup,
    pub(super) space: SearchSpace,
}

impl<'a> GainProblem<'a> {
    /// The problem over `setup`; variable names `state{s}.{gain}`.
    ///
    /// # Errors
    /// [`ControlError::InvalidParameter`] if the search space cannot be
    /// built (not expected for Table XIII).
    pub fn new(setup: &'a StrideSetup) -> Result<Self, ControlError> {
        let vars = table_xiii_bounds_50()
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
        Ok(Self { setup, space })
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
        match SwitchedGains::from_vector(param, self.setup.hip) {
            Ok(g) => Ok(self.setup.cost(&g)?.cost),
            // A gain outside (0, inf) cannot be drawn from Table XIII; treat
            // as infeasible rather than aborting the run.
            Err(_) => Ok(f64::INFINITY),
        }
    }

    /// `chapter5-gains {hash}`: an [`evo_opt::TagHasher`] hash over
    /// everything the cost (5.21) reads, so that a checkpoint of another
    /// stride or setting is refused: the reference samples (times,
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
