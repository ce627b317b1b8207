//! Point clouds in: read a scan from a text, PLY, LAS or LAZ file, check it, and recentre it
//! exactly.
//!
//! [`read_points`] picks the reader by the file's extension and returns the coordinates exactly
//! as the file states them: text is parsed by the correctly rounded standard parser, PLY floats
//! are widened to `f64` exactly, and LAS/LAZ integers are scaled as the `las` crate does
//! (`x * scale + offset`). Every coordinate is checked finite and the cloud non-empty; whether
//! there are four distinct, non-coplanar points is for the triangulation to decide.
//!
//! [`recentre`] then moves the cloud near the origin by a shift for which every subtraction is
//! exact, so the recentred cloud has the same triangulation as the cloud as read.
//!
//! Errors are one type, [`ReadError`], that always names the file and, where it applies, the
//! 1-based line or the 0-based point index.

mod error;
mod las;
mod ply;
mod recentre;
#[cfg(test)]
mod robustness;
mod text;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

use glam::DVec3;

pub use error::{LineProblem, ReadError};
pub use recentre::{recentre, Recentred};

/// The file formats [`read_points`] reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Format {
    /// Text, one point per line: `.xyz`, `.txt`, `.csv`, `.asc`.
    Text,
    /// PLY, ASCII or binary: `.ply`.
    Ply,
    /// Uncompressed LAS: `.las`.
    Las,
    /// Compressed LAS (LASzip): `.laz`.
    Laz,
}

impl Format {
    /// The format a file's extension names (case-insensitive), if any.
    pub fn from_path(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "xyz" | "txt" | "csv" | "asc" => Some(Format::Text),
            "ply" => Some(Format::Ply),
            "las" => Some(Format::Las),
            "laz" => Some(Format::Laz),
            _ => None,
        }
    }
}

/// A point cloud as read from a file.
#[derive(Debug, Clone, PartialEq)]
pub struct PointCloud {
    /// The points, in file order, with coordinates exactly as the file states them.
    pub points: Vec<DVec3>,
    /// The format the file was read as. For `.las` and `.laz` files this is what the header says
    /// (a compressed file named `.las` reads as [`Format::Laz`]).
    pub format: Format,
}

/// Reads the points of a file, choosing the reader by its extension (case-insensitive):
/// `.xyz`, `.txt`, `.csv`, `.asc` (text), `.ply`, `.las`, `.laz`.
///
/// Text files hold one point per line, x y z first, separated by blanks, commas or semicolons;
/// a first line that holds no number is a header; blank lines and lines starting with `#` or
/// `//` are skipped; columns after z are ignored. PLY files need a `vertex` element with float
/// or double properties x, y, z. LAS and LAZ are read with the `las` crate.
///
/// # Errors
///
/// A [`ReadError`] naming the file, and the line or point where one applies: an unknown
/// extension, an I/O error, a malformed line or header, a body that disagrees with its header's
/// counts, a non-finite coordinate, or no points at all.
pub fn read_points(path: &Path) -> Result<PointCloud, ReadError> {
    let format = Format::from_path(path).ok_or_else(|| ReadError::UnsupportedExtension {
        path: path.to_path_buf(),
        extension: path
            .extension()
            .map(|ext| ext.to_string_lossy().into_owned()),
    })?;
    let (points, format) = match format {
        Format::Text => (text::parse_text(path, &read_bytes(path)?)?, Format::Text),
        Format::Ply => (ply::parse_ply(path, &read_bytes(path)?)?, Format::Ply),
        Format::Las | Format::Laz => las::read_las(path)?,
    };
    validate(path, &points)?;
    Ok(PointCloud { points, format })
}

fn read_bytes(path: &Path) -> Result<Vec<u8>, ReadError> {
    std::fs::read(path).map_err(|e| ReadError::io(path, e))
}

/// At least one point, every coordinate finite. The readers that know lines report non-finite
/// values with their line already; this catches the others.
fn validate(path: &Path, points: &[DVec3]) -> Result<(), ReadError> {
    if points.is_empty() {
        return Err(ReadError::NoPoints {
            path: path.to_path_buf(),
        });
    }
    if let Some(index) = points.iter().position(|p| !p.is_finite()) {
        return Err(ReadError::NonFinite {
            path: path.to_path_buf(),
            index,
            line: None,
            point: points[index],
        });
    }
    Ok(())
}

/// Runs a third-party parser, turning a panic inside it into [`ReadError::ParserPanicked`].
///
/// The readers check the inputs known to make `ply-rs`, `las` or `laz` panic before calling them;
/// this is the backstop for the ones nobody has found yet, so that a bad file is an error and
/// not a crash. (The default panic hook still prints the panic to stderr.)
fn guard<T>(
    path: &Path,
    library: &'static str,
    parse: impl FnOnce() -> Result<T, ReadError>,
) -> Result<T, ReadError> {
    catch_unwind(AssertUnwindSafe(parse)).unwrap_or_else(|payload| {
        let message = payload
            .downcast_ref::<&str>()
            .map(|s| (*s).to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .map_or_else(|| "unknown panic".to_string(), |m| error::tidy(&m));
        Err(ReadError::ParserPanicked {
            path: path.to_path_buf(),
            library,
            message,
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extensions_dispatch_case_insensitively() {
        for (name, format) in [
            ("a.xyz", Format::Text),
            ("a.TXT", Format::Text),
            ("a.Csv", Format::Text),
            ("dir.d/a.asc", Format::Text),
            ("a.PLY", Format::Ply),
            ("a.las", Format::Las),
            ("a.LaZ", Format::Laz),
        ] {
            assert_eq!(Format::from_path(Path::new(name)), Some(format), "{name}");
        }
        for name in ["a.obj", "a", "a.las.gz", ".xyz"] {
            assert_eq!(Format::from_path(Path::new(name)), None, "{name}");
        }
    }

    #[test]
    fn unknown_extensions_name_the_file_and_the_supported_ones() {
        let err = read_points(Path::new("scan.e57")).unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("scan.e57"), "{msg}");
        assert!(
            msg.contains(".xyz") && msg.contains(".ply") && msg.contains(".laz"),
            "{msg}"
        );
        let err = read_points(Path::new("noextension")).unwrap_err();
        assert!(err.to_string().contains("noextension"), "{err}");
    }

    #[test]
    fn a_missing_file_is_an_io_error_naming_it() {
        let err = read_points(Path::new("/nonexistent/dir/scan.xyz")).unwrap_err();
        assert!(matches!(err, ReadError::Io { .. }), "{err:?}");
        assert!(
            err.to_string().contains("/nonexistent/dir/scan.xyz"),
            "{err}"
        );
        assert!(std::error::Error::source(&err).is_some());
        let err = read_points(Path::new("/nonexistent/dir/scan.laz")).unwrap_err();
        assert!(matches!(err, ReadError::Io { .. }), "{err:?}");
    }

    #[test]
    fn validation_names_the_point() {
        let points = [DVec3::ONE, DVec3::new(0.0, f64::INFINITY, 0.0)];
        let err = validate(Path::new("p.ply"), &points).unwrap_err();
        assert!(
            matches!(
                err,
                ReadError::NonFinite {
                    index: 1,
                    line: None,
                    ..
                }
            ),
            "{err:?}"
        );
        assert!(matches!(
            validate(Path::new("p.ply"), &[]),
            Err(ReadError::NoPoints { .. })
        ));
    }

    #[test]
    fn a_panicking_parser_becomes_an_error() {
        let err = guard::<()>(Path::new("x.ply"), "ply-rs", || panic!("boom")).unwrap_err();
        assert!(
            matches!(err, ReadError::ParserPanicked { ref message, .. } if message == "boom"),
            "{err:?}"
        );
    }
}
