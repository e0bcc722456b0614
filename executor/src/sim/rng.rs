//! The simulator's random numbers: the shared xorshift64* ([`paracord_shared::rng`]) and
//! Box-Muller, deterministic for a seed.

use paracord_shared::rng::XorShift64Star;

/// A seeded source of standard normal numbers.
#[derive(Clone, Debug)]
pub struct Gaussian {
    rng: XorShift64Star,
}

impl Gaussian {
    /// The source of `seed` (every seed gives a different, reproducible sequence).
    pub fn new(seed: u64) -> Gaussian {
        Gaussian {
            rng: XorShift64Star::new(seed),
        }
    }

    /// The next number, of mean 0 and standard deviation 1.
    pub fn sample(&mut self) -> f64 {
        let (a, b) = (self.rng.open_unit(), self.rng.open_unit());
        (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
    }
}
