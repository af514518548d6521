//! The SB3 SAC actor network (`docs/controllers.md`, `type = "sac"`): hidden layers
//! `h_{k+1} = ReLU(W_k h_k + b_k)` from the observation `h_0 = o`, then two linear heads
//! `μ = W_μ h_L + b_μ` and `log σ = W_σ h_L + b_σ` (SB3's `latent_pi`, `mu`, `log_std`).
//!
//! Arithmetic is `f64` on the stored weights, widened exactly (weights that are `f32` values —
//! all of an SB3 file's — stay in memory as `f32`, halving the traffic, and are widened as they
//! are read), so the result does not depend on the machine's SIMD width and matches the spec's
//! test vectors, which were computed the same way. (PyTorch evaluates the same network in `f32`;
//! the two differ by ~1e-6 relative, far below anything the closed loop can resolve.)

/// SB3's clamp of the `log_std` head, `log σ ∈ [−20, 2]`: the lower end.
pub const LOG_STD_MIN: f64 = -20.0;
/// The upper end of SB3's clamp of `log σ`.
pub const LOG_STD_MAX: f64 = 2.0;

/// A dense layer `y = W x + b`, `W` of shape `(out, in)`.
///
/// `W` is stored transposed (column `j` of `W` contiguous), so `y = b + Σ_j x_j W[:, j]` reads
/// contiguous blocks of weights, and inputs with `x_j = 0` — most of them after a ReLU — are
/// skipped. Skipping is exact because the weights are finite (checked at construction):
/// `y + 0·w = y`.
#[derive(Clone, PartialEq)]
pub struct Dense {
    in_dim: usize,
    out_dim: usize,
    /// `w_t[j·out + i] = W[i][j]`.
    w_t: Weights,
    b: Vec<f64>,
}

/// Transposed weights, as `f32` when every value is exactly an `f32`.
#[derive(Clone, PartialEq)]
enum Weights {
    F32(Vec<f32>),
    F64(Vec<f64>),
}

impl Weights {
    fn new(w: Vec<f64>) -> Self {
        if w.iter().all(|&v| (v as f32) as f64 == v) {
            Weights::F32(w.iter().map(|&v| v as f32).collect())
        } else {
            Weights::F64(w)
        }
    }

    fn to_f64(&self) -> Vec<f64> {
        match self {
            Weights::F32(w) => w.iter().map(|&v| v as f64).collect(),
            Weights::F64(w) => w.clone(),
        }
    }
}

/// A layer or a chain of layers that does not form a network.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NetworkError {
    /// A layer with no outputs or no inputs.
    #[error("empty layer ({out_dim}×{in_dim})")]
    EmptyLayer {
        /// Number of outputs given.
        out_dim: usize,
        /// Number of inputs given.
        in_dim: usize,
    },
    /// The weight and bias lengths are not `out·in` and `out`.
    #[error("weight has {weights} values and bias {biases}, expected {} and {out_dim} for a {out_dim}×{in_dim} layer", out_dim * in_dim)]
    LayerSize {
        /// Number of weight values given.
        weights: usize,
        /// Number of bias values given.
        biases: usize,
        /// The layer's number of outputs.
        out_dim: usize,
        /// The layer's number of inputs.
        in_dim: usize,
    },
    /// A weight or bias is NaN or infinite (the value).
    #[error("non-finite parameter {0}")]
    NonFinite(f64),
    /// A hidden layer's input width differs from the previous hidden layer's output width.
    #[error("hidden layer {layer} takes {inputs} inputs, the previous layer gives {width}")]
    HiddenInputs {
        /// Index of the hidden layer, from 0.
        layer: usize,
        /// Its input width.
        inputs: usize,
        /// The width it is given.
        width: usize,
    },
    /// A head's input width differs from the last hidden layer's output width (without hidden
    /// layers: from the `mu` head's input width, the observation width).
    #[error("the {head} head takes {inputs} inputs, the last hidden layer gives {width}")]
    HeadInputs {
        /// `mu` or `log_std`.
        head: &'static str,
        /// The head's input width.
        inputs: usize,
        /// The width it is given.
        width: usize,
    },
    /// The `mu` and `log_std` heads have different numbers of outputs.
    #[error("mu has {mu} outputs but log_std {log_std}")]
    HeadOutputs {
        /// Outputs of the `mu` head.
        mu: usize,
        /// Outputs of the `log_std` head.
        log_std: usize,
    },
}

impl Dense {
    /// From PyTorch's row-major weight `w[i·in + j] = W[i][j]` and bias `b[i]`.
    pub fn from_row_major(out_dim: usize, in_dim: usize, w: &[f64], b: &[f64]) -> Result<Self, NetworkError> {
        if out_dim == 0 || in_dim == 0 {
            return Err(NetworkError::EmptyLayer { out_dim, in_dim });
        }
        if w.len() != out_dim * in_dim || b.len() != out_dim {
            return Err(NetworkError::LayerSize { weights: w.len(), biases: b.len(), out_dim, in_dim });
        }
        if let Some(v) = w.iter().chain(b).find(|v| !v.is_finite()) {
            return Err(NetworkError::NonFinite(*v));
        }
        let mut w_t = vec![0.0; w.len()];
        for i in 0..out_dim {
            for j in 0..in_dim {
                w_t[j * out_dim + i] = w[i * in_dim + j];
            }
        }
        Ok(Dense { in_dim, out_dim, w_t: Weights::new(w_t), b: b.to_vec() })
    }

    /// Number of inputs (columns of `W`).
    pub fn in_dim(&self) -> usize {
        self.in_dim
    }

    /// Number of outputs (rows of `W`).
    pub fn out_dim(&self) -> usize {
        self.out_dim
    }

    /// `y = W x + b`; `x.len() == in`, `y.len() == out`; `scratch` holds at least `in` entries.
    ///
    /// The nonzero inputs are gathered first; then each block of outputs is accumulated in
    /// registers over them, `y_i = (…((b_i + W_{i,j1} x_{j1}) + W_{i,j2} x_{j2}) …)` in increasing
    /// `j`. Products and sums are separate roundings (never fused), so every target and block size
    /// computes the same bits.
    #[inline]
    pub fn apply(&self, x: &[f64], y: &mut [f64], scratch: &mut Scratch) {
        debug_assert_eq!(x.len(), self.in_dim);
        debug_assert_eq!(y.len(), self.out_dim);
        let n = scratch.gather(x);
        let (idx, val) = (&scratch.idx[..n], &scratch.val[..n]);
        match &self.w_t {
            Weights::F32(w) => dispatch(w, &self.b, idx, val, y),
            Weights::F64(w) => dispatch(w, &self.b, idx, val, y),
        }
    }

    /// Stack two layers with the same input into one whose output is `[self; other]`.
    fn stacked(&self, other: &Dense) -> Dense {
        assert_eq!(self.in_dim, other.in_dim);
        let out_dim = self.out_dim + other.out_dim;
        let mut w_t = Vec::with_capacity(out_dim * self.in_dim);
        let (wa, wb) = (self.w_t.to_f64(), other.w_t.to_f64());
        for (a, b) in wa.chunks_exact(self.out_dim).zip(wb.chunks_exact(other.out_dim)) {
            w_t.extend_from_slice(a);
            w_t.extend_from_slice(b);
        }
        let b = self.b.iter().chain(&other.b).copied().collect();
        Dense { in_dim: self.in_dim, out_dim, w_t: Weights::new(w_t), b }
    }
}

/// A weight type widened exactly to `f64`.
trait Weight: Copy + Into<f64> {}
impl Weight for f32 {}
impl Weight for f64 {}

/// `y = b + Σ_{j ∈ idx} val_j W[:, j]` on the best kernel for this CPU.
#[inline]
fn dispatch<W: Weight>(w_t: &[W], b: &[f64], idx: &[usize], val: &[f64], y: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx512f") {
        // SAFETY: the CPU supports AVX-512F (checked just above).
        return unsafe { kernel_avx512(w_t, b, idx, val, y) };
    }
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above).
        return unsafe { kernel_avx2(w_t, b, idx, val, y) };
    }
    kernel::<16, W>(w_t, b, idx, val, y)
}

/// [`kernel`] compiled for AVX2 (wider registers, same operations: AVX2 does not enable FMA, so
/// the bits are those of the portable path).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn kernel_avx2<W: Weight>(w_t: &[W], b: &[f64], idx: &[usize], val: &[f64], y: &mut [f64]) {
    kernel::<32, W>(w_t, b, idx, val, y)
}

/// [`kernel`] compiled for AVX-512F (no FMA either; 8 registers of 8 sums).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn kernel_avx512<W: Weight>(w_t: &[W], b: &[f64], idx: &[usize], val: &[f64], y: &mut [f64]) {
    kernel::<64, W>(w_t, b, idx, val, y)
}

/// The kernel: blocks of `BLOCK` outputs accumulated in registers (8 SSE2, AVX2 or AVX-512 registers,
/// enough independent sums to hide the adder's latency) over the gathered nonzero inputs.
#[inline(always)]
fn kernel<const BLOCK: usize, W: Weight>(w_t: &[W], b: &[f64], idx: &[usize], val: &[f64], y: &mut [f64]) {
    let out = b.len();
    let blocks = out / BLOCK;
    for blk in 0..blocks {
        let i0 = blk * BLOCK;
        let mut acc: [f64; BLOCK] = b[i0..i0 + BLOCK].try_into().unwrap();
        for (&j, &xj) in idx.iter().zip(val) {
            let w: &[W; BLOCK] = w_t[j * out + i0..j * out + i0 + BLOCK].try_into().unwrap();
            for c in 0..BLOCK {
                acc[c] += w[c].into() * xj;
            }
        }
        y[i0..i0 + BLOCK].copy_from_slice(&acc);
    }
    for i in blocks * BLOCK..out {
        let mut s = b[i];
        for (&j, &xj) in idx.iter().zip(val) {
            s += w_t[j * out + i].into() * xj;
        }
        y[i] = s;
    }
}

/// The nonzero inputs of a layer, gathered (preallocated; part of [`ActorWorkspace`]).
#[derive(Debug, Clone)]
pub struct Scratch {
    idx: Vec<usize>,
    val: Vec<f64>,
}

impl Scratch {
    /// Buffers for layers of up to `width` inputs.
    pub fn new(width: usize) -> Self {
        Scratch { idx: vec![0; width], val: vec![0.0; width] }
    }

    /// Gather the indices and values of the nonzero entries of `x`; their count.
    #[inline]
    fn gather(&mut self, x: &[f64]) -> usize {
        let mut n = 0;
        for (j, &v) in x.iter().enumerate() {
            if v != 0.0 {
                self.idx[n] = j;
                self.val[n] = v;
                n += 1;
            }
        }
        n
    }
}

/// The actor: `L ≥ 0` hidden ReLU layers and the `μ`/`log σ` heads, fused into one layer of
/// `2·act_dim` outputs (`μ` first).
#[derive(Clone, PartialEq)]
pub struct SacActor {
    hidden: Vec<Dense>,
    heads: Dense,
    obs_dim: usize,
    act_dim: usize,
}

/// The actor's raw outputs for one observation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActorOutput<'a> {
    /// The mean `μ(o)` of the action Gaussian, before the `tanh` squashing (one per action).
    pub mu: &'a [f64],
    /// Before the clamp to `[LOG_STD_MIN, LOG_STD_MAX]`.
    pub log_std: &'a [f64],
}

/// Preallocated buffers of one actor evaluation, so a call allocates nothing.
#[derive(Debug, Clone)]
pub struct ActorWorkspace {
    ping: Vec<f64>,
    pong: Vec<f64>,
    out: Vec<f64>,
    scratch: Scratch,
}

impl SacActor {
    /// Chain `hidden` layers and the two heads; every layer's input must be the previous output.
    pub fn new(hidden: Vec<Dense>, mu: Dense, log_std: Dense) -> Result<Self, NetworkError> {
        let obs_dim = hidden.first().unwrap_or(&mu).in_dim;
        let mut width = obs_dim;
        for (k, layer) in hidden.iter().enumerate() {
            if layer.in_dim != width {
                return Err(NetworkError::HiddenInputs { layer: k, inputs: layer.in_dim, width });
            }
            width = layer.out_dim;
        }
        for (name, head) in [("mu", &mu), ("log_std", &log_std)] {
            if head.in_dim != width {
                return Err(NetworkError::HeadInputs { head: name, inputs: head.in_dim, width });
            }
        }
        if mu.out_dim != log_std.out_dim {
            return Err(NetworkError::HeadOutputs { mu: mu.out_dim, log_std: log_std.out_dim });
        }
        let act_dim = mu.out_dim;
        Ok(SacActor { heads: mu.stacked(&log_std), hidden, obs_dim, act_dim })
    }

    /// Width of the observation the actor takes (the first layer's inputs).
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Number of actions (outputs of each head).
    pub fn act_dim(&self) -> usize {
        self.act_dim
    }

    /// Widths of the hidden layers, in order.
    pub fn hidden_widths(&self) -> Vec<usize> {
        self.hidden.iter().map(|l| l.out_dim).collect()
    }

    /// Buffers sized for this actor.
    pub fn workspace(&self) -> ActorWorkspace {
        let w = self.hidden.iter().map(|l| l.out_dim).max().unwrap_or(0).max(self.obs_dim);
        ActorWorkspace {
            ping: vec![0.0; w],
            pong: vec![0.0; w],
            out: vec![0.0; 2 * self.act_dim],
            scratch: Scratch::new(w),
        }
    }

    /// `μ(o)` and the unclamped `log σ(o)`. Panics if `obs.len() != obs_dim` or the workspace
    /// belongs to another shape of actor (programming errors, not input errors).
    pub fn forward<'w>(&self, obs: &[f64], ws: &'w mut ActorWorkspace) -> ActorOutput<'w> {
        assert_eq!(obs.len(), self.obs_dim, "observation length");
        let ActorWorkspace { ping, pong, out, scratch } = ws;
        let mut width = self.obs_dim;
        ping[..width].copy_from_slice(obs);
        for layer in &self.hidden {
            let y = &mut pong[..layer.out_dim];
            layer.apply(&ping[..width], y, scratch);
            for v in y.iter_mut() {
                *v = v.max(0.0);
            }
            width = layer.out_dim;
            std::mem::swap(ping, pong);
        }
        self.heads.apply(&ping[..width], out, scratch);
        let (mu, log_std) = out.split_at(self.act_dim);
        ActorOutput { mu, log_std }
    }
}

/// Shapes only (a policy has ~10⁵ weights).
impl std::fmt::Debug for Dense {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Dense({}→{})", self.in_dim, self.out_dim)
    }
}

impl std::fmt::Debug for SacActor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "SacActor({}", self.obs_dim)?;
        for l in &self.hidden {
            write!(f, "→{}", l.out_dim)?;
        }
        write!(f, "→{} mu, {} log_std)", self.act_dim, self.act_dim)
    }
}

/// `log σ` clamped to SB3's range.
#[inline]
pub(crate) fn clamp_log_std(log_std: f64) -> f64 {
    log_std.clamp(LOG_STD_MIN, LOG_STD_MAX)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny() -> SacActor {
        // 2 → 3 → 2 → heads(1)
        let l0 = Dense::from_row_major(3, 2, &[1.0, -1.0, 0.5, 2.0, -3.0, 0.25], &[0.0, -1.0, 0.5]).unwrap();
        let l1 = Dense::from_row_major(2, 3, &[1.0, 1.0, 1.0, -2.0, 0.5, 4.0], &[0.1, 0.2]).unwrap();
        let mu = Dense::from_row_major(1, 2, &[0.5, -0.25], &[0.05]).unwrap();
        let ls = Dense::from_row_major(1, 2, &[-1.0, 3.0], &[-0.5]).unwrap();
        SacActor::new(vec![l0, l1], mu, ls).unwrap()
    }

    #[test]
    fn tiny_network_by_hand() {
        let a = tiny();
        let mut ws = a.workspace();
        // o = [1, 2]: layer 0 pre = [1−2, 0.5+4−1, −3+0.5+0.5] = [−1, 3.5, −2] → ReLU [0, 3.5, 0]
        // layer 1 pre = [3.5+0.1, 1.75+0.2] = [3.6, 1.95] → ReLU same
        // mu = 0.5·3.6 − 0.25·1.95 + 0.05 = 1.3625; log_std = −3.6 + 5.85 − 0.5 = 1.75
        let out = a.forward(&[1.0, 2.0], &mut ws);
        assert!((out.mu[0] - 1.3625).abs() < 1e-15, "{}", out.mu[0]);
        assert!((out.log_std[0] - 1.75).abs() < 1e-15, "{}", out.log_std[0]);
        // o = [−1, 0]: layer 0 pre = [−1, −0.5−1, 3+0.5] → [0, 0, 3.5]; layer 1 = [3.6, 14.2]
        // mu = 1.8 − 3.55 + 0.05 = −1.7; log_std = −3.6 + 42.6 − 0.5 = 38.5 (unclamped)
        let out = a.forward(&[-1.0, 0.0], &mut ws);
        assert!((out.mu[0] + 1.7).abs() < 1e-14 && (out.log_std[0] - 38.5).abs() < 1e-13);
        assert_eq!(clamp_log_std(38.5), 2.0);
        assert_eq!(clamp_log_std(-30.0), -20.0);
        assert_eq!(a.hidden_widths(), vec![3, 2]);
        assert_eq!(format!("{a:?}"), "SacActor(2→3→2→1 mu, 1 log_std)");
    }

    fn w_t_f64(d: &Dense) -> Vec<f64> {
        d.w_t.to_f64()
    }

    #[test]
    fn every_kernel_computes_the_same_bits() {
        // 40 → 140 outputs (two 64-blocks and a remainder of 12), a third of the inputs zero
        let (out, inp) = (140, 40);
        let v = |k: usize| ((k * 7919 % 1000) as f64 - 500.0) / 337.0;
        let w: Vec<f64> = (0..out * inp).map(v).collect();
        let b: Vec<f64> = (0..out).map(|k| v(k + 13)).collect();
        let x: Vec<f64> = (0..inp).map(|j| if j % 3 == 0 { 0.0 } else { v(j + 101) }).collect();
        let d = Dense::from_row_major(out, inp, &w, &b).unwrap();
        let naive: Vec<f64> =
            (0..out).map(|i| (0..inp).filter(|&j| x[j] != 0.0).fold(b[i], |s, j| s + w[i * inp + j] * x[j])).collect();
        let mut sc = Scratch::new(inp);
        let mut y = vec![0.0; out];
        d.apply(&x, &mut y, &mut sc);
        assert_eq!(y, naive, "dispatching kernel, f64 weights");
        assert!(matches!(d.w_t, Weights::F64(_)));
        let n = sc.gather(&x);
        let (idx, val) = (sc.idx[..n].to_vec(), sc.val[..n].to_vec());
        let (idx, val) = (&idx[..], &val[..]);
        for run in [kernel::<1, f64>, kernel::<16, f64>, kernel::<32, f64>, kernel::<64, f64>] {
            let mut y = vec![0.0; out];
            run(&w_t_f64(&d), &b, idx, val, &mut y);
            assert_eq!(y, naive);
        }
        // weights that are f32 values are stored as f32 and give the same bits
        let w32: Vec<f64> = w.iter().map(|&v| v as f32 as f64).collect();
        let d32 = Dense::from_row_major(out, inp, &w32, &b).unwrap();
        assert!(matches!(d32.w_t, Weights::F32(_)));
        let naive32: Vec<f64> = (0..out)
            .map(|i| (0..inp).filter(|&j| x[j] != 0.0).fold(b[i], |s, j| s + w32[i * inp + j] * x[j]))
            .collect();
        d32.apply(&x, &mut y, &mut sc);
        assert_eq!(y, naive32, "dispatching kernel, f32 weights");
        let Weights::F32(wt32) = &d32.w_t else { unreachable!() };
        for run in [kernel::<1, f32>, kernel::<16, f32>, kernel::<32, f32>, kernel::<64, f32>] {
            let mut y = vec![0.0; out];
            run(wt32, &b, idx, val, &mut y);
            assert_eq!(y, naive32);
        }
    }

    #[test]
    fn no_hidden_layer_and_shape_errors() {
        let mu = Dense::from_row_major(1, 2, &[2.0, 3.0], &[1.0]).unwrap();
        let ls = Dense::from_row_major(1, 2, &[0.0, 0.0], &[-1.0]).unwrap();
        let a = SacActor::new(vec![], mu.clone(), ls.clone()).unwrap();
        let mut ws = a.workspace();
        assert_eq!(a.forward(&[1.0, -1.0], &mut ws).mu[0], 0.0);
        let l0 = Dense::from_row_major(3, 2, &[0.0; 6], &[0.0; 3]).unwrap();
        assert!(SacActor::new(vec![l0], mu, ls).unwrap_err().to_string().contains("mu head takes 2 inputs"));
        assert!(Dense::from_row_major(1, 2, &[1.0, f64::NAN], &[0.0]).unwrap_err().to_string().contains("non-finite"));
        assert!(Dense::from_row_major(2, 2, &[1.0; 3], &[0.0; 2]).is_err());
    }
}
