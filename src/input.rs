//! Opening input files: the one way dvti reads a scenario, an imported file or a data file.
//!
//! A path in a scenario can name anything: a folder, `/dev/zero` (endless), a FIFO (blocks the
//! reader until someone writes), `/proc/self/environ` (the environment, NUL-separated, with a
//! reported size of 0), an executable, a 2 GB log. [`read`] and [`sha256`] therefore
//!
//! 1. look at the path's metadata before opening it, and refuse anything but a regular file,
//!    saying what it is;
//! 2. open without blocking (`O_NONBLOCK` on Unix, so a FIFO swapped in after the check cannot
//!    hang the run) and check the opened file's type and size again;
//! 3. refuse a file larger than its kind's limit ([`MAX_SCENARIO_BYTES`], [`MAX_DATA_BYTES`])
//!    before reading, and stop reading one byte after the limit, since devices and `/proc`
//!    files report a size of 0;
//! 4. ([`read`] only) refuse binary content ([`binary_kind`]) instead of decoding it, so no
//!    byte of an executable or an archive is ever quoted.

use std::fs::{File, Metadata};
use std::io::Read;
use std::path::Path;

use sha2::{Digest, Sha256};

/// Largest `.dvti` file dvti reads: 4 MiB. The biggest shipped scenario or stdlib module is
/// under 6 KB, so this is some 700 times what a real file needs; checking costs about 70
/// bytes of memory per byte of source (a 50 MB file took 3.4 GB), so 4 MiB keeps `dvti check`
/// of one file under about 300 MB.
pub const MAX_SCENARIO_BYTES: u64 = 4 << 20;

/// Largest data file dvti reads: 512 MiB. A 10⁶-row Benkelman file is about 25 MB, a 100 km
/// track-recording-wagon export at a 0.25 m step with twenty channels about 70 MB, and an hour
/// of a four-channel strain record at 2 kHz about 300 MB: all fit with room to spare. A reader
/// holds the file and its decoded text (up to twice the bytes for Windows-1252), so the limit
/// also keeps one data file within about 1.5 GB of memory.
pub const MAX_DATA_BYTES: u64 = 512 << 20;

/// What a file is expected to be: named in messages and bounded by its limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InputKind {
    /// What the file should be, with an article: "a .dvti file", "a Benkelman CSV".
    pub what: &'static str,
    /// Largest accepted size in bytes.
    pub limit: u64,
    /// "scenario" or "data": how the help line describes the limit.
    class: &'static str,
}

impl InputKind {
    /// A `.dvti` scenario or imported file.
    pub const SCENARIO: InputKind = InputKind {
        what: "a .dvti file",
        limit: MAX_SCENARIO_BYTES,
        class: "scenario",
    };

    /// A data file of the format `what` ("a Benkelman CSV").
    pub const fn data(what: &'static str) -> InputKind {
        InputKind {
            what,
            limit: MAX_DATA_BYTES,
            class: "data",
        }
    }
}

/// Why a file was not read. It has no `Display` of its own: [`InputError::predicate`] needs
/// the [`InputKind`] to say what the file should have been.
#[derive(Debug)]
pub enum InputError {
    /// Nothing is at the path.
    NotFound,
    /// Something that is not a regular file: "a folder", "a FIFO (named pipe)", …
    NotRegular(&'static str),
    /// Larger than the kind's limit; `size` is `None` when found while reading (a device or
    /// `/proc` file reports no size).
    TooLarge {
        /// The size the file system reports.
        size: Option<u64>,
        /// The limit it exceeds.
        limit: u64,
    },
    /// Binary content: what it looks like ("an ELF executable").
    Binary(&'static str),
    /// Any other I/O failure (permissions, …).
    Io(std::io::Error),
}

impl InputError {
    /// The predicate of a sentence whose subject is the file ("`x.csv` " + this): says what
    /// the file is and what it should have been.
    pub fn predicate(&self, kind: InputKind) -> String {
        match self {
            Self::NotFound => "does not exist".into(),
            Self::NotRegular(what) => format!("is {what}, not a regular file"),
            Self::TooLarge {
                size: Some(size),
                limit,
            } => format!(
                "is {} ({size} bytes), more than the {} {} may have",
                human_size(*size),
                human_size(*limit),
                kind.what
            ),
            Self::TooLarge { size: None, limit } => format!(
                "holds more than {}, the most {} may have",
                human_size(*limit),
                kind.what
            ),
            Self::Binary(what) => format!("is a binary file ({what}), not {}", kind.what),
            Self::Io(e) => format!("cannot be read ({e})"),
        }
    }

    /// A help line for the engineer, if there is more to say than the message.
    pub fn help(&self, kind: InputKind) -> Option<String> {
        match self {
            Self::NotFound | Self::Io(_) => None,
            Self::NotRegular(_) => Some(
                "name a regular file: a folder, device, pipe or socket has no fixed contents \
                 to read and hash, and reading one could block or never end"
                    .into(),
            ),
            Self::TooLarge { limit, .. } if kind.class == "scenario" => Some(format!(
                "a scenario is a few kilobytes of text and {} is far more than any needs: \
                 is this the file you meant to name?",
                human_size(*limit)
            )),
            Self::TooLarge { limit, .. } => Some(format!(
                "split the record into sections of at most {} and analyse them one by one",
                human_size(*limit)
            )),
            Self::Binary(_) if kind.class == "scenario" => {
                Some("name a .dvti text file (UTF-8)".into())
            }
            Self::Binary(_) => Some(
                "export the data as text (comma, `;` or tab separated); a workbook must be \
                 saved as CSV first"
                    .into(),
            ),
        }
    }
}

impl From<std::io::Error> for InputError {
    fn from(e: std::io::Error) -> Self {
        if e.kind() == std::io::ErrorKind::NotFound {
            Self::NotFound
        } else {
            Self::Io(e)
        }
    }
}

/// `1.5 GiB`, `340 KiB`, `12 bytes`.
pub fn human_size(bytes: u64) -> String {
    const UNITS: [&str; 4] = ["KiB", "MiB", "GiB", "TiB"];
    if bytes < 1024 {
        return format!("{bytes} bytes");
    }
    let mut value = bytes as f64 / 1024.0;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    if value.fract() == 0.0 {
        format!("{value:.0} {}", UNITS[unit])
    } else {
        format!("{value:.1} {}", UNITS[unit])
    }
}

/// What a non-regular file is, for the message.
fn file_type_name(md: &Metadata) -> &'static str {
    let t = md.file_type();
    if t.is_dir() {
        return "a folder";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    "not a file"
}

/// Checks the path without opening it: `Ok(size)` for a regular file within `kind`'s limit.
/// (The resolver uses this to report a bad data path at the scenario line that names it.)
pub fn check(path: &Path, kind: InputKind) -> Result<u64, InputError> {
    let md = std::fs::metadata(path)?;
    check_metadata(&md, kind)
}

fn check_metadata(md: &Metadata, kind: InputKind) -> Result<u64, InputError> {
    if !md.is_file() {
        return Err(InputError::NotRegular(file_type_name(md)));
    }
    if md.len() > kind.limit {
        return Err(InputError::TooLarge {
            size: Some(md.len()),
            limit: kind.limit,
        });
    }
    Ok(md.len())
}

/// Opens a regular file without blocking, checked before and after opening; returns it and
/// its size.
pub fn open(path: &Path, kind: InputKind) -> Result<(File, u64), InputError> {
    check(path, kind)?;
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        // A FIFO put in place after the check must not block `open` (reads of a regular file
        // are not affected by the flag).
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = options.open(path)?;
    let size = check_metadata(&file.metadata()?, kind)?;
    Ok((file, size))
}

/// The whole file, if it is a regular, non-binary file within `kind`'s limit.
pub fn read(path: &Path, kind: InputKind) -> Result<Vec<u8>, InputError> {
    let (file, size) = open(path, kind)?;
    let mut bytes = Vec::with_capacity(usize::try_from(size).unwrap_or(0));
    file.take(kind.limit + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > kind.limit {
        return Err(InputError::TooLarge {
            size: None,
            limit: kind.limit,
        });
    }
    if let Some(what) = binary_kind(&bytes) {
        return Err(InputError::Binary(what));
    }
    Ok(bytes)
}

/// Lower-case hex SHA-256 and length of the file, streamed (the file is never held whole),
/// under the same rules as [`read`] except the binary check.
pub fn sha256(path: &Path, kind: InputKind) -> Result<(String, u64), InputError> {
    let (file, _) = open(path, kind)?;
    let mut reader = file.take(kind.limit + 1);
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 64 * 1024];
    let mut total = 0u64;
    loop {
        let n = reader.read(&mut buf)?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
        total += n as u64;
    }
    if total > kind.limit {
        return Err(InputError::TooLarge {
            size: None,
            limit: kind.limit,
        });
    }
    let hex = hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    Ok((hex, total))
}

/// File signatures of formats an engineer may name by mistake instead of a text file.
const MAGIC: &[(&[u8], &str)] = &[
    (b"\x7fELF", "an ELF executable"),
    (
        b"PK\x03\x04",
        "a ZIP archive, as an .xlsx or .ods workbook is",
    ),
    (b"PK\x05\x06", "an empty ZIP archive"),
    (
        b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1",
        "an OLE2 compound file, as an old .xls workbook is",
    ),
    (b"%PDF-", "a PDF document"),
    (b"\x1f\x8b", "a gzip archive"),
    (b"\x89PNG\r\n\x1a\n", "a PNG image"),
];

/// Bytes looked at for the share of control bytes.
const SAMPLE: usize = 64 * 1024;

/// What binary content `bytes` look like, or `None` for text: a known file signature, a NUL
/// byte (text in UTF-16 with a byte-order mark may have them), or more than one byte in ten a
/// control character other than tab, line feed, carriage return and form feed.
pub fn binary_kind(bytes: &[u8]) -> Option<&'static str> {
    if let Some((_, what)) = MAGIC.iter().find(|(m, _)| bytes.starts_with(m)) {
        return Some(what);
    }
    if bytes.starts_with(&[0xff, 0xfe]) || bytes.starts_with(&[0xfe, 0xff]) {
        return None;
    }
    if bytes.contains(&0) {
        return Some("it contains NUL bytes");
    }
    let sample = &bytes[..bytes.len().min(SAMPLE)];
    let controls = sample
        .iter()
        .filter(|&&b| (b < 0x20 && !matches!(b, b'\t' | b'\n' | b'\r' | 0x0c)) || b == 0x7f)
        .count();
    (controls >= 8 && controls * 10 > sample.len()).then_some("mostly control bytes")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binary_content_is_recognised_and_text_is_not() {
        assert_eq!(binary_kind(b"\x7fELF\x02\x01"), Some("an ELF executable"));
        assert_eq!(binary_kind(b"A=1\0B=2\0"), Some("it contains NUL bytes"));
        assert_eq!(binary_kind(&[0xff, 0xfe, b'a', 0, b'\n', 0]), None);
        assert_eq!(binary_kind(&[0x1b; 20]), Some("mostly control bytes"));
        let text = b"loaded_seat,measured_seat\n1,1,\x1b[2J\x1b]0;PWNED\x07 and more text here\n";
        assert_eq!(binary_kind(text), None);
        assert_eq!(binary_kind("Pfeilhöhe;1,5\r\n".as_bytes()), None);
    }

    /// `/proc` files report a size of 0: only the bounded read can stop them.
    #[cfg(target_os = "linux")]
    #[test]
    fn the_limit_holds_while_reading_a_file_that_reports_no_size() {
        let small = InputKind {
            what: "a test file",
            limit: 100,
            class: "data",
        };
        let status = Path::new("/proc/self/status");
        assert_eq!(std::fs::metadata(status).map(|m| m.len()).ok(), Some(0));
        assert!(matches!(
            read(status, small),
            Err(InputError::TooLarge { size: None, .. })
        ));
        assert!(matches!(
            sha256(status, small),
            Err(InputError::TooLarge { size: None, .. })
        ));
    }

    #[test]
    fn sizes_read_as_an_engineer_writes_them() {
        assert_eq!(human_size(12), "12 bytes");
        assert_eq!(human_size(4 << 20), "4 MiB");
        assert_eq!(human_size(3 << 29), "1.5 GiB");
    }
}
