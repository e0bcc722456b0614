//! Schedules are verified before they run: `paracord publish` refuses a tampered
//! `schedule.json` (exit 1, the reason on stderr, nothing offered) and `paracord-exec`
//! refuses tampered bytes on the schedule service ("rejected the schedule: <reason>; no
//! robot was moved", exit 1, no status ever published). Every tampered file or byte string
//! here decodes, so only the schedule checker can catch it. Every process a test starts is
//! ended and reaped by a [`Proc`] guard, also when the test fails.

use std::path::Path;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use paracord_executor::transport::{receive_schedule, SchedulePublisher, StatusMonitor};
use paracord_shared::wire::{Schedule, MAX_ENCODED};
use paracord_tests::{exec_bin, paracord, Proc};
use serde_json::Value;
use tempfile::TempDir;

/// A fleet name no other test (or test run) uses.
fn fleet(name: &str) -> String {
    format!("t-verify-{name}-{}", std::process::id())
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// The paper experiment (A1 and A2 crossing), planned once per test process.
fn planned() -> &'static TempDir {
    static DIR: OnceLock<TempDir> = OnceLock::new();
    DIR.get_or_init(|| paracord_tests::plan("config/paper-experiment.toml"))
}

fn good_json() -> Value {
    let text = std::fs::read_to_string(planned().path().join("schedule.json")).expect("read");
    serde_json::from_str(&text).expect("schedule.json is JSON")
}

fn num(v: &Value) -> f64 {
    v.as_f64().expect("a number")
}

/// `paracord publish` on `json` written into a new directory, offering for at most 0.5 s.
fn publish(case: &str, json: &Value) -> (Option<i32>, String) {
    let dir = tempfile::tempdir().expect("temporary directory");
    std::fs::write(
        dir.path().join("schedule.json"),
        serde_json::to_string_pretty(json).expect("serialise"),
    )
    .expect("write schedule.json");
    let fleet = fleet(&format!("publish-{case}"));
    let out = paracord(&["publish", s(dir.path()), "--fleet", &fleet, "--for", "0.5"]);
    let _ = paracord_executor::transport::remove_fleet(&fleet);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        !stderr.contains("panicked"),
        "{case}: publish panicked:\n{stderr}"
    );
    (out.status.code(), stderr)
}

#[test]
fn publish_offers_the_planned_schedule() {
    let (code, stderr) = publish("good", &good_json());
    assert_eq!(code, Some(0), "{stderr}");
    assert!(stderr.contains("offering"), "{stderr}");
}

/// Knots `(t, s)` in which every robot drives at its top speed but waits first, so that all
/// reach the point 55 % along their paths at once: where the paper experiment's two
/// straight paths cross.
fn meet_at_the_crossing(l: &[f64], v: &[f64]) -> Vec<(f64, Vec<f64>)> {
    let arrive: Vec<f64> = l.iter().zip(v).map(|(l, v)| 0.55 * l / v).collect();
    let last = arrive.iter().copied().fold(0.0, f64::max);
    let wait: Vec<f64> = arrive.iter().map(|a| last - a).collect();
    let mut times = vec![0.0];
    for i in 0..l.len() {
        times.extend([wait[i], wait[i] + l[i] / v[i]]);
    }
    times.sort_by(f64::total_cmp);
    times.dedup();
    times
        .into_iter()
        .map(|t| {
            let s = (0..l.len())
                .map(|i| (v[i] * (t - wait[i])).clamp(0.0, l[i]))
                .collect();
            (t, s)
        })
        .collect()
}

fn colliding_json(j: &mut Value) {
    let robots = j["robots"].as_array().expect("robots").clone();
    let l: Vec<f64> = robots.iter().map(|r| num(&r["path_length"])).collect();
    let v: Vec<f64> = robots.iter().map(|r| num(&r["max_speed"])).collect();
    let knots = meet_at_the_crossing(&l, &v)
        .into_iter()
        .map(|(t, s)| serde_json::json!({"t": t, "s": s}))
        .collect();
    j["knots"] = Value::Array(knots);
    rejump(j);
}

/// Sets every knot's velocities to the constant speed to the next knot (at rest at the
/// last) and its accelerations to zero: the knots of a plan that jumps, as the paper
/// experiment's is, so that a tampered position is refused for what it does, not for a
/// velocity left over.
fn rejump(j: &mut Value) {
    let knots = j["knots"].as_array().expect("knots").clone();
    for (k, knot) in knots.iter().enumerate() {
        let s: Vec<f64> = knot["s"].as_array().expect("s").iter().map(num).collect();
        let v: Vec<f64> = match knots.get(k + 1) {
            Some(next) if num(&next["t"]) > num(&knot["t"]) => {
                let dt = num(&next["t"]) - num(&knot["t"]);
                let n: Vec<f64> = next["s"].as_array().expect("s").iter().map(num).collect();
                s.iter().zip(&n).map(|(a, b)| (b - a) / dt).collect()
            }
            _ => vec![0.0; s.len()],
        };
        j["knots"][k]["v"] = v.into();
        j["knots"][k]["a"] = vec![0.0; s.len()].into();
    }
}

#[test]
fn publish_refuses_tampered_schedules_with_the_reason() {
    type Tamper = Box<dyn Fn(&mut Value)>;
    let cases: Vec<(&str, Tamper, &str)> = vec![
        (
            "colliding",
            Box::new(colliding_json),
            "robots A1 and A2 come ",
        ),
        (
            "colliding-without-margin",
            Box::new(|j| {
                colliding_json(j);
                j["planner"]["margin"] = 0.0.into();
            }),
            "robots A1 and A2 collide at t = ",
        ),
        (
            "teleport",
            Box::new(|j| {
                let l = num(&j["robots"][1]["path_length"]);
                let s = &mut j["knots"][1]["s"][1];
                *s = ((num(s) + 1.0).min(l)).into();
                rejump(j);
            }),
            "robot A2 drives at ",
        ),
        (
            "a-piece-that-misses-its-knot",
            Box::new(|j| {
                let l = num(&j["robots"][1]["path_length"]);
                let s = &mut j["knots"][1]["s"][1];
                *s = ((num(s) + 1.0).min(l)).into();
            }),
            // The knot moved, its piece did not: the piece no longer arrives there.
            "robot A2's piece from knot 0 (t = 0 s) ends at s = ",
        ),
        (
            "backwards",
            Box::new(|j| {
                // A knot 0.01 s after the last but one at which A1 is 5 cm behind where it
                // was there: backwards at 5 m/s.
                let knots = j["knots"].as_array_mut().expect("knots");
                let n = knots.len();
                let (a, b) = (&knots[n - 2], &knots[n - 1]);
                let mut mid = b.clone();
                let (ta, tb) = (num(&a["t"]), num(&b["t"]));
                let f = 0.01 / (tb - ta);
                mid["t"] = (ta + 0.01).into();
                let mut s: Vec<f64> = (0..b["s"].as_array().expect("s").len())
                    .map(|i| num(&a["s"][i]) + f * (num(&b["s"][i]) - num(&a["s"][i])))
                    .collect();
                s[0] = num(&a["s"][0]) - 0.05;
                mid["s"] = s.into();
                knots.insert(n - 1, mid);
                rejump(j);
            }),
            "robot A1 drives at -",
        ),
        (
            "u_max",
            Box::new(|j| j["planner"]["u_max"] = 1e308.into()),
            "u_max = 1e308 is outside",
        ),
        (
            "margin",
            Box::new(|j| j["planner"]["margin"] = 0.9.into()),
            "less than the margin 0.9 m",
        ),
        (
            "step",
            Box::new(|j| j["planner"]["step"] = 1e-308.into()),
            "step = 1e-308 is outside",
        ),
        (
            "top-speed",
            Box::new(|j| j["robots"][0]["max_speed"] = 100.0.into()),
            "robot A1: top speed = 100 is outside",
        ),
        (
            "times",
            Box::new(|j| j["knots"][2]["t"] = j["knots"][1]["t"].clone()),
            "knot 2 of the schedule is invalid",
        ),
        (
            "beyond-the-end",
            Box::new(|j| {
                let l = num(&j["robots"][0]["path_length"]);
                let n = j["knots"].as_array().expect("knots").len();
                j["knots"][n - 1]["s"][0] = (l + 1.0).into();
            }),
            "of the schedule is invalid",
        ),
        (
            "short-of-the-end",
            Box::new(|j| {
                let n = j["knots"].as_array().expect("knots").len();
                let s = &mut j["knots"][n - 1]["s"][1];
                *s = (num(s) - 0.5).into();
                rejump(j);
            }),
            "robot A2 ends at s = ",
        ),
        (
            "path",
            Box::new(|j| {
                let seg = &mut j["robots"][0]["path"][0]["length"];
                *seg = (num(seg) + 1.0).into();
            }),
            "robot A1 ends at s = ",
        ),
        (
            "extra-knot",
            Box::new(|j| {
                let knots = j["knots"].as_array_mut().expect("knots");
                let mut k = knots.last().expect("a knot").clone();
                k["t"] = (num(&k["t"]) + 100.0).into();
                k["s"][0] = 0.0.into();
                knots.push(k);
            }),
            "robot A1 ends at s = 0 m",
        ),
        (
            "duplicate-names",
            Box::new(|j| j["robots"][1]["name"] = "A1".into()),
            "robots 0 and 1 are both named \"A1\"",
        ),
        (
            "control-character",
            Box::new(|j| j["robots"][1]["name"] = "A\n2".into()),
            "no control characters",
        ),
    ];
    for (case, tamper, reason) in cases {
        let mut j = good_json();
        tamper(&mut j);
        let (code, stderr) = publish(case, &j);
        eprintln!("{case}: exit {code:?}: {}", stderr.trim());
        assert_eq!(code, Some(1), "{case}: publish exit code\n{stderr}");
        assert!(!stderr.contains("offering"), "{case}: {stderr}");
        // Two layers refuse: the schedule.json reader (ranges, names, positions on the
        // paths) and, on what it lets through, the schedule checker on the decoded bytes.
        if !stderr.contains("refusing to publish the schedule") {
            assert!(
                stderr.contains("schedule.json: "),
                "{case}: neither the reader nor the checker refused:\n{stderr}"
            );
            continue;
        }
        assert!(
            stderr.contains(reason),
            "{case}: {reason:?} not in\n{stderr}"
        );
    }
}

/// The planned schedule's bytes, as `paracord publish` offers them.
fn good_bytes() -> Vec<u8> {
    let fleet = fleet("source");
    let _publish = Proc::paracord(
        "paracord publish",
        &["publish", s(planned().path()), "--fleet", &fleet],
    );
    receive_schedule(&fleet, "test", Duration::from_secs(10)).expect("the published schedule")
}

/// Offers `bytes` on a new fleet and runs the executor against it: it must refuse with
/// `reason` and never publish a status (the status lives on the setpoint blackboard it
/// would create only after the check).
fn exec_rejects(case: &str, bytes: &[u8], reason: &str) {
    let fleet = fleet(&format!("exec-{case}"));
    let mut monitor = StatusMonitor::open(&fleet, &[]).expect("open a status monitor");
    let offer = SchedulePublisher::offer(&fleet, bytes).expect("offer the bytes");
    let mut exec = Proc::exec(
        "paracord-exec",
        &[
            "--fleet",
            &fleet,
            "--schedule-timeout",
            "5",
            "--driver-timeout",
            "1",
        ],
    );
    let t0 = Instant::now();
    let mut statuses = 0;
    let status = loop {
        offer.serve();
        if monitor.newest_status().is_some() {
            statuses += 1;
        }
        if let Some(st) = exec.try_wait() {
            break st;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(15),
            "{case}: paracord-exec still runs after 15 s\n{}",
            exec.stderr()
        );
        std::thread::sleep(Duration::from_millis(5));
    };
    exec.drain();
    if monitor.newest_status().is_some() {
        statuses += 1;
    }
    let stderr = exec.stderr();
    drop((offer, monitor, exec));
    let _ = paracord_executor::transport::remove_fleet(&fleet);
    eprintln!("{case}: paracord-exec {status}: {}", stderr.trim());
    assert_eq!(status.code(), Some(1), "{case}: {status}\n{stderr}");
    assert!(!stderr.contains("panicked"), "{case}: {stderr}");
    let line = stderr
        .lines()
        .find(|l| l.contains("rejected the schedule: "))
        .unwrap_or_else(|| panic!("{case}: no rejection on stderr:\n{stderr}"));
    assert!(line.contains(reason), "{case}: {reason:?} not in {line:?}");
    assert!(line.ends_with("; no robot was moved"), "{case}: {line:?}");
    assert_eq!(statuses, 0, "{case}: the executor published a status");
}

#[test]
fn the_executor_refuses_tampered_bytes_before_anything_moves() {
    assert!(exec_bin().exists());
    let good = good_bytes();
    let mut base = Schedule::boxed();
    base.decode_from(&good)
        .expect("the published schedule decodes");
    type Tamper = Box<dyn Fn(&mut Schedule)>;
    let cases: Vec<(&str, Tamper, &str)> = vec![
        (
            "teleport",
            Box::new(|s| {
                let i = (0..2)
                    .find(|&i| s.knots[1].s[i] + 1.0 <= s.paths[i].length())
                    .expect("a robot 1 m short of its end at knot 1");
                s.knots[1].s[i] += 1.0;
            }),
            "faster than its top speed",
        ),
        (
            "colliding",
            Box::new(|s| {
                let m = s.dim();
                let l: Vec<f64> = (0..m).map(|i| s.paths[i].length()).collect();
                let first = s.knots[0];
                s.knots.clear();
                for (t, x) in meet_at_the_crossing(&l, &s.max_speeds) {
                    let mut k = first;
                    k.t = t;
                    k.s[..m].copy_from_slice(&x);
                    s.knots.push(k).expect("capacity");
                }
            }),
            "robots A1 and A2 come ",
        ),
        (
            "u_max",
            Box::new(|s| s.safety.u_max = 1e308),
            "u_max = 1e308 is outside",
        ),
        (
            "margin",
            Box::new(|s| s.margin = 0.9),
            "less than the margin 0.9 m",
        ),
        (
            "duplicate-names",
            Box::new(|s| s.names[1] = s.names[0].clone()),
            "both named \"A1\"",
        ),
        (
            "short-of-the-end",
            Box::new(|s| {
                let n = s.knots.len() - 1;
                s.knots[n].s[1] -= 0.5;
            }),
            "robot A2 ends at s = ",
        ),
    ];
    let mut buf = vec![0u8; MAX_ENCODED];
    for (case, tamper, reason) in cases {
        let mut s = base.boxed_copy();
        tamper(&mut s);
        // Velocities that follow the changed positions: the change itself is what the
        // executor must see (the published plan has no limits, so it may jump).
        s.jump_velocities();
        let n = s.encode_into(&mut buf).expect("encode");
        let mut again = Schedule::boxed();
        again
            .decode_from(&buf[..n])
            .unwrap_or_else(|e| panic!("{case}: the tampered bytes must decode: {e}"));
        exec_rejects(case, &buf[..n], reason);
    }
}

/// Schedules of another format version are refused by name, in both directions.
///
/// - This executor and a version 2 schedule (a real one: the paper experiment's golden
///   schedule as the planner wrote it before version 3, kept in
///   `tests/golden/schedules/v2/`): it says the planner was older and what to do.
/// - A schedule of a later version (this one's bytes with the version made 5 and the
///   checksum made right): it says to update the executor.
/// - An executor of an older version and this version's bytes: its decoder reads the
///   header (magic, then the version) first and refuses any version but its own; the
///   header's first bytes are laid out as they were, so it reads version 4 at the same
///   place and refuses.
#[test]
fn the_executor_refuses_a_schedule_of_another_version_by_name() {
    assert!(exec_bin().exists());
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let old = std::fs::read(root.join("golden/schedules/v2/paper-experiment.bin"))
        .expect("the version 2 schedule");
    exec_rejects(
        "version-2",
        &old,
        "schedule format version 2, this executor reads version 4 (an older planner wrote \
         it: publish it again with this version's `paracord publish`)",
    );
    let mut newer = good_bytes();
    // Postcard writes the u16 version as one byte after the 4-byte magic.
    assert_eq!(&newer[..5], b"PCSC\x04");
    assert_eq!(&old[..5], b"PCSC\x02");
    newer[4] = 5;
    let body = newer.len() - paracord_shared::wire::CHECKSUM_LEN;
    let crc = paracord_shared::wire::checksum(&newer[..body]).to_le_bytes();
    newer[body..].copy_from_slice(&crc);
    exec_rejects(
        "version-5",
        &newer,
        "schedule format version 5, this executor reads version 4 (a newer planner wrote it: \
         update paracord-exec and the drivers)",
    );
    // The rest of the version 2 header is where it was: robots, knots, dt, ...
    let (h2, _): (paracord_shared::wire::WireHeader, _) =
        postcard::take_from_bytes(&old).expect("a version 2 header reads as a header");
    assert_eq!((h2.magic, h2.version, h2.robots), (*b"PCSC", 2, 2));
}
