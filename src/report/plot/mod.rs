//! SVG plots for reports: data in, SVG text out (plotters' SVG backend).
//!
//! Every helper is deterministic: the same data give the same SVG byte for byte (no clock, no
//! random ids, fixed palette, fixed number formatting of tick labels). Axes carry their unit in
//! the label (`offset [m]`). Non-finite data are an error, not a silently broken figure.
//!
//! - [`line_plot`] / [`loglog_plot`]: several series, optional markers, vertical marker lines
//!   with labels (rail-seat spacing peaks, vehicle modes).
//! - [`bar_chart`] / [`histogram`].
//! - [`heat_map`]: e.g. seat × offset residuals, diverging colour scale centred on 0, legend.

mod bars;
mod heatmap;
mod line;

pub use bars::{bar_chart, histogram, BarChart, HistogramPlot};
pub use heatmap::{heat_map, HeatMap};
pub use line::{line_plot, loglog_plot, LegendPosition, LinePlot, MarkerLine, Series, SeriesStyle};

use plotters::style::RGBColor;
use serde::{Deserialize, Serialize};

/// An axis title with its unit.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Axis {
    /// What is plotted, e.g. `rail deflection`.
    pub label: String,
    /// Its unit, e.g. `mm` (`None` for dimensionless quantities).
    pub unit: Option<String>,
}

impl Axis {
    /// An axis with a unit.
    pub fn new(label: impl Into<String>, unit: &str) -> Self {
        Self {
            label: label.into(),
            unit: Some(unit.to_owned()),
        }
    }

    /// A dimensionless axis.
    pub fn plain(label: impl Into<String>) -> Self {
        Self {
            label: label.into(),
            unit: None,
        }
    }

    /// `label [unit]`.
    pub fn title(&self) -> String {
        match &self.unit {
            Some(u) if !u.is_empty() => format!("{} [{u}]", self.label),
            _ => self.label.clone(),
        }
    }
}

/// Why a plot could not be drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlotError {
    /// Nothing to plot.
    #[error("plot `{plot}`: {what} is empty")]
    Empty {
        /// Plot title.
        plot: String,
        /// What is empty.
        what: String,
    },
    /// A NaN or infinite value.
    #[error("plot `{plot}`: {what} holds a value that is not finite")]
    NotFinite {
        /// Plot title.
        plot: String,
        /// Where.
        what: String,
    },
    /// Inconsistent input sizes or ordering.
    #[error("plot `{plot}`: {reason}")]
    Shape {
        /// Plot title.
        plot: String,
        /// What is wrong.
        reason: String,
    },
    /// The drawing backend failed.
    #[error("plot `{plot}`: drawing failed: {reason}")]
    Backend {
        /// Plot title.
        plot: String,
        /// Backend message.
        reason: String,
    },
}

/// Default figure size in pixels.
pub const DEFAULT_SIZE: (u32, u32) = (800, 500);

/// Colour-blind-safe qualitative palette (Okabe–Ito), cycled by series index.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(230, 159, 0),
    RGBColor(0, 0, 0),
    RGBColor(240, 228, 66),
];

/// The palette colour of series `i`.
pub fn series_colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Tick label text: 4 significant digits, no trailing zeros, no `-0`.
pub(crate) fn tick(v: &f64) -> String {
    super::format::significant(*v, 4)
}

/// Backend error → [`PlotError`].
pub(crate) fn backend_err(plot: &str, e: impl std::fmt::Display) -> PlotError {
    PlotError::Backend {
        plot: plot.to_owned(),
        reason: e.to_string(),
    }
}

/// `(lo, hi)` widened so that `lo < hi` and padded by `pad` of the span on each side.
pub(crate) fn padded(lo: f64, hi: f64, pad: f64) -> (f64, f64) {
    if hi > lo {
        let d = (hi - lo) * pad;
        (lo - d, hi + d)
    } else {
        let d = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        (lo - d, hi + d)
    }
}
