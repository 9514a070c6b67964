//! Model 3 through the exec path: the quasi-static run over the modal track. Its rail
//! deflection at the interview seats equals an independent static FEM solve of the same
//! (uniform) track under the run's own wheel loads at the run's wheel positions, sample by
//! sample (the modal track's residual flexibility makes its statics exact; 0.1 % of the
//! largest deflection allowed), and the wheel loads stay at the static load.

use crate::dynamics_support as sup;
use dvti::exec::stiffness::{fem_rail, seat_template};
use dvti::solve::fem::{Mesh, PointLoad, StaticSolver, Track};

fn scenario() -> String {
    format!(
        "{}
scenario crawl {{
  model = quasi_static
  vehicle = locomotive_bobo
  track = uniform
  track_modes = 20
  run_length = 20 m
}}
",
        sup::header(30)
    )
}

#[test]
fn quasi_static_deflection_matches_the_fem_statics() {
    let m = sup::module(&scenario());
    let sc = m.scenario("crawl").unwrap();
    assert_eq!(sc.speed, Some(1.0), "Model 3 runs at 1 m/s unless stated");
    let r = sup::run(&m, "crawl").expect("runs");
    let s = sup::simulation(&r);
    assert_eq!(s.filter, None);
    assert_eq!(s.deflections.len(), 3);
    // The long track the modal track was condensed from: uniform seats at its seat positions.
    let built = r
        .done
        .get(r.stages.track_modes.expect("a modal track stage"))
        .and_then(|d| d.tracks.first().cloned())
        .expect("modal track");
    let ir_track = sc.track.as_ref().unwrap();
    let fem = Track {
        rail: fem_rail(&ir_track.rail),
        seat_x: built.seat_x.clone(),
        supports: vec![seat_template(ir_track); built.seat_x.len()],
        overhang: 0.0,
    };
    let mut solver = StaticSolver::new(&fem, &Mesh::default()).unwrap();
    // Wheels on rail 0 (the simulated one; rail 1 mirrors it).
    let rail0: Vec<usize> = s
        .wheels
        .iter()
        .enumerate()
        .filter(|(_, w)| w.wheel.ends_with(".right"))
        .map(|(i, _)| i)
        .collect();
    assert_eq!(rail0.len(), 4);
    let seat_index: Vec<usize> = s
        .deflections
        .iter()
        .map(|d| {
            fem.seat_x
                .iter()
                .position(|x| (x - d.x).abs() < 1e-9)
                .expect("interview point is a seat")
        })
        .collect();
    let mut worst = 0.0f64;
    let mut largest = 0.0f64;
    for (k, pos) in s.position.iter().enumerate() {
        let loads: Vec<PointLoad> = rail0
            .iter()
            .map(|&i| PointLoad {
                x: pos + s.wheel_x[i],
                force: s.force[i][k],
            })
            .collect();
        let sol = solver.solve(&loads).unwrap();
        for (j, &seat) in seat_index.iter().enumerate() {
            let fe = sol.seat_deflection[seat];
            worst = worst.max((s.deflection_series[j][k] - fe).abs());
            largest = largest.max(fe.abs());
        }
    }
    println!(
        "largest deflection {:.4} mm, largest modal − FEM difference {:.2e} mm",
        largest * 1e3,
        worst * 1e3
    );
    assert!(largest > 0.5e-3, "the wheels pass the interview seats");
    assert!(worst < 1e-3 * largest, "difference {worst} m");
    // Quasi-static wheel loads on uniform track: the static load within 0.1 %.
    for w in &s.wheels {
        assert!(
            (w.max / w.static_load - 1.0).abs() < 1e-3
                && (w.min / w.static_load - 1.0).abs() < 1e-3,
            "{}: {} … {} N",
            w.wheel,
            w.min,
            w.max
        );
    }
    // Its report has the deflection table and figure (Figure 45 analogue).
    let figs: Vec<&str> = r
        .sections
        .iter()
        .flat_map(|s| s.figures.iter().map(|f| f.id.as_str()))
        .collect();
    assert!(figs.contains(&"crawl_rail_deflection"), "{figs:?}");
}
