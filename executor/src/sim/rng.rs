//! The simulator's random numbers: xorshift64* and Box-Muller, deterministic for a seed.

/// A seeded source of standard normal numbers.
#[derive(Clone, Debug)]
pub struct Gaussian {
    state: u64,
}

impl Gaussian {
    /// The source of `seed` (every seed gives a different, reproducible sequence).
    pub fn new(seed: u64) -> Gaussian {
        Gaussian {
            state: seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1,
        }
    }

    fn uniform(&mut self) -> f64 {
        self.state ^= self.state >> 12;
        self.state ^= self.state << 25;
        self.state ^= self.state >> 27;
        ((self.state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// The next number, of mean 0 and standard deviation 1.
    pub fn sample(&mut self) -> f64 {
        let (a, b) = (self.uniform(), self.uniform());
        (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
    }
}
