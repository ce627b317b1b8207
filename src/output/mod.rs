//! Writing results: triangle meshes (PLY, OBJ, OFF, glTF), point clouds (xyz, CSV, PLY). The JSON
//! report is [`crate::report`]'s.
//!
//! Every file is written atomically through [`write_atomically`]: into a temporary file beside the
//! target, synced, then renamed over it, so a failed or interrupted run never leaves a torn file or
//! clobbers an old one. The format follows the extension ([`MeshFormat::from_path`],
//! [`PointFormat::from_path`]).
//!
//! Coordinates are written exactly as they are held: binary PLY stores `double`s (georeferenced
//! coordinates near 1e6 m would lose centimetres as `float`), and the text formats use the shortest
//! decimal that parses back to the same `f64`. Writers stream through a reusable buffer, with no
//! allocation per vertex or face.

mod atomic;
mod encode;
mod error;
mod format;
mod gltf;
mod mesh;
mod points;
mod read;

pub use crate::boundary::Mesh;
pub use atomic::{check_target, remove_temp_files_then, same_file, write_atomically, write_json};
pub use error::WriteError;
pub use format::{MeshFormat, PointFormat, WriteOptions};
pub use gltf::{write_gltf, GltfNode, GltfScene};
pub use mesh::{encode_mesh, write_mesh};
pub use points::write_points;
pub use read::{read_mesh, MeshReadError};
