//! Report sections of the closed loop on a wheel-load time series
//! ([`dvti_loop::DynamicReport`]): summary with RMS/max before and after, the structure tests
//! at the physical frequencies (V/a, V/(π·D), vehicle modes) before and after, the evidence
//! table, the fitted wheel flat, and figures of the wheel load (measured, base, fitted), the
//! residual before and after, and the residual's periodogram with V/(π·D) harmonics and V/a
//! marked.
//!
//! Units in the tables: kN, Hz, mm; residuals are model − measured.

use super::static_loop::named;
use super::tables::{evidence_table, interval_decimals, structure_table};
use crate::exec::closed_loop::DynamicSeries;
use crate::exec::ExecError;
use crate::format::{fixed, trimmed};
use crate::report::plot::{line_plot, loglog_plot, Axis, LegendPosition, LinePlot, Series};
use crate::report::sections::file_id;
use crate::report::{Cell, Figure, Section, Table};
use crate::syntax::Span;
use dvti_loop::dynamic_dip::DipEstimate;
use dvti_loop::dynamic_loop::FlatEstimate;
use dvti_loop::structure::StructureReport;
use dvti_loop::DynamicReport;
use dvti_signal::{periodogram, Detrend};

/// Most samples drawn in a time plot.
const MAX_PLOT_SAMPLES: usize = 4000;
/// Fewest samples in a windowed time plot.
const MIN_WINDOW: usize = 200;
/// Harmonics of the wheel-revolution frequency marked in the periodogram (the wheel-flat
/// candidate's default).
const MARKED_HARMONICS: usize = 8;
/// The periodogram is drawn down to this fraction of its peak (log axes need > 0).
const SPECTRUM_FLOOR: f64 = 1e-10;

fn kn(v: f64) -> f64 {
    v * 1e-3
}

fn dynamic_location_unit(name: &str) -> &'static str {
    match name {
        "local_transient" | "level_change" => " s",
        _ => " Hz",
    }
}

/// The tests with the level-change location (a sample index) turned into a time (s).
fn in_seconds(s: &StructureReport, sample_rate: f64) -> StructureReport {
    let mut s = s.clone();
    for t in s.tests.iter_mut().filter(|t| t.name == "level_change") {
        t.locations.iter_mut().for_each(|x| *x /= sample_rate);
    }
    s
}

fn bad_series(span: Span, what: String) -> ExecError {
    ExecError::solver(span, "closed-loop wheel-load report", what)
}

fn plot_err(span: Span) -> impl Fn(crate::report::plot::PlotError) -> ExecError {
    move |e| ExecError::solver(span, "closed-loop wheel-load figure", e)
}

/// Checks the series against the report (lengths, rate, finite values).
fn check(report: &DynamicReport, s: &DynamicSeries, span: Span) -> Result<(), ExecError> {
    if !(s.sample_rate.is_finite() && s.sample_rate > 0.0) {
        return Err(bad_series(
            span,
            format!("sample rate {} Hz is not positive", s.sample_rate),
        ));
    }
    let n = s.measured.len();
    if n < 2 || s.base.len() != n || s.fitted.len() != n {
        return Err(bad_series(
            span,
            format!(
                "series lengths differ or are too short: measured {n}, base {}, fitted {}",
                s.base.len(),
                s.fitted.len()
            ),
        ));
    }
    if report.n_samples != n {
        return Err(bad_series(
            span,
            format!(
                "the report covers {} samples but the series hold {n}",
                report.n_samples
            ),
        ));
    }
    for (what, v) in [
        ("measured", &s.measured),
        ("base", &s.base),
        ("fitted", &s.fitted),
    ] {
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(bad_series(
                span,
                format!("{what} wheel load is not finite at sample {i}"),
            ));
        }
    }
    Ok(())
}

/// The sections of a dynamic loop report, in reading order.
pub fn dynamic_loop_sections(
    id: &str,
    report: &DynamicReport,
    series: &DynamicSeries,
    span: Span,
) -> Result<Vec<Section>, ExecError> {
    check(report, series, span)?;
    let name = id;
    let id = format!("{}_dynloop", file_id(id, 't'));
    let r = report;
    let n = series.measured.len();
    let duration = n as f64 / series.sample_rate;
    let summary = summary_table(&id, r, duration);
    let mut first = Section::new("Closed loop: measured wheel load against the model")
        .paragraph(format!(
            "{} samples at {} Hz ({} s). Base model (no candidate effect): RMS error {} kN, \
             max {} kN (model − measured). {}. Final model: RMS {} kN, max {} kN, a \
             reduction by a factor {}.",
            r.n_samples,
            trimmed(r.sample_rate, 1),
            fixed(duration, 3),
            fixed(kn(r.rms_before), 3),
            fixed(kn(r.max_before), 3),
            r.decision,
            fixed(kn(r.rms_after), 3),
            fixed(kn(r.max_after), 3),
            fixed(r.reduction_factor, 2)
        ))
        .table(summary);
    if let Some(f) = &r.flat {
        first = first.table(flat_table(&id, f));
    }
    if let Some(d) = &r.dip {
        first = first.table(dip_table(&id, d));
    }
    let tests = tests_section(&id, r, series);
    let figures = figures_section(&id, r, series, span)?;
    Ok(named(vec![first, tests, figures], name))
}

/// The summary table: record, frequencies, errors before and after, decision.
fn summary_table(id: &str, r: &DynamicReport, duration: f64) -> Table {
    let text = |q: &str, v: String| vec![Cell::text(q), Cell::text(v), Cell::Empty];
    let num =
        |q: &str, v: f64, d: u8, unit: &str| vec![Cell::text(q), Cell::num(v, d), Cell::text(unit)];
    Table::new(
        format!("{id}_summary"),
        "Closed loop on the wheel load: summary",
    )
    .headline()
    .column("quantity", None)
    .column("value", None)
    .column("unit", None)
    .row(num("samples", r.n_samples as f64, 0, ""))
    .row(num("sample rate", r.sample_rate, 1, "Hz"))
    .row(num("duration", duration, 3, "s"))
    .row(num("wheel revolution V/(π·D)", r.revolution_hz, 3, "Hz"))
    .row(num("sleeper passing V/a", r.sleeper_passing_hz, 3, "Hz"))
    .row(num("RMS error before", kn(r.rms_before), 3, "kN"))
    .row(num("max |error| before", kn(r.max_before), 3, "kN"))
    .row(num("RMS error after", kn(r.rms_after), 3, "kN"))
    .row(num("max |error| after", kn(r.max_after), 3, "kN"))
    .row(num("RMS reduction factor", r.reduction_factor, 2, ""))
    .row(num(
        "robust noise sd of the final residual",
        kn(r.structure_after.noise_sd),
        3,
        "kN",
    ))
    .row(text("decision", r.decision.clone()))
}

/// The fitted wheel flat with its depth interval.
fn flat_table(id: &str, f: &FlatEstimate) -> Table {
    let depth_decimals = interval_decimals(f.depth_interval.0 * 1e3, f.depth_interval.1 * 1e3, 3);
    let circumference = 2.0 * std::f64::consts::PI * f.flat.wheel_radius;
    Table::new(format!("{id}_flat"), "Fitted wheel flat")
        .column("quantity", None)
        .column("value", None)
        .column("95 % lower", None)
        .column("95 % upper", None)
        .column("unit", None)
        .row(vec![
            Cell::text("depth"),
            Cell::num(f.flat.depth * 1e3, depth_decimals),
            Cell::num(f.depth_interval.0 * 1e3, depth_decimals),
            Cell::num(f.depth_interval.1 * 1e3, depth_decimals),
            Cell::text("mm"),
        ])
        .row(vec![
            Cell::text("length √(8·R·d)"),
            Cell::num(f.length * 1e3, 1),
            Cell::Empty,
            Cell::Empty,
            Cell::text("mm"),
        ])
        .row(vec![
            Cell::text("position along the tread (from the start of the record)"),
            Cell::num(f.flat.start, 3),
            Cell::Empty,
            Cell::Empty,
            Cell::text("m"),
        ])
        .row(vec![
            Cell::text("position angle"),
            Cell::num(360.0 * f.flat.start / circumference, 1),
            Cell::Empty,
            Cell::Empty,
            Cell::text("°"),
        ])
        .row(vec![
            Cell::text("wheel radius"),
            Cell::num(f.flat.wheel_radius * 1e3, 1),
            Cell::Empty,
            Cell::Empty,
            Cell::text("mm"),
        ])
}

/// The fitted rail dip with its depth interval.
fn dip_table(id: &str, d: &DipEstimate) -> Table {
    let depth_decimals = interval_decimals(d.depth_interval.0 * 1e3, d.depth_interval.1 * 1e3, 3);
    let row = |q: &str, v: f64, dec: u8, unit: &str| {
        vec![
            Cell::text(q),
            Cell::num(v, dec),
            Cell::Empty,
            Cell::Empty,
            Cell::text(unit),
        ]
    };
    Table::new(
        format!("{id}_dip"),
        "Fitted rail dip (dipped joint or local irregularity)",
    )
    .column("quantity", None)
    .column("value", None)
    .column("95 % lower", None)
    .column("95 % upper", None)
    .column("unit", None)
    .row(vec![
        Cell::text("depth"),
        Cell::num(d.dip.depth * 1e3, depth_decimals),
        Cell::num(d.depth_interval.0 * 1e3, depth_decimals),
        Cell::num(d.depth_interval.1 * 1e3, depth_decimals),
        Cell::text("mm"),
    ])
    .row(row("length", d.dip.length, 3, "m"))
    .row(row("start x0 (run coordinate)", d.dip.x0, 3, "m"))
    .row(row(
        "located at (largest local residual)",
        d.located_at_time,
        3,
        "s",
    ))
}

/// The structure tests before and after and the evidence table.
fn tests_section(id: &str, r: &DynamicReport, series: &DynamicSeries) -> Section {
    Section::new("Closed loop (wheel load): structure tests and evidence")
        .table(structure_table(
            format!("{id}_structure_before"),
            "Structure tests on the base model's residual",
            &in_seconds(&r.structure_before, series.sample_rate),
            dynamic_location_unit,
        ))
        .table(evidence_table(
            format!("{id}_evidence"),
            format!(
                "Evidence for every dynamic candidate ({} candidates; CV over contiguous time \
                 blocks; ΔBIC, ΔAIC against the base model)",
                r.rows.len()
            ),
            &r.rows,
            1e-3,
            "kN",
            "locations",
        ))
        .table(structure_table(
            format!("{id}_structure_after"),
            "Structure tests on the final model's residual",
            &in_seconds(&r.structure_after, series.sample_rate),
            dynamic_location_unit,
        ))
}

/// The plotted window: all samples of a short record, else 1.5 wheel revolutions (at most
/// `MAX_PLOT_SAMPLES`, at least `MIN_WINDOW`) around the largest base residual.
fn window(s: &DynamicSeries, revolution_hz: f64) -> (usize, usize) {
    let n = s.measured.len();
    let rev = if revolution_hz > 0.0 {
        (1.5 * s.sample_rate / revolution_hz).ceil()
    } else {
        f64::INFINITY
    };
    let len = if rev.is_finite() {
        (rev as usize).clamp(MIN_WINDOW, MAX_PLOT_SAMPLES)
    } else {
        MAX_PLOT_SAMPLES
    };
    if n <= len {
        return (0, n);
    }
    let peak = s
        .base
        .iter()
        .zip(&s.measured)
        .map(|(a, b)| (a - b).abs())
        .enumerate()
        .fold(
            (0, f64::NEG_INFINITY),
            |a, (i, v)| if v > a.1 { (i, v) } else { a },
        )
        .0;
    let start = peak.saturating_sub(len / 2).min(n - len);
    (start, start + len)
}

fn figures_section(
    id: &str,
    r: &DynamicReport,
    s: &DynamicSeries,
    span: Span,
) -> Result<Section, ExecError> {
    let fs = s.sample_rate;
    let (a, b) = window(s, r.revolution_hz);
    let t0 = a as f64 / fs;
    let t1 = b as f64 / fs;
    let pts = |v: &[f64]| -> Vec<(f64, f64)> {
        (a..b)
            .filter_map(|i| v.get(i).map(|x| (i as f64 / fs, kn(*x))))
            .collect()
    };
    let whole = a == 0 && b == s.measured.len();
    let window_text = if whole {
        "the whole record".to_string()
    } else {
        format!(
            "{}–{} s, a window around the largest base residual",
            fixed(t0, 3),
            fixed(t1, 3)
        )
    };
    let load = LinePlot::new(
        "Wheel load: measured, base model, final model",
        Axis::new("time", "s"),
        Axis::new("wheel load", "kN"),
    )
    .with(Series::line("measured", pts(&s.measured)))
    .with(Series::line("base model", pts(&s.base)))
    .with(Series::line("final model", pts(&s.fitted)));
    let res_before: Vec<f64> = s.base.iter().zip(&s.measured).map(|(m, x)| m - x).collect();
    let res_after: Vec<f64> = s
        .fitted
        .iter()
        .zip(&s.measured)
        .map(|(m, x)| m - x)
        .collect();
    let res = LinePlot::new(
        "Residual, model − measured",
        Axis::new("time", "s"),
        Axis::new("residual", "kN"),
    )
    .with(Series::line("base model", pts(&res_before)))
    .with(Series::line("final model", pts(&res_after)));
    let mut sec = Section::new("Closed loop (wheel load): figures")
        .figure(Figure::new(
            format!("{id}_load"),
            format!("Wheel load measured, base model and final model over {window_text}."),
            line_plot(&load).map_err(plot_err(span))?,
        ))
        .figure(Figure::new(
            format!("{id}_residual"),
            format!("Residual (model − measured) before and after, over {window_text}."),
            line_plot(&res).map_err(plot_err(span))?,
        ));
    if let Some(f) = spectrum_figure(id, r, fs, &res_before, &res_after, span)? {
        sec = sec.figure(f);
    }
    Ok(sec)
}

fn spectrum_figure(
    id: &str,
    r: &DynamicReport,
    fs: f64,
    before: &[f64],
    after: &[f64],
    span: Span,
) -> Result<Option<Figure>, ExecError> {
    let spec = |x: &[f64]| {
        periodogram(x, fs, Detrend::Mean)
            .map_err(|e| ExecError::solver(span, "closed-loop residual periodogram", e))
    };
    let (sb, sa) = (spec(before)?, spec(after)?);
    // Up to 1.5× the highest marked frequency (the physical signatures), at most Nyquist.
    let top_marked = (MARKED_HARMONICS as f64 * r.revolution_hz).max(3.0 * r.sleeper_passing_hz);
    let f_max = (1.5 * top_marked).min(0.5 * fs);
    let peak = sb
        .density
        .iter()
        .chain(&sa.density)
        .fold(0.0f64, |m, d| m.max(*d));
    if peak.is_nan() || peak <= 0.0 {
        return Ok(None);
    }
    let pts = |s: &dvti_signal::Spectrum| -> Vec<(f64, f64)> {
        s.frequency
            .iter()
            .zip(&s.density)
            .filter(|(f, d)| **f > 0.0 && **f <= f_max && **d > SPECTRUM_FLOOR * peak)
            .map(|(f, d)| (*f, d * 1e-6))
            .collect()
    };
    let (pb, pa) = (pts(&sb), pts(&sa));
    if pb.is_empty() && pa.is_empty() {
        return Ok(None);
    }
    let mut p = LinePlot::new(
        "Periodogram of the residual",
        Axis::new("frequency", "Hz"),
        Axis::new("periodogram", "kN²/Hz"),
    );
    if !pb.is_empty() {
        p = p.with(Series::line("base model residual", pb));
    }
    if !pa.is_empty() {
        p = p.with(Series::line("final model residual", pa));
    }
    let f_lo = sb.resolution;
    for h in 1..=MARKED_HARMONICS {
        let f = h as f64 * r.revolution_hz;
        if f > f_lo && f < f_max {
            let label = if h == 1 {
                format!("V/(π·D) {} Hz", fixed(f, 2))
            } else {
                format!("{h}×")
            };
            p = p.marker(f, label);
        }
    }
    let fp = r.sleeper_passing_hz;
    if fp > f_lo && fp < f_max {
        p = p.marker(fp, format!("V/a {} Hz", fixed(fp, 1)));
    }
    p.legend = LegendPosition::LowerLeft;
    Ok(Some(Figure::new(
        format!("{id}_periodogram"),
        format!(
            "Periodogram (|Δt·X|² over the record duration, mean removed, kN²/Hz) of the \
             residual before and after, up to {} Hz; wheel-revolution harmonics h·V/(π·D) and \
             sleeper passing V/a marked.",
            trimmed(f_max, 1)
        ),
        loglog_plot(&p).map_err(plot_err(span))?,
    )))
}
