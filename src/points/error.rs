//! The one error type of the readers, [`ReadError`], and what can be wrong with a text line.

use std::fmt;
use std::path::{Path, PathBuf};

use glam::DVec3;

use super::range::{MAX_COORDINATE, MIN_COORDINATE};
use super::Format;

/// The file extensions [`read_points`](super::read_points) understands, for messages.
pub(crate) const SUPPORTED_EXTENSIONS: &str = ".xyz .txt .csv .asc (text), .ply, .las, .laz";

/// At most this many characters of an offending line or field are quoted in an error.
pub(crate) const QUOTE_LIMIT: usize = 80;

/// What is wrong with one line of a text point file.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum LineProblem {
    /// The line has fewer than the three fields x, y and z.
    TooFewFields {
        /// How many fields the line has.
        found: usize,
    },
    /// One of the first three fields is empty: two separators in a row, or a separator at the
    /// start or the end of the line.
    EmptyField {
        /// The field, 1-based (1 is x).
        field: usize,
    },
    /// One of the first three fields is not a number.
    NotANumber {
        /// The field, 1-based (1 is x).
        field: usize,
        /// The field's text (a bounded prefix of it).
        text: String,
    },
    /// A line with no number in its first three fields after the data has begun: a second
    /// header, as when two exports are concatenated. Only the first content line may be a header.
    HeaderAfterData {
        /// The first field's text (a bounded prefix of it).
        text: String,
    },
}

impl fmt::Display for LineProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LineProblem::TooFewFields { found } => {
                write!(f, "expected three fields x y z, found {found}")
            }
            LineProblem::EmptyField { field } => write!(f, "field {field} is empty"),
            LineProblem::NotANumber { field, text } => {
                write!(f, "field {field} ({text:?}) is not a number")
            }
            LineProblem::HeaderAfterData { text } => write!(
                f,
                "a header line ({text:?}...) after the data; only the first line may be a header \
                 (were two files concatenated?)"
            ),
        }
    }
}

/// Why a point file could not be read. Every variant names the file; those about one line or one
/// point name it too (lines are 1-based, point indices 0-based).
///
/// Errors from the underlying libraries (I/O, `las`) are kept as the [`source`](std::error::Error::source)
/// and not repeated in the message: print with `{:#}` (anyhow) or walk the chain to see them.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReadError {
    /// The file could not be opened or read.
    #[error("{}: cannot read the file", .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },

    /// The file's extension names no format this crate reads.
    #[error(
        "{}: unsupported file extension {}; supported: {SUPPORTED_EXTENSIONS}",
        .path.display(),
        describe_extension(.extension.as_deref())
    )]
    UnsupportedExtension {
        /// The file.
        path: PathBuf,
        /// Its extension, if it has one.
        extension: Option<String>,
    },

    /// The path is a directory, not a file.
    #[error("{}: is a directory, not a point file", .path.display())]
    IsDirectory {
        /// The path.
        path: PathBuf,
    },

    /// The file is empty (0 bytes).
    #[error("{}: the file is empty (0 bytes)", .path.display())]
    Empty {
        /// The file.
        path: PathBuf,
    },

    /// The file's content is not of the format its extension names.
    #[error(
        "{}: the extension says {} but the content {found}",
        .path.display(),
        .expected.describe()
    )]
    FormatMismatch {
        /// The file.
        path: PathBuf,
        /// The format the extension names.
        expected: Format,
        /// What the content looks like, as a phrase ("is a LAS file (it starts with 'LASF');
        /// rename it to .las or .laz").
        found: String,
    },

    /// The file holds no points (it holds only a header, comments or blank lines).
    #[error("{}: the file holds no points", .path.display())]
    NoPoints {
        /// The file.
        path: PathBuf,
    },

    /// A line of a text file does not start with three numbers.
    #[error("{}: line {line}: {problem}: {content:?}", .path.display())]
    BadLine {
        /// The file.
        path: PathBuf,
        /// The line, 1-based.
        line: usize,
        /// What is wrong with it.
        problem: LineProblem,
        /// The line (a bounded prefix of it).
        content: String,
    },

    /// A line of a text file (or of an ASCII PLY body) is not valid UTF-8.
    #[error("{}: line {line}: invalid UTF-8 at byte {column} of the line", .path.display())]
    NotUtf8 {
        /// The file.
        path: PathBuf,
        /// The line, 1-based.
        line: usize,
        /// The first invalid byte's position in the line, 1-based.
        column: usize,
    },

    /// A point has a coordinate that is infinite or NaN.
    #[error(
        "{}: point {index}{}: coordinate is not finite: {point}",
        .path.display(),
        at_line(*.line)
    )]
    NonFinite {
        /// The file.
        path: PathBuf,
        /// The point, 0-based, in file order.
        index: usize,
        /// The line it is on, 1-based, for text and ASCII PLY files.
        line: Option<usize>,
        /// The point as read.
        point: DVec3,
    },

    /// A coordinate is finite but outside the range where the triangulation's exact predicates
    /// are safe: nonzero coordinates must have a magnitude in
    /// [`MIN_COORDINATE`](super::MIN_COORDINATE), [`MAX_COORDINATE`](super::MAX_COORDINATE).
    #[error(
        "{}: point {index}{}: coordinate {value:e} is out of range: every coordinate must be 0 or \
         of magnitude between {MIN_COORDINATE:e} and {MAX_COORDINATE:e} (exact predicates)",
        .path.display(),
        at_line(*.line)
    )]
    OutOfRange {
        /// The file.
        path: PathBuf,
        /// The point, 0-based, in file order.
        index: usize,
        /// The line it is on, 1-based, for text and ASCII PLY files.
        line: Option<usize>,
        /// The point as read.
        point: DVec3,
        /// The offending coordinate.
        value: f64,
    },

    /// Fewer than four distinct points: no tetrahedron exists.
    #[error(
        "{}: fewer than four distinct points: {points} points, {distinct} distinct; a 3D \
         triangulation needs at least 4",
        .path.display()
    )]
    TooFewDistinct {
        /// The file.
        path: PathBuf,
        /// The number of points read.
        points: usize,
        /// The number of distinct points.
        distinct: usize,
    },

    /// At least four distinct points, but all on one line or one plane.
    #[error("{}", degenerate_message(.path, *.points, *.dimension, .spanning))]
    Degenerate {
        /// The file.
        path: PathBuf,
        /// The number of points read.
        points: usize,
        /// 1: all on one line, 2: all on one plane.
        dimension: u8,
        /// The indices of the points that span that line or plane (0-based).
        spanning: Vec<usize>,
    },

    /// The PLY header could not be parsed.
    #[error("{}: invalid PLY header: {message}", .path.display())]
    PlyHeader {
        /// The file.
        path: PathBuf,
        /// What the parser said.
        message: String,
    },

    /// The PLY header declares no `vertex` element.
    #[error("{}: the PLY header declares no 'vertex' element", .path.display())]
    PlyNoVertex {
        /// The file.
        path: PathBuf,
    },

    /// The PLY `vertex` element lacks one of the properties x, y, z.
    #[error("{}: the PLY 'vertex' element has no property '{property}'", .path.display())]
    PlyMissingProperty {
        /// The file.
        path: PathBuf,
        /// The missing property.
        property: String,
    },

    /// A PLY coordinate property is not of type float or double.
    #[error(
        "{}: PLY vertex property '{property}' has type {found}; expected float or double",
        .path.display()
    )]
    PlyPropertyType {
        /// The file.
        path: PathBuf,
        /// The property.
        property: String,
        /// Its declared type.
        found: String,
    },

    /// A binary PLY body is shorter than the elements its header declares.
    #[error(
        "{}: truncated PLY file: the header declares elements of at least {needed} bytes \
         but the body holds {found} bytes",
        .path.display()
    )]
    PlyTruncated {
        /// The file.
        path: PathBuf,
        /// The body size the header implies (a lower bound when elements hold lists).
        needed: u128,
        /// The body size found.
        found: u64,
    },

    /// One PLY element could not be read.
    #[error(
        "{}: PLY element '{element}' {index}{}: {message}",
        .path.display(),
        at_line(*.line)
    )]
    PlyElement {
        /// The file.
        path: PathBuf,
        /// The element's name.
        element: String,
        /// The element's index, 0-based (for `vertex`, the point index).
        index: usize,
        /// Its line, 1-based, in an ASCII file.
        line: Option<usize>,
        /// What the parser said.
        message: String,
    },

    /// An ASCII PLY body ends before the elements its header declares.
    #[error(
        "{}: the PLY header declares {declared} '{element}' elements but the body ends after {found}",
        .path.display()
    )]
    PlyCountMismatch {
        /// The file.
        path: PathBuf,
        /// The element's name.
        element: String,
        /// How many the header declares.
        declared: usize,
        /// How many the body holds.
        found: usize,
    },

    /// A PLY body goes on after the last element its header declares.
    #[error(
        "{}: {bytes} bytes of data{} after the last element the PLY header declares",
        .path.display(),
        from_line(*.line)
    )]
    PlyTrailingData {
        /// The file.
        path: PathBuf,
        /// How many bytes are left over.
        bytes: u64,
        /// The first left-over line, 1-based, in an ASCII file.
        line: Option<usize>,
    },

    /// The LAS header is inconsistent with itself or with the file's size.
    #[error("{}: invalid LAS header: {problem}", .path.display())]
    LasHeader {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        problem: String,
    },

    /// The `las` crate failed on the file.
    #[error("{}: cannot read LAS/LAZ data{}", .path.display(), at_point(*.point))]
    Las {
        /// The file.
        path: PathBuf,
        /// The first point of the batch being read, if the failure was in the point data.
        point: Option<u64>,
        /// The `las` crate's error.
        #[source]
        source: las::Error,
    },

    /// The point data ends before the points the header declares: a file cut short, a header
    /// count that is too large, or corrupt compressed data.
    #[error(
        "{}: the point data ends early: decoding stopped in the batch from point {point} of the \
         {declared} points the LAS header declares (file cut short, header count too large, or \
         corrupt compressed data)",
        .path.display()
    )]
    LasTruncated {
        /// The file.
        path: PathBuf,
        /// The first point of the batch that could not be read.
        point: u64,
        /// The header's count.
        declared: u64,
    },

    /// The LAS header's point count disagrees with the point records in the file.
    #[error(
        "{}: the LAS header declares {declared} points but the file holds {found}",
        .path.display()
    )]
    LasCountMismatch {
        /// The file.
        path: PathBuf,
        /// The header's count.
        declared: u64,
        /// The count found.
        found: u64,
    },

    /// A third-party parser panicked on the file: a bug there that the input checks here did
    /// not foresee. Reported rather than crashing the program.
    #[error("{}: the {library} parser failed unexpectedly: {message}", .path.display())]
    ParserPanicked {
        /// The file.
        path: PathBuf,
        /// The library: `ply-rs` or `las`.
        library: &'static str,
        /// The panic message.
        message: String,
    },
}

impl ReadError {
    /// The file this error is about.
    pub fn path(&self) -> &Path {
        match self {
            ReadError::Io { path, .. }
            | ReadError::UnsupportedExtension { path, .. }
            | ReadError::NoPoints { path }
            | ReadError::IsDirectory { path }
            | ReadError::Empty { path }
            | ReadError::FormatMismatch { path, .. }
            | ReadError::OutOfRange { path, .. }
            | ReadError::TooFewDistinct { path, .. }
            | ReadError::Degenerate { path, .. }
            | ReadError::BadLine { path, .. }
            | ReadError::NotUtf8 { path, .. }
            | ReadError::NonFinite { path, .. }
            | ReadError::PlyHeader { path, .. }
            | ReadError::PlyNoVertex { path }
            | ReadError::PlyMissingProperty { path, .. }
            | ReadError::PlyPropertyType { path, .. }
            | ReadError::PlyTruncated { path, .. }
            | ReadError::PlyElement { path, .. }
            | ReadError::PlyCountMismatch { path, .. }
            | ReadError::PlyTrailingData { path, .. }
            | ReadError::LasHeader { path, .. }
            | ReadError::Las { path, .. }
            | ReadError::LasCountMismatch { path, .. }
            | ReadError::LasTruncated { path, .. }
            | ReadError::ParserPanicked { path, .. } => path,
        }
    }

    /// An I/O error on `path`.
    pub(crate) fn io(path: &Path, source: std::io::Error) -> Self {
        ReadError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

fn degenerate_message(path: &Path, points: usize, dimension: u8, spanning: &[usize]) -> String {
    let names = match spanning {
        [] => String::new(),
        [one] => one.to_string(),
        [init @ .., last] => format!(
            "{} and {last}",
            init.iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let (what, through) = match dimension {
        1 => ("collinear", "on the line through points"),
        _ => ("coplanar", "on the plane through points"),
    };
    format!(
        "{}: all {points} points are {what} ({through} {names}); a 3D triangulation needs four \
         points not on one plane",
        path.display()
    )
}

fn describe_extension(extension: Option<&str>) -> String {
    match extension {
        Some(ext) => format!("'.{}'", quote(ext)),
        None => "(none)".to_string(),
    }
}

fn at_line(line: Option<usize>) -> String {
    line.map(|l| format!(" (line {l})")).unwrap_or_default()
}

fn from_line(line: Option<usize>) -> String {
    line.map(|l| format!(" from line {l}")).unwrap_or_default()
}

fn at_point(point: Option<u64>) -> String {
    point
        .map(|p| format!(" (in the batch from point {p})"))
        .unwrap_or_default()
}

/// At most this many characters of a third-party parser's message are kept.
const MESSAGE_LIMIT: usize = 240;

/// At most [`QUOTE_LIMIT`] characters of `text`, with an ellipsis when cut.
pub(crate) fn quote(text: &str) -> String {
    truncate(text, QUOTE_LIMIT)
}

/// A third-party parser's message on one line (`ply-rs` spreads its messages over several and
/// quotes whole lines of the file in them), at most [`MESSAGE_LIMIT`] characters.
pub(crate) fn tidy(message: &str) -> String {
    let one_line = message.split_whitespace().collect::<Vec<_>>().join(" ");
    truncate(&one_line, MESSAGE_LIMIT)
}

fn truncate(text: &str, limit: usize) -> String {
    match text.char_indices().nth(limit) {
        Some((cut, _)) => format!("{}...", &text[..cut]),
        None => text.to_string(),
    }
}

/// Like [`quote`], for bytes that may not be UTF-8.
pub(crate) fn quote_bytes(bytes: &[u8]) -> String {
    let end = bytes.len().min(4 * QUOTE_LIMIT);
    quote(&String::from_utf8_lossy(&bytes[..end]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quote_cuts_on_a_char_boundary() {
        let long = "é".repeat(QUOTE_LIMIT + 5);
        let q = quote(&long);
        assert!(q.ends_with("..."));
        assert_eq!(q.chars().count(), QUOTE_LIMIT + 3);
        assert_eq!(quote("short"), "short");
        assert_eq!(quote_bytes(b"ab\xffc"), "ab\u{fffd}c");
        let tidied = tidy(&format!("Line 3: bad\n\tString: '{}'", "x".repeat(100_000)));
        assert!(
            tidied.starts_with("Line 3: bad String: 'xxx") && tidied.len() < 300,
            "{tidied}"
        );
    }

    #[test]
    fn messages_name_the_file_and_the_place() {
        let e = ReadError::NonFinite {
            path: PathBuf::from("a/b.xyz"),
            index: 4,
            line: Some(7),
            point: DVec3::new(1.0, f64::NAN, 3.0),
        };
        let msg = e.to_string();
        assert!(msg.contains("a/b.xyz"), "{msg}");
        assert!(msg.contains("point 4 (line 7)"), "{msg}");
        assert_eq!(e.path(), Path::new("a/b.xyz"));
        let e = ReadError::UnsupportedExtension {
            path: PathBuf::from("x.obj"),
            extension: Some("obj".into()),
        };
        let msg = e.to_string();
        assert!(msg.contains("'.obj'") && msg.contains(".laz"), "{msg}");
    }
}
