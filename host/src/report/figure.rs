//! Box-plot figures of estimator errors, like Figure 2 of Pagnozzi & Birattari (2021): panels side
//! by side (one per experiment), in each one box per estimator.
//!
//! The figure is laid out once, in abstract units, as a list of marks; the SVG writer and the PNG
//! rasteriser both draw that list, so the two outputs agree. Neither needs fonts from the system:
//! SVG text names the generic `monospace` family and the PNG uses the bundled public-domain 8×8
//! font, whose cell (8 units wide) the layout assumes. Everything is computed without hashing,
//! time or randomness, so the same figure gives the same bytes.
//!
//! Box statistics (see [`box_stats`]) are computed on the raw values, before any mapping onto the
//! axis, as R's `boxplot(log = "y")` does. On a logarithmic axis, values at or below zero cannot
//! be placed: they are drawn at the axis floor (one decade below the decade of the smallest
//! positive value, so they stand apart from it), the floor's tick reads `<=1e-k` and a footnote
//! says how many values were moved.
//! Non-finite values are left out of their box and counted under it.

use std::fmt;

use super::layout::layout;
use super::raster::{Raster, RasterError, Rgb};
use crate::stats::quantile;

/// A figure of box plots: panels side by side sharing one y axis.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxPlot {
    pub title: String,
    pub y_label: String,
    /// Logarithmic y axis (decades), for errors spanning orders of magnitude.
    pub log_y: bool,
    pub panels: Vec<Panel>,
}

/// One panel (an experiment), one box per group.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    pub title: String,
    pub groups: Vec<Group>,
}

/// One box (an estimator): its label, its sample, and an optional line printed under the label
/// (e.g. the estimator's mean rank).
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    pub label: String,
    pub values: Vec<f64>,
    pub note: Option<String>,
}

/// Tukey's box of a sample.
///
/// Quartiles and median are R's type-7 quantiles (linear interpolation between order statistics
/// at position p(n − 1)), which may differ slightly from the hinges R's `boxplot` draws for small
/// n. Whiskers reach the most extreme values within 1.5 IQR of the box, but never into the box;
/// values beyond them are outliers.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxStats {
    /// Finite values summarised.
    pub count: usize,
    /// Non-finite values left out.
    pub excluded: usize,
    pub q1: f64,
    pub median: f64,
    pub q3: f64,
    pub lower_whisker: f64,
    pub upper_whisker: f64,
    /// Values outside the whiskers, ascending.
    pub outliers: Vec<f64>,
}

/// Why a figure cannot be rendered as PNG.
#[derive(Debug)]
pub enum FigureError {
    /// The figure needs more pixels than a raster allows.
    TooLarge { width: u64, height: u64 },
    /// The PNG encoder failed.
    Png(png::EncodingError),
}

impl fmt::Display for FigureError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TooLarge { width, height } => write!(
                f,
                "figure of {width}x{height} pixels exceeds the {}-pixel limit per side",
                Raster::MAX_SIDE
            ),
            Self::Png(e) => write!(f, "cannot encode the figure as PNG: {e}"),
        }
    }
}

impl std::error::Error for FigureError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Png(e) => Some(e),
            Self::TooLarge { .. } => None,
        }
    }
}

impl From<RasterError> for FigureError {
    fn from(e: RasterError) -> Self {
        match e {
            RasterError::TooLarge { width, height } => Self::TooLarge { width, height },
            RasterError::Png(e) => Self::Png(e),
        }
    }
}

/// The box of the finite values in `values`; `None` when there are none.
pub fn box_stats(values: &[f64]) -> Option<BoxStats> {
    let mut sorted: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    if sorted.is_empty() {
        return None;
    }
    sorted.sort_by(f64::total_cmp);
    let q1 = quantile(&sorted, 0.25);
    let median = quantile(&sorted, 0.5);
    let q3 = quantile(&sorted, 0.75);
    let reach = 1.5 * (q3 - q1);
    let (low_fence, high_fence) = (q1 - reach, q3 + reach);
    let inside = |v: &&f64| (low_fence..=high_fence).contains(*v);
    let lowest = sorted.iter().find(inside).copied().unwrap_or(q1);
    let highest = sorted.iter().rev().find(inside).copied().unwrap_or(q3);
    let (lower_whisker, upper_whisker) = (lowest.min(q1), highest.max(q3));
    Some(BoxStats {
        count: sorted.len(),
        excluded: values.len() - sorted.len(),
        q1,
        median,
        q3,
        lower_whisker,
        upper_whisker,
        outliers: sorted
            .iter()
            .copied()
            .filter(|v| *v < lower_whisker || *v > upper_whisker)
            .collect(),
    })
}

impl BoxPlot {
    /// The figure as a standalone SVG document.
    pub fn to_svg(&self) -> String {
        layout(self).to_svg()
    }

    /// The figure as a PNG image, drawn at [`PNG_SCALE`] pixels per layout unit.
    pub fn to_png(&self) -> Result<Vec<u8>, FigureError> {
        Ok(layout(self).to_png(PNG_SCALE)?)
    }
}

/// Pixels per layout unit in the PNG: the 8×8 font then draws at 16 px, readable on screens.
pub const PNG_SCALE: u32 = 2;

/// The box fill (a light blue).
pub const BOX_FILL: Rgb = [158, 202, 225];
