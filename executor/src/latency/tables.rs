//! The latency benchmark's tables: medians over the runs with their range, one table per
//! measurement (floor, delivery, one driver's view, in-run floor, hold reaction, jitter).

use comfy_table::{presets, CellAlignment, Table};
use paracord_shared::stats::median;

use super::{DeliveryResult, FloorResult, Summary, Wake, OWN_POLL_EVERY};

/// A table with the given header, the first `left` columns aligned left, the rest right.
pub fn table(header: &[&str], left: usize) -> Table {
    let mut t = Table::new();
    t.load_preset(presets::NOTHING).set_header(header.to_vec());
    for (i, col) in t.column_iter_mut().enumerate() {
        col.set_cell_alignment(if i < left {
            CellAlignment::Left
        } else {
            CellAlignment::Right
        });
    }
    t
}

/// The median of `values` with their range in brackets when there is more than one.
pub fn range(values: &[f64]) -> String {
    let med = median(&mut values.to_vec()).unwrap_or(f64::NAN);
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if values.len() > 1 {
        format!("{med:.1} [{lo:.1}-{hi:.1}]")
    } else {
        format!("{med:.1}")
    }
}

/// The busy-poll floor of one run: back to back, or paced at the control rate.
fn busy_floor(run: &[FloorResult], paced: bool) -> Option<&FloorResult> {
    run.iter()
        .find(|f| f.wake == Wake::Busy && f.paced_hz.is_some() == paced)
}

/// Picks one summary of a delivery run.
type Of<'a> = &'a dyn Fn(&DeliveryResult) -> &Summary;

/// Per run, the p99 of configuration `k` (the summary `of` picks) over the one-way p99 of
/// that run's busy-poll floor, back to back or `paced`; runs without it are skipped.
fn p99_over_floor(
    floors: &[Vec<FloorResult>],
    deliveries: &[Vec<DeliveryResult>],
    k: usize,
    paced: bool,
    of: Of,
) -> Vec<f64> {
    deliveries
        .iter()
        .zip(floors)
        .filter_map(|(d, fl)| Some(of(&d[k]).p99_us / busy_floor(fl, paced)?.one_way.p99_us))
        .collect()
}

/// Per run, the p99 of configuration `k` (the summary `of` picks) over the one-way p99 of
/// the in-run floor measured during that same delivery run; runs without it are skipped.
fn p99_over_in_run(deliveries: &[Vec<DeliveryResult>], k: usize, of: Of) -> Vec<f64> {
    deliveries
        .iter()
        .filter(|d| d[k].drivers.in_run_floor.samples > 0)
        .map(|d| of(&d[k]).p99_us / d[k].drivers.in_run_floor.p99_us)
        .collect()
}

/// The p50, p99, p99.9 and max of configuration `k` (the summary `of` picks), each as the
/// median and range over the runs.
fn percentiles(deliveries: &[Vec<DeliveryResult>], k: usize, of: Of) -> [String; 4] {
    let col = |f: fn(&Summary) -> f64| {
        range(&deliveries.iter().map(|d| f(of(&d[k]))).collect::<Vec<_>>())
    };
    [
        col(|s| s.p50_us),
        col(|s| s.p99_us),
        col(|s| s.p999_us),
        col(|s| s.max_us),
    ]
}

/// The first three columns of a delivery row: transport, rate, robots.
fn config_cells(d: &DeliveryResult) -> Vec<String> {
    let c = &d.config;
    vec![
        c.transport.name().to_string(),
        c.rate_hz.to_string(),
        c.robots.to_string(),
    ]
}

/// Every value of configuration `k` over the runs.
fn pick(
    deliveries: &[Vec<DeliveryResult>],
    k: usize,
    f: &dyn Fn(&DeliveryResult) -> f64,
) -> Vec<f64> {
    deliveries.iter().map(|d| f(&d[k])).collect()
}

/// The floor table: raw iceoryx2 ping-pong, one row per wake-up mode.
pub fn floor_table(floors: &[Vec<FloorResult>]) -> Table {
    let mut t = table(
        &[
            "peer",
            "samples",
            "p50",
            "p99",
            "p99.9",
            "max",
            "round trip p50",
        ],
        1,
    );
    let paced = floors
        .first()
        .and_then(|r| busy_floor(r, true))
        .and_then(|f| f.paced_hz)
        .map_or("paced".to_string(), |hz| format!("paced {hz} Hz"));
    for (w, name) in ["busy-poll", "waitset", paced.as_str()].iter().enumerate() {
        let col = |f: &dyn Fn(&FloorResult) -> f64| {
            range(
                &floors
                    .iter()
                    .filter_map(|r| r.get(w))
                    .map(f)
                    .collect::<Vec<_>>(),
            )
        };
        let samples = floors
            .first()
            .and_then(|r| r.get(w))
            .map_or(0, |f| f.one_way.samples);
        t.add_row(vec![
            name.to_string(),
            samples.to_string(),
            col(&|f| f.one_way.p50_us),
            col(&|f| f.one_way.p99_us),
            col(&|f| f.one_way.p999_us),
            col(&|f| f.one_way.max_us),
            col(&|f| f.round_trip.p50_us),
        ]);
    }
    t
}

/// The delivery table: every robot's setpoints, against the floors of the same run.
pub fn delivery_table(floors: &[Vec<FloorResult>], deliveries: &[Vec<DeliveryResult>]) -> Table {
    let mut t = table(
        &[
            "transport",
            "Hz",
            "m",
            "samples",
            "seen",
            "p50",
            "p99",
            "p99.9",
            "max",
            "p99 / floor",
            "p99 / paced",
            "p99 / in-run",
            "last - first p50",
            "send p50/p99",
        ],
        1,
    );
    let n = deliveries.first().map_or(0, |d| d.len());
    for k in 0..n {
        let of: Of = &|d| &d.drivers.delivery;
        let [p50, p99, p999, max] = percentiles(deliveries, k, of);
        let spread = pick(deliveries, k, &|d| {
            d.drivers.last_robot.p50_us - d.drivers.first_robot.p50_us
        });
        let seen = pick(deliveries, k, &|d| {
            100.0 * d.drivers.received as f64
                / ((d.jitter.cycles + d.alarm_cycles) as f64 * d.config.robots as f64).max(1.0)
        });
        let mut row = config_cells(&deliveries[0][k]);
        row.extend([
            deliveries[0][k].drivers.delivery.samples.to_string(),
            format!("{:.1}%", median(&mut seen.clone()).unwrap_or(0.0)),
            p50,
            p99,
            p999,
            max,
            range(&p99_over_floor(floors, deliveries, k, false, of)),
            range(&p99_over_floor(floors, deliveries, k, true, of)),
            range(&p99_over_in_run(deliveries, k, of)),
            range(&spread),
            format!(
                "{:.1}/{:.1}",
                median(&mut pick(deliveries, k, &|d| d.send.p50_us)).unwrap_or(0.0),
                median(&mut pick(deliveries, k, &|d| d.send.p99_us)).unwrap_or(0.0)
            ),
        ]);
        t.add_row(row);
    }
    t
}

/// One driver's view: the cycles in which one robot was polled alone.
pub fn own_poll_table(floors: &[Vec<FloorResult>], deliveries: &[Vec<DeliveryResult>]) -> Table {
    let mut t = table(
        &[
            "transport",
            "Hz",
            "m",
            "samples",
            "p50",
            "p99",
            "p99.9",
            "max",
            "p99 / floor",
            "p99 / paced",
            "p99 / in-run",
        ],
        1,
    );
    let n = deliveries.first().map_or(0, |d| d.len());
    for k in 0..n {
        let of: Of = &|d| &d.drivers.own_poll;
        let [p50, p99, p999, max] = percentiles(deliveries, k, of);
        let mut row = config_cells(&deliveries[0][k]);
        row.extend([
            deliveries[0][k].drivers.own_poll.samples.to_string(),
            p50,
            p99,
            p999,
            max,
            range(&p99_over_floor(floors, deliveries, k, false, of)),
            range(&p99_over_floor(floors, deliveries, k, true, of)),
            range(&p99_over_in_run(deliveries, k, of)),
        ]);
        t.add_row(row);
    }
    t
}

/// The in-run floor: raw pings during each delivery run.
pub fn in_run_floor_table(deliveries: &[Vec<DeliveryResult>]) -> Table {
    let mut t = table(
        &[
            "transport",
            "Hz",
            "m",
            "samples",
            "p50",
            "p99",
            "p99.9",
            "max",
        ],
        1,
    );
    let n = deliveries.first().map_or(0, |d| d.len());
    for k in 0..n {
        let [p50, p99, p999, max] = percentiles(deliveries, k, &|d| &d.drivers.in_run_floor);
        let mut row = config_cells(&deliveries[0][k]);
        row.extend([
            deliveries[0][k].drivers.in_run_floor.samples.to_string(),
            p50,
            p99,
            p999,
            max,
        ]);
        t.add_row(row);
    }
    t
}

/// Hold reaction: a driver's fault until every driver holds, against its target.
pub fn hold_table(deliveries: &[Vec<DeliveryResult>]) -> Table {
    let mut t = table(
        &[
            "transport",
            "Hz",
            "m",
            "trials",
            "p50",
            "p99",
            "max",
            "target",
            "alarm cycles",
        ],
        1,
    );
    let n = deliveries.first().map_or(0, |d| d.len());
    for k in 0..n {
        let d0 = &deliveries[0][k];
        let delivery_p99 = median(&mut pick(deliveries, k, &|d| d.drivers.delivery.p99_us));
        let mut row = config_cells(d0);
        row.extend([
            d0.drivers.hold_reaction.samples.to_string(),
            range(&pick(deliveries, k, &|d| d.drivers.hold_reaction.p50_us)),
            range(&pick(deliveries, k, &|d| d.drivers.hold_reaction.p99_us)),
            range(&pick(deliveries, k, &|d| d.drivers.hold_reaction.max_us)),
            format!(
                "{:.0}",
                1e6 / d0.config.rate_hz + delivery_p99.unwrap_or(0.0)
            ),
            d0.alarm_cycles.to_string(),
        ]);
        t.add_row(row);
    }
    t
}

/// Loop jitter: lateness of cycle starts and the executor's cycle time.
pub fn jitter_table(deliveries: &[Vec<DeliveryResult>]) -> Table {
    let bounds: Vec<String> = super::jitter::BOUNDS_US
        .iter()
        .map(|b| format!("{b:.0}"))
        .collect();
    let histogram = format!("histogram <{}/more us (run 1)", bounds.join("/"));
    let mut t = table(
        &[
            "transport",
            "Hz",
            "m",
            "cycles",
            "min",
            "avg",
            "max",
            "overruns",
            "cycle p99",
            &histogram,
        ],
        1,
    );
    let n = deliveries.first().map_or(0, |d| d.len());
    for k in 0..n {
        let d0 = &deliveries[0][k];
        let hist: Vec<String> = d0
            .jitter
            .histogram
            .iter()
            .map(|(_, c)| c.to_string())
            .collect();
        let mut row = config_cells(d0);
        row.extend([
            d0.jitter.cycles.to_string(),
            range(&pick(deliveries, k, &|d| d.jitter.min_us)),
            range(&pick(deliveries, k, &|d| d.jitter.avg_us)),
            range(&pick(deliveries, k, &|d| d.jitter.max_us)),
            range(&pick(deliveries, k, &|d| d.overruns as f64)),
            range(&pick(deliveries, k, &|d| d.cycle.p99_us)),
            hist.join("/"),
        ]);
        t.add_row(row);
    }
    t
}

/// Prints every table of a benchmark with its explanation.
pub fn print(floors: &[Vec<FloorResult>], deliveries: &[Vec<DeliveryResult>]) {
    let runs = floors.len();
    println!("latency benchmark: {runs} runs; medians over the runs [range]; microseconds");
    if let Some(d) = deliveries.first().and_then(|d| d.first()) {
        println!("executor real-time settings: {}", d.rt.join("; "));
    }
    println!();
    println!("floor: raw iceoryx2 publish-subscribe ping-pong, Setpoint payload, one way");
    println!("{}", floor_table(floors));
    println!();
    println!("(paced: busy-poll, one ping per period at the highest rate, as long as a delivery run: the same background noise)");
    println!();
    println!("setpoint delivery: executor stamp to driver receive (all robots), and p99 over the busy-poll floor's one-way p99");
    println!("of the same run, back to back and paced, and over the in-run floor's (raw pings during this very delivery run)");
    println!("(seen: setpoints received of those sent; a driver that polls too late sees only the newer one;");
    println!(" send: the executor's time from the stamp until every setpoint and the status are written)");
    println!("{}", delivery_table(floors, deliveries));
    println!();
    println!("one driver's view: every {OWN_POLL_EVERY}th cycle one robot in turn is polled alone, as its own driver process would;");
    println!(
        "(the table above includes the single drivers' process polling the other robots first)"
    );
    println!("{}", own_poll_table(floors, deliveries));
    println!();
    println!("in-run floor: raw iceoryx2 pings from a thread of the executor's process, one per period, half a period");
    println!(
        "after the cycles, busy-polled by the drivers' process during each delivery run; one way"
    );
    println!("{}", in_run_floor_table(deliveries));
    println!();
    println!("hold reaction: robot 0's fault feedback sent to every driver holding; target: one period + transport p99");
    println!(
        "(the fault raises the link's alarm and the executor holds at once, in an extra cycle;"
    );
    println!(" alarm cycles: those the executor ran, of the trials, run 1)");
    println!("{}", hold_table(deliveries));
    println!();
    println!("loop jitter: lateness of cycle starts (cyclictest: min, avg, max), and the executor's cycle time p99");
    println!("{}", jitter_table(deliveries));
}
