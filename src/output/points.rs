//! The point cloud writer: text `x y z`, CSV, or vertex-only PLY.

use std::io::{self, Write};
use std::path::Path;

use glam::DVec3;

use super::atomic::{check_target, write_atomically_with};
use super::encode::{
    first_non_finite, push_ply_header, push_xyz_line, write_ply_vertices, Chunked,
};
use super::error::WriteError;
use super::format::{PointFormat, WriteOptions};

/// Writes `points` to `path` atomically, in the format its extension names
/// ([`PointFormat::from_path`]): `.xyz`, `.txt`, `.asc` as `x y z` lines; `.csv` as a header line
/// `x,y,z` then `x,y,z` lines; `.ply` as a vertex-only PLY, binary unless `opts.ascii`.
///
/// Coordinates are written exactly (shortest round-trip decimals, or `double` in binary PLY).
///
/// # Errors
/// [`WriteError::UnsupportedFormat`]; the target checks of [`check_target`](super::check_target);
/// [`WriteError::NonFiniteVertex`] for a NaN or infinite coordinate; the I/O errors of
/// [`write_atomically`](super::write_atomically).
pub fn write_points(path: &Path, points: &[DVec3], opts: &WriteOptions) -> Result<(), WriteError> {
    let format = PointFormat::from_path(path)?;
    check_target(path)?;
    if let Some(index) = first_non_finite(points) {
        return Err(WriteError::NonFiniteVertex {
            path: path.to_path_buf(),
            index,
            position: points[index],
        });
    }
    let ascii = opts.ascii;
    write_atomically_with(path, !opts.no_sync, |w| match format {
        PointFormat::Xyz => encode_text(w, points, b' ', None),
        PointFormat::Csv => encode_text(w, points, b',', Some(b"x,y,z\n")),
        PointFormat::Ply => encode_ply(w, points, ascii),
    })
}

fn encode_text<W: Write + ?Sized>(
    w: &mut W,
    points: &[DVec3],
    sep: u8,
    header: Option<&[u8]>,
) -> io::Result<()> {
    let mut out = Chunked::new(w);
    if let Some(h) = header {
        out.buf().extend_from_slice(h);
    }
    for &p in points {
        push_xyz_line(out.buf(), p, sep)?;
        out.end_record()?;
    }
    out.finish()
}

fn encode_ply<W: Write + ?Sized>(w: &mut W, points: &[DVec3], ascii: bool) -> io::Result<()> {
    let mut out = Chunked::new(w);
    push_ply_header(out.buf(), ascii, points.len(), None);
    write_ply_vertices(&mut out, ascii, points)?;
    out.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;
    use std::io::BufReader;

    use ply_rs::parser::Parser;
    use ply_rs::ply::{DefaultElement, Encoding, Property};

    use crate::output::mesh::tests::octahedron;

    fn bits(points: &[DVec3]) -> Vec<[u64; 3]> {
        points
            .iter()
            .map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()])
            .collect()
    }

    fn parse_lines(text: &str, sep: char) -> Vec<DVec3> {
        text.lines()
            .map(|line| {
                let c: Vec<f64> = line.split(sep).map(|s| s.parse().expect("coord")).collect();
                assert_eq!(c.len(), 3, "{line}");
                DVec3::new(c[0], c[1], c[2])
            })
            .collect()
    }

    #[test]
    fn text_formats_round_trip_exactly() {
        let dir = tempfile::tempdir().expect("tempdir");
        let points = octahedron().vertices;
        for name in ["p.xyz", "p.TXT", "p.asc"] {
            let path = dir.path().join(name);
            write_points(&path, &points, &WriteOptions::default()).expect(name);
            let text = fs::read_to_string(&path).expect("read");
            assert_eq!(bits(&parse_lines(&text, ' ')), bits(&points), "{name}");
        }
        let path = dir.path().join("p.csv");
        write_points(&path, &points, &WriteOptions::default()).expect("csv");
        let text = fs::read_to_string(&path).expect("read");
        let body = text.strip_prefix("x,y,z\n").expect("csv header");
        assert_eq!(bits(&parse_lines(body, ',')), bits(&points));
    }

    #[test]
    fn ply_points_round_trip_exactly() {
        let dir = tempfile::tempdir().expect("tempdir");
        let points = octahedron().vertices;
        for (ascii, want) in [
            (false, Encoding::BinaryLittleEndian),
            (true, Encoding::Ascii),
        ] {
            let path = dir.path().join(format!("p-{ascii}.ply"));
            write_points(&path, &points, &WriteOptions::ascii(ascii)).expect("write");
            let mut r = BufReader::new(fs::File::open(&path).expect("open"));
            let ply = Parser::<DefaultElement>::new()
                .read_ply(&mut r)
                .expect("ply-rs parses it");
            assert_eq!(ply.header.encoding, want);
            assert_eq!(ply.header.elements.len(), 1);
            let back: Vec<DVec3> = ply.payload["vertex"]
                .iter()
                .map(|e| {
                    let c = ["x", "y", "z"].map(|k| match e.get(k) {
                        Some(Property::Double(x)) => *x,
                        other => panic!("{k}: {other:?}"),
                    });
                    DVec3::from_array(c)
                })
                .collect();
            assert_eq!(bits(&back), bits(&points));
        }
    }

    #[test]
    fn refusals() {
        let dir = tempfile::tempdir().expect("tempdir");
        let opts = WriteOptions::default();
        let err = write_points(&dir.path().join("p.obj"), &[], &opts).expect_err("obj");
        assert!(
            matches!(err, WriteError::UnsupportedFormat { .. }),
            "{err:?}"
        );
        let bad = [DVec3::ZERO, DVec3::new(1.0, f64::NEG_INFINITY, 2.0)];
        let err = write_points(&dir.path().join("p.xyz"), &bad, &opts).expect_err("inf");
        assert!(
            matches!(err, WriteError::NonFiniteVertex { index: 1, .. }),
            "{err:?}"
        );
        let err = write_points(&dir.path().join("no/p.xyz"), &[], &opts).expect_err("parent");
        assert!(matches!(err, WriteError::MissingParent { .. }), "{err:?}");
        assert_eq!(fs::read_dir(dir.path()).expect("ls").count(), 0);
    }

    #[test]
    fn empty_cloud() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("e.csv");
        write_points(&path, &[], &WriteOptions::default()).expect("write");
        assert_eq!(fs::read_to_string(&path).expect("read"), "x,y,z\n");
    }
}
