//! The Chapter V front study on the bundled stride (as-built loop) at a
//! tiny budget: the front is the non-dominated set of what was evaluated,
//! its objectives are the Chapter V cost's terms of its gains, a serial and
//! a parallel run agree to the bit, a finished run resumes from its
//! checkpoint and archive to the same report, a failed stride is
//! infeasible, and the Morris effects of the weighted cost are the weighted
//! sum of the terms' effects.

use controllers::switched::{SwitchedGains, TABLE_XV_HIP};
use evo_opt::{BboSettings, MorrisSettings, Nsga2Settings};
use studies::chapter5_front::{
    Config, FrontPoint, Report, build_stride, dominates, evaluate_gains, run_on_stride,
    weighted_cost,
};

/// NSGA-II 8 x 2, no weighted runs, no Morris.
fn tiny() -> Config {
    Config {
        nsga2: Nsga2Settings::deb2002(8, 2),
        weighted_bbo: BboSettings { generations: 0, ..BboSettings::thesis_controller() },
        grf_bbo: BboSettings { generations: 0, ..BboSettings::thesis_controller() },
        comparison_seeds: Vec::new(),
        morris: MorrisSettings { trajectories: 0, levels: 4, parallel: true },
        ..Config::default()
    }
}

fn bits(points: &[FrontPoint]) -> Vec<Vec<u64>> {
    points
        .iter()
        .map(|p| {
            p.gains.iter().chain(&p.objectives).chain(&p.detail).map(|v| v.to_bits()).collect()
        })
        .collect()
}

fn same(a: &Report, b: &Report) {
    assert_eq!(bits(&a.front), bits(&b.front));
    assert_eq!(bits(&a.archive), bits(&b.archive));
    assert_eq!(a.summary.placed, b.summary.placed);
    assert_eq!(a.summary.floor, b.summary.floor);
    assert_eq!(a.summary.history, b.summary.history);
}

#[test]
fn the_front_is_what_the_cost_says_and_runs_repeat_to_the_bit() {
    let config = tiny();
    let stride = build_stride(&config).unwrap();
    let setup = &stride.setup;
    let dir = std::env::temp_dir().join(format!("front5-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let checkpointed = Config { checkpoint_dir: Some(dir.clone()), ..config.clone() };
    let first = run_on_stride(&checkpointed, &stride).unwrap();
    let serial = run_on_stride(&Config { parallel: false, ..config.clone() }, &stride).unwrap();
    same(&first, &serial);
    // A finished run resumes from its checkpoint and archive: no stride is
    // run again by NSGA-II, and the report is the same.
    assert!(std::fs::read_dir(&dir).unwrap().count() >= 2);
    let resumed = run_on_stride(&checkpointed, &stride).unwrap();
    same(&first, &resumed);
    let _ = std::fs::remove_dir_all(&dir);

    let (front, archive) = (&first.front, &first.archive);
    let s = &first.summary;
    assert!(!front.is_empty());
    assert_eq!(s.front.size, front.len());
    assert_eq!(s.front.evaluations, 8 * 3);
    // Distinct feasible gains (a child may repeat a parent).
    assert!(s.front.feasible_evaluated + s.front.infeasible_evaluations <= s.front.evaluations);
    assert_eq!(s.front.feasible_evaluated, archive.len());
    // Non-dominated among everything evaluated, and everything else is
    // dominated by the front.
    for p in front {
        assert!(archive.iter().all(|q| !dominates(&q.objectives, &p.objectives)));
    }
    for q in archive {
        let on_front = front.iter().any(|p| p.gains == q.gains);
        assert!(on_front || front.iter().any(|p| dominates(&p.objectives, &q.objectives)));
    }
    // The stored objectives are the Chapter V cost's terms of the gains,
    // and (5.21) weighs them 1, 1/200, 1/100.
    for p in front {
        let g = SwitchedGains::from_vector(&p.gains, TABLE_XV_HIP).unwrap();
        let c = setup.cost(&g).unwrap();
        assert_eq!(p.objectives[0].to_bits(), (c.q3_rms_rad + c.q4_rms_rad).to_bits());
        assert_eq!(p.objectives[1].to_bits(), c.grf_rms_n.to_bits());
        assert_eq!(p.objectives[2].to_bits(), c.e3_cost_j.to_bits());
        assert_eq!(p.cost().to_bits(), c.cost.to_bits());
        let by_hand = c.q3_rms_rad + c.q4_rms_rad + c.grf_rms_n / 200.0 + c.e3_cost_j / 100.0;
        assert!((by_hand - c.cost).abs() <= 1e-12 * c.cost, "{by_hand} vs {}", c.cost);
        assert!((weighted_cost(&p.objectives) - c.cost).abs() <= 1e-12 * c.cost);
    }
    // The weighted cost's minimum over the archive lies on the front.
    let min = |v: &[FrontPoint]| v.iter().map(FrontPoint::cost).fold(f64::INFINITY, f64::min);
    assert_eq!(min(archive).to_bits(), min(front).to_bits());
    assert_eq!(s.floor.min_weighted_cost_archive.to_bits(), min(archive).to_bits());
    // The placed gains: Table XIV (2), Table XVII (5), two stored optima;
    // the floor is at most each of them, and the dominance flags agree.
    assert_eq!(s.placed.len(), 9);
    for p in &s.placed {
        if let Some(o) = p.terms.objectives() {
            assert!(s.floor.min_weighted_cost_evaluated <= p.weighted_cost);
            assert_eq!(p.dominated_by_front, front.iter().any(|f| dominates(&f.objectives, &o)));
        }
    }
    let seed1 = s.placed.iter().find(|p| p.name.starts_with("as-built BBO seed 1")).unwrap();
    // The stored optimum's cost on this build (docs/chapter5.md: 0.3474).
    assert!((seed1.weighted_cost - 0.3474).abs() < 5e-4, "{}", seed1.weighted_cost);

    // The report writes its files, and summary.json holds no null.
    let out = std::env::temp_dir().join(format!("front5-out-{}", std::process::id()));
    first.write(&out).unwrap();
    for f in ["summary.json", "front.csv", "archive.csv", "front.svg", "table.txt", "index.html"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let json = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(!json.contains("null"), "summary.json holds a null");
    let csv = std::fs::read_to_string(out.join("front.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + front.len());
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_failed_stride_is_infeasible_and_not_a_number() {
    // On the limited loop the as-built seed-1 optimum outruns the knee
    // drive's speed cap (docs/chapter5.md): its stride fails.
    let config = Config {
        physics: studies::chapter5::PhysicsChoice::Limited,
        nsga2: Nsga2Settings::deb2002(4, 1),
        ..tiny()
    };
    let stride = build_stride(&config).unwrap();
    let report = run_on_stride(&config, &stride).unwrap();
    let s = &report.summary;
    let seed1 = s.placed.iter().find(|p| p.name.starts_with("as-built BBO seed 1")).unwrap();
    assert!(seed1.terms.failed);
    assert!(seed1.weighted_cost.is_infinite() && seed1.weighted_cost > 0.0);
    assert_eq!(evaluate_gains(&stride.setup, &seed1.gains).unwrap(), None);
    assert!(!seed1.dominated_by_front && seed1.dominates_front_points == 0);
    assert!(s.front.feasible_evaluated + s.front.infeasible_evaluations <= s.front.evaluations);
    assert!(
        report.archive.iter().all(|p| p.objectives.iter().chain(&p.detail).all(|v| v.is_finite()))
    );
    // summary.json says why instead of a null or a NaN.
    let out = std::env::temp_dir().join(format!("front5-failed-{}", std::process::id()));
    report.write(&out).unwrap();
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let placed = json["placed"].as_array().unwrap();
    let entry = placed.iter().find(|p| p["name"] == seed1.name.as_str()).unwrap();
    assert!(entry["terms"]["grf_rms_n"].as_str().unwrap().starts_with("not computed"));
    let _ = std::fs::remove_dir_all(&out);
    // A gain outside (0, inf) is no gain set: infeasible, not an error.
    let mut bad = seed1.gains.clone();
    bad[3] = -1.0;
    assert_eq!(evaluate_gains(&stride.setup, &bad).unwrap(), None);
}

#[test]
fn morris_effects_of_the_weighted_cost_are_the_weighted_effects_of_its_terms() {
    let config = Config {
        nsga2: Nsga2Settings::deb2002(4, 1),
        morris: MorrisSettings { trajectories: 2, levels: 4, parallel: true },
        local_morris: false,
        bootstrap_resamples: 50,
        ..tiny()
    };
    let stride = build_stride(&config).unwrap();
    let report = run_on_stride(&config, &stride).unwrap();
    let m = &report.summary.morris;
    assert_eq!(m.len(), 1);
    let m = &m[0];
    assert_eq!(m.evaluations, 2 * 51);
    assert_eq!(m.terms.len(), 5);
    let [q3, q4, grf, e3, cost] = [0, 1, 2, 3, 4].map(|k| &m.terms[k]);
    for i in 0..50 {
        let n = cost.variables[i].effects;
        for t in [q3, q4, grf, e3] {
            // A point fails for every term at once.
            assert_eq!(t.variables[i].effects, n);
        }
        if n == 0 {
            continue;
        }
        let mu = |t: &studies::chapter5_front::TermMorris| t.variables[i].mu;
        let by_terms = mu(q3) + mu(q4) + mu(grf) / 200.0 + mu(e3) / 100.0;
        let scale = mu(q3).abs() + mu(q4).abs() + mu(grf).abs() / 200.0 + mu(e3).abs() / 100.0;
        // Rounding: the sampled costs reach 1e4 where the energy term is
        // megajoules, so the bound is absolute as well as relative.
        assert!(
            (by_terms - mu(cost)).abs() <= 1e-9 * (1.0 + scale),
            "{i}: {by_terms} vs {}",
            mu(cost)
        );
    }
    for t in &m.terms {
        let effects: usize = t.variables.iter().map(|v| v.effects).sum();
        assert_eq!(effects + t.dropped_effects, 2 * 50, "{}", t.term);
        for (s, g) in t.per_state.iter().enumerate() {
            let sum: f64 =
                (0..10).map(|j| t.variables[10 * s + j].mu_star).filter(|v| v.is_finite()).sum();
            assert!((g.mu_star_sum - sum).abs() <= 1e-12 * sum.abs().max(1e-300), "{}", g.group);
            assert!(g.ci95[0] <= g.ci95[1]);
        }
        for (j, g) in t.per_kind.iter().enumerate() {
            let sum: f64 =
                (0..5).map(|s| t.variables[10 * s + j].mu_star).filter(|v| v.is_finite()).sum();
            assert!((g.mu_star_sum - sum).abs() <= 1e-12 * sum.abs().max(1e-300), "{}", g.group);
        }
    }
}

#[test]
fn the_command_names_its_options_and_refuses_unknown_ones() {
    let exe = env!("CARGO_BIN_EXE_reproduce");
    let help = std::process::Command::new(exe).args(["chapter5-front", "--help"]).output().unwrap();
    assert!(help.status.success());
    let text = String::from_utf8_lossy(&help.stdout);
    for option in ["--quick", "--seed", "--population", "--generations", "--compare-generations"] {
        assert!(text.contains(option), "{option}: {text}");
    }
    let bad = std::process::Command::new(exe).args(["chapter5-front", "--bogus"]).output().unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("unknown argument `--bogus`"));
    let missing =
        std::process::Command::new(exe).args(["chapter5-front", "--seed"]).output().unwrap();
    assert_eq!(missing.status.code(), Some(2));
}
