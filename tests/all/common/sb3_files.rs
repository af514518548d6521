//! Writing small SB3-style safetensors policy files for tests.

#![allow(dead_code)]

use std::path::Path;

use safetensors::tensor::TensorView;
use safetensors::Dtype;

/// A tensor to write: name, shape, values (written as `f32` unless `f64` is set).
pub(crate) struct T {
    pub name: String,
    pub shape: Vec<usize>,
    pub values: Vec<f64>,
    pub dtype: Dtype,
}

pub(crate) fn t(name: &str, shape: &[usize], values: &[f64]) -> T {
    T { name: name.into(), shape: shape.to_vec(), values: values.to_vec(), dtype: Dtype::F32 }
}

/// A linear layer's two tensors `{prefix}.weight (out, in)` and `{prefix}.bias (out)`.
pub(crate) fn linear(prefix: &str, out: usize, inp: usize, w: &[f64], b: &[f64]) -> Vec<T> {
    assert_eq!(w.len(), out * inp);
    vec![t(&format!("{prefix}.weight"), &[out, inp], w), t(&format!("{prefix}.bias"), &[out], b)]
}

/// Deterministic pseudo-random values in [−0.5, 0.5) (a small LCG; exact in f32).
pub(crate) fn values(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    (0..n)
        .map(|_| {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((s >> 40) as f64 / (1u64 << 24) as f64) - 0.5
        })
        .collect()
}

pub(crate) fn bytes(tensors: &[T]) -> Vec<u8> {
    let raw: Vec<Vec<u8>> = tensors
        .iter()
        .map(|t| match t.dtype {
            Dtype::F64 => t.values.iter().flat_map(|v| v.to_le_bytes()).collect(),
            Dtype::F32 => t.values.iter().flat_map(|v| (*v as f32).to_le_bytes()).collect(),
            Dtype::I32 => t.values.iter().flat_map(|v| (*v as i32).to_le_bytes()).collect(),
            other => panic!("test helper: dtype {other:?}"),
        })
        .collect();
    let views: Vec<(String, TensorView<'_>)> = tensors
        .iter()
        .zip(&raw)
        .map(|(t, r)| (t.name.clone(), TensorView::new(t.dtype, t.shape.clone(), r).unwrap()))
        .collect();
    safetensors::serialize(views, None).unwrap()
}

pub(crate) fn write(path: &Path, tensors: &[T]) {
    std::fs::write(path, bytes(tensors)).unwrap();
}
