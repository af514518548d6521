//! The actor as an SB3 policy state dict in safetensors: float32, PyTorch `[out, in]` weight
//! layout, SB3's names — `actor.latent_pi.{0,2,…}.{weight,bias}` for the hidden layers and
//! `actor.mu.*`, `actor.log_std.*` for the two heads (rows 0 and 1 of the last layer). Written
//! after every evaluation; read back for a warm start (`[init] policy`).

use std::collections::HashMap;
use std::path::Path;

use safetensors::tensor::{Dtype, TensorView};
use safetensors::SafeTensorError;

use super::mlp::Mlp;
use crate::io::{write_atomic, AtomicWriteError};

/// Serialising or writing an actor failed.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error(transparent)]
    Serialize(#[from] SafeTensorError),
    #[error(transparent)]
    Write(#[from] AtomicWriteError),
}

fn bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// `(name, shape, data)` of every tensor of the actor's SB3 state dict.
pub(super) fn sb3_actor_tensors(actor: &Mlp) -> Vec<(String, Vec<usize>, Vec<f32>)> {
    let sizes = actor.sizes();
    let layers = actor.num_layers();
    assert_eq!(actor.output_size(), 2, "the actor's last layer holds the mu and log_std heads");
    let mut out = Vec::new();
    for l in 0..layers - 1 {
        let (w, b) = actor.layer(l);
        out.push((format!("actor.latent_pi.{}.weight", 2 * l), vec![sizes[l + 1], sizes[l]], w.to_vec()));
        out.push((format!("actor.latent_pi.{}.bias", 2 * l), vec![sizes[l + 1]], b.to_vec()));
    }
    let (w, b) = actor.layer(layers - 1);
    let h = sizes[layers - 1];
    for (row, head) in ["mu", "log_std"].iter().enumerate() {
        out.push((format!("actor.{head}.weight"), vec![1, h], w[row * h..(row + 1) * h].to_vec()));
        out.push((format!("actor.{head}.bias"), vec![1], vec![b[row]]));
    }
    out
}

/// Serialise the actor (with string metadata) to safetensors bytes.
pub(super) fn sb3_actor_bytes(actor: &Mlp, metadata: HashMap<String, String>) -> Result<Vec<u8>, SafeTensorError> {
    let tensors = sb3_actor_tensors(actor);
    let data: Vec<(String, Vec<usize>, Vec<u8>)> = tensors.into_iter().map(|(n, s, d)| (n, s, bytes(&d))).collect();
    let views = data
        .iter()
        .map(|(n, s, d)| Ok((n.clone(), TensorView::new(Dtype::F32, s.clone(), d)?)))
        .collect::<Result<Vec<_>, SafeTensorError>>()?;
    safetensors::serialize(views, Some(metadata))
}

/// A policy file that cannot start a training: the reason, for the `[init] policy` key's error.
#[derive(Debug, thiserror::Error)]
pub(super) enum ImportError {
    #[error("not a safetensors file: {0}")]
    NotSafetensors(#[from] SafeTensorError),
    #[error("missing tensor `{0}` (expected an SB3 SAC actor with sizes {1:?})")]
    Missing(String, Vec<usize>),
    #[error("tensor `{name}`: expected shape {expected:?} (the [sac] hidden sizes; [] for a layer they lack), found {found:?}")]
    Shape { name: String, expected: Vec<usize>, found: Vec<usize> },
    #[error("tensor `{0}`: expected dtype F32")]
    Dtype(String),
}

/// Read an actor of layer sizes `sizes` (`[obs, hidden…, 2]`) from the bytes of an SB3 policy
/// file — the inverse of [`sb3_actor_bytes`], bit for bit.
pub(super) fn sb3_actor_from_bytes(bytes: &[u8], sizes: &[usize]) -> Result<Mlp, ImportError> {
    let st = safetensors::SafeTensors::deserialize(bytes)?;
    let layers = sizes.len() - 1;
    let h = sizes[layers - 1];
    let tensor = |name: String, shape: Vec<usize>| -> Result<Vec<f32>, ImportError> {
        let t = st.tensor(&name).map_err(|_| ImportError::Missing(name.clone(), sizes.to_vec()))?;
        if t.shape() != shape.as_slice() {
            return Err(ImportError::Shape { name, expected: shape, found: t.shape().to_vec() });
        }
        if t.dtype() != Dtype::F32 {
            return Err(ImportError::Dtype(name));
        }
        Ok(t.data().chunks_exact(4).map(|c| f32::from_le_bytes(c.try_into().unwrap())).collect())
    };
    let mut params = Vec::new();
    for l in 0..layers - 1 {
        params.extend(tensor(format!("actor.latent_pi.{}.weight", 2 * l), vec![sizes[l + 1], sizes[l]])?);
        params.extend(tensor(format!("actor.latent_pi.{}.bias", 2 * l), vec![sizes[l + 1]])?);
    }
    let extra = format!("actor.latent_pi.{}.weight", 2 * (layers - 1));
    if let Ok(t) = st.tensor(&extra) {
        return Err(ImportError::Shape { name: extra, expected: vec![], found: t.shape().to_vec() });
    }
    let mu_w = tensor("actor.mu.weight".into(), vec![1, h])?;
    let ls_w = tensor("actor.log_std.weight".into(), vec![1, h])?;
    let mu_b = tensor("actor.mu.bias".into(), vec![1])?;
    let ls_b = tensor("actor.log_std.bias".into(), vec![1])?;
    params.extend(mu_w.into_iter().chain(ls_w).chain(mu_b).chain(ls_b));
    Ok(Mlp::from_params(sizes, params).expect("the tensors were read for these sizes"))
}

/// Write the actor atomically to `path`.
pub(super) fn write_sb3_actor(path: &Path, actor: &Mlp, metadata: HashMap<String, String>) -> Result<(), ExportError> {
    Ok(write_atomic(path, &sb3_actor_bytes(actor, metadata)?)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn names_shapes_and_layout_are_sb3s() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        let actor = Mlp::new(&[4, 8, 6, 2], &mut rng);
        let bytes = sb3_actor_bytes(&actor, HashMap::new()).unwrap();
        let st = safetensors::SafeTensors::deserialize(&bytes).unwrap();
        let shape = |n: &str| st.tensor(n).unwrap().shape().to_vec();
        assert_eq!(shape("actor.latent_pi.0.weight"), vec![8, 4]);
        assert_eq!(shape("actor.latent_pi.2.weight"), vec![6, 8]);
        assert_eq!(shape("actor.mu.weight"), vec![1, 6]);
        assert_eq!(shape("actor.log_std.bias"), vec![1]);
        assert_eq!(st.len(), 8);
        // row-major [out, in]: element (1, 2) of latent_pi.0.weight is W0[1][2]
        let w = st.tensor("actor.latent_pi.0.weight").unwrap();
        let v = f32::from_le_bytes(w.data()[4 * 6..4 * 7].try_into().unwrap());
        assert_eq!(v, actor.layer(0).0[4 + 2]);
        let ls = st.tensor("actor.log_std.weight").unwrap();
        let v = f32::from_le_bytes(ls.data()[0..4].try_into().unwrap());
        assert_eq!(v, actor.layer(2).0[6]);
        assert_eq!(st.tensor("actor.mu.weight").unwrap().dtype(), Dtype::F32);
    }

    #[test]
    fn reading_back_gives_the_same_actor_and_checks_the_sizes() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let actor = Mlp::new(&[4, 8, 6, 2], &mut rng);
        let bytes = sb3_actor_bytes(&actor, HashMap::new()).unwrap();
        assert_eq!(sb3_actor_from_bytes(&bytes, &[4, 8, 6, 2]).unwrap(), actor);
        let err = sb3_actor_from_bytes(&bytes, &[4, 8, 8, 2]).unwrap_err().to_string();
        assert!(err.contains("actor.latent_pi.2.weight") && err.contains("[8, 8]"), "{err}");
        let err = sb3_actor_from_bytes(&bytes, &[4, 8, 2]).unwrap_err().to_string();
        assert!(err.contains("actor.latent_pi.2.weight") && err.contains("found [6, 8]"), "{err}");
        let deeper = Mlp::new(&[4, 8, 8, 2], &mut rng);
        let bytes = sb3_actor_bytes(&deeper, HashMap::new()).unwrap();
        let err = sb3_actor_from_bytes(&bytes, &[4, 8, 2]).unwrap_err().to_string();
        assert!(err.contains("actor.latent_pi.2.weight"), "{err}");
        assert!(sb3_actor_from_bytes(b"not a file", &[4, 8, 2]).unwrap_err().to_string().contains("safetensors"));
    }
}
