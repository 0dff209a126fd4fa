//! Box-plot figures of estimator errors, like Figure 2 of Pagnozzi & Birattari (2021): panels side
//! by side (one per experiment), in each one box per estimator.
//!
//! The figure is laid out once, in units of one SVG pixel, as a list of marks that plotters paints
//! onto its SVG or bitmap backend, so the two outputs agree. Text is measured and rasterised with
//! the embedded Liberation Sans (see [`super::font`]), never a system font; each estimator has a
//! colour, named in a legend under the panels. Everything is computed without hashing, time or
//! randomness, so the same figure gives the same bytes.
//!
//! Box statistics (see [`box_stats`]) are computed on the raw values, before any mapping onto the
//! axis, as R's `boxplot(log = "y")` does. On a logarithmic axis, values at or below zero cannot
//! be placed: they are drawn at the axis floor (one decade below the decade of the smallest
//! positive value, so they stand apart from it), the floor's tick reads `<=1e-k` and a footnote
//! says how many values were moved.
//! Non-finite values are left out of their box and counted under it.

pub use super::canvas::PNG_SCALE;
use super::canvas::{self, FigureError, Rgb};
use super::layout::layout;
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
    /// Writes the plot to `path`, as SVG or PNG after its extension.
    pub fn save(&self, path: &std::path::Path) -> Result<(), FigureError> {
        canvas::save(&layout(self), path)
    }

    /// The figure as a standalone SVG document.
    pub fn to_svg(&self) -> Result<String, FigureError> {
        canvas::to_svg(&layout(self))
    }

    /// The figure as a PNG image, drawn at [`PNG_SCALE`] pixels per SVG pixel.
    pub fn to_png(&self) -> Result<Vec<u8>, FigureError> {
        canvas::to_png(&layout(self), PNG_SCALE)
    }
}

/// Box colours, one per estimator in order of first appearance: the Okabe–Ito palette, told apart
/// by readers with colour-vision deficiencies too.
pub const PALETTE: [Rgb; 8] = [
    [86, 180, 233],
    [230, 159, 0],
    [0, 158, 115],
    [240, 228, 66],
    [0, 114, 178],
    [213, 94, 0],
    [204, 121, 167],
    [153, 153, 153],
];
