//! The writers as a caller sees them: only the public API of `crownshape::output`.

use std::fs;
use std::io::{self, BufReader};

use crownshape::output::{
    check_target, read_mesh, same_file, write_atomically, write_mesh, write_points, Mesh,
    MeshFormat, WriteError, WriteOptions,
};
use glam::DVec3;
use ply_rs::parser::Parser;
use ply_rs::ply::{DefaultElement, Property};

/// A georeferenced tetrahedron, faces counter-clockwise seen from outside.
fn tetrahedron() -> Mesh {
    let o = DVec3::new(1181234.567, 2861234.89, 0.1 + 0.2);
    Mesh {
        vertices: vec![
            o,
            o + DVec3::new(1.1, 0.0, 0.0),
            o + DVec3::new(0.0, 2.2, 0.0),
            o + DVec3::new(0.0, 0.0, 3.3),
        ],
        faces: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        face_alpha: Some(vec![0.5, 0.25, 1.0 / 3.0, 2.0]),
    }
}

/// Another library reads both PLY encodings as written.
#[test]
fn ply_reads_back_with_ply_rs() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mesh = tetrahedron();
    for ascii in [false, true] {
        let path = dir.path().join(format!("crown-{ascii}.ply"));
        write_mesh(&path, &mesh, &WriteOptions::ascii(ascii)).expect("write");

        let mut r = BufReader::new(fs::File::open(&path).expect("open"));
        let ply = Parser::<DefaultElement>::new()
            .read_ply(&mut r)
            .expect("parse");
        let vertices: Vec<DVec3> = ply.payload["vertex"]
            .iter()
            .map(|e| {
                DVec3::from_array(["x", "y", "z"].map(|k| match e.get(k) {
                    Some(Property::Double(x)) => *x,
                    other => panic!("{k}: {other:?}"),
                }))
            })
            .collect();
        assert_eq!(vertices, mesh.vertices);
        let faces: Vec<Vec<i32>> = ply.payload["face"]
            .iter()
            .map(|e| match e.get("vertex_indices") {
                Some(Property::ListInt(l)) => l.clone(),
                other => panic!("{other:?}"),
            })
            .collect();
        assert_eq!(faces, [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]);
        let alpha: Vec<f64> = ply.payload["face"]
            .iter()
            .map(|e| match e.get("alpha") {
                Some(Property::Double(a)) => *a,
                other => panic!("{other:?}"),
            })
            .collect();
        assert_eq!(Some(alpha), mesh.face_alpha);
    }
}

/// `read_mesh` gives back what `write_mesh` wrote, bit for bit, in every format and encoding
/// (OBJ and OFF without the alpha they cannot carry); a cut file is an error naming it.
#[test]
fn every_mesh_format_reads_back_exactly() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mesh = tetrahedron();
    let bits = |m: &Mesh| {
        let v: Vec<[u64; 3]> = m
            .vertices
            .iter()
            .map(|p| p.to_array().map(f64::to_bits))
            .collect();
        let a: Option<Vec<u64>> = m
            .face_alpha
            .as_ref()
            .map(|a| a.iter().map(|x| x.to_bits()).collect());
        (v, m.faces.clone(), a)
    };
    for (name, ascii) in [
        ("b.ply", false),
        ("a.ply", true),
        ("crown.obj", false),
        ("crown.off", false),
    ] {
        let path = dir.path().join(name);
        write_mesh(&path, &mesh, &WriteOptions::ascii(ascii)).expect(name);
        let mut want = mesh.clone();
        if !name.ends_with(".ply") {
            want.face_alpha = None;
        }
        assert_eq!(bits(&read_mesh(&path).expect(name)), bits(&want), "{name}");

        // OBJ declares no counts: a cut at a line end is a smaller valid mesh.
        if !name.ends_with(".obj") {
            let bytes = fs::read(&path).expect("read");
            fs::write(&path, &bytes[..bytes.len() / 2]).expect("cut");
            let err = read_mesh(&path).expect_err(name);
            assert_eq!(err.path(), path, "{err}");
        }
    }
    fs::write(
        dir.path().join("junk.ply"),
        b"ply\nformat binary_little_endian 1.0\n\xff\xfe",
    )
    .expect("junk");
    let err = read_mesh(&dir.path().join("junk.ply")).expect_err("junk");
    assert!(err.to_string().contains("junk.ply"), "{err}");
}

#[test]
fn every_mesh_format_is_written_and_text_is_exact() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mesh = tetrahedron();
    for name in ["crown.ply", "crown.obj", "crown.off"] {
        let path = dir.path().join(name);
        assert!(MeshFormat::from_path(&path).is_ok());
        write_mesh(&path, &mesh, &WriteOptions::ascii(true)).expect(name);
        let text = fs::read_to_string(&path).expect("text");
        assert!(
            text.contains("1181234.567 2861234.89 0.30000000000000004\n"),
            "{name}"
        );
    }
    let obj = fs::read_to_string(dir.path().join("crown.obj")).expect("obj");
    assert!(obj.ends_with("f 2 3 4\n"), "{obj}");
    let off = fs::read_to_string(dir.path().join("crown.off")).expect("off");
    assert!(
        off.starts_with("OFF\n4 4 0\n") && off.ends_with("3 1 2 3\n"),
        "{off}"
    );
}

#[test]
fn points_as_csv() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("seeds.csv");
    let points = [DVec3::new(0.1 + 0.2, -0.0, 2861234.89), DVec3::ONE];
    write_points(&path, &points, &WriteOptions::default()).expect("write");
    let text = fs::read_to_string(&path).expect("read");
    assert_eq!(text, "x,y,z\n0.30000000000000004,-0,2861234.89\n1,1,1\n");
}

#[test]
fn a_failed_write_keeps_the_old_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("crown.obj");
    write_mesh(&path, &tetrahedron(), &WriteOptions::default()).expect("first write");
    let before = fs::read(&path).expect("read");

    let err = write_atomically(&path, |w| {
        w.write_all(b"half a mesh")?;
        Err(io::Error::other("interrupted"))
    })
    .expect_err("fails");
    assert!(matches!(err, WriteError::Write { .. }), "{err:?}");
    assert_eq!(fs::read(&path).expect("read"), before);
    assert_eq!(fs::read_dir(dir.path()).expect("ls").count(), 1);

    let mut broken = tetrahedron();
    broken.faces.push([0, 1, 4]);
    let err = write_mesh(&path, &broken, &WriteOptions::default()).expect_err("bad index");
    assert!(err.to_string().contains("crown.obj"), "{err}");
    assert_eq!(fs::read(&path).expect("read"), before);
}

#[test]
fn targets_are_checked_and_inputs_recognised() {
    let dir = tempfile::tempdir().expect("tempdir");
    let input = dir.path().join("cloud.xyz");
    fs::write(&input, "1 2 3\n").expect("seed");
    assert!(same_file(&input, &dir.path().join(".").join("cloud.xyz")));
    assert!(!same_file(&input, &dir.path().join("crown.ply")));

    assert!(check_target(&dir.path().join("crown.ply")).is_ok());
    let err = check_target(dir.path()).expect_err("directory");
    assert!(matches!(err, WriteError::IsDirectory { .. }), "{err:?}");
    let err = write_mesh(
        &dir.path().join("missing").join("crown.ply"),
        &tetrahedron(),
        &WriteOptions::default(),
    )
    .expect_err("missing parent");
    assert!(matches!(err, WriteError::MissingParent { .. }), "{err:?}");
    let err = MeshFormat::from_path(&dir.path().join("crown.stl")).expect_err("stl");
    assert!(err.to_string().contains(".ply, .obj, .off"), "{err}");
}
