//! Bounded inputs (issue 13), in process: the delay plan and the other stages honour a
//! spent time budget, `schedule.json` with unknown keys or values out of range is refused
//! naming the key, and random mutations of the shipped scenarios (numbers at extremes,
//! deleted keys, a third coordinate) never panic: each either plans or is refused with an
//! error that names the key.

use std::path::{Path, PathBuf};
use std::time::Duration;

use paracord_planner::budget::Budget;
use paracord_planner::roadmap::Sampler;
use paracord_planner::saved::ReadErrorKind;
use paracord_planner::scenario::Scenario;
use paracord_planner::space::Space;

fn config() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../config")
}

fn shipped() -> Vec<(PathBuf, String)> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(config())
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    v.sort();
    v.into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            (p, text)
        })
        .collect()
}

#[test]
fn delay_plan_stops_on_a_spent_budget() {
    let sc = Scenario::load(&config().join("warehouse-eight.toml")).unwrap();
    let space = Space::new(&sc).with_tables();
    // Unlimited, it exists (the generated layouts always have one).
    assert!(paracord_planner::seed::delays(&space, &Budget::unlimited()).is_some());
    // Started long enough ago that the delay plan's floor is spent too.
    let start = std::time::Instant::now()
        .checked_sub(paracord_planner::budget::SEEDING_FLOOR * 2)
        .unwrap();
    let spent = Budget::since(start, Duration::ZERO);
    assert!(paracord_planner::seed::delays(&space, &spent).is_none());
    assert!(
        spent.notes().iter().any(|n| n.contains("delay plan")),
        "{:?}",
        spent.notes()
    );
}

#[test]
fn planning_on_a_spent_budget_ends_and_says_what_it_cut() {
    let sc = Scenario::load(&config().join("warehouse-eight.toml")).unwrap();
    let start = std::time::Instant::now()
        .checked_sub(paracord_planner::budget::SEEDING_FLOOR * 2)
        .unwrap();
    let budget = Budget::since(start, Duration::ZERO);
    let cut = match paracord_planner::plan_within(&sc, &budget, &mut |_| {}) {
        Ok(o) => o.cut_short,
        Err(e) => e.cut_short,
    };
    for stage in ["sampling", "delay plan", "nearest neighbours"] {
        assert!(cut.iter().any(|n| n.contains(stage)), "{stage}: {cut:?}");
    }
}

/// A planned schedule.json of the paper experiment, as a JSON value.
fn planned() -> serde_json::Value {
    let sc = Scenario::load(&config().join("paper-experiment.toml")).unwrap();
    let o = paracord_planner::plan(&sc, &mut |_| {}).unwrap();
    let size = paracord_planner::export::RoadmapSize {
        vertices: o.roadmap.len(),
        edges: o.roadmap.edges.len(),
    };
    let text = paracord_planner::export::schedule_json(
        &sc,
        &o.time_safety.profile,
        &o.time_safety.metrics,
        "time+safety",
        o.time_safety.mu,
        size,
    );
    serde_json::from_str(&text).unwrap()
}

/// Reads `v` back as a `schedule.json`; the error with the errors underneath it, as
/// `paracord report` prints it.
fn read(v: &serde_json::Value) -> Result<paracord_planner::saved::Saved, (ReadErrorKind, String)> {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("schedule.json");
    std::fs::write(&file, serde_json::to_string(v).unwrap()).unwrap();
    paracord_planner::saved::read_schedule(&file).map_err(|e| {
        let mut text = e.to_string();
        let mut source = std::error::Error::source(&e);
        while let Some(s) = source {
            text += &format!(": {s}");
            source = s.source();
        }
        (e.kind, text)
    })
}

#[test]
fn schedule_json_unknown_keys_and_values_out_of_range_are_refused() {
    let good = planned();
    read(&good).expect("the planner's own file reads back");
    type Edit = fn(&mut serde_json::Value);
    let unknown: [(&str, Edit); 7] = [
        ("top level", |v| v["colour"] = "red".into()),
        ("robot", |v| v["robots"][0]["colour"] = "red".into()),
        ("segment", |v| {
            v["robots"][0]["path"][0]["colour"] = 1.into()
        }),
        ("knot", |v| v["knots"][0]["w"] = 1.into()),
        ("planner", |v| v["planner"]["speed"] = 1.into()),
        ("metrics", |v| v["metrics"]["extra"] = 1.into()),
        ("margin misspelt", |v| {
            let m = v["planner"]["margin"].take();
            v["planner"].as_object_mut().unwrap().remove("margin");
            v["planner"]["margn"] = m;
        }),
    ];
    for (what, edit) in unknown {
        let mut v = good.clone();
        edit(&mut v);
        let (kind, e) = read(&v).expect_err(what);
        assert!(
            matches!(
                kind,
                ReadErrorKind::Json {
                    what: "schedule",
                    ..
                }
            ),
            "{what}: {e}"
        );
        assert!(
            e.contains("not a paracord schedule: unknown field"),
            "{what}: {e}"
        );
    }
    let out_of_range: [(&str, Edit); 19] = [
        ("robots[0].max_accel", |v| {
            v["robots"][0]["max_accel"] = 0.0.into()
        }),
        ("robots[1].max_decel", |v| {
            v["robots"][1]["max_decel"] = (-1.0).into()
        }),
        ("robots[1].max_decel", |v| {
            v["robots"][1]["max_decel"] = 1e9.into()
        }),
        ("knots[2].a: missing", |v| {
            v["knots"][2].as_object_mut().unwrap().remove("a");
        }),
        ("knots[0].v: every knot must have 2 values", |v| {
            v["knots"][0]["v"] = serde_json::json!([0.0]);
        }),
        ("knots[0].v: version 1 knots have only t and s", |v| {
            v["version"] = 1.into();
        }),
        ("dt", |v| v["dt"] = 1e-308.into()),
        ("mu", |v| v["mu"] = (-1.0).into()),
        ("planner.u_max", |v| v["planner"]["u_max"] = 1e308.into()),
        ("planner.margin", |v| v["planner"]["margin"] = 5.0.into()),
        ("planner.step", |v| v["planner"]["step"] = 0.0.into()),
        ("planner: samples", |v| {
            v["planner"]["samples"] = u64::MAX.into()
        }),
        ("robots[0].max_speed", |v| {
            v["robots"][0]["max_speed"] = 1e6.into()
        }),
        ("robots[1].name", |v| v["robots"][1]["name"] = "A\nB".into()),
        ("robots[1].name", |v| {
            v["robots"][1]["name"] = "R".repeat(33).into()
        }),
        ("footprint (A1)[0].x", |v| {
            v["robots"][0]["footprint"][0][0] = 1e300.into()
        }),
        ("knots[1].t", |v| v["knots"][1]["t"] = 1e300.into()),
        ("knots[1].s[0]", |v| v["knots"][1]["s"][0] = 1e9.into()),
        ("path_length", |v| {
            v["robots"][0]["path_length"] = 4.0.into()
        }),
    ];
    for (key, edit) in out_of_range {
        let mut v = good.clone();
        edit(&mut v);
        let (kind, e) = read(&v).expect_err(key);
        assert!(matches!(kind, ReadErrorKind::Invalid(_)), "{key}: {e}");
        assert!(e.contains(key), "{key}: {e}");
    }
}

/// A `schedule.json` of version 1 (knots of `t` and `s` only, no limits) still reads, as a
/// schedule that jumps between its knots; version 2 reads as it is; a version 4 is refused
/// naming the versions read.
#[test]
fn schedule_json_of_version_1_reads_as_a_plan_that_jumps() {
    let good = planned();
    let v2 = read(&good).unwrap();
    let mut v1 = good.clone();
    v1["version"] = 1.into();
    for r in v1["robots"].as_array_mut().unwrap() {
        let r = r.as_object_mut().unwrap();
        r.remove("max_accel");
        r.remove("max_decel");
    }
    for k in v1["knots"].as_array_mut().unwrap() {
        let k = k.as_object_mut().unwrap();
        k.remove("v");
        k.remove("a");
    }
    v1["metrics"]
        .as_object_mut()
        .unwrap()
        .remove("jump_makespan");
    let old = read(&v1).expect("version 1 reads");
    // The paper experiment has no limits: version 2 is that plan, with its velocities.
    assert_eq!(old.profile.times, v2.profile.times);
    assert_eq!(old.profile.states, v2.profile.states);
    for (a, b) in old.profile.velocities.iter().zip(&v2.profile.velocities) {
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    }
    assert!(old.profile.accelerations.iter().all(|&a| a == 0.0));
    assert_eq!(old.metrics.jump_makespan, old.metrics.makespan);
    // Version 2 (before turns on the spot) reads as the same plan.
    let mut v2_file = good.clone();
    v2_file["version"] = 2.into();
    let old2 = read(&v2_file).expect("version 2 reads");
    assert_eq!(old2.profile.states, v2.profile.states);
    let mut v4 = good.clone();
    v4["version"] = 4.into();
    let (kind, e) = read(&v4).expect_err("version 4");
    assert!(matches!(kind, ReadErrorKind::Format { .. }), "{e}");
    assert!(
        e.contains("version 4 is not paracord-schedule version 1 to 3"),
        "{e}"
    );
}

/// Byte ranges of the numbers in TOML text outside comments and strings.
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'#' => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
            }
            b'"' => {
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    i += 1;
                }
                i += 1;
            }
            c if c.is_ascii_digit() || c == b'-' => {
                let prev = if i == 0 { b' ' } else { b[i - 1] };
                let start = i;
                while i < b.len()
                    && (b[i].is_ascii_alphanumeric() || matches!(b[i], b'.' | b'-' | b'+' | b'_'))
                {
                    i += 1;
                }
                // Not part of a name (A1, paper-two-robots).
                if !(prev.is_ascii_alphanumeric() || prev == b'_' || prev == b'-') {
                    out.push((start, i));
                }
            }
            _ => i += 1,
        }
    }
    out
}

/// Byte ranges of `key = value` pairs (value up to the end of an array, inline table,
/// string or word).
fn pairs(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    for (eq, _) in text.match_indices(" = ") {
        let line_start = text[..eq].rfind('\n').map_or(0, |i| i + 1);
        if text[line_start..eq].contains('#') {
            continue;
        }
        let key_start = text[..eq]
            .rfind(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .map_or(0, |i| i + 1);
        let mut i = eq + 3;
        let mut depth = 0i32;
        let mut in_str = false;
        while i < b.len() {
            let c = b[i];
            if in_str {
                in_str = c != b'"';
            } else if c == b'"' {
                in_str = true;
            } else if c == b'[' || c == b'{' {
                depth += 1;
            } else if c == b']' || c == b'}' {
                if depth == 0 {
                    break;
                }
                depth -= 1;
            } else if depth == 0 && matches!(c, b',' | b'\n' | b' ' | b'#') {
                break;
            }
            i += 1;
        }
        // Take a following ", " along, so inline tables stay well-formed.
        if text[i..].starts_with(", ") {
            i += 2;
        }
        out.push((key_start, i));
    }
    out
}

/// Positions just before the `]` of every `[a, b]` of two numbers.
fn two_number_points(text: &str) -> Vec<usize> {
    let mut out = Vec::new();
    for (open, _) in text.match_indices('[') {
        let Some(len) = text[open + 1..].find(']') else {
            continue;
        };
        let inner = &text[open + 1..open + 1 + len];
        if inner.split(',').count() == 2
            && inner.split(',').all(|x| x.trim().parse::<f64>().is_ok())
        {
            out.push(open + 1 + len);
        }
    }
    out
}

const EXTREMES: [&str; 16] = [
    "0",
    "-0",
    "0.0",
    "-0.0",
    "1e308",
    "-1e308",
    "1e-308",
    "-1e-308",
    "9223372036854775807",
    "-9223372036854775808",
    "4294967296",
    "1e6",
    "nan",
    "inf",
    "-inf",
    "1",
];

/// One random mutation of `text`: a number at an extreme, a deleted key, or a third
/// coordinate.
fn mutate(text: &str, rng: &mut Sampler) -> String {
    match rng.below(3) {
        0 => {
            let nums = numbers(text);
            let (a, b) = nums[rng.below(nums.len())];
            format!(
                "{}{}{}",
                &text[..a],
                EXTREMES[rng.below(EXTREMES.len())],
                &text[b..]
            )
        }
        1 => {
            let ps = pairs(text);
            let (a, b) = ps[rng.below(ps.len())];
            format!("{}{}", &text[..a], &text[b..])
        }
        _ => {
            let pts = two_number_points(text);
            if pts.is_empty() {
                return text.to_string();
            }
            let at = pts[rng.below(pts.len())];
            format!("{}, 0.0{}", &text[..at], &text[at..])
        }
    }
}

#[test]
fn mutated_shipped_scenarios_plan_or_name_the_key() {
    let scenarios = shipped();
    assert!(scenarios.len() >= 5);
    let mut rng = Sampler::new(13);
    let (mut planned, mut refused) = (0, 0);
    for case in 0..300 {
        let (file, text) = &scenarios[rng.below(scenarios.len())];
        let mut mutated = text.clone();
        for _ in 0..1 + rng.below(3) {
            mutated = mutate(&mutated, &mut rng);
        }
        let run = std::panic::catch_unwind(|| match Scenario::parse(&mutated, file) {
            Ok(mut sc) => {
                // Fewer samples and a time limit keep the test short; every stage still runs.
                sc.params.samples = sc.params.samples.min(50);
                let budget = Budget::of(Duration::from_secs(2));
                let _ = paracord_planner::plan_within(&sc, &budget, &mut |_| {});
                Ok(())
            }
            Err(e) => Err(e),
        });
        match run {
            Err(_) => panic!(
                "case {case}: a mutation of {} panicked:\n{mutated}",
                file.display()
            ),
            Ok(Ok(())) => planned += 1,
            Ok(Err(e)) => {
                refused += 1;
                assert!(
                    !e.key.is_empty() || e.message.contains('`'),
                    "case {case}: the error names no key: {e}\n{mutated}"
                );
                assert!(
                    e.to_string().contains(&file.display().to_string()),
                    "case {case}: {e}"
                );
            }
        }
    }
    // Both outcomes happen (the mutations are neither all harmless nor all fatal).
    assert!(
        planned > 10 && refused > 100,
        "{planned} planned, {refused} refused"
    );
}
