//! `paracord cell`: check a cell (a fleet on a route map) and its missions, print its
//! routes and draw its map.

use std::path::PathBuf;

use clap::Args;
use paracord_executor::exit::Exit;
use paracord_planner::io::cell::Cell;
use paracord_planner::io::missions;

use crate::flags::print_table;
use crate::Outcome;

#[derive(Args)]
pub(crate) struct CellArgs {
    /// The cell's scenario file (with map = "FILE.map.toml" and a start station per robot).
    scenario: PathBuf,
    /// A missions file to check against the cell (`[[mission]]` tables of at, robot, to).
    #[arg(long)]
    missions: Option<PathBuf>,
    /// Directory the map figure (cell-NAME.svg and .png) is written into.
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Print the route table as Markdown.
    #[arg(long)]
    markdown: bool,
    /// Write a random stream of this many missions for the cell into --write (the robots
    /// take turns; each is sent to a station no other robot is bound for, so all can be
    /// completed), then check it as --missions would.
    #[arg(
        long,
        value_name = "N",
        requires = "write",
        conflicts_with = "missions"
    )]
    stream: Option<usize>,
    /// The span of the stream's posting times, s.
    #[arg(long, default_value_t = 300.0, requires = "stream")]
    span: f64,
    /// The stream's seed.
    #[arg(long, default_value_t = 1, requires = "stream")]
    seed: u64,
    /// The missions file --stream writes.
    #[arg(long, value_name = "FILE", requires = "stream")]
    write: Option<PathBuf>,
}

pub(crate) fn run(args: CellArgs) -> Outcome {
    let cell = Cell::load(&args.scenario).map_err(|e| (Exit::Input, e.into()))?;
    let map = &cell.map;
    let stations = map.stations();
    let one_way = map
        .lanes
        .iter()
        .filter(|l| !map.lanes.iter().any(|o| o.from == l.to && o.to == l.from))
        .count();
    println!(
        "cell {} ({}): {} robots on the route map {} ({}: {} nodes, {} of them stations; {} lanes, \
         {one_way} of them one way; corner radius {} m)",
        cell.name,
        args.scenario.display(),
        cell.vehicles.len(),
        map.name,
        map.file.display(),
        map.nodes.len(),
        stations.len(),
        map.lanes.len(),
        map.corner_radius
    );
    let starts: Vec<String> = cell
        .vehicles
        .iter()
        .zip(&cell.starts)
        .map(|(v, &s)| format!("{} at {}", v.name, map.nodes[s].name))
        .collect();
    println!("robots: {}", starts.join(", "));
    println!(
        "a parked robot keeps {:.3} m from every route that neither starts nor ends at its station",
        cell.parking_clearance()
    );
    let mut header = vec!["from \\ to".to_string()];
    header.extend(stations.iter().map(|&s| map.nodes[s].name.clone()));
    let mut rows = Vec::new();
    let mut longest = (0.0, 0, 0);
    for &a in &stations {
        let mut row = vec![map.nodes[a].name.clone()];
        for &b in &stations {
            row.push(if a == b {
                "-".into()
            } else {
                // The map's check found every route between stations.
                let len = map.route(a, b).map(|r| r.path.length()).unwrap_or(f64::NAN);
                if len > longest.0 {
                    longest = (len, a, b);
                }
                format!("{len:.2}")
            });
        }
        rows.push(row);
    }
    println!(
        "\nroutes between stations, m (the longest {:.2} m, from {} to {}):",
        longest.0, map.nodes[longest.1].name, map.nodes[longest.2].name
    );
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    print_table(&header, &rows, args.markdown, 1);
    if let (Some(n), Some(file)) = (args.stream, &args.write) {
        crate::flags::count_in("stream", n, 1, missions::MAX_MISSIONS)
            .map_err(|e| (Exit::Input, e))?;
        crate::flags::in_range("span", args.span, paracord_shared::limits::MAKESPAN, " s")
            .map_err(|e| (Exit::Input, e))?;
        let ms = missions::generate(&cell, n, args.span, args.seed);
        let header = format!(
            "{} missions over {} s for the robots of {} (`paracord cell {} --stream {n} --span {} \
             --seed {}`): each robot sent to a station no other robot is bound for.",
            ms.len(),
            args.span,
            cell.name,
            args.scenario.display(),
            args.span,
            args.seed
        );
        let text = missions::to_toml(&cell, &ms, &header);
        crate::flags::write_output(file, &text).map_err(|e| (Exit::Input, e))?;
        eprintln!("wrote {}", file.display());
        missions::load(file, &cell).map_err(|e| (Exit::Input, e.into()))?;
        summarise_missions(&cell, &ms);
    }
    if let Some(file) = &args.missions {
        let ms = missions::load(file, &cell).map_err(|e| (Exit::Input, e.into()))?;
        summarise_missions(&cell, &ms);
    }
    std::fs::create_dir_all(&args.out).map_err(|e| {
        (
            Exit::Input,
            anyhow::anyhow!("--out: cannot create {}: {e}", args.out.display()),
        )
    })?;
    let files = paracord_planner::figures::cell::write(&args.out, &cell)
        .map_err(|e| (Exit::Input, e.into()))?;
    let names: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
    eprintln!("wrote {}", names.join(", "));
    Ok(())
}

/// Prints how many missions each robot has, when they are posted, and how long their
/// routes are (each from where the robot's previous mission left it).
fn summarise_missions(cell: &Cell, ms: &[missions::Mission]) {
    let map = &cell.map;
    let mut at = cell.starts.clone();
    let mut counts = vec![0usize; cell.vehicles.len()];
    let mut lengths = Vec::with_capacity(ms.len());
    let mut stays = 0;
    for m in ms {
        counts[m.robot] += 1;
        if at[m.robot] == m.to {
            stays += 1;
            continue;
        }
        if let Ok(r) = map.route(at[m.robot], m.to) {
            lengths.push(r.path.length());
        }
        at[m.robot] = m.to;
    }
    lengths.sort_by(f64::total_cmp);
    let per: Vec<String> = cell
        .vehicles
        .iter()
        .zip(&counts)
        .map(|(v, c)| format!("{} {c}", v.name))
        .collect();
    let (first, last) = (ms[0].at, ms[ms.len() - 1].at);
    println!(
        "\nmissions: {} ({}), posted from {first:.1} s to {last:.1} s",
        ms.len(),
        per.join(", ")
    );
    if let (Some(lo), Some(hi)) = (lengths.first(), lengths.last()) {
        println!(
            "their routes, each from where the robot's previous mission ends: {lo:.2} to {hi:.2} m, \
             median {:.2} m",
            lengths[lengths.len() / 2]
        );
    }
    if stays > 0 {
        println!("{stays} missions send a robot where it already is (done at once)");
    }
}
