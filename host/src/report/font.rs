//! The figures' font: Liberation Sans Regular, embedded in the binary (see
//! `host/assets/fonts/README.md` for its origin and licence) and registered with plotters'
//! `ab_glyph` text engine, so text is measured and rasterised identically on every machine,
//! whatever fonts it has.

use std::sync::Once;

use ab_glyph::{Font, FontRef, ScaleFont};

/// The font file, Liberation Sans 2.1.5 Regular (SIL Open Font License 1.1).
static FONT: &[u8] = include_bytes!("../../assets/fonts/LiberationSans-Regular.ttf");

/// The family name figures use; an SVG viewer without the font falls back to the metric-compatible
/// Arial or Helvetica, then to any sans-serif face.
pub const FAMILY: &str = "Liberation Sans";

/// The family written into SVG `font-family` attributes.
pub(super) const SVG_FAMILY: &str = "Liberation Sans, Arial, Helvetica, sans-serif";

/// Registers the embedded font with plotters once per process.
pub(super) fn register() {
    static REGISTERED: Once = Once::new();
    REGISTERED.call_once(|| {
        for family in [FAMILY, SVG_FAMILY] {
            // The bytes are a valid TrueType file, checked by the unit test below.
            let _ =
                plotters::style::register_font(family, plotters::style::FontStyle::Normal, FONT);
        }
    });
}

fn font() -> FontRef<'static> {
    FontRef::try_from_slice(FONT).unwrap_or_else(|_| unreachable!("the embedded font parses"))
}

/// Width in pixels of `text` at `size` pixels, as plotters lays it out (advances plus kerning).
pub fn text_width(text: &str, size: f64) -> f64 {
    let font = font();
    let scaled = font.as_scaled(size as f32);
    let mut width = 0f32;
    let mut previous = None;
    for c in text.chars() {
        let glyph = scaled.glyph_id(c);
        width += scaled.h_advance(glyph);
        if let Some(p) = previous {
            width += scaled.kern(p, glyph);
        }
        previous = Some(glyph);
    }
    f64::from(width)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_font_parses_and_measures() {
        assert!(FontRef::try_from_slice(FONT).is_ok());
        let (narrow, wide) = (text_width("iiii", 13.0), text_width("WWWW", 13.0));
        assert!(narrow > 0.0 && wide > 2.0 * narrow, "{narrow} {wide}");
        assert!((text_width("ab", 26.0) - 2.0 * text_width("ab", 13.0)).abs() < 0.5);
    }
}
