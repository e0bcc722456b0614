//! A fixed xorshift for the unit tests' random cases (no dependency in a `no_std` crate).

/// Uniform numbers in [0, 1) from `seed` (non-zero), the same sequence on every machine.
pub(crate) fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut x = seed;
    move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64
    }
}
