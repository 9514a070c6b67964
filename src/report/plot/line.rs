//! Line plots on linear or log–log axes.

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::{backend_err, padded, series_colour, tick, Axis, PlotError, DEFAULT_SIZE};

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum SeriesStyle {
    /// A line through the points.
    Line,
    /// Circles at the points (measured data).
    Markers,
    /// Both.
    LineAndMarkers,
}

/// One named series of (x, y) points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Series {
    /// Legend entry (empty: no legend entry).
    pub name: String,
    /// Points in the axes' units.
    pub points: Vec<(f64, f64)>,
    /// Drawing style.
    pub style: SeriesStyle,
}

impl Series {
    /// A series drawn as a line.
    pub fn line(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            name: name.into(),
            points,
            style: SeriesStyle::Line,
        }
    }

    /// A series drawn as markers.
    pub fn markers(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            name: name.into(),
            points,
            style: SeriesStyle::Markers,
        }
    }
}

/// A vertical line across the plot at `x`, labelled at the top.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MarkerLine {
    /// Position on the x axis.
    pub x: f64,
    /// Label, e.g. `seat spacing 0.6 m` or `bogie bounce 20.4 Hz`.
    pub label: String,
}

/// Where the legend box sits inside the plot.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum LegendPosition {
    /// Top right (default).
    #[default]
    UpperRight,
    /// Top left.
    UpperLeft,
    /// Bottom left (log–log spectra with marker lines at high wavenumbers).
    LowerLeft,
    /// Bottom right.
    LowerRight,
}

/// A line plot (linear axes with [`line_plot`], logarithmic with [`loglog_plot`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinePlot {
    /// Title above the plot.
    pub title: String,
    /// Horizontal axis.
    pub x: Axis,
    /// Vertical axis.
    pub y: Axis,
    /// Series, drawn in order with palette colours.
    pub series: Vec<Series>,
    /// Vertical marker lines.
    pub markers: Vec<MarkerLine>,
    /// Legend placement.
    pub legend: LegendPosition,
    /// Size in pixels (width, height).
    pub size: (u32, u32),
}

impl LinePlot {
    /// A plot with the default size and no series yet.
    pub fn new(title: impl Into<String>, x: Axis, y: Axis) -> Self {
        Self {
            title: title.into(),
            x,
            y,
            series: Vec::new(),
            markers: Vec::new(),
            legend: LegendPosition::default(),
            size: DEFAULT_SIZE,
        }
    }

    /// Adds a series.
    pub fn with(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }

    /// Adds a vertical marker line.
    pub fn marker(mut self, x: f64, label: impl Into<String>) -> Self {
        self.markers.push(MarkerLine {
            x,
            label: label.into(),
        });
        self
    }
}

fn check(p: &LinePlot) -> Result<(), PlotError> {
    if p.series.iter().all(|s| s.points.is_empty()) {
        return Err(PlotError::Empty {
            plot: p.title.clone(),
            what: "every series".into(),
        });
    }
    for s in &p.series {
        if s.points
            .iter()
            .any(|(x, y)| !x.is_finite() || !y.is_finite())
        {
            return Err(PlotError::NotFinite {
                plot: p.title.clone(),
                what: format!("series `{}`", s.name),
            });
        }
    }
    if p.markers.iter().any(|m| !m.x.is_finite()) {
        return Err(PlotError::NotFinite {
            plot: p.title.clone(),
            what: "a marker line".into(),
        });
    }
    if p.size.0 < 200 || p.size.1 < 150 {
        return Err(PlotError::Shape {
            plot: p.title.clone(),
            reason: format!("size {}×{} px is too small", p.size.0, p.size.1),
        });
    }
    Ok(())
}

fn extent<'a>(points: impl Iterator<Item = &'a f64>) -> Option<(f64, f64)> {
    points.fold(None, |acc, &v| match acc {
        None => Some((v, v)),
        Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
    })
}

/// A plot on linear axes (5 % padding around the data and marker lines).
pub fn line_plot(p: &LinePlot) -> Result<String, PlotError> {
    check(p)?;
    let pts = || p.series.iter().flat_map(|s| s.points.iter());
    let xs = extent(pts().map(|(x, _)| x).chain(p.markers.iter().map(|m| &m.x)));
    let ys = extent(pts().map(|(_, y)| y));
    let (Some((x0, x1)), Some((y0, y1))) = (xs, ys) else {
        return Err(PlotError::Empty {
            plot: p.title.clone(),
            what: "every series".into(),
        });
    };
    let (x0, x1) = padded(x0, x1, 0.02);
    let (y0, y1) = padded(y0, y1, 0.05);
    draw(p, &p.series, x0..x1, y0..y1, (y0, y1))
}

/// A plot on log–log axes (for PSD and ESD). Points with x ≤ 0 or y ≤ 0 cannot be shown and
/// are left out (the DC bin of a spectrum, exact zeros); a series left with no point is an
/// error, and so is a marker line at x ≤ 0.
pub fn loglog_plot(p: &LinePlot) -> Result<String, PlotError> {
    check(p)?;
    let series: Vec<Series> = p
        .series
        .iter()
        .map(|s| Series {
            points: s
                .points
                .iter()
                .copied()
                .filter(|&(x, y)| x > 0.0 && y > 0.0)
                .collect(),
            ..s.clone()
        })
        .collect();
    if let Some(s) = series
        .iter()
        .zip(&p.series)
        .find(|(s, o)| s.points.is_empty() && !o.points.is_empty())
    {
        return Err(PlotError::Shape {
            plot: p.title.clone(),
            reason: format!("series `{}` has no positive point for log axes", s.0.name),
        });
    }
    if let Some(m) = p.markers.iter().find(|m| m.x <= 0.0) {
        return Err(PlotError::Shape {
            plot: p.title.clone(),
            reason: format!(
                "marker `{}` at x = {} cannot be shown on a log axis",
                m.label, m.x
            ),
        });
    }
    let pts = || series.iter().flat_map(|s| s.points.iter());
    let xs = extent(pts().map(|(x, _)| x).chain(p.markers.iter().map(|m| &m.x)));
    let ys = extent(pts().map(|(_, y)| y));
    let (Some((x0, x1)), Some((y0, y1))) = (xs, ys) else {
        return Err(PlotError::Empty {
            plot: p.title.clone(),
            what: "every series".into(),
        });
    };
    // Whole decades would waste space on a narrow band; 10 % margins on the log scale instead.
    let widen = |lo: f64, hi: f64| {
        if hi > lo {
            let r = (hi / lo).powf(0.03);
            (lo / r, hi * r)
        } else {
            (lo / 2.0, hi * 2.0)
        }
    };
    let (x0, x1) = widen(x0, x1);
    let (y0, y1) = widen(y0, y1);
    draw(
        p,
        &series,
        (x0..x1).log_scale(),
        (y0..y1).log_scale(),
        (y0, y1),
    )
}

fn draw<XR, YR>(
    p: &LinePlot,
    series: &[Series],
    x: XR,
    y: YR,
    y_span: (f64, f64),
) -> Result<String, PlotError>
where
    XR: AsRangedCoord<Value = f64>,
    YR: AsRangedCoord<Value = f64>,
    XR::CoordDescType: ValueFormatter<f64>,
    YR::CoordDescType: ValueFormatter<f64>,
{
    let err = |e: &dyn std::fmt::Display| backend_err(&p.title, e);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, p.size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&p.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(x, y)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc(p.x.title())
            .y_desc(p.y.title())
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 15))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| err(&e))?;
        for m in &p.markers {
            let grey = RGBColor(110, 110, 110);
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(m.x, y_span.0), (m.x, y_span.1)],
                    6,
                    4,
                    grey.stroke_width(1),
                ))
                .map_err(|e| err(&e))?;
            // Vertical text beside the line, reading downwards from the top: labels of close
            // markers do not collide and none is cut off at the plot's edge.
            let style = ("sans-serif", 12)
                .into_font()
                .transform(FontTransform::Rotate90)
                .color(&grey);
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at((m.x, y_span.1)) + Text::new(m.label.clone(), (16, 6), style),
                ))
                .map_err(|e| err(&e))?;
        }
        let mut legend = false;
        for (i, s) in series.iter().enumerate() {
            let colour = series_colour(i);
            let pts = s.points.iter().copied();
            let anno = match s.style {
                SeriesStyle::Line => chart
                    .draw_series(LineSeries::new(pts, colour.stroke_width(2)))
                    .map_err(|e| err(&e))?,
                SeriesStyle::Markers => chart
                    .draw_series(pts.map(|pt| Circle::new(pt, 3, colour.filled())))
                    .map_err(|e| err(&e))?,
                SeriesStyle::LineAndMarkers => {
                    chart
                        .draw_series(pts.clone().map(|pt| Circle::new(pt, 3, colour.filled())))
                        .map_err(|e| err(&e))?;
                    chart
                        .draw_series(LineSeries::new(pts, colour.stroke_width(2)))
                        .map_err(|e| err(&e))?
                }
            };
            if !s.name.is_empty() {
                legend = true;
                // One element type for every style: a line (a lone point for markers only)
                // and a dot (radius 0 for lines only).
                let (path, radius) = match s.style {
                    SeriesStyle::Line => (vec![(0, 0), (20, 0)], 0),
                    SeriesStyle::Markers => (vec![(10, 0)], 3),
                    SeriesStyle::LineAndMarkers => (vec![(0, 0), (20, 0)], 3),
                };
                anno.label(s.name.clone()).legend(move |(lx, ly)| {
                    EmptyElement::at((lx, ly))
                        + PathElement::new(path.clone(), colour.stroke_width(2))
                        + Circle::new((10, 0), radius, colour.filled())
                });
            }
        }
        if legend {
            chart
                .configure_series_labels()
                .position(match p.legend {
                    LegendPosition::UpperRight => SeriesLabelPosition::UpperRight,
                    LegendPosition::UpperLeft => SeriesLabelPosition::UpperLeft,
                    LegendPosition::LowerLeft => SeriesLabelPosition::LowerLeft,
                    LegendPosition::LowerRight => SeriesLabelPosition::LowerRight,
                })
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(160, 160, 160))
                .draw()
                .map_err(|e| err(&e))?;
        }
        root.present().map_err(|e| err(&e))?;
    }
    Ok(svg)
}
