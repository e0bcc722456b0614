//! One robot's motion along its path in a revision's time: pieces of constant
//! acceleration, at rest after the last; rest-to-rest drives within the robot's limits.

/// A piece: from time `t` the robot is at `s` moving at `v` with acceleration `a`, until
/// the next piece starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Piece {
    /// Start, s (revision time).
    pub t: f64,
    /// Position, m.
    pub s: f64,
    /// Speed, m/s.
    pub v: f64,
    /// Acceleration, m/s².
    pub a: f64,
}

/// A robot's motion: pieces in time order, the first at time 0 or earlier; the robot is at
/// rest at `end` after the last piece ends (at `end_time`).
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    /// The pieces.
    pub pieces: Vec<Piece>,
    /// When the motion ends (the robot at rest from then on), s.
    pub end_time: f64,
    /// Where it rests at the end, m.
    pub end: f64,
}

/// The limits of a robot's drive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    /// Top speed, m/s.
    pub max_speed: f64,
    /// Acceleration limit, m/s² (infinite: none).
    pub accel: f64,
    /// Deceleration limit, m/s² (infinite: none).
    pub decel: f64,
}

impl Drive {
    /// The time a rest-to-rest drive over `d` metres takes, s.
    pub fn duration(&self, d: f64) -> f64 {
        self.pieces(0.0, 0.0, d).last().map_or(0.0, |p| p.0)
    }

    /// The pieces of a rest-to-rest drive from `s0` over `d` metres starting at `t0`, as
    /// `(end time, piece)` in order: speeding up, cruising, slowing down (a triangle when
    /// the top speed is not reached; jumps where a limit is infinite).
    fn pieces(&self, t0: f64, s0: f64, d: f64) -> Vec<(f64, Piece)> {
        if d <= 0.0 {
            return Vec::new();
        }
        let (vm, a, b) = (self.max_speed, self.accel, self.decel);
        let ramp = |v: f64, x: f64| {
            if x.is_finite() {
                v * v / (2.0 * x)
            } else {
                0.0
            }
        };
        // The peak speed: the top speed, or where the two ramps meet.
        let peak = if ramp(vm, a) + ramp(vm, b) <= d {
            vm
        } else {
            let inv = |x: f64| if x.is_finite() { 1.0 / (2.0 * x) } else { 0.0 };
            (d / (inv(a) + inv(b))).sqrt().min(vm)
        };
        let (da, db) = (ramp(peak, a), ramp(peak, b));
        let cruise = (d - da - db).max(0.0);
        let mut out = Vec::with_capacity(3);
        let (mut t, mut s) = (t0, s0);
        if da > 0.0 {
            let dt = peak / a;
            out.push((t + dt, Piece { t, s, v: 0.0, a }));
            t += dt;
            s += da;
        }
        if cruise > 0.0 {
            let dt = cruise / peak;
            out.push((
                t + dt,
                Piece {
                    t,
                    s,
                    v: peak,
                    a: 0.0,
                },
            ));
            t += dt;
            s += cruise;
        }
        if db > 0.0 {
            let dt = peak / b;
            out.push((
                t + dt,
                Piece {
                    t,
                    s,
                    v: peak,
                    a: -b,
                },
            ));
        }
        out
    }
}

impl Motion {
    /// At rest at `s` from the start.
    pub fn resting(s: f64) -> Motion {
        Motion {
            pieces: vec![Piece {
                t: 0.0,
                s,
                v: 0.0,
                a: 0.0,
            }],
            end_time: 0.0,
            end: s,
        }
    }

    /// At rest at `s` until `t_dep`, then rest-to-rest drives through `legs` (each
    /// `(to, wait after arriving)`), within `drive`'s limits.
    pub fn drives(s: f64, t_dep: f64, legs: &[(f64, f64)], drive: &Drive) -> Motion {
        let mut pieces = vec![Piece {
            t: 0.0f64.min(t_dep),
            s,
            v: 0.0,
            a: 0.0,
        }];
        let (mut t, mut at) = (t_dep, s);
        for &(to, wait) in legs {
            let leg = drive.pieces(t, at, to - at);
            if let Some(&(end, _)) = leg.last() {
                pieces.extend(leg.iter().map(|&(_, p)| p));
                t = end;
            }
            at = to;
            pieces.push(Piece {
                t,
                s: at,
                v: 0.0,
                a: 0.0,
            });
            t += wait;
        }
        Motion {
            pieces,
            end_time: t,
            end: at,
        }
    }

    /// Position, speed and acceleration at time `t` (at rest at the start before the
    /// first piece, at the end after the last).
    pub fn at(&self, t: f64) -> (f64, f64, f64) {
        let k = self.pieces.partition_point(|p| p.t <= t);
        if k == 0 {
            return (self.pieces.first().map_or(self.end, |p| p.s), 0.0, 0.0);
        }
        let p = &self.pieces[k - 1];
        if t >= self.end_time && k == self.pieces.len() {
            return (self.end, 0.0, 0.0);
        }
        let dt = t - p.t;
        (p.s + p.v * dt + 0.5 * p.a * dt * dt, p.v + p.a * dt, p.a)
    }

    /// Position, speed and acceleration at time `t` on the piece that runs from `t` to
    /// `until` (the piece active half way, so that a piece starting a hair after `t`, as
    /// merged knot times may have it, is the one taken).
    pub fn leaving(&self, t: f64, until: f64) -> (f64, f64, f64) {
        let mid = 0.5 * (t + until);
        let k = self.pieces.partition_point(|p| p.t <= mid);
        if k == self.pieces.len() && mid >= self.end_time {
            return (self.end, 0.0, 0.0);
        }
        if k == 0 {
            return self.at(t);
        }
        let p = &self.pieces[k - 1];
        let dt = t - p.t;
        (p.s + p.v * dt + 0.5 * p.a * dt * dt, p.v + p.a * dt, p.a)
    }

    /// The same motion seen from time `from` on, as a motion whose time 0 is `from`.
    pub fn shifted(&self, from: f64) -> Motion {
        let (s, v, a) = self.at(from);
        let mut pieces = vec![Piece { t: 0.0, s, v, a }];
        pieces.extend(self.pieces.iter().filter(|p| p.t > from).map(|p| Piece {
            t: p.t - from,
            ..*p
        }));
        Motion {
            pieces,
            end_time: (self.end_time - from).max(0.0),
            end: self.end,
        }
    }

    /// The times at which a piece starts (the revision's knots need them).
    pub fn breaks(&self) -> impl Iterator<Item = f64> + '_ {
        self.pieces
            .iter()
            .map(|p| p.t)
            .chain(std::iter::once(self.end_time))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DRIVE: Drive = Drive {
        max_speed: 1.0,
        accel: 1.5,
        decel: 1.5,
    };

    #[test]
    fn a_rest_to_rest_drive_arrives_at_rest_within_its_limits() {
        for d in [0.1, 0.5, 0.6667, 1.0, 7.3] {
            let m = Motion::drives(2.0, 1.0, &[(2.0 + d, 0.0)], &DRIVE);
            let (s, v, _) = m.at(m.end_time);
            assert!((s - (2.0 + d)).abs() < 1e-9 && v == 0.0, "{d}: {s} {v}");
            assert_eq!(m.at(0.5), (2.0, 0.0, 0.0));
            let mut last = 2.0;
            for k in 0..=1000 {
                let t = m.end_time * k as f64 / 1000.0;
                let (s, v, a) = m.at(t);
                assert!(s >= last - 1e-12 && v <= 1.0 + 1e-12 && a.abs() <= 1.5 + 1e-12);
                last = s;
            }
            // Continuous speed at every piece boundary.
            for p in m.pieces.windows(2) {
                let dt = p[1].t - p[0].t;
                assert!((p[0].v + p[0].a * dt - p[1].v).abs() < 1e-9, "{d}: {p:?}");
            }
        }
        // 7.3 m: 0.667 s up, 6.633 m at 1 m/s, 0.667 s down.
        assert!((DRIVE.duration(7.3) - (2.0 / 1.5 + 7.3 - 1.0 / 1.5)).abs() < 1e-9);
    }

    #[test]
    fn a_shifted_motion_is_the_same_motion_later() {
        let m = Motion::drives(0.0, 2.0, &[(3.0, 1.0), (5.0, 0.0)], &DRIVE);
        let later = m.shifted(2.7);
        for k in 0..100 {
            let t = 0.13 * k as f64;
            let (a, b) = (m.at(t + 2.7), later.at(t));
            assert!(
                (a.0 - b.0).abs() < 1e-9 && (a.1 - b.1).abs() < 1e-9,
                "{t}: {a:?} {b:?}"
            );
        }
    }
}
