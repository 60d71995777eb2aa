//! The Chapter V across-strides study's outputs: `summary.json` (the
//! serialization of [`Summary`], no `null`), `table.md`, `cells.csv` (one
//! row per gain set and stride, with the cost terms), `cost_matrix.csv`,
//! `cost_heatmap.svg` and `index.html`.

use std::fmt::Write as _;
use std::path::Path;

use controllers::stride::{StrideFailure, StrideRun};
use evo_opt::BboSettings;
use serde::Serialize;

use super::{Config, NamedGains, Report, StrideBuild};
use crate::StudyError;
use crate::chapter5::PhysicsChoice;
use crate::report::{write_atomic, write_index_html, write_summary_json_marking};
use crate::report_heatmap::HeatMap;

/// One stride of the table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StrideOut {
    /// Its label.
    pub label: String,
    /// The trial file and leg.
    pub trial: String,
    /// Which toe-off to toe-off stride (1-based).
    pub stride: usize,
    /// Built on the mirrored trial.
    pub mirrored: bool,
    /// Whether the stride was built.
    pub built: bool,
    /// Why it was not (the set-up's typed error, as text).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Start and end of the stride (s, trial time).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stride_s: Option<(f64, f64)>,
    /// Reference samples.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub samples: Option<usize>,
    /// The stride's own reference knee energy, 5.21's `E3_ref` (J).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference_energy_j: Option<f64>,
    /// RMS vertical-GRF error of its contact fit (N).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact_fit_n: Option<f64>,
    /// Overground (still ground) rather than treadmill.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub overground: Option<bool>,
    /// Body weight of the subject (N).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub body_weight_n: Option<f64>,
    /// The set-up's diagnostics (codes).
    pub diagnostics: Vec<String>,
}

/// One gain set on one built stride.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CellOut {
    /// The stride's label.
    pub stride: String,
    /// The closed loop finished and its cost is finite.
    pub feasible: bool,
    /// Why the closed loop failed (its cost is then the thesis' `+inf`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<StrideFailure>,
    /// The weighted cost (5.21).
    pub cost: f64,
    /// RMS knee tracking error (rad).
    pub q3_rms_rad: f64,
    /// RMS ankle tracking error (rad).
    pub q4_rms_rad: f64,
    /// RMS vertical GRF error (N).
    pub grf_rms_n: f64,
    /// Knee energy absorbed in the closed loop, `ΔE3` (J).
    pub delta_e3_j: f64,
    /// `|ΔE3 - E3_ref|` against this stride's own reference (J).
    pub e3_cost_j: f64,
    /// Peak commands (slide N, hip, knee, ankle N m).
    #[serde(rename = "peak_torque_Nm")]
    pub peak_torque_nm: [f64; 4],
}

/// One gain set's row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GainSetOut {
    /// Its name.
    pub name: String,
    /// Where it comes from.
    pub origin: String,
    /// Its cell on every built stride, in table order.
    pub cells: Vec<CellOut>,
    /// The 50 gains.
    pub gains: Vec<f64>,
}

/// A tuning run of this study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TunedOut {
    /// The stride's label.
    pub tuned_on: String,
    /// BBO seed.
    pub seed: u64,
    /// BBO population.
    pub population: usize,
    /// BBO generations.
    pub generations: usize,
    /// Strides evaluated.
    pub evaluations: usize,
    /// The best cost (5.21) on the stride tuned on.
    pub best_cost: f64,
    /// Wall time over every session of a resumed run (s).
    pub wall_time_s: f64,
    /// The gains.
    pub gains: Vec<f64>,
}

/// `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// The loop physics.
    pub physics: PhysicsChoice,
    /// BBO settings of the tuning runs.
    pub bbo: BboSettings,
    /// The strides, in column order.
    pub strides: Vec<StrideOut>,
    /// Gain sets, in row order.
    pub gain_sets: Vec<GainSetOut>,
    /// The tuning runs.
    pub tuned: Vec<TunedOut>,
    /// Strides of `tune_on` not tuned on (not built).
    pub tune_skipped: Vec<String>,
    /// Wall time of the run (s).
    pub wall_time_s: f64,
}

/// What `summary.json` writes where it has no number: the cost terms of a
/// closed loop that failed (`+inf`, the thesis' penalty, or a `ΔE3` not
/// computed).
pub fn summary_text_for_null(_pointer: &str) -> String {
    crate::report::not_computed(
        "the closed-loop stride failed or diverged (its `failure` says why); its cost is +inf",
    )
}

fn cell(label: &str, run: &StrideRun) -> CellOut {
    let c = &run.cost;
    let feasible = run.failure.is_none() && !c.diverged && c.cost.is_finite();
    CellOut {
        stride: label.to_owned(),
        feasible,
        failure: run.failure.clone(),
        cost: c.cost,
        q3_rms_rad: c.q3_rms_rad,
        q4_rms_rad: c.q4_rms_rad,
        grf_rms_n: c.grf_rms_n,
        delta_e3_j: c.delta_e3_j,
        e3_cost_j: c.e3_cost_j,
        peak_torque_nm: run.peak_torque_nm,
    }
}

/// Gathers the summary.
pub(super) fn summary(
    config: &Config,
    builds: &[StrideBuild],
    sets: &[NamedGains],
    runs: &[((usize, usize), StrideRun)],
    tuned: Vec<TunedOut>,
    tune_skipped: Vec<String>,
    started: std::time::Instant,
) -> Summary {
    let strides = builds
        .iter()
        .map(|b| {
            let s = b.stride.as_ref();
            StrideOut {
                label: b.source.label.clone(),
                trial: b.trial.clone(),
                stride: b.source.stride.stride,
                mirrored: b.source.mirrored,
                built: s.is_some(),
                error: b.error.as_ref().map(ToString::to_string),
                stride_s: s.map(|s| s.stride_s),
                samples: s.map(|s| s.setup.reference.time_s().len()),
                reference_energy_j: s.map(|s| s.setup.reference_energy_j),
                contact_fit_n: s.map(|s| s.contact_cost_n),
                overground: s.map(|s| s.overground),
                body_weight_n: s.map(|s| s.body_weight_n),
                diagnostics: s
                    .map(|s| s.diagnostics.iter().map(|d| d.code.to_string()).collect())
                    .unwrap_or_default(),
            }
        })
        .collect();
    let gain_sets = sets
        .iter()
        .enumerate()
        .map(|(r, set)| GainSetOut {
            name: set.name.clone(),
            origin: set.origin.clone(),
            cells: runs
                .iter()
                .filter(|((rr, _), _)| *rr == r)
                .map(|((_, c), run)| cell(&builds[*c].source.label, run))
                .collect(),
            gains: set.gains.clone(),
        })
        .collect();
    Summary {
        physics: config.physics,
        bbo: config.bbo.clone(),
        strides,
        gain_sets,
        tuned,
        tune_skipped,
        wall_time_s: started.elapsed().as_secs_f64(),
    }
}

impl Summary {
    /// The cell of gain set `name` on stride `label`, if both exist and the
    /// stride was built.
    #[must_use]
    pub fn cell(&self, name: &str, label: &str) -> Option<&CellOut> {
        self.gain_sets.iter().find(|g| g.name == name)?.cells.iter().find(|c| c.stride == label)
    }

    /// The cost matrix, gain set x stride (every stride of the table):
    /// `None` for a stride not built or a closed loop that failed.
    #[must_use]
    pub fn cost_matrix(&self) -> Vec<Vec<Option<f64>>> {
        self.gain_sets
            .iter()
            .map(|g| {
                self.strides
                    .iter()
                    .map(|s| {
                        g.cells
                            .iter()
                            .find(|c| c.stride == s.label)
                            .and_then(|c| c.feasible.then_some(c.cost))
                    })
                    .collect()
            })
            .collect()
    }
}

fn num(x: f64, digits: usize) -> String {
    if x.is_finite() { format!("{x:.digits$}") } else { String::new() }
}

impl Report {
    /// `table.md`: the strides, the cost matrix (gain set x stride; `failed`
    /// with the failure for a closed loop that failed, `-` for a stride not
    /// built) and the tuning runs.
    #[must_use]
    pub fn table_md(&self) -> String {
        let s = &self.summary;
        let mut md = String::new();
        let _ = writeln!(
            md,
            "# Chapter V gains across strides ({:?} loop)\n\n## Strides\n\n| stride | trial | times (s) | samples | E3_ref (J) | contact fit (N RMS) | built |\n|---|---|---|---|---|---|---|",
            s.physics
        );
        for st in &s.strides {
            let times =
                st.stride_s.map(|(a, b)| format!("{a:.2}-{b:.2}")).unwrap_or_else(|| "-".into());
            let _ = writeln!(
                md,
                "| {} | {} | {times} | {} | {} | {} | {} |",
                st.label,
                st.trial,
                st.samples.map_or_else(|| "-".into(), |n| n.to_string()),
                st.reference_energy_j.map_or_else(|| "-".into(), |e| format!("{e:.3}")),
                st.contact_fit_n.map_or_else(|| "-".into(), |e| format!("{e:.1}")),
                match &st.error {
                    None => "yes".to_owned(),
                    Some(e) => format!("no: {e}"),
                }
            );
        }
        let built: Vec<&StrideOut> = s.strides.iter().filter(|x| x.built).collect();
        let _ = write!(md, "\n## Cost (5.21), gain set x stride\n\n| gain set |");
        for st in &built {
            let _ = write!(md, " {} |", st.label);
        }
        let _ = write!(md, "\n|---|");
        for _ in &built {
            let _ = write!(md, "---|");
        }
        md.push('\n');
        for g in &s.gain_sets {
            let _ = write!(md, "| {} |", g.name);
            for st in &built {
                match g.cells.iter().find(|c| c.stride == st.label) {
                    Some(c) if c.feasible => {
                        let _ = write!(md, " {:.4} |", c.cost);
                    }
                    Some(c) => {
                        let why = c.failure.as_ref().map_or_else(
                            || "diverged".to_owned(),
                            |f| f.to_string().split(':').next().unwrap_or("").to_owned(),
                        );
                        let _ = write!(md, " failed ({why}) |");
                    }
                    None => md.push_str(" - |"),
                }
            }
            md.push('\n');
        }
        let _ = writeln!(
            md,
            "\n## Cost terms\n\nq3, q4 RMS (mrad), GRF RMS (N), ΔE3 against the stride's own E3_ref (J), peak knee and ankle commands (N m).\n\n| gain set | stride | q3 | q4 | GRF | ΔE3 / E3_ref | peak knee | peak ankle |\n|---|---|---|---|---|---|---|---|"
        );
        for g in &s.gain_sets {
            for c in g.cells.iter().filter(|c| c.feasible) {
                let e3_ref = s
                    .strides
                    .iter()
                    .find(|x| x.label == c.stride)
                    .and_then(|x| x.reference_energy_j)
                    .unwrap_or(f64::NAN);
                let _ = writeln!(
                    md,
                    "| {} | {} | {:.2} | {:.2} | {:.1} | {:.3} / {:.3} | {:.1} | {:.1} |",
                    g.name,
                    c.stride,
                    1e3 * c.q3_rms_rad,
                    1e3 * c.q4_rms_rad,
                    c.grf_rms_n,
                    c.delta_e3_j,
                    e3_ref,
                    c.peak_torque_nm[2],
                    c.peak_torque_nm[3]
                );
            }
        }
        if !s.tuned.is_empty() {
            let _ = writeln!(
                md,
                "\n## Tuning runs\n\n| tuned on | BBO | seed | strides | best cost | wall (s) |\n|---|---|---|---|---|---|"
            );
            for t in &s.tuned {
                let _ = writeln!(
                    md,
                    "| {} | {} x {} | {} | {} | {:.4} | {:.0} |",
                    t.tuned_on,
                    t.population,
                    t.generations,
                    t.seed,
                    t.evaluations,
                    t.best_cost,
                    t.wall_time_s
                );
            }
        }
        for label in &s.tune_skipped {
            let _ = writeln!(md, "\nNot tuned on `{label}`: the stride was not built.");
        }
        md
    }

    /// `cells.csv`: one row per gain set and built stride; the numbers of a
    /// failed closed loop are empty.
    #[must_use]
    pub fn cells_csv(&self) -> String {
        let mut out = String::from(
            "gain_set,stride,feasible,failure,cost,q3_rms_rad,q4_rms_rad,grf_rms_N,delta_e3_J,e3_ref_J,e3_cost_J,peak_slide_N,peak_hip_Nm,peak_knee_Nm,peak_ankle_Nm\n",
        );
        for g in &self.summary.gain_sets {
            for c in &g.cells {
                let e3_ref = self
                    .summary
                    .strides
                    .iter()
                    .find(|s| s.label == c.stride)
                    .and_then(|s| s.reference_energy_j)
                    .unwrap_or(f64::NAN);
                let failure =
                    c.failure.as_ref().map(|f| f.to_string().replace(',', ";")).unwrap_or_default();
                let ok = c.feasible;
                let v = |x: f64, d: usize| if ok { num(x, d) } else { String::new() };
                let _ = writeln!(
                    out,
                    "{},{},{},{failure},{},{},{},{},{},{},{},{},{},{},{}",
                    g.name,
                    c.stride,
                    ok,
                    v(c.cost, 6),
                    v(c.q3_rms_rad, 6),
                    v(c.q4_rms_rad, 6),
                    v(c.grf_rms_n, 3),
                    v(c.delta_e3_j, 4),
                    num(e3_ref, 4),
                    v(c.e3_cost_j, 4),
                    v(c.peak_torque_nm[0], 1),
                    v(c.peak_torque_nm[1], 2),
                    v(c.peak_torque_nm[2], 2),
                    v(c.peak_torque_nm[3], 2)
                );
            }
        }
        out
    }

    /// `cost_matrix.csv`: gain sets as rows, every stride as a column;
    /// empty for a failed closed loop or a stride not built.
    #[must_use]
    pub fn cost_matrix_csv(&self) -> String {
        let s = &self.summary;
        let mut out = String::from("gain_set");
        for st in &s.strides {
            let _ = write!(out, ",{}", st.label);
        }
        out.push('\n');
        for (g, row) in s.gain_sets.iter().zip(s.cost_matrix()) {
            out.push_str(&g.name);
            for v in row {
                let _ = write!(out, ",{}", v.map(|x| format!("{x:.6}")).unwrap_or_default());
            }
            out.push('\n');
        }
        out
    }

    /// Writes every output into `dir` (created), then `index.html`.
    ///
    /// # Errors
    /// [`StudyError::Report`] naming the file.
    pub fn write(&self, dir: &Path) -> Result<(), StudyError> {
        std::fs::create_dir_all(dir)
            .map_err(|source| crate::report::ReportError::Io { path: dir.to_owned(), source })?;
        write_summary_json_marking(
            &dir.join("summary.json"),
            &self.summary,
            &summary_text_for_null,
        )?;
        write_atomic(&dir.join("table.md"), self.table_md().as_bytes())?;
        write_atomic(&dir.join("cells.csv"), self.cells_csv().as_bytes())?;
        write_atomic(&dir.join("cost_matrix.csv"), self.cost_matrix_csv().as_bytes())?;
        let s = &self.summary;
        HeatMap {
            title: format!(
                "Cost (5.21), {:?} loop: gain set (row) on stride (column); x = failed or not built",
                s.physics
            ),
            row_label: "gain set".into(),
            column_label: "evaluated on".into(),
            rows: s.gain_sets.iter().map(|g| g.name.clone()).collect(),
            columns: s.strides.iter().map(|x| x.label.clone()).collect(),
            values: s.cost_matrix(),
        }
        .write(&dir.join("cost_heatmap.svg"))?;
        write_index_html(dir, "Chapter V gains across strides")?;
        Ok(())
    }
}
