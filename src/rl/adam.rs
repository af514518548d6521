//! Adam (Kingma & Ba) with PyTorch's defaults and update order (no weight decay, no AMSGrad).
//!
//! For step `t = 1, 2, …` and gradient `g`:
//! `m ← β1 m + (1 − β1) g`, `v ← β2 v + (1 − β2) g²`,
//! `θ ← θ − (lr / (1 − β1ᵗ)) · m / (√v / √(1 − β2ᵗ) + ε)`.

/// Optimiser state for one flat parameter vector.
#[derive(Debug, Clone, PartialEq)]
pub struct Adam {
    /// Learning rate `lr`.
    pub lr: f32,
    /// Decay `β1` of the first-moment average `m` (PyTorch's 0.9).
    pub beta1: f32,
    /// Decay `β2` of the second-moment average `v` (PyTorch's 0.999).
    pub beta2: f32,
    /// `ε` added to the bias-corrected `√v` in the denominator (PyTorch's 1e−8).
    pub eps: f32,
    /// Steps taken.
    pub t: u64,
    /// First-moment average `m` per parameter (not bias-corrected).
    pub m: Vec<f32>,
    /// Second-moment average `v` of the squared gradient per parameter (not bias-corrected).
    pub v: Vec<f32>,
}

impl Adam {
    /// PyTorch defaults: `β = (0.9, 0.999)`, `ε = 1e−8`.
    pub fn new(n: usize, lr: f32) -> Self {
        Adam { lr, beta1: 0.9, beta2: 0.999, eps: 1e-8, t: 0, m: vec![0.0; n], v: vec![0.0; n] }
    }

    /// One step on `params` with gradient `grad`.
    pub fn step(&mut self, params: &mut [f32], grad: &[f32]) {
        assert_eq!(params.len(), self.m.len());
        assert_eq!(grad.len(), self.m.len());
        self.t += 1;
        let t = self.t as i32;
        let bc1 = 1.0 - self.beta1.powi(t);
        let bc2_sqrt = (1.0 - self.beta2.powi(t)).sqrt();
        let step = self.lr / bc1;
        let (b1, b2, eps) = (self.beta1, self.beta2, self.eps);
        for ((p, &g), (m, v)) in params.iter_mut().zip(grad).zip(self.m.iter_mut().zip(self.v.iter_mut())) {
            *m = b1 * *m + (1.0 - b1) * g;
            *v = b2 * *v + (1.0 - b2) * g * g;
            *p -= step * *m / (v.sqrt() / bc2_sqrt + eps);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_steps_match_hand_computation() {
        // θ = [1, −2], lr 0.1. Step 1, g = [0.5, −4]: m = [0.05, −0.4], v = [2.5e−4, 1.6e−2],
        // m̂ = [0.5, −4], v̂ = [0.25, 16] → Δ = −0.1·m̂/(√v̂ + 1e−8) = [−0.1, +0.1] (to 1e−8).
        let mut adam = Adam::new(2, 0.1);
        let mut p = vec![1.0f32, -2.0];
        adam.step(&mut p, &[0.5, -4.0]);
        assert!((p[0] - 0.9).abs() < 1e-6 && (p[1] + 1.9).abs() < 1e-6, "{p:?}");
        // Step 2, g = [−1, 0]: m = [0.045 − 0.1, −0.36] = [−0.055, −0.36],
        // v = [0.999·2.5e−4 + 1e−3, 0.999·1.6e−2] = [1.24975e−3, 1.5984e−2];
        // bc1 = 0.19, bc2 = 1.999e−3: Δ0 = −0.1·(−0.055/0.19)/√(1.24975e−3/1.999e−3)
        //    = +0.0289474/0.7906932 = +0.0366101; Δ1 = −0.1·(−0.36/0.19)/√(1.5984e−2/1.999e−3)
        //    = 0.1894737/2.8277...= +0.0670059.
        adam.step(&mut p, &[-1.0, 0.0]);
        let d0 = 0.1 * (0.055 / 0.19) / (1.24975e-3f64 / 1.999e-3).sqrt();
        let d1 = 0.1 * (0.36 / 0.19) / (1.5984e-2f64 / 1.999e-3).sqrt();
        assert!((p[0] as f64 - (0.9 + d0)).abs() < 1e-5, "{} vs {}", p[0], 0.9 + d0);
        assert!((p[1] as f64 - (-1.9 + d1)).abs() < 1e-5, "{} vs {}", p[1], -1.9 + d1);
        assert!((d0 - 0.0366101).abs() < 1e-6 && (d1 - 0.0670059).abs() < 1e-6);
        assert_eq!(adam.t, 2);
    }
}
