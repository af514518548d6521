//! Controller metadata for the report, shared by `dpbench run` and `dpbench score`.

use dpbench::bench::Scenario;
use dpbench::report::{ControllerInfo, ControllerInfos};

/// Username and description of every controller of a scenario.
pub fn controller_infos(s: &Scenario) -> ControllerInfos {
    s.robots
        .iter()
        .flat_map(|r| &r.controllers)
        .map(|c| (c.name.clone(), ControllerInfo { username: c.username.clone(), description: c.description.clone() }))
        .collect()
}
