//! The stage graph: a stage's hash covers everything it reads, so `dvti explain` shows which
//! stages a change to a scenario invalidates, and identical stages are run once.

use dvti::exec::build_graph;
use dvti::resolve::check_source;

/// Imports, a uniform track and a track whose seats are a stand-in drawn without its own
/// wheel load (it reads the scenario's), and one flexible scenario on `track` with the extra
/// lines `fields`.
fn source(track: &str, fields: &str) -> String {
    let body = |name: &str, stiffness: &str| {
        format!(
            "track {name} {{
  rail = r60e2
  spacing = 600 mm
  seats = 20
  boundary_seats = 5
  pad = zw700
  sleeper = b70
  ballast {{
    modulus = 50 N/mm^2
    thickness = 300 mm
    area = b70.area
  }}
{stiffness}}}
"
        )
    };
    format!(
        "use stdlib.vehicles.locomotive_bobo
use stdlib.rails.r60e2
use stdlib.pads.zw700
use stdlib.sleepers.b70
let z1 = stand_in(sd = 0.20 mm, mean = 1.05 mm, seats = 20, seed = 21)
{}{}
scenario run {{
  model = flexible
  vehicle = locomotive_bobo
  track = {track}
  speed = 100 km/h
  track_modes = 30
  track_position = 40 m
{fields}
}}
",
        body("uniform", ""),
        body("drawn", "  stiffness = z1\n"),
    )
}

/// The `dvti explain` text of a source (its graph's listing).
fn explain(text: &str) -> String {
    let checked = check_source("graph.dvti", text, None);
    assert!(
        !checked.has_errors(),
        "{}",
        dvti::diag::render_plain(&checked.diagnostics)
    );
    let m = &checked.modules[0];
    let g = build_graph(m);
    g.graph.explain(&g.name)
}

/// The hash prefix `explain` shows for the one stage of kind `tag`.
fn hash_of(explain: &str, tag: &str) -> String {
    let lines: Vec<&str> = explain
        .lines()
        .filter(|l| l.split_whitespace().nth(1) == Some(tag))
        .collect();
    assert_eq!(lines.len(), 1, "one `{tag}` stage in\n{explain}");
    lines[0]
        .split_whitespace()
        .nth(2)
        .expect("a hash column")
        .to_string()
}

#[test]
fn explain_shows_a_new_track_modes_hash_when_run_length_changes() {
    let a = explain(&source("uniform", "  run_length = 60 m\n"));
    let b = explain(&source("uniform", "  run_length = 80 m\n"));
    // The modal track is sized by the run frame, which reads the run length...
    assert_ne!(hash_of(&a, "frame"), hash_of(&b, "frame"));
    assert_ne!(hash_of(&a, "track-modes"), hash_of(&b, "track-modes"));
    // ... the FEM track is not.
    assert_eq!(hash_of(&a, "fem-track"), hash_of(&b, "fem-track"));
}

#[test]
fn explain_shows_a_new_track_hash_when_wheel_load_changes() {
    // A stand-in without its own wheel load draws its seats at the scenario's.
    let a = explain(&source(
        "drawn",
        "  run_length = 60 m\n  wheel_load = 100 kN\n",
    ));
    let b = explain(&source(
        "drawn",
        "  run_length = 60 m\n  wheel_load = 110 kN\n",
    ));
    assert_ne!(hash_of(&a, "fem-track"), hash_of(&b, "fem-track"));
    assert_ne!(hash_of(&a, "track-modes"), hash_of(&b, "track-modes"));
    // A uniform track does not read the wheel load: its stage is unchanged and shared.
    let c = explain(&source(
        "uniform",
        "  run_length = 60 m\n  wheel_load = 100 kN\n",
    ));
    let d = explain(&source(
        "uniform",
        "  run_length = 60 m\n  wheel_load = 110 kN\n",
    ));
    assert_eq!(hash_of(&c, "fem-track"), hash_of(&d, "fem-track"));
}

/// Model 4 of section 4: four scenarios on two tracks (measured and uniform), each track
/// under two geometries with the same run frame. The modal track is condensed once per
/// track and shared by its two scenarios: two condensations, not four.
#[test]
fn model4_section4_condenses_two_tracks_not_four() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/model4_section4.dvti"
    );
    let checked = dvti::resolve::check_files(&[path]);
    assert!(
        !checked.has_errors(),
        "{}",
        dvti::diag::render_plain(&checked.diagnostics)
    );
    let g = build_graph(&checked.modules[0]);
    let condensations: Vec<usize> = g
        .graph
        .stages()
        .enumerate()
        .filter(|(_, s)| s.tag == "track-modes")
        .map(|(i, _)| i)
        .collect();
    assert_eq!(condensations.len(), 2, "{}", g.graph.explain(&g.name));
    let mut users = vec![0; condensations.len()];
    for u in &g.units {
        let dvti::exec::Unit::Scenario { stages, .. } = u else {
            continue;
        };
        let id = stages.track_modes.expect("a flexible scenario").id();
        let k = condensations.iter().position(|&c| c == id).expect("listed");
        users[k] += 1;
        assert!(stages.simulate.is_some(), "each scenario simulates");
    }
    assert_eq!(users, vec![2, 2], "each modal track serves two scenarios");
    assert_eq!(g.graph.stages().filter(|s| s.tag == "simulate").count(), 4);
}
