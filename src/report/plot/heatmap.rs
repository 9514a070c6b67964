//! Heat maps with a diverging colour scale centred on zero (residual maps: seat × offset).

use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::{backend_err, tick, Axis, PlotError, DEFAULT_SIZE};

/// A grid of values over (x, y) cell centres, e.g. measured − simulated deflection per loaded
/// seat (x) and offset (y). `None` cells (not measured) are drawn grey.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HeatMap {
    /// Title above the map.
    pub title: String,
    /// Horizontal axis.
    pub x: Axis,
    /// Vertical axis.
    pub y: Axis,
    /// The mapped quantity (legend title), e.g. `residual [mm]`.
    pub value: Axis,
    /// Cell centres along x, strictly increasing.
    pub x_centres: Vec<f64>,
    /// Cell centres along y, strictly increasing.
    pub y_centres: Vec<f64>,
    /// `values[j][i]` at (`x_centres[i]`, `y_centres[j]`).
    pub values: Vec<Vec<Option<f64>>>,
    /// Colour-scale limit: ±limit map to full blue/red. `None`: the largest |value|.
    pub limit: Option<f64>,
    /// Size in pixels.
    pub size: (u32, u32),
}

impl HeatMap {
    /// A map with the default size and an automatic symmetric limit.
    pub fn new(
        title: impl Into<String>,
        x: Axis,
        y: Axis,
        value: Axis,
        x_centres: Vec<f64>,
        y_centres: Vec<f64>,
        values: Vec<Vec<Option<f64>>>,
    ) -> Self {
        Self {
            title: title.into(),
            x,
            y,
            value,
            x_centres,
            y_centres,
            values,
            limit: None,
            size: DEFAULT_SIZE,
        }
    }
}

const NEGATIVE: (f64, f64, f64) = (33.0, 102.0, 172.0);
const POSITIVE: (f64, f64, f64) = (178.0, 24.0, 43.0);
const MISSING: RGBColor = RGBColor(200, 200, 200);

/// Diverging colour for `t` in [−1, 1]: blue → white → red.
pub fn diverging(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(-1.0, 1.0)
    } else {
        0.0
    };
    let (r, g, b) = if t < 0.0 { NEGATIVE } else { POSITIVE };
    let a = t.abs();
    let mix = |c: f64| (255.0 + (c - 255.0) * a).round() as u8;
    RGBColor(mix(r), mix(g), mix(b))
}

/// Cell edges around strictly increasing centres (midpoints; ends mirror the first and last
/// half gap; a single centre gets ±0.5).
fn edges(c: &[f64]) -> Vec<f64> {
    match c {
        [] => Vec::new(),
        [x] => vec![x - 0.5, x + 0.5],
        _ => {
            let mut e = Vec::with_capacity(c.len() + 1);
            e.push(c[0] - (c[1] - c[0]) / 2.0);
            e.extend(c.windows(2).map(|w| (w[0] + w[1]) / 2.0));
            let n = c.len();
            e.push(c[n - 1] + (c[n - 1] - c[n - 2]) / 2.0);
            e
        }
    }
}

fn check(h: &HeatMap) -> Result<f64, PlotError> {
    let shape = |reason: String| PlotError::Shape {
        plot: h.title.clone(),
        reason,
    };
    if h.x_centres.is_empty() || h.y_centres.is_empty() {
        return Err(PlotError::Empty {
            plot: h.title.clone(),
            what: "the grid".into(),
        });
    }
    for (name, c) in [("x", &h.x_centres), ("y", &h.y_centres)] {
        if c.iter().any(|v| !v.is_finite()) {
            return Err(PlotError::NotFinite {
                plot: h.title.clone(),
                what: format!("a {name} centre"),
            });
        }
        if c.windows(2).any(|w| w[1] <= w[0]) {
            return Err(shape(format!("{name} centres must increase strictly")));
        }
    }
    if h.values.len() != h.y_centres.len() {
        return Err(shape(format!(
            "{} rows of values for {} y centres",
            h.values.len(),
            h.y_centres.len()
        )));
    }
    if let Some((j, row)) = h
        .values
        .iter()
        .enumerate()
        .find(|(_, r)| r.len() != h.x_centres.len())
    {
        return Err(shape(format!(
            "row {j} has {} values for {} x centres",
            row.len(),
            h.x_centres.len()
        )));
    }
    let all = h.values.iter().flatten().flatten();
    if all.clone().any(|v| !v.is_finite()) {
        return Err(PlotError::NotFinite {
            plot: h.title.clone(),
            what: "a cell value".into(),
        });
    }
    let limit = match h.limit {
        Some(l) if l.is_finite() && l > 0.0 => l,
        Some(l) => return Err(shape(format!("colour limit {l} must be positive"))),
        None => all.fold(0.0_f64, |m, v| m.max(v.abs())),
    };
    Ok(if limit > 0.0 { limit } else { 1.0 })
}

/// Draws the map with a colour-bar legend on the right.
pub fn heat_map(h: &HeatMap) -> Result<String, PlotError> {
    let limit = check(h)?;
    let xe = edges(&h.x_centres);
    let ye = edges(&h.y_centres);
    let err = |e: &dyn std::fmt::Display| backend_err(&h.title, e);
    let legend_width = 120;
    if h.size.0 < 300 || h.size.1 < 200 {
        return Err(PlotError::Shape {
            plot: h.title.clone(),
            reason: format!("size {}×{} px is too small", h.size.0, h.size.1),
        });
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, h.size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let (main, side) = root.split_horizontally(h.size.0 - legend_width);
        let mut chart = ChartBuilder::on(&main)
            .caption(&h.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(xe[0]..xe[xe.len() - 1], ye[0]..ye[ye.len() - 1])
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(h.x.title())
            .y_desc(h.y.title())
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 15))
            .draw()
            .map_err(|e| err(&e))?;
        let cells = h.values.iter().enumerate().flat_map(|(j, row)| {
            let (xe, ye) = (&xe, &ye);
            row.iter().enumerate().map(move |(i, v)| {
                let colour = v.map_or(MISSING, |v| diverging(v / limit));
                Rectangle::new([(xe[i], ye[j]), (xe[i + 1], ye[j + 1])], colour.filled())
            })
        });
        chart.draw_series(cells).map_err(|e| err(&e))?;

        // Colour bar: 101 bands from −limit to +limit.
        let mut bar = ChartBuilder::on(&side)
            .margin_top(50)
            .margin_bottom(57)
            .margin_right(10)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..1.0, -limit..limit)
            .map_err(|e| err(&e))?;
        // Ticks within 1e-9 of the limit from zero are zero (no `-5.551e-17`).
        let bar_tick = |v: &f64| tick(&if v.abs() < limit * 1e-9 { 0.0 } else { *v });
        bar.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc(h.value.title())
            .y_label_formatter(&bar_tick)
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 15))
            .y_labels(5)
            .draw()
            .map_err(|e| err(&e))?;
        let bands = 101;
        let step = 2.0 * limit / bands as f64;
        bar.draw_series((0..bands).map(|k| {
            let lo = -limit + k as f64 * step;
            let t = (lo + step / 2.0) / limit;
            Rectangle::new([(0.0, lo), (1.0, lo + step)], diverging(t).filled())
        }))
        .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    Ok(svg)
}
