//! `runs.parquet`, `traces.parquet`, `timings.parquet` (docs/formats.md).

use std::path::Path;

use polars::prelude::*;

use super::{trace_dataframe, write_atomic_with};
use crate::bench::{RunRecord, Scenario};

/// The run table: one row per run, nothing timing-dependent.
pub fn runs_dataframe(s: &Scenario, records: &[RunRecord]) -> PolarsResult<DataFrame> {
    let n = records.len();
    let strs = |f: &dyn Fn(&RunRecord) -> String| records.iter().map(f).collect::<Vec<String>>();
    let f64s = |f: &dyn Fn(&RunRecord) -> f64| records.iter().map(f).collect::<Vec<f64>>();
    let u32s = |f: &dyn Fn(&RunRecord) -> u32| records.iter().map(f).collect::<Vec<u32>>();
    let bools = |f: &dyn Fn(&RunRecord) -> bool| records.iter().map(f).collect::<Vec<bool>>();
    let columns = vec![
        Column::new("scenario".into(), vec![s.name.clone(); n]),
        Column::new("version".into(), vec![s.version.key().to_string(); n]),
        Column::new("robot".into(), strs(&|r| r.robot.name().to_string())),
        Column::new("controller".into(), strs(&|r| r.controller.to_string())),
        Column::new("criterion".into(), strs(&|r| r.criterion.key().to_string())),
        Column::new("parameter".into(), strs(&|r| r.parameter.to_string())),
        Column::new("value".into(), f64s(&|r| r.value)),
        Column::new("value_index".into(), u32s(&|r| r.value_index as u32)),
        Column::new("repetition".into(), u32s(&|r| r.repetition as u32)),
        Column::new("seed".into(), records.iter().map(|r| r.seed).collect::<Vec<u64>>()),
        Column::new("success".into(), bools(&|r| r.success)),
        Column::new("swingup_success".into(), bools(&|r| r.metrics.swingup_success)),
        Column::new("swingup_time_s".into(), f64s(&|r| r.metrics.swingup_time_s)),
        Column::new("energy_j".into(), f64s(&|r| r.metrics.energy_j)),
        Column::new("max_torque_nm".into(), f64s(&|r| r.metrics.max_torque_nm)),
        Column::new("integrated_torque_nms".into(), f64s(&|r| r.metrics.integrated_torque_nms)),
        Column::new("torque_cost_n2m2s".into(), f64s(&|r| r.metrics.torque_cost)),
        Column::new("torque_smoothness_nm".into(), f64s(&|r| r.metrics.torque_smoothness_nm)),
        Column::new("velocity_cost_rad2_s".into(), f64s(&|r| r.metrics.velocity_cost)),
        Column::new("cost".into(), f64s(&|r| r.metrics.cost)),
        Column::new("failure_reason".into(), records.iter().map(|r| r.failure_reason.clone()).collect::<Vec<Option<String>>>()),
    ];
    DataFrame::new(n, columns)
}

/// Wall times per run.
pub fn timings_dataframe(records: &[RunRecord]) -> PolarsResult<DataFrame> {
    let n = records.len();
    DataFrame::new(
        n,
        vec![
            Column::new("robot".into(), records.iter().map(|r| r.robot.name()).collect::<Vec<_>>()),
            Column::new("controller".into(), records.iter().map(|r| r.controller.to_string()).collect::<Vec<_>>()),
            Column::new("criterion".into(), records.iter().map(|r| r.criterion.key()).collect::<Vec<_>>()),
            Column::new("parameter".into(), records.iter().map(|r| r.parameter.to_string()).collect::<Vec<_>>()),
            Column::new("value_index".into(), records.iter().map(|r| r.value_index as u32).collect::<Vec<_>>()),
            Column::new("repetition".into(), records.iter().map(|r| r.repetition as u32).collect::<Vec<_>>()),
            Column::new("wall_time_s".into(), records.iter().map(|r| r.wall_time_s).collect::<Vec<_>>()),
        ],
    )
}

/// The nominal traces, stacked, with `robot` and `controller` columns first.
pub fn traces_dataframe(s: &Scenario, traces: &[(usize, usize, crate::sim::Trace)]) -> PolarsResult<DataFrame> {
    let mut frames = Vec::new();
    for (ri, ci, trace) in traces {
        let entry = &s.robots[*ri];
        let df = trace_dataframe(trace)?;
        let n = df.height();
        let mut cols = vec![
            Column::new("robot".into(), vec![entry.robot.name(); n]),
            Column::new("controller".into(), vec![entry.controllers[*ci].name.clone(); n]),
        ];
        cols.extend(df.columns().iter().cloned());
        frames.push(DataFrame::new(n, cols)?);
    }
    let mut iter = frames.into_iter();
    let Some(mut all) = iter.next() else {
        return DataFrame::new(0, vec![]);
    };
    for f in iter {
        all.vstack_mut(&f)?;
    }
    Ok(all)
}

/// Write a frame as Parquet, atomically.
pub fn write_parquet(df: &mut DataFrame, path: &Path) -> anyhow::Result<()> {
    write_atomic_with(path, |f| {
        ParquetWriter::new(f).finish(df)?;
        Ok(())
    })
}

/// Read a Parquet file.
pub fn read_parquet(path: &Path) -> anyhow::Result<DataFrame> {
    use anyhow::Context;
    let file = std::fs::File::open(path).with_context(|| format!("{}: cannot open", path.display()))?;
    ParquetReader::new(file).finish().map_err(|e| anyhow::anyhow!("{}: not a readable Parquet file: {e}", path.display()))
}
