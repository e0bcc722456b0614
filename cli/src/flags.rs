//! Checks of command-line values shared by the subcommands, and the progress bar.

use paracord_shared::limits::Range;

pub(crate) use paracord_executor::latency::tables::table;

/// `x` when it is finite and inside `range`: the range of flag `--name`.
pub(crate) fn in_range(name: &str, x: f64, range: Range, unit: &str) -> anyhow::Result<f64> {
    anyhow::ensure!(
        range.contains(x),
        "--{name} must be a finite number in {range}{unit}, got {}",
        paracord_planner::scenario::number(x)
    );
    Ok(x)
}

/// `x` when it is in `min..=max`: the range of flag `--name`.
pub(crate) fn count_in<T: Copy + PartialOrd + std::fmt::Display>(
    name: &str,
    x: T,
    min: T,
    max: T,
) -> anyhow::Result<T> {
    anyhow::ensure!(
        min <= x && x <= max,
        "--{name} must be an integer from {min} to {max}, got {x}"
    );
    Ok(x)
}

/// Every count in a comma-separated list flag, and at least one.
pub(crate) fn counts_in(name: &str, xs: &[usize], min: usize, max: usize) -> anyhow::Result<()> {
    anyhow::ensure!(!xs.is_empty(), "--{name} needs at least one value");
    for &x in xs {
        count_in(name, x, min, max)?;
    }
    Ok(())
}

pub(crate) fn progress_bar(total: u64) -> indicatif::ProgressBar {
    indicatif::ProgressBar::new(total).with_style(
        indicatif::ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    )
}

pub(crate) fn fmt_opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "-".to_string(), |x| format!("{x:.digits$}"))
}

/// Writes `text` to `path` atomically, creating its directory first.
pub(crate) fn write_output(path: &std::path::Path, text: &str) -> anyhow::Result<()> {
    use anyhow::Context as _;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    paracord_planner::export::write_atomic(path, text)
        .with_context(|| format!("cannot write {}", path.display()))
}

/// Prints `rows` under `header`: as Markdown (for BENCHMARKS.md), or as a table whose
/// first `left` columns are aligned left and the rest right.
pub(crate) fn print_table(header: &[&str], rows: &[Vec<String>], markdown: bool, left: usize) {
    if markdown {
        println!("| {} |", header.join(" | "));
        println!("|{}", "---|".repeat(header.len()));
        for r in rows {
            println!("| {} |", r.join(" | "));
        }
    } else {
        let mut t = table(header, left);
        for r in rows {
            t.add_row(r.clone());
        }
        println!("{t}");
    }
}
