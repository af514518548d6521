//! Ring-buffer replay memory of transitions `(o, a, r, o′, d)`, stored as float32 like SB3's
//! `ReplayBuffer`, with uniform sampling of minibatches into preallocated arrays.

use rand::Rng;

/// Transition storage; the oldest entries are overwritten once `capacity` is reached.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayBuffer {
    /// Values per observation.
    pub obs_dim: usize,
    /// Values per action.
    pub act_dim: usize,
    /// Most transitions held.
    pub capacity: usize,
    /// Next slot to write.
    pub pos: usize,
    /// Number of valid entries (≤ capacity).
    pub len: usize,
    /// Observations `o`, `capacity × obs_dim` row-major.
    pub obs: Vec<f32>,
    /// Actions `a` (in `[−1, 1]`), `capacity × act_dim` row-major.
    pub act: Vec<f32>,
    /// Rewards `r`, one per slot.
    pub rew: Vec<f32>,
    /// Next observations `o′`, `capacity × obs_dim` row-major.
    pub next_obs: Vec<f32>,
    /// 1 for a terminal transition (no bootstrapping), 0 otherwise.
    pub done: Vec<f32>,
}

/// A sampled minibatch, row-major.
#[derive(Debug, Clone)]
pub struct Batch {
    /// Transitions in the batch.
    pub size: usize,
    /// Observations, `size × obs_dim`.
    pub obs: Vec<f32>,
    /// Actions, `size × act_dim`.
    pub act: Vec<f32>,
    /// Rewards, `size`.
    pub rew: Vec<f32>,
    /// Next observations, `size × obs_dim`.
    pub next_obs: Vec<f32>,
    /// Terminal flags (1 or 0), `size`.
    pub done: Vec<f32>,
}

impl Batch {
    /// A zeroed batch of `size` transitions with observations of `obs_dim` and actions of `act_dim` values.
    pub fn new(size: usize, obs_dim: usize, act_dim: usize) -> Self {
        Batch {
            size,
            obs: vec![0.0; size * obs_dim],
            act: vec![0.0; size * act_dim],
            rew: vec![0.0; size],
            next_obs: vec![0.0; size * obs_dim],
            done: vec![0.0; size],
        }
    }
}

impl ReplayBuffer {
    /// An empty buffer for `capacity` transitions, allocated in full now; panics for a capacity of 0.
    pub fn new(capacity: usize, obs_dim: usize, act_dim: usize) -> Self {
        assert!(capacity > 0);
        ReplayBuffer {
            obs_dim,
            act_dim,
            capacity,
            pos: 0,
            len: 0,
            obs: vec![0.0; capacity * obs_dim],
            act: vec![0.0; capacity * act_dim],
            rew: vec![0.0; capacity],
            next_obs: vec![0.0; capacity * obs_dim],
            done: vec![0.0; capacity],
        }
    }

    /// Store the transition `(obs, act, rew, next_obs, done)` in the next slot, overwriting the oldest once
    /// full. Panics if a slice's length is not `obs_dim` or `act_dim`.
    pub fn push(&mut self, obs: &[f32], act: &[f32], rew: f32, next_obs: &[f32], done: bool) {
        let (i, od, ad) = (self.pos, self.obs_dim, self.act_dim);
        self.obs[i * od..(i + 1) * od].copy_from_slice(obs);
        self.act[i * ad..(i + 1) * ad].copy_from_slice(act);
        self.rew[i] = rew;
        self.next_obs[i * od..(i + 1) * od].copy_from_slice(next_obs);
        self.done[i] = if done { 1.0 } else { 0.0 };
        self.pos = (self.pos + 1) % self.capacity;
        self.len = (self.len + 1).min(self.capacity);
    }

    /// Fill `batch` with `batch.size` transitions drawn uniformly with replacement.
    pub fn sample<R: Rng>(&self, rng: &mut R, batch: &mut Batch) {
        assert!(self.len > 0, "sampling from an empty replay buffer");
        let (od, ad) = (self.obs_dim, self.act_dim);
        for k in 0..batch.size {
            let i = rng.random_range(0..self.len);
            batch.obs[k * od..(k + 1) * od].copy_from_slice(&self.obs[i * od..(i + 1) * od]);
            batch.act[k * ad..(k + 1) * ad].copy_from_slice(&self.act[i * ad..(i + 1) * ad]);
            batch.rew[k] = self.rew[i];
            batch.next_obs[k * od..(k + 1) * od].copy_from_slice(&self.next_obs[i * od..(i + 1) * od]);
            batch.done[k] = self.done[i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn ring_overwrites_oldest_and_samples_only_valid_entries() {
        let mut buf = ReplayBuffer::new(3, 1, 1);
        for k in 0..5 {
            buf.push(&[k as f32], &[0.0], k as f32, &[k as f32 + 1.0], k == 4);
        }
        assert_eq!((buf.len, buf.pos), (3, 2));
        assert_eq!(buf.rew, vec![3.0, 4.0, 2.0]);
        assert_eq!(buf.done, vec![0.0, 1.0, 0.0]);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let mut batch = Batch::new(64, 1, 1);
        buf.sample(&mut rng, &mut batch);
        assert!(batch.rew.iter().all(|r| (2.0..=4.0).contains(r)));
        assert!(batch.obs.iter().zip(&batch.next_obs).all(|(o, n)| n - o == 1.0));
        // all three entries appear in 64 draws
        for r in [2.0, 3.0, 4.0] {
            assert!(batch.rew.contains(&r));
        }
    }
}
