//! Error fixtures that check clean but fail when their stages run (a data file's content is
//! only read when the stage executes), rendered as `dvti run` prints them (no colours).

use dvti::cli::render_exec_error;
use dvti::report::bundle::build_bundle;
use dvti::resolve::check_files;

fn render(name: &str) -> String {
    let path = format!("tests/fixtures/errors/{name}.dvti");
    let checked = check_files(&[path.as_str()]);
    assert!(
        !checked.has_errors(),
        "{name} must check clean: {}",
        dvti::diag::render_plain(&checked.diagnostics)
    );
    let text = std::fs::read_to_string(&path).unwrap();
    let err = build_bundle(&checked.modules[0], &text).expect_err("the run must fail");
    render_exec_error(err, &checked.sources, false)
}

#[test]
fn malformed_csv_row() {
    let out = render("malformed_csv_row");
    assert!(
        out.contains("malformed_row.csv:6:"),
        "names file:line, got:\n{out}"
    );
    insta::assert_snapshot!("malformed_csv_row", out);
}
