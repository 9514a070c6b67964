//! IR values built directly for the exec_static tests (the resolver is tested elsewhere):
//! the dissertation's ballasted track of sections 3/4 and helpers.
#![allow(dead_code)]

use dvti::exec::ExecError;
use dvti::ir::{
    Ballast, BeamTheory, Calibration, DataFile, Mesh, Rail, Sleeper, Spacing, SpringLayer,
    StiffnessKind, StiffnessSource, Track,
};
use dvti::syntax::Span;
use std::path::PathBuf;

/// The real Benkelman files.
pub const DATA_DIR: &str = "/work/shared/data";

/// 60E2 as in stdlib/rails.dvti (E = 210 000 N/mm², I = 3038 cm⁴).
pub fn r60e2() -> Rail {
    Rail {
        name: "r60e2".into(),
        youngs_modulus: 210.0e9,
        second_moment: 3038.0e-8,
        mass_per_length: 60.03,
        area: 60.03 / 7850.0,
        shear_modulus: 210.0e9 / 2.6,
        shear_coefficient: 0.4,
        span: Span::default(),
        field_spans: Default::default(),
    }
}

/// A spring layer.
pub fn layer(name: &str, stiffness: f64, damping: f64) -> SpringLayer {
    SpringLayer {
        name: Some(name.into()),
        stiffness,
        damping,
        span: Span::default(),
        field_spans: Default::default(),
    }
}

/// `track ballasted` of scenarios/sections.dvti: 60E2 at 600 mm, 10 boundary seats, Zw700
/// pad 500 kN/mm, B70 half sleeper, ballast 50 N/mm² × 0.273 m² / 0.30 m, 4 elements per bay.
pub fn ballasted() -> Track {
    Track {
        name: "ballasted".into(),
        rail: r60e2(),
        spacing: Spacing::Uniform(0.6),
        seats: None,
        boundary_seats: 10,
        pad: layer("zw700", 500e6, 50e3),
        sleeper: Sleeper {
            name: Some("b70".into()),
            mass: 150.0,
            area: Some(0.273),
            span: Span::default(),
            field_spans: Default::default(),
        },
        under_sleeper_pad: None,
        ballast: Ballast {
            stiffness: 50e6 * 0.273 / 0.30,
            damping: 0.0,
            mass: 0.0,
            modulus: Some(50e6),
            thickness: Some(0.30),
            area: Some(0.273),
            span: Span::default(),
            field_spans: Default::default(),
        },
        sub_ballast_mat: None,
        subgrade: None,
        stiffness: None,
        calibration: None,
        mesh: Mesh {
            elements_per_bay: 4,
            theory: BeamTheory::EulerBernoulli,
        },
        overhang: None,
        span: Span::default(),
        field_spans: Default::default(),
    }
}

/// The printed values scenarios/sections.dvti declares for the dissertation's data files
/// (`reference = thesis.<file stem>`); none for any other file.
fn declared_reference(path: &str) -> Option<dvti::ir::printed::PrintedReference> {
    let stem = std::path::Path::new(path).file_stem()?.to_str()?;
    dvti::ir::printed::set(stem).map(|set| dvti::ir::printed::PrintedReference {
        set,
        span: Span::default(),
    })
}

/// A Benkelman source for a file path, compared with the printed values a scenario declares
/// for it.
pub fn benkelman(path: &str, wheel_load: Option<f64>) -> StiffnessSource {
    StiffnessSource {
        reference: declared_reference(path),
        kind: StiffnessKind::Benkelman {
            file: DataFile {
                written: path.into(),
                path: PathBuf::from(path),
                from_root: path.into(),
                span: Span::default(),
            },
            wheel_load,
        },
        span: Span::default(),
        field_spans: Default::default(),
    }
}

/// `ballasted` calibrated against a real file at a wheel load (N) with a method.
pub fn calibrated(file: &str, wheel_load: f64, calibration: Calibration) -> Track {
    Track {
        name: file.trim_end_matches(".csv").into(),
        stiffness: Some(benkelman(&format!("{DATA_DIR}/{file}"), Some(wheel_load))),
        calibration: Some(calibration),
        ..ballasted()
    }
}

/// The dissertation's procedure with its stop rule (0.01 mm, 30 iterations).
pub fn dissertation() -> Calibration {
    Calibration::Dissertation {
        tolerance: 0.01e-3,
        max_iterations: 30,
    }
}

/// Least squares as in scenarios/sections.dvti (α = 0.001 mm² = 1e-9 m²).
pub fn least_squares() -> Calibration {
    Calibration::LeastSquares {
        regularisation: 1e-9,
        max_iterations: 100,
        parameter: dvti::ir::CalibratedParameter::Ballast,
    }
}

/// The data error inside an exec error (panics otherwise: a test helper).
pub fn data_error(e: ExecError) -> dvti::data::DataError {
    match e {
        ExecError::Data(d) => *d,
        other => panic!("expected a data error, got: {other}"),
    }
}

/// Renders a table as CSV (the bundle's own renderer: rounded cells, never raw floats).
pub fn csv(t: &dvti::report::Table) -> String {
    dvti::report::render::table_csv(t).expect("table renders")
}

/// A track's stages run directly, with their report: the stage outputs (the track, its
/// calibration or stand-in) and the sections and data sets the report makes of them.
pub struct Ran {
    /// The track with per-seat stiffness.
    pub track: dvti_fem::Track,
    /// The calibration, for a Benkelman source.
    pub calibration: Option<dvti_fem::Calibration>,
    /// The drawn stand-in, for a `stand_in` source.
    pub stand_in: Option<dvti::exec::stiffness::StandIn>,
    /// Report sections in order.
    pub sections: Vec<dvti::report::Section>,
    /// JSON data sets.
    pub data: Vec<(String, serde_json::Value)>,
}

/// Runs a track's stages ([`dvti::exec::stiffness::run`]) and makes its report
/// ([`dvti::report::sections::stiffness::of_run`]) for `reports`.
pub fn run(
    track: &Track,
    wheel_load: Option<f64>,
    reports: &[dvti::ir::Report],
    ctx: &mut dvti::exec::StageCtx,
) -> Result<Ran, ExecError> {
    let r = dvti::exec::stiffness::run(track, wheel_load, ctx)?;
    let part = dvti::report::sections::stiffness::of_run(track, &r, reports)?;
    Ok(Ran {
        calibration: r.output.calibration().cloned(),
        stand_in: r.output.stand_in().cloned(),
        track: r.output.track,
        sections: part.sections,
        data: part.data,
    })
}
