//! SAC+LQR (docs/controllers.md, `type = "sac_lqr"`): TOML keys and errors, the per-robot switching rules on
//! synthetic policies, and parity with the reference on its own policies (nominal v1 runs;
//! skipped with a message when `../shared/reference-data` is absent).

use crate::common;

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use common::models::{self, v1 as model, v1_ctx as ctx, PENDUBOT_V1};
use common::reference::reference_data;
use common::sb3_files::{linear, write, T};
use common::{dpbench_command, tempdir};
use dpbench::control::sac_lqr::{
    read_sac_lqr, SacLqrSpec, REFERENCE_RHO_ACROBOT, REFERENCE_RHO_PENDUBOT, REFERENCE_RHO_SOURCE,
};
use dpbench::control::{load_controller, Combined, Controller};
use dpbench::model::Robot;
use dpbench::sim::success::{in_goal, swingup_success, swingup_time, SuccessTest};
use dpbench::sim::{simulate, SimConfig, System, Trace};
use dpbench::toml_reader::{read_table, TableReader};
use dpbench::{State, Torque};

/// The reference's LQR stage of each robot (the values below).
fn lqr_table(robot: Robot) -> &'static str {
    match robot {
        Robot::Pendubot => "[lqr]\nQ = [1.92, 1.92, 0.3, 0.3]\nR = 0.82\ncost_to_go_cut = 100.0\nfailure_value = 0.0\n",
        Robot::Acrobot => "[lqr]\nQ = [0.97, 0.93, 0.39, 0.26]\nR = 0.11\ncost_to_go_cut = 15.0\nfailure_value = 0.0\n",
    }
}

/// A policy whose action is the constant `tanh(0.5)` (all weights zero).
fn constant_policy() -> Vec<T> {
    let mut v = linear("actor.latent_pi.0", 2, 4, &[0.0; 8], &[0.0; 2]);
    v.extend(linear("actor.mu", 1, 2, &[0.0; 2], &[0.5]));
    v.extend(linear("actor.log_std", 1, 2, &[0.0; 2], &[-1.0]));
    v
}

/// A `type = "sac_lqr"` file in `dir` with `policy` (a path) and `body` (other keys first, then tables).
fn sac_lqr_file(dir: &Path, policy: &Path, body: &str) -> PathBuf {
    let path = dir.join("sac_lqr.toml");
    std::fs::write(&path, format!("type = \"sac_lqr\"\npolicy = {:?}\n{body}", policy.display().to_string())).unwrap();
    path
}

/// Read a `sac_lqr` file's spec directly (the loader returns it type-erased).
fn read_spec(path: &Path, robot: Robot) -> Result<SacLqrSpec, String> {
    let table = read_table(path).map_err(|e| e.to_string())?;
    let mut r = TableReader::new(path.display().to_string(), &table);
    r.str("type").unwrap();
    let spec = read_sac_lqr(&mut r, path.parent().unwrap(), &ctx(robot)).map_err(|e| e.to_string())?;
    r.finish().map_err(|e| e.to_string())?;
    Ok(spec)
}

fn synthetic(robot: Robot, body: &str) -> (tempfile::TempDir, Result<SacLqrSpec, String>) {
    let dir = tempdir();
    let policy = dir.path().join("policy.safetensors");
    write(&policy, &constant_policy());
    let path = sac_lqr_file(dir.path(), &policy, body);
    let spec = read_spec(&path, robot);
    (dir, spec)
}

#[test]
fn rho_defaults_to_the_reference_and_records_its_source() {
    for (robot, rho) in [(Robot::Pendubot, REFERENCE_RHO_PENDUBOT), (Robot::Acrobot, REFERENCE_RHO_ACROBOT)] {
        let (_d, spec) = synthetic(robot, lqr_table(robot));
        let spec = spec.unwrap();
        assert_eq!((spec.rho, spec.rho_source.as_str()), (rho, REFERENCE_RHO_SOURCE));
        let body = format!("rho = 0.3\nrho_source = \"dpbench roa --seed 1\"\n{}", lqr_table(robot));
        let (_d, spec) = synthetic(robot, &body);
        let spec = spec.unwrap();
        assert_eq!((spec.rho, spec.rho_source.as_str()), (0.3, "dpbench roa --seed 1"));
    }
    // the whole file through the loader
    let dir = tempdir();
    let policy = dir.path().join("p.safetensors");
    write(&policy, &constant_policy());
    let path = sac_lqr_file(dir.path(), &policy, lqr_table(Robot::Pendubot));
    let loaded = load_controller(&path, &ctx(Robot::Pendubot)).unwrap();
    assert_eq!(loaded.kind, "sac_lqr");
}

#[test]
fn sac_lqr_toml_errors_name_the_key() {
    let cases: [(String, &str); 7] = [
        (format!("rho = 0.2\n{}", lqr_table(Robot::Pendubot)), "key `rho_source`: missing: say where `rho` comes from"),
        (
            format!("rho_source = \"x\"\n{}", lqr_table(Robot::Pendubot)),
            "key `rho`: missing: `rho_source` is given without `rho`",
        ),
        (format!("rho = -0.2\nrho_source = \"x\"\n{}", lqr_table(Robot::Pendubot)), "key `rho`: expected a number > 0"),
        (
            format!("rho = 0.2\nrho_source = \" \"\n{}", lqr_table(Robot::Pendubot)),
            "key `rho_source`: expected where rho comes from",
        ),
        // another Q: the reference's ρ does not belong to this S
        (
            "[lqr]\nQ = [1, 1, 1, 1]\nR = 0.82\n".into(),
            "key `rho`: missing; the default (the reference's pendubot value",
        ),
        (String::new(), "key `lqr`: missing"),
        (format!("{}typo = 1\n", lqr_table(Robot::Pendubot)), "key `lqr.typo`: unknown key"),
    ];
    for (body, expect) in cases {
        let (_d, spec) = synthetic(Robot::Pendubot, &body);
        let e = spec.unwrap_err();
        assert!(e.contains(expect), "`{e}` should contain `{expect}`");
        assert!(e.contains("sac_lqr.toml"), "names the file: {e}");
    }
}

/// A policy of 14 inputs (the width of history = 2) without dpbench metadata, in `dir`.
fn wide_policy(dir: &Path) -> PathBuf {
    let mut v = linear("actor.latent_pi.0", 2, 14, &[0.0; 28], &[0.0; 2]);
    v.extend(linear("actor.mu", 1, 2, &[0.0; 2], &[0.5]));
    v.extend(linear("actor.log_std", 1, 2, &[0.0; 2], &[-1.0]));
    let path = dir.join("wide.safetensors");
    write(&path, &v);
    path
}

/// The controller file's `history` and `history_dt` must fit the policy: a policy trained with history
/// (the fixture's, 14 inputs, recording history = 2 and 0.01 s) without the keys or with others, the keys with a
/// 4-input policy, and bad keys are one error
/// naming the file and the key; the fixture's own file loads.
#[test]
fn history_keys_must_fit_the_policy() {
    let fixture = common::fixture("python_sac_lqr_history/policy.safetensors");
    let dt = "history_dt = 0.01\n";
    let cases: [(&str, String, &str); 8] = [
        ("", String::new(), "key `history`: "),
        ("constant", format!("history = 2\n{dt}"), "key `history`: "),
        (
            "",
            "history = 3\nhistory_dt = 0.01\n".into(),
            "was trained with history = 2 (its dpbench metadata), this file gives 3",
        ),
        ("", "history = 2\nhistory_dt = 0.02\n".into(), "key `history_dt`: "),
        ("wide", "history = 3\nhistory_dt = 0.01\n".into(), "needs 19 → 1 with history = 3"),
        ("", "history = 2\n".into(), "key `history_dt`: missing"),
        (
            "",
            "history = 2\nhistory_dt = 0.003\n".into(),
            "key `history_dt`: expected a positive whole multiple of the control step 0.002 s, found 0.003",
        ),
        ("constant", dt.into(), "key `history_dt`: given without `history`"),
    ];
    for (policy, keys, expect) in cases {
        let dir = tempdir();
        let policy = match policy {
            "constant" => {
                let p = dir.path().join("policy.safetensors");
                write(&p, &constant_policy());
                p
            }
            "wide" => wide_policy(dir.path()),
            _ => fixture.clone(),
        };
        let path = sac_lqr_file(dir.path(), &policy, &format!("{keys}{}", lqr_table(Robot::Pendubot)));
        let e = read_spec(&path, Robot::Pendubot).unwrap_err();
        assert!(e.contains(expect), "`{e}` should contain `{expect}`");
        assert!(e.contains("sac_lqr.toml"), "names the file: {e}");
    }
    // a 14-input policy without metadata and without the keys: the error says which history its width is
    let dir = tempdir();
    let path = sac_lqr_file(dir.path(), &wide_policy(dir.path()), lqr_table(Robot::Pendubot));
    let e = read_spec(&path, Robot::Pendubot).unwrap_err();
    assert!(e.contains("the actor's width is that of history = 2"), "{e}");
    let loaded =
        load_controller(&common::fixture("python_sac_lqr_history/sac_lqr_history.toml"), &ctx(Robot::Pendubot));
    assert_eq!(loaded.unwrap().kind, "sac_lqr");
}

/// The goal displaced in `q1` so that the cost-to-go is `level` (`V = α² S11`).
fn at_level(spec: &SacLqrSpec, level: f64, turns: f64) -> State {
    State::new(PI + (level / spec.lqr.s[(0, 0)]).sqrt() + turns * 2.0 * PI, 0.0, 0.0, 0.0)
}

#[test]
fn pendubot_switches_both_ways_with_hysteresis() {
    let (_d, spec) = synthetic(Robot::Pendubot, lqr_table(Robot::Pendubot));
    let spec = spec.unwrap();
    let rho = spec.rho;
    let mut c = spec.instance(0);
    let sac_u = 5.0 * 0.5f64.tanh();
    assert!((c.control(0.0, &at_level(&spec, 1.01 * rho, 0.0))[0] - sac_u).abs() < 1e-7, "outside ρ: SAC");
    let x = at_level(&spec, 0.99 * rho, 1.0);
    assert_eq!(c.control(0.0, &x), spec.lqr.torque(&x), "inside ρ (a turn later): LQR in the same call");
    assert_eq!(c.active(), 1);
    c.control(0.0, &at_level(&spec, 1.09 * rho, 0.0));
    assert_eq!(c.active(), 1, "between ρ and 1.1ρ: stays in LQR");
    let u = c.control(0.0, &at_level(&spec, 1.11 * rho, -1.0));
    assert!((u[0] - sac_u).abs() < 1e-7 && c.active() == 0, "beyond 1.1ρ: back to SAC");
    assert_eq!(c.switches(), 2);
}

#[test]
fn acrobot_switches_once_at_one_and_a_half_rho() {
    let (_d, spec) = synthetic(Robot::Acrobot, lqr_table(Robot::Acrobot));
    let spec = spec.unwrap();
    let rho = spec.rho;
    let mut c = spec.instance(0);
    let u = c.control(0.0, &at_level(&spec, 1.51 * rho, 0.0));
    assert!((u[1] - 5.0 * 0.5f64.tanh()).abs() < 1e-7 && u[0] == 0.0 && c.active() == 0);
    c.control(0.0, &at_level(&spec, 1.49 * rho, 0.0));
    assert_eq!(c.active(), 1, "below 1.5ρ: LQR");
    // wrap_top: q1 one turn further and q2 = 2π are the same state
    let mut c2 = spec.instance(0);
    c2.control(0.0, &(at_level(&spec, 1.49 * rho, 3.0) + State::new(0.0, 2.0 * PI, 0.0, 0.0)));
    assert_eq!(c2.active(), 1);
    c.control(0.0, &State::zeros());
    assert_eq!((c.active(), c.switches()), (1, 1), "never back to SAC");
}

/// Runs a SAC+LQR instance and records the first hand-over to LQR and the switch count.
struct Recorder {
    inner: Combined,
    handover: Option<f64>,
}

impl Controller for Recorder {
    fn control(&mut self, t: f64, x: &State) -> Torque {
        let u = self.inner.control(t, x);
        if self.handover.is_none() && self.inner.active() == 1 {
            self.handover = Some(t);
        }
        u
    }
}

struct Run {
    trace: Trace,
    success_v1: bool,
    /// Final state in the v1 goal box and a finite height-based swing-up time.
    up_at_end: bool,
    swingup: f64,
    handover: Option<f64>,
    switches: usize,
    lqr_at_end: bool,
}

/// The nominal v1 run (RK4, dt 0.002, 10 s, from hanging down) of the reference's policy.
fn reference_run(dir: &Path, robot: Robot, actions: &str, seed: u64) -> Run {
    let policy = match robot {
        Robot::Pendubot => dir.join("pendubot_design_A.0_model_2.0_sac_policy.safetensors"),
        Robot::Acrobot => dir.join("acrobot_design_C.0_model_3.0_sac_policy.safetensors"),
    };
    let tmp = tempdir();
    let path = sac_lqr_file(tmp.path(), &policy, &format!("actions = \"{actions}\"\n{}", lqr_table(robot)));
    let spec = read_spec(&path, robot).unwrap();
    let params = model(robot);
    let system = System::for_robot(params, robot);
    let cfg = SimConfig::leaderboard();
    let mut trace = Trace::with_capacity(5000, false);
    let mut rec = Recorder { inner: spec.instance(seed), handover: None };
    let out = simulate(&system, &cfg, &mut rec, seed, &mut trace);
    assert!(out.divergence.is_none());
    let n = trace.steps();
    let swingup = swingup_time(&trace.t[..n], &trace.x[..n], params.l1, params.l2, cfg.t_final);
    let v1 = SuccessTest::v1();
    Run {
        success_v1: v1.evaluate(&trace),
        up_at_end: in_goal(trace.x.last().unwrap(), &v1.goal, &v1.eps) && swingup_success(&trace.t[..n], swingup),
        swingup,
        handover: rec.handover,
        switches: rec.inner.switches(),
        lqr_at_end: rec.inner.active() == 1,
        trace,
    }
}

/// Leaderboard v1 metrics (the `runs.parquet` columns of docs/formats.md) on rows 0..N−1 of the applied torque:
/// energy, integrated torque, torque cost, torque smoothness, velocity cost.
#[allow(
    clippy::needless_range_loop,
    reason = "index loops follow the metric formulas (several arrays share the index)"
)]
fn metrics(trace: &Trace) -> [f64; 5] {
    let n = trace.steps();
    let (x, u, t) = (&trace.x, &trace.u, &trace.t);
    let mut m = [0.0; 5];
    for k in 0..n - 1 {
        let dt = t[k + 1] - t[k];
        m[0] += ((x[k + 1][0] - x[k][0]) * u[k][0]).abs() + ((x[k + 1][1] - x[k][1]) * u[k][1]).abs();
        m[1] += (u[k][0].abs() + u[k][1].abs()) * dt;
        m[2] += dt * u[k].norm_squared();
        m[4] += dt * (x[k][2].powi(2) + x[k][3].powi(2));
    }
    for j in 0..2 {
        let d: Vec<f64> = (0..n - 1).map(|k| u[k + 1][j] - u[k][j]).collect();
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        m[3] += (d.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / d.len() as f64).sqrt();
    }
    m
}

/// Pendubot: the seed paper (and the reference's June-2023 simulation leaderboard entry)
/// report success, swing-up 0.65 s, energy 9.4 J, integrated torque 2.21, torque cost 8.58,
/// smoothness 0.172, velocity cost 44.98 — from the reference's sampled actions, unseeded.
/// dpbench reproduces them with the same policy: swing-up time to ±0.02 s (10 steps), the
/// energy-like metrics to ±5 % (the spread over action-noise seeds is ~2 %); smoothness only in
/// sampled mode, where the action noise dominates it (±20 %; the deterministic actor gives ~0.02).
#[test]
fn pendubot_reference_policy_swings_up_and_balances() {
    let Some(dir) = reference_data("pendubot_reference_policy_swings_up_and_balances") else { return };
    let paper = [9.4, 2.21, 8.58, 0.172, 44.98];
    for (actions, seed) in [("deterministic", 0), ("sampled", 1), ("sampled", 2)] {
        let r = reference_run(&dir, Robot::Pendubot, actions, seed);
        let what = format!("pendubot {actions} seed {seed}");
        assert!(r.success_v1 && r.up_at_end && r.lqr_at_end, "{what}: swings up and stays up in LQR");
        assert!((r.swingup - 0.65).abs() <= 0.02, "{what}: swing-up {}", r.swingup);
        let h = r.handover.expect("hands over");
        assert!(h > 0.4 && h < r.swingup + 0.5, "{what}: hand-over at {h} s, swing-up {}", r.swingup);
        let m = metrics(&r.trace);
        for i in [0, 1, 2, 4] {
            assert!((m[i] / paper[i] - 1.0).abs() <= 0.05, "{what}: metric {i} = {} vs {}", m[i], paper[i]);
        }
        if actions == "sampled" {
            assert!((m[3] / paper[3] - 1.0).abs() <= 0.2, "{what}: smoothness {}", m[3]);
        }
        eprintln!("{what}: swing-up {:.3} s, hand-over {h:.3} s, switches {}, metrics {m:.3?}", r.swingup, r.switches);
    }
}

/// Acrobot: the seed paper reports success and a 2.06 s swing-up, but with an earlier policy —
/// the reference's leaderboard archive was fine-tuned from it in November 2023,
/// after the paper. With the archived policy dpbench swings up in ~1.81 s; the test asserts
/// success, balance in LQR to the end, a single (one-way) hand-over before the swing-up time,
/// and a swing-up time within 1.5–2.5 s (the paper's 2.06 s ± 0.45 s).
#[test]
fn acrobot_reference_policy_swings_up_and_balances() {
    let Some(dir) = reference_data("acrobot_reference_policy_swings_up_and_balances") else { return };
    for (actions, seed) in [("deterministic", 0), ("sampled", 1), ("sampled", 2)] {
        let r = reference_run(&dir, Robot::Acrobot, actions, seed);
        let what = format!("acrobot {actions} seed {seed}");
        assert!(r.success_v1 && r.up_at_end && r.lqr_at_end, "{what}: swings up and stays up in LQR");
        assert!((1.5..=2.5).contains(&r.swingup), "{what}: swing-up {}", r.swingup);
        let h = r.handover.expect("hands over");
        assert!(h > 1.0 && h < r.swingup + 0.5, "{what}: hand-over at {h} s, swing-up {}", r.swingup);
        assert_eq!(r.switches, 1, "{what}: one-way");
        eprintln!("{what}: swing-up {:.3} s, hand-over {h:.3} s, metrics {:.3?}", r.swingup, metrics(&r.trace));
    }
}

/// `rho_file`: the output of `dpbench roa` on the same LQR stage supplies ρ and its source; an
/// output for another S is refused.
#[test]
fn rho_from_a_dpbench_roa_file() {
    let dir = tempdir();
    let lqr_file = dir.path().join("lqr.toml");
    std::fs::write(
        &lqr_file,
        format!("type = \"lqr\"\nrobots = [\"pendubot\"]\n{}", lqr_table(Robot::Pendubot).replace("[lqr]\n", "")),
    )
    .unwrap();
    let roa = dir.path().join("roa.toml");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_dpbench"))
        .args([
            "roa",
            "--controller",
            lqr_file.to_str().unwrap(),
            "--samples",
            "20",
            "--t-final",
            "2",
            "--out",
            roa.to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    let rho = read_table(&roa).unwrap()["rho"].as_float().unwrap();
    let (_d, spec) = synthetic(
        Robot::Pendubot,
        &format!("rho_file = {:?}\n{}", roa.display().to_string(), lqr_table(Robot::Pendubot)),
    );
    let spec = spec.unwrap();
    assert_eq!(spec.rho, rho);
    assert!(
        spec.rho_source.starts_with("dpbench roa output") && spec.rho_source.contains("--samples 20"),
        "{}",
        spec.rho_source
    );
    let other = format!("rho_file = {:?}\n[lqr]\nQ = [1, 1, 1, 1]\nR = 0.82\n", roa.display().to_string());
    let e = synthetic(Robot::Pendubot, &other).1.unwrap_err();
    assert!(e.contains("key `rho_file`") && e.contains("is not the [lqr] stage's"), "{e}");
    let both = format!("rho_file = \"roa.toml\"\nrho = 0.1\nrho_source = \"x\"\n{}", lqr_table(Robot::Pendubot));
    assert!(synthetic(Robot::Pendubot, &both).1.unwrap_err().contains("either `rho_file` or `rho`"));
    let missing = format!("rho_file = \"nowhere.toml\"\n{}", lqr_table(Robot::Pendubot));
    assert!(synthetic(Robot::Pendubot, &missing).1.unwrap_err().contains("cannot read"));
}

/// A `rho_file`'s `rho` may be an integer (taken as a float); a non-number is refused, as is a
/// non-finite `rho` in the controller file itself.
#[test]
fn rho_file_accepts_an_integer_and_rho_must_be_finite() {
    let lqr = lqr_table(Robot::Pendubot);
    let s = synthetic(Robot::Pendubot, lqr).1.unwrap().lqr.s;
    let rows: Vec<String> =
        (0..4).map(|i| format!("[{:?}, {:?}, {:?}, {:?}]", s[(i, 0)], s[(i, 1)], s[(i, 2)], s[(i, 3)])).collect();
    let dir = tempdir();
    let roa = dir.path().join("roa.toml");
    for (value, expect) in [("1", Ok(1.0)), ("0.5", Ok(0.5)), ("\"one\"", Err("key `rho`: missing or not a number"))] {
        std::fs::write(&roa, format!("rho = {value}\ncommand = \"by hand\"\nS = [{}]\n", rows.join(", "))).unwrap();
        let spec = synthetic(Robot::Pendubot, &format!("rho_file = {:?}\n{lqr}", roa.display().to_string())).1;
        match expect {
            Ok(rho) => assert_eq!(spec.unwrap().rho, rho),
            Err(e) => {
                let err = spec.unwrap_err();
                assert!(err.contains(e) && err.contains("roa.toml"), "{err}");
            }
        }
    }
    for rho in ["inf", "nan", "0"] {
        let e = synthetic(Robot::Pendubot, &format!("rho = {rho}\nrho_source = \"x\"\n{lqr}")).1.unwrap_err();
        assert!(e.contains("sac_lqr.toml: key `rho`: expected a"), "rho = {rho}: {e}");
    }
}

/// End to end through `dpbench simulate`: the README's "For SB3 users" file shape, pointing at the
/// reference's pendubot policy, swings up (printed v1 success and swing-up time 0.65 ± 0.02 s).
#[test]
fn simulate_cli_runs_a_sac_lqr_file() {
    let Some(dir) = reference_data("simulate_cli_runs_a_sac_lqr_file") else { return };
    let tmp = tempdir();
    let policy = dir.join("pendubot_design_A.0_model_2.0_sac_policy.safetensors");
    let body = format!("robots = [\"pendubot\"]\nactions = \"sampled\"\n{}", lqr_table(Robot::Pendubot));
    let file = sac_lqr_file(tmp.path(), &policy, &body);
    let model = models::path(PENDUBOT_V1);
    let out = dpbench_command()
        .args(["simulate", "--robot", "pendubot", "--seed", "5", "--model"])
        .arg(&model)
        .arg("--controller")
        .arg(&file)
        .arg("--out")
        .arg(tmp.path().join("trace.csv"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("success v1 (any state in the goal box): true"), "{stdout}");
    let t: f64 = stdout
        .lines()
        .find_map(|l| l.strip_prefix("swing-up time: ")?.strip_suffix(" s")?.parse().ok())
        .unwrap_or_else(|| panic!("no swing-up time in {stdout}"));
    assert!((t - 0.65).abs() <= 0.02, "{t}");
}
