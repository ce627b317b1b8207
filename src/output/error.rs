//! The one error type of the writers: every variant names the target path and what went wrong.

use std::io;
use std::path::PathBuf;

use glam::DVec3;

/// Why a file could not be written.
///
/// Every variant carries the target `path`; variants caused by an I/O error keep it as their
/// [`source`](std::error::Error::source), so `{:#}` (anyhow) prints the whole chain. When any of
/// these is returned, an existing file at `path` is untouched and no temporary file is left behind.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WriteError {
    /// The extension of `path` names no format this writer supports.
    #[error(
        "cannot write {}: unsupported extension {}; supported: {supported}",
        path.display(),
        match extension { Some(e) => format!("`.{e}`"), None => "(none)".to_owned() }
    )]
    UnsupportedFormat {
        /// The target.
        path: PathBuf,
        /// The extension found, if any (lossily converted to UTF-8).
        extension: Option<String>,
        /// The supported extensions, e.g. `".ply, .obj, .off"`.
        supported: &'static str,
    },

    /// `path` ends in no file name (`/`, `..`, an empty path).
    #[error("cannot write {}: the path has no file name", path.display())]
    NoFileName {
        /// The target.
        path: PathBuf,
    },

    /// `path` is an existing directory, or ends in a path separator.
    #[error("cannot write {}: it is a directory", path.display())]
    IsDirectory {
        /// The target.
        path: PathBuf,
    },

    /// The directory that would hold `path` does not exist.
    #[error("cannot write {}: directory {} does not exist", path.display(), parent.display())]
    MissingParent {
        /// The target.
        path: PathBuf,
        /// Its parent directory.
        parent: PathBuf,
    },

    /// The parent of `path` exists but is not a directory.
    #[error("cannot write {}: {} is not a directory", path.display(), parent.display())]
    ParentNotDirectory {
        /// The target.
        path: PathBuf,
        /// Its parent.
        parent: PathBuf,
    },

    /// The temporary file beside `path` could not be created.
    #[error("cannot write {}: cannot create temporary file {}", path.display(), temp.display())]
    CreateTemp {
        /// The target.
        path: PathBuf,
        /// The temporary file last tried.
        temp: PathBuf,
        /// The underlying error.
        #[source]
        source: io::Error,
    },

    /// Producing or writing the contents failed (the closure's own error, or the disk's).
    #[error("cannot write {}: writing temporary file {} failed", path.display(), temp.display())]
    Write {
        /// The target.
        path: PathBuf,
        /// The temporary file (already removed).
        temp: PathBuf,
        /// The underlying error.
        #[source]
        source: io::Error,
    },

    /// Flushing the temporary file to disk (`fsync`) failed.
    #[error("cannot write {}: syncing temporary file {} to disk failed", path.display(), temp.display())]
    Sync {
        /// The target.
        path: PathBuf,
        /// The temporary file (already removed).
        temp: PathBuf,
        /// The underlying error.
        #[source]
        source: io::Error,
    },

    /// Renaming the finished temporary file over `path` failed.
    #[error("cannot write {}: renaming temporary file {} over it failed", path.display(), temp.display())]
    Rename {
        /// The target.
        path: PathBuf,
        /// The temporary file (already removed).
        temp: PathBuf,
        /// The underlying error.
        #[source]
        source: io::Error,
    },

    /// A vertex (or point) has a NaN or infinite coordinate, which the text formats cannot carry.
    #[error("cannot write {}: vertex {index} has a non-finite coordinate {position}", path.display())]
    NonFiniteVertex {
        /// The target.
        path: PathBuf,
        /// Index of the offending vertex or point.
        index: usize,
        /// Its coordinates.
        position: DVec3,
    },

    /// A face has a NaN or infinite `alpha` value, which PLY readers cannot all parse.
    #[error("cannot write {}: face {face} has a non-finite alpha {value}", path.display())]
    NonFiniteAlpha {
        /// The target.
        path: PathBuf,
        /// Index of the offending face.
        face: usize,
        /// Its value.
        value: f64,
    },

    /// A face refers to a vertex the mesh does not have.
    #[error(
        "cannot write {}: face {face} refers to vertex {vertex}, but the mesh has {num_vertices} vertices",
        path.display()
    )]
    FaceIndexOutOfRange {
        /// The target.
        path: PathBuf,
        /// Index of the offending face.
        face: usize,
        /// The vertex index it holds.
        vertex: u32,
        /// Number of vertices in the mesh.
        num_vertices: usize,
    },

    /// `Mesh::face_alpha` does not hold exactly one value per face.
    #[error(
        "cannot write {}: face_alpha has {alphas} values for {faces} faces",
        path.display()
    )]
    AlphaLengthMismatch {
        /// The target.
        path: PathBuf,
        /// Number of faces.
        faces: usize,
        /// Number of alpha values.
        alphas: usize,
    },

    /// More vertices than a PLY `int` vertex index can address.
    #[error(
        "cannot write {}: {count} vertices exceed the PLY `int` index limit {}",
        path.display(),
        i32::MAX
    )]
    TooManyVertices {
        /// The target.
        path: PathBuf,
        /// Number of vertices.
        count: usize,
    },
}
