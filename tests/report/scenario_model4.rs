//! Table 35 layout from the shipped scenario `scenarios/model4_section4.dvti`: the section-4
//! inside rail calibrated against the real Benkelman file, condensed to 150 modes, the
//! locomotive at 160 km/h over the declared 2012/2014 geometry stand-ins, with and without the
//! calibrated stiffness. The rounded wheel-load statistics are snapshotted; the physics checks
//! (static load, finite statistics) and the DLF's definition (max/mean − 1) are asserted.
//!
//! The dissertation's Table 35 (DLF 18.3 / 20.7 % geometry only, 14.3 / 19.9 % with stiffness)
//! used the measured geometry, which is not published: the stand-ins have the same sd but not
//! the same shape, so only the order of magnitude is comparable and no tolerance on it is
//! asserted here.

use dvti::report::bundle::build_bundle;
use dvti::report::render::table_csv;
use dvti::resolve::check_files;

#[test]
fn table35_layout_from_the_scenario() {
    let path = format!(
        "{}/scenarios/model4_section4.dvti",
        env!("CARGO_MANIFEST_DIR")
    );
    let checked = check_files(&[path.as_str()]);
    assert!(
        !checked.has_errors(),
        "{}",
        dvti::diag::render_plain(&checked.diagnostics)
    );
    let text = std::fs::read_to_string(&path).unwrap();
    let bundle = build_bundle(&checked.modules[0], &text).unwrap();
    let mut out = String::new();
    let mut dlfs = Vec::new();
    for s in &bundle.sections {
        for t in s
            .tables
            .iter()
            .filter(|t| t.id.ends_with("wheel_statistics"))
        {
            out.push_str(&format!("## {}\n{}\n", t.id, table_csv(t).unwrap()));
            let dlf_col = t.columns.iter().position(|c| c.name == "DLF").unwrap();
            let mean_col = t.columns.iter().position(|c| c.name == "mean").unwrap();
            let max_col = t.columns.iter().position(|c| c.name == "max").unwrap();
            for row in &t.rows {
                let num = |c: &dvti::report::Cell| match c {
                    dvti::report::Cell::Number { value, .. } => *value,
                    _ => f64::NAN,
                };
                // Mean wheel load = the locomotive's static wheel load (83.6 t · g / 8 =
                // 102.5 kN) within 0.5 %: the run neither gains nor loses load on average.
                assert!((num(&row[mean_col]) - 102.5).abs() < 0.5, "mean {row:?}");
                // DLF = max/mean − 1, the dissertation's arithmetic (the default `dlf`).
                let by_mean = 100.0 * (num(&row[max_col]) / num(&row[mean_col]) - 1.0);
                assert!((num(&row[dlf_col]) - by_mean).abs() < 1e-9, "DLF {row:?}");
                dlfs.push(num(&row[dlf_col]));
            }
        }
    }
    assert_eq!(dlfs.len(), 4 * 8, "four scenarios, eight wheels each");
    assert!(dlfs.iter().all(|d| d.is_finite() && *d > 0.0 && *d < 60.0));
    insta::assert_snapshot!("table35_wheel_statistics", out);
    summary_first_and_each_thing_once(&bundle);
}

/// The answer first: the summary opens the bundle with Table 35's layout, the printed values
/// of each scenario's declared `reference` and the differences; the shared track's modes are
/// written once; the markdown is well under half its former 977 lines.
fn summary_first_and_each_thing_once(bundle: &dvti::report::Bundle) {
    use dvti::report::Cell;
    let summary = &bundle.sections[0];
    assert_eq!(summary.title, "Summary");
    let t = &summary.tables[0];
    assert_eq!(t.id, "summary_table35");
    let num = |c: &Cell| match c {
        Cell::Number { value, .. } => *value,
        other => panic!("not a number: {other:?}"),
    };
    // Columns: quantity, case, then (dvti, dissertation, Δ) for 2012 and for 2014.
    let printed: Vec<(String, String, f64, f64)> = t
        .rows
        .iter()
        .map(|r| (r[0].render(), r[1].render(), num(&r[3]), num(&r[6])))
        .collect();
    let expect = [
        ("DLF", "geometry only", 18.3, 20.7),
        ("DLF", "geometry + stiffness", 14.3, 19.9),
        ("CV", "geometry only", 7.0, 7.3),
        ("CV", "geometry + stiffness", 6.0, 7.1),
    ];
    for ((q, case, a, b), (eq, ecase, ea, eb)) in printed.iter().zip(expect) {
        assert_eq!((q.as_str(), case.as_str()), (eq, ecase));
        assert!((a - ea).abs() < 1e-9 && (b - eb).abs() < 1e-9, "{q} {case}");
    }
    for r in &t.rows {
        for k in [2, 5] {
            let d = num(&r[k]) - num(&r[k + 1]);
            assert!((num(&r[k + 2]) - d).abs() < 1e-9, "Δ {r:?}");
        }
    }
    let md = dvti::report::render::markdown(bundle);
    let modes = md.matches("## Track modes `section4_inside`").count();
    assert_eq!(modes, 1, "the shared modal track is reported once");
    let lines = md.lines().count();
    assert!(lines < 977 / 2, "report.md has {lines} lines");
}
