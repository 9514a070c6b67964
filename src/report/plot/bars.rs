//! Bar charts (named categories) and histograms (bins with edges).

use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::{backend_err, padded, series_colour, tick, Axis, PlotError, DEFAULT_SIZE};

/// Bars for named categories, e.g. DLF per scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BarChart {
    /// Title above the chart.
    pub title: String,
    /// Category axis title.
    pub x: Axis,
    /// Value axis.
    pub y: Axis,
    /// (category label, value) in display order.
    pub bars: Vec<(String, f64)>,
    /// Size in pixels.
    pub size: (u32, u32),
}

/// A histogram: values over bins given by their edges, e.g. the statistical frequency
/// distribution of the dynamic wheel load in % of samples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HistogramPlot {
    /// Title above the chart.
    pub title: String,
    /// Binned quantity.
    pub x: Axis,
    /// Count, share, density, …
    pub y: Axis,
    /// Bin edges, strictly increasing (one more than `values`).
    pub edges: Vec<f64>,
    /// Value of each bin.
    pub values: Vec<f64>,
    /// Size in pixels.
    pub size: (u32, u32),
}

impl BarChart {
    /// A chart with the default size.
    pub fn new(title: impl Into<String>, x: Axis, y: Axis, bars: Vec<(String, f64)>) -> Self {
        Self {
            title: title.into(),
            x,
            y,
            bars,
            size: DEFAULT_SIZE,
        }
    }
}

impl HistogramPlot {
    /// A histogram with the default size.
    pub fn new(
        title: impl Into<String>,
        x: Axis,
        y: Axis,
        edges: Vec<f64>,
        values: Vec<f64>,
    ) -> Self {
        Self {
            title: title.into(),
            x,
            y,
            edges,
            values,
            size: DEFAULT_SIZE,
        }
    }
}

/// Value range of bars drawn from 0: always includes 0.
fn value_range(
    plot: &str,
    values: impl Iterator<Item = f64> + Clone,
) -> Result<(f64, f64), PlotError> {
    if values.clone().any(|v| !v.is_finite()) {
        return Err(PlotError::NotFinite {
            plot: plot.to_owned(),
            what: "a bar value".into(),
        });
    }
    let lo = values.clone().fold(0.0_f64, f64::min);
    let hi = values.fold(0.0_f64, f64::max);
    let (l, h) = padded(lo, hi, 0.05);
    Ok((
        if lo >= 0.0 { 0.0 } else { l },
        if hi <= 0.0 { 0.0 } else { h },
    ))
}

/// Draws bars for named categories (labels under each bar).
pub fn bar_chart(c: &BarChart) -> Result<String, PlotError> {
    if c.bars.is_empty() {
        return Err(PlotError::Empty {
            plot: c.title.clone(),
            what: "the bar list".into(),
        });
    }
    let (y0, y1) = value_range(&c.title, c.bars.iter().map(|b| b.1))?;
    let n = c.bars.len();
    let labels: Vec<String> = c.bars.iter().map(|b| b.0.clone()).collect();
    let label_of = move |x: &f64| -> String {
        let i = x.round();
        if (x - i).abs() < 1e-9 && i >= 0.0 {
            labels.get(i as usize).cloned().unwrap_or_default()
        } else {
            String::new()
        }
    };
    let err = |e: &dyn std::fmt::Display| backend_err(&c.title, e);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, c.size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&c.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(-0.6..(n as f64 - 0.4), y0..y1)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(n)
            .x_desc(c.x.title())
            .y_desc(c.y.title())
            .x_label_formatter(&label_of)
            .y_label_formatter(&tick)
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 15))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| err(&e))?;
        let colour = series_colour(0);
        chart
            .draw_series(c.bars.iter().enumerate().map(|(i, (_, v))| {
                let x = i as f64;
                Rectangle::new([(x - 0.35, 0.0), (x + 0.35, *v)], colour.filled())
            }))
            .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    Ok(svg)
}

/// Draws a histogram from bin edges and values.
pub fn histogram(h: &HistogramPlot) -> Result<String, PlotError> {
    if h.values.is_empty() {
        return Err(PlotError::Empty {
            plot: h.title.clone(),
            what: "the bin list".into(),
        });
    }
    if h.edges.len() != h.values.len() + 1 {
        return Err(PlotError::Shape {
            plot: h.title.clone(),
            reason: format!(
                "{} bins need {} edges, got {}",
                h.values.len(),
                h.values.len() + 1,
                h.edges.len()
            ),
        });
    }
    if h.edges.iter().any(|e| !e.is_finite()) {
        return Err(PlotError::NotFinite {
            plot: h.title.clone(),
            what: "a bin edge".into(),
        });
    }
    if h.edges.windows(2).any(|w| w[1] <= w[0]) {
        return Err(PlotError::Shape {
            plot: h.title.clone(),
            reason: "bin edges must increase strictly".into(),
        });
    }
    let (y0, y1) = value_range(&h.title, h.values.iter().copied())?;
    let (x0, x1) = (h.edges[0], h.edges[h.edges.len() - 1]);
    let err = |e: &dyn std::fmt::Display| backend_err(&h.title, e);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, h.size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&h.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_desc(h.x.title())
            .y_desc(h.y.title())
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 15))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| err(&e))?;
        let colour = series_colour(0);
        chart
            .draw_series(
                h.values.iter().zip(h.edges.windows(2)).map(|(v, w)| {
                    Rectangle::new([(w[0], 0.0), (w[1], *v)], colour.mix(0.8).filled())
                }),
            )
            .map_err(|e| err(&e))?;
        chart
            .draw_series(
                h.values
                    .iter()
                    .zip(h.edges.windows(2))
                    .map(|(v, w)| Rectangle::new([(w[0], 0.0), (w[1], *v)], WHITE.stroke_width(1))),
            )
            .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    Ok(svg)
}
