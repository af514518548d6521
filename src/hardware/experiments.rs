//! A logs folder scored into the run table's rows (`docs/hardware.md`): one `hardware` row per
//! experiment, its seven metrics computed by the simulation's own [`MetricsTracker`] over the log's
//! rows (measured state, commanded torque, the log's own time stamps) with the stage's height test
//! (design C.1 / model 1.0, `t_final` 10 s), and its RealAI under the stage's weights.

use std::path::Path;

use rayon::prelude::*;

use super::folder::{scan, ControllerLogs, FolderError};
use super::log::{Log, LogError};
use crate::model::Robot;
use crate::schema::{CriterionKind, HardwareStage, HARDWARE_LINKS_M, HARDWARE_T_FINAL_S};
use crate::score::{HardwareRun, Metrics, MetricsTracker, Performance, RunRow, Weights};
use crate::sim::{Observer, Trace};
use crate::State;

/// A scored logs folder.
#[derive(Debug, Clone)]
pub struct ScoredLogs {
    /// The folder's controllers as scanned, sorted by folder name.
    pub controllers: Vec<ControllerLogs>,
    /// One row per experiment, controllers and experiments in sorted order.
    pub rows: Vec<RunRow>,
    /// `logs[i]` is the log of `rows[i]`, `None` where it could not be read.
    pub logs: Vec<Option<Log>>,
    /// The logs that could not be read (their rows are failures scoring 0).
    pub bad: Vec<LogError>,
}

/// The upright goal the metrics' (plot-only) cost is measured against.
fn goal() -> State {
    State::new(std::f64::consts::PI, 0.0, 0.0, 0.0)
}

/// The seven metrics and the height-based swing-up of rows `(t_k, x_k, u_k)`, every row counted
/// (a log has no final row without a torque), with the stage's links and `t_final`.
pub fn log_metrics(t: &[f64], x: &[State], u: &[crate::Torque]) -> Metrics {
    let [l1, l2] = HARDWARE_LINKS_M;
    let mut m = MetricsTracker::new(l1, l2, HARDWARE_T_FINAL_S, goal());
    for k in 0..t.len() {
        m.step(t[k], &x[k], &x[k], &u[k], &u[k]);
    }
    if let (Some(t), Some(x)) = (t.last(), x.last()) {
        m.finish(*t, x);
    }
    m.metrics()
}

/// The metrics of a row that could not be read: no swing-up, every value NaN.
fn no_metrics() -> Metrics {
    Metrics {
        swingup_success: false,
        swingup_time_s: f64::NAN,
        energy_j: f64::NAN,
        max_torque_nm: f64::NAN,
        integrated_torque_nms: f64::NAN,
        torque_cost: f64::NAN,
        torque_smoothness_nm: f64::NAN,
        velocity_cost: f64::NAN,
        cost: f64::NAN,
    }
}

/// A log as a trace (the site's animation and time series): every row's measured state as both
/// the measured and the true state, the commanded torque as both torques; the last row is the
/// trace's final row (no torque).
pub fn log_trace(log: &Log) -> Trace {
    let n = log.t.len();
    let steps = n.saturating_sub(1);
    Trace {
        t: log.t.clone(),
        x: log.x.clone(),
        x_meas: log.x[..steps].to_vec(),
        u_cmd: log.u[..steps].to_vec(),
        u: log.u[..steps].to_vec(),
        reset: Vec::new(),
        with_resets: false,
    }
}

/// What the logged controller commanded on the robot's passive joint, `Σ |u_passive,k| · (t_k+1 − t_k)`
/// over the log's own time stamps (N·m·s; the `passive_impulse_nms` of a simulated run).
fn passive_impulse_nms(log: &Log, robot: Robot) -> f64 {
    let passive = 1 - robot.actuated_joint();
    log.t.windows(2).zip(&log.u).map(|(t, u)| u[passive].abs() * (t[1] - t[0])).sum()
}

/// Score every experiment of `dir` for `robot` under `stage`, logs read in parallel, each at most
/// `max_bytes` bytes. A log that cannot be read does not stop the others: its row is a failure
/// (`failure_reason` = the error) and the error is in [`ScoredLogs::bad`].
pub fn score_folder(dir: &Path, robot: Robot, stage: HardwareStage, max_bytes: u64) -> Result<ScoredLogs, FolderError> {
    let controllers = scan(dir)?;
    let weights = Weights::hardware(stage).realai_for(robot.name());
    let jobs: Vec<(usize, usize)> =
        controllers.iter().enumerate().flat_map(|(c, logs)| (0..logs.experiments.len()).map(move |e| (c, e))).collect();
    let read: Vec<Result<Log, LogError>> =
        jobs.par_iter().map(|(c, e)| Log::read(&controllers[*c].experiments[*e].1, max_bytes)).collect();
    let mut rows = Vec::with_capacity(jobs.len());
    let mut logs = Vec::with_capacity(jobs.len());
    let mut bad = Vec::new();
    for ((c, e), log) in jobs.into_iter().zip(read) {
        let ctrl = &controllers[c];
        let (experiment, path) = &ctrl.experiments[e];
        let source = path.strip_prefix(dir).unwrap_or(path).to_string_lossy().replace('\\', "/");
        let (metrics, failure_reason, log) = match log {
            Ok(log) => (log_metrics(&log.t, &log.x, &log.u), None, Some(log)),
            Err(err) => {
                let reason = format!("bad log: {err}");
                bad.push(err);
                (no_metrics(), Some(reason), None)
            }
        };
        let realai = if failure_reason.is_some() { 0.0 } else { weights.score(&Performance::from(&metrics)) };
        rows.push(RunRow {
            scenario: stage.name().to_string(),
            version: stage.version().name().to_string(),
            robot: robot.name().to_string(),
            controller: ctrl.name.clone(),
            criterion: CriterionKind::Hardware.key().to_string(),
            parameter: CriterionKind::Hardware.key().to_string(),
            value: f64::NAN,
            value_index: 0,
            repetition: e as u32,
            seed: 0,
            success: failure_reason.is_none() && metrics.swingup_success,
            metrics,
            failure_reason,
            uptime: None,
            realai_v3: None,
            passive_impulse_nms: log.as_ref().map_or(0.0, |l| passive_impulse_nms(l, robot)),
            passive_joint: crate::schema::PassiveRule::Hardware,
            hardware: Some(HardwareRun { experiment: experiment.clone(), source, realai }),
        });
        logs.push(log);
    }
    Ok(ScoredLogs { controllers, rows, logs, bad })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Torque;

    #[test]
    fn the_log_trace_keeps_every_row_and_drops_the_last_torque() {
        let log = Log {
            t: vec![0.0, 0.1, 0.3],
            x: vec![State::zeros(); 3],
            u: vec![Torque::new(0.0, 1.0), Torque::new(0.0, 2.0), Torque::new(0.0, 3.0)],
        };
        let tr = log_trace(&log);
        assert_eq!((tr.t.len(), tr.x.len(), tr.u.len(), tr.steps()), (3, 3, 2, 2));
        // the last row's torque counts in max torque but not in the Δt-weighted sums
        let m = log_metrics(&log.t, &log.x, &log.u);
        assert_eq!(m.max_torque_nm, 3.0);
        assert!((m.torque_cost - (1.0 * 0.1 + 4.0 * 0.2)).abs() < 1e-15);
        assert!(m.swingup_time_s.is_infinite(), "a 0.3 s log ends before 0.99 · 10 s");
    }
}
