//! The `trackside` stage: read each train's strain record and its allocation, find one peak
//! per axle per channel (the dissertation's reference-channel method, `dvti_signal::strain`),
//! fit the train's speed and axle layout from the peak times at the known gauge positions,
//! flag dead, noisy and clipped channels, and pool the peaks of the channels kept by channel
//! and by location (Table 22).
//!
//! What the record cannot support is an error, not a guess: a record that does not hold the
//! whole passage over every gauge, and a declared train whose axle count differs from the
//! peaks found.

use crate::data::strain::{allocate, read_allocation, read_strain_record, StrainMeasurement};
use crate::diag::Diagnostic;
use crate::exec::estimate::{Driver, Env, Estimate};
use crate::exec::vibration::{analyse, VibrationOutput};
use crate::exec::{ExecError, StageCtx};
use crate::ir;
use crate::plan::{Outputs, Stage, StageHasher, StageId};
use crate::syntax::Span;
use dvti_signal::strain::{
    analyse_strain, ChannelStatus, PeakParams, PeakStats, StrainAnalysis, StrainChannel,
    StrainRecord,
};
use dvti_signal::strain_stats::{channel_statistics, location_statistics, PeakSummary};
use serde::Serialize;

/// Consecutive samples at a channel's extreme value that mark it as clipped: an amplifier or
/// converter at its limit holds the value, a real influence line never does for this long.
const CLIP_RUN: usize = 4;
/// At most this many points per plotted trace (min/max per bucket, so peaks survive).
const TRACE_POINTS: usize = 1500;

/// Why a channel's peaks are left out of the statistics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum LeftOut {
    /// No usable signal.
    Dead,
    /// Noise too high for a peak to be trusted.
    Noisy,
    /// The signal sits at the recorder's limit: peaks are cut off.
    Clipped,
}

impl LeftOut {
    /// The word the report uses.
    pub fn word(self) -> &'static str {
        match self {
            LeftOut::Dead => "dead",
            LeftOut::Noisy => "noisy",
            LeftOut::Clipped => "clipped",
        }
    }
}

/// A plotted stretch of one channel: (time s, strain µm/m).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trace {
    /// Channel name.
    pub channel: String,
    /// Why it is plotted (its health).
    pub why: String,
    /// Points, min/max decimated.
    pub points: Vec<(f64, f64)>,
}

/// One train's passage.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Passage {
    /// The record's path as written in the scenario.
    pub file: String,
    /// Sampling rate, Hz.
    pub sample_rate_hz: f64,
    /// Record length, s.
    pub duration_s: f64,
    /// Peaks, speed and axle layout.
    pub analysis: StrainAnalysis,
    /// Counts of the peak finder.
    pub stats: PeakStats,
    /// Channels left out of the statistics, with why, in record order.
    pub left_out: Vec<(String, LeftOut)>,
    /// The traces of the worst channels (and of the best reference, to compare with).
    pub traces: Vec<Trace>,
}

/// What a `trackside` block yields.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TracksideOutput {
    /// One passage per record, in declaration order.
    pub passages: Vec<Passage>,
    /// Peak stresses pooled per channel over every train (channels kept only).
    pub by_channel: Vec<PeakSummary>,
    /// Peak stresses pooled per location (rail, position, kind) over every train.
    pub by_location: Vec<PeakSummary>,
    /// The declared train's axle distances behind its first axle, m.
    pub declared_offsets_m: Option<Vec<f64>>,
    /// One-third-octave levels of each vibration record, in declaration order.
    pub vibration: Vec<VibrationOutput>,
}

/// The stage of one `trackside` block.
pub struct TracksideStage {
    /// The block.
    pub t: ir::Trackside,
}

impl Stage<crate::exec::Exec> for TracksideStage {
    type Output = TracksideOutput;

    fn tag(&self) -> &'static str {
        "trackside"
    }

    fn label(&self) -> String {
        format!("trackside {}", self.t.name)
    }

    fn span(&self) -> Span {
        self.t.span
    }

    fn inputs(&self) -> Vec<StageId> {
        Vec::new()
    }

    fn key(&self, h: &mut StageHasher) {
        h.value(&self.t);
    }

    fn files(&self) -> Vec<(String, String)> {
        let mut files: Vec<(String, String)> = Vec::new();
        let all = self.t.records.iter().flat_map(|r| [&r.file, &r.allocation]);
        for f in all.chain(self.t.vibration.iter().map(|v| &v.file)) {
            let entry = crate::plan::data_file(f);
            if !files.contains(&entry) {
                files.push(entry);
            }
        }
        files
    }

    fn run(&self, _: &Outputs<'_>, ctx: &mut StageCtx) -> Result<TracksideOutput, ExecError> {
        let passages = self
            .t
            .records
            .iter()
            .map(|r| passage(&self.t, r, ctx))
            .collect::<Result<Vec<_>, _>>()?;
        let kept: Vec<StrainAnalysis> = passages.iter().map(kept_peaks).collect();
        let stats_err = |e| ExecError::solver(self.t.span, "trackside statistics", e);
        let (by_channel, by_location) = if kept.is_empty() {
            (Vec::new(), Vec::new())
        } else {
            (
                channel_statistics(&kept, None).map_err(stats_err)?,
                location_statistics(&kept, None).map_err(stats_err)?,
            )
        };
        let mut vibration = Vec::with_capacity(self.t.vibration.len());
        for v in &self.t.vibration {
            ctx.input(&v.file.written, &v.file.path);
            vibration.push(analyse(v)?);
        }
        Ok(TracksideOutput {
            by_channel,
            by_location,
            declared_offsets_m: self.t.vehicle.as_ref().map(axle_offsets),
            passages,
            vibration,
        })
    }

    fn estimate(&self, _: &Env) -> Estimate {
        // The records are held as f64 (about the bytes of their text) plus the peak finder's
        // prepared copies of each channel (median, smoothed): about six times the file size.
        let bytes: f64 = self
            .t
            .records
            .iter()
            .map(|r| &r.file)
            .chain(self.t.vibration.iter().map(|v| &v.file))
            .filter_map(|f| std::fs::metadata(&f.path).ok())
            .map(|m| m.len() as f64)
            .sum();
        Estimate {
            stage: self.label(),
            retained_bytes: bytes,
            peak_bytes: 6.0 * bytes,
            flops: 50.0 * bytes,
            driver: Driver {
                what: format!(
                    "{} strain and {} vibration record(s)",
                    self.t.records.len(),
                    self.t.vibration.len()
                ),
                span: self.t.span,
                advice: "split the trains over several `trackside` blocks".into(),
            },
            parallel: false,
        }
    }
}

/// Reads, checks and analyses one record.
fn passage(
    t: &ir::Trackside,
    r: &ir::StrainRecordSource,
    ctx: &mut StageCtx,
) -> Result<Passage, ExecError> {
    ctx.input(&r.file.written, &r.file.path);
    ctx.input(&r.allocation.written, &r.allocation.path);
    let (m, fs) = read(r)?;
    if !m.unused_allocations.is_empty() {
        ctx.warn(unused_warning(&m, r.span));
    }
    let signal = signal_record(&m, fs);
    let params = PeakParams {
        threshold_fraction: t.threshold,
        min_axle_interval_s: t.min_axle_interval,
        youngs_modulus_pa: t.youngs_modulus,
        ..PeakParams::default()
    };
    let (analysis, stats) = analyse_strain(&signal, &params).map_err(|e| {
        ExecError::at(
            r.span,
            "strain_peaks",
            format!("{}: {e}", m.record.file),
            "check that the record holds a train passage over the gauges and that the \
             allocation's positions are right",
        )
    })?;
    check_axles(t, &r.file.written, &analysis)?;
    check_coverage(r, &signal, &analysis)?;
    let left_out = left_out(&analysis, &signal);
    let traces = traces(&signal, &analysis, &left_out);
    let n = signal.channels.first().map_or(0, |c| c.strain.len());
    Ok(Passage {
        file: r.file.written.clone(),
        sample_rate_hz: fs,
        duration_s: n.saturating_sub(1) as f64 / fs,
        analysis,
        stats,
        left_out,
        traces,
    })
}

/// Reads a record and its allocation and checks them against each other (the reading half of
/// the stage, which `dvti check` runs too): the record, with every channel allocated, and its
/// sampling rate, Hz.
pub fn read(r: &ir::StrainRecordSource) -> Result<(StrainMeasurement, f64), ExecError> {
    let record = read_strain_record(&r.file.path)?;
    let table = read_allocation(&r.allocation.path)?;
    let fs = record.sample_rate_hz()?;
    Ok((allocate(record, &table)?, fs))
}

/// The record as the signal crate takes it (strain in m/m, positions and location labels).
fn signal_record(m: &StrainMeasurement, fs: f64) -> StrainRecord {
    let channels = m
        .record
        .channels
        .iter()
        .zip(&m.record.strain)
        .zip(&m.allocation)
        .map(|((name, strain), a)| StrainChannel {
            name: name.clone(),
            position_m: a.position_m,
            location: a.location_label(),
            strain: strain.clone(),
        })
        .collect();
    StrainRecord {
        sample_rate_hz: fs,
        start_s: m.record.time_s.first().copied().unwrap_or(0.0),
        channels,
    }
}

/// Allocated channels that the record does not hold: allowed (one allocation serves several
/// recordings), but said, because a missing column can also be a recorder that failed.
fn unused_warning(m: &StrainMeasurement, span: Span) -> Diagnostic {
    let names = m.unused_allocations.join(", ");
    Diagnostic::warning(
        "unrecorded_channels",
        format!(
            "{} allocates {} channel(s) that `{}` does not record: {names}",
            "the allocation",
            m.unused_allocations.len(),
            m.record.file
        ),
    )
    .with_label(span, "this record")
    .with_help("if those gauges were meant to record, check the recorder's channel list")
}

/// A declared train (vehicle or `axles`) must show its axle count in the record.
fn check_axles(t: &ir::Trackside, file: &str, a: &StrainAnalysis) -> Result<(), ExecError> {
    let Some(expected) = t.expected_axles() else {
        return Ok(());
    };
    if expected == a.axles {
        return Ok(());
    }
    let (field, what) = match (&t.axles, &t.vehicle) {
        (Some(_), _) => ("axles", format!("`axles = {expected}`")),
        (None, Some(v)) => (
            "vehicle",
            format!("vehicle `{}` ({expected} wheelsets)", v.name),
        ),
        (None, None) => ("axles", String::new()),
    };
    Err(ExecError::field(
        t.span_of(field),
        "axle_count",
        format!(
            "{what} does not match `{file}`: its clean channels show {} axle peaks",
            a.axles
        ),
        "declare the train that passed (or its `axles`); a record that starts or ends while \
         the train is over the gauges shows fewer peaks: record the whole passage",
    ))
}

/// Every axle must pass every live gauge inside the record (with the fit's speed).
fn check_coverage(
    r: &ir::StrainRecordSource,
    signal: &StrainRecord,
    a: &StrainAnalysis,
) -> Result<(), ExecError> {
    let n = signal.channels.first().map_or(0, |c| c.strain.len());
    let (t0, t1) = (
        signal.start_s,
        signal.start_s + n.saturating_sub(1) as f64 / signal.sample_rate_hz,
    );
    let v = a.speed.speed_m_s;
    let mut outside = Vec::new();
    for c in a
        .channels
        .iter()
        .filter(|c| c.status != ChannelStatus::Dead)
    {
        let first = a
            .speed
            .axle_times_s
            .first()
            .map(|tau| tau + c.position_m / v);
        let last = a
            .speed
            .axle_times_s
            .last()
            .map(|tau| tau + c.position_m / v);
        if let (Some(f), Some(l)) = (first, last) {
            if f.min(l) < t0 || f.max(l) > t1 {
                outside.push(format!(
                    "{} ({} m)",
                    c.name,
                    crate::format::trimmed(c.position_m, 3)
                ));
            }
        }
    }
    if outside.is_empty() {
        return Ok(());
    }
    Err(ExecError::at(
        r.span,
        "incomplete_passage",
        format!(
            "`{}` ({:.3}–{:.3} s) does not hold the whole passage: at {:.1} km/h the train is \
             over gauge(s) {} before the record starts or after it ends",
            r.file.written,
            t0,
            t1,
            a.speed.speed_kmh,
            outside.join(", ")
        ),
        "record from before the first axle reaches the first gauge until after the last axle \
         has left the last one; a train that stops short of some gauges needs its own record",
    ))
}

/// Channels left out of the statistics: dead and noisy ones as the peak finder flagged them,
/// and clipped ones.
fn left_out(a: &StrainAnalysis, r: &StrainRecord) -> Vec<(String, LeftOut)> {
    a.channels
        .iter()
        .zip(&r.channels)
        .filter_map(|(c, raw)| {
            let why = match c.status {
                ChannelStatus::Dead => Some(LeftOut::Dead),
                _ if is_clipped(&raw.strain) => Some(LeftOut::Clipped),
                ChannelStatus::Noisy => Some(LeftOut::Noisy),
                _ => None,
            };
            why.map(|w| (c.name.clone(), w))
        })
        .collect()
}

/// True when the channel holds its largest value for [`CLIP_RUN`] or more samples in a row.
pub fn is_clipped(x: &[f64]) -> bool {
    let max = x
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(f64::NEG_INFINITY, f64::max);
    if !(max.is_finite() && max > 0.0) {
        return false;
    }
    let mut run = 0usize;
    for v in x {
        run = if *v == max { run + 1 } else { 0 };
        if run >= CLIP_RUN {
            return true;
        }
    }
    false
}

/// The analysis with the peaks of left-out channels removed (for the statistics).
fn kept_peaks(p: &Passage) -> StrainAnalysis {
    let mut a = p.analysis.clone();
    for c in &mut a.channels {
        if p.left_out.iter().any(|(n, _)| *n == c.name) {
            c.peaks.iter_mut().for_each(|x| *x = None);
        }
    }
    a
}

/// Traces of the left-out channels (at most three) and of the first reference channel.
fn traces(r: &StrainRecord, a: &StrainAnalysis, left: &[(String, LeftOut)]) -> Vec<Trace> {
    let mut picked: Vec<(usize, String)> = left
        .iter()
        .take(3)
        .filter_map(|(n, w)| {
            let i = r.channels.iter().position(|c| c.name == *n)?;
            Some((i, w.word().to_string()))
        })
        .collect();
    if let Some(i) = a.channels.iter().position(|c| c.reference) {
        picked.push((i, "reference".into()));
    }
    picked
        .into_iter()
        .map(|(i, why)| Trace {
            channel: r.channels[i].name.clone(),
            why,
            points: decimate(&r.channels[i].strain, r.sample_rate_hz, r.start_s),
        })
        .collect()
}

/// Min and max of each bucket, in µm/m, so a decimated trace keeps its peaks; non-finite
/// samples (dropouts) are skipped.
fn decimate(x: &[f64], fs: f64, t0: f64) -> Vec<(f64, f64)> {
    let bucket = x.len().div_ceil(TRACE_POINTS / 2).max(1);
    let mut out = Vec::new();
    for (b, chunk) in x.chunks(bucket).enumerate() {
        let finite = chunk.iter().enumerate().filter(|(_, v)| v.is_finite());
        let lo = finite.clone().min_by(|a, b| a.1.total_cmp(b.1));
        let hi = finite.max_by(|a, b| a.1.total_cmp(b.1));
        let mut pts: Vec<(usize, f64)> = lo.into_iter().chain(hi).map(|(k, v)| (k, *v)).collect();
        pts.sort_by_key(|p| p.0);
        pts.dedup_by_key(|p| p.0);
        for (k, v) in pts {
            out.push((t0 + (b * bucket + k) as f64 / fs, v * 1e6));
        }
    }
    out
}

/// A vehicle's axle distances behind its front axle, m (`x` grows towards the front, as in
/// the stdlib's vehicles: `ws1` at +6.45 m leads).
fn axle_offsets(v: &ir::Vehicle) -> Vec<f64> {
    let mut x: Vec<f64> = v.wheelsets.iter().map(|w| w.x).collect();
    x.sort_by(|a, b| b.total_cmp(a));
    let front = x.first().copied().unwrap_or(0.0);
    x.iter().map(|xi| front - xi).collect()
}
