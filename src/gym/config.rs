//! A Gymnasium environment's settings, read from its keyword arguments (a TOML-like table: every
//! error "ENV: key `k`: problem", unknown keys rejected).

use std::path::Path;

use crate::bench::ScenarioResets;
use crate::model::{ModelParams, Robot};
use crate::rl::randomise::Randomisation;
use crate::rl::{read_randomisation, read_reward, RewardConfig};
use crate::sim::Integrator;
use crate::toml_reader::{KeyError, TableReader};
use crate::State;

/// The longest episode an environment takes (10⁹ steps, 23 days at dt 0.002 s): time summed step by
/// step stays exact to far below a step there, and no episode of a benchmark comes near it.
pub const MAX_EPISODE_STEPS: u64 = 1_000_000_000;

/// The model files shipped in `scenarios/models/`, by file stem.
pub const SHIPPED_MODELS: [(&str, &str); 7] = [
    ("design_A.0_model_2.0", include_str!("../../scenarios/models/design_A.0_model_2.0.toml")),
    ("design_A.0_model_2.0_leaderboard", include_str!("../../scenarios/models/design_A.0_model_2.0_leaderboard.toml")),
    ("design_C.0_model_3.0", include_str!("../../scenarios/models/design_C.0_model_3.0.toml")),
    ("design_C.0_model_3.0_leaderboard", include_str!("../../scenarios/models/design_C.0_model_3.0_leaderboard.toml")),
    ("design_C.1_model_1.0", include_str!("../../scenarios/models/design_C.1_model_1.0.toml")),
    ("design_C.1_model_1.0_leaderboard", include_str!("../../scenarios/models/design_C.1_model_1.0_leaderboard.toml")),
    ("design_C.1_model_1.1_v3", include_str!("../../scenarios/models/design_C.1_model_1.1_v3.toml")),
];

/// The text of a shipped model file by its stem.
pub fn shipped_model(name: &str) -> Option<&'static str> {
    SHIPPED_MODELS.iter().find(|(n, _)| *n == name).map(|(_, text)| *text)
}

/// The training recipes of the shipped SAC+LQR policies, whose `[reward]` is the default reward.
fn shipped_recipe(robot: Robot) -> &'static str {
    match robot {
        Robot::Pendubot => include_str!("../../controllers/pendubot/sac_lqr/train.toml"),
        Robot::Acrobot => include_str!("../../controllers/acrobot/sac_lqr/train.toml"),
    }
}

/// The leaderboard model of each robot (the default `model`).
fn default_model(robot: Robot) -> &'static str {
    match robot {
        Robot::Pendubot => "design_A.0_model_2.0_leaderboard",
        Robot::Acrobot => "design_C.0_model_3.0_leaderboard",
    }
}

/// Everything an environment's episodes are drawn and stepped with.
#[derive(Debug, Clone)]
pub struct GymConfig {
    /// Pendubot (shoulder actuated) or acrobot (elbow actuated): which joint the action drives.
    pub robot: Robot,
    /// The nominal model (randomisation varies it per episode).
    pub params: ModelParams,
    /// Fixed-step scheme of the plant (`integrator`, default RK4).
    pub integrator: Integrator,
    /// Step (s).
    pub dt: f64,
    /// Bound of the action, the torque (N·m) on the actuated joint.
    pub torque_limit: f64,
    /// Steps per episode before it is truncated.
    pub episode_steps: usize,
    /// The start of every episode unless `start_noise` or a reset's `x0` says otherwise.
    pub x0: State,
    /// The training environment's start `[reset_noise, reset_velocity_offset]` (normalised units,
    /// [`crate::rl::near_rest_start`]).
    pub start_noise: Option<[f64; 2]>,
    /// Model errors and imperfections drawn per episode (`randomise`; by default none).
    pub randomise: Randomisation,
    /// The random resets of simulation v3 (`resets`, a scenario's `[resets]` table), a schedule drawn per
    /// episode over its length; `None`: no resets.
    pub resets: Option<ScenarioResets>,
    /// The shipped recipe's `[reward]` with the `reward` keys replacing its own.
    pub reward: RewardConfig,
    /// Factor on every step's reward: `dt / dt_train` (1 at the training step).
    pub reward_scale: f64,
}

/// The `[env]` step of a shipped recipe (s).
fn recipe_f64(recipe: &toml::Table, key: &str) -> f64 {
    recipe["env"][key].as_float().expect("the shipped recipes have [env] dt, torque_max and v_max")
}

impl GymConfig {
    /// The settings of `robot`'s environment from the keyword arguments `options` (`name` names the
    /// environment in errors): `model` (a file path or a shipped model's name), `dt`, `integrator`,
    /// `episode_steps`, `torque_limit`, `x0`, `start_noise`, `frictionless`, and the tables
    /// `randomise` (as `train.toml`'s), `resets` (as a scenario's) and `reward` (keys replacing the
    /// shipped recipe's).
    pub fn read(robot: Robot, options: &toml::Table, name: &str) -> Result<GymConfig, KeyError> {
        let recipe: toml::Table = shipped_recipe(robot).parse().expect("the shipped recipes parse");
        let mut merged = options.clone();
        let mut reward = recipe["reward"].as_table().expect("the shipped recipes have [reward]").clone();
        if let Some(v) = options.get("reward") {
            let own = v.as_table().ok_or_else(|| KeyError::new(name, "reward", "expected a table"))?;
            reward.extend(own.clone());
        }
        merged.insert("reward".into(), toml::Value::Table(reward));
        let mut r = TableReader::new(name, &merged);
        let model = r.opt_str("model")?.unwrap_or(default_model(robot));
        let mut params = match shipped_model(model) {
            Some(text) => ModelParams::from_toml_str(text, model),
            None => ModelParams::load(Path::new(model)),
        }
        .map_err(|e| {
            let names: Vec<&str> = SHIPPED_MODELS.iter().map(|(n, _)| *n).collect();
            r.error("model", format!("{e} (expected a model file or one of the shipped models: {})", names.join(", ")))
        })?;
        if r.opt_bool("frictionless")?.unwrap_or(false) {
            params = params.frictionless();
        }
        let dt = r.opt_f64("dt")?.unwrap_or(0.002);
        if !(dt.is_finite() && dt > 0.0) {
            return Err(r.error("dt", format!("expected a number > 0, found {dt}")));
        }
        let integrator = match r.opt_str("integrator")? {
            None => Integrator::Rk4,
            Some(text) => {
                text.parse().map_err(|e: crate::sim::UnknownIntegrator| r.error("integrator", e.to_string()))?
            }
        };
        let episode_steps = match r.opt_u64("episode_steps")? {
            None => 5000,
            Some(n) if n == 0 || n > MAX_EPISODE_STEPS => {
                return Err(
                    r.error("episode_steps", format!("expected an integer in 1..={MAX_EPISODE_STEPS}, found {n}"))
                )
            }
            Some(n) => n as usize,
        };
        let model_limit = [params.tl1, params.tl2][robot.actuated_joint()];
        let torque_limit = r.opt_f64("torque_limit")?.unwrap_or(model_limit);
        if !(torque_limit.is_finite() && torque_limit > 0.0) {
            return Err(r.error("torque_limit", format!("expected a number > 0, found {torque_limit}")));
        }
        let x0 = r.opt_f64_array("x0", Some(4))?.map_or(State::zeros(), |v| State::from_column_slice(&v));
        if !x0.iter().all(|v| v.is_finite()) {
            return Err(r.error("x0", "expected 4 finite numbers"));
        }
        let start_noise = r.opt_f64_array("start_noise", Some(2))?.map(|v| [v[0], v[1]]);
        if start_noise.is_some_and(|v| !v.iter().all(|x| x.is_finite())) {
            return Err(r.error("start_noise", "expected [reset_noise, reset_velocity_offset], finite"));
        }
        let randomise = match r.opt_table("randomise")? {
            None => Randomisation::default(),
            Some(mut t) => {
                let rnd = read_randomisation(&mut t, dt)?;
                if rnd.curriculum.is_some() {
                    return Err(t.error("curriculum", "not for an environment (it has no training-step count)"));
                }
                t.finish()?;
                rnd
            }
        };
        let t_final = episode_steps as f64 * dt;
        let resets = match r.opt_table("resets")? {
            None => None,
            Some(t) => Some(ScenarioResets::read(t, Path::new("."), t_final)?),
        };
        let w = r.opt_table("reward")?.expect("merged above");
        let reward = read_reward(w, recipe_f64(&recipe, "torque_max"), recipe_f64(&recipe, "v_max"))?;
        r.finish()?;
        Ok(GymConfig {
            robot,
            params,
            integrator,
            dt,
            torque_limit,
            episode_steps,
            x0,
            start_noise,
            randomise,
            resets,
            reward,
            reward_scale: dt / recipe_f64(&recipe, "dt"),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<GymConfig, KeyError> {
        GymConfig::read(Robot::Pendubot, &text.parse().unwrap(), "env")
    }

    #[test]
    fn the_defaults_are_the_benchmarks_and_the_shipped_recipes_reward() {
        let c = read("").unwrap();
        assert_eq!((c.dt, c.episode_steps, c.torque_limit, c.x0), (0.002, 5000, 6.0, State::zeros()));
        assert_eq!(
            (c.integrator, c.resets.is_none(), c.randomise == Randomisation::default()),
            (Integrator::Rk4, true, true)
        );
        assert!((c.reward_scale - 0.2).abs() < 1e-15);
        assert_eq!((c.reward.q, c.reward.action_rate, c.reward.torque_max), ([8.0, 5.0, 0.1, 0.1], 0.3, 5.0));
        let t = read("dt = 0.01\ntorque_limit = 5.0\nepisode_steps = 500\nfrictionless = true").unwrap();
        assert_eq!((t.reward_scale, t.torque_limit, t.params.b1, t.params.cf2), (1.0, 5.0, 0.0, 0.0));
        let own = read("reward = { q = [1.0, 0.0, 0.0, 0.0] }").unwrap();
        assert_eq!((own.reward.q, own.reward.r_lqr), ([1.0, 0.0, 0.0, 0.0], c.reward.r_lqr));
    }

    #[test]
    fn bad_options_name_the_key() {
        let e = |text: &str| read(text).unwrap_err().to_string();
        assert!(e("dtt = 1.0").starts_with("env: key `dtt`: unknown key"), "{}", e("dtt = 1.0"));
        assert!(e("dt = 0.0").contains("key `dt`: expected a number > 0"));
        assert!(
            e("model = \"nope\"").contains("key `model`") && e("model = \"nope\"").contains("design_A.0_model_2.0")
        );
        assert!(e("episode_steps = 0").contains("key `episode_steps`"));
        assert!(e("episode_steps = 1000000001").contains("expected an integer in 1..=1000000000"));
        // at the maximum, with resets: built at once (the step count is not looped over)
        let start = std::time::Instant::now();
        let long = read("episode_steps = 1000000000\n[resets]\n").unwrap();
        crate::gym::GymEnv::new(std::sync::Arc::new(long), 1);
        assert!(start.elapsed().as_secs_f64() < 1.0, "{:?}", start.elapsed());
        assert!(e("randomise = { delay = { probability = 2.0, range = [0.0, 0.1] } }")
            .contains("key `randomise.delay.probability`"));
        assert!(e("reward = { qq = 1.0 }").contains("key `reward.qq`: unknown key"));
        assert!(e("resets = { count = 0 }").contains("key `resets.count`"));
    }
}
