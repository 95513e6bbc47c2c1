//! Chart set-up shared by every figure: the embedded font, sizes and the strategy palette.

use std::sync::Once;

/// The font family every chart uses; registered from the embedded DejaVu Sans, so charts render
/// the same on any machine without system fonts.
pub const FONT: &str = "sans-serif";

static FONTS: Once = Once::new();

/// Registers the embedded font with plotters; call before drawing any text (idempotent).
pub fn init_fonts() {
    FONTS.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../assets/DejaVuSans.ttf");
        for style in [
            plotters::style::FontStyle::Normal,
            plotters::style::FontStyle::Bold,
            plotters::style::FontStyle::Italic,
            plotters::style::FontStyle::Oblique,
        ] {
            // Registration only fails on a malformed font, and this one is embedded and valid.
            let _ = plotters::style::register_font(FONT, style, bytes);
        }
    });
}
