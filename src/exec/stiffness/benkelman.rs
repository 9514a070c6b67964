//! Benkelman data for a calibration: read the file, take the rows at the declared load, turn
//! them into FEM deflection points, check they fit the declared section, and map the FEM
//! crate's point-index errors back to file:line:column.

use super::convert;
use crate::data::{read_benkelman, BenkelmanData, DataError, DeflectionRow};
use crate::exec::{ExecError, StageCtx};
use crate::ir;
use crate::syntax::Span;
use dvti_fem::benkelman::{DeflectionData, DeflectionPoint};
use dvti_fem::calibrate::SectionSeats;
use dvti_fem::FemError;

/// A read and validated deflection-line file.
#[derive(Debug)]
pub struct Measured {
    /// The file's name (last path component), for captions.
    pub name: String,
    /// The file as read.
    pub file: BenkelmanData,
    /// The rows used (at the declared load), in file order; point `i` of `data` is row `i`.
    pub rows: Vec<DeflectionRow>,
    /// The FEM crate's validated points.
    pub data: DeflectionData,
    /// The section's seat numbers when the track declares its seat count.
    pub section: Option<SectionSeats>,
    /// The track the data calibrate (for errors at one of its fields).
    track: ir::Track,
}

impl Measured {
    /// The printed values the measurement declares it is compared with.
    pub fn reference(&self) -> Option<&'static crate::ir::printed::PrintedSet> {
        self.track
            .stiffness
            .as_ref()
            .and_then(|s| s.reference)
            .map(|r| r.set)
    }

    /// A diagnostic at the file row of deflection point `point`.
    pub fn row_error(&self, point: usize, message: &str, help: Option<String>) -> DataError {
        row_error(&self.file, &self.rows, point, message, help)
    }

    /// A FEM error: point-index errors become file:line:column diagnostics, errors about one
    /// field of the track are labelled at that field, the rest at `span` (the stiffness
    /// declaration).
    pub fn fem_error(&self, e: FemError, span: Span, stage: &str) -> ExecError {
        fem_error(&self.file, &self.rows, &self.track, e, span, stage)
    }

    /// Distinct wheel loads of the rows used (N), ascending.
    pub fn wheel_loads(&self) -> Vec<f64> {
        self.data.wheel_loads()
    }

    /// The one wheel load of the rows used (declared, or the file's only level), N.
    pub fn wheel_load(&self) -> Option<f64> {
        match self.wheel_loads()[..] {
            [q] => Some(q),
            _ => None,
        }
    }
}

/// A diagnostic at the file row behind point `point` of `rows`.
fn row_error(
    file: &BenkelmanData,
    rows: &[DeflectionRow],
    point: usize,
    message: &str,
    help: Option<String>,
) -> DataError {
    // `rows_at_load` may have dropped rows of other load levels: find the row by its line.
    let index = rows
        .get(point)
        .and_then(|r| file.rows.iter().position(|f| f.line == r.line))
        .unwrap_or(usize::MAX);
    file.row_error(index, message, help)
}

fn fem_error(
    file: &BenkelmanData,
    rows: &[DeflectionRow],
    track: &ir::Track,
    e: FemError,
    span: Span,
    stage: &str,
) -> ExecError {
    match e {
        FemError::Data { index, what } => row_error(
            file,
            rows,
            index,
            &what,
            Some("the calibration cannot use this reading; fix or remove the row".into()),
        )
        .into(),
        FemError::DataSet(what) => ExecError::at(
            span,
            "benkelman_data",
            format!("{}: {what}", file.file),
            "check the file and the wheel load declared with it",
        ),
        other => crate::exec::fields::fem_error(track, other, span, stage),
    }
}

/// Reads `file` for `track`, records it as an input, and validates it.
pub fn read(
    file: &ir::DataFile,
    wheel_load: Option<f64>,
    track: &ir::Track,
    ctx: &mut StageCtx,
) -> Result<Measured, ExecError> {
    ctx.input(&file.written, &file.path);
    let data = read_benkelman(&file.path)?;
    let rows = data.rows_at_load(wheel_load)?;
    data.check_calibratable(&rows)?;
    let spacing = convert::uniform_spacing(track)?;
    let points = rows
        .iter()
        .map(|r| DeflectionPoint {
            loaded_seat: r.loaded_seat,
            measured_seat: r.measured_seat,
            offset: r.offset_m,
            deflection: r.deflection_m,
            // `rows_at_load` gives every row a load; NaN would be reported at the row.
            wheel_load: r.wheel_load_n.unwrap_or(f64::NAN),
        })
        .collect();
    let name = std::path::Path::new(&file.written).file_name().map_or_else(
        || file.written.clone(),
        |n| n.to_string_lossy().into_owned(),
    );
    let validated = DeflectionData::new(points, spacing)
        .map_err(|e| fem_error(&data, &rows, track, e, file.span, "Benkelman data"))?;
    let mut measured = Measured {
        name,
        file: data,
        rows,
        data: validated,
        section: None,
        track: track.clone(),
    };
    measured.section = fit_section(&measured, track)?;
    Ok(measured)
}

/// Checks the file's seats against the declared section: a reading beyond the declared seats
/// is an error at its row; a file spanning fewer seats than declared cannot calibrate them.
fn fit_section(m: &Measured, track: &ir::Track) -> Result<Option<SectionSeats>, ExecError> {
    let declared = match (&track.spacing, track.seats) {
        (_, Some(n)) => n,
        (ir::Spacing::Bays(b), None) => b.len() + 1,
        (ir::Spacing::Uniform(_), None) => return Ok(None),
    };
    let first = m.data.first_seat;
    let last = i64::try_from(declared)
        .ok()
        .and_then(|n| n.checked_sub(1))
        .and_then(|n| n.checked_mul(2))
        .and_then(|n| n.checked_add(first))
        .unwrap_or(i64::MAX);
    let section = SectionSeats { first, last };
    for (i, p) in m.data.points.iter().enumerate() {
        let beyond = [p.loaded_seat, p.measured_seat]
            .into_iter()
            .find(|&s| s > last);
        if let Some(seat) = beyond {
            return Err(m
                .row_error(
                    i,
                    &format!(
                        "seat {seat} lies outside the section: track `{}` declares {declared} \
                         seats, so its rail runs from seat {first} to seat {last}",
                        track.name
                    ),
                    Some(format!(
                        "the file spans {} rail seats ({first}…{}); declare `seats = {}` or \
                         remove the rows beyond seat {last}",
                        m.data.n_rail_seats(),
                        m.data.last_seat,
                        m.data.n_rail_seats()
                    )),
                )
                .into());
        }
    }
    let spanned = m.data.n_rail_seats();
    if spanned != convert::section_len(&section) {
        // The declared seat count (or bay list) disagrees with the file: point at it.
        let at = match track.seats {
            Some(_) => track.span_of("seats"),
            None => track.span_of("spacing"),
        };
        return Err(ExecError::field(
            at,
            "seat_count",
            format!(
                "`{}` covers {spanned} rail seats ({first}…{}) but track `{}` declares \
                 {declared} seats",
                m.file.file, m.data.last_seat, track.name
            ),
            format!(
                "a calibration models the seats the file spans: declare `seats = {spanned}` \
                 or leave `seats` out"
            ),
        ));
    }
    Ok(Some(section))
}
