//! `dpbench trajopt`, `dpbench roa` and `dpbench plot` end to end (the real binary).

use crate::common;

use common::models::{self, PENDUBOT_V1};
use common::{dpbench, ok, tempdir};

const SMALL: &str = "robot = \"pendubot\"\nmodel = \"MODEL\"\ntorque_limit = 5.0\ndt = 0.01\nN = 151\n\
    sCu = 0.1\nsCp = [1.0, 1.0]\nsCv = [0.1, 0.1]\nfCp = [1000.0, 1000.0]\nfCv = [100.0, 100.0]\nmax_iter = 60\nregu_init = 1.0\n";

#[test]
fn trajopt_writes_a_reproducible_trajectory_with_provenance() {
    let dir = tempdir();
    let model = models::path(PENDUBOT_V1);
    let cfg = dir.path().join("small.toml");
    std::fs::write(&cfg, SMALL.replace("MODEL", model.to_str().unwrap())).unwrap();
    let out = dir.path().join("traj.csv");
    let stdout =
        ok(&dpbench(&["trajopt", "--config", cfg.to_str().unwrap(), "--seed", "3", "--out", out.to_str().unwrap()]));
    assert!(stdout.contains("final state error"), "{stdout}");
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.starts_with("time,pos1,pos2,vel1,vel2,tau1,tau2,K11,K12,K13,K14,K21,K22,K23,K24,k1,k2\n"));
    assert_eq!(text.lines().count(), 1 + 151);
    let traj = dpbench::control::Trajectory::load(&out).unwrap();
    assert!(traj.u.iter().all(|u| u[0].abs() <= 5.0 && u[1] == 0.0));
    let prov: toml::Table = std::fs::read_to_string(dir.path().join("traj.provenance.toml")).unwrap().parse().unwrap();
    for key in [
        "command",
        "config",
        "config_text",
        "dpbench_version",
        "iterations",
        "final_cost",
        "final_state_error",
        "wall_time_s",
    ] {
        assert!(prov.contains_key(key), "provenance lacks {key}");
    }
    assert_eq!(prov["seed"].as_integer(), Some(3));
    // same config and seed: the same bytes
    let again = dir.path().join("again.csv");
    ok(&dpbench(&["trajopt", "--config", cfg.to_str().unwrap(), "--seed", "3", "--out", again.to_str().unwrap()]));
    assert_eq!(std::fs::read(&again).unwrap(), text.as_bytes());
    // a bad key: one line naming the file and the key
    std::fs::write(&cfg, SMALL.replace("MODEL", model.to_str().unwrap()).replace("N = 151", "N = 151\nhorizon = 3"))
        .unwrap();
    let o = dpbench(&["trajopt", "--config", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("small.toml: key `horizon`: unknown key"), "{err}");
}

#[test]
fn roa_writes_rho_with_provenance() {
    let dir = tempdir();
    let out = dir.path().join("roa.toml");
    let stdout = ok(&dpbench(&[
        "roa",
        "--controller",
        "controllers/acrobot/lqr.toml",
        "--samples",
        "200",
        "--seed",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(stdout.starts_with("rho: "), "{stdout}");
    let t: toml::Table = std::fs::read_to_string(&out).unwrap().parse().unwrap();
    let rho = t["rho"].as_float().unwrap();
    assert!(rho > 0.0 && rho <= t["rho_hi"].as_float().unwrap());
    assert_eq!(t["robot"].as_str(), Some("acrobot"));
    assert_eq!(t["samples"].as_integer(), Some(200));
    let o = dpbench(&[
        "roa",
        "--controller",
        "controllers/common/zero.toml",
        "--robot",
        "acrobot",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("expected an `lqr` controller"));
}

#[test]
fn plot_draws_an_svg() {
    let dir = tempdir();
    let trace = dir.path().join("trace.csv");
    let model = "scenarios/models/design_C.0_model_3.0_leaderboard.toml";
    ok(&dpbench(&[
        "simulate",
        "--model",
        model,
        "--robot",
        "acrobot",
        "--controller",
        "controllers/acrobot/tvlqr.toml",
        "--out",
        trace.to_str().unwrap(),
    ]));
    let svg = dir.path().join("trace.svg");
    ok(&dpbench(&[
        "plot",
        trace.to_str().unwrap(),
        "--out",
        svg.to_str().unwrap(),
        "--model",
        model,
        "--torque-limit",
        "6",
    ]));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.contains("time [s]") && text.contains("swing-up (height)"));
    let o = dpbench(&["plot", "Cargo.toml", "--out", svg.to_str().unwrap()]);
    assert!(!o.status.success());
}
