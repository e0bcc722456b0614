//! Helpers for paracord's cross-process tests: find and run the binaries, read what they
//! write back into the shared crate's types, and check it independently of the planner.

use std::io::Read;
use std::os::unix::process::CommandExt;
use std::path::{Path as FsPath, PathBuf};
use std::process::{Child, Command, ExitStatus, Output, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};

use paracord_shared::footprint::Footprint;
use paracord_shared::geometry::vec2;
use paracord_shared::path::{Path, PathBuilder};
use serde::Deserialize;

pub mod golden;

/// The workspace root.
pub fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The directory of this build profile's binaries: `target/<profile>`.
pub fn bin_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    // target/<profile>/deps/<test> -> target/<profile>
    exe.parent()
        .and_then(|d| d.parent())
        .expect("target dir")
        .to_path_buf()
}

/// Newest modification time of any file below `dir`.
fn newest(dir: &std::path::Path) -> Option<std::time::SystemTime> {
    let mut best = None;
    for e in std::fs::read_dir(dir).ok()?.flatten() {
        let p = e.path();
        let t = if p.is_dir() {
            newest(&p)
        } else {
            e.metadata().and_then(|m| m.modified()).ok()
        };
        best = best.max(t);
    }
    best
}

/// The workspace's crates the binaries are built from (`paracord` from the CLI, the
/// planner, the executor and the shared crate; `paracord-exec` and `paracord-sim` from
/// the executor; the ROS 2 binaries from `ros2`): every member but this one, which
/// builds no binary (`tests/Cargo.toml` has no `[[bin]]` and there is no `tests/src/bin`;
/// a unit test below keeps it so).
const BINARY_CRATES: [&str; 5] = ["shared", "planner", "cli", "executor", "ros2"];

/// The modification time of `path` (a file), if it exists.
fn modified(path: &FsPath) -> Option<std::time::SystemTime> {
    std::fs::metadata(path).and_then(|m| m.modified()).ok()
}

/// True when every binary in `bins` (in `bins_dir`) exists and is newer than every source
/// and manifest under `root` it is built from: each of [`BINARY_CRATES`]'s `src` and
/// `Cargo.toml`, the workspace's `Cargo.toml` (its dependencies and profiles) and
/// `Cargo.lock`.
fn fresh_in(root: &FsPath, bins_dir: &FsPath, bins: &[&str]) -> bool {
    let mut sources = Vec::new();
    for c in BINARY_CRATES {
        sources.push(newest(&root.join(c).join("src")));
        sources.push(modified(&root.join(c).join("Cargo.toml")));
    }
    sources.push(modified(&root.join("Cargo.toml")));
    sources.push(modified(&root.join("Cargo.lock")));
    let newest_source = sources.into_iter().flatten().max();
    bins.iter().all(|b| {
        let built = modified(&bins_dir.join(b));
        matches!((built, newest_source), (Some(b), Some(s)) if b > s)
    })
}

/// True when every binary in `bins` exists and is newer than every source and manifest of
/// the crates it is built from ([`fresh_in`] of this workspace and build profile; then
/// `cargo test --workspace` has just built it, and a `cargo build` from here would only
/// rebuild dependencies for another feature set).
fn fresh(bins: &[&str]) -> bool {
    fresh_in(&workspace(), &bin_dir(), bins)
}

/// Runs `cargo build --quiet ARGS` from the workspace root in this build profile.
fn cargo_build(args: &[&str], what: &str) {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.current_dir(workspace())
        .args(["build", "--quiet"])
        .args(args);
    // `cargo test` builds the binaries with the test profile; building them with the same
    // profile makes this a no-op instead of a second build of every dependency.
    if bin_dir().file_name().is_some_and(|n| n == "release") {
        cmd.arg("--release");
    } else {
        cmd.args(["--profile", "test"]);
    }
    let status = cmd.status().expect("run cargo build");
    assert!(status.success(), "cargo build of {what} failed");
}

/// The `paracord` binary of this build profile, rebuilt once per test process so that a
/// test never runs a stale binary (a no-op when `cargo test --workspace` built it).
pub fn paracord_bin() -> PathBuf {
    static BIN: OnceLock<PathBuf> = OnceLock::new();
    BIN.get_or_init(|| {
        if !fresh(&["paracord"]) {
            cargo_build(
                &["-p", "paracord-cli", "--bin", "paracord"],
                "the paracord binary",
            );
        }
        bin_dir().join("paracord")
    })
    .clone()
}

/// The directory holding `paracord-exec` and `paracord-sim` of this build profile, built
/// once per test process (next to `paracord`, where `paracord demo` looks for them).
fn executor_bins() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        if !fresh(&["paracord-exec", "paracord-sim"]) {
            cargo_build(
                &["-p", "paracord-executor", "--bins"],
                "the executor binaries",
            );
        }
        bin_dir()
    })
}

/// The directory holding `paracord-ros2` (the bridge) and `paracord-ros2-sim` of this
/// build profile, built once per test process (next to `paracord`, where `paracord demo
/// --ros2` looks for them).
pub fn ros2_bins() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        if !fresh(&["paracord-ros2", "paracord-ros2-sim", "paracord-exec"]) {
            cargo_build(
                &["-p", "paracord-ros2", "-p", "paracord-executor", "--bins"],
                "the ROS 2 bridge and simulated robot",
            );
        }
        bin_dir()
    })
}

/// The `paracord-exec` binary of this build profile (built once per test process).
pub fn exec_bin() -> PathBuf {
    executor_bins().join("paracord-exec")
}

/// The `paracord-sim` binary of this build profile (built once per test process).
pub fn sim_bin() -> PathBuf {
    executor_bins().join("paracord-sim")
}

/// Runs `paracord` with `args` from the workspace root.
pub fn paracord(args: &[&str]) -> Output {
    Command::new(paracord_bin())
        .current_dir(workspace())
        .args(args)
        .output()
        .expect("run paracord")
}

/// The executor crate's example `name` (`executor/examples/NAME.rs`) of this build
/// profile, built once per test process unless it is newer than its source and its
/// crates' (`cargo test` builds the examples; a `cargo build` of one example alone would
/// rebuild dependencies for its own feature set).
pub fn example_bin(name: &str) -> PathBuf {
    static BUILT: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let mut built = BUILT.lock().unwrap_or_else(|p| p.into_inner());
    let examples = bin_dir().join("examples");
    let source = workspace()
        .join("executor/examples")
        .join(format!("{name}.rs"));
    let fresh = fresh_in(&workspace(), &examples, &[name])
        && matches!(
            (modified(&examples.join(name)), modified(&source)),
            (Some(b), Some(s)) if b > s
        );
    if !fresh && !built.iter().any(|b| b == name) {
        cargo_build(
            &["-p", "paracord-executor", "--example", name],
            &format!("the example {name}"),
        );
        built.push(name.to_string());
    }
    bin_dir().join("examples").join(name)
}

/// `paracord plan SCENARIO --no-figures -q` into a new temporary directory; panics (with
/// the planner's stderr) when planning fails.
pub fn plan(scenario: &str) -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("temporary directory");
    let out = paracord(&[
        "plan",
        scenario,
        "--out",
        dir.path().to_str().expect("a UTF-8 temporary path"),
        "--no-figures",
        "-q",
    ]);
    assert!(
        out.status.success(),
        "paracord plan {scenario} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    dir
}

/// The scenario files shipped in `config/`.
pub fn shipped_scenarios() -> Vec<PathBuf> {
    toml_files("config")
}

/// The `.toml` files of the workspace folder `dir` (not below it), sorted.
pub fn toml_files(dir: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(workspace().join(dir))
        .unwrap_or_else(|e| panic!("{dir}: {e}"))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    v.sort();
    v
}

/// `schedule.json` as written by `paracord plan`.
#[derive(Debug, Deserialize)]
pub struct ScheduleFile {
    /// Scenario name.
    pub scenario: String,
    /// Trajectory period.
    pub dt: f64,
    /// Robots.
    pub robots: Vec<RobotOut>,
    /// Knots of the coordination path in time.
    pub knots: Vec<Knot>,
    /// Metrics.
    pub metrics: Metrics,
    /// Planner parameters.
    pub planner: PlannerOut,
}

/// A robot in `schedule.json`.
#[derive(Debug, Deserialize)]
pub struct RobotOut {
    /// Name.
    pub name: String,
    /// Top speed.
    pub max_speed: f64,
    /// Acceleration limit speeding up (none: `null`).
    pub max_accel: Option<f64>,
    /// Acceleration limit slowing down (none: `null`).
    pub max_decel: Option<f64>,
    /// Path length.
    pub path_length: f64,
    /// Body-frame polygon.
    pub footprint: Vec<[f64; 2]>,
    /// Segments.
    pub path: Vec<SegmentOut>,
}

/// A path segment in `schedule.json`.
#[derive(Debug, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum SegmentOut {
    /// A line.
    Line {
        /// Start point.
        start: [f64; 2],
        /// Heading, rad.
        heading: f64,
        /// Length.
        length: f64,
    },
    /// An arc.
    Arc {
        /// Centre.
        center: [f64; 2],
        /// Radius.
        radius: f64,
        /// Angle of the start point from the centre.
        start_angle: f64,
        /// Signed turn.
        turn: f64,
    },
}

/// A knot: where each robot is, and its velocity and constant acceleration until the next.
#[derive(Debug, Deserialize)]
pub struct Knot {
    /// Time.
    pub t: f64,
    /// One arc length per robot.
    pub s: Vec<f64>,
    /// One velocity per robot.
    pub v: Vec<f64>,
    /// One acceleration per robot.
    pub a: Vec<f64>,
}

impl ScheduleFile {
    /// Robot `i`'s position, velocity and acceleration at `t` (at rest at the end).
    pub fn at(&self, i: usize, t: f64) -> (f64, f64, f64) {
        let last = self.knots.last().expect("knots");
        if t >= last.t {
            return (last.s[i], 0.0, 0.0);
        }
        let k = self.knots.partition_point(|k| k.t <= t).max(1) - 1;
        let (knot, tau) = (&self.knots[k], t - self.knots[k].t);
        let (v, a) = (knot.v[i], knot.a[i]);
        (knot.s[i] + v * tau + 0.5 * a * tau * tau, v + a * tau, a)
    }
}

/// Metrics block.
#[derive(Debug, Deserialize)]
pub struct Metrics {
    /// Makespan.
    pub makespan: f64,
    /// Makespan of the plan that jumps.
    pub jump_makespan: f64,
    /// Motion cost.
    pub motion_cost: f64,
    /// Safety cost.
    pub safety_cost: f64,
    /// Max potential.
    pub max_potential: f64,
    /// Min clearance.
    pub min_clearance: f64,
}

/// Planner block.
#[derive(Debug, Deserialize)]
pub struct PlannerOut {
    /// Step.
    pub step: f64,
    /// Margin.
    pub margin: f64,
    /// Whether reversing was allowed.
    pub allow_reverse: bool,
}

/// Reads a schedule file.
pub fn read_schedule(path: &FsPath) -> ScheduleFile {
    let text =
        std::fs::read_to_string(path).unwrap_or_else(|e| panic!("read {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("parse {}: {e}", path.display()))
}

impl RobotOut {
    /// Rebuilds the path from its segments.
    pub fn rebuild_path(&self) -> Path {
        let start = match self.path[0] {
            SegmentOut::Line { start, heading, .. } => (vec2(start[0], start[1]), heading),
            SegmentOut::Arc {
                center,
                radius,
                start_angle,
                turn,
            } => {
                let p = vec2(
                    center[0] + radius * start_angle.cos(),
                    center[1] + radius * start_angle.sin(),
                );
                (p, start_angle + turn.signum() * std::f64::consts::FRAC_PI_2)
            }
        };
        let mut b = PathBuilder::new(start.0, start.1);
        for seg in &self.path {
            b = match *seg {
                SegmentOut::Line { length, .. } => b.line(length),
                SegmentOut::Arc { radius, turn, .. } => b.arc(radius, turn),
            }
            .expect("valid segment");
        }
        b.build().expect("valid path")
    }

    /// Rebuilds the footprint polygon.
    pub fn rebuild_footprint(&self) -> Footprint {
        let pts: Vec<_> = self.footprint.iter().map(|p| vec2(p[0], p[1])).collect();
        Footprint::polygon(&pts).expect("valid footprint")
    }
}

/// Output of a child process's pipe, read by a thread as it comes.
struct Capture {
    text: Arc<Mutex<Vec<u8>>>,
    eof: Arc<AtomicBool>,
}

impl Capture {
    fn start<R: Read + Send + 'static>(mut pipe: R) -> Capture {
        let text = Arc::new(Mutex::new(Vec::new()));
        let eof = Arc::new(AtomicBool::new(false));
        let (t, e) = (Arc::clone(&text), Arc::clone(&eof));
        std::thread::spawn(move || {
            let mut buf = [0u8; 4096];
            loop {
                match pipe.read(&mut buf) {
                    Ok(0) | Err(_) => break,
                    Ok(n) => t
                        .lock()
                        .unwrap_or_else(|p| p.into_inner())
                        .extend_from_slice(&buf[..n]),
                }
            }
            e.store(true, Ordering::SeqCst);
        });
        Capture { text, eof }
    }

    fn text(&self) -> String {
        let t = self.text.lock().unwrap_or_else(|p| p.into_inner());
        String::from_utf8_lossy(&t).into_owned()
    }
}

/// A process a test started, in its own process group, with stdout and stderr captured.
///
/// Dropping it (also when the test panics) ends the whole group: SIGTERM, up to 3 s to
/// exit, then SIGKILL; the process is always reaped, so nothing a test starts outlives it.
pub struct Proc {
    name: String,
    /// The fleet of its `--fleet` flag, if any: removed from shared memory when the last
    /// process of it is dropped.
    fleet: Option<String>,
    child: Child,
    status: Option<ExitStatus>,
    stdout: Capture,
    stderr: Capture,
}

impl Proc {
    /// Starts `cmd` (stdin null, stdout and stderr piped) from the workspace root;
    /// `name` labels it in messages.
    pub fn spawn(name: &str, mut cmd: Command) -> Proc {
        cmd.current_dir(workspace())
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .process_group(0);
        let mut child = cmd
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {name}: {e}"));
        let stdout = Capture::start(child.stdout.take().expect("piped stdout"));
        let stderr = Capture::start(child.stderr.take().expect("piped stderr"));
        let args: Vec<String> = cmd
            .get_args()
            .map(|a| a.to_string_lossy().into_owned())
            .collect();
        let fleet = args
            .iter()
            .position(|a| a == "--fleet")
            .and_then(|i| args.get(i + 1).cloned());
        Proc {
            name: name.to_string(),
            fleet,
            child,
            status: None,
            stdout,
            stderr,
        }
    }

    /// `paracord ARGS`.
    pub fn paracord(name: &str, args: &[&str]) -> Proc {
        let mut cmd = Command::new(paracord_bin());
        cmd.args(args);
        Proc::spawn(name, cmd)
    }

    /// `paracord-exec ARGS`.
    pub fn exec(name: &str, args: &[&str]) -> Proc {
        let mut cmd = Command::new(exec_bin());
        cmd.args(args);
        Proc::spawn(name, cmd)
    }

    /// `paracord-sim ARGS`.
    pub fn sim(name: &str, args: &[&str]) -> Proc {
        let mut cmd = Command::new(sim_bin());
        cmd.args(args);
        Proc::spawn(name, cmd)
    }

    /// The label given at start.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The process id.
    pub fn id(&self) -> u32 {
        self.child.id()
    }

    /// Sends `sig` to the process (not its group); nothing once it has been reaped.
    pub fn signal(&self, sig: libc::c_int) {
        if self.status.is_none() {
            // SAFETY: kill with the pid of our own child, which has not been reaped yet.
            unsafe { libc::kill(self.child.id() as libc::pid_t, sig) };
        }
    }

    /// SIGKILL, then reap; returns the exit status.
    pub fn kill(&mut self) -> ExitStatus {
        self.signal(libc::SIGKILL);
        self.wait()
    }

    /// Waits for the process to exit and reaps it.
    pub fn wait(&mut self) -> ExitStatus {
        if let Some(st) = self.status {
            return st;
        }
        let st = self.child.wait().expect("wait for a child");
        self.status = Some(st);
        st
    }

    /// The exit status if it has exited (reaping it).
    pub fn try_wait(&mut self) -> Option<ExitStatus> {
        if self.status.is_none() {
            self.status = self.child.try_wait().expect("poll a child");
        }
        self.status
    }

    /// Waits up to `timeout` for the process to exit.
    pub fn wait_timeout(&mut self, timeout: Duration) -> Option<ExitStatus> {
        let t0 = Instant::now();
        loop {
            if let Some(st) = self.try_wait() {
                return Some(st);
            }
            if t0.elapsed() >= timeout {
                return None;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// Waits up to `timeout` for the process to exit; panics (with its stderr) if not.
    pub fn expect_exit(&mut self, timeout: Duration) -> ExitStatus {
        match self.wait_timeout(timeout) {
            Some(st) => st,
            None => panic!(
                "{} did not exit within {:.1} s; stderr so far:\n{}",
                self.name,
                timeout.as_secs_f64(),
                self.stderr()
            ),
        }
    }

    /// Waits (up to 2 s) until both pipes are closed, so that the output is complete.
    /// Call after the process (and anything that inherited its pipes) has exited.
    pub fn drain(&self) {
        let t0 = Instant::now();
        while !(self.stdout.eof.load(Ordering::SeqCst) && self.stderr.eof.load(Ordering::SeqCst))
            && t0.elapsed() < Duration::from_secs(2)
        {
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// What it wrote on stdout so far.
    pub fn stdout(&self) -> String {
        self.stdout.text()
    }

    /// What it wrote on stderr so far.
    pub fn stderr(&self) -> String {
        self.stderr.text()
    }

    fn signal_group(&self, sig: libc::c_int) {
        // SAFETY: the group was created for this child (process_group(0)); its id is the
        // child's pid, and a group id is not reused while any member lives.
        unsafe { libc::kill(-(self.child.id() as libc::pid_t), sig) };
    }

    fn group_alive(&self) -> bool {
        // SAFETY: signal 0 only checks that the group exists.
        unsafe { libc::kill(-(self.child.id() as libc::pid_t), 0) == 0 }
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        if self.try_wait().is_none() {
            // Ask politely first: every paracord process cleans its shared memory on
            // SIGTERM (and `paracord demo` ends its own children).
            self.signal_group(libc::SIGTERM);
            if self.wait_timeout(Duration::from_secs(3)).is_none() {
                self.signal_group(libc::SIGKILL);
                self.wait();
            }
        }
        // Members of the group that outlived the leader (children of a crashed demo).
        let t0 = Instant::now();
        while self.group_alive() && t0.elapsed() < Duration::from_secs(3) {
            std::thread::sleep(Duration::from_millis(10));
        }
        if self.group_alive() {
            self.signal_group(libc::SIGKILL);
        }
        // Nothing of the fleet left running: leave nothing of it in shared memory (a no-op
        // while another process of the fleet lives).
        if let Some(fleet) = &self.fleet {
            let _ = paracord_executor::transport::remove_fleet(fleet);
        }
    }
}

/// Runs `cmd` quietly; true when it succeeded.
fn quietly(cmd: &mut Command) -> bool {
    cmd.stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// Installs nftables when `nft` is missing (the ROS 2 tests across network namespaces
/// impair their link with it), as `apt-get` does on a fresh Debian or Ubuntu machine run
/// as root, once per test process. Returns whether `nft` is there now.
pub fn provision_nftables() -> bool {
    static DONE: OnceLock<bool> = OnceLock::new();
    *DONE.get_or_init(|| {
        let present = || quietly(Command::new("nft").arg("--version"));
        if present() {
            return true;
        }
        eprintln!("nft is missing: installing nftables (apt-get)");
        let install =
            || quietly(Command::new("apt-get").args(["install", "-y", "-qq", "nftables"]));
        let _ =
            install() || (quietly(Command::new("apt-get").args(["update", "-qq"])) && install());
        present()
    })
}

/// Installs Python's Eclipse Cyclone DDS binding when `import cyclonedds.domain` fails (the
/// interop test drives a robot on it), with pip, once per test process. Returns whether it
/// imports now.
pub fn provision_cyclonedds() -> bool {
    static DONE: OnceLock<bool> = OnceLock::new();
    *DONE.get_or_init(|| {
        let present = || quietly(Command::new("python3").args(["-c", "import cyclonedds.domain"]));
        if present() {
            return true;
        }
        eprintln!("Python's cyclonedds is missing: installing it (pip)");
        let _ = quietly(Command::new("python3").args([
            "-m",
            "pip",
            "install",
            "--quiet",
            "cyclonedds",
        ]));
        present()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, SystemTime};

    /// Sets the modification time of `path` to `t`.
    fn touch(path: &FsPath, t: SystemTime) {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        if !path.exists() {
            std::fs::write(path, b"").unwrap();
        }
        std::fs::File::options()
            .write(true)
            .open(path)
            .unwrap()
            .set_modified(t)
            .unwrap();
    }

    #[test]
    fn a_binary_older_than_any_source_of_its_crates_is_stale() {
        let root = tempfile::tempdir().unwrap();
        let bins = root.path().join("target/debug");
        let t0 = SystemTime::now() - Duration::from_secs(3600);
        let at = |s: u64| t0 + Duration::from_secs(s);
        let mut sources: Vec<PathBuf> = Vec::new();
        for c in BINARY_CRATES {
            sources.push(root.path().join(c).join("src/lib.rs"));
            sources.push(root.path().join(c).join("Cargo.toml"));
        }
        sources.push(root.path().join("cli/src/plan/mod.rs"));
        sources.push(root.path().join("Cargo.toml"));
        sources.push(root.path().join("Cargo.lock"));
        for s in &sources {
            touch(s, at(0));
        }
        touch(&bins.join("paracord"), at(10));
        assert!(fresh_in(root.path(), &bins, &["paracord"]));
        // Missing: stale.
        assert!(!fresh_in(
            root.path(),
            &bins,
            &["paracord", "paracord-exec"]
        ));
        // Any one source edited after the build makes it stale: the CLI's sources (which
        // this missed once) and manifests as much as the libraries'.
        for s in &sources {
            touch(s, at(20));
            assert!(
                !fresh_in(root.path(), &bins, &["paracord"]),
                "{} newer than the binary, yet fresh",
                s.strip_prefix(root.path()).unwrap().display()
            );
            touch(s, at(0));
        }
        // This crate's own files are not sources of the binaries.
        touch(&root.path().join("tests/src/lib.rs"), at(20));
        assert!(fresh_in(root.path(), &bins, &["paracord"]));
    }

    #[test]
    fn the_binaries_sources_are_every_workspace_member_but_this_binary_less_crate() {
        let manifest = std::fs::read_to_string(workspace().join("Cargo.toml")).unwrap();
        let members = manifest
            .lines()
            .find(|l| l.trim_start().starts_with("members"))
            .expect("the workspace's members");
        let members: Vec<&str> = members
            .split('"')
            .skip(1)
            .step_by(2)
            .filter(|m| *m != "tests")
            .collect();
        let mut want = BINARY_CRATES.to_vec();
        want.sort();
        let mut members = members;
        members.sort();
        assert_eq!(
            members, want,
            "a crate the binaries may be built from is not watched"
        );
        // This crate builds no binary; should it get one, its sources must be watched too.
        let own = std::fs::read_to_string(workspace().join("tests/Cargo.toml")).unwrap();
        assert!(
            !own.contains("[[bin]]"),
            "tests/Cargo.toml declares a binary"
        );
        assert!(
            !workspace().join("tests/src/bin").exists(),
            "tests/src/bin exists"
        );
        assert!(
            !workspace().join("tests/src/main.rs").exists(),
            "tests/src/main.rs exists"
        );
    }
}
