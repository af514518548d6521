//! Mutation fuzzing of every input dpbench reads (`docs/robustness-of-inputs.md`): for each kind,
//! `DPBENCH_FUZZ_CASES` (default 200) seeded mutations of the shipped files, each run through the
//! `dpbench` binary in a temp dir under a memory limit and a timeout. Every case must end with exit 0
//! (1 for `check`) or exit 2 with one error line naming a file; a panic, crash, hang or any other
//! exit fails the test with the seed that reproduces it.

mod harness;
mod mutate;

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use crate::common::{self, root};
use harness::{cases, first_seed, mirror, mutate_file, run_case, Tally};

const PENDUBOT_MODEL: &str = "scenarios/models/design_A.0_model_2.0_leaderboard.toml";
const ACROBOT_MODEL: &str = "scenarios/models/design_C.0_model_3.0_leaderboard.toml";
const SHARD_SMALL: &str = "tests/fixtures/scenarios/shard_small.toml";

fn os(args: &[&str]) -> Vec<OsString> {
    args.iter().map(OsString::from).collect()
}

fn max_runs(n: usize) -> Vec<(&'static str, String)> {
    vec![("DPBENCH_TEST_MAX_RUNS", n.to_string())]
}

fn case_dir() -> tempfile::TempDir {
    tempfile::Builder::new().prefix("dpbench-fuzz-").tempdir().unwrap()
}

/// A valid one-robot scenario `fuzz.toml` in `dir` running `controllers` (paths relative to `dir`).
fn scenario_for(dir: &Path, robot: &str, model: &str, controllers: &[&str], t_final: f64, extra: &str) -> PathBuf {
    let list: Vec<String> = controllers.iter().map(|c| format!("{c:?}")).collect();
    let text = format!(
        "version = \"v1\"\nseed = 3\nrepetitions = 2\n[simulation]\nt_final = {t_final}\n{extra}\n[[robots]]\nrobot = \
         \"{robot}\"\nmodel = {model:?}\ncontrollers = [{}]\n",
        list.join(", ")
    );
    let p = dir.join("fuzz.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn robot_of(path: &str) -> &'static str {
    if path.contains("acrobot") {
        "acrobot"
    } else {
        "pendubot"
    }
}

fn model_of(robot: &str) -> &'static str {
    if robot == "acrobot" {
        ACROBOT_MODEL
    } else {
        PENDUBOT_MODEL
    }
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let dest = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &dest);
        } else {
            std::fs::copy(e.path(), dest).unwrap();
        }
    }
}

/// Outputs of valid runs the output-reading kinds start from, made once per test process: a report
/// folder (`report/`, with runs.parquet and scores.parquet), its baseline, the two shards of
/// shard_small and a journal of an interrupted run.
struct Prep {
    dir: PathBuf,
}

fn prep() -> &'static Prep {
    static PREP: OnceLock<Prep> = OnceLock::new();
    PREP.get_or_init(|| {
        let tmp = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
        // the preparations of earlier test processes that have ended
        for e in std::fs::read_dir(&tmp).into_iter().flatten().flatten() {
            let name = e.file_name().to_string_lossy().to_string();
            if let Some(pid) = name.strip_prefix("fuzz-prep-") {
                if !Path::new("/proc").join(pid).exists() {
                    let _ = std::fs::remove_dir_all(e.path());
                }
            }
        }
        let dir = tmp.join(format!("fuzz-prep-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let scenario = root().join(SHARD_SMALL).display().to_string();
        let d = |s: &str| dir.join(s).display().to_string();
        let run = |args: &[&str], env: &[(&str, &str)]| {
            let mut c = std::process::Command::new(harness::binary());
            c.args(args).current_dir(root());
            for (k, v) in env {
                c.env(k, v);
            }
            c.output().unwrap()
        };
        common::ok(&run(&["run", &scenario, "--out", &d("report")], &[]));
        common::ok(&run(&["check", "--update", "--baseline", &d("baseline.csv"), &d("report/scores.parquet")], &[]));
        for k in ["1/2", "2/2"] {
            common::ok(&run(&["run", &scenario, "--shard", k, "--out", &d(&format!("shard{}", &k[..1]))], &[]));
        }
        let o = run(&["run", &scenario, "--out", &d("journaled")], &[("DPBENCH_TEST_STOP_AFTER", "9")]);
        assert_eq!(o.status.code(), Some(86), "{}", String::from_utf8_lossy(&o.stderr));
        Prep { dir }
    })
}

/// The common loop: for each seed, `case(seed, dir)` sets up the case and returns
/// (what, mutation, args, env, exit codes accepted besides 2). Cases run on `DPBENCH_FUZZ_JOBS`
/// threads (default 3: a case mostly waits for its process and its file syncs).
fn fuzz<F>(kind: &str, case: F)
where
    F: Fn(u64, &Path) -> (String, mutate::Mutation, Vec<OsString>, Vec<(&'static str, String)>, Vec<i32>) + Sync,
{
    let tally = std::sync::Mutex::new(Tally::new(kind));
    let first = first_seed();
    let next = std::sync::atomic::AtomicU64::new(first);
    let jobs: usize = std::env::var("DPBENCH_FUZZ_JOBS").ok().and_then(|v| v.parse().ok()).unwrap_or(3);
    std::thread::scope(|s| {
        for _ in 0..jobs.max(1) {
            s.spawn(|| loop {
                let seed = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                if seed >= first + cases() {
                    break;
                }
                let dir = case_dir();
                let (what, m, args, env, ok) = case(seed, dir.path());
                let (verdict, tail) = run_case(dir.path(), &what, &args, &env, &ok);
                let kept = matches!(verdict, harness::Verdict::Failure(_)).then(|| {
                    // a failing case's folder is kept for a look (its path is in the report)
                    let to = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("fuzz-failed-{kind}-{seed}"));
                    let _ = std::fs::remove_dir_all(&to);
                    std::fs::rename(dir.keep(), &to).map(|_| to).ok()
                });
                let tail = match kept.flatten() {
                    Some(to) => format!("{tail}\n  case folder: {}", to.display()),
                    None => tail,
                };
                tally.lock().unwrap().record(seed, &what, &m, verdict, &tail);
            });
        }
    });
    tally.into_inner().unwrap().finish();
}

fn pick<'a>(seed: u64, items: &[&'a str]) -> &'a str {
    items[(seed % items.len() as u64) as usize]
}

#[test]
fn scenario() {
    let bases = ["scenarios/smoke.toml", "scenarios/robustness_v2.toml", SHARD_SMALL, "scenarios/performance.toml"];
    fuzz("scenario", |seed, dir| {
        let t = pick(seed, &bases);
        mirror(dir, &[t]);
        let m = mutate_file(&dir.join(t), seed);
        (t.into(), m, os(&["run", t, "--out", "out"]), max_runs(2), vec![0])
    });
}

#[test]
fn scenario_v3() {
    // [resets] (counts, PID, jitter, sources incl. numpy-seed: specs) and [statistics]
    fuzz("scenario_v3", |seed, dir| {
        let t = "scenarios/simulation_v3.toml";
        mirror(dir, &[t]);
        let m = mutate_file(&dir.join(t), seed);
        (t.into(), m, os(&["run", t, "--out", "out"]), max_runs(1), vec![0])
    });
}

/// Every shipped controller file, one of each `type` (the fixtures add `sac`, `combined` and `replay`).
const CONTROLLERS: &[&str] = &[
    "controllers/pendubot/lqr.toml",
    "controllers/acrobot/lqr.toml",
    "controllers/pendubot/tvlqr.toml",
    "controllers/acrobot/tvlqr_v2.toml",
    "controllers/pendubot/energy_lqr.toml",
    "controllers/acrobot/energy_lqr.toml",
    "controllers/pendubot/sac_lqr.toml",
    "controllers/acrobot/sac_lqr.toml",
    "controllers/common/zero.toml",
    "tests/fixtures/fuzz/pendubot/sac.toml",
    "tests/fixtures/fuzz/pendubot/combined.toml",
    "tests/fixtures/fuzz/pendubot/replay.toml",
    "examples/python_lqr/controller.toml",
    "examples/python_sac_lqr/controller.toml",
    "tests/fixtures/external/python_lqr_v2/controller.toml",
];

#[test]
fn controller() {
    fuzz("controller", |seed, dir| {
        let t = pick(seed, CONTROLLERS);
        mirror(dir, &[t]);
        let external = std::fs::read_to_string(root().join(t)).unwrap().contains("type = \"external\"");
        let robot = robot_of(t);
        let m = mutate_file(&dir.join(t), seed);
        scenario_for(dir, robot, model_of(robot), &[t], 1.0, "");
        // a mutated external controller is only loaded, never started
        let env = if external { vec![("DPBENCH_TEST_LOAD_ONLY", "1".to_string())] } else { max_runs(1) };
        (t.into(), m, os(&["run", "fuzz.toml", "--out", "out"]), env, vec![0])
    });
}

/// A controller's data file (`target`) mutated under the controller file that reads it.
fn controller_data(kind: &str, pairs: &[(&str, &str)]) {
    fuzz(kind, |seed, dir| {
        let (controller, t) = pairs[(seed % pairs.len() as u64) as usize];
        mirror(dir, &[t]);
        let m = mutate_file(&dir.join(t), seed);
        let robot = robot_of(controller);
        scenario_for(dir, robot, model_of(robot), &[controller], 1.0, "");
        (t.into(), m, os(&["run", "fuzz.toml", "--out", "out"]), max_runs(1), vec![0])
    });
}

#[test]
fn trajectory_csv() {
    controller_data(
        "trajectory_csv",
        &[
            ("controllers/pendubot/tvlqr.toml", "controllers/pendubot/tvlqr/trajectory.csv"),
            ("controllers/acrobot/tvlqr_v2.toml", "controllers/acrobot/tvlqr_v2/trajectory.csv"),
        ],
    );
}

#[test]
fn torque_csv() {
    controller_data(
        "torque_csv",
        &[("tests/fixtures/fuzz/pendubot/replay.toml", "tests/fixtures/fuzz/pendubot/replay_torques.csv")],
    );
}

#[test]
fn safetensors_policy() {
    controller_data(
        "safetensors_policy",
        &[
            ("controllers/pendubot/sac_lqr.toml", "controllers/pendubot/sac_lqr/policy.safetensors"),
            ("controllers/acrobot/sac_lqr.toml", "controllers/acrobot/sac_lqr/policy.safetensors"),
            ("tests/fixtures/fuzz/pendubot/sac.toml", "controllers/pendubot/sac_lqr/policy.safetensors"),
        ],
    );
}

#[test]
fn model() {
    let models = [
        PENDUBOT_MODEL,
        ACROBOT_MODEL,
        "scenarios/models/design_A.0_model_2.0.toml",
        "scenarios/models/design_C.1_model_1.1_v3.toml",
    ];
    fuzz("model", |seed, dir| {
        let t = pick(seed, &models);
        mirror(dir, &[t]);
        let m = mutate_file(&dir.join(t), seed);
        let robot = if t.contains("A.0") { "pendubot" } else { "acrobot" };
        let args = if seed % 2 == 0 {
            let lqr = format!("controllers/{robot}/lqr.toml");
            scenario_for(dir, robot, t, &[&lqr, "controllers/common/zero.toml"], 1.0, "");
            os(&["run", "fuzz.toml", "--out", "out"])
        } else {
            let ctl = format!("controllers/{robot}/lqr.toml");
            os(&[
                "simulate",
                "--model",
                t,
                "--robot",
                robot,
                "--controller",
                &ctl,
                "--t-final",
                "0.5",
                "--out",
                "out/t.csv",
            ])
        };
        (t.into(), m, args, max_runs(2), vec![0])
    });
}

#[test]
fn train_config() {
    let bases = [
        "controllers/pendubot/sac_lqr/train.toml",
        "controllers/pendubot/sac_lqr/train_randomised.toml",
        "controllers/acrobot/sac_lqr/train.toml",
        "controllers/acrobot/sac_lqr/stage1/train.toml",
        "controllers/acrobot/sac_lqr/stage1/train_graded.toml",
        "controllers/acrobot/sac_lqr/train_randomised.toml",
    ];
    fuzz("train_config", |seed, dir| {
        let t = pick(seed, &bases);
        mirror(dir, &[t]);
        // a benchmark estimate on a few 1-s runs instead of the robustness scenario's thousand 10-s ones
        let text = std::fs::read_to_string(dir.join(t)).unwrap();
        let tiny = text.replace("scenarios/robustness.toml\"", "tests/fixtures/fuzz/estimate_tiny.toml\"");
        std::fs::write(dir.join(t), tiny).unwrap();
        let m = mutate_file(&dir.join(t), seed);
        (t.into(), m, os(&["train-sac", "--config", t, "--out", "out", "--stop-at", "1"]), vec![], vec![0])
    });
}

#[test]
fn baseline_csv() {
    let p = prep();
    fuzz("baseline_csv", |seed, dir| {
        std::fs::copy(p.dir.join("baseline.csv"), dir.join("baseline.csv")).unwrap();
        let m = mutate_file(&dir.join("baseline.csv"), seed);
        let scores = p.dir.join("report/scores.parquet").display().to_string();
        ("baseline.csv".into(), m, os(&["check", "--baseline", "baseline.csv", &scores]), vec![], vec![0, 1])
    });
}

#[test]
fn trace_csv() {
    fuzz("trace_csv", |seed, dir| {
        let t = "tests/fixtures/fuzz/trace.csv";
        mirror(dir, &[t]);
        let m = mutate_file(&dir.join(t), seed);
        let mut args = vec!["plot", t, "--out", "out/p.svg"];
        if seed % 2 == 1 {
            args.extend(["--model", PENDUBOT_MODEL, "--torque-limit", "5"]);
        }
        (t.into(), m, os(&args), vec![], vec![0])
    });
}

/// A real-robot log (`docs/hardware.md`): one mutated `trajectory.csv` of a logs folder scored by
/// `score-logs`; a log it cannot read is recorded as a failed experiment (exit 1, one `error:` line
/// naming the file), never a panic.
#[test]
fn hardware_log() {
    fuzz("hardware_log", |seed, dir| {
        let from = root().join("tests/fixtures/hardware/acrobot/real_hardware_v2/mcpilco");
        copy_dir(&from, &dir.join("logs/mcpilco"));
        let t = "logs/mcpilco/experiment01/trajectory.csv";
        let m = mutate_file(&dir.join(t), seed);
        let stage = pick(seed, &["real_hardware_v1", "real_hardware_v2", "real_hardware_perturbed_v2"]);
        let args = ["score-logs", "logs", "--robot", "acrobot", "--stage", stage, "--out", "out"];
        (t.into(), m, os(&args), vec![], vec![0, 1])
    });
}

/// A hardware scenario (`[hardware]`, `[[robots]] logs`, `docs/hardware.md`): the mutated
/// tests/fixtures/scenarios/hardware_v2.toml run over copies of the sample logs.
#[test]
fn hardware_scenario() {
    fuzz("hardware_scenario", |seed, dir| {
        let t = "tests/fixtures/scenarios/hardware_v2.toml";
        mirror(dir, &[t]);
        // the logs it names are copies, not links into the repository
        let logs = dir.join("tests/fixtures/hardware");
        std::fs::remove_file(&logs).unwrap();
        copy_dir(&root().join("tests/fixtures/hardware"), &logs);
        let m = mutate_file(&dir.join(t), seed);
        (t.into(), m, os(&["run", t, "--out", "out"]), vec![], vec![0, 1])
    });
}

/// A logged controller's description files (`name.txt`, `username.txt`, `short_description.txt`),
/// one mutated, scored by `score-logs`.
#[test]
fn hardware_description() {
    fuzz("hardware_description", |seed, dir| {
        copy_dir(&root().join("tests/fixtures/hardware/acrobot/real_hardware_v2/mcpilco"), &dir.join("logs/mcpilco"));
        let t = format!("logs/mcpilco/{}", pick(seed, &["name.txt", "username.txt", "short_description.txt"]));
        let m = mutate_file(&dir.join(&t), seed);
        let args = ["score-logs", "logs", "--robot", "acrobot", "--stage", "real_hardware_v2", "--out", "out"];
        (t, m, os(&args), vec![], vec![0, 1])
    });
}

#[test]
fn runs_parquet() {
    let p = prep();
    fuzz("runs_parquet", |seed, dir| {
        std::fs::copy(p.dir.join("report/runs.parquet"), dir.join("runs.parquet")).unwrap();
        let m = mutate_file(&dir.join("runs.parquet"), seed);
        ("runs.parquet".into(), m, os(&["score", "runs.parquet", "--out", "out"]), vec![], vec![0])
    });
}

#[test]
fn scores_parquet() {
    let p = prep();
    fuzz("scores_parquet", |seed, dir| {
        std::fs::copy(p.dir.join("report/scores.parquet"), dir.join("scores.parquet")).unwrap();
        let m = mutate_file(&dir.join("scores.parquet"), seed);
        let baseline = p.dir.join("baseline.csv").display().to_string();
        ("scores.parquet".into(), m, os(&["check", "--baseline", &baseline, "scores.parquet"]), vec![], vec![0, 1])
    });
}

/// `compare`'s inputs: the run table, or the scenario it takes weights and resamples from.
#[test]
fn compare_inputs() {
    let p = prep();
    fuzz("compare_inputs", |seed, dir| {
        std::fs::copy(p.dir.join("report/runs.parquet"), dir.join("runs.parquet")).unwrap();
        // shard_small's pendubot runs lqr and tvlqr
        let mut args = vec!["compare", "runs.parquet", "lqr", "tvlqr"];
        let (t, m) = if seed % 2 == 0 {
            args.extend(["--out", "out/c.csv"]);
            ("runs.parquet", mutate_file(&dir.join("runs.parquet"), seed))
        } else {
            mirror(dir, &[SHARD_SMALL]);
            args.extend(["--scenario", SHARD_SMALL, "--out", "out/c.parquet"]);
            (SHARD_SMALL, mutate_file(&dir.join(SHARD_SMALL), seed))
        };
        (t.into(), m, os(&args), vec![], vec![0])
    });
}

/// `margins`' input: its scenario (criteria ranges, repetitions, seed, simulation).
#[test]
fn margins_scenario() {
    fuzz("margins_scenario", |seed, dir| {
        let t = "tests/fixtures/fuzz/margins.toml";
        mirror(dir, &[t]);
        let m = mutate_file(&dir.join(t), seed);
        // at most 2·10⁷ steps (a valid case: at most 521 runs of 250 steps)
        let args = os(&["margins", t, "--out", "out", "--threads", "1", "--max-steps", "20000000"]);
        (t.into(), m, args, vec![], vec![0])
    });
}

#[test]
fn reset_source() {
    let t_model = "scenarios/models/design_C.1_model_1.1_v3.toml";
    let bases = ["numpy-seed:7", "numpy-seed-icra2025:3", "resets.csv"];
    fuzz("reset_source", |seed, dir| {
        // the spec string itself and, for a CSV source, the schedule file
        let spec = pick(seed, &bases);
        std::fs::copy(root().join("tests/fixtures/fuzz/resets.csv"), dir.join("resets.csv")).unwrap();
        let (spec_bytes, m) = if spec == "resets.csv" && seed % 3 != 0 {
            (spec.as_bytes().to_vec(), mutate_file(&dir.join("resets.csv"), seed))
        } else {
            // a command-line argument cannot hold a NUL byte
            let m = mutate::mutate(spec.as_bytes(), seed);
            // nor more than the kernel's 128 KiB
            (m.bytes.iter().copied().filter(|b| *b != 0).take(100_000).collect(), m)
        };
        // `--resets=…`, so that a value starting with `-` is the option's; the text as UTF-8 (an
        // argument of invalid UTF-8 is clap's to refuse, and names no file)
        let spec_arg = OsString::from(format!("--resets={}", String::from_utf8_lossy(&spec_bytes)));
        let count = ["15", "1", "0", "100000", "18446744073709551615", "-1", "nan"][(seed / 3 % 7) as usize];
        let model = root().join(t_model).display().to_string();
        let zero = root().join("controllers/common/zero.toml").display().to_string();
        let mut args = os(&["simulate", "--model", &model, "--robot", "acrobot", "--controller", &zero]);
        args.push(spec_arg);
        if spec != "resets.csv" {
            args.push(format!("--reset-count={count}").into());
        }
        args.extend(os(&["--t-final", "50", "--out", "out/t.csv"]));
        (format!("--resets {spec}"), m, args, vec![], vec![0])
    });
}

#[test]
fn shard_manifest() {
    let p = prep();
    fuzz("shard_manifest", |seed, dir| {
        copy_dir(&p.dir.join("shard1"), &dir.join("shard1"));
        copy_dir(&p.dir.join("shard2"), &dir.join("shard2"));
        let t = pick(seed, &["shard1/shard.toml", "shard2/shard.toml", "shard1/shard.toml", "shard2/runs.parquet"]);
        let m = mutate_file(&dir.join(t), seed);
        (t.into(), m, os(&["merge", "shard1", "shard2", "--out", "out"]), vec![], vec![0])
    });
}

#[test]
fn journal() {
    let p = prep();
    let scenario = root().join(SHARD_SMALL).display().to_string();
    fuzz("journal", |seed, dir| {
        copy_dir(&p.dir.join("journaled"), &dir.join("journaled"));
        let m = mutate_file(&dir.join("journaled/run.journal"), seed);
        ("journaled/run.journal".into(), m, os(&["run", &scenario, "--out", "journaled", "--resume"]), vec![], vec![0])
    });
}

#[test]
fn site_report_dir() {
    let p = prep();
    let mut files: Vec<String> = Vec::new();
    fn walk(d: &Path, base: &Path, out: &mut Vec<String>) {
        for e in std::fs::read_dir(d).unwrap() {
            let e = e.unwrap();
            if e.file_type().unwrap().is_dir() {
                walk(&e.path(), base, out);
            } else {
                out.push(e.path().strip_prefix(base).unwrap().display().to_string());
            }
        }
    }
    walk(&p.dir.join("report"), &p.dir.join("report"), &mut files);
    files.sort();
    fuzz("site_report_dir", |seed, dir| {
        copy_dir(&p.dir.join("report"), &dir.join("report"));
        // report.toml and the tables most often; any file of the folder otherwise
        let t = match seed % 4 {
            0 => "report.toml".to_string(),
            1 => "scores.parquet".to_string(),
            _ => files[(seed / 4 % files.len() as u64) as usize].clone(),
        };
        let m = mutate_file(&dir.join("report").join(&t), seed);
        (format!("report/{t}"), m, os(&["site", "report", "--out", "site"]), vec![], vec![0])
    });
}

/// Protocol replies: `misbehave.py fuzz SEED [v2|v2bin]` answers well except for one reply (or its
/// `ready`) mutated by the seed; dpbench must record the runs (failed with a reason) or refuse.
fn protocol(kind: &str, framing: &str) {
    if !common::python::python3_or_skip(kind) {
        return;
    }
    let script = common::fixture("external/misbehave.py").display().to_string();
    fuzz(kind, |seed, dir| {
        let mut args = vec![format!("{script:?}"), "\"fuzz\"".into(), format!("\"{seed}\"")];
        let mut extra = String::new();
        if !framing.is_empty() {
            args.push(format!("{framing:?}"));
            extra = "protocol = 2\nbatch = 4\n".into();
        }
        std::fs::write(
            dir.join("probe.toml"),
            format!(
                "type = \"external\"\ncommand = \"python3\"\nargs = [{}]\nstep_timeout = 1.0\nreset_timeout = 10.0\n\
                 run_timeout = 20.0\n{extra}",
                args.join(", ")
            ),
        )
        .unwrap();
        let model = root().join(PENDUBOT_MODEL).display().to_string();
        let criteria = "[criteria.measurement_noise]\nvalues = [0.0, 0.1]\nmode = \"vel\"\n";
        scenario_for(dir, "pendubot", &model, &["probe.toml"], 0.1, "");
        let text = std::fs::read_to_string(dir.join("fuzz.toml")).unwrap() + criteria;
        std::fs::write(dir.join("fuzz.toml"), text).unwrap();
        let m = mutate::Mutation { bytes: vec![], fate: mutate::FileFate::Edited, ops: vec![format!("reply {seed}")] };
        (format!("misbehave.py fuzz {seed} {framing}"), m, os(&["run", "fuzz.toml", "--out", "out"]), vec![], vec![0])
    });
}

#[test]
fn protocol1_replies() {
    protocol("protocol1_replies", "");
}

#[test]
fn protocol2_json_replies() {
    protocol("protocol2_json_replies", "v2");
}

#[test]
fn protocol2_binary_replies() {
    protocol("protocol2_binary_replies", "v2bin");
}
