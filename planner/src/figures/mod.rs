//! Figures people look at (as in the paper's Figs. 1, 7, 11, 14 and 15): the coordination
//! space with the collision and forbidden regions, U_rep contours, the roadmap and both
//! plans; velocity schedules; the workspace; an animation; and a cell's route map
//! ([`cell`], drawn from the cell itself by `paracord cell`). Each is written as SVG and
//! PNG (the animation as GIF), from the saved `schedule.json` files, so `paracord report`
//! redraws exactly what `paracord plan` drew.

pub mod animation;
pub mod cell;
pub mod coordination;
pub mod experiment;
pub mod scaling;
pub mod style;
pub mod velocity;
pub mod workspace;

use std::fmt;
use std::path::{Path as FsPath, PathBuf};

use crate::io::saved::{Saved, SavedRoadmap, SavedTrace};

/// A figure could not be drawn or written. The error underneath is its
/// [`source`](std::error::Error::source).
#[derive(Debug)]
pub enum FigureError {
    /// The plotting library could not draw or write a figure (its backend's error: the
    /// type differs between the SVG and the bitmap backends).
    Draw(Box<dyn std::error::Error + Send + Sync>),
    /// A file could not be written.
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The animation could not be encoded.
    Gif {
        /// The file.
        path: PathBuf,
        /// The encoder's error.
        source: gif::EncodingError,
    },
}

impl fmt::Display for FigureError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FigureError::Draw(_) => write!(f, "cannot draw a figure"),
            FigureError::Io { path, .. } | FigureError::Gif { path, .. } => {
                write!(f, "cannot draw a figure: {}", path.display())
            }
        }
    }
}

impl std::error::Error for FigureError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            FigureError::Draw(e) => Some(e.as_ref()),
            FigureError::Io { source, .. } => Some(source),
            FigureError::Gif { source, .. } => Some(source),
        }
    }
}

impl<E: std::error::Error + Send + Sync + 'static> From<plotters::drawing::DrawingAreaErrorKind<E>>
    for FigureError
{
    fn from(e: plotters::drawing::DrawingAreaErrorKind<E>) -> Self {
        FigureError::Draw(Box::new(e))
    }
}

/// What to draw.
pub struct Inputs<'a> {
    /// The time + safety plan.
    pub safe: &'a Saved,
    /// The time-only plan.
    pub fast: &'a Saved,
    /// The roadmap, when it should be drawn.
    pub roadmap: Option<&'a SavedRoadmap>,
    /// What the robots really did (an executor trace), when there is one.
    pub trace: Option<&'a SavedTrace>,
}

/// Writes every figure into `dir` and returns the files written.
pub fn write_all(dir: &FsPath, inputs: &Inputs<'_>) -> Result<Vec<PathBuf>, FigureError> {
    style::init_font();
    let mut files = Vec::new();
    if inputs.safe.space.dim() == 2 {
        coordination::write_coordination(dir, inputs, &mut files)?;
    } else {
        coordination::write_pairs(dir, inputs, &mut files)?;
    }
    velocity::write(dir, inputs, &mut files)?;
    workspace::write(dir, inputs.safe, &mut files)?;
    animation::write(dir, inputs.safe, &mut files)?;
    Ok(files)
}
