//! Chapter V's stride on a trial of any length (`chapter5::trial_stride`):
//! only the record around the asked-for toe-off to toe-off stride is read,
//! the stride keeps the record's number and times, and its closed loop is
//! the one built on the whole record, up to what depends on the frames
//! read (medians of the IK dimensions, the segments' mean lengths, the belt
//! speed and the heel offset over the part). A record shorter than the part
//! is read whole, so the bundled trial's stride is unchanged, bit for bit.

mod common;

use controllers::switched::{SwitchedGains, TABLE_XIV_CANDIDATES, TABLE_XV_HIP};
use studies::StudyError;
use studies::chapter5::{SetupError, StrideOptions, stride_from_trial, trial_stride};
use studies::trial::{TOE_OFF_STRIDE_MARGIN_S, TrialSpec, load};

/// Repeats of the bundled trial's first heel-strike stride (1.2 s each):
/// a 60 s record, longer than a stride and its margins.
const REPEATS: usize = 50;

fn candidate_1() -> SwitchedGains {
    SwitchedGains::repeated(TABLE_XIV_CANDIDATES[0], TABLE_XV_HIP).unwrap()
}

#[test]
fn a_stride_of_a_long_record_is_read_alone_and_is_the_whole_records_stride() {
    let path = common::repeated_stride_trial("ch5", REPEATS);
    let spec = common::bundled_subject_right_leg(&path);
    let options = StrideOptions { stride: 25, ..StrideOptions::default() };
    let (alone, part) = trial_stride(&spec, &options).expect("stride 25 read alone");
    let whole = load(&spec).expect("the whole record");
    let in_whole = stride_from_trial(&whole, &options).expect("stride 25 of the whole record");

    let window = part.window.as_ref().expect("a part of the record, not all of it");
    assert_eq!(window.record_frames, whole.trial.len());
    let stride_frames = alone.setup.reference.time_s().len();
    // The margin at 100 Hz, one frame more for the rounding of the rate.
    let margin_frames = (TOE_OFF_STRIDE_MARGIN_S * 100.0).ceil() as usize + 1;
    assert!(
        part.trial.len() <= stride_frames + 2 * margin_frames,
        "{} frames read for a stride of {stride_frames}",
        part.trial.len()
    );
    assert!(part.trial.len() < whole.trial.len() / 2, "{} frames read", part.trial.len());

    assert_eq!(alone.stride, 25, "the record's number");
    assert_eq!(alone.stride_s.0.to_bits(), in_whole.stride_s.0.to_bits(), "the record's times");
    assert_eq!(alone.stride_s.1.to_bits(), in_whole.stride_s.1.to_bits());
    assert_eq!(alone.setup.reference.time_s().len(), in_whole.setup.reference.time_s().len());
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    let (e_alone, e_whole) = (alone.setup.reference_energy_j, in_whole.setup.reference_energy_j);
    assert!(rel(e_alone, e_whole) < 2e-3, "reference knee energy {e_alone} vs {e_whole} J");
    let worst_q = (0..4)
        .flat_map(|j| {
            let (a, b) =
                (alone.setup.reference.positions(j), in_whole.setup.reference.positions(j));
            a.iter().zip(b).map(|(x, y)| (x - y).abs()).collect::<Vec<_>>()
        })
        .fold(0.0, f64::max);
    assert!(worst_q < 1e-3, "reference joint positions differ by {worst_q:.2e} (rad or m)");
    let (a, b) = (
        alone.setup.simulate(&candidate_1()).expect("runs").cost.cost,
        in_whole.setup.simulate(&candidate_1()).expect("runs").cost.cost,
    );
    assert!(rel(a, b) < 2e-3, "Table XIV candidate 1 cost {a} alone vs {b} in the whole record");
}

#[test]
fn a_short_record_is_read_whole_and_its_stride_is_unchanged() {
    let spec = TrialSpec::bundled();
    let options = StrideOptions::default();
    let (alone, part) = trial_stride(&spec, &options).expect("the bundled stride");
    assert!(part.window.is_none(), "the bundled record is shorter than a stride and its margins");
    let in_whole = stride_from_trial(&load(&spec).unwrap(), &options).unwrap();
    let (a, b) = (
        alone.setup.simulate(&candidate_1()).unwrap().cost.cost,
        in_whole.setup.simulate(&candidate_1()).unwrap().cost.cost,
    );
    assert_eq!(a.to_bits(), b.to_bits(), "{a} vs {b}");
}

#[test]
fn a_stride_the_record_lacks_is_named_with_the_records_count() {
    let path = common::repeated_stride_trial("ch5-none", REPEATS);
    let spec = common::bundled_subject_right_leg(&path);
    let options = StrideOptions { stride: 10_000, ..StrideOptions::default() };
    match trial_stride(&spec, &options) {
        Err(StudyError::Setup(SetupError::NoSuchStride { stride, available, .. })) => {
            assert_eq!(stride, 10_000);
            assert!(available >= REPEATS - 2, "the record's {available} strides");
        }
        other => panic!("expected NoSuchStride, got {other:?}"),
    }
}
