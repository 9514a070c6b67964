//! `tables.xlsx`: every table of the bundle as one workbook, a sheet per table (written with
//! rust_xlsxwriter).
//!
//! The first sheet, `contents`, lists each sheet's table id, caption and CSV file. A table's
//! sheet has the headings with their units (`name [unit]`) in its first row, frozen, and
//! number cells as numbers: the value as the CSV writes it (the table's rounding), shown with
//! that many decimals. The workbook's creation date is fixed (the zip entries' times are fixed
//! by the crate), so a rerun writes the same bytes.

use rust_xlsxwriter::{DocProperties, ExcelDateTime, Format, Workbook, Worksheet, XlsxError};
use sha2::{Digest, Sha256};

use super::model::{Bundle, Cell, Table};
use super::ReportError;

/// Excel's limit on a sheet name's length.
const SHEET_NAME_MAX: usize = 31;

/// The sheet of table `id`: the id itself when it fits Excel's 31 characters, else its first
/// 22 characters, `~` and 8 hex digits of its sha256 (ids are unique, so sheets are too).
pub fn sheet_name(id: &str) -> String {
    if id.chars().count() <= SHEET_NAME_MAX {
        return id.to_owned();
    }
    let head: String = id.chars().take(22).collect();
    let hash = Sha256::digest(id.as_bytes());
    let hex: String = hash.iter().take(4).map(|b| format!("{b:02x}")).collect();
    format!("{head}~{hex}")
}

fn render_err(e: XlsxError) -> ReportError {
    ReportError::Render {
        what: "tables.xlsx".into(),
        reason: e.to_string(),
    }
}

/// The number format that shows `decimals` decimals (`0`, `0.0`, `0.00`, …).
fn number_format(decimals: u8) -> Format {
    let pattern = if decimals == 0 {
        "0".to_owned()
    } else {
        format!("0.{}", "0".repeat(usize::from(decimals)))
    };
    Format::new().set_num_format(pattern)
}

/// Text as a spreadsheet cell: control characters made visible, as in the CSV.
fn text(s: &str) -> String {
    crate::diag::text::escape_text(s).into_owned()
}

fn write_table(sheet: &mut Worksheet, t: &Table, bold: &Format) -> Result<(), XlsxError> {
    sheet.set_name(sheet_name(&t.id))?;
    for (j, c) in t.columns.iter().enumerate() {
        let col = u16::try_from(j).unwrap_or(u16::MAX);
        sheet.write_string_with_format(0, col, text(&c.heading()), bold)?;
        sheet.set_column_width(
            col,
            (c.heading().chars().count() as f64 + 2.0).clamp(8.0, 40.0),
        )?;
    }
    sheet.set_freeze_panes(1, 0)?;
    for (i, row) in t.rows.iter().enumerate() {
        let r = u32::try_from(i + 1).unwrap_or(u32::MAX);
        for (j, cell) in row.iter().enumerate() {
            let col = u16::try_from(j).unwrap_or(u16::MAX);
            match cell {
                // The value as written everywhere else (rounded), so the sheet and the CSV agree.
                Cell::Number { decimals, .. } => match cell.render().parse::<f64>() {
                    Ok(v) => {
                        sheet.write_number_with_format(r, col, v, &number_format(*decimals))?;
                    }
                    Err(_) => {
                        sheet.write_string(r, col, cell.render())?;
                    }
                },
                Cell::Text(s) => {
                    sheet.write_string(r, col, text(s))?;
                }
                Cell::Empty => {}
            }
        }
    }
    Ok(())
}

fn contents(sheet: &mut Worksheet, bundle: &Bundle, bold: &Format) -> Result<(), XlsxError> {
    sheet.set_name("contents")?;
    for (j, h) in ["sheet", "table", "caption", "CSV"].iter().enumerate() {
        sheet.write_string_with_format(0, j as u16, *h, bold)?;
    }
    sheet.set_column_width(0, 32)?;
    sheet.set_column_width(1, 40)?;
    sheet.set_column_width(2, 90)?;
    sheet.set_freeze_panes(1, 0)?;
    let tables = bundle.sections.iter().flat_map(|s| &s.tables);
    for (i, t) in tables.enumerate() {
        let r = u32::try_from(i + 1).unwrap_or(u32::MAX);
        sheet.write_string(r, 0, sheet_name(&t.id))?;
        sheet.write_string(r, 1, &t.id)?;
        sheet.write_string(r, 2, text(t.caption.trim()))?;
        sheet.write_string(r, 3, format!("tables/{}.csv", t.id))?;
    }
    Ok(())
}

fn build(bundle: &Bundle) -> Result<Vec<u8>, XlsxError> {
    let mut wb = Workbook::new();
    // A fixed creation date: the workbook must not depend on the clock.
    let created = ExcelDateTime::from_ymd(2000, 1, 1)?;
    wb.set_properties(
        &DocProperties::new()
            .set_title(text(bundle.title.trim()))
            .set_creation_datetime(&created),
    );
    let bold = Format::new().set_bold();
    contents(wb.add_worksheet(), bundle, &bold)?;
    for t in bundle.sections.iter().flat_map(|s| &s.tables) {
        write_table(wb.add_worksheet(), t, &bold)?;
    }
    wb.save_to_buffer()
}

/// The bundle's tables as one workbook (see the module documentation).
pub fn workbook(bundle: &Bundle) -> Result<Vec<u8>, ReportError> {
    build(bundle).map_err(render_err)
}
