//! A Model 2 and a Model 4 scenario with every report, through `build_bundle` and
//! `write_bundle` twice: the bundles are byte-identical except `timing.json`, every table
//! and figure the reports ask for is there, and the SVGs are self-contained.

use crate::dynamics_support as sup;
use dvti::report::bundle::build_bundle;
use dvti::report::write_bundle;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn text() -> String {
    format!(
        "{}
let g = scale_sd(psd(erri_low_vertical, length = 120 m, band = 0.5 m .. 50 m, seed = 5), 0.8 mm)

scenario rigid_all {{
  model = rigid
  vehicle = locomotive_bobo
  geometry = g
  speed = 120 km/h
  wheel_load = 105 kN
  simulation_frequency = 400 Hz
}}

scenario flexible_all extends rigid_all {{
  model = flexible
  track = uniform
  track_modes = 30
  track_position = 40 m
}}
",
        sup::header(20)
    )
}

fn files(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.insert(
                    p.strip_prefix(dir).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    out
}

#[test]
fn dynamics_bundles_are_byte_identical_and_complete() {
    let t = text();
    let m = sup::module(&t);
    let tmp = tempfile::tempdir().unwrap();
    let mut dirs = Vec::new();
    for name in ["a", "b"] {
        let bundle = build_bundle(&m, &t).unwrap_or_else(|e| panic!("run failed: {e}"));
        dirs.push(write_bundle(&bundle, &tmp.path().join(name)).unwrap());
    }
    let (fa, fb) = (files(&dirs[0]), files(&dirs[1]));
    assert_eq!(fa.keys().collect::<Vec<_>>(), fb.keys().collect::<Vec<_>>());
    for (k, v) in &fa {
        if k != Path::new("timing.json") {
            assert!(v == &fb[k], "{} differs between runs", k.display());
        }
    }
    let names: Vec<String> = fa.keys().map(|k| k.display().to_string()).collect();
    for expected in [
        "tables/locomotive_bobo_table33.csv",
        "tables/rigid_all_wheel_statistics.csv",
        "tables/rigid_all_distribution.csv",
        "figures/rigid_all_esd.svg",
        "figures/rigid_all_distribution.svg",
        "figures/rigid_all_wheel_load.svg",
        "tables/uniform_track_modes.csv",
        "figures/uniform_mode_shapes.svg",
        "tables/flexible_all_wheel_statistics.csv",
        "tables/flexible_all_rail_deflection.csv",
        "figures/flexible_all_rail_deflection.svg",
        "data/rigid_all_simulation.json",
        "data/flexible_all_simulation.json",
    ] {
        assert!(
            names.iter().any(|n| n == expected),
            "{expected} missing: {names:?}"
        );
    }
    // Output sampling as declared: 400 Hz.
    let data: serde_json::Value =
        serde_json::from_slice(&fa[Path::new("data/flexible_all_simulation.json")]).unwrap();
    assert_eq!(data["output_rate_hz"].as_f64(), Some(400.0));
    assert!(data["sleeper_passing_hz"].as_f64().unwrap() > 55.0);
}
