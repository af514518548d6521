//! The environments' Rust halves: [`Env`] (one) and [`VecEnv`] (many, stepped in one call in
//! parallel with the interpreter released), writing into the numpy arrays of their Python halves
//! (`dpbench/envs.py`).

use dpbench::gym::{GymEnv, GymVec, VecError};
use dpbench::State;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::buffers::Buffer;
use crate::options::config;

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// One environment; `obs` is the 4-element float64 array each reset and step writes.
#[pyclass(module = "dpbench._native")]
pub struct Env {
    env: GymEnv,
    obs: Buffer<f64>,
}

#[pymethods]
impl Env {
    #[new]
    fn new(robot: &str, options: &str, name: &str, seed: u64, obs: &Bound<'_, PyAny>) -> PyResult<Self> {
        let cfg = config(robot, options, name)?;
        let mut env = Env { env: GymEnv::new(std::sync::Arc::new(cfg), seed), obs: Buffer::new(obs, "<f8", 4, "obs")? };
        let o = env.env.obs();
        env.obs.slice().copy_from_slice(o.as_slice());
        Ok(env)
    }

    /// Restart the episode draws from `seed`.
    fn seed(&mut self, seed: u64) {
        self.env.seed(seed);
    }

    /// A new episode, from `x0` if given.
    #[pyo3(signature = (x0=None))]
    fn reset(&mut self, x0: Option<[f64; 4]>) -> PyResult<()> {
        if x0.is_some_and(|x| !x.iter().all(|v| v.is_finite())) {
            return Err(PyValueError::new_err(format!("options[\"x0\"] {x0:?}: expected 4 finite numbers")));
        }
        let o = self.env.reset(x0.map(State::from));
        self.obs.slice().copy_from_slice(o.as_slice());
        Ok(())
    }

    /// One step with torque `u` (N·m): (reward, terminated, truncated).
    fn step(&mut self, u: f64) -> PyResult<(f64, bool, bool)> {
        let s = self.env.step(u).map_err(value_error)?;
        self.obs.slice().copy_from_slice(s.obs.as_slice());
        Ok((s.reward, s.terminated, s.truncated))
    }

    /// Why the episode diverged, if it did.
    fn failure(&self) -> Option<String> {
        self.env.failure()
    }

    #[getter]
    fn torque_limit(&self) -> f64 {
        self.env.config().torque_limit
    }

    #[getter]
    fn dt(&self) -> f64 {
        self.env.config().dt
    }

    #[getter]
    fn episode_steps(&self) -> usize {
        self.env.config().episode_steps
    }
}

/// `num_envs` environments; [`VecEnv::attach`] gives it the arrays each step reads and writes.
#[pyclass(module = "dpbench._native")]
pub struct VecEnv {
    vec: GymVec,
    bufs: Option<VecBuffers>,
}

struct VecBuffers {
    actions: Buffer<f64>,
    obs: Buffer<f64>,
    rewards: Buffer<f64>,
    terminated: Buffer<bool>,
    truncated: Buffer<bool>,
}

#[pymethods]
impl VecEnv {
    #[new]
    fn new(robot: &str, options: &str, name: &str, num_envs: i64, seed: u64) -> PyResult<Self> {
        let n = usize::try_from(num_envs).map_err(|_| {
            value_error(format!("num_envs = {num_envs}: expected an integer in 1..={}", dpbench::gym::MAX_ENVS))
        })?;
        if n == 0 || n > dpbench::gym::MAX_ENVS {
            return Err(value_error(VecError::NumEnvs(n)));
        }
        let cfg = config(robot, options, name)?;
        Ok(VecEnv { vec: GymVec::new(cfg, n, seed).map_err(value_error)?, bufs: None })
    }

    /// The arrays: actions (n, float64), observations (n×4), rewards (n), terminated and truncated (n, bool).
    fn attach(
        &mut self,
        actions: &Bound<'_, PyAny>,
        obs: &Bound<'_, PyAny>,
        rewards: &Bound<'_, PyAny>,
        terminated: &Bound<'_, PyAny>,
        truncated: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let n = self.vec.len();
        self.bufs = Some(VecBuffers {
            actions: Buffer::new(actions, "<f8", n, "actions")?,
            obs: Buffer::new(obs, "<f8", 4 * n, "observations")?,
            rewards: Buffer::new(rewards, "<f8", n, "rewards")?,
            terminated: Buffer::new(terminated, "|b1", n, "terminated")?,
            truncated: Buffer::new(truncated, "|b1", n, "truncated")?,
        });
        Ok(())
    }

    /// Reset every environment (reseeded `seed + i` if `seed` is given), from `x0` (4 or 4n values) if given.
    #[pyo3(signature = (seed=None, x0=None))]
    fn reset(&mut self, seed: Option<u64>, x0: Option<Vec<f64>>) -> PyResult<()> {
        if x0.as_ref().is_some_and(|x| !x.iter().all(|v| v.is_finite())) {
            return Err(PyValueError::new_err("options[\"x0\"]: expected finite numbers"));
        }
        let b = self.bufs.as_mut().ok_or_else(|| value_error("attach the arrays first"))?;
        self.vec.reset(seed, x0.as_deref(), b.obs.slice()).map_err(value_error)
    }

    /// Step every environment with the actions array, the interpreter released; returns the
    /// (index, reason) of the episodes that diverged in this step.
    fn step(&mut self, py: Python<'_>) -> PyResult<Vec<(usize, String)>> {
        let b = self.bufs.as_mut().ok_or_else(|| value_error("attach the arrays first"))?;
        let vec = &mut self.vec;
        py.detach(|| {
            vec.step(b.actions.slice(), b.obs.slice(), b.rewards.slice(), b.terminated.slice(), b.truncated.slice())
        })
        .map_err(value_error)?;
        let term = b.terminated.slice();
        Ok(term
            .iter()
            .enumerate()
            .filter(|(_, t)| **t)
            .filter_map(|(i, _)| Some((i, vec.envs()[i].failure()?)))
            .collect())
    }

    #[getter]
    fn torque_limit(&self) -> f64 {
        self.vec.envs()[0].config().torque_limit
    }

    #[getter]
    fn dt(&self) -> f64 {
        self.vec.envs()[0].config().dt
    }

    #[getter]
    fn episode_steps(&self) -> usize {
        self.vec.envs()[0].config().episode_steps
    }
}
