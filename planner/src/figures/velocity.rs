//! Velocity schedules (Fig. 15): each robot's planned speed over time, for the time-only
//! and the time + safety plans, one panel each. Speeds are constant on each leg of the
//! coordination path, so the curves are steps; at every instant one robot is at its top
//! speed.

use std::path::{Path as FsPath, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::style::{self, FONT};
use super::workspace::WorldChart;
use super::{FigureError, Inputs};
use crate::io::saved::{Saved, SavedTrace};

/// A speed-over-time chart with its axes drawn.
fn speed_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    title: &str,
    x_desc: &str,
    t_max: f64,
    v_max: f64,
) -> Result<WorldChart<'a, DB>, FigureError>
where
    DB::ErrorType: 'static,
{
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 18))
        .margin(10)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..t_max, 0.0..v_max)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc("speed [m/s]")
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 15))
        .light_line_style(RGBColor(240, 240, 240))
        .draw()?;
    Ok(chart)
}

/// Robot `i`'s speed over time, exactly: linear on every piece of the schedule (constant
/// where the speeds jump, ramps within the limits where they do not).
fn steps(saved: &Saved, i: usize) -> Vec<(f64, f64)> {
    let p = &saved.profile;
    let mut pts = Vec::with_capacity(2 * p.len());
    for k in 0..p.len().saturating_sub(1) {
        let (t0, t1) = (p.times[k], p.times[k + 1]);
        let v = p.velocity(k)[i];
        pts.push((t0, v));
        pts.push((t1, v + p.acceleration(k, i) * (t1 - t0)));
    }
    pts.push((p.makespan(), 0.0));
    pts
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    saved: &Saved,
    title: &str,
    t_max: f64,
    v_max: f64,
) -> Result<(), FigureError>
where
    DB::ErrorType: 'static,
{
    let mut chart = speed_chart(area, title, "time [s]", t_max, v_max)?;
    for i in 0..saved.space.dim() {
        let colour = style::robot(i);
        let label = format!("{} (top {} m/s)", saved.names[i], saved.space.max_speeds[i]);
        let width = if i % 2 == 0 { 3 } else { 2 };
        let pts = steps(saved, i);
        if i % 2 == 0 {
            chart
                .draw_series(LineSeries::new(pts, colour.stroke_width(width)))?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(width))
                });
        } else {
            chart
                .draw_series(DashedLineSeries::new(pts, 7, 4, colour.stroke_width(width)))?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 9, y)], colour.stroke_width(width))
                });
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT, 14))
        .background_style(WHITE.mix(0.85))
        .border_style(style::INK)
        .draw()?;
    Ok(())
}

fn render<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    inputs: &Inputs<'_>,
) -> Result<(), FigureError>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let root = root.titled(
        &format!("{}: velocity schedules", inputs.safe.scenario),
        (FONT, 20),
    )?;
    let t_max = inputs
        .safe
        .metrics
        .makespan
        .max(inputs.fast.metrics.makespan)
        * 1.02;
    let v_max = inputs
        .safe
        .space
        .max_speeds
        .iter()
        .copied()
        .fold(0.0, f64::max)
        * 1.25;
    let panels = root.split_evenly((if inputs.trace.is_some() { 3 } else { 2 }, 1));
    let title = |s: &Saved, what: &str| format!("{what}: makespan {:.2} s", s.metrics.makespan);
    panel(
        &panels[0],
        inputs.fast,
        &title(inputs.fast, "time only"),
        t_max,
        v_max,
    )?;
    panel(
        &panels[1],
        inputs.safe,
        &title(
            inputs.safe,
            &format!("time + safety (mu = {})", inputs.safe.mu),
        ),
        t_max,
        v_max,
    )?;
    if let Some(tr) = inputs.trace {
        actual_panel(
            &panels[2],
            inputs.safe,
            tr,
            t_max.max(tr.t.last().copied().unwrap_or(0.0)),
            v_max,
        )?;
    }
    root.present()?;
    Ok(())
}

/// Each robot's reported speed over the run's time, from an executor trace.
fn actual_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    saved: &Saved,
    tr: &SavedTrace,
    t_max: f64,
    v_max: f64,
) -> Result<(), FigureError>
where
    DB::ErrorType: 'static,
{
    let held = tr.mode.iter().filter(|m| m.as_str() == "hold").count();
    let title = format!(
        "actual (executor trace): {:.2} s, {held} cycles held",
        tr.t.last().copied().unwrap_or(0.0)
    );
    let mut chart = speed_chart(area, &title, "time since start [s]", t_max, v_max)?;
    for (i, v) in tr.v.iter().enumerate().take(saved.space.dim()) {
        let colour = style::robot(i);
        let pts: Vec<(f64, f64)> =
            tr.t.iter()
                .zip(v)
                .filter(|(_, v)| v.is_finite())
                .map(|(t, v)| (*t, *v))
                .collect();
        chart
            .draw_series(LineSeries::new(pts, colour.stroke_width(2)))?
            .label(tr.names.get(i).cloned().unwrap_or_default())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT, 14))
        .background_style(WHITE.mix(0.85))
        .border_style(style::INK)
        .draw()?;
    Ok(())
}

/// Figure size.
pub const SIZE: (u32, u32) = (1000, 760);

/// Writes `velocities.svg` and `velocities.png`.
pub fn write(
    dir: &FsPath,
    inputs: &Inputs<'_>,
    files: &mut Vec<PathBuf>,
) -> Result<(), FigureError> {
    let size = if inputs.trace.is_some() {
        (SIZE.0, SIZE.1 * 3 / 2)
    } else {
        SIZE
    };
    let svg = dir.join("velocities.svg");
    render(SVGBackend::new(&svg, size).into_drawing_area(), inputs)?;
    let png = dir.join("velocities.png");
    render(BitMapBackend::new(&png, size).into_drawing_area(), inputs)?;
    files.push(svg);
    files.push(png);
    Ok(())
}
