//! NumPy's legacy global generator (`np.random.seed` + MT19937 + 53-bit doubles) and its
//! `linspace`/`arange` float arithmetic, just enough to redraw the reference's reset schedules bit
//! for bit (docs/simulator.md, "Resets (v3)").

/// Number of 32-bit words in the MT19937 state.
const N: usize = 624;
/// MT19937's middle word offset.
const M: usize = 397;
const MATRIX_A: u32 = 0x9908_b0df;
const UPPER_MASK: u32 = 0x8000_0000;
const LOWER_MASK: u32 = 0x7fff_ffff;

/// The state of `numpy.random.RandomState` after `np.random.seed(seed)` with a Python integer
/// in `0 ..= 2^32 − 1`: MT19937 seeded by Matsumoto and Nishimura's `init_genrand`.
pub(crate) struct LegacyRandomState {
    key: [u32; N],
    pos: usize,
}

impl LegacyRandomState {
    /// `np.random.seed(seed)`. NumPy refuses seeds outside `0 ..= 2^32 − 1` ("Seed must be
    /// between 0 and 2**32 - 1"), so a `u32` covers every seed it accepts.
    pub(crate) fn seed(seed: u32) -> Self {
        let mut key = [0u32; N];
        key[0] = seed;
        for i in 1..N {
            let prev = key[i - 1];
            key[i] = 1_812_433_253u32.wrapping_mul(prev ^ (prev >> 30)).wrapping_add(i as u32);
        }
        // Position N: the first draw regenerates the whole block, as NumPy's seeding leaves it.
        Self { key, pos: N }
    }

    /// Regenerate the 624-word block (the reference MT19937 recurrence).
    fn generate(&mut self) {
        let mag = |y: u32| if y & 1 == 0 { 0 } else { MATRIX_A };
        for i in 0..N {
            let y = (self.key[i] & UPPER_MASK) | (self.key[(i + 1) % N] & LOWER_MASK);
            self.key[i] = self.key[(i + M) % N] ^ (y >> 1) ^ mag(y);
        }
        self.pos = 0;
    }

    /// One tempered 32-bit output (`genrand_int32`).
    pub(crate) fn next_u32(&mut self) -> u32 {
        if self.pos == N {
            self.generate();
        }
        let mut y = self.key[self.pos];
        self.pos += 1;
        y ^= y >> 11;
        y ^= (y << 7) & 0x9d2c_5680;
        y ^= (y << 15) & 0xefc6_0000;
        y ^ (y >> 18)
    }

    /// `random_sample()` / `rand()`: `((a >> 5)·2^26 + (b >> 6)) / 2^53` from two outputs.
    pub(crate) fn random_sample(&mut self) -> f64 {
        let a = (self.next_u32() >> 5) as f64;
        let b = (self.next_u32() >> 6) as f64;
        (a * 67_108_864.0 + b) / 9_007_199_254_740_992.0
    }

    /// `uniform(low, high)`: `low + (high − low)·random_sample()`, the range computed first.
    pub(crate) fn uniform(&mut self, low: f64, high: f64) -> f64 {
        let range = high - low;
        low + range * self.random_sample()
    }
}

/// `np.linspace(start, stop, num)` (endpoint included) with NumPy's arithmetic:
/// `step = (stop − start)/(num − 1)`, `y_i = i·step + start`, the last value set to `stop`;
/// a zero step (start = stop or subnormal) uses `y_i = (i/(num − 1))·(stop − start) + start`,
/// and `num = 1` gives `[start]`.
pub(crate) fn linspace(start: f64, stop: f64, num: usize) -> Vec<f64> {
    let delta = stop - start;
    if num == 0 {
        return Vec::new();
    }
    if num == 1 {
        return vec![0.0 * delta + start];
    }
    let div = (num - 1) as f64;
    let step = delta / div;
    let mut y: Vec<f64> = (0..num)
        .map(|i| {
            let i = i as f64;
            if step == 0.0 {
                (i / div) * delta + start
            } else {
                i * step + start
            }
        })
        .collect();
    y[num - 1] = stop;
    y
}

/// `np.arange(start, stop, step)` for floats with NumPy's arithmetic: length
/// `ceil((stop − start)/step)` (0 if negative), values `start`, `start + step`, then
/// `start + i·((start + step) − start)`.
pub(crate) fn arange(start: f64, stop: f64, step: f64) -> Vec<f64> {
    let len = ((stop - start) / step).ceil();
    let len = if len > 0.0 { len as usize } else { 0 };
    let second = start + step;
    let delta = second - start;
    (0..len)
        .map(|i| match i {
            0 => start,
            1 => second,
            _ => start + i as f64 * delta,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn init_genrand_reference_outputs() {
        // Matsumoto & Nishimura's mt19937ar: the first output for init_genrand(5489) is 3499211612,
        // and NumPy's `np.random.seed(5489); randint(0, 2**32, dtype=uint32)` gives the same.
        let mut mt = LegacyRandomState::seed(5489);
        assert_eq!(mt.next_u32(), 3_499_211_612);
        // The 10000th output of the default-seeded generator (C++ std::mt19937 conformance value).
        let mut mt = LegacyRandomState::seed(5489);
        let v = (0..10_000).map(|_| mt.next_u32()).last();
        assert_eq!(v, Some(4_123_659_995));
    }

    #[test]
    fn random_sample_is_in_unit_interval() {
        let mut mt = LegacyRandomState::seed(0);
        for _ in 0..10_000 {
            let u = mt.random_sample();
            assert!((0.0..1.0).contains(&u));
        }
    }

    #[test]
    fn linspace_and_arange_shapes() {
        assert_eq!(linspace(3.75, 56.25, 15)[14], 56.25);
        assert_eq!(linspace(2.0, 8.0, 4), vec![2.0, 4.0, 6.0, 8.0]);
        assert_eq!(linspace(30.0, 30.0, 1), vec![30.0]);
        assert_eq!(linspace(1.0, 1.0, 3), vec![1.0, 1.0, 1.0]);
        assert!(linspace(0.0, 1.0, 0).is_empty());
        let a = arange(3.75, 60.0, 3.75);
        assert_eq!(a.len(), 15);
        assert_eq!(a[14], 56.25);
        // 60/11 steps: (60 − g)/g rounds above 10, so NumPy returns 11 values (the reference's
        // broadcast error for 10 resets).
        assert_eq!(arange(60.0 / 11.0, 60.0, 60.0 / 11.0).len(), 11);
        assert!(arange(1.0, 0.0, 1.0).is_empty());
    }
}
