//! Chapter III designs across the nine Cleveland Clinic strides (3 subjects
//! x slow / normal / fast walk): a BBO design (3.23) on each stride,
//! evaluated on all nine (a 9 x 9 table of charge gains, infeasible designs
//! marked), and two designs for all nine at once: one maximising the worst
//! gain, one the mean gain (a design infeasible on any stride is infeasible).
//!
//! Every design is the best of a [`evo_opt::multi_start`] of BBO runs (Table
//! II settings by default) over [`Config::seeds`]; each stride's reference is
//! built as in [`crate::sensitivity::KneeStrideData::reference`].

use std::path::{Path, PathBuf};

use actuator::design::{DesignProblem, design_from_values, table_iii_space};
use evo_opt::{Bbo, BboSettings, FnProblem, MultiStartOptions, multi_start};
use serde::Serialize;

use crate::StudyError;
use crate::report::{CsvTable, write_index_html};
use crate::report_heatmap::HeatMap;
use crate::sensitivity::{ActuatorModel, KneeStrideData};

/// The nine strides, `(subject, speed)`, in table order.
pub const STRIDES: [(u8, &str); 9] = [
    (1, "slow"),
    (1, "normal"),
    (1, "fast"),
    (2, "slow"),
    (2, "normal"),
    (2, "fast"),
    (3, "slow"),
    (3, "normal"),
    (3, "fast"),
];

/// Settings of the study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Config {
    /// Shared data folder (`REGEN_LEG_DATA_DIR`), holding `ccf-orthotrak/`.
    pub data_dir: PathBuf,
    /// The model (generalized friction by default).
    pub model: ActuatorModel,
    /// RK4 steps per data interval.
    pub substeps: usize,
    /// BBO settings of every design (budget `population_size * generations`
    /// evaluations per seed; the aggregate designs evaluate nine strides per
    /// candidate).
    pub bbo: BboSettings,
    /// Seeds of each multi-start.
    pub seeds: Vec<u64>,
}

impl Config {
    /// Generalized model, 8 substeps, Table II BBO, seeds 1-3.
    #[must_use]
    pub fn new(data_dir: PathBuf) -> Self {
        Self {
            data_dir,
            model: ActuatorModel::Generalized,
            substeps: 8,
            bbo: BboSettings::thesis_actuator(),
            seeds: vec![1, 2, 3],
        }
    }
}

/// One design and its gains on every stride.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DesignRow {
    /// What it was designed for (`sub1_fast`, `worst of nine`, ...).
    pub designed_for: String,
    /// Design (Table III order, problem units).
    pub design: Vec<f64>,
    /// Charge gain (C) on each stride of [`STRIDES`]; `None`: infeasible
    /// (`"not computed: ..."` in `summary.json`).
    #[serde(serialize_with = "crate::report::each_none_if_infeasible")]
    pub gains_c: Vec<Option<f64>>,
    /// The best cost of each seed of its multi-start (C, `-gain` or the
    /// aggregate's cost).
    pub seed_costs: Vec<f64>,
}

/// The study's report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// The settings.
    pub config: Config,
    /// Stride names, in table order.
    pub strides: Vec<String>,
    /// Source file of each stride.
    pub sources: Vec<String>,
    /// Nine rows designed on one stride each, in [`STRIDES`] order.
    pub per_stride: Vec<DesignRow>,
    /// The design maximising the worst gain over the nine strides.
    pub worst_case: DesignRow,
    /// The design maximising the mean gain over the nine strides.
    pub mean_case: DesignRow,
}

fn gains_on(problems: &[DesignProblem], values: &[f64]) -> Vec<Option<f64>> {
    let d = design_from_values(values);
    problems
        .iter()
        .map(|p| {
            let c = p.design_cost(&d);
            c.is_finite().then_some(-c)
        })
        .collect()
}

/// Runs the study.
///
/// # Errors
/// [`StudyError::Option`] for an empty seed list; [`StudyError::GaitData`]
/// for a missing or malformed stride file; [`StudyError::Optimizer`].
pub fn run(config: &Config) -> Result<Report, StudyError> {
    if config.seeds.is_empty() {
        return Err(StudyError::Option { option: "seeds", reason: "no BBO seed".into() });
    }
    let dir = config.data_dir.join("ccf-orthotrak");
    let summary = dir.join("orthotrak_trials_summary.csv");
    let mut names = Vec::new();
    let mut sources = Vec::new();
    let mut problems = Vec::new();
    for (subject, speed) in STRIDES {
        let s = KneeStrideData::orthotrak(
            &dir.join(format!("orthotrak_sub{subject}_{speed}_walk.csv")),
            &summary,
        )?;
        problems.push(DesignProblem::new(s.reference(config.substeps)?, config.model.friction())?);
        names.push(format!("sub{subject}_{speed}"));
        sources.push(s.source);
    }
    let bbo = Bbo::new(config.bbo.clone())?;
    let options = MultiStartOptions::with_seeds(config.seeds.clone());
    let mut per_stride = Vec::new();
    for (name, problem) in names.iter().zip(&problems) {
        let r = multi_start(&bbo, problem, &options)?;
        per_stride.push(DesignRow {
            designed_for: name.clone(),
            design: r.best().best_values().to_vec(),
            gains_c: gains_on(&problems, r.best().best_values()),
            seed_costs: r.trials.iter().map(|t| t.best_cost()).collect(),
        });
    }
    let aggregate = |worst: bool| -> Result<DesignRow, StudyError> {
        let problem = FnProblem::new(table_iii_space()?, |x: &[f64]| {
            let d = design_from_values(x);
            let costs = problems.iter().map(|p| p.design_cost(&d));
            if worst {
                costs.fold(f64::NEG_INFINITY, f64::max)
            } else {
                costs.sum::<f64>() / problems.len() as f64
            }
        });
        let r = multi_start(&bbo, &problem, &options)?;
        Ok(DesignRow {
            designed_for: if worst { "worst of nine" } else { "mean of nine" }.into(),
            design: r.best().best_values().to_vec(),
            gains_c: gains_on(&problems, r.best().best_values()),
            seed_costs: r.trials.iter().map(|t| t.best_cost()).collect(),
        })
    };
    let worst_case = aggregate(true)?;
    let mean_case = aggregate(false)?;
    Ok(Report {
        config: config.clone(),
        strides: names,
        sources,
        per_stride,
        worst_case,
        mean_case,
    })
}

impl Report {
    /// All eleven rows: the nine per-stride designs, then worst and mean.
    #[must_use]
    pub fn rows(&self) -> Vec<&DesignRow> {
        self.per_stride.iter().chain([&self.worst_case, &self.mean_case]).collect()
    }

    /// Writes `summary.json`, `gains.csv` (one column per design row, one
    /// row per stride, NaN for infeasible), `gains_heatmap.svg` and
    /// `index.html` into `dir` (created).
    ///
    /// # Errors
    /// [`StudyError::Report`] naming the file.
    pub fn write(&self, dir: &Path) -> Result<(), StudyError> {
        std::fs::create_dir_all(dir)
            .map_err(|source| crate::report::ReportError::Io { path: dir.to_owned(), source })?;
        crate::report::write_summary_json(&dir.join("summary.json"), self)?;
        let mut csv = CsvTable::new().column(
            "stride_index",
            &(0..self.strides.len()).map(|i| i as f64).collect::<Vec<_>>(),
        )?;
        for row in self.rows() {
            let header = format!("gain_C_design_{}", row.designed_for.replace(' ', "_"));
            let col: Vec<f64> = row.gains_c.iter().map(|g| g.unwrap_or(f64::NAN)).collect();
            csv = csv.column(&header, &col)?;
        }
        csv.write(&dir.join("gains.csv"))?;
        HeatMap {
            title: format!(
                "Charge gain (C), {} model: design (row) on stride (column); x = infeasible",
                self.config.model.name()
            ),
            row_label: "designed for".into(),
            column_label: "evaluated on".into(),
            rows: self.rows().iter().map(|r| r.designed_for.clone()).collect(),
            columns: self.strides.clone(),
            values: self.rows().iter().map(|r| r.gains_c.clone()).collect(),
        }
        .write(&dir.join("gains_heatmap.svg"))?;
        write_index_html(dir, "Chapter III designs across the nine Cleveland Clinic strides")?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nine_by_nine_table_is_consistent_with_each_design_run() {
        let Some(data) = gait_data::data_dirs::shared_data_dir_or_skip("nine_by_nine_table") else {
            return;
        };
        let config = Config {
            bbo: BboSettings {
                population_size: 12,
                generations: 3,
                ..BboSettings::thesis_actuator()
            },
            seeds: vec![1],
            ..Config::new(data)
        };
        let report = run(&config).unwrap();
        assert_eq!(report.per_stride.len(), 9);
        assert_eq!(report.rows().len(), 11);
        for (i, row) in report.per_stride.iter().enumerate() {
            assert_eq!(row.gains_c.len(), 9);
            // The diagonal is the design run's own best cost, negated.
            match row.gains_c[i] {
                Some(g) => assert_eq!((-g).to_bits(), row.seed_costs[0].to_bits()),
                None => assert!(row.seed_costs[0].is_infinite()),
            }
        }
        // The worst-case design's cost is its lowest gain over the nine.
        let w = &report.worst_case;
        if w.seed_costs[0].is_finite() {
            let lowest = w.gains_c.iter().map(|g| g.unwrap()).fold(f64::INFINITY, f64::min);
            assert_eq!((-lowest).to_bits(), w.seed_costs[0].to_bits());
        }
        let dir = std::env::temp_dir().join(format!("regen-leg-robustness-{}", std::process::id()));
        report.write(&dir).unwrap();
        assert!(dir.join("gains_heatmap.svg").is_file() && dir.join("gains.csv").is_file());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn missing_data_is_a_typed_error() {
        let e = run(&Config::new(PathBuf::from("/nonexistent-regen-leg-data"))).unwrap_err();
        assert!(matches!(e, StudyError::GaitData(_)), "{e}");
    }
}
