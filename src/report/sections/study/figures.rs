//! The study's figures: Figure 50 (DLF against speed for Y = 6 with the §6.4 limit curve and
//! the DB 1993 estimate) and the ESD overlays of Figures 55–59.

use super::Run;
use crate::analytic::{
    db1993, limit_curve, Db1993, TrackQuality, TrainType, LIMIT_CURVE_MAX_KMH, LIMIT_CURVE_MIN_KMH,
    T_99_7,
};
use crate::exec::ExecError;
use crate::ir;
use crate::report::plot::{line_plot, loglog_plot, Axis, LegendPosition, LinePlot, Series};
use crate::report::Figure;

/// Geometry level of Figure 50 (AKFF).
const FIGURE50_Y: u8 = 6;
/// Spectra are drawn down to this fraction of their peak.
const SPECTRUM_FLOOR: f64 = 1e-8;

fn plot_err(span: crate::syntax::Span) -> impl Fn(crate::report::plot::PlotError) -> ExecError {
    move |e| ExecError::solver(span, "study figure", e)
}

/// Figure 50: the Y = 6, Z = 0 runs' DLF over speed, the limit curve over its validity and
/// DB 1993 (very good track, passenger) for reference.
pub(super) fn figure50(
    study: &ir::Study,
    id: &str,
    runs: &[Run],
) -> Result<Option<Figure>, ExecError> {
    let mut pts: Vec<(f64, f64)> = runs
        .iter()
        .filter(|r| r.y == FIGURE50_Y && r.z == 0)
        .map(|r| (r.speed_kmh, r.dlf()))
        .filter(|(_, d)| d.is_finite())
        .collect();
    if pts.is_empty() {
        return Ok(None);
    }
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let q = study.base.wheel_load.unwrap_or(105e3);
    let err = |e| ExecError::solver(study.span, "Figure 50", e);
    let mut limit = Vec::new();
    let mut db = Vec::new();
    let mut v = LIMIT_CURVE_MIN_KMH;
    while v <= LIMIT_CURVE_MAX_KMH + 1e-9 {
        limit.push((v, 100.0 * limit_curve(q, v).map_err(err)?.dlf));
        let d = db1993(&Db1993 {
            static_wheel_load_n: q,
            speed_kmh: v,
            t: T_99_7,
            n: TrackQuality::VeryGood.n(),
            train: TrainType::Passenger,
        })
        .map_err(|e| ExecError::solver(study.span, "Figure 50 (DB 1993)", e))?;
        db.push((v, 100.0 * d.dlf));
        v += 5.0;
    }
    let label = study
        .geometries
        .iter()
        .find(|g| g.index == FIGURE50_Y)
        .and_then(|g| g.label.clone())
        .unwrap_or_else(|| format!("Y = {FIGURE50_Y}"));
    let mut p = LinePlot::new(
        format!("DLF against speed, Y = {FIGURE50_Y} ({label}), Z = 0"),
        Axis::new("speed", "km/h"),
        Axis::new("DLF", "%"),
    )
    .with(Series {
        name: "simulated (leading wheel)".into(),
        points: pts,
        style: crate::report::plot::SeriesStyle::LineAndMarkers,
    })
    .with(Series::line("§6.4 limit curve (V² + 128000)/625000", limit))
    .with(Series::line("DB 1993, t = 3, n = 0.10, passenger", db));
    p.legend = LegendPosition::UpperLeft;
    Ok(Some(Figure::new(
        format!("{id}_figure50"),
        "DLF of the Y = 6 runs against speed with the dissertation's §6.4 limit curve (valid \
         60–300 km/h) and the DB 1993 estimate for very good track (Figure 50).",
        line_plot(&p).map_err(plot_err(study.span))?,
    )))
}

/// The ESD overlays: every hybrid run with its Z = 0 and Y = 0 partners that exist.
pub(super) fn esd_overlays(
    study: &ir::Study,
    id: &str,
    runs: &[Run],
    markers: &[(f64, String)],
) -> Result<Vec<Figure>, ExecError> {
    let mut out = Vec::new();
    for r in runs.iter().filter(|r| r.y > 0 && r.z > 0) {
        let partners: Vec<&Run> = [(r.y, 0u8), (0u8, r.z)]
            .iter()
            .filter_map(|(y, z)| runs.iter().find(|o| o.x == r.x && o.y == *y && o.z == *z))
            .collect();
        if partners.is_empty() {
            continue;
        }
        let mut p = LinePlot::new(
            format!(
                "ESD of the wheel load, runs {} at {:.0} km/h",
                r.code, r.speed_kmh
            ),
            Axis::new("frequency", "Hz"),
            Axis::new("ESD", "kN²/Hz"),
        );
        let mut top = 0.0f64;
        for run in std::iter::once(r).chain(partners) {
            let s = &run.result.esd;
            let peak = s.density.iter().fold(0.0f64, |m, d| m.max(*d));
            let pts: Vec<(f64, f64)> = s
                .points(0.0, f64::INFINITY)
                .into_iter()
                .filter(|(f, d)| *f > 0.0 && *d > SPECTRUM_FLOOR * peak)
                .collect();
            top = top.max(pts.last().map_or(0.0, |p| p.0));
            p = p.with(Series::line(format!("DVTI_{}", run.code), pts));
        }
        for (f, label) in markers {
            if *f < top {
                p = p.marker(*f, label.clone());
            }
        }
        if let Some(fp) = r.result.sleeper_passing_hz.filter(|f| *f < top) {
            p = p.marker(fp, format!("sleeper passing V/a {fp:.1} Hz"));
        }
        p.legend = LegendPosition::LowerLeft;
        out.push(Figure::new(
            format!("{id}_esd_{}", r.code),
            format!(
                "Filtered wheel-load ESD of DVTI_{} with its single-excitation partners (as \
                 Figures 55–59).",
                r.code
            ),
            loglog_plot(&p).map_err(plot_err(study.span))?,
        ));
    }
    Ok(out)
}
