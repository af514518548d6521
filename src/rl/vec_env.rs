//! Several training environments stepped together (SB3's `DummyVecEnv`): one batched actor
//! pass for all of them, then each environment steps, stores its transition and resets itself
//! at its time limit (the stored `o′` is the last observation of the episode, not the reset).
//!
//! With domain randomisation the environments run in rounds: every environment's episode is drawn
//! ([`VecEnv::draw_round`]) and started on the simulator's [`Episode`] together, stepped together,
//! and ends together at the time limit (episodes only end there, so the two ways agree on when).

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use super::env::{normalise, unnormalise, EnvConfig, TrainEnv};
use super::mlp::{Mlp, MlpCache};
use super::policy::{self, ActorSample};
use super::randomise::{EpisodeSetup, Randomisation};
use super::replay::ReplayBuffer;
use super::reward::RewardConfig;
use crate::sim::Episode;

/// What a vector step collects with: the acting policy (uniform random actions instead when `random`),
/// the reward, where transitions go (`d` set at the time limit only when `time_limit_terminal`) and the
/// exploration and reset streams.
pub struct Collect<'a> {
    pub actor: &'a Mlp,
    pub random: bool,
    pub reward: &'a RewardConfig,
    pub buffer: &'a mut ReplayBuffer,
    pub time_limit_terminal: bool,
    pub explore_rng: &'a mut ChaCha8Rng,
    pub reset_rng: &'a mut ChaCha8Rng,
}

/// The environments and their running episode statistics.
#[derive(Debug, Clone)]
pub struct VecEnv {
    pub envs: Vec<TrainEnv>,
    /// Return of the running episode per environment.
    pub episode_return: Vec<f64>,
    /// Returns of finished episodes since the last [`VecEnv::take_finished`].
    pub finished: Vec<f64>,
    /// Finished episodes in total.
    pub episodes: u64,
    /// The policy's observations of this step (`obs_dim` per environment) and one next observation.
    obs: Vec<f32>,
    next: Vec<f32>,
    obs_dim: usize,
    xi: Vec<f32>,
    cache: MlpCache,
    sample: ActorSample,
}

impl VecEnv {
    pub fn new(cfg: &EnvConfig, n: usize, actor: &Mlp, reset_rng: &mut ChaCha8Rng) -> Self {
        let envs = (0..n)
            .map(|_| {
                let mut e = TrainEnv::new(cfg.clone());
                e.reset(reset_rng);
                e
            })
            .collect();
        VecEnv {
            envs,
            episode_return: vec![0.0; n],
            finished: Vec::new(),
            episodes: 0,
            obs: vec![0.0; n * cfg.obs_dim()],
            next: vec![0.0; cfg.obs_dim()],
            obs_dim: cfg.obs_dim(),
            xi: vec![0.0; n],
            cache: MlpCache::new(actor, n),
            sample: ActorSample::new(n),
        }
    }

    /// This step's actions for the current observations: uniform in `[−1, 1]` when `random`, else
    /// sampled from the actor.
    fn act(&mut self, actor: &Mlp, random: bool, explore_rng: &mut ChaCha8Rng) {
        let n = self.envs.len();
        let d = self.obs_dim;
        for (i, e) in self.envs.iter().enumerate() {
            e.observation(&mut self.obs[i * d..(i + 1) * d]);
        }
        if random {
            for i in 0..n {
                self.sample.action[i] = explore_rng.random_range(-1.0f32..1.0);
            }
        } else {
            for x in self.xi.iter_mut() {
                *x = explore_rng.sample(StandardNormal);
            }
            policy::sample(actor, &self.obs, n, &self.xi, &mut self.cache, &mut self.sample);
        }
    }

    /// Store environment `i`'s transition to its (already set) next observation and count its return;
    /// at the time limit the episode ends and the environment resets.
    fn record(
        &mut self,
        i: usize,
        r: f64,
        truncated: bool,
        buffer: &mut ReplayBuffer,
        done: bool,
        reset_rng: &mut ChaCha8Rng,
    ) {
        let a = self.sample.action[i];
        let e = &mut self.envs[i];
        e.prev_action = a as f64;
        e.observation(&mut self.next);
        let d = self.obs_dim;
        buffer.push(&self.obs[i * d..(i + 1) * d], &[a], r as f32, &self.next, done);
        self.episode_return[i] += r;
        if truncated {
            self.end_episode(i, reset_rng);
        }
    }

    /// Count environment `i`'s episode as finished, then reset the environment.
    fn end_episode(&mut self, i: usize, reset_rng: &mut ChaCha8Rng) {
        self.close_episode(i);
        self.envs[i].reset(reset_rng);
    }

    fn close_episode(&mut self, i: usize) {
        self.finished.push(self.episode_return[i]);
        self.episode_return[i] = 0.0;
        self.episodes += 1;
    }

    /// One vector step: each transition `(o, a, r, o′, d)` goes to the buffer.
    pub fn step(&mut self, c: Collect<'_>) {
        self.act(c.actor, c.random, c.explore_rng);
        for i in 0..self.envs.len() {
            let a = self.sample.action[i] as f64;
            let e = &mut self.envs[i];
            let truncated = e.step(a);
            let r = c.reward.evaluate(&e.obs, a).reward + c.reward.action_rate_term(a, e.prev_action);
            self.record(i, r, truncated, c.buffer, truncated && c.time_limit_terminal, c.reset_rng);
        }
    }

    /// The system and simulator settings of the next round's episodes, one per environment, drawn in
    /// environment order (ranges as the curriculum has them after `steps`), each starting from its
    /// environment's reset observation.
    pub fn draw_round(
        &self,
        rnd: &Randomisation,
        cfg: &EnvConfig,
        steps: u64,
        rng: &mut ChaCha8Rng,
    ) -> Vec<EpisodeSetup> {
        let scale = rnd.scale(steps);
        self.envs
            .iter()
            .map(|e| {
                let draw = rnd.draw(&cfg.params, cfg.robot, cfg.dt, scale, rng);
                draw.setup(cfg.robot, cfg.dt, cfg.torque_max, cfg.episode_steps, unnormalise(&e.obs, cfg.v_max))
            })
            .collect()
    }

    /// Start a round's episodes: each environment now observes its episode's first measurement.
    pub fn start_round<'a>(&mut self, setups: &'a [EpisodeSetup]) -> Vec<Episode<'a>> {
        setups
            .iter()
            .zip(&mut self.envs)
            .map(|(s, e)| {
                let mut ep = Episode::new(&s.system, &s.sim, s.noise_seed);
                e.obs = normalise(&ep.measure(), e.cfg.v_max);
                e.start_history();
                ep
            })
            .collect()
    }

    /// One vector step of a round: each environment's torque goes through the simulator's torque path
    /// (responsiveness, noise, clipping), one integrator step, then the delayed, noisy measurement is the
    /// next observation; the reward is of the true state. An episode that diverges ends there (its
    /// transition is not stored); its environment waits for the round's end.
    pub fn step_round(&mut self, episodes: &mut [Episode<'_>], c: Collect<'_>) {
        self.act(c.actor, c.random, c.explore_rng);
        for (i, ep) in episodes.iter_mut().enumerate() {
            let e = &mut self.envs[i];
            let truncated = e.count_step();
            if ep.is_done() {
                // diverged earlier in this round: wait for its end, then start afresh
                if truncated {
                    e.reset(c.reset_rng);
                }
                continue;
            }
            let a = self.sample.action[i] as f64;
            ep.apply(e.torque(a), &mut (), || None);
            if ep.is_done() {
                self.close_episode(i);
                if truncated {
                    self.envs[i].reset(c.reset_rng);
                }
                continue;
            }
            let v_max = e.cfg.v_max;
            let r =
                c.reward.evaluate(&normalise(ep.x(), v_max), a).reward + c.reward.action_rate_term(a, e.prev_action);
            e.remember(a);
            e.obs = normalise(&ep.measure(), v_max);
            self.record(i, r, truncated, c.buffer, truncated && c.time_limit_terminal, c.reset_rng);
        }
    }

    /// Mean return of the episodes finished since the last call (`None` if none finished).
    pub fn take_finished(&mut self) -> Option<f64> {
        if self.finished.is_empty() {
            return None;
        }
        let m = self.finished.iter().sum::<f64>() / self.finished.len() as f64;
        self.finished.clear();
        Some(m)
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;
    use crate::model::{ModelParams, Robot};
    use crate::rl::randomise::Range;
    use crate::sim::DelayMode;

    const STEPS: usize = 25;

    fn cfg() -> EnvConfig {
        let params =
            ModelParams::load(std::path::Path::new("scenarios/models/design_A.0_model_2.0_leaderboard.toml")).unwrap();
        EnvConfig {
            robot: Robot::Pendubot,
            params: params.frictionless(),
            dt: 0.01,
            torque_max: 5.0,
            v_max: 20.0,
            episode_steps: STEPS,
            reset_noise: 0.01,
            reset_velocity_offset: 0.05,
            reset_uniform_fraction: 0.0,
            reset_uniform_velocity: 0.0,
            reset_uniform_until: None,
            history: 0,
        }
    }

    fn reward(cfg: &EnvConfig) -> RewardConfig {
        RewardConfig {
            q: [8.0, 5.0, 0.1, 0.1],
            r: 1e-4,
            r_line: 500.0,
            r_vel: 0.0,
            r_lqr: 1e4,
            v_thresh: 8.0,
            height_links: [0.3, 0.2],
            h_line: 0.4,
            roa_s: nalgebra::Matrix4::identity(),
            roa_rho: 0.1,
            roa_error: crate::rl::reward::RoaError::TwoSided,
            roa_bonus: crate::rl::reward::RoaBonus::Flat,
            velocity_penalty: crate::rl::reward::VelocityPenalty::Once,
            action_rate: 0.3,
            torque_max: cfg.torque_max,
            v_max: cfg.v_max,
        }
    }

    fn collect<'a>(
        actor: &'a Mlp,
        reward: &'a RewardConfig,
        buffer: &'a mut ReplayBuffer,
        explore_rng: &'a mut ChaCha8Rng,
        reset_rng: &'a mut ChaCha8Rng,
    ) -> Collect<'a> {
        Collect { actor, random: true, reward, buffer, time_limit_terminal: false, explore_rng, reset_rng }
    }

    /// One episode of 3 environments with random actions (seeded), stepped the reference's way
    /// (`rnd = None`) or in a round of the simulator's episodes; the replay buffer it filled.
    fn episode(rnd: Option<&Randomisation>) -> ReplayBuffer {
        let cfg = cfg();
        let actor = Mlp::new(&[4, 8, 2], &mut ChaCha8Rng::seed_from_u64(1));
        let (mut reset, mut explore, mut draws) =
            (ChaCha8Rng::seed_from_u64(2), ChaCha8Rng::seed_from_u64(3), ChaCha8Rng::seed_from_u64(4));
        let mut envs = VecEnv::new(&cfg, 3, &actor, &mut reset);
        let mut buffer = ReplayBuffer::new(1000, cfg.obs_dim(), 1);
        let rw = reward(&cfg);
        match rnd {
            None => {
                for _ in 0..STEPS {
                    envs.step(collect(&actor, &rw, &mut buffer, &mut explore, &mut reset));
                }
            }
            Some(rnd) => {
                let setups = envs.draw_round(rnd, &cfg, 0, &mut draws);
                let mut episodes = envs.start_round(&setups);
                for _ in 0..STEPS {
                    envs.step_round(&mut episodes, collect(&actor, &rw, &mut buffer, &mut explore, &mut reset));
                }
            }
        }
        assert_eq!((envs.episodes, buffer.len), (3, 3 * STEPS));
        buffer
    }

    fn max_diff(a: &[f32], b: &[f32]) -> f32 {
        a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f32::max)
    }

    #[test]
    fn a_round_without_imperfections_is_the_reference_environment() {
        let nothing = Randomisation::default();
        let (a, b) = (episode(None), episode(Some(&nothing)));
        // the same RK4 steps; the reference re-wraps the state every step, the simulator does not, so the
        // last bits may differ (f32 storage); velocities stay below the clip over 0.25 s
        assert!(max_diff(&a.obs, &b.obs) < 1e-6 && max_diff(&a.next_obs, &b.next_obs) < 1e-6);
        assert!(max_diff(&a.rew, &b.rew) < 1e-3 * a.rew.iter().map(|r| r.abs()).fold(0.0, f32::max));
        assert_eq!(a.act, b.act);
    }

    #[test]
    fn a_drawn_delay_shows_the_state_of_whole_steps_before() {
        let delay = Randomisation {
            delay: Some((Range { probability: 1.0, low: 0.025, high: 0.025 }, DelayMode::Posvel)),
            ..Randomisation::default()
        };
        let (now, late) = (episode(Some(&Randomisation::default())), episode(Some(&delay)));
        let o = |b: &ReplayBuffer, step: usize, env: usize| b.next_obs[(step * 3 + env) * 4..][..4].to_vec();
        for env in 0..3 {
            for k in 2..STEPS {
                // trunc(0.025 / 0.01) = 2 steps: the observation after step k is the state after step k − 2
                assert_eq!(o(&late, k, env), o(&now, k - 2, env), "env {env}, step {k}");
            }
        }
        // the reward is of the true state, which the delay does not change (same actions)
        assert_eq!(now.rew, late.rew);
    }

    #[test]
    fn drawn_noise_and_model_errors_change_the_episode() {
        let r = |low, high| Range { probability: 1.0, low, high };
        let noisy = Randomisation { torque_noise: Some(r(0.5, 0.5)), ..Randomisation::default() };
        let heavy = Randomisation {
            model: vec![crate::rl::randomise::ParamRange { name: "m2".into(), relative: true, range: r(1.25, 1.25) }],
            ..Randomisation::default()
        };
        let base = episode(Some(&Randomisation::default()));
        for rnd in [noisy, heavy] {
            let b = episode(Some(&rnd));
            assert_eq!(b.act, base.act);
            assert!(max_diff(&b.next_obs, &base.next_obs) > 1e-4, "{rnd:?}");
        }
    }
}
