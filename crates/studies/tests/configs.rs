//! Study configurations are plain data: they round-trip through JSON (a
//! run can be described in a file), and the defaults are the runs
//! `reproduce` makes without options.

use studies::trial::TrialSpec;

#[test]
fn configs_round_trip_through_json() {
    let ch2 = studies::chapter2::Config {
        trial: TrialSpec { max_gap_frames: 23, ..TrialSpec::file("trial.trc", 71.5) },
        decimation: 2,
        strides: Some(vec![2, 3]),
    };
    let text = serde_json::to_string(&ch2).unwrap();
    assert_eq!(serde_json::from_str::<studies::chapter2::Config>(&text).unwrap(), ch2);
    assert_eq!(studies::chapter2::Config::default(), studies::chapter2::Config::bundled());
    assert_eq!(studies::chapter2::Config::default().decimation, 3);

    use studies::chapter3::{Config, StrideSource};
    let ch3 = Config {
        stride: StrideSource::Trial { trial: TrialSpec::bundled(), stride: Some(2) },
        quick: true,
        seed: 7,
    };
    let text = serde_json::to_string(&ch3).unwrap();
    assert!(text.contains(r#""kind":"trial""#), "{text}");
    assert_eq!(serde_json::from_str::<Config>(&text).unwrap(), ch3);
    let csv: Config = serde_json::from_str(
        r#"{"stride": {"kind": "csv", "path": "knee.csv"}, "quick": false, "seed": 1}"#,
    )
    .unwrap();
    assert_eq!(csv.stride, StrideSource::Csv { path: "knee.csv".into() });
    assert_eq!(Config::default().stride, StrideSource::Auto);
    assert_eq!((Config::default().quick, Config::default().seed), (false, 1));
}

/// A sampled controller is integrated at `Tolerances::sampled` (the
/// continuous default's tolerances x 0.01), scaled by `--tolerance-scale`
/// like the continuous one.
#[test]
fn a_sampled_run_integrates_at_the_sampled_tolerances() {
    use controllers::hip::{Integration, Tolerances};
    let rtol = |c: &studies::chapter5::Config| match c.integration() {
        Integration::Adaptive(t) => t.rtol,
        other => panic!("{other:?}"),
    };
    let continuous = studies::chapter5::Config::default();
    let sampled =
        studies::chapter5::Config { controller_rate_hz: Some(1000.0), ..continuous.clone() };
    approx::assert_relative_eq!(rtol(&continuous), Tolerances::chapter5().rtol);
    approx::assert_relative_eq!(rtol(&sampled), 0.01 * Tolerances::chapter5().rtol);
    let scaled = studies::chapter5::Config { tolerance_scale: 10.0, ..sampled };
    approx::assert_relative_eq!(rtol(&scaled), 0.1 * Tolerances::chapter5().rtol);
}
