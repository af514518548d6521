//! Checkpoints: the complete training state in one safetensors file — networks, optimiser
//! moments, entropy coefficient, replay buffer, environment states, every RNG's exact position,
//! counters and the evaluation history — so a resumed run continues bit-identically.
//!
//! Each component saves and restores itself (`Checkpointed`) under its tensor names; the
//! composite ones list each field once (`composite!`). Tensor names and the format
//! (`dpbench-sac-checkpoint-1`, one metadata entry: format → configuration text) are fixed: old
//! checkpoints load. A missing, mistyped, short or empty tensor is refused with an error naming
//! it.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use safetensors::tensor::{Dtype, TensorView};
use safetensors::{SafeTensorError, SafeTensors};

use super::adam::Adam;
use super::mlp::Mlp;
use super::replay::ReplayBuffer;
use super::sac::Sac;
use super::state::{Estimate, EvalRecord, Rngs, TrainState};
use super::vec_env::VecEnv;
use crate::io::{write_atomic, AtomicWriteError};

const FORMAT: &str = "dpbench-sac-checkpoint-1";

/// Saving or resuming a checkpoint failed.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// The checkpoint file to resume from cannot be read.
    #[error("could not read {}", path.display())]
    Read {
        /// The checkpoint file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not a checkpoint of this configuration, or one of its tensors is unusable.
    #[error("{}: cannot resume", path.display())]
    Resume {
        /// The checkpoint file.
        path: PathBuf,
        /// What is wrong with its content.
        #[source]
        source: TensorError,
    },
    /// The state could not be serialised to safetensors.
    #[error(transparent)]
    Serialize(#[from] SafeTensorError),
    /// Writing the checkpoint (temporary file, then rename) failed.
    #[error(transparent)]
    Write(#[from] AtomicWriteError),
}

/// What is wrong with a checkpoint's content.
#[derive(Debug, thiserror::Error)]
pub enum TensorError {
    /// The bytes are not a safetensors file (or its header is malformed).
    #[error(transparent)]
    Format(#[from] SafeTensorError),
    /// The file has no `dpbench-sac-checkpoint-1` metadata entry.
    #[error("not a {FORMAT} file")]
    NotACheckpoint,
    /// The stored checkpoint key (seed, `--init-policy` hash and configuration text) is not this run's.
    #[error("the checkpoint was written with a different train.toml; resume with the same configuration")]
    OtherConfiguration,
    /// A tensor the state needs is absent.
    #[error("tensor `{name}`: {error}")]
    Missing {
        /// The tensor's name.
        name: String,
        /// safetensors' error on looking it up.
        error: SafeTensorError,
    },
    /// A tensor has another element type than the one its component writes.
    #[error("tensor `{name}`: expected {expected:?}, found {found:?}")]
    Dtype {
        /// The tensor's name.
        name: String,
        /// The element type the component writes.
        expected: Dtype,
        /// The element type in the file.
        found: Dtype,
    },
    /// A tensor of the wrong size for the configured state (`problem` says what was expected).
    #[error("tensor `{name}`: {problem}")]
    Size {
        /// The tensor's name (or the prefix of a component's tensors).
        name: String,
        /// The expected and the found size.
        problem: String,
    },
    /// The state as a whole does not fit the configuration.
    #[error("{0}")]
    Mismatch(&'static str),
}

/// The tensors of a checkpoint being written.
#[derive(Default)]
pub(crate) struct TensorMap {
    tensors: Vec<Owned>,
}

/// An owned tensor for serialisation.
struct Owned {
    name: String,
    dtype: Dtype,
    shape: Vec<usize>,
    data: Vec<u8>,
}

impl TensorMap {
    fn push(&mut self, name: &str, dtype: Dtype, data: Vec<u8>, elem: usize) {
        let shape = vec![data.len() / elem];
        self.tensors.push(Owned { name: name.into(), dtype, shape, data });
    }

    pub(crate) fn f32s(&mut self, name: &str, v: &[f32]) {
        self.push(name, Dtype::F32, v.iter().flat_map(|x| x.to_le_bytes()).collect(), 4);
    }

    pub(crate) fn f64s(&mut self, name: &str, v: &[f64]) {
        self.push(name, Dtype::F64, v.iter().flat_map(|x| x.to_le_bytes()).collect(), 8);
    }

    pub(crate) fn u64s(&mut self, name: &str, v: &[u64]) {
        self.push(name, Dtype::U64, v.iter().flat_map(|x| x.to_le_bytes()).collect(), 8);
    }

    pub(crate) fn bytes(&mut self, name: &str, data: Vec<u8>) {
        self.push(name, Dtype::U8, data, 1);
    }

    /// The safetensors bytes, with `config_text` as the one metadata entry (so the bytes are
    /// deterministic).
    fn serialize(&self, config_text: &str) -> Result<Vec<u8>, SafeTensorError> {
        let views = self
            .tensors
            .iter()
            .map(|o| Ok((o.name.clone(), TensorView::new(o.dtype, o.shape.clone(), &o.data)?)))
            .collect::<Result<Vec<_>, SafeTensorError>>()?;
        let meta = HashMap::from([(FORMAT.to_string(), config_text.to_string())]);
        safetensors::serialize(views, Some(meta))
    }
}

/// The tensors of a checkpoint being read.
pub(crate) struct Stored<'a> {
    st: SafeTensors<'a>,
}

impl Stored<'_> {
    fn read<T, const N: usize>(&self, name: &str, dtype: Dtype, conv: fn([u8; N]) -> T) -> Result<Vec<T>, TensorError> {
        let t = self.st.tensor(name).map_err(|error| TensorError::Missing { name: name.into(), error })?;
        if t.dtype() != dtype {
            return Err(TensorError::Dtype { name: name.into(), expected: dtype, found: t.dtype() });
        }
        Ok(t.data().chunks_exact(N).map(|c| conv(c.try_into().expect("chunks of N bytes"))).collect())
    }

    fn has(&self, name: &str) -> bool {
        self.st.tensor(name).is_ok()
    }

    /// Exactly `n` values of the f64 tensor `name`, or `n` times `default` from a checkpoint written
    /// before the tensor existed.
    fn f64s_or(&self, name: &str, n: usize, default: f64) -> Result<Vec<f64>, TensorError> {
        if self.has(name) {
            exactly(name, self.f64s(name)?, n)
        } else {
            Ok(vec![default; n])
        }
    }

    pub(crate) fn f32s(&self, name: &str) -> Result<Vec<f32>, TensorError> {
        self.read(name, Dtype::F32, f32::from_le_bytes)
    }

    pub(crate) fn f64s(&self, name: &str) -> Result<Vec<f64>, TensorError> {
        self.read(name, Dtype::F64, f64::from_le_bytes)
    }

    pub(crate) fn u64s(&self, name: &str) -> Result<Vec<u64>, TensorError> {
        self.read(name, Dtype::U64, u64::from_le_bytes)
    }

    /// The raw bytes of a tensor of any type.
    pub(crate) fn bytes(&self, name: &str) -> Result<&[u8], TensorError> {
        let t = self.st.tensor(name).map_err(|error| TensorError::Missing { name: name.into(), error })?;
        Ok(t.data())
    }
}

/// `v` when it holds exactly `n` values, else an error naming the tensor.
fn exactly<T>(name: &str, v: Vec<T>, n: usize) -> Result<Vec<T>, TensorError> {
    if v.len() != n {
        let plural = if n == 1 { "value" } else { "values" };
        return Err(TensorError::Size {
            name: name.into(),
            problem: format!("expected {n} {plural}, found {}", v.len()),
        });
    }
    Ok(v)
}

/// `prefix.name`, or `name` without a prefix.
fn join(prefix: &str, name: &str) -> String {
    if prefix.is_empty() {
        name.to_string()
    } else {
        format!("{prefix}.{name}")
    }
}

/// A part of the training state that saves itself under `name` (a tensor name, or the prefix
/// of its tensors) and restores itself in place (it was built from the same configuration, so
/// it knows its sizes).
pub(crate) trait Checkpointed {
    fn save(&self, out: &mut TensorMap, name: &str);
    fn load(&mut self, map: &Stored<'_>, name: &str) -> Result<(), TensorError>;
}

/// A composite component: `"tensor name or prefix" => (field path)`, each field listed once for
/// both directions.
macro_rules! composite {
    ($ty:ty { $($name:literal => ($($field:tt)+)),* $(,)? }) => {
        impl Checkpointed for $ty {
            fn save(&self, out: &mut TensorMap, prefix: &str) {
                $( self.$($field)+.save(out, &join(prefix, $name)); )*
            }
            fn load(&mut self, map: &Stored<'_>, prefix: &str) -> Result<(), TensorError> {
                $( self.$($field)+.load(map, &join(prefix, $name))?; )*
                Ok(())
            }
        }
    };
}

/// A scalar, as a one-element tensor.
impl Checkpointed for f32 {
    fn save(&self, out: &mut TensorMap, name: &str) {
        out.f32s(name, &[*self]);
    }
    fn load(&mut self, map: &Stored<'_>, name: &str) -> Result<(), TensorError> {
        *self = exactly(name, map.f32s(name)?, 1)?[0];
        Ok(())
    }
}

/// A network's parameters, whose count the configured network fixes.
impl Checkpointed for Mlp {
    fn save(&self, out: &mut TensorMap, name: &str) {
        out.f32s(name, &self.params);
    }
    fn load(&mut self, map: &Stored<'_>, name: &str) -> Result<(), TensorError> {
        let v = map.f32s(name)?;
        if v.len() != self.params.len() {
            return Err(TensorError::Size {
                name: name.into(),
                problem: format!("expected {} values for the configured network, found {}", self.params.len(), v.len()),
            });
        }
        self.params = v;
        Ok(())
    }
}

/// `{name}.m`, `{name}.v` (moments) and `{name}.t` (step count).
impl Checkpointed for Adam {
    fn save(&self, out: &mut TensorMap, name: &str) {
        out.f32s(&join(name, "m"), &self.m);
        out.f32s(&join(name, "v"), &self.v);
        out.u64s(&join(name, "t"), &[self.t]);
    }
    fn load(&mut self, map: &Stored<'_>, name: &str) -> Result<(), TensorError> {
        let m = map.f32s(&join(name, "m"))?;
        let v = map.f32s(&join(name, "v"))?;
        if m.len() != self.m.len() || v.len() != self.v.len() {
            return Err(TensorError::Size {
                name: name.into(),
                problem: "size does not match the configured network".into(),
            });
        }
        let t = join(name, "t");
        self.t = exactly(&t, map.u64s(&t)?, 1)?[0];
        self.m = m;
        self.v = v;
        Ok(())
    }
}

/// ChaCha state: 32-byte seed, stream, 128-bit word position (56 bytes).
impl Checkpointed for ChaCha8Rng {
    fn save(&self, out: &mut TensorMap, name: &str) {
        let mut data = self.get_seed().to_vec();
        data.extend(self.get_stream().to_le_bytes());
        data.extend(self.get_word_pos().to_le_bytes());
        out.bytes(name, data);
    }
    fn load(&mut self, map: &Stored<'_>, name: &str) -> Result<(), TensorError> {
        let d: &[u8; 56] = map
            .bytes(name)?
            .try_into()
            .map_err(|_| TensorError::Size { name: name.into(), problem: "expected 56 bytes".into() })?;
        let (seed, rest) = d.split_at(32);
        let (stream, pos) = rest.split_at(8);
        let seed: [u8; 32] = seed.try_into().expect("32 bytes");
        let stream: [u8; 8] = stream.try_into().expect("8 bytes");
        let pos: [u8; 16] = pos.try_into().expect("16 bytes");
        let mut rng = ChaCha8Rng::from_seed(seed);
        rng.set_stream(u64::from_le_bytes(stream));
        rng.set_word_pos(u128::from_le_bytes(pos));
        *self = rng;
        Ok(())
    }
}

/// `{name}.pos_len` (`[pos, len]`), and the `len` stored transitions: `{name}.obs`, `.act`,
/// `.rew`, `.next_obs`, `.done`.
impl Checkpointed for ReplayBuffer {
    fn save(&self, out: &mut TensorMap, name: &str) {
        let len = self.len;
        out.u64s(&join(name, "pos_len"), &[self.pos as u64, len as u64]);
        out.f32s(&join(name, "obs"), &self.obs[..len * self.obs_dim]);
        out.f32s(&join(name, "act"), &self.act[..len * self.act_dim]);
        out.f32s(&join(name, "rew"), &self.rew[..len]);
        out.f32s(&join(name, "next_obs"), &self.next_obs[..len * self.obs_dim]);
        out.f32s(&join(name, "done"), &self.done[..len]);
    }
    fn load(&mut self, map: &Stored<'_>, name: &str) -> Result<(), TensorError> {
        let key = join(name, "pos_len");
        let pl = exactly(&key, map.u64s(&key)?, 2)?;
        let (pos, len) = (pl[0] as usize, pl[1] as usize);
        if !(len <= self.capacity && pos < self.capacity) {
            return Err(TensorError::Mismatch("replay buffer larger than the configured buffer_size"));
        }
        let (obs_dim, act_dim) = (self.obs_dim, self.act_dim);
        for (field, dst) in [
            ("obs", &mut self.obs[..len * obs_dim]),
            ("act", &mut self.act[..len * act_dim]),
            ("rew", &mut self.rew[..len]),
            ("next_obs", &mut self.next_obs[..len * obs_dim]),
            ("done", &mut self.done[..len]),
        ] {
            let key = join(name, field);
            let n = dst.len();
            dst.copy_from_slice(&exactly(&key, map.f32s(&key)?, n)?);
        }
        self.pos = pos;
        self.len = len;
        Ok(())
    }
}

/// `{name}.obs` (4 per environment), `{name}.t`, `{name}.episode_return`, `{name}.finished`,
/// `{name}.prev_action`, with `[env] history` also `{name}.history` (each environment's past
/// observations and actions, `TrainEnv::past`) (the episode count is one of the state's `counters`). A randomised run is
/// checkpointed between rounds only, where no simulator episode is running.
impl Checkpointed for VecEnv {
    fn save(&self, out: &mut TensorMap, name: &str) {
        out.f64s(&join(name, "obs"), &self.envs.iter().flat_map(|e| e.obs).collect::<Vec<_>>());
        out.u64s(&join(name, "t"), &self.envs.iter().map(|e| e.t as u64).collect::<Vec<_>>());
        out.f64s(&join(name, "episode_return"), &self.episode_return);
        out.f64s(&join(name, "finished"), &self.finished);
        out.f64s(&join(name, "prev_action"), &self.envs.iter().map(|e| e.prev_action).collect::<Vec<_>>());
        if self.envs.iter().any(|e| !e.past.is_empty()) {
            out.f64s(
                &join(name, "history"),
                &self.envs.iter().flat_map(|e| e.past.iter().copied()).collect::<Vec<_>>(),
            );
        }
    }
    fn load(&mut self, map: &Stored<'_>, name: &str) -> Result<(), TensorError> {
        let obs = map.f64s(&join(name, "obs"))?;
        let ts = map.u64s(&join(name, "t"))?;
        if !(ts.len() == self.envs.len() && obs.len() == 4 * ts.len()) {
            return Err(TensorError::Mismatch("checkpoint has a different number of environments"));
        }
        let key = join(name, "episode_return");
        let episode_return = exactly(&key, map.f64s(&key)?, self.envs.len())?;
        let finished = map.f64s(&join(name, "finished"))?;
        // absent in checkpoints from before the action-rate term, whose runs did not use it
        let prev = map.f64s_or(&join(name, "prev_action"), self.envs.len(), 0.0)?;
        let width = self.envs.first().map_or(0, |e| e.past.len());
        if width > 0 {
            let key = join(name, "history");
            let past = exactly(&key, map.f64s(&key)?, self.envs.len() * width)?;
            for (e, p) in self.envs.iter_mut().zip(past.chunks_exact(width)) {
                e.past.copy_from_slice(p);
            }
        }
        for (i, e) in self.envs.iter_mut().enumerate() {
            e.obs.copy_from_slice(&obs[4 * i..4 * i + 4]);
            e.t = ts[i] as usize;
            e.prev_action = prev[i];
        }
        self.episode_return = episode_return;
        self.finished = finished;
        Ok(())
    }
}

composite!(Sac {
    "actor" => (actor),
    "critic0" => (critics[0]),
    "critic1" => (critics[1]),
    "target0" => (targets[0]),
    "target1" => (targets[1]),
    "log_alpha" => (log_alpha),
    "adam.actor" => (opt_actor),
    "adam.critic0" => (opt_critics[0]),
    "adam.critic1" => (opt_critics[1]),
    "adam.alpha" => (opt_alpha),
});

/// The five streams, `{name}.reset`, `.explore`, `.sample`, `.update`, `.randomise`. Checkpoints
/// written before randomisation existed have no `.randomise`; such a run never drew from it, so the
/// freshly seeded stream is its state.
impl Checkpointed for Rngs {
    fn save(&self, out: &mut TensorMap, prefix: &str) {
        for (name, rng) in self.named() {
            rng.save(out, &join(prefix, name));
        }
    }
    fn load(&mut self, map: &Stored<'_>, prefix: &str) -> Result<(), TensorError> {
        for (name, rng) in self.named_mut() {
            let key = join(prefix, name);
            if name != "randomise" || map.has(&key) {
                rng.load(map, &key)?;
            }
        }
        Ok(())
    }
}

/// The whole state: the agent (no prefix), `buffer.*`, `env.*`, `counters` (`[steps,
/// vector_steps, updates, episodes]`), `wall_s`, `cpu_s`, `history` (5 numbers per evaluation),
/// `history_estimates` ([`ESTIMATE_VALUES`] per evaluation: its CPU time and the benchmark estimate, NaN
/// for none; absent in checkpoints from before it existed), `best_index` (index + 1, 0: none) and `rng.*`.
impl Checkpointed for TrainState {
    fn save(&self, out: &mut TensorMap, prefix: &str) {
        self.sac.save(out, prefix);
        self.buffer.save(out, &join(prefix, "buffer"));
        self.envs.save(out, &join(prefix, "env"));
        out.u64s(&join(prefix, "counters"), &[self.steps, self.vector_steps, self.sac.updates, self.envs.episodes]);
        out.f64s(&join(prefix, "wall_s"), &[self.wall_s]);
        out.f64s(&join(prefix, "cpu_s"), &[self.cpu_s]);
        let h: Vec<f64> = self
            .history
            .iter()
            .flat_map(|r| [r.steps as f64, r.updates as f64, r.wall_s, r.mean_return, r.success_rate])
            .collect();
        out.f64s(&join(prefix, "history"), &h);
        let e: Vec<f64> = self.history.iter().flat_map(estimate_values).collect();
        out.f64s(&join(prefix, "history_estimates"), &e);
        out.u64s(&join(prefix, "best_index"), &[self.best.map(|i| i as u64 + 1).unwrap_or(0)]);
        self.rngs.save(out, &join(prefix, "rng"));
    }

    fn load(&mut self, map: &Stored<'_>, prefix: &str) -> Result<(), TensorError> {
        self.sac.load(map, prefix)?;
        self.buffer.load(map, &join(prefix, "buffer"))?;
        self.envs.load(map, &join(prefix, "env"))?;
        let key = join(prefix, "counters");
        let c = exactly(&key, map.u64s(&key)?, 4)?;
        self.steps = c[0];
        self.vector_steps = c[1];
        self.sac.updates = c[2];
        self.envs.episodes = c[3];
        let key = join(prefix, "wall_s");
        self.wall_s = exactly(&key, map.f64s(&key)?, 1)?[0];
        // absent in checkpoints from before it was recorded: unknown, counted from here
        self.cpu_s = map.f64s_or(&join(prefix, "cpu_s"), 1, 0.0)?[0];
        let key = join(prefix, "history");
        let h = map.f64s(&key)?;
        if h.len() % 5 != 0 {
            return Err(TensorError::Size {
                name: key,
                problem: format!("expected 5 values per evaluation, found {}", h.len()),
            });
        }
        let n = h.len() / 5;
        let key = join(prefix, "history_estimates");
        let e = map.f64s_or(&key, n * ESTIMATE_VALUES, f64::NAN)?;
        let history: Vec<EvalRecord> = h
            .chunks_exact(5)
            .zip(e.chunks_exact(ESTIMATE_VALUES))
            .map(|(r, e)| EvalRecord {
                steps: r[0] as u64,
                updates: r[1] as u64,
                wall_s: r[2],
                mean_return: r[3],
                success_rate: r[4],
                cpu_s: e[0],
                estimate: (!e[1].is_nan()).then(|| Estimate {
                    robustness: e[1],
                    realai: e[2],
                    combined: e[3],
                    selection: e[4],
                    runs: e[5] as usize,
                    criteria: std::array::from_fn(|i| e[6 + i]),
                }),
            })
            .collect();
        let key = join(prefix, "best_index");
        let best = exactly(&key, map.u64s(&key)?, 1)?[0];
        if best as usize > history.len() {
            return Err(TensorError::Size {
                name: key,
                problem: format!("index {best} is beyond the {} evaluations of `history`", history.len()),
            });
        }
        self.history = history;
        self.best = if best == 0 { None } else { Some(best as usize - 1) };
        self.rngs.load(map, &join(prefix, "rng"))
    }
}

/// Numbers per evaluation in `history_estimates`: CPU time, robustness (NaN: no estimate), RealAI,
/// combined, selection score, runs, and the per-criterion robustness.
const ESTIMATE_VALUES: usize = 6 + crate::score::CRITERIA.len();

/// An evaluation's `history_estimates` numbers.
fn estimate_values(r: &EvalRecord) -> [f64; ESTIMATE_VALUES] {
    let mut v = [f64::NAN; ESTIMATE_VALUES];
    v[0] = r.cpu_s;
    if let Some(e) = &r.estimate {
        v[1..6].copy_from_slice(&[e.robustness, e.realai, e.combined, e.selection, e.runs as f64]);
        v[6..].copy_from_slice(&e.criteria);
    }
    v
}

/// The checkpoint file's bytes for `state` (with the training config text).
pub(crate) fn to_bytes(state: &TrainState, config_text: &str) -> Result<Vec<u8>, SafeTensorError> {
    let mut out = TensorMap::default();
    state.save(&mut out, "");
    out.serialize(config_text)
}

/// Restore `state` (freshly built from the same configuration) from a checkpoint file's bytes.
pub(crate) fn from_bytes(bytes: &[u8], state: &mut TrainState, config_text: &str) -> Result<(), TensorError> {
    let (_, header) = SafeTensors::read_metadata(bytes)?;
    let meta = header.metadata().clone().unwrap_or_default();
    let Some(stored) = meta.get(FORMAT) else { return Err(TensorError::NotACheckpoint) };
    if stored != config_text {
        return Err(TensorError::OtherConfiguration);
    }
    let map = Stored { st: SafeTensors::deserialize(bytes)? };
    state.load(&map, "")
}

/// Serialise `state` (with the training config text) and write it atomically to `path`.
pub fn save(path: &Path, state: &TrainState, config_text: &str) -> Result<(), CheckpointError> {
    let bytes = to_bytes(state, config_text)?;
    Ok(write_atomic(path, &bytes)?)
}

/// Load a checkpoint into `state` (freshly built from the same configuration). Fails if the
/// checkpoint was written for a different configuration text.
pub fn load(path: &Path, state: &mut TrainState, config_text: &str) -> Result<(), CheckpointError> {
    let bytes =
        crate::io::read_input(path).map_err(|source| CheckpointError::Read { path: path.to_path_buf(), source })?;
    from_bytes(&bytes, state, config_text)
        .map_err(|source| CheckpointError::Resume { path: path.to_path_buf(), source })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rl::TrainConfig;

    /// A small pendubot configuration, a state after a few random vector steps, and its key.
    fn state() -> (TrainConfig, TrainState) {
        let root = env!("CARGO_MANIFEST_DIR");
        let text = std::fs::read_to_string(format!("{root}/controllers/pendubot/sac_lqr/train.toml")).unwrap();
        let text = text
            .replace("\"../../../scenarios/", &format!("\"{root}/scenarios/"))
            .replace("buffer_size = 1000000", "buffer_size = 500")
            .replace("hidden = [64, 64]", "hidden = [8, 8]");
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("train.toml");
        std::fs::write(&path, text).unwrap();
        let cfg = TrainConfig::load(&path).unwrap();
        let mut s = TrainState::new(&cfg, 7);
        for _ in 0..3 {
            s.envs.step(super::super::vec_env::Collect {
                actor: &s.sac.actor,
                random: true,
                reward: &cfg.reward,
                buffer: &mut s.buffer,
                time_limit_terminal: cfg.time_limit_terminal,
                explore_rng: &mut s.rngs.explore,
                reset_rng: &mut s.rngs.reset,
            });
        }
        s.steps = 3 * cfg.n_envs as u64;
        s.vector_steps = 3;
        s.history.push(EvalRecord {
            steps: 48,
            updates: 0,
            wall_s: 0.5,
            mean_return: -3.0,
            success_rate: 0.25,
            cpu_s: 0.1,
            estimate: None,
        });
        let estimate = Estimate {
            robustness: 0.8,
            realai: 0.85,
            combined: 0.825,
            selection: 0.825,
            criteria: [0.5, 0.75, 1.0, 1.0, 0.75, f64::NAN],
            runs: 672,
        };
        s.history.push(EvalRecord { steps: 96, cpu_s: 1.5, estimate: Some(estimate), ..s.history[0] });
        s.best = Some(0);
        (cfg, s)
    }

    #[test]
    fn save_load_save_gives_the_same_bytes() {
        let (cfg, s) = state();
        let bytes = to_bytes(&s, "key").unwrap();
        let mut fresh = TrainState::new(&cfg, 7);
        from_bytes(&bytes, &mut fresh, "key").unwrap();
        assert_eq!(to_bytes(&fresh, "key").unwrap(), bytes);
        assert_eq!((fresh.steps, fresh.buffer.len, fresh.best), (s.steps, s.buffer.len, s.best));
        assert!(fresh.history[0].estimate.is_none() && fresh.history[0].cpu_s == 0.1);
        let e = fresh.history[1].estimate.expect("the estimate is restored");
        assert_eq!((e.robustness, e.combined, e.runs, e.criteria[4]), (0.8, 0.825, 672, 0.75));
        assert!(e.criteria[5].is_nan() && fresh.history[1].cpu_s == 1.5);
        assert!(matches!(from_bytes(&bytes, &mut fresh, "other"), Err(TensorError::OtherConfiguration)));
    }

    /// `bytes` with tensor `name` replaced by `data` (same dtype, 1-D).
    fn with_tensor(bytes: &[u8], name: &str, data: Vec<u8>) -> Vec<u8> {
        rewrite(bytes, name, Some(data))
    }

    /// `bytes` with tensor `name` replaced by `data`, or removed.
    fn rewrite(bytes: &[u8], name: &str, data: Option<Vec<u8>>) -> Vec<u8> {
        let st = SafeTensors::deserialize(bytes).unwrap();
        let (_, header) = SafeTensors::read_metadata(bytes).unwrap();
        let owned: Vec<(String, Dtype, Vec<usize>, Vec<u8>)> = st
            .tensors()
            .into_iter()
            .filter(|(n, _)| n != name || data.is_some())
            .map(|(n, t)| {
                let data = data.as_ref().filter(|_| n == name);
                if let Some(data) = data {
                    let elem = t.data().len() / t.shape().iter().product::<usize>().max(1);
                    let len = data.len() / elem.max(1);
                    (n, t.dtype(), vec![len], data.clone())
                } else {
                    (n, t.dtype(), t.shape().to_vec(), t.data().to_vec())
                }
            })
            .collect();
        let views: Vec<_> =
            owned.iter().map(|(n, d, s, b)| (n.clone(), TensorView::new(*d, s.clone(), b).unwrap())).collect();
        safetensors::serialize(views, header.metadata().clone()).unwrap()
    }

    #[test]
    fn a_checkpoint_from_before_randomisation_loads() {
        let (cfg, mut s) = state();
        s.envs.envs[0].prev_action = 0.5;
        let mut bytes = to_bytes(&s, "key").unwrap();
        for name in ["rng.randomise", "env.prev_action", "cpu_s", "history_estimates"] {
            bytes = rewrite(&bytes, name, None);
        }
        let mut fresh = TrainState::new(&cfg, 7);
        fresh.rngs.randomise = ChaCha8Rng::seed_from_u64(99);
        fresh.envs.envs[0].prev_action = 0.9;
        from_bytes(&bytes, &mut fresh, "key").unwrap();
        // absent: the stream keeps its state, the previous actions are those of a fresh episode
        assert_eq!(fresh.rngs.randomise, ChaCha8Rng::seed_from_u64(99));
        assert_eq!(fresh.envs.envs[0].prev_action, 0.0);
        assert_eq!(fresh.rngs.reset, s.rngs.reset);
        // evaluations from before the estimates: none, CPU time unknown
        assert!(fresh.history.iter().all(|r| r.estimate.is_none() && r.cpu_s.is_nan()) && fresh.history.len() == 2);
        // present, both are restored
        let mut again = TrainState::new(&cfg, 7);
        from_bytes(&to_bytes(&s, "key").unwrap(), &mut again, "key").unwrap();
        assert_eq!(again.envs.envs[0].prev_action, 0.5);
    }

    #[test]
    fn a_short_or_empty_tensor_is_refused_naming_it() {
        let (cfg, s) = state();
        let bytes = to_bytes(&s, "key").unwrap();
        let err = |b: &[u8]| {
            let mut fresh = TrainState::new(&cfg, 7);
            from_bytes(b, &mut fresh, "key").unwrap_err().to_string()
        };
        assert_eq!(err(&with_tensor(&bytes, "log_alpha", vec![])), "tensor `log_alpha`: expected 1 value, found 0");
        assert_eq!(
            err(&with_tensor(&bytes, "adam.actor.t", vec![])),
            "tensor `adam.actor.t`: expected 1 value, found 0"
        );
        let n = s.buffer.len * s.buffer.obs_dim;
        assert_eq!(
            err(&with_tensor(&bytes, "buffer.obs", vec![0; 4 * (n - 1)])),
            format!("tensor `buffer.obs`: expected {n} values, found {}", n - 1)
        );
        assert_eq!(err(&with_tensor(&bytes, "rng.update", vec![0; 40])), "tensor `rng.update`: expected 56 bytes");
        assert_eq!(err(&with_tensor(&bytes, "counters", vec![0; 8])), "tensor `counters`: expected 4 values, found 1");
        let e = err(&with_tensor(&bytes, "actor", vec![0; 8]));
        assert!(
            e.starts_with("tensor `actor`: expected ") && e.ends_with("values for the configured network, found 2"),
            "{e}"
        );
    }

    #[test]
    fn resume_errors_name_the_file() {
        let (cfg, mut s) = state();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("checkpoint.safetensors");
        save(&path, &s, "key").unwrap();
        load(&path, &mut s, "key").unwrap();
        let _ = cfg;
        let e = load(&path, &mut s, "other").unwrap_err();
        let chain = format!("{e}: {}", std::error::Error::source(&e).unwrap());
        assert_eq!(
            chain,
            format!(
                "{}: cannot resume: the checkpoint was written with a different train.toml; resume with the same configuration",
                path.display()
            )
        );
        std::fs::write(&path, b"").unwrap();
        assert!(load(&path, &mut s, "key").unwrap_err().to_string().ends_with("cannot resume"));
    }
}
