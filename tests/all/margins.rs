//! Safety margins end to end (`dpbench margins`, docs/scores.md): on a real controller the margin's
//! level succeeds, the failing level that bounds it fails and every coarse level before it
//! succeeds, rerun through the runner; a controller whose nominal run fails has margins 0; the CLI
//! writes margins.parquet and the charts, the leaderboard links them, bad input is one error line.

use crate::common;

use std::path::Path;

use common::{dpbench, fixture, ok, tempdir};
use dpbench::bench::margins::{
    level_runs, margins, max_runs, quantities, Direction, COARSE, LATTICE, MAX_LEVELS_PER_SEARCH,
};
use dpbench::bench::{run_plan, CriterionKind, Scenario};

const SCENARIO: &str = "tests/fixtures/scenarios/seeds_small.toml";

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

#[test]
fn margins_of_a_real_controller_hold_when_rerun() {
    let s = Scenario::load(&fixture("scenarios/seeds_small.toml")).unwrap();
    let q = quantities(&s, 0);
    let names: Vec<(String, Direction)> = q.iter().map(|q| (q.parameter.clone(), q.direction)).collect();
    // m2r2 both ways, the noise σ and the delay up, the torque response both ways; no perturbation
    assert_eq!(
        names,
        [
            ("m2r2", Direction::Down),
            ("m2r2", Direction::Up),
            ("measurement_noise", Direction::Up),
            ("u_noise", Direction::Up),
            ("u_responsiveness", Direction::Down),
            ("u_responsiveness", Direction::Up),
            ("delay", Direction::Up),
        ]
        .map(|(a, d)| (a.to_string(), d))
    );
    assert_eq!((q[4].nominal, q[4].end, q[6].end), (1.0, 0.5, 0.02));
    let m = margins(&s, &[], 2).unwrap();
    assert_eq!(m.margins.len(), 2 * q.len());
    // the bound `dpbench margins --max-steps` checks is one: at most 104 levels per search
    let ran = m.nominal_runs + m.margins.iter().map(|x| x.runs).sum::<usize>();
    let reps: usize = q.iter().map(|q| q.repetitions).sum();
    assert_eq!(max_runs(&s, &[]), 2 + 2 * reps * MAX_LEVELS_PER_SEARCH);
    assert!(ran <= max_runs(&s, &[]), "{ran} runs");
    let majority = |specs: Vec<dpbench::bench::RunSpec>| {
        let reps = specs.len();
        let rows = run_plan(&s, &specs, 2).unwrap().rows;
        2 * rows.iter().filter(|r| r.success).count() > reps
    };
    let mut bounded = 0;
    for x in &m.margins {
        let name = &s.robots[0].controllers[x.controller].name;
        if name == "lqr" {
            // the LQR alone does not swing up: nominal fails, every margin is 0
            assert!(!x.nominal_success && x.deviation() == 0.0 && x.runs == 0, "{x:?}");
            continue;
        }
        assert!(x.nominal_success);
        let at = |j: u32| majority(level_runs(&s, x.robot, x.controller, &x.quantity, j).collect());
        let j = x.found.margin;
        for k in (COARSE..=j).step_by(COARSE as usize) {
            assert!(at(k), "{name} {:?}: coarse level {k} below the margin {j} fails", x.quantity.parameter);
        }
        if j > 0 {
            assert!(at(j), "{name} {}: the margin's level fails", x.quantity.parameter);
        }
        match x.found.first_failure {
            Some(f) => {
                bounded += 1;
                assert_eq!(f, j + 1, "bisected to one lattice step");
                assert!(!at(f), "{name} {}: the first failure succeeds", x.quantity.parameter);
                assert!(!x.at_least());
            }
            None => {
                assert!(x.at_least() && j == LATTICE && x.deviation() == (x.quantity.end - x.quantity.nominal).abs())
            }
        }
        if x.quantity.criterion == CriterionKind::MeasurementNoise {
            assert_eq!(x.runs % 3, 0, "three repetitions per level");
        }
    }
    // the fixture's TVLQR fails somewhere (the m2r2 range) and survives elsewhere (the torque noise)
    assert!(bounded > 0 && bounded < q.len(), "{bounded} bounded margins");
}

#[test]
fn cli_writes_table_and_chart_and_the_leaderboard_links_it() {
    let dir = tempdir();
    let out = dir.path().join("report");
    let o = dpbench(&["margins", SCENARIO, "--out", p(&out), "--threads", "2", "--only", "controller=tvlqr"]);
    ok(&o);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("7 margins"), "{err}");
    let df = dpbench::report::read_parquet(&out.join("margins.parquet")).unwrap();
    assert_eq!(df.height(), 7);
    let svg = std::fs::read_to_string(out.join("margins_acrobot.svg")).unwrap();
    assert!(svg.contains("Acrobot safety margins") && svg.contains("m2r2"));
    ok(&dpbench(&["run", SCENARIO, "--out", p(&out), "--only", "criterion=delay"]));
    let md = std::fs::read_to_string(out.join("leaderboard.md")).unwrap();
    assert!(md.contains("[Acrobot safety margins](margins_acrobot.svg)"), "{md}");
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(html.contains("src=\"margins_acrobot.svg\""));
    let listed = std::fs::read_to_string(out.join("report.toml")).unwrap();
    assert!(listed.contains("margins_acrobot.svg"), "the site copies the chart");
    // the search's bound, before any run: 2290 runs of 5000 steps
    let o = dpbench(&["margins", SCENARIO, "--out", p(&out), "--max-steps", "1000000"]);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("2290 runs × 5000 steps") && err.contains("--max-steps"), "{err}");
    for args in [vec!["margins", "tests/fixtures/scenarios/missing.toml", "--out", "x"], vec!["margins", SCENARIO]] {
        let o = dpbench(&args);
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(o.status.code(), Some(2), "{err}");
        if args.len() == 4 {
            assert_eq!(err.trim_end().lines().count(), 1, "one error line: {err}");
        }
    }
}
