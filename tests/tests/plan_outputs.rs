//! Runs `paracord plan` on every shipped scenario as a user would, then checks what it
//! wrote, independently of the planner: the schedule is rebuilt from `schedule.json`
//! alone (paths from their segments, footprints from their polygons) and re-checked at
//! 1 cm of robot motion with the shared crate's collision test.

#![allow(clippy::needless_range_loop)] // index loops over robots read clearer in checks

use std::f64::consts::PI;

use paracord_shared::fleet::Fleet;
use paracord_tests::{paracord, read_schedule, shipped_scenarios, ScheduleFile};

const TOL: f64 = 1e-9;

fn check_schedule(name: &str, sch: &ScheduleFile) {
    let paths: Vec<_> = sch.robots.iter().map(|r| r.rebuild_path()).collect();
    let fps: Vec<_> = sch.robots.iter().map(|r| r.rebuild_footprint()).collect();
    let fleet = Fleet {
        paths: &paths,
        footprints: &fps,
    };
    let m = paths.len();
    for (r, p) in sch.robots.iter().zip(&paths) {
        assert!(
            (r.path_length - p.length()).abs() < 1e-9,
            "{name}: path_length of {}",
            r.name
        );
        // Counter-clockwise footprint.
        let v = &r.footprint;
        let area2: f64 = (0..v.len())
            .map(|i| {
                let (a, b) = (v[i], v[(i + 1) % v.len()]);
                a[0] * b[1] - a[1] * b[0]
            })
            .sum();
        assert!(
            area2 > 0.0,
            "{name}: footprint of {} is not counter-clockwise",
            r.name
        );
    }
    let first = &sch.knots[0];
    let last = sch.knots.last().unwrap();
    assert_eq!(first.t, 0.0);
    assert!(
        first.s.iter().all(|s| *s == 0.0),
        "{name}: does not start at 0"
    );
    for i in 0..m {
        assert!(
            (last.s[i] - paths[i].length()).abs() < TOL,
            "{name}: robot {i} does not reach its goal"
        );
    }
    assert!((last.t - sch.metrics.makespan).abs() < TOL);
    assert!((sch.metrics.motion_cost - sch.metrics.jump_makespan).abs() < 1e-6);
    assert!(sch.metrics.makespan >= sch.metrics.jump_makespan - TOL);
    assert!(sch.metrics.min_clearance >= sch.planner.margin - TOL);
    assert!(
        last.v.iter().all(|&v| v == 0.0),
        "{name}: not at rest at the end"
    );
    let limited = |i: usize| {
        let r = &sch.robots[i];
        (r.max_accel.is_some() || r.max_decel.is_some()).then(|| {
            (
                r.max_accel.unwrap_or(f64::INFINITY),
                r.max_decel.unwrap_or(f64::INFINITY),
            )
        })
    };
    for i in 0..m {
        if limited(i).is_some() {
            assert_eq!(first.v[i], 0.0, "{name}: robot {i} does not start at rest");
        }
    }
    let mut worst = f64::INFINITY;
    let mut x = vec![0.0; m];
    for w in sch.knots.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let dt = b.t - a.t;
        assert!(dt > 0.0, "{name}: knot times must increase");
        let mut at_limit = false;
        let mut fastest = 0.0f64;
        for i in 0..m {
            let (v0, acc) = (a.v[i], a.a[i]);
            let v1 = v0 + acc * dt;
            let arrives = a.s[i] + v0 * dt + 0.5 * acc * dt * dt;
            assert!(
                (arrives - b.s[i]).abs() < 1e-9 * paths[i].length().max(1.0),
                "{name}: robot {i} arrives at {arrives}, not at the next knot's {}",
                b.s[i]
            );
            let vmax = sch.robots[i].max_speed;
            for v in [v0, v1] {
                assert!(
                    v >= -TOL || sch.planner.allow_reverse,
                    "{name}: robot {i} reverses"
                );
                assert!(
                    v.abs() <= vmax * (1.0 + 1e-9),
                    "{name}: robot {i} over its top speed ({v})"
                );
            }
            match limited(i) {
                Some((up, down)) => {
                    let limit = if v1.abs() >= v0.abs() { up } else { down };
                    assert!(
                        acc.abs() <= limit * (1.0 + 1e-9),
                        "{name}: robot {i} accelerates at {acc} > {limit} at t = {}",
                        a.t
                    );
                    assert!(
                        (v1 - b.v[i]).abs() < 1e-6,
                        "{name}: robot {i}'s speed jumps from {v1} to {} at t = {}",
                        b.v[i],
                        b.t
                    );
                    at_limit |= acc != 0.0 && acc.abs() >= limit * (1.0 - 1e-6);
                }
                None => assert_eq!(acc, 0.0, "{name}: robot {i} has no limit but ramps"),
            }
            at_limit |= acc == 0.0 && v0.abs() >= vmax * (1.0 - 1e-9);
            fastest = fastest.max(v0.abs()).max(v1.abs());
        }
        assert!(
            at_limit,
            "{name}: no robot at top speed or at an acceleration limit between t = {} and {}",
            a.t, b.t
        );
        // Re-check at 1 cm of robot motion, along the curve.
        let n = (fastest * dt / 0.01).ceil().max(1.0) as usize;
        for j in 0..=n {
            let t = a.t + dt * j as f64 / n as f64;
            for (i, xi) in x.iter_mut().enumerate() {
                *xi = if j == n { b.s[i] } else { sch.at(i, t).0 };
            }
            let c = fleet.closest(&x);
            worst = worst.min(c.clearance);
            assert!(
                c.clearance >= sch.planner.margin - TOL,
                "{name}: clearance {} at {x:?}",
                c.clearance
            );
            assert!(
                fleet.first_collision(&x, 0.0, &[]).is_none(),
                "{name}: overlap at {x:?}"
            );
        }
    }
    assert!(
        worst >= sch.metrics.min_clearance - 1e-3,
        "{name}: reported min_clearance is not the minimum"
    );
}

fn check_csv(name: &str, sch: &ScheduleFile, csv: &str) {
    let paths: Vec<_> = sch.robots.iter().map(|r| r.rebuild_path()).collect();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("t,robot,s,v,a,x,y,theta"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let m = sch.robots.len();
    assert_eq!(rows.len() % m, 0);
    let steps = rows.len() / m;
    let expected = (sch.metrics.makespan / sch.dt - 1e-9).ceil() as usize + 1;
    assert_eq!(
        steps, expected,
        "{name}: rows every dt up to and including the makespan"
    );
    for (k, group) in rows.chunks(m).enumerate() {
        let t: f64 = group[0][0].parse().unwrap();
        let want_t = if k + 1 == steps {
            sch.metrics.makespan
        } else {
            k as f64 * sch.dt
        };
        assert!(
            (t - want_t).abs() < 1e-5,
            "{name}: row time {t}, expected {want_t}"
        );
        for (i, row) in group.iter().enumerate() {
            assert_eq!(row.len(), 8);
            assert_eq!(row[0], group[0][0], "{name}: rows ordered by t then robot");
            assert_eq!(row[1], sch.robots[i].name);
            let num = |j: usize| row[j].parse::<f64>().unwrap();
            let (s, v, acc) = (num(2), num(3), num(4));
            let (xx, yy, th) = (num(5), num(6), num(7));
            assert!(th > -PI && th <= PI, "{name}: theta {th} out of (-pi, pi]");
            assert!(v <= sch.robots[i].max_speed + 1e-5 && v >= -1e-6);
            // The schedule's own position, speed and acceleration at the row's time.
            let (ws, wv, wa) = sch.at(i, want_t);
            assert!(
                (s - ws).abs() < 1e-5 && (v - wv).abs() < 1e-5 && (acc - wa).abs() < 1e-5,
                "{name}: row at t = {t} has s, v, a = {s}, {v}, {acc}, the schedule {ws}, {wv}, {wa}"
            );
            if k + 1 == steps {
                assert_eq!(v, 0.0);
                assert!((s - paths[i].length()).abs() < 1e-5);
            }
            let pose = paths[i].pose(s);
            assert!((pose.position.x - xx).abs() < 1e-5 && (pose.position.y - yy).abs() < 1e-5);
        }
    }
}

/// The figures of a plan with `m` robots, as `paracord plan` and `paracord report` write them.
fn figure_files(m: usize) -> Vec<&'static str> {
    let mut v = if m == 2 {
        vec!["coordination.svg", "coordination.png"]
    } else {
        vec!["coordination-pairs.svg", "coordination-pairs.png"]
    };
    v.extend([
        "velocities.svg",
        "velocities.png",
        "workspace.svg",
        "workspace.png",
        "animation.gif",
    ]);
    v
}

fn check_figures(name: &str, dir: &std::path::Path, m: usize) {
    for f in figure_files(m) {
        let bytes = std::fs::read(dir.join(f)).unwrap_or_else(|e| panic!("{name}: {f}: {e}"));
        assert!(bytes.len() > 2000, "{name}: {f} is nearly empty");
        let ok = match f.rsplit('.').next() {
            Some("png") => bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
            Some("gif") => bytes.starts_with(b"GIF89a"),
            _ => std::str::from_utf8(&bytes)
                .is_ok_and(|t| t.contains("<svg") && t.contains("</svg>")),
        };
        assert!(ok, "{name}: {f} is not a valid file of its kind");
    }
}

#[test]
fn every_shipped_scenario_plans_and_its_outputs_check_out() {
    let scenarios = shipped_scenarios();
    assert!(
        scenarios.len() >= 4,
        "expected the shipped scenarios in config/"
    );
    for file in scenarios {
        let name = file.file_stem().unwrap().to_string_lossy().into_owned();
        let dir = tempfile::tempdir().unwrap();
        let out = paracord(&[
            "plan",
            file.to_str().unwrap(),
            "--out",
            dir.path().to_str().unwrap(),
            "-q",
        ]);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "{name}: {}\n{}",
            stdout,
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            stdout.contains("time only") && stdout.contains("time+safety"),
            "{name}: table missing:\n{stdout}"
        );
        for (json, csv) in [
            ("schedule.json", "trajectory.csv"),
            ("schedule-time-only.json", "trajectory-time-only.csv"),
        ] {
            let sch = read_schedule(&dir.path().join(json));
            assert_eq!(sch.scenario, name);
            check_schedule(&format!("{name}/{json}"), &sch);
            let text = std::fs::read_to_string(dir.path().join(csv)).unwrap();
            check_csv(&format!("{name}/{csv}"), &sch, &text);
        }
        check_figures(&name, dir.path(), fast_len(dir.path()));
        let safe = read_schedule(&dir.path().join("schedule.json"));
        let fast = read_schedule(&dir.path().join("schedule-time-only.json"));
        assert!(
            fast.metrics.makespan <= safe.metrics.makespan + TOL,
            "{name}: time-only plan slower than time+safety"
        );
        assert!(
            safe.metrics.safety_cost <= fast.metrics.safety_cost + 1e-6
                || safe.metrics.makespan < fast.metrics.makespan,
            "{name}: the time+safety plan is dominated by the time-only plan"
        );
    }
}

fn fast_len(dir: &std::path::Path) -> usize {
    read_schedule(&dir.join("schedule.json")).robots.len()
}

#[test]
fn report_redraws_the_figures_from_saved_outputs_with_the_roadmap() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let out = paracord(&[
        "plan",
        "config/paper-experiment.toml",
        "--out",
        d,
        "-q",
        "--no-figures",
        "--method",
        "prm",
        "--samples",
        "200",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        !dir.path().join("coordination.png").exists(),
        "--no-figures drew figures"
    );
    let out = paracord(&["report", d]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    check_figures("report", dir.path(), 2);
    let plain = std::fs::read(dir.path().join("coordination.svg")).unwrap();
    // With the roadmap saved, the coordination space also shows its vertices and edges.
    let out = paracord(&[
        "plan",
        "config/paper-experiment.toml",
        "--out",
        d,
        "-q",
        "--roadmap",
        "--method",
        "prm",
        "--samples",
        "200",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rm: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("roadmap.json")).unwrap()).unwrap();
    // 200 samples, the start, the goal and the delay plan's inner knots (at most two per
    // robot: where it sets off and where it arrives).
    let vertices = rm["vertices"].as_array().unwrap().len();
    assert!((202..=206).contains(&vertices), "{vertices} vertices");
    let with_roadmap = std::fs::read(dir.path().join("coordination.svg")).unwrap();
    assert!(
        with_roadmap.len() > plain.len() + 10_000,
        "the roadmap is not drawn"
    );
    // A directory without schedules is an input error, not a panic.
    let empty = tempfile::tempdir().unwrap();
    let out = paracord(&["report", empty.path().to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("schedule.json"));
}

#[test]
fn same_seed_gives_byte_identical_schedules_and_flags_override() {
    let file = "config/paper-experiment.toml";
    let run = |method: &str, extra: &[&str]| {
        let dir = tempfile::tempdir().unwrap();
        let mut args = vec![
            "plan",
            file,
            "--out",
            dir.path().to_str().unwrap(),
            "-q",
            "--no-figures",
            "--method",
            method,
        ];
        args.extend_from_slice(extra);
        let out = paracord(&args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let read = |f: &str| std::fs::read(dir.path().join(f)).unwrap();
        (
            read("schedule.json"),
            read("schedule-time-only.json"),
            read("trajectory.csv"),
        )
    };
    for method in ["orders", "prm"] {
        let a = run(method, &[]);
        let b = run(method, &[]);
        assert!(
            a == b,
            "{method}: the same scenario and seed must give byte-identical outputs"
        );
    }
    let a = run("prm", &[]);
    let c = run(
        "prm",
        &[
            "--seed",
            "7",
            "--samples",
            "300",
            "--mu",
            "5",
            "--dt",
            "0.05",
        ],
    );
    assert_ne!(a.0, c.0);
    let text = String::from_utf8(c.0).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["dt"], 0.05);
    assert_eq!(v["mu"], 5.0);
    assert_eq!(v["planner"]["seed"], 7);
    assert_eq!(v["planner"]["samples"], 300);
}

#[test]
fn help_explains_the_plan_command() {
    let out = paracord(&["plan", "--help"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for word in [
        "SCENARIO",
        "--out",
        "--mu",
        "--samples",
        "--seed",
        "--dt",
        "schedule.json",
    ] {
        assert!(text.contains(word), "plan --help lacks {word}:\n{text}");
    }
}

/// `paracord gen` writes a scenario that `paracord plan` takes as it is; `--time-limit`
/// keeps the plans found in time and says what it cut; bad counts and limits exit 1.
#[test]
fn generated_scenario_plans_from_the_command_line_with_a_time_limit() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("gen/warehouse-16.toml");
    let f = file.to_str().unwrap();
    let out = paracord(&["gen", "warehouse", "--robots", "16", "--out", f]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&file).unwrap();
    assert_eq!(text.matches("[[robots]]").count(), 16);
    let o = dir.path().join("out");
    let o = o.to_str().unwrap();
    let out = paracord(&[
        "plan",
        f,
        "--out",
        o,
        "--no-figures",
        "-q",
        "--time-limit",
        "0.001",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("cut short by --time-limit"), "{stdout}");
    assert!(dir.path().join("out/schedule.json").exists());
    for bad in [
        vec!["gen", "intersection", "--robots", "129"],
        vec!["plan", f, "--out", o, "--time-limit", "0"],
    ] {
        let out = paracord(&bad);
        assert_eq!(out.status.code(), Some(1), "{bad:?}");
        assert!(!out.stderr.is_empty());
    }
}
