//! Figures drawn with plotters, as SVG and PNG, with an embedded font so they render the same
//! on every machine: the reproduction's box plots, a design's convergence and a machine's state
//! occupancy.

mod canvas;
mod chart;
pub mod convergence;
pub mod figure;
pub mod font;
mod layout;
pub mod occupancy;
mod scene;

pub use canvas::{save, Drawing, FigureError, Rgb, MAX_SIDE, PNG_SCALE};
pub use convergence::{convergence_plot, ConvergencePlot};
pub use figure::{box_stats, BoxPlot, BoxStats, Group, Panel, PALETTE};
pub use occupancy::{Occupancy, OccupancyPlot};
