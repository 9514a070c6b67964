//! Vertical track geometry (irregularity) sources and spectra.

use super::DataFile;
use super::FieldSpans;
use crate::syntax::Span;
use serde::Serialize;

/// The ORE B176 / ERRI form S(Ω) = A·Ωc² / ((Ω² + Ωr²)(Ω² + Ωc²)), S in m²/(rad/m).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spectrum {
    /// Block name (`erri_low_vertical`).
    pub name: String,
    /// A, m·rad.
    pub a: f64,
    /// Ωc, rad/m.
    pub omega_c: f64,
    /// Ωr, rad/m.
    pub omega_r: f64,
    /// Stand-in spectra: realisations are scaled to this sd over the requested band, m.
    pub target_sd: Option<f64>,
    /// The declaration.
    #[serde(skip)]
    pub span: Span,
    /// Where each field was written ([`FieldSpans`]; not serialised).
    #[serde(skip)]
    pub field_spans: FieldSpans,
}

/// A wavelength band, m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Band {
    /// Shortest wavelength kept, m.
    pub min_wavelength: f64,
    /// Longest wavelength kept, m.
    pub max_wavelength: f64,
}

impl Default for Band {
    /// 0.5–50 m, the dissertation's band (§4.1.1, §6.5).
    fn default() -> Self {
        Band {
            min_wavelength: 0.5,
            max_wavelength: 50.0,
        }
    }
}

/// A chord (versine) measuring base with points at −behind, 0, +ahead:
/// v(x) = z(x) − (ahead·z(x−behind) + behind·z(x+ahead)) / (behind + ahead).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Chord {
    /// Distance from the measuring point to the rear chord end, m.
    pub behind: f64,
    /// Distance from the measuring point to the front chord end, m.
    pub ahead: f64,
}

/// A geometry source with the span of the expression that declared it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Geometry {
    /// What it is.
    pub kind: GeometryKind,
    /// The expression.
    #[serde(skip)]
    pub span: Span,
    /// Where each field was written ([`FieldSpans`]; not serialised).
    #[serde(skip)]
    pub field_spans: FieldSpans,
}

/// The geometry sources.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum GeometryKind {
    /// A realisation of a spectrum by a sum of cosines with seeded random phases.
    Psd {
        /// The spectrum.
        spectrum: Spectrum,
        /// Length of the realisation, m.
        length: f64,
        /// Wavelength band, m.
        band: Band,
        /// Sample step, m (default 0.01 m).
        step: f64,
        /// Seed of the ChaCha8 generator (required: the same seed gives the same track).
        seed: u64,
    },
    /// A track-recording-wagon export (FORMATS.md §2), inverted from chord to absolute
    /// geometry and band-limited.
    Wagon {
        /// The export file.
        file: DataFile,
        /// The column (`A1`, `A2`, `Pfeilhöhe`).
        channel: String,
        /// The chord of that column.
        chord: Chord,
        /// Wavelength band, m.
        band: Band,
    },
    /// An MBS excitation table (FORMATS.md §3), vertical column `Delta-z`.
    Excitation {
        /// The table.
        file: DataFile,
    },
    /// Another source scaled so its standard deviation is `sd`.
    ScaleSd {
        /// The source.
        source: Box<Geometry>,
        /// Target standard deviation, m.
        sd: f64,
    },
    /// Several sources added sample by sample.
    Sum(Vec<Geometry>),
    /// A section of another source, from `from` to `to` (m, along the source).
    Cut {
        /// The source.
        source: Box<Geometry>,
        /// Start, m.
        from: f64,
        /// End, m.
        to: f64,
    },
    /// Another source faded in with a cosine ramp over `length` m.
    Ramp {
        /// The source.
        source: Box<Geometry>,
        /// Ramp length, m.
        length: f64,
    },
}

/// A `let` binding whose value is a geometry source.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NamedGeometry {
    /// The bound name.
    pub name: String,
    /// The source.
    pub geometry: Geometry,
}
