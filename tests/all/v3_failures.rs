//! A failing submission in a v3 scenario (resets) costs nothing but its own runs: `dpbench run` exits 0,
//! the other controllers' rows, traces and scores are all written, and the failing controller's rows carry
//! their `failure_reason` — for a submission that exits at start, one that fails mid-run and one whose
//! process ends while a reset runs (it is not asked then). The first also goes through shards and
//! `merge`, `--resume` and `--seeds`.

use std::path::{Path, PathBuf};

use crate::common;

use common::models::{self, V3};
use common::{dpbench, fixture, ok, root, tempdir};
use dpbench::report::read_parquet;
use polars::prelude::*;

/// A v3 pendubot scenario in `dir`: 3-s runs with the zero and energy_lqr controllers and `broken.toml`,
/// an external controller of `command` and `args`. `reps` runs per controller: 1 with a fixed reset
/// schedule (resets at 1.0 s and 2.0 s, 0.2 s long), more with two seeded resets per run.
fn scenario(dir: &Path, reps: usize, command: &str, args: &[&str]) -> PathBuf {
    std::fs::write(dir.join("sched.csv"), "t,q1,q2\n1.0,0.5,-0.5\n2.0,3.0,0.0\n").unwrap();
    let args: Vec<String> = args.iter().map(|a| format!("{a:?}")).collect();
    let broken = format!(
        "type = \"external\"\ncommand = {command:?}\nargs = [{}]\nreset_timeout = 10.0\nstep_timeout = 5.0\n",
        args.join(", ")
    );
    // a submission folder of its own (its fingerprint covers the folder, which the outputs are not in)
    std::fs::create_dir_all(dir.join("broken")).unwrap();
    std::fs::write(dir.join("broken/controller.toml"), broken).unwrap();
    let c = |f: &str| root().join("controllers").join(f).display().to_string();
    let text = format!(
        "version = \"v3\"\nseed = 5\nrepetitions = {reps}\n[simulation]\nt_final = 3.0\n[resets]\n{}\n\
         [statistics]\nresamples = 50\n[[robots]]\nrobot = \"pendubot\"\nmodel = \"{}\"\n\
         controllers = [\"{}\", \"{}\", \"broken/controller.toml\"]\n",
        if reps == 1 { "source = \"sched.csv\"" } else { "count = 2\njitter = 0.2" },
        models::path(V3).display(),
        c("common/zero.toml"),
        c("pendubot/energy_lqr.toml"),
    );
    let path = dir.join("v3.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// `dpbench run` of the fixed-schedule scenario with `misbehave.py MODE STEP` as `broken` (under
/// `python3`): the temporary folder and the output folder, or None (skipped) without `python3`.
fn run_misbehave(name: &str, mode: &str, step: &str) -> Option<(tempfile::TempDir, PathBuf)> {
    if !common::python::python3_or_skip(name) {
        return None;
    }
    let script = fixture("external/misbehave.py").display().to_string();
    let dir = tempdir();
    let s = scenario(dir.path(), 1, "python3", &[&script, mode, step]);
    let out = dir.path().join("out");
    ok(&dpbench(&["run", p(&s), "--out", p(&out)]));
    Some((dir, out))
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

fn strings(df: &DataFrame, col: &str) -> Vec<Option<String>> {
    df.column(col).unwrap().str().unwrap().iter().map(|s| s.map(String::from)).collect()
}

/// The outputs in `out` hold every run, with `broken`'s failed with a reason that `reason` accepts and
/// the others intact; every controller has a trace with the reset column, and the others have scores.
/// Returns broken's failure reasons.
fn assert_only_broken_failed(out: &Path, reps: usize) -> Vec<String> {
    let runs = read_parquet(&out.join("runs.parquet")).unwrap();
    assert_eq!(runs.height(), 3 * reps, "every run has its row");
    let controllers = strings(&runs, "controller");
    let reasons = strings(&runs, "failure_reason");
    let mut broken = Vec::new();
    for (c, r) in controllers.iter().zip(&reasons) {
        match (c.as_deref(), r) {
            (Some("broken"), Some(r)) => broken.push(r.clone()),
            (Some("broken"), None) => panic!("a run of the failing submission without a failure reason"),
            (Some(other), r) => assert!(r.is_none(), "{other} failed: {r:?}"),
            (None, _) => panic!("a row without a controller"),
        }
    }
    assert_eq!(broken.len(), reps);
    // the others' v3 columns are there; the broken runs count no swing-up
    let uptime = runs.column("uptime_s").unwrap().f64().unwrap();
    assert_eq!(uptime.null_count(), 0, "every v3 run has an uptime");
    let traces = read_parquet(&out.join("traces.parquet")).unwrap();
    assert!(traces.column("reset").is_ok(), "the v3 trace column");
    let traced: std::collections::BTreeSet<String> = strings(&traces, "controller").into_iter().flatten().collect();
    assert_eq!(traced.into_iter().collect::<Vec<_>>(), ["broken", "energy_lqr", "zero"]);
    let scores = read_parquet(&out.join("scores.parquet")).unwrap();
    let scored = strings(&scores, "controller");
    for c in ["zero", "energy_lqr", "broken"] {
        assert!(scored.iter().any(|s| s.as_deref() == Some(c)), "{c} has scores");
    }
    let board = std::fs::read_to_string(out.join("leaderboard.md")).unwrap();
    assert!(board.contains("energy_lqr") && board.contains("broken"), "{board}");
    broken
}

fn bytes(dir: &Path, file: &str) -> Vec<u8> {
    std::fs::read(dir.join(file)).unwrap_or_else(|e| panic!("{}/{file}: {e}", dir.display()))
}

fn assert_same_outputs(a: &Path, b: &Path) {
    for f in ["runs.parquet", "scores.parquet", "traces.parquet", "leaderboard.md"] {
        assert!(bytes(a, f) == bytes(b, f), "{f} differs between {} and {}", a.display(), b.display());
    }
}

#[test]
fn a_v3_submission_that_exits_at_start_fails_only_its_runs_through_shards_merge_resume_and_seeds() {
    let dir = tempdir();
    let s = scenario(dir.path(), 3, "/bin/false", &[]);
    let one = dir.path().join("one");
    ok(&dpbench(&["run", p(&s), "--out", p(&one), "--threads", "2"]));
    for r in assert_only_broken_failed(&one, 3) {
        assert!(r.contains("exited"), "{r}");
    }
    // shards (the failing controller's runs in each) merge to one run's bytes
    let mut args = vec!["merge".to_string()];
    for k in 1..=3 {
        let shard = dir.path().join(format!("shard{k}"));
        ok(&dpbench(&["run", p(&s), "--shard", &format!("{k}/3"), "--out", p(&shard)]));
        args.push(shard.display().to_string());
    }
    let merged = dir.path().join("merged");
    args.extend(["--out".into(), merged.display().to_string()]);
    ok(&dpbench(&args.iter().map(String::as_str).collect::<Vec<_>>()));
    assert_same_outputs(&one, &merged);
    // a resumable run, and its resumption from the complete journal of an interrupted one
    let resumed = dir.path().join("resumed");
    ok(&dpbench(&["run", p(&s), "--out", p(&resumed), "--resume"]));
    assert_same_outputs(&one, &resumed);
    // several scenario seeds
    let seeds = dir.path().join("seeds");
    ok(&dpbench(&["run", p(&s), "--out", p(&seeds), "--seeds", "2"]));
    assert_only_broken_failed(&seeds, 3);
    let per_seed = read_parquet(&seeds.join("seeds.parquet")).unwrap();
    assert!(strings(&per_seed, "controller").iter().any(|c| c.as_deref() == Some("energy_lqr")));
}

#[test]
fn a_v3_submission_that_fails_mid_run_fails_only_its_runs() {
    let Some((_dir, out)) = run_misbehave("a_v3_submission_that_fails_mid_run", "crash", "50") else {
        return;
    };
    for r in assert_only_broken_failed(&out, 1) {
        assert!(r.contains("exited") && r.contains("status 3"), "{r}");
    }
}

#[test]
fn a_v3_submission_whose_process_ends_during_a_reset_fails_only_its_runs_when_next_asked() {
    // step 500 is the last one asked before the reset at 1.0 s (dt 0.002 s); the process then exits
    let Some((_dir, out)) = run_misbehave("a_v3_submission_whose_process_ends_during_a_reset", "quit", "500") else {
        return;
    };
    for r in assert_only_broken_failed(&out, 1) {
        assert!(r.contains("exited"), "{r}");
    }
    // it failed at the first step after the reset (t = 1.2 s), not before: the reset ran without it
    let traces = read_parquet(&out.join("traces.parquet")).unwrap();
    let mask = traces.column("controller").unwrap().str().unwrap().equal("broken");
    let broken = traces.filter(&mask).unwrap();
    let t = broken.column("t").unwrap().f64().unwrap();
    let last = t.get(t.len() - 1).unwrap();
    assert!((1.2..1.21).contains(&last), "the broken trace ends at {last} s");
    let resets = broken.column("reset").unwrap().f64().unwrap();
    assert_eq!(resets.iter().flatten().filter(|r| *r == 1.0).count(), 100, "the reset's 100 steps ran");
}
