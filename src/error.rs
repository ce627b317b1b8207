//! The crate's one error type: what [`crate::read_points`], [`crate::reconstruct`] and
//! [`crate::Crown::write`] can fail with, each variant carrying the typed error of the stage
//! that failed.
#![warn(missing_docs)]

use crate::alpha_search::NoValidAlpha;
use crate::limits::ResourceError;
use crate::output::WriteError;
use crate::params::ParamsError;
use crate::points::ReadError;
use crate::selection::SelectionReport;
use crate::triangulation::TriangulationError;

/// Why a reconstruction failed. Every message names the file, line, point or value concerned;
/// the variants carry the detail as typed fields (match on them rather than on the text).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The input could not be read: a missing or unreadable file, a malformed line, a bad or
    /// out-of-range coordinate, fewer than four distinct points, all points on a plane.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// The points have no 3D triangulation (too few distinct points, all coplanar or
    /// collinear), or the backend failed or is not in this build
    /// ([`TriangulationError::Backend`], [`TriangulationError::BackendUnavailable`]).
    #[error(transparent)]
    Triangulation(#[from] TriangulationError),
    /// The cloud is over a limit of [`crate::Params::limits`] (points or estimated memory).
    #[error(transparent)]
    Limit(#[from] ResourceError),
    /// No alpha meets the criterion (the global method; the local one always ends valid).
    #[error(transparent)]
    NoValidAlpha(#[from] NoValidAlpha),
    /// A result could not be written (unknown extension, unwritable folder, I/O error); an
    /// existing file at the target is left as it was.
    #[error(transparent)]
    Write(#[from] WriteError),
    /// The parameters cannot be run ([`crate::Params::validate`]).
    #[error(transparent)]
    Params(#[from] ParamsError),
    /// The point selection left too few points for a crown.
    #[error(transparent)]
    Selection(Box<SelectionError>),
    /// [`crate::Params::cancel`] was raised before the crown was done.
    #[error("cancelled before the crown was done")]
    Cancelled,
}

impl From<SelectionError> for Error {
    fn from(e: SelectionError) -> Self {
        Error::Selection(Box::new(e))
    }
}

/// The point selection ([`crate::Params::selection`]) left fewer than four points.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}the point selection left {} of {} points, too few for a crown ({}); \
         loosen the selection (its classes, height range, outlier removal or crown base)",
        file.as_ref().map(|p| format!("{}: ", p.display())).unwrap_or_default(),
        report.points_used, report.points_in, describe(report))]
pub struct SelectionError {
    /// The file the points came from, if known.
    pub file: Option<std::path::PathBuf>,
    /// What the selection dropped.
    pub report: SelectionReport,
}

fn describe(r: &SelectionReport) -> String {
    let parts = r.left_out();
    if parts.is_empty() {
        "the input has too few".to_string()
    } else {
        format!("left out: {}", parts.join(", "))
    }
}

impl Error {
    /// Whether the error lies in what the caller gave (the input, the parameters, the output
    /// path) rather than in a limit, the backend or the search.
    pub fn is_bad_input(&self) -> bool {
        match self {
            Error::Read(_) | Error::Write(_) | Error::Params(_) | Error::Selection(_) => true,
            Error::Triangulation(t) => t.is_bad_input(),
            Error::Limit(_) | Error::NoValidAlpha(_) | Error::Cancelled => false,
        }
    }
}
