//! Stable seed derivation: SplitMix64 chained over named fields. Seeds never depend on thread,
//! order or controller (design.md), so any subset of a plan reproduces the same draws.

/// One SplitMix64 output step applied to `z`.
#[inline]
pub fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// FNV-1a hash of a string, to turn a name into a seed field.
pub fn hash_str(s: &str) -> u64 {
    hash_bytes(s.as_bytes())
}

/// FNV-1a hash of bytes (e.g. a file's, to tell two files apart).
pub fn hash_bytes(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| (h ^ *b as u64).wrapping_mul(0x0000_0100_0000_01B3))
}

/// Chain `fields` into one seed: `s ← splitmix64(s ⊕ field)` for each field in order.
pub fn derive(base: u64, fields: &[u64]) -> u64 {
    fields.iter().fold(splitmix64(base), |s, &f| splitmix64(s ^ f))
}

/// Independent stream seeds of one run (measurement noise, torque noise, perturbations,
/// controller), derived from the run seed.
pub fn stream(run_seed: u64, stream: &str) -> u64 {
    derive(run_seed, &[hash_str(stream)])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_reference_value() {
        // First output of the SplitMix64 generator seeded with 0 (Vigna's reference sequence).
        assert_eq!(splitmix64(0), 0xE220_A839_7B1D_CDAF);
    }

    #[test]
    fn derive_depends_on_every_field_and_order() {
        let a = derive(1, &[2, 3]);
        assert_ne!(a, derive(1, &[3, 2]));
        assert_ne!(a, derive(2, &[2, 3]));
        assert_eq!(a, derive(1, &[2, 3]));
        assert_ne!(stream(a, "meas"), stream(a, "torque"));
    }
}
