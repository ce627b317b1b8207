//! The triangle mesh handed to the writers, and the PLY, OBJ and OFF mesh writers.

use std::io::{self, Write};
use std::path::Path;

use super::atomic::write_atomically_with;
use super::encode::{
    first_non_finite, push_f64, push_ply_header, push_uint, push_xyz_line, write_ply_vertices,
    Chunked, PlyFaces,
};
use super::error::WriteError;
use super::format::{MeshFormat, WriteOptions};
use super::gltf::{encode_glb, write_gltf};
use crate::boundary::Mesh;

/// Writes `mesh` to `path` atomically, in the format its extension names ([`MeshFormat::from_path`]).
///
/// Coordinates are written exactly: as `double` in binary PLY, and in the text formats as the
/// shortest decimal that parses back to the same `f64`. The mesh is checked before any file is
/// created.
///
/// # Errors
/// [`WriteError::UnsupportedFormat`]; the target checks of [`check_target`](super::check_target)
/// (made by the atomic write itself);
/// [`WriteError::AlphaLengthMismatch`], [`WriteError::NonFiniteVertex`],
/// [`WriteError::NonFiniteAlpha`], [`WriteError::FaceIndexOutOfRange`] or (PLY) [`WriteError::TooManyVertices`] for a mesh that
/// cannot be written faithfully; the I/O errors of [`write_atomically`](super::write_atomically).
pub fn write_mesh(path: &Path, mesh: &Mesh, opts: &WriteOptions) -> Result<(), WriteError> {
    let format = MeshFormat::from_path(path)?;
    check_mesh(path, mesh, format)?;
    let sync = !opts.no_sync;
    if format == MeshFormat::Gltf {
        // Two files: the document and its buffer (the scene checks both targets before either
        // is written).
        return write_gltf(path, mesh, opts.look, sync);
    }
    // One file: the atomic write makes the target checks itself (one look at the target, the
    // parent only if the temporary file cannot be made), which a forest pays per tree.
    write_atomically_with(path, sync, |w| encode(w, mesh, format, opts, path))
}

/// Encodes `mesh` in `format` into any writer, without the file handling of [`write_mesh`] (for
/// streaming, tests and fuzzing). `name` is only used in errors.
///
/// # Errors
/// The mesh checks of [`write_mesh`] (as [`WriteError`]s naming `name`), and the writer's I/O
/// error as [`WriteError::Write`].
pub fn encode_mesh(
    w: &mut dyn Write,
    mesh: &Mesh,
    format: MeshFormat,
    opts: &WriteOptions,
    name: &Path,
) -> Result<(), WriteError> {
    check_mesh(name, mesh, format)?;
    encode(w, mesh, format, opts, name).map_err(|source| WriteError::Write {
        path: name.to_path_buf(),
        temp: name.to_path_buf(),
        source,
    })
}

/// `mesh` in `format` (glTF in its one-stream, binary form), named `name` where the format keeps
/// a name.
fn encode(
    w: &mut dyn Write,
    mesh: &Mesh,
    format: MeshFormat,
    opts: &WriteOptions,
    name: &Path,
) -> io::Result<()> {
    match format {
        MeshFormat::Ply => encode_ply(w, mesh, opts.ascii),
        MeshFormat::Obj => encode_obj(w, mesh),
        MeshFormat::Off => encode_off(w, mesh),
        MeshFormat::Glb | MeshFormat::Gltf => encode_glb(w, mesh, opts.look, name),
    }
}

/// Refuses a mesh the file would misrepresent.
fn check_mesh(path: &Path, mesh: &Mesh, format: MeshFormat) -> Result<(), WriteError> {
    let nv = mesh.vertices.len();
    if let Some(alpha) = &mesh.face_alpha {
        if alpha.len() != mesh.faces.len() {
            return Err(WriteError::AlphaLengthMismatch {
                path: path.to_path_buf(),
                faces: mesh.faces.len(),
                alphas: alpha.len(),
            });
        }
        if let Some(face) = alpha.iter().position(|a| !a.is_finite()) {
            return Err(WriteError::NonFiniteAlpha {
                path: path.to_path_buf(),
                face,
                value: alpha[face],
            });
        }
    }
    if format == MeshFormat::Ply && nv > i32::MAX as usize {
        return Err(WriteError::TooManyVertices {
            path: path.to_path_buf(),
            count: nv,
        });
    }
    if let Some(index) = first_non_finite(&mesh.vertices) {
        return Err(WriteError::NonFiniteVertex {
            path: path.to_path_buf(),
            index,
            position: mesh.vertices[index],
        });
    }
    let bad_face = mesh
        .faces
        .iter()
        .enumerate()
        .find_map(|(f, face)| face.iter().find(|&&v| v as usize >= nv).map(|&v| (f, v)));
    if let Some((face, vertex)) = bad_face {
        return Err(WriteError::FaceIndexOutOfRange {
            path: path.to_path_buf(),
            face,
            vertex,
            num_vertices: nv,
        });
    }
    Ok(())
}

/// PLY: `double` vertices, `list uchar int` faces, optional `double alpha` per face.
///
/// Expects a mesh that passed [`check_mesh`] (indices below `i32::MAX`).
fn encode_ply<W: Write + ?Sized>(w: &mut W, mesh: &Mesh, ascii: bool) -> io::Result<()> {
    let mut out = Chunked::new(w);
    let alpha = mesh.face_alpha.as_deref();
    push_ply_header(
        out.buf(),
        ascii,
        mesh.vertices.len(),
        Some(PlyFaces {
            count: mesh.faces.len(),
            alpha: alpha.is_some(),
        }),
    );
    write_ply_vertices(&mut out, ascii, &mesh.vertices)?;
    for (i, face) in mesh.faces.iter().enumerate() {
        let a = alpha.and_then(|a| a.get(i).copied());
        let buf = out.buf();
        if ascii {
            buf.push(b'3');
            for &v in face {
                buf.push(b' ');
                push_uint(buf, u64::from(v));
            }
            if let Some(a) = a {
                buf.push(b' ');
                push_f64(buf, a)?;
            }
            buf.push(b'\n');
        } else {
            buf.push(3);
            for &v in face {
                // v < 2^31, so its u32 bytes are those of the same i32.
                buf.extend_from_slice(&v.to_le_bytes());
            }
            if let Some(a) = a {
                buf.extend_from_slice(&a.to_le_bytes());
            }
        }
        out.end_record()?;
    }
    out.finish()
}

/// OBJ: a comment, `v x y z` lines, then `f a b c` with 1-based indices.
fn encode_obj<W: Write + ?Sized>(w: &mut W, mesh: &Mesh) -> io::Result<()> {
    let mut out = Chunked::new(w);
    out.buf().extend_from_slice(b"# generated by crownshape\n");
    for &p in &mesh.vertices {
        let buf = out.buf();
        buf.extend_from_slice(b"v ");
        push_xyz_line(buf, p, b' ')?;
        out.end_record()?;
    }
    for face in &mesh.faces {
        let buf = out.buf();
        buf.push(b'f');
        for &v in face {
            buf.push(b' ');
            push_uint(buf, u64::from(v) + 1);
        }
        buf.push(b'\n');
        out.end_record()?;
    }
    out.finish()
}

/// OFF: `OFF`, `nv nf 0`, the vertices, then `3 a b c` faces.
fn encode_off<W: Write + ?Sized>(w: &mut W, mesh: &Mesh) -> io::Result<()> {
    let mut out = Chunked::new(w);
    let buf = out.buf();
    buf.extend_from_slice(b"OFF\n");
    push_uint(buf, mesh.vertices.len() as u64);
    buf.push(b' ');
    push_uint(buf, mesh.faces.len() as u64);
    buf.extend_from_slice(b" 0\n");
    for &p in &mesh.vertices {
        push_xyz_line(out.buf(), p, b' ')?;
        out.end_record()?;
    }
    for face in &mesh.faces {
        let buf = out.buf();
        buf.push(b'3');
        for &v in face {
            buf.push(b' ');
            push_uint(buf, u64::from(v));
        }
        buf.push(b'\n');
        out.end_record()?;
    }
    out.finish()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use glam::DVec3;
    use std::fs;

    use crate::output::read_mesh;

    /// An octahedron around a georeferenced centre, with coordinates that have no short decimal
    /// form; faces counter-clockwise seen from outside.
    pub(crate) fn octahedron() -> Mesh {
        let c = DVec3::new(1181234.567, 2861234.89, 0.1 + 0.2);
        let r = 1.0 / 3.0;
        let vertices = vec![
            c + DVec3::new(r, 0.0, 0.0),
            c - DVec3::new(r, 0.0, 0.0),
            c + DVec3::new(0.0, 0.7, 0.0),
            c - DVec3::new(0.0, 0.7, 0.0),
            DVec3::new(c.x, c.y, -0.0),
            DVec3::new(5e-324, f64::MAX, -1.7976931348623157e308),
        ];
        let faces = vec![
            [0, 2, 4],
            [2, 1, 4],
            [1, 3, 4],
            [3, 0, 4],
            [2, 0, 5],
            [1, 2, 5],
            [3, 1, 5],
            [0, 3, 5],
        ];
        let face_alpha = Some(vec![
            0.1 + 0.2,
            1.0 / 7.0,
            2.5,
            1e-300,
            f64::MAX,
            0.0,
            123456.789,
            f64::MIN_POSITIVE,
        ]);
        Mesh {
            vertices,
            faces,
            face_alpha,
        }
    }

    fn bits(p: DVec3) -> [u64; 3] {
        [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]
    }

    fn assert_same_vertices(got: &[DVec3], want: &[DVec3]) {
        assert_eq!(got.len(), want.len());
        for (i, (g, w)) in got.iter().zip(want).enumerate() {
            assert_eq!(bits(*g), bits(*w), "vertex {i}: {g} != {w}");
        }
    }

    fn assert_same_mesh(got: &Mesh, want: &Mesh) {
        assert_same_vertices(&got.vertices, &want.vertices);
        assert_eq!(got.faces, want.faces);
        let alpha_bits = |m: &Mesh| {
            m.face_alpha
                .as_ref()
                .map(|a| a.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
        };
        assert_eq!(alpha_bits(got), alpha_bits(want));
    }

    #[test]
    fn ply_binary_and_ascii_round_trip_exactly() {
        let dir = tempfile::tempdir().expect("tempdir");
        let mesh = octahedron();
        for (ascii, format_line) in [(false, "binary_little_endian"), (true, "ascii")] {
            for alpha in [true, false] {
                let mut m = mesh.clone();
                if !alpha {
                    m.face_alpha = None;
                }
                let path = dir.path().join(format!("m-{ascii}-{alpha}.PLY"));
                write_mesh(&path, &m, &WriteOptions::ascii(ascii)).expect("write");
                let start =
                    format!("ply\nformat {format_line} 1.0\ncomment generated by crownshape\n");
                assert!(fs::read(&path).expect("read").starts_with(start.as_bytes()));
                assert_same_mesh(&read_mesh(&path).expect("read back"), &m);
            }
        }
    }

    #[test]
    fn ply_binary_is_the_default_and_has_the_exact_size() {
        let dir = tempfile::tempdir().expect("tempdir");
        let mesh = octahedron();
        let path = dir.path().join("m.ply");
        write_mesh(&path, &mesh, &WriteOptions::default()).expect("write");
        let bytes = fs::read(&path).expect("read");
        let header_end = b"end_header\n";
        let at = bytes
            .windows(header_end.len())
            .position(|w| w == header_end)
            .expect("header")
            + header_end.len();
        let header = std::str::from_utf8(&bytes[..at]).expect("ascii header");
        assert!(header.starts_with("ply\nformat binary_little_endian 1.0\n"));
        assert!(header.contains("\nproperty list uchar int vertex_indices\n"));
        assert_eq!(bytes.len() - at, 6 * 24 + 8 * (1 + 12 + 8));
    }

    #[test]
    fn obj_round_trips_exactly() {
        let dir = tempfile::tempdir().expect("tempdir");
        let mut mesh = octahedron();
        let path = dir.path().join("m.obj");
        write_mesh(&path, &mesh, &WriteOptions::default()).expect("write");
        let text = fs::read_to_string(&path).expect("read");
        assert!(text.contains("\nf 1 3 5\n"), "1-based: {text}");
        mesh.face_alpha = None;
        assert_same_mesh(&read_mesh(&path).expect("read back"), &mesh);
    }

    #[test]
    fn off_round_trips_exactly() {
        let dir = tempfile::tempdir().expect("tempdir");
        let mut mesh = octahedron();
        let path = dir.path().join("m.Off");
        write_mesh(&path, &mesh, &WriteOptions::ascii(true)).expect("write");
        let text = fs::read_to_string(&path).expect("read");
        assert!(text.starts_with("OFF\n6 8 0\n"), "{text}");
        mesh.face_alpha = None;
        assert_same_mesh(&read_mesh(&path).expect("read back"), &mesh);
    }

    #[test]
    fn empty_mesh_is_written() {
        let dir = tempfile::tempdir().expect("tempdir");
        let empty = Mesh::default();
        for name in ["e.ply", "e.obj", "e.off"] {
            write_mesh(&dir.path().join(name), &empty, &WriteOptions::default()).expect(name);
        }
        let off = fs::read_to_string(dir.path().join("e.off")).expect("read");
        assert_eq!(off, "OFF\n0 0 0\n");
        for name in ["e.ply", "e.obj", "e.off"] {
            assert_same_mesh(&read_mesh(&dir.path().join(name)).expect(name), &empty);
        }
    }

    #[test]
    fn output_larger_than_a_chunk_is_complete() {
        let dir = tempfile::tempdir().expect("tempdir");
        let n = 20_000u32;
        let mesh = Mesh {
            vertices: (0..n)
                .map(|i| DVec3::new(f64::from(i) * 0.1, 1e6 + f64::from(i) / 3.0, -0.5))
                .collect(),
            faces: (0..n - 2).map(|i| [i, i + 1, i + 2]).collect(),
            face_alpha: Some((0..n - 2).map(|i| f64::from(i).sqrt()).collect()),
        };
        let ply = dir.path().join("big.ply");
        write_mesh(&ply, &mesh, &WriteOptions::ascii(true)).expect("ply");
        assert_same_mesh(&read_mesh(&ply).expect("read back"), &mesh);
        let obj = dir.path().join("big.obj");
        write_mesh(&obj, &mesh, &WriteOptions::default()).expect("obj");
        let mut no_alpha = mesh.clone();
        no_alpha.face_alpha = None;
        assert_same_mesh(&read_mesh(&obj).expect("read back"), &no_alpha);
    }

    #[test]
    fn bad_meshes_are_refused_before_any_file_exists() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("bad.ply");

        let mut m = octahedron();
        m.faces[3][1] = 6;
        let err = write_mesh(&path, &m, &WriteOptions::default()).expect_err("index");
        assert!(
            matches!(
                err,
                WriteError::FaceIndexOutOfRange {
                    face: 3,
                    vertex: 6,
                    num_vertices: 6,
                    ..
                }
            ),
            "{err:?}"
        );
        assert!(err.to_string().contains("bad.ply"), "{err}");

        let mut m = octahedron();
        m.vertices[2].y = f64::NAN;
        let err = write_mesh(&path, &m, &WriteOptions::default()).expect_err("nan");
        assert!(
            matches!(err, WriteError::NonFiniteVertex { index: 2, .. }),
            "{err:?}"
        );

        let mut m = octahedron();
        m.face_alpha = Some(vec![1.0; 7]);
        let err = write_mesh(&path, &m, &WriteOptions::default()).expect_err("alpha");
        assert!(
            matches!(
                err,
                WriteError::AlphaLengthMismatch {
                    faces: 8,
                    alphas: 7,
                    ..
                }
            ),
            "{err:?}"
        );

        let mut m = octahedron();
        if let Some(a) = m.face_alpha.as_mut() {
            a[5] = f64::INFINITY;
        }
        let err = write_mesh(&path, &m, &WriteOptions::default()).expect_err("inf alpha");
        assert!(
            matches!(err, WriteError::NonFiniteAlpha { face: 5, .. }),
            "{err:?}"
        );

        assert_eq!(fs::read_dir(dir.path()).expect("ls").count(), 0);
    }

    #[test]
    fn unsupported_extension_and_bad_targets() {
        let dir = tempfile::tempdir().expect("tempdir");
        let mesh = octahedron();
        let opts = WriteOptions::default();
        let err = write_mesh(&dir.path().join("m.stl"), &mesh, &opts).expect_err("stl");
        assert!(
            matches!(err, WriteError::UnsupportedFormat { .. }),
            "{err:?}"
        );
        let sub = dir.path().join("d.ply");
        fs::create_dir(&sub).expect("mkdir");
        let err = write_mesh(&sub, &mesh, &opts).expect_err("dir");
        assert!(matches!(err, WriteError::IsDirectory { .. }), "{err:?}");
        let err = write_mesh(&dir.path().join("none/m.obj"), &mesh, &opts).expect_err("parent");
        assert!(matches!(err, WriteError::MissingParent { .. }), "{err:?}");
    }
}
