//! The workspace (Fig. 1(a)): the robots' paths, their footprints at start and goal, and
//! their footprints at the moment of closest approach under the time + safety plan.

use std::ops::Range;
use std::path::{Path as FsPath, PathBuf};

use paracord_shared::geometry::Pose;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::style::{self, FONT};
use super::FigureError;
use crate::io::saved::Saved;
use crate::space::Space;

/// World ranges with equal scale on both axes for a plotting area of `w` x `h` pixels.
pub fn world_ranges(space: &Space, w: u32, h: u32) -> (Range<f64>, Range<f64>) {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (p, f) in space.paths.iter().zip(&space.footprints) {
        let r = f.radius();
        for k in 0..=200 {
            let q = p.pose(p.length() * k as f64 / 200.0).position;
            x0 = x0.min(q.x - r);
            x1 = x1.max(q.x + r);
            y0 = y0.min(q.y - r);
            y1 = y1.max(q.y + r);
        }
    }
    let pad = 0.05 * (x1 - x0).max(y1 - y0);
    let (mut x0, mut x1, mut y0, mut y1) = (x0 - pad, x1 + pad, y0 - pad, y1 + pad);
    let scale = ((x1 - x0) / w as f64).max((y1 - y0) / h as f64);
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    x0 = cx - scale * w as f64 / 2.0;
    x1 = cx + scale * w as f64 / 2.0;
    y0 = cy - scale * h as f64 / 2.0;
    y1 = cy + scale * h as f64 / 2.0;
    (x0..x1, y0..y1)
}

/// The footprint of robot `i` at `pose` as a closed polygon of world points.
pub fn outline(space: &Space, i: usize, pose: &Pose) -> Vec<(f64, f64)> {
    let placed = space.footprints[i].place(pose);
    let mut pts: Vec<(f64, f64)> = placed.vertices().iter().map(|v| (v.x, v.y)).collect();
    pts.push(pts[0]);
    pts
}

/// The chart type the workspace and the animation draw on.
pub type WorldChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws every robot's path, thin, in its colour.
pub fn draw_paths<DB: DrawingBackend>(
    chart: &mut WorldChart<'_, DB>,
    space: &Space,
    light: bool,
) -> Result<(), FigureError>
where
    DB::ErrorType: 'static,
{
    for (i, p) in space.paths.iter().enumerate() {
        let n = ((p.length() / 0.02) as usize).clamp(50, 2000);
        let pts: Vec<(f64, f64)> = (0..=n)
            .map(|k| p.pose(p.length() * k as f64 / n as f64).position)
            .map(|q| (q.x, q.y))
            .collect();
        let colour = if light {
            style::robot(i).mix(0.35)
        } else {
            style::robot(i).mix(0.8)
        };
        chart.draw_series(LineSeries::new(pts, colour.stroke_width(1)))?;
    }
    Ok(())
}

/// The time, state and clearance of the closest approach of a schedule, sampled where the
/// fastest robot has moved `step / 2`.
pub fn closest_approach(saved: &Saved) -> (f64, Vec<f64>, f64) {
    let space = &saved.space;
    let p = &saved.profile;
    let fleet = space.fleet();
    let mut best = (0.0, p.knot(0).to_vec(), f64::INFINITY);
    let mut x = vec![0.0; p.dim];
    for k in 0..p.len() {
        let (t0, dt) = match p.times.get(k + 1) {
            Some(&t1) => (p.times[k], t1 - p.times[k]),
            None => (p.times[k], 0.0),
        };
        let fastest = p.fastest_after(k, dt);
        let n = ((fastest * dt) / (space.step / 2.0)).ceil().max(1.0) as usize;
        for j in 0..n {
            let t = t0 + dt * j as f64 / n as f64;
            p.state_at(t, &mut x);
            let c = fleet.closest(&x).clearance;
            if c < best.2 {
                best = (t, x.clone(), c);
            }
        }
    }
    best
}

fn render<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    saved: &Saved,
) -> Result<(), FigureError>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let space = &saved.space;
    let (t, state, clearance) = closest_approach(saved);
    let (w, h) = root.dim_in_pixel();
    let (xr, yr) = world_ranges(space, w - 90, h - 110);
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "{}: workspace; starts solid, goals dashed, closest approach filled (t = {t:.2} s, clearance {clearance:.3} m)",
                saved.scenario
            ),
            (FONT, 16),
        )
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(xr, yr)?;
    chart
        .configure_mesh()
        .x_desc("x [m]")
        .y_desc("y [m]")
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 15))
        .light_line_style(RGBColor(242, 242, 242))
        .draw()?;
    draw_paths(&mut chart, space, false)?;
    for (i, &si) in state.iter().enumerate() {
        let colour = style::robot(i);
        let start = space.paths[i].pose(0.0);
        let goal = space.paths[i].pose(space.lengths[i]);
        let near = space.paths[i].pose(si);
        chart.draw_series(std::iter::once(Polygon::new(
            outline(space, i, &near),
            colour.mix(0.45).filled(),
        )))?;
        chart.draw_series(std::iter::once(PathElement::new(
            outline(space, i, &near),
            colour.stroke_width(1),
        )))?;
        chart.draw_series(std::iter::once(PathElement::new(
            outline(space, i, &start),
            colour.stroke_width(2),
        )))?;
        chart.draw_series(DashedLineSeries::new(
            outline(space, i, &goal),
            6,
            4,
            colour.stroke_width(2),
        ))?;
        let label = (start.position.x, start.position.y);
        chart.draw_series(std::iter::once(Text::new(
            saved.names[i].clone(),
            label,
            (FONT, 16).into_font().color(&style::INK),
        )))?;
    }
    root.present()?;
    Ok(())
}

/// Figure size.
pub const SIZE: (u32, u32) = (1000, 800);

/// Writes `workspace.svg` and `workspace.png`.
pub fn write(dir: &FsPath, saved: &Saved, files: &mut Vec<PathBuf>) -> Result<(), FigureError> {
    let svg = dir.join("workspace.svg");
    render(SVGBackend::new(&svg, SIZE).into_drawing_area(), saved)?;
    let png = dir.join("workspace.png");
    render(BitMapBackend::new(&png, SIZE).into_drawing_area(), saved)?;
    files.push(svg);
    files.push(png);
    Ok(())
}
