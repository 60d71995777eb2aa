//! `tables.md` of a Chapter V study (baselines, thesis Tables XVI and XVII,
//! robustness, integration and FSM checks) and the Table XVI and XVII CSVs.

use std::fmt::Write as _;

use controllers::stride::StrideSetup;
use controllers::switched::STATE_GAIN_NAMES;

use super::summary::{BaselineOut, TrialOut};
use crate::StudyError;
use crate::report::CsvTable;

/// `tables.md` (baselines, Table XVI and XVII shapes, robustness,
/// integration and FSM checks) and, when BBO ran, the Table XVI and XVII
/// CSVs.
pub(super) fn tables(
    setup: &StrideSetup,
    trials: &[TrialOut],
    baselines: &[BaselineOut],
    heel_offset_m: f64,
) -> Result<(String, Option<(CsvTable, CsvTable)>), StudyError> {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "Baselines (heel contact point lowered by {:.1} mm, thesis §4.4 leveling; FSM states entered, thesis numbers 0-4):",
        1e3 * heel_offset_m
    );
    let _ = writeln!(md);
    let _ = writeln!(
        md,
        "| gains | q3 RMS (rad) | q4 RMS (rad) | E3 cost (J) | GRF RMS (N) | cost | FSM sequence | once in order | min dwell (s) |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|");
    for b in baselines {
        let _ = writeln!(
            md,
            "| {} | {:.6} | {:.6} | {:.4} | {:.2} | {:.4}{} | {:?} | {} | {:.3} |",
            b.name,
            b.terms.q3_rms_rad,
            b.terms.q4_rms_rad,
            b.terms.e3_cost_j,
            b.terms.grf_rms_n,
            b.terms.cost,
            if b.terms.diverged { " (diverged)" } else { "" },
            b.fsm.sequence,
            b.fsm.once_in_order,
            b.fsm.min_dwell_s
        );
    }
    let _ = writeln!(md);
    let _ =
        writeln!(md, "Table XVI (shape): cost terms and knee energy of the optimized controllers");
    let _ = writeln!(
        md,
        "reference energy absorbed at the knee: {:.4} J (thesis AB01: 9.565 J)",
        setup.reference_energy_j
    );
    let _ = writeln!(md);
    let _ = write!(md, "| measure |");
    for (k, t) in trials.iter().enumerate() {
        let _ = write!(md, " trial {} (seed {}) |", k + 1, t.seed);
    }
    let _ = writeln!(md, " thesis range |");
    let _ = write!(md, "|---|");
    for _ in trials {
        let _ = write!(md, "---|");
    }
    let _ = writeln!(md, "---|");
    type Row = (&'static str, fn(&TrialOut) -> f64, &'static str, &'static str);
    let rows: [Row; 7] = [
        ("q3 cost (rad)", |t| t.terms.q3_rms_rad, "{:.6}", "0.0040-0.0129"),
        ("q4 cost (rad)", |t| t.terms.q4_rms_rad, "{:.6}", "0.0046-0.0106"),
        ("E3 cost (J)", |t| t.terms.e3_cost_j, "{:.4}", "0.0010-0.0491"),
        ("GRF cost (N)", |t| t.terms.grf_rms_n, "{:.2}", "51.01-59.12"),
        ("cost", |t| t.terms.cost, "{:.4}", "0.2708-0.3131"),
        ("ΔE3 (J)", |t| t.terms.delta_e3_j, "{:.4}", "9.5606-9.6141"),
        ("ΔE3 - reference (J)", |t| t.delta_e3_minus_reference_j, "{:+.4}", "within ±0.05"),
    ];
    for (name, f, fmt, thesis) in rows {
        let _ = write!(md, "| {name} |");
        for t in trials {
            let v = f(t);
            let s = match fmt {
                "{:.6}" => format!("{v:.6}"),
                "{:.4}" => format!("{v:.4}"),
                "{:.2}" => format!("{v:.2}"),
                _ => format!("{v:+.4}"),
            };
            let _ = write!(md, " {s} |");
        }
        let _ = writeln!(md, " {thesis} |");
    }
    let _ = writeln!(md);
    let _ = writeln!(
        md,
        "Robustness (plant masses and inertias scaled, controller Θ0 nominal): cost at 0.9 / 1.1"
    );
    for (k, t) in trials.iter().enumerate() {
        let c: Vec<String> = t
            .robustness
            .iter()
            .map(|r| {
                format!("{:.4}{}", r.terms.cost, if r.terms.diverged { " (diverged)" } else { "" })
            })
            .collect();
        let _ = writeln!(md, "- trial {}: nominal {:.4}, {}", k + 1, t.terms.cost, c.join(" / "));
    }
    let _ = writeln!(md);
    let _ = writeln!(
        md,
        "Integration check: the optimized gains re-simulated more finely (adaptive: tolerances / 10; fixed: step / 4) (cost; ΔE3 J):"
    );
    for (k, t) in trials.iter().enumerate() {
        let _ = writeln!(
            md,
            "- trial {}: {:.4} vs {:.4}; ΔE3 {:.4} vs {:.4}; GRF {:.2} vs {:.2} N",
            k + 1,
            t.fine_step.terms.cost,
            t.terms.cost,
            t.fine_step.terms.delta_e3_j,
            t.terms.delta_e3_j,
            t.fine_step.terms.grf_rms_n,
            t.terms.grf_rms_n
        );
    }
    let _ = writeln!(md);
    let _ = writeln!(
        md,
        "FSM on the optimized runs (sequence of states entered; once in order; min dwell):"
    );
    for (k, t) in trials.iter().enumerate() {
        let _ = writeln!(
            md,
            "- trial {}: {:?}, once in order: {}, min dwell {:.3} s",
            k + 1,
            t.fsm.sequence,
            t.fsm.once_in_order,
            t.fsm.min_dwell_s
        );
    }
    // Table XVII: gains per state and trial.
    let _ = writeln!(md);
    let _ = writeln!(md, "Table XVII (shape): optimized gains");
    let _ = writeln!(md);
    let _ = write!(md, "| state | gain |");
    for k in 0..trials.len() {
        let _ = write!(md, " trial {} |", k + 1);
    }
    let _ = writeln!(md);
    let _ = write!(md, "|---|---|");
    for _ in trials {
        let _ = write!(md, "---|");
    }
    let _ = writeln!(md);
    let mut gains_csv = CsvTable::new();
    for s in 0..5 {
        for (g, name) in STATE_GAIN_NAMES.iter().enumerate() {
            let _ = write!(
                md,
                "| {} | {name} |",
                if g == 0 { format!("State {s}") } else { String::new() }
            );
            for t in trials {
                let _ = write!(md, " {:.2} |", t.gains[10 * s + g]);
            }
            let _ = writeln!(md);
        }
    }
    for (k, t) in trials.iter().enumerate() {
        gains_csv = gains_csv.column(
            &format!("trial{}_seed{} (state-major, Table XIII order)", k + 1, t.seed),
            &t.gains,
        )?;
    }
    let mut csv = CsvTable::new();
    let col = |f: fn(&TrialOut) -> f64| trials.iter().map(f).collect::<Vec<f64>>();
    csv = csv
        .column("seed (-)", &col(|t| t.seed as f64))?
        .column("q3_rms (rad)", &col(|t| t.terms.q3_rms_rad))?
        .column("q4_rms (rad)", &col(|t| t.terms.q4_rms_rad))?
        .column("e3_cost (J)", &col(|t| t.terms.e3_cost_j))?
        .column("grf_rms (N)", &col(|t| t.terms.grf_rms_n))?
        .column("cost (-)", &col(|t| t.terms.cost))?
        .column("delta_e3 (J)", &col(|t| t.terms.delta_e3_j))?
        .column("wall_time (s)", &col(|t| t.wall_time_s))?;
    Ok((md, (!trials.is_empty()).then_some((csv, gains_csv))))
}
