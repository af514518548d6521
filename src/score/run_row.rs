//! One row of the run table (`runs.parquet`) as a typed record, and the record → DataFrame
//! conversion with the columns, names and types of `docs/formats.md`.

use polars::prelude::*;

use super::{Metrics, Performance, Uptime};
use crate::schema::{run, PassiveRule, PerformanceMetric};

/// One run's result: a row of `runs.parquet`.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRow {
    /// Scenario file stem (logged experiments: the stage's name).
    pub scenario: String,
    /// Score version name (`v1`, `v2`, `v3`).
    pub version: String,
    /// `acrobot` or `pendubot`.
    pub robot: String,
    /// Controller name.
    pub controller: String,
    /// Criterion key (`nominal`, `model`, …, `resets`, `hardware`).
    pub criterion: String,
    /// Varied model parameter for `model`, else the criterion key.
    pub parameter: String,
    /// The varied value; NaN for `nominal` and `perturbation`.
    pub value: f64,
    /// Index of `value` in the criterion's grid (0 without a grid).
    pub value_index: u32,
    /// Repetition index (v3: the reset schedule; logged experiments: the index in folder order).
    pub repetition: u32,
    /// The run seed (0 for logged experiments).
    pub seed: u64,
    /// The scenario's success test.
    pub success: bool,
    /// Performance metrics and free cost of the run.
    pub metrics: Metrics,
    /// Why the run ended early (diverged, or the external controller failed); `None` otherwise.
    pub failure_reason: Option<String>,
    /// Runs with resets: uptime and counted swing-ups (`None` otherwise: null columns).
    pub uptime: Option<Uptime>,
    /// Runs with resets: the run's RealAI v3, `weight · uptime / norm` (`docs/scores.md`).
    pub realai_v3: Option<f64>,
    /// `Σ |u_cmd,passive| · dt` outside resets (N·m·s), whichever passive-joint rule applied.
    pub passive_impulse_nms: f64,
    /// The passive-joint rule (the `passive_joint` column: `clip`, `reference-v3` or `hardware`).
    pub passive_joint: PassiveRule,
    /// Logged real-robot experiments only (`None` otherwise: null columns).
    pub hardware: Option<HardwareRun>,
}

/// What a row of a logged real-robot experiment adds (`docs/hardware.md`).
#[derive(Debug, Clone, PartialEq)]
pub struct HardwareRun {
    /// The experiment's folder name (`experiment01`).
    pub experiment: String,
    /// The log's path relative to the logs folder (`mcpilco/experiment01/trajectory.csv`).
    pub source: String,
    /// The experiment's RealAI under the stage's weights.
    pub realai: f64,
}

/// The run table of `docs/formats.md` from rows, in the given row order.
pub fn runs_dataframe(rows: &[RunRow]) -> PolarsResult<DataFrame> {
    let s = |f: fn(&RunRow) -> &str| rows.iter().map(f).collect::<Vec<&str>>();
    let m = |f: fn(&Metrics) -> f64| rows.iter().map(|r| f(&r.metrics)).collect::<Vec<f64>>();
    let mut columns = vec![
        Column::new(run::SCENARIO.into(), s(|r| &r.scenario)),
        Column::new(run::VERSION.into(), s(|r| &r.version)),
        Column::new(run::ROBOT.into(), s(|r| &r.robot)),
        Column::new(run::CONTROLLER.into(), s(|r| &r.controller)),
        Column::new(run::CRITERION.into(), s(|r| &r.criterion)),
        Column::new(run::PARAMETER.into(), s(|r| &r.parameter)),
        Column::new(run::VALUE.into(), rows.iter().map(|r| r.value).collect::<Vec<f64>>()),
        Column::new(run::VALUE_INDEX.into(), rows.iter().map(|r| r.value_index).collect::<Vec<u32>>()),
        Column::new(run::REPETITION.into(), rows.iter().map(|r| r.repetition).collect::<Vec<u32>>()),
        Column::new(run::SEED.into(), rows.iter().map(|r| r.seed).collect::<Vec<u64>>()),
        Column::new(run::SUCCESS.into(), rows.iter().map(|r| r.success).collect::<Vec<bool>>()),
        Column::new(run::SWINGUP_SUCCESS.into(), rows.iter().map(|r| r.metrics.swingup_success).collect::<Vec<bool>>()),
    ];
    let performance: Vec<Performance> = rows.iter().map(|r| Performance::from(&r.metrics)).collect();
    columns.extend(
        PerformanceMetric::ALL
            .iter()
            .map(|pm| Column::new(pm.column().into(), performance.iter().map(|p| p.get(*pm)).collect::<Vec<f64>>())),
    );
    columns.extend([
        Column::new(run::COST.into(), m(|m| m.cost)),
        Column::new(
            run::FAILURE_REASON.into(),
            rows.iter().map(|r| r.failure_reason.as_deref()).collect::<Vec<Option<&str>>>(),
        ),
        Column::new(run::UPTIME_S.into(), rows.iter().map(|r| r.uptime.map(|u| u.uptime_s)).collect::<Vec<_>>()),
        Column::new(run::SWINGUPS.into(), rows.iter().map(|r| r.uptime.map(|u| u.swingups)).collect::<Vec<_>>()),
        Column::new(run::REALAI_V3.into(), rows.iter().map(|r| r.realai_v3).collect::<Vec<_>>()),
        Column::new(run::PASSIVE_IMPULSE_NMS.into(), rows.iter().map(|r| r.passive_impulse_nms).collect::<Vec<f64>>()),
        Column::new(run::PASSIVE_JOINT.into(), rows.iter().map(|r| r.passive_joint.name()).collect::<Vec<_>>()),
        Column::new(
            run::EXPERIMENT.into(),
            rows.iter().map(|r| r.hardware.as_ref().map(|h| h.experiment.as_str())).collect::<Vec<_>>(),
        ),
        Column::new(
            run::SOURCE.into(),
            rows.iter().map(|r| r.hardware.as_ref().map(|h| h.source.as_str())).collect::<Vec<_>>(),
        ),
        Column::new(run::REALAI.into(), rows.iter().map(|r| r.hardware.as_ref().map(|h| h.realai)).collect::<Vec<_>>()),
    ]);
    DataFrame::new(rows.len(), columns)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::score::runs_table::check_runs;

    #[test]
    fn the_frame_has_the_documented_columns_and_passes_the_checks() {
        let metrics = Metrics {
            swingup_success: true,
            swingup_time_s: 2.5,
            energy_j: 10.0,
            max_torque_nm: 6.0,
            integrated_torque_nms: 12.0,
            torque_cost: 30.0,
            torque_smoothness_nm: 0.1,
            velocity_cost: 100.0,
            cost: 7.0,
        };
        let row = RunRow {
            scenario: "s".into(),
            version: "v1".into(),
            robot: "acrobot".into(),
            controller: "lqr".into(),
            criterion: "nominal".into(),
            parameter: "nominal".into(),
            value: f64::NAN,
            value_index: 0,
            repetition: 0,
            seed: u64::MAX,
            success: true,
            metrics,
            failure_reason: None,
            uptime: None,
            realai_v3: None,
            passive_impulse_nms: 0.0,
            passive_joint: PassiveRule::Clip,
            hardware: None,
        };
        let v3 = RunRow {
            uptime: Some(Uptime { uptime_s: 12.5, swingups: 3 }),
            realai_v3: Some(12.5 / 60.0),
            passive_impulse_nms: 0.25,
            ..row.clone()
        };
        let df = runs_dataframe(&[row.clone(), RunRow { failure_reason: Some("blow-up".into()), ..row }, v3]).unwrap();
        let names: Vec<&str> = df.get_column_names().iter().map(|c| c.as_str()).collect();
        assert_eq!(names, crate::schema::RUN_COLUMNS.iter().map(|c| c.name).collect::<Vec<_>>());
        assert_eq!(df.height(), 3);
        check_runs(&df).unwrap();
        assert_eq!(df.column("uptime_s").unwrap().null_count(), 2);
        assert_eq!(df.column("swingups").unwrap().u32().unwrap().get(2), Some(3));
        assert_eq!(df.column("realai_v3").unwrap().f64().unwrap().get(2), Some(12.5 / 60.0));
        assert_eq!(df.column("seed").unwrap().u64().unwrap().get(0), Some(u64::MAX));
        assert_eq!(df.column("failure_reason").unwrap().null_count(), 2);
        assert_eq!(df.column("torque_cost_n2m2s").unwrap().f64().unwrap().get(1), Some(30.0));
        assert_eq!(df.column("passive_impulse_nms").unwrap().f64().unwrap().get(2), Some(0.25));
    }

    #[test]
    fn a_parquet_round_trip_keeps_the_types_the_scorer_checks() {
        let mut df = crate::score::testing::runs(vec![
            crate::score::testing::run("lqr", "nominal", "nominal", 0, 0, true),
            crate::score::testing::run("lqr", "delay", "delay", 3, 0, false),
        ]);
        let mut bytes = Vec::new();
        ParquetWriter::new(&mut bytes).finish(&mut df).unwrap();
        let back = ParquetReader::new(std::io::Cursor::new(bytes)).finish().unwrap();
        check_runs(&back).unwrap();
        assert!(back.equals_missing(&df));
    }
}
