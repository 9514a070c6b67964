//! The report of one geometry profile: a statistics table (sd, vertical spread, length, sd
//! over a moving window), a Welch PSD on log–log axes against the ERRI guideline curves in the
//! style of the dissertation's Figures 11–15 (rail-seat spacing peaks and band limits marked),
//! the profile over distance, and the profile in the MBS excitation format (FORMATS.md §3).
//!
//! Nothing here fails the run: a part that cannot be computed for this profile (a record
//! shorter than the moving window, too few samples for a spectrum) is left out and the section
//! says why in a paragraph.

use super::SourceStep;
use crate::data::excitation::{
    write_excitation, ExcitationError, ExcitationFormat, ExcitationTable, LengthUnit,
};
use crate::ir::Band;
use crate::report::format::{fixed, significant};
use crate::report::plot::{line_plot, loglog_plot, Axis, LegendPosition, LinePlot, Series};
use crate::report::{Cell, Figure, Section, Table};
use dvti_signal::{
    moving_sd_over_length, summary, welch, Detrend, Direction, ErriPsd, Level, Profile,
    SignalError, SpectralDensity, WelchParams, WelchStats, Window,
};
use serde::Serialize;

/// Metres → millimetres.
const MM: f64 = 1e3;
/// m²/(1/m) → mm²/(1/m).
const MM2: f64 = 1e6;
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
    /// How the profile was made ([`super::evaluate_traced`]); shown as a table when not empty.
    pub steps: Vec<SourceStep>,
}

impl Default for ReportOptions {
    /// Band 0.5–50 m, no seat marks, vertical, 100 m window, no provenance.
    fn default() -> Self {
        Self {
            band: Band::default(),
            seat_spacing_m: None,
            direction: Direction::Vertical,
            window_m: 100.0,
            steps: Vec::new(),
        }
    }
}

/// Sd over a moving window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MovingSd {
    /// Window length, m.
    pub window_m: f64,
    /// Number of window positions (one per sample).
    pub windows: usize,
    /// Smallest sd, m.
    pub min_m: f64,
    /// Largest sd, m.
    pub max_m: f64,
    /// Mean of the sd over all window positions, m.
    pub mean_m: f64,
    /// Centre of the window with the largest sd, m (profile coordinates).
    pub max_at_m: f64,
}

/// Statistics of a profile (m), as the dissertation's Table 15.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GeometryStatistics {
    /// Samples.
    pub samples: usize,
    /// Step, m.
    pub step_m: f64,
    /// First position, m.
    pub start_m: f64,
    /// Length from first to last sample, m.
    pub length_m: f64,
    /// Mean, m.
    pub mean_m: f64,
    /// Sample sd (divisor n − 1), m.
    pub sd_m: f64,
    /// Smallest value, m.
    pub min_m: f64,
    /// Largest value, m.
    pub max_m: f64,
    /// Vertical spread max − min, m (Table 15's "vertical spread").
    pub spread_m: f64,
    /// Sd over the moving window; `None` when the profile is shorter than the window.
    pub moving_sd: Option<MovingSd>,
}

/// Statistics of a profile with an sd over a moving `window_m`.
pub fn statistics(profile: &Profile, window_m: f64) -> Result<GeometryStatistics, SignalError> {
    let s = summary("geometry profile", &profile.values)?;
    let length_m = profile.end_m() - profile.start_m;
    let moving_sd = if length_m + 1e-9 * profile.step_m >= window_m {
        let (centres, sd) = moving_sd_over_length(&profile.values, profile.step_m, window_m)?;
        let mut best = (f64::NEG_INFINITY, 0usize);
        for (i, v) in sd.iter().enumerate() {
            if *v > best.0 {
                best = (*v, i);
            }
        }
        Some(MovingSd {
            window_m,
            windows: sd.len(),
            min_m: sd.iter().copied().fold(f64::INFINITY, f64::min),
            max_m: best.0,
            mean_m: sd.iter().sum::<f64>() / sd.len() as f64,
            max_at_m: profile.start_m + centres.get(best.1).copied().unwrap_or(0.0),
        })
    } else {
        None
    };
    Ok(GeometryStatistics {
        samples: s.count,
        step_m: profile.step_m,
        start_m: profile.start_m,
        length_m,
        mean_m: s.mean,
        sd_m: s.sd,
        min_m: s.min,
        max_m: s.max,
        spread_m: s.spread,
        moving_sd,
    })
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

/// The Welch PSD of a profile over its band, and how it compares with the ERRI curves.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpectrumSummary {
    /// Welch settings.
    pub welch: WelchParams,
    /// Welch statistics (segments averaged).
    pub stats: WelchStats,
    /// Segment length, m.
    pub segment_m: f64,
    /// Wavenumber resolution, 1/m.
    pub resolution_per_m: f64,
    /// √(∫ PSD df) over all wavenumbers, m. By Parseval this is the Hann-weighted sd of the
    /// segments, so it checks the estimate against the profile's sd. (Over the band alone it
    /// would miss the Hann leakage across the lower band edge, where the ERRI shape holds a
    /// third of the variance between 33 and 50 m.)
    pub sd_from_psd_m: f64,
    /// Mean over the band's bins of estimate / ERRI low (1 = on the low curve).
    pub ratio_to_erri_low: f64,
    /// Mean over the band's bins of estimate / ERRI high.
    pub ratio_to_erri_high: f64,
    /// Bin wavenumbers inside the band, 1/m.
    pub wavenumber_per_m: Vec<f64>,
    /// Estimate at those bins, mm²/(1/m).
    pub density_mm2_m: Vec<f64>,
}

/// Welch settings for a profile: Hann segments of the first power of two covering twice the
/// longest wavelength (so the band's lower edge is resolved), halved until at least five
/// segments fit at 50 % overlap; the mean is removed per segment (the profiles are
/// band-limited, so there is no trend to remove, and a linear detrend would take out part of
/// the longest waves).
fn welch_params(n: usize, step: f64, band: &Band) -> WelchParams {
    let want = (2.0 * band.max_wavelength / step).ceil().clamp(8.0, 1e9) as usize;
    let mut seg = want.next_power_of_two();
    while seg > 8 && n < 3 * seg {
        seg /= 2;
    }
    WelchParams {
        segment_len: seg,
        overlap: 0.5,
        window: Window::Hann,
        detrend: Detrend::Mean,
    }
}

/// ERRI density over cyclic wavenumber, mm²/(1/m).
fn erri_mm2(direction: Direction, level: Level, f: f64) -> f64 {
    ErriPsd::new(direction, level).density_cyclic(f) * MM2
}

/// Welch PSD of the profile over its band.
pub fn spectrum(
    profile: &Profile,
    band: &Band,
    direction: Direction,
) -> Result<SpectrumSummary, SignalError> {
    let params = welch_params(profile.len(), profile.step_m, band);
    let (s, stats) = welch(&profile.values, 1.0 / profile.step_m, &params)?;
    let (lo, hi) = (1.0 / band.max_wavelength, 1.0 / band.min_wavelength);
    let (mut f, mut d) = (Vec::new(), Vec::new());
    let (mut r_low, mut r_high, mut count) = (0.0, 0.0, 0usize);
    for (fk, dk) in s.frequency.iter().zip(&s.density) {
        if *fk >= lo && *fk <= hi {
            f.push(*fk);
            d.push(dk * MM2);
            // Mean of the ratio, not of its logarithm: each bin's estimate is unbiased, its
            // logarithm is not (χ² with few degrees of freedom).
            r_low += dk * MM2 / erri_mm2(direction, Level::Low, *fk);
            r_high += dk * MM2 / erri_mm2(direction, Level::High, *fk);
            count += 1;
        }
    }
    let mean = |x: f64| if count > 0 { x / count as f64 } else { 0.0 };
    Ok(SpectrumSummary {
        welch: params,
        stats,
        segment_m: params.segment_len as f64 * profile.step_m,
        resolution_per_m: s.resolution,
        sd_from_psd_m: s.integrate(0.0, f64::INFINITY).sqrt(),
        ratio_to_erri_low: mean(r_low),
        ratio_to_erri_high: mean(r_high),
        wavenumber_per_m: f,
        density_mm2_m: d,
    })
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

/// The report sections of a profile, with default options (vertical guideline curves, 100 m
/// window) for `band` and the rail-seat spacing.
pub fn sections(
    name: &str,
    profile: &Profile,
    band: &Band,
    seat_spacing: Option<f64>,
) -> Vec<Section> {
    let opts = ReportOptions {
        band: *band,
        seat_spacing_m: seat_spacing,
        ..ReportOptions::default()
    };
    report(name, profile, &opts).sections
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
pub fn report(name: &str, profile: &Profile, opts: &ReportOptions) -> GeometryReport {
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
        sec = sec.table(super::provenance::table(
            &format!("{id}_sources"),
            name,
            &opts.steps,
        ));
    }

    let stats = match statistics(profile, opts.window_m) {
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
                &[(name, &s)],
            ));
            Some(s)
        }
        Err(e) => {
            sec = sec.paragraph(format!("No statistics: {e}."));
            None
        }
    };

    let spec = match spectrum(profile, &opts.band, opts.direction) {
        Ok(s) => Some(s),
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
