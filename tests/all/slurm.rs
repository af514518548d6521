//! The Slurm template of deploy/slurm on a real cluster: the single-node cluster that `.ci/slurm-up`
//! starts (2 CPUs) runs `sweep.sbatch` as an array job over the shards of the smoke scenario and then
//! `merge.sbatch`, both with `sbatch --wait`; the merge is byte-identical to one run. Runs under
//! `CI=true` (a cluster that does not answer then fails the test); elsewhere it says that it skips, so a
//! developer's real cluster never gets jobs from `cargo test`.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common;

use common::{dpbench, ok, root, tempdir};

const SMOKE: &str = "scenarios/smoke.toml";
/// Shards of the array: one per CPU of the CI node.
const SHARDS: usize = 2;
/// The longest one `sbatch --wait` may take (the smoke scenario runs in well under a minute).
const DEADLINE: Duration = Duration::from_secs(600);

/// What the cluster says about itself, for failure messages.
fn cluster_state(dir: &Path) -> String {
    let mut s = String::new();
    for cmd in [["sinfo", "-N", "-l"], ["squeue", "-l", "-a"]] {
        if let Ok(o) = Command::new(cmd[0]).args(&cmd[1..]).output() {
            s += &format!(
                "$ {}\n{}{}",
                cmd.join(" "),
                String::from_utf8_lossy(&o.stdout),
                String::from_utf8_lossy(&o.stderr)
            );
        }
    }
    for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let name = entry.file_name().to_string_lossy().to_string();
        if name.starts_with("slurm-") {
            s += &format!("==> {name} <==\n{}", std::fs::read_to_string(entry.path()).unwrap_or_default());
        }
    }
    s
}

/// `sbatch --wait ARGS` from the repository with `env` added; fails the test (showing the cluster's state
/// and the jobs' output) when the job fails or takes longer than [`DEADLINE`].
fn sbatch_wait(args: &[&str], env: &[(&str, &str)], dir: &Path) {
    let mut child = Command::new("sbatch")
        .arg("--wait")
        .arg(format!("--chdir={}", root().display()))
        .args(args)
        .envs(env.iter().copied())
        .current_dir(root())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("sbatch: {e} (CI is set: .ci/slurm-up must have started a cluster)"));
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > DEADLINE {
            let _ = child.kill();
            panic!("sbatch {args:?} did not finish in {DEADLINE:?}\n{}", cluster_state(dir));
        }
        std::thread::sleep(Duration::from_millis(200));
    };
    let mut stderr = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut stderr).unwrap();
    assert!(status.success(), "sbatch {args:?}: {status}\n{stderr}\n{}", cluster_state(dir));
}

#[test]
fn the_slurm_array_job_over_the_smoke_shards_merges_to_one_run_s_bytes() {
    let test = "the_slurm_array_job_over_the_smoke_shards_merges_to_one_run_s_bytes";
    if !common::python::in_ci() {
        eprintln!("skipped: {test}: runs only under CI=true, on the cluster that .ci/slurm-up starts");
        return;
    }
    assert!(common::python::python3_or_skip(test));
    let dir = tempdir();
    let one = dir.path().join("one");
    ok(&dpbench(&["run", SMOKE, "--out", one.to_str().unwrap()]));

    let outroot = dir.path().join("sweep");
    let merged = dir.path().join("merged");
    let n = SHARDS.to_string();
    let env = [
        ("SCENARIO", SMOKE),
        ("OUTROOT", outroot.to_str().unwrap()),
        ("N", n.as_str()),
        ("OUT", merged.to_str().unwrap()),
        ("DPBENCH", env!("CARGO_BIN_EXE_dpbench")),
    ];
    let log = |name: &str| format!("--output={}/{name}", dir.path().display());
    // the template asks for 4 CPUs per task; the CI node has 2, so each task gets one (its THREADS)
    sbatch_wait(
        &[&format!("--array=1-{SHARDS}"), "--cpus-per-task=1", &log("slurm-%A_%a.out"), "deploy/slurm/sweep.sbatch"],
        &env,
        dir.path(),
    );
    for k in 1..=SHARDS {
        let shard = outroot.join(format!("shard-{k}-of-{SHARDS}"));
        assert!(
            shard.join("shard.toml").is_file(),
            "{}: no shard.toml\n{}",
            shard.display(),
            cluster_state(dir.path())
        );
    }
    sbatch_wait(&[&log("slurm-merge-%j.out"), "deploy/slurm/merge.sbatch"], &env, dir.path());
    for f in ["runs.parquet", "scores.parquet", "traces.parquet", "leaderboard.md"] {
        let a = std::fs::read(one.join(f)).unwrap();
        let b =
            std::fs::read(merged.join(f)).unwrap_or_else(|e| panic!("merged/{f}: {e}\n{}", cluster_state(dir.path())));
        assert!(a == b, "{f} of the Slurm merge differs from one run's");
    }
}
