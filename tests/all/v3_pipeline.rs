//! Simulation v3 from scenario to leaderboard: the `[resets]` and `[statistics]` tables (parsing and
//! errors), the plan of reset schedules, and a small v3 scenario run end to end through the binary
//! (run columns, the trace's reset column, scores with intervals, the leaderboard table;
//! `docs/formats.md`, `docs/scores.md`).

use std::path::{Path, PathBuf};

use crate::common;

use common::models::{self, V3};
use common::{dpbench, ok, root, tempdir};
use dpbench::bench::{expand, Scenario};
use dpbench::report::read_parquet;
use dpbench::schema::CriterionKind;
use dpbench::sim::ResetSource;

/// A v3 scenario in `dir` for the pendubot with the zero and energy_lqr controllers; `body` goes
/// after `seed` (top-level keys first, then tables).
fn scenario(dir: &Path, body: &str) -> PathBuf {
    let c = |f: &str| root().join("controllers").join(f).display().to_string();
    let text = format!(
        "version = \"v3\"\nseed = 7\n{body}\n[[robots]]\nrobot = \"pendubot\"\nmodel = \"{}\"\ncontrollers = [\"{}\", \"{}\"]\n",
        models::path(V3).display(),
        c("common/zero.toml"),
        c("pendubot/energy_lqr.toml"),
    );
    let path = dir.join("v3.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn load_error(body: &str) -> String {
    let dir = tempdir();
    let e = Scenario::load(&scenario(dir.path(), body)).expect_err(body).to_string();
    assert!(e.contains("v3.toml"), "file named: {e}");
    e
}

#[test]
fn the_resets_table_is_read_with_defaults_and_relative_csv_paths() {
    let dir = tempdir();
    let s = Scenario::load(&scenario(dir.path(), "repetitions = 3\n[simulation]\nt_final = 60.0\n[resets]\n")).unwrap();
    let r = s.resets.as_ref().unwrap();
    assert_eq!((r.draw.count, r.draw.jitter, r.draw.t_final), (15, 1.0, 60.0));
    assert_eq!(r.params, dpbench::sim::ResetParams::default());
    assert!(r.fixed.is_none());
    assert_eq!(s.weights.bootstrap.resamples, 2000);
    assert_eq!(s.weights.bootstrap.seed, 7);
    // the plan: one `resets` run per schedule and controller, no nominal run
    let plan = expand(&s);
    assert_eq!(plan.len(), 6);
    assert!(plan.iter().all(|r| r.criterion == CriterionKind::Resets));
    assert_eq!(plan.iter().filter(|r| r.keeps_trace()).count(), 2);
    // the schedule seed is the run's, independent of the controller
    assert_eq!(plan[0].seed, plan[3].seed);
    assert_ne!(plan[0].seed, plan[1].seed);

    std::fs::write(dir.path().join("sched.csv"), "t,q1,q2\n1.0,0.5,-0.5\n2.0,3.0,0.0\n").unwrap();
    let body = "repetitions = 1\n[simulation]\nt_final = 4.0\n[resets]\nsource = \"sched.csv\"\nkp = 5\nreset_length = 0.1\n[statistics]\nresamples = 50\n";
    let s = Scenario::load(&scenario(dir.path(), body)).unwrap();
    let r = s.resets.as_ref().unwrap();
    let (source, schedule) = r.fixed.as_ref().unwrap();
    assert_eq!(source, &ResetSource::Csv(dir.path().join("sched.csv")));
    assert_eq!(schedule.len(), 2);
    assert_eq!((r.params.kp, r.params.reset_length, r.params.ki), (5.0, 0.1, 0.1));
    assert_eq!(s.weights.bootstrap.resamples, 50);
}

#[test]
fn bad_resets_tables_are_errors_naming_the_key() {
    let cases = [
        ("[resets]\ncolour = 1\n", "resets.colour"),
        ("[resets]\ncount = 0\n", "resets.count"),
        ("[resets]\njitter = 0.5\n", "resets.jitter"),
        ("[resets]\nkp = -1\n", "resets.kp"),
        ("[resets]\npid_dt = 0\n", "resets.pid_dt"),
        ("[resets]\ntorque_limit = \"six\"\n", "resets.torque_limit"),
        ("[resets]\nsource = \"numpy-seed:x\"\n", "resets.source"),
        ("[resets]\nsource = \"missing.csv\"\n", "resets.source"),
        ("repetitions = 1\n[resets]\nsource = \"numpy-seed:333\"\njitter = 0.5\n", "resets.jitter"),
        // a fixed schedule is the same for every repetition
        (
            "repetitions = 2\n[simulation]\nt_final = 60.0\n[resets]\nsource = \"numpy-seed-icra2025:333\"\n",
            "resets.source",
        ),
        // v3 needs resets, has no criteria and no v1/v2 success settings
        ("", "resets"),
        ("[resets]\ncount = 3\n[criteria.delay]\nvalues = [0.0]\n", "criteria"),
        ("[resets]\ncount = 3\n[success]\neps = [0.1, 0.1, 0.1, 0.1]\n", "success.eps"),
        ("[resets]\ncount = 3\n[statistics]\nresamples = 0\n", "statistics.resamples"),
        ("[resets]\ncount = 3\n[statistics]\nlevel = 0.9\n", "statistics.level"),
    ];
    for (body, key) in cases {
        let e = load_error(body);
        assert!(e.contains(&format!("key `{key}`")), "{body}: `{key}` named in: {e}");
    }
    let e =
        load_error("repetitions = 2\n[simulation]\nt_final = 60.0\n[resets]\nsource = \"numpy-seed-icra2025:333\"\n");
    assert!(e.contains("same schedule for every repetition"), "{e}");
}

#[test]
fn a_reset_schedule_error_keeps_its_type_behind_the_key_error() {
    let dir = tempdir();
    let e = Scenario::load(&scenario(dir.path(), "[resets]\njitter = 0.5\n")).expect_err("jitter too large");
    let dpbench::bench::ScenarioError::Key(key) = &e else { panic!("a key error: {e}") };
    let cause = key.cause().expect("the reset schedule's error is kept");
    let typed = cause.downcast_ref::<dpbench::sim::ResetScheduleError>().expect("typed");
    assert!(matches!(typed, dpbench::sim::ResetScheduleError::Jitter { .. }), "{typed:?}");
    assert_eq!(key.problem, typed.to_string(), "the message is the cause's");
}

#[test]
fn a_small_v3_scenario_runs_end_to_end() {
    let dir = tempdir();
    let body = "repetitions = 2\n[simulation]\nt_final = 4.0\n[resets]\ncount = 2\njitter = 0.5\n[statistics]\nresamples = 200\n";
    let path = scenario(dir.path(), body);
    let out = dir.path().join("out");
    ok(&dpbench(&["run", path.to_str().unwrap(), "--out", out.to_str().unwrap()]));

    let runs = read_parquet(&out.join("runs.parquet")).unwrap();
    assert_eq!(runs.height(), 4);
    let strs =
        |c: &str| runs.column(c).unwrap().str().unwrap().iter().map(|v| v.unwrap().to_string()).collect::<Vec<_>>();
    assert!(strs("criterion").iter().all(|c| c == "resets"));
    assert!(strs("version").iter().all(|c| c == "v3"));
    let reps: Vec<u32> = runs.column("repetition").unwrap().u32().unwrap().into_no_null_iter().collect();
    assert_eq!(reps, [0, 1, 0, 1]);
    let uptime: Vec<f64> = runs.column("uptime_s").unwrap().f64().unwrap().into_no_null_iter().collect();
    let swingups: Vec<u32> = runs.column("swingups").unwrap().u32().unwrap().into_no_null_iter().collect();
    let realai: Vec<f64> = runs.column("realai_v3").unwrap().f64().unwrap().into_no_null_iter().collect();
    let success: Vec<bool> = runs.column("success").unwrap().bool().unwrap().iter().map(Option::unwrap).collect();
    assert_eq!((uptime.len(), swingups.len(), realai.len()), (4, 4, 4), "no nulls");
    for i in 0..4 {
        assert!((0.0..=4.0).contains(&uptime[i]));
        assert_eq!(realai[i], uptime[i] / 60.0);
        assert_eq!(success[i], swingups[i] >= 1);
    }
    assert!(uptime[2] > uptime[0] && uptime[3] > uptime[1], "energy_lqr is up longer than zero: {uptime:?}");

    // traces: repetition 0 of each controller, with the reset column (0/1, NaN on the final row)
    let traces = read_parquet(&out.join("traces.parquet")).unwrap();
    let names: Vec<String> = traces.get_column_names().iter().map(|c| c.to_string()).collect();
    assert_eq!(names.last().map(String::as_str), Some("reset"));
    assert_eq!(names.len(), 2 + 13 + 1);
    let reset: Vec<Option<f64>> = traces.column("reset").unwrap().f64().unwrap().iter().collect();
    // 4 s in 2-ms steps of accumulated time: 2001 steps (docs/simulator.md, "Step count")
    let steps = reset.len() / 2 - 1;
    assert!(steps == 2000 || steps == 2001, "{steps}");
    assert!(reset[steps].unwrap().is_nan(), "final row");
    let flags: Vec<f64> = reset[..steps].iter().map(|v| v.unwrap()).collect();
    assert!(flags.iter().all(|v| *v == 0.0 || *v == 1.0));
    let on = flags.iter().filter(|v| **v == 1.0).count();
    assert!((2 * 100..=2 * 101).contains(&on), "two resets of 100 or 101 steps: {on}");

    // scores: uptime_s, swingups, realai per controller, means with intervals
    let scores = read_parquet(&out.join("scores.parquet")).unwrap();
    let table = dpbench::score::ScoreTable::from_frame(&scores).unwrap();
    assert_eq!(table.version, "v3");
    for controller in ["energy_lqr", "zero"] {
        let k = usize::from(controller == "energy_lqr") * 2;
        let mean = 0.5 * (uptime[k] + uptime[k + 1]);
        assert!((table.get("pendubot", controller, "uptime_s").unwrap() - mean).abs() < 1e-12);
        for score in ["uptime_s", "swingups", "realai"] {
            let v = table.get("pendubot", controller, score).unwrap();
            let (lo, hi) = table.interval("pendubot", controller, score).expect("an interval");
            assert!(lo <= v && v <= hi, "{controller} {score}: {lo} <= {v} <= {hi}");
        }
    }
    let lo: Vec<Option<f64>> = scores.column("ci_low").unwrap().f64().unwrap().iter().collect();
    assert_eq!(lo.len(), 6);
    assert!(lo.iter().all(Option::is_some));

    // the leaderboard: the competition's columns plus rank and data, values with intervals
    let md = std::fs::read_to_string(out.join("leaderboard.md")).unwrap();
    assert!(md.contains("# Leaderboard: v3 (score version v3)"), "{md}");
    assert!(
        md.contains("| Rank | Controller | Short Controller Description | #swingups | Uptime [s] | RealAI Score | Username | Data |"),
        "{md}"
    );
    let row = md.lines().find(|l| l.starts_with("| 1 | energy_lqr |")).unwrap_or_else(|| panic!("{md}"));
    assert!(row.contains(" [") && row.contains("](timeseries_pendubot_energy_lqr.svg)"), "{row}");
    assert!(md.contains("percentile-bootstrap intervals") && md.contains("200 resamples"), "{md}");
    let svg = std::fs::read_to_string(out.join("timeseries_pendubot_energy_lqr.svg")).unwrap();
    assert!(
        svg.contains("reset schedule 0") && svg.lines().any(|l| l.trim() == "reset"),
        "the resets are shaded and named"
    );

    // `dpbench score` recomputes the same scores from the run table and the scenario
    let again = dir.path().join("again");
    ok(&dpbench(&[
        "score",
        out.join("runs.parquet").to_str().unwrap(),
        "--scenario",
        path.to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
    ]));
    let rescored = read_parquet(&again.join("scores.parquet")).unwrap();
    assert!(rescored.equals_missing(&scores));
}
