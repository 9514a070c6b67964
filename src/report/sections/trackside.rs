//! The report of a `trackside` block: the trains (speed, axles, reference channels), the
//! measured against the declared axle spacing, each channel's health, the axle peaks per
//! channel and train, the CV of the peaks by location (the dissertation's Table 22 layout),
//! the peaks along the array and the raw traces of the worst channels; and the one-third-octave
//! velocity levels of its accelerometer records.

use super::{file_id, Part};
use crate::exec::trackside::{Passage, TracksideOutput};
use crate::exec::vibration::VibrationOutput;
use crate::exec::ExecError;
use crate::ir::Trackside;
use crate::report::plot::{line_plot, Axis, LegendPosition, LinePlot, Series};
use crate::report::{Cell, Figure, Section, Table};
use dvti_signal::strain::ChannelStatus;
use dvti_signal::strain_stats::PeakSummary;

/// The block's part: its section and the analysis as data.
pub fn part(t: &Trackside, out: &TracksideOutput) -> Result<Part, ExecError> {
    let id = file_id(&t.name, 't');
    let plot_err = |e: crate::report::plot::PlotError| {
        ExecError::at(
            t.span,
            "plot",
            format!("trackside `{}`: {e}", t.name),
            "this is a bug in dvti's plotting",
        )
    };
    let mut s = Section::new(format!("Trackside array `{}`", t.name));
    if !out.passages.is_empty() {
        s = strain_tables(s, &id, out);
        s = s.figure(Figure::new(
            format!("{id}_peaks_along_array"),
            "Axle-peak rail-foot stress along the array: every kept peak of every train \
             (markers) and the mean by location (line).",
            line_plot(&along_array(t, out)).map_err(plot_err)?,
        ));
    }
    let with_traces = out
        .passages
        .iter()
        .enumerate()
        .filter(|(_, p)| !p.traces.is_empty());
    for (k, p) in with_traces.take(3) {
        s = s.figure(Figure::new(
            format!("{id}_traces_{}", k + 1),
            format!(
                "Raw strain of the channels left out of `{}` and of its first reference channel \
                 (min/max per bucket, so the peaks are kept).",
                p.file
            ),
            line_plot(&traces(p)).map_err(plot_err)?,
        ));
    }
    for (k, v) in out.vibration.iter().enumerate() {
        s = s.paragraph(vibration_summary(v)).table(bands(&id, k, v));
    }
    let data = serde_json::to_value(out).map_err(|e| ExecError::Io(e.to_string()))?;
    Ok(Part {
        sections: vec![s],
        data: vec![(format!("{id}_trackside"), data)],
        ..Part::default()
    })
}

/// The strain record's tables: trains, axle spacing, health, peaks, pooled statistics.
fn strain_tables(mut s: Section, id: &str, out: &TracksideOutput) -> Section {
    s = s.paragraph(summary(out)).table(trains(id, out).headline());
    if let Some(table) = spacing(id, out) {
        s = s.table(table);
    }
    s.table(health(id, out))
        .table(peaks(id, out))
        .table(
            pooled(
                format!("{id}_cv_by_location"),
                "Axle-peak rail-foot stress by location over every train (Table 22 layout; \
                 channels left out excluded)",
                "location",
                &out.by_location,
            )
            .headline(),
        )
        .table(pooled(
            format!("{id}_cv_by_channel"),
            "Axle-peak rail-foot stress by channel over every train",
            "channel",
            &out.by_channel,
        ))
}

/// How a vibration record was evaluated.
fn vibration_summary(v: &VibrationOutput) -> String {
    let how = if v.hammer {
        "a hammer test: the velocity per unit hammer force (cross-spectrum over the force's \
         auto-spectrum, divided by 2πf), band-averaged |H|², in dB re 5·10⁻⁸ m/s per kN"
    } else {
        "a train passage: the velocity (the acceleration integrated in the frequency domain \
         above 5 Hz), its band mean square, in dB re 5·10⁻⁸ m/s"
    };
    format!(
        "`{}` ({} Hz): {how}. FFT bins of {:.2} Hz, rectangular window, 50 % overlap, {} \
         segment(s) averaged (dissertation §3.3.4, after DIN 45672-2).",
        v.file,
        crate::format::trimmed(v.sample_rate_hz, 1),
        v.resolution_hz,
        v.segments
    )
}

/// One-third-octave levels: a row per band, a column per accelerometer.
fn bands(id: &str, k: usize, v: &VibrationOutput) -> Table {
    let unit = if v.hammer {
        "dB re 5e-8 m/s/kN"
    } else {
        "dB re 5e-8 m/s"
    };
    let mut t = Table::new(
        format!("{id}_third_octave_{}", k + 1),
        format!("One-third-octave velocity levels, `{}`", v.file),
    )
    .column("band", Some("Hz"))
    .column("lower edge", Some("Hz"))
    .column("upper edge", Some("Hz"));
    for c in &v.channels {
        t = t.column(c.channel.clone(), Some(unit));
    }
    let n = v.channels.first().map_or(0, |c| c.bands.len());
    for b in 0..n {
        let Some(first) = v.channels.first().and_then(|c| c.bands.get(b)) else {
            continue;
        };
        let mut row = vec![
            Cell::num(first.nominal_hz, 1),
            Cell::num(first.lower_hz, 1),
            Cell::num(first.upper_hz, 1),
        ];
        row.extend(v.channels.iter().map(|c| {
            c.bands
                .get(b)
                .map_or(Cell::Empty, |x| Cell::num(x.level_db, 1))
        }));
        t = t.row(row);
    }
    t
}

/// One paragraph: trains, gauges, speeds, what was left out and how σ was formed.
fn summary(out: &TracksideOutput) -> String {
    let gauges = out
        .passages
        .first()
        .map_or(0, |p| p.analysis.channels.len());
    let speeds: Vec<String> = out
        .passages
        .iter()
        .map(|p| format!("{:.1}", p.analysis.speed.speed_kmh))
        .collect();
    let left: usize = out.passages.iter().map(|p| p.left_out.len()).sum();
    format!(
        "{} train(s) over {gauges} gauge channel(s), at {} km/h. Axle peaks are found on the \
         clean channels, the train's speed and axle times are fitted to the peak times at the \
         gauges' positions (t = τⱼ + x/v), and every channel's peak of each axle is searched \
         near its predicted time. Rail-foot stress σ = ε·E. {left} channel record(s) are left \
         out of the statistics (dead, noisy or clipped; listed below).",
        out.passages.len(),
        speeds.join(", ")
    )
}

fn trains(id: &str, out: &TracksideOutput) -> Table {
    let mut t = Table::new(
        format!("{id}_trains"),
        "Trains: speed and axles from the peak times",
    )
    .column("record", None)
    .column("sampling", Some("Hz"))
    .column("length", Some("s"))
    .column("speed", Some("km/h"))
    .column("direction", None)
    .column("axles", None)
    .column("reference channels", None)
    .column("references rejected", None)
    .column("timing residual", Some("ms"))
    .column("peaks missing", None)
    .column("left out", None);
    for p in &out.passages {
        let a = &p.analysis;
        t = t.row(vec![
            Cell::text(p.file.clone()),
            Cell::num(p.sample_rate_hz, 0),
            Cell::num(p.duration_s, 3),
            Cell::num(a.speed.speed_kmh, 1),
            Cell::text(if a.speed.speed_m_s >= 0.0 {
                "increasing x"
            } else {
                "decreasing x"
            }),
            Cell::num(a.axles as f64, 0),
            Cell::num(p.stats.references as f64, 0),
            Cell::num(p.stats.rejected_references as f64, 0),
            Cell::num(1e3 * a.speed.residual_rms_s, 3),
            Cell::num(p.stats.missing_peaks as f64, 0),
            Cell::num(p.left_out.len() as f64, 0),
        ]);
    }
    t
}

/// Measured axle distances behind the first axle beside the declared train's, when declared.
fn spacing(id: &str, out: &TracksideOutput) -> Option<Table> {
    let declared = out.declared_offsets_m.as_ref()?;
    let mut t = Table::new(
        format!("{id}_axle_spacing"),
        "Axle distance behind the first axle: measured (|v|·(τⱼ − τ₀)) and declared",
    )
    .column("record", None)
    .column("axle", None)
    .column("measured", Some("m"))
    .column("declared", Some("m"))
    .column("difference", Some("mm"));
    for p in &out.passages {
        for (j, (m, d)) in p
            .analysis
            .speed
            .axle_offsets_m
            .iter()
            .zip(declared)
            .enumerate()
        {
            t = t.row(vec![
                Cell::text(p.file.clone()),
                Cell::num((j + 1) as f64, 0),
                Cell::num(*m, 3),
                Cell::num(*d, 3),
                Cell::num(1e3 * (m - d), 0),
            ]);
        }
    }
    Some(t)
}

fn status_word(s: ChannelStatus) -> &'static str {
    match s {
        ChannelStatus::Good => "good",
        ChannelStatus::Spiky => "spikes removed",
        ChannelStatus::Noisy => "noisy",
        ChannelStatus::Dead => "dead",
    }
}

fn health(id: &str, out: &TracksideOutput) -> Table {
    let mut t = Table::new(format!("{id}_channel_health"), "Channel health per train")
        .column("record", None)
        .column("channel", None)
        .column("position", Some("m"))
        .column("location", None)
        .column("status", None)
        .column("reference", None)
        .column("spikes removed", None)
        .column("dropouts", None)
        .column("noise / amplitude", Some("%"))
        .column("amplitude", Some("µm/m"))
        .column("left out", None);
    for p in &out.passages {
        for c in &p.analysis.channels {
            let why = p
                .left_out
                .iter()
                .find(|(n, _)| *n == c.name)
                .map(|(_, w)| w.word());
            t = t.row(vec![
                Cell::text(p.file.clone()),
                Cell::text(c.name.clone()),
                Cell::num(c.position_m, 3),
                Cell::text(c.location.clone()),
                Cell::text(status_word(c.status)),
                Cell::text(if c.reference { "yes" } else { "" }),
                Cell::num(c.spikes as f64, 0),
                Cell::num(c.dropouts as f64, 0),
                Cell::num(100.0 * c.noise_ratio, 1),
                Cell::num(1e6 * c.amplitude, 1),
                Cell::text(why.unwrap_or("")),
            ]);
        }
    }
    t
}

fn peaks(id: &str, out: &TracksideOutput) -> Table {
    let axles = out
        .passages
        .iter()
        .map(|p| p.analysis.axles)
        .max()
        .unwrap_or(0);
    let mut t = Table::new(
        format!("{id}_axle_peaks"),
        "Axle-peak rail-foot strain per channel and train (empty: no peak found)",
    )
    .column("record", None)
    .column("channel", None)
    .column("position", Some("m"));
    for j in 0..axles {
        t = t.column(format!("axle {}", j + 1), Some("µm/m"));
    }
    for p in &out.passages {
        for c in &p.analysis.channels {
            let mut row = vec![
                Cell::text(p.file.clone()),
                Cell::text(c.name.clone()),
                Cell::num(c.position_m, 3),
            ];
            row.extend((0..axles).map(|j| match c.peaks.get(j).copied().flatten() {
                Some(pk) => Cell::num(1e6 * pk.strain, 1),
                None => Cell::Empty,
            }));
            t = t.row(row);
        }
    }
    t
}

fn pooled(id: String, caption: &str, key: &str, rows: &[PeakSummary]) -> Table {
    let mut t = Table::new(id, caption)
        .column(key, None)
        .column("position", Some("m"))
        .column("peaks", None)
        .column("mean", Some("N/mm²"))
        .column("sd", Some("N/mm²"))
        .column("CV", Some("%"))
        .column("max", Some("N/mm²"));
    for r in rows {
        t = t.row(vec![
            Cell::text(r.key.clone()),
            Cell::num(r.position_m, 3),
            Cell::num(r.count as f64, 0),
            Cell::num(r.mean_pa / 1e6, 2),
            Cell::num(r.sd_pa / 1e6, 2),
            Cell::num(r.cv_percent, 1),
            Cell::num(r.max_pa / 1e6, 2),
        ]);
    }
    t
}

fn along_array(t: &Trackside, out: &TracksideOutput) -> LinePlot {
    let mut kept = Vec::new();
    for p in &out.passages {
        for c in &p.analysis.channels {
            if p.left_out.iter().any(|(n, _)| *n == c.name) {
                continue;
            }
            kept.extend(
                c.peaks
                    .iter()
                    .flatten()
                    .map(|pk| (c.position_m, pk.stress_pa / 1e6)),
            );
        }
    }
    let mut mean: Vec<(f64, f64)> = out
        .by_location
        .iter()
        .map(|r| (r.position_m, r.mean_pa / 1e6))
        .collect();
    mean.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut plot = LinePlot::new(
        format!("Axle peaks along the array `{}`", t.name),
        Axis::new("gauge position", "m"),
        Axis::new("rail-foot stress", "N/mm²"),
    )
    .with(Series::markers("axle peaks", kept))
    .with(Series::line("mean by location", mean));
    plot.legend = LegendPosition::LowerRight;
    plot
}

fn traces(p: &Passage) -> LinePlot {
    let mut plot = LinePlot::new(
        format!("Raw traces, {}", p.file),
        Axis::new("time", "s"),
        Axis::new("rail-foot strain", "µm/m"),
    );
    for tr in &p.traces {
        plot = plot.with(Series::line(
            format!("{} ({})", tr.channel, tr.why),
            tr.points.clone(),
        ));
    }
    plot
}
