//! Built-in functions, prelude constants and the fixed names fields accept.

use crate::ir::Report;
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
}

/// One parameter.
pub(crate) struct Param {
    pub name: &'static str,
    pub required: bool,
    /// Shown in "missing argument" help.
    pub example: &'static str,
}

const fn req(name: &'static str, example: &'static str) -> Param {
    Param {
        name,
        required: true,
        example,
    }
}

const fn opt(name: &'static str, example: &'static str) -> Param {
    Param {
        name,
        required: false,
        example,
    }
}

/// A built-in function.
pub(crate) struct Builtin {
    pub name: &'static str,
    pub params: &'static [Param],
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
        params: &[
            req("file", "\"../data/section4_inside.csv\""),
            opt("wheel_load", "85 kN"),
        ],
        variadic: false,
        returns: Returns::Stiffness,
        summary: "measured Benkelman deflection lines (CSV)",
    },
    Builtin {
        name: "stand_in",
        params: &[
            req("sd", "0.20 mm"),
            req("mean", "1.0 mm"),
            req("seats", "75"),
            req("seed", "3"),
            opt("wheel_load", "105 kN"),
        ],
        variadic: false,
        returns: Returns::Stiffness,
        summary: "a declared statistical stand-in for per-seat stiffness",
    },
    Builtin {
        name: "dissertation",
        params: &[opt("tolerance", "0.01 mm"), opt("max_iterations", "30")],
        variadic: false,
        returns: Returns::Calibration,
        summary: "the dissertation's calibration procedure (§5.2.3)",
    },
    Builtin {
        name: "least_squares",
        params: &[
            opt("regularisation", "0.001 mm^2"),
            opt("max_iterations", "100"),
            opt("parameter", "ballast"),
        ],
        variadic: false,
        returns: Returns::Calibration,
        summary: "least-squares calibration of per-seat stiffness",
    },
    Builtin {
        name: "psd",
        params: &[
            req("spectrum", "erri_low_vertical"),
            req("length", "500 m"),
            opt("band", "0.5 m .. 50 m"),
            opt("step", "0.01 m"),
            req("seed", "2012"),
        ],
        variadic: false,
        returns: Returns::Geometry,
        summary: "a realisation of an irregularity spectrum",
    },
    Builtin {
        name: "wagon",
        params: &[
            req("file", "\"obb11lr.csv\""),
            opt("channel", "\"A1\""),
            req("chord", "chord(behind = 2 m, ahead = 4 m)"),
            opt("band", "0.5 m .. 50 m"),
        ],
        variadic: false,
        returns: Returns::Geometry,
        summary: "a track-recording-wagon export, inverted from chord to absolute geometry",
    },
    Builtin {
        name: "excitation",
        params: &[req("file", "\"irregularity.txt\"")],
        variadic: false,
        returns: Returns::Geometry,
        summary: "an MBS excitation table",
    },
    Builtin {
        name: "chord",
        params: &[req("behind", "2 m"), req("ahead", "4 m")],
        variadic: false,
        returns: Returns::Chord,
        summary: "a chord measuring base",
    },
    Builtin {
        name: "scale_sd",
        params: &[req("source", "g2012"), req("sd", "0.74 mm")],
        variadic: false,
        returns: Returns::Geometry,
        summary: "a geometry scaled to a standard deviation",
    },
    Builtin {
        name: "sum",
        params: &[req("sources", "a, b")],
        variadic: true,
        returns: Returns::Geometry,
        summary: "geometry sources added together",
    },
    Builtin {
        name: "cut",
        params: &[
            req("source", "g2012"),
            req("from", "100 m"),
            req("to", "600 m"),
        ],
        variadic: false,
        returns: Returns::Geometry,
        summary: "a section of a geometry",
    },
    Builtin {
        name: "ramp",
        params: &[req("source", "g2012"), req("length", "20 m")],
        variadic: false,
        returns: Returns::Geometry,
        summary: "a geometry faded in with a cosine ramp",
    },
    Builtin {
        name: "hertz",
        params: &[
            opt("coefficient", "3.86e-8"),
            opt("radius_exponent", "-0.115"),
        ],
        variadic: false,
        returns: Returns::Contact,
        summary: "Hertz wheel-rail contact",
    },
    Builtin {
        name: "linear_contact",
        params: &[req("stiffness", "1.4 GN/m")],
        variadic: false,
        returns: Returns::Contact,
        summary: "a linear contact spring",
    },
    Builtin {
        name: "curve",
        params: &[
            req("velocity", "[0 m/s, 0.1 m/s]"),
            req("force", "[0 kN, 2 kN]"),
        ],
        variadic: false,
        returns: Returns::Curve,
        summary: "a force-velocity table for a nonlinear damper",
    },
    Builtin {
        name: "flat",
        params: &[
            req("wheel", "\"ws1.right\""),
            req("depth", "0.6 mm"),
            opt("start", "0.4 m"),
        ],
        variadic: false,
        returns: Returns::WheelDefect,
        summary: "a wheel flat of a given depth on one wheel (length √(8·R·d))",
    },
    Builtin {
        name: "wheel_load_series",
        params: &[
            req("file", "\"wheel_load.csv\""),
            req("wheel", "\"ws1.right\""),
            opt("filtered", "true"),
        ],
        variadic: false,
        returns: Returns::Measurement,
        summary: "a measured wheel-load time series (CSV: t_s and one column per wheel in kN)",
    },
    Builtin {
        name: "grid",
        params: &[req("x", "1 .. 7"), req("y", "0 .. 6"), req("z", "0")],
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

/// Models.
pub(crate) const MODELS: &[&str] = &["static", "rigid", "quasi_static", "flexible", "closed_form"];
/// Beam theories.
pub(crate) const THEORIES: &[&str] = &["euler_bernoulli", "timoshenko"];
/// Calibrated parameters.
pub(crate) const PARAMETERS: &[&str] = &["ballast", "support"];
/// Train kinds (DB 1993).
pub(crate) const TRAINS: &[&str] = &["passenger", "freight"];
/// Track quality classes (DB 1993).
pub(crate) const QUALITIES: &[&str] = &["very_good", "good", "bad", "very_bad"];

/// Every fixed name some field accepts.
pub(crate) fn enumerants() -> Vec<&'static str> {
    let mut v: Vec<&'static str> = Vec::new();
    v.extend_from_slice(MODELS);
    v.extend_from_slice(THEORIES);
    v.extend_from_slice(PARAMETERS);
    v.extend_from_slice(TRAINS);
    v.extend_from_slice(QUALITIES);
    // Physics of `effect` blocks: dvti-loop's registry.
    v.extend(dvti_loop::effects::registry::physics_names());
    v.extend(Report::ALL.iter().map(|(n, _)| *n));
    v
}

/// True if `name` is a fixed name some field accepts.
pub(crate) fn is_enumerant(name: &str) -> bool {
    enumerants().contains(&name)
}
