//! Reading an SB3 SAC actor from a safetensors file holding SB3's state-dict names, e.g. the
//! output of `safetensors.torch.save_file(model.policy.state_dict(), "policy.safetensors")`.
//!
//! Tensors read (PyTorch row-major `(out, in)` weights, `f32` or `f64`):
//! `actor.latent_pi.{0,2,4,…}.{weight,bias}` (the `Linear` layers of the `Sequential`, ReLUs at
//! the odd indices; any number and width, read from the shapes; none for `net_arch = []`),
//! `actor.mu.{weight,bias}` and `actor.log_std.{weight,bias}`. Critic tensors (`critic.*`,
//! `critic_target.*`) and anything outside `actor.` are ignored; any other `actor.*` tensor is an
//! error, because it would mean a network this reader does not evaluate (a feature extractor
//! with parameters, gSDE's `actor.log_std` parameter, a gap in `latent_pi`).

use std::collections::BTreeSet;
use std::path::Path;

use safetensors::{Dtype, SafeTensors};

use super::actor::{Dense, NetworkError, SacActor};

/// A policy file that does not hold a usable SB3 SAC actor; names the file and the tensor.
#[derive(Debug, thiserror::Error)]
pub enum PolicyFileError {
    /// The file could not be read (missing, not a regular file, unreadable).
    #[error("{file}: cannot read the policy: {error}")]
    Read {
        /// The policy file, as given.
        file: String,
        /// The underlying I/O error.
        error: std::io::Error,
    },
    /// The bytes are not a safetensors file (bad header or layout).
    #[error("{file}: not a safetensors file: {error}")]
    NotSafetensors {
        /// The policy file, as given.
        file: String,
        /// The safetensors parser's error.
        error: safetensors::SafeTensorError,
    },
    /// No tensor name starts with `actor.`: not an SB3 SAC policy state dict.
    #[error("{file}: no `actor.*` tensors; expected an SB3 SAC policy state dict{hint}")]
    NoActor {
        /// The policy file, as given.
        file: String,
        /// A hint when the names look like an actor saved without the `actor.` prefix, else empty.
        hint: &'static str,
    },
    /// An `actor.latent_pi.*` tensor beyond the contiguous layers `0, 2, 4, …` that were read.
    #[error("{file}: unexpected tensor `{tensor}`: a latent_pi layer out of sequence ({found}; SB3 numbers its Linear layers 0, 2, 4, … without gaps)")]
    LayerOutOfSequence {
        /// The policy file, as given.
        file: String,
        /// The tensor's name in the file.
        tensor: String,
        /// Which layers were read (`no layer 0`, or `layers 0 to n read`).
        found: String,
    },
    /// The file has the bare `actor.log_std` parameter of gSDE (`use_sde=True`), not a `log_std`
    /// layer.
    #[error("{file}: tensor `actor.log_std` is a gSDE parameter (use_sde=True), which is not supported")]
    Gsde {
        /// The policy file, as given.
        file: String,
    },
    /// An `actor.*` tensor outside `latent_pi`, `mu` and `log_std` (e.g. a feature extractor with
    /// parameters).
    #[error("{file}: unexpected tensor `{tensor}`: a part of the actor this reader does not evaluate (only latent_pi, mu and log_std are)")]
    UnexpectedTensor {
        /// The policy file, as given.
        file: String,
        /// The tensor's name in the file.
        tensor: String,
    },
    /// The layers read do not chain into an actor (widths of consecutive layers or of the two
    /// heads disagree).
    #[error("{file}: {error}")]
    Network {
        /// The policy file, as given.
        file: String,
        /// How the layers disagree.
        error: NetworkError,
    },
    /// A weight is not 2-dimensional or has the wrong width, or a bias is not `[out]`.
    #[error("{file}: tensor `{tensor}`: expected shape {expected}, found {found:?}")]
    Shape {
        /// The policy file, as given.
        file: String,
        /// The tensor's name in the file.
        tensor: String,
        /// The expected shape, e.g. `[out, 256]`.
        expected: String,
        /// The tensor's shape in the file.
        found: Vec<usize>,
    },
    /// A layer's values are unusable (empty, or a non-finite weight or bias).
    #[error("{file}: tensor `{prefix}.*`: {error}")]
    Layer {
        /// The policy file, as given.
        file: String,
        /// The layer's name prefix, e.g. `actor.latent_pi.0`.
        prefix: String,
        /// What is wrong with the layer.
        error: NetworkError,
    },
    /// A tensor the actor needs (a `weight` or `bias` of `mu`, `log_std` or a hidden layer) is
    /// absent.
    #[error("{file}: missing tensor `{tensor}`")]
    Missing {
        /// The policy file, as given.
        file: String,
        /// The name of the missing tensor.
        tensor: String,
    },
    /// A tensor of a dtype other than `F32` or `F64`.
    #[error("{file}: tensor `{tensor}`: dtype {dtype:?}, expected F32 or F64")]
    Dtype {
        /// The policy file, as given.
        file: String,
        /// The tensor's name in the file.
        tensor: String,
        /// The tensor's dtype.
        dtype: Dtype,
    },
}

/// For readers that report a key's problem as text.
impl From<PolicyFileError> for String {
    fn from(e: PolicyFileError) -> String {
        e.to_string()
    }
}

/// Load the actor from `path`. Errors are one line naming the file and the tensor.
pub fn load_sb3_actor(path: &Path) -> Result<SacActor, PolicyFileError> {
    let file = path.display().to_string();
    let bytes = crate::io::read_input(path).map_err(|error| PolicyFileError::Read { file: file.clone(), error })?;
    sb3_actor_from_bytes(&bytes, &file)
}

/// The history a dpbench-trained policy file records in its `dpbench` metadata entry (`history`,
/// `history_dt`), if it records one (SB3 files and dpbench files without history do not).
pub fn recorded_history(path: &Path) -> Option<(u64, f64)> {
    let bytes = crate::io::read_input(path).ok()?;
    let (_, meta) = SafeTensors::read_metadata(&bytes).ok()?;
    let table: toml::Table = meta.metadata().as_ref()?.get("dpbench")?.parse().ok()?;
    let k = table.get("history")?.as_integer()?;
    let dt = table.get("history_dt")?.as_float()?;
    Some((u64::try_from(k).ok()?, dt))
}

/// Parse the actor from the bytes of a safetensors file; `file` names it in errors.
pub fn sb3_actor_from_bytes(bytes: &[u8], file: &str) -> Result<SacActor, PolicyFileError> {
    let st = SafeTensors::deserialize(bytes)
        .map_err(|error| PolicyFileError::NotSafetensors { file: file.to_string(), error })?;
    let mut reader = Reader { st: &st, file, used: BTreeSet::new() };
    let names = st.names();
    if !names.iter().any(|n| n.starts_with("actor.")) {
        let hint = if names.iter().any(|n| n.starts_with("latent_pi.") || n.starts_with("mu.")) {
            " (its names lack the `actor.` prefix: save `model.policy.state_dict()`, not `model.actor.state_dict()`)"
        } else {
            ""
        };
        return Err(PolicyFileError::NoActor { file: file.to_string(), hint });
    }

    let mut hidden = Vec::new();
    let mut width: Option<usize> = None;
    let mut k = 0;
    while st.tensor(&format!("actor.latent_pi.{k}.weight")).is_ok() {
        let layer = reader.linear(&format!("actor.latent_pi.{k}"), None, width)?;
        width = Some(layer.out_dim());
        hidden.push(layer);
        k += 2;
    }
    let found = if k == 0 { "no layer 0".to_string() } else { format!("layers 0 to {} read", k - 2) };
    if let Some(extra) = names.iter().find(|n| n.starts_with("actor.latent_pi.") && !reader.used.contains(**n)) {
        return Err(PolicyFileError::LayerOutOfSequence { file: file.to_string(), tensor: extra.to_string(), found });
    }
    if st.tensor("actor.log_std").is_ok() {
        return Err(PolicyFileError::Gsde { file: file.to_string() });
    }
    let mu = reader.linear("actor.mu", None, width)?;
    let log_std = reader.linear("actor.log_std", Some(mu.out_dim()), Some(mu.in_dim()))?;
    if let Some(extra) = names.iter().find(|n| n.starts_with("actor.") && !reader.used.contains(**n)) {
        return Err(PolicyFileError::UnexpectedTensor { file: file.to_string(), tensor: extra.to_string() });
    }
    SacActor::new(hidden, mu, log_std).map_err(|error| PolicyFileError::Network { file: file.to_string(), error })
}

struct Reader<'a, 'd> {
    st: &'a SafeTensors<'d>,
    file: &'a str,
    used: BTreeSet<String>,
}

impl Reader<'_, '_> {
    /// `{prefix}.weight` of shape `(out, in)` and `{prefix}.bias` of shape `(out,)`, with `out`
    /// and `in` checked when given.
    fn linear(&mut self, prefix: &str, out: Option<usize>, inp: Option<usize>) -> Result<Dense, PolicyFileError> {
        let file = self.file;
        let (w, wshape) = self.tensor(&format!("{prefix}.weight"))?;
        let want = format!(
            "[{}, {}]",
            out.map_or("out".into(), |o| o.to_string()),
            inp.map_or("in".into(), |i| i.to_string())
        );
        if wshape.len() != 2 || out.is_some_and(|o| o != wshape[0]) || inp.is_some_and(|i| i != wshape[1]) {
            return Err(PolicyFileError::Shape {
                file: file.to_string(),
                tensor: format!("{prefix}.weight"),
                expected: want,
                found: wshape,
            });
        }
        let (b, bshape) = self.tensor(&format!("{prefix}.bias"))?;
        if bshape != [wshape[0]] {
            return Err(PolicyFileError::Shape {
                file: file.to_string(),
                tensor: format!("{prefix}.bias"),
                expected: format!("[{}]", wshape[0]),
                found: bshape,
            });
        }
        Dense::from_row_major(wshape[0], wshape[1], &w, &b).map_err(|error| PolicyFileError::Layer {
            file: file.to_string(),
            prefix: prefix.to_string(),
            error,
        })
    }

    /// The values (widened to `f64`) and shape of tensor `name`.
    fn tensor(&mut self, name: &str) -> Result<(Vec<f64>, Vec<usize>), PolicyFileError> {
        let file = self.file;
        let view = self
            .st
            .tensor(name)
            .map_err(|_| PolicyFileError::Missing { file: file.to_string(), tensor: name.to_string() })?;
        self.used.insert(name.to_string());
        let data = view.data();
        let values: Vec<f64> = match view.dtype() {
            Dtype::F32 => data.chunks_exact(4).map(|c| f32::from_le_bytes(c.try_into().unwrap()) as f64).collect(),
            Dtype::F64 => data.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect(),
            other => {
                return Err(PolicyFileError::Dtype { file: file.to_string(), tensor: name.to_string(), dtype: other })
            }
        };
        Ok((values, view.shape().to_vec()))
    }
}
