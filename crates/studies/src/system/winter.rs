//! The ankle's energy on Winter's stride (Appendix A, shared data folder
//! `winter/`): the reference the thesis' Chapter III claim is made against
//! ("26 % of the energy needed for driving an ankle motor according to
//! Winter's data for a fast walking pace").
//!
//! Winter's Appendix A is one stride of one subject (56.7 kg) at about
//! 1.4 m/s; the thesis cites Winter's fast pace, which the shared data do
//! not hold, so this is the nearest stride, not the thesis' number. The
//! ankle power is `P = M (ω_foot - ω_leg)` with `M` the moment on the foot
//! at the ankle (Table A.5) and the segment angular velocities (Table A.3),
//! Winter's joint-power convention; the stride runs heel contact to heel
//! contact (labels `HCR`).

use std::path::Path;

use controllers::knee_drive::AnkleDrive;
use gait_data::readers::winter::read_winter_table;
use serde::Serialize;

use crate::StudyError;

/// The ankle on Winter's stride.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WinterAnkle {
    /// Stride duration, heel contact to heel contact (s).
    pub stride_s: f64,
    /// Positive ankle work `∫ max(0, P) dt` (J).
    pub positive_work_j: f64,
    /// Net ankle work `∫ P dt` (J).
    pub net_work_j: f64,
    /// The electrical energy the study's ankle drive draws from the
    /// capacitor to give this ankle its power (J), gear ratio sized to the
    /// stride's peak ankle speed.
    pub drive_demand_j: f64,
}

/// [`WinterAnkle`] from the Winter folder `dir`.
///
/// # Errors
/// Reading Tables A.3 and A.5 ([`StudyError::GaitData`]); a stride without
/// two `HCR` labels ([`StudyError::Option`]).
pub fn winter_ankle(dir: &Path, max_motor_speed_rad_per_s: f64) -> Result<WinterAnkle, StudyError> {
    let a3 = read_winter_table(&dir.join("winter_A3_segment_kinematics.csv"))?;
    let a5 = read_winter_table(&dir.join("winter_A5_reaction_forces_moments.csv"))?;
    let labels = a5.text("event")?;
    let hc: Vec<usize> =
        labels.iter().enumerate().filter(|(_, l)| l.trim() == "HCR").map(|(k, _)| k).collect();
    let (&i0, &i1) = match hc.as_slice() {
        [a, b, ..] if a3.len() == a5.len() => (a, b),
        _ => {
            return Err(StudyError::Option {
                option: "winter",
                reason: format!(
                    "{}: needs two HCR labels and Tables A.3, A.5 of equal length",
                    dir.display()
                ),
            });
        }
    };
    let t = a5.time_s();
    let m = &a5.column("foot_ankle_moment_Nm")?.values;
    let wf = &a3.column("foot_omega_rad_per_s")?.values;
    let wl = &a3.column("leg_omega_rad_per_s")?.values;
    let speed: Vec<f64> = wf.iter().zip(wl).map(|(f, l)| f - l).collect();
    let power: Vec<f64> = m.iter().zip(&speed).map(|(m, w)| m * w).collect();
    let peak_speed = speed[i0..=i1].iter().fold(0.0f64, |a, w| a.max(w.abs()));
    let drive = AnkleDrive::table_i_motor(max_motor_speed_rad_per_s / peak_speed.max(1e-9));
    let demand: Vec<f64> =
        m.iter().zip(&speed).map(|(&m, &w)| drive.power(m, w).from_capacitor_w).collect();
    let trapezoid = |f: &dyn Fn(usize) -> f64| {
        (i0..i1).map(|k| 0.5 * (f(k) + f(k + 1)) * (t[k + 1] - t[k])).sum::<f64>()
    };
    Ok(WinterAnkle {
        stride_s: t[i1] - t[i0],
        positive_work_j: trapezoid(&|k| power[k].max(0.0)),
        net_work_j: trapezoid(&|k| power[k]),
        drive_demand_j: trapezoid(&|k| demand[k]),
    })
}
