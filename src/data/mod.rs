//! Readers (and one writer) for the field's file formats (`/work/shared/FORMATS.md`).
//!
//! Every reader takes the raw bytes of a file, never panics on any input, and returns plain
//! structs in SI units (the unit is part of each field's name: `offset_m`, `deflection_m`, …).
//! A bad file gives a [`DataError`]: a miette diagnostic whose message is
//! `file:line:column: what is wrong`, with the decoded file as its source, a label at the exact
//! spot, a help line, and the file's further problems (up to [`error::MAX_REPORTED`]) as
//! related diagnostics.
//!
//! - [`benkelman`]: Benkelman-beam deflection lines (§1).
//! - [`wagon`]: track-recording-wagon export (§2).
//! - [`excitation`]: MBS excitation table writer and reader (§3).
//! - [`strain`]: rail-foot strain records and their channel allocation (§4).
//! - [`vibration`]: accelerometer records, under trains or an impulse hammer.

pub mod benkelman;
pub mod error;
pub mod excitation;
pub mod source;
pub mod strain;
pub mod values;
pub mod vibration;
pub mod wagon;
pub mod wheel_load;

pub use benkelman::{parse_benkelman, read_benkelman, BenkelmanData, DeflectionRow};
pub use error::{DataError, DataErrorKind};
pub use source::{Encoding, SourceText};
pub use wheel_load::{parse_wheel_load, read_wheel_load, WheelLoadData};
