//! A robot's position estimate from its reports: a Kalman filter in path coordinates,
//! with each report's innovation gated, so that ordinary localisation noise is averaged
//! away, a lone outlier is skipped, a run of outliers that agree with each other is a
//! relocalisation and reports that agree with nothing are a lost robot.
//!
//! The state is the position along the path `s` (extended past the ends along the end
//! tangents) and the lateral offset `d` (positive to the left), with one variance `var`
//! for both: the reported position's noise is isotropic (`sigma` on each of x and y), and
//! so is the process noise, so the covariance stays a multiple of the identity.
//!
//! Between reports the estimate moves on by the reported speed along the path and across
//! it (odometry: the mean of the last two reports' speeds over the interval) and its
//! variance grows by `(slip * v)^2 * dt * max(dt, SLIP_TIME) + (accel * dt^2 / 8)^2`:
//! odometry that is wrong by `slip` of the distance driven (one standard deviation; a
//! bias that lasts, such as a wheel radius that is off, is bounded by a random walk over
//! [`SLIP_TIME`], so that the filter keeps following the reports instead of trusting its
//! odometry ever more), and a speed that changed at up to `accel` within the interval;
//! past the newest report, to the cycle's time, the speed is held and the second term is
//! `(accel * dt^2 / 2)^2`.
//!
//! A report is the position plus the localiser's error, which is a state of the filter
//! too (on each axis): white when the localiser's errors are independent, first-order
//! Gauss-Markov with a time constant when they wander ([`Motion::noise_tau`], a scan
//! matcher's error against its map: `b' = a b + w`, `a = exp(-dt / tau)`, `b`'s variance
//! the report's stated `sigma^2`). So a run of reports with the same error is known for
//! one, and the estimate's variance stays true to its error. A report is accepted when its
//! normalised innovation squared `|y|^2 / S` is within [`GATE_CHI2`] (chi-square with 2
//! degrees of freedom at 99.9 %), `S` the innovation's variance (for white errors the
//! estimate's variance plus `sigma^2`). Nothing here allocates.

/// The gate on a report's normalised innovation squared: the chi-square quantile of 2
/// degrees of freedom at 99.9 % (one report in a thousand of a robot whose noise is as
/// stated is skipped).
pub const GATE_CHI2: f64 = 13.815510557964274;
/// Two outliers agree when their difference, normalised by both reports' noise, is within
/// the chi-square quantile of 2 degrees of freedom at 99 %.
pub const AGREE_CHI2: f64 = 9.210340371976184;
/// Outliers in a row that agree with each other make a relocalisation.
pub const RELOCALISE_RUN: u32 = 8;
/// Outliers in a row without [`RELOCALISE_RUN`] of them agreeing make a lost robot.
pub const LOST_RUN: u32 = 12;
/// A report whose stated noise is above this, m, is a robot whose localiser says itself
/// that it is lost (no localisation that steers a robot is this unsure).
pub const LOST_SIGMA: f64 = 0.1;
/// Reports fused after a start or a relocalisation before [`Innovations::sigma_max`]
/// counts the estimate's spread (until then it still shrinks from one report's).
pub const SETTLE: u32 = 20;
/// The smallest report noise taken, m (a robot that claims none is not trusted to the
/// nanometre).
pub const MIN_SIGMA: f64 = 1e-3;

/// Over intervals shorter than this, s, the odometry's error grows as a random walk
/// (variance in proportion to the interval), over longer ones in proportion to the
/// distance driven.
pub const SLIP_TIME: f64 = 1.0;

/// What the estimator knows of a robot's motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motion {
    /// Odometry error, a fraction of the distance driven (one standard deviation).
    pub slip: f64,
    /// Largest acceleration or deceleration of the robot, m/s^2.
    pub accel: f64,
    /// Time over which the reports' position errors are correlated, s (0: independent).
    pub noise_tau: f64,
}

impl Motion {
    /// The variance the estimate gains over `dt` s at speed `v`, m^2: the odometry's slip
    /// (see [`SLIP_TIME`]) and the speed's change. `held`: the speed is taken as constant over `dt` (a
    /// prediction past the last report), which may be wrong by up to `accel * dt^2 / 2`;
    /// otherwise it is the mean of the speeds at both ends, exact for a constant
    /// acceleration and wrong by at most `accel * dt^2 / 4` (speeding up, then braking),
    /// taken as two standard deviations.
    pub fn process_variance(&self, v: f64, dt: f64, held: bool) -> f64 {
        let slip = self.slip * v;
        let accel = if held { 0.5 } else { 0.125 } * self.accel * dt * dt;
        slip * slip * dt * dt.max(SLIP_TIME) + accel * accel
    }
}

/// One report in path coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Report {
    /// Position along the path, m, extended past the ends along the end tangents.
    pub s: f64,
    /// Lateral offset, m, positive to the left.
    pub d: f64,
    /// Reported speed along the path, m/s.
    pub v: f64,
    /// Lateral speed, m/s (the speed along the path times the tangent of the reported
    /// heading error).
    pub w: f64,
    /// Standard deviation of the reported position on each axis, m.
    pub sigma: f64,
    /// When the position was measured, s (on the estimator's clock).
    pub t: f64,
}

/// What a report did to the estimate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// The first report: the estimate starts there.
    First,
    /// Within the gate: fused.
    Accepted,
    /// Outside the gate: skipped (the estimate moved on by odometry alone).
    Outlier,
    /// The last [`RELOCALISE_RUN`] reports were outliers that agree with each other: the
    /// estimate starts again at the newest.
    Relocalised,
    /// [`LOST_RUN`] outliers in a row that do not agree: the robot's reports cannot be
    /// trusted until [`RELOCALISE_RUN`] of them agree again.
    Lost,
    /// Older than the estimate (out of order): ignored.
    Stale,
}

/// Statistics of the innovations of one robot's reports.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Innovations {
    /// Reports fused.
    pub accepted: u64,
    /// Reports outside the gate (including those of runs that relocalised or were lost).
    pub outliers: u64,
    /// Relocalisations.
    pub relocalisations: u64,
    /// Times the robot was found lost.
    pub lost: u64,
    /// Sum of the accepted reports' normalised innovation squared.
    pub nis_sum: f64,
    /// Sum of the accepted reports' squared innovation, m^2.
    pub square_sum: f64,
    /// The largest standard deviation of the estimate (each axis) before an accepted
    /// report, m, once [`SETTLE`] reports have been fused since it started or relocalised:
    /// the monitor's widest allowance for this robot, divided by `uncertainty_k`.
    pub sigma_max: f64,
}

impl Innovations {
    /// Mean normalised innovation squared of the accepted reports: about 2 when the
    /// reports' noise is as stated, below it when they are better, above when worse.
    pub fn mean_nis(&self) -> f64 {
        if self.accepted == 0 {
            0.0
        } else {
            self.nis_sum / self.accepted as f64
        }
    }

    /// Root mean square of the accepted reports' innovations (both axes together), m.
    pub fn rms(&self) -> f64 {
        if self.accepted == 0 {
            0.0
        } else {
            libm::sqrt(self.square_sum / self.accepted as f64)
        }
    }
}

/// One robot's estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    s: f64,
    d: f64,
    /// The localiser's error on each axis as estimated (non-zero only when it wanders).
    bs: f64,
    bd: f64,
    /// Covariance of the position and the localiser's error, the same on each axis:
    /// position, position with error, error.
    var: f64,
    cov: f64,
    var_b: f64,
    v: f64,
    w: f64,
    t: f64,
    started: bool,
    lost: bool,
    in_row: u32,
    window: u32,
    window_first: (f64, f64),
    /// Reports fused since the estimate started or relocalised.
    settled: u32,
    stats: Innovations,
}

impl Default for Estimate {
    fn default() -> Self {
        Estimate::new()
    }
}

/// A predicted estimate: where the robot is and how well that is known.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Predicted {
    /// Position along the path, m (extended past the ends).
    pub s: f64,
    /// Lateral offset, m.
    pub d: f64,
    /// Standard deviation of the position on each axis, m.
    pub sigma: f64,
}

impl Estimate {
    /// An estimate before any report.
    pub const fn new() -> Estimate {
        Estimate {
            s: 0.0,
            d: 0.0,
            bs: 0.0,
            bd: 0.0,
            var: 0.0,
            cov: 0.0,
            var_b: 0.0,
            v: 0.0,
            w: 0.0,
            t: 0.0,
            started: false,
            lost: false,
            in_row: 0,
            window: 0,
            window_first: (0.0, 0.0),
            settled: 0,
            stats: Innovations {
                accepted: 0,
                outliers: 0,
                relocalisations: 0,
                lost: 0,
                nis_sum: 0.0,
                square_sum: 0.0,
                sigma_max: 0.0,
            },
        }
    }

    /// True once a report has arrived.
    pub fn started(&self) -> bool {
        self.started
    }

    /// True while the robot's reports agree with no motion it can make.
    pub fn is_lost(&self) -> bool {
        self.lost
    }

    /// The innovation statistics so far.
    pub fn innovations(&self) -> &Innovations {
        &self.stats
    }

    /// The estimate moved on to time `t` by the last reported speed (not before the last
    /// report).
    pub fn at(&self, t: f64, motion: &Motion) -> Predicted {
        let dt = (t - self.t).max(0.0);
        Predicted {
            s: self.s + self.v * dt,
            d: self.d + self.w * dt,
            sigma: libm::sqrt(self.var + motion.process_variance(self.v, dt, true)),
        }
    }

    /// When the newest report was measured, s.
    pub fn measured_at(&self) -> f64 {
        self.t
    }

    fn start_at(&mut self, r: &Report, sigma: f64) {
        // The report is the position plus the localiser's error: the estimate's error is
        // minus that error.
        self.s = r.s;
        self.d = r.d;
        self.bs = 0.0;
        self.bd = 0.0;
        self.var = sigma * sigma;
        self.cov = -sigma * sigma;
        self.var_b = sigma * sigma;
        self.v = r.v;
        self.w = r.w;
        self.t = r.t;
        self.started = true;
        self.lost = false;
        self.settled = 0;
        self.in_row = 0;
        self.window = 0;
    }

    /// Takes report `r` of a robot moving as `motion` allows.
    pub fn update(&mut self, r: &Report, motion: &Motion) -> Verdict {
        let sigma = if r.sigma.is_finite() {
            r.sigma.max(MIN_SIGMA)
        } else {
            MIN_SIGMA
        };
        // A localiser that states more noise than LOST_SIGMA says itself that it does not
        // know where the robot is.
        let unsure = sigma > LOST_SIGMA;
        if !self.started {
            self.start_at(r, sigma);
            if unsure {
                self.lost = true;
                self.stats.lost += 1;
                return Verdict::Lost;
            }
            return Verdict::First;
        }
        if r.t < self.t {
            return Verdict::Stale;
        }
        let dt = r.t - self.t;
        // Odometry: the mean of the two reported speeds over the interval.
        let v_mean = 0.5 * (self.v + r.v);
        let s_p = self.s + v_mean * dt;
        let d_p = self.d + 0.5 * (self.w + r.w) * dt;
        let var_p = self.var + motion.process_variance(self.v.abs().max(r.v.abs()), dt, false);
        let noise = sigma * sigma;
        // The localiser's error: independent of the last one (a = 0), or wandering back to
        // zero over noise_tau, its variance the report's stated noise.
        let a = if motion.noise_tau > 0.0 {
            libm::exp(-dt / motion.noise_tau)
        } else {
            0.0
        };
        let (bs_p, bd_p) = (a * self.bs, a * self.bd);
        let cov_p = a * self.cov;
        let var_b_p = a * a * self.var_b + (1.0 - a * a) * noise;
        let (ys, yd) = (r.s - s_p - bs_p, r.d - d_p - bd_p);
        let square = ys * ys + yd * yd;
        let innovation = (var_p + 2.0 * cov_p + var_b_p).max(1e-18);
        let nis = square / innovation;
        // The estimate moves on by odometry whatever the report says.
        self.s = s_p;
        self.d = d_p;
        self.bs = bs_p;
        self.bd = bd_p;
        self.var = var_p;
        self.cov = cov_p;
        self.var_b = var_b_p;
        self.v = r.v;
        self.w = r.w;
        self.t = r.t;
        if !self.lost && !unsure && nis <= GATE_CHI2 {
            let (hx, hb) = (var_p + cov_p, cov_p + var_b_p);
            let (kx, kb) = (hx / innovation, hb / innovation);
            self.s += kx * ys;
            self.d += kx * yd;
            self.bs += kb * ys;
            self.bd += kb * yd;
            self.var = (var_p - kx * hx).max(0.0);
            self.cov = cov_p - kx * hb;
            self.var_b = (var_b_p - kb * hb).max(0.0);
            self.in_row = 0;
            self.window = 0;
            self.stats.accepted += 1;
            self.stats.nis_sum += nis;
            self.stats.square_sum += square;
            // The spread of the estimate before the report, once it has settled: what the
            // monitor allows for between reports.
            self.settled = self.settled.saturating_add(1);
            if self.settled > SETTLE {
                self.stats.sigma_max = self.stats.sigma_max.max(libm::sqrt(var_p));
            }
            return Verdict::Accepted;
        }
        self.stats.outliers += 1;
        self.in_row = self.in_row.saturating_add(1);
        if unsure {
            // Never part of a relocalisation.
            self.window = 0;
            if !self.lost {
                self.lost = true;
                self.stats.lost += 1;
                return Verdict::Lost;
            }
            return Verdict::Outlier;
        }
        // A window of outliers that agree with its first one; a report that does not
        // agree starts a new window.
        let (fs, fd) = self.window_first;
        let apart = (ys - fs) * (ys - fs) + (yd - fd) * (yd - fd);
        if self.window == 0 || apart / (2.0 * noise + var_p) > AGREE_CHI2 {
            self.window_first = (ys, yd);
            self.window = 1;
        } else {
            self.window += 1;
        }
        if self.window >= RELOCALISE_RUN {
            self.start_at(r, sigma);
            self.stats.relocalisations += 1;
            return Verdict::Relocalised;
        }
        if !self.lost && self.in_row >= LOST_RUN {
            self.lost = true;
            self.stats.lost += 1;
            return Verdict::Lost;
        }
        Verdict::Outlier
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_rng::uniform;

    /// Standard normal numbers from `seed` (Box-Muller on the tests' uniform numbers).
    struct Gauss(alloc::boxed::Box<dyn FnMut() -> f64>);

    impl Gauss {
        fn new(seed: u64) -> Gauss {
            Gauss(alloc::boxed::Box::new(uniform(seed * 7919 + 1)))
        }
        fn gaussian(&mut self) -> f64 {
            let u = (self.0)().max(1e-300);
            let w = (self.0)();
            libm::sqrt(-2.0 * libm::log(u)) * libm::cos(2.0 * core::f64::consts::PI * w)
        }
    }

    const MOTION: Motion = Motion {
        slip: 0.02,
        accel: 1.0,
        noise_tau: 0.0,
    };

    fn report(s: f64, d: f64, v: f64, sigma: f64, t: f64) -> Report {
        Report {
            s,
            d,
            v,
            w: 0.0,
            sigma,
            t,
        }
    }

    /// A robot at 1 m/s reported at 100 Hz with white noise `noise`, stated as `stated`.
    fn drive(noise: f64, stated: f64, seed: u64, n: usize) -> (Estimate, f64, [u32; 6]) {
        let mut rng = Gauss::new(seed);
        let mut e = Estimate::new();
        let mut verdicts = [0u32; 6];
        let mut worst = 0.0f64;
        for k in 0..n {
            let t = k as f64 * 0.01;
            let truth = t;
            let r = report(
                truth + noise * rng.gaussian(),
                noise * rng.gaussian(),
                1.0,
                stated,
                t,
            );
            let v = e.update(&r, &MOTION);
            verdicts[v as usize] += 1;
            if k > 100 {
                worst = worst.max((e.at(t, &MOTION).s - truth).abs());
            }
        }
        (e, worst, verdicts)
    }

    #[test]
    fn white_noise_as_stated_is_averaged_and_its_innovations_are_consistent() {
        for (seed, noise) in [(1, 0.005), (2, 0.02), (3, 0.05)] {
            let (e, worst, verdicts) = drive(noise, noise, seed, 3000);
            let p = e.at(30.0, &MOTION);
            // The estimate is better than one report, and its error is within what it
            // states (the worst of 2900 errors: within 4.5 standard deviations).
            assert!(p.sigma < 0.7 * noise, "sigma {} for noise {noise}", p.sigma);
            assert!(
                worst < 4.5 * p.sigma,
                "noise {noise}: worst error {worst}, sigma {}",
                p.sigma
            );
            // NIS of a consistent filter: about 2 (2 degrees of freedom); a little below,
            // as the odometry here is exact and the filter allows it 2 % slip.
            let nis = e.innovations().mean_nis();
            assert!((1.3..2.4).contains(&nis), "mean NIS {nis}");
            // Nothing but a few skipped outliers; never relocalised, never lost.
            assert_eq!(verdicts[Verdict::Relocalised as usize], 0);
            assert_eq!(verdicts[Verdict::Lost as usize], 0);
            assert!(e.innovations().outliers < 15, "{:?}", e.innovations());
            assert!(!e.is_lost());
        }
    }

    /// For a robot at 1 m/s reported at 10 Hz with 2 cm of Gauss-Markov noise (tau 2 s),
    /// with the estimator told the correlation time `tau`: the largest error of the
    /// estimate in its own standard deviations, its largest standard deviation once
    /// settled, and the estimate.
    fn wandering(tau: f64) -> (f64, f64, Estimate) {
        let mut rng = Gauss::new(9);
        let motion = Motion {
            noise_tau: tau,
            ..MOTION
        };
        let mut e = Estimate::new();
        let (mut x, mut y) = (0.0, 0.0);
        let a = (-0.1f64 / 2.0).exp();
        let (mut worst, mut widest) = (0.0f64, 0.0f64);
        for k in 0..3000 {
            let t = k as f64 * 0.1;
            x = a * x + (1.0 - a * a).sqrt() * 0.02 * rng.gaussian();
            y = a * y + (1.0 - a * a).sqrt() * 0.02 * rng.gaussian();
            e.update(&report(t + x, y, 1.0, 0.02, t), &motion);
            if k > 100 {
                let p = e.at(t, &motion);
                worst = worst.max(((p.s - t).powi(2) + p.d.powi(2)).sqrt() / p.sigma);
                widest = widest.max(p.sigma);
            }
        }
        (worst, widest, e)
    }

    #[test]
    fn correlated_noise_is_stated_truly_once_its_time_constant_is_known() {
        // Taken for white, 300 reports of the same wandering error look like 300
        // independent ones: the estimate claims far less than its error.
        let (blind, _, _) = wandering(0.0);
        assert!(blind > 5.0, "error up to {blind} sigma");
        // Told, the filter knows the error wanders: its error stays within its sigma
        // (both axes together, 3000 reports: within 4 sigma); its innovations are no
        // larger than it expects (NIS about 1, not 2: the odometry here is exact, and the
        // 2 % slip the filter allows is most of what it expects); and it claims little
        // more than the localiser's 2 cm.
        let (told, widest, e) = wandering(2.0);
        assert!(told < 4.0, "error up to {told} sigma");
        let nis = e.innovations().mean_nis();
        assert!((0.7..2.5).contains(&nis), "mean NIS {nis}");
        assert!((0.015..0.024).contains(&widest), "sigma up to {widest}");
        assert_eq!(e.innovations().relocalisations + e.innovations().lost, 0);
    }

    #[test]
    fn odometry_that_is_biased_by_its_slip_stays_within_the_stated_sigma() {
        // The robot drives at 1 m/s but reports 1.02 m/s (a wheel radius 2 % off, as
        // much as the allowed slip), with 2 cm white noise on its position.
        let mut rng = Gauss::new(7);
        let mut e = Estimate::new();
        let mut worst = 0.0f64;
        for k in 0..3000 {
            let t = k as f64 * 0.01;
            let r = report(t + 0.02 * rng.gaussian(), 0.0, 1.02, 0.02, t);
            e.update(&r, &MOTION);
            if k > 100 {
                let p = e.at(t, &MOTION);
                worst = worst.max((p.s - t).abs() / p.sigma);
            }
        }
        assert!(worst < 4.5, "error up to {worst} sigma");
        assert_eq!(e.innovations().relocalisations, 0);
        assert!(e.innovations().outliers < 15, "{:?}", e.innovations());
    }

    #[test]
    fn noise_below_the_stated_sigma_shows_in_the_innovations() {
        let (e, _, _) = drive(0.005, 0.05, 4, 2000);
        assert!(e.innovations().mean_nis() < 0.2);
        assert!((e.innovations().rms() - 0.005 * 2f64.sqrt()).abs() < 0.003);
    }

    #[test]
    fn a_lone_outlier_is_skipped() {
        let mut e = Estimate::new();
        for k in 0..100 {
            let t = k as f64 * 0.01;
            assert_ne!(
                e.update(&report(t, 0.0, 1.0, 0.02, t), &MOTION),
                Verdict::Outlier
            );
        }
        let before = e.at(1.0, &MOTION);
        assert_eq!(
            e.update(&report(1.5, 0.0, 1.0, 0.02, 1.0), &MOTION),
            Verdict::Outlier
        );
        let after = e.at(1.0, &MOTION);
        assert!((after.s - 1.0).abs() < 1e-3 && (before.s - after.s).abs() < 1e-9);
        // The next good report is fused again.
        assert_eq!(
            e.update(&report(1.01, 0.0, 1.0, 0.02, 1.01), &MOTION),
            Verdict::Accepted
        );
    }

    #[test]
    fn a_jump_that_stays_is_a_relocalisation_after_the_run_and_then_followed() {
        let mut rng = Gauss::new(5);
        let mut e = Estimate::new();
        let mut relocalised_at = None;
        for k in 0..400 {
            let t = k as f64 * 0.01;
            let jump = if k >= 200 { 0.3 } else { 0.0 };
            let r = report(
                t + jump + 0.02 * rng.gaussian(),
                0.02 * rng.gaussian(),
                1.0,
                0.02,
                t,
            );
            match e.update(&r, &MOTION) {
                Verdict::Relocalised => {
                    assert!(relocalised_at.is_none());
                    relocalised_at = Some(k);
                }
                Verdict::Lost => panic!("a consistent jump is no lost robot"),
                _ => {}
            }
        }
        assert_eq!(relocalised_at, Some(200 + RELOCALISE_RUN as usize - 1));
        assert!((e.at(3.99, &MOTION).s - 4.29).abs() < 0.02);
        assert_eq!(e.innovations().relocalisations, 1);
    }

    #[test]
    fn reports_that_agree_with_nothing_are_a_lost_robot() {
        let mut rng = Gauss::new(6);
        let mut e = Estimate::new();
        let mut lost_at = None;
        for k in 0..300 {
            let t = k as f64 * 0.01;
            let noise = if k >= 100 { 0.3 } else { 0.02 };
            let r = report(
                t + noise * rng.gaussian(),
                noise * rng.gaussian(),
                1.0,
                0.02,
                t,
            );
            let v = e.update(&r, &MOTION);
            assert_ne!(v, Verdict::Relocalised, "report {k}");
            if v == Verdict::Lost && lost_at.is_none() {
                lost_at = Some(k);
            }
        }
        let at = lost_at.expect("found lost");
        assert!((100..200).contains(&at), "lost at {at}");
        assert!(e.is_lost());
        // Good reports again: lost until a run of them agree.
        for k in 300..320 {
            let t = k as f64 * 0.01;
            e.update(&report(t, 0.0, 1.0, 0.02, t), &MOTION);
        }
        assert!(!e.is_lost());
    }

    #[test]
    fn a_localiser_that_states_more_than_lost_sigma_is_lost_at_once_until_sure_again() {
        let mut e = Estimate::new();
        for k in 0..50 {
            let t = k as f64 * 0.01;
            assert!(e.update(&report(t, 0.0, 1.0, 0.02, t), &MOTION) != Verdict::Lost);
        }
        let t = 0.5;
        assert_eq!(
            e.update(&report(t, 0.0, 1.0, 0.2, t), &MOTION),
            Verdict::Lost
        );
        // Reports that agree but are that unsure never relocalise it.
        for k in 51..100 {
            let t = k as f64 * 0.01;
            let v = e.update(&report(t, 0.0, 1.0, 0.2, t), &MOTION);
            assert_eq!(v, Verdict::Outlier, "report {k}");
        }
        assert!(e.is_lost());
        for k in 100..120 {
            let t = k as f64 * 0.01;
            e.update(&report(t, 0.0, 1.0, 0.02, t), &MOTION);
        }
        assert!(!e.is_lost());
        assert_eq!(e.innovations().lost, 1);
        // Unsure from its first report on.
        let mut e = Estimate::new();
        assert_eq!(
            e.update(&report(0.0, 0.0, 0.0, 0.3, 0.0), &MOTION),
            Verdict::Lost
        );
    }

    #[test]
    fn a_standing_robot_converges_and_old_reports_are_ignored() {
        let mut e = Estimate::new();
        for k in 0..50 {
            let t = k as f64 * 0.1;
            e.update(&report(2.0, 0.1, 0.0, 0.03, t), &MOTION);
        }
        let p = e.at(4.9, &MOTION);
        assert!((p.s - 2.0).abs() < 1e-12 && (p.d - 0.1).abs() < 1e-12);
        // Reports at 10 Hz; a robot that reports standing may still have moved a little
        // within an interval, so the estimate never becomes exact.
        assert!(p.sigma < 0.3 * 0.03, "sigma {}", p.sigma);
        assert_eq!(
            e.update(&report(9.0, 0.0, 0.0, 0.03, 1.0), &MOTION),
            Verdict::Stale
        );
        // The prediction grows with time at speed, never shrinks.
        let mut m = e;
        m.update(&report(2.0, 0.1, 1.0, 0.03, 5.0), &MOTION);
        assert!(m.at(5.5, &MOTION).sigma > m.at(5.0, &MOTION).sigma);
        // Half a second on at 1 m/s from about 2.0 m (the mean speed over the last interval
        // says 5 cm more, the report says none).
        assert!((2.49..2.56).contains(&m.at(5.5, &MOTION).s));
    }
}
