//! Model 4 through the exec path on perfect geometry and uniform stiffness: the 20 Hz
//! filtered wheel load of every wheel stays at its static value within 0.1 % (the
//! validation), the modal track is built once per track and the run is deterministic.

use crate::dynamics_support as sup;

fn scenario() -> String {
    format!(
        "{}
scenario perfect {{
  model = flexible
  vehicle = locomotive_bobo
  track = uniform
  speed = 100 km/h
  track_modes = 40
  run_length = 40 m
  reports = [wheel_load_statistics, track_modes, wheel_load_plot]
}}
",
        sup::header(30)
    )
}

#[test]
fn perfect_uniform_track_gives_the_static_wheel_load() {
    let m = sup::module(&scenario());
    let r = sup::run(&m, "perfect").expect("runs");
    let s = sup::simulation(&r);
    assert_eq!(s.track_kind, "modal");
    assert_eq!(s.wheels.len(), 8);
    for w in &s.wheels {
        // Reference: the static load of the initial equilibrium; tolerance 0.1 %.
        let dev = (w.max - w.static_load)
            .abs()
            .max((w.min - w.static_load).abs())
            / w.static_load;
        assert!(dev < 1e-3, "{}: deviation {dev:.2e}", w.wheel);
        assert!(
            w.dlf_percent.abs() < 0.1,
            "{}: DLF {} %",
            w.wheel,
            w.dlf_percent
        );
        // The masses give 102.5 kN per wheel (THESIS.md); the track's compliance does not
        // change the static distribution of this symmetric vehicle by more than 0.5 %.
        assert!((w.static_load / (83_600.0 * 9.81 / 8.0) - 1.0).abs() < 5e-3);
    }
    assert!(s.contact_losses.is_empty());
    assert!(!s.above_critical_speed);
    // Sections: track modes (appendix 30 table) and the simulation with its figure.
    let ids: Vec<&str> = r
        .sections
        .iter()
        .flat_map(|s| s.tables.iter().map(|t| t.id.as_str()))
        .collect();
    assert!(ids.contains(&"uniform_track_modes"), "{ids:?}");
    assert!(ids.contains(&"perfect_wheel_statistics"), "{ids:?}");
    let modes_table = r
        .sections
        .iter()
        .flat_map(|s| &s.tables)
        .find(|t| t.id == "uniform_track_modes")
        .unwrap();
    assert_eq!(modes_table.rows.len(), 40);
}

#[test]
fn two_runs_are_bit_identical() {
    let m = sup::module(&scenario());
    let a = sup::simulation(&sup::run(&m, "perfect").unwrap());
    let b = sup::simulation(&sup::run(&m, "perfect").unwrap());
    assert_eq!(a.force.len(), b.force.len());
    for (x, y) in a.force.iter().zip(&b.force) {
        assert!(x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits()));
    }
    assert_eq!(
        serde_json::to_string(a.as_ref()).unwrap(),
        serde_json::to_string(b.as_ref()).unwrap()
    );
}
