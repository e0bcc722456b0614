//! The figure of `paracord experiment` (the paper's section 7): every robot's trajectory in
//! the workspace for each case (planned solid, reactive dashed), and the smallest distance
//! between two footprints over time for each case.

use std::path::{Path as FsPath, PathBuf};

use paracord_shared::geometry::Pose;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::style::{self, FONT, INK};
use super::workspace::{draw_paths, outline, world_ranges};
use super::FigureError;
use crate::space::Space;

/// One case as run.
pub struct Case<'a> {
    /// Its name in the legend.
    pub label: &'a str,
    /// Sample times, s.
    pub times: &'a [f64],
    /// Every robot's true pose at each sample.
    pub poses: &'a [Vec<Pose>],
    /// Smallest distance between two footprints at each sample, m.
    pub clearances: &'a [f64],
}

/// At most this many points per line (the samples are thinned evenly).
const POINTS: usize = 2000;

fn thin<T: Copy>(xs: impl ExactSizeIterator<Item = T>) -> Vec<T> {
    let n = xs.len();
    let every = n.div_ceil(POINTS).max(1);
    let last = n.saturating_sub(1);
    xs.enumerate()
        .filter(|(k, _)| k % every == 0 || *k == last)
        .map(|(_, x)| x)
        .collect()
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    space: &Space,
    cases: &[Case],
) -> Result<(), FigureError>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let (left, right) = root.split_horizontally(root.dim_in_pixel().0 * 11 / 20);
    let (w, h) = left.dim_in_pixel();
    let (xr, yr) = world_ranges(space, w - 90, h - 110);
    let mut chart = ChartBuilder::on(&left)
        .caption(
            "trajectories: planned solid, reactive dashed; starts outlined",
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
    draw_paths(&mut chart, space, true)?;
    for (c, case) in cases.iter().enumerate() {
        for i in 0..space.dim() {
            let colour = style::robot(i);
            let pts = thin(
                case.poses
                    .iter()
                    .map(|p| (p[i].position.x, p[i].position.y)),
            );
            if c == 0 {
                chart.draw_series(LineSeries::new(pts, colour.stroke_width(2)))?;
            } else {
                chart.draw_series(DashedLineSeries::new(pts, 5, 4, colour.stroke_width(2)))?;
            }
            if let Some(first) = case.poses.first() {
                chart.draw_series(std::iter::once(PathElement::new(
                    outline(space, i, &first[i]),
                    colour.stroke_width(1),
                )))?;
            }
        }
    }
    let t_max = cases
        .iter()
        .filter_map(|c| c.times.last().copied())
        .fold(1.0, f64::max);
    let d_max = cases
        .iter()
        .flat_map(|c| c.clearances.iter().copied())
        .filter(|d| d.is_finite())
        .fold(0.1, f64::max);
    let mut chart = ChartBuilder::on(&right)
        .caption("smallest distance between two footprints", (FONT, 16))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..t_max * 1.02, 0.0..d_max * 1.05)?;
    chart
        .configure_mesh()
        .x_desc("time [s]")
        .y_desc("distance [m]")
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 15))
        .light_line_style(RGBColor(242, 242, 242))
        .draw()?;
    for (c, case) in cases.iter().enumerate() {
        let colour = if c == 0 {
            style::TIME_SAFETY
        } else {
            style::ACTUAL
        };
        let pts = thin(
            case.times
                .iter()
                .zip(case.clearances)
                .map(|(&t, &d)| (t, d.min(d_max * 1.05))),
        );
        chart
            .draw_series(LineSeries::new(pts, colour.stroke_width(2)))?
            .label(case.label.to_string())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(INK)
        .label_font((FONT, 14))
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    root.present()?;
    Ok(())
}

/// Figure size.
pub const SIZE: (u32, u32) = (1400, 650);

/// Writes `stem.svg` and `stem.png` and returns them.
pub fn write(stem: &FsPath, space: &Space, cases: &[Case]) -> Result<Vec<PathBuf>, FigureError> {
    style::init_font();
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    draw(
        SVGBackend::new(&svg, SIZE).into_drawing_area(),
        space,
        cases,
    )?;
    draw(
        BitMapBackend::new(&png, SIZE).into_drawing_area(),
        space,
        cases,
    )?;
    Ok(vec![svg, png])
}
