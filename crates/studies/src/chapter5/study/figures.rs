//! The figures of a Chapter V study (thesis Figures 41-46): the plotted run,
//! its knee-energy split and the BBO convergence, written by `Plot::write`.

use std::path::Path;

use controllers::cost::StrideCost;
use controllers::physics::KneeEnergyReport;
use controllers::stride::{StrideRun, StrideSetup};
use controllers::switched::SwitchedGains;
use evo_opt::GenerationRecord;

use crate::StudyError;
use crate::report::{CsvTable, Figure, LinePlot};

/// What the figures show: the best run (or the first seed candidate's).
#[derive(Debug, Clone)]
pub(super) struct Plot {
    pub(super) setup: StrideSetup,
    pub(super) knee_power_w: Vec<f64>,
    pub(super) run: StrideRun,
    /// Generation and the best candidate's cost terms, per generation.
    pub(super) convergence: Vec<(f64, StrideCost)>,
    /// The plotted run's knee-energy split (`None`: evaluate-only).
    pub(super) knee_energy: Option<KneeEnergyReport>,
}

/// The knee-energy decomposition of `gains` on `setup`: the same stride run
/// again with the split's accumulators on (they leave the other states'
/// error norm as it is; the step sequence may differ at rounding level).
pub(super) fn energy_split(
    setup: &StrideSetup,
    gains: &SwitchedGains,
) -> Result<Option<KneeEnergyReport>, StudyError> {
    let mut split = setup.clone();
    split.physics = split.physics.with_knee_energy_split();
    Ok(split.simulate(gains)?.knee_energy)
}

/// The best candidate's cost terms per generation, re-evaluated (once per
/// distinct candidate).
pub(super) fn convergence(
    setup: &StrideSetup,
    history: &[GenerationRecord],
) -> Result<Vec<(f64, StrideCost)>, StudyError> {
    let mut out = Vec::with_capacity(history.len());
    let mut last: Option<(Vec<f64>, StrideCost)> = None;
    for h in history {
        let c = match &last {
            Some((v, c)) if *v == h.best_values => *c,
            _ => {
                let c = setup.cost(&SwitchedGains::from_vector(&h.best_values, setup.hip)?)?;
                last = Some((h.best_values.clone(), c));
                c
            }
        };
        out.push((h.generation as f64, c));
    }
    Ok(out)
}

impl Plot {
    /// Figures 40-46 and `best_run.csv`.
    pub(super) fn write(&self, out_dir: &Path) -> Result<(), StudyError> {
        let (setup, run) = (&self.setup, &self.run);
        let t = &run.time_s;
        if run.q[0].len() != t.len() {
            eprintln!(
                "chapter5: the plotted run failed ({:?}); no trajectory figures",
                run.failure
            );
            return Ok(());
        }
        // Figure 40: convergence of the best cost and its terms (terms
        // re-evaluated for the best candidate of each generation).
        if !self.convergence.is_empty() {
            let gens: Vec<f64> = self.convergence.iter().map(|(g, _)| *g).collect();
            let terms: Vec<StrideCost> = self.convergence.iter().map(|(_, c)| *c).collect();
            let pick = |f: fn(&StrideCost) -> f64| terms.iter().map(f).collect::<Vec<f64>>();
            Figure::new(2)
                .panel(LinePlot::new("best cost (5.21)", "generation", "cost").series(
                    "cost",
                    &gens,
                    &pick(|c| c.cost),
                ))
                .panel(
                    LinePlot::new("tracking terms", "generation", "RMS (rad)")
                        .series("q3", &gens, &pick(|c| c.q3_rms_rad))
                        .series("q4", &gens, &pick(|c| c.q4_rms_rad)),
                )
                .panel(LinePlot::new("energy term", "generation", "E3 cost (J)").series(
                    "E3",
                    &gens,
                    &pick(|c| c.e3_cost_j),
                ))
                .panel(LinePlot::new("GRF term", "generation", "GRF RMS (N)").series(
                    "GRF",
                    &gens,
                    &pick(|c| c.grf_rms_n),
                ))
                .write(&out_dir.join("fig40_convergence.svg"))?;
        }
        // Figure 41: tracking of all four joints.
        let names = ["q1 hip slide (m)", "q2 hip (rad)", "q3 knee (rad)", "q4 ankle (rad)"];
        let mut fig = Figure::new(2);
        for (j, name) in names.iter().enumerate() {
            fig = fig.panel(
                LinePlot::new(name, "time (s)", name)
                    .series("simulated", t, &run.q[j])
                    .dashed_series("reference", t, setup.reference.positions(j)),
            );
        }
        fig.write(&out_dir.join("fig41_tracking.svg"))?;
        // Figure 42: vertical GRF.
        LinePlot::new("vertical GRF", "time (s)", "force (N)")
            .series("simulated total", t, &run.grf_vertical_n)
            .series("heel", t, &run.heel_vertical_n)
            .series("toe", t, &run.toe_vertical_n)
            .dashed_series("measured", t, &setup.grf_reference_n)
            .write(&out_dir.join("fig42_grf.svg"))?;
        // Figure 43: FSM state.
        let states: Vec<f64> = run.state.iter().map(|&s| s as f64).collect();
        LinePlot::new("gait state (0 early stance .. 4 swing extension)", "time (s)", "state")
            .series("state", t, &states)
            .write(&out_dir.join("fig43_states.svg"))?;
        // Figure 44: control efforts.
        let mut fig = Figure::new(2);
        let unames = ["u1 slide (N)", "u2 hip (N m)", "u3 knee (N m)", "u4 ankle (N m)"];
        for (j, name) in unames.iter().enumerate() {
            fig = fig.panel(LinePlot::new(name, "time (s)", name).series("u", t, &run.u[j]));
        }
        fig.write(&out_dir.join("fig44_torques.svg"))?;
        // Figure 45: ΔE3 over the stride vs the reference.
        let mut e_ref = vec![0.0; t.len()];
        for k in 1..t.len() {
            e_ref[k] = e_ref[k - 1]
                - 0.5 * (self.knee_power_w[k] + self.knee_power_w[k - 1]) * (t[k] - t[k - 1]);
        }
        LinePlot::new("energy absorbed at the knee", "time (s)", "ΔE3 (J)")
            .series("simulated -∫u3 q3' dt", t, &run.knee_absorbed_j)
            .dashed_series("reference -∫P_knee dt", t, &e_ref)
            .write(&out_dir.join("fig45_delta_e3.svg"))?;
        // Figure 46: where the best trial's absorbed knee energy comes from,
        // per FSM state (thesis state numbers on the x axis).
        if let Some(e) = &self.knee_energy {
            let states: Vec<f64> = (0..e.per_state.len()).map(|k| k as f64).collect();
            let part = |f: fn(&controllers::physics::KneeEnergySplit) -> f64| -> Vec<f64> {
                e.per_state.iter().map(f).collect()
            };
            LinePlot::new(
                "knee energy split per state (0 early .. 2 late stance, 3-4 swing)",
                "FSM state",
                "absorbed (J)",
            )
            .series("total", &states, &part(|p| p.total_j))
            .series("reference tracking", &states, &part(|p| p.reference_tracking_j))
            .series("inertia/gravity deviation", &states, &part(|p| p.inertia_gravity_deviation_j))
            .series("vertical ground force", &states, &part(|p| p.vertical_ground_j))
            .series("friction", &states, &part(|p| p.horizontal_friction_j))
            .dashed_series("switching (5 ms windows)", &states, &part(|p| p.switching_transient_j))
            .write(&out_dir.join("fig46_knee_energy_split.svg"))?;
        }
        let mut csv = CsvTable::new()
            .column("time (s)", t)?
            .column("q1 (m)", &run.q[0])?
            .column("q2 (rad)", &run.q[1])?
            .column("q3 (rad)", &run.q[2])?
            .column("q4 (rad)", &run.q[3])?
            .column("q3_ref (rad)", setup.reference.positions(2))?
            .column("q4_ref (rad)", setup.reference.positions(3))?
            .column("u3 (N m)", &run.u[2])?
            .column("u4 (N m)", &run.u[3])?
            .column("grf_sim (N)", &run.grf_vertical_n)?
            .column("grf_ref (N)", &setup.grf_reference_n)?
            .column("delta_e3_sim (J)", &run.knee_absorbed_j)?
            .column("delta_e3_ref (J)", &e_ref)?;
        csv = csv.column("state (-)", &states)?;
        csv.write(&out_dir.join("best_run.csv"))?;
        Ok(())
    }
}
