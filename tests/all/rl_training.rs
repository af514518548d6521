//! SAC end to end: learning on a small task, and `dpbench train-sac` (outputs, SB3 names,
//! reproducibility for a seed, checkpoint/resume, errors).

use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::common;

use common::dpbench_command as dpbench;
use common::models::{self, PENDUBOT_V1};
use common::{root, tempdir};
use dpbench::rl::mlp::MlpCache;
use dpbench::rl::replay::{Batch, ReplayBuffer};
use dpbench::rl::sac::{Sac, SacConfig, ACT_DIM, OBS_DIM};

/// A contextual task: observation `o ~ U[−1, 1]⁴`, reward `−10 (a − 0.6 o1)²`, next
/// observation fresh and independent (γ = 0.5 still bootstraps through the target critics).
/// Its return per step under the deterministic policy `tanh μ(o)` must rise from the random
/// initial policy's to near the optimum 0.
#[test]
fn sac_learns_a_small_task() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let cfg = SacConfig {
        hidden: vec![32, 32],
        lr_actor: 3e-3,
        lr_critic: 3e-3,
        lr_alpha: 3e-3,
        gamma: 0.5,
        tau: 0.02,
        batch_size: 64,
        target_entropy: -1.0,
        init_log_alpha: -3.0,
    };
    let mut sac = Sac::new(cfg, &mut rng);
    let reward = |o: &[f32], a: f32| -10.0 * (a - 0.6 * o[0]).powi(2);
    let test_obs: Vec<f32> = (0..200 * OBS_DIM).map(|_| rng.random_range(-1.0..1.0)).collect();
    let mut cache = MlpCache::new(&sac.actor, 200);
    let mut mean_return = |sac: &Sac| -> f32 {
        let out = sac.actor.forward(&test_obs, 200, &mut cache).to_vec();
        (0..200).map(|i| reward(&test_obs[i * OBS_DIM..], out[2 * i].tanh())).sum::<f32>() / 200.0
    };
    let before = mean_return(&sac);
    let mut buffer = ReplayBuffer::new(5000, OBS_DIM, ACT_DIM);
    let mut batch = Batch::new(64, OBS_DIM, ACT_DIM);
    let mut o: [f32; 4] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
    for step in 0..3000 {
        let a: f32 = rng.random_range(-1.0..1.0);
        let next: [f32; 4] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
        buffer.push(&o, &[a], reward(&o, a), &next, false);
        o = next;
        if step >= 200 {
            buffer.sample(&mut rng, &mut batch);
            sac.update(&batch, &mut rng);
        }
    }
    let after = mean_return(&sac);
    eprintln!("mean reward per step: before {before:.4}, after {after:.4}");
    assert!(before < -0.3, "the random initial policy should be poor ({before})");
    assert!(after > -0.05, "SAC should learn a ≈ 0.6 o1 (mean reward {after})");
}

/// A tiny pendubot training config (a few thousand steps) from the earlier pendubot recipe.
fn tiny_config(dir: &Path, total_steps: u64) -> std::path::PathBuf {
    // the pendubot recipe from scratch, randomised with a curriculum (stage 1 of the policy shipped before)
    let text = std::fs::read_to_string(root().join("controllers/pendubot/sac_lqr/train_randomised.toml")).unwrap();
    let model = models::path(PENDUBOT_V1);
    let text = text
        .replace(
            "model = \"../../../scenarios/models/design_A.0_model_2.0_leaderboard.toml\"",
            &format!("model = {model:?}"),
        )
        .replace("total_steps = ", &format!("total_steps = {total_steps}\n# was "))
        .replace("eval_interval = 2500", "eval_interval = 50")
        .replace("learning_starts = 2000", "learning_starts = 500")
        .replace("hidden = [64, 64]", "hidden = [16, 16]")
        .replace("buffer_size = 1000000", "buffer_size = 20000")
        .replace("t_final = 10.0", "t_final = 1.0")
        .replace(
            "controller = \"../sac_lqr.toml\"",
            &format!("controller = {:?}", root().join("controllers/pendubot/sac_lqr.toml")),
        );
    // the file randomises in rounds of 500 steps; here episodes of 25 (2 rounds per evaluation)
    let text = text.replace("episode_steps = 500", "episode_steps = 25");
    let path = dir.join("train.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// The tiny config without its `[randomise]` tables (the reference's environment) and, unless
/// `keep_robust`, without the randomised evaluation episodes that need them.
fn without_randomisation(cfg: &Path, keep_robust: bool) -> std::path::PathBuf {
    let text = std::fs::read_to_string(cfg).unwrap();
    let cut = text.find("\n[randomise]\n").expect("the recipe randomises");
    let mut text = text[..cut].to_string();
    if !keep_robust {
        let line = text.find("robust_episodes").unwrap();
        let end = line + text[line..].find('\n').unwrap();
        text.replace_range(line..=end, "");
    }
    let path = cfg.with_file_name("plain.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Switch every randomisation of the tiny config on in every episode, with a curriculum and a
/// two-stage reset that both end at step 1600 (where the resume tests interrupt).
fn every_randomisation(cfg: &Path) {
    let text = std::fs::read_to_string(cfg).unwrap();
    // every randomisation on in every episode, the model over all ten benchmark parameters
    let always =
        text.replace("probability = 0.25", "probability = 1.0").replace("probability = 0.2,", "probability = 1.0,");
    assert!(!always.contains("probability = 0."), "every entry switched on");
    // the ranges widen over the first half, to their whole width at the interruption
    let always = always.replace("curriculum = [3000000, 10000000]", "curriculum = [0, 1600]");
    assert!(always.contains("curriculum = [0, 1600]"));
    // and a two-stage reset: exploring starts until the very step the run is interrupted at
    let always = always.replace(
        "reset_velocity_offset = 0.05",
        "reset_velocity_offset = 0.05\nreset_uniform_fraction = 0.5\nreset_uniform_velocity = 2.0\nreset_uniform_until = 1600",
    );
    std::fs::write(cfg, always).unwrap();
}

/// `dpbench train-sac --config CFG --seed SEED EXTRA… --out OUT`, which must succeed.
fn train_sac(cfg: &Path, seed: u64, extra: &[&str], out: &Path) {
    let st = dpbench()
        .args(["train-sac", "--config"])
        .arg(cfg)
        .args(["--seed", &seed.to_string()])
        .args(extra)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert!(st.status.success(), "{} {extra:?}: {}", cfg.display(), String::from_utf8_lossy(&st.stderr));
}

#[test]
fn randomised_training_completes_and_resumes_bit_identically() {
    let tmp = tempdir();
    let cfg = tiny_config(tmp.path(), 3200);
    every_randomisation(&cfg);
    let run = |out: &Path, extra: &[&str]| train_sac(&cfg, 5, extra, out);
    let (full, part) = (tmp.path().join("full"), tmp.path().join("part"));
    run(&full, &[]);
    let prov: toml::Table = std::fs::read_to_string(full.join("provenance.toml")).unwrap().parse().unwrap();
    assert_eq!(prov["steps"].as_integer(), Some(3200));
    assert_eq!(prov["episodes"].as_integer(), Some(16 * 8), "8 rounds of 16 episodes");
    assert_eq!(prov["last_evaluation"]["episodes"].as_integer(), Some(4 + 16), "4 starts and 16 randomised");
    let how = prov["evaluation"].as_str().unwrap();
    assert!(how.contains("4 starts (first at rest) and 16 randomised episodes from rest"), "{how}");
    run(&part, &["--stop-at", "1600"]);
    run(&part, &["--resume"]);
    let bytes = |dir: &Path, name: &str| std::fs::read(dir.join(name)).unwrap();
    assert!(bytes(&full, "last_policy.safetensors") == bytes(&part, "last_policy.safetensors"), "resume differs");
    assert!(bytes(&full, "policy.safetensors") == bytes(&part, "policy.safetensors"), "best policy differs");

    // the same seed without randomisation trains on other transitions, so another policy
    let plain = tmp.path().join("plain");
    train_sac(&without_randomisation(&cfg, false), 5, &[], &plain);
    assert!(bytes(&plain, "last_policy.safetensors") != bytes(&full, "last_policy.safetensors"));
}

/// `[env] history = 2`, on both training paths (every randomisation on, and the reference environment):
/// the run completes, its policy takes 4 + 5·2 inputs and records its history, and a run interrupted
/// half way and resumed writes the same best and last policies, bit for bit.
#[test]
fn training_with_history_completes_and_resumes_bit_identically() {
    let tmp = tempdir();
    let cfg = tiny_config(tmp.path(), 3200);
    every_randomisation(&cfg);
    let text = std::fs::read_to_string(&cfg).unwrap();
    std::fs::write(&cfg, text.replacen("\n[sac]\n", "history = 2\n\n[sac]\n", 1)).unwrap();
    let plain = without_randomisation(&cfg, false);
    let bytes = |dir: &Path, name: &str| std::fs::read(dir.join(name)).unwrap();
    let mut last = Vec::new();
    // the randomised path stops between rounds (every environment then starts afresh); the reference path
    // mid-episode, so the checkpoint carries each environment's history
    for (name, cfg, stop) in [("randomised", &cfg, "1600"), ("plain", &plain, "1760")] {
        assert!(std::fs::read_to_string(cfg).unwrap().contains("history = 2\n"));
        let run = |out: &Path, extra: &[&str]| train_sac(cfg, 5, extra, out);
        let (full, part) = (tmp.path().join(format!("{name}-full")), tmp.path().join(format!("{name}-part")));
        run(&full, &[]);
        run(&part, &["--stop-at", stop]);
        run(&part, &["--resume"]);
        for file in ["last_policy.safetensors", "policy.safetensors"] {
            assert!(bytes(&full, file) == bytes(&part, file), "{name}: resumed {file} differs");
        }
        let policy = bytes(&full, "policy.safetensors");
        let st = safetensors::SafeTensors::deserialize(&policy).unwrap();
        assert_eq!(st.tensor("actor.latent_pi.0.weight").unwrap().shape(), &[16, 14], "{name}");
        let (_, meta) = safetensors::SafeTensors::read_metadata(&policy).unwrap();
        let meta: toml::Table = meta.metadata().as_ref().unwrap()["dpbench"].parse().unwrap();
        assert_eq!((meta["history"].as_integer(), meta["history_dt"].as_float()), (Some(2), Some(0.01)), "{name}");
        // the evaluation ran SAC+LQR with the training's history
        let eval: toml::Table = std::fs::read_to_string(full.join("eval_controller.toml")).unwrap().parse().unwrap();
        assert_eq!((eval["history"].as_integer(), eval["history_dt"].as_float()), (Some(2), Some(0.01)));
        last.push(bytes(&full, "last_policy.safetensors"));
    }
    assert!(last[0] != last[1], "the two paths train on other transitions");
}

#[test]
fn train_sac_writes_an_sb3_policy_and_resumes_bit_identically() {
    let tmp = tempdir();
    let cfg = tiny_config(tmp.path(), 3200);
    let full = tmp.path().join("full");
    train_sac(&cfg, 3, &[], &full);
    let policy = std::fs::read(full.join("policy.safetensors")).unwrap();
    let st_ = safetensors::SafeTensors::deserialize(&policy).unwrap();
    let mut names = st_.names();
    names.sort();
    assert_eq!(
        names,
        vec![
            "actor.latent_pi.0.bias",
            "actor.latent_pi.0.weight",
            "actor.latent_pi.2.bias",
            "actor.latent_pi.2.weight",
            "actor.log_std.bias",
            "actor.log_std.weight",
            "actor.mu.bias",
            "actor.mu.weight"
        ]
    );
    assert_eq!(st_.tensor("actor.latent_pi.0.weight").unwrap().shape(), &[16, 4]);
    let prov = std::fs::read_to_string(full.join("provenance.toml")).unwrap();
    let prov: toml::Table = prov.parse().unwrap();
    assert_eq!(prov["seed"].as_integer(), Some(3));
    assert_eq!(prov["steps"].as_integer(), Some(3200));
    let (cpu, wall) = (prov["cpu_time_s"].as_float().unwrap(), prov["wall_time_s"].as_float().unwrap());
    assert!(cpu > 0.0 && cpu < 60.0 && wall > 0.0, "cpu {cpu} s, wall {wall} s");
    assert!(prov["config"]["text"].as_str().unwrap().contains("robot = \"pendubot\""));
    let progress = std::fs::read_to_string(full.join("progress.csv")).unwrap();
    assert_eq!(progress.lines().count(), 1 + 4, "an evaluation every 50 vector steps of 16 envs");

    // the same seed again, stopped half way and resumed: the same last policy, bit for bit
    let part = tmp.path().join("part");
    train_sac(&cfg, 3, &["--stop-at", "1600"], &part);
    let again =
        dpbench().args(["train-sac", "--config"]).arg(&cfg).args(["--seed", "3", "--out"]).arg(&part).output().unwrap();
    assert!(!again.status.success(), "an existing checkpoint without --resume is an error");
    assert!(String::from_utf8_lossy(&again.stderr).contains("--resume"));
    train_sac(&cfg, 3, &["--resume"], &part);
    let same = |name: &str| std::fs::read(full.join(name)).unwrap() == std::fs::read(part.join(name)).unwrap();
    assert!(same("last_policy.safetensors"), "resumed run differs from the uninterrupted one");
    // the evaluation history too, except the wall-clock and CPU-time columns (wall_s, eval_cpu_s)
    let history = |dir: &Path| -> Vec<String> {
        let text = std::fs::read_to_string(dir.join("progress.csv")).unwrap();
        assert!(text.starts_with("steps,updates,wall_s,eval_mean_return,eval_success_rate,eval_cpu_s\n"));
        text.lines()
            .map(|l| {
                l.split(',')
                    .enumerate()
                    .filter(|(i, _)| ![2, 5].contains(i))
                    .map(|(_, c)| c)
                    .collect::<Vec<_>>()
                    .join(",")
            })
            .collect()
    };
    assert_eq!(history(&full), history(&part));

    // resuming with another seed is refused
    let st = dpbench()
        .args(["train-sac", "--config"])
        .arg(&cfg)
        .args(["--seed", "4", "--resume", "--out"])
        .arg(&part)
        .output()
        .unwrap();
    assert!(!st.status.success());
    assert!(String::from_utf8_lossy(&st.stderr).contains("different train.toml"));
}

/// The actor tensors of a policy file (its metadata aside).
fn actor_tensors(path: &Path) -> Vec<(String, Vec<u8>)> {
    let bytes = std::fs::read(path).unwrap();
    let st = safetensors::SafeTensors::deserialize(&bytes).unwrap();
    let mut v: Vec<(String, Vec<u8>)> = st.tensors().into_iter().map(|(n, t)| (n, t.data().to_vec())).collect();
    v.sort();
    v
}

#[test]
fn a_warm_start_begins_from_the_policy_and_its_critic_warmup_freezes_the_actor() {
    let tmp = tempdir();
    let cfg = tiny_config(tmp.path(), 1600);
    let run = |cfg: &Path, out: &Path, extra: &[&str]| train_sac(cfg, 2, extra, out);
    let stage1 = tmp.path().join("stage1");
    run(&cfg, &stage1, &[]);
    let text = std::fs::read_to_string(&cfg).unwrap();
    let with_init = |name: &str, warmup: u64| {
        let path = tmp.path().join(name);
        let init = format!(
            "\n[init]\npolicy = {:?}\ncritic_warmup = {warmup}\nalpha = 0.5\n",
            stage1.join("last_policy.safetensors")
        );
        std::fs::write(&path, format!("{text}{init}")).unwrap();
        path
    };
    // frozen for the whole run: the actor is the stage-1 actor, bit for bit
    let frozen = tmp.path().join("frozen");
    run(&with_init("frozen.toml", 10_000), &frozen, &[]);
    let start = actor_tensors(&stage1.join("last_policy.safetensors"));
    assert!(actor_tensors(&frozen.join("last_policy.safetensors")) == start, "the frozen actor moved");
    let prov: toml::Table = std::fs::read_to_string(frozen.join("provenance.toml")).unwrap().parse().unwrap();
    assert!(prov["init_policy"].as_str().unwrap().ends_with("last_policy.safetensors"));
    assert!((prov["alpha"].as_float().unwrap() - 0.5).abs() < 1e-6, "α frozen at its initial value");
    // frozen for the first 800 steps only: the actor then learns, and an interrupted run resumes
    // bit-identically (the freeze follows the step count, not the session)
    let (full, part) = (tmp.path().join("full"), tmp.path().join("part"));
    let thawed = with_init("thawed.toml", 800);
    run(&thawed, &full, &[]);
    assert!(actor_tensors(&full.join("last_policy.safetensors")) != start, "the actor never learnt");
    run(&thawed, &part, &["--stop-at", "800"]);
    assert!(actor_tensors(&part.join("last_policy.safetensors")) == start, "frozen until 800 steps");
    run(&thawed, &part, &["--resume"]);
    assert!(
        std::fs::read(full.join("last_policy.safetensors")).unwrap()
            == std::fs::read(part.join("last_policy.safetensors")).unwrap(),
        "resume differs"
    );
    // `--init-policy` starts from another file (here the thawed run's last actor): frozen, the actor is that
    // one; the provenance and the command say so; a resume with another file is refused
    let other = tmp.path().join("other");
    let frozen_cfg = tmp.path().join("frozen.toml");
    let from = full.join("last_policy.safetensors");
    run(&frozen_cfg, &other, &["--init-policy", from.to_str().unwrap(), "--stop-at", "800"]);
    assert!(actor_tensors(&other.join("last_policy.safetensors")) == actor_tensors(&from), "not the given actor");
    let prov: toml::Table = std::fs::read_to_string(other.join("provenance.toml")).unwrap().parse().unwrap();
    assert_eq!(prov["init_policy"].as_str(), from.to_str());
    assert!(prov["command"].as_str().unwrap().contains(&format!("--init-policy {}", from.display())));
    let st = dpbench()
        .args(["train-sac", "--config"])
        .arg(&frozen_cfg)
        .args(["--seed", "2", "--resume", "--out"])
        .arg(&other)
        .output()
        .unwrap();
    assert!(!st.status.success() && String::from_utf8_lossy(&st.stderr).contains("different train.toml"));
    run(&frozen_cfg, &other, &["--init-policy", from.to_str().unwrap(), "--resume"]);
    let y = tmp.path().join("y");
    let mut cmd = dpbench();
    let st = cmd.args(["train-sac", "--config"]).arg(&cfg).arg("--init-policy").arg(&from).arg("--out").arg(&y);
    let st = st.output().unwrap();
    let err = String::from_utf8_lossy(&st.stderr);
    assert!(st.status.code() == Some(2) && err.contains("--init-policy") && err.contains("no [init] table"), "{err}");
    // a policy of other sizes is an error of the key, naming the file and the tensor
    let wide = text.replace("hidden = [16, 16]", "hidden = [16, 32]");
    let bad = tmp.path().join("bad.toml");
    std::fs::write(&bad, format!("{wide}\n[init]\npolicy = {:?}\n", stage1.join("policy.safetensors"))).unwrap();
    let st =
        dpbench().args(["train-sac", "--config"]).arg(&bad).arg("--out").arg(tmp.path().join("x")).output().unwrap();
    assert_eq!(st.status.code(), Some(2));
    let err = String::from_utf8_lossy(&st.stderr);
    assert!(err.contains("init.policy") && err.contains("actor.latent_pi.2.weight"), "{err}");
}

#[test]
fn bad_config_is_one_line_naming_file_and_key() {
    let tmp = tempdir();
    let cfg = tiny_config(tmp.path(), 1000);
    let text = std::fs::read_to_string(&cfg).unwrap();
    for (from, to, key) in [
        ("roa_error = \"two_sided\"", "roa_error = \"both\"", "reward.roa_error"),
        ("gamma = 0.99", "gamma = 1.5", "sac.gamma"),
        ("n_envs = 16", "n_envs = 0", "n_envs"),
        ("[eval]", "[eval]\nepisodez = 3", "eval.episodez"),
        ("m2 = { probability = 0.2,", "m3 = { probability = 0.2,", "randomise.model.m3"),
        ("Ir = { probability = 0.2,", "Ir = { probability = 1.2,", "randomise.model.Ir.probability"),
        ("relative = [0.75, 1.25] }\nI1", "relative = [1.25, 0.75] }\nI1", "randomise.model.m1r1.relative"),
        ("range = [0.0, 0.04], mode = \"posvel\"", "range = [0.0, 0.04], mode = \"pos\"", "randomise.delay.mode"),
        ("torque_noise = { probability", "torque_noise = { sigma = 1, probability", "randomise.torque_noise.sigma"),
        ("action_rate = 0.3", "action_rate = -1", "reward.action_rate"),
        ("action_rate = 0.3", "action_rate = 0.3\nroa_bonus = \"steep\"", "reward.roa_bonus"),
        ("episode_steps = 25", "episode_steps = 30", "randomise"),
        ("curriculum = [3000000, 10000000]", "curriculum = [3000000, 100]", "randomise.curriculum"),
        ("learning_rate = 0.003", "learning_rate = 0.003\nalpha_learning_rate = -1", "sac.alpha_learning_rate"),
        ("learning_rate = 0.003", "learning_rate = 0.003\nactor_learning_rate = 0", "sac.actor_learning_rate"),
        ("[eval]", "[init]\npolicy = \"missing.safetensors\"\n[eval]", "init.policy"),
        ("dt = 0.01", "dt = inf", "env.dt"),
        ("v_max = 20.0", "v_max = +inf", "env.v_max"),
        ("episodes = 4 ", "episodes = 9990 ", "eval.episodes"),
    ] {
        std::fs::write(&cfg, text.replace(from, to)).unwrap();
        let out = dpbench()
            .args(["train-sac", "--config"])
            .arg(&cfg)
            .arg("--out")
            .arg(tmp.path().join("o"))
            .output()
            .unwrap();
        assert!(!out.status.success());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains("train.toml") && err.contains(&format!("`{key}`")), "{err}");
        if key == "eval.episodes" {
            assert!(err.contains("found 9990 + 16 = 10006"), "the message gives both counts and their sum: {err}");
        }
    }
    // randomised evaluation episodes without a [randomise] table to draw them from
    std::fs::write(&cfg, &text).unwrap();
    let out = dpbench()
        .args(["train-sac", "--config"])
        .arg(without_randomisation(&cfg, true))
        .arg("--out")
        .arg(tmp.path().join("o"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("plain.toml") && err.contains("`eval.robust_episodes`"), "{err}");
}
