//! Plotting: the bundled font, a palette, and writing one figure as both SVG and PNG.
//!
//! PNG text is rasterised from the bundled DejaVu Sans (`assets/fonts/`) through plotters'
//! ab_glyph support, so no system font library is needed. A figure implements [`Figure`]
//! once, generically over the plotters backend, and [`save`] renders it twice.

pub mod floorplan;
mod font;

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

pub use font::{FONT_FAMILY, register_fonts};

/// Errors of plotting.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The bundled font could not be registered.
    #[error("cannot register the bundled font `{0}`")]
    Font(&'static str),
    /// A backend failed while drawing or writing a file.
    #[error("cannot draw {path}: {message}")]
    Draw {
        /// The file being drawn.
        path: PathBuf,
        /// What the backend said.
        message: String,
    },
    /// The output directory could not be created.
    #[error("cannot create {path}: {error}")]
    Io {
        /// The directory.
        path: PathBuf,
        /// The I/O error.
        error: std::io::Error,
    },
}

/// A drawing error of any backend, as text (the backends' error types differ).
pub type DrawResult = Result<(), String>;

/// Converts a plotters drawing error to text, for `?` inside [`Figure::draw`].
pub fn de<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> String {
    e.to_string()
}

/// A figure that can be drawn on any plotters backend.
pub trait Figure {
    /// Size in pixels (SVG user units), width by height.
    fn size(&self) -> (u32, u32);
    /// Draws the figure on `root`, which covers the whole canvas.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult;
}

/// Renders `figure` to `<stem>.svg` and `<stem>.png`; returns both paths.
pub fn save(figure: &impl Figure, stem: &Path) -> Result<[PathBuf; 2], PlotError> {
    register_fonts()?;
    if let Some(dir) = stem.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|error| PlotError::Io { path: dir.to_path_buf(), error })?;
    }
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    let size = figure.size();
    let fail = |path: &Path, message: String| PlotError::Draw { path: path.to_path_buf(), message };
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        figure.draw(&root).map_err(|m| fail(&svg, m))?;
        root.present().map_err(|e| fail(&svg, e.to_string()))?;
    }
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        figure.draw(&root).map_err(|m| fail(&png, m))?;
        root.present().map_err(|e| fail(&png, e.to_string()))?;
    }
    Ok([svg, png])
}

/// A categorical palette (Tableau 10), for series and categories.
pub const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Colour `i` of [`PALETTE`], cycling.
pub fn palette(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// The bundled font at `px` pixels in `color`.
pub fn text_style(px: f64, color: RGBColor) -> TextStyle<'static> {
    (FONT_FAMILY, px).into_font().color(&color)
}

/// Splits `text` into lines of at most `width` characters at spaces.
pub fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        if !line.is_empty() && line.len() + 1 + word.len() > width {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_keeps_words_and_width() {
        let lines = wrap("Walk out of the bedroom, go past the sofa and stop next to the fridge.", 20);
        assert!(lines.iter().all(|l| l.len() <= 20), "{lines:?}");
        assert_eq!(lines.join(" "), "Walk out of the bedroom, go past the sofa and stop next to the fridge.");
    }
}
