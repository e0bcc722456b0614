//! The scaling figure of `paracord bench scale`: planning time and peak heap against the
//! number of robots, one line per layout and sample count, the values on a logarithmic axis.

use std::path::Path as FsPath;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::style::{self, FONT, INK};
use super::FigureError;

/// One line of the figure.
pub struct Series {
    /// Legend text.
    pub label: String,
    /// `(robots, planning time in ms, peak heap in MB)`, by robots.
    pub points: Vec<(f64, f64, f64)>,
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    series: &[Series],
    title: &str,
    y_desc: &str,
    value: fn(&(f64, f64, f64)) -> f64,
) -> Result<(), FigureError>
where
    DB::ErrorType: 'static,
{
    let all = || series.iter().flat_map(|s| s.points.iter());
    let x_max = all().map(|p| p.0).fold(4.0, f64::max);
    let y_min = all()
        .map(value)
        .filter(|v| *v > 0.0)
        .fold(f64::INFINITY, f64::min);
    let y_max = all().map(value).fold(0.0, f64::max);
    let (y_min, y_max) = if y_min.is_finite() && y_max > 0.0 {
        (y_min / 2.0, y_max * 2.0)
    } else {
        (0.1, 10.0)
    };
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 18))
        .margin(10)
        .x_label_area_size(45)
        .y_label_area_size(65)
        .build_cartesian_2d(0.0f64..x_max * 1.08, (y_min..y_max).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("robots")
        .y_desc(y_desc)
        .x_labels(9)
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| {
            if *y >= 1.0 {
                format!("{y:.0}")
            } else {
                format!("{y:.2}")
            }
        })
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 15))
        .light_line_style(RGBColor(240, 240, 240))
        .draw()?;
    for (k, s) in series.iter().enumerate() {
        let colour = style::robot(k);
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .map(|p| (p.0, value(p).max(y_min)))
            .collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))?
            .label(s.label.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
            });
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, colour.filled())))?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(INK)
        .label_font((FONT, 14))
        .position(SeriesLabelPosition::UpperLeft)
        .draw()?;
    Ok(())
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    series: &[Series],
) -> Result<(), FigureError>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let (left, right) = root.split_horizontally(root.dim_in_pixel().0 / 2);
    panel(
        &left,
        series,
        "planning time",
        "median plan time [ms]",
        |p| p.1,
    )?;
    panel(&right, series, "memory", "median peak heap [MB]", |p| p.2)?;
    root.present()?;
    Ok(())
}

/// Writes `stem.svg` and `stem.png` and returns them.
pub fn write(stem: &FsPath, series: &[Series]) -> Result<Vec<std::path::PathBuf>, FigureError> {
    style::init_font();
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    draw(
        SVGBackend::new(&svg, (1100, 450)).into_drawing_area(),
        series,
    )?;
    draw(
        BitMapBackend::new(&png, (1100, 450)).into_drawing_area(),
        series,
    )?;
    Ok(vec![svg, png])
}
