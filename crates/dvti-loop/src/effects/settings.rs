//! Settings of an effect, declared by the effect as a table ([`SettingSpec`]: name, kind,
//! dimension, range, default, example, doc), so that the language types every effect's
//! block generically and the documentation lists them from the same table. The values the
//! language read come back as [`Settings`] (SI units).

use crate::error::{param, LoopResult};
use serde::{Serialize, Serializer};
use std::collections::BTreeMap;

/// Physical dimension of a setting (the language checks the unit).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Dimension {
    /// Dimensionless.
    None,
    /// Length (m).
    Length,
    /// Stiffness (N/m).
    Stiffness,
    /// Time (s).
    Time,
}

/// The admissible range of a number.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Range {
    /// Any finite value.
    Any,
    /// Finite and > 0.
    Positive,
}

/// What a setting is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum SettingKind {
    /// One quantity.
    Number(Dimension, Range),
    /// A whole number ≥ the minimum.
    Count {
        /// Smallest value.
        min: u64,
    },
    /// Bounds `lo .. hi` (lo < hi) of a quantity.
    Bounds(Dimension),
    /// A list of quantities, each in the range.
    List(Dimension, Range),
    /// true or false.
    Flag,
}

/// A setting's value (SI units).
#[derive(Debug, Clone, PartialEq)]
pub enum SettingValue {
    /// A quantity.
    Number(f64),
    /// A count.
    Count(usize),
    /// Bounds.
    Bounds(f64, f64),
    /// A list.
    List(Vec<f64>),
    /// A flag.
    Flag(bool),
}

impl Serialize for SettingValue {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            SettingValue::Number(v) => s.serialize_f64(*v),
            SettingValue::Count(v) => s.serialize_u64(*v as u64),
            SettingValue::Bounds(a, b) => (a, b).serialize(s),
            SettingValue::List(v) => v.serialize(s),
            SettingValue::Flag(b) => s.serialize_bool(*b),
        }
    }
}

/// The default of a setting (a `const`-friendly form of [`SettingValue`]).
#[derive(Debug, Clone, Copy)]
pub enum DefaultValue {
    /// A quantity.
    Number(f64),
    /// A count.
    Count(usize),
    /// Bounds.
    Bounds(f64, f64),
    /// A list.
    List(&'static [f64]),
    /// A list computed by the effect (too long to write out).
    Computed(fn() -> Vec<f64>),
    /// A flag.
    Flag(bool),
}

impl DefaultValue {
    /// The value.
    pub fn value(&self) -> SettingValue {
        match *self {
            DefaultValue::Number(v) => SettingValue::Number(v),
            DefaultValue::Count(v) => SettingValue::Count(v),
            DefaultValue::Bounds(a, b) => SettingValue::Bounds(a, b),
            DefaultValue::List(v) => SettingValue::List(v.to_vec()),
            DefaultValue::Computed(f) => SettingValue::List(f()),
            DefaultValue::Flag(b) => SettingValue::Flag(b),
        }
    }
}

/// One row of an effect's settings table.
#[derive(Debug, Clone, Copy)]
pub struct SettingSpec {
    /// Field name in the `effect` block.
    pub name: &'static str,
    /// Kind, dimension and range.
    pub kind: SettingKind,
    /// Default when the block does not set it.
    pub default: DefaultValue,
    /// How to write it (shown in diagnostics), e.g. `3 mm`.
    pub example: &'static str,
    /// One line of documentation.
    pub doc: &'static str,
}

/// The values of an effect's settings, by name (SI units), in table order when built from
/// the table's defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct Settings(BTreeMap<String, SettingValue>);

impl Settings {
    /// Every default of `table`.
    pub fn defaults(table: &[SettingSpec]) -> Settings {
        Settings(
            table
                .iter()
                .map(|s| (s.name.to_string(), s.default.value()))
                .collect(),
        )
    }

    /// Sets one value.
    pub fn set(&mut self, name: &str, value: SettingValue) {
        self.0.insert(name.to_string(), value);
    }

    /// Builder form of [`Settings::set`].
    pub fn with(mut self, name: &str, value: SettingValue) -> Settings {
        self.set(name, value);
        self
    }

    fn get(&self, name: &'static str) -> LoopResult<&SettingValue> {
        self.0
            .get(name)
            .ok_or_else(|| param(name, "setting missing"))
    }

    /// A quantity.
    pub fn number(&self, name: &'static str) -> LoopResult<f64> {
        match self.get(name)? {
            SettingValue::Number(v) => Ok(*v),
            other => Err(param(name, format!("expected a number, found {other:?}"))),
        }
    }

    /// A count.
    pub fn count(&self, name: &'static str) -> LoopResult<usize> {
        match self.get(name)? {
            SettingValue::Count(v) => Ok(*v),
            other => Err(param(name, format!("expected a count, found {other:?}"))),
        }
    }

    /// Bounds.
    pub fn bounds(&self, name: &'static str) -> LoopResult<(f64, f64)> {
        match self.get(name)? {
            SettingValue::Bounds(a, b) => Ok((*a, *b)),
            other => Err(param(name, format!("expected bounds, found {other:?}"))),
        }
    }

    /// A list.
    pub fn list(&self, name: &'static str) -> LoopResult<Vec<f64>> {
        match self.get(name)? {
            SettingValue::List(v) => Ok(v.clone()),
            other => Err(param(name, format!("expected a list, found {other:?}"))),
        }
    }

    /// A flag.
    pub fn flag(&self, name: &'static str) -> LoopResult<bool> {
        match self.get(name)? {
            SettingValue::Flag(v) => Ok(*v),
            other => Err(param(
                name,
                format!("expected true or false, found {other:?}"),
            )),
        }
    }
}
