//! Chapter V gains across strides: every gain set (the stored BBO optima of
//! the chosen loop physics, the Table XIV candidates, the thesis' Table XVII
//! gains, and gains tuned here by BBO on chosen strides) evaluated by the
//! weighted cost (5.21) on every Chapter V stride that can be built: the
//! bundled CSU trial's toe-off to toe-off strides, the same trial mirrored
//! (`x -> -x`, a subject walking toward `-x`), its other leg, and, with
//! `REGEN_LEG_DATA_DIR` set, the other trials the studies library reads with
//! markers and a force plate enough for a Chapter V stride (Winter's
//! Appendix A trial, the c3d.org Plug-in Gait and raw C3D gait trials).
//!
//! Each stride is its own closed loop, built as the Chapter V study builds
//! it ([`crate::chapter5::trial_stride`]): its own IK, inverse dynamics and
//! reference knee energy (5.21's `E3_ref`), its own contact fit, and for
//! [`PhysicsChoice::Limited`] its own knee drive; integration is
//! `Tolerances::chapter5` as in [`crate::chapter5_front::build_stride`]. A
//! stride that cannot be built is kept in the report with its typed error
//! ([`StrideBuild::error`]); a gain set whose closed loop fails on a stride
//! is a cell with its [`controllers::stride::StrideFailure`], its cost the
//! thesis' `+inf` (written as `"not computed: ..."`, never `null`).
//!
//! The tuned rows make the table "tuned on A, evaluated on B" both ways: one
//! BBO trial (Table XII settings at [`Config::bbo`]'s reduced budget, seeded
//! with the Table XIV candidates, checkpointed and resumed through
//! [`evo_opt::multi_start`]) on each stride of [`Config::tune_on`].
//!
//! ```no_run
//! use studies::chapter5_strides::{Config, run};
//! let report = run(&Config::new(None))?;
//! println!("{}", report.table_md());
//! # Ok::<(), studies::StudyError>(())
//! ```

mod output;

use std::path::{Path, PathBuf};

use controllers::stride::{GainProblem, StrideRun};
use controllers::switched::{SwitchedGains, TABLE_XIV_CANDIDATES, TABLE_XV_HIP, TABLE_XVII};
use evo_opt::{Bbo, BboSettings, MultiStartOptions, ProgressLog, TrialCheckpoints};
use rayon::prelude::*;
use serde::Serialize;

use crate::StudyError;
use crate::chapter5::{PhysicsChoice, StrideOptions, TrialStride, stride_from_trial, trial_stride};
use crate::trial::{HeelOffsets, HipSubstituteSpec, LoadedTrial, TrialSpec, load};

pub use output::{CellOut, GainSetOut, StrideOut, Summary, TunedOut, summary_text_for_null};

/// Body mass of the c3d.org `gait-pig.c3d` subject (kg): 593 N from the
/// file's own plates by momentum balance over one stride (`docs/c3d.md`).
pub const GAIT_PIG_MASS_KG: f64 = 60.5;
/// Body mass of the c3d.org `gait-raw.c3d` subject (kg): 618 N by the same
/// balance (`docs/c3d.md`), / 9.81 m/s².
pub const GAIT_RAW_MASS_KG: f64 = 63.0;
/// Body mass of Winter's Appendix A subject (kg).
pub const WINTER_MASS_KG: f64 = 56.7;
/// The heel stand-in of the c3d.org gait files (no heel marker with data):
/// a point in the ankle-toe line, as the gait-data C3D tests place it.
pub const C3D_HEEL: HeelOffsets = HeelOffsets { along_m: -0.07, up_m: -0.03 };

/// One stride to build.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StrideSource {
    /// Short name in the tables (`csu R 1`, `gait-pig R 1`, ...).
    pub label: String,
    /// The trial.
    pub spec: TrialSpec,
    /// Which toe-off to toe-off stride and how its contact is built.
    pub stride: StrideOptions,
    /// Build it on the trial mirrored (`x -> -x` of every marker, the
    /// horizontal force and the moment about z negated).
    pub mirrored: bool,
}

impl StrideSource {
    /// The `stride`-th stride of `spec`, labelled `label`.
    #[must_use]
    pub fn new(label: &str, spec: TrialSpec, stride: usize) -> Self {
        Self {
            label: label.into(),
            spec,
            stride: StrideOptions { stride, ..StrideOptions::default() },
            mirrored: false,
        }
    }
}

/// A named gain vector (50 gains, Table XIII order per state).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NamedGains {
    /// Name in the tables.
    pub name: String,
    /// Where it comes from.
    pub origin: String,
    /// The gains.
    pub gains: Vec<f64>,
}

/// What the study does.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Config {
    /// The closed loop's physics (default: as built, the loop of the stored
    /// 50 x 200 optima `chapter5_seed1_gains.json` and seed 5).
    pub physics: PhysicsChoice,
    /// The strides, in table order.
    pub strides: Vec<StrideSource>,
    /// Labels of the strides a BBO trial tunes gains on (a stride that was
    /// not built is skipped, and said so).
    pub tune_on: Vec<String>,
    /// BBO settings of each tuning run (Table XII's, at a reduced budget).
    pub bbo: BboSettings,
    /// Seed of each tuning run.
    pub bbo_seed: u64,
    /// Where tuning runs checkpoint and resume from; `None`: none.
    pub checkpoint_dir: Option<PathBuf>,
}

/// The strides of the study: the bundled trial's strides 1 and 2, stride 1
/// mirrored, its left leg, and with `data_dir` Winter's trial, the left
/// and right legs of `gait-pig.c3d` and the right leg of `gait-raw.c3d`
/// (substitutes as `docs/c3d.md` states them).
#[must_use]
pub fn default_strides(data_dir: Option<&Path>) -> Vec<StrideSource> {
    let bundled = TrialSpec::bundled();
    let left = TrialSpec { side: Some("L".into()), ..TrialSpec::bundled() };
    let mut out = vec![
        StrideSource::new("csu R 1", bundled.clone(), 1),
        StrideSource::new("csu R 2", bundled.clone(), 2),
        StrideSource { mirrored: true, ..StrideSource::new("csu R 1 mirrored", bundled, 1) },
        StrideSource::new("csu L 1", left, 1),
    ];
    if let Some(dir) = data_dir {
        let winter = dir.join("winter").join("winter_A1_raw_marker_coordinates_cm.csv");
        out.push(StrideSource::new("winter R 1", TrialSpec::file(winter, WINTER_MASS_KG), 1));
        let c3d = |file: &str, mass: f64, side: &str| TrialSpec {
            side: Some(side.into()),
            hip_substitute: Some(HipSubstituteSpec::Harrington2007),
            heel_substitute: Some(C3D_HEEL),
            trunk_marker: Some("SACR".into()),
            ..TrialSpec::file(dir.join("c3d-org-samples").join(file), mass)
        };
        for side in ["R", "L"] {
            out.push(StrideSource::new(
                &format!("gait-pig {side} 1"),
                c3d("gait-pig.c3d", GAIT_PIG_MASS_KG, side),
                1,
            ));
        }
        out.push(StrideSource::new("gait-raw R 1", c3d("gait-raw.c3d", GAIT_RAW_MASS_KG, "R"), 1));
    }
    out
}

impl Config {
    /// The stated run: as-built loop, [`default_strides`], one BBO trial
    /// (seed 1) of 30 x 60 (1,830 strides) on the bundled stride 1 and on
    /// the other trials' strides (`winter R 1` and `gait-pig R 1` with
    /// `data_dir`; the mirrored bundled stride without it).
    #[must_use]
    pub fn new(data_dir: Option<PathBuf>) -> Self {
        let others: &[&str] = if data_dir.is_some() {
            &["winter R 1", "gait-pig R 1"]
        } else {
            &["csu R 1 mirrored"]
        };
        Self {
            physics: PhysicsChoice::AsBuilt,
            strides: default_strides(data_dir.as_deref()),
            tune_on: std::iter::once("csu R 1")
                .chain(others.iter().copied())
                .map(String::from)
                .collect(),
            bbo: BboSettings {
                population_size: 30,
                generations: 60,
                ..BboSettings::thesis_controller()
            },
            bbo_seed: 1,
            checkpoint_dir: None,
        }
    }

    /// The smoke-test budget: BBO 8 x 2 (24 strides per tuning run). Not a
    /// result.
    #[must_use]
    pub fn quick(data_dir: Option<PathBuf>) -> Self {
        Self {
            bbo: BboSettings {
                population_size: 8,
                generations: 2,
                ..BboSettings::thesis_controller()
            },
            ..Self::new(data_dir)
        }
    }

    fn validate(&self) -> Result<(), StudyError> {
        let bad = |option: &'static str, reason: String| Err(StudyError::Option { option, reason });
        if self.strides.is_empty() {
            return bad("strides", "no stride to evaluate on".into());
        }
        for (k, s) in self.strides.iter().enumerate() {
            if self.strides[..k].iter().any(|o| o.label == s.label) {
                return bad("strides", format!("the label `{}` is used twice", s.label));
            }
        }
        for t in &self.tune_on {
            if !self.strides.iter().any(|s| &s.label == t) {
                return bad("tune_on", format!("`{t}` is not the label of a stride"));
            }
        }
        if self.bbo.population_size < 3 || self.bbo.generations == 0 {
            return bad(
                "bbo",
                format!(
                    "population {} (>= 3) x generations {} (>= 1)",
                    self.bbo.population_size, self.bbo.generations
                ),
            );
        }
        Ok(())
    }
}

/// A stride as built, or why it could not be.
#[derive(Debug)]
pub struct StrideBuild {
    /// What was asked for.
    pub source: StrideSource,
    /// The stride (its `setup` with the study's physics and integration).
    pub stride: Option<TrialStride>,
    /// The trial file and leg it was built from.
    pub trial: String,
    /// Why it could not be built (`None` when it was).
    pub error: Option<StudyError>,
}

/// The study's result.
#[derive(Debug)]
pub struct Report {
    /// `summary.json`.
    pub summary: Summary,
    /// Every stride with its typed error when it was not built.
    pub builds: Vec<StrideBuild>,
}

/// A trial mirrored: every marker's `x -> -x`, the force plate's
/// horizontal force and its moment about z negated (the same walk seen
/// from a lab whose x axis points the other way).
#[must_use]
pub fn mirrored(loaded: &LoadedTrial) -> LoadedTrial {
    let mut out = loaded.clone();
    for m in out.trial.markers.values_mut() {
        m.x_m.iter_mut().for_each(|x| *x = -*x);
    }
    if let Some(fp) = out.trial.force_plate.as_mut() {
        fp.fx_n.iter_mut().for_each(|f| *f = -*f);
        fp.mz_nm.iter_mut().for_each(|m| *m = -*m);
    }
    out
}

/// Builds `source`'s stride with `physics` and `Tolerances::chapter5`
/// integration, returning it with its trial's description.
///
/// # Errors
/// As [`trial_stride`] (or [`load`] and [`stride_from_trial`] for a
/// mirrored trial) and [`PhysicsChoice::physics`].
pub fn build_stride(
    source: &StrideSource,
    physics: PhysicsChoice,
) -> Result<(TrialStride, String), StudyError> {
    let (mut stride, path, side) = if source.mirrored {
        let loaded = mirrored(&load(&source.spec)?);
        let s = stride_from_trial(&loaded, &source.stride)?;
        (s, loaded.path, format!("{} mirrored", loaded.side_label))
    } else {
        let (s, loaded) = trial_stride(&source.spec, &source.stride)?;
        (s, loaded.path, loaded.side_label)
    };
    stride.setup.integration = crate::chapter5::Config::default().integration();
    stride.setup.physics = physics.physics(&stride)?;
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    Ok((stride, format!("{name}, leg {side}")))
}

/// The stored BBO optima of the loop `physics` (as built: seeds 1 and 5 of
/// the 50 x 200 runs; limited: seeds 1 and 2; T_IC as printed: none), then
/// the two Table XIV candidates (one state's gains repeated) and the five
/// Table XVII trials.
///
/// # Errors
/// A stored gain file that does not parse (compiled in: not expected).
pub fn baseline_gain_sets(physics: PhysicsChoice) -> Result<Vec<NamedGains>, StudyError> {
    let stored: &[(&str, &str)] = match physics {
        PhysicsChoice::AsBuilt => &[
            (
                "stored as-built optimum seed 1",
                include_str!("../tests/data/chapter5_seed1_gains.json"),
            ),
            (
                "stored as-built optimum seed 5",
                include_str!("../tests/data/chapter5_ros34pw2_fails_at_mass_0.9_gains.json"),
            ),
        ],
        PhysicsChoice::Limited => &[
            (
                "stored limited optimum seed 1",
                include_str!("../tests/data/chapter5_limited_seed1_gains.json"),
            ),
            (
                "stored limited optimum seed 2",
                include_str!("../tests/data/chapter5_limited_seed2_gains.json"),
            ),
            (
                "stored limited optimum seed 3",
                include_str!("../tests/data/chapter5_limited_seed3_gains.json"),
            ),
            (
                "stored limited optimum seed 4",
                include_str!("../tests/data/chapter5_limited_seed4_gains.json"),
            ),
            (
                "stored limited optimum seed 5",
                include_str!("../tests/data/chapter5_limited_seed5_gains.json"),
            ),
        ],
        PhysicsChoice::Chapter5 => &[],
    };
    let mut out = Vec::new();
    for (name, text) in stored {
        let bad = |reason: String| StudyError::Option {
            option: "stored gains",
            reason: format!("{name}: {reason}"),
        };
        let v: serde_json::Value = serde_json::from_str(text).map_err(|e| bad(e.to_string()))?;
        let gains: Vec<f64> = v["gains"]
            .as_array()
            .map(|a| a.iter().filter_map(serde_json::Value::as_f64).collect())
            .unwrap_or_default();
        SwitchedGains::from_vector(&gains, TABLE_XV_HIP).map_err(|e| bad(e.to_string()))?;
        let origin = v["source"].as_str().unwrap_or("stored gains").to_owned();
        out.push(NamedGains { name: (*name).to_owned(), origin, gains });
    }
    for (k, c) in TABLE_XIV_CANDIDATES.iter().enumerate() {
        out.push(NamedGains {
            name: format!("Table XIV candidate {}", k + 1),
            origin: "thesis Table XIV, one state's gains repeated over the five states".into(),
            gains: SwitchedGains::repeated(*c, TABLE_XV_HIP)?.to_vector(),
        });
    }
    for (k, t) in TABLE_XVII.iter().enumerate() {
        out.push(NamedGains {
            name: format!("Table XVII trial {}", k + 1),
            origin: "thesis Table XVII (the thesis' optimized gains)".into(),
            gains: SwitchedGains::new(TABLE_XV_HIP, *t)?.to_vector(),
        });
    }
    Ok(out)
}

/// One gain set on one built stride: the closed loop's run.
///
/// # Errors
/// A gain vector that is not a gain set; a simulation error that is not a
/// failure of the stride.
pub fn evaluate(stride: &TrialStride, gains: &[f64]) -> Result<StrideRun, StudyError> {
    let g = SwitchedGains::from_vector(gains, stride.setup.hip)?;
    Ok(stride.setup.simulate(&g)?)
}

/// One BBO trial of `config.bbo` on `stride` (seeded with the Table XIV
/// candidates), checkpointed under `config.checkpoint_dir`.
fn tune(config: &Config, label: &str, stride: &TrialStride) -> Result<TunedOut, StudyError> {
    let setup = &stride.setup;
    let problem = GainProblem::new(setup)?;
    let seeds: Vec<Vec<f64>> = TABLE_XIV_CANDIDATES
        .iter()
        .map(|c| SwitchedGains::repeated(*c, TABLE_XV_HIP).map(|g| g.to_vector()))
        .collect::<Result<_, _>>()?;
    let (p, g) = (config.bbo.population_size, config.bbo.generations);
    let checkpoints = match &config.checkpoint_dir {
        Some(dir) => {
            std::fs::create_dir_all(dir)
                .map_err(|source| crate::report::ReportError::Io { path: dir.clone(), source })?;
            let key = crate::chapter5_front::short_hash(&[
                &evo_opt::Problem::tag(&problem),
                &format!("{:?}", config.bbo),
            ]);
            Some(TrialCheckpoints {
                dir: dir.clone(),
                prefix: format!("strides5_{}_{p}x{g}_{key}", slug(label)),
                every_generations: 5,
            })
        }
        None => None,
    };
    let options = MultiStartOptions {
        initial_candidates: seeds,
        parallel_trials: false,
        parallel_population: true,
        checkpoints,
        progress: Some(ProgressLog {
            label: format!("chapter5-strides tune on {label}"),
            every: 10,
        }),
        ..MultiStartOptions::with_seeds(vec![config.bbo_seed])
    };
    let runs = evo_opt::multi_start(&Bbo::new(config.bbo.clone())?, &problem, &options)?;
    let best = runs.best();
    Ok(TunedOut {
        tuned_on: label.to_owned(),
        seed: best.seed,
        population: p,
        generations: g,
        evaluations: best.result.evaluations,
        best_cost: best.result.best_cost,
        wall_time_s: best.result.elapsed_s,
        gains: best.result.best_values.clone(),
    })
}

/// The trial file's name and the leg asked for, for a stride not built.
fn asked_for(source: &StrideSource) -> String {
    let path = source.spec.resolved_path();
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let side = source.spec.side.as_deref().unwrap_or("auto");
    format!("{name}, leg {side}{}", if source.mirrored { " mirrored" } else { "" })
}

/// A label as a file-name part.
fn slug(label: &str) -> String {
    label.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '-' }).collect()
}

/// Runs the study: builds every stride (in parallel), tunes on
/// `config.tune_on`, evaluates every gain set on every built stride (in
/// parallel).
///
/// # Errors
/// [`StudyError::Option`] for bad settings; an optimizer or checkpoint
/// error of a tuning run; a simulation error that is not a failure of the
/// stride. A stride that cannot be built is not an error (it is reported).
pub fn run(config: &Config) -> Result<Report, StudyError> {
    config.validate()?;
    let started = std::time::Instant::now();
    eprintln!("chapter5-strides: building {} strides ...", config.strides.len());
    let builds: Vec<StrideBuild> = config
        .strides
        .par_iter()
        .map(|source| match build_stride(source, config.physics) {
            Ok((stride, trial)) => {
                StrideBuild { source: source.clone(), stride: Some(stride), trial, error: None }
            }
            Err(e) => StrideBuild {
                source: source.clone(),
                stride: None,
                trial: asked_for(source),
                error: Some(e),
            },
        })
        .collect();
    for b in &builds {
        match (&b.stride, &b.error) {
            (Some(s), _) => eprintln!(
                "chapter5-strides: {}: {:.2}-{:.2} s, {} samples, reference knee energy {:.3} J, contact fit {:.1} N RMS",
                b.source.label,
                s.stride_s.0,
                s.stride_s.1,
                s.setup.reference.time_s().len(),
                s.setup.reference_energy_j,
                s.contact_cost_n
            ),
            (None, Some(e)) => eprintln!("chapter5-strides: {}: not built: {e}", b.source.label),
            (None, None) => {}
        }
    }
    let mut sets = baseline_gain_sets(config.physics)?;
    let mut tuned = Vec::new();
    let mut skipped = Vec::new();
    for label in &config.tune_on {
        let b = builds.iter().find(|b| &b.source.label == label);
        match b.and_then(|b| b.stride.as_ref()) {
            Some(stride) => {
                let t = tune(config, label, stride)?;
                eprintln!(
                    "chapter5-strides: tuned on {label}: cost {:.4} after {} strides",
                    t.best_cost, t.evaluations
                );
                sets.push(NamedGains {
                    name: format!("BBO {}x{} on {label}", t.population, t.generations),
                    origin: format!(
                        "one BBO trial (seed {}, Table XII settings at {} x {}) on {label}, this run",
                        t.seed, t.population, t.generations
                    ),
                    gains: t.gains.clone(),
                });
                tuned.push(t);
            }
            None => skipped.push(label.clone()),
        }
    }
    let pairs: Vec<(usize, usize)> = (0..sets.len())
        .flat_map(|r| (0..builds.len()).map(move |c| (r, c)))
        .filter(|&(_, c)| builds[c].stride.is_some())
        .collect();
    let runs: Vec<((usize, usize), StrideRun)> = pairs
        .par_iter()
        .map(|&(r, c)| {
            let stride = builds[c].stride.as_ref().expect("filtered to built strides");
            evaluate(stride, &sets[r].gains).map(|run| ((r, c), run))
        })
        .collect::<Result<_, _>>()?;
    let summary = output::summary(config, &builds, &sets, &runs, tuned, skipped, started);
    Ok(Report { summary, builds })
}
