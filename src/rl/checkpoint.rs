//! Checkpoints: the complete training state in one safetensors file — networks, optimiser
//! moments, entropy coefficient, replay buffer, environment states, every RNG's exact position,
//! counters and the evaluation history — so a resumed run continues bit-identically.

use std::collections::HashMap;
use std::path::Path;

use rand_chacha::ChaCha8Rng;
use safetensors::tensor::{Dtype, TensorView};
use safetensors::SafeTensors;

use super::adam::Adam;
use super::mlp::Mlp;
use super::train::{EvalRecord, TrainState};

const FORMAT: &str = "dpbench-sac-checkpoint-1";

/// An owned tensor for serialisation.
struct Owned {
    name: String,
    dtype: Dtype,
    shape: Vec<usize>,
    data: Vec<u8>,
}

fn f32s(name: &str, v: &[f32]) -> Owned {
    Owned {
        name: name.into(),
        dtype: Dtype::F32,
        shape: vec![v.len()],
        data: v.iter().flat_map(|x| x.to_le_bytes()).collect(),
    }
}

fn f64s(name: &str, v: &[f64]) -> Owned {
    Owned {
        name: name.into(),
        dtype: Dtype::F64,
        shape: vec![v.len()],
        data: v.iter().flat_map(|x| x.to_le_bytes()).collect(),
    }
}

fn u64s(name: &str, v: &[u64]) -> Owned {
    Owned {
        name: name.into(),
        dtype: Dtype::U64,
        shape: vec![v.len()],
        data: v.iter().flat_map(|x| x.to_le_bytes()).collect(),
    }
}

/// ChaCha state: 32-byte seed, stream, 128-bit word position.
fn rng_bytes(name: &str, rng: &ChaCha8Rng) -> Owned {
    let mut data = rng.get_seed().to_vec();
    data.extend(rng.get_stream().to_le_bytes());
    data.extend(rng.get_word_pos().to_le_bytes());
    Owned { name: name.into(), dtype: Dtype::U8, shape: vec![data.len()], data }
}

fn adam(prefix: &str, a: &Adam, out: &mut Vec<Owned>) {
    out.push(f32s(&format!("{prefix}.m"), &a.m));
    out.push(f32s(&format!("{prefix}.v"), &a.v));
    out.push(u64s(&format!("{prefix}.t"), &[a.t]));
}

/// Serialise `state` (with the training config text) and write it atomically to `path`.
pub fn save(path: &Path, state: &TrainState, config_text: &str) -> anyhow::Result<()> {
    let sac = &state.sac;
    let mut t = vec![
        f32s("actor", &sac.actor.params),
        f32s("critic0", &sac.critics[0].params),
        f32s("critic1", &sac.critics[1].params),
        f32s("target0", &sac.targets[0].params),
        f32s("target1", &sac.targets[1].params),
        f32s("log_alpha", &[sac.log_alpha]),
    ];
    adam("adam.actor", &sac.opt_actor, &mut t);
    adam("adam.critic0", &sac.opt_critics[0], &mut t);
    adam("adam.critic1", &sac.opt_critics[1], &mut t);
    adam("adam.alpha", &sac.opt_alpha, &mut t);
    let b = &state.buffer;
    t.push(u64s("buffer.pos_len", &[b.pos as u64, b.len as u64]));
    t.push(f32s("buffer.obs", &b.obs[..b.len * b.obs_dim]));
    t.push(f32s("buffer.act", &b.act[..b.len * b.act_dim]));
    t.push(f32s("buffer.rew", &b.rew[..b.len]));
    t.push(f32s("buffer.next_obs", &b.next_obs[..b.len * b.obs_dim]));
    t.push(f32s("buffer.done", &b.done[..b.len]));
    let v = &state.envs;
    t.push(f64s("env.obs", &v.envs.iter().flat_map(|e| e.obs).collect::<Vec<_>>()));
    t.push(u64s("env.t", &v.envs.iter().map(|e| e.t as u64).collect::<Vec<_>>()));
    t.push(f64s("env.episode_return", &v.episode_return));
    t.push(f64s("env.finished", &v.finished));
    t.push(u64s("counters", &[state.steps, state.vector_steps, sac.updates, v.episodes]));
    t.push(f64s("wall_s", &[state.wall_s]));
    let h: Vec<f64> = state
        .history
        .iter()
        .flat_map(|r| [r.steps as f64, r.updates as f64, r.wall_s, r.mean_return, r.success_rate])
        .collect();
    t.push(f64s("history", &h));
    t.push(u64s("best_index", &[state.best.map(|i| i as u64 + 1).unwrap_or(0)]));
    for (name, rng) in [
        ("rng.reset", &state.rngs.reset),
        ("rng.explore", &state.rngs.explore),
        ("rng.sample", &state.rngs.sample),
        ("rng.update", &state.rngs.update),
    ] {
        t.push(rng_bytes(name, rng));
    }
    let views = t
        .iter()
        .map(|o| Ok((o.name.clone(), TensorView::new(o.dtype, o.shape.clone(), &o.data)?)))
        .collect::<Result<Vec<_>, safetensors::SafeTensorError>>()?;
    // one metadata entry (format → configuration), so the bytes are deterministic
    let meta = HashMap::from([(FORMAT.to_string(), config_text.to_string())]);
    let bytes = safetensors::serialize(views, Some(meta))?;
    crate::report::write_atomic(path, &bytes)
}

fn read<T, const N: usize>(
    st: &SafeTensors<'_>,
    name: &str,
    dtype: Dtype,
    conv: fn([u8; N]) -> T,
) -> anyhow::Result<Vec<T>> {
    let t = st.tensor(name).map_err(|e| anyhow::anyhow!("tensor `{name}`: {e}"))?;
    anyhow::ensure!(t.dtype() == dtype, "tensor `{name}`: expected {dtype:?}, found {:?}", t.dtype());
    Ok(t.data().chunks_exact(N).map(|c| conv(c.try_into().unwrap())).collect())
}

fn rf32(st: &SafeTensors<'_>, name: &str) -> anyhow::Result<Vec<f32>> {
    read(st, name, Dtype::F32, f32::from_le_bytes)
}
fn rf64(st: &SafeTensors<'_>, name: &str) -> anyhow::Result<Vec<f64>> {
    read(st, name, Dtype::F64, f64::from_le_bytes)
}
fn ru64(st: &SafeTensors<'_>, name: &str) -> anyhow::Result<Vec<u64>> {
    read(st, name, Dtype::U64, u64::from_le_bytes)
}

fn into_params(net: &mut Mlp, v: Vec<f32>, name: &str) -> anyhow::Result<()> {
    anyhow::ensure!(
        v.len() == net.params.len(),
        "tensor `{name}`: expected {} values for the configured network, found {}",
        net.params.len(),
        v.len()
    );
    net.params = v;
    Ok(())
}

fn restore_adam(st: &SafeTensors<'_>, prefix: &str, a: &mut Adam) -> anyhow::Result<()> {
    let m = rf32(st, &format!("{prefix}.m"))?;
    let v = rf32(st, &format!("{prefix}.v"))?;
    anyhow::ensure!(
        m.len() == a.m.len() && v.len() == a.v.len(),
        "tensor `{prefix}`: size does not match the configured network"
    );
    a.m = m;
    a.v = v;
    a.t = ru64(st, &format!("{prefix}.t"))?[0];
    Ok(())
}

fn restore_rng(st: &SafeTensors<'_>, name: &str) -> anyhow::Result<ChaCha8Rng> {
    use rand::SeedableRng;
    let t = st.tensor(name).map_err(|e| anyhow::anyhow!("tensor `{name}`: {e}"))?;
    let d = t.data();
    anyhow::ensure!(d.len() == 56, "tensor `{name}`: expected 56 bytes");
    let mut rng = ChaCha8Rng::from_seed(d[..32].try_into().unwrap());
    rng.set_stream(u64::from_le_bytes(d[32..40].try_into().unwrap()));
    rng.set_word_pos(u128::from_le_bytes(d[40..56].try_into().unwrap()));
    Ok(rng)
}

/// Load a checkpoint into `state` (freshly built from the same configuration). Fails if the
/// checkpoint was written for a different configuration text.
pub fn load(path: &Path, state: &mut TrainState, config_text: &str) -> anyhow::Result<()> {
    use anyhow::Context;
    let bytes = std::fs::read(path).with_context(|| format!("could not read {}", path.display()))?;
    let mut inner = || -> anyhow::Result<()> {
        let (_, header) = SafeTensors::read_metadata(&bytes)?;
        let meta = header.metadata().clone().unwrap_or_default();
        let Some(stored) = meta.get(FORMAT) else { anyhow::bail!("not a {FORMAT} file") };
        anyhow::ensure!(
            stored == config_text,
            "the checkpoint was written with a different train.toml; resume with the same configuration"
        );
        let st = SafeTensors::deserialize(&bytes)?;
        let sac = &mut state.sac;
        into_params(&mut sac.actor, rf32(&st, "actor")?, "actor")?;
        into_params(&mut sac.critics[0], rf32(&st, "critic0")?, "critic0")?;
        into_params(&mut sac.critics[1], rf32(&st, "critic1")?, "critic1")?;
        into_params(&mut sac.targets[0], rf32(&st, "target0")?, "target0")?;
        into_params(&mut sac.targets[1], rf32(&st, "target1")?, "target1")?;
        sac.log_alpha = rf32(&st, "log_alpha")?[0];
        restore_adam(&st, "adam.actor", &mut sac.opt_actor)?;
        restore_adam(&st, "adam.critic0", &mut sac.opt_critics[0])?;
        restore_adam(&st, "adam.critic1", &mut sac.opt_critics[1])?;
        restore_adam(&st, "adam.alpha", &mut sac.opt_alpha)?;
        let pl = ru64(&st, "buffer.pos_len")?;
        let b = &mut state.buffer;
        let (pos, len) = (pl[0] as usize, pl[1] as usize);
        anyhow::ensure!(len <= b.capacity && pos < b.capacity, "replay buffer larger than the configured buffer_size");
        b.pos = pos;
        b.len = len;
        b.obs[..len * b.obs_dim].copy_from_slice(&rf32(&st, "buffer.obs")?);
        b.act[..len * b.act_dim].copy_from_slice(&rf32(&st, "buffer.act")?);
        b.rew[..len].copy_from_slice(&rf32(&st, "buffer.rew")?);
        b.next_obs[..len * b.obs_dim].copy_from_slice(&rf32(&st, "buffer.next_obs")?);
        b.done[..len].copy_from_slice(&rf32(&st, "buffer.done")?);
        let obs = rf64(&st, "env.obs")?;
        let ts = ru64(&st, "env.t")?;
        let v = &mut state.envs;
        anyhow::ensure!(
            ts.len() == v.envs.len() && obs.len() == 4 * ts.len(),
            "checkpoint has a different number of environments"
        );
        for (i, e) in v.envs.iter_mut().enumerate() {
            e.obs.copy_from_slice(&obs[4 * i..4 * i + 4]);
            e.t = ts[i] as usize;
        }
        v.episode_return = rf64(&st, "env.episode_return")?;
        v.finished = rf64(&st, "env.finished")?;
        let c = ru64(&st, "counters")?;
        state.steps = c[0];
        state.vector_steps = c[1];
        sac.updates = c[2];
        v.episodes = c[3];
        state.wall_s = rf64(&st, "wall_s")?[0];
        state.history = rf64(&st, "history")?
            .chunks_exact(5)
            .map(|r| EvalRecord {
                steps: r[0] as u64,
                updates: r[1] as u64,
                wall_s: r[2],
                mean_return: r[3],
                success_rate: r[4],
            })
            .collect();
        let best = ru64(&st, "best_index")?[0];
        state.best = if best == 0 { None } else { Some(best as usize - 1) };
        state.rngs.reset = restore_rng(&st, "rng.reset")?;
        state.rngs.explore = restore_rng(&st, "rng.explore")?;
        state.rngs.sample = restore_rng(&st, "rng.sample")?;
        state.rngs.update = restore_rng(&st, "rng.update")?;
        Ok(())
    };
    inner().with_context(|| format!("{}: cannot resume", path.display()))
}
