//! Hand-built run-table rows (`RunRow`) for scoring tests.

use dpbench::score::{Metrics, RunRow};

/// A successful nominal run of `controller` on `robot` (value NaN, indices, repetition and seed 0, no
/// failure) with the given metrics; set the other fields with struct update syntax
/// (`RunRow { criterion: …, ..run_row(…) }`).
pub(crate) fn run_row(scenario: &str, version: &str, robot: &str, controller: &str, metrics: Metrics) -> RunRow {
    RunRow {
        scenario: scenario.into(),
        version: version.into(),
        robot: robot.into(),
        controller: controller.into(),
        criterion: "nominal".into(),
        parameter: String::new(),
        value: f64::NAN,
        value_index: 0,
        repetition: 0,
        seed: 0,
        success: true,
        metrics,
        failure_reason: None,
        uptime: None,
        realai_v3: None,
        passive_impulse_nms: 0.0,
        passive_joint: dpbench::schema::PassiveRule::Clip,
        hardware: None,
    }
}
