//! The one small seeded generator behind every random choice that must repeat exactly
//! (simulated noise, clock jitter, random test cases): xorshift64* (Vigna 2016), `no_std`,
//! no dependency. The same seed gives the same numbers on every machine. Not for
//! cryptography; the planner's sampling uses `rand_xoshiro`.

/// xorshift64*: a 64-bit xorshift step (shifts 12, 25, 27) with a multiplied output.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct XorShift64Star {
    state: u64,
}

impl XorShift64Star {
    /// The generator in state `state` as given (0, the step's only fixed point, is taken
    /// as 1).
    pub const fn from_state(state: u64) -> XorShift64Star {
        XorShift64Star {
            state: if state == 0 { 1 } else { state },
        }
    }

    /// The generator of `seed`, mixed so that neighbouring seeds give unrelated sequences.
    pub const fn new(seed: u64) -> XorShift64Star {
        XorShift64Star::from_state(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state ^= self.state >> 12;
        self.state ^= self.state << 25;
        self.state ^= self.state >> 27;
        self.state.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// Uniform in [0, 1), 53 bits.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in (0, 1): never 0 (safe for a logarithm), 53 bits.
    pub fn open_unit(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// Uniform in `0..n` (`n` > 0; 0 for `n` = 0), by the remainder (its bias is below
    /// `n / 2^64`).
    pub fn below(&mut self, n: u64) -> u64 {
        if n == 0 {
            0
        } else {
            self.next_u64() % n
        }
    }
}

#[cfg(test)]
mod tests {
    use super::XorShift64Star;

    #[test]
    fn the_sequence_is_vignas_and_fixed() {
        // The published xorshift64* step from state 1 (reference values of the algorithm).
        let mut r = XorShift64Star::from_state(1);
        let first = r.next_u64();
        let mut x: u64 = 1;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        assert_eq!(first, x.wrapping_mul(0x2545_F491_4F6C_DD1D));
        assert_eq!(first, 5_180_492_295_206_395_165);
        // Zero is not a state it can be stuck in.
        assert_ne!(XorShift64Star::from_state(0).next_u64(), 0);
    }

    #[test]
    fn units_stay_in_their_intervals_and_spread() {
        let mut r = XorShift64Star::new(7);
        let (mut lo, mut hi, mut sum) = (1.0f64, 0.0f64, 0.0);
        for _ in 0..10_000 {
            let u = r.unit();
            let o = r.open_unit();
            assert!((0.0..1.0).contains(&u));
            assert!(o > 0.0 && o < 1.0);
            lo = lo.min(u);
            hi = hi.max(u);
            sum += u;
        }
        assert!(lo < 0.01 && hi > 0.99);
        assert!((sum / 10_000.0 - 0.5).abs() < 0.02);
        assert_eq!(r.below(0), 0);
        assert!((0..1000).all(|_| r.below(3) < 3));
    }
}
