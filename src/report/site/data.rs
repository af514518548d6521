//! The site's data files of a report directory (`docs/site.md`): per robot and controller its
//! rows of `runs.parquet` (CSV and Parquet) and its nominal trace in the reference's trajectory CSV
//! columns, and the downsampled trace the animation plays (embedded in the controller page).

use std::fmt::Write;
use std::path::Path;

use polars::prelude::*;
use serde::Serialize;

use crate::report::leaderboard::file_safe;
use crate::report::{write_file, write_parquet, ReportError};
use crate::schema::run;
use crate::score::rows_where;

type Result<T> = std::result::Result<T, ReportError>;

/// The reference's trajectory CSV header (`time,pos1,pos2,vel1,vel2,tau1,tau2`).
pub const TRAJECTORY_HEADER: &str = "time,pos1,pos2,vel1,vel2,tau1,tau2";

/// Animation frames per second of simulated time (the trace is downsampled to about this).
const ANIMATION_HZ: f64 = 50.0;

/// File names of a controller's downloads, relative to the report directory.
pub fn runs_csv_file(robot: &str, controller: &str) -> String {
    format!("data/{robot}_{}_runs.csv", file_safe(controller))
}
/// `data/<robot>_<controller>_runs.parquet`: the controller's rows of `runs.parquet`.
pub fn runs_parquet_file(robot: &str, controller: &str) -> String {
    format!("data/{robot}_{}_runs.parquet", file_safe(controller))
}
/// `data/<robot>_<controller>_trajectory.csv`: its nominal trace in the reference's trajectory CSV columns.
pub fn trajectory_file(robot: &str, controller: &str) -> String {
    format!("data/{robot}_{}_trajectory.csv", file_safe(controller))
}

/// One nominal trace: true state, applied torque, and the optional `reset` flag per row.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct NominalTrace {
    /// Robot key of the trace.
    pub robot: String,
    /// Controller of the trace.
    pub controller: String,
    /// Time of each row (s).
    pub t: Vec<f64>,
    /// `[q1, q2, dq1, dq2]` per row.
    pub x: Vec<[f64; 4]>,
    /// `[u1, u2]` per row; the final row (no torque applied after it) repeats the one before.
    pub u: Vec<[f64; 2]>,
    /// Present when the traces have a `reset` column (simulation v3).
    pub reset: Option<Vec<bool>>,
}

/// The stacked `traces.parquet` frame split per robot and controller, in row order.
pub fn nominal_traces(df: &DataFrame) -> Result<Vec<NominalTrace>> {
    if df.height() == 0 {
        return Ok(Vec::new());
    }
    let robots = df.column(run::ROBOT)?.str()?.clone();
    let controllers = df.column(run::CONTROLLER)?.str()?.clone();
    let f = |name: &str| -> Result<Float64Chunked> { Ok(df.column(name)?.cast(&DataType::Float64)?.f64()?.clone()) };
    let cols: Vec<Float64Chunked> =
        ["t", "q1", "q2", "dq1", "dq2", "u1", "u2"].iter().map(|c| f(c)).collect::<Result<_>>()?;
    let reset = match df.column("reset") {
        Ok(c) => Some(c.cast(&DataType::Float64)?.f64()?.clone()),
        Err(_) => None,
    };
    let v = |c: usize, i: usize| cols[c].get(i).unwrap_or(f64::NAN);
    let mut out: Vec<NominalTrace> = Vec::new();
    for i in 0..df.height() {
        let (robot, controller) = (robots.get(i).unwrap_or(""), controllers.get(i).unwrap_or(""));
        if out.last().is_none_or(|tr| tr.robot != robot || tr.controller != controller) {
            out.push(NominalTrace {
                robot: robot.into(),
                controller: controller.into(),
                reset: reset.as_ref().map(|_| Vec::new()),
                ..Default::default()
            });
        }
        let tr = out.last_mut().expect("pushed above");
        tr.t.push(v(0, i));
        tr.x.push([v(1, i), v(2, i), v(3, i), v(4, i)]);
        let u = [v(5, i), v(6, i)];
        let u = if u.iter().any(|x| x.is_nan()) { tr.u.last().copied().unwrap_or([0.0, 0.0]) } else { u };
        tr.u.push(u);
        if let (Some(flags), Some(col)) = (tr.reset.as_mut(), reset.as_ref()) {
            flags.push(col.get(i).is_some_and(|r| r == 1.0));
        }
    }
    Ok(out)
}

/// A number as the trajectory CSV writes it (shortest round-trip form).
fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        "nan".into()
    }
}

/// The trace in the reference's trajectory CSV columns.
pub fn trajectory_csv(tr: &NominalTrace) -> String {
    let mut out = String::with_capacity(tr.t.len() * 80);
    out.push_str(TRAJECTORY_HEADER);
    out.push('\n');
    for i in 0..tr.t.len() {
        let (x, u) = (tr.x[i], tr.u[i]);
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{}",
            num(tr.t[i]),
            num(x[0]),
            num(x[1]),
            num(x[2]),
            num(x[3]),
            num(u[0]),
            num(u[1])
        );
    }
    out
}

/// The animation's frames: the trace downsampled to about `ANIMATION_HZ`, the last row kept.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Animation {
    /// Time of each frame (s).
    pub t: Vec<f64>,
    /// Shoulder angle q1 (rad) per frame.
    pub q1: Vec<f64>,
    /// Elbow angle q2 (rad), relative to link 1, per frame.
    pub q2: Vec<f64>,
    /// Torque on the actuated joint.
    pub u: Vec<f64>,
    /// 1 while a reset (simulation v3) moves the pendulum; absent without a `reset` column.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reset: Option<Vec<u8>>,
    /// Link 1 length (m) as drawn (1 for both links when the model's are unknown).
    pub l1: f64,
    /// Link 2 length (m) as drawn.
    pub l2: f64,
    /// Torque of a full indicator (N·m).
    pub umax: f64,
    /// Actuated joint, 1 or 2.
    pub joint: usize,
}

/// Round to 4 decimals (the animation needs no more; keeps the page small).
fn r4(x: f64) -> f64 {
    if x.is_finite() {
        (x * 1e4).round() / 1e4
    } else {
        0.0
    }
}

impl Animation {
    /// Frames of `tr` for a pendulum with links `l1`, `l2` (m), actuated at `joint`.
    pub fn of(tr: &NominalTrace, l1: f64, l2: f64, joint: usize, umax: f64) -> Animation {
        let n = tr.t.len();
        let dt = if n > 1 { (tr.t[n - 1] - tr.t[0]) / (n - 1) as f64 } else { 1.0 };
        let stride = ((1.0 / ANIMATION_HZ) / dt).round().max(1.0) as usize;
        let mut rows: Vec<usize> = (0..n).step_by(stride).collect();
        if n > 0 && rows.last() != Some(&(n - 1)) {
            rows.push(n - 1);
        }
        let j = if joint == 1 { 0 } else { 1 };
        let umax = if umax > 0.0 { umax } else { tr.u.iter().map(|u| u[j].abs()).fold(0.0, f64::max).max(1e-9) };
        let (l1, l2) = if l1 > 0.0 && l2 > 0.0 { (l1, l2) } else { (1.0, 1.0) };
        Animation {
            t: rows.iter().map(|i| r4(tr.t[*i])).collect(),
            q1: rows.iter().map(|i| r4(tr.x[*i][0])).collect(),
            q2: rows.iter().map(|i| r4(tr.x[*i][1])).collect(),
            u: rows.iter().map(|i| r4(tr.u[*i][j])).collect(),
            reset: tr.reset.as_ref().map(|f| rows.iter().map(|i| u8::from(f[*i])).collect()),
            l1,
            l2,
            umax,
            joint: if joint == 1 { 1 } else { 2 },
        }
    }

    /// As JSON safe inside a `<script>` element.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_else(|_| "{}".into()).replace("</", "<\\/")
    }
}

/// A run-table value as CSV text.
fn csv_value(v: AnyValue) -> String {
    let s = match v {
        AnyValue::Null => return String::new(),
        AnyValue::String(s) => s.to_string(),
        AnyValue::StringOwned(s) => s.to_string(),
        AnyValue::Boolean(b) => b.to_string(),
        AnyValue::Float64(x) => num(x),
        AnyValue::Float32(x) => num(x as f64),
        other => other.to_string(),
    };
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s
    }
}

/// A frame as CSV (header, then one line per row).
pub(super) fn frame_csv(df: &DataFrame) -> String {
    let mut out = df.get_column_names().iter().map(|n| n.to_string()).collect::<Vec<_>>().join(",");
    out.push('\n');
    let cols = df.columns();
    for i in 0..df.height() {
        let row: Vec<String> = cols.iter().map(|c| c.get(i).map(csv_value).unwrap_or_default()).collect();
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

/// The rows of one robot and controller.
pub(super) fn controller_runs(runs: &DataFrame, robot: &str, controller: &str) -> Result<DataFrame> {
    Ok(rows_where(runs, &[(run::ROBOT, robot), (run::CONTROLLER, controller)])?)
}

/// Write a controller's runs as CSV and Parquet into `dir` (file names above).
pub(super) fn write_runs_downloads(dir: &Path, runs: &DataFrame, robot: &str, controller: &str) -> Result<[String; 2]> {
    let mut mine = controller_runs(runs, robot, controller)?;
    let csv = runs_csv_file(robot, controller);
    write_file(&dir.join(&csv), frame_csv(&mine).as_bytes())?;
    let parquet = runs_parquet_file(robot, controller);
    write_parquet(&mut mine, &dir.join(&parquet))?;
    Ok([csv, parquet])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trace(n: usize, reset: bool) -> NominalTrace {
        NominalTrace {
            robot: "acrobot".into(),
            controller: "lqr".into(),
            t: (0..n).map(|i| i as f64 * 0.002).collect(),
            x: (0..n).map(|i| [i as f64, -(i as f64), 0.0, 0.0]).collect(),
            u: (0..n).map(|i| [0.0, i as f64 / 10.0]).collect(),
            reset: reset.then(|| (0..n).map(|i| i > n / 2).collect()),
        }
    }

    #[test]
    fn trajectory_csv_in_reference_columns() {
        let csv = trajectory_csv(&trace(3, false));
        assert_eq!(
            csv,
            "time,pos1,pos2,vel1,vel2,tau1,tau2\n0,0,-0,0,0,0,0\n0.002,1,-1,0,0,0,0.1\n0.004,2,-2,0,0,0,0.2\n"
        );
    }

    #[test]
    fn animation_downsamples_and_keeps_the_end_and_resets() {
        let a = Animation::of(&trace(1001, true), 0.2, 0.3, 2, 6.0);
        // 0.002 s steps, 50 Hz: every 10th row, and the last
        assert_eq!(a.t.len(), 101);
        assert_eq!(a.t[1], 0.02);
        assert_eq!(*a.t.last().unwrap(), 2.0);
        assert_eq!(a.u[1], 1.0);
        assert_eq!(a.reset.as_ref().unwrap()[100], 1);
        assert!(a.to_json().contains("\"reset\":[0,"));
        assert!(!Animation::of(&trace(5, false), 0.2, 0.3, 2, 6.0).to_json().contains("reset"));
    }
}
