//! Point clouds in: read a scan from a text, PLY, LAS or LAZ file, check it, and recentre it
//! exactly.
//!
//! [`read_points`] picks the reader by the file's extension and returns the coordinates exactly
//! as the file states them: text is parsed by the correctly rounded standard parser, PLY floats
//! are widened to `f64` exactly, and LAS/LAZ integers are scaled as the `las` crate does
//! (`x * scale + offset`). [`read_points_from`] does the same for bytes in memory.
//!
//! Every cloud is validated at the door (`validate.rs`): every coordinate finite and within
//! [`MIN_COORDINATE`]..[`MAX_COORDINATE`] in magnitude (or zero), where the exact predicates are
//! safe; at least four distinct points; not all collinear or coplanar (decided exactly). The file's
//! content must match its extension: a LAS file named `.xyz`, a PLY named `.las`, binary data
//! named `.txt` are errors that say what the content looks like.
//!
//! [`recentre`] then moves the cloud near the origin by a shift for which every subtraction is
//! exact, so the recentred cloud has the same triangulation as the cloud as read.
//!
//! Errors are one type, [`ReadError`], that always names the file and, where it applies, the
//! 1-based line or the 0-based point index.

mod error;
pub mod ids;
mod las;
mod ply;
mod range;
mod recentre;
mod spread;
mod text;
mod validate;

use std::cell::Cell;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use glam::DVec3;

pub use error::{LineProblem, ReadError};
pub use range::{MAX_COORDINATE, MIN_COORDINATE};
pub use recentre::{recentre, Recentred};
pub use spread::{Spread, MIN_SPREAD, MIN_SPREAD_ULPS};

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

    /// The format's name in messages.
    pub fn describe(self) -> &'static str {
        match self {
            Format::Text => "text",
            Format::Ply => "PLY",
            Format::Las => "LAS",
            Format::Laz => "LAZ",
        }
    }
}

/// A point cloud as read from a file.
#[derive(Debug, Clone, PartialEq)]
pub struct Cloud {
    /// The points, in file order, with coordinates exactly as the file states them.
    pub points: Vec<DVec3>,
    /// Each point's classification, for the formats that have one (LAS and LAZ): the ASPRS class
    /// number (2 ground, 7 and 18 noise), without the legacy point formats' flag bits.
    pub classes: Option<Vec<u8>>,
    /// The format the file was read as. For `.las` and `.laz` files this is what the header says
    /// (a compressed file named `.las` reads as [`Format::Laz`]).
    pub format: Format,
    /// The file the points came from (for [`read_points_from`], the name it was given).
    pub source: PathBuf,
    /// The bytes of the file its reader held in memory at once: the whole file for text and
    /// PLY, none beyond the points for LAS and LAZ (read in batches from a file). The memory
    /// limit counts them ([`crate::limits::Limits::check`]).
    pub held_bytes: u64,
    /// The coordinate reference system a LAS or LAZ header names, as `EPSG:N` (from its GeoTIFF
    /// keys or its WKT); `None` for the other formats.
    pub crs: Option<String>,
}

/// Reads the points of a file, choosing the reader by its extension (case-insensitive):
/// `.xyz`, `.txt`, `.csv`, `.asc` (text), `.ply`, `.las`, `.laz`.
///
/// Text files hold one point per line, x y z first, separated by blanks, commas or semicolons;
/// a first line that holds no number is a header; blank lines and lines starting with `#` or
/// `//` are skipped; columns after z are ignored; a header-like line after the data is an error.
/// PLY files need a `vertex` element with float or double properties x, y, z. LAS and LAZ are
/// read with the `las` crate (a compressed file named `.las` is read as LAZ and vice versa).
///
/// # Errors
///
/// A [`ReadError`] naming the file, and the line or point where one applies: an unknown
/// extension, a directory, an empty file, content of another format than the extension says, an
/// I/O error, a malformed line or header, a body that disagrees with its header's counts, a
/// non-finite or out-of-range coordinate, no points at all, fewer than four distinct points, or
/// all points on one line or plane.
pub fn read_points(path: &Path) -> Result<Cloud, ReadError> {
    read_checked(path, true, None).map(|(cloud, _)| cloud)
}

/// [`read_points`] for files that hold several trees or one small one (the forest's inputs):
/// every check but the whole cloud's shape, so a file of fewer than four distinct points, or of
/// points on one plane, is read; each tree's own crown decides.
///
/// # Errors
///
/// As [`read_points`], but for the cloud's shape.
pub fn read_points_any_shape(path: &Path) -> Result<Cloud, ReadError> {
    read_checked(path, false, None).map(|(cloud, _)| cloud)
}

/// Reads a segmented plot: its points as [`read_points_any_shape`] reads them, and its tree ids
/// from the attribute `tree_id` (or the first of [`ids::USUAL_NAMES`] the file has), from one
/// read of the file (a LAS or LAZ file is decoded once for both). The ids' error, if any, is the
/// second value: the points were read.
///
/// # Errors
///
/// As [`read_points_any_shape`].
pub fn read_points_and_ids(
    path: &Path,
    tree_id: Option<&str>,
) -> Result<(Cloud, Result<ids::TreeIds, ids::IdError>), ReadError> {
    let (cloud, ids) = read_checked(path, false, Some(tree_id))?;
    // Every reader gives the ids it is asked for; none would be an attribute not found.
    let ids = ids.unwrap_or_else(|| {
        Err(ids::IdError::NoAttribute {
            path: path.to_path_buf(),
            name: tree_id.map(str::to_string),
            available: Vec::new(),
        })
    });
    Ok((cloud, ids))
}

/// The readers' checks on points from elsewhere (a caller's array): not empty, every coordinate
/// finite and in range, and with `whole`, four distinct points spanning 3D, as [`read_points`]
/// checks a file's. `name` stands for the file in the messages.
///
/// # Errors
///
/// The [`ReadError`] a reader would give for a file holding these points.
///
/// ```
/// use crownshape::{points::check_points, DVec3};
/// let name = std::path::Path::new("array");
/// let mut cube: Vec<DVec3> = (0..8)
///     .map(|i| DVec3::new((i & 1) as f64, (i >> 1 & 1) as f64, (i >> 2) as f64))
///     .collect();
/// assert!(check_points(name, &cube, true).is_ok());
/// assert!(check_points(name, &cube[..3], true).is_err()); // too few for a crown
/// assert!(check_points(name, &cube[..3], false).is_ok()); // but fine as a forest's points
/// cube[3].y = f64::NAN;
/// let e = check_points(name, &cube, false).unwrap_err().to_string();
/// assert!(e.starts_with("array: ") && e.contains("NaN"), "{e}");
/// ```
pub fn check_points(name: &Path, points: &[DVec3], whole: bool) -> Result<(), ReadError> {
    if whole {
        validate::validate(name, points)
    } else {
        validate::validate_coordinates(name, points)
    }
}

/// A LAZ file's point count, CRS and tree ids, read without decoding its coordinates where its
/// format allows (LAS 1.4's layered point formats); `None` where it does not, or for other
/// formats: then read the file whole. For the forest's index pass, which reads every tile again
/// afterwards.
///
/// # Errors
/// As [`read_points_and_ids`], for what is read.
#[allow(clippy::type_complexity)]
pub(crate) fn read_ids_only(
    path: &Path,
    tree_id: Option<&str>,
) -> Result<Option<(usize, Option<String>, Result<ids::TreeIds, ids::IdError>)>, ReadError> {
    if !matches!(format_of(path)?, Format::Las | Format::Laz) {
        return Ok(None);
    }
    Ok(las::read_laz_ids(path, tree_id)?.map(|r| (r.points, r.crs, r.ids)))
}

/// The tree ids a read gives beside the points, when asked for.
type WithIds = Option<Result<ids::TreeIds, ids::IdError>>;

/// The points of `path` and, with `tree_ids` `Some(name)`, its tree ids read from the same
/// bytes or decoded batches; with `whole_cloud`, the checks of a single crown's cloud.
fn read_checked(
    path: &Path,
    whole_cloud: bool,
    tree_ids: Option<Option<&str>>,
) -> Result<(Cloud, WithIds), ReadError> {
    let format = format_of(path)?;
    let metadata = std::fs::metadata(path).map_err(|e| ReadError::io(path, e))?;
    if metadata.is_dir() {
        return Err(ReadError::IsDirectory {
            path: path.to_path_buf(),
        });
    }
    let (points, classes, format, held_bytes, ids, crs) = match format {
        Format::Text | Format::Ply => {
            let bytes = read_bytes(path)?;
            let (points, classes, format) = parse_bytes(path, &bytes, format)?;
            let ids = tree_ids.map(|name| ids::ids_from_bytes(path, &bytes, format, name));
            (points, classes, format, bytes.len() as u64, ids, None)
        }
        Format::Las | Format::Laz => {
            let mut file = std::fs::File::open(path).map_err(|e| ReadError::io(path, e))?;
            let mut head = [0u8; 4];
            let n = read_prefix(&mut file, &mut head).map_err(|e| ReadError::io(path, e))?;
            check_content(path, &head[..n], format)?;
            let len = file.metadata().map_err(|e| ReadError::io(path, e))?.len();
            let las = las::read_las(path, std::io::BufReader::new(file), len, tree_ids)?;
            (
                las.points,
                Some(las.classes),
                las.format,
                0,
                las.ids,
                las.crs,
            )
        }
    };
    if whole_cloud {
        validate::validate(path, &points)?;
    } else {
        validate::validate_coordinates(path, &points)?;
    }
    let cloud = Cloud {
        points,
        classes,
        format,
        source: path.to_path_buf(),
        held_bytes,
        crs,
    };
    Ok((cloud, ids))
}

/// Reads the points of a file's contents already in memory, as [`read_points`] reads a file of
/// format `format`. `name` is only used in errors (it is the file the bytes came from, or any
/// label); every check of [`read_points`] but the file system's applies.
///
/// # Errors
///
/// As [`read_points`].
pub fn read_points_from(bytes: &[u8], format: Format, name: &Path) -> Result<Cloud, ReadError> {
    let (points, classes, format) = parse_bytes(name, bytes, format)?;
    validate::validate(name, &points)?;
    Ok(Cloud {
        points,
        classes,
        format,
        source: name.to_path_buf(),
        held_bytes: bytes.len() as u64,
        crs: None,
    })
}

fn format_of(path: &Path) -> Result<Format, ReadError> {
    Format::from_path(path).ok_or_else(|| ReadError::UnsupportedExtension {
        path: path.to_path_buf(),
        extension: path
            .extension()
            .map(|ext| ext.to_string_lossy().into_owned()),
    })
}

/// Points, their classes where the format has them, and the format read.
type Parsed = (Vec<DVec3>, Option<Vec<u8>>, Format);

fn parse_bytes(path: &Path, bytes: &[u8], format: Format) -> Result<Parsed, ReadError> {
    check_content(path, bytes, format)?;
    match format {
        Format::Text => Ok((text::parse_text(path, bytes)?, None, Format::Text)),
        Format::Ply => Ok((ply::parse_ply(path, bytes)?, None, Format::Ply)),
        Format::Las | Format::Laz => {
            let len = bytes.len() as u64;
            let las = las::read_las(path, std::io::Cursor::new(bytes.to_vec()), len, None)?;
            Ok((las.points, Some(las.classes), las.format))
        }
    }
}

/// Fills `buf` from the start of `read` as far as the file goes; returns how many bytes it holds.
fn read_prefix(read: &mut impl std::io::Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut filled = 0;
    while filled < buf.len() {
        match read.read(&mut buf[filled..]) {
            Ok(0) => break,
            Ok(n) => filled += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(filled)
}

fn read_bytes(path: &Path) -> Result<Vec<u8>, ReadError> {
    std::fs::read(path).map_err(|e| ReadError::io(path, e))
}

/// What the first bytes of a file say it is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Content {
    Las,
    Ply,
    /// Holds a NUL byte (at this offset) early on: no text format does.
    Binary(usize),
    /// Anything else: possibly text.
    Other,
}

/// How far into a file [`sniff`] looks for a NUL byte.
const SNIFF_LEN: usize = 4096;

fn sniff(bytes: &[u8]) -> Content {
    if bytes.starts_with(b"LASF") {
        Content::Las
    } else if bytes.starts_with(b"ply\n") || bytes.starts_with(b"ply\r") {
        Content::Ply
    } else if let Some(at) = bytes.iter().take(SNIFF_LEN).position(|&b| b == 0) {
        Content::Binary(at)
    } else {
        Content::Other
    }
}

/// An empty file, or content that is plainly of another format than `format`, is an error.
fn check_content(path: &Path, bytes: &[u8], format: Format) -> Result<(), ReadError> {
    if bytes.is_empty() {
        return Err(ReadError::Empty {
            path: path.to_path_buf(),
        });
    }
    let content = sniff(bytes);
    let found = match (format, content) {
        (Format::Text, Content::Las) | (Format::Ply, Content::Las) => {
            "is a LAS file (it starts with 'LASF'); rename it to .las or .laz".to_string()
        }
        (Format::Text, Content::Ply) | (Format::Las | Format::Laz, Content::Ply) => {
            "is a PLY file (it starts with 'ply'); rename it to .ply".to_string()
        }
        (Format::Text, Content::Binary(at)) => {
            format!("is binary data (a NUL byte at byte {at}), not text")
        }
        (Format::Ply, Content::Binary(_) | Content::Other) => {
            "is not PLY: it does not start with the line 'ply'".to_string()
        }
        (Format::Las | Format::Laz, Content::Binary(_) | Content::Other) => {
            "is not LAS/LAZ: it does not start with the signature 'LASF'".to_string()
        }
        // The content the extension promises.
        (Format::Text, Content::Other)
        | (Format::Ply, Content::Ply)
        | (Format::Las | Format::Laz, Content::Las) => return Ok(()),
    };
    Err(ReadError::FormatMismatch {
        path: path.to_path_buf(),
        expected: format,
        found,
    })
}

thread_local! {
    /// Set while [`guard`] runs a third-party parser on this thread.
    static IN_GUARD: Cell<bool> = const { Cell::new(false) };
}

/// Installs (once per process) a panic hook that stays silent for panics inside the third-party
/// parsers that the readers guard (they become [`ReadError::ParserPanicked`]) and hands every
/// other panic to the hook that was installed before, so real bugs are still reported in full.
///
/// A program calls this at start-up; without it the default hook prints a guarded parser's panic
/// message on stderr before the reader returns its clean error.
pub fn quiet_parser_panics() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !IN_GUARD.with(Cell::get) {
                previous(info);
            }
        }));
    });
}

/// Runs a third-party parser, turning a panic inside it into [`ReadError::ParserPanicked`].
///
/// The readers check the inputs known to make `ply-rs`, `las` or `laz` panic before calling them;
/// this is the backstop for the ones nobody has found yet, so that a bad file is an error and
/// not a crash. (The default panic hook still prints the panic to stderr; see
/// [`quiet_parser_panics`].)
fn guard<T>(
    path: &Path,
    library: &'static str,
    parse: impl FnOnce() -> Result<T, ReadError>,
) -> Result<T, ReadError> {
    let outer = IN_GUARD.with(|g| g.replace(true));
    let result = catch_unwind(AssertUnwindSafe(parse));
    IN_GUARD.with(|g| g.set(outer));
    result.unwrap_or_else(|payload| {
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
        let err = validate::validate(Path::new("p.ply"), &points).unwrap_err();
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
            validate::validate(Path::new("p.ply"), &[]),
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
