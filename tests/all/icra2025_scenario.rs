//! The scenario keys of the ICRA 2025 board (`docs/formats.md`): `[simulation] passive_joint`, a robot's
//! own `resets_source`, `optional_controllers`, and the shipped `scenarios/icra2025.toml` (which must
//! load on a clean clone, where its imported-entries folders are empty).

use std::path::{Path, PathBuf};

use crate::common;

use common::models::{self, V3};
use common::{root, tempdir};
use dpbench::bench::{expand, Scenario};
use dpbench::model::Robot;
use dpbench::sim::{DrawParams, PassiveJoint, ResetSource};

/// A 60-s v3 scenario in `dir`: `top` after `seed` (top-level keys, then `[simulation]` keys after
/// `t_final`), then `[resets]`, then one pendubot table with `robot` lines.
fn scenario(dir: &Path, top: &str, robot: &str) -> PathBuf {
    let zero = root().join("controllers/common/zero.toml").display().to_string();
    let top = if top.contains("[simulation]") {
        top.replace("[simulation]", "[simulation]\nt_final = 60.0")
    } else {
        format!("{top}\n[simulation]\nt_final = 60.0")
    };
    let text = format!(
        "version = \"v3\"\nseed = 7\n{top}\n[resets]\n\n[[robots]]\nrobot = \"pendubot\"\nmodel = \"{}\"\ncontrollers = [\"{zero}\"]\n{robot}\n",
        models::path(V3).display(),
    );
    let path = dir.join("s.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn load_error(top: &str, robot: &str) -> String {
    let dir = tempdir();
    let e = Scenario::load(&scenario(dir.path(), top, robot)).expect_err(robot).to_string();
    assert!(e.contains("s.toml"), "file named: {e}");
    e
}

#[test]
fn the_shipped_icra2025_scenario_has_the_published_protocol() {
    let s = Scenario::load(&root().join("scenarios/icra2025.toml")).unwrap();
    assert_eq!(s.passive_joint, PassiveJoint::ReferenceV3);
    assert_eq!((s.repetitions, s.sim.t_final, s.sim.dt), (1, 60.0, 0.002));
    let draw = DrawParams::default();
    for (entry, seed) in s.robots.iter().zip([333, 777]) {
        let (source, schedule) = entry.reset_source.as_ref().unwrap();
        let expected: ResetSource = format!("numpy-seed-icra2025:{seed}").parse().unwrap();
        assert_eq!(source, &expected, "{}", entry.robot);
        assert_eq!(schedule, &expected.resolve(&draw).unwrap(), "{}", entry.robot);
        // the built-ins at least (plus whatever was imported into controllers/imported/<robot>/)
        let names: Vec<&str> = entry.controllers.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(&names[..4], ["zero", "lqr", "tvlqr_v2", "energy_lqr"], "{}", entry.robot);
    }
    assert_eq!(s.robots.iter().map(|e| e.robot).collect::<Vec<_>>(), [Robot::Acrobot, Robot::Pendubot]);
    assert_eq!(expand(&s).len(), s.robots.iter().map(|e| e.controllers.len()).sum::<usize>());
    // the physical scenario stays physical
    let physical = Scenario::load(&root().join("scenarios/simulation_v3.toml")).unwrap();
    assert_eq!(physical.passive_joint, PassiveJoint::Clip);
}

#[test]
fn passive_joint_and_robot_reset_sources_are_read_and_checked() {
    let dir = tempdir();
    let s =
        Scenario::load(&scenario(dir.path(), "repetitions = 1\n[simulation]\npassive_joint = \"clip\"", "")).unwrap();
    assert_eq!(s.passive_joint, PassiveJoint::Clip);
    assert!(s.robots[0].reset_source.is_none());
    let s = Scenario::load(&scenario(dir.path(), "repetitions = 1", "resets_source = \"numpy-seed:5\"")).unwrap();
    assert_eq!(s.passive_joint, PassiveJoint::Clip, "the default");
    let (source, schedule) = s.robots[0].reset_source.as_ref().unwrap();
    assert_eq!(source, &ResetSource::NumpySeed(5));
    assert_eq!(schedule.len(), 15);
    // a CSV is relative to the scenario file
    std::fs::write(dir.path().join("sched.csv"), "t,q1,q2\n1.0,0.5,-0.5\n").unwrap();
    let s = Scenario::load(&scenario(dir.path(), "repetitions = 1", "resets_source = \"sched.csv\"")).unwrap();
    assert_eq!(s.robots[0].reset_source.as_ref().unwrap().1.len(), 1);

    let e = load_error("[simulation]\npassive_joint = \"free\"", "");
    assert!(e.contains("simulation.passive_joint") && e.contains("`clip` or `reference-v3`"), "{e}");
    let e = load_error("repetitions = 2", "resets_source = \"numpy-seed:5\"");
    assert!(e.contains("robots[0].resets_source") && e.contains("repetitions = 1"), "{e}");
    let e = load_error("repetitions = 1", "resets_source = \"numpy-seed:x\"");
    assert!(e.contains("robots[0].resets_source"), "{e}");
    let e = load_error("repetitions = 1", "resets_source = \"missing.csv\"");
    assert!(e.contains("robots[0].resets_source") && e.contains("missing.csv"), "{e}");
}

#[test]
fn optional_controller_patterns_may_match_nothing_but_must_be_patterns() {
    let dir = tempdir();
    let s =
        Scenario::load(&scenario(dir.path(), "", "optional_controllers = [\"imported/*/controller.toml\"]")).unwrap();
    assert_eq!(s.robots[0].controllers.len(), 1);
    // a match counts like any controller
    let sub = dir.path().join("imported/one");
    std::fs::create_dir_all(&sub).unwrap();
    std::fs::write(sub.join("controller.toml"), "type = \"zero\"\n").unwrap();
    let s =
        Scenario::load(&scenario(dir.path(), "", "optional_controllers = [\"imported/*/controller.toml\"]")).unwrap();
    assert_eq!(s.robots[0].controllers.iter().map(|c| c.name.as_str()).collect::<Vec<_>>(), ["zero", "one"]);
    let e = load_error("", "optional_controllers = [\"imported/one/controller.toml\"]");
    assert!(e.contains("robots[0].optional_controllers") && e.contains("not a glob pattern"), "{e}");
}
