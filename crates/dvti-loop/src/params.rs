//! Fitted parameters: a parameter of dvti-fem's static seat model ([`FemParam`], in its
//! internal coordinates) with its box bounds, an optional ridge toward 0, and how the report
//! names it.

pub use dvti_fem::seat_fem::FemParam;
use serde::Serialize;

/// How an internal value is shown in the report.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Display {
    /// As is.
    Identity,
    /// e^x (a factor fitted in logarithms).
    Exp,
    /// e^x · scale (a stiffness fitted in logarithms, shown in other units).
    ExpScaled(f64),
}

impl Display {
    /// The shown value of internal value x.
    pub fn show(&self, x: f64) -> f64 {
        match *self {
            Display::Identity => x,
            Display::Exp => x.exp(),
            Display::ExpScaled(s) => x.exp() * s,
        }
    }
}

/// A parameter with its box bounds (internal coordinates).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParamSpec {
    /// What it is.
    pub kind: FemParam,
    /// Lower bound.
    pub lower: f64,
    /// Upper bound.
    pub upper: f64,
    /// Ridge weight toward 0 (cost + ½·ridge·p², internal units; 0 = none): regularises
    /// many small parameters (one per station or line) that the data see only together.
    pub ridge: f64,
    /// Name in the report.
    pub name: &'static str,
    /// Unit in the report (after [`Display`]).
    pub unit: &'static str,
    /// How the value is shown.
    pub display: Display,
    /// Model seat the parameter belongs to (shown as its seat number).
    pub seat: Option<usize>,
    /// Declared name of the effect the parameter belongs to (empty: the base model).
    pub owner: String,
}

impl ParamSpec {
    /// A ln-stiffness of the base model's chain.
    pub fn stiffness(kind: FemParam, (lower, upper): (f64, f64)) -> ParamSpec {
        ParamSpec {
            kind,
            lower,
            upper,
            ridge: 0.0,
            name: "ln_stiffness",
            unit: "1",
            display: Display::Identity,
            seat: None,
            owner: String::new(),
        }
    }

    /// A parameter of the effect `owner`, shown as `name` in `unit`.
    pub fn effect(
        owner: &str,
        kind: FemParam,
        (lower, upper): (f64, f64),
        (name, unit): (&'static str, &'static str),
    ) -> ParamSpec {
        ParamSpec {
            kind,
            lower,
            upper,
            ridge: 0.0,
            name,
            unit,
            display: Display::Identity,
            seat: None,
            owner: owner.to_string(),
        }
    }

    /// With a display transform.
    pub fn shown(mut self, display: Display) -> ParamSpec {
        self.display = display;
        self
    }

    /// Belonging to a model seat.
    pub fn at_seat(mut self, seat: usize) -> ParamSpec {
        self.seat = Some(seat);
        self
    }

    /// With a ridge toward 0.
    pub fn with_ridge(mut self, ridge: f64) -> ParamSpec {
        self.ridge = ridge;
        self
    }
}
