//! Scenario expansion exactly as the reference (the criteria and grids of docs/formats.md, "Scenario
//! files"), seeds and the runner's independence of thread count.

use std::collections::BTreeMap;

use crate::common;

use common::models::{self, ACROBOT_V1, PENDUBOT_V1};
use common::{fixture, tempdir};
use dpbench::bench::{expand, filter, run_plan, CriterionKind, Only, Scenario};

fn counts(s: &Scenario) -> BTreeMap<(usize, &'static str), usize> {
    let mut m = BTreeMap::new();
    for r in expand(s) {
        *m.entry((r.robot, r.criterion.key())).or_insert(0) += 1;
    }
    m
}

#[test]
fn v1_expands_to_672_runs_plus_nominal_per_robot_and_controller() {
    let s = Scenario::load(&fixture("scenarios/robustness_v1_zero.toml")).unwrap();
    let plan = expand(&s);
    assert_eq!(plan.len(), 2 * (672 + 1));
    let c = counts(&s);
    for robot in 0..2 {
        assert_eq!(c[&(robot, "nominal")], 1);
        assert_eq!(c[&(robot, "model")], 210);
        assert_eq!(c[&(robot, "measurement_noise")], 210);
        assert_eq!(c[&(robot, "u_noise")], 210);
        assert_eq!(c[&(robot, "u_responsiveness")], 21);
        assert_eq!(c[&(robot, "delay")], 21);
        assert!(!c.contains_key(&(robot, "perturbation")));
    }
    // the pendubot's m1·r1 grid (a `relative` grid, docs/formats.md): 0.12586063840706352 … 0.20976773067843923, nominal at index 10
    let m1r1: Vec<f64> = plan.iter().filter(|r| r.robot == 0 && &*r.parameter == "m1r1").map(|r| r.value).collect();
    assert_eq!(m1r1.len(), 21);
    assert!((m1r1[0] - 0.12586063840706352).abs() < 1e-16 && (m1r1[20] - 0.20976773067843923).abs() < 1e-16);
    assert_eq!(m1r1[10], 0.5593806151425046 * 0.3);
    // the acrobot's I2 grid: 0.04040859722223816 … 0.0673476620370636
    let i2: Vec<f64> = plan.iter().filter(|r| r.robot == 1 && &*r.parameter == "I2").map(|r| r.value).collect();
    assert!((i2[0] - 0.04040859722223816).abs() < 1e-16 && (i2[20] - 0.0673476620370636).abs() < 1e-16);
    // order: Ir, m1r1, I1, b1, cf1, m2r2, m2, I2, b2, cf2 within the model criterion
    let mut order: Vec<&str> = Vec::new();
    for r in plan.iter().filter(|r| r.robot == 0 && r.criterion == CriterionKind::Model) {
        if order.last() != Some(&&*r.parameter) {
            order.push(&r.parameter);
        }
    }
    assert_eq!(order, ["Ir", "m1r1", "I1", "b1", "cf1", "m2r2", "m2", "I2", "b2", "cf2"]);
}

#[test]
fn v2_expands_to_722_runs_plus_nominal() {
    let s = Scenario::load(&fixture("scenarios/robustness_v2_zero.toml")).unwrap();
    assert_eq!(expand(&s).len(), 2 * (722 + 1));
    assert_eq!(counts(&s)[&(0, "perturbation")], 50);
    // v2 m1·r1 range on design C.1 (a `relative` grid, docs/formats.md): 0.07851903453465406 … 0.13086505755775676
    let v: Vec<f64> = expand(&s).iter().filter(|r| r.robot == 0 && &*r.parameter == "m1r1").map(|r| r.value).collect();
    assert!((v[0] - 0.07851903453465406).abs() < 1e-16 && (v[20] - 0.13086505755775676).abs() < 1e-16);
}

#[test]
fn seeds_are_unique_per_run_identity_and_shared_across_controllers() {
    let s = Scenario::load(&fixture("scenarios/robustness_v2_zero.toml")).unwrap();
    let plan = expand(&s);
    let mut seen = std::collections::HashSet::new();
    for r in &plan {
        assert!(seen.insert(r.seed), "duplicate seed for {r:?}");
    }
    // the same identity gives the same seed whatever the plan around it
    let only: Vec<Only> = vec!["criterion=u_noise".parse().unwrap(), "robot=acrobot".parse().unwrap()];
    let sub = filter(expand(&s), &s, &only);
    assert_eq!(sub.len(), 210);
    for r in &sub {
        assert!(plan.iter().any(|p| p == r));
    }
}

#[test]
fn rows_are_identical_for_one_and_two_threads() {
    let s = Scenario::load(&fixture("scenarios/robustness_v2_zero.toml")).unwrap();
    let only: Vec<Only> =
        vec!["criterion=measurement_noise".parse().unwrap(), "criterion=perturbation".parse().unwrap()];
    let plan = filter(expand(&s), &s, &only);
    let one = run_plan(&s, &plan, 1).unwrap();
    let two = run_plan(&s, &plan, 2).unwrap();
    // compare bit patterns (NaN values of perturbation rows compare unequal otherwise), without timings
    let key = |v: &[dpbench::score::RunRow]| v.iter().map(|r| format!("{r:?}")).collect::<Vec<_>>();
    assert!(key(&one.rows) == key(&two.rows), "1 and 2 threads give different rows");
    assert_eq!(one.rows.len(), 2 * (210 + 50));
}

/// `controllers/submissions/*/controller.toml`-style globs: each folder is a controller named after
/// it, and a submission whose `robots` leaves out a robot is skipped for that robot (a named file
/// that does not support the robot stays an error).
#[test]
fn a_glob_takes_the_submissions_that_support_each_robot() {
    let dir = tempdir();
    for (name, robots) in
        [("only_acrobot", "robots = [\"acrobot\"]\n"), ("both", ""), ("only_pendubot", "robots = [\"pendubot\"]\n")]
    {
        std::fs::create_dir_all(dir.path().join("subs").join(name)).unwrap();
        std::fs::write(
            dir.path().join("subs").join(name).join("controller.toml"),
            format!("type = \"zero\"\n{robots}"),
        )
        .unwrap();
    }
    let robot = |robot: &str, model: &str, controllers: &str| {
        format!(
            "[[robots]]\nrobot = \"{robot}\"\nmodel = \"{}\"\ncontrollers = [{controllers}]\n",
            models::path(model).display()
        )
    };
    let text = format!(
        "version = \"v1\"\nseed = 1\n{}{}",
        robot("pendubot", PENDUBOT_V1, "\"subs/*/controller.toml\""),
        robot("acrobot", ACROBOT_V1, "\"subs/*/controller.toml\"")
    );
    let path = dir.path().join("s.toml");
    std::fs::write(&path, &text).unwrap();
    let s = Scenario::load(&path).unwrap();
    let names = |i: usize| s.robots[i].controllers.iter().map(|c| c.name.as_str()).collect::<Vec<_>>();
    assert_eq!(names(0), ["both", "only_pendubot"]);
    assert_eq!(names(1), ["both", "only_acrobot"]);
    let named = format!(
        "version = \"v1\"\nseed = 1\n{}",
        robot("pendubot", PENDUBOT_V1, "\"subs/only_acrobot/controller.toml\"")
    );
    std::fs::write(&path, named).unwrap();
    let err = Scenario::load(&path).unwrap_err().to_string();
    assert!(err.contains("robots") && err.contains("does not support the pendubot"), "{err}");
    // a misspelt robot is an error, not a submission silently left out of both robots' tables
    std::fs::write(dir.path().join("subs/both/controller.toml"), "type = \"zero\"\nrobots = [\"acrobat\"]\n").unwrap();
    std::fs::write(&path, text).unwrap();
    let err = Scenario::load(&path).unwrap_err().to_string();
    assert!(err.contains("subs/both/controller.toml") && err.contains("robots") && err.contains("acrobat"), "{err}");
}
