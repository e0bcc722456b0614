//! The example driver (`executor/examples/driver.rs`) as a driver author runs it: one per
//! robot against `paracord-exec` and a schedule on offer, it follows the run to the end
//! and exits by itself, successfully, when the executor says the run is over.

use std::process::Command;
use std::time::Duration;

use paracord_tests::{example_bin, plan, read_schedule, Proc};

#[test]
fn the_example_driver_follows_the_run_and_ends_with_it() {
    let bin = example_bin("driver");
    let dir = plan("config/crossing-short.toml");
    let out = dir.path().to_str().expect("a UTF-8 path");
    let sched = read_schedule(&dir.path().join("schedule.json"));
    let fleet = format!("t-example-driver-{}", std::process::id());
    let _publish = Proc::paracord("paracord publish", &["publish", out, "--fleet", &fleet]);
    let mut drivers: Vec<Proc> = sched
        .robots
        .iter()
        .map(|r| {
            let mut cmd = Command::new(&bin);
            cmd.args([&fleet, &r.name]);
            Proc::spawn(&format!("example driver {}", r.name), cmd)
        })
        .collect();
    let mut exec = Proc::exec("paracord-exec", &["--fleet", &fleet]);
    let status = exec.expect_exit(Duration::from_secs(120));
    exec.drain();
    let summary = exec.stdout();
    assert!(
        status.success(),
        "paracord-exec: {status}\n{summary}\n{}",
        exec.stderr()
    );
    assert!(summary.starts_with("run Finished"), "{summary}");
    for (d, r) in drivers.iter_mut().zip(&sched.robots) {
        let st = d.expect_exit(Duration::from_secs(10));
        d.drain();
        let said = d.stderr();
        assert!(st.success(), "{}: {st}\n{said}", d.name());
        let at: f64 = said
            .split("stopped at s = ")
            .nth(1)
            .and_then(|x| x.split_whitespace().next())
            .and_then(|x| x.parse().ok())
            .unwrap_or_else(|| panic!("{}: no end of the run said:\n{said}", d.name()));
        let length = r.path_length;
        assert!(
            (at - length).abs() < 0.05,
            "{}: ended at s = {at} m, its path is {length} m",
            d.name()
        );
    }
}
