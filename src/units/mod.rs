//! Dimensions and units.
//!
//! A [`Dim`] is a vector of exponents over length, mass, time and plane angle. Every quantity
//! in the language is an SI `f64` plus a `Dim` ([`Quantity`]); a unit written after a number
//! (`kN/mm`) is parsed by [`parse_unit`] into a factor to SI and a dimension. Angles are kept
//! as their own dimension so that the ERRI spectrum constants (`m*rad`, `rad/m`) are checked;
//! `Hz` is `1/s` (cycles are not counted).

use serde::Serialize;
use std::fmt;

/// Exponents of length (m), mass (kg), time (s) and angle (rad).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize)]
pub struct Dim {
    /// Exponent of metre.
    pub length: i8,
    /// Exponent of kilogram.
    pub mass: i8,
    /// Exponent of second.
    pub time: i8,
    /// Exponent of radian.
    pub angle: i8,
}

impl Dim {
    /// Builds a dimension from exponents (length, mass, time, angle).
    pub const fn new(length: i8, mass: i8, time: i8, angle: i8) -> Dim {
        Dim {
            length,
            mass,
            time,
            angle,
        }
    }
    /// A plain number (also `%`).
    pub const NONE: Dim = Dim::new(0, 0, 0, 0);
    /// m
    pub const LENGTH: Dim = Dim::new(1, 0, 0, 0);
    /// kg
    pub const MASS: Dim = Dim::new(0, 1, 0, 0);
    /// s
    pub const TIME: Dim = Dim::new(0, 0, 1, 0);
    /// rad
    pub const ANGLE: Dim = Dim::new(0, 0, 0, 1);
    /// m/s
    pub const SPEED: Dim = Dim::new(1, 0, -1, 0);
    /// m/s²
    pub const ACCELERATION: Dim = Dim::new(1, 0, -2, 0);
    /// N = kg·m/s²
    pub const FORCE: Dim = Dim::new(1, 1, -2, 0);
    /// N/m
    pub const STIFFNESS: Dim = Dim::new(0, 1, -2, 0);
    /// N·s/m
    pub const DAMPING: Dim = Dim::new(0, 1, -1, 0);
    /// Pa = N/m²
    pub const PRESSURE: Dim = Dim::new(-1, 1, -2, 0);
    /// Hz = 1/s
    pub const FREQUENCY: Dim = Dim::new(0, 0, -1, 0);
    /// m²
    pub const AREA: Dim = Dim::new(2, 0, 0, 0);
    /// m⁴
    pub const SECOND_MOMENT: Dim = Dim::new(4, 0, 0, 0);
    /// kg/m
    pub const MASS_PER_LENGTH: Dim = Dim::new(-1, 1, 0, 0);
    /// kg/m³
    pub const DENSITY: Dim = Dim::new(-3, 1, 0, 0);
    /// kg·m²
    pub const INERTIA: Dim = Dim::new(2, 1, 0, 0);
    /// rad/m
    pub const WAVENUMBER: Dim = Dim::new(-1, 0, 0, 1);
    /// m·rad (the ERRI constant A)
    pub const SPECTRUM_CONSTANT: Dim = Dim::new(1, 0, 0, 1);
    /// N·m/rad
    pub const ROTATIONAL_STIFFNESS: Dim = Dim::new(2, 1, -2, -1);

    /// Integer power.
    pub fn powi(self, n: i8) -> Dim {
        Dim::new(
            self.length.saturating_mul(n),
            self.mass.saturating_mul(n),
            self.time.saturating_mul(n),
            self.angle.saturating_mul(n),
        )
    }

    /// True for a plain number.
    pub fn is_none(self) -> bool {
        self == Dim::NONE
    }

    /// The engineering name of a dimension, if it has a common one.
    pub fn name(self) -> Option<&'static str> {
        Some(match self {
            Dim::NONE => "plain number",
            Dim::LENGTH => "length",
            Dim::MASS => "mass",
            Dim::TIME => "time",
            Dim::ANGLE => "angle",
            Dim::SPEED => "speed",
            Dim::ACCELERATION => "acceleration",
            Dim::FORCE => "force",
            Dim::STIFFNESS => "stiffness",
            Dim::DAMPING => "damping",
            Dim::PRESSURE => "pressure or modulus",
            Dim::FREQUENCY => "frequency",
            Dim::AREA => "area",
            Dim::SECOND_MOMENT => "second moment of area",
            Dim::MASS_PER_LENGTH => "mass per length",
            Dim::DENSITY => "density",
            Dim::INERTIA => "mass moment of inertia",
            Dim::WAVENUMBER => "wavenumber",
            Dim::SPECTRUM_CONSTANT => "spectrum constant",
            Dim::ROTATIONAL_STIFFNESS => "rotational stiffness",
            _ => return None,
        })
    }

    /// The SI unit of this dimension, written the way an engineer would (`N/m`, `N·s/m`).
    pub fn si_unit(self) -> String {
        let named = match self {
            Dim::NONE => "",
            Dim::FORCE => "N",
            Dim::STIFFNESS => "N/m",
            Dim::DAMPING => "N·s/m",
            Dim::PRESSURE => "Pa",
            Dim::FREQUENCY => "Hz",
            Dim::ROTATIONAL_STIFFNESS => "N·m/rad",
            _ => "",
        };
        if !named.is_empty() || self.is_none() {
            return named.to_string();
        }
        let mut num = Vec::new();
        let mut den = Vec::new();
        for (sym, e) in [
            ("kg", self.mass),
            ("m", self.length),
            ("s", self.time),
            ("rad", self.angle),
        ] {
            let target = if e > 0 { &mut num } else { &mut den };
            match e.unsigned_abs() {
                0 => {}
                1 => target.push(sym.to_string()),
                n => target.push(format!("{sym}^{n}")),
            }
        }
        let top = if num.is_empty() {
            "1".to_string()
        } else {
            num.join("·")
        };
        if den.is_empty() {
            top
        } else {
            format!("{top}/{}", den.join("/"))
        }
    }

    /// "stiffness (N/m)", or just the unit for dimensions without a name.
    pub fn describe(self) -> String {
        match (self.name(), self.is_none()) {
            (_, true) => "plain number".to_string(),
            (Some(n), false) => format!("{n} ({})", self.si_unit()),
            (None, false) => self.si_unit(),
        }
    }
}

impl std::ops::Mul for Dim {
    type Output = Dim;
    /// Product of two dimensions (exponents add).
    fn mul(self, o: Dim) -> Dim {
        Dim::new(
            self.length.saturating_add(o.length),
            self.mass.saturating_add(o.mass),
            self.time.saturating_add(o.time),
            self.angle.saturating_add(o.angle),
        )
    }
}

impl std::ops::Div for Dim {
    type Output = Dim;
    /// Quotient of two dimensions (exponents subtract).
    fn div(self, o: Dim) -> Dim {
        self * o.powi(-1)
    }
}

impl fmt::Display for Dim {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.describe())
    }
}

/// A value in SI units with its dimension.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Quantity {
    /// The value in SI units (m, kg, s, rad and their products).
    pub value: f64,
    /// Its dimension.
    pub dim: Dim,
}

impl Quantity {
    /// A quantity from an SI value and a dimension.
    pub fn new(value: f64, dim: Dim) -> Quantity {
        Quantity { value, dim }
    }

    /// The value with its SI unit, e.g. `-3e8 N/m`.
    pub fn display_si(&self) -> String {
        let unit = self.dim.si_unit();
        let v = format_number(self.value);
        if unit.is_empty() {
            v
        } else {
            format!("{v} {unit}")
        }
    }
}

/// A short, deterministic rendering of a number (at most 6 significant digits).
pub fn format_number(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return if v == 0.0 { "0".into() } else { format!("{v}") };
    }
    let a = v.abs();
    let trim = |t: String| -> String {
        if t.contains('.') {
            t.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            t
        }
    };
    if (1e-3..1e6).contains(&a) {
        let digits_before = (a.log10().floor() as i32 + 1).max(1) as usize;
        let decimals = 6usize.saturating_sub(digits_before);
        trim(format!("{v:.decimals$}"))
    } else {
        let s = format!("{v:.5e}");
        match s.split_once('e') {
            Some((m, e)) => format!("{}e{e}", trim(m.to_string())),
            None => s,
        }
    }
}

/// One unit symbol of the table: factor to SI and dimension.
struct Atom {
    symbol: &'static str,
    factor: f64,
    dim: Dim,
}

const fn atom(symbol: &'static str, factor: f64, dim: Dim) -> Atom {
    Atom {
        symbol,
        factor,
        dim,
    }
}

/// The unit symbols the language knows. Compound units (`km/h`, `kN/mm`, `N·s/m`,
/// `kg*m^2`) are built from these with `*`, `·`, `/` and powers.
const ATOMS: &[Atom] = &[
    atom("m", 1.0, Dim::LENGTH),
    atom("mm", 1e-3, Dim::LENGTH),
    atom("cm", 1e-2, Dim::LENGTH),
    atom("km", 1e3, Dim::LENGTH),
    atom("µm", 1e-6, Dim::LENGTH),
    atom("um", 1e-6, Dim::LENGTH),
    atom("kg", 1.0, Dim::MASS),
    atom("t", 1e3, Dim::MASS),
    atom("s", 1.0, Dim::TIME),
    atom("ms", 1e-3, Dim::TIME),
    atom("min", 60.0, Dim::TIME),
    atom("h", 3600.0, Dim::TIME),
    atom("N", 1.0, Dim::FORCE),
    atom("kN", 1e3, Dim::FORCE),
    atom("MN", 1e6, Dim::FORCE),
    atom("GN", 1e9, Dim::FORCE),
    atom("Pa", 1.0, Dim::PRESSURE),
    atom("kPa", 1e3, Dim::PRESSURE),
    atom("MPa", 1e6, Dim::PRESSURE),
    atom("GPa", 1e9, Dim::PRESSURE),
    atom("Hz", 1.0, Dim::FREQUENCY),
    atom("kHz", 1e3, Dim::FREQUENCY),
    atom("rad", 1.0, Dim::ANGLE),
    atom("mrad", 1e-3, Dim::ANGLE),
    atom("deg", std::f64::consts::PI / 180.0, Dim::ANGLE),
    atom("°", std::f64::consts::PI / 180.0, Dim::ANGLE),
    atom("%", 0.01, Dim::NONE),
    atom("‰", 0.001, Dim::NONE),
];

/// Every unit symbol, for documentation and suggestions.
pub fn unit_symbols() -> Vec<&'static str> {
    ATOMS.iter().map(|a| a.symbol).collect()
}

/// A unit that could not be read.
#[derive(Debug, Clone, PartialEq)]
pub struct UnitError {
    /// What is wrong.
    pub message: String,
    /// Byte offset of the bad part within the unit text.
    pub offset: usize,
    /// Its length in bytes.
    pub len: usize,
    /// A known symbol close to the one written.
    pub suggestion: Option<String>,
}

/// Parses a unit such as `kN/mm`, `N*s/m`, `N·s/m`, `kg*m^2`, `N/mm^2`, `mm²`, `km/h`, `%`.
///
/// Returns the factor that converts a number in this unit to SI, and the dimension. Each `/`
/// divides by the one factor after it (`N/mm/m` is N·mm⁻¹·m⁻¹).
pub fn parse_unit(text: &str) -> Result<(f64, Dim), UnitError> {
    let mut factor = 1.0;
    let mut dim = Dim::NONE;
    let mut divide = false;
    let mut start = 0;
    let bytes_len = text.len();
    let mut pieces: Vec<(usize, usize, bool)> = Vec::new();
    for (i, c) in text.char_indices() {
        if c == '*' || c == '·' || c == '/' {
            pieces.push((start, i, divide));
            divide = c == '/';
            start = i + c.len_utf8();
        }
    }
    pieces.push((start, bytes_len, divide));
    for (s, e, div) in pieces {
        let piece = text.get(s..e).unwrap_or("");
        if piece.is_empty() {
            return Err(UnitError {
                message: "a unit factor is missing".into(),
                offset: s,
                len: 0,
                suggestion: None,
            });
        }
        let (sym, power) = split_power(piece).ok_or_else(|| UnitError {
            message: format!("cannot read the power in `{piece}`"),
            offset: s,
            len: piece.len(),
            suggestion: None,
        })?;
        let Some(a) = ATOMS.iter().find(|a| a.symbol == sym) else {
            return Err(UnitError {
                message: format!("unknown unit `{sym}`"),
                offset: s,
                len: sym.len(),
                suggestion: suggest_unit(sym),
            });
        };
        let p = if div { -power } else { power };
        factor *= a.factor.powi(i32::from(p));
        dim = dim * a.dim.powi(p);
    }
    Ok((factor, dim))
}

/// Splits `mm^2` / `mm²` into (`mm`, 2).
fn split_power(piece: &str) -> Option<(&str, i8)> {
    if let Some((sym, p)) = piece.split_once('^') {
        let n: i8 = p.parse().ok()?;
        return Some((sym, n));
    }
    let sup_start = piece.find(['²', '³', '⁴']);
    match sup_start {
        None => Some((piece, 1)),
        Some(k) => {
            let (sym, sup) = piece.split_at(k);
            let mut n: i8 = 0;
            for c in sup.chars() {
                let d = match c {
                    '²' => 2,
                    '³' => 3,
                    '⁴' => 4,
                    _ => return None,
                };
                // `²²` is not a power anyone writes; refuse it rather than guess.
                if n != 0 {
                    return None;
                }
                n = d;
            }
            Some((sym, n))
        }
    }
}

fn suggest_unit(sym: &str) -> Option<String> {
    if let Some(a) = ATOMS.iter().find(|a| a.symbol.eq_ignore_ascii_case(sym)) {
        return Some(a.symbol.to_string());
    }
    let mut best: Option<(f64, &str)> = None;
    for a in ATOMS {
        let s = strsim::normalized_damerau_levenshtein(sym, a.symbol);
        if s >= 0.5 && best.is_none_or(|(b, _)| s > b) {
            best = Some((s, a.symbol));
        }
    }
    best.map(|(_, s)| s.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1.0)
    }

    #[test]
    fn compound_units_convert_to_si() {
        // Reference values by hand: 1 kN/mm = 1e6 N/m, 1 km/h = 1/3.6 m/s, 1 N/mm² = 1e6 Pa.
        let cases: &[(&str, f64, Dim)] = &[
            ("kN/mm", 1e6, Dim::STIFFNESS),
            ("MN/m", 1e6, Dim::STIFFNESS),
            ("km/h", 1.0 / 3.6, Dim::SPEED),
            ("N*s/m", 1.0, Dim::DAMPING),
            ("N·s/m", 1.0, Dim::DAMPING),
            ("kN*s/m", 1e3, Dim::DAMPING),
            ("kg*m^2", 1.0, Dim::INERTIA),
            ("N/mm^2", 1e6, Dim::PRESSURE),
            ("N/mm²", 1e6, Dim::PRESSURE),
            ("cm^4", 1e-8, Dim::SECOND_MOMENT),
            ("mm²", 1e-6, Dim::AREA),
            ("m/s^2", 1.0, Dim::ACCELERATION),
            ("m*rad", 1.0, Dim::SPECTRUM_CONSTANT),
            ("rad/m", 1.0, Dim::WAVENUMBER),
            ("%", 0.01, Dim::NONE),
            ("t", 1000.0, Dim::MASS),
            ("GPa", 1e9, Dim::PRESSURE),
            ("kg/m", 1.0, Dim::MASS_PER_LENGTH),
            ("m^-1", 1.0, Dim::new(-1, 0, 0, 0)),
        ];
        for (text, factor, dim) in cases {
            let (f, d) = parse_unit(text).unwrap();
            assert!(close(f, *factor), "{text}: {f} vs {factor}");
            assert_eq!(d, *dim, "{text}");
        }
    }

    #[test]
    fn newton_is_kg_m_per_s2() {
        let (f1, d1) = parse_unit("N").unwrap();
        let (f2, d2) = parse_unit("kg*m/s^2").unwrap();
        assert_eq!(d1, d2);
        assert!(close(f1, f2));
    }

    #[test]
    fn unknown_units_are_errors_with_suggestions() {
        let e = parse_unit("kn/mm").unwrap_err();
        assert_eq!(e.suggestion.as_deref(), Some("kN"));
        assert_eq!((e.offset, e.len), (0, 2));
        let e = parse_unit("kN/mmm").unwrap_err();
        assert_eq!(e.offset, 3);
        assert!(parse_unit("m^x").is_err());
        assert!(parse_unit("m²²").is_err());
    }

    #[test]
    fn si_unit_names_read_well() {
        assert_eq!(Dim::STIFFNESS.si_unit(), "N/m");
        assert_eq!(Dim::SPEED.si_unit(), "m/s");
        assert_eq!(Dim::INERTIA.si_unit(), "kg·m^2");
        assert_eq!(Dim::new(1, 0, 1, 0).si_unit(), "m·s");
        assert_eq!(Dim::FREQUENCY.describe(), "frequency (Hz)");
        assert_eq!(format_number(-3e8), "-3e8");
        assert_eq!(format_number(0.0445), "0.0445");
        assert_eq!(format_number(44.444444), "44.4444");
    }
}
