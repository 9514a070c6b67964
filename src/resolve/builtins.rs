//! Built-in functions, prelude constants and the fixed names fields accept.

use crate::ir::schema::{FieldSpec, Symbolic};
use crate::ir::{
    self, BeamTheory, CalibratedParameter, DlfDefinition, Model, Report, TrackQuality, TrainKind,
};
use crate::units::{Dim, Quantity};

/// What a built-in call produces (decides how an unused `let` is checked).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Returns {
    Geometry,
    Stiffness,
    Calibration,
    Chord,
    Contact,
    Curve,
    Runs,
    WheelDefect,
    Measurement,
    Printed,
}

/// A built-in function.
pub(crate) struct Builtin {
    pub name: &'static str,
    /// Its parameters, in positional order (the call's schema).
    pub params: &'static [FieldSpec],
    /// All positional arguments go to the first parameter as a list (`sum(a, b, c)`).
    pub variadic: bool,
    pub returns: Returns,
    /// One line for the help of "unknown function".
    pub summary: &'static str,
}

/// Every built-in function.
pub(crate) const BUILTINS: &[Builtin] = &[
    Builtin {
        name: "benkelman",
        params: ir::benkelman_schema::BLOCK.fields,
        variadic: false,
        returns: Returns::Stiffness,
        summary: "measured Benkelman deflection lines (CSV)",
    },
    Builtin {
        name: "printed",
        params: ir::printed_schema::BLOCK.fields,
        variadic: false,
        returns: Returns::Printed,
        summary: "the dissertation's printed values of a data set, to compare with",
    },
    Builtin {
        name: "stand_in",
        params: ir::stand_in_schema::BLOCK.fields,
        variadic: false,
        returns: Returns::Stiffness,
        summary: "a declared statistical stand-in for per-seat stiffness",
    },
    Builtin {
        name: "dissertation",
        params: ir::dissertation_schema::BLOCK.fields,
        variadic: false,
        returns: Returns::Calibration,
        summary: "the dissertation's calibration procedure (§5.2.3)",
    },
    Builtin {
        name: "least_squares",
        params: ir::least_squares_schema::BLOCK.fields,
        variadic: false,
        returns: Returns::Calibration,
        summary: "least-squares calibration of per-seat stiffness",
    },
    Builtin {
        name: "psd",
        params: ir::psd_schema::BLOCK.fields,
        variadic: false,
        returns: Returns::Geometry,
        summary: "a realisation of an irregularity spectrum",
    },
    Builtin {
        name: "wagon",
        params: ir::wagon_schema::BLOCK.fields,
        variadic: false,
        returns: Returns::Geometry,
        summary: "a track-recording-wagon export, inverted from chord to absolute geometry",
    },
    Builtin {
        name: "excitation",
        params: ir::excitation_schema::BLOCK.fields,
        variadic: false,
        returns: Returns::Geometry,
        summary: "an MBS excitation table",
    },
    Builtin {
        name: "chord",
        params: ir::chord_schema::BLOCK.fields,
        variadic: false,
        returns: Returns::Chord,
        summary: "a chord measuring base",
    },
    Builtin {
        name: "scale_sd",
        params: ir::scale_sd_schema::BLOCK.fields,
        variadic: false,
        returns: Returns::Geometry,
        summary: "a geometry scaled to a standard deviation",
    },
    Builtin {
        name: "sum",
        params: ir::sum_schema::BLOCK.fields,
        variadic: true,
        returns: Returns::Geometry,
        summary: "geometry sources added together",
    },
    Builtin {
        name: "cut",
        params: ir::cut_schema::BLOCK.fields,
        variadic: false,
        returns: Returns::Geometry,
        summary: "a section of a geometry",
    },
    Builtin {
        name: "ramp",
        params: ir::ramp_schema::BLOCK.fields,
        variadic: false,
        returns: Returns::Geometry,
        summary: "a geometry faded in with a cosine ramp",
    },
    Builtin {
        name: "hertz",
        params: ir::hertz_schema::BLOCK.fields,
        variadic: false,
        returns: Returns::Contact,
        summary: "Hertz wheel-rail contact",
    },
    Builtin {
        name: "linear_contact",
        params: ir::linear_contact_schema::BLOCK.fields,
        variadic: false,
        returns: Returns::Contact,
        summary: "a linear contact spring",
    },
    Builtin {
        name: "curve",
        params: ir::curve_schema::BLOCK.fields,
        variadic: false,
        returns: Returns::Curve,
        summary: "a force-velocity table for a nonlinear damper",
    },
    Builtin {
        name: "flat",
        params: ir::flat_schema::BLOCK.fields,
        variadic: false,
        returns: Returns::WheelDefect,
        summary: "a wheel flat of a given depth on one wheel (length √(8·R·d))",
    },
    Builtin {
        name: "wheel_load_series",
        params: &[
            FieldSpec::text("file").example("\"wheel_load.csv\""),
            FieldSpec::text("wheel").example("\"ws1.right\""),
            FieldSpec::other("filtered", "true or false")
                .example("true")
                .optional("true"),
        ],
        variadic: false,
        returns: Returns::Measurement,
        summary: "a measured wheel-load time series (CSV: t_s and one column per wheel in kN)",
    },
    Builtin {
        name: "strain_record",
        params: ir::strain_record_schema::BLOCK.fields,
        variadic: false,
        returns: Returns::Measurement,
        summary: "a rail-foot strain record of one train passage and its channel allocation (CSV)",
    },
    Builtin {
        name: "vibration_record",
        params: ir::vibration_record_schema::BLOCK.fields,
        variadic: false,
        returns: Returns::Measurement,
        summary: "an accelerometer record of a train passage or a hammer test (CSV)",
    },
    Builtin {
        name: "grid",
        params: ir::grid_schema::BLOCK.fields,
        variadic: false,
        returns: Returns::Runs,
        summary: "every combination of X, Y and Z indices",
    },
];

/// The built-in with this name.
pub(crate) fn builtin(name: &str) -> Option<&'static Builtin> {
    BUILTINS.iter().find(|b| b.name == name)
}

/// Standard gravity, m/s² (CGPM 1901), so loads can be written `21.5 t * g / 2`.
pub(crate) const G: f64 = 9.80665;

/// Constants every file can use.
pub(crate) fn prelude(name: &str) -> Option<Quantity> {
    match name {
        "g" => Some(Quantity::new(G, Dim::ACCELERATION)),
        "pi" => Some(Quantity::new(std::f64::consts::PI, Dim::NONE)),
        _ => None,
    }
}

/// Names of the prelude constants.
pub(crate) const PRELUDE: &[&str] = &["g", "pi"];

/// Every fixed name some field accepts: the choices of every symbol field of the schema, and
/// the names taken by fields the schema describes otherwise.
pub(crate) fn enumerants() -> Vec<&'static str> {
    use crate::ir::schema::{self, Kind};
    let mut v: Vec<&'static str> = Vec::new();
    for b in schema::all() {
        for f in b.fields {
            if let Kind::Symbol(choices) = f.kind {
                v.extend(
                    choices
                        .iter()
                        .filter(|c| !v.contains(c))
                        .collect::<Vec<_>>(),
                );
            }
        }
    }
    v.extend_from_slice(Model::NAMES);
    v.extend_from_slice(BeamTheory::NAMES);
    v.extend_from_slice(CalibratedParameter::NAMES);
    v.extend_from_slice(TrainKind::NAMES);
    v.extend_from_slice(TrackQuality::NAMES);
    v.extend_from_slice(DlfDefinition::NAMES);
    // Physics of `effect` blocks: dvti-loop's registry.
    v.extend(dvti_loop::effects::registry::physics_names());
    v.extend_from_slice(Report::NAMES);
    v
}

/// True if `name` is a fixed name some field accepts.
pub(crate) fn is_enumerant(name: &str) -> bool {
    enumerants().contains(&name)
}
