//! Schedules built by hand for the executor's tests, and small helpers they share.

#![allow(dead_code)]

use paracord_shared::msg::{DriverStatus, Feedback};
use paracord_shared::wire::{
    encode, Schedule, WireHeader, WireKnot, WireRobot, WireSegment, MAGIC, MAX_ENCODED, VERSION,
};

/// `m` robots on parallel-ish crossing lines through the origin region: robot i starts at
/// angle i * pi / m on a circle of radius 5 and drives 10 m straight through the centre.
/// The plan sends them one after another (robot i starts when robot i-1 has finished), so
/// it is collision-free by construction.
pub fn crossing_one_by_one(m: usize, speed: f64) -> Box<Schedule> {
    crossing_with(m, speed, 0.02, 1e6, 1.0)
}

/// [`crossing_one_by_one`] with the clearance margin, `U_max` and `d_star` given (eta is
/// 0.01).
pub fn crossing_with(m: usize, speed: f64, margin: f64, u_max: f64, d_star: f64) -> Box<Schedule> {
    let starts: Vec<([f64; 2], f64)> = (0..m)
        .map(|i| {
            let a = i as f64 * std::f64::consts::PI / m as f64;
            ([-5.0 * a.cos(), -5.0 * a.sin()], a)
        })
        .collect();
    let mut knots = Vec::new();
    let mut s = vec![0.0; m];
    let leg = 10.0 / speed;
    knots.push((0.0, s.clone()));
    for i in 0..m {
        s[i] = 10.0;
        knots.push(((i + 1) as f64 * leg, s.clone()));
    }
    lines(
        &starts,
        speed,
        &knots,
        Limits {
            margin,
            u_max,
            d_star,
        },
    )
}

/// `m` robots in `lanes` lanes at `heading` (rad): in each lane robots `gap` apart nose to
/// tail, the lanes `gap` apart side by side, all driving their 10 m at once at `speed`.
/// The planned clearance is `gap` everywhere: the densest fleet the monitor watches (every
/// robot has up to four neighbours `gap` away). Margin 0.02 m.
pub fn convoys(m: usize, lanes: usize, gap: f64, speed: f64, heading: f64) -> Box<Schedule> {
    let lanes = lanes.max(1);
    let (c, s) = (heading.cos(), heading.sin());
    let starts: Vec<([f64; 2], f64)> = (0..m)
        .map(|i| {
            let (lane, place) = ((i % lanes) as f64, (i / lanes) as f64);
            // Along the lane back from the front, across it to the left.
            let (along, across) = (-place * (0.4 + gap), lane * (0.3 + gap));
            ([along * c - across * s, along * s + across * c], heading)
        })
        .collect();
    let knots = [(0.0, vec![0.0; m]), (10.0 / speed, vec![10.0; m])];
    lines(
        &starts,
        speed,
        &knots,
        Limits {
            margin: 0.02,
            u_max: 1e6,
            d_star: 1.0,
        },
    )
}

/// The safety parameters of a hand-built schedule.
pub struct Limits {
    /// Clearance margin, m.
    pub margin: f64,
    /// `U_max`.
    pub u_max: f64,
    /// `d_star`, m.
    pub d_star: f64,
}

/// Robots (0.4 m x 0.3 m, top speed `speed`) driving 10 m straight from each of `starts`
/// (position, heading), named R0, R1, ..., following `knots` (t, s per robot).
pub fn lines(
    starts: &[([f64; 2], f64)],
    speed: f64,
    knots: &[(f64, Vec<f64>)],
    limits: Limits,
) -> Box<Schedule> {
    let robots: Vec<WireRobot> = starts
        .iter()
        .enumerate()
        .map(|(i, &(start, heading))| {
            let mut footprint = heapless::Vec::new();
            for (x, y) in [(-0.2, -0.15), (0.2, -0.15), (0.2, 0.15), (-0.2, 0.15)] {
                footprint.push([x, y]).unwrap();
            }
            let mut segments = heapless::Vec::new();
            segments.push(WireSegment::Line(10.0)).unwrap();
            WireRobot {
                name: heapless::String::try_from(format!("R{i}").as_str()).unwrap(),
                max_speed: speed,
                max_accel: f64::INFINITY,
                max_decel: f64::INFINITY,
                start,
                heading,
                segments,
                footprint,
            }
        })
        .collect();
    let mut knots: Vec<WireKnot> = knots
        .iter()
        .map(|(t, s)| WireKnot {
            t: *t,
            s: heapless::Vec::from_slice(s).unwrap(),
            v: heapless::Vec::new(),
            a: heapless::Vec::new(),
        })
        .collect();
    paracord_shared::wire::jump_velocities(&mut knots);
    let header = WireHeader {
        magic: MAGIC,
        version: VERSION,
        robots: robots.len() as u16,
        knots: knots.len() as u32,
        dt: 0.1,
        eta: 0.01,
        d_star: limits.d_star,
        u_max: limits.u_max,
        margin: limits.margin,
        step: 0.05,
        revision: 0,
    };
    let mut buf = vec![0u8; MAX_ENCODED];
    let n = encode(&mut buf, &header, &robots, &knots).unwrap();
    let mut sch = Schedule::boxed();
    sch.decode_from(&buf[..n]).unwrap();
    sch
}

/// Polls `f` until it gives something, up to a second (messages take microseconds).
pub fn eventually<T>(mut f: impl FnMut() -> Option<T>) -> Option<T> {
    let t0 = std::time::Instant::now();
    while t0.elapsed() < std::time::Duration::from_secs(1) {
        if let Some(x) = f() {
            return Some(x);
        }
        std::thread::sleep(std::time::Duration::from_micros(200));
    }
    None
}

/// A report of robot `robot` of `sch` at the start of its path (with its pose there),
/// numbered `seq` (also its time, ns).
pub fn report_on(sch: &Schedule, robot: u32, seq: u64, status: DriverStatus) -> Feedback {
    let mut fb = report(robot, seq, status);
    fb.set_path_position(&sch.paths[robot as usize], 0.0);
    fb
}

/// A report of robot `robot` at the start of its path, numbered `seq` (also its time, ns),
/// its pose unknown (at the origin).
pub fn report(robot: u32, seq: u64, status: DriverStatus) -> Feedback {
    Feedback {
        seq,
        time_ns: seq,
        ..Feedback::at_start(robot, status)
    }
}

/// A fleet name unique to the test file, the tag and the process; its files are removed
/// when it goes (declared before the ports, it goes after them).
pub struct FleetName(String);

impl FleetName {
    /// `FILE-TAG-PID`.
    pub fn new(file: &str, tag: &str) -> FleetName {
        FleetName(format!("{file}-{tag}-{}", std::process::id()))
    }
}

impl std::ops::Deref for FleetName {
    type Target = str;
    fn deref(&self) -> &str {
        &self.0
    }
}

impl std::fmt::Display for FleetName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl Drop for FleetName {
    fn drop(&mut self) {
        let _ = paracord_executor::transport::remove_fleet(&self.0);
    }
}
