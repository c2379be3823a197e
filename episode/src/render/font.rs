//! The text face of every figure: DejaVu Sans, compiled in, so that drawing text needs no
//! system font (a CI machine or a robot may have none).

use plotters::style::FontStyle;
use std::sync::Once;

/// Registers the bundled face as `sans-serif` with plotters, once per process. Call it before
/// drawing any plotters figure with text: with plotters' `ab_glyph` text an unregistered
/// family is an error, for SVG figures too.
pub fn register_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        for (style, bytes) in [
            (FontStyle::Normal, dejavu::sans::regular()),
            (FontStyle::Bold, dejavu::sans::bold()),
        ] {
            let registered = plotters::style::register_font("sans-serif", style, bytes);
            assert!(registered.is_ok(), "the bundled DejaVu Sans parses");
        }
    });
}
