//! Controller metadata for the report, shared by `dpbench run` and `dpbench score`.

use dpbench::bench::Scenario;
use dpbench::report::{ControllerInfo, ControllerInfos};

/// Username and description of every controller of a scenario, by name and by `robot/name` (the
/// files of one name may differ per robot).
pub fn controller_infos(s: &Scenario) -> ControllerInfos {
    s.robots
        .iter()
        .flat_map(|r| r.controllers.iter().map(move |c| (r.robot.name(), c)))
        .flat_map(|(robot, c)| {
            let info = ControllerInfo { username: c.username.clone(), description: c.description.clone() };
            [(c.name.clone(), info.clone()), (format!("{robot}/{}", c.name), info)]
        })
        .collect()
}
