//! The external-controller protocol against a deliberately misbehaving Python controller
//! (`tests/fixtures/external/misbehave.py`): every failure fails the run with its reason, the
//! process is replaced, and dpbench neither hangs nor dies. Without `python3` each test skips visibly,
//! or fails under CI (`common::python`).

use std::path::Path;
use std::time::{Duration, Instant};

use crate::common;

use common::models::{self, PENDUBOT_V1};
use common::python::python3_or_skip;
use common::{fixture, root, tempdir};
use dpbench::control::{load_controller, DesignContext, LoadedController};
use dpbench::model::{ModelParams, Robot};
use dpbench::sim::{simulate, SimConfig, SimOutcome, System};
use dpbench::{State, Torque};

fn model() -> ModelParams {
    models::load(PENDUBOT_V1)
}

/// 0.1 s of simulation: 50 steps.
fn sim() -> SimConfig {
    SimConfig { t_final: 0.1, ..SimConfig::leaderboard() }
}

/// `misbehave.py MODE` as a controller named `probe` in `dir` (which also receives its log);
/// `extra`: further lines of the controller file.
fn probe(dir: &Path, mode: &str, extra: &str) -> LoadedController {
    probe_with_args(dir, "python3", &[mode], extra)
}

fn probe_with_args(dir: &Path, command: &str, args: &[&str], extra: &str) -> LoadedController {
    let script = fixture("external/misbehave.py").display().to_string();
    let file = dir.join("probe.toml");
    let args: Vec<String> =
        std::iter::once(script.as_str()).chain(args.iter().copied()).map(|a| format!("{a:?}")).collect();
    let text = format!("type = \"external\"\ncommand = {command:?}\nargs = [{}]\n{extra}\n", args.join(", "));
    std::fs::write(&file, text).unwrap();
    let ctx = DesignContext { model: model(), robot: Robot::Pendubot, sim: sim(), log_dir: Some(dir.to_path_buf()) };
    load_controller(&file, &ctx).unwrap()
}

fn run(c: &LoadedController, seed: u64) -> SimOutcome {
    let mut instance = c.spec.build(seed);
    simulate(&System::for_robot(model(), Robot::Pendubot), &sim(), instance.as_mut(), seed, &mut ())
}

/// The first torque a fresh instance answers: [resets this process served, seed % 1000].
fn first_torque(c: &LoadedController, seed: u64) -> Torque {
    c.spec.build(seed).control(0.0, &State::zeros())
}

fn log(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("probe.pendubot.stderr.log")).unwrap()
}

#[test]
fn a_good_controller_serves_run_after_run_from_one_process() {
    if !python3_or_skip("a_good_controller_serves_run_after_run_from_one_process") {
        return;
    }
    let dir = tempdir();
    let c = probe(dir.path(), "good", "");
    assert_eq!(c.kind, "external");
    assert_eq!(first_torque(&c, 1234), Torque::new(1.0, 234.0), "the reset carries the seed");
    assert_eq!(first_torque(&c, 5), Torque::new(2.0, 5.0), "the same process serves the next run");
    let out = run(&c, 7);
    assert_eq!((out.steps, out.divergence), (50, None));
    drop(c);
    let log = log(dir.path());
    assert_eq!(log.matches("misbehave.py good started").count(), 1, "one process: {log}");
    assert!(log.contains("--- dpbench: started pid") && log.contains("exited (exit status 0)"), "{log}");
}

#[test]
fn every_failure_fails_the_run_with_its_reason_and_the_next_run_gets_a_fresh_process() {
    if !python3_or_skip("every_failure_fails_the_run_with_its_reason_and_the_next_run_gets_a_fresh_process") {
        return;
    }
    let cases = [
        ("crash", "", "the process exited (exit status 3) before answering step"),
        ("garbage", "", "unparseable reply to step: `hello`"),
        ("stray", "", "unparseable reply to step: `debug: about to answer`"),
        ("hang", "step_timeout = 0.3", "no reply to step within 0.3 s"),
        ("nan", "", "non-finite torque in the reply `{\"u\": [NaN, 0.0]}`"),
        ("error", "", "controller reported: gave up"),
        ("flood", "", "reply to step longer than 65536 bytes"),
    ];
    for (mode, extra, reason) in cases {
        let dir = tempdir();
        let c = probe(dir.path(), mode, extra);
        let start = Instant::now();
        let d = run(&c, 1).divergence.unwrap_or_else(|| panic!("{mode}: the run did not fail"));
        assert!(start.elapsed() < Duration::from_secs(10), "{mode}: took {:?}", start.elapsed());
        assert!(d.controller_failed, "{mode}");
        // step 3 is answered at t = 2 dt
        assert_eq!(d.describe(), format!("controller failed at t = 0.0040 s: {reason}"), "{mode}");
        assert_eq!(first_torque(&c, 2), Torque::new(1.0, 2.0), "{mode}: a fresh process serves the next run");
        drop(c);
        let log = log(dir.path());
        assert_eq!(log.matches(&format!("misbehave.py {mode} started")).count(), 2, "{mode}: {log}");
        assert!(log.contains(&format!("killed after: {reason}")) || mode == "crash", "{mode}: {log}");
    }
}

#[test]
fn a_crash_is_logged_with_the_controllers_own_words() {
    if !python3_or_skip("a_crash_is_logged_with_the_controllers_own_words") {
        return;
    }
    let dir = tempdir();
    let c = probe(dir.path(), "crash", "");
    assert!(run(&c, 1).divergence.is_some());
    let log = log(dir.path());
    assert!(log.contains("crashing on purpose") && log.contains("ended (exit status 3) during step"), "{log}");
}

#[test]
fn reset_failures_fail_the_run_at_its_start() {
    if !python3_or_skip("reset_failures_fail_the_run_at_its_start") {
        return;
    }
    let dir = tempdir();
    let d = run(&probe(dir.path(), "protocol2", ""), 1).divergence.unwrap();
    assert_eq!(d.describe(), "controller failed at t = 0.0000 s: speaks protocol 2, dpbench speaks 1");
    // a program that exists but cannot be executed (its interpreter is missing)
    let script = dir.path().join("broken.sh");
    std::fs::write(&script, "#!/nonexistent/interpreter\n").unwrap();
    std::fs::set_permissions(&script, std::os::unix::fs::PermissionsExt::from_mode(0o755)).unwrap();
    let file = dir.path().join("broken.toml");
    std::fs::write(&file, "type = \"external\"\ncommand = \"./broken.sh\"\n").unwrap();
    let ctx = DesignContext::new(model(), Robot::Pendubot);
    let c = load_controller(&file, &ctx).unwrap();
    let d = run(&c, 1).divergence.unwrap();
    assert!(d.describe().starts_with("controller failed at t = 0.0000 s: cannot start "), "{}", d.describe());
}

#[test]
fn the_run_timeout_bounds_the_whole_run() {
    if !python3_or_skip("the_run_timeout_bounds_the_whole_run") {
        return;
    }
    let dir = tempdir();
    let c = probe(dir.path(), "slow", "run_timeout = 0.2");
    let out = run(&c, 1);
    let d = out.divergence.unwrap();
    assert!(d.describe().ends_with(": run_timeout of 0.2 s exceeded"), "{}", d.describe());
    assert!(out.steps < 10, "stopped after about 4 slow steps, not {}", out.steps);
}

#[test]
fn a_process_that_ignores_end_of_input_is_killed() {
    if !python3_or_skip("a_process_that_ignores_end_of_input_is_killed") {
        return;
    }
    let dir = tempdir();
    let c = probe(dir.path(), "linger", "");
    assert!(run(&c, 1).divergence.is_none());
    let start = Instant::now();
    drop(c);
    assert!(start.elapsed() < Duration::from_secs(5), "shutdown took {:?}", start.elapsed());
    assert!(log(dir.path()).contains("killed: it did not exit within 1 s of end of input"), "{}", log(dir.path()));
}

#[test]
fn the_environment_is_only_what_the_file_names_and_arguments_reach_no_shell() {
    if !python3_or_skip("the_environment_is_only_what_the_file_names_and_arguments_reach_no_shell") {
        return;
    }
    let dir = tempdir();
    let work = dir.path().join("work");
    std::fs::create_dir(&work).unwrap();
    // the interpreter itself: a launcher such as pyenv's shim adds variables of its own
    let python = std::process::Command::new("python3").args(["-c", "import sys; print(sys.executable)"]).output();
    let python = String::from_utf8(python.unwrap().stdout).unwrap().trim().to_string();
    let c = probe_with_args(
        dir.path(),
        &python,
        &["env", "$(touch pwned); touch pwned"],
        "env = { DPB_TEST = \"7\" }\nworkdir = \"work\"",
    );
    assert_eq!(first_torque(&c, 0), Torque::new(1.0, 7.0), "exactly one variable, DPB_TEST");
    drop(c);
    assert!(!work.join("pwned").exists() && !dir.path().join("pwned").exists(), "an argument is never run by a shell");
    assert!(log(dir.path()).contains(&format!("cwd {}", work.display())), "{}", log(dir.path()));
    // inherit_env copies named variables from dpbench's environment
    let c = probe_with_args(dir.path(), &python, &["env"], "inherit_env = [\"PATH\", \"DPB_NOT_SET_ANYWHERE\"]");
    assert_eq!(first_torque(&c, 0), Torque::new(1.0, 0.0), "PATH only");
}

#[test]
fn bad_files_are_errors_naming_file_and_key() {
    let dir = tempdir();
    let ctx = DesignContext::new(model(), Robot::Pendubot);
    for (body, key) in [
        ("command = \"./no_such_program\"", "command"),
        ("command = \"no-such-program-on-path-dpbench\"", "command"),
        ("command = \"sh\"\nworkdir = \"missing\"", "workdir"),
        ("command = \"sh\"\nstep_timeout = 0", "step_timeout"),
        ("command = \"sh\"\nrun_timeout = -1", "run_timeout"),
        ("command = \"sh\"\nenv = { A = 1 }", "env.A"),
        ("command = \"sh\"\nshell = \"sh -c\"", "shell"),
        ("command = \"sh\"\npin_cpu = \"yes\"", "pin_cpu"),
        ("args = []", "command"),
    ] {
        let file = dir.path().join("bad.toml");
        std::fs::write(&file, format!("type = \"external\"\n{body}\n")).unwrap();
        let err = load_controller(&file, &ctx).unwrap_err().to_string();
        assert!(err.contains("bad.toml") && err.contains(key), "{body}: {err}");
    }
}

/// `dpbench run` with a crashing submission: the sweep completes, every run of it is a recorded
/// failure with its reason, and the submission's stderr is in `<out>/logs/`.
#[test]
fn a_sweep_records_a_crashing_submission_and_logs_its_stderr() {
    if !python3_or_skip("a_sweep_records_a_crashing_submission_and_logs_its_stderr") {
        return;
    }
    let dir = tempdir();
    let sub = dir.path().join("submissions/crashy");
    std::fs::create_dir_all(&sub).unwrap();
    let script = fixture("external/misbehave.py");
    std::fs::write(
        sub.join("controller.toml"),
        format!(
            "type = \"external\"\nusername = \"tester\"\ncommand = \"python3\"\nargs = [{:?}, \"crash\"]\n",
            script.display().to_string()
        ),
    )
    .unwrap();
    let model = models::path(PENDUBOT_V1);
    let zero = root().join("controllers/common/zero.toml");
    let scenario = dir.path().join("s.toml");
    std::fs::write(
        &scenario,
        format!(
            "version = \"v1\"\nseed = 1\n[simulation]\nt_final = 0.5\n[criteria.delay]\nvalues = [0.0, 0.01]\n\
             [[robots]]\nrobot = \"pendubot\"\nmodel = \"{}\"\ncontrollers = [\"{}\", \"submissions/*/controller.toml\"]\n",
            model.display(),
            zero.display()
        ),
    )
    .unwrap();
    let out = dir.path().join("out");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_dpbench"))
        .args(["run", scenario.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("6 runs") && err.contains("(3 failed)"), "{err}");
    let summary = "crashy on the pendubot: 3 × controller failed: the process exited (exit status 3) before answering step (stderr: ";
    assert!(err.contains(summary), "the failures are summed up with the log's path: {err}");
    let runs = dpbench::report::read_parquet(&out.join("runs.parquet")).unwrap();
    let controller = runs.column("controller").unwrap().str().unwrap().clone();
    let reasons = runs.column("failure_reason").unwrap().str().unwrap().clone();
    for i in 0..runs.height() {
        let expect = (controller.get(i) == Some("crashy"))
            .then_some("controller failed at t = 0.0040 s: the process exited (exit status 3) before answering step");
        assert_eq!(reasons.get(i), expect, "row {i}");
    }
    let log = std::fs::read_to_string(out.join("logs/crashy.pendubot.stderr.log")).unwrap();
    assert_eq!(log.matches("crashing on purpose").count(), 3, "{log}");
    let md = std::fs::read_to_string(out.join("leaderboard.md")).unwrap();
    assert!(md.contains("| crashy |") && md.contains("tester"), "the submission is ranked: {md}");
}

/// In a sweep's worker thread the process is pinned to the worker's CPU (`pin_cpu`, default on).
#[test]
fn a_sweep_worker_and_its_process_share_one_cpu() {
    if !python3_or_skip("a_sweep_worker_and_its_process_share_one_cpu") {
        return;
    }
    let cpus = std::thread::available_parallelism().unwrap().get() as f64;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    for (extra, expect) in [("", 1.0), ("pin_cpu = false", cpus)] {
        let dir = tempdir();
        let c = probe(dir.path(), "affinity", extra);
        assert_eq!(pool.install(|| first_torque(&c, 0)), Torque::new(expect, 0.0), "{extra:?}");
    }
    let dir = tempdir();
    assert_eq!(first_torque(&probe(dir.path(), "affinity", ""), 0)[0], cpus, "outside a sweep nothing is pinned");
}

/// The CPUs this process may run on, in order.
fn allowed_cpus() -> Vec<usize> {
    // SAFETY: sched_getaffinity(2) fills the zeroed set it is given; CPU_ISSET only reads it.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        assert_eq!(libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set), 0);
        (0..libc::CPU_SETSIZE as usize).filter(|&c| libc::CPU_ISSET(c, &set)).collect()
    }
}

/// `set_first_cpu(f)` (what `dpbench run --shard K/N --threads T` sets to `(K − 1)·T`): worker 0 pins to
/// the `f`-th allowed CPU, modulo their number, so shards on one host do not all take the first CPUs.
#[test]
fn a_shard_offset_moves_the_pinned_cpu() {
    if !python3_or_skip("a_shard_offset_moves_the_pinned_cpu") {
        return;
    }
    let allowed = allowed_cpus();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let dir = tempdir();
    let c = probe(dir.path(), "cpu", "");
    for first in [1, 0, 5] {
        dpbench::control::external::set_first_cpu(first);
        let cpu = pool.install(|| first_torque(&c, 0))[0];
        assert_eq!(cpu, allowed[first % allowed.len()] as f64, "first = {first}, allowed {allowed:?}");
    }
    dpbench::control::external::set_first_cpu(0);
}

/// A submission that cannot get through its first reset is started three times, not once per run:
/// the remaining runs fail at once, with the same reason.
#[test]
fn a_submission_that_never_starts_is_given_up_after_three_tries() {
    if !python3_or_skip("a_submission_that_never_starts_is_given_up_after_three_tries") {
        return;
    }
    let dir = tempdir();
    let c = probe(dir.path(), "protocol2", "");
    for seed in 0..6 {
        let d = run(&c, seed).divergence.unwrap();
        assert_eq!(
            d.describe(),
            "controller failed at t = 0.0000 s: speaks protocol 2, dpbench speaks 1",
            "run {seed}"
        );
    }
    let log = log(dir.path());
    assert_eq!(log.matches("misbehave.py protocol2 started").count(), 3, "{log}");
    assert!(log.contains("3 fresh processes in a row failed before their first ready"), "{log}");
}
