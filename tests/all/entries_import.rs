//! `dpbench import-entries` on the stand-in reference of `tests/fixtures/reference_standin` (README there),
//! and the imported entries run unchanged through `dpbench_client.wrap`: what the folders hold, the lines
//! for entries that cannot be imported, exit 2 without any `con_*.py`, the per-run fresh controller of an
//! object that cannot be deep-copied, a 50-Hz hold that counts its calls, `passive_impulse_nms` under
//! `reference-v3`, and entries that raise at import, answer ragged or non-numeric torques or hang failing
//! their own runs only (`docs/icra2025.md`). Without `python3` each test skips visibly, or fails under CI.

use std::path::{Path, PathBuf};

use crate::common;

use common::models::{self, V3};
use common::python::python3_or_skip;
use common::{dpbench_command, fixture, ok, root, tempdir};
use dpbench::bench::{expand, run_plan, Scenario};
use dpbench::control::{load_controller, DesignContext};
use dpbench::model::Robot;
use dpbench::sim::{simulate, Imperfections, Reset, ResetParams, ResetSchedule, Resets, SimConfig, System, Trace};

/// A copy of the stand-in reference in `dir` (so that Python's caches stay out of the repository), with
/// `con_syntax.py` added; the path of its acrobot entries' folder.
fn standin(dir: &Path) -> PathBuf {
    copy_tree(&fixture("reference_standin"), &dir.join("ref"));
    let entries = dir.join("ref/leaderboard/acrobot/simulation_v3");
    std::fs::copy(entries.join("con_syntax.py.txt"), entries.join("con_syntax.py")).unwrap();
    entries
}

fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let dest = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            if e.file_name() != "__pycache__" {
                copy_tree(&e.path(), &dest);
            }
        } else {
            std::fs::copy(e.path(), dest).unwrap();
        }
    }
}

fn import(args: &[&Path], extra: &[&str]) -> std::process::Output {
    let mut c = dpbench_command();
    c.arg("import-entries").arg(args[0]).arg("--out").arg(args[1]).args(extra);
    c.output().unwrap()
}

#[test]
fn import_entries_writes_one_submission_per_entry_and_one_line_per_problem() {
    if !python3_or_skip("import_entries_writes_one_submission_per_entry_and_one_line_per_problem") {
        return;
    }
    let dir = tempdir();
    let entries = standin(dir.path());
    let out = dir.path().join("imported");
    let o = import(&[&entries, &out], &[]);
    let stdout = ok(&o);
    let stderr = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(stdout.contains("imported 8 entries for the acrobot"), "{stdout}");
    let mut names: Vec<String> =
        std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().to_string()).collect();
    names.sort();
    assert_eq!(names, ["Config-Entry", "hang", "hold", "passive", "ragged", "raises", "recursive", "text"]);
    // one line each: no config, a syntax error, a key that needs running, readmes absent or missing
    let line = |needle: &str| stderr.lines().filter(|l| l.contains(needle)).count();
    assert_eq!(line("con_noconfig.py: no module-level `leaderboard_config"), 1, "{stderr}");
    assert_eq!(line("con_syntax.py: line 2: SyntaxError"), 1, "{stderr}");
    assert_eq!(line("con_config.py: leaderboard_config key `data` not read: a Call expression"), 1, "{stderr}");
    assert_eq!(line("con_ragged.py: readme_path `readmes/ragged.md`"), 1, "{stderr}");
    assert_eq!(line("no `readme_path`"), 4, "{stderr}");

    // the config's f-strings, `+` and module-level names, read without importing the file
    let folder = out.join("Config-Entry");
    let t: toml::Table = std::fs::read_to_string(folder.join("controller.toml")).unwrap().parse().unwrap();
    assert_eq!(t["username"].as_str(), Some("someone"));
    assert_eq!(t["description"].as_str(), Some("Reads config_entry without running it"));
    assert_eq!(t["robots"].as_array().unwrap()[0].as_str(), Some("acrobot"));
    assert_eq!(t["command"].as_str(), Some("python3"));
    let args: Vec<&str> = t["args"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    assert_eq!(args, ["-m", "dpbench_client.wrap", "con_config.py:controller"]);
    assert_eq!(t["workdir"].as_str(), Some(entries.to_str().unwrap()));
    let pythonpath = format!(
        "{}:{}:{}",
        root().join("python").display(),
        dir.path().join("ref/src/python").display(),
        entries.display()
    );
    assert_eq!(t["env"]["PYTHONPATH"].as_str(), Some(pythonpath.as_str()));
    assert_eq!(
        std::fs::read_to_string(folder.join("README.md")).unwrap(),
        std::fs::read_to_string(entries.join("readmes/config_entry.md")).unwrap()
    );
    assert!(!out.join("ragged/README.md").exists());

    // --robot overrides the path; a folder outside a reference gets a warning about PYTHONPATH
    let plain = dir.path().join("plain");
    copy_tree(&entries, &plain);
    let o = import(&[&plain, &dir.path().join("p")], &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("give --robot"), "{o:?}");
    let o = import(&[&plain, &dir.path().join("p")], &["--robot", "pendubot"]);
    assert!(ok(&o).contains("imported 8 entries for the pendubot"));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no folder above"), "{o:?}");
    let t: toml::Table = std::fs::read_to_string(dir.path().join("p/hold/controller.toml")).unwrap().parse().unwrap();
    assert_eq!(t["robots"].as_array().unwrap()[0].as_str(), Some("pendubot"));
    // --reference must be a reference root
    let o = import(&[&entries, &dir.path().join("q")], &["--reference", dir.path().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no src/python/double_pendulum"), "{o:?}");
}

#[test]
fn a_folder_without_entries_is_exit_2_with_a_clear_error() {
    let dir = tempdir();
    let empty = dir.path().join("leaderboard/acrobot/simulation_v3");
    std::fs::create_dir_all(&empty).unwrap();
    std::fs::write(empty.join("sim_parameters.py"), "x = 1\n").unwrap();
    let o = import(&[&empty, &dir.path().join("out")], &[]);
    assert_eq!(o.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("no con_*.py file") && stderr.contains("simulation_v3"), "{stderr}");
    assert!(!dir.path().join("out").exists());
    let o = import(&[&dir.path().join("missing"), &dir.path().join("out")], &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cannot read the folder"), "{o:?}");
}

/// 2 s with one reset at 1 s (target [1, −1]).
fn with_reset() -> SimConfig {
    let schedule = ResetSchedule::new(vec![Reset { t_start: 1.0, target: [1.0, -1.0] }]).unwrap();
    let resets = Some(Resets { schedule, params: ResetParams::default(), gravity_model: models::load(V3) });
    SimConfig {
        t_final: 2.0,
        imperfections: Imperfections { resets, ..Default::default() },
        ..SimConfig::leaderboard()
    }
}

#[test]
fn entries_are_asked_once_per_step_outside_resets_and_start_afresh_each_run() {
    if !python3_or_skip("entries_are_asked_once_per_step_outside_resets_and_start_afresh_each_run") {
        return;
    }
    let dir = tempdir();
    let entries = standin(dir.path());
    let out = dir.path().join("imported");
    ok(&import(&[&entries, &out], &[]));
    let cfg = with_reset();
    let ctx = DesignContext { model: models::load(V3), robot: Robot::Acrobot, sim: cfg.clone(), log_dir: None };
    let hold = load_controller(&out.join("hold/controller.toml"), &ctx).unwrap();
    let system = System::for_robot(models::load(V3), Robot::Acrobot);
    for run in 0..2 {
        let mut trace = Trace::default();
        let o = simulate(&system, &cfg, hold.spec.build(run).as_mut(), run, &mut trace);
        assert_eq!(o.divergence, None);
        let asked: Vec<f64> = (0..trace.steps()).filter(|&k| !trace.reset[k]).map(|k| trace.u_cmd[k][1]).collect();
        assert!(asked.len() >= 899 && asked.len() < 1000, "{}", asked.len());
        // call j (counted from 0 in every run) holds the torque computed at call 10·(j/10)
        for (j, u) in asked.iter().enumerate() {
            assert_eq!(*u, 0.01 * (j / 10 + 1) as f64, "run {run}, call {j}");
        }
    }
    // an object that cannot be deep-copied: run 0 gets it as loaded, run 1 (the same process) a fresh
    // import; either way its call count starts at 0
    let recursive = load_controller(&out.join("recursive/controller.toml"), &ctx).unwrap();
    for run in 0..2 {
        let mut trace = Trace::default();
        let o = simulate(&system, &cfg, recursive.spec.build(run).as_mut(), run, &mut trace);
        assert_eq!(o.divergence, None);
        let asked: Vec<f64> = (0..trace.steps()).filter(|&k| !trace.reset[k]).map(|k| trace.u_cmd[k][1]).collect();
        for (j, u) in asked.iter().enumerate() {
            assert_eq!(*u, 0.001 * (j + 1) as f64, "run {run}, call {j}");
        }
    }
}

#[test]
fn imported_entries_run_and_a_bad_entry_fails_only_its_own_runs() {
    if !python3_or_skip("imported_entries_run_and_a_bad_entry_fails_only_its_own_runs") {
        return;
    }
    let dir = tempdir();
    let entries = standin(dir.path());
    let out = dir.path().join("imported");
    ok(&import(&[&entries, &out], &[]));
    // an organiser's edit: the hang is found after 1 s instead of the imported 60 s
    let hang = out.join("hang/controller.toml");
    let text = std::fs::read_to_string(&hang).unwrap().replace("step_timeout = 60.0", "step_timeout = 1.0");
    std::fs::write(&hang, text).unwrap();
    let scenario = dir.path().join("s.toml");
    std::fs::write(
        &scenario,
        format!(
            "version = \"v3\"\nseed = 3\nrepetitions = 2\n[simulation]\nt_final = 2.0\npassive_joint = \"reference-v3\"\n\
             [resets]\ncount = 1\njitter = 0.2\n[statistics]\nresamples = 50\n\
             [[robots]]\nrobot = \"acrobot\"\nmodel = \"{}\"\ncontrollers = [\"{}\"]\noptional_controllers = [\"imported/*/controller.toml\"]\n",
            models::path(V3).display(),
            root().join("controllers/common/zero.toml").display()
        ),
    )
    .unwrap();
    // the sweep in the library (`dpbench run` writes the same rows to runs.parquet)
    let s = Scenario::load_with_logs(&scenario, Some(dir.path())).unwrap();
    let rows = run_plan(&s, &expand(&s), 2).unwrap().rows;
    assert_eq!(rows.len(), 18, "9 controllers × 2 schedules");
    let expected_failure = |name: &str| match name {
        "raises" => Some("controller reported: ModuleNotFoundError: No module named 'dpbench_fixture_missing_package'"),
        "ragged" => {
            Some("controller reported: TypeError: get_control_output returned [0.0, 0.1, 0.2], not two torques")
        }
        "text" => {
            Some("controller reported: TypeError: get_control_output returned ['left', 'right'], not two torques")
        }
        "hang" => Some("controller failed at t = 0.5000 s: no reply to step within 1 s"),
        _ => None,
    };
    for r in &rows {
        let name = r.controller.as_str();
        match expected_failure(name) {
            Some(text) => assert!(r.failure_reason.as_deref().is_some_and(|f| f.contains(text)), "{name}: {r:?}"),
            None => assert_eq!(r.failure_reason, None, "{name}"),
        }
        assert_eq!(r.passive_joint, dpbench::schema::PassiveRule::ReferenceV3);
        if name == "passive" {
            // 0.5 N·m on q1 over the 899 or 900 steps outside the one reset, 2 ms each
            assert!((0.899 - 1e-9..=0.9 + 1e-9).contains(&r.passive_impulse_nms), "{r:?}");
        } else {
            assert_eq!(r.passive_impulse_nms, 0.0, "{name}");
        }
    }
    let log = std::fs::read_to_string(dir.path().join("raises.acrobot.stderr.log")).unwrap();
    assert!(log.contains("Traceback") && log.contains("con_raises.py"), "{log}");
}

#[test]
fn the_board_notes_the_torque_asked_of_the_passive_joint_and_the_rule() {
    if !python3_or_skip("the_board_notes_the_torque_asked_of_the_passive_joint_and_the_rule") {
        return;
    }
    let dir = tempdir();
    let entries = standin(dir.path());
    let out = dir.path().join("imported");
    ok(&import(&[&entries, &out], &[]));
    for (rule, said) in [("reference-v3", "it was applied"), ("clip", "it was clipped to 0")] {
        let scenario = dir.path().join(format!("{rule}.toml"));
        std::fs::write(
            &scenario,
            format!(
                "version = \"v3\"\nseed = 3\nrepetitions = 2\n[simulation]\nt_final = 2.0\npassive_joint = \"{rule}\"\n\
                 [resets]\ncount = 1\njitter = 0.2\n[statistics]\nresamples = 50\n\
                 [[robots]]\nrobot = \"acrobot\"\nmodel = \"{}\"\ncontrollers = [\"{}\", \"imported/passive/controller.toml\"]\n",
                models::path(V3).display(),
                root().join("controllers/common/zero.toml").display()
            ),
        )
        .unwrap();
        let results = dir.path().join(rule);
        ok(&dpbench_command().arg("run").arg(&scenario).arg("--out").arg(&results).output().unwrap());
        let board = std::fs::read_to_string(results.join("leaderboard.md")).unwrap();
        let notes: Vec<&str> = board.lines().filter(|l| l.contains("asked torque of the passive joint")).collect();
        assert_eq!(notes.len(), 1, "{board}");
        assert!(notes[0].contains("`passive` asked torque of the passive joint in 2 of 2 runs"), "{}", notes[0]);
        assert!(notes[0].contains(said), "{}", notes[0]);
    }
}
