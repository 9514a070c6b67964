//! A tiny DVTI_XYZ study through the exec path (2 speeds × Y 0/1 × Z 0/1, short runs, few
//! track modes): the Tables 38–41 layouts with blank cells for runs the study does not have,
//! Table 40's labelled comparison with the dissertation, Table 41's DB 1993 column computed by
//! `analytic::db1993`, the ESD overlay of the hybrid runs, and sharing of stages.

use crate::dynamics_support as sup;
use dvti::exec::graph::plan_study;
use dvti::exec::Unit;
use dvti::report::sections::study;
use dvti::report::Table;

fn text() -> String {
    format!(
        "{}
use stdlib.thesis
let g1 = scale_sd(psd(erri_low_vertical, length = 120 m, band = 0.5 m .. 50 m, seed = 11), 1.0 mm)
let z1 = stand_in(sd = 0.20 mm, mean = 1.05 mm, seats = 20, seed = 21)

scenario base {{
  model = flexible
  vehicle = locomotive_bobo
  track = uniform
  speed = 100 km/h
  wheel_load = 105 kN
  track_modes = 30
  track_position = 40 m
  run_length = 60 m
  reports = [wheel_load_statistics, esd]
}}

study tiny {{
  base = base
  x {{
    speed = [80 km/h, 120 km/h]
    simulation_frequency = [250 Hz, 400 Hz]
  }}
  y {{
    geometry = [g1]
  }}
  z {{
    stiffness = [z1]
  }}
  runs = [grid(x = 1 .. 2, y = 0 .. 1, z = 0 .. 1)]
  reports = [dlf_table, esd]
  reference = thesis.table40
}}
",
        sup::header(20)
    )
}

fn render(t: &Table) -> String {
    let mut s = format!("{} — {}\n", t.id, t.caption);
    let head: Vec<String> = t.columns.iter().map(|c| c.heading()).collect();
    s.push_str(&format!("| {} |\n", head.join(" | ")));
    for row in &t.rows {
        let cells: Vec<String> = row.iter().map(|c| c.render()).collect();
        s.push_str(&format!("| {} |\n", cells.join(" | ")));
    }
    s
}

#[test]
fn tiny_study_gives_the_dissertation_table_layouts() {
    let m = sup::module(&text());
    let st = m.study("tiny").expect("study");
    assert_eq!(st.runs.len(), 8);
    let plan = plan_study(st);
    // Stages shared by hash: one geometry, two tracks (uniform, stand-in), two modal tracks,
    // one vehicle, eight simulations.
    let count = |tag: &str| plan.graph.stages().filter(|s| s.tag == tag).count();
    assert_eq!(count("geometry"), 1);
    assert_eq!(count("fem-track"), 2);
    assert_eq!(count("track-modes"), 2);
    assert_eq!(count("vehicle-modes"), 1);
    assert_eq!(count("simulate"), 8);
    let Unit::Study { runs, .. } = &plan.units[0] else {
        panic!("a study's graph has a study unit")
    };
    let done = dvti::exec::run(&plan.graph, &plan.name).expect("study runs");
    let summary = study::sections(st, runs, &done).expect("summary");
    let tables: Vec<&Table> = summary.sections.iter().flat_map(|s| &s.tables).collect();
    let ids: Vec<&str> = tables.iter().map(|t| t.id.as_str()).collect();
    assert_eq!(
        ids,
        vec![
            "tiny_runs",
            "tiny_table40",
            "tiny_table38",
            "tiny_table39",
            "tiny_table41"
        ]
    );
    // Every modal track was condensed once and shared by the runs of its stiffness level.
    let mut modal: Vec<usize> = runs
        .iter()
        .filter_map(|(_, r)| r.track_modes)
        .map(|h| h.id())
        .collect();
    modal.sort_unstable();
    for id in modal
        .iter()
        .copied()
        .collect::<std::collections::BTreeSet<_>>()
    {
        let users = modal.iter().filter(|&&i| i == id).count();
        assert_eq!(users, 4, "modal track stage {id} is shared by {users} runs");
    }
    for (_, r) in runs {
        let d = done
            .get(r.track_modes.expect("a modal track"))
            .expect("ran");
        assert_eq!(d.tracks.len(), 1);
    }
    // Perfect geometry on uniform track (run 100): max/mean − 1 of a load that stays at its
    // static level is 0 (max/105 kN − 1 gave the −2.4 % of the masses' 102.5 kN).
    let dlf100 = tables[0].rows[0][7].render();
    assert_eq!(tables[0].rows[0][0].render(), "100");
    assert_eq!(dlf100, "0.0", "perfect run DLF");
    // No cell of the Table 39 layout (stiffness only) is negative.
    for row in &tables[3].rows {
        for c in &row[2..] {
            let v: f64 = c.render().parse().expect("a number");
            assert!(v >= 0.0, "Table 39 cell {v}");
        }
    }
    // Table 41: DB 1993 with n = 0.10 (Y = 1) at 80 km/h: φ = 1 + 20/380, DLF = 31.6 %.
    let t41 = tables[4];
    assert_eq!(t41.rows[0][4].render(), "1.053");
    assert_eq!(t41.rows[0][5].render(), "31.6");
    // ESD overlay of each hybrid run with its two partners.
    let figs: Vec<&str> = summary
        .sections
        .iter()
        .flat_map(|s| s.figures.iter().map(|f| f.id.as_str()))
        .collect();
    assert_eq!(figs, vec!["tiny_esd_111", "tiny_esd_211"]);
    let snapshot: String = tables[1..]
        .iter()
        .map(|t| render(t))
        .collect::<Vec<_>>()
        .join("\n");
    insta::assert_snapshot!("tiny_study_tables", snapshot);
}
