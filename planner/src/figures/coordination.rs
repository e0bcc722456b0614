//! The coordination space of two robots (Figs. 11 and 14): the collision region filled,
//! the forbidden region (U_rep > U_max), contours of U_rep, the roadmap, and both plans.
//! For three or more robots, the pairwise projections (Fig. 14(e)(f)) in one figure.
//!
//! The regions are rasterised at exactly one cell per pixel of the plotting area, each
//! cell classified at its centre by the planner's own collision test and potential, so a
//! pixel's colour says what the planner says about the state under it.

use std::path::{Path as FsPath, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use rayon::prelude::*;

use super::style::{self, FONT};
use super::{FigureError, Inputs};
use crate::io::saved::SavedRoadmap;
use crate::space::Space;
use crate::timing::ramp::Profile;

/// Cell classes of the raster.
const FREE: u8 = 0;
const FORBIDDEN: u8 = 1;
const COLLIDING: u8 = 2;

/// Where the plotting area of a panel is in the image, and what it shows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Layout {
    /// Left pixel column of the plotting area.
    pub left: i32,
    /// Top pixel row of the plotting area.
    pub top: i32,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Length of the horizontal axis (robot i's path), m.
    pub lx: f64,
    /// Length of the vertical axis (robot j's path), m.
    pub ly: f64,
}

impl Layout {
    /// The pair state `(s_i, s_j)` at the centre of image pixel `(px, py)`, if inside.
    pub fn state_at_pixel(&self, px: i32, py: i32) -> Option<(f64, f64)> {
        let (c, r) = (px - self.left, py - self.top);
        if c < 0 || r < 0 || c >= self.width as i32 || r >= self.height as i32 {
            return None;
        }
        let x = (c as f64 + 0.5) / self.width as f64 * self.lx;
        let y = (self.height as f64 - 1.0 - r as f64 + 0.5) / self.height as f64 * self.ly;
        Some((x, y))
    }
}

/// Classifies the cells of an `nx` x `ny` raster over the space of a pair of robots.
fn raster(pair: &Space, nx: usize, ny: usize) -> (Vec<u8>, Vec<f64>) {
    let (lx, ly) = (pair.lengths[0], pair.lengths[1]);
    let fleet = pair.fleet();
    let rows: Vec<(Vec<u8>, Vec<f64>)> = (0..ny)
        .into_par_iter()
        .map(|iy| {
            let y = (iy as f64 + 0.5) / ny as f64 * ly;
            let mut class = Vec::with_capacity(nx);
            let mut u = Vec::with_capacity(nx);
            for ix in 0..nx {
                let s = [(ix as f64 + 0.5) / nx as f64 * lx, y];
                let p = pair.potential(&s);
                u.push(p);
                class.push(if fleet.first_collision(&s, pair.margin, &[]).is_some() {
                    COLLIDING
                } else if p > pair.safety.u_max {
                    FORBIDDEN
                } else {
                    FREE
                });
            }
            (class, u)
        })
        .collect();
    let mut class = Vec::with_capacity(nx * ny);
    let mut u = Vec::with_capacity(nx * ny);
    for (c, v) in rows {
        class.extend(c);
        u.extend(v);
    }
    (class, u)
}

/// Contour levels: decades and half-decades below U_max.
fn levels(u_max: f64) -> Vec<f64> {
    [0.01, 0.03, 0.1, 0.3].iter().map(|f| f * u_max).collect()
}

/// Marching squares over the potential on a coarse grid, in free cells only.
/// A classified raster over `[0, lx] x [0, ly]`, row-major from the bottom row.
struct Grid<'a> {
    class: &'a [u8],
    u: &'a [f64],
    nx: usize,
    ny: usize,
    lx: f64,
    ly: f64,
}

fn contour_segments(grid: &Grid<'_>, level: f64, stride: usize) -> Vec<[(f64, f64); 2]> {
    let Grid {
        class,
        u,
        nx,
        ny,
        lx,
        ly,
    } = *grid;
    let mut out = Vec::new();
    let at = |ix: usize, iy: usize| u[iy * nx + ix];
    let pos = |ix: usize, iy: usize| {
        (
            (ix as f64 + 0.5) / nx as f64 * lx,
            (iy as f64 + 0.5) / ny as f64 * ly,
        )
    };
    let mut iy = 0;
    while iy + stride < ny {
        let mut ix = 0;
        while ix + stride < nx {
            let corners = [
                (ix, iy),
                (ix + stride, iy),
                (ix + stride, iy + stride),
                (ix, iy + stride),
            ];
            if corners.iter().any(|&(x, y)| class[y * nx + x] != FREE) {
                ix += stride;
                continue;
            }
            let mut pts = Vec::with_capacity(4);
            for k in 0..4 {
                let (a, b) = (corners[k], corners[(k + 1) % 4]);
                let (ua, ub) = (at(a.0, a.1), at(b.0, b.1));
                if (ua < level) != (ub < level) {
                    let f = (level - ua) / (ub - ua);
                    let (pa, pb) = (pos(a.0, a.1), pos(b.0, b.1));
                    pts.push((pa.0 + (pb.0 - pa.0) * f, pa.1 + (pb.1 - pa.1) * f));
                }
            }
            if pts.len() >= 2 {
                out.push([pts[0], pts[1]]);
            }
            if pts.len() == 4 {
                out.push([pts[2], pts[3]]);
            }
            ix += stride;
        }
        iy += stride;
    }
    out
}

/// A schedule projected on robots `i` and `j`: its knots, and on pieces where a robot
/// accelerates (the curves of the ramps) points in between.
fn projected(p: &Profile, i: usize, j: usize) -> Vec<(f64, f64)> {
    const BETWEEN: usize = 8;
    let mut out = Vec::with_capacity(p.len());
    let mut s = vec![0.0; p.dim];
    for k in 0..p.len() {
        out.push((p.knot(k)[i], p.knot(k)[j]));
        let curved = p.acceleration(k, i) != 0.0 || p.acceleration(k, j) != 0.0;
        if let (true, Some(&next)) = (curved, p.times.get(k + 1)) {
            for n in 1..BETWEEN {
                p.state_at(
                    p.times[k] + (next - p.times[k]) * n as f64 / BETWEEN as f64,
                    &mut s,
                );
                out.push((s[i], s[j]));
            }
        }
    }
    out
}

struct Panel<'a> {
    pair: Space,
    xlabel: String,
    ylabel: String,
    title: String,
    fast: Vec<(f64, f64)>,
    safe: Vec<(f64, f64)>,
    actual: Vec<(f64, f64)>,
    roadmap: Option<(&'a SavedRoadmap, usize, usize, bool)>,
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel<'_>,
    font: u32,
) -> Result<Layout, FigureError>
where
    DB::ErrorType: 'static,
{
    let (lx, ly) = (p.pair.lengths[0], p.pair.lengths[1]);
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FONT, font + 2))
        .margin(8)
        .x_label_area_size(font * 3)
        .y_label_area_size(font * 4)
        .build_cartesian_2d(0.0..lx, 0.0..ly)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(&p.xlabel)
        .y_desc(&p.ylabel)
        .label_style((FONT, font))
        .axis_desc_style((FONT, font))
        .draw()?;
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let (w, h) = ((xr.end - xr.start) as usize, (yr.end - yr.start) as usize);
    let layout = Layout {
        left: xr.start,
        top: yr.start,
        width: w as u32,
        height: h as u32,
        lx,
        ly,
    };
    let (class, u) = raster(&p.pair, w, h);
    // Regions as horizontal runs of equal cells, drawn in pixel coordinates.
    let pixels = chart.plotting_area().strip_coord_spec();
    for iy in 0..h {
        let row = h - 1 - iy;
        let mut ix = 0;
        while ix < w {
            let c = class[iy * w + ix];
            let mut end = ix;
            while end + 1 < w && class[iy * w + end + 1] == c {
                end += 1;
            }
            if c != FREE {
                let colour = if c == COLLIDING {
                    style::COLLISION
                } else {
                    style::FORBIDDEN
                };
                pixels.draw(&Rectangle::new(
                    [(ix as i32, row as i32), (end as i32 + 1, row as i32 + 1)],
                    colour.filled(),
                ))?;
            }
            ix = end + 1;
        }
    }
    let stride = (w.max(h) / 120).max(2);
    for level in levels(p.pair.safety.u_max) {
        let grid = Grid {
            class: &class,
            u: &u,
            nx: w,
            ny: h,
            lx,
            ly,
        };
        let segs = contour_segments(&grid, level, stride);
        chart.draw_series(
            segs.into_iter()
                .map(|s| PathElement::new(s.to_vec(), style::CONTOUR.stroke_width(1))),
        )?;
    }
    if let Some((rm, i, j, edges)) = p.roadmap {
        if edges {
            chart.draw_series(rm.edges.iter().map(|e| {
                let (a, b) = (&rm.vertices[e[0] as usize], &rm.vertices[e[1] as usize]);
                PathElement::new(
                    vec![(a[i], a[j]), (b[i], b[j])],
                    style::ROADMAP_EDGE.stroke_width(1),
                )
            }))?;
        }
        chart.draw_series(
            rm.vertices
                .iter()
                .map(|v| Circle::new((v[i], v[j]), 1, style::ROADMAP_VERTEX.filled())),
        )?;
    }
    chart.draw_series(DashedLineSeries::new(
        p.fast.iter().copied(),
        8,
        5,
        style::TIME_ONLY.stroke_width(2),
    ))?;
    chart.draw_series(LineSeries::new(
        p.safe.iter().copied(),
        style::TIME_SAFETY.stroke_width(3),
    ))?;
    if !p.actual.is_empty() {
        chart.draw_series(DashedLineSeries::new(
            p.actual.iter().copied(),
            2,
            3,
            style::ACTUAL.stroke_width(2),
        ))?;
    }
    chart.draw_series([(0.0, 0.0), (lx, ly)].map(|c| Circle::new(c, 4, style::INK.filled())))?;
    Ok(layout)
}

/// Draws a legend in `area`.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    u_max: f64,
    roadmap: bool,
    actual: bool,
    font: u32,
) -> Result<(), FigureError>
where
    DB::ErrorType: 'static,
{
    let f = font as i32;
    let mut y = f * 3;
    let x = 10;
    let text = |s: &str, y: i32| Text::new(s.to_string(), (x + 40, y - f / 2), (FONT, font));
    area.draw(&Rectangle::new(
        [(x, y - f / 2), (x + 30, y + f / 2)],
        style::COLLISION.filled(),
    ))?;
    area.draw(&text("collision", y))?;
    y += f * 2;
    area.draw(&Rectangle::new(
        [(x, y - f / 2), (x + 30, y + f / 2)],
        style::FORBIDDEN.filled(),
    ))?;
    area.draw(&text(&format!("U_rep > U_max = {u_max}"), y))?;
    y += f * 2;
    area.draw(&PathElement::new(
        vec![(x, y), (x + 30, y)],
        style::CONTOUR.stroke_width(1),
    ))?;
    let lv: Vec<String> = levels(u_max).iter().map(|l| format!("{l}")).collect();
    area.draw(&text(&format!("U_rep = {}", lv.join(", ")), y))?;
    y += f * 2;
    area.draw(&PathElement::new(
        vec![(x, y), (x + 12, y)],
        style::TIME_ONLY.stroke_width(2),
    ))?;
    area.draw(&PathElement::new(
        vec![(x + 18, y), (x + 30, y)],
        style::TIME_ONLY.stroke_width(2),
    ))?;
    area.draw(&text("time only", y))?;
    y += f * 2;
    area.draw(&PathElement::new(
        vec![(x, y), (x + 30, y)],
        style::TIME_SAFETY.stroke_width(3),
    ))?;
    area.draw(&text("time + safety", y))?;
    if actual {
        y += f * 2;
        for k in 0..5 {
            area.draw(&PathElement::new(
                vec![(x + 7 * k, y), (x + 7 * k + 3, y)],
                style::ACTUAL.stroke_width(2),
            ))?;
        }
        area.draw(&text("actual (executor trace)", y))?;
    }
    if roadmap {
        y += f * 2;
        area.draw(&Circle::new((x + 15, y), 2, style::ROADMAP_VERTEX.filled()))?;
        area.draw(&text("roadmap", y))?;
    }
    Ok(())
}

fn panel_for<'a>(inputs: &Inputs<'a>, i: usize, j: usize, title: String) -> Panel<'a> {
    let names = &inputs.safe.names;
    Panel {
        pair: inputs.safe.space.pair(i, j),
        xlabel: format!("s of {} [m]", names[i]),
        ylabel: format!("s of {} [m]", names[j]),
        title,
        fast: projected(&inputs.fast.profile, i, j),
        safe: projected(&inputs.safe.profile, i, j),
        actual: inputs
            .trace
            .filter(|tr| tr.s.len() == inputs.safe.space.dim())
            .map(|tr| {
                tr.s[i]
                    .iter()
                    .zip(&tr.s[j])
                    .map(|(a, b)| (*a, *b))
                    .filter(|(a, b)| a.is_finite() && b.is_finite())
                    .collect()
            })
            .unwrap_or_default(),
        roadmap: inputs
            .roadmap
            .map(|rm| (rm, i, j, inputs.safe.space.dim() == 2)),
    }
}

fn render_single<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    inputs: &Inputs<'_>,
) -> Result<Layout, FigureError>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let (w, _) = root.dim_in_pixel();
    let (left, right) = root.split_horizontally(w - 250);
    let title = format!("{}: coordination space", inputs.safe.scenario);
    let layout = draw_panel(&left, &panel_for(inputs, 0, 1, title), 15)?;
    draw_legend(
        &right,
        inputs.safe.space.safety.u_max,
        inputs.roadmap.is_some(),
        inputs.trace.is_some(),
        15,
    )?;
    root.present()?;
    Ok(layout)
}

/// Size of the two-robot coordination figure.
pub const SINGLE_SIZE: (u32, u32) = (1000, 760);

/// Writes `coordination.svg` and `coordination.png` for a two-robot plan and returns the
/// PNG's layout.
pub fn write_coordination(
    dir: &FsPath,
    inputs: &Inputs<'_>,
    files: &mut Vec<PathBuf>,
) -> Result<Layout, FigureError> {
    let svg = dir.join("coordination.svg");
    render_single(
        SVGBackend::new(&svg, SINGLE_SIZE).into_drawing_area(),
        inputs,
    )?;
    let png = dir.join("coordination.png");
    let layout = render_single(
        BitMapBackend::new(&png, SINGLE_SIZE).into_drawing_area(),
        inputs,
    )?;
    files.push(svg);
    files.push(png);
    Ok(layout)
}

/// At most this many pairwise panels are drawn (pairs whose paths come close first).
pub const MAX_PANELS: usize = 12;

fn chosen_pairs(space: &Space) -> Vec<(usize, usize)> {
    let m = space.dim();
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for i in 0..m {
        for j in i + 1..m {
            // How close the two paths come: sample both and take the smallest distance
            // minus the footprint radii.
            let (pi, pj) = (&space.paths[i], &space.paths[j]);
            let n = 60;
            let mut best = f64::INFINITY;
            for a in 0..=n {
                let xa = pi.pose(pi.length() * a as f64 / n as f64).position;
                for b in 0..=n {
                    let xb = pj.pose(pj.length() * b as f64 / n as f64).position;
                    best = best.min((xa - xb).norm());
                }
            }
            pairs.push((
                best - space.footprints[i].radius() - space.footprints[j].radius(),
                i,
                j,
            ));
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then((a.1, a.2).cmp(&(b.1, b.2))));
    let mut out: Vec<(usize, usize)> = pairs
        .into_iter()
        .take(MAX_PANELS)
        .map(|(_, i, j)| (i, j))
        .collect();
    out.sort();
    out
}

fn render_pairs<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    inputs: &Inputs<'_>,
    pairs: &[(usize, usize)],
    cols: usize,
) -> Result<(), FigureError>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let (w, _) = root.dim_in_pixel();
    let (left, right) = root.split_horizontally(w - 230);
    let rows = pairs.len().div_ceil(cols);
    let left = left.titled(
        &format!(
            "{}: coordination space, pairwise projections",
            inputs.safe.scenario
        ),
        (FONT, 20),
    )?;
    let areas = left.split_evenly((rows, cols));
    for (area, &(i, j)) in areas.iter().zip(pairs) {
        let names = &inputs.safe.names;
        draw_panel(
            area,
            &panel_for(inputs, i, j, format!("{} - {}", names[i], names[j])),
            13,
        )?;
    }
    draw_legend(
        &right,
        inputs.safe.space.safety.u_max,
        inputs.roadmap.is_some(),
        inputs.trace.is_some(),
        14,
    )?;
    root.present()?;
    Ok(())
}

/// Writes `coordination-pairs.svg` and `.png` for three or more robots.
pub fn write_pairs(
    dir: &FsPath,
    inputs: &Inputs<'_>,
    files: &mut Vec<PathBuf>,
) -> Result<(), FigureError> {
    let pairs = chosen_pairs(&inputs.safe.space);
    let cols = if pairs.len() <= 4 {
        pairs.len().min(2)
    } else {
        3
    };
    let rows = pairs.len().div_ceil(cols);
    let size = (cols as u32 * 420 + 230, rows as u32 * 400 + 40);
    let svg = dir.join("coordination-pairs.svg");
    render_pairs(
        SVGBackend::new(&svg, size).into_drawing_area(),
        inputs,
        &pairs,
        cols,
    )?;
    let png = dir.join("coordination-pairs.png");
    render_pairs(
        BitMapBackend::new(&png, size).into_drawing_area(),
        inputs,
        &pairs,
        cols,
    )?;
    files.push(svg);
    files.push(png);
    Ok(())
}
