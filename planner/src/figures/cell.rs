//! A cell's route map: every lane (an arrow at its middle when it is one way), the rounded
//! corners a route takes drawn as the routes between stations draw them, the stations
//! named, and each robot's footprint at its start station in its colour.

use std::path::{Path as FsPath, PathBuf};

use paracord_shared::geometry::{unit, Pose};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::style::{self, FONT};
use super::FigureError;
use crate::io::cell::Cell;

/// Figure size.
pub const SIZE: (u32, u32) = (1000, 800);

/// The world ranges of the map with equal scale on both axes for `w` x `h` pixels.
fn ranges(cell: &Cell, w: u32, h: u32) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let r = cell.largest_radius();
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for n in &cell.map.nodes {
        x0 = x0.min(n.at.x - r);
        x1 = x1.max(n.at.x + r);
        y0 = y0.min(n.at.y - r);
        y1 = y1.max(n.at.y + r);
    }
    let pad = 0.08 * (x1 - x0).max(y1 - y0);
    let (x0, x1, y0, y1) = (x0 - pad, x1 + pad, y0 - pad, y1 + pad);
    let scale = ((x1 - x0) / w as f64).max((y1 - y0) / h as f64);
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let (hw, hh) = (scale * w as f64 / 2.0, scale * h as f64 / 2.0);
    (cx - hw..cx + hw, cy - hh..cy + hh)
}

fn render<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, cell: &Cell) -> Result<(), FigureError>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let map = &cell.map;
    let (w, h) = root.dim_in_pixel();
    let (xr, yr) = ranges(cell, w - 90, h - 110);
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "{}: route map {} ({} stations; arrows: one way), robots at their starts",
                cell.name,
                map.name,
                map.stations().len()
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
    // The routes between stations, as robots drive them (rounded corners).
    let stations = map.stations();
    for &a in &stations {
        for &b in &stations {
            let Some(route) = (a != b).then(|| map.route(a, b).ok()).flatten() else {
                continue;
            };
            let p = &route.path;
            let n = ((p.length() / 0.05) as usize).clamp(10, 4000);
            let pts: Vec<(f64, f64)> = (0..=n)
                .map(|k| p.pose(p.length() * k as f64 / n as f64).position)
                .map(|q| (q.x, q.y))
                .collect();
            chart.draw_series(LineSeries::new(
                pts,
                style::CONTOUR.mix(0.5).stroke_width(1),
            ))?;
        }
    }
    // Lanes: one-way lanes with an arrow head at their middle.
    for (k, l) in map.lanes.iter().enumerate() {
        let (a, b) = (map.nodes[l.from].at, map.nodes[l.to].at);
        let two_way = map.lanes.iter().any(|o| o.from == l.to && o.to == l.from);
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(a.x, a.y), (b.x, b.y)],
            style::INK.mix(0.6).stroke_width(1),
        )))?;
        if !two_way {
            let mid = (a + b) / 2.0;
            let heading = map.heading(k);
            let size = 0.25;
            let tip = mid + unit(heading) * size;
            let left = mid + unit(heading + 2.6) * size;
            let right = mid + unit(heading - 2.6) * size;
            chart.draw_series(std::iter::once(Polygon::new(
                vec![(tip.x, tip.y), (left.x, left.y), (right.x, right.y)],
                style::INK.mix(0.6).filled(),
            )))?;
        }
    }
    for n in &map.nodes {
        let (size, colour) = if n.station {
            (5, style::TIME_SAFETY)
        } else {
            (3, style::INK)
        };
        chart.draw_series(std::iter::once(Circle::new(
            (n.at.x, n.at.y),
            size,
            colour.filled(),
        )))?;
        if n.station {
            chart.draw_series(std::iter::once(Text::new(
                n.name.clone(),
                (n.at.x + 0.4, n.at.y + 0.1),
                (FONT, 14).into_font().color(&style::TIME_SAFETY),
            )))?;
        }
    }
    for (i, (v, &start)) in cell.vehicles.iter().zip(&cell.starts).enumerate() {
        // Parked facing the way its station is left.
        let leave = map.lanes.iter().position(|l| l.from == start).unwrap_or(0);
        let pose = Pose::new(map.nodes[start].at, map.heading(leave));
        let placed = v.footprint.place(&pose);
        let mut pts: Vec<(f64, f64)> = placed.vertices().iter().map(|p| (p.x, p.y)).collect();
        pts.push(pts[0]);
        chart.draw_series(std::iter::once(Polygon::new(
            pts.clone(),
            style::robot(i).mix(0.45).filled(),
        )))?;
        chart.draw_series(std::iter::once(PathElement::new(
            pts,
            style::robot(i).stroke_width(2),
        )))?;
        chart.draw_series(std::iter::once(Text::new(
            v.name.clone(),
            (pose.position.x - 0.3, pose.position.y - 0.45),
            (FONT, 14).into_font().color(&style::INK),
        )))?;
    }
    root.present()?;
    Ok(())
}

/// Writes `cell-NAME.svg` and `cell-NAME.png` into `dir` and returns their paths.
pub fn write(dir: &FsPath, cell: &Cell) -> Result<Vec<PathBuf>, FigureError> {
    style::init_font();
    let svg = dir.join(format!("cell-{}.svg", cell.name));
    render(SVGBackend::new(&svg, SIZE).into_drawing_area(), cell)?;
    let png = dir.join(format!("cell-{}.png", cell.name));
    render(BitMapBackend::new(&png, SIZE).into_drawing_area(), cell)?;
    Ok(vec![svg, png])
}
