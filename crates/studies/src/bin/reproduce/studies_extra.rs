//! `reproduce sensitivity` (Chapter III global sensitivity, the capacitance
//! question, reduced vs full BBO) and `reproduce robustness` (Chapter III
//! designs across the nine Cleveland Clinic strides): `docs/sensitivity.md`.

use std::error::Error;

use studies::{cross_strides, sensitivity};

/// `reproduce sensitivity`: takes no options (the bundled CSU stride
/// without `REGEN_LEG_DATA_DIR`, the thesis' CC stride with it).
pub(crate) fn run_sensitivity(args: &[String]) -> Result<(), Box<dyn Error>> {
    if let Some(a) = args.first() {
        if matches!(a.as_str(), "-h" | "--help") {
            return Err(Box::new(crate::Help("usage: reproduce sensitivity")));
        }
        return Err(Box::new(crate::Usage(format!(
            "unknown argument `{a}`; usage: reproduce sensitivity"
        ))));
    }
    // A variable naming no folder is an error here, not a silent fallback.
    gait_data::data_dirs::shared_data_dir_checked()?;
    crate::staged_run("sensitivity", args, &[], |dir, shown| {
        let report = sensitivity::run(&sensitivity::Config::default())?;
        report.write(dir)?;
        eprintln!("sensitivity: {} -> {}", report.stride_source, shown.display());
        Ok(String::new())
    })
}

/// `reproduce robustness`: needs the nine strides of `REGEN_LEG_DATA_DIR`.
pub(crate) fn run_robustness(args: &[String]) -> Result<(), Box<dyn Error>> {
    if let Some(a) = args.first() {
        if matches!(a.as_str(), "-h" | "--help") {
            return Err(Box::new(crate::Help("usage: reproduce robustness")));
        }
        return Err(Box::new(crate::Usage(format!(
            "unknown argument `{a}`; usage: reproduce robustness"
        ))));
    }
    let dir = gait_data::data_dirs::shared_data_dir_checked()?.ok_or(
        "reproduce robustness needs the nine Cleveland Clinic strides of REGEN_LEG_DATA_DIR",
    )?;
    crate::staged_run("robustness", args, &[], |out, shown| {
        let report = cross_strides::run(&cross_strides::Config::new(dir))?;
        report.write(out)?;
        eprintln!("robustness: -> {}", shown.display());
        Ok(String::new())
    })
}
