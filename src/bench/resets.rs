//! A scenario's `[resets]` table (simulation v3, `docs/formats.md`): where each run's reset
//! schedule comes from and the reset controller's parameters, read strictly and checked at load.

use std::path::Path;

use crate::model::ModelParams;
use crate::sim::{DrawParams, ResetParams, ResetSchedule, ResetScheduleError, ResetSource, Resets};
use crate::toml_reader::{KeyError, TableReader};

/// The resets applied to every run of a scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioResets {
    /// A fixed schedule (`numpy-seed:S`, `numpy-seed-icra2025:S`, a CSV file), the same for every
    /// run; `None`: dpbench's seeded draw from each run's seed.
    pub fixed: Option<(ResetSource, ResetSchedule)>,
    /// Count, jitter and run length of the draws.
    pub draw: DrawParams,
    /// The reset controller's PID gains, step, reset length and torque limit.
    pub params: ResetParams,
}

impl ScenarioResets {
    /// Read `[resets]` (`r` is its reader; `dir` the scenario's folder, against which a CSV path is
    /// resolved; `t_final` the simulation's). Every schedule the table can give is checked here.
    pub fn read(mut r: TableReader<'_>, dir: &Path, t_final: f64) -> Result<ScenarioResets, KeyError> {
        let source = match r.opt_str("source")? {
            None => None,
            Some(text) => Some(parse_source(text, dir).map_err(|e| r.error("source", e))?),
        };
        let count = match r.opt_u64("count")? {
            None => DrawParams::default().count,
            Some(0) => return Err(r.error("count", "expected an integer >= 1")),
            Some(n) => n as usize,
        };
        let jitter = r.opt_f64("jitter")?.unwrap_or(DrawParams::default().jitter);
        let draw = DrawParams { count, t_final, jitter };
        let d = ResetParams::default();
        let mut param = |key: &str, default: f64, positive: bool| -> Result<f64, KeyError> {
            let v = r.opt_f64(key)?.unwrap_or(default);
            let ok = if positive { v > 0.0 } else { v >= 0.0 };
            if !ok {
                let expected = if positive { "> 0" } else { ">= 0" };
                return Err(r.error(key, format!("expected a number {expected}, found {v}")));
            }
            Ok(v)
        };
        let params = ResetParams {
            kp: param("kp", d.kp, false)?,
            ki: param("ki", d.ki, false)?,
            kd: param("kd", d.kd, false)?,
            pid_dt: param("pid_dt", d.pid_dt, true)?,
            reset_length: param("reset_length", d.reset_length, true)?,
            torque_limit: param("torque_limit", d.torque_limit, true)?,
        };
        // unknown keys first; then the schedules, whose errors name the key at fault
        let (file, names) = (r.file.clone(), ["count", "jitter", "source"].map(|k| r.key_name(k)));
        r.finish()?;
        let check = |key: usize, e: ResetScheduleError| {
            let key = match e {
                ResetScheduleError::ZeroCount | ResetScheduleError::TooMany { .. } => 0,
                ResetScheduleError::Jitter { .. } | ResetScheduleError::NumpyJitter { .. } => 1,
                _ => key,
            };
            KeyError::caused_by(file.clone(), names[key].clone(), e)
        };
        let fixed = match source {
            None => {
                // the draw's validity does not depend on the seed
                ResetSchedule::seeded(0, &draw).map_err(|e| check(0, e))?;
                None
            }
            Some(source) => {
                let schedule = source.resolve(&draw).map_err(|e| check(2, e))?;
                Some((source, schedule))
            }
        };
        Ok(ScenarioResets { fixed, draw, params })
    }

    /// A robot's own source (`[[robots]] resets_source`, read by `r`'s key `key`), resolved with this
    /// table's draw parameters.
    pub fn robot_source(
        &self,
        r: &TableReader<'_>,
        key: &str,
        text: &str,
        dir: &Path,
    ) -> Result<(ResetSource, ResetSchedule), KeyError> {
        let source = parse_source(text, dir).map_err(|e| r.error(key, e))?;
        let schedule = source.resolve(&self.draw).map_err(|e| r.error(key, e.to_string()))?;
        Ok((source, schedule))
    }

    /// The resets of one run: the robot's fixed schedule (`robot_fixed`, from its `resets_source`), else
    /// the table's, else dpbench's draw from `run_seed`; the reset controller compensates the gravity of
    /// `nominal` (the robot's nominal model).
    pub fn for_run(
        &self,
        run_seed: u64,
        nominal: ModelParams,
        robot_fixed: Option<&(ResetSource, ResetSchedule)>,
    ) -> Resets {
        let schedule = match robot_fixed.or(self.fixed.as_ref()) {
            Some((_, schedule)) => schedule.clone(),
            None => ResetSchedule::seeded(run_seed, &self.draw)
                .expect("the draw parameters are checked when the scenario is loaded; the seed does not matter"),
        };
        Resets { schedule, params: self.params, gravity_model: nominal }
    }
}

/// A source as written in a scenario, a CSV path resolved against the scenario's folder `dir`.
fn parse_source(text: &str, dir: &Path) -> Result<ResetSource, String> {
    match text.parse::<ResetSource>().map_err(|e| e.to_string())? {
        ResetSource::Csv(path) => Ok(ResetSource::Csv(dir.join(path))),
        other => Ok(other),
    }
}
