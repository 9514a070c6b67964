//! Rail-foot strain records and their channel allocation (FORMATS.md §4).
//!
//! Records: a CSV with a time column `t_s` (s) and one column per channel, strains in µm/m.
//! Allocation: a CSV `channel,position_m,kind,rail[,seat]` with kind `D` (gauge between
//! sleepers) or `G` (over a seat) and rail `L` or `R`. [`allocate`] cross-checks the two: every
//! recorded channel must be allocated, once. Allocations of channels a record does not hold are
//! allowed (one allocation file serves several runs) and listed in
//! [`StrainMeasurement::unused_allocations`].
//!
//! Strains are converted to m/m (SI); σ = ε·E is left to the signal stage. A strain cell that
//! is empty or `NaN` is a dropout and stays in the series as NaN (the signal stage treats
//! non-finite samples as dropouts); the time column must be complete.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;

use super::error::{DataError, DataErrorKind, Problems};
use super::source::{is_blank, is_comment, split_fields, Field, SourceText};
use super::values::{
    closest, integer, number, plausible, plausible_number, shorten, time_column_first,
    uniform_sample_rate, Plausible,
};

/// Rail-foot strain, µm/m.
const STRAIN_RANGE: Plausible = Plausible {
    lo: -10_000.0,
    hi: 10_000.0,
    unit: "µm/m",
    why: "rail steel yields near 4000 µm/m (σ = ε·E, E = 2.1e5 N/mm²); wheels strain a rail foot \
          by some hundred µm/m",
};

/// Position of a gauge along the track, m.
const GAUGE_POSITION_RANGE: Plausible = Plausible {
    lo: -1e5,
    hi: 1e5,
    unit: "m",
    why: "a measuring array spans some metres to a few hundred metres of track",
};

/// A strain record: one time base, one strain series per channel.
#[derive(Debug, Clone, Serialize)]
pub struct StrainRecord {
    /// The file's display name.
    pub file: String,
    /// Channel names in column order.
    pub channels: Vec<String>,
    /// Sample times, s (strictly increasing).
    pub time_s: Vec<f64>,
    /// Strain per channel and sample, m/m (the file holds µm/m): `strain[channel][sample]`.
    pub strain: Vec<Vec<f64>>,
    /// 1-based file line of each sample.
    pub line: Vec<usize>,
    #[serde(skip)]
    source: SourceText,
    #[serde(skip)]
    header_spans: Vec<(usize, usize)>,
}

impl StrainRecord {
    /// The sampling rate, Hz (1 / mean step), when the record is uniformly sampled: every time
    /// step within 1 % of the median step (the time column is printed with finite decimals).
    /// Otherwise an error on the first row that breaks the grid.
    pub fn sample_rate_hz(&self) -> Result<f64, DataError> {
        let n = self.time_s.len();
        if n < 2 {
            return Err(DataError::without_location(
                DataErrorKind::BadStep,
                &self.file,
                "a sampling rate needs at least two samples",
                None,
            ));
        }
        uniform_sample_rate(&self.source, &self.time_s, &self.line, "record")
    }

    /// The strain series of a channel by name, m/m.
    pub fn channel(&self, name: &str) -> Option<&[f64]> {
        let i = self.channels.iter().position(|c| c == name)?;
        self.strain.get(i).map(Vec::as_slice)
    }
}

/// Where a strain gauge sits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum GaugeKind {
    /// `D`: on the rail foot between two sleepers.
    BetweenSleepers,
    /// `G`: on the rail foot over a rail seat.
    OverSeat,
}

/// Which rail a gauge is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum RailSide {
    /// `L`.
    Left,
    /// `R`.
    Right,
}

/// One line of the allocation file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChannelAllocation {
    /// Channel name, as in the record's header.
    pub channel: String,
    /// Gauge position along the track, m.
    pub position_m: f64,
    /// Between sleepers or over a seat.
    pub kind: GaugeKind,
    /// Left or right rail.
    pub rail: RailSide,
    /// Rail-seat number, when given.
    pub seat: Option<i64>,
    /// 1-based line in the allocation file.
    pub line: usize,
}

impl ChannelAllocation {
    /// A label for pooling channels by location: rail, position and kind, e.g. `R 12.3 G`.
    pub fn location_label(&self) -> String {
        let rail = match self.rail {
            RailSide::Left => "L",
            RailSide::Right => "R",
        };
        let kind = match self.kind {
            GaugeKind::BetweenSleepers => "D",
            GaugeKind::OverSeat => "G",
        };
        format!(
            "{rail} {} {kind}",
            crate::format::trimmed(self.position_m, 3)
        )
    }
}

/// A whole allocation file.
#[derive(Debug, Clone, Serialize)]
pub struct AllocationTable {
    /// The file's display name.
    pub file: String,
    /// Allocations in file order (channel names unique).
    pub channels: Vec<ChannelAllocation>,
}

/// A record with every channel allocated.
#[derive(Debug, Clone, Serialize)]
pub struct StrainMeasurement {
    /// The record.
    pub record: StrainRecord,
    /// The allocation of each recorded channel, in the record's channel order.
    pub allocation: Vec<ChannelAllocation>,
    /// Allocated channels the record does not hold.
    pub unused_allocations: Vec<String>,
}

/// Reads a strain record from disk.
pub fn read_strain_record(path: &Path) -> Result<StrainRecord, DataError> {
    parse_record_source(SourceText::read(path, "a strain record")?)
}

/// Parses strain-record bytes; `name` is shown in diagnostics.
pub fn parse_strain_record(name: &str, bytes: &[u8]) -> Result<StrainRecord, DataError> {
    parse_record_source(SourceText::from_bytes(name, bytes))
}

/// Reads an allocation file from disk.
pub fn read_allocation(path: &Path) -> Result<AllocationTable, DataError> {
    parse_allocation_source(SourceText::read(path, "a strain-gauge allocation")?)
}

/// Parses allocation bytes; `name` is shown in diagnostics.
pub fn parse_allocation(name: &str, bytes: &[u8]) -> Result<AllocationTable, DataError> {
    parse_allocation_source(SourceText::from_bytes(name, bytes))
}

fn empty_error(src: &SourceText, what: &str, help: &str) -> DataError {
    src.error(
        DataErrorKind::Empty,
        (src.text().len(), 0),
        what.to_owned(),
        "end of file",
        Some(help.to_owned()),
    )
}

fn parse_record_source(src: SourceText) -> Result<StrainRecord, DataError> {
    let mut problems = Problems::default();
    let mut header: Option<Header> = None;
    let mut time_s = Vec::new();
    let mut strain: Vec<Vec<f64>> = Vec::new();
    let mut lines = Vec::new();
    let mut last_t: Option<f64> = None;
    for line in src.lines() {
        if problems.full() {
            break;
        }
        if is_comment(line.text) || is_blank(line.text) {
            continue;
        }
        let fields = split_fields(&line, ',');
        let Some((names, _)) = &header else {
            header = Some(record_header(&src, &fields)?);
            strain = vec![Vec::new(); fields.len().saturating_sub(1)];
            continue;
        };
        if fields.len() != names.len() + 1 {
            let span = fields
                .get(names.len() + 1)
                .map_or((line.start + line.text.len(), 0), Field::span);
            problems.push(src.error(
                if fields.len() <= names.len() {
                    DataErrorKind::MissingColumn
                } else {
                    DataErrorKind::FieldCount
                },
                span,
                format!(
                    "row has {} values, the header has {} columns",
                    fields.len(),
                    names.len() + 1
                ),
                "here",
                Some("each row is the time and one strain (µm/m) per channel".into()),
            ));
            continue;
        }
        let row: Result<Vec<f64>, DataError> = fields
            .iter()
            .enumerate()
            .map(|(i, f)| {
                if i == 0 {
                    return number(&src, f, "t_s");
                }
                // A dropout (empty cell or `NaN`) stays in the series as NaN.
                if f.text.is_empty() || f.text.eq_ignore_ascii_case("nan") {
                    return Ok(f64::NAN);
                }
                let column = names.get(i - 1).map_or("?", String::as_str);
                number(&src, f, column).and_then(|v| plausible(&src, f, column, v, &STRAIN_RANGE))
            })
            .collect();
        let row = match row {
            Ok(r) => r,
            Err(e) => {
                problems.push(e);
                continue;
            }
        };
        let t = row[0];
        if let Some(prev) = last_t.replace(t) {
            if t <= prev {
                problems.push(src.error(
                    DataErrorKind::NotIncreasing,
                    fields[0].span(),
                    format!("time {t} s does not increase (previous {prev} s)"),
                    "not increasing",
                    Some("t_s must increase strictly from row to row".into()),
                ));
                continue;
            }
        }
        time_s.push(t);
        for (dst, v) in strain.iter_mut().zip(&row[1..]) {
            dst.push(v * 1e-6);
        }
        lines.push(line.number);
    }
    let Some((channels, header_spans)) = header else {
        return Err(empty_error(
            &src,
            "the strain record has no header line",
            "the first line must be `t_s,<channel>,<channel>,…`",
        ));
    };
    if time_s.is_empty() && !problems.any() {
        return Err(empty_error(
            &src,
            "the strain record has no samples",
            "add one row per sample: the time in s, then the strains in µm/m",
        ));
    }
    let file = src.name().to_owned();
    problems.finish(StrainRecord {
        file,
        channels,
        time_s,
        strain,
        line: lines,
        source: src,
        header_spans,
    })
}

type Header = (Vec<String>, Vec<(usize, usize)>);

fn record_header(src: &SourceText, fields: &[Field<'_>]) -> Result<Header, DataError> {
    let mut problems = Problems::default();
    if let Err(e) = time_column_first(
        src,
        fields,
        "the record's header is `t_s,<channel>,<channel>,…` (time in s)",
    ) {
        problems.push(e);
    }
    if fields.len() < 2 {
        let end = fields.last().map_or(0, |f| f.end);
        problems.push(src.error(
            DataErrorKind::MissingColumn,
            (end, 0),
            "the record has no channel columns",
            "header ends here",
            Some("add one column per strain channel after `t_s`".into()),
        ));
    }
    let mut seen: BTreeMap<&str, ()> = BTreeMap::new();
    let mut names = Vec::new();
    let mut spans = Vec::new();
    for f in fields.iter().skip(1) {
        if f.text.is_empty() {
            problems.push(src.error(
                DataErrorKind::MissingColumn,
                f.span(),
                "a channel column has no name",
                "empty name",
                Some("name every channel as in the allocation file".into()),
            ));
        } else if seen.insert(f.text, ()).is_some() {
            problems.push(src.error(
                DataErrorKind::DuplicateColumn,
                f.span(),
                format!("channel `{}` appears twice", shorten(f.text)),
                "second time",
                Some("channel names must be unique".into()),
            ));
        }
        names.push(f.text.to_owned());
        spans.push(f.span());
    }
    problems.finish((names, spans))
}

const ALLOC_COLUMNS: [&str; 5] = ["channel", "position_m", "kind", "rail", "seat"];

fn parse_allocation_source(src: SourceText) -> Result<AllocationTable, DataError> {
    let mut problems = Problems::default();
    let mut cols: Option<BTreeMap<&'static str, usize>> = None;
    let mut width = 0;
    let mut channels: Vec<ChannelAllocation> = Vec::new();
    let mut seen: BTreeMap<String, usize> = BTreeMap::new();
    for line in src.lines() {
        if problems.full() {
            break;
        }
        if is_comment(line.text) || is_blank(line.text) {
            continue;
        }
        let fields = split_fields(&line, ',');
        let Some(map) = &cols else {
            let mut map = BTreeMap::new();
            for (i, f) in fields.iter().enumerate() {
                let name = f.text.to_ascii_lowercase();
                match ALLOC_COLUMNS.iter().find(|k| **k == name) {
                    Some(k) if map.insert(*k, i).is_some() => problems.push(src.error(
                        DataErrorKind::DuplicateColumn,
                        f.span(),
                        format!("column `{k}` appears twice"),
                        "second time",
                        Some("remove one of the two columns".into()),
                    )),
                    Some(_) => {}
                    None => problems.push(src.error(
                        DataErrorKind::UnexpectedColumn,
                        f.span(),
                        format!("unexpected column `{}`", shorten(f.text)),
                        "unknown column",
                        Some(match closest(f.text, &ALLOC_COLUMNS) {
                            Some(k) => format!("did you mean `{k}`?"),
                            None => "the columns are channel,position_m,kind,rail[,seat]".into(),
                        }),
                    )),
                }
            }
            for k in &ALLOC_COLUMNS[..4] {
                if !map.contains_key(k) {
                    problems.push(
                        src.error(
                            DataErrorKind::MissingColumn,
                            (line.start + line.text.len(), 0),
                            format!("the allocation header has no column `{k}`"),
                            "header ends here",
                            Some(
                                "the header is `channel,position_m,kind,rail` (optionally `,seat`)"
                                    .into(),
                            ),
                        ),
                    );
                }
            }
            if problems.any() {
                return Err(problems.into_error(|| empty_error(&src, "bad header", "")));
            }
            width = fields.len();
            cols = Some(map);
            continue;
        };
        if fields.len() != width {
            problems.push(src.error(
                if fields.len() < width {
                    DataErrorKind::MissingColumn
                } else {
                    DataErrorKind::FieldCount
                },
                (line.start + line.text.len(), 0),
                format!(
                    "row has {} values, the header has {width} columns",
                    fields.len()
                ),
                "row ends here",
                Some("one value per header column, separated by `,`".into()),
            ));
            continue;
        }
        match allocation_row(&src, map, &fields, line.number) {
            Ok(a) => match seen.get(&a.channel) {
                Some(first) => problems.push(src.error(
                    DataErrorKind::Unallocated,
                    src.line_span(line.number),
                    format!(
                        "channel `{}` is allocated twice (first on line {first})",
                        a.channel
                    ),
                    "second allocation",
                    Some("each channel sits at one place: keep one line per channel".into()),
                )),
                None => {
                    if let Some(e) = position_order(&src, &channels, &a) {
                        problems.push(e);
                    }
                    seen.insert(a.channel.clone(), line.number);
                    channels.push(a);
                }
            },
            Err(e) => problems.push(e),
        }
    }
    if cols.is_none() {
        return Err(empty_error(
            &src,
            "the allocation file has no header line",
            "the first line must be `channel,position_m,kind,rail` (optionally `,seat`)",
        ));
    }
    if channels.is_empty() && !problems.any() {
        return Err(empty_error(
            &src,
            "the allocation file allocates no channel",
            "add one line per channel",
        ));
    }
    let file = src.name().to_owned();
    problems.finish(AllocationTable { file, channels })
}

/// Seat numbers count along the track, so on one rail a gauge at a higher seat cannot lie at a
/// smaller position than one at a lower seat (FORMATS.md §4: positions increase in the
/// direction of travel): such a pair is a typing error in one of the two lines, reported on
/// the later one. Lines without a seat, and the file's order, are not constrained.
fn position_order(
    src: &SourceText,
    before: &[ChannelAllocation],
    a: &ChannelAllocation,
) -> Option<DataError> {
    let seat = a.seat?;
    let other = before.iter().find(|p| {
        p.rail == a.rail
            && p.seat.is_some_and(|s| {
                (s < seat && p.position_m > a.position_m)
                    || (s > seat && p.position_m < a.position_m)
            })
    })?;
    Some(src.error(
        DataErrorKind::NotIncreasing,
        src.line_span(a.line),
        format!(
            "gauge `{}` at seat {seat} lies at {} m, but gauge `{}` at seat {} (line {}) lies at {} m \
             on the same rail",
            shorten(&a.channel),
            crate::format::trimmed(a.position_m, 3),
            shorten(&other.channel),
            other.seat.unwrap_or_default(),
            other.line,
            crate::format::trimmed(other.position_m, 3),
        ),
        "position and seat disagree",
        Some(
            "positions increase with the seat number in the direction of travel: correct the \
             position or the seat of one of the two lines"
                .into(),
        ),
    ))
}

fn allocation_row(
    src: &SourceText,
    map: &BTreeMap<&'static str, usize>,
    fields: &[Field<'_>],
    line: usize,
) -> Result<ChannelAllocation, DataError> {
    let empty = Field {
        text: "",
        start: 0,
        end: 0,
    };
    let get = |k: &str| {
        map.get(k)
            .and_then(|&i| fields.get(i))
            .copied()
            .unwrap_or(empty)
    };
    let channel = get("channel");
    if channel.text.is_empty() {
        return Err(src.error(
            DataErrorKind::BadValue,
            channel.span(),
            "empty channel name",
            "name missing",
            Some("write the channel's name as in the record's header".into()),
        ));
    }
    let position_m =
        plausible_number(src, &get("position_m"), "position_m", &GAUGE_POSITION_RANGE)?;
    let kind_f = get("kind");
    let kind = match kind_f.text.to_ascii_uppercase().as_str() {
        "D" => GaugeKind::BetweenSleepers,
        "G" => GaugeKind::OverSeat,
        _ => {
            return Err(src.error(
                DataErrorKind::BadValue,
                kind_f.span(),
                format!("kind `{}` is neither `D` nor `G`", shorten(kind_f.text)),
                "expected D or G",
                Some("`D`: gauge between sleepers; `G`: gauge over a rail seat".into()),
            ))
        }
    };
    let rail_f = get("rail");
    let rail = match rail_f.text.to_ascii_uppercase().as_str() {
        "L" => RailSide::Left,
        "R" => RailSide::Right,
        _ => {
            return Err(src.error(
                DataErrorKind::BadValue,
                rail_f.span(),
                format!("rail `{}` is neither `L` nor `R`", shorten(rail_f.text)),
                "expected L or R",
                Some("`L`: left rail; `R`: right rail".into()),
            ))
        }
    };
    let seat = match map.get("seat").and_then(|&i| fields.get(i)) {
        Some(f) if !f.text.is_empty() => Some(integer(src, f, "seat")?),
        _ => None,
    };
    Ok(ChannelAllocation {
        channel: channel.text.to_owned(),
        position_m,
        kind,
        rail,
        seat,
        line,
    })
}

/// Pairs every recorded channel with its allocation. A channel without one is an error on its
/// header cell in the record file (all such channels are listed).
pub fn allocate(
    record: StrainRecord,
    table: &AllocationTable,
) -> Result<StrainMeasurement, DataError> {
    let mut problems = Problems::default();
    let mut allocation = Vec::with_capacity(record.channels.len());
    let names: Vec<&str> = table.channels.iter().map(|a| a.channel.as_str()).collect();
    for (i, ch) in record.channels.iter().enumerate() {
        match table.channels.iter().find(|a| &a.channel == ch) {
            Some(a) => allocation.push(a.clone()),
            None => {
                let span = record.header_spans.get(i).copied().unwrap_or((0, 0));
                let help = match closest(ch, &names) {
                    Some(k) => format!("`{}` allocates `{k}`: is that this channel?", table.file),
                    None => format!("add a line for `{ch}` to `{}`", table.file),
                };
                problems.push(record.source.error(
                    DataErrorKind::Unallocated,
                    span,
                    format!(
                        "channel `{}` has no allocation in `{}`",
                        shorten(ch),
                        table.file
                    ),
                    "not allocated",
                    Some(help),
                ));
            }
        }
    }
    let unused_allocations = table
        .channels
        .iter()
        .filter(|a| !record.channels.contains(&a.channel))
        .map(|a| a.channel.clone())
        .collect();
    problems.finish(()).map(|()| StrainMeasurement {
        record,
        allocation,
        unused_allocations,
    })
}
