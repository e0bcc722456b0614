//! The schedule checker (`paracord_shared::check`) on random changes of real plans: byte
//! flips (with the checksum made right again) and field perturbations never panic the
//! decoder or the checker, every refusal has a message, and what passes passes the same
//! given directly and through the bytes.

mod common;

use common::{decoded, good, through_wire};
use paracord_shared::check::check;
use paracord_shared::footprint::Footprint;
use paracord_shared::path::{PathBuilder, Segment};
use paracord_shared::rng::XorShift64Star;
use paracord_shared::wire::{checksum, Schedule, CHECKSUM_LEN};

/// A seeded stream of numbers (the shared xorshift64*).
struct Rng(XorShift64Star);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0.next_u64()
    }

    fn below(&mut self, n: usize) -> usize {
        self.0.below(n as u64) as usize
    }

    /// A value to put in a number field: special values, extremes and near misses.
    fn number(&mut self, old: f64) -> f64 {
        let specials = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            0.0,
            -0.0,
            f64::MAX,
            f64::MIN,
            f64::MIN_POSITIVE,
            5e-324,
            1e308,
            -1e-308,
            1e6,
            -1.0,
        ];
        match self.below(4) {
            0 => specials[self.below(specials.len())],
            1 => old * (1.0 + (self.below(2001) as f64 - 1000.0) * 1e-3),
            2 => old + (self.below(2001) as f64 - 1000.0) * 1e-2,
            _ => f64::from_bits(self.next()),
        }
    }
}

/// Every number field of a schedule, perturbed one at a time; returns what was changed.
fn perturb(s: &mut Schedule, rng: &mut Rng) -> &'static str {
    let m = s.dim();
    let n = s.knots.len();
    match rng.below(9) {
        0 => {
            s.dt = rng.number(s.dt);
            "dt"
        }
        1 => {
            let p = &mut s.safety;
            match rng.below(3) {
                0 => p.eta = rng.number(p.eta),
                1 => p.d_star = rng.number(p.d_star),
                _ => p.u_max = rng.number(p.u_max),
            }
            "safety"
        }
        2 => {
            s.margin = rng.number(s.margin);
            "margin"
        }
        3 => {
            s.step = rng.number(s.step);
            "step"
        }
        4 => {
            let i = rng.below(m);
            s.max_speeds[i] = rng.number(s.max_speeds[i]);
            "max_speed"
        }
        5 => {
            let k = rng.below(n);
            s.knots[k].t = rng.number(s.knots[k].t);
            "knot time"
        }
        6 => {
            let (k, i) = (rng.below(n), rng.below(m));
            s.knots[k].s[i] = rng.number(s.knots[k].s[i]);
            "knot position"
        }
        7 => {
            // A segment of a path (when the changed path can be built at all).
            let i = rng.below(m);
            let nseg = s.paths[i].segments().len();
            let j = rng.below(nseg);
            let (x, y) = (rng.number(1.0), rng.number(1.0));
            let start = s.paths[i].pose(0.0).position;
            let pose = s.paths[i].pose(0.0);
            let mut b = PathBuilder::new(start, pose.heading);
            let mut ok = true;
            for (k, seg) in s.paths[i].segments().iter().enumerate() {
                let r = match (*seg, k == j) {
                    (Segment::Line { length, .. }, false) => b.clone().line(length),
                    (Segment::Arc { radius, turn, .. }, false) => b.clone().arc(radius, turn),
                    (Segment::Line { length, .. }, true) => b.clone().line(length * x),
                    (Segment::Arc { radius, turn, .. }, true) => {
                        b.clone().arc(radius * x, turn * y)
                    }
                    (Segment::Pivot { radius, turn, .. }, false) => b.clone().pivot(radius, turn),
                    (Segment::Pivot { radius, turn, .. }, true) => {
                        b.clone().pivot(radius * x, turn * y)
                    }
                };
                match r {
                    Ok(next) => b = next,
                    Err(_) => ok = false,
                }
            }
            if let (true, Ok(p)) = (ok, b.build()) {
                s.paths[i] = p;
            }
            "path"
        }
        _ => {
            // A footprint vertex (when the changed polygon is still convex).
            let i = rng.below(m);
            let mut v: Vec<_> = s.footprints[i].vertices().to_vec();
            let j = rng.below(v.len());
            v[j].x = rng.number(v[j].x);
            v[j].y = rng.number(v[j].y);
            if let Ok(f) = Footprint::polygon(&v) {
                s.footprints[i] = f;
            }
            "footprint"
        }
    }
}

#[test]
fn random_byte_flips_and_field_perturbations_never_panic() {
    let mut rng = Rng(XorShift64Star::from_state(0x5eed_0013));
    let mut accepted = 0;
    let mut checked = 0;
    // Per scenario, this many of each kind (a check of warehouse-eight takes about 13 ms
    // here; the fuzz target `wire_schedule` goes on with coverage-guided bytes).
    const ROUNDS: usize = 1000;
    for name in ["paper-experiment", "warehouse-eight"] {
        let good = good(name);
        let mut s = Schedule::boxed();
        // Byte flips with the checksum made right again, so that they reach the decoder's
        // structure and the checker.
        for _ in 0..ROUNDS {
            let mut bytes = good.to_vec();
            let body = bytes.len() - CHECKSUM_LEN;
            for _ in 0..1 + rng.below(4) {
                let at = rng.below(body);
                bytes[at] ^= 1 << rng.below(8);
            }
            let crc = checksum(&bytes[..body]).to_le_bytes();
            bytes[body..].copy_from_slice(&crc);
            if s.decode_from(&bytes).is_ok() {
                checked += 1;
                match check(&s) {
                    Ok(_) => accepted += 1,
                    Err(e) => assert!(!e.to_string().is_empty()),
                }
            }
        }
        // One field at a time, and several at once: checked directly and through bytes.
        for round in 0..ROUNDS {
            let mut t = decoded(good);
            let mut what = Vec::new();
            for _ in 0..1 + round % 3 {
                what.push(perturb(&mut t, &mut rng));
            }
            let direct = check(&t);
            let wired = through_wire(&t);
            checked += 1;
            if let (Ok(a), Ok(b)) = (&direct, &wired) {
                accepted += 1;
                assert_eq!(a, b, "{what:?}");
            }
            if let Err(e) = &direct {
                assert!(!e.to_string().is_empty());
            }
        }
    }
    eprintln!("{checked} changed schedules reached the checker, {accepted} passed it");
}
