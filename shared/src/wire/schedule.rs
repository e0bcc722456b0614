//! The decoded schedule in fixed-capacity storage ([`Schedule`], its [`Knot`]s), made
//! empty in place, copied in place, and its queries: the planned position, velocity and
//! acceleration of each robot at a time, and when a robot reaches a place.

use crate::fleet::Fleet;
use crate::footprint::Footprint;
use crate::path::Path;
use crate::safety::SafetyParams;
use crate::MAX_ROBOTS;

use super::{MAX_KNOTS, MAX_NAME};

/// A knot in fixed storage: values beyond the robot count are zero.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Knot {
    /// Time, s.
    pub t: f64,
    /// Positions, m.
    pub s: [f64; MAX_ROBOTS],
    /// Velocities leaving the knot, m/s.
    pub v: [f64; MAX_ROBOTS],
    /// Accelerations until the next knot, m/s².
    pub a: [f64; MAX_ROBOTS],
}

impl Knot {
    /// Robot `i`'s position `tau` after this knot (within its piece), m.
    pub fn position(&self, i: usize, tau: f64) -> f64 {
        self.s[i] + self.v[i] * tau + 0.5 * self.a[i] * tau * tau
    }

    /// Robot `i`'s velocity `tau` after this knot (within its piece), m/s.
    pub fn velocity(&self, i: usize, tau: f64) -> f64 {
        self.v[i] + self.a[i] * tau
    }
}

/// A decoded schedule in fixed-capacity storage (about 25 MB: keep it boxed). It is
/// not `Clone`, since a clone passes over the stack: [`Schedule::copy_from`] and
/// [`Schedule::boxed_copy`] copy in place.
#[derive(Debug)]
pub struct Schedule {
    /// Trajectory period of the plan, s.
    pub dt: f64,
    /// Safety potential parameters.
    pub safety: SafetyParams,
    /// Clearance margin, m.
    pub margin: f64,
    /// Planner step, m.
    pub step: f64,
    /// 0 for a plan from rest at the paths' starts; `k > 0` for a running fleet's `k`-th
    /// revision, which starts where the robots are at its handover.
    pub revision: u32,
    /// Robot names.
    pub names: heapless::Vec<heapless::String<MAX_NAME>, MAX_ROBOTS>,
    /// Top speeds, m/s.
    pub max_speeds: heapless::Vec<f64, MAX_ROBOTS>,
    /// Acceleration limits when speeding up, m/s² (`f64::INFINITY`: none).
    pub max_accels: heapless::Vec<f64, MAX_ROBOTS>,
    /// Acceleration limits when slowing down, m/s² (`f64::INFINITY`: none).
    pub max_decels: heapless::Vec<f64, MAX_ROBOTS>,
    /// Paths.
    pub paths: heapless::Vec<Path, MAX_ROBOTS>,
    /// Footprints.
    pub footprints: heapless::Vec<Footprint, MAX_ROBOTS>,
    /// Knots of the coordination path in time.
    pub knots: heapless::Vec<Knot, MAX_KNOTS>,
}

#[cfg(any(feature = "alloc", test))]
impl Schedule {
    /// An empty schedule made in place on the heap. `Box::new(Schedule::new())` builds its
    /// megabytes on the stack first (twice in a debug build), far more than a thread's
    /// 2 MB, and so would writing an empty `heapless::Vec` of knots into place (its
    /// storage is inline: about 25 MB at [`MAX_KNOTS`] knots of [`MAX_ROBOTS`] robots).
    /// So the memory comes zeroed (untouched pages of a fresh mapping, which costs
    /// nothing) and only the numbers are written: a `heapless::Vec` is its length and
    /// uninitialised storage, so zero bytes are an empty one (checked below and by a test).
    pub fn boxed() -> alloc::boxed::Box<Schedule> {
        let layout = core::alloc::Layout::new::<Schedule>();
        // SAFETY: the layout is a Schedule's (not zero-sized).
        let p = unsafe { alloc::alloc::alloc_zeroed(layout) }.cast::<Schedule>();
        if p.is_null() {
            alloc::alloc::handle_alloc_error(layout);
        }
        let empty = Schedule::new_params();
        // SAFETY: `p` is a fresh, zeroed allocation of a Schedule's layout from the global
        // allocator, so a Box may own it. The five number fields are written here; every
        // other field is a `heapless::Vec` (a length and storage of `MaybeUninit`), for
        // which zero bytes are a valid, empty value.
        let b = unsafe {
            (&raw mut (*p).dt).write(empty.0);
            (&raw mut (*p).safety).write(empty.1);
            (&raw mut (*p).margin).write(empty.2);
            (&raw mut (*p).step).write(empty.3);
            (&raw mut (*p).revision).write(0);
            alloc::boxed::Box::from_raw(p)
        };
        // Cheap next to the allocation, and it guards the layout assumption.
        assert!(
            b.names.is_empty()
                && b.max_speeds.is_empty()
                && b.max_accels.is_empty()
                && b.max_decels.is_empty()
                && b.paths.is_empty()
                && b.footprints.is_empty()
                && b.knots.is_empty()
        );
        b
    }

    /// A copy of `self` on the heap, made in place (see [`Schedule::boxed`]).
    pub fn boxed_copy(&self) -> alloc::boxed::Box<Schedule> {
        let mut b = Schedule::boxed();
        b.copy_from(self);
        b
    }
}

impl Default for Schedule {
    fn default() -> Self {
        Schedule::new()
    }
}

impl Schedule {
    /// The parameters of an empty schedule: dt, safety, margin, step.
    const fn new_params() -> (f64, SafetyParams, f64, f64) {
        let safety = SafetyParams {
            eta: 1.0,
            d_star: 1.0,
            u_max: 1.0,
        };
        (0.0, safety, 0.0, 0.0)
    }

    /// An empty schedule (about 25 MB: with `alloc`, [`Schedule::boxed`] makes one on
    /// the heap without passing it over the stack).
    pub fn new() -> Schedule {
        let (dt, safety, margin, step) = Schedule::new_params();
        Schedule {
            dt,
            safety,
            margin,
            step,
            revision: 0,
            names: heapless::Vec::new(),
            max_speeds: heapless::Vec::new(),
            max_accels: heapless::Vec::new(),
            max_decels: heapless::Vec::new(),
            paths: heapless::Vec::new(),
            footprints: heapless::Vec::new(),
            knots: heapless::Vec::new(),
        }
    }

    /// Makes `self` a copy of `other` without building one on the stack (as `clone` does).
    pub fn copy_from(&mut self, other: &Schedule) {
        self.clear();
        self.dt = other.dt;
        self.safety = other.safety;
        self.margin = other.margin;
        self.step = other.step;
        self.revision = other.revision;
        // Same capacities: nothing is lost.
        let _ = self.names.extend_from_slice(&other.names);
        let _ = self.max_speeds.extend_from_slice(&other.max_speeds);
        let _ = self.max_accels.extend_from_slice(&other.max_accels);
        let _ = self.max_decels.extend_from_slice(&other.max_decels);
        let _ = self.paths.extend_from_slice(&other.paths);
        let _ = self.footprints.extend_from_slice(&other.footprints);
        let _ = self.knots.extend_from_slice(&other.knots);
    }

    pub(super) fn clear(&mut self) {
        self.names.clear();
        self.max_speeds.clear();
        self.max_accels.clear();
        self.max_decels.clear();
        self.paths.clear();
        self.footprints.clear();
        self.knots.clear();
    }

    /// Number of robots (0 when empty).
    pub fn dim(&self) -> usize {
        self.paths.len()
    }

    /// True when no schedule is loaded.
    pub fn is_empty(&self) -> bool {
        self.knots.is_empty()
    }

    /// The plan's duration, s.
    pub fn makespan(&self) -> f64 {
        self.knots.last().map(|k| k.t).unwrap_or(0.0)
    }

    /// The robots' geometry.
    pub fn fleet(&self) -> Fleet<'_> {
        Fleet {
            paths: &self.paths,
            footprints: &self.footprints,
        }
    }

    /// Index of the leg (knot pair `k`, `k + 1`) that contains time `t`.
    fn leg(&self, t: f64) -> usize {
        let n = self.knots.len();
        let k = self.knots.partition_point(|knot| knot.t <= t);
        k.clamp(1, n - 1) - 1
    }

    /// The earliest time at which the plan has robot `i` at `s` or beyond (0 for `s` at or
    /// before the start; the makespan when the plan never gets there).
    pub fn time_reaching(&self, i: usize, s: f64) -> f64 {
        let Some(first) = self.knots.first() else {
            return 0.0;
        };
        if i >= self.dim() || first.s[i] >= s {
            return 0.0;
        }
        for w in self.knots.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            let dt = b.t - a.t;
            // The piece's extremes are at its ends or where its velocity is zero.
            let turn = if a.a[i] != 0.0 {
                (-a.v[i] / a.a[i]).clamp(0.0, dt)
            } else {
                0.0
            };
            let highest = a.position(i, dt).max(a.position(i, turn)).max(b.s[i]);
            if highest >= s {
                // Bisection for the first time at or beyond `s` (the piece may go back).
                let (mut lo, mut hi) = (0.0, if a.position(i, turn) >= s { turn } else { dt });
                if a.position(i, hi) < s {
                    return b.t;
                }
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if a.position(i, mid) >= s {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                return a.t + hi;
            }
        }
        self.makespan()
    }

    /// The knot of the piece holding `t` and the time into it, `None` at and after the end.
    fn piece(&self, t: f64) -> Option<(&Knot, f64)> {
        if self.knots.len() < 2 || t >= self.makespan() {
            return None;
        }
        let a = &self.knots[self.leg(t.max(0.0))];
        Some((a, (t - a.t).max(0.0)))
    }

    /// Robot `i`'s planned position at time `t` (clamped to the plan), m.
    pub fn position_at(&self, i: usize, t: f64) -> f64 {
        match self.piece(t) {
            Some((a, tau)) => a.position(i, tau),
            None => self.knots.last().map(|k| k.s[i]).unwrap_or(0.0),
        }
    }

    /// Robot `i`'s planned velocity at time `t` (leaving a knot at `t`; zero at and after
    /// the end), m/s.
    pub fn velocity_of(&self, i: usize, t: f64) -> f64 {
        self.piece(t)
            .map(|(a, tau)| a.velocity(i, tau))
            .unwrap_or(0.0)
    }

    /// Robot `i`'s planned acceleration at time `t` (zero at and after the end), m/s².
    pub fn acceleration_of(&self, i: usize, t: f64) -> f64 {
        self.piece(t).map(|(a, _)| a.a[i]).unwrap_or(0.0)
    }

    /// The planned state at time `t` (clamped to the plan) into `out[..dim]`.
    pub fn state_at(&self, t: f64, out: &mut [f64]) {
        let m = self.dim().min(out.len());
        match self.piece(t) {
            Some((a, tau)) => {
                for (i, o) in out[..m].iter_mut().enumerate() {
                    *o = a.position(i, tau);
                }
            }
            None => {
                if let Some(last) = self.knots.last() {
                    out[..m].copy_from_slice(&last.s[..m]);
                }
            }
        }
    }

    /// The planned velocities at time `t` (those leaving a knot at `t`; zero at and after
    /// the end) into `out[..dim]`.
    pub fn velocity_at(&self, t: f64, out: &mut [f64]) {
        let m = self.dim().min(out.len());
        match self.piece(t) {
            Some((a, tau)) => {
                for (i, o) in out[..m].iter_mut().enumerate() {
                    *o = a.velocity(i, tau);
                }
            }
            None => out[..m].iter_mut().for_each(|v| *v = 0.0),
        }
    }

    /// The planned accelerations at time `t` (zero at and after the end) into `out[..dim]`.
    pub fn acceleration_at(&self, t: f64, out: &mut [f64]) {
        let m = self.dim().min(out.len());
        match self.piece(t) {
            Some((a, _)) => out[..m].copy_from_slice(&a.a[..m]),
            None => out[..m].iter_mut().for_each(|v| *v = 0.0),
        }
    }

    /// True when robot `i` has an acceleration limit (its speed must be continuous).
    pub fn is_limited(&self, i: usize) -> bool {
        self.max_accels.get(i).is_some_and(|a| a.is_finite())
            || self.max_decels.get(i).is_some_and(|a| a.is_finite())
    }

    /// Sets every knot's velocities to those of a schedule that jumps: the constant
    /// velocity to the next knot (`a = 0`), at rest at the last (for tools and tests that
    /// move knots).
    pub fn jump_velocities(&mut self) {
        let m = self.dim();
        for k in 0..self.knots.len() {
            let next = self.knots.get(k + 1).copied();
            let knot = &mut self.knots[k];
            for i in 0..m {
                knot.v[i] = match next {
                    Some(n) if n.t > knot.t => (n.s[i] - knot.s[i]) / (n.t - knot.t),
                    _ => 0.0,
                };
                knot.a[i] = 0.0;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    extern crate std;

    use super::*;

    #[test]
    fn a_boxed_schedule_is_empty_and_fills_to_capacity_off_the_stack() {
        // On a thread with a small stack, far smaller than a schedule: nothing may pass over it.
        let filled = std::thread::Builder::new()
            .stack_size(256 * 1024)
            .spawn(|| {
                let mut b = Schedule::boxed();
                assert!(b.names.is_empty() && b.paths.is_empty() && b.knots.is_empty());
                assert_eq!((b.dt, b.margin, b.step), (0.0, 0.0, 0.0));
                let knot = Knot {
                    t: 0.0,
                    s: [0.0; MAX_ROBOTS],
                    v: [0.0; MAX_ROBOTS],
                    a: [0.0; MAX_ROBOTS],
                };
                // Every slot of the zeroed storage is writable; one more is handed back.
                for k in 0..MAX_KNOTS {
                    let mut at = knot;
                    at.t = k as f64;
                    assert!(b.knots.push(at).is_ok());
                }
                assert!(b.knots.push(knot).is_err());
                b.knots.len()
            })
            .unwrap()
            .join()
            .unwrap();
        assert_eq!(filled, MAX_KNOTS);
    }
}
