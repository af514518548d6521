//! Sharded sweeps, `dpbench merge` and resumable runs, end to end: shards of the shipped smoke scenario
//! (built-ins, a protocol-1 and a protocol-2 Python submission) merge to one run's bytes; on a small
//! scenario (tests/fixtures/scenarios/shard_small.toml) a stopped or SIGKILLed run resumes to the same
//! bytes, bad input is one error with exit 2, and the deploy/ templates run the very commands tested
//! here (deploy/sweep.sh).

use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};

use crate::common;

use common::{dpbench, dpbench_command, ok, root, tempdir};

const SCENARIO: &str = "tests/fixtures/scenarios/shard_small.toml";
/// The shipped smoke scenario: its Python submissions are served under protocol 1 (python_lqr) and in
/// lockstep batches under protocol 2 (python_sac_lqr).
const SMOKE: &str = "scenarios/smoke.toml";
/// Runs in the plan of SCENARIO.
const TOTAL: usize = 64;

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

fn bytes(dir: &Path, file: &str) -> Vec<u8> {
    std::fs::read(dir.join(file)).unwrap_or_else(|e| panic!("{}/{file}: {e}", dir.display()))
}

/// The deterministic outputs of a run: everything but timings.parquet (wall times).
fn assert_same_outputs(a: &Path, b: &Path) {
    for f in ["runs.parquet", "scores.parquet", "traces.parquet", "leaderboard.md"] {
        assert!(bytes(a, f) == bytes(b, f), "{f} differs between {} and {}", a.display(), b.display());
    }
}

fn spawn(args: &[&str]) -> Child {
    dpbench_command().args(args).current_dir(root()).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap()
}

fn stderr_of(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

#[test]
fn merged_shards_of_the_smoke_scenario_equal_one_run_byte_for_byte_on_1_and_2_threads() {
    if !common::python::python3_or_skip("merged_shards_of_the_smoke_scenario") {
        return;
    }
    let dir = tempdir();
    let one = dir.path().join("one");
    ok(&dpbench(&["run", SMOKE, "--out", p(&one), "--threads", "1"]));
    let two = dir.path().join("two");
    ok(&dpbench(&["run", SMOKE, "--out", p(&two), "--threads", "2"]));
    assert_same_outputs(&one, &two);
    for n in [1usize, 2, 3, 7] {
        // every shard of the split as its own process, all at once
        let children: Vec<(PathBuf, Child)> = (1..=n)
            .map(|k| {
                let out = dir.path().join(format!("n{n}/shard-{k}-of-{n}"));
                let threads = if n == 3 { "2" } else { "1" };
                let child =
                    spawn(&["run", SMOKE, "--shard", &format!("{k}/{n}"), "--out", p(&out), "--threads", threads]);
                (out, child)
            })
            .collect();
        let mut shards = Vec::new();
        for (out, child) in children {
            ok(&child.wait_with_output().unwrap());
            assert!(out.join("shard.toml").is_file() && !out.join("scores.parquet").exists());
            assert!(!out.join("run.journal").exists(), "journal removed");
            shards.push(out);
        }
        shards.reverse(); // any order
        let merged = dir.path().join(format!("n{n}/merged"));
        let mut args = vec!["merge".to_string()];
        args.extend(shards.iter().map(|s| s.display().to_string()));
        args.extend(["--out".into(), merged.display().to_string()]);
        ok(&dpbench(&args.iter().map(String::as_str).collect::<Vec<_>>()));
        assert_same_outputs(&one, &merged);
    }
}

#[test]
fn a_stopped_run_resumes_running_exactly_the_rest_with_the_same_bytes() {
    let dir = tempdir();
    let reference = dir.path().join("ref");
    ok(&dpbench(&["run", SCENARIO, "--out", p(&reference), "--threads", "2"]));
    for k in [1usize, 17, TOTAL - 1] {
        let out = dir.path().join(format!("k{k}"));
        let o = dpbench_command()
            .args(["run", SCENARIO, "--out", p(&out), "--threads", "2"])
            .env("DPBENCH_TEST_STOP_AFTER", k.to_string())
            .current_dir(root())
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(86), "stopped by the hook: {}", stderr_of(&o));
        assert!(out.join("run.journal").is_file() && !out.join("runs.parquet").exists());
        let o = dpbench(&["run", SCENARIO, "--out", p(&out), "--threads", "2", "--resume"]);
        let err = stderr_of(&o);
        assert!(o.status.success(), "{err}");
        assert!(
            err.contains(&format!("resume: {k} runs recorded in the journal, running {}", TOTAL - k)),
            "k = {k}: {err}"
        );
        assert_same_outputs(&reference, &out);
        assert!(!out.join("run.journal").exists(), "journal removed after the outputs");
    }
    // a sharded run resumes too
    let out = dir.path().join("shard");
    let o = dpbench_command()
        .args(["run", SCENARIO, "--shard", "2/3", "--out", p(&out), "--threads", "1"])
        .env("DPBENCH_TEST_STOP_AFTER", "5")
        .current_dir(root())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(86));
    let o = dpbench(&["run", SCENARIO, "--shard", "2/3", "--out", p(&out), "--resume"]);
    assert!(stderr_of(&o).contains("resume: 5 runs recorded in the journal, running 16"), "{}", stderr_of(&o));
    let again = dpbench(&["run", SCENARIO, "--shard", "2/3", "--out", p(&out), "--resume"]);
    assert!(stderr_of(&again).contains("already complete"), "{}", stderr_of(&again));
    // a leftover journal without --resume is discarded with a warning
    let out = dir.path().join("leftover");
    let o = dpbench_command()
        .args(["run", SCENARIO, "--out", p(&out)])
        .env("DPBENCH_TEST_STOP_AFTER", "3")
        .current_dir(root())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(86));
    let o = dpbench(&["run", SCENARIO, "--out", p(&out)]);
    assert!(o.status.success() && stderr_of(&o).contains("warning: discarded the journal"), "{}", stderr_of(&o));
    assert_same_outputs(&reference, &out);
}

/// SCENARIO with absolute paths and a longer `t_final`, written into `dir` (so a run lasts long
/// enough to be killed part way).
fn long_scenario(dir: &Path, seed: u64) -> PathBuf {
    let text = std::fs::read_to_string(root().join(SCENARIO)).unwrap();
    let text = text
        .replace("../../../", &format!("{}/", root().display()))
        .replace("t_final = 2.0", "t_final = 8.0")
        .replace("seed = 7", &format!("seed = {seed}"));
    let path = dir.join("long.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn journal_records(path: &Path) -> usize {
    dpbench::io::read_journal(path).map(|c| c.records.len()).unwrap_or(0)
}

#[test]
fn a_sigkilled_run_resumes_to_the_same_bytes_and_a_changed_fingerprint_is_refused() {
    let dir = tempdir();
    let scenario = long_scenario(dir.path(), 7);
    let reference = dir.path().join("ref");
    ok(&dpbench(&["run", p(&scenario), "--out", p(&reference), "--threads", "2"]));
    let out = dir.path().join("killed");
    let mut child = spawn(&["run", p(&scenario), "--out", p(&out), "--threads", "1"]);
    let journal = out.join("run.journal");
    let t0 = std::time::Instant::now();
    while journal_records(&journal) < 4 && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let recorded = journal_records(&journal);
    assert!((4..TOTAL).contains(&recorded), "killed part way: {recorded} records");
    let o = dpbench(&["run", p(&scenario), "--out", p(&out), "--threads", "2", "--resume"]);
    let err = stderr_of(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("runs recorded in the journal, running"), "{err}");
    assert_same_outputs(&reference, &out);

    // interrupted, then the scenario changes: resuming is refused, saying what changed
    let out = dir.path().join("changed");
    let o = dpbench_command()
        .args(["run", p(&scenario), "--out", p(&out)])
        .env("DPBENCH_TEST_STOP_AFTER", "2")
        .current_dir(root())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(86));
    long_scenario(dir.path(), 8);
    let o = dpbench(&["run", p(&scenario), "--out", p(&out), "--resume"]);
    let err = stderr_of(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("cannot resume") && err.contains("scenario long.toml changed") && err.contains("plan changed"),
        "{err}"
    );
    // another scenario in the same folder
    let o = dpbench(&["run", SCENARIO, "--out", p(&out), "--resume"]);
    let err = stderr_of(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("the journal is of scenario long, not shard_small"), "{err}");
}

fn merge_error(shards: &[&Path], out: &Path) -> String {
    let mut args = vec!["merge".to_string()];
    args.extend(shards.iter().map(|s| s.display().to_string()));
    args.extend(["--out".into(), out.display().to_string()]);
    let o = dpbench(&args.iter().map(String::as_str).collect::<Vec<_>>());
    let err = stderr_of(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one error line: {err}");
    assert!(!out.exists(), "nothing written to --out: {err}");
    err
}

#[test]
fn bad_shards_and_bad_merges_are_one_error_naming_the_shard() {
    let dir = tempdir();
    for bad in ["0/3", "4/3", "1/0", "x"] {
        let o = dpbench(&["run", SCENARIO, "--shard", bad, "--out", p(&dir.path().join("bad"))]);
        assert_eq!(o.status.code(), Some(2), "{bad}");
        assert!(stderr_of(&o).contains("--shard"), "{}", stderr_of(&o));
    }
    assert!(!dir.path().join("bad").exists());
    let shard = |k: usize, n: usize, extra: &[&str]| {
        let out = dir.path().join(format!("s{k}of{n}{}", extra.join("")));
        let mut args = vec!["run", SCENARIO, "--shard"];
        let kn = format!("{k}/{n}");
        args.push(&kn);
        args.extend(["--out", p(&out)]);
        args.extend(extra);
        ok(&dpbench(&args));
        out
    };
    let (a, b) = (shard(1, 2, &[]), shard(2, 2, &[]));
    let out = dir.path().join("merged");
    assert!(merge_error(&[&a], &out).contains("shard 2/2 of tests/fixtures/scenarios/shard_small.toml missing"));
    assert!(merge_error(&[&a, &b, &a], &out).contains("given twice"));
    let c = shard(3, 3, &[]);
    assert!(merge_error(&[&a, &b, &c], &out).contains(&format!("shard {}: is shard 3/3", c.display())));
    let filtered = shard(2, 2, &["--only", "robot=acrobot"]);
    let err = merge_error(&[&a, &filtered], &out);
    assert!(err.contains(&filtered.display().to_string()) && err.contains("runs"), "{err}");
    // a shard of another scenario (same plan length, other seed)
    let other_dir = tempdir();
    let other = long_scenario(other_dir.path(), 9);
    let foreign = dir.path().join("foreign");
    ok(&dpbench(&["run", p(&other), "--shard", "2/2", "--out", p(&foreign)]));
    let err = merge_error(&[&a, &foreign], &out);
    assert!(err.contains(&foreign.display().to_string()), "{err}");
    // a missing and a truncated file
    std::fs::remove_file(b.join("traces.parquet")).unwrap();
    assert!(merge_error(&[&a, &b], &out).contains(&format!("shard {}: missing traces.parquet", b.display())));
    let runs = bytes(&a, "runs.parquet");
    std::fs::write(a.join("runs.parquet"), &runs[..runs.len() / 2]).unwrap();
    let b = shard(2, 2, &[]);
    let err = merge_error(&[&a, &b], &out);
    assert!(err.contains(&a.display().to_string()) && err.contains("runs.parquet"), "{err}");
}

#[test]
fn the_deploy_templates_run_the_tested_script() {
    let script = root().join("deploy/sweep.sh");
    let text = std::fs::read_to_string(&script).unwrap();
    assert!(
        text.contains(r#""$DPBENCH" run "$scenario" --shard "$k/$n""#) && text.contains(r#""$DPBENCH" merge $shards"#)
    );
    let read = |f: &str| std::fs::read_to_string(root().join("deploy").join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
    let slurm = read("slurm/sweep.sbatch") + &read("slurm/merge.sbatch") + &read("slurm/submit.sh");
    for needle in [
        "#SBATCH --array",
        "#SBATCH --requeue",
        "--dependency=\"afterok:",
        "deploy/sweep.sh shard",
        "deploy/sweep.sh merge",
    ] {
        assert!(slurm.contains(needle), "slurm: {needle}");
    }
    let k8s = read("kubernetes/shards-job.yaml");
    for needle in ["completionMode: Indexed", "$((JOB_COMPLETION_INDEX + 1))", "deploy/sweep.sh shard"] {
        assert!(k8s.contains(needle), "kubernetes: {needle}");
    }
    assert!(read("kubernetes/merge-job.yaml").contains("deploy/sweep.sh merge"));
    let docker = read("kubernetes/Dockerfile");
    assert!(
        docker.contains("AS build") && docker.contains("python3-numpy") && docker.contains("cargo build --release")
    );
    let gha = read("github-actions/sweep.yml");
    for needle in
        ["matrix:", "deploy/sweep.sh shard", "upload-artifact", "deploy/sweep.sh merge", "dpbench check --baseline"]
    {
        assert!(gha.contains(needle), "github actions: {needle}");
    }
    for f in ["slurm/README.md", "kubernetes/README.md", "github-actions/README.md"] {
        assert!(read(f).contains("Resume"), "{f} says how resume works");
    }
    // the script, run as the templates run it, gives the merged sweep
    let dir = tempdir();
    let shards = dir.path().join("shards");
    let sh = |args: &[&str]| {
        let o = std::process::Command::new("sh")
            .arg(&script)
            .args(args)
            .env("DPBENCH", env!("CARGO_BIN_EXE_dpbench"))
            .env("THREADS", "1")
            .current_dir(root())
            .output()
            .unwrap();
        assert!(o.status.success(), "{args:?}: {}", stderr_of(&o));
    };
    let children: Vec<_> = (1..=2)
        .map(|k| {
            std::process::Command::new("sh")
                .arg(&script)
                .args(["shard", SCENARIO, &k.to_string(), "2", p(&shards)])
                .env("DPBENCH", env!("CARGO_BIN_EXE_dpbench"))
                .env("THREADS", "1")
                .current_dir(root())
                .output()
                .unwrap()
        })
        .collect();
    for o in children {
        assert!(o.status.success(), "{}", stderr_of(&o));
    }
    sh(&["shard", SCENARIO, "1", "2", p(&shards)]); // a requeued, finished task exits at once
    let merged = dir.path().join("merged");
    sh(&["merge", SCENARIO, "2", p(&shards), p(&merged)]);
    let one = dir.path().join("one");
    ok(&dpbench(&["run", SCENARIO, "--out", p(&one)]));
    assert_same_outputs(&one, &merged);
}

#[test]
fn a_v3_scenario_shards_and_resumes_with_its_uptime_columns_and_traces() {
    // v3 keeps the trace of each controller's first reset schedule (there is no nominal run)
    const V3: &str = "tests/fixtures/scenarios/shard_v3.toml";
    let dir = tempdir();
    let one = dir.path().join("one");
    ok(&dpbench(&["run", V3, "--out", p(&one)]));
    let traces = dpbench::report::read_parquet(&one.join("traces.parquet")).unwrap();
    assert!(traces.column("reset").is_ok(), "the trace of a v3 run has its reset column");
    let shards: Vec<PathBuf> = (1..=2).map(|k| dir.path().join(format!("shard-{k}-of-2"))).collect();
    for (k, out) in shards.iter().enumerate() {
        ok(&dpbench(&["run", V3, "--shard", &format!("{}/2", k + 1), "--out", p(out)]));
    }
    let merged = dir.path().join("merged");
    ok(&dpbench(&["merge", p(&shards[0]), p(&shards[1]), "--out", p(&merged)]));
    assert_same_outputs(&one, &merged);
    // stopped after 2 of its 6 runs (the traced ones among them or not), resumed to the same bytes
    let out = dir.path().join("stopped");
    let o = dpbench_command()
        .args(["run", V3, "--out", p(&out), "--threads", "1"])
        .env("DPBENCH_TEST_STOP_AFTER", "2")
        .current_dir(root())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(86), "{}", stderr_of(&o));
    let o = dpbench(&["run", V3, "--out", p(&out), "--resume"]);
    assert!(stderr_of(&o).contains("resume: 2 runs recorded in the journal, running 4"), "{}", stderr_of(&o));
    assert_same_outputs(&one, &out);
}
