//! The text table of a Chapter III run beside the thesis' values
//! ([`Report::table`], what `reproduce chapter3` prints and `table.txt` holds).

use std::path::Path;

use actuator::design::values_from_design;
use actuator::simulate::StrideSimulation;

use super::{PolishedTrial, Report, thesis};

fn row(what: &str, ours: f64, thesis: Option<f64>) -> String {
    match thesis {
        Some(th) => {
            format!("{what:<46} {ours:>12.5} {th:>12.5} {:>+9.2} %", 100.0 * (ours - th) / th.abs())
        }
        None => format!("{what:<46} {ours:>12.5} {:>12} {:>11}", "-", "-"),
    }
}

impl Report {
    /// The table of the run beside the thesis' values (what `reproduce
    /// chapter3` prints and writes to `table.txt`), naming `dir` as where
    /// the outputs are.
    pub fn table(&self, dir: &Path) -> String {
        let r = &self.runs;
        let comparable = self.summary.comparable_with_thesis;
        let th = |v: f64| comparable.then_some(v);
        let (_, basic_bbo_sim) = &r.basic_trials[r.best_basic];
        let basic_seed = self.summary.bbo_basic.seed;
        let (bmin, bmax) =
            (self.summary.bbo_basic.spread_c.min, self.summary.bbo_basic.spread_c.max);
        let (gmin, gmax) =
            (self.summary.bbo_generalized_spread_c.min, self.summary.bbo_generalized_spread_c.max);
        let (pmin, pmax) = (
            self.summary.bbo_generalized_polished_spread_c.min,
            self.summary.bbo_generalized_polished_spread_c.max,
        );
        let mut out = String::new();
        let push = |out: &mut String, s: String| {
            out.push_str(&s);
            out.push('\n');
        };
        push(&mut out, format!("Chapter III reproduction — input: {}", self.summary.input));
        if !comparable {
            push(&mut out, "NOTE: not the thesis' CC stride; thesis columns omitted.".into());
        }
        push(
            &mut out,
            format!("{:<46} {:>12} {:>12} {:>11}", "quantity", "ours", "thesis", "diff"),
        );
        let s =
            |r: &Result<StrideSimulation, actuator::ActuatorError>,
             f: fn(&StrideSimulation) -> f64| { r.as_ref().map(f).unwrap_or(f64::NAN) };
        push(&mut out, "-- Table IV, basic model".into());
        push(
            &mut out,
            row(
                "charge gain (C)",
                s(&r.basic_iv, |x| x.summary.charge_gain_c),
                th(thesis::BASIC_CHARGE_C),
            ),
        );
        push(
            &mut out,
            row(
                "capacitor energy gain (J)",
                s(&r.basic_iv, |x| x.summary.capacitor_energy_gain_j),
                th(thesis::BASIC_ENERGY_J),
            ),
        );
        push(
            &mut out,
            row(
                "net human input (J)",
                s(&r.basic_iv, |x| x.summary.human_energy_j),
                th(thesis::HUMAN_ENERGY_J),
            ),
        );
        push(
            &mut out,
            row(
                "peak axial force (3.25) (N)",
                s(&r.basic_iv, |x| x.summary.peak_axial_force_n),
                th(thesis::PEAK_AXIAL_FORCE_N),
            ),
        );
        push(
            &mut out,
            row(
                "tracking RMS (3.24) (rad)",
                s(&r.basic_iv, |x| x.summary.tracking_rms_rad),
                th(thesis::BASIC_RMS_RAD),
            ),
        );
        push(
            &mut out,
            row("armature loss (J)", s(&r.basic_iv, |x| x.summary.armature_loss_j), None),
        );
        push(
            &mut out,
            row("energy residual (J)", s(&r.basic_iv, |x| x.summary.energy_residual_j), None),
        );
        push(&mut out, "-- Table IV, complex friction model".into());
        push(
            &mut out,
            row(
                "preload F_P = 10 % peak (N)",
                self.summary.basic_table_iv.preload_n,
                th(thesis::PRELOAD_N),
            ),
        );
        push(
            &mut out,
            row(
                "charge gain (C)",
                s(&r.complex_iv, |x| x.summary.charge_gain_c),
                th(thesis::COMPLEX_CHARGE_C),
            ),
        );
        push(
            &mut out,
            row(
                "capacitor energy gain (J)",
                s(&r.complex_iv, |x| x.summary.capacitor_energy_gain_j),
                th(thesis::COMPLEX_ENERGY_J),
            ),
        );
        push(
            &mut out,
            row(
                "lowest screw efficiency",
                s(&r.complex_iv, |x| x.summary.min_screw_efficiency),
                th(thesis::COMPLEX_MIN_EFFICIENCY),
            ),
        );
        push(
            &mut out,
            row("friction loss (J)", s(&r.complex_iv, |x| x.summary.friction_loss_j), None),
        );
        push(
            &mut out,
            row("armature loss (J)", s(&r.complex_iv, |x| x.summary.armature_loss_j), None),
        );
        push(
            &mut out,
            row(
                "tracking RMS (3.24) (rad)",
                s(&r.complex_iv, |x| x.summary.tracking_rms_rad),
                th(thesis::COMPLEX_RMS_RAD),
            ),
        );
        push(
            &mut out,
            row("energy residual (J)", s(&r.complex_iv, |x| x.summary.energy_residual_j), None),
        );
        push(&mut out, "-- Table V trial 1, generalized friction model".into());
        push(
            &mut out,
            row(
                "charge gain (C)",
                s(&r.gen_v1, |x| x.summary.charge_gain_c),
                th(thesis::GEN_CHARGE_C),
            ),
        );
        push(
            &mut out,
            row(
                "capacitor energy gain (J)",
                s(&r.gen_v1, |x| x.summary.capacitor_energy_gain_j),
                th(thesis::GEN_ENERGY_J),
            ),
        );
        push(
            &mut out,
            row(
                "friction loss (J)",
                s(&r.gen_v1, |x| x.summary.friction_loss_j),
                th(thesis::GEN_FRICTION_J),
            ),
        );
        push(
            &mut out,
            row("imbalance - friction (J)", s(&r.gen_v1, |x| x.summary.energy_residual_j), None),
        );
        push(
            &mut out,
            row(
                "tracking RMS (3.24) (rad)",
                s(&r.gen_v1, |x| x.summary.tracking_rms_rad),
                th(thesis::GEN_RMS_RAD),
            ),
        );
        push(
            &mut out,
            format!(
                "-- BBO basic model, five trials ({} x {}; all ten trials {:.1} s wall)",
                r.settings.population_size, r.settings.generations, r.bbo_secs
            ),
        );
        for (k, (t, sim)) in r.basic_trials.iter().enumerate() {
            push(
                &mut out,
                format!(
                    "trial {} (seed {}, {:.1} s, {} of {} candidates infeasible): lead {} mm/rev, charge gain {:.5} C, max |u| {:.6}",
                    k + 1,
                    t.seed,
                    t.secs,
                    t.run.infeasible_evaluations(),
                    t.run.evaluations,
                    t.best.lead_mm_per_rev,
                    sim.summary.charge_gain_c,
                    sim.summary.max_abs_converter_ratio
                ),
            );
        }
        push(
            &mut out,
            format!(
                "five-trial charge gain spread: {bmin:.5} .. {bmax:.5} C; best: seed {basic_seed}"
            ),
        );
        push(
            &mut out,
            row(
                "best charge gain, BBO (C)",
                basic_bbo_sim.summary.charge_gain_c,
                th(thesis::BASIC_CHARGE_C),
            ),
        );
        push(
            &mut out,
            row(
                "best charge gain, BBO + polish (C)",
                r.basic_best_sim.summary.charge_gain_c,
                th(thesis::BASIC_CHARGE_C),
            ),
        );
        push(&mut out, format!("   design {:?}", values_from_design(&r.basic_best)));
        push(&mut out, row("complex at optimum: preload (N)", r.preload_opt, None));
        push(
            &mut out,
            row(
                "complex at optimum: charge gain (C)",
                s(&r.complex_opt, |x| x.summary.charge_gain_c),
                None,
            ),
        );
        push(
            &mut out,
            format!(
                "-- BBO generalized model, five trials ({} x {})",
                r.settings.population_size, r.settings.generations
            ),
        );
        for (k, PolishedTrial { seed, run, best, sim, secs, polished_sim, .. }) in
            r.gen_trials.iter().enumerate()
        {
            let (tq, te, tf) = thesis::TABLE_V[k];
            push(
                &mut out,
                format!(
                    "trial {} (seed {seed}, {secs:.1} s, {} of {} candidates infeasible): lead {} mm/rev",
                    k + 1,
                    run.infeasible_evaluations(),
                    run.evaluations,
                    best.lead_mm_per_rev
                ),
            );
            push(&mut out, row("   charge gain (C)", sim.summary.charge_gain_c, th(tq)));
            push(
                &mut out,
                row("   capacitor energy gain (J)", sim.summary.capacitor_energy_gain_j, th(te)),
            );
            push(&mut out, row("   friction loss (J)", sim.summary.friction_loss_j, th(tf)));
            push(
                &mut out,
                row("   after polish: charge gain (C)", polished_sim.summary.charge_gain_c, th(tq)),
            );
        }
        push(
            &mut out,
            format!(
                "five-trial charge gain spread: {gmin:.5} .. {gmax:.5} C (thesis 0.055 .. 0.060 C)"
            ),
        );
        push(&mut out, format!("after Nelder-Mead polish:      {pmin:.5} .. {pmax:.5} C"));
        push(
            &mut out,
            format!(
                "-- BBO complex friction model, screw sized per candidate (not in the thesis), five trials ({} x {})",
                r.settings.population_size, r.settings.generations
            ),
        );
        for (k, (PolishedTrial { seed, run, best, sim, secs, polished_sim, .. }, preload_n)) in
            r.complex_trials.iter().enumerate()
        {
            push(
                &mut out,
                format!(
                    "trial {} (seed {seed}, {secs:.1} s, {} of {} candidates infeasible): lead {} mm/rev, preload {preload_n:.1} N, charge gain {:.5} C ({:.5} C polished), friction {:.3} J, armature {:.3} J, lowest screw efficiency {:.4}",
                    k + 1,
                    run.infeasible_evaluations(),
                    run.evaluations,
                    best.lead_mm_per_rev,
                    sim.summary.charge_gain_c,
                    polished_sim.summary.charge_gain_c,
                    sim.summary.friction_loss_j,
                    sim.summary.armature_loss_j,
                    sim.summary.min_screw_efficiency,
                ),
            );
        }
        push(
            &mut out,
            format!(
                "complex at the BBO basic optimum: {}",
                match &r.complex_opt {
                    Ok(_) => "feasible".to_string(),
                    Err(e) => e.to_string(),
                }
            ),
        );
        for d in &self.summary.diagnostics {
            push(&mut out, d.to_string());
        }
        push(
            &mut out,
            format!("wall time: {:.1} s; outputs in {}", self.summary.wall_time_s, dir.display()),
        );
        out
    }
}
