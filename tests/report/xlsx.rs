//! `tables.xlsx` read back (calamine): one sheet per table plus `contents`, the headings with
//! their units in the first row, number cells as numbers equal to the CSV's at its rounding,
//! text as text, blanks blank; and the workbook's bytes are the same on a rerun.

use calamine::{open_workbook, Data, Reader, Xlsx};
use dvti::report::write::render_outputs;
use dvti::report::write_bundle;
use dvti::report::xlsx::sheet_name;

/// The decimals a CSV number is written with (`12.50` → 2).
fn decimals(s: &str) -> usize {
    s.split_once('.').map_or(0, |(_, d)| d.len())
}

#[test]
fn the_workbook_holds_every_table_as_the_csv_does() {
    let bundle = super::browser::reduced_study_bundle();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("b");
    write_bundle(&bundle, &out).unwrap();
    let mut wb: Xlsx<_> = open_workbook(out.join("tables.xlsx")).unwrap();
    let tables: Vec<_> = bundle.sections.iter().flat_map(|s| &s.tables).collect();
    assert!(tables.len() >= 5, "{}", tables.len());
    let names = wb.sheet_names();
    assert_eq!(names.len(), tables.len() + 1);
    assert_eq!(names[0], "contents");
    let mut numbers = 0;
    for t in &tables {
        let csv_text = std::fs::read_to_string(out.join(format!("tables/{}.csv", t.id))).unwrap();
        let mut csv = csv::ReaderBuilder::new()
            .has_headers(false)
            .from_reader(csv_text.as_bytes());
        let range = wb.worksheet_range(&sheet_name(&t.id)).unwrap();
        for (r, rec) in csv.records().enumerate() {
            let rec = rec.unwrap();
            for (c, want) in rec.iter().enumerate() {
                let got = range.get_value((r as u32, c as u32));
                match got {
                    Some(Data::Float(v)) => {
                        assert!(r > 0, "{}: a heading is text", t.id);
                        assert_eq!(
                            dvti::format::fixed(*v, decimals(want)),
                            want,
                            "{} row {r} col {c}",
                            t.id
                        );
                        numbers += 1;
                    }
                    Some(Data::String(s)) => assert_eq!(s, want, "{} row {r} col {c}", t.id),
                    None | Some(Data::Empty) => assert_eq!(want, "", "{} row {r} col {c}", t.id),
                    Some(other) => panic!("{} row {r} col {c}: {other:?}", t.id),
                }
            }
        }
    }
    assert!(numbers > 50, "numbers are numbers: {numbers}");
    // The contents sheet names each table's sheet and CSV.
    let contents = wb.worksheet_range("contents").unwrap();
    assert_eq!(
        contents.get_value((1, 3)),
        Some(&Data::String(format!("tables/{}.csv", tables[0].id)))
    );
    // A rerun renders the same workbook, byte for byte, and the manifest lists it.
    let again = render_outputs(&bundle).unwrap();
    let xlsx = |files: &[(std::path::PathBuf, Vec<u8>)]| {
        files
            .iter()
            .find(|(p, _)| p.as_path() == std::path::Path::new("tables.xlsx"))
            .map(|(_, b)| b.clone())
            .unwrap()
    };
    assert_eq!(
        xlsx(&again),
        std::fs::read(out.join("tables.xlsx")).unwrap()
    );
    let manifest = std::fs::read_to_string(out.join("manifest.json")).unwrap();
    assert!(manifest.contains("\"path\": \"tables.xlsx\""), "{manifest}");
}

#[test]
fn long_ids_get_distinct_short_sheet_names() {
    let a = "a_very_long_scenario_name_with_many_words_track_modes";
    let b = "a_very_long_scenario_name_with_many_words_track_modes_1";
    assert!(sheet_name(a).chars().count() <= 31);
    assert_ne!(sheet_name(a), sheet_name(b));
    assert_eq!(sheet_name("short_id"), "short_id");
}
