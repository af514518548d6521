//! SB3 SAC policies from safetensors files: names, shapes, malformed files, a hand-computed tiny
//! network, the `type = "sac"` controller (docs/controllers.md), and test vectors on the reference's
//! policies (skipped with a message when `../shared/reference-data` is absent).

use crate::common;

use std::f64::consts::PI;
use std::path::Path;

use common::models::v1_ctx;
use common::reference::reference_data;
use common::sb3_files::{bytes, linear, t, values, write, T};
use common::tempdir;
use dpbench::control::load_controller;
use dpbench::control::policy::{load_sb3_actor, sb3_actor_from_bytes, SacActor};
use dpbench::model::Robot;
use dpbench::{State, Torque};
use safetensors::Dtype;

/// 4 → 3 → 2 → (μ, log σ), values exact in f32, plus critic tensors that must be ignored.
fn tiny_policy() -> Vec<T> {
    let mut v = Vec::new();
    v.extend(linear(
        "actor.latent_pi.0",
        3,
        4,
        &[1.0, 0.0, 0.0, 0.5, -1.0, 2.0, 0.0, 0.0, 0.25, 0.25, -1.0, 1.0],
        &[0.0, 0.5, -0.25],
    ));
    v.extend(linear("actor.latent_pi.2", 2, 3, &[1.0, -1.0, 2.0, 0.5, 0.5, 0.5], &[0.125, -0.5]));
    v.extend(linear("actor.mu", 1, 2, &[0.75, -0.5], &[0.0625]));
    v.extend(linear("actor.log_std", 1, 2, &[1.0, 1.0], &[-2.0]));
    for q in ["critic.qf0", "critic.qf1", "critic_target.qf0"] {
        v.extend(linear(&format!("{q}.0"), 3, 5, &values(15, 1), &values(3, 2)));
        v.extend(linear(&format!("{q}.2"), 1, 3, &values(3, 3), &values(1, 4)));
    }
    v
}

/// By hand for o = [0.5, −0.5, 0.25, 1]: layer 0 = ReLU([1, −1, 0.5]) = [1, 0, 0.5]; layer 1 =
/// ReLU([2.125, 0.25]); μ = 0.75·2.125 − 0.5·0.25 + 0.0625 = 1.53125; log σ = 2.375 − 2 = 0.375.
const TINY_OBS: [f64; 4] = [0.5, -0.5, 0.25, 1.0];
const TINY_MU: f64 = 1.53125;
const TINY_LOG_STD: f64 = 0.375;

fn actor(tensors: &[T]) -> Result<SacActor, String> {
    sb3_actor_from_bytes(&bytes(tensors), "p.safetensors").map_err(|e| e.to_string())
}

#[test]
fn tiny_network_against_hand_computed_values() {
    let a = actor(&tiny_policy()).unwrap();
    assert_eq!((a.obs_dim(), a.act_dim(), a.hidden_widths()), (4, 1, vec![3, 2]));
    let mut ws = a.workspace();
    let out = a.forward(&TINY_OBS, &mut ws);
    assert_eq!(out.mu[0], TINY_MU, "all values are exact binary fractions");
    assert_eq!(out.log_std[0], TINY_LOG_STD);
    // every unit of layer 0 inactive: μ = 0.75·0.125 + 0.0625 (layer 1 is its bias only)
    let out = a.forward(&[-1.0, -1.0, 1.0, -1.0], &mut ws);
    assert_eq!(out.mu[0], 0.75 * 0.125 + 0.0625);
}

#[test]
fn any_depth_and_width_and_f64_tensors() {
    // 4 → 7 → 5 → 3 → 1, stored in f64, against a naive dense evaluation
    let dims = [4usize, 7, 5, 3];
    let mut tensors = Vec::new();
    let mut layers = Vec::new();
    for k in 0..3 {
        let (w, b) = (values(dims[k + 1] * dims[k], 10 + k as u64), values(dims[k + 1], 20 + k as u64));
        tensors.extend(linear(&format!("actor.latent_pi.{}", 2 * k), dims[k + 1], dims[k], &w, &b));
        layers.push((w, b, dims[k + 1], dims[k]));
    }
    let (wm, bm) = (values(3, 30), values(1, 31));
    tensors.extend(linear("actor.mu", 1, 3, &wm, &bm));
    tensors.extend(linear("actor.log_std", 1, 3, &values(3, 32), &values(1, 33)));
    for t in &mut tensors {
        t.dtype = Dtype::F64;
    }
    let a = actor(&tensors).unwrap();
    assert_eq!(a.hidden_widths(), vec![7, 5, 3]);
    let obs = [0.3, -0.7, 0.1, 0.9];
    let mut h = obs.to_vec();
    for (w, b, out, inp) in &layers {
        h = (0..*out).map(|i| (b[i] + (0..*inp).map(|j| w[i * inp + j] * h[j]).sum::<f64>()).max(0.0)).collect();
    }
    let mu = bm[0] + (0..3).map(|j| wm[j] * h[j]).sum::<f64>();
    let got = a.forward(&obs, &mut a.workspace()).mu[0];
    assert!((got - mu).abs() < 1e-14, "{got} vs {mu}");
}

#[test]
fn no_hidden_layers() {
    let mut v = linear("actor.mu", 1, 4, &[1.0, 2.0, 3.0, 4.0], &[0.5]);
    v.extend(linear("actor.log_std", 1, 4, &[0.0; 4], &[-1.0]));
    let a = actor(&v).unwrap();
    assert_eq!(a.forward(&[1.0, 1.0, 1.0, -1.0], &mut a.workspace()).mu[0], 2.5);
}

/// Loading `tensors` fails with a message containing every fragment of `expect`.
fn fails(tensors: &[T], expect: &[&str]) {
    let e = actor(tensors).unwrap_err();
    assert!(!e.contains('\n'), "one line: {e}");
    assert!(e.starts_with("p.safetensors: "), "names the file: {e}");
    for frag in expect {
        assert!(e.contains(frag), "`{e}` should contain `{frag}`");
    }
}

fn without(name: &str) -> Vec<T> {
    tiny_policy().into_iter().filter(|t| t.name != name).collect()
}

fn replaced(name: &str, new: T) -> Vec<T> {
    let mut new = Some(new);
    tiny_policy()
        .into_iter()
        .map(|t| if t.name == name { T { name: t.name, ..new.take().unwrap() } } else { t })
        .collect()
}

#[test]
fn malformed_files_are_clear_errors() {
    assert!(sb3_actor_from_bytes(b"not a safetensors file", "p.safetensors")
        .unwrap_err()
        .to_string()
        .contains("not a safetensors file"));
    fails(&without("actor.mu.bias"), &["missing tensor `actor.mu.bias`"]);
    fails(&without("actor.log_std.weight"), &["missing tensor `actor.log_std.weight`"]);
    fails(&without("actor.latent_pi.2.bias"), &["missing tensor `actor.latent_pi.2.bias`"]);
    // layer 2 expects 3 inputs (layer 0's width)
    fails(
        &replaced("actor.latent_pi.2.weight", t("", &[2, 4], &[0.0; 8])),
        &["`actor.latent_pi.2.weight`", "expected shape [out, 3], found [2, 4]"],
    );
    fails(
        &replaced("actor.latent_pi.0.bias", t("", &[4], &[0.0; 4])),
        &["`actor.latent_pi.0.bias`", "expected shape [3], found [4]"],
    );
    fails(&replaced("actor.mu.weight", t("", &[2], &[0.0; 2])), &["`actor.mu.weight`", "found [2]"]);
    fails(
        &replaced("actor.log_std.weight", t("", &[1, 3], &[0.0; 3])),
        &["`actor.log_std.weight`", "expected shape [1, 2], found [1, 3]"],
    );
    let mut ints = t("", &[1], &[0.0]);
    ints.dtype = Dtype::I32;
    fails(&replaced("actor.mu.bias", ints), &["`actor.mu.bias`", "dtype I32, expected F32 or F64"]);
    fails(&replaced("actor.mu.bias", t("", &[1], &[f64::NAN])), &["actor.mu", "non-finite"]);
    // a gap in latent_pi: layers 0 and 4
    let gap: Vec<T> = tiny_policy()
        .into_iter()
        .map(|t| T { name: t.name.replace("actor.latent_pi.2.", "actor.latent_pi.4."), ..t })
        .collect();
    fails(&gap, &["unexpected tensor `actor.latent_pi.4.", "out of sequence"]);
    let mut sde: Vec<T> = tiny_policy().into_iter().filter(|t| !t.name.starts_with("actor.log_std.")).collect();
    sde.push(t("actor.log_std", &[2, 1], &[0.0; 2]));
    fails(&sde, &["`actor.log_std`", "gSDE"]);
    let mut extractor = tiny_policy();
    extractor.push(t("actor.features_extractor.cnn.0.weight", &[1], &[0.0]));
    fails(&extractor, &["`actor.features_extractor.cnn.0.weight`", "does not evaluate"]);
    let bare: Vec<T> = tiny_policy().into_iter().map(|t| T { name: t.name.replace("actor.", ""), ..t }).collect();
    fails(&bare, &["no `actor.*` tensors", "model.policy.state_dict()"]);
    fails(&[t("critic.qf0.0.weight", &[1], &[0.0])], &["no `actor.*` tensors"]);
}

/// A `type = "sac"` controller file next to a policy file, in a temp dir.
fn sac_file(dir: &Path, policy: &[T], extra: &str) -> std::path::PathBuf {
    write(&dir.join("policy.safetensors"), policy);
    let path = dir.join("sac.toml");
    std::fs::write(&path, format!("type = \"sac\"\npolicy = \"policy.safetensors\"\n{extra}")).unwrap();
    path
}

/// The state whose observation is `TINY_OBS` (q̇2 = 25 is clipped to 20).
fn tiny_state() -> State {
    State::new(1.5 * PI, 0.5 * PI, 5.0, 25.0)
}

#[test]
fn sac_controller_deterministic_is_scaled_tanh_mu() {
    let dir = tempdir();
    let c = load_controller(&sac_file(dir.path(), &tiny_policy(), ""), &v1_ctx(Robot::Pendubot)).unwrap();
    let u = c.spec.build(7).control(0.0, &tiny_state());
    let want = 5.0 * TINY_MU.tanh();
    assert!((u[0] - want).abs() < 1e-12 && u[1] == 0.0, "{u:?} vs {want}");
    // acrobot: the torque goes to joint 2; other scales
    let mut ctx = v1_ctx(Robot::Pendubot);
    ctx.robot = Robot::Acrobot;
    let c = load_controller(&sac_file(dir.path(), &tiny_policy(), "torque_scale = 2.0\nvelocity_scale = 25.0\n"), &ctx)
        .unwrap();
    let u = c.spec.build(0).control(0.0, &State::new(1.5 * PI, 0.5 * PI, 6.25, 25.0));
    assert!(u[0] == 0.0 && (u[1] - 2.0 * TINY_MU.tanh()).abs() < 1e-12, "{u:?}");
}

/// A one-layer policy with μ = 0.3 and a constant raw log σ (all weights zero, biases only).
fn constant_policy(log_std: f64) -> Vec<T> {
    let mut v = linear("actor.latent_pi.0", 2, 4, &[0.0; 8], &[1.0, 1.0]);
    v.extend(linear("actor.mu", 1, 2, &[0.0, 0.0], &[0.3]));
    v.extend(linear("actor.log_std", 1, 2, &[0.0, 0.0], &[log_std]));
    v
}

/// `z = atanh(u/5) − μ = σξ` of `n` sampled calls.
fn sampled_noise(log_std: f64, seed: u64, n: usize) -> Vec<f64> {
    let dir = tempdir();
    let c = load_controller(
        &sac_file(dir.path(), &constant_policy(log_std), "actions = \"sampled\"\n"),
        &v1_ctx(Robot::Pendubot),
    )
    .unwrap();
    let mut inst = c.spec.build(seed);
    (0..n).map(|_| (inst.control(0.0, &State::zeros())[0] / 5.0).atanh() - 0.3f32 as f64).collect()
}

#[test]
fn sampled_actions_are_seeded_and_use_the_clamped_sigma() {
    let a = sampled_noise(0.0, 1, 200);
    assert_eq!(a, sampled_noise(0.0, 1, 200), "same seed, same draws");
    assert_ne!(a, sampled_noise(0.0, 2, 200), "other seed, other draws");
    // raw log σ = −25 is clamped to −20: the spread of z is σ = e^−20 (±10 %: 2000 samples give
    // a 1.6 % standard error of the standard deviation)
    let z = sampled_noise(-25.0, 3, 2000);
    let sd = (z.iter().map(|v| v * v).sum::<f64>() / z.len() as f64).sqrt();
    assert!((sd / (-20f64).exp() - 1.0).abs() < 0.1, "sd {sd:e}");
    // raw log σ = 50 is clamped to 2: P(|z| < e²) = P(|ξ| < 1) = 0.683 (±0.04, 4 standard errors);
    // without the clamp almost every action would saturate
    let z = sampled_noise(50.0, 4, 2000);
    let inside = z.iter().filter(|v| v.abs() < 2f64.exp()).count() as f64 / z.len() as f64;
    assert!((inside - 0.683).abs() < 0.04, "{inside}");
}

#[test]
fn sac_toml_errors_name_the_file_and_key() {
    let dir = tempdir();
    let ctx = v1_ctx(Robot::Pendubot);
    let err = |policy: &[T], extra: &str| {
        load_controller(&sac_file(dir.path(), policy, extra), &ctx).unwrap_err().to_string()
    };
    let e = err(&tiny_policy(), "actions = \"greedy\"\n");
    assert!(e.contains("sac.toml: key `actions`: expected \"deterministic\" or \"sampled\""), "{e}");
    let e = err(&tiny_policy(), "torque_scale = -1\n");
    assert!(e.contains("key `torque_scale`: expected a positive number"), "{e}");
    let e = err(&without("actor.mu.weight"), "");
    assert!(e.contains("key `policy`") && e.contains("missing tensor `actor.mu.weight`"), "{e}");
    let e = err(&tiny_policy(), "polcy = 1\n");
    assert!(e.contains("key `polcy`: unknown key"), "{e}");
    // 5 observations: not a double-pendulum policy
    let mut five = linear("actor.latent_pi.0", 2, 5, &[0.0; 10], &[0.0; 2]);
    five.extend(linear("actor.mu", 1, 2, &[0.0; 2], &[0.0]));
    five.extend(linear("actor.log_std", 1, 2, &[0.0; 2], &[0.0]));
    let e = err(&five, "");
    assert!(e.contains("maps 5 observations to 1 actions; the double pendulum needs 4 → 1"), "{e}");
    std::fs::remove_file(dir.path().join("policy.safetensors")).unwrap();
    std::fs::write(dir.path().join("sac.toml"), "type = \"sac\"\npolicy = \"policy.safetensors\"\n").unwrap();
    let e = load_controller(&dir.path().join("sac.toml"), &ctx).unwrap_err().to_string();
    assert!(e.contains("key `policy`") && e.contains("cannot read the policy"), "{e}");
}

/// A test vector: policy, observation, expected `mu` and its tolerance, expected `log_std` and its
/// tolerance, expected `tanh(mu)`.
type Vector = (&'static str, [f64; 4], f64, f64, f64, f64, f64);

/// Test vectors of the reference's policies (the values below), computed in double precision from the stored
/// float32 weights, as dpbench does. The tolerance is half a unit in the last printed digit (the
/// table is rounded to 5–6 significant digits).
#[test]
fn spec_6_2_vectors_on_the_reference_policies() {
    let Some(dir) = reference_data("spec_6_2_vectors_on_the_reference_policies") else { return };
    let rows: [Vector; 6] = [
        ("pendubot_design_A.0_model_2.0", [-1.0, -1.0, 0.0, 0.0], 298.575, 5e-4, 82.314, 5e-4, 1.00000),
        ("pendubot_design_A.0_model_2.0", [0.0, -1.0, 0.0, 0.0], 0.12424, 5e-6, -1.93481, 5e-6, 0.12361),
        ("pendubot_design_A.0_model_2.0", [-0.5, 0.5, 0.1, 0.2], 3.76080, 5e-6, -0.60376, 5e-6, 0.99892),
        ("acrobot_design_C.0_model_3.0", [-1.0, -1.0, 0.0, 0.0], 0.79692, 5e-6, -1.98692, 5e-6, 0.66231),
        ("acrobot_design_C.0_model_3.0", [0.0, -1.0, 0.0, 0.0], -0.21601, 5e-6, -3.07587, 5e-6, -0.21272),
        ("acrobot_design_C.0_model_3.0", [-0.5, 0.5, 0.1, 0.2], -3.93227, 5e-6, -3.94196, 5e-6, -0.99923),
    ];
    for (name, obs, mu, tol_mu, log_std, tol_ls, tanh_mu) in rows {
        let a = load_sb3_actor(&dir.join(format!("{name}_sac_policy.safetensors"))).unwrap();
        assert_eq!((a.obs_dim(), a.act_dim(), a.hidden_widths()), (4, 1, vec![256, 256]));
        let mut ws = a.workspace();
        let out = a.forward(&obs, &mut ws);
        assert!((out.mu[0] - mu).abs() <= tol_mu, "{name} {obs:?}: mu {} vs {mu}", out.mu[0]);
        assert!((out.log_std[0] - log_std).abs() <= tol_ls, "{name} {obs:?}: log_std {} vs {log_std}", out.log_std[0]);
        assert!((out.mu[0].tanh() - tanh_mu).abs() <= 5e-6, "{name} {obs:?}: tanh(mu)");
    }
    // through the controller: the start state maps to [−1, −1, 0, 0]; the pendubot's torque is
    // 5·tanh(298.575) = 5 N·m
    let ctx = v1_ctx(Robot::Pendubot);
    let tmp = tempdir();
    let path = tmp.path().join("sac.toml");
    let policy = dir.join("pendubot_design_A.0_model_2.0_sac_policy.safetensors");
    std::fs::write(&path, format!("type = \"sac\"\npolicy = {:?}\n", policy.display().to_string())).unwrap();
    let u = load_controller(&path, &ctx).unwrap().spec.build(0).control(0.0, &State::zeros());
    assert_eq!(u, Torque::new(5.0, 0.0));
}
