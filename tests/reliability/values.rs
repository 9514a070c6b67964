//! Values: errors point at the field that causes them; implausible values and degenerate
//! data are refused; nothing non-finite reaches a result; silent clamps are warned about;
//! `check` reads the data files `run` reads.

use dvti::cli::render_exec_error;
use dvti::data::excitation::{parse_excitation, LengthUnit};
use dvti::data::strain::parse_strain_record;
use dvti::data::wagon::parse_wagon;
use dvti::data::{parse_wheel_load, DataErrorKind};
use dvti::exec::inputs::check_inputs;
use dvti::exec::stiffness::calibrated_track;
use dvti::exec::{ExecError, StageCtx};
use dvti::report::bundle::check_sections;
use dvti::report::bundle::{build, build_bundle};
use dvti::report::{Cell, Section, Table};
use dvti::resolve::{check_files, Checked};
use dvti::syntax::Span;

const FIXTURES: &str = "tests/fixtures/reliability";

fn fixture(name: &str) -> String {
    format!("{FIXTURES}/{name}.dvti")
}

/// Checks a fixture; when it checks clean, runs it. The rendered diagnostics of whichever
/// step failed (empty when both pass).
fn check_then_run(name: &str) -> String {
    let path = fixture(name);
    let checked = check_files(&[path.as_str()]);
    if checked.has_errors() {
        return dvti::diag::render_plain(&checked.diagnostics);
    }
    let text = std::fs::read_to_string(&path).unwrap();
    match build_bundle(&checked.modules[0], &text) {
        Ok(_) => String::new(),
        Err(e) => render_exec_error(e, &checked.sources, false),
    }
}

/// The source text a span covers.
fn text_at(checked: &Checked, path: &str, span: dvti::syntax::Span) -> String {
    let file = checked.sources.get(span.file).expect("span file is loaded");
    assert!(file.name.ends_with(path), "{} is not {path}", file.name);
    file.text[span.start..span.end].to_string()
}

#[test]
fn elements_per_bay_error_points_at_the_field() {
    let out = check_then_run("elements_per_bay");
    assert!(
        out.contains("elements_per_bay.dvti:6:"),
        "the diagnostic must point at `elements_per_bay = 10000`, got:\n{out}"
    );
    assert!(
        !out.contains("benkelman("),
        "not at the stiffness source:\n{out}"
    );
}

#[test]
fn a_mesh_error_at_run_time_carries_the_field_span() {
    // Bypass any check-time range: the exec stage itself must label the field.
    let path = fixture("mesh_field");
    let checked = check_files(&[path.as_str()]);
    assert!(!checked.has_errors(), "{:?}", checked.diagnostics);
    let mut track = checked.modules[0].tracks[0].clone();
    track.mesh.elements_per_bay = 100_000;
    let span = track.span_of("mesh.elements_per_bay");
    assert_eq!(text_at(&checked, "mesh_field.dvti", span), "8");
    let err = calibrated_track(&track, None, &mut StageCtx::default()).expect_err("must fail");
    let ExecError::Scenario(d) = err else {
        panic!("a declaration error, got {err}");
    };
    let at = d.primary_span().expect("labelled");
    assert!(at.same_range(&span), "labelled at {at:?}, want {span:?}");
}

/// Checks a fixture and reads its data files as `dvti check` does; rendered as `dvti check`
/// prints them (resolver diagnostics, then the data files' problems and warnings).
fn check_rendered(name: &str) -> (String, usize) {
    let path = fixture(name);
    let checked = check_files(&[path.as_str()]);
    let mut out = dvti::diag::render_plain(&checked.diagnostics);
    let inputs = check_inputs(&checked.modules);
    let errors = checked.diagnostics.iter().filter(|d| d.is_error()).count() + inputs.errors.len();
    for e in inputs.errors {
        out.push_str(&render_exec_error(e, &checked.sources, false));
    }
    let warnings: Vec<_> = inputs
        .warnings
        .into_iter()
        .map(|w| checked.sources.finish(w))
        .collect();
    out.push_str(&dvti::diag::render_plain(&warnings));
    (out, errors)
}

/// Runs a fixture that checks clean (resolver only) and returns the rendered run error.
fn run_error(name: &str) -> String {
    let path = fixture(name);
    let checked = check_files(&[path.as_str()]);
    assert!(
        !checked.has_errors(),
        "{}",
        dvti::diag::render_plain(&checked.diagnostics)
    );
    let text = std::fs::read_to_string(&path).unwrap();
    let err = build_bundle(&checked.modules[0], &text).expect_err("the run must fail");
    render_exec_error(err, &checked.sources, false)
}

#[test]
fn an_impossible_speed_is_refused_with_its_range() {
    let out = check_then_run("speed");
    assert!(out.contains("dvti::implausible"), "{out}");
    assert!(
        out.contains("574.8 km/h"),
        "the help quotes the range's source:\n{out}"
    );
    insta::assert_snapshot!("implausible_speed", out);
}

#[test]
fn every_shipped_file_and_its_data_pass_the_ranges() {
    let mut files: Vec<String> = Vec::new();
    for dir in ["scenarios", "stdlib"] {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "dvti") {
                files.push(p.display().to_string());
            }
        }
    }
    files.sort();
    let checked = check_files(&files);
    assert!(
        !checked.has_errors(),
        "{}",
        dvti::diag::render_plain(&checked.diagnostics)
    );
    let inputs = check_inputs(&checked.modules);
    let errors: Vec<String> = inputs.errors.iter().map(ToString::to_string).collect();
    assert!(errors.is_empty(), "{errors:#?}");
    assert!(inputs.warnings.is_empty(), "{:?}", inputs.warnings);
}

#[test]
fn a_huge_deflection_is_refused_by_check_and_run_alike() {
    let (checked, errors) = check_rendered("huge_deflection");
    assert_eq!(errors, 1, "{checked}");
    assert!(checked.contains("huge_deflection.csv:5:9"), "{checked}");
    assert!(checked.contains("not a plausible value"), "{checked}");
    assert_eq!(
        run_error("huge_deflection"),
        checked,
        "one code path, one diagnostic"
    );
    insta::assert_snapshot!("huge_deflection", checked);
}

#[test]
fn all_zero_deflections_cannot_be_calibrated() {
    let (checked, errors) = check_rendered("zero_deflection");
    assert_eq!(errors, 1, "{checked}");
    assert!(checked.contains("dvti::data::degenerate"), "{checked}");
    assert!(!checked.contains("NaN"), "{checked}");
    assert_eq!(run_error("zero_deflection"), checked);
    insta::assert_snapshot!("zero_deflection", checked);
}

#[test]
fn a_constant_deflection_line_cannot_be_calibrated() {
    let (checked, errors) = check_rendered("constant_line");
    assert_eq!(errors, 1, "{checked}");
    assert!(checked.contains("constant_line.csv:12:1"), "{checked}");
    assert!(
        checked.contains("loaded seat 4 reads 1.20 mm at all 9 offsets"),
        "{checked}"
    );
    assert_eq!(run_error("constant_line"), checked);
}

#[test]
fn check_reads_files_named_only_by_a_study_level_or_a_loop() {
    let (out, errors) = check_rendered("via_study_and_loop");
    assert_eq!(errors, 2, "{out}");
    assert!(
        out.contains("huge_deflection.csv:5:9"),
        "study level:\n{out}"
    );
    assert!(out.contains("zero_deflection.csv:3:1"), "loop:\n{out}");
    // The loop's 500 folds cannot be dealt to the file's 10 seats: a warning at the field.
    assert!(out.contains("500 folds"), "{out}");
    assert!(
        out.contains("via_study_and_loop.dvti:42:"),
        "at `folds = 500`:\n{out}"
    );
}

#[test]
fn adjusted_values_are_warnings_at_their_fields_and_in_the_report() {
    let path = fixture("clamps");
    let checked = check_files(&[path.as_str()]);
    assert!(!checked.has_errors());
    let text = std::fs::read_to_string(&path).unwrap();
    let built = build(&checked.modules[0], &text).expect("runs");
    let lines: Vec<usize> = built
        .warnings
        .iter()
        .map(|w| {
            let span = w.primary_span().expect("labelled");
            checked.sources.line_col(span.file, span.start).0
        })
        .collect();
    let codes: Vec<&str> = built.warnings.iter().map(|w| w.code.as_str()).collect();
    assert_eq!(codes, ["dvti::clamped"; 3], "{:?}", built.warnings);
    // The sum (line 31), the output rate (line 35), the track modes (line 33), in stage
    // order: geometry, track modes, simulation.
    assert_eq!(lines, [31, 33, 35], "{:?}", built.warnings);
    // Right after the summary, before any result.
    assert_eq!(built.bundle.sections[0].title, "Summary");
    let report = &built.bundle.sections[1];
    assert_eq!(report.title, "Warnings");
    assert_eq!(report.paragraphs.len(), 4, "{:?}", report.paragraphs);
    assert!(report.paragraphs[2].contains("asks for 5000 track modes"));
    let rendered = dvti::diag::render_plain(
        &built
            .warnings
            .iter()
            .map(|w| checked.sources.finish(w.clone()))
            .collect::<Vec<_>>(),
    );
    insta::assert_snapshot!("clamp_warnings", rendered);
}

#[test]
fn dvti_run_prints_the_warnings_and_check_fails_on_bad_data() {
    let out_dir = tempfile::tempdir().unwrap();
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_dvti"))
        .args(["run", &fixture("clamps"), "--out"])
        .arg(out_dir.path().join("bundle"))
        .env("NO_COLOR", "1")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stderr}");
    assert!(stderr.contains("asks for 5000 track modes"), "{stderr}");
    let md = std::fs::read_to_string(out_dir.path().join("bundle/report.md")).unwrap();
    assert!(md.contains("Warnings"), "{md}");
    let check = std::process::Command::new(env!("CARGO_BIN_EXE_dvti"))
        .args(["check", &fixture("via_study_and_loop")])
        .env("NO_COLOR", "1")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&check.stderr);
    assert!(!check.status.success(), "check must fail on the bad files");
    assert!(stderr.contains("2 errors, 1 warning"), "{stderr}");
}

/// The kind and `file:line:column` of a reader's error.
fn data_error(r: Result<impl std::fmt::Debug, dvti::data::DataError>) -> (DataErrorKind, String) {
    let e = r.expect_err("the reader must refuse the value");
    (e.kind(), e.to_string())
}

#[test]
fn every_reader_refuses_implausible_values_at_their_field() {
    let wagon = std::fs::read_to_string("tests/fixtures/data/wagon_obb11lr.csv")
        .unwrap()
        .replace("-29.5;30.5", "-29.5e9;30.5");
    let (kind, msg) = data_error(parse_wagon("w.csv", wagon.as_bytes()));
    assert_eq!(kind, DataErrorKind::OutOfRange);
    assert!(
        msg.starts_with("w.csv:14:") && msg.contains("`A1`"),
        "{msg}"
    );

    let series: String = std::iter::once("t_s,ws1.right_kn\n".to_string())
        .chain((0..32).map(|i| {
            let kn = if i == 20 { 1e12 } else { 105.0 };
            format!("{},{kn}\n", f64::from(i) * 1e-3)
        }))
        .collect();
    let (kind, msg) = data_error(parse_wheel_load(
        "s.csv",
        series.as_bytes(),
        "ws1.right",
        true,
    ));
    assert_eq!(kind, DataErrorKind::OutOfRange);
    assert!(msg.starts_with("s.csv:22:"), "{msg}");

    let table = "header.begin\ndata.type=1\nheader.end\n!s Delta-y Delta-z Delta-phi Delta-g\n\
                 0 0 0 0 0\n0.01 0 1e6 0 0\n";
    let (kind, msg) = data_error(parse_excitation(
        "e.txt",
        table.as_bytes(),
        Some(LengthUnit::Mm),
    ));
    assert_eq!(kind, DataErrorKind::OutOfRange);
    assert!(
        msg.starts_with("e.txt:6:") && msg.contains("Delta-z"),
        "{msg}"
    );

    let record = "t_s,G1\n0,10\n0.001,1e9\n0.002,10\n";
    let (kind, msg) = data_error(parse_strain_record("r.csv", record.as_bytes()));
    assert_eq!(kind, DataErrorKind::OutOfRange);
    assert!(msg.starts_with("r.csv:3:"), "{msg}");
}

#[test]
fn no_table_shows_nan_or_infinity_and_huge_numbers_stay_short() {
    let table = Table::new("t_summary", "Calibration summary")
        .column("quantity", None)
        .column("value", Some("mm"))
        .row(vec![
            Cell::text("RMS residual"),
            Cell::num(f64::INFINITY, 4),
        ]);
    let e = table.validate().expect_err("refused").to_string();
    assert!(
        e.contains("t_summary") && e.contains("row 1") && e.contains("inf"),
        "{e}"
    );
    let text = Table::new("t_stats", "Statistics")
        .column("CV", Some("%"))
        .row(vec![Cell::text("NaN")]);
    assert!(
        text.validate().is_err(),
        "a NaN written as text is refused too"
    );
    // The exec stages refuse such a table with the stage's name.
    let section = Section::new("Calibration").table(table);
    let err = check_sections(Span::default(), "stage `fem-track t`", &[section])
        .expect_err("refused")
        .to_string();
    assert!(
        err.contains("stage `fem-track t`") && err.contains("t_summary"),
        "{err}"
    );
    // 1e300 is a short cell, not 301 digits.
    assert_eq!(Cell::num(1e300, 3).render(), "1e300");
    assert_eq!(Cell::num(-1.234567e20, 1).render(), "-1.23457e20");
    assert_eq!(Cell::num(123.456, 1).render(), "123.5");
}

#[test]
fn seats_left_at_a_stiffness_bound_are_a_warning() {
    let path = fixture("slipped_gauge");
    let checked = check_files(&[path.as_str()]);
    let text = std::fs::read_to_string(&path).unwrap();
    let built = build(&checked.modules[0], &text).expect("runs");
    let [w] = built.warnings.as_slice() else {
        panic!("one warning, got {:?}", built.warnings);
    };
    assert!(w.message.contains("at a stiffness bound"), "{}", w.message);
    assert!(w.message.contains("seats 2, 4"), "{}", w.message);
    let span = w.primary_span().expect("labelled");
    assert_eq!(
        checked.sources.line_col(span.file, span.start).0,
        6,
        "at the data"
    );
}

#[test]
fn check_warns_when_track_modes_cannot_be_honoured() {
    let (out, errors) = check_rendered("clamps");
    assert_eq!(errors, 0, "{out}");
    assert!(out.contains("asks for 5000 track modes"), "{out}");
    assert!(
        out.contains("clamps.dvti:33:17"),
        "at `track_modes = 5000`:\n{out}"
    );
}
