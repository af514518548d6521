//! Controller metadata and the site's report description (rules, robot geometry) of a scenario's
//! report, shared by `dpbench run`, `dpbench score` and the Python package's `run`.

use crate::bench::Scenario;
use crate::report::site::{ReportMeta, RobotMeta};
use crate::report::{ControllerInfo, ControllerInfos};

/// Username and description of every controller of a scenario, by name and by `robot/name` (the
/// files of one name may differ per robot).
pub fn controller_infos(s: &Scenario) -> ControllerInfos {
    s.robots
        .iter()
        .flat_map(|r| r.controllers.iter().map(move |c| (r.robot.name(), c)))
        .flat_map(|(robot, c)| {
            let info = ControllerInfo {
                username: c.username.clone(),
                description: c.description.clone(),
                ..Default::default()
            };
            [(c.name.clone(), info.clone()), (format!("{robot}/{}", c.name), info)]
        })
        .collect()
}

/// What the board page says about how a scenario is measured, and the robots' geometry for the
/// animation; `None` (from `dpbench score` without `--scenario`) says the scenario is unknown.
pub fn report_meta(s: Option<&Scenario>) -> ReportMeta {
    let Some(s) = s else {
        return ReportMeta { rules: ReportMeta::unknown_scenario_rules(), ..Default::default() };
    };
    let rule = |name: &str, text: String| [name.to_string(), text];
    let mut rules =
        vec![rule("Scenario file", s.path.display().to_string()), rule("Score version", s.version.name().into())];
    for r in &s.robots {
        let m = &r.model;
        rules.push(rule(
            &format!("Model ({})", r.robot.name()),
            format!(
                "{}: m1 {} kg, m2 {} kg, l1 {} m, l2 {} m, r1 {} m, r2 {} m, I1 {}, I2 {} kg·m², b1 {}, b2 {}, cf1 {}, cf2 {}, Ir {}, gr {}, g {} m/s², torque limits {} and {} N·m",
                r.model_path.display(), m.m1, m.m2, m.l1, m.l2, m.r1, m.r2, m.I1, m.I2, m.b1, m.b2, m.cf1, m.cf2, m.Ir, m.gr, m.g, m.tl1, m.tl2
            ),
        ));
    }
    let c = &s.sim;
    rules.push(rule("Integrator", c.integrator.name().to_string()));
    rules.push(rule("dt", format!("{} s", c.dt)));
    rules.push(rule("t_final", format!("{} s (from t0 = {} s)", c.t_final, c.t0)));
    rules.push(rule(
        "Start",
        format!("x0 = [{}, {}, {}, {}] (q1, q2 rad; dq1, dq2 rad/s)", c.x0[0], c.x0[1], c.x0[2], c.x0[3]),
    ));
    rules.push(rule("Seed", s.seed.to_string()));
    let t = &s.success;
    rules.push(rule(
        "Success test",
        format!(
            "{:?}: |x − goal| ≤ eps component-wise, goal [{}, {}, {}, {}], eps {:?}",
            t.check, t.goal[0], t.goal[1], t.goal[2], t.goal[3], t.eps
        ),
    ));
    // the criteria and their grids as the scenario file writes them
    let table = std::fs::read_to_string(&s.path).ok().and_then(|text| text.parse::<toml::Table>().ok());
    if let Some(criteria) = table.as_ref().and_then(|t| t.get("criteria")).and_then(|c| c.as_table()) {
        for (key, value) in criteria {
            rules.push(rule(&format!("Criterion {key}"), value.to_string()));
        }
    }
    if let Some(reps) = table.as_ref().and_then(|t| t.get("repetitions")) {
        rules.push(rule("Repetitions", reps.to_string()));
    }
    let robots = s
        .robots
        .iter()
        .map(|r| {
            let joint = r.robot.actuated_joint() + 1;
            RobotMeta {
                robot: r.robot.name().to_string(),
                model: r.model_path.display().to_string(),
                l1: r.model.l1,
                l2: r.model.l2,
                torque_limit: if joint == 1 { r.model.tl1 } else { r.model.tl2 },
                actuated_joint: joint,
                ..Default::default()
            }
        })
        .collect();
    ReportMeta { source: s.path.display().to_string(), rules, robots, ..Default::default() }
}
