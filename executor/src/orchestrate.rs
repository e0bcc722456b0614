//! The child processes of `paracord demo` and `paracord hil --cross-process`: the schedule
//! offered on the fleet's service, the drivers (one `paracord-sim` per robot, or the ROS 2
//! bridge and one simulated ROS 2 robot per robot) and a `paracord-exec`, run to the end
//! and reaped, with nothing of the fleet left in shared memory afterwards.

use std::io::Read as _;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use crate::exit::Exit;
use crate::transport::{self, SchedulePublisher, TransportError};

/// Why a run of child processes could not be made or did not end well.
#[derive(Debug, thiserror::Error)]
pub enum OrchestrateError {
    /// A binary is not next to this one.
    #[error("{name} not found next to {}: build the workspace (cargo build --release)", .beside.display())]
    MissingBinary {
        /// Its name.
        name: &'static str,
        /// This program.
        beside: PathBuf,
    },
    /// A process could not be started or waited for.
    #[error("{what}")]
    Process {
        /// Which.
        what: String,
        /// Why.
        source: std::io::Error,
    },
    /// The schedule could not be offered.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// The lockstep executor ended badly.
    #[error("the lockstep executor ended with {status}: {output}")]
    Lockstep {
        /// How it ended.
        status: ExitStatus,
        /// What it printed.
        output: String,
    },
    /// The lockstep executor printed no trace hash.
    #[error("no trace hash in the executor's output: {output}")]
    NoHash {
        /// What it printed.
        output: String,
    },
}

/// A binary next to this one (`paracord-exec`, `paracord-sim`).
pub fn sibling(name: &'static str) -> Result<PathBuf, OrchestrateError> {
    let exe = std::env::current_exe().map_err(|source| OrchestrateError::Process {
        what: "cannot find this program".into(),
        source,
    })?;
    let path = exe.with_file_name(name);
    if path.exists() {
        Ok(path)
    } else {
        Err(OrchestrateError::MissingBinary { name, beside: exe })
    }
}

fn spawn(cmd: &mut Command, what: &Path) -> Result<Child, OrchestrateError> {
    cmd.stdin(Stdio::null())
        .spawn()
        .map_err(|source| OrchestrateError::Process {
            what: format!("cannot start {}", what.display()),
            source,
        })
}

/// Waits up to `grace` for every driver to end by itself (they see the executor's stop),
/// then ends the rest with `signal` and reaps them all.
fn reap(drivers: &mut [Child], grace: Duration, signal: libc::c_int) {
    let t0 = Instant::now();
    for d in drivers {
        while d.try_wait().ok().flatten().is_none() && t0.elapsed() < grace {
            std::thread::sleep(Duration::from_millis(10));
        }
        if d.try_wait().ok().flatten().is_none() {
            // SAFETY: kill with the pid of our own, not yet reaped, child.
            unsafe { libc::kill(d.id() as i32, signal) };
        }
        let _ = d.wait();
    }
}

/// Offers `bytes` on `fleet`'s schedule service while `exec` runs, then returns how it
/// ended. `interrupt` is polled: once it is set the executor gets SIGINT (and holds).
fn serve_until_done(
    offer: &SchedulePublisher,
    exec: &mut Child,
    interrupt: Option<&std::sync::atomic::AtomicBool>,
    poll: Duration,
) -> Result<ExitStatus, OrchestrateError> {
    let mut sent = false;
    loop {
        match exec.try_wait() {
            Ok(Some(st)) => return Ok(st),
            Ok(None) => {}
            Err(source) => {
                // Never leave it running under a fleet about to be removed.
                let _ = exec.kill();
                let _ = exec.wait();
                return Err(OrchestrateError::Process {
                    what: "cannot wait for the executor".into(),
                    source,
                });
            }
        }
        if !sent && interrupt.is_some_and(|s| s.load(Ordering::Relaxed)) {
            // SAFETY: kill with the pid of our own, not yet reaped, child.
            unsafe { libc::kill(exec.id() as i32, libc::SIGINT) };
            sent = true;
        }
        offer.serve();
        std::thread::sleep(poll);
    }
}

/// A driver process of a demo: a binary next to this one and its arguments, optionally
/// started through a prefix (`ip netns exec NS`: the process runs in another network
/// namespace).
#[derive(Clone, Debug, PartialEq)]
pub struct DriverProcess {
    /// The binary (`paracord-sim`, `paracord-ros2`, `paracord-ros2-sim`).
    pub program: &'static str,
    /// Its arguments.
    pub args: Vec<String>,
    /// A command that runs it (empty: run it directly).
    pub prefix: Vec<String>,
}

impl DriverProcess {
    /// One `paracord-sim` per robot of `robots` in `fleet`, each with `sim_args`.
    pub fn sims(fleet: &str, robots: &[String], sim_args: &[String]) -> Vec<DriverProcess> {
        robots
            .iter()
            .map(|name| DriverProcess {
                program: "paracord-sim",
                args: ["--fleet", fleet, "--robot", name]
                    .iter()
                    .map(|s| s.to_string())
                    .chain(sim_args.iter().cloned())
                    .collect(),
                prefix: Vec::new(),
            })
            .collect()
    }

    fn command(&self) -> Result<(Command, PathBuf), OrchestrateError> {
        let bin = sibling(self.program)?;
        let mut cmd = match self.prefix.split_first() {
            Some((first, rest)) => {
                let mut c = Command::new(first);
                c.args(rest).arg(&bin);
                c
            }
            None => Command::new(&bin),
        };
        cmd.args(&self.args);
        Ok((cmd, bin))
    }
}

/// What a demo runs.
pub struct Demo<'a> {
    /// The fleet (its services are `paracord/FLEET/...`).
    pub fleet: &'a str,
    /// The schedule's wire bytes.
    pub schedule: &'a [u8],
    /// The drivers, started in this order and, after the executor ends, given 2 s to end
    /// by themselves in this order (then SIGTERM).
    pub drivers: &'a [DriverProcess],
    /// The executor's control rate, Hz.
    pub rate_hz: f64,
    /// Where the executor writes its trace.
    pub trace: &'a Path,
    /// Where the executor records the run as MCAP (`paracord-exec --record`).
    pub record: &'a Path,
    /// How plan time runs (`paracord-exec --execution`), if not its default.
    pub execution: Option<crate::control::Execution>,
}

/// Runs a demo: the schedule on offer, the drivers and the executor in real time, until
/// the executor ends (SIGINT or SIGTERM to this process stops it, holding the robots).
/// Returns the executor's ending on the exit code table.
pub fn demo(d: &Demo) -> Result<Exit, OrchestrateError> {
    let exec_bin = sibling("paracord-exec")?;
    for p in d.drivers {
        sibling(p.program)?;
    }
    let stale = transport::clean_stale_resources(d.fleet);
    if stale > 0 {
        eprintln!("demo: removed resources of {stale} crashed processes from shared memory");
    }
    let offer = SchedulePublisher::offer(d.fleet, d.schedule)?;
    let stop = crate::runner::stop_on_signals();
    let mut drivers = Vec::new();
    let mut started = Ok(());
    for p in d.drivers {
        match p.command().and_then(|(mut cmd, bin)| spawn(&mut cmd, &bin)) {
            Ok(c) => drivers.push(c),
            Err(e) => {
                started = Err(e);
                break;
            }
        }
    }
    let status = started.and_then(|()| {
        eprintln!(
            "demo: fleet {}: executor at {} Hz and {} driver processes",
            d.fleet,
            d.rate_hz,
            drivers.len()
        );
        let mut cmd = Command::new(&exec_bin);
        cmd.args(["--fleet", d.fleet, "--rate", &d.rate_hz.to_string()])
            .arg("--trace")
            .arg(d.trace)
            .arg("--record")
            .arg(d.record);
        if let Some(e) = d.execution {
            cmd.arg("--execution").arg(e.name());
        }
        let mut exec = spawn(&mut cmd, &exec_bin)?;
        serve_until_done(&offer, &mut exec, Some(stop), Duration::from_millis(5))
    });
    // Give the drivers a moment to see the stop, then end and reap them.
    reap(&mut drivers, Duration::from_secs(2), libc::SIGTERM);
    // Nothing of the fleet runs any more: leave nothing of it in shared memory.
    drop(offer);
    let _ = transport::remove_fleet(d.fleet);
    Ok(Exit::of_child(status?))
}

/// What a cross-process lockstep run runs.
pub struct CrossProcess<'a> {
    /// The schedule's wire bytes.
    pub schedule: &'a [u8],
    /// The robots' names, one `paracord-sim --lockstep` each.
    pub robots: &'a [String],
    /// Flags for every `paracord-sim` (model and limits).
    pub sim_args: &'a [String],
    /// Control rate, Hz.
    pub rate_hz: f64,
    /// Seed of the simulated noise.
    pub seed: u64,
    /// The fault script, if any.
    pub faults: Option<&'a Path>,
    /// The executor's runtime settings file, if any (`paracord-exec --config`).
    pub config: Option<&'a Path>,
    /// How plan time runs (`paracord-exec --execution`), if not the settings' own.
    pub execution: Option<crate::control::Execution>,
}

/// Runs a lockstep case across processes (`paracord-exec --lockstep` and one
/// `paracord-sim --lockstep` per robot over iceoryx2, in a fleet of its own) and returns
/// the executor's trace hash. SIGINT or SIGTERM to this process stops the executor, which
/// holds the robots; the children are reaped and the fleet removed on every path.
pub fn cross_process(c: &CrossProcess) -> Result<u64, OrchestrateError> {
    let exec_bin = sibling("paracord-exec")?;
    let sim_bin = sibling("paracord-sim")?;
    let fleet = format!("hil-{}", std::process::id());
    transport::clean_stale_resources(&fleet);
    let offer = SchedulePublisher::offer(&fleet, c.schedule)?;
    let mut common: Vec<String> = vec![
        "--fleet".into(),
        fleet.clone(),
        "--rate".into(),
        c.rate_hz.to_string(),
        "--seed".into(),
        c.seed.to_string(),
        "--lockstep".into(),
    ];
    if let Some(f) = c.faults {
        common.push("--faults".into());
        common.push(f.display().to_string());
    }
    let mut children = Vec::new();
    let mut result = Ok(());
    for name in c.robots {
        let mut cmd = Command::new(&sim_bin);
        cmd.args(&common).args(["--robot", name]).args(c.sim_args);
        match spawn(&mut cmd, &sim_bin) {
            Ok(child) => children.push(child),
            Err(e) => {
                result = Err(e);
                break;
            }
        }
    }
    let ran = result.and_then(|()| {
        let mut cmd = Command::new(&exec_bin);
        cmd.args(&common).stdout(Stdio::piped());
        if let Some(f) = c.config {
            cmd.arg("--config").arg(f);
        }
        if let Some(e) = c.execution {
            cmd.arg("--execution").arg(e.name());
        }
        let mut exec = spawn(&mut cmd, &exec_bin)?;
        let stop = crate::runner::stop_on_signals();
        let status = serve_until_done(&offer, &mut exec, Some(stop), Duration::from_millis(2))?;
        let mut output = String::new();
        if let Some(mut out) = exec.stdout.take() {
            let _ = out.read_to_string(&mut output);
        }
        Ok((status, output))
    });
    reap(&mut children, Duration::from_secs(2), libc::SIGKILL);
    drop(offer);
    let _ = transport::remove_fleet(&fleet);
    let (status, output) = ran?;
    // A lockstep run that held to the end (2) or ran out of time (5) still hashes its
    // trace; any other ending is the executor's failure.
    if !matches!(
        Exit::of_child(status),
        Exit::Success | Exit::Stopped | Exit::TimedOut
    ) {
        return Err(OrchestrateError::Lockstep { status, output });
    }
    output
        .split_whitespace()
        .skip_while(|w| *w != "hash")
        .nth(1)
        .and_then(|h| u64::from_str_radix(h, 16).ok())
        .ok_or(OrchestrateError::NoHash { output })
}
