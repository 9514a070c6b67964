//! report.html in a real browser (headless Chromium): the main job
//! (`scenarios/model4_section4.dvti`), a reduced Table 37 study with the printed Table 40,
//! and a loop bundle (`scenarios/loop_real_data.dvti`).
//!
//! A copy of each report gets a small check script (the report itself has none); Chromium
//! runs it with `--dump-dom` and the script writes its findings into the DOM: every link of
//! the table of contents resolves, no table is wider than the page, every figure's SVG is an
//! SVG element with a drawn extent, and (main job) the Table 35 comparison ends within the
//! first screen of a 1280 × 800 window. A screenshot of each first screen and a print (PDF,
//! through the print stylesheet) are kept under the test's temporary target folder, whose
//! path is printed, for review.
//!
//! Without Chromium the test prints why it is skipped and returns, unless
//! `DVTI_REQUIRE_CHROMIUM=1` (set by `.ci/run`, which installs it): then it fails.

use std::path::{Path, PathBuf};
use std::process::Command;

use dvti::report::bundle::build_bundle;
use dvti::report::{write_bundle, Bundle};
use dvti::resolve::{check_files, check_source};

const WIDTH: u32 = 1280;
const HEIGHT: u32 = 800;

/// The Chromium binary: `$DVTI_CHROMIUM`, else `chromium` or `chromium-browser` on the PATH.
fn chromium() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("DVTI_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .flat_map(|d| [d.join("chromium"), d.join("chromium-browser")])
        .find(|p| p.is_file())
}

/// Runs Chromium headless on `page` with the flags a clean, offline, unattended run needs.
fn run_chromium(bin: &Path, extra: &[String], page: &Path) -> std::process::Output {
    let profile = tempfile::tempdir().unwrap();
    let out = Command::new(bin)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            &format!("--window-size={WIDTH},{HEIGHT}"),
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .args(extra)
        .arg(format!("file://{}", page.display()))
        .output()
        .expect("chromium starts");
    assert!(
        out.status.success(),
        "chromium failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The check script: its findings as `<pre id="dvti-check">` lines `ok …` / `FAIL …`.
const CHECK: &str = r#"<script>
(function () {
  var out = [];
  function fail(m) { out.push("FAIL " + m); }
  var vw = document.documentElement.clientWidth, vh = window.innerHeight;
  var first = document.querySelector("[data-first-screen]");
  if (first) {
    var t = document.getElementById(first.getAttribute("data-first-screen"));
    if (!t) { fail("no element " + first.getAttribute("data-first-screen")); }
    else {
      var b = t.getBoundingClientRect().bottom;
      if (b > vh) { fail("first-screen table ends at " + b + " px, window " + vh + " px"); }
      else { out.push("ok first screen: table ends at " + Math.round(b) + " of " + vh + " px"); }
    }
  }
  var links = document.querySelectorAll("nav.toc a[href^='#']");
  var broken = 0;
  links.forEach(function (a) {
    if (!document.getElementById(a.getAttribute("href").slice(1))) {
      broken++; fail("toc link " + a.getAttribute("href") + " resolves to nothing");
    }
  });
  if (links.length === 0) { fail("the table of contents has no links"); }
  out.push("ok toc links: " + links.length + ", broken " + broken);
  document.querySelectorAll("details").forEach(function (d) { d.open = true; });
  var tables = document.querySelectorAll("table");
  tables.forEach(function (t) {
    var r = t.getBoundingClientRect();
    if (r.right > vw + 1 || r.left < -1) {
      fail("table " + t.id + " spans " + Math.round(r.left) + " … " + Math.round(r.right) +
        " px, page " + vw + " px");
    }
  });
  if (document.documentElement.scrollWidth > vw + 1) {
    fail("the page is " + document.documentElement.scrollWidth + " px wide, window " + vw);
  }
  out.push("ok tables: " + tables.length);
  var figs = document.querySelectorAll("figure");
  figs.forEach(function (f) {
    var s = f.querySelector("svg");
    if (!s || !(s instanceof SVGSVGElement)) { fail("figure " + f.id + " has no SVG"); return; }
    var r = s.getBoundingClientRect(), bb = s.getBBox();
    if (r.width < 50 || r.height < 50 || bb.width <= 0 || bb.height <= 0 || s.childElementCount === 0) {
      fail("figure " + f.id + " draws nothing (" + r.width + " × " + r.height + ")");
    }
  });
  out.push("ok figures: " + figs.length);
  var pre = document.createElement("pre");
  pre.id = "dvti-check";
  pre.textContent = out.join("\n");
  document.body.appendChild(pre);
})();
</script>
"#;

/// Writes `bundle` under `dir/name`, checks its report.html in Chromium and keeps a
/// screenshot of the first screen in `shots`. `first_screen`: a table id that must end
/// within the first screen.
fn check_in_browser(
    bin: &Path,
    bundle: &Bundle,
    dir: &Path,
    name: &str,
    first_screen: Option<&str>,
    shots: &Path,
) {
    let out = dir.join(name);
    write_bundle(bundle, &out).unwrap();
    let page = out.join("report.html");
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(!html.contains("<script"), "the report itself has no script");
    let marker = first_screen.map_or(String::new(), |id| {
        format!("<div data-first-screen=\"table-{id}\"></div>")
    });
    let checked = html.replace("</body>", &format!("{marker}{CHECK}</body>"));
    let check_page = out.join("check.html");
    std::fs::write(&check_page, checked).unwrap();
    let dom = run_chromium(
        bin,
        &["--dump-dom".into(), "--virtual-time-budget=5000".into()],
        &check_page,
    );
    std::fs::remove_file(&check_page).unwrap();
    let dom = String::from_utf8_lossy(&dom.stdout);
    let start = dom
        .find("<pre id=\"dvti-check\">")
        .unwrap_or_else(|| panic!("{name}: the check script did not run:\n{dom:.2000}"));
    let end = dom[start..].find("</pre>").map_or(dom.len(), |e| start + e);
    let report = &dom[start + "<pre id=\"dvti-check\">".len()..end];
    println!("{name}:\n{report}");
    assert!(!report.contains("FAIL"), "{name}: {report}");
    let shot = shots.join(format!("{name}.png"));
    run_chromium(bin, &[format!("--screenshot={}", shot.display())], &page);
    let png = std::fs::read(&shot).unwrap();
    assert!(png.starts_with(b"\x89PNG"), "{name}: no screenshot");
    println!("{name}: screenshot {}", shot.display());
    // The print stylesheet: the page prints (collapsed parts open, no navigation).
    let pdf = shots.join(format!("{name}.pdf"));
    run_chromium(
        bin,
        &[
            format!("--print-to-pdf={}", pdf.display()),
            "--no-pdf-header-footer".into(),
        ],
        &page,
    );
    let bytes = std::fs::read(&pdf).unwrap();
    assert!(
        bytes.starts_with(b"%PDF") && bytes.len() > 10_000,
        "{name}: no PDF"
    );
    println!("{name}: printed {}", pdf.display());
}

fn scenario_bundle(file: &str) -> Bundle {
    let path = format!("{}/scenarios/{file}", env!("CARGO_MANIFEST_DIR"));
    let checked = check_files(&[path.as_str()]);
    assert!(
        !checked.has_errors(),
        "{}",
        dvti::diag::render_plain(&checked.diagnostics)
    );
    let text = std::fs::read_to_string(&path).unwrap();
    build_bundle(&checked.modules[0], &text).unwrap()
}

/// A reduced Table 37 study: three speed, geometry and stiffness levels, and only the runs
/// of Table 40's row 333 (short runs, few modes), compared with the printed Table 40.
pub const REDUCED_STUDY: &str = r#"
use stdlib.vehicles.locomotive_bobo
use stdlib.rails.r60e2
use stdlib.pads.zw700
use stdlib.sleepers.b70
use stdlib.spectra.erri_low_vertical
use stdlib.thesis

track uniform {
  rail = r60e2
  spacing = 600 mm
  seats = 20
  boundary_seats = 5
  pad = zw700
  sleeper = b70
  ballast {
    modulus = 50 N/mm^2
    thickness = 300 mm
    area = b70.area
  }
}

let g1 = scale_sd(psd(erri_low_vertical, length = 120 m, band = 0.5 m .. 50 m, seed = 11), 0.20 mm)
let g2 = scale_sd(psd(erri_low_vertical, length = 120 m, band = 0.5 m .. 50 m, seed = 12), 0.82 mm)
let g3 = scale_sd(psd(erri_low_vertical, length = 120 m, band = 0.5 m .. 50 m, seed = 13), 1.77 mm)
let z1 = stand_in(sd = 0.07 mm, mean = 1.05 mm, seats = 20, seed = 21)
let z2 = stand_in(sd = 0.08 mm, mean = 1.05 mm, seats = 20, seed = 22)
let z3 = stand_in(sd = 0.20 mm, mean = 1.05 mm, seats = 20, seed = 23)

scenario base {
  model = flexible
  vehicle = locomotive_bobo
  track = uniform
  speed = 160 km/h
  wheel_load = 105 kN
  track_modes = 30
  track_position = 40 m
  run_length = 60 m
  reports = [wheel_load_statistics, esd]
}

study reduced {
  base = base
  x {
    speed = [80 km/h, 120 km/h, 160 km/h]
    simulation_frequency = [250 Hz, 400 Hz, 500 Hz]
  }
  y {
    geometry = [g1, g2, g3]
  }
  z {
    stiffness = [z1, z2, z3]
  }
  runs = ["333", "330", "303"]
  reports = [dlf_table, esd]
  reference = thesis.table40
}
"#;

/// The reduced study's bundle.
pub fn reduced_study_bundle() -> Bundle {
    let checked = check_source("reduced_study.dvti", REDUCED_STUDY, None);
    assert!(
        !checked.has_errors(),
        "{}",
        dvti::diag::render_plain(&checked.diagnostics)
    );
    build_bundle(&checked.modules[0], REDUCED_STUDY).unwrap()
}

#[test]
fn reports_open_in_a_real_browser() {
    let Some(bin) = chromium() else {
        if std::env::var_os("DVTI_REQUIRE_CHROMIUM").is_some_and(|v| v == "1") {
            panic!("chromium not found, and DVTI_REQUIRE_CHROMIUM=1 requires it");
        }
        println!("skipped: chromium not found (.ci/run installs it)");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let shots = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("browser-screenshots");
    std::fs::create_dir_all(&shots).unwrap();

    let main = scenario_bundle("model4_section4.dvti");
    // The answer first: the summary opens the report with the Table 35 comparison.
    assert_eq!(main.sections[0].title, "Summary");
    assert_eq!(main.sections[0].tables[0].id, "summary_table35");
    check_in_browser(
        &bin,
        &main,
        dir.path(),
        "model4_section4",
        Some("summary_table35"),
        &shots,
    );

    let study = reduced_study_bundle();
    let t40 = study.sections[0]
        .tables
        .iter()
        .find(|t| t.id == "reduced_table40")
        .expect("Table 40 in the summary");
    assert!(t40.columns.iter().any(|c| c.name == "dissertation Y and Z"));
    check_in_browser(&bin, &study, dir.path(), "reduced_study", None, &shots);

    let lp = scenario_bundle("loop_real_data.dvti");
    check_in_browser(&bin, &lp, dir.path(), "loop_real_data", None, &shots);
}
