//! Files a Chapter V study resumes from or reads: the checkpoint file name
//! of a configuration (its stride, integration setting and leveling), and
//! gain vectors from JSON (`--gains`).

use std::path::Path;

use controllers::hip::{Integration, Method, Tolerances};
use controllers::switched::{SwitchedGains, TABLE_XV_HIP};

use super::{Config, PhysicsChoice};
use crate::StudyError;

/// The checkpoint file prefix of the BBO trials (`evo_opt` appends
/// `_seed<N>.json`): size, integration and heel leveling, and, for any other trial or stride than the bundled first
/// one, the trial's file name and the stride, so that no run resumes
/// another's checkpoint.
pub(super) fn checkpoint_prefix(config: &Config, integration: &Integration, path: &Path) -> String {
    let trial = if config.is_bundled_first_stride() {
        String::new()
    } else {
        let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        format!(
            "_{stem}_{}_stride{}",
            config.trial.side.as_deref().unwrap_or("auto"),
            config.stride.stride
        )
    };
    let physics = match config.physics {
        PhysicsChoice::AsBuilt => "",
        PhysicsChoice::Chapter5 => "_physics-chapter5",
        PhysicsChoice::Limited => "_physics-limited",
    };
    let rate = config.controller_rate_hz.map(|r| format!("_sampled{r}hz")).unwrap_or_default();
    format!(
        "checkpoint_{}x{}_{}{}{physics}{rate}{trial}",
        config.population,
        config.generations,
        integration_tag(integration),
        if config.stride.heel_leveling { "_leveled" } else { "" }
    )
}

/// A gain vector from a JSON file: an array of 50 numbers, or an object
/// with a `gains` array (a trial of `summary.json`).
pub(super) fn read_gains(path: &Path) -> Result<SwitchedGains, StudyError> {
    let bad = |reason: String| StudyError::Option {
        option: "--gains",
        reason: format!("{}: {reason}", path.display()),
    };
    let text = gait_data::readers::read_text(path).map_err(|e| bad(e.to_string()))?;
    let value: serde_json::Value = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    let array = value.get("gains").unwrap_or(&value);
    let gains: Vec<f64> = array
        .as_array()
        .ok_or_else(|| bad("expected an array of 50 gains".into()))?
        .iter()
        .enumerate()
        .map(|(k, v)| v.as_f64().ok_or_else(|| bad(format!("gain {k} is not a number"))))
        .collect::<Result<_, _>>()?;
    SwitchedGains::from_vector(&gains, TABLE_XV_HIP).map_err(|e| bad(e.to_string()))
}

/// A short name of the integration setting, for checkpoint file names (a
/// checkpoint is never resumed into another setting).
fn integration_tag(integration: &Integration) -> String {
    match integration {
        Integration::Fixed { substeps, .. } => format!("substeps{substeps}"),
        Integration::Adaptive(t) => {
            // Relative to the method's own base setting; ROS2 names carry no
            // method suffix.
            let (reference, method) = match t.method {
                Method::Ros2 => (Tolerances::ros2(), ""),
                Method::Ros34pw2 => (Tolerances::chapter5(), "_ros34pw2"),
            };
            let located = t.switch_location_s.map(|s| format!("_loc{s:.0e}")).unwrap_or_default();
            format!(
                "adaptive_tol{:.0e}{method}{located}",
                t.knee_energy_j / reference.knee_energy_j
            )
        }
    }
}
