//! Report bundles: byte-identical across runs except `timing.json`; a failed write leaves no
//! temporary folder and never touches an existing bundle; the HTML is self-contained.

use dvti::report::plot::{heat_map, line_plot, Axis, HeatMap, LinePlot, Series};
use dvti::report::{
    sha256_hex, write_bundle, Bundle, Cell, Figure, Manifest, ReportError, Section, StageTiming,
    Table, Timing,
};
use serde_json::json;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A bundle as a run would build it; `wall_s` varies between "runs".
fn bundle(wall_s: f64) -> Bundle {
    let mut manifest = Manifest::new(
        "table41_check",
        "scenario table41_check {\n  speed = 300 km/h\n}\n",
    );
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/section4_inside.csv");
    manifest
        .add_input_file("../shared/data/section4_inside.csv", &data)
        .unwrap();
    manifest.add_seed("geometry", 42);
    manifest.add_settings("db1993", json!({"t": 3.0, "n": 0.1, "train": "passenger"}));
    let table = Table::new("dlf", "Dynamic loading factor")
        .column("XYZ", None)
        .column("V", Some("km/h"))
        .column("DLF", Some("%"))
        .row(vec![
            Cell::text("611"),
            Cell::num(300.0, 0),
            Cell::num(48.947, 1),
        ])
        .row(vec![
            Cell::text("a|b, \"quoted\""),
            Cell::num(-0.0001, 2),
            Cell::Empty,
        ]);
    let line = LinePlot::new(
        "DLF over speed",
        Axis::new("V", "km/h"),
        Axis::new("DLF", "%"),
    )
    .with(Series::line(
        "DB 1993",
        vec![(80.0, 79.0), (160.0, 56.8), (300.0, 49.0)],
    ));
    let map = HeatMap::new(
        "Residuals",
        Axis::new("seat", "-"),
        Axis::new("offset", "m"),
        Axis::new("residual", "mm"),
        vec![2.0, 4.0],
        vec![0.0, 0.6],
        vec![vec![Some(0.1), Some(-0.05)], vec![None, Some(0.02)]],
    );
    Bundle {
        title: "Table 41 <check> & more".into(),
        sections: vec![
            Section::new("Analytic DLF")
                .paragraph("DB 1993 estimate, t = 3, very good track.")
                .table(table)
                .figure(Figure::new(
                    "dlf_speed",
                    "DLF over speed",
                    line_plot(&line).unwrap(),
                )),
            Section::new("Residuals").figure(Figure::new(
                "residuals",
                "Residual map",
                heat_map(&map).unwrap(),
            )),
        ],
        data: vec![
            (
                "dlf".into(),
                json!({"zeta": [1, 2, 3], "alpha": {"b": 1.5, "a": null}}),
            ),
            ("settings".into(), json!([{"y": 1, "x": 2}])),
        ],
        exports: vec![("excitation.txt".into(), "header.begin\nheader.end\n".into())],
        manifest,
        timing: Timing {
            stages: vec![StageTiming {
                stage: "db1993".into(),
                wall_s,
            }],
            total_s: wall_s,
            ..Timing::default()
        },
    }
}

/// Every file under `dir`, relative path → bytes.
fn files(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                out.insert(
                    p.strip_prefix(root).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Two runs (plots re-rendered, different wall times) give identical bundles except
/// `timing.json`, written to fresh folders or over the previous bundle.
#[test]
fn two_writes_are_byte_identical_except_timing() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("run_a"), tmp.path().join("nested/run_b"));
    assert_eq!(write_bundle(&bundle(0.25), &a).unwrap(), a);
    write_bundle(&bundle(1.75), &b).unwrap();
    let (fa, mut fb) = (files(&a), files(&b));
    let expected: Vec<&str> = vec![
        ".dvti-bundle",
        "data/dlf.json",
        "data/settings.json",
        "exports/excitation.txt",
        "figures/dlf_speed.svg",
        "figures/residuals.svg",
        "manifest.json",
        "report.html",
        "report.md",
        "tables/dlf.csv",
        "tables.xlsx",
        "timing.json",
    ];
    let names: Vec<String> = fa
        .keys()
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, expected);
    let timing = PathBuf::from("timing.json");
    assert_ne!(fa[&timing], fb[&timing], "timing differs between runs");
    for (path, bytes) in &fa {
        if path != &timing {
            assert_eq!(Some(bytes), fb.get(path), "{} differs", path.display());
        }
    }
    // Replacing run_a with a new run: same bytes again, and nothing else left in the folder.
    write_bundle(&bundle(3.0), &a).unwrap();
    fb.remove(&timing);
    let mut fa2 = files(&a);
    fa2.remove(&timing);
    assert_eq!(fa2, fb);
    assert_eq!(entries(tmp.path()), vec!["nested", "run_a"]);
}

/// The written files hold what the bundle says: sorted JSON keys, CSV with units in the
/// header and quoting, manifest hashes, no `-0.00`.
#[test]
fn contents_are_canonical() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("b");
    write_bundle(&bundle(0.5), &out).unwrap();
    let read = |p: &str| std::fs::read_to_string(out.join(p)).unwrap();
    assert_eq!(
        read("tables/dlf.csv"),
        "XYZ,V [km/h],DLF [%]\n611,300,48.9\n\"a|b, \"\"quoted\"\"\",0.00,\n"
    );
    assert_eq!(
        read("data/dlf.json"),
        "{\n  \"alpha\": {\n    \"a\": null,\n    \"b\": 1.5\n  },\n  \"zeta\": [\n    1,\n    2,\n    3\n  ]\n}\n"
    );
    let m: serde_json::Value = serde_json::from_str(&read("manifest.json")).unwrap();
    let text = "scenario table41_check {\n  speed = 300 km/h\n}\n";
    assert_eq!(m["scenario"]["sha256"], sha256_hex(text.as_bytes()));
    assert_eq!(m["scenario"]["canonical_text"], text);
    assert_eq!(m["dvti_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(m["seeds"]["geometry"], 42);
    let data = std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/section4_inside.csv"),
    )
    .unwrap();
    assert_eq!(m["inputs"][0]["sha256"], sha256_hex(&data));
    assert_eq!(m["inputs"][0]["bytes"], data.len());
    let commit = m["git_commit"].as_str().unwrap();
    assert!(commit == "unknown" || commit.len() >= 40, "{commit}");
    assert!(
        !read("manifest.json").contains("wall"),
        "no timing in the manifest"
    );
    // SHA-256 test vector (FIPS 180-2): "abc".
    assert_eq!(
        sha256_hex(b"abc"),
        "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
    );
    let md = read("report.md");
    assert!(
        md.contains("| XYZ | V [km/h] | DLF [%] |\n|---|---:|---:|\n| 611 | 300 | 48.9 |"),
        "{md}"
    );
    assert!(md.contains("| a\\|b, \"quoted\" | 0.00 |  |"), "{md}");
    assert!(md.contains("![DLF over speed](figures/dlf_speed.svg)"));
}

/// `report.html` stands alone: inline SVG for every figure, every table, no script, no
/// stylesheet link, no external URL (the SVG namespace is a name, not a resource).
#[test]
fn html_is_self_contained() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("b");
    write_bundle(&bundle(0.5), &out).unwrap();
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert_eq!(html.matches("<svg").count(), 2);
    assert_eq!(html.matches("<table").count(), 1);
    assert!(html.contains("<title>Table 41 &lt;check&gt; &amp; more</title>"));
    assert!(html.contains("<td class=\"n\">48.9</td>"));
    for forbidden in ["<script", "<link", " src=", "<?xml", "<iframe"] {
        assert!(!html.contains(forbidden), "{forbidden}");
    }
    let without_ns = html.replace("http://www.w3.org/2000/svg", "");
    assert!(!without_ns.contains("http://") && !without_ns.contains("https://"));
}

/// A figure that fails part-way (after tables and data are written) leaves the previous
/// bundle byte-identical and no temporary folder.
#[test]
fn failed_write_keeps_the_old_bundle_and_leaves_no_temp() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("bundle");
    write_bundle(&bundle(0.5), &out).unwrap();
    let before = files(&out);
    let mut bad = bundle(0.7);
    bad.sections[1].figures[0].svg = "<svg><script>alert(1)</script></svg>".into();
    let e = write_bundle(&bad, &out).unwrap_err();
    assert!(
        matches!(e, ReportError::BadFigure { ref id, .. } if id == "residuals"),
        "{e}"
    );
    let mut bad = bundle(0.7);
    bad.sections[0].figures[0].svg = "not an svg".into();
    assert!(matches!(
        write_bundle(&bad, &out),
        Err(ReportError::BadFigure { .. })
    ));
    assert_eq!(files(&out), before);
    assert_eq!(
        entries(tmp.path()),
        vec!["bundle"],
        "no temporary folder left"
    );
    // A first write that fails leaves nothing at all.
    let fresh = tmp.path().join("fresh");
    assert!(write_bundle(&bad, &fresh).is_err());
    assert!(!fresh.exists());
    assert_eq!(entries(tmp.path()), vec!["bundle"]);
}

/// Structural errors are refused before anything is written.
#[test]
fn invalid_bundles_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("b");
    let mut dup = bundle(0.1);
    let t = dup.sections[0].tables[0].clone();
    dup.sections[1].tables.push(t);
    assert!(matches!(
        write_bundle(&dup, &out),
        Err(ReportError::DuplicateId { what: "table", .. })
    ));
    let mut bad_id = bundle(0.1);
    bad_id.data[0].0 = "../escape".into();
    assert!(matches!(
        write_bundle(&bad_id, &out),
        Err(ReportError::InvalidId { what: "data", .. })
    ));
    let mut ragged = bundle(0.1);
    ragged.sections[0].tables[0].rows[0].pop();
    assert!(matches!(
        write_bundle(&ragged, &out),
        Err(ReportError::TableShape { .. })
    ));
    assert!(entries(tmp.path()).is_empty());
}

/// An output path that cannot hold a bundle: under a regular file (unwritable even for
/// root), or an existing folder that is not a bundle (never replaced).
#[test]
fn unwritable_or_foreign_outputs() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("a_file");
    std::fs::write(&file, b"keep me").unwrap();
    let e = write_bundle(&bundle(0.1), &file.join("bundle")).unwrap_err();
    assert!(matches!(e, ReportError::Io { .. }), "{e}");
    assert_eq!(std::fs::read(&file).unwrap(), b"keep me");
    let foreign = tmp.path().join("thesis");
    std::fs::create_dir(&foreign).unwrap();
    std::fs::write(foreign.join("chapter1.tex"), b"\\chapter{}").unwrap();
    let e = write_bundle(&bundle(0.1), &foreign).unwrap_err();
    assert!(matches!(e, ReportError::NotABundle { .. }), "{e}");
    assert_eq!(entries(&foreign), vec!["chapter1.tex"]);
    // A regular file at the output path is not replaced either.
    assert!(matches!(
        write_bundle(&bundle(0.1), &file),
        Err(ReportError::NotABundle { .. })
    ));
    assert_eq!(entries(tmp.path()), vec!["a_file", "thesis"]);
}

/// Rendered report.md for review (git commit pinned so the snapshot is stable).
#[test]
fn markdown_snapshot() {
    let mut b = bundle(0.5);
    b.manifest.git_commit = "0000000000000000000000000000000000000000".into();
    insta::assert_snapshot!("report_md", dvti::report::render::markdown(&b));
}

/// The builder helpers give the same files as a hand-built bundle.
#[test]
fn builder_helpers() {
    #[derive(serde::Serialize)]
    struct Stats {
        n: usize,
        mean_mm: f64,
    }
    let mut b = Bundle::new("t", Manifest::new("s", "scenario s {}\n"));
    b.add_data(
        "stats",
        &Stats {
            n: 75,
            mean_mm: 1.05,
        },
    )
    .unwrap();
    b.timing.push("fem", std::time::Duration::from_millis(1500));
    assert_eq!(b.data[0].1, json!({"n": 75, "mean_mm": 1.05}));
    assert_eq!(b.timing.stages[0].wall_s, 1.5);
    let files = dvti::report::write::render_files(&b).unwrap();
    let names: Vec<String> = files
        .iter()
        .map(|(p, _)| p.to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        vec![
            ".dvti-bundle",
            "data/stats.json",
            "report.md",
            "report.html",
            "manifest.json",
            "timing.json"
        ]
    );
    assert_eq!(files[1].1, "{\n  \"mean_mm\": 1.05,\n  \"n\": 75\n}\n");
}
