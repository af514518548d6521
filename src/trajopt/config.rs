//! The `dpbench trajopt` configuration file (TOML, strict; keys documented in
//! `docs/controllers.md`, "Trajectory optimisation").

use std::path::Path;

use nalgebra::Matrix2x4;
use rand::{Rng, SeedableRng};

use super::ilqr::{IlqrCost, IlqrOptions, IlqrProblem, IlqrSolution};
use crate::control::Trajectory;
use crate::model::{ModelParams, Plant, Robot};
use crate::sim::Integrator;
use crate::toml_reader::{read_table, KeyError, TableReader};
use crate::{seed, State, Torque};

/// A loaded configuration.
#[derive(Debug, Clone)]
pub struct TrajoptConfig {
    /// The robot (`robot` key); decides the actuated joint.
    pub robot: Robot,
    /// The model parameters loaded from the `model` file.
    pub model: ModelParams,
    /// The problem: plant, integrator, `dt`, `N`, start, goal, torque limit and cost weights.
    pub problem: IlqrProblem,
    /// The solver settings (`max_iter`, regularisation, `break_cost_redu`, `line_search_steps`).
    pub options: IlqrOptions,
    /// Initial controls are uniform in `[0, init_torque_amplitude)` (the reference: 1e-4), drawn
    /// from the run's seed.
    pub init_torque_amplitude: f64,
}

fn four(r: &mut TableReader<'_>, key: &str, default: Option<[f64; 4]>) -> Result<[f64; 4], KeyError> {
    match r.opt_f64_array(key, Some(4))? {
        Some(v) => Ok([v[0], v[1], v[2], v[3]]),
        None => default.ok_or_else(|| r.error(key, "missing (expected 4 numbers)")),
    }
}

fn pair(r: &mut TableReader<'_>, key: &str) -> Result<[f64; 2], KeyError> {
    let v = r.opt_f64_array(key, Some(2))?.ok_or_else(|| r.error(key, "missing (expected 2 numbers)"))?;
    if v.iter().any(|w| *w < 0.0) {
        return Err(r.error(key, format!("expected numbers >= 0, found {v:?}")));
    }
    Ok([v[0], v[1]])
}

#[allow(clippy::neg_cmp_op_on_partial_ord, reason = "written so that NaN fails the test too")]
fn positive(r: &mut TableReader<'_>, key: &str, default: Option<f64>) -> Result<f64, KeyError> {
    let v = match r.opt_f64(key)? {
        Some(v) => v,
        None => default.ok_or_else(|| r.error(key, "missing (expected a number > 0)"))?,
    };
    if !(v > 0.0) {
        return Err(r.error(key, format!("expected a number > 0, found {v}")));
    }
    Ok(v)
}

impl TrajoptConfig {
    /// Load a configuration; `model` is relative to the file.
    pub fn load(path: &Path) -> Result<Self, KeyError> {
        let table = read_table(path)?;
        let file = path.display().to_string();
        let dir = path.parent().unwrap_or(Path::new("."));
        let mut r = TableReader::new(file, &table);
        let robot: Robot = {
            let s = r.str("robot")?;
            s.parse().map_err(|e: crate::model::UnknownRobot| r.error("robot", e))?
        };
        let model_path = dir.join(r.str("model")?);
        let model = ModelParams::load(&model_path).map_err(|e| r.error("model", e.to_string()))?;
        let file_limit = [model.tl1, model.tl2][robot.actuated_joint()];
        let u_max = positive(&mut r, "torque_limit", Some(file_limit))?;
        let integrator = match r.opt_str("integrator")? {
            None => Integrator::Rk4,
            Some(s) => s.parse().map_err(|e: crate::sim::UnknownIntegrator| r.error("integrator", e))?,
        };
        let dt = positive(&mut r, "dt", None)?;
        let n =
            r.opt_u64("N")?.ok_or_else(|| r.error("N", "missing (expected the number of states, an integer >= 2)"))?;
        // at most 10⁶ knots (the reference's trajectories have 1000 to 6000): every knot holds a
        // state, a torque and gains, allocated before the first iteration
        if !(2..=1_000_000).contains(&n) {
            return Err(r.error("N", format!("expected an integer in [2, 1000000], found {n}")));
        }
        let x0 = State::from(four(&mut r, "x0", Some([0.0; 4]))?);
        let goal = State::from(four(&mut r, "goal", Some([std::f64::consts::PI, 0.0, 0.0, 0.0]))?);
        let control = r.f64("sCu")?;
        if control < 0.0 {
            return Err(r.error("sCu", format!("expected a number >= 0, found {control}")));
        }
        let (scp, scv, fcp, fcv) =
            (pair(&mut r, "sCp")?, pair(&mut r, "sCv")?, pair(&mut r, "fCp")?, pair(&mut r, "fCv")?);
        let cost = IlqrCost { stage: [scp[0], scp[1], scv[0], scv[1]], control, fin: [fcp[0], fcp[1], fcv[0], fcv[1]] };
        let d = IlqrOptions::default();
        let max_iter = r.opt_u64("max_iter")?.unwrap_or(d.max_iter as u64) as usize;
        let line_search_steps = r.opt_u64("line_search_steps")?.unwrap_or(d.line_search_steps as u64);
        if line_search_steps == 0 {
            return Err(r.error("line_search_steps", "expected an integer >= 1, found 0"));
        }
        let options = IlqrOptions {
            max_iter,
            regu_init: positive(&mut r, "regu_init", Some(d.regu_init))?,
            min_regu: positive(&mut r, "min_regu", Some(d.min_regu))?,
            max_regu: positive(&mut r, "max_regu", Some(d.max_regu))?,
            break_cost_redu: positive(&mut r, "break_cost_redu", Some(d.break_cost_redu))?,
            line_search_steps: line_search_steps as usize,
        };
        let init_torque_amplitude = r.opt_f64("init_torque_amplitude")?.unwrap_or(1e-4);
        if init_torque_amplitude < 0.0 {
            return Err(
                r.error("init_torque_amplitude", format!("expected a number >= 0, found {init_torque_amplitude}"))
            );
        }
        r.finish()?;
        let problem = IlqrProblem {
            plant: Plant::for_robot(model, robot),
            integrator,
            dt,
            n: n as usize,
            x0,
            goal,
            joint: robot.actuated_joint(),
            u_max,
            cost,
        };
        Ok(TrajoptConfig { robot, model, problem, options, init_torque_amplitude })
    }

    /// The seeded initial controls, uniform in `[0, init_torque_amplitude)`.
    pub fn initial_controls(&self, run_seed: u64) -> Vec<f64> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed::stream(run_seed, "ilqr_init"));
        (0..self.problem.n - 1).map(|_| rng.random::<f64>() * self.init_torque_amplitude).collect()
    }
}

/// The solution as a reference-format trajectory: `N` rows `t_i = i·dt`; the last row (the final
/// state) has zero torque and gains. Gains are the active joint's row.
pub fn to_trajectory(p: &IlqrProblem, sol: &IlqrSolution) -> Trajectory {
    let n = sol.x.len();
    let mut tr = Trajectory {
        t: Vec::with_capacity(n),
        x: sol.x.clone(),
        u: Vec::with_capacity(n),
        gains: Some(Vec::new()),
        feedforward: Some(Vec::new()),
    };
    let (gains, ff) = (tr.gains.as_mut().unwrap(), tr.feedforward.as_mut().unwrap());
    for i in 0..n {
        tr.t.push(i as f64 * p.dt);
        let mut u = Torque::zeros();
        let mut g = Matrix2x4::zeros();
        let mut k = Torque::zeros();
        if i + 1 < n {
            u[p.joint] = sol.u[i];
            g.set_row(p.joint, &sol.gains[i]);
            k[p.joint] = sol.feedforward[i];
        }
        tr.u.push(u);
        gains.push(g);
        ff.push(k);
    }
    tr
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(extra: &str) -> Result<TrajoptConfig, KeyError> {
        let dir = tempfile::tempdir().unwrap();
        let model = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/models/design_A.0_model_2.0_leaderboard.toml");
        let path = dir.path().join("cfg.toml");
        let text = format!(
            "robot = \"pendubot\"\nmodel = \"{model}\"\ndt = 0.01\nN = 11\nsCu = 0.1\nsCp = [1.0, 1.0]\n\
             sCv = [0.1, 0.1]\nfCp = [10.0, 10.0]\nfCv = [1.0, 1.0]\n{extra}"
        );
        std::fs::write(&path, text).unwrap();
        TrajoptConfig::load(&path)
    }

    #[test]
    fn line_search_steps_must_be_at_least_one() {
        assert_eq!(load("line_search_steps = 3").unwrap().options.line_search_steps, 3);
        let err = load("line_search_steps = 0").unwrap_err().to_string();
        assert!(err.contains("cfg.toml") && err.contains("`line_search_steps`") && err.contains(">= 1"), "{err}");
    }
}
