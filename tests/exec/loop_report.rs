//! The closed-loop report sections: the static loop run on a real Benkelman file
//! read with dvti's own reader, and the dynamic loop on a generated wheel-load series with a
//! wheel flat. Each builds its sections, puts them into a bundle, validates it (ids unique
//! and file-safe, table shapes), writes it (SVGs checked), and snapshots the markdown of the
//! summary, margin, evidence and chosen-effect tables (numbers rounded by the tables' cell
//! decimals). Every candidate of every scored round must have its row.
//!
//! References and tolerances:
//! - static: the loop's base refit reproduces dvti-fem's least-squares calibration (same
//!   objective) within 1 % of RMS; the final RMS never exceeds the base RMS;
//! - dynamic: a 0.3 mm flat (truth) comes back within 10 % (different integration of the
//!   truth and the fitting model, 1 kN noise), and the final RMS lies within 1.5× the noise.

use dvti::exec::closed_loop::DynamicSeries;
use dvti::report::sections::closed_loop::dynamic_loop_sections;
use dvti::report::sections::closed_loop::static_loop_sections;
use dvti::report::{render, write_bundle, Bundle, Manifest, Section, Table};
use dvti::syntax::Span;
use dvti_fem::benkelman::{DeflectionData, DeflectionPoint};
use dvti_loop::dynamic_loop::{run_dynamic_loop, DynamicParams};
use dvti_loop::effects::dynamic::{DynamicSetup, WheelFlat, WheelLoadModel, WheelLoadSeries};
use dvti_loop::report::RowStatus;
use dvti_loop::select::{run_loop, LoopParams, LoopSetup};
use dvti_loop::{Candidate, LoopResult};
use rand_chacha::rand_core::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const DATA: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../shared/data/section3_inside.csv"
);
/// Served wheel load of the section-3 inside file (its header; seed Table 17), N.
const SECTION3_INSIDE_LOAD: f64 = 85e3;
/// Sleeper spacing of the file (its header), m.
const SPACING: f64 = 0.6;

/// The file read with dvti's reader, as the stiffness stage does (rows at the declared load,
/// converted into the FEM crate's points).
fn read_real() -> DeflectionData {
    let file = dvti::data::read_benkelman(std::path::Path::new(DATA)).expect("read");
    let rows = file.rows_at_load(Some(SECTION3_INSIDE_LOAD)).expect("rows");
    let points = rows
        .iter()
        .map(|r| DeflectionPoint {
            loaded_seat: r.loaded_seat,
            measured_seat: r.measured_seat,
            offset: r.offset_m,
            deflection: r.deflection_m,
            wheel_load: r.wheel_load_n.unwrap_or(SECTION3_INSIDE_LOAD),
        })
        .collect();
    DeflectionData::new(points, SPACING).expect("valid data")
}

fn bundle_of(sections: Vec<Section>) -> Bundle {
    let mut b = Bundle::new("closed loop", Manifest::new("loop_report", "loop {}\n"));
    b.sections = sections;
    b
}

fn find<'a>(b: &'a Bundle, id: &str) -> &'a Table {
    b.sections
        .iter()
        .flat_map(|s| &s.tables)
        .find(|t| t.id == id)
        .unwrap_or_else(|| panic!("table {id} missing"))
}

/// Markdown of the given tables only (no provenance footer: it holds the commit).
fn tables_markdown(b: &Bundle, ids: &[String]) -> String {
    let mut s = Section::new("tables");
    for id in ids {
        s = s.table(find(b, id).clone());
    }
    let md = render::markdown(&bundle_of(vec![s]));
    md.split("\n---\n").next().unwrap_or_default().to_string()
}

/// Writes the bundle (the writer checks every SVG); with `DVTI_KEEP_LOOP_BUNDLE=<dir>` it is
/// also written there for inspection.
fn write_ok(b: &Bundle, name: &str) {
    let dir = tempfile::tempdir().expect("tempdir");
    write_bundle(b, &dir.path().join(name)).expect("bundle writes (ids, shapes, SVGs)");
    if let Ok(keep) = std::env::var("DVTI_KEEP_LOOP_BUNDLE") {
        let _ = write_bundle(b, &std::path::Path::new(&keep).join(name));
    }
}

#[test]
fn static_loop_report_on_section3_inside() {
    let data = read_real();
    let candidates = Candidate::static_library();
    let t0 = std::time::Instant::now();
    let (report, stats) = run_loop(
        &data,
        &LoopSetup::default(),
        &candidates,
        &LoopParams::default(),
    )
    .expect("loop runs");
    println!(
        "loop: {} rounds, {} fits, {} CV fits in {:.2?}",
        stats.rounds,
        stats.fits,
        stats.cv_fits,
        t0.elapsed()
    );
    // Physics: the base refit is dvti-fem's least-squares calibration (1 %), and the loop
    // never makes the error worse.
    assert!((report.base.loop_rms / report.base.fem_rms - 1.0).abs() < 0.01);
    assert!(report.after.rms <= report.before.rms * (1.0 + 1e-9));

    let sections =
        static_loop_sections("section3 inside", &report, Span::default()).expect("sections build");
    let b = bundle_of(sections);
    b.validate().expect("bundle validates");
    let id = "section3_inside_loop";
    let mut ids = vec![format!("{id}_summary"), format!("{id}_margin")];
    let mut scored = 0;
    for round in &report.rounds {
        if round.rows.is_empty() {
            continue;
        }
        scored += 1;
        let t = find(&b, &format!("{id}_r{}_evidence", round.round));
        // Every candidate has its row, whatever its status.
        assert_eq!(t.rows.len(), round.rows.len());
        assert_eq!(t.rows.len(), candidates.len());
        for ((row, c), ev) in t.rows.iter().zip(&candidates).zip(&round.rows) {
            assert_eq!(row[0].render(), c.name());
            // A fit that did not converge is shown as such, not dropped.
            if ev.status == RowStatus::NotConverged {
                assert_eq!(row[1].render(), "not converged");
            }
        }
        // One load level in the file: the load-dependent candidates say so.
        let void = t
            .rows
            .iter()
            .find(|r| r[0].render() == "voided_sleeper")
            .expect("void row");
        assert_eq!(void[1].render(), "not identifiable");
        ids.push(t.id.clone());
    }
    assert!(scored >= 1 || !report.rounds[0].structure.any_structured);
    if !report.chosen.is_empty() {
        ids.push(format!("{id}_chosen"));
    }
    // The seat table covers every loaded seat; the summary states the measured RMS.
    assert_eq!(
        find(&b, &format!("{id}_seat_errors")).rows.len(),
        report.before.per_seat.len()
    );
    assert_eq!(
        find(&b, &format!("{id}_stiffness")).rows.len(),
        report.n_seats
    );
    write_ok(&b, "static");
    insta::assert_snapshot!("static_loop_tables", tables_markdown(&b, &ids));
}

/// A wheel on a linearised Hertz spring over a one-mass track (z positive down), integrated
/// with RK4 at `substeps` per sample; the flat's dip lifts the contact.
struct LinearWheel {
    substeps: usize,
}

const WHEEL_MASS: f64 = 750.0; // kg
const STATIC_LOAD: f64 = 100e3; // N
const TRACK_MASS: f64 = 200.0; // kg
const TRACK_STIFFNESS: f64 = 80e6; // N/m
const TRACK_DAMPING: f64 = 250e3; // N·s/m (ζ ≈ 0.1 of the contact mode)
const CONTACT_STIFFNESS: f64 = 1.4e9; // N/m (linearised Hertz at 100 kN)

impl WheelLoadModel for LinearWheel {
    fn wheel_load(&self, x: &[f64], fs: f64) -> LoopResult<Vec<f64>> {
        let exc = |t: f64| {
            let s = t * fs;
            let i = (s.floor() as usize).min(x.len().saturating_sub(2));
            let f = (s - i as f64).clamp(0.0, 1.0);
            x[i] * (1.0 - f) + x.get(i + 1).copied().unwrap_or(x[i]) * f
        };
        let contact = |y: &[f64; 4], t: f64| {
            (STATIC_LOAD + CONTACT_STIFFNESS * (y[0] - y[2] - exc(t))).max(0.0)
        };
        let rhs = |t: f64, y: &[f64; 4]| -> [f64; 4] {
            let p = contact(y, t);
            [
                y[1],
                (STATIC_LOAD - p) / WHEEL_MASS,
                y[3],
                (p - TRACK_STIFFNESS * y[2] - TRACK_DAMPING * y[3]) / TRACK_MASS,
            ]
        };
        // Static equilibrium: track at W/k_t, contact compressed by the static load.
        let zt = STATIC_LOAD / TRACK_STIFFNESS;
        let mut y = [zt + exc(0.0), 0.0, zt, 0.0];
        let dt = 1.0 / (fs * self.substeps as f64);
        let mut t = 0.0;
        let mut out = Vec::with_capacity(x.len());
        let add = |y: &[f64; 4], k: &[f64; 4], h: f64| {
            [
                y[0] + h * k[0],
                y[1] + h * k[1],
                y[2] + h * k[2],
                y[3] + h * k[3],
            ]
        };
        for _ in 0..x.len() {
            out.push(contact(&y, t));
            for _ in 0..self.substeps {
                let a = rhs(t, &y);
                let b = rhs(t + 0.5 * dt, &add(&y, &a, 0.5 * dt));
                let c = rhs(t + 0.5 * dt, &add(&y, &b, 0.5 * dt));
                let d = rhs(t + dt, &add(&y, &c, dt));
                for i in 0..4 {
                    y[i] += dt / 6.0 * (a[i] + 2.0 * b[i] + 2.0 * c[i] + d[i]);
                }
                t += dt;
            }
        }
        Ok(out)
    }
}

const FS: f64 = 4000.0;
const NOISE: f64 = 1000.0; // N
const SPEED: f64 = 20.0; // m/s
const WHEEL_DIAMETER: f64 = 0.92; // m
const TRUE_DEPTH: f64 = 0.3e-3; // m

#[test]
fn dynamic_loop_report_with_a_wheel_flat() {
    let setup = DynamicSetup {
        speed: SPEED,
        wheel_diameter: WHEEL_DIAMETER,
        sleeper_spacing: 0.6,
        vehicle_modes_hz: vec![],
    };
    let n = (2.0 * FS) as usize;
    let truth_flat = WheelFlat {
        depth: TRUE_DEPTH,
        wheel_radius: 0.5 * WHEEL_DIAMETER,
        start: 0.7,
    };
    // Truth: 8 substeps; fitting model: 3 (same physics, different integration).
    let truth = LinearWheel { substeps: 8 }
        .wheel_load(&truth_flat.excitation(SPEED, FS, n), FS)
        .expect("truth");
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut uniform = || ((rng.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
    let measured: Vec<f64> = truth
        .iter()
        .map(|p| {
            let (u1, u2) = (uniform(), uniform());
            p + NOISE * (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
        })
        .collect();
    let series = WheelLoadSeries {
        sample_rate: FS,
        values: measured.clone(),
    };
    let model = LinearWheel { substeps: 3 };
    let candidates = dvti_loop::Candidate::dynamic_library();
    let (report, _) = run_dynamic_loop(
        &series,
        &model,
        &setup,
        &candidates,
        &DynamicParams::default(),
    )
    .expect("dynamic loop runs");
    let flat = report.flat.as_ref().expect("the flat is justified");
    let err = (flat.flat.depth - TRUE_DEPTH).abs() / TRUE_DEPTH;
    assert!(err < 0.10, "depth {} mm", flat.flat.depth * 1e3);
    assert!(
        report.rms_after < 1.5 * NOISE,
        "RMS after {}",
        report.rms_after
    );

    let none = WheelFlat {
        depth: 0.0,
        ..flat.flat
    };
    let base = model
        .wheel_load(&none.excitation(SPEED, FS, n), FS)
        .expect("base");
    let fitted = model
        .wheel_load(&flat.flat.excitation(SPEED, FS, n), FS)
        .expect("fitted");
    let ds = DynamicSeries {
        sample_rate: FS,
        measured,
        base,
        fitted,
    };
    let sections =
        dynamic_loop_sections("flat run", &report, &ds, Span::default()).expect("sections build");
    let b = bundle_of(sections);
    b.validate().expect("bundle validates");
    let id = "flat_run_dynloop";
    let ev = find(&b, &format!("{id}_evidence"));
    assert_eq!(ev.rows.len(), candidates.len());
    for (row, c) in ev.rows.iter().zip(&candidates) {
        assert_eq!(row[0].render(), c.name());
    }
    let figures: Vec<&str> = b
        .sections
        .iter()
        .flat_map(|s| &s.figures)
        .map(|f| f.id.as_str())
        .collect();
    assert!(figures.contains(&"flat_run_dynloop_periodogram"));
    write_ok(&b, "dynamic");
    let ids = [
        format!("{id}_summary"),
        format!("{id}_flat"),
        format!("{id}_evidence"),
    ];
    insta::assert_snapshot!("dynamic_loop_tables", tables_markdown(&b, &ids));

    // Bad input: series that do not match the report are an error, not a figure.
    let short = DynamicSeries {
        fitted: ds.fitted[..10].to_vec(),
        ..ds.clone()
    };
    assert!(dynamic_loop_sections("flat run", &report, &short, Span::default()).is_err());
}
