//! The unit tests' random cases, from the crate's one generator ([`crate::rng`]).

use crate::rng::XorShift64Star;

/// Uniform numbers in [0, 1) from `seed`, the same sequence on every machine.
pub(crate) fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut r = XorShift64Star::from_state(seed);
    move || r.unit()
}
