//! Hand-built run tables for unit tests.

use polars::prelude::DataFrame;

use super::{runs_dataframe, Metrics, RunRow};
use crate::schema::CriterionKind;

/// Metrics of a run that swung up at `t` s (`f64::INFINITY` = no swing-up).
pub(crate) fn metrics(swingup_time_s: f64) -> Metrics {
    Metrics {
        swingup_success: swingup_time_s.is_finite(),
        swingup_time_s,
        energy_j: 10.0,
        max_torque_nm: 5.0,
        integrated_torque_nms: 8.0,
        torque_cost: 2.0,
        torque_smoothness_nm: 0.02,
        velocity_cost: 100.0,
        cost: 3.0,
    }
}

/// An acrobot v1 run of scenario `test`.
pub(crate) fn run(
    controller: &str,
    criterion: &str,
    parameter: &str,
    value_index: u32,
    repetition: u32,
    success: bool,
) -> RunRow {
    RunRow {
        scenario: "test".into(),
        version: "v1".into(),
        robot: "acrobot".into(),
        controller: controller.into(),
        criterion: criterion.into(),
        parameter: parameter.into(),
        value: match CriterionKind::from_key(criterion) {
            Some(CriterionKind::Nominal | CriterionKind::Perturbation) => f64::NAN,
            _ => value_index as f64 * 0.1,
        },
        value_index,
        repetition,
        seed: 17,
        success,
        metrics: metrics(if success { 3.0 } else { f64::INFINITY }),
        failure_reason: None,
        uptime: None,
        realai_v3: None,
        passive_impulse_nms: 0.0,
        passive_joint: crate::schema::PassiveRule::Clip,
        hardware: None,
    }
}

/// A v3 run of scenario `test`: schedule `repetition` of `robot` and `controller`, `uptime_s` s up
/// (RealAI v3 = uptime / 60), `swingups` counted swing-ups.
pub(crate) fn v3_run(robot: &str, controller: &str, repetition: u32, uptime_s: f64, swingups: u32) -> RunRow {
    RunRow {
        version: "v3".into(),
        robot: robot.into(),
        criterion: "resets".into(),
        parameter: "resets".into(),
        value: f64::NAN,
        value_index: 0,
        success: swingups > 0,
        uptime: Some(super::Uptime { uptime_s, swingups }),
        realai_v3: Some(uptime_s / 60.0),
        ..run(controller, "nominal", "nominal", 0, repetition, swingups > 0)
    }
}

pub(crate) fn runs(rows: Vec<RunRow>) -> DataFrame {
    runs_dataframe(&rows).unwrap()
}
