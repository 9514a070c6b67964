//! The block schema: every field of every block kind and built-in call, declared once.
//!
//! Each block kind declares its fields in a [`BlockSpec`] next to its IR struct (with the
//! [`schema!`](crate::schema) macro): name, what the field holds ([`Kind`]), whether it is
//! required or what its default is ([`Need`]), its plausible range ([`Range`], [`CountRange`]),
//! an example and a one-line doc. From that one declaration come the typing (the generic
//! readers of `resolve::typing` take a [`FieldSpec`]), the did-you-mean pools and "X takes a,
//! b, c" help, the parameters of the built-in calls, and the field tables of docs/LANGUAGE.md
//! ([`docs`]). Fixed names are enums that list their names once ([`Symbolic`]).
//!
//! A [`FieldSpec`] is plain `'static` data built by `const fn`s, so tables elsewhere (an
//! effect's settings declared in a solver crate) can be turned into specs too:
//! `FieldSpec::quantity(name, dim, limit).default_num(x, shown).range(r).doc(d)`.

pub mod docs;
pub mod ranges;

pub use ranges::{by_dim, CountRange, Range};

use crate::units::Dim;

/// Physical limits a number must respect: whether a value can mean anything at all (its
/// plausible [`Range`] says whether it can describe a railway).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Limit {
    /// Any finite value.
    Any,
    /// > 0
    Positive,
    /// ≥ 0
    NonNegative,
    /// 0 ≤ x < 1 (damping ratios)
    Fraction,
}

/// What a field holds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    /// A quantity of this dimension within the sign limit.
    Quantity {
        /// Its dimension.
        dim: Dim,
        /// Its sign limit.
        limit: Limit,
    },
    /// A whole number (no unit) of at least `min`.
    Count {
        /// The smallest allowed value.
        min: u64,
    },
    /// One of a fixed set of names (an enum's [`Symbolic::NAMES`]).
    Symbol(&'static [&'static str]),
    /// A string.
    Text,
    /// A nested block of this kind, or a reference to one.
    Block(&'static str),
    /// Anything else (a call, a list of calls, a range): what it is, for the docs.
    Other(&'static str),
}

/// A default value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fallback {
    /// A quantity, SI.
    Number(f64),
    /// A whole number.
    Count(u64),
    /// A fixed name.
    Symbol(&'static str),
}

/// Whether a field must be written, and what its absence means.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Need {
    /// The block is incomplete without it.
    Required,
    /// It may be left out; `absent` says what that means (shown in the docs).
    Optional {
        /// What leaving it out means ("none", "solver chooses").
        absent: &'static str,
    },
    /// Left out, it takes `value`, shown in the docs as `shown`.
    Default {
        /// The default.
        value: Fallback,
        /// How the docs write it (`20 Hz`).
        shown: &'static str,
    },
}

/// One field of a block or argument of a call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldSpec {
    /// The field's name in the language.
    pub name: &'static str,
    /// What it holds.
    pub kind: Kind,
    /// Whether it may be a list (a range of numbers expands; a single value is a list of one).
    pub list: bool,
    /// Required, optional or defaulted.
    pub need: Need,
    /// Plausible range of a quantity (`None`: the bound of its dimension, [`by_dim`]).
    pub range: Option<Range>,
    /// Plausible range of a whole number.
    pub counts: Option<CountRange>,
    /// How to write it (`210000 N/mm^2`), quoted in help lines.
    pub example: &'static str,
    /// How to write one item of a list field (`160 km/h`); the example otherwise.
    pub item_example: &'static str,
    /// One line for the docs.
    pub doc: &'static str,
}

impl FieldSpec {
    const fn new(name: &'static str, kind: Kind) -> FieldSpec {
        FieldSpec {
            name,
            kind,
            list: false,
            need: Need::Required,
            range: None,
            counts: None,
            example: "",
            item_example: "",
            doc: "",
        }
    }

    /// A required quantity of dimension `dim` within `limit`.
    pub const fn quantity(name: &'static str, dim: Dim, limit: Limit) -> FieldSpec {
        FieldSpec::new(name, Kind::Quantity { dim, limit })
    }

    /// A required whole number of at least `min`.
    pub const fn count(name: &'static str, min: u64) -> FieldSpec {
        FieldSpec::new(name, Kind::Count { min })
    }

    /// A required fixed name out of `choices`.
    pub const fn symbol(name: &'static str, choices: &'static [&'static str]) -> FieldSpec {
        FieldSpec::new(name, Kind::Symbol(choices))
    }

    /// A required string.
    pub const fn text(name: &'static str) -> FieldSpec {
        FieldSpec::new(name, Kind::Text)
    }

    /// A required nested block (or reference to one) of kind `kind`.
    pub const fn block(name: &'static str, kind: &'static str) -> FieldSpec {
        FieldSpec::new(name, Kind::Block(kind))
    }

    /// A required value of another form, described as `what`.
    pub const fn other(name: &'static str, what: &'static str) -> FieldSpec {
        FieldSpec::new(name, Kind::Other(what))
    }

    /// With this example.
    pub const fn example(self, example: &'static str) -> FieldSpec {
        FieldSpec { example, ..self }
    }

    /// With this doc line.
    pub const fn doc(self, doc: &'static str) -> FieldSpec {
        FieldSpec { doc, ..self }
    }

    /// With this plausible range.
    pub const fn range(self, range: Range) -> FieldSpec {
        FieldSpec {
            range: Some(range),
            ..self
        }
    }

    /// With this plausible range of whole numbers, and where it comes from.
    pub const fn counts(self, lo: u64, hi: u64, why: &'static str) -> FieldSpec {
        FieldSpec {
            counts: Some(CountRange { lo, hi, why }),
            ..self
        }
    }

    /// Optional; leaving it out means `absent`.
    pub const fn optional(self, absent: &'static str) -> FieldSpec {
        FieldSpec {
            need: Need::Optional { absent },
            ..self
        }
    }

    /// A quantity defaulting to `value` (SI), written `shown`.
    pub const fn default_num(self, value: f64, shown: &'static str) -> FieldSpec {
        FieldSpec {
            need: Need::Default {
                value: Fallback::Number(value),
                shown,
            },
            ..self
        }
    }

    /// A whole number defaulting to `value` (written as the number).
    pub const fn default_count(self, value: u64, shown: &'static str) -> FieldSpec {
        FieldSpec {
            need: Need::Default {
                value: Fallback::Count(value),
                shown,
            },
            ..self
        }
    }

    /// A fixed name defaulting to `value`.
    pub const fn default_symbol(self, value: &'static str) -> FieldSpec {
        FieldSpec {
            need: Need::Default {
                value: Fallback::Symbol(value),
                shown: value,
            },
            ..self
        }
    }

    /// A list, one item written like `item_example`.
    pub const fn list(self, item_example: &'static str) -> FieldSpec {
        FieldSpec {
            list: true,
            item_example,
            ..self
        }
    }

    /// The default of a quantity field, SI.
    pub const fn number_default(&self) -> Option<f64> {
        match self.need {
            Need::Default {
                value: Fallback::Number(x),
                ..
            } => Some(x),
            _ => None,
        }
    }

    /// The default of a whole-number field.
    pub const fn count_default(&self) -> Option<u64> {
        match self.need {
            Need::Default {
                value: Fallback::Count(n),
                ..
            } => Some(n),
            _ => None,
        }
    }

    /// True when the block is incomplete without this field.
    pub fn required(&self) -> bool {
        self.need == Need::Required
    }

    /// The dimension of a quantity field (plain number for any other kind).
    pub fn dim(&self) -> Dim {
        match self.kind {
            Kind::Quantity { dim, .. } => dim,
            _ => Dim::NONE,
        }
    }

    /// The sign limit of a quantity field ([`Limit::Any`] for any other kind).
    pub fn limit(&self) -> Limit {
        match self.kind {
            Kind::Quantity { limit, .. } => limit,
            _ => Limit::Any,
        }
    }

    /// The plausible range of a quantity field: its own, else the bound of its dimension.
    pub fn plausible(&self) -> Range {
        self.range.unwrap_or_else(|| by_dim(self.dim()))
    }

    /// The example of one item (of a list field; the example otherwise).
    pub fn one_example(&self) -> &'static str {
        if self.item_example.is_empty() {
            self.example
        } else {
            self.item_example
        }
    }
}

/// The fields of one block kind or built-in call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockSpec {
    /// The module that declares it (`rail_schema`).
    pub module: &'static str,
    /// The block kinds (or the call) it describes: `pad` also describes `under_sleeper_pad`, ….
    pub kinds: &'static [&'static str],
    /// One line for the docs.
    pub doc: &'static str,
    /// The fields, in the order they are read (and documented).
    pub fields: &'static [FieldSpec],
}

impl BlockSpec {
    /// Its name in the docs' markers: the module's name without `_schema` (`zimmermann_case`).
    pub fn id(&self) -> &'static str {
        self.module.trim_end_matches("_schema")
    }

    /// The field called `name`.
    pub fn field(&self, name: &str) -> Option<&'static FieldSpec> {
        self.fields.iter().find(|f| f.name == name)
    }

    /// Every field name.
    pub fn names(&self) -> impl Iterator<Item = &'static str> {
        self.fields.iter().map(|f| f.name)
    }
}

/// An enum of fixed names: each variant's name in the language, listed once.
pub trait Symbolic: Copy + PartialEq + 'static {
    /// Every variant with its name, in the order help lines list them.
    const ALL: &'static [(&'static str, Self)];
    /// Every name, in the same order.
    const NAMES: &'static [&'static str];

    /// The variant called `name`.
    fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().find(|(n, _)| *n == name).map(|(_, v)| *v)
    }

    /// The variant's name in the language.
    fn symbol(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(_, v)| *v == self)
            .map_or("?", |(n, _)| n)
    }
}

/// Declares the names of an enum's variants in the language ([`Symbolic`]):
/// `symbols!(BeamTheory { "euler_bernoulli" => EulerBernoulli, "timoshenko" => Timoshenko });`
#[macro_export]
macro_rules! symbols {
    ($ty:ident { $($name:literal => $variant:ident),* $(,)? }) => {
        impl $crate::ir::schema::Symbolic for $ty {
            const ALL: &'static [(&'static str, $ty)] = &[$(($name, $ty::$variant)),*];
            const NAMES: &'static [&'static str] = &[$($name),*];
        }
    };
}

/// Declares the schema of a block kind or call: a module `$m` holding one `FieldSpec` const
/// per field and `BLOCK`, the [`BlockSpec`] listing them in order.
///
/// ```ignore
/// schema! {
///     /// Fields of `rail` blocks.
///     pub mod rail_schema ["rail"] "A rail profile (values per rail)." {
///         YOUNGS_MODULUS = FieldSpec::quantity("youngs_modulus", Dim::PRESSURE, Limit::Positive)
///             .example("210000 N/mm^2").doc("E");
///     }
/// }
/// ```
#[macro_export]
macro_rules! schema {
    (
        $(#[$meta:meta])*
        pub mod $m:ident [$($kind:literal),+] $doc:literal {
            $($c:ident = $spec:expr;)*
        }
    ) => {
        $(#[$meta])*
        pub mod $m {
            #[allow(unused_imports)]
            use super::*;
            $(
                #[doc = concat!("The field `", stringify!($c), "`.")]
                pub const $c: $crate::ir::schema::FieldSpec = $spec;
            )*
            /// Every field, in reading order.
            pub const BLOCK: $crate::ir::schema::BlockSpec = $crate::ir::schema::BlockSpec {
                module: stringify!($m),
                kinds: &[$($kind),+],
                doc: $doc,
                fields: &[$($c),*],
            };
        }
    };
}

/// Every block and call schema, in the order of docs/LANGUAGE.md.
pub fn all() -> Vec<&'static BlockSpec> {
    use super::*;
    vec![
        &rail_schema::BLOCK,
        &layer_schema::BLOCK,
        &sleeper_schema::BLOCK,
        &ballast_schema::BLOCK,
        &mesh_schema::BLOCK,
        &track_schema::BLOCK,
        &benkelman_schema::BLOCK,
        &printed_schema::BLOCK,
        &stand_in_schema::BLOCK,
        &dissertation_schema::BLOCK,
        &least_squares_schema::BLOCK,
        &spectrum_schema::BLOCK,
        &psd_schema::BLOCK,
        &wagon_schema::BLOCK,
        &chord_schema::BLOCK,
        &excitation_schema::BLOCK,
        &scale_sd_schema::BLOCK,
        &sum_schema::BLOCK,
        &cut_schema::BLOCK,
        &ramp_schema::BLOCK,
        &body_schema::BLOCK,
        &wheelset_schema::BLOCK,
        &suspension_schema::BLOCK,
        &curve_schema::BLOCK,
        &hertz_schema::BLOCK,
        &linear_contact_schema::BLOCK,
        &scenario_schema::BLOCK,
        &flat_schema::BLOCK,
        &zimmermann_schema::BLOCK,
        &zimmermann_case_schema::BLOCK,
        &db1993_schema::BLOCK,
        &db1993_case_schema::BLOCK,
        &limit_curve_schema::BLOCK,
        &min_length_schema::BLOCK,
        &wavelength_schema::BLOCK,
        &study_schema::BLOCK,
        &study_x_schema::BLOCK,
        &study_y_schema::BLOCK,
        &study_z_schema::BLOCK,
        &grid_schema::BLOCK,
        &trackside_schema::BLOCK,
        &strain_record_schema::BLOCK,
        &vibration_record_schema::BLOCK,
    ]
}

/// The schema of block kind or call `kind`.
pub fn of(kind: &str) -> Option<&'static BlockSpec> {
    all().into_iter().find(|b| b.kinds.contains(&kind))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_schema_is_well_formed() {
        let mut ids = Vec::new();
        for b in all() {
            assert!(!b.doc.is_empty(), "{} has no doc", b.id());
            assert!(!ids.contains(&b.id()), "{} twice", b.id());
            ids.push(b.id());
            let mut names = Vec::new();
            for f in b.fields {
                assert!(!names.contains(&f.name), "{}.{} twice", b.id(), f.name);
                names.push(f.name);
                assert!(!f.doc.is_empty(), "{}.{} has no doc", b.id(), f.name);
                let needs_example =
                    !matches!(f.kind, Kind::Symbol(_) | Kind::Count { .. }) || f.required();
                assert!(
                    !needs_example || !f.example.is_empty(),
                    "{}.{} has no example",
                    b.id(),
                    f.name
                );
                if let (Kind::Symbol(choices), Need::Default { value, .. }) = (f.kind, f.need) {
                    assert!(
                        matches!(value, Fallback::Symbol(d) if choices.contains(&d)),
                        "{}.{}: the default is not a choice",
                        b.id(),
                        f.name
                    );
                }
                if let Need::Default { value, .. } = f.need {
                    let fits = match (f.kind, value) {
                        (Kind::Quantity { .. }, Fallback::Number(x)) => {
                            f.plausible().contains(x) || x == 0.0
                        }
                        (Kind::Count { min }, Fallback::Count(n)) => {
                            n >= min && f.counts.is_none_or(|c| c.lo <= n && n <= c.hi)
                        }
                        (Kind::Symbol(_), Fallback::Symbol(_)) => true,
                        _ => false,
                    };
                    assert!(
                        fits,
                        "{}.{}: the default does not fit the field",
                        b.id(),
                        f.name
                    );
                }
            }
        }
    }

    #[test]
    fn symbols_round_trip() {
        use crate::ir::{BeamTheory, Model, Report};
        for (n, m) in Model::ALL {
            assert_eq!(Model::from_name(n), Some(*m));
            assert_eq!(m.symbol(), *n);
        }
        assert_eq!(BeamTheory::NAMES, &["euler_bernoulli", "timoshenko"]);
        assert_eq!(Report::WheelLoadExport.name(), "wheel_load_export");
        assert_eq!(Model::from_name("dynamic"), None);
    }
}
