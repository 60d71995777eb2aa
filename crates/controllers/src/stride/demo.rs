//! A closed-form demonstration set-up for examples, benches and tests.

use hiprobot_dynamics::RobotModel;
use nalgebra::Vector4;

use super::StrideSetup;
use crate::error::ControlError;
use crate::fsm::TransitionTable;
use crate::hip::{HipSensing, Integration, TreadmillContact};
use crate::physics::LoopPhysics;
use crate::reference::SampledReference;
use crate::robust::RobustTerm;

/// The demonstration reference of [`demo_setup`]: 1 Hz sinusoids in all four
/// joints (amplitudes 0.02 m, 0.3, 0.4, 0.2 rad about 0.95 m, -π/2, -0.5,
/// π/2, phases 0.7 rad apart), as `[q, q', q'']` at `t_s`, in closed form.
pub fn demo_trajectory(t_s: f64) -> [[f64; 4]; 3] {
    let w = 2.0 * std::f64::consts::PI;
    let half_pi = std::f64::consts::FRAC_PI_2;
    let amp = [0.02, 0.3, 0.4, 0.2];
    let mid = [0.95, -half_pi, -0.5, half_pi];
    let mut out = [[0.0; 4]; 3];
    for j in 0..4 {
        let ph = j as f64 * 0.7;
        out[0][j] = mid[j] + amp[j] * (w * t_s + ph).sin();
        out[1][j] = amp[j] * w * (w * t_s + ph).cos();
        out[2][j] = -amp[j] * w * w * (w * t_s + ph).sin();
    }
    out
}

/// A self-contained demonstration setup (for examples, benches and tests):
/// the Table X robot with illustrative link lengths
/// ([`hiprobot_dynamics::HipRobotParams::table_x_example`]) tracking 1 Hz sinusoids in all four
/// joints over 1 s sampled at 100 Hz, Table IX's AB01 contact stiffnesses
/// with the contact threshold at `threshold_m` (`None`: 5 m below, no
/// contact), and the knee energy of the reference from inverse dynamics
/// (Simpson's rule, 1e-4 s panels). The GRF reference is zero.
///
/// # Errors
/// Only if the constants were invalid (they are not).
///
/// # Example
/// ```
/// use controllers::stride::demo_setup;
/// use controllers::switched::{SwitchedGains, TABLE_XIV_CANDIDATES, TABLE_XV_HIP};
/// let setup = demo_setup(None)?;
/// let gains = SwitchedGains::repeated(TABLE_XIV_CANDIDATES[0], TABLE_XV_HIP)?;
/// let run = setup.simulate(&gains)?;
/// assert!(run.cost.q3_rms_rad < 1e-4);
/// # Ok::<(), controllers::ControlError>(())
/// ```
pub fn demo_setup(threshold_m: Option<f64>) -> Result<StrideSetup, ControlError> {
    use contact::filter::DerivativeFilter;
    use contact::model::{BeltFriction, NovelModel, NovelParams};
    use hiprobot_dynamics::{HipRobotParams, SlideFriction};
    let bad = |e: &dyn std::fmt::Display| ControlError::InvalidReference { reason: e.to_string() };
    let model =
        RobotModel::new(HipRobotParams::table_x_example(), SlideFriction::smoothed_default())
            .map_err(|e| bad(&e))?;
    let analytic = demo_trajectory;
    let times: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
    let reference = SampledReference::from_fn(times.clone(), analytic)?;
    let p3 = |t: f64| {
        let a = analytic(t);
        let u = model.inverse_dynamics(
            &Vector4::from(a[0]),
            &Vector4::from(a[1]),
            &Vector4::from(a[2]),
            &Vector4::zeros(),
        );
        -u[2] * a[1][2]
    };
    let m = 10_000;
    let h = 1.0 / m as f64;
    let mut e = p3(0.0) + p3(1.0);
    for k in 1..m {
        e += if k % 2 == 1 { 4.0 } else { 2.0 } * p3(k as f64 * h);
    }
    let params = NovelParams {
        threshold_m: threshold_m.unwrap_or(-5.0),
        ..NovelParams::table_ix_ab01_003()
    };
    let friction = BeltFriction::thesis(-1.0).map_err(|e| bad(&e))?;
    let contact =
        NovelModel::new(params, friction, DerivativeFilter::thesis()).map_err(|e| bad(&e))?;
    Ok(StrideSetup {
        plant: model,
        nominal: model,
        contact: TreadmillContact::new(contact),
        reference,
        grf_reference_n: vec![0.0; times.len()],
        reference_energy_j: e * h / 3.0,
        table: TransitionTable::table_xi(),
        sensing: HipSensing::robot_frame(),
        robust: RobustTerm::relative_to(model.theta().0.as_slice(), 0.1)?,
        hip: crate::switched::TABLE_XV_HIP,
        integration: Integration::chapter5(),
        initial_state: None,
        physics: LoopPhysics::chapter5(),
    })
}
