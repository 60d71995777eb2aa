//! The Chapter V stride does not depend on where it sits on the clock: the
//! bundled stride shifted in time by any offset is integrated with the same
//! steps (the integrator runs on the stride's local time) and gives the same
//! cost, and an FSM dwell that ends within rounding of a record time is no
//! step-size underflow.

use controllers::reference::SampledReference;
use controllers::stride::StrideSetup;
use controllers::switched::{SwitchedGains, TABLE_XIV_CANDIDATES, TABLE_XV_HIP, TABLE_XVII};
use studies::chapter5::{FRICTION_SMOOTHING_M_PER_S, PhysicsChoice, bundled_stride};

/// `setup` with its reference (and so the whole stride) moved by `offset_s`.
fn shifted(setup: &StrideSetup, offset_s: f64) -> StrideSetup {
    let r = &setup.reference;
    let joints = 0..r.joints();
    let mut out = setup.clone();
    out.reference = SampledReference::new(
        r.time_s().iter().map(|t| t + offset_s).collect(),
        joints.clone().map(|j| r.positions(j).to_vec()).collect(),
        joints.clone().map(|j| r.velocities(j).to_vec()).collect(),
        joints.map(|j| r.accelerations(j).to_vec()).collect(),
    )
    .unwrap();
    out
}

#[test]
fn a_stride_shifted_in_time_gives_the_same_cost() {
    let stride = bundled_stride(true, FRICTION_SMOOTHING_M_PER_S).unwrap();
    let mut setup = stride.setup.clone();
    setup.physics = PhysicsChoice::Limited.physics(&stride).unwrap();
    let t0 = setup.reference.time_s()[0];
    let gain_sets = [
        SwitchedGains::repeated(TABLE_XIV_CANDIDATES[0], TABLE_XV_HIP).unwrap(),
        SwitchedGains::new(TABLE_XV_HIP, TABLE_XVII[0]).unwrap(),
    ];
    for gains in &gain_sets {
        let base = setup.simulate(gains).unwrap();
        assert!(base.failure.is_none(), "{:?}", base.failure);
        // Offsets at which a dwell end falls 1e-15 s from a record time on
        // the trial's clock (a step no arithmetic represents), and the
        // stride moved to start at 0.
        for offset_s in [1e-3, 0.03, 0.1, 3.7, 10.0, -t0] {
            let run = shifted(&setup, offset_s).simulate(gains).unwrap();
            assert!(run.failure.is_none(), "offset {offset_s} s: {:?}", run.failure);
            // The loop runs on the stride's own clock: the same bits.
            assert_eq!(
                run.cost.cost.to_bits(),
                base.cost.cost.to_bits(),
                "offset {offset_s} s: cost {} vs {}",
                run.cost.cost,
                base.cost.cost
            );
            assert_eq!(run.stats, base.stats, "offset {offset_s} s");
            // Times come back on the trial's clock.
            let first = |r: &controllers::stride::StrideRun| r.switches.first().map(|s| s.0);
            let (moved, at) = (first(&run).unwrap(), first(&base).unwrap());
            assert!((moved - offset_s - at).abs() < 1e-9, "{moved} vs {at} + {offset_s}");
        }
    }
}
