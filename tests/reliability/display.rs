//! What dvti shows and what it opens: no raw byte of an input reaches the terminal or a
//! report, files are opened safely, old Mac line ends are line ends, messages agree with each
//! other, and a bundle depends neither on the run's git nor on its working directory.

use dvti::data::{parse_benkelman, parse_wheel_load, read_benkelman, DataError, DataErrorKind};
use dvti::diag::render_plain;
use dvti::resolve::{check_files, check_source};
use miette::{GraphicalReportHandler, GraphicalTheme};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::mpsc;
use std::time::Duration;

/// The attack of the finding: clear the screen, set the terminal title, ring the bell.
const ESCAPES: &str = "\u{1b}[2J\u{1b}]0;PWNED\u{7}";

fn render(e: &DataError) -> String {
    let mut out = String::new();
    GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor())
        .with_width(100)
        .render_report(&mut out, e)
        .expect("rendering into a String cannot fail");
    out
}

/// True when `s` holds a character a terminal would act on.
fn has_raw_control(s: &str) -> bool {
    s.chars().any(|c| {
        (c.is_control() && c != '\n')
            || matches!(c, '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}')
    })
}

fn benkelman_err(text: &str) -> DataError {
    match parse_benkelman("field.csv", text.as_bytes()) {
        Ok(d) => panic!("expected an error, got {} rows", d.rows.len()),
        Err(e) => e,
    }
}

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn check_in(text: &str, dir: &Path) -> (Vec<String>, String) {
    let checked = check_source("t.dvti", text, Some(dir));
    let codes = checked.diagnostics.iter().map(|d| d.code.clone()).collect();
    (codes, render_plain(&checked.diagnostics))
}

/// A scenario whose track reads the Benkelman file `file`.
fn benkelman_scenario(file: &str) -> String {
    format!(
        "use stdlib.pads.zw700\nuse stdlib.rails.r60e2\nuse stdlib.sleepers.b70\n\n\
         track t {{\n  rail = r60e2\n  spacing = 600 mm\n  pad = zw700\n  sleeper = b70\n  \
         ballast {{\n    modulus = 14 N/mm^2\n    thickness = 300 mm\n    area = 273000 mm^2\n  \
         }}\n  stiffness = benkelman(\"{file}\", wheel_load = 85 kN)\n  \
         calibration = least_squares(regularisation = 0.001 mm^2)\n}}\n\n\
         scenario inside {{\n  model = static\n  track = t\n}}\n"
    )
}

#[test]
fn terminal_escapes_in_a_data_file_are_shown_as_pictures() {
    let e = benkelman_err(&format!(
        "loaded_seat,measured_seat,offset_m,deflection_mm\n1,1,0.0,0.92\n3,3,0.0,{ESCAPES}\n"
    ));
    let out = render(&e);
    assert!(!has_raw_control(&out), "{out:?}");
    assert!(!has_raw_control(&e.to_string()), "{e}");
    insta::assert_snapshot!("benkelman_escapes", out);
}

#[test]
fn bidi_overrides_and_c1_controls_are_escaped_and_labels_stay_on_their_field() {
    // The override would show `1.20` as `02.1`; U+009B is a one-byte CSI for some terminals.
    let e = benkelman_err(
        "loaded_seat,measured_seat,offset_m,deflection_mm\n\
         1,1,0.0,\u{202e}1.20\n2,2,\u{9b}0.6,x\n",
    );
    let out = render(&e);
    assert!(!has_raw_control(&out), "{out:?}");
    assert_eq!((e.line(), e.column()), (Some(2), Some(9)));
    insta::assert_snapshot!("benkelman_bidi", out);
}

#[test]
fn a_dvti_file_with_control_characters_renders_escaped() {
    let text = format!("rail r {{\n  mass = 60 kg/m // {ESCAPES}\n  bogus\u{202e} = 1\n}}\n");
    let checked = check_source("ctl.dvti", &text, None);
    let out = render_plain(&checked.diagnostics);
    assert!(checked.has_errors());
    assert!(!has_raw_control(&out), "{out:?}");
    insta::assert_snapshot!("dvti_controls", out);
}

#[test]
fn a_file_name_with_control_characters_is_escaped() {
    let checked = check_files(&[format!("missing{ESCAPES}.dvti")]);
    let out = render_plain(&checked.diagnostics);
    assert!(out.contains("missing␛[2J␛]0;PWNED␇.dvti"), "{out}");
    assert!(!has_raw_control(&out), "{out:?}");
}

#[test]
fn messages_quote_short_escaped_excerpts() {
    let long = "x".repeat(300);
    let header = format!("loaded_seat,measured_seat,offset_m,deflection_mm,{long}\n1,1,0,0.9,1\n");
    let e = benkelman_err(&header);
    assert_eq!(e.kind(), DataErrorKind::UnexpectedColumn);
    assert!(
        e.message().contains(&format!("{}…", "x".repeat(40))) && e.message().len() < 120,
        "{}",
        e.message()
    );
    let e = benkelman_err(&format!(
        "loaded_seat,measured_seat,offset_m,deflection_mm\n1,1,0.0,1e999{}\n",
        "9".repeat(200)
    ));
    assert!(
        e.message().contains('…') && e.message().len() < 120,
        "{}",
        e.message()
    );
}

#[test]
fn binary_data_files_are_named_as_such_without_a_snippet() {
    let tmp = tempfile::tempdir().unwrap();
    let elf = tmp.path().join("ls.csv");
    let mut bytes = b"\x7fELF\x02\x01\x01\0\0\0".to_vec();
    bytes.extend(ESCAPES.bytes().cycle().take(500));
    std::fs::write(&elf, &bytes).unwrap();
    let e = read_benkelman(&elf).unwrap_err();
    assert_eq!(e.kind(), DataErrorKind::Binary);
    assert!(
        e.message()
            .contains("is a binary file (an ELF executable), not a Benkelman CSV"),
        "{}",
        e.message()
    );
    let out = render(&e);
    assert!(
        e.line().is_none() && !out.contains('│'),
        "no snippet: {out}"
    );
    assert!(!has_raw_control(&out), "{out:?}");
    let environ = tmp.path().join("environ");
    std::fs::write(&environ, b"HOME=/root\0SECRET=hunter2\0").unwrap();
    let e = read_benkelman(&environ).unwrap_err();
    assert_eq!(e.kind(), DataErrorKind::Binary);
    assert!(!render(&e).contains("hunter2"), "{}", render(&e));
}

#[cfg(target_os = "linux")]
#[test]
fn the_environment_is_not_printed() {
    let e = read_benkelman(Path::new("/proc/self/environ")).unwrap_err();
    assert_eq!(e.kind(), DataErrorKind::Binary, "{e}");
    assert!(!render(&e).contains('│'), "no snippet: {}", render(&e));
}

#[test]
fn a_binary_import_is_named_as_such() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(
        tmp.path().join("tool.dvti"),
        b"\x7fELF\x02\x01\x01\0\0\0\x1b[2J",
    )
    .unwrap();
    let (codes, out) = check_in("use \"tool.dvti\" as tool\n", tmp.path());
    assert_eq!(codes, ["dvti::binary_file"], "{out}");
    assert!(
        out.contains("is a binary file (an ELF executable), not a .dvti file"),
        "{out}"
    );
}

/// Runs `f` on another thread and fails if it takes longer than 20 s (a FIFO must not block).
fn within_seconds<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(Duration::from_secs(20))
        .expect("reading the file blocked")
}

#[cfg(unix)]
#[test]
fn devices_and_fifos_are_not_regular_files_and_never_block() {
    let tmp = tempfile::tempdir().unwrap();
    let fifo = tmp.path().join("pipe.csv");
    let made = Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(made.success());
    for (path, what) in [
        ("/dev/zero", "is a character device, not a regular file"),
        ("/dev/urandom", "is a character device, not a regular file"),
        ("pipe.csv", "is a FIFO (named pipe), not a regular file"),
    ] {
        let (codes, out) = check_in(&benkelman_scenario(path), tmp.path());
        assert_eq!(codes, ["dvti::data_file_unusable"], "{out}");
        assert!(
            out.contains(what) && !out.contains("does not exist"),
            "{out}"
        );
        let (codes, out) = check_in(&format!("use \"{path}\" as x\n"), tmp.path());
        assert_eq!(codes, ["dvti::not_a_file"], "{out}");
        assert!(out.contains(what), "{out}");
    }
    let e = within_seconds(move || read_benkelman(&fifo).unwrap_err());
    assert_eq!(e.kind(), DataErrorKind::NotAFile, "{e}");
    let e = within_seconds(|| read_benkelman(Path::new("/dev/zero")).unwrap_err());
    assert_eq!(e.kind(), DataErrorKind::NotAFile, "{e}");
}

#[test]
fn oversized_files_are_refused_before_they_are_read() {
    let tmp = tempfile::tempdir().unwrap();
    // Sparse files: the size is real, the disk space is not used.
    let big_import = std::fs::File::create(tmp.path().join("huge.dvti")).unwrap();
    big_import
        .set_len(dvti::input::MAX_SCENARIO_BYTES + 1)
        .unwrap();
    let (codes, out) = check_in("use \"huge.dvti\" as huge\n", tmp.path());
    assert_eq!(codes, ["dvti::file_too_large"], "{out}");
    assert!(
        out.contains("(4194305 bytes), more than the 4 MiB"),
        "{out}"
    );
    let big_data = tmp.path().join("huge.csv");
    std::fs::File::create(&big_data)
        .unwrap()
        .set_len(dvti::input::MAX_DATA_BYTES + 1)
        .unwrap();
    let (codes, out) = check_in(&benkelman_scenario("huge.csv"), tmp.path());
    assert_eq!(codes, ["dvti::data_file_too_large"], "{out}");
    assert!(out.contains("more than the 512 MiB"), "{out}");
    let e = read_benkelman(&big_data).unwrap_err();
    assert_eq!(e.kind(), DataErrorKind::TooLarge, "{e}");
    let kind = dvti::input::InputKind::data("a data file");
    assert!(matches!(
        dvti::input::sha256(&big_data, kind),
        Err(dvti::input::InputError::TooLarge { .. })
    ));
}

#[test]
fn cr_only_line_ends_are_line_ends() {
    let lf = std::fs::read_to_string(repo("scenarios/table1_zimmermann.dvti")).unwrap();
    let cr = lf.replace('\n', "\r");
    let checked = check_source("mac.dvti", &cr, Some(&repo("scenarios")));
    assert!(
        !checked.has_errors(),
        "{}",
        render_plain(&checked.diagnostics)
    );
    assert_eq!(checked.modules[0].scenarios.len(), 1, "not one comment");
    // Line and column of an error count `\r` as a line end.
    let bad = cr.replace("spacing = 600 mm", "spacing = 600 kg");
    let out = render_plain(&check_source("mac.dvti", &bad, Some(&repo("scenarios"))).diagnostics);
    assert!(out.contains("[mac.dvti:17:15]"), "{out}");
    assert!(!out.contains('\r'), "{out:?}");
    // `dvti fmt` writes `\n` and is idempotent.
    let formatted = dvti::syntax::format_source(&cr).unwrap();
    assert_eq!(formatted, dvti::syntax::format_source(&lf).unwrap());
    assert_eq!(dvti::syntax::format_source(&formatted).unwrap(), formatted);
    assert!(!formatted.contains('\r'));
}

#[test]
fn the_wheel_load_minimum_is_one_number_with_one_message() {
    use dvti_loop::effects::dynamic::{WheelLoadSeries, MIN_WHEEL_LOAD_SAMPLES};
    let n = 30;
    let mut text = String::from("t_s,wheel_load_kn\n");
    for i in 0..n {
        text.push_str(&format!("{:.4},{}\n", i as f64 * 0.002, 100 + i));
    }
    let e = parse_wheel_load("w.csv", text.as_bytes(), "any", true).unwrap_err();
    let series = WheelLoadSeries {
        sample_rate: 500.0,
        values: vec![1e5; n],
    };
    let loop_error = series.validate().unwrap_err().to_string();
    assert!(
        loop_error.ends_with(e.message()),
        "{loop_error} / {}",
        e.message()
    );
    assert!(
        e.message()
            .contains(&format!("at least {MIN_WHEEL_LOAD_SAMPLES}")),
        "{}",
        e.message()
    );
}

#[test]
fn nesting_advice_fits_what_is_nested() {
    let depth = dvti::syntax::MAX_NESTING + 1;
    let blocks = format!("{}{}", "a {\n".repeat(depth), "}\n".repeat(depth));
    let e = dvti::syntax::parse(&blocks, dvti::syntax::FileId(0)).unwrap_err();
    let help = e.help.unwrap_or_default();
    assert!(
        e.message.starts_with("blocks") && help.contains("extends") && !help.contains("`let`"),
        "{}: {help}",
        e.message
    );
    let parens = format!("let x = {}1{}\n", "(".repeat(depth), ")".repeat(depth));
    let e = dvti::syntax::parse(&parens, dvti::syntax::FileId(0)).unwrap_err();
    assert!(e.help.unwrap_or_default().contains("`let`"));
}

/// Every file of a bundle but `timing.json`, relative path → bytes.
fn bundle_files(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.file_name() != Some("timing.json".as_ref()) {
                let rel = p.strip_prefix(dir).unwrap().to_path_buf();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

/// Runs the built `dvti run FILE --out OUT` in `cwd` (with `path` as its `PATH`).
fn dvti_run(cwd: &Path, file: &str, out: &Path, path: Option<&str>) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_dvti"));
    cmd.current_dir(cwd)
        .arg("run")
        .arg(file)
        .arg("--out")
        .arg(out);
    if let Some(p) = path {
        cmd.env("PATH", p);
    }
    let o = cmd.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn user_text_in_reports_is_escaped() {
    let tmp = tempfile::tempdir().unwrap();
    let scenario = std::fs::read_to_string(repo("scenarios/table1_zimmermann.dvti")).unwrap();
    let label = format!("<script>alert(1)</script> ![i](http://e/t.png) {ESCAPES} soft");
    let scenario = scenario.replace("label = \"soft pad\"", &format!("label = \"{label}\""));
    std::fs::write(tmp.path().join("t1.dvti"), scenario).unwrap();
    let out = tmp.path().join("out");
    dvti_run(tmp.path(), "t1.dvti", &out, None);
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(
        md.contains("soft") && html.contains("soft"),
        "the label is reported"
    );
    let escaped = |at: usize| md[..at].ends_with('\\');
    assert!(md.match_indices('<').all(|(i, _)| escaped(i)), "{md}");
    assert!(!md.contains("![i]("), "{md}");
    assert!(!html.contains("<script"), "{html}");
    // The workbook is a zip (binary by design); its cells are the CSVs' (tests/report/xlsx.rs).
    for (file, bytes) in bundle_files(&out)
        .into_iter()
        .filter(|(f, _)| !f.ends_with("tables.xlsx"))
    {
        let text = String::from_utf8_lossy(&bytes);
        assert!(
            !has_raw_control(&text.replace('\t', "")),
            "{}",
            file.display()
        );
    }
}

#[test]
fn the_commit_is_recorded_when_dvti_is_built_not_when_it_runs() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::copy(
        repo("scenarios/table1_zimmermann.dvti"),
        tmp.path().join("t.dvti"),
    )
    .unwrap();
    // No `git` on the PATH: a run that asked git would record `unknown`.
    dvti_run(tmp.path(), "t.dvti", &tmp.path().join("out"), Some(""));
    let manifest = std::fs::read_to_string(tmp.path().join("out/manifest.json")).unwrap();
    let m: serde_json::Value = serde_json::from_str(&manifest).unwrap();
    assert_eq!(m["git_commit"], dvti::report::manifest::BUILD_COMMIT);
}

#[test]
fn bundles_do_not_depend_on_the_working_directory() {
    let tmp = tempfile::tempdir().unwrap();
    let proj = tmp.path().join("proj");
    std::fs::create_dir_all(proj.join("data")).unwrap();
    std::fs::create_dir_all(tmp.path().join("elsewhere")).unwrap();
    std::fs::copy(
        repo("scenarios/table1_zimmermann.dvti"),
        proj.join("table1.dvti"),
    )
    .unwrap();
    std::fs::copy(
        repo("../shared/data/section4_inside.csv"),
        proj.join("data/inside.csv"),
    )
    .unwrap();
    std::fs::write(
        proj.join("inside.dvti"),
        benkelman_scenario("data/inside.csv"),
    )
    .unwrap();
    for name in ["table1.dvti", "inside.dvti"] {
        let runs = [
            (proj.clone(), name.to_string()),
            (tmp.path().to_path_buf(), format!("proj/{name}")),
            (tmp.path().join("elsewhere"), format!("../proj/{name}")),
        ];
        let mut bundles = Vec::new();
        for (k, (cwd, file)) in runs.iter().enumerate() {
            let out = tmp.path().join(format!("out-{name}-{k}"));
            dvti_run(cwd, file, &out, None);
            bundles.push(bundle_files(&out));
        }
        for b in &bundles[1..] {
            assert_eq!(
                b.keys().collect::<Vec<_>>(),
                bundles[0].keys().collect::<Vec<_>>()
            );
            for (file, bytes) in b {
                assert!(
                    bytes == &bundles[0][file],
                    "{name}: {} differs",
                    file.display()
                );
            }
        }
    }
}
