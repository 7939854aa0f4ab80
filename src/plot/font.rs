//! The bundled font (DejaVu Sans, `assets/fonts/`, licence beside it).

use std::sync::OnceLock;

use plotters::style::FontStyle;

use super::PlotError;

/// The family every figure uses. The bundled font is registered under this name, which is
/// also plotters' default family, so PNG text never needs a system font; SVG viewers render
/// `sans-serif` with their own font.
pub const FONT_FAMILY: &str = "sans-serif";

static DEJAVU_SANS: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
static REGISTERED: OnceLock<bool> = OnceLock::new();

/// Registers the bundled font with plotters (once per process; later calls are free).
pub fn register_fonts() -> Result<(), PlotError> {
    let ok =
        *REGISTERED.get_or_init(|| plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, DEJAVU_SANS).is_ok());
    if ok { Ok(()) } else { Err(PlotError::Font("DejaVuSans.ttf")) }
}
