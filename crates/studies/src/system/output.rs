//! The system study's summary, its Chapter III comparison, and its files
//! (`summary.json`, CSV, SVG figures, `table.txt`, `index.html`).

use std::path::Path;

use actuator::model::Actuator;
use actuator::params::{ComplexFrictionParams, DesignParams};
use actuator::simulate::simulate_stride;
use controllers::knee_drive::{DriveSample, StorageLimits};
use controllers::stride::StrideRun;
use serde::Serialize;
use serde_json::{Value, json};

use super::{
    Config, DesignAgainstBound, Report, StrideEnergy, regeneration_bound, table_i_bound_motor,
};
use crate::chapter3::{StrideSource, load_stride};
use crate::chapter5::TrialStride;
use crate::report::{CsvTable, LinePlot, not_computed, write_atomic, write_index_html};
use crate::{Diagnostic, StudyError};

/// The thesis' Chapter III claim (§3.3.2): the complex-friction design
/// regenerates about 26 % of the energy an ankle motor needs at a fast
/// walking pace (Winter's data).
pub const THESIS_COMPLEX_SHARE_OF_ANKLE: f64 = 0.26;

/// `summary.json` (no `null`: a value not computed says why).
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// The trial and stride.
    pub trial: String,
    /// Knee model and design.
    pub knee_actuator: String,
    /// Strides run.
    pub strides: usize,
    /// The stride after which the capacitor's change settled, or why not.
    pub settled_after_strides: Value,
    /// The steady state's (last stride's) numbers.
    #[serde(rename = "knee_regenerated_J_per_stride")]
    pub knee_regenerated_j_per_stride: Value,
    /// Ankle's electrical demand on the capacitor per stride (J).
    #[serde(rename = "ankle_demand_J_per_stride")]
    pub ankle_demand_j_per_stride: Value,
    /// Share of the ankle's demand the knee covers.
    pub autonomy_fraction: Value,
    /// Capacitor voltage at the first stride's start and the last's end.
    #[serde(rename = "capacitor_voltage_V")]
    pub capacitor_voltage_v: Value,
    /// The bound on the last stride's closed-loop knee (J).
    #[serde(rename = "upper_bound_J")]
    pub upper_bound_j: Value,
    /// The knee's regeneration as a share of the bound.
    pub fraction_of_bound: Value,
    /// Battery energy into the capacitor per stride (J; negative: taken).
    #[serde(rename = "battery_J_per_stride")]
    pub battery_j_per_stride: Value,
    /// Every element's energy on the last stride (J).
    #[serde(rename = "energy_per_element_J")]
    pub energy_per_element_j: Value,
    /// The three bounds of `system::bound` on the last stride's knee.
    pub bounds: Value,
    /// The whole system's energy balance over all strides.
    pub energy_balance: Value,
    /// q3 tracking RMS with the actuator in the loop, last stride (rad).
    pub q3_rms_rad: Value,
    /// q4 tracking RMS with the actuator in the loop, last stride (rad).
    pub q4_rms_rad: Value,
    /// Vertical GRF RMS with the actuator in the loop, last stride (N).
    #[serde(rename = "grf_rms_N")]
    pub grf_rms_n: Value,
    /// The loop with the actuator: q3, q4 and GRF RMS, and the same loop
    /// with the ideal torque source.
    pub tracking: Value,
    /// The modulus `u`: its bound, largest value, share of saturated samples.
    pub modulus_u: Value,
    /// Ankle drive and storage settings.
    pub power_management: Value,
    /// The Chapter III designs on the Chapter III stride against its bound,
    /// and the thesis' 26 % claim.
    pub chapter3: Value,
    /// The actuator designed on the closed-loop knee (`system::codesign`).
    pub co_design: Value,
    /// What the run found doubtful.
    pub diagnostics: Vec<Diagnostic>,
}

/// Everything [`summarize`] reads.
pub(super) struct SummaryInput<'a> {
    pub(super) stride: &'a TrialStride,
    pub(super) config: &'a Config,
    pub(super) ideal: &'a StrideRun,
    pub(super) last_run: Option<&'a StrideRun>,
    pub(super) last_samples: &'a [DriveSample],
    pub(super) strides: &'a [StrideEnergy],
    pub(super) settled_after: Option<usize>,
    pub(super) gear_ratio: f64,
    pub(super) storage: Option<StorageLimits>,
    pub(super) chapter3: Option<Value>,
    pub(super) diagnostics: Vec<Diagnostic>,
}

/// A number, or why it is not one.
fn num(x: f64, why: &str) -> Value {
    if x.is_finite() { json!(x) } else { json!(not_computed(why)) }
}

/// The summary of a run.
pub(super) fn summarize(input: &SummaryInput<'_>) -> Summary {
    let c = input.config;
    let missing = |why: &str| json!(not_computed(why));
    let failed = "no stride with the actuator in the loop completed";
    let last = input.strides.last();
    let per_stride =
        |f: &dyn Fn(&StrideEnergy) -> f64| last.map_or(missing(failed), |s| json!(f(s)));
    let bound = (!input.last_samples.is_empty())
        .then(|| {
            let s = input.last_samples;
            let t: Vec<f64> = s.iter().map(|x| x.t_s).collect();
            let phi: Vec<f64> = s.iter().map(|x| x.knee_flexion_rad).collect();
            let phid: Vec<f64> = s.iter().map(|x| x.knee_velocity_rad_per_s).collect();
            let m: Vec<f64> = s.iter().map(|x| x.realized_knee_nm).collect();
            regeneration_bound(&t, &phi, &phid, &m, &table_i_bound_motor())
        })
        .flatten();
    let fraction = match (bound, last) {
        (Some(b), Some(s)) if b.with_armature_loss_j > 0.0 => {
            json!(s.ledger.knee_regenerated_j / b.with_armature_loss_j)
        }
        (Some(_), Some(_)) => missing("the bound is not positive: the knee cannot regenerate"),
        _ => missing(failed),
    };
    let (residual, moved) = input
        .strides
        .iter()
        .fold((0.0, 0.0), |(r, m), s| (r + s.ledger.residual_j(), m + s.ledger.moved_j));
    let tracking = |run: Option<&StrideRun>| match run {
        Some(r) => json!({
            "q3_rms_rad": r.cost.q3_rms_rad,
            "q4_rms_rad": r.cost.q4_rms_rad,
            "grf_rms_N": r.cost.grf_rms_n,
            "cost": num(r.cost.cost, "the stride diverged"),
        }),
        None => missing(failed),
    };
    let samples = input.last_samples;
    let saturated = samples.iter().filter(|s| s.modulus_wanted_u.abs() > c.u_max).count();
    let max_u = samples.iter().map(|s| s.modulus_u.abs()).fold(0.0f64, f64::max);
    Summary {
        trial: format!(
            "{} stride {} ({:.3}-{:.3} s)",
            c.trial.path.as_ref().map_or("bundled CSU trial".into(), |p| p.display().to_string()),
            input.stride.stride,
            input.stride.stride_s.0,
            input.stride.stride_s.1
        ),
        knee_actuator: format!("{} model, design {:?}", c.model.name(), c.design),
        strides: input.strides.len(),
        settled_after_strides: input.settled_after.map_or_else(
            || missing(&format!("not settled within {} strides", input.strides.len())),
            |k| json!(k),
        ),
        knee_regenerated_j_per_stride: per_stride(&|s| s.ledger.knee_regenerated_j),
        ankle_demand_j_per_stride: per_stride(&|s| s.ledger.ankle_demand_j),
        autonomy_fraction: per_stride(&|s| s.ledger.autonomy_fraction()),
        capacitor_voltage_v: match (input.strides.first(), last) {
            (Some(a), Some(b)) => json!({ "start": a.voltage_start_v, "end": b.voltage_end_v }),
            _ => missing(failed),
        },
        upper_bound_j: bound.map_or(missing(failed), |b| json!(b.with_armature_loss_j)),
        fraction_of_bound: fraction,
        battery_j_per_stride: per_stride(&|s| s.ledger.battery_j),
        energy_per_element_j: last.map_or(missing(failed), |s| {
            let l = &s.ledger;
            json!({
                "knee_input": l.knee_input_j,
                "knee_armature_loss": l.knee_armature_j,
                "knee_friction_loss": l.knee_friction_j,
                "knee_converter_loss": 0.0,
                "knee_to_capacitor": l.knee_regenerated_j,
                "ankle_mechanical": l.ankle_mechanical_j,
                "ankle_armature_loss": l.ankle_armature_j,
                "ankle_gear_loss": l.ankle_gear_j,
                "ankle_converter_loss": l.ankle_converter_j,
                "ankle_from_capacitor": l.ankle_demand_j,
                "battery_to_capacitor": l.battery_j,
                "net_knee_minus_ankle": l.knee_regenerated_j - l.ankle_demand_j,
                "knee_stored_change": l.knee_stored_change_j,
                "capacitor_change": l.capacitor_change_j,
            })
        }),
        bounds: bound.map_or(missing(failed), |b| json!(b)),
        energy_balance: json!({
            "strides": input.strides.len(),
            "residual_J": residual,
            "moved_J": moved,
            "residual_over_moved": num(residual / moved, "no energy moved"),
        }),
        q3_rms_rad: input.last_run.map_or(missing(failed), |r| json!(r.cost.q3_rms_rad)),
        q4_rms_rad: input.last_run.map_or(missing(failed), |r| json!(r.cost.q4_rms_rad)),
        grf_rms_n: input.last_run.map_or(missing(failed), |r| json!(r.cost.grf_rms_n)),
        tracking: json!({
            "with_actuator": tracking(input.last_run),
            "ideal_torque_source": tracking(Some(input.ideal)),
        }),
        modulus_u: json!({
            "u_max": c.u_max,
            "max_abs_u": max_u,
            "saturated_sample_share": num(saturated as f64 / samples.len() as f64, failed),
        }),
        power_management: json!({
            "ankle_motor": "thesis Table I motor (Maxon RE 65): alpha 0.054 N m/A, R 0.0821 ohm",
            "ankle_gear_ratio": input.gear_ratio,
            "ankle_gear_efficiency": controllers::knee_drive::power::ANKLE_GEAR_EFFICIENCY,
            "ankle_converter_efficiency": controllers::knee_drive::power::ANKLE_CONVERTER_EFFICIENCY,
            "capacitor_voltage_limits_V": input.storage.map_or(missing("no storage limits"), |s| json!([s.min_voltage_v, s.max_voltage_v])),
        }),
        chapter3: input.chapter3.clone().unwrap_or_else(|| missing("not asked for")),
        co_design: missing("not asked for"),
        diagnostics: input.diagnostics.clone(),
    }
}

/// The Chapter III designs (Table IV basic and complex, Table V trials 1-5
/// generalized) on the Chapter III stride (the CC stride with the shared
/// data, else the bundled knee stride), open loop, against the bound on
/// that stride's human knee.
pub(super) fn chapter3_designs(quick: bool) -> Result<Value, StudyError> {
    let (stride, _) = load_stride(&StrideSource::Auto)?;
    let reference = stride.reference(if quick { 8 } else { 16 })?;
    let steps = reference.steps();
    let t: Vec<f64> =
        (0..=steps).map(|n| reference.t_start_s() + n as f64 * reference.step_s()).collect();
    let at = |f: &dyn Fn(&actuator::reference::KneeSample) -> f64| -> Vec<f64> {
        (0..=steps).map(|n| f(reference.at_step(n))).collect()
    };
    let phi = at(&|s| s.knee_angle_rad);
    let phid = at(&|s| s.knee_velocity_rad_per_s);
    let m = at(&|s| s.knee_moment_nm);
    let bound = regeneration_bound(&t, &phi, &phid, &m, &table_i_bound_motor());
    let basic = simulate_stride(&Actuator::basic(DesignParams::table_iv())?, &reference)?;
    let preload =
        ComplexFrictionParams::preload_from_peak_axial_force(basic.summary.peak_axial_force_n);
    let mut designs = vec![("Table IV, basic".to_owned(), Ok(basic))];
    designs.push((
        format!("Table IV, complex friction (preload {preload:.0} N)"),
        simulate_stride(&Actuator::complex(DesignParams::table_iv(), preload)?, &reference),
    ));
    for trial in 1..=5 {
        if let Some(d) = DesignParams::table_v_trial(trial) {
            designs.push((
                format!("Table V trial {trial}, generalized friction"),
                simulate_stride(&Actuator::generalized(d)?, &reference),
            ));
        }
    }
    let rows: Vec<Value> = designs
        .into_iter()
        .map(|(design, sim)| match (sim, bound) {
            (Ok(s), Some(b)) if b.with_armature_loss_j > 0.0 => json!(DesignAgainstBound {
                design,
                regenerated_j: s.summary.capacitor_energy_gain_j,
                fraction_of_bound: s.summary.capacitor_energy_gain_j / b.with_armature_loss_j,
            }),
            (Ok(_), _) => json!({ "design": design, "fraction_of_bound": not_computed("the bound is not positive") }),
            (Err(e), _) => json!({ "design": design, "regenerated_j": not_computed(&format!("infeasible on this stride: {e}")) }),
        })
        .collect();
    let winter = match gait_data::data_dirs::shared_data_dir_checked()? {
        Some(dir) => {
            match super::winter::winter_ankle(&dir.join("winter"), super::MOTOR_MAX_SPEED_RAD_PER_S)
            {
                Ok(w) => {
                    let complex =
                        rows.get(1).and_then(|r| r.get("regenerated_j")).and_then(Value::as_f64);
                    json!({
                        "ankle": w,
                        "complex_regenerated_over_ankle_positive_work": complex.map_or(json!(not_computed("the complex design did not run")), |c| json!(c / w.positive_work_j)),
                        "complex_regenerated_over_ankle_drive_demand": complex.map_or(json!(not_computed("the complex design did not run")), |c| json!(c / w.drive_demand_j)),
                    })
                }
                Err(e) => json!(not_computed(&format!("Winter's stride: {e}"))),
            }
        }
        None => json!(not_computed("Winter's data need REGEN_LEG_DATA_DIR")),
    };
    Ok(json!({
        "winter_appendix_a": winter,
        "stride": stride.source,
        "comparable_with_thesis": stride.comparable_with_thesis,
        "bounds": bound.map_or(json!(not_computed("stride too short")), |b| json!(b)),
        "designs": rows,
        "thesis_claim": {
            "complex_share_of_ankle_fast_walking": THESIS_COMPLEX_SHARE_OF_ANKLE,
            "source": "thesis §3.3.2: the complex-friction design's 0.2620 C gain is about 26 % of the energy an ankle motor needs at a fast walking pace (Winter's data)",
        },
    }))
}

impl Report {
    /// Writes `summary.json`, `strides.csv`, `last_stride.csv`, the four
    /// figures, `table.txt` and `index.html` into `dir`.
    ///
    /// # Errors
    /// [`StudyError::Report`] when a file cannot be written.
    pub fn write(&self, dir: &Path) -> Result<(), StudyError> {
        std::fs::create_dir_all(dir)
            .map_err(|source| crate::report::ReportError::Io { path: dir.to_owned(), source })?;
        crate::report::write_summary_json(&dir.join("summary.json"), &self.summary)?;
        let col =
            |f: &dyn Fn(&StrideEnergy) -> f64| self.strides.iter().map(f).collect::<Vec<f64>>();
        let k = col(&|s| s.stride as f64);
        let elements: [(&str, Vec<f64>); 9] = [
            ("knee_to_capacitor_J", col(&|s| s.ledger.knee_regenerated_j)),
            ("knee_armature_loss_J", col(&|s| s.ledger.knee_armature_j)),
            ("knee_friction_loss_J", col(&|s| s.ledger.knee_friction_j)),
            ("ankle_from_capacitor_J", col(&|s| s.ledger.ankle_demand_j)),
            ("ankle_armature_loss_J", col(&|s| s.ledger.ankle_armature_j)),
            ("ankle_gear_loss_J", col(&|s| s.ledger.ankle_gear_j)),
            ("ankle_converter_loss_J", col(&|s| s.ledger.ankle_converter_j)),
            ("battery_J", col(&|s| s.ledger.battery_j)),
            ("residual_J", col(&|s| s.ledger.residual_j())),
        ];
        let mut table = CsvTable::new()
            .column("stride", &k)?
            .column("voltage_start_V", &col(&|s| s.voltage_start_v))?
            .column("voltage_end_V", &col(&|s| s.voltage_end_v))?;
        let mut energy = LinePlot::new("Energy per element per stride", "stride", "J");
        for (name, v) in &elements {
            table = table.column(name, v)?;
            energy = energy.series(name, &k, v);
        }
        table.write(&dir.join("strides.csv"))?;
        energy.write(&dir.join("energy_per_element.svg"))?;
        let (tv, v): (Vec<f64>, Vec<f64>) = self.voltage_trace.iter().copied().unzip();
        LinePlot::new("Capacitor voltage over the strides", "time (s)", "V")
            .series("capacitor voltage", &tv, &v)
            .write(&dir.join("capacitor_voltage.svg"))?;
        let s = &self.last_samples;
        let field = |f: &dyn Fn(&DriveSample) -> f64| s.iter().map(f).collect::<Vec<f64>>();
        let t = field(&|x| x.t_s);
        let u_max = s.first().map_or(1.0, |_| self_u_max(&self.summary));
        LinePlot::new("DC-DC modulus u over the last stride", "time (s)", "u")
            .series("u", &t, &field(&|x| x.modulus_u))
            .series("u asked by the inversion", &t, &field(&|x| x.modulus_wanted_u))
            .dashed_series("+u_max", &t, &vec![u_max; t.len()])
            .dashed_series("-u_max", &t, &vec![-u_max; t.len()])
            .write(&dir.join("modulus_u.svg"))?;
        LinePlot::new("Knee torque on q3, last stride", "time (s)", "N m")
            .series("commanded", &t, &field(&|x| x.commanded_knee_nm))
            .dashed_series("realized", &t, &field(&|x| x.realized_knee_nm))
            .write(&dir.join("knee_torque.svg"))?;
        CsvTable::new()
            .column("t_s", &t)?
            .column("commanded_knee_Nm", &field(&|x| x.commanded_knee_nm))?
            .column("realized_knee_Nm", &field(&|x| x.realized_knee_nm))?
            .column("u", &field(&|x| x.modulus_u))?
            .column("u_wanted", &field(&|x| x.modulus_wanted_u))?
            .column("motor_speed_rad_per_s", &field(&|x| x.motor_speed_rad_per_s))?
            .column("motor_acceleration_rad_per_s2", &field(&|x| x.motor_acceleration_rad_per_s2))?
            .column("ballnut_speed_m_per_s", &field(&|x| x.ballnut_speed_m_per_s))?
            .column("capacitor_voltage_V", &field(&|x| x.capacitor_voltage_v))?
            .column("ankle_from_capacitor_W", &field(&|x| x.ankle_from_capacitor_w))?
            .write(&dir.join("last_stride.csv"))?;
        write_atomic(&dir.join("table.txt"), self.table().as_bytes())?;
        write_index_html(dir, "The whole prosthesis: actuator in the loop, ankle, many strides")?;
        Ok(())
    }

    /// The run's headline numbers as text.
    pub fn table(&self) -> String {
        let s = &self.summary;
        let show = |v: &Value| match v {
            Value::Number(n) => format!("{:.6}", n.as_f64().unwrap_or(f64::NAN)),
            other => other.to_string(),
        };
        format!(
            "system: {}\n  knee: {}\n  strides {} (settled after {})\n  knee regenerated per stride {} J\n  ankle demand per stride {} J\n  autonomy {}\n  battery per stride {} J\n  capacitor voltage {}\n  upper bound {} J, fraction of bound {}\n  energy balance {}\n",
            s.trial,
            s.knee_actuator,
            s.strides,
            show(&s.settled_after_strides),
            show(&s.knee_regenerated_j_per_stride),
            show(&s.ankle_demand_j_per_stride),
            show(&s.autonomy_fraction),
            show(&s.battery_j_per_stride),
            s.capacitor_voltage_v,
            show(&s.upper_bound_j),
            show(&s.fraction_of_bound),
            s.energy_balance,
        )
    }
}

/// The `u_max` a summary reports.
fn self_u_max(summary: &Summary) -> f64 {
    summary.modulus_u.get("u_max").and_then(Value::as_f64).unwrap_or(1.0)
}
