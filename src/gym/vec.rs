//! Many environments stepped together, in parallel over the cores (rayon), into caller-owned
//! arrays; an environment whose episode ended resets on its next step (Gymnasium's next-step
//! autoreset: that step ignores its action and returns the reset observation, reward 0).

use std::sync::Arc;

use rayon::prelude::*;

use super::{GymConfig, GymEnv, StepError};
use crate::State;

/// The most environments one vector environment holds.
pub const MAX_ENVS: usize = 1 << 18;

/// Environments below this count per rayon task are stepped on one thread.
const MIN_PER_TASK: usize = 64;

/// A vector environment that cannot be made or stepped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VecError {
    /// The number of environments asked for is 0 or above [`MAX_ENVS`].
    #[error("num_envs = {0}: expected an integer in 1..={MAX_ENVS}")]
    NumEnvs(usize),
    /// A caller's array has the wrong length for the number of environments.
    #[error("{what}: expected {expected} values (num_envs = {n}), found {found}")]
    Shape {
        /// Which array: `actions`, `observations`, `rewards`, `terminated`, `truncated` or `x0`.
        what: &'static str,
        /// The length it must have (`n` or `4n`; `x0` may also have 4).
        expected: usize,
        /// Number of environments.
        n: usize,
        /// The length it has.
        found: usize,
    },
    /// An environment's action cannot be taken (checked before any environment steps).
    #[error("actions[{index}]: {error}")]
    Action {
        /// The environment, from 0.
        index: usize,
        /// Why its action was refused.
        error: StepError,
    },
}

/// `n` environments.
pub struct GymVec {
    envs: Vec<GymEnv>,
}

impl GymVec {
    /// `n` environments of `cfg`, environment `i` seeded with `seed + i` (as Gymnasium seeds vector
    /// environments).
    pub fn new(cfg: GymConfig, n: usize, seed: u64) -> Result<Self, VecError> {
        if n == 0 || n > MAX_ENVS {
            return Err(VecError::NumEnvs(n));
        }
        let cfg = Arc::new(cfg);
        Ok(GymVec { envs: (0..n).map(|i| GymEnv::new(cfg.clone(), seed.wrapping_add(i as u64))).collect() })
    }

    /// Number of environments (`num_envs`).
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Always false: a vector environment holds at least one environment.
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// The environments.
    pub fn envs(&self) -> &[GymEnv] {
        &self.envs
    }

    /// Reseed every environment (`seed + i`) when `seed` is given, then reset all, from `x0` (one
    /// start for all, or one per environment) when given; the observations go to `obs` (`4n` values).
    pub fn reset(&mut self, seed: Option<u64>, x0: Option<&[f64]>, obs: &mut [f64]) -> Result<(), VecError> {
        let n = self.envs.len();
        check(&[("observations", obs.len(), 4 * n)], n)?;
        if let Some(x0) = x0 {
            if x0.len() != 4 && x0.len() != 4 * n {
                return Err(VecError::Shape { what: "x0", expected: 4 * n, n, found: x0.len() });
            }
        }
        for (i, (e, o)) in self.envs.iter_mut().zip(obs.chunks_exact_mut(4)).enumerate() {
            if let Some(s) = seed {
                e.seed(s.wrapping_add(i as u64));
            }
            let start = x0.map(|x| State::from_column_slice(if x.len() == 4 { x } else { &x[4 * i..4 * i + 4] }));
            o.copy_from_slice(e.reset(start).as_slice());
        }
        Ok(())
    }

    /// One step of every environment with its torque `actions[i]`, in parallel; writes the next
    /// observations (`4n`), rewards, terminated and truncated flags (`n` each). Every action is
    /// checked before any environment steps.
    pub fn step(
        &mut self,
        actions: &[f64],
        obs: &mut [f64],
        rewards: &mut [f64],
        terminated: &mut [bool],
        truncated: &mut [bool],
    ) -> Result<(), VecError> {
        let n = self.envs.len();
        check(
            &[
                ("actions", actions.len(), n),
                ("observations", obs.len(), 4 * n),
                ("rewards", rewards.len(), n),
                ("terminated", terminated.len(), n),
                ("truncated", truncated.len(), n),
            ],
            n,
        )?;
        if let Some((index, &value)) = actions.iter().enumerate().find(|(_, u)| !u.is_finite()) {
            return Err(VecError::Action { index, error: StepError::NotFinite { value } });
        }
        self.envs
            .par_iter_mut()
            .zip(actions.par_iter())
            .zip(obs.par_chunks_exact_mut(4))
            .zip(rewards.par_iter_mut())
            .zip(terminated.par_iter_mut())
            .zip(truncated.par_iter_mut())
            .with_min_len(MIN_PER_TASK)
            .for_each(|(((((e, &u), o), r), term), trunc)| {
                if e.ended() {
                    o.copy_from_slice(e.reset(None).as_slice());
                    (*r, *term, *trunc) = (0.0, false, false);
                    return;
                }
                let s = e.step(u).expect("actions checked, ended episodes reset");
                o.copy_from_slice(s.obs.as_slice());
                (*r, *term, *trunc) = (s.reward, s.terminated, s.truncated);
            });
        Ok(())
    }
}

fn check(sizes: &[(&'static str, usize, usize)], n: usize) -> Result<(), VecError> {
    for &(what, found, expected) in sizes {
        if found != expected {
            return Err(VecError::Shape { what, expected, n, found });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Robot;

    fn cfg() -> GymConfig {
        let text = "episode_steps = 7\n[randomise]\ntorque_noise = { probability = 0.5, range = [0.0, 0.5] }\n\
                    measurement_noise = { probability = 0.5, range = [0.0, 0.1] }";
        GymConfig::read(Robot::Pendubot, &text.parse().unwrap(), "env").unwrap()
    }

    #[test]
    fn a_vector_step_is_each_environments_step_with_next_step_autoreset() {
        let n = 3;
        let mut vec = GymVec::new(cfg(), n, 5).unwrap();
        let cfg = Arc::new(cfg());
        let mut singles: Vec<GymEnv> = (0..n).map(|i| GymEnv::new(cfg.clone(), 5 + i as u64)).collect();
        let (mut obs, mut rew, mut term, mut trunc) = (vec![0.0; 4 * n], vec![0.0; n], vec![false; n], vec![false; n]);
        vec.reset(Some(9), None, &mut obs).unwrap();
        for (i, e) in singles.iter_mut().enumerate() {
            e.seed(9 + i as u64);
            assert_eq!(&obs[4 * i..4 * i + 4], e.reset(None).as_slice());
        }
        let mut resets = 0;
        for k in 0..20 {
            let actions: Vec<f64> = (0..n).map(|i| ((k * n + i) as f64).sin() * 5.0).collect();
            vec.step(&actions, &mut obs, &mut rew, &mut term, &mut trunc).unwrap();
            for (i, e) in singles.iter_mut().enumerate() {
                let (o, r, t, tr) = if e.ended() {
                    resets += 1;
                    (e.reset(None), 0.0, false, false)
                } else {
                    let s = e.step(actions[i]).unwrap();
                    (s.obs, s.reward, s.terminated, s.truncated)
                };
                assert_eq!(
                    (&obs[4 * i..4 * i + 4], rew[i], term[i], trunc[i]),
                    (o.as_slice(), r, t, tr),
                    "step {k}, env {i}"
                );
            }
        }
        assert_eq!(resets, 2 * n, "episodes of 7 steps, each followed by a reset step");
    }

    #[test]
    fn bad_sizes_and_actions_are_errors_before_any_step() {
        assert_eq!(GymVec::new(cfg(), 0, 0).err(), Some(VecError::NumEnvs(0)));
        assert_eq!(GymVec::new(cfg(), MAX_ENVS + 1, 0).err(), Some(VecError::NumEnvs(MAX_ENVS + 1)));
        let mut vec = GymVec::new(cfg(), 2, 0).unwrap();
        let (mut obs, mut rew, mut term, mut trunc) = (vec![0.0; 8], vec![0.0; 2], vec![false; 2], vec![false; 2]);
        let e = vec.step(&[0.0, f64::NAN], &mut obs, &mut rew, &mut term, &mut trunc).unwrap_err();
        assert_eq!(e.to_string(), "actions[1]: action NaN: expected a finite torque (N·m)");
        assert_eq!(obs, vec![0.0; 8], "nothing stepped");
        let e = vec.step(&[0.0], &mut obs, &mut rew, &mut term, &mut trunc).unwrap_err();
        assert_eq!(e.to_string(), "actions: expected 2 values (num_envs = 2), found 1");
    }
}
