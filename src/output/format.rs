//! Which file format a path asks for, by its extension, and the options shared by the writers.

use std::path::Path;

use super::error::WriteError;
use crate::appearance::Look;

/// A mesh file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MeshFormat {
    /// Stanford PLY (`.ply`): binary little-endian or ASCII, `double` coordinates, optional
    /// per-face `alpha`.
    Ply,
    /// Wavefront OBJ (`.obj`): `v x y z` and 1-based `f a b c` lines.
    Obj,
    /// Object File Format (`.off`).
    Off,
    /// Binary glTF 2.0 (`.glb`): one file, `float` positions relative to the node's translation,
    /// normals, a material; per-face colours and alphas where coloured by value.
    Glb,
    /// glTF 2.0 as JSON (`.gltf`) with its buffer in a `.bin` beside it.
    Gltf,
}

/// The mesh extensions, as listed in [`WriteError::UnsupportedFormat`].
const MESH_EXTENSIONS: &str = ".ply, .obj, .off, .glb, .gltf";

impl MeshFormat {
    /// The format named by the extension of `path`, compared case-insensitively.
    ///
    /// # Errors
    /// [`WriteError::UnsupportedFormat`] listing the supported extensions.
    pub fn from_path(path: &Path) -> Result<MeshFormat, WriteError> {
        match extension_of(path) {
            Some(e) if e.eq_ignore_ascii_case("ply") => Ok(MeshFormat::Ply),
            Some(e) if e.eq_ignore_ascii_case("obj") => Ok(MeshFormat::Obj),
            Some(e) if e.eq_ignore_ascii_case("off") => Ok(MeshFormat::Off),
            Some(e) if e.eq_ignore_ascii_case("glb") => Ok(MeshFormat::Glb),
            Some(e) if e.eq_ignore_ascii_case("gltf") => Ok(MeshFormat::Gltf),
            _ => Err(unsupported(path, MESH_EXTENSIONS)),
        }
    }

    /// The usual extension, without the dot.
    pub const fn extension(self) -> &'static str {
        match self {
            MeshFormat::Ply => "ply",
            MeshFormat::Obj => "obj",
            MeshFormat::Off => "off",
            MeshFormat::Glb => "glb",
            MeshFormat::Gltf => "gltf",
        }
    }
}

/// A point cloud file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PointFormat {
    /// `x y z` per line, space separated (`.xyz`, `.txt`, `.asc`).
    Xyz,
    /// A header line `x,y,z`, then `x,y,z` per line (`.csv`).
    Csv,
    /// PLY with a vertex element only (`.ply`).
    Ply,
}

/// The point extensions, as listed in [`WriteError::UnsupportedFormat`].
const POINT_EXTENSIONS: &str = ".xyz, .txt, .asc, .csv, .ply";

impl PointFormat {
    /// The format named by the extension of `path`, compared case-insensitively.
    ///
    /// # Errors
    /// [`WriteError::UnsupportedFormat`] listing the supported extensions.
    pub fn from_path(path: &Path) -> Result<PointFormat, WriteError> {
        match extension_of(path) {
            Some(e)
                if ["xyz", "txt", "asc"]
                    .iter()
                    .any(|x| e.eq_ignore_ascii_case(x)) =>
            {
                Ok(PointFormat::Xyz)
            }
            Some(e) if e.eq_ignore_ascii_case("csv") => Ok(PointFormat::Csv),
            Some(e) if e.eq_ignore_ascii_case("ply") => Ok(PointFormat::Ply),
            _ => Err(unsupported(path, POINT_EXTENSIONS)),
        }
    }
}

/// Options for the writers.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WriteOptions {
    /// Write PLY as ASCII instead of binary little-endian. Ignored by the text-only formats.
    pub ascii: bool,
    /// Rename the finished file into place without first flushing it to disk: still never
    /// half-written for any reader, nor after the program is killed, but not guaranteed to
    /// survive a crash of the machine. For runs that write many small files (the forest's trees).
    pub no_sync: bool,
    /// The colour and opacity of the formats that carry a look (glTF).
    pub look: Look,
}

impl WriteOptions {
    /// Options with PLY as ASCII (`true`) or binary, flushed to disk.
    pub fn ascii(ascii: bool) -> WriteOptions {
        WriteOptions {
            ascii,
            ..WriteOptions::default()
        }
    }
}

fn extension_of(path: &Path) -> Option<&str> {
    path.extension().and_then(|e| e.to_str())
}

fn unsupported(path: &Path, supported: &'static str) -> WriteError {
    WriteError::UnsupportedFormat {
        path: path.to_path_buf(),
        extension: path.extension().map(|e| e.to_string_lossy().into_owned()),
        supported,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mesh_format_by_extension_ignoring_case() {
        for (name, want) in [
            ("a.ply", MeshFormat::Ply),
            ("dir.v2/B.PLY", MeshFormat::Ply),
            ("c.Obj", MeshFormat::Obj),
            ("d.off", MeshFormat::Off),
            ("e.tar.OFF", MeshFormat::Off),
            ("f.glb", MeshFormat::Glb),
            ("g.GLTF", MeshFormat::Gltf),
        ] {
            assert_eq!(MeshFormat::from_path(Path::new(name)).expect(name), want);
            assert!(name.to_ascii_lowercase().ends_with(want.extension()));
        }
    }

    #[test]
    fn unsupported_mesh_extension_lists_the_supported_ones() {
        for name in ["mesh.stl", "mesh", ".ply", "mesh.ply.bak", "mesh.xyz"] {
            let err = MeshFormat::from_path(Path::new(name)).expect_err(name);
            assert!(
                matches!(err, WriteError::UnsupportedFormat { .. }),
                "{err:?}"
            );
            let msg = err.to_string();
            assert!(msg.contains(name), "{msg}");
            assert!(msg.contains(".ply, .obj, .off"), "{msg}");
        }
        let msg = MeshFormat::from_path(Path::new("m.stl"))
            .expect_err("stl")
            .to_string();
        assert!(msg.contains("`.stl`"), "{msg}");
        let msg = MeshFormat::from_path(Path::new("m"))
            .expect_err("none")
            .to_string();
        assert!(msg.contains("(none)"), "{msg}");
    }

    #[test]
    fn point_format_by_extension_ignoring_case() {
        for (name, want) in [
            ("p.xyz", PointFormat::Xyz),
            ("p.TXT", PointFormat::Xyz),
            ("p.asc", PointFormat::Xyz),
            ("p.Csv", PointFormat::Csv),
            ("p.ply", PointFormat::Ply),
        ] {
            assert_eq!(PointFormat::from_path(Path::new(name)).expect(name), want);
        }
        let err = PointFormat::from_path(Path::new("p.las")).expect_err("las");
        assert!(
            err.to_string().contains(".xyz, .txt, .asc, .csv, .ply"),
            "{err}"
        );
    }
}
