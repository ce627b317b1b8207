//! The PLY reader, over `ply-rs`: ASCII, binary little endian and binary big endian.
//!
//! Points are the `vertex` element's x, y, z properties (float or double; a float is widened to
//! `f64` exactly); other properties and elements are read past and ignored.
//!
//! `ply-rs` panics on an element count or a version number too large for a `u64`, so the header's
//! numbers are checked before it sees them; a binary body is checked against the size its header
//! implies before any element is parsed, and the body must end where the last element ends.

use std::path::Path;

use glam::DVec3;
use ply_rs::parser::Parser;
use ply_rs::ply::{
    ElementDef, Encoding, Header, Property, PropertyAccess, PropertyType, ScalarType,
};

use super::error::{tidy, ReadError};
use super::guard;
use super::validate::{coordinate_error, coordinate_problem};

/// The name of the element that holds the points.
const VERTEX: &str = "vertex";

/// One element as parsed: only x, y and z are kept.
#[derive(Debug, Default, Clone, Copy)]
struct Xyz([f64; 3]);

impl PropertyAccess for Xyz {
    fn new() -> Self {
        Xyz::default()
    }

    fn set_property(&mut self, name: String, property: Property) {
        let axis = match name.as_str() {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            _ => return,
        };
        self.0[axis] = match property {
            Property::Float(v) => f64::from(v),
            Property::Double(v) => v,
            // The header check admits only float and double coordinates.
            _ => return,
        };
    }
}

/// Parses the bytes of a PLY file. `path` is only used in errors.
pub(crate) fn parse_ply(path: &Path, bytes: &[u8]) -> Result<Vec<DVec3>, ReadError> {
    check_header_numbers(path, bytes)?;
    guard(path, "ply-rs", || parse_checked(path, bytes))
}

fn parse_checked(path: &Path, bytes: &[u8]) -> Result<Vec<DVec3>, ReadError> {
    let parser = Parser::<Xyz>::new();
    let mut body: &[u8] = bytes;
    let header = parser
        .read_header(&mut body)
        .map_err(|e| ReadError::PlyHeader {
            path: path.to_path_buf(),
            message: tidy(&e.to_string()),
        })?;
    check_vertex(path, &header)?;
    match header.encoding {
        Encoding::Ascii => {
            let header_len = bytes.len().saturating_sub(body.len());
            let header_lines = count_lines(bytes.get(..header_len).unwrap_or_default());
            read_ascii_body(path, &parser, &header, body, header_lines)
        }
        Encoding::BinaryLittleEndian | Encoding::BinaryBigEndian => {
            read_binary_body(path, &parser, &header, body)
        }
    }
}

/// `ply-rs` parses the numbers of `element` and `format` lines with `unwrap()` into a `u64`: reject
/// those that do not fit before it sees them. Scans the header only (up to `end_header`).
fn check_header_numbers(path: &Path, bytes: &[u8]) -> Result<(), ReadError> {
    let is_ident = |b: u8| b.is_ascii_alphanumeric() || b == b'_' || b == b'-';
    let mut ended = false;
    for (index, line) in bytes.split(|&b| b == b'\n').enumerate() {
        if line.starts_with(b"end_header") {
            ended = true;
            break;
        }
        if !(line.starts_with(b"element") || line.starts_with(b"format")) {
            continue;
        }
        let mut pos = 0;
        while pos < line.len() {
            let starts_number =
                line[pos].is_ascii_digit() && (pos == 0 || !is_ident(line[pos - 1]));
            if !starts_number {
                pos += 1;
                continue;
            }
            let start = pos;
            while line.get(pos).is_some_and(u8::is_ascii_digit) {
                pos += 1;
            }
            let fits = std::str::from_utf8(&line[start..pos])
                .ok()
                .and_then(|digits| digits.parse::<u64>().ok())
                .is_some();
            if !fits {
                return Err(ReadError::PlyHeader {
                    path: path.to_path_buf(),
                    message: format!("line {}: number too large", index + 1),
                });
            }
        }
    }
    if !ended {
        return Err(ReadError::PlyHeader {
            path: path.to_path_buf(),
            message: "no 'end_header' line: the header is cut short".to_string(),
        });
    }
    Ok(())
}

/// The header must declare a `vertex` element with float or double x, y, z.
fn check_vertex(path: &Path, header: &Header) -> Result<(), ReadError> {
    let vertex = header
        .elements
        .get(VERTEX)
        .ok_or_else(|| ReadError::PlyNoVertex {
            path: path.to_path_buf(),
        })?;
    for axis in ["x", "y", "z"] {
        let property =
            vertex
                .properties
                .get(axis)
                .ok_or_else(|| ReadError::PlyMissingProperty {
                    path: path.to_path_buf(),
                    property: axis.to_string(),
                })?;
        match &property.data_type {
            PropertyType::Scalar(ScalarType::Float | ScalarType::Double) => {}
            other => {
                return Err(ReadError::PlyPropertyType {
                    path: path.to_path_buf(),
                    property: axis.to_string(),
                    found: describe_type(other),
                })
            }
        }
    }
    Ok(())
}

fn describe_type(data_type: &PropertyType) -> String {
    let name = |s: &ScalarType| format!("{s:?}").to_lowercase();
    match data_type {
        PropertyType::Scalar(s) => name(s),
        PropertyType::List(index, item) => format!("list {} {}", name(index), name(item)),
    }
}

fn count_lines(bytes: &[u8]) -> usize {
    bytes.iter().filter(|&&b| b == b'\n').count()
}

/// One element per line; elements other than `vertex` are skipped unparsed. Trailing blank
/// lines are allowed, any other left-over line is an error.
fn read_ascii_body(
    path: &Path,
    parser: &Parser<Xyz>,
    header: &Header,
    body: &[u8],
    header_lines: usize,
) -> Result<Vec<DVec3>, ReadError> {
    // (line number, byte offset in the body, line without its line break)
    let mut lines =
        body.split_inclusive(|&b| b == b'\n')
            .enumerate()
            .scan(0usize, |offset, (i, piece)| {
                let start = *offset;
                *offset += piece.len();
                let line = piece.strip_suffix(b"\n").unwrap_or(piece);
                let line = line.strip_suffix(b"\r").unwrap_or(line);
                Some((header_lines + i + 1, start, line))
            });
    let mut points = Vec::new();
    for (name, element) in &header.elements {
        let is_vertex = name == VERTEX;
        if is_vertex {
            // Each element takes at least two bytes: bounded by the body's size.
            points.reserve(element.count.min(body.len() / 2 + 1));
        }
        for index in 0..element.count {
            let (line_number, _, line) =
                lines.next().ok_or_else(|| ReadError::PlyCountMismatch {
                    path: path.to_path_buf(),
                    element: name.clone(),
                    declared: element.count,
                    found: index,
                })?;
            if !is_vertex {
                continue;
            }
            let text = std::str::from_utf8(line).map_err(|e| ReadError::NotUtf8 {
                path: path.to_path_buf(),
                line: line_number,
                column: e.valid_up_to() + 1,
            })?;
            let point = parser
                .read_ascii_element(text, element)
                .map(|xyz| DVec3::from_array(xyz.0))
                .map_err(|e| ReadError::PlyElement {
                    path: path.to_path_buf(),
                    element: name.clone(),
                    index,
                    line: Some(line_number),
                    message: tidy(&e.to_string()),
                })?;
            if let Some((value, problem)) = coordinate_problem(point) {
                return Err(coordinate_error(
                    path,
                    index,
                    Some(line_number),
                    point,
                    value,
                    problem,
                ));
            }
            points.push(point);
        }
    }
    for (line_number, start, line) in lines {
        if !line.iter().all(u8::is_ascii_whitespace) {
            return Err(ReadError::PlyTrailingData {
                path: path.to_path_buf(),
                bytes: (body.len() - start) as u64,
                line: Some(line_number),
            });
        }
    }
    Ok(points)
}

/// The size in bytes of one scalar.
fn scalar_size(scalar: &ScalarType) -> u64 {
    match scalar {
        ScalarType::Char | ScalarType::UChar => 1,
        ScalarType::Short | ScalarType::UShort => 2,
        ScalarType::Int | ScalarType::UInt | ScalarType::Float => 4,
        ScalarType::Double => 8,
    }
}

/// The fewest bytes one element can take: exact without list properties, and counting each list
/// as its length field alone otherwise.
fn min_element_size(element: &ElementDef) -> u64 {
    element
        .properties
        .values()
        .map(|p| match &p.data_type {
            PropertyType::Scalar(s) => scalar_size(s),
            PropertyType::List(index, _) => scalar_size(index),
        })
        .sum()
}

fn read_binary_body(
    path: &Path,
    parser: &Parser<Xyz>,
    header: &Header,
    mut body: &[u8],
) -> Result<Vec<DVec3>, ReadError> {
    let found = body.len() as u64;
    let needed: u128 = header
        .elements
        .values()
        .map(|e| u128::from(min_element_size(e)) * e.count as u128)
        .sum();
    if needed > u128::from(found) {
        return Err(ReadError::PlyTruncated {
            path: path.to_path_buf(),
            needed,
            found,
        });
    }
    let little = header.encoding == Encoding::BinaryLittleEndian;
    let mut points = Vec::new();
    for (name, element) in &header.elements {
        if min_element_size(element) == 0 {
            // No properties: nothing to read, however large the count.
            continue;
        }
        let is_vertex = name == VERTEX;
        if is_vertex {
            // Bounded by the size check above.
            points.reserve(element.count);
        }
        for index in 0..element.count {
            let parsed = if little {
                parser.read_little_endian_element(&mut body, element)
            } else {
                parser.read_big_endian_element(&mut body, element)
            };
            let xyz = parsed.map_err(|e| ReadError::PlyElement {
                path: path.to_path_buf(),
                element: name.clone(),
                index,
                line: None,
                message: tidy(&e.to_string()),
            })?;
            if is_vertex {
                points.push(DVec3::from_array(xyz.0));
            }
        }
    }
    if !body.is_empty() {
        return Err(ReadError::PlyTrailingData {
            path: path.to_path_buf(),
            bytes: body.len() as u64,
            line: None,
        });
    }
    Ok(points)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::points::{read_points, Format};
    use std::io::Write;
    use std::path::PathBuf;

    fn parse(bytes: &[u8]) -> Result<Vec<DVec3>, ReadError> {
        parse_ply(Path::new("mem.ply"), bytes)
    }

    fn header(format: &str, count: usize, props: &[(&str, &str)], extra: &str) -> Vec<u8> {
        let mut h =
            format!("ply\nformat {format} 1.0\ncomment made by a test\nelement vertex {count}\n");
        for (ty, name) in props {
            h.push_str(&format!("property {ty} {name}\n"));
        }
        h.push_str(extra);
        h.push_str("end_header\n");
        h.into_bytes()
    }

    /// Points with values that are exact in f32, so both property types can hold them.
    fn sample() -> Vec<DVec3> {
        vec![
            DVec3::new(1.5, -2.25, 3.0),
            DVec3::new(1e3, 0.125, -7.75),
            DVec3::new(
                f64::from(0.1f32),
                f64::from(1.0f32 / 3.0),
                f64::from(5e-3f32),
            ),
        ]
    }

    fn binary(little: bool, double: bool, points: &[DVec3], with_face: bool) -> Vec<u8> {
        let format = if little {
            "binary_little_endian"
        } else {
            "binary_big_endian"
        };
        let ty = if double { "double" } else { "float" };
        let extra = if with_face {
            "element face 1\nproperty list uchar int vertex_indices\n"
        } else {
            ""
        };
        let mut out = header(
            format,
            points.len(),
            &[
                (ty, "x"),
                ("uchar", "red"),
                (ty, "y"),
                (ty, "z"),
                ("float", "intensity"),
            ],
            extra,
        );
        let put_f = |out: &mut Vec<u8>, v: f64| {
            if double {
                out.extend(if little {
                    v.to_le_bytes()
                } else {
                    v.to_be_bytes()
                });
            } else {
                let v = v as f32;
                out.extend(if little {
                    v.to_le_bytes()
                } else {
                    v.to_be_bytes()
                });
            }
        };
        for p in points {
            put_f(&mut out, p.x);
            out.push(200);
            put_f(&mut out, p.y);
            put_f(&mut out, p.z);
            out.extend(if little {
                0.5f32.to_le_bytes()
            } else {
                0.5f32.to_be_bytes()
            });
        }
        if with_face {
            out.push(3);
            for i in 0..3i32 {
                out.extend(if little {
                    i.to_le_bytes()
                } else {
                    i.to_be_bytes()
                });
            }
        }
        out
    }

    #[test]
    fn binary_float_and_double_both_endiannesses() {
        for little in [true, false] {
            for double in [true, false] {
                for with_face in [false, true] {
                    let bytes = binary(little, double, &sample(), with_face);
                    let points = parse(&bytes).unwrap_or_else(|e| panic!("{little} {double}: {e}"));
                    assert_eq!(points, sample(), "little {little} double {double}");
                }
            }
        }
    }

    #[test]
    fn float_values_are_widened_exactly() {
        let values = [0.1f32, 16_777_217.0f32, 1e-30, -3.3];
        let pts: Vec<DVec3> = values.iter().map(|&v| DVec3::splat(f64::from(v))).collect();
        let points = parse(&binary(true, false, &pts, false)).unwrap();
        for (p, v) in points.iter().zip(values) {
            assert_eq!(p.x.to_bits(), f64::from(v).to_bits());
        }
    }

    #[test]
    fn ascii_float_and_double_through_a_file() {
        let dir = tempfile::tempdir().unwrap();
        for ty in ["float", "double"] {
            let mut bytes = header(
                "ascii",
                4,
                &[(ty, "x"), (ty, "y"), (ty, "z"), ("uchar", "red")],
                "element face 1\nproperty list uchar int vertex_indices\n",
            );
            bytes.extend(b"1.5 -2.25 3 7\n1000 0.125 -7.75 8\n0.1 0.2 0.3 9\n0 0 0 1\n3 0 1 2\n");
            let path = dir.path().join(format!("a_{ty}.PLY"));
            std::fs::File::create(&path)
                .unwrap()
                .write_all(&bytes)
                .unwrap();
            let cloud = read_points(&path).unwrap();
            assert_eq!(cloud.format, Format::Ply);
            let third = if ty == "float" {
                DVec3::new(f64::from(0.1f32), f64::from(0.2f32), f64::from(0.3f32))
            } else {
                DVec3::new(0.1, 0.2, 0.3)
            };
            assert_eq!(cloud.points[..2], sample()[..2]);
            assert_eq!(cloud.points[2], third, "{ty}");
        }
    }

    #[test]
    fn truncated_binary_is_an_error_not_a_panic() {
        let full = binary(true, true, &sample(), false);
        let header_len = header(
            "binary_little_endian",
            3,
            &[
                ("double", "x"),
                ("uchar", "red"),
                ("double", "y"),
                ("double", "z"),
                ("float", "intensity"),
            ],
            "",
        )
        .len();
        for cut in [1, 7, 29, 30, full.len() - header_len - 1] {
            let bytes = &full[..full.len() - cut];
            let err = parse(bytes).unwrap_err();
            assert!(
                matches!(err, ReadError::PlyTruncated { .. }),
                "cut {cut}: {err:?}"
            );
        }
        // Cutting into the header itself.
        for cut in [header_len - 3, header_len / 2, 3] {
            assert!(parse(&full[..cut]).is_err(), "cut at {cut}");
        }
        // A face list that runs past the end: caught while parsing.
        let full = binary(false, false, &sample(), true);
        let err = parse(&full[..full.len() - 2]).unwrap_err();
        assert!(
            matches!(err, ReadError::PlyElement { ref element, index: 0, .. } if element == "face"),
            "{err:?}"
        );
    }

    #[test]
    fn counts_that_disagree_with_the_body() {
        let mut bytes = binary(true, false, &sample(), false);
        bytes.extend([0u8; 5]);
        assert!(matches!(
            parse(&bytes),
            Err(ReadError::PlyTrailingData { bytes: 5, .. })
        ));

        let mut ascii = header(
            "ascii",
            3,
            &[("float", "x"), ("float", "y"), ("float", "z")],
            "",
        );
        ascii.extend(b"1 2 3\n4 5 6\n");
        let err = parse(&ascii).unwrap_err();
        assert!(
            matches!(
                err,
                ReadError::PlyCountMismatch {
                    declared: 3,
                    found: 2,
                    ..
                }
            ),
            "{err:?}"
        );
        ascii.extend(b"7 8 9\n\n  \n");
        assert_eq!(parse(&ascii).unwrap().len(), 3);
        ascii.extend(b"10 11 12\n");
        let err = parse(&ascii).unwrap_err();
        assert!(
            matches!(err, ReadError::PlyTrailingData { line: Some(14), .. }),
            "{err:?}"
        );
        assert!(err.to_string().contains("line 14"), "{err}");
    }

    #[test]
    fn ascii_errors_name_the_line_and_the_point() {
        let mut ascii = header(
            "ascii",
            3,
            &[("double", "x"), ("double", "y"), ("double", "z")],
            "",
        );
        let first_body_line = count_lines(&ascii) + 1;
        ascii.extend(b"1 2 3\n4 five 6\n7 8 9\n");
        let err = parse(&ascii).unwrap_err();
        match &err {
            ReadError::PlyElement { index, line, .. } => {
                assert_eq!((*index, *line), (1, Some(first_body_line + 1)));
            }
            other => panic!("unexpected {other:?}"),
        }
        // ply-rs accepts no NaN in ASCII, but a double can still overflow to infinity.
        let mut ascii = header(
            "ascii",
            2,
            &[("float", "x"), ("float", "y"), ("float", "z")],
            "",
        );
        ascii.extend(b"1 2 3\n4 1e39 6\n");
        assert!(matches!(
            parse(&ascii),
            Err(ReadError::NonFinite {
                index: 1,
                line: Some(_),
                ..
            })
        ));
    }

    #[test]
    fn header_problems() {
        let no_vertex =
            b"ply\nformat ascii 1.0\nelement point 1\nproperty float x\nend_header\n1\n";
        assert!(matches!(
            parse(no_vertex),
            Err(ReadError::PlyNoVertex { .. })
        ));
        let mut no_z = header("ascii", 1, &[("float", "x"), ("float", "y")], "");
        no_z.extend(b"1 2\n");
        let err = parse(&no_z).unwrap_err();
        assert!(
            matches!(err, ReadError::PlyMissingProperty { ref property, .. } if property == "z")
        );
        let mut int_y = header(
            "ascii",
            1,
            &[("float", "x"), ("int", "y"), ("float", "z")],
            "",
        );
        int_y.extend(b"1 2 3\n");
        let err = parse(&int_y).unwrap_err();
        assert!(err.to_string().contains("'y' has type int"), "{err}");
        assert!(matches!(
            parse(b"not a ply file\n"),
            Err(ReadError::PlyHeader { .. })
        ));
        assert!(matches!(parse(b""), Err(ReadError::PlyHeader { .. })));
        // Numbers that would make ply-rs panic.
        let huge = b"ply\nformat ascii 1.0\nelement vertex 99999999999999999999999\nproperty float x\nend_header\n";
        assert!(matches!(parse(huge), Err(ReadError::PlyHeader { .. })));
        let huge = b"ply\nformat ascii 99999999999999999999.0\nend_header\n";
        assert!(matches!(parse(huge), Err(ReadError::PlyHeader { .. })));
        // A large but valid count with no body: an error, quickly.
        let big = header(
            "binary_little_endian",
            usize::MAX,
            &[("float", "x"), ("float", "y"), ("float", "z")],
            "element nothing 18446744073709551615\n",
        );
        assert!(matches!(parse(&big), Err(ReadError::PlyTruncated { .. })));
        let big = header(
            "ascii",
            usize::MAX,
            &[("float", "x"), ("float", "y"), ("float", "z")],
            "",
        );
        assert!(matches!(
            parse(&big),
            Err(ReadError::PlyCountMismatch { found: 0, .. })
        ));
    }

    #[test]
    fn a_binary_nan_names_the_point() {
        let mut pts = sample();
        pts[2].y = f64::NAN;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("nan.ply");
        std::fs::write(&path, binary(true, true, &pts, false)).unwrap();
        let err = read_points(&path).unwrap_err();
        assert!(
            matches!(
                err,
                ReadError::NonFinite {
                    index: 2,
                    line: None,
                    ..
                }
            ),
            "{err:?}"
        );
    }

    #[test]
    fn an_empty_vertex_element_holds_no_points() {
        let dir = tempfile::tempdir().unwrap();
        let path: PathBuf = dir.path().join("e.ply");
        std::fs::write(
            &path,
            header(
                "binary_little_endian",
                0,
                &[("float", "x"), ("float", "y"), ("float", "z")],
                "",
            ),
        )
        .unwrap();
        assert!(matches!(
            read_points(&path),
            Err(ReadError::NoPoints { .. })
        ));
    }
}
