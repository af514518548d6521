//! A batched multilayer perceptron with ReLU hidden layers, a linear output layer and
//! hand-written backpropagation on `matrixmultiply`'s single-threaded SGEMM.
//!
//! Layer `l` computes `Y_l = X_l W_lᵀ + 1 b_lᵀ` for a row-major batch `X_l` (`n × in_l`), with the
//! weight `W_l` stored `[out_l, in_l]` row-major (PyTorch's `nn.Linear` layout, so a policy
//! exports without transposing), and `X_{l+1} = ReLU(Y_l)` for every layer but the last.
//! Backward, for `G_l = ∂L/∂Y_l`:
//!
//! * `∂L/∂W_l = G_lᵀ X_l`, `∂L/∂b_l = 1ᵀ G_l` (accumulated into the gradient buffer);
//! * `∂L/∂X_l = G_l W_l`, and `G_{l−1} = ∂L/∂X_l ⊙ [Y_{l−1} > 0]`.
//!
//! Parameters live in one flat `Vec<f32>` (per layer: weight, then bias), so Adam, Polyak
//! averaging and checkpointing work on plain slices. Nothing allocates after
//! [`MlpCache::new`]; the single-threaded GEMM makes every result bit-reproducible.

use rand::Rng;

/// A parameter vector of the wrong length for the layer sizes.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("expected {expected} parameters for sizes {sizes:?}, found {found}")]
pub struct ParamCountError {
    /// Parameters the sizes need, `Σ (in_l + 1)·out_l`.
    pub expected: usize,
    /// The layer sizes `[in, hidden…, out]`.
    pub sizes: Vec<usize>,
    /// Parameters given.
    pub found: usize,
}

/// Network shape and parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Mlp {
    /// `[in, hidden…, out]`.
    sizes: Vec<usize>,
    /// Per layer: `W` (`out × in`, row-major) then `b` (`out`).
    pub params: Vec<f32>,
}

/// Activations and scratch space for batches of up to `capacity` rows.
#[derive(Debug, Clone)]
pub struct MlpCache {
    capacity: usize,
    /// `acts[0]` = input, `acts[l + 1]` = output of layer `l` (after ReLU for hidden layers).
    acts: Vec<Vec<f32>>,
    /// Two gradient buffers, used alternately while walking back through the layers.
    delta: [Vec<f32>; 2],
    rows: usize,
}

impl Mlp {
    /// PyTorch's default `nn.Linear` initialisation: `W, b ~ U(−1/√in, 1/√in)`.
    pub fn new<R: Rng>(sizes: &[usize], rng: &mut R) -> Self {
        assert!(sizes.len() >= 2 && sizes.iter().all(|&s| s > 0), "an MLP needs at least an input and an output size");
        let mut params = Vec::with_capacity(Self::param_count_of(sizes));
        for w in sizes.windows(2) {
            let bound = 1.0 / (w[0] as f32).sqrt();
            for _ in 0..(w[0] * w[1] + w[1]) {
                params.push(rng.random_range(-bound..bound));
            }
        }
        Mlp { sizes: sizes.to_vec(), params }
    }

    /// A network with the given parameters (length checked).
    pub fn from_params(sizes: &[usize], params: Vec<f32>) -> Result<Self, ParamCountError> {
        let n = Self::param_count_of(sizes);
        if params.len() != n {
            return Err(ParamCountError { expected: n, sizes: sizes.to_vec(), found: params.len() });
        }
        Ok(Mlp { sizes: sizes.to_vec(), params })
    }

    fn param_count_of(sizes: &[usize]) -> usize {
        sizes.windows(2).map(|w| w[0] * w[1] + w[1]).sum()
    }

    /// Layer widths `[in, hidden…, out]`.
    pub fn sizes(&self) -> &[usize] {
        &self.sizes
    }

    /// Width of an input row.
    pub fn input_size(&self) -> usize {
        self.sizes[0]
    }

    /// Width of an output row.
    pub fn output_size(&self) -> usize {
        *self.sizes.last().unwrap()
    }

    /// Number of linear layers (hidden ones and the output one).
    pub fn num_layers(&self) -> usize {
        self.sizes.len() - 1
    }

    /// Offsets of layer `l`'s weight and bias in [`Mlp::params`].
    pub fn layer_offsets(&self, l: usize) -> (usize, usize) {
        let w = Self::param_count_of(&self.sizes[..=l]);
        (w, w + self.sizes[l] * self.sizes[l + 1])
    }

    /// Weight (`out × in`) and bias of layer `l`.
    pub fn layer(&self, l: usize) -> (&[f32], &[f32]) {
        let (w, b) = self.layer_offsets(l);
        let out = self.sizes[l + 1];
        (&self.params[w..b], &self.params[b..b + out])
    }

    /// Forward pass on `rows` inputs (`x`, row-major `rows × in`); returns the output
    /// (`rows × out`), which stays in the cache for [`Mlp::backward`].
    pub fn forward<'c>(&self, x: &[f32], rows: usize, cache: &'c mut MlpCache) -> &'c [f32] {
        assert!(rows <= cache.capacity, "batch of {rows} rows exceeds the cache capacity {}", cache.capacity);
        assert_eq!(x.len(), rows * self.sizes[0]);
        cache.rows = rows;
        cache.acts[0][..x.len()].copy_from_slice(x);
        let last = self.num_layers() - 1;
        for l in 0..=last {
            let (n_in, n_out) = (self.sizes[l], self.sizes[l + 1]);
            let (w, b) = self.layer(l);
            let (before, after) = cache.acts.split_at_mut(l + 1);
            let input = &before[l][..rows * n_in];
            let out = &mut after[0][..rows * n_out];
            for r in 0..rows {
                out[r * n_out..(r + 1) * n_out].copy_from_slice(b);
            }
            // out += X Wᵀ  (m = rows, k = n_in, n = n_out; Wᵀ[k][j] = W[j][k])
            unsafe {
                matrixmultiply::sgemm(
                    rows,
                    n_in,
                    n_out,
                    1.0,
                    input.as_ptr(),
                    n_in as isize,
                    1,
                    w.as_ptr(),
                    1,
                    n_in as isize,
                    1.0,
                    out.as_mut_ptr(),
                    n_out as isize,
                    1,
                );
            }
            if l < last {
                for v in out.iter_mut() {
                    *v = v.max(0.0);
                }
            }
        }
        &cache.acts[last + 1][..rows * self.output_size()]
    }

    /// Backward pass for the batch of the last [`Mlp::forward`] with this cache, given
    /// `d_out = ∂L/∂Y` (`rows × out`). Adds `∂L/∂θ` into `grad` when given (same layout as
    /// `params`), and writes `∂L/∂X` into `d_input` when given.
    pub fn backward(
        &self,
        cache: &mut MlpCache,
        d_out: &[f32],
        mut grad: Option<&mut [f32]>,
        d_input: Option<&mut [f32]>,
    ) {
        let rows = cache.rows;
        assert_eq!(d_out.len(), rows * self.output_size());
        if let Some(g) = grad.as_deref() {
            assert_eq!(g.len(), self.params.len());
        }
        let last = self.num_layers() - 1;
        let MlpCache { acts, delta, .. } = cache;
        let [d_a, d_b] = delta;
        d_a[..d_out.len()].copy_from_slice(d_out);
        let (mut cur, mut next) = (d_a, d_b);
        let mut d_input = d_input;
        for l in (0..=last).rev() {
            let (n_in, n_out) = (self.sizes[l], self.sizes[l + 1]);
            let (wo, bo) = self.layer_offsets(l);
            let g_l = &cur[..rows * n_out];
            let x_l = &acts[l][..rows * n_in];
            if let Some(grad) = grad.as_deref_mut() {
                let (gw, gb) = grad[wo..bo + n_out].split_at_mut(n_in * n_out);
                // ∂W += Gᵀ X  (m = n_out, k = rows, n = n_in; Gᵀ[o][r] = G[r][o])
                unsafe {
                    matrixmultiply::sgemm(
                        n_out,
                        rows,
                        n_in,
                        1.0,
                        g_l.as_ptr(),
                        1,
                        n_out as isize,
                        x_l.as_ptr(),
                        n_in as isize,
                        1,
                        1.0,
                        gw.as_mut_ptr(),
                        n_in as isize,
                        1,
                    );
                }
                for r in 0..rows {
                    for (b, g) in gb.iter_mut().zip(&g_l[r * n_out..(r + 1) * n_out]) {
                        *b += g;
                    }
                }
            }
            if l == 0 && d_input.is_none() {
                break;
            }
            // ∂X = G W  (m = rows, k = n_out, n = n_in)
            let w = &self.params[wo..bo];
            let target: &mut [f32] = if l == 0 { d_input.as_deref_mut().unwrap() } else { &mut next[..rows * n_in] };
            assert_eq!(target.len(), rows * n_in);
            unsafe {
                matrixmultiply::sgemm(
                    rows,
                    n_out,
                    n_in,
                    1.0,
                    g_l.as_ptr(),
                    n_out as isize,
                    1,
                    w.as_ptr(),
                    n_in as isize,
                    1,
                    0.0,
                    target.as_mut_ptr(),
                    n_in as isize,
                    1,
                );
            }
            if l > 0 {
                // through the ReLU of layer l − 1: its output is acts[l]
                for (d, &a) in target.iter_mut().zip(x_l) {
                    if a <= 0.0 {
                        *d = 0.0;
                    }
                }
                std::mem::swap(&mut cur, &mut next);
            }
        }
    }
}

impl MlpCache {
    /// Buffers for `net`-shaped batches of up to `capacity` rows.
    pub fn new(net: &Mlp, capacity: usize) -> Self {
        let acts = net.sizes.iter().map(|&s| vec![0.0; s * capacity]).collect();
        let widest = net.sizes.iter().copied().max().unwrap();
        MlpCache { capacity, acts, delta: [vec![0.0; widest * capacity], vec![0.0; widest * capacity]], rows: 0 }
    }

    /// The output of the last forward pass.
    pub fn output(&self) -> &[f32] {
        let out = self.acts.last().unwrap();
        &out[..self.rows * (out.len() / self.capacity)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// L = Σ c ⊙ f(X) for fixed random c: its exact gradients are the backward pass with
    /// d_out = c. Checked against central differences of the f32 network evaluated in f64
    /// sums, step 1e−3: small enough that few pre-activations cross a ReLU kink (a step of
    /// 1e−2 gives a 3 % error from kinks alone), large enough that f32 rounding (~1e−7
    /// relative) stays below 1e−4 per entry; the bound is on the relative error of the whole
    /// gradient vector, 1e−3.
    fn loss(net: &Mlp, x: &[f32], rows: usize, c: &[f32]) -> f64 {
        let mut cache = MlpCache::new(net, rows);
        net.forward(x, rows, &mut cache).iter().zip(c).map(|(&y, &c)| y as f64 * c as f64).sum()
    }

    #[test]
    #[allow(
        clippy::needless_range_loop,
        reason = "index loops follow the matrix formulas (several arrays share the index)"
    )]
    fn backprop_matches_finite_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let sizes = [5, 7, 6, 2];
        let net = Mlp::new(&sizes, &mut rng);
        let rows = 9;
        let x: Vec<f32> = (0..rows * 5).map(|_| rng.random_range(-1.0..1.0)).collect();
        let c: Vec<f32> = (0..rows * 2).map(|_| rng.random_range(-1.0..1.0)).collect();
        let mut cache = MlpCache::new(&net, 16);
        net.forward(&x, rows, &mut cache);
        let mut grad = vec![0.0f32; net.params.len()];
        let mut dx = vec![0.0f32; x.len()];
        net.backward(&mut cache, &c, Some(&mut grad), Some(&mut dx));

        let h = 1e-3f32;
        let mut num = vec![0.0f64; net.params.len()];
        for i in 0..net.params.len() {
            let mut p = net.clone();
            p.params[i] += h;
            let up = loss(&p, &x, rows, &c);
            p.params[i] -= 2.0 * h;
            let down = loss(&p, &x, rows, &c);
            num[i] = (up - down) / (2.0 * h as f64);
        }
        let err: f64 = grad.iter().zip(&num).map(|(&a, &b)| (a as f64 - b).powi(2)).sum::<f64>().sqrt();
        let norm: f64 = num.iter().map(|b| b * b).sum::<f64>().sqrt();
        assert!(err / norm < 1e-3, "parameter gradient relative error {}", err / norm);

        let mut num_x = vec![0.0f64; x.len()];
        for i in 0..x.len() {
            let mut xp = x.clone();
            xp[i] += h;
            let up = loss(&net, &xp, rows, &c);
            xp[i] -= 2.0 * h;
            let down = loss(&net, &xp, rows, &c);
            num_x[i] = (up - down) / (2.0 * h as f64);
        }
        let err: f64 = dx.iter().zip(&num_x).map(|(&a, &b)| (a as f64 - b).powi(2)).sum::<f64>().sqrt();
        let norm: f64 = num_x.iter().map(|b| b * b).sum::<f64>().sqrt();
        assert!(err / norm < 1e-3, "input gradient relative error {}", err / norm);
    }

    #[test]
    fn forward_matches_a_hand_computed_network() {
        // 2 → 2 (ReLU) → 1: W0 = [[1, −1], [2, 0.5]], b0 = [0, −1], W1 = [[3, −2]], b1 = [0.5].
        let net = Mlp::from_params(&[2, 2, 1], vec![1.0, -1.0, 2.0, 0.5, 0.0, -1.0, 3.0, -2.0, 0.5]).unwrap();
        let mut cache = MlpCache::new(&net, 2);
        // x = [1, 2]: h = ReLU([−1, 2]) = [0, 2], y = −4 + 0.5; x = [2, 0]: h = [2, 3], y = 6 − 6 + 0.5.
        let y = net.forward(&[1.0, 2.0, 2.0, 0.0], 2, &mut cache);
        assert_eq!(y, &[-3.5, 0.5]);
        assert!(Mlp::from_params(&[2, 2, 1], vec![0.0; 8]).is_err());
    }
}
