//! Values: errors point at the field that causes them; implausible values and degenerate
//! data are refused; nothing non-finite reaches a result; silent clamps are warned about;
//! `check` reads the data files `run` reads.

use dvti::cli::render_exec_error;
use dvti::exec::bundle::build_bundle;
use dvti::exec::stiffness::calibrated_track;
use dvti::exec::{ExecError, StageCtx};
use dvti::resolve::{check_files, Checked};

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
