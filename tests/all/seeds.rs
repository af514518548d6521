//! Seed spread (`dpbench run --seeds N`, docs/scores.md): a seed's rows are those of an ordinary
//! run of the scenario with that seed, whatever the thread count and the order of the seed list;
//! only the seed-dependent runs are rerun; the CLI writes seeds.parquet and the spread, and refuses
//! bad input in one line.

use crate::common;

use std::path::Path;

use common::{dpbench, fixture, ok, tempdir};
use dpbench::bench::seeds::{run_seeds, seed_dependent, seed_list};
use dpbench::bench::{expand, run_plan, CriterionKind, RunSpec, Scenario};
use dpbench::score::RunRow;

const SCENARIO: &str = "tests/fixtures/scenarios/seeds_small.toml";

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

fn stderr_of(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// Rows compared in full (every field, the metrics' bits through their debug text; rows hold no times).
fn key(rows: &[RunRow]) -> Vec<String> {
    rows.iter().map(|r| format!("{r:?}")).collect()
}

/// The runs a seed can change in the fixture: noise with σ ≠ 0, perturbations.
fn random(r: &RunSpec) -> bool {
    match r.criterion {
        CriterionKind::MeasurementNoise | CriterionKind::UNoise => r.value != 0.0,
        CriterionKind::Perturbation => true,
        _ => false,
    }
}

#[test]
fn seed_rows_are_an_ordinary_run_with_that_seed_on_any_thread_count_and_order() {
    let s = Scenario::load(&fixture("scenarios/seeds_small.toml")).unwrap();
    let plan = expand(&s);
    let seeds = seed_list(s.seed, 3);
    let a = run_seeds(&s, &plan, &seeds, 1).unwrap();
    let reversed: Vec<u64> = seeds.iter().rev().copied().collect();
    let b = run_seeds(&s, &plan, &reversed, 2).unwrap();
    for (i, k) in seeds.iter().enumerate() {
        let j = reversed.iter().position(|x| x == k).unwrap();
        assert!(key(&a.rows[i]) == key(&b.rows[j]), "seed {k}: rows differ with threads and order");
    }
    // only the random criteria are rerun, not their σ = 0 runs (deterministic controllers, no [resets])
    assert!(plan.iter().any(|r| r.criterion == CriterionKind::MeasurementNoise && !random(r)));
    assert!(plan.iter().all(|r| seed_dependent(&s, r) == random(r)));
    let dependent = plan.iter().filter(|r| random(r)).count();
    assert!(dependent > 0 && dependent < plan.len());
    assert_eq!((a.dependent, a.runs), (dependent, plan.len() + 2 * dependent));
    // the claim that no seed changes the grid criteria and the nominal run: an ordinary run of the
    // scenario with the third seed gives every row, grid runs included, as the seed sweep does
    let mut other = s.clone();
    other.seed = seeds[2];
    let full = run_plan(&other, &expand(&other), 2).unwrap();
    for (i, (x, y)) in full.rows.iter().zip(&a.rows[2]).enumerate() {
        // a grid run kept from the scenario seed records that run seed; the outcome is the same
        let y = if random(&plan[i]) { y.clone() } else { RunRow { seed: x.seed, ..y.clone() } };
        assert_eq!(format!("{x:?}"), format!("{y:?}"), "run {i}");
    }
    // the first seed's rows are the ordinary run's
    assert!(key(&run_plan(&s, &plan, 2).unwrap().rows) == key(&a.rows[0]), "the scenario seed's rows differ");
    // and the seed matters: some random run changes its outcome between the seeds, no grid run does
    let changed: Vec<usize> = (0..plan.len()).filter(|&i| a.rows[0][i].success != a.rows[1][i].success).collect();
    assert!(!changed.is_empty(), "no run changed its outcome with the seed");
    assert!(changed.iter().all(|&i| random(&plan[i])));
}

#[test]
fn cli_writes_seeds_table_and_spread_and_refuses_bad_input() {
    let dir = tempdir();
    let out = dir.path().join("out");
    let o = dpbench(&["run", SCENARIO, "--seeds", "3", "--out", p(&out), "--threads", "2"]);
    ok(&o);
    assert!(stderr_of(&o).contains("3 seeds"), "{}", stderr_of(&o));
    let seeds = dpbench::report::read_parquet(&out.join("seeds.parquet")).unwrap();
    let scores = dpbench::report::read_parquet(&out.join("scores.parquet")).unwrap();
    assert_eq!(seeds.height(), 3 * scores.height());
    let md = std::fs::read_to_string(out.join("leaderboard.md")).unwrap();
    assert!(md.contains("### Seed spread") && md.contains("Across 3 scenario seeds"), "{md}");
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(html.contains("Seed spread") && html.contains("Across 3 scenario seeds"));
    // an ordinary run into the same folder drops the stale spread
    ok(&dpbench(&["run", SCENARIO, "--out", p(&out), "--only", "criterion=delay"]));
    assert!(!out.join("seed_spread.parquet").exists());
    assert!(!std::fs::read_to_string(out.join("leaderboard.md")).unwrap().contains("Seed spread"));
    for (args, says) in [
        (vec!["--seeds", "0"], "--seeds `0`"),
        (vec!["--seeds", "x"], "--seeds `x`"),
        (vec!["--seeds", "2", "--shard", "1/2"], "--shard"),
        (vec!["--seeds", "2", "--resume"], "--resume"),
    ] {
        let bad = dir.path().join("bad");
        let mut full = vec!["run", SCENARIO, "--out", p(&bad)];
        full.extend(args);
        let o = dpbench(&full);
        let err = stderr_of(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert_eq!(err.trim_end().lines().count(), 1, "one error line: {err}");
        assert!(err.contains(says), "{err}");
        assert!(!bad.exists());
    }
    let o = dpbench(&["run", "tests/fixtures/scenarios/missing.toml", "--seeds", "2"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(stderr_of(&o).trim_end().lines().count(), 1);
}

#[test]
fn the_plan_limits_count_every_seeds_reruns() {
    let s = Scenario::load(&fixture("scenarios/seeds_small.toml")).unwrap();
    let plan = expand(&s);
    let dependent = plan.iter().filter(|r| seed_dependent(&s, r)).count();
    assert!(dependent > 0);
    let dir = tempdir();
    let out = dir.path().join("out");
    // a steps limit of 1 refuses every plan; the message counts the plan once plus the reruns of 4 more seeds
    let o = dpbench(&["run", SCENARIO, "--seeds", "5", "--max-steps", "1", "--out", p(&out)]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr_of(&o);
    let runs = plan.len() + 4 * dependent;
    assert!(err.contains(&format!("the plan simulates {runs} runs")), "{err}");
    assert!(err.contains("--max-steps") && !out.join("seeds.parquet").exists(), "{err}");
}
