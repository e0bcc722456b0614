//! The floor: raw iceoryx2 ping-pong between two processes, busy-polled or woken by a
//! WaitSet, back to back or paced at the control rate.

use super::ping as floor;
use super::*;

/// The floor's measurements.
#[derive(Clone, Debug, Serialize)]
pub struct FloorResult {
    /// How the peer waited.
    pub wake: Wake,
    /// Pings sent at this rate, Hz (like the executor's cycles), or back to back.
    pub paced_hz: Option<f64>,
    /// One way, send stamp to the peer's receive stamp.
    pub one_way: Summary,
    /// Round trip.
    pub round_trip: Summary,
}

/// Runs the floor with `samples` pings (and a warm-up), spawning `exe` as the peer. With
/// `paced_hz` the pings go at that rate, each at an absolute deadline as the executor's
/// cycles do, so the floor meets the same background noise as a delivery run of the same
/// length; otherwise back to back.
pub fn floor(
    exe: &Path,
    wake: Wake,
    samples: usize,
    tag: &str,
    paced_hz: Option<f64>,
) -> Result<FloorResult, BenchError> {
    let dir = tempfile::tempdir().map_err(fail("cannot make a temporary directory"))?;
    let ready = dir.path().join("ready");
    let peer = Peer::spawn(
        exe,
        &[
            "bench".into(),
            "latency-peer".into(),
            "floor".into(),
            "--tag".into(),
            tag.into(),
            "--wake".into(),
            wake.name().into(),
            "--ready".into(),
            ready.display().to_string(),
        ],
    )?;
    wait_for(&ready, Duration::from_secs(10))?;
    // The same CPU every run (the delivery runs leave this thread pinned to CPU 0).
    let _ = apply_rt(&RtSettings {
        cpu: Some(0),
        ..RtSettings::default()
    });
    let ends = floor::open(tag, "ping", "pong")?;
    let notify = wake == Wake::WaitSet;
    let (mut one, mut rtt) = (histogram(), histogram());
    let warm = match paced_hz {
        Some(hz) => (hz as usize).clamp(10, 1000),
        None => samples / 10 + 100,
    };
    let period_ns = paced_hz.map(|hz| (1e9 / hz) as u64);
    let mut deadline = monotonic_ns();
    let mut seq = 0u64;
    // One ping-pong: the send stamp, the peer's receive stamp and the pong's arrival.
    let mut exchange = || -> Result<(u64, u64, u64), BenchError> {
        seq += 1;
        let k = seq;
        let t0 = monotonic_ns();
        let mut sp = Setpoint::hold(0);
        sp.seq = k;
        sp.send_time_ns = t0;
        floor::send(&ends, sp, notify);
        // A pong for this ping (older ones, should any be late, are skipped).
        let pong = loop {
            match floor::receive(&ends, Duration::from_secs(5)) {
                Some(p) if p.seq == k => break p,
                Some(_) => continue,
                None => return Err(BenchError::NoPong(k)),
            }
        };
        Ok((t0, pong.plan_time as u64, monotonic_ns()))
    };
    for k in 1..=warm + samples {
        if let Some(p) = period_ns {
            deadline += p;
            MonotonicClock.sleep_until(deadline);
            // The executor's caches are warm when it sends (it has just run its control
            // step); so are ours after one unmeasured exchange.
            exchange()?;
        }
        let (t0, got, t1) = exchange()?;
        if k > warm {
            let _ = one.record(got.saturating_sub(t0).max(1));
            let _ = rtt.record(t1.saturating_sub(t0).max(1));
        }
    }
    let mut bye = Setpoint::hold(0);
    bye.seq = u64::MAX;
    floor::send(&ends, bye, notify);
    peer.finish(Duration::from_secs(5))?;
    drop(ends);
    let _ = crate::transport::remove_fleet(&format!("floor-{tag}"));
    Ok(FloorResult {
        wake,
        paced_hz,
        one_way: Summary::of(&one),
        round_trip: Summary::of(&rtt),
    })
}

/// The floor's peer: answers every ping with a pong carrying its receive stamp (in
/// `plan_time`, ns) until the ping with sequence number `u64::MAX`.
pub fn floor_peer(tag: &str, wake: Wake, ready: &Path) -> Result<(), BenchError> {
    let _ = apply_rt(&RtSettings {
        cpu: Some(1),
        ..RtSettings::default()
    });
    let ends = floor::open(tag, "pong", "ping")?;
    std::fs::write(ready, b"ready").map_err(fail("cannot signal readiness"))?;
    let notify = wake == Wake::WaitSet;
    floor::serve(&ends, wake, |mut sp| {
        let t = monotonic_ns();
        if sp.seq == u64::MAX {
            return false;
        }
        sp.plan_time = t as f64;
        floor::send(&ends, sp, notify);
        true
    })
}
