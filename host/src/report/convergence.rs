//! The convergence plot of an automatic design: the best mean score found so far at each
//! iteration, as a line with a dot per iteration.

use plotters::coord::Shift;
use plotters::prelude::{ChartBuilder, Circle, DrawingArea, DrawingBackend, LineSeries};
use plotters::style::Color as _;

use super::canvas::{self, color, DrawResult, Drawing, FigureError, PNG_SCALE};
use super::chart::{error, font_at, padded, px, GRID, HEIGHT, INK, WIDTH};

/// Best mean score per iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct ConvergencePlot {
    pub title: String,
    pub y_label: String,
    /// (iteration, best mean score), in iteration order; non-finite scores are skipped.
    pub points: Vec<(u32, f64)>,
}

/// The convergence plot of `points` ((iteration, best mean score) pairs), titled for a design.
pub fn convergence_plot(points: &[(u32, f64)]) -> ConvergencePlot {
    ConvergencePlot {
        title: "Design convergence".into(),
        y_label: "best mean score".into(),
        points: points.to_vec(),
    }
}

impl ConvergencePlot {
    /// Writes the plot to `path`, as SVG or PNG after its extension.
    pub fn save(&self, path: &std::path::Path) -> Result<(), FigureError> {
        canvas::save(self, path)
    }

    /// The plot as a standalone SVG document.
    pub fn to_svg(&self) -> Result<String, FigureError> {
        canvas::to_svg(self)
    }

    /// The plot as a PNG image at [`PNG_SCALE`] pixels per SVG pixel.
    pub fn to_png(&self) -> Result<Vec<u8>, FigureError> {
        canvas::to_png(self, PNG_SCALE)
    }

    fn finite(&self) -> impl Iterator<Item = (u32, f64)> + '_ {
        self.points.iter().copied().filter(|(_, y)| y.is_finite())
    }
}

impl Drawing for ConvergencePlot {
    fn size(&self) -> (f64, f64) {
        (WIDTH, HEIGHT)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>, scale: f64) -> DrawResult {
        area.fill(&color([255, 255, 255])).map_err(error::<DB>)?;
        let first = self.finite().map(|(x, _)| x).min().unwrap_or(0);
        let last = self
            .finite()
            .map(|(x, _)| x)
            .max()
            .unwrap_or(1)
            .max(first + 1);
        let low = self.finite().map(|(_, y)| y).fold(f64::INFINITY, f64::min);
        let high = self
            .finite()
            .map(|(_, y)| y)
            .fold(f64::NEG_INFINITY, f64::max);
        let (low, high) = padded(low, high);
        let mut chart = ChartBuilder::on(area)
            .caption(&self.title, font_at(18.0, scale))
            .margin(px(12.0, scale))
            .x_label_area_size(px(44.0, scale))
            .y_label_area_size(px(64.0, scale))
            .build_cartesian_2d(first..last, low..high)
            .map_err(error::<DB>)?;
        let labels = ((last - first + 1) as usize).min(12);
        chart
            .configure_mesh()
            .x_labels(labels)
            .x_desc("iteration")
            .y_desc(self.y_label.as_str())
            .label_style(font_at(13.0, scale).color(&color(INK)))
            .axis_desc_style(font_at(13.0, scale).color(&color(INK)))
            .axis_style(color(INK).stroke_width(px(1.0, scale).max(1) as u32))
            .bold_line_style(color(GRID).stroke_width(px(1.0, scale).max(1) as u32))
            .light_line_style(color([255, 255, 255]))
            .draw()
            .map_err(error::<DB>)?;
        let line = color(INK).stroke_width(px(2.0, scale).max(1) as u32);
        chart
            .draw_series(LineSeries::new(self.finite(), line))
            .map_err(error::<DB>)?;
        let dot = color(INK).filled();
        let radius = px(3.0, scale).max(1);
        chart
            .draw_series(self.finite().map(|p| Circle::new(p, radius, dot)))
            .map_err(error::<DB>)?;
        Ok(())
    }
}
