//! Checks of one closed-loop stride run: its baseline summary, the largest
//! state jump at a switch, and whether the FSM went through its states once
//! (or stayed in swing).

use controllers::fsm::DEFAULT_MIN_DWELL_S;
use controllers::stride::{StrideFailure, StrideRun};

use super::summary::{BaselineOut, FsmCheck, LoopPhysicsOut};
use crate::{Diagnostic, Severity};

pub(super) fn baseline(name: &str, run: &StrideRun) -> BaselineOut {
    let c = run.cost;
    let fsm = fsm_check(run);
    let failure = run.failure.as_ref().map(ToString::to_string).or_else(|| {
        fsm.stuck_in_swing().then(|| {
            format!(
                "the FSM never left swing (states entered {:?}): the foot never took the ground",
                fsm.sequence
            )
        })
    });
    BaselineOut {
        name: name.to_owned(),
        terms: c.into(),
        failure,
        fell_back_to_ros2: run.stats.fell_back_to_ros2,
        fsm,
        physics: loop_physics_out(run),
    }
}

/// What `run` did physically, without its knee energy split (which needs
/// a second run with the split's accumulators).
pub(super) fn loop_physics_out(run: &StrideRun) -> LoopPhysicsOut {
    LoopPhysicsOut {
        peak_torque_nm: run.peak_torque_nm,
        peak_limit_use: run.peak_limit_use,
        largest_switch_jump_nm: largest_switch_jump(run),
        knee_energy_split_j: None,
    }
}

/// Per joint, the largest torque jump at any FSM switch of `run`.
fn largest_switch_jump(run: &StrideRun) -> [f64; 4] {
    run.switch_log.iter().fold([0.0; 4], |mut m, r| {
        let jump = r.torque_jump();
        for j in 0..4 {
            m[j] = m[j].max(jump[j]);
        }
        m
    })
}

/// A `fsm_stuck_in_swing` failure diagnostic for a run whose FSM never
/// entered a stance state.
/// The warning that a run's FSM never left swing, unless the run failed for
/// another reason first (then its failure says why it stopped).
pub(super) fn stuck_diagnostic(
    what: &str,
    fsm: &FsmCheck,
    cost: f64,
    failure: Option<&StrideFailure>,
) -> Option<Diagnostic> {
    let other_failure = failure.is_some_and(|f| *f != StrideFailure::NeverLeftSwing);
    (fsm.stuck_in_swing() && !other_failure).then(|| {
        Diagnostic::new(
            Severity::Warning,
            "fsm_stuck_in_swing",
            format!(
                "{what}: the closed loop's FSM never left swing (states entered {:?}); its cost {cost:.4} does not describe walking",
                fsm.sequence
            ),
        )
    })
}

pub(super) fn fsm_check(run: &StrideRun) -> FsmCheck {
    let sequence: Vec<usize> = run.switches.iter().map(|(_, s)| s.index()).collect();
    let once_in_order = once_per_stride(&sequence);
    let mut dwell = f64::INFINITY;
    for w in run.switches.windows(2) {
        dwell = dwell.min(w[1].0 - w[0].0);
    }
    FsmCheck {
        closes_cycle: once_in_order && sequence.len() == 6,
        sequence,
        entered_at_s: run.switches.iter().map(|(t, _)| *t).collect(),
        once_in_order,
        min_dwell_s: dwell,
        no_chattering: dwell >= DEFAULT_MIN_DWELL_S - 1e-9,
    }
}

/// The FSM went once around the five-state ring over one stride: the states
/// entered are the ring order from the first one, each once, optionally
/// followed by the first state again. A toe-off to toe-off stride starts
/// and ends with swing flexion, so the closing toe off may fall just inside
/// the last sample (`[3, 4, 0, 1, 2, 3]`) or just after it (`[3, 4, 0, 1, 2]`);
/// both are one cycle. Anything else (a missing state, a repeat, a reversal,
/// more than one return) fails.
pub fn once_per_stride(sequence: &[usize]) -> bool {
    let Some(&first) = sequence.first() else {
        return false;
    };
    (sequence.len() == 5 || sequence.len() == 6)
        && sequence.iter().enumerate().all(|(k, &s)| s == (first + k) % 5)
}

#[cfg(test)]
mod tests {
    use super::once_per_stride;

    #[test]
    fn one_cycle_with_or_without_the_closing_return() {
        assert!(once_per_stride(&[3, 4, 0, 1, 2]));
        assert!(once_per_stride(&[3, 4, 0, 1, 2, 3]));
        assert!(once_per_stride(&[0, 1, 2, 3, 4]));
        // Stuck in swing (the unleveled CSU run), a skipped state, a second
        // cycle, a reversal, nothing.
        assert!(!once_per_stride(&[3, 4]));
        assert!(!once_per_stride(&[3, 4, 0, 2, 3]));
        assert!(!once_per_stride(&[3, 4, 0, 1, 2, 3, 4]));
        assert!(!once_per_stride(&[3, 4, 3, 4, 0]));
        assert!(!once_per_stride(&[]));
    }
}
