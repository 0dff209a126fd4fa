//! The state-occupancy plot of `pfsm values --plot`: the share of control steps spent in each
//! state of the machine that ran, one bar per state.

use plotters::coord::Shift;
use plotters::prelude::{
    ChartBuilder, DrawingArea, DrawingBackend, IntoSegmentedCoord, Rectangle, SegmentValue,
};
use plotters::style::Color as _;

use super::canvas::{self, color, DrawResult, Drawing, FigureError, PNG_SCALE};
use super::chart::{error, font_at, px, BAR, GRID, HEIGHT, INK, WIDTH};

/// One bar: a state's label (e.g. `S0 exploration`) and its time share in [0, 1].
#[derive(Debug, Clone, PartialEq)]
pub struct Occupancy {
    pub label: String,
    pub time_share: f64,
}

/// Time share per state.
#[derive(Debug, Clone, PartialEq)]
pub struct OccupancyPlot {
    pub title: String,
    pub states: Vec<Occupancy>,
}

impl OccupancyPlot {
    /// The occupancy plot of `(label, time share)` pairs, one per state.
    pub fn new(states: impl IntoIterator<Item = (String, f64)>) -> Self {
        Self {
            title: "State occupancy".into(),
            states: states
                .into_iter()
                .map(|(label, time_share)| Occupancy { label, time_share })
                .collect(),
        }
    }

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
}

impl Drawing for OccupancyPlot {
    fn size(&self) -> (f64, f64) {
        // Wide enough for every label under its bar.
        let widest = self
            .states
            .iter()
            .map(|s| super::font::text_width(&s.label, 13.0) + 16.0)
            .fold(0.0, f64::max);
        (WIDTH.max(96.0 + widest * self.states.len() as f64), HEIGHT)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>, scale: f64) -> DrawResult {
        area.fill(&color([255, 255, 255])).map_err(error::<DB>)?;
        let count = self.states.len().max(1) as u32;
        let mut chart = ChartBuilder::on(area)
            .caption(&self.title, font_at(18.0, scale))
            .margin(px(12.0, scale))
            .x_label_area_size(px(44.0, scale))
            .y_label_area_size(px(64.0, scale))
            // An integer range includes its end: segments 0..=count-1, one per state.
            .build_cartesian_2d((0..count - 1).into_segmented(), 0.0..1.0)
            .map_err(error::<DB>)?;
        let label = |v: &SegmentValue<u32>| match v {
            SegmentValue::CenterOf(i) => self
                .states
                .get(*i as usize)
                .map_or_else(String::new, |s| s.label.clone()),
            _ => String::new(),
        };
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(count as usize)
            .x_label_formatter(&label)
            .y_label_formatter(&|v| format!("{:.0}%", 100.0 * v))
            .y_desc("share of control steps")
            .label_style(font_at(13.0, scale).color(&color(INK)))
            .axis_desc_style(font_at(13.0, scale).color(&color(INK)))
            .axis_style(color(INK).stroke_width(px(1.0, scale).max(1) as u32))
            .bold_line_style(color(GRID).stroke_width(px(1.0, scale).max(1) as u32))
            .light_line_style(color([255, 255, 255]))
            .draw()
            .map_err(error::<DB>)?;
        let bars = self.states.iter().enumerate().map(|(i, s)| {
            let i = i as u32;
            let share = if s.time_share.is_finite() {
                s.time_share.clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut bar = Rectangle::new(
                [
                    (SegmentValue::Exact(i), 0.0),
                    (SegmentValue::Exact(i + 1), share),
                ],
                color(BAR).filled(),
            );
            bar.set_margin(0, 0, px(16.0, scale) as u32, px(16.0, scale) as u32);
            bar
        });
        chart.draw_series(bars).map_err(error::<DB>)?;
        Ok(())
    }
}
