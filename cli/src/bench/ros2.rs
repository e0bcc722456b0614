//! `paracord bench ros2`: how old a command is when a ROS 2 robot takes it, from the
//! executor's send stamp to the simulated robot's node (through the bridge and DDS), over
//! loopback and across a veth link between two network namespaces, clean, with 1% loss,
//! with 50 ms each way and with both. Each configuration is a whole `paracord demo --ros2`
//! run with TwistStamped commands (their stamp is the executor's send time on the ROS
//! clock; every process is on this machine, so one clock).

use std::path::{Path, PathBuf};
use std::process::Command;

use clap::Args;
use paracord_executor::exit::Exit;
use paracord_executor::netns::NetnsPair;

use crate::Outcome;

#[derive(Args)]
pub(crate) struct BenchRos2Args {
    /// The scenario every run plans and drives.
    #[arg(default_value = "config/paper-experiment.toml")]
    scenario: PathBuf,
    /// Runs of each configuration, in [1, 20] (cells show the median over the runs).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=20))]
    runs: u32,
    /// Print the table as Markdown (for BENCHMARKS.md).
    #[arg(long)]
    markdown: bool,
    /// Where the runs' files go (one directory per run).
    #[arg(long, default_value = "out/bench-ros2")]
    out: PathBuf,
}

/// One configuration of the link.
struct Setup {
    label: &'static str,
    netns: bool,
    loss: u32,
    delay: f64,
}

const SETUPS: [Setup; 5] = [
    Setup {
        label: "loopback",
        netns: false,
        loss: 0,
        delay: 0.0,
    },
    Setup {
        label: "veth",
        netns: true,
        loss: 0,
        delay: 0.0,
    },
    Setup {
        label: "veth, 1% loss",
        netns: true,
        loss: 1,
        delay: 0.0,
    },
    Setup {
        label: "veth, 50 ms each way",
        netns: true,
        loss: 0,
        delay: 0.05,
    },
    Setup {
        label: "veth, 1% loss, 50 ms each way",
        netns: true,
        loss: 1,
        delay: 0.05,
    },
];

/// What one run measured.
struct Measured {
    finished: bool,
    holds: f64,
    ages_ms: Vec<f64>,
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[(((sorted.len() - 1) as f64) * q).round() as usize]
}

fn median(mut v: Vec<f64>) -> f64 {
    v.retain(|x| x.is_finite());
    v.sort_by(f64::total_cmp);
    percentile(&v, 0.5)
}

/// The number after `key` in `text`.
fn number_after(text: &str, key: &str) -> Option<f64> {
    let rest = &text[text.find(key)? + key.len()..];
    let end = rest
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(rest.len());
    rest[..end].parse().ok()
}

fn one_run(
    a: &BenchRos2Args,
    s: &Setup,
    k: u32,
    link: Option<&NetnsPair>,
) -> anyhow::Result<Measured> {
    let dir = a
        .out
        .join(format!("{}-{k}", s.label.replace([' ', ',', '%'], "")));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir)?;
    let exe = std::env::current_exe()?;
    let n = std::process::id() % 1000 * 10 + k;
    let mut robot_args = "--cmd-type twist-stamped".to_string();
    if s.delay > 0.0 {
        robot_args += &format!(" --delay {}", s.delay);
    }
    let mut cmd = match link {
        Some(l) => {
            let mut c = Command::new("ip");
            c.args(["netns", "exec", &l.a]).arg(&exe);
            c
        }
        None => Command::new(&exe),
    };
    cmd.arg("demo")
        .arg(&a.scenario)
        .arg("--out")
        .arg(&dir)
        .args(["--ros2", "--fleet", &format!("bench-ros2-{n}")])
        .args(["--domain-id", &(100 + n % 100).to_string()])
        .arg("--bridge-args=--cmd-type twist-stamped")
        .arg(format!("--robot-args={robot_args}"));
    if let Some(l) = link {
        cmd.args(["--robot-netns", &l.b]);
    }
    let out = cmd.output()?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    let mut ages_ms = Vec::new();
    for e in std::fs::read_dir(dir.join("ros2"))?.flatten() {
        if e.path().extension().is_some_and(|x| x == "json") {
            let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(e.path())?)?;
            if let Some(a) = v["ages_ms"].as_array() {
                ages_ms.extend(a.iter().filter_map(|x| x.as_f64()));
            }
        }
    }
    ages_ms.sort_by(f64::total_cmp);
    Ok(Measured {
        finished: stdout.contains("run Finished"),
        holds: number_after(&stdout, "holds ").unwrap_or(f64::NAN),
        ages_ms,
    })
}

pub(crate) fn run(a: BenchRos2Args) -> Outcome {
    let fail = |e: anyhow::Error| (Exit::Input, e);
    if !Path::new(&a.scenario).exists() {
        return Err(fail(anyhow::anyhow!(
            "{}: no such scenario",
            a.scenario.display()
        )));
    }
    let header = [
        "link",
        "runs finished",
        "commands",
        "p50 ms",
        "p99 ms",
        "max ms",
        "holds",
    ];
    let mut rows: Vec<Vec<String>> = Vec::new();
    for s in &SETUPS {
        let mut measured = Vec::new();
        let mut skipped = None;
        for k in 0..a.runs {
            eprintln!("bench ros2: {} run {} of {}", s.label, k + 1, a.runs);
            let link = if s.netns {
                match NetnsPair::new(std::process::id() % 1000 * 10 + 100 + k) {
                    Ok(l) => {
                        if s.loss > 0 {
                            l.loss(s.loss).map_err(|e| fail(e.into()))?;
                        }
                        Some(l)
                    }
                    Err(e) => {
                        skipped = Some(format!(
                            "no network namespaces (root, iproute2, nftables): {e}"
                        ));
                        break;
                    }
                }
            } else {
                None
            };
            measured.push(one_run(&a, s, k, link.as_ref()).map_err(fail)?);
        }
        if let Some(why) = skipped {
            eprintln!("bench ros2: {}: skipped: {why}", s.label);
            let mut row = vec![s.label.to_string(), "skipped".into()];
            row.resize(header.len(), String::new());
            rows.push(row);
            continue;
        }
        let stat = |f: &dyn Fn(&Measured) -> f64| median(measured.iter().map(f).collect());
        rows.push(vec![
            s.label.to_string(),
            format!(
                "{} of {}",
                measured.iter().filter(|m| m.finished).count(),
                measured.len()
            ),
            format!("{:.0}", stat(&|m| m.ages_ms.len() as f64)),
            format!("{:.2}", stat(&|m| percentile(&m.ages_ms, 0.5))),
            format!("{:.2}", stat(&|m| percentile(&m.ages_ms, 0.99))),
            format!(
                "{:.2}",
                stat(&|m| m.ages_ms.last().copied().unwrap_or(f64::NAN))
            ),
            format!("{:.0}", stat(&|m| m.holds)),
        ]);
    }
    println!(
        "ros2 benchmark: {}; {} runs per link; command age when the robot's node takes it, from the executor's send stamp (medians over the runs)",
        a.scenario.display(),
        a.runs
    );
    if a.markdown {
        println!("| {} |", header.join(" | "));
        println!("|{}|", vec!["---"; header.len()].join("|"));
        for r in &rows {
            println!("| {} |", r.join(" | "));
        }
    } else {
        let widths: Vec<usize> = (0..header.len())
            .map(|c| {
                rows.iter()
                    .map(|r| r[c].len())
                    .chain([header[c].len()])
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        let line = |cells: Vec<&str>| {
            cells
                .iter()
                .zip(&widths)
                .map(|(c, w)| format!("{c:<w$}"))
                .collect::<Vec<_>>()
                .join("  ")
        };
        println!("{}", line(header.to_vec()));
        for r in &rows {
            println!("{}", line(r.iter().map(String::as_str).collect()));
        }
    }
    Ok(())
}
