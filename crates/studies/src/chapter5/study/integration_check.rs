//! The integration check of a Chapter V study (`--check-integration`): the
//! baselines, trials and `--gains` vectors simulated with finer fixed steps,
//! tighter tolerances and the other method, written to
//! `integration_check.md` / `.json`.

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use controllers::hip::{Integration, Tolerances};
use controllers::stride::StrideSetup;
use controllers::switched::{SwitchedGains, TABLE_XIV_CANDIDATES, TABLE_XV_HIP, TABLE_XVII};

use super::FIXED_SUBSTEPS;
use super::summary::IntegrationRow;
use crate::StudyError;

/// The same setup integrated more finely: adaptive tolerances / 10, or a
/// fixed step / 4.
pub(super) fn finer(setup: &StrideSetup) -> StrideSetup {
    let mut fine = setup.clone();
    fine.integration = match setup.integration {
        Integration::Fixed { substeps, jacobian_every } => {
            Integration::Fixed { substeps: 4 * substeps, jacobian_every }
        }
        Integration::Adaptive(t) => Integration::Adaptive(t.scaled(0.1)),
    };
    fine
}

/// Integration study: the baselines, the trials of `summary.json` and any
/// `--gains` vectors simulated with fixed steps of 0.25 ms and 1/16 ms and
/// with error control at the run's tolerances x 1, 0.1 and 0.01 and with
/// the other method (ROS2 at `Tolerances::ros2` x 0.01, switches located);
/// writes
/// `integration_check.md` / `.json`.
pub(super) fn check_integration(
    previous_summary: Option<&Path>,
    setup: &StrideSetup,
    extra: &[(String, SwitchedGains)],
) -> Result<(String, Vec<IntegrationRow>), StudyError> {
    type Row = IntegrationRow;
    let mut sets: Vec<(String, SwitchedGains)> = Vec::new();
    for (k, c) in TABLE_XIV_CANDIDATES.iter().enumerate() {
        sets.push((
            format!("Table XIV candidate {}", k + 1),
            SwitchedGains::repeated(*c, TABLE_XV_HIP)?,
        ));
    }
    for (k, t) in TABLE_XVII.iter().enumerate() {
        sets.push((format!("Table XVII trial {}", k + 1), SwitchedGains::new(TABLE_XV_HIP, *t)?));
    }
    if let Some(path) = previous_summary
        && let Ok(text) = std::fs::read_to_string(path)
    {
        let bad = |reason: String| StudyError::Trial { path: path.to_owned(), reason };
        let summary: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
        for t in summary["trials"].as_array().into_iter().flatten() {
            let gains: Vec<f64> = t["gains"]
                .as_array()
                .ok_or_else(|| bad("a trial without gains".into()))?
                .iter()
                .filter_map(serde_json::Value::as_f64)
                .collect();
            let name = format!("summary.json trial seed {}", t["seed"]);
            sets.push((name, SwitchedGains::from_vector(&gains, setup.hip)?));
        }
    }
    sets.extend(extra.iter().cloned());
    // The run's own adaptive settings (--tolerance-scale, --jacobian-every).
    let base = match setup.integration {
        Integration::Adaptive(t) => t,
        Integration::Fixed { .. } => Tolerances::chapter5(),
    };
    let settings: Vec<(String, Integration)> = vec![
        (
            "fixed 0.25 ms".into(),
            Integration::Fixed { substeps: FIXED_SUBSTEPS, jacobian_every: 1 },
        ),
        (
            "fixed 0.0625 ms".into(),
            Integration::Fixed { substeps: 4 * FIXED_SUBSTEPS, jacobian_every: 1 },
        ),
        ("adaptive tol x1".into(), Integration::Adaptive(base)),
        ("adaptive tol x0.1".into(), Integration::Adaptive(base.scaled(0.1))),
        ("adaptive tol x0.01".into(), Integration::Adaptive(base.scaled(0.01))),
        (
            "ROS2 at Tolerances::ros2 x0.01, located (independent)".into(),
            Integration::Adaptive(Tolerances {
                switch_location_s: Some(1e-5),
                ..Tolerances::ros2().scaled(0.01)
            }),
        ),
    ];
    let mut rows = Vec::new();
    let mut md = String::from(
        "| gains | integration | q3 RMS (rad) | q4 RMS (rad) | GRF RMS (N) | ΔE3 (J) | cost | steps (rejected) | RHS calls | min step (s) | time (s) |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for (name, g) in &sets {
        for (label, integration) in &settings {
            let mut s = setup.clone();
            s.integration = *integration;
            let t0 = Instant::now();
            let run = s.simulate(g)?;
            let wall = t0.elapsed().as_secs_f64();
            let c = run.cost;
            let _ = writeln!(
                md,
                "| {name} | {label} | {:.6} | {:.6} | {:.2} | {:.4} | {:.4} | {} ({}) | {} | {:.2e} | {wall:.3} |",
                c.q3_rms_rad,
                c.q4_rms_rad,
                c.grf_rms_n,
                c.delta_e3_j,
                c.cost,
                run.stats.accepted_steps,
                run.stats.rejected_steps,
                run.stats.rhs_calls,
                run.stats.min_step_s,
            );
            eprintln!(
                "chapter5: {name}, {label}: cost {:.4}, ΔE3 {:.4} J, {} steps ({wall:.2} s){}",
                c.cost,
                c.delta_e3_j,
                run.stats.accepted_steps,
                run.failure.as_ref().map(|f| format!(" FAILED: {f}")).unwrap_or_default()
            );
            rows.push(Row {
                gains: name.clone(),
                integration: label.clone(),
                q3_rms_rad: c.q3_rms_rad,
                q4_rms_rad: c.q4_rms_rad,
                grf_rms_n: c.grf_rms_n,
                delta_e3_j: c.delta_e3_j,
                cost: c.cost,
                accepted_steps: run.stats.accepted_steps,
                rejected_steps: run.stats.rejected_steps,
                rhs_calls: run.stats.rhs_calls,
                min_step_s: run.stats.min_step_s,
                wall_time_s: wall,
                failure: run.failure.as_ref().map(ToString::to_string),
            });
        }
    }
    Ok((md, rows))
}
