//! The drivers' process of a delivery run: every robot's driver end, busy-polled, with the
//! hold-reaction trials.

use super::ping as floor;
use super::*;

/// Arguments of the drivers' process.
pub struct DriversArgs {
    /// Transport.
    pub transport: Transport,
    /// Fleet (iceoryx2 services).
    pub fleet: String,
    /// UDP base port.
    pub base_port: u16,
    /// Directory of Unix sockets.
    pub dir: PathBuf,
    /// The encoded schedule.
    pub schedule: PathBuf,
    /// The executor's rate, Hz (sets the interval between hold trials).
    pub rate_hz: f64,
    /// How long the executor runs, s.
    pub seconds: f64,
    /// Created when the driver ends are open.
    pub ready: PathBuf,
    /// Where the results go (JSON).
    pub out: PathBuf,
}

enum Trial {
    /// The next trial starts at this time, ns.
    Idle(u64),
    /// Robot 0 reported a fault at this time; which robots have received a hold since.
    Waiting {
        fault_ns: u64,
        held: u32,
        last_ns: u64,
    },
}

/// The drivers' process: every robot's driver end, busy-polled on CPU 1.
pub fn drivers_peer(a: &DriversArgs) -> Result<(), BenchError> {
    let _ = apply_rt(&RtSettings {
        cpu: Some(1),
        ..RtSettings::default()
    });
    let bytes = std::fs::read(&a.schedule).map_err(fail("cannot read the schedule"))?;
    let mut schedule = Schedule::boxed();
    schedule
        .decode_from(&bytes)
        .map_err(fail("the schedule does not decode"))?;
    let m = schedule.dim();
    let mut links: Vec<Box<dyn DriverLink>> = Vec::with_capacity(m);
    for i in 0..m {
        links.push(match endpoint(a.transport, a.base_port, &a.dir) {
            None => Box::new(
                DriverPorts::open(
                    &a.fleet,
                    schedule.names[i].as_str(),
                    i as u32,
                    paracord_shared::wire::digest(&bytes),
                )
                .map_err(fail("cannot open a driver's ports"))?,
            ),
            Some(ep) => Box::new(
                SocketDriver::open(&ep, i as u32).map_err(fail("cannot open a driver's socket"))?,
            ),
        });
    }
    let mut sims: Vec<SimRobot> = (0..m)
        .map(|i| {
            SimRobot::new(
                i as u32,
                schedule.paths[i].clone(),
                schedule.max_speeds[i],
                SimParams::default(),
            )
        })
        .collect();
    let in_run = floor::open(&a.fleet, "in-run-pong", "in-run-ping")?;
    let mut in_run_floor = histogram();
    // Called in every spin loop below, so a ping waits for no setpoint.
    let mut poll_ping = || {
        while let Ok(Some(s)) = in_run.subscriber.receive() {
            let t = monotonic_ns();
            let stamp = s.payload().send_time_ns;
            // Stamp 0: the pinger's unmeasured warm-up ping.
            if stamp > 0 {
                let _ = in_run_floor.record(t.saturating_sub(stamp).max(1));
            }
        }
    };
    std::fs::write(&a.ready, b"ready").map_err(fail("cannot signal readiness"))?;
    let (mut all, mut first, mut last, mut hold) =
        (histogram(), histogram(), histogram(), histogram());
    let t0 = monotonic_ns();
    let end = t0 + ((a.seconds + 3.0) * 1e9) as u64;
    // A trial every 25 periods, at least 0.1 s apart, after a second of warm-up.
    let gap_ns = ((25.0 / a.rate_hz).max(0.1) * 1e9) as u64;
    let mut trial = Trial::Idle(t0 + 1_000_000_000);
    let all_held = if m >= 32 { u32::MAX } else { (1u32 << m) - 1 };
    let mut faulted = false;
    let mut stopped = 0usize;
    let mut arrived: Vec<Option<(Setpoint, u64)>> = vec![None; m];
    let mut previous: Vec<(u64, u64)> = vec![(0, 0); m];
    let (mut stale_stamps, mut over_one_period) = (0u64, 0u64);
    let (mut own, mut received, mut round) = (histogram(), 0u64, 0u64);
    // The phase of each trial within the control period, from a fixed-seed generator, so
    // that faults arrive at every point of the executor's cycle.
    let period_ns = (1e9 / a.rate_hz) as u64;
    let mut phase = paracord_shared::rng::XorShift64Star::new(1);
    let mut next_phase = || phase.below(period_ns.max(1));
    loop {
        poll_ping();
        let now = monotonic_ns();
        if now > end || stopped == m {
            break;
        }
        if let Trial::Idle(at) = trial {
            if now >= at {
                faulted = true;
                let mut fb = sims[0].feedback(now);
                fb.status = DriverStatus::Fault as u32;
                let sent = monotonic_ns();
                links[0].send_feedback(fb);
                trial = Trial::Waiting {
                    fault_ns: sent,
                    held: 0,
                    last_ns: sent,
                };
            }
        }
        // Poll every robot until each has its setpoint of this cycle (or 100 us have
        // passed since the first arrived), then simulate and answer. One process stands
        // in for m independent drivers: receive times must not wait for the answers.
        arrived.iter_mut().for_each(|a| *a = None);
        let mut first_at: Option<u64> = None;
        let mut count = 0;
        // Every OWN_POLL_EVERY-th cycle, one robot in turn is polled alone first, as its own
        // driver process would, unless a hold trial is due soon (its fault must come at a
        // random phase of the cycle, not just after a setpoint arrived).
        let focus = match trial {
            Trial::Idle(at)
                if m > 1
                    && at > now + 2 * period_ns
                    && round % OWN_POLL_EVERY == OWN_POLL_EVERY - 1 =>
            {
                Some(((round / OWN_POLL_EVERY) % m as u64) as usize)
            }
            _ => None,
        };
        if let Some(f) = focus {
            let give_up = now + 2 * period_ns;
            loop {
                if let Some(sp) = links[f].newest_setpoint() {
                    let t = monotonic_ns();
                    arrived[f] = Some((sp, t));
                    first_at = Some(t);
                    count = 1;
                    break;
                }
                if monotonic_ns() > give_up {
                    break;
                }
                poll_ping();
            }
        }
        loop {
            for i in 0..m {
                if arrived[i].is_none() {
                    if let Some(sp) = links[i].newest_setpoint() {
                        let t = monotonic_ns();
                        arrived[i] = Some((sp, t));
                        first_at.get_or_insert(t);
                        count += 1;
                    }
                }
            }
            poll_ping();
            match first_at {
                None => break,
                Some(t) if count == m || monotonic_ns().saturating_sub(t) > 100_000 => break,
                Some(_) => {}
            }
        }
        if first_at.is_some() {
            round += 1;
        }
        for i in 0..m {
            let Some((sp, got)) = arrived[i] else {
                continue;
            };
            let lat = got.saturating_sub(sp.send_time_ns).max(1);
            received += 1;
            match focus {
                None => {
                    let _ = all.record(lat);
                    if i == 0 {
                        let _ = first.record(lat);
                    }
                    if i == m - 1 {
                        let _ = last.record(lat);
                    }
                }
                Some(f) if f == i => {
                    let _ = own.record(lat);
                }
                Some(_) => {}
            }
            let (prev_seq, prev_stamp) = previous[i];
            if sp.seq > prev_seq && prev_seq > 0 && sp.send_time_ns <= prev_stamp {
                stale_stamps += 1;
            }
            previous[i] = (sp.seq, sp.send_time_ns);
            if lat > period_ns {
                over_one_period += 1;
            }
            let mode = Mode::from_code(sp.mode);
            if mode == Some(Mode::Stop) {
                stopped += 1;
            }
            if let Trial::Waiting {
                fault_ns,
                held,
                last_ns,
            } = &mut trial
            {
                if mode == Some(Mode::Hold) && sp.send_time_ns > *fault_ns {
                    *held |= 1 << i;
                    *last_ns = (*last_ns).max(got);
                }
            }
            sims[i].apply(got, &sp);
            sims[i].step(got);
            let mut fb = sims[i].feedback(got);
            if i == 0 && faulted {
                fb.status = DriverStatus::Fault as u32;
            }
            links[i].send_feedback(fb);
        }
        if let Trial::Waiting {
            fault_ns,
            held,
            last_ns,
        } = trial
        {
            if held & all_held == all_held {
                let _ = hold.record(last_ns.saturating_sub(fault_ns).max(1));
                faulted = false;
                trial = Trial::Idle(last_ns + gap_ns + next_phase());
            }
        }
    }
    let side = DriverSide {
        delivery: Summary::of(&all),
        first_robot: Summary::of(&first),
        last_robot: Summary::of(&last),
        own_poll: Summary::of(&own),
        received,
        in_run_floor: Summary::of(&in_run_floor),
        hold_reaction: Summary::of(&hold),
        stale_stamps,
        over_one_period,
    };
    let text = serde_json::to_string(&side).unwrap_or_default();
    std::fs::write(&a.out, text).map_err(fail("cannot write the results"))?;
    Ok(())
}
