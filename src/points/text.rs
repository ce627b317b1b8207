//! The text reader: one point per line, x y z first, fields separated by whitespace, commas or
//! semicolons.
//!
//! The whole file is read as bytes and parsed line by line without allocating per line; each
//! coordinate is parsed by the standard library's correctly rounded `f64` parser from its slice of
//! the line, so the value is exactly the one the file's decimal text denotes (to the nearest `f64`).

use std::path::Path;

use glam::DVec3;
use rayon::prelude::*;

use super::error::{quote, quote_bytes, LineProblem, ReadError};
use super::validate::{coordinate_error, coordinate_problem};

/// Parses the bytes of a text point file. `path` is only used in errors.
///
/// Rules:
/// - blank lines, and lines whose first non-blank characters are `#` or `//`, are skipped;
/// - the first other line is a header, and skipped, when none of its first three fields is a
///   number (`X Y Z`, `x,y,z,intensity`);
/// - every other line must start with three numbers; fields after the third are ignored; a line
///   that looks like a header (no number in its first three fields) after the data has begun is an
///   error of its own ([`LineProblem::HeaderAfterData`]), not skipped: it usually means two exports
///   were concatenated, and what follows it may have other columns;
/// - every coordinate must be finite and in range ([`super::MAX_COORDINATE`]); the error names the
///   point and its line;
/// - a field separator is a run of blanks, or one `,` or `;` with optional blanks around it, so
///   `1, 2, 3` and `1;2;3` and `1\t2\t3` all work, but `1,,3` has an empty field and is an error.
pub(crate) fn parse_text(path: &Path, bytes: &[u8]) -> Result<Vec<DVec3>, ReadError> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let points = match parse_in_parallel(path, bytes) {
        Some(points) => points,
        None => {
            // A typical line ("-113.1008529 -258.9327087 52.7421684\n") is 25 to 50 bytes.
            let mut points = Vec::with_capacity(bytes.len() / 32);
            parse_lines(path, bytes, true, &mut points)?;
            points
        }
    };
    if points.is_empty() {
        return Err(ReadError::NoPoints {
            path: path.to_path_buf(),
        });
    }
    Ok(points)
}

/// From this many bytes, [`parse_text`] parses pieces of the file on all of rayon's threads.
const PARALLEL_MIN_BYTES: usize = 1 << 20;
/// The smallest piece of a file parsed by one task.
const MIN_PIECE_BYTES: usize = 1 << 18;

/// The points of a large file parsed in pieces that end at line ends, in parallel; `None` when
/// the file is small or any piece has a problem (the caller then parses the file in one piece,
/// which names the first problem with its line number and point index). The first piece holds
/// the first content line, so only it may start with a header; were the file's first content
/// line in a later piece, that piece would fail and the whole file be parsed in one piece.
fn parse_in_parallel(path: &Path, bytes: &[u8]) -> Option<Vec<DVec3>> {
    if bytes.len() < PARALLEL_MIN_BYTES {
        return None;
    }
    let target = (bytes.len() / (4 * rayon::current_num_threads())).max(MIN_PIECE_BYTES);
    let mut pieces = Vec::new();
    let mut rest = bytes;
    while !rest.is_empty() {
        let end = match rest
            .get(target..)
            .and_then(|tail| tail.iter().position(|&b| b == b'\n'))
        {
            Some(newline) => target + newline + 1,
            None => rest.len(),
        };
        let (piece, tail) = rest.split_at(end);
        pieces.push(piece);
        rest = tail;
    }
    let parsed: Option<Vec<Vec<DVec3>>> = pieces
        .par_iter()
        .enumerate()
        .map(|(k, piece)| {
            let mut points = Vec::with_capacity(piece.len() / 32);
            parse_lines(path, piece, k == 0, &mut points).ok()?;
            Some(points)
        })
        .collect();
    Some(parsed?.concat())
}

/// Parses `bytes` (whole lines) into `points`, under the rules of [`parse_text`];
/// `first_content_line` says whether the first content line here is the file's (and so may be a
/// header). Line numbers and point indices in errors count from the start of `bytes`.
fn parse_lines(
    path: &Path,
    bytes: &[u8],
    mut first_content_line: bool,
    points: &mut Vec<DVec3>,
) -> Result<(), ReadError> {
    for (index, raw) in bytes.split(|&b| b == b'\n').enumerate() {
        let line_number = index + 1;
        let line = std::str::from_utf8(raw).map_err(|e| ReadError::NotUtf8 {
            path: path.to_path_buf(),
            line: line_number,
            column: e.valid_up_to() + 1,
        })?;
        let text = line.trim_matches(|c: char| c.is_ascii_whitespace() || c == '\x0b');
        if text.is_empty() || text.starts_with('#') || text.starts_with("//") {
            continue;
        }
        let first = std::mem::take(&mut first_content_line);
        if first && is_header(text) {
            continue;
        }
        let point = parse_line(text).map_err(|problem| {
            let problem = match problem {
                LineProblem::NotANumber { .. } if is_header(text) => LineProblem::HeaderAfterData {
                    text: quote(text.split(is_separator_char).next().unwrap_or(text)),
                },
                other => other,
            };
            ReadError::BadLine {
                path: path.to_path_buf(),
                line: line_number,
                problem,
                content: quote_bytes(raw),
            }
        })?;
        if let Some((value, problem)) = coordinate_problem(point) {
            return Err(coordinate_error(
                path,
                points.len(),
                Some(line_number),
                point,
                value,
                problem,
            ));
        }
        points.push(point);
    }
    Ok(())
}

/// Blanks inside a line (the line's ends are already trimmed).
fn is_blank(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\r' | b'\x0b' | b'\x0c')
}

/// The single-character delimiters.
fn is_delimiter(b: u8) -> bool {
    matches!(b, b',' | b';')
}

fn is_separator(b: u8) -> bool {
    is_blank(b) || is_delimiter(b)
}

fn is_separator_char(c: char) -> bool {
    c.is_ascii() && is_separator(c as u8)
}

/// A first line is a header when none of its first three fields is a number.
fn is_header(text: &str) -> bool {
    !text
        .split(is_separator_char)
        .filter(|field| !field.is_empty())
        .take(3)
        .any(|field| field.parse::<f64>().is_ok())
}

/// The first three fields of a trimmed, non-empty line.
fn split_fields(text: &str) -> Result<[&str; 3], LineProblem> {
    let b = text.as_bytes();
    let skip_blanks = |mut pos: usize| {
        while b.get(pos).copied().is_some_and(is_blank) {
            pos += 1;
        }
        pos
    };
    let mut fields = [""; 3];
    let mut pos = 0;
    for (k, slot) in fields.iter_mut().enumerate() {
        if k > 0 {
            // `pos` is at the end of the previous field: at a separator or the end of the line.
            pos = skip_blanks(pos);
            if b.get(pos).copied().is_some_and(is_delimiter) {
                pos = skip_blanks(pos + 1);
                if b.get(pos).is_none_or(|&c| is_delimiter(c)) {
                    return Err(LineProblem::EmptyField { field: k + 1 });
                }
            }
        } else if b.first().copied().is_some_and(is_delimiter) {
            return Err(LineProblem::EmptyField { field: 1 });
        }
        if pos >= b.len() {
            return Err(LineProblem::TooFewFields { found: k });
        }
        let start = pos;
        while b.get(pos).is_some_and(|&c| !is_separator(c)) {
            pos += 1;
        }
        // Both ends are at an ASCII byte or the end of the line, so on char boundaries.
        *slot = text
            .get(start..pos)
            .ok_or(LineProblem::EmptyField { field: k + 1 })?;
    }
    Ok(fields)
}

/// x, y, z from a trimmed, non-empty line.
fn parse_line(text: &str) -> Result<DVec3, LineProblem> {
    let fields = split_fields(text)?;
    let mut xyz = [0.0; 3];
    for (k, (field, value)) in fields.iter().zip(xyz.iter_mut()).enumerate() {
        *value = field.parse::<f64>().map_err(|_| LineProblem::NotANumber {
            field: k + 1,
            text: quote(field),
        })?;
    }
    Ok(DVec3::from_array(xyz))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::points::{read_points, Format};
    use std::io::Write;
    use std::path::PathBuf;

    fn parse(text: &str) -> Result<Vec<DVec3>, ReadError> {
        parse_text(Path::new("mem.xyz"), text.as_bytes())
    }

    fn v(x: f64, y: f64, z: f64) -> DVec3 {
        DVec3::new(x, y, z)
    }

    /// Writes `contents` to a temporary file named `name` and reads it back.
    fn read_file(
        name: &str,
        contents: &[u8],
    ) -> (tempfile::TempDir, PathBuf, Result<Vec<DVec3>, ReadError>) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(name);
        std::fs::File::create(&path)
            .unwrap()
            .write_all(contents)
            .unwrap();
        let result = read_points(&path).map(|cloud| {
            assert_eq!(cloud.format, Format::Text);
            cloud.points
        });
        (dir, path, result)
    }

    #[test]
    fn header_and_tabs() {
        let (_dir, _path, points) = read_file(
            "t.txt",
            b"X\tY\tZ\n9.149\t-1.110\t0.001\n9.222\t-1.122\t0.000\n0\t0\t1\n1\t1\t1\n",
        );
        assert_eq!(
            points.unwrap(),
            vec![
                v(9.149, -1.110, 0.001),
                v(9.222, -1.122, 0.0),
                v(0.0, 0.0, 1.0),
                v(1.0, 1.0, 1.0)
            ]
        );
    }

    #[test]
    fn spaces_commas_semicolons_and_mixes() {
        let expected = vec![v(1.0, 2.5, -3.0), v(4e2, 0.5, 6.0)];
        for text in [
            "1 2.5 -3\n4e2 .5 6\n",
            "1,2.5,-3\n4e2,.5,6",
            "1;2.5;-3\r\n4e2;.5;6\r\n",
            "1, 2.5, -3\n4e2 ,\t.5 ,6\n",
            "  1   2.5\t -3  \n\n4e2 0.5 6\n\n\n",
            "x,y,z,intensity\n1,2.5,-3,17\n4e2,0.5,6,18\n",
            "# a comment\n// another\nX Y Z\n1 2.5 -3\n   # indented comment\n4e2 0.5 6\n",
        ] {
            assert_eq!(parse(text).unwrap(), expected, "{text:?}");
        }
        let (_dir, _path, points) =
            read_file("c.CSV", b"1;2.5;-3;x;y\n4e2;0.5;6;;\n0;0;0;;\n0;1;0;a;b\n");
        let mut four = expected.clone();
        four.extend([v(0.0, 0.0, 0.0), v(0.0, 1.0, 0.0)]);
        assert_eq!(points.unwrap(), four);
    }

    #[test]
    fn extra_columns_are_ignored() {
        let points = parse("1 2 3 4 5 6\n7 8 9 red green blue\n").unwrap();
        assert_eq!(points, vec![v(1.0, 2.0, 3.0), v(7.0, 8.0, 9.0)]);
    }

    #[test]
    fn values_are_exactly_the_decimal_text() {
        let text = "121913.41 487434.07 1.86\n0.1 0.2 0.30000000000000004\n-113.1008529663086 -258.9327087402344 52.74216842651367\n";
        let points = parse(text).unwrap();
        for (line, p) in text.lines().zip(&points) {
            let want: Vec<f64> = line.split(' ').map(|f| f.parse().unwrap()).collect();
            assert_eq!(
                p.to_array().map(f64::to_bits),
                [want[0], want[1], want[2]].map(f64::to_bits)
            );
        }
    }

    /// A file of `lines` data lines after a header and a comment, big enough to be parsed in
    /// pieces; `bad` replaces the data line with that 0-based index.
    fn big_file(lines: usize, bad: Option<(usize, &str)>) -> String {
        let mut text = String::from("X Y Z\n# scanned\n");
        for i in 0..lines {
            match bad {
                Some((at, line)) if at == i => text.push_str(line),
                _ => text.push_str(&format!("{}.{:03} {} -{}.5\r", i % 997, i % 1000, i, i / 7)),
            }
            text.push('\n');
            if i % 5000 == 0 {
                text.push_str("\n  // a comment between pieces\n");
            }
        }
        text
    }

    /// The same points whether a file is parsed in pieces or in one.
    #[test]
    fn pieces_give_the_points_of_one_piece() {
        let text = big_file(120_000, None);
        assert!(text.len() > 2 * PARALLEL_MIN_BYTES);
        let pieces = parse_in_parallel(Path::new("big.xyz"), text.as_bytes()).unwrap();
        let mut whole = Vec::new();
        parse_lines(Path::new("big.xyz"), text.as_bytes(), true, &mut whole).unwrap();
        assert_eq!(pieces.len(), 120_000);
        assert_eq!(pieces, whole);
        assert_eq!(parse(&text).unwrap(), whole);
    }

    /// A problem deep in a big file is named with its line and point counted from the file's
    /// start, as in a small file; so is a header-like line far from the start.
    #[test]
    fn a_problem_in_a_later_piece_names_its_line_and_point() {
        let extra_lines = |i: usize| 2 * (i / 5000 + 1); // the blank and comment lines before it
        let i = 100_001;
        let line = 2 + i + 1 + extra_lines(i);
        let text = big_file(120_000, Some((i, "1 2 nan")));
        // Parsed in pieces; the line is in the last sixth of the file, past the first piece (at
        // most a quarter of the file, or MIN_PIECE_BYTES, which is less here).
        assert!(text.len() > PARALLEL_MIN_BYTES && text.len() / 4 > MIN_PIECE_BYTES);
        let err = parse(&text).unwrap_err();
        match &err {
            ReadError::NonFinite {
                index, line: at, ..
            } => {
                assert_eq!(*index, i);
                assert_eq!(*at, Some(line));
            }
            other => panic!("{other}"),
        }
        let err = parse(&big_file(120_000, Some((i, "x y z")))).unwrap_err();
        match &err {
            ReadError::BadLine {
                line: at, problem, ..
            } => {
                assert_eq!(*at, line);
                assert!(
                    matches!(problem, LineProblem::HeaderAfterData { .. }),
                    "{problem:?}"
                );
            }
            other => panic!("{other}"),
        }
    }

    #[test]
    fn a_bad_line_names_its_line_number() {
        let text = "X Y Z\n1 2 3\n1 2 3\n\n# c\n1 2 3\n1 2 oops\n1 2 3\n";
        let (_dir, path, result) = read_file("bad.xyz", text.as_bytes());
        let err = result.unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("line 7"), "{msg}");
        assert!(msg.contains("oops"), "{msg}");
        assert!(msg.contains(&path.display().to_string()), "{msg}");
        match err {
            ReadError::BadLine { line, problem, .. } => {
                assert_eq!(line, 7);
                assert_eq!(
                    problem,
                    LineProblem::NotANumber {
                        field: 3,
                        text: "oops".into()
                    }
                );
            }
            other => panic!("unexpected {other:?}"),
        }
    }

    #[test]
    fn too_few_and_empty_fields() {
        let err = parse("1 2 3\n4 5\n").unwrap_err();
        assert!(
            matches!(
                err,
                ReadError::BadLine {
                    line: 2,
                    problem: LineProblem::TooFewFields { found: 2 },
                    ..
                }
            ),
            "{err:?}"
        );
        let err = parse("1,,3\n").unwrap_err();
        assert!(
            matches!(
                err,
                ReadError::BadLine {
                    line: 1,
                    problem: LineProblem::EmptyField { field: 2 },
                    ..
                }
            ),
            "{err:?}"
        );
        let err = parse("1,2,\n").unwrap_err();
        assert!(
            matches!(
                err,
                ReadError::BadLine {
                    problem: LineProblem::EmptyField { field: 3 },
                    ..
                }
            ),
            "{err:?}"
        );
        let err = parse(",1,2,3\n").unwrap_err();
        assert!(
            matches!(
                err,
                ReadError::BadLine {
                    problem: LineProblem::EmptyField { field: 1 },
                    ..
                }
            ),
            "{err:?}"
        );
        // Only the first content line may be a header.
        let err = parse("1 2 3\nX Y Z\n").unwrap_err();
        assert!(
            matches!(
                err,
                ReadError::BadLine {
                    line: 2,
                    problem: LineProblem::HeaderAfterData { .. },
                    ..
                }
            ),
            "{err:?}"
        );
        assert!(err.to_string().contains("header line"), "{err}");
        // A first line with a number in it is data, not a header.
        let err = parse("1 2 abc\n4 5 6\n").unwrap_err();
        assert!(matches!(err, ReadError::BadLine { line: 1, .. }), "{err:?}");
    }

    #[test]
    fn non_finite_values_are_errors() {
        for text in [
            "1 2 3\n4 NaN 6\n",
            "1 2 3\n4 5 inf\n",
            "1 2 3\n-infinity 5 6\n",
            "1 2 3\n1e400 0 0\n",
        ] {
            let err = parse(text).unwrap_err();
            match &err {
                ReadError::NonFinite { index, line, .. } => {
                    assert_eq!((*index, *line), (1, Some(2)), "{text:?}");
                }
                other => panic!("{text:?}: unexpected {other:?}"),
            }
            assert!(err.to_string().contains("point 1 (line 2)"), "{err}");
        }
    }

    #[test]
    fn empty_files_and_header_only_files_hold_no_points() {
        for text in ["", "\n\n", "X Y Z\n", "# only a comment\n  \n"] {
            assert!(
                matches!(parse(text), Err(ReadError::NoPoints { .. })),
                "{text:?}"
            );
        }
        let (_dir, _path, result) = read_file("empty.xyz", b"");
        assert!(matches!(result, Err(ReadError::Empty { .. })));
        let (_dir, _path, result) = read_file("header.xyz", b"X Y Z\n");
        assert!(matches!(result, Err(ReadError::NoPoints { .. })));
    }

    #[test]
    fn invalid_utf8_names_the_line() {
        let err = parse_text(Path::new("m.txt"), b"1 2 3\n4 5 \xff6\n").unwrap_err();
        assert!(
            matches!(
                err,
                ReadError::NotUtf8 {
                    line: 2,
                    column: 5,
                    ..
                }
            ),
            "{err:?}"
        );
    }

    #[test]
    fn a_byte_order_mark_is_skipped() {
        let points = parse_text(Path::new("m.txt"), b"\xEF\xBB\xBFX Y Z\n1 2 3\n").unwrap();
        assert_eq!(points, vec![v(1.0, 2.0, 3.0)]);
    }

    #[test]
    fn long_bad_lines_are_quoted_in_part() {
        let line = format!("1 2 {}", "z".repeat(10_000));
        let err = parse(&line).unwrap_err();
        assert!(err.to_string().len() < 600, "{}", err.to_string().len());
    }
}
