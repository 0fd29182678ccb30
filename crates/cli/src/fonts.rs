//! Font registration for plotters (no system font libraries are used).

use std::sync::Once;

/// Registers the bundled DejaVu Sans as plotters' "sans-serif" font. Call before drawing any text;
/// cheap after the first call.
pub fn register() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // Registering a valid bundled font cannot fail; if it ever did, text drawing would report it.
        let _ = plotters::style::register_font(
            "sans-serif",
            plotters::style::FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}
