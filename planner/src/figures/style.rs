//! Colours, line styles and the font of every figure.
//!
//! The colours are chosen to stay apart in greyscale: the collision region is dark grey,
//! the forbidden region light grey, the time-only plan a mid-tone dashed orange and the
//! time + safety plan a dark solid blue, so the figures survive black-and-white printing.

use std::sync::Once;

use plotters::style::{FontStyle, RGBColor};

/// The collision region.
pub const COLLISION: RGBColor = RGBColor(80, 80, 80);
/// The forbidden region (U_rep > U_max, not colliding).
pub const FORBIDDEN: RGBColor = RGBColor(205, 205, 205);
/// Contours of U_rep.
pub const CONTOUR: RGBColor = RGBColor(120, 120, 120);
/// Roadmap edges.
pub const ROADMAP_EDGE: RGBColor = RGBColor(236, 236, 236);
/// Roadmap vertices.
pub const ROADMAP_VERTEX: RGBColor = RGBColor(165, 165, 165);
/// The time-only plan (drawn dashed).
pub const TIME_ONLY: RGBColor = RGBColor(230, 97, 1);
/// The time + safety plan (drawn solid and thicker).
pub const TIME_SAFETY: RGBColor = RGBColor(37, 52, 148);
/// What the robots really did (from an executor trace), drawn dotted.
pub const ACTUAL: RGBColor = RGBColor(0, 140, 70);
/// Text and axes.
pub const INK: RGBColor = RGBColor(0, 0, 0);

/// Robot colours, cycled; luminances spread so neighbours differ in greyscale too.
pub const ROBOTS: [RGBColor; 8] = [
    RGBColor(0, 90, 181),
    RGBColor(220, 50, 32),
    RGBColor(0, 140, 70),
    RGBColor(230, 159, 0),
    RGBColor(110, 50, 150),
    RGBColor(86, 180, 233),
    RGBColor(60, 60, 60),
    RGBColor(160, 100, 40),
];

/// The colour of robot `i`.
pub fn robot(i: usize) -> RGBColor {
    ROBOTS[i % ROBOTS.len()]
}

/// Font family name used in every figure.
pub const FONT: &str = "sans-serif";

static FONT_ONCE: Once = Once::new();

/// Registers the bundled DejaVu Sans for bitmap output (SVG names the family only).
pub fn init_font() {
    FONT_ONCE.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../../assets/DejaVuSans.ttf");
        // The bundled font is valid TrueType; a failure would only lose text.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, bytes);
    });
}
