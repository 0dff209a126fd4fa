//! What the line and bar charts share: colours, fonts at a scale, and the error conversion.

use plotters::prelude::{DrawingAreaErrorKind, DrawingBackend, FontDesc, FontFamily, FontStyle};

use super::canvas::Rgb;
use super::font;

pub(super) const INK: Rgb = [34, 34, 34];
pub(super) const GRID: Rgb = [221, 221, 221];
pub(super) const BAR: Rgb = [86, 180, 233];

/// Default chart size in units (SVG pixels).
pub(super) const WIDTH: f64 = 640.0;
pub(super) const HEIGHT: f64 = 400.0;

/// The embedded font at `size` units, drawn at `scale` pixels per unit.
pub(super) fn font_at(size: f64, scale: f64) -> FontDesc<'static> {
    FontDesc::new(
        FontFamily::Name(font::SVG_FAMILY),
        size * scale,
        FontStyle::Normal,
    )
}

/// `v` units in pixels.
pub(super) fn px(v: f64, scale: f64) -> i32 {
    (v * scale).round() as i32
}

/// plotters' drawing error as text.
pub(super) fn error<DB: DrawingBackend>(e: DrawingAreaErrorKind<DB::ErrorType>) -> String {
    e.to_string()
}

/// A value range `[low, high]` padded by 5% (or ±1 around a single value) so points do not sit
/// on the frame.
pub(super) fn padded(low: f64, high: f64) -> (f64, f64) {
    if !(low.is_finite() && high.is_finite()) {
        return (0.0, 1.0);
    }
    if high > low {
        let pad = 0.05 * (high - low);
        (low - pad, high + pad)
    } else {
        (
            low - low.abs().max(1.0) * 0.1,
            high + high.abs().max(1.0) * 0.1,
        )
    }
}
