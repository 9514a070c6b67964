//! The report of one geometry profile: a statistics table (sd, vertical spread, length, sd
//! over a moving window), a Welch PSD on log–log axes against the ERRI guideline curves in the
//! style of the dissertation's Figures 11–15 (rail-seat spacing peaks and band limits marked),
//! the profile over distance, and the profile in the MBS excitation format (FORMATS.md §3).
//!
//! Nothing here fails the run: a part that cannot be computed for this profile (a record
//! shorter than the moving window, too few samples for a spectrum) is left out and the section
//! says why in a paragraph.

use crate::data::excitation::{
    write_excitation, ExcitationError, ExcitationFormat, ExcitationTable, LengthUnit,
};
use crate::exec::geometry::analysis::{erri_mm2, GeometryAnalysis, MOVING_SD_WINDOW};
use crate::exec::geometry::{GeometryStatistics, MovingSd, SourceStep, SpectrumSummary};
use crate::ir::Band;
use crate::report::format::{fixed, significant};
use crate::report::plot::{line_plot, loglog_plot, Axis, LegendPosition, LinePlot, Series};
use crate::report::{Cell, Figure, Section, Table};
use dvti_signal::{Direction, Level, Profile};
use serde::Serialize;

mod provenance;

/// Metres → millimetres.
const MM: f64 = 1e3;
/// Most points drawn for the profile figure (min/max pairs per bucket beyond this).
const PROFILE_POINTS: usize = 4000;

/// What the report of one profile shows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReportOptions {
    /// Wavelength band the profile is defined over (marked on the PSD, and the PSD is shown
    /// over it).
    pub band: Band,
    /// Rail-seat spacing a, m: the PSD marks 1/a and 2/a. `None`: no marks.
    pub seat_spacing_m: Option<f64>,
    /// Which ERRI guideline curves to draw (vertical or lateral constants).
    pub direction: Direction,
    /// Window of the moving sd, m (default 100 m, the track-quality convention).
    pub window_m: f64,
    /// How the profile was made ([`crate::exec::geometry::evaluate_traced`]); shown as a
    /// table when not empty.
    pub steps: Vec<SourceStep>,
}

impl Default for ReportOptions {
    /// Band 0.5–50 m, no seat marks, vertical, 100 m window, no provenance.
    fn default() -> Self {
        Self {
            band: Band::default(),
            seat_spacing_m: None,
            direction: Direction::Vertical,
            window_m: MOVING_SD_WINDOW,
            steps: Vec::new(),
        }
    }
}

/// A statistics table with one row per profile (several profiles compare side by side, as
/// the sections of Table 15). `window_m` names the moving-sd columns.
pub fn statistics_table(
    id: &str,
    caption: &str,
    window_m: f64,
    rows: &[(&str, &GeometryStatistics)],
) -> Table {
    let w = significant(window_m, 4);
    let mut t = Table::new(id, caption)
        .column("geometry", None)
        .column("length", Some("m"))
        .column("samples", None)
        .column("sd", Some("mm"))
        .column("vertical spread (max − min)", Some("mm"))
        .column(format!("sd over {w} m, min"), Some("mm"))
        .column(format!("sd over {w} m, max"), Some("mm"))
        .column(format!("sd over {w} m, mean"), Some("mm"));
    for (name, s) in rows {
        let moving = |f: fn(&MovingSd) -> f64| {
            s.moving_sd
                .as_ref()
                .map_or(Cell::Empty, |m| Cell::num(f(m) * MM, 3))
        };
        t = t.row(vec![
            Cell::text(*name),
            Cell::num(s.length_m, 2),
            Cell::text(s.samples.to_string()),
            Cell::num(s.sd_m * MM, 3),
            Cell::num(s.spread_m * MM, 2),
            moving(|m| m.min_m),
            moving(|m| m.max_m),
            moving(|m| m.mean_m),
        ]);
    }
    t
}

/// The machine-readable part of a profile's report (for the bundle's `data/*.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GeometryData {
    /// The statistics (`None` when the profile has fewer than two samples).
    pub statistics: Option<GeometryStatistics>,
    /// The Welch PSD (`None` when the profile is too short for one).
    pub spectrum: Option<SpectrumSummary>,
    /// How the profile was made (the options' steps).
    pub sources: Vec<SourceStep>,
}

/// Everything the report of one profile holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GeometryReport {
    /// Report sections.
    pub sections: Vec<Section>,
    /// Statistics, spectrum and provenance as data.
    pub data: GeometryData,
    /// The profile in the MBS excitation format: (file name, text), for the report module to
    /// write next to the bundle's data. `None` when it cannot be written (the section says why).
    pub excitation: Option<(String, String)>,
}

/// `geometry_<name>` with every character a file name cannot hold replaced by `_`.
fn id_of(name: &str) -> String {
    let clean: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .take(80)
        .collect();
    format!("geometry_{clean}")
}

/// `vertical` → `Vertical`.
fn capitalised(word: &str) -> String {
    let mut c = word.chars();
    c.next()
        .map(|f| f.to_uppercase().chain(c).collect())
        .unwrap_or_default()
}

fn direction_word(d: Direction) -> &'static str {
    match d {
        Direction::Vertical => "vertical",
        Direction::Lateral => "lateral",
    }
}

/// The profile in the MBS excitation format (FORMATS.md §3), in mm, on the profile's own
/// step and positions: a vertical profile fills Delta-z, a lateral one Delta-y, the other
/// columns are 0. Returns (file name, text).
pub fn excitation_export(
    name: &str,
    profile: &Profile,
    direction: Direction,
) -> Result<(String, String), ExcitationError> {
    let n = profile.len();
    let zeros = vec![0.0; n];
    let (lateral, vertical) = match direction {
        Direction::Vertical => (zeros.clone(), profile.values.clone()),
        Direction::Lateral => (profile.values.clone(), zeros.clone()),
    };
    let table = ExcitationTable {
        s_m: profile.positions(),
        lateral_m: lateral,
        vertical_m: vertical,
        cross_level_rad: zeros.clone(),
        gauge_m: zeros,
    };
    let format = ExcitationFormat {
        length_unit: LengthUnit::Mm,
        step_m: profile.step_m,
        decimals: 8,
    };
    let text = write_excitation(&table, &format)?;
    Ok((format!("{}_excitation.txt", id_of(name)), text))
}

/// The report of one profile: statistics table, PSD figure, profile figure, provenance and
/// the excitation export.
pub fn report(
    name: &str,
    profile: &Profile,
    analysis: &GeometryAnalysis,
    opts: &ReportOptions,
) -> GeometryReport {
    let id = id_of(name);
    let dir = direction_word(opts.direction);
    let mut sec = Section::new(format!("Track geometry `{name}`"));
    sec = sec.paragraph(format!(
        "{} profile, {} samples every {} m from {} m to {} m; band {}–{} m.",
        capitalised(dir),
        profile.len(),
        significant(profile.step_m, 6),
        fixed(profile.start_m, 2),
        fixed(profile.end_m(), 2),
        significant(opts.band.min_wavelength, 4),
        significant(opts.band.max_wavelength, 4),
    ));
    if !opts.steps.is_empty() {
        sec = sec.table(provenance::table(
            &format!("{id}_sources"),
            name,
            &opts.steps,
        ));
    }

    let stats = match &analysis.statistics {
        Ok(s) => {
            if s.moving_sd.is_none() {
                sec = sec.paragraph(format!(
                    "The profile is {} m long, shorter than the {} m window: no moving sd.",
                    fixed(s.length_m, 2),
                    significant(opts.window_m, 4)
                ));
            }
            sec = sec.table(statistics_table(
                &format!("{id}_statistics"),
                &format!("Statistics of the {dir} geometry `{name}` (as Table 15)"),
                opts.window_m,
                &[(name, s)],
            ));
            Some(s.clone())
        }
        Err(e) => {
            sec = sec.paragraph(format!("No statistics: {e}."));
            None
        }
    };

    let spec = match &analysis.spectrum {
        Ok(s) => Some(s.clone()),
        Err(e) => {
            sec = sec.paragraph(format!("No PSD: {e}."));
            None
        }
    };
    if let Some(s) = &spec {
        sec = sec.paragraph(format!(
            "Welch PSD: Hann segments of {} m (resolution {} 1/m), 50 % overlap, {} segments, \
             mean removed; one-sided density over cyclic wavenumber f = 1/λ. Guideline \
             curves: ORE B176 / ERRI {dir} low and high, S_f(f) = 2π·S(2πf). Over the band the \
             estimate lies at {}× the low curve and {}× the high curve (mean ratio over the \
             band's bins); the sd from the estimate (Parseval, all wavenumbers) is {} mm.",
            significant(s.segment_m, 4),
            significant(s.resolution_per_m, 3),
            s.stats.segments,
            significant(s.ratio_to_erri_low, 3),
            significant(s.ratio_to_erri_high, 3),
            fixed(s.sd_from_psd_m * MM, 3),
        ));
        match psd_figure(&id, name, s, opts) {
            Ok(f) => sec = sec.figure(f),
            Err(e) => sec = sec.paragraph(format!("No PSD figure: {e}.")),
        }
    }
    match profile_figure(&id, name, profile, dir) {
        Ok(f) => sec = sec.figure(f),
        Err(e) => sec = sec.paragraph(format!("No profile figure: {e}.")),
    }
    let excitation = match excitation_export(name, profile, opts.direction) {
        Ok(x) => {
            sec = sec.paragraph(format!(
                "Exported as an MBS excitation table (mm, s in m on the profile's positions): `{}`.",
                x.0
            ));
            Some(x)
        }
        Err(e) => {
            sec = sec.paragraph(format!("No excitation table: {e}."));
            None
        }
    };
    GeometryReport {
        sections: vec![sec],
        data: GeometryData {
            statistics: stats,
            spectrum: spec,
            sources: opts.steps.clone(),
        },
        excitation,
    }
}

fn psd_figure(
    id: &str,
    name: &str,
    s: &SpectrumSummary,
    opts: &ReportOptions,
) -> Result<Figure, String> {
    if s.wavenumber_per_m.is_empty() {
        return Err("no Welch bin falls inside the band".into());
    }
    let band = &opts.band;
    let (blo, bhi) = (1.0 / band.max_wavelength, 1.0 / band.min_wavelength);
    let mut lo = blo.min(s.wavenumber_per_m[0]);
    let mut hi = bhi;
    let marks: Vec<(f64, String)> = match opts.seat_spacing_m {
        Some(a) if a.is_finite() && a > 0.0 => (1..=2)
            .map(|k| {
                let label = if k == 1 {
                    "1/a".to_owned()
                } else {
                    format!("{k}/a")
                };
                (
                    k as f64 / a,
                    format!(
                        "{label} = {} 1/m (a = {} m)",
                        significant(k as f64 / a, 3),
                        significant(a, 3)
                    ),
                )
            })
            .collect(),
        _ => Vec::new(),
    };
    for (m, _) in &marks {
        lo = lo.min(*m);
        hi = hi.max(*m);
    }
    let curve = |level: Level| -> Vec<(f64, f64)> {
        let k = 120;
        (0..=k)
            .map(|i| {
                let f = lo * (hi / lo).powf(i as f64 / k as f64);
                (f, erri_mm2(opts.direction, level, f))
            })
            .collect()
    };
    let points: Vec<(f64, f64)> = s
        .wavenumber_per_m
        .iter()
        .copied()
        .zip(s.density_mm2_m.iter().copied())
        .collect();
    let dir = direction_word(opts.direction);
    let mut plot = LinePlot::new(
        format!("PSD of `{name}` ({dir})"),
        Axis::new("wavenumber", "1/m"),
        Axis::new("PSD", "mm²/(1/m)"),
    )
    .with(Series::line("Welch estimate", points))
    .with(Series::line("ERRI low", curve(Level::Low)))
    .with(Series::line("ERRI high", curve(Level::High)))
    .marker(
        blo,
        format!("band {} m", significant(band.max_wavelength, 4)),
    )
    .marker(
        bhi,
        format!("band {} m", significant(band.min_wavelength, 4)),
    );
    for (x, label) in marks {
        plot = plot.marker(x, label);
    }
    plot.legend = LegendPosition::LowerLeft;
    let svg = loglog_plot(&plot).map_err(|e| e.to_string())?;
    Ok(Figure::new(
        format!("{id}_psd"),
        format!(
            "Welch PSD of `{name}` against the ERRI {dir} guideline curves (as Figures 11–15); \
             dashed: band limits{}",
            if opts.seat_spacing_m.is_some() {
                " and the rail-seat spacing peaks 1/a, 2/a"
            } else {
                ""
            }
        ),
        svg,
    ))
}

/// At most [`PROFILE_POINTS`] points: the min and max of each bucket in their order, so that
/// peaks survive the thinning (deterministic).
fn thinned(profile: &Profile) -> Vec<(f64, f64)> {
    let n = profile.len();
    let pos = |i: usize| profile.start_m + i as f64 * profile.step_m;
    if n <= PROFILE_POINTS {
        return (0..n).map(|i| (pos(i), profile.values[i] * MM)).collect();
    }
    let buckets = PROFILE_POINTS / 2;
    let mut out = Vec::with_capacity(PROFILE_POINTS);
    for b in 0..buckets {
        let (i0, i1) = (b * n / buckets, ((b + 1) * n / buckets).min(n));
        let (mut imin, mut imax) = (i0, i0);
        for i in i0..i1 {
            if profile.values[i] < profile.values[imin] {
                imin = i;
            }
            if profile.values[i] > profile.values[imax] {
                imax = i;
            }
        }
        let (a, c) = if imin <= imax {
            (imin, imax)
        } else {
            (imax, imin)
        };
        out.push((pos(a), profile.values[a] * MM));
        if c != a {
            out.push((pos(c), profile.values[c] * MM));
        }
    }
    out
}

fn profile_figure(id: &str, name: &str, profile: &Profile, dir: &str) -> Result<Figure, String> {
    let mut plot = LinePlot::new(
        format!("Geometry `{name}` ({dir})"),
        Axis::new("position", "m"),
        Axis::new(format!("{dir} irregularity"), "mm"),
    )
    .with(Series::line("", thinned(profile)));
    plot.size = (900, 400);
    let svg = line_plot(&plot).map_err(|e| e.to_string())?;
    Ok(Figure::new(
        format!("{id}_profile"),
        format!(
            "{} irregularity of `{name}` over distance",
            capitalised(dir)
        ),
        svg,
    ))
}

/// The geometry part of scenario `sc`'s report: the data set and the excitation export
/// always, the section when the scenario asks for `geometry_psd` (or for every report).
pub fn part(
    sc: &crate::ir::Scenario,
    g: &crate::ir::Geometry,
    out: &crate::exec::geometry::GeometryOutput,
) -> super::Part {
    let seat = sc.track.as_ref().and_then(|t| match &t.spacing {
        crate::ir::Spacing::Uniform(a) => Some(*a),
        crate::ir::Spacing::Bays(_) => None,
    });
    let opts = ReportOptions {
        band: crate::exec::geometry::band_of(g),
        seat_spacing_m: seat,
        direction: crate::exec::geometry::direction_of(g),
        steps: out.steps.clone(),
        ..ReportOptions::default()
    };
    let name = sc.name.as_str();
    let rep = report(name, &out.profile, &out.analysis, &opts);
    let mut part = super::Part::default();
    if super::wants(&sc.reports, crate::ir::Report::GeometryPsd) {
        part.sections = rep.sections;
    }
    if let Ok(v) = serde_json::to_value(&rep.data) {
        let id: String = name
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .collect();
        part.data.push((format!("geometry_{id}"), v));
    }
    part.exports.extend(rep.excitation);
    part
}
