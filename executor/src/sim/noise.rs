//! Noise on a reported position as a localiser makes it: white (independent at every
//! report), or a first-order Gauss-Markov process (an error that wanders slowly, as a scan
//! matcher's against its map does) with the same standard deviation.

use paracord_shared::geometry::{vec2, Vec2};

use super::rng::Gaussian;

/// The noise of one robot's reported position.
#[derive(Clone, Copy, Debug, Default)]
pub struct PositionNoise {
    /// The process's state and when it was drawn (ns), for Gauss-Markov noise.
    wander: Option<(Vec2, u64)>,
}

impl PositionNoise {
    /// The noise of a report at `now_ns` on x and y: standard deviation `sigma` (m) on
    /// each, with time constant `tau` (s; 0: white), drawn from `rng` (two numbers per
    /// report when `sigma` is above 0, none otherwise).
    pub fn sample(&mut self, rng: &mut Gaussian, sigma: f64, tau: f64, now_ns: u64) -> Vec2 {
        if sigma <= 0.0 {
            self.wander = None;
            return vec2(0.0, 0.0);
        }
        let fresh = vec2(sigma * rng.sample(), sigma * rng.sample());
        if tau <= 0.0 {
            return fresh;
        }
        let next = match self.wander {
            // Stationary: x' = a x + sqrt(1 - a^2) w, a = exp(-dt / tau).
            Some((x, at)) => {
                let dt = now_ns.saturating_sub(at) as f64 * 1e-9;
                let a = (-dt / tau).exp();
                x * a + fresh * (1.0 - a * a).sqrt()
            }
            None => fresh,
        };
        self.wander = Some((next, now_ns));
        next
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sample standard deviation and lag-one correlation of `n` draws of x at `dt`.
    fn stats(tau: f64, dt_ns: u64, n: usize) -> (f64, f64) {
        let mut rng = Gaussian::new(3);
        let mut noise = PositionNoise::default();
        let xs: Vec<f64> = (0..n)
            .map(|k| noise.sample(&mut rng, 0.02, tau, k as u64 * dt_ns).x)
            .collect();
        let var = xs.iter().map(|x| x * x).sum::<f64>() / n as f64;
        let lag1 = xs.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / (n - 1) as f64;
        (var.sqrt(), lag1 / var)
    }

    #[test]
    fn white_and_wandering_noise_have_the_stated_deviation_and_correlation() {
        let (sd, rho) = stats(0.0, 10_000_000, 40_000);
        assert!((sd - 0.02).abs() < 0.001, "white: sd {sd}");
        assert!(rho.abs() < 0.03, "white: correlation {rho}");
        // tau = 1 s at 10 Hz: correlation exp(-0.1) = 0.905 from one report to the next.
        let (sd, rho) = stats(1.0, 100_000_000, 40_000);
        assert!((sd - 0.02).abs() < 0.002, "Gauss-Markov: sd {sd}");
        assert!((rho - (-0.1f64).exp()).abs() < 0.02, "correlation {rho}");
    }
}
