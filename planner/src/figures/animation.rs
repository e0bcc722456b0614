//! An animated GIF of the robots moving along their paths under the time + safety plan,
//! in real time (one frame per `max(dt, makespan / MAX_FRAMES)`).
//!
//! Frames are drawn with plotters into an RGB buffer and mapped onto a fixed palette of the
//! figure colours, which keeps encoding fast and the colours exact.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path as FsPath, PathBuf};

use plotters::prelude::*;

use super::style::{self, FONT};
use super::workspace::{draw_paths, outline, world_ranges};
use super::FigureError;
use crate::io::saved::Saved;

/// Most frames in one animation.
pub const MAX_FRAMES: usize = 150;
/// Frame size.
pub const SIZE: (u32, u32) = (720, 560);

fn palette() -> Vec<[u8; 3]> {
    let mut p: Vec<[u8; 3]> = vec![[255, 255, 255], [0, 0, 0]];
    for g in [60u8, 100, 140, 180, 215, 235] {
        p.push([g, g, g]);
    }
    for c in style::ROBOTS {
        p.push([c.0, c.1, c.2]);
        for f in [0.35, 0.6] {
            let mix = |x: u8| (x as f64 * f + 255.0 * (1.0 - f)).round() as u8;
            p.push([mix(c.0), mix(c.1), mix(c.2)]);
        }
    }
    p
}

fn nearest(p: &[[u8; 3]], rgb: &[u8]) -> u8 {
    let mut best = (u32::MAX, 0u8);
    for (k, c) in p.iter().enumerate() {
        let d: u32 = (0..3)
            .map(|i| (c[i] as i32 - rgb[i] as i32).pow(2) as u32)
            .sum();
        if d < best.0 {
            best = (d, k as u8);
        }
    }
    best.1
}

fn frame(saved: &Saved, t: f64, buf: &mut [u8]) -> Result<(), FigureError> {
    let space = &saved.space;
    let root = BitMapBackend::with_buffer(buf, SIZE).into_drawing_area();
    root.fill(&WHITE)?;
    let (xr, yr) = world_ranges(space, SIZE.0 - 70, SIZE.1 - 90);
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "{}: t = {t:5.1} s of {:.1} s (time + safety)",
                saved.scenario,
                saved.profile.makespan()
            ),
            (FONT, 16),
        )
        .margin(8)
        .x_label_area_size(30)
        .y_label_area_size(40)
        .build_cartesian_2d(xr, yr)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x [m]")
        .y_desc("y [m]")
        .label_style((FONT, 12))
        .draw()?;
    draw_paths(&mut chart, space, true)?;
    let mut s = vec![0.0; space.dim()];
    saved.profile.state_at(t, &mut s);
    for (i, &si) in s.iter().enumerate() {
        let pose = space.paths[i].pose(si);
        let colour = style::robot(i);
        chart.draw_series(std::iter::once(Polygon::new(
            outline(space, i, &pose),
            colour.filled(),
        )))?;
        chart.draw_series(std::iter::once(Text::new(
            saved.names[i].clone(),
            (pose.position.x, pose.position.y),
            (FONT, 13).into_font().color(&style::INK),
        )))?;
    }
    root.present()?;
    Ok(())
}

/// Writes `animation.gif`.
pub fn write(dir: &FsPath, saved: &Saved, files: &mut Vec<PathBuf>) -> Result<(), FigureError> {
    let path = dir.join("animation.gif");
    let err = |source| FigureError::Io {
        path: path.clone(),
        source,
    };
    let makespan = saved.profile.makespan();
    let period = saved.dt.max(makespan / MAX_FRAMES as f64).max(0.01);
    let pal = palette();
    let flat: Vec<u8> = pal.iter().flatten().copied().collect();
    let file = BufWriter::new(File::create(&path).map_err(err)?);
    let gif_err = |source| FigureError::Gif {
        path: path.clone(),
        source,
    };
    let mut enc = gif::Encoder::new(file, SIZE.0 as u16, SIZE.1 as u16, &flat).map_err(gif_err)?;
    enc.set_repeat(gif::Repeat::Infinite).map_err(gif_err)?;
    let mut buf = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
    let mut cache: std::collections::HashMap<[u8; 3], u8> = std::collections::HashMap::new();
    let mut k = 0usize;
    loop {
        let t = (k as f64 * period).min(makespan);
        frame(saved, t, &mut buf)?;
        // Most pixels are white or repeat their left neighbour: look those up for free.
        let mut last = ([255u8, 255, 255], 0u8);
        let idx: Vec<u8> = buf
            .chunks_exact(3)
            .map(|px| {
                let key = [px[0], px[1], px[2]];
                if key != last.0 {
                    last = (key, *cache.entry(key).or_insert_with(|| nearest(&pal, px)));
                }
                last.1
            })
            .collect();
        let mut f = gif::Frame::from_indexed_pixels(SIZE.0 as u16, SIZE.1 as u16, idx, None);
        // GIF delays are in hundredths of a second; hold the last frame for two seconds.
        f.delay = if t >= makespan {
            200
        } else {
            (period * 100.0).round().max(2.0) as u16
        };
        enc.write_frame(&f).map_err(gif_err)?;
        if t >= makespan {
            break;
        }
        k += 1;
    }
    drop(enc);
    files.push(path);
    Ok(())
}
