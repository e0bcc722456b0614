//! Figures people look at (as in the paper's Figs. 1, 7, 11, 14 and 15): the coordination
//! space with the collision and forbidden regions, U_rep contours, the roadmap and both
//! plans; velocity schedules; the workspace; and an animation. Each is written as SVG and
//! PNG (the animation as GIF), from the saved `schedule.json` files, so `paracord report`
//! redraws exactly what `paracord plan` drew.

pub mod animation;
pub mod coordination;
pub mod scaling;
pub mod style;
pub mod velocity;
pub mod workspace;

use std::fmt;
use std::path::{Path as FsPath, PathBuf};

use crate::saved::{Saved, SavedRoadmap, SavedTrace};

/// A figure could not be drawn or written.
#[derive(Debug)]
pub struct FigureError(pub String);

impl fmt::Display for FigureError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "cannot draw a figure: {}", self.0)
    }
}

impl std::error::Error for FigureError {}

impl<E: std::error::Error + Send + Sync> From<plotters::drawing::DrawingAreaErrorKind<E>>
    for FigureError
{
    fn from(e: plotters::drawing::DrawingAreaErrorKind<E>) -> Self {
        FigureError(e.to_string())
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
