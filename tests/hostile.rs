//! Hostile input, as a user's pipeline produces it, through the real binary: every case must end
//! in its documented exit code with a first stderr line that names the file and the specific
//! problem, no panic text, no temporary file left behind, and an earlier output file untouched
//! (or, for the success cases, replaced by a complete one).
//!
//! Every case is built in code in a temporary folder. With `CROWNSHAPE_HOSTILE_TABLE=path` the
//! test also writes the table of cases (exit code and first line of the message) as markdown to
//! `path`; `tests/hostile_table.sh` puts it into docs/HOSTILE.md.
#![cfg(all(feature = "cgal", feature = "cli"))]

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

mod common;

use common::las::las_bytes;
use crownshape::output::read_mesh;

/// The bytes every case's output file holds before the run.
const OLD_OUTPUT: &[u8] = b"ply\nformat ascii 1.0\ncomment an earlier good result\nend_header\n";

/// One hostile case.
struct Case {
    /// What is hostile about it.
    name: &'static str,
    /// The arguments after the program name; `$IN` is the input, `$OUT` the output, `$DIR` the
    /// folder.
    args: Vec<String>,
    /// The input file's name (in the case's folder) and bytes; `None` for no file.
    input: (&'static str, Option<Vec<u8>>),
    /// The expected exit code.
    code: i32,
    /// Substrings the first line of stderr must hold.
    expect: Vec<&'static str>,
}

fn case(
    name: &'static str,
    file: &'static str,
    bytes: impl Into<Vec<u8>>,
    code: i32,
    expect: &[&'static str],
) -> Case {
    Case {
        name,
        args: reconstruct(),
        input: (file, Some(bytes.into())),
        code,
        expect: expect.to_vec(),
    }
}

fn reconstruct() -> Vec<String> {
    ["reconstruct", "$IN", "-o", "$OUT", "-q"]
        .map(String::from)
        .to_vec()
}

impl Case {
    fn with_args(mut self, args: &[&str]) -> Self {
        self.args = args.iter().map(|s| s.to_string()).collect();
        self
    }
    fn plus(mut self, extra: &[&str]) -> Self {
        self.args.extend(extra.iter().map(|s| s.to_string()));
        self
    }
}

/// A small, valid crown-like cloud: points on a lumpy sphere, millimetre decimals.
fn good_points(n: usize, offset: [f64; 3]) -> Vec<[f64; 3]> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let phi = golden * i as f64;
            let scale = 3.0 + 0.4 * (5.0 * phi).sin() * z;
            let q = |v: f64| (v * 1000.0).round() / 1000.0;
            [
                q(offset[0] + scale * r * phi.cos()),
                q(offset[1] + scale * r * phi.sin()),
                q(offset[2] + 4.0 + scale * z),
            ]
        })
        .collect()
}

fn text(points: &[[f64; 3]]) -> String {
    points
        .iter()
        .map(|p| format!("{} {} {}\n", p[0], p[1], p[2]))
        .collect()
}

fn ply_binary(points: &[[f64; 3]], declared: usize, ty: &str) -> Vec<u8> {
    let mut out = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex {declared}\nproperty {ty} x\n\
         property {ty} y\nproperty {ty} z\nend_header\n"
    )
    .into_bytes();
    for p in points {
        for v in p {
            match ty {
                "double" => out.extend(v.to_le_bytes()),
                "float" => out.extend((*v as f32).to_le_bytes()),
                _ => out.extend((*v as i32).to_le_bytes()),
            }
        }
    }
    out
}

fn ply_ascii(points: &[[f64; 3]], declared: usize) -> Vec<u8> {
    let mut out = format!(
        "ply\nformat ascii 1.0\nelement vertex {declared}\nproperty double x\n\
         property double y\nproperty double z\nend_header\n"
    );
    out.push_str(&text(points));
    out.into_bytes()
}

/// Overwrites the LAS header's legacy point count (bytes 107..111).
fn set_las_count(mut bytes: Vec<u8>, count: u32) -> Vec<u8> {
    bytes[107..111].copy_from_slice(&count.to_le_bytes());
    bytes
}

fn cases() -> Vec<Case> {
    let good = good_points(400, [0.0; 3]);
    let geo = good_points(400, [512_345.0, 5_123_456.0, 0.0]);
    let good_text = text(&good);
    let las = las_bytes(&good, (1, 2), [0.0; 3], false);
    let laz = las_bytes(&good, (1, 2), [0.0; 3], true);
    let mut cases = vec![
        // The format and the file system.
        Case {
            name: "missing input path",
            args: reconstruct(),
            input: ("missing.xyz", None),
            code: 2,
            expect: vec!["missing.xyz", "cannot read the file", "No such file"],
        },
        Case {
            name: "input is a directory",
            args: reconstruct(),
            input: ("folder.xyz", None),
            code: 2,
            expect: vec!["folder.xyz", "is a directory"],
        },
        case("unknown extension", "scan.e57", good_text.clone(), 2, &["scan.e57", "unsupported file extension '.e57'"]),
        case("empty text file", "empty.xyz", "", 2, &["empty.xyz", "empty (0 bytes)"]),
        case("empty PLY file", "empty.ply", "", 2, &["empty.ply", "empty (0 bytes)"]),
        case("empty LAS file", "empty.las", "", 2, &["empty.las", "empty (0 bytes)"]),
        case("header line only", "header.csv", "x,y,z\n", 2, &["header.csv", "holds no points"]),
        case("comments and blank lines only", "comments.txt", "# exported\n\n// nothing\n", 2, &["comments.txt", "holds no points"]),
        case("LAS file named .xyz", "scan.xyz", las.clone(), 2, &["scan.xyz", "is a LAS file", "rename it"]),
        case("PLY file named .txt", "scan.txt", ply_ascii(&good, good.len()), 2, &["scan.txt", "is a PLY file"]),
        case("text file named .las", "scan.las", good_text.clone(), 2, &["scan.las", "not LAS/LAZ", "LASF"]),
        case("text file named .ply", "scan.ply", good_text.clone(), 2, &["scan.ply", "not PLY"]),
        case("binary junk named .xyz (an executable)", "junk.xyz", [b"\x7fELF\x02\x01\x01\x00".as_slice(), &(0..4096u32).map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8).collect::<Vec<u8>>()].concat(), 2, &["junk.xyz", "binary data", "NUL byte"]),
        case("non-UTF-8 text (Latin-1 comment in a data line)", "latin1.xyz", [b"1 2 3\n4 5 6 \xe9t\xe9\n".as_slice(), good_text.as_bytes()].concat(), 2, &["latin1.xyz", "line 2", "invalid UTF-8"]),
        // Values.
        case("NaN coordinate", "nan.xyz", format!("{good_text}1 nan 2\n"), 2, &["nan.xyz", "point 400 (line 401)", "not finite"]),
        case("infinite coordinate", "inf.txt", format!("1 2 3\n-inf 0 0\n{good_text}"), 2, &["inf.txt", "point 1 (line 2)", "not finite"]),
        case("coordinate overflowing f64 (1e400)", "huge.xyz", format!("{good_text}1e400 0 0\n"), 2, &["huge.xyz", "line 401", "not finite"]),
        case("coordinate beyond the exact-predicate range (1e31)", "far.xyz", format!("{good_text}1e31 0 0\n"), 2, &["far.xyz", "point 400 (line 401)", "out of range", "1e30"]),
        case("tiny nonzero coordinate (1e-35)", "tiny.xyz", format!("1e-35 0 0\n{good_text}"), 2, &["tiny.xyz", "point 0 (line 1)", "out of range", "1e-30"]),
        // Geometry.
        case("one point, a million copies", "million.xyz", "512345.678 5123456.789 12.5\n".repeat(1_000_000), 2, &["million.xyz", "fewer than four distinct points", "1000000 points, 1 distinct"]),
        case("three distinct points, repeated", "three.xyz", "0 0 0\n1 0 0\n0 1 0\n".repeat(50), 2, &["three.xyz", "150 points, 3 distinct"]),
        case("all points collinear", "line.xyz", (0..100).map(|i| format!("{} {} {}\n", i, 2 * i, -3 * i)).collect::<String>(), 2, &["line.xyz", "collinear", "points 0 and 1"]),
        case("a single flat wall of points", "wall.xyz", (0..10_000).map(|i| format!("{} 7.25 {}\n", i % 100, i / 100)).collect::<String>(), 2, &["wall.xyz", "all 10000 points are coplanar"]),
        case("twelve points on a line up to LAS rounding, near x = 5e5", "lasline.xyz", [3, 41, 90, 211, 305, 477, 512, 800, 1203, 1500, 2044, 2999].iter().map(|&k: &i32| format!("{:.3} {:.3} {:.3}\n", 500_000.0 + 0.002 * f64::from(k), 4_100_000.0 + 0.001 * f64::from(k), 1_500.0 + 0.003 * f64::from(k))).collect::<String>(), 2, &["lasline.xyz", "lie on a line to within", "too thin for a crown"]),
        case("a tilted plane, exactly", "tilted.csv", (0..900).map(|i| { let (s, t) = (i % 30, i / 30); format!("{s},{t},{}\n", 3 * s - 2 * t + 5) }).collect::<String>(), 2, &["tilted.csv", "coplanar"]),
        // Text structure.
        case("a field that is not a number", "word.xyz", format!("1 2 3\n4 5 six\n{good_text}"), 2, &["word.xyz", "line 2", "field 3 (\"six\") is not a number"]),
        case("a line with two fields", "short.xyz", format!("{good_text}1 2\n"), 2, &["short.xyz", "line 401", "expected three fields x y z, found 2"]),
        case("an empty CSV field", "gap.csv", format!("x,y,z\n1,,3\n{good_text}"), 2, &["gap.csv", "line 2", "field 2 is empty"]),
        case("a second header mid-file (two exports concatenated)", "twice.csv", format!("X,Y,Z\n{}X,Y,Z\n{}", text(&good[..200]).replace(' ', ","), text(&good[200..]).replace(' ', ",")), 2, &["twice.csv", "line 202", "header line", "only the first line may be a header"]),
        // PLY.
        case("binary PLY cut short (disk full)", "cut.ply", { let b = ply_binary(&good, good.len(), "double"); b[..b.len() - 100].to_vec() }, 2, &["cut.ply", "truncated PLY file"]),
        case("PLY header declares more vertices than the ASCII body holds", "more.ply", ply_ascii(&good, good.len() + 10), 2, &["more.ply", "declares 410 'vertex' elements but the body ends after 400"]),
        case("PLY body longer than its header says", "less.ply", ply_ascii(&good, good.len() - 10), 2, &["less.ply", "after the last element"]),
        case("PLY with integer coordinates", "int.ply", ply_binary(&good, good.len(), "int"), 2, &["int.ply", "type int; expected float or double"]),
        case("PLY without a vertex element", "novertex.ply", "ply\nformat ascii 1.0\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n", 2, &["novertex.ply", "no 'vertex' element"]),
        case("PLY header cut off", "header.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 10\nproperty float x\n", 2, &["header.ply", "invalid PLY header: no 'end_header' line"]),
        case("NaN in a binary PLY", "nan.ply", { let mut p = good.clone(); p[3][1] = f64::NAN; ply_binary(&p, p.len(), "double") }, 2, &["nan.ply", "point 3", "not finite"]),
        // LAS and LAZ.
        case("LAS cut short", "cut.las", las[..las.len() - 50].to_vec(), 2, &["cut.las", "declares 400 points but the file holds 398"]),
        case("LAS header claims more points than the file holds", "many.las", set_las_count(las.clone(), 600), 2, &["many.las", "declares 600 points but the file holds 400"]),
        case("LAS header claims fewer points than the file holds", "few.las", set_las_count(las.clone(), 300), 2, &["few.las", "declares 300 points but the file holds 400"]),
        case("LAZ cut short", "cut.laz", laz[..laz.len() / 2].to_vec(), 2, &["cut.laz", "the point data ends early", "400 points the LAS header declares"]),
        case("LAZ header claims more points than the data holds", "many.laz", set_las_count(laz.clone(), 600), 2, &["many.laz", "the point data ends early", "600 points"]),
        case("LAZ with corrupt compressed data", "corrupt.laz", { let mut b = laz.clone(); let n = b.len(); for k in (n / 2..n - 100).step_by(7) { b[k] ^= 0x5a; } b }, 2, &["corrupt.laz", "LAS"]),
        // Outputs and arguments.
        case("output folder does not exist", "good.xyz", good_text.clone(), 2, &["directory", "does not exist"]).with_args(&["reconstruct", "$IN", "-o", "$DIR/no/such/dir/crown.ply", "-q"]),
        case("output would overwrite the input", "good.ply", ply_ascii(&good, good.len()), 2, &["good.ply", "is the input file; refusing to overwrite it"]).with_args(&["reconstruct", "$IN", "-o", "$IN", "-q"]),
        case("output is a directory", "good.xyz", good_text.clone(), 2, &["is a directory"]).with_args(&["reconstruct", "$IN", "-o", "$DIR", "-q"]),
        case("unsupported output format", "good.xyz", good_text.clone(), 2, &["crown.stl", "unsupported extension"]).with_args(&["reconstruct", "$IN", "-o", "$DIR/crown.stl", "-q"]),
        case("negative --alpha", "good.xyz", good_text.clone(), 2, &["--alpha must be a positive finite radius"]).plus(&["--alpha=-1"]),
        case("--max-points exceeded", "good.xyz", good_text.clone(), 3, &["good.xyz", "400 points exceed the limit of 100 points", "--max-points"]).plus(&["--max-points", "100"]),
        case("--max-memory exceeded", "good.xyz", good_text.clone(), 3, &["good.xyz", "above the memory limit of 100.0 KiB (the limit given); raise it with --max-memory"]).plus(&["--max-memory", "100K"]),
        case("--max-memory smaller than the file", "good.xyz", good_text.clone(), 3, &["cannot read", "good.xyz", "exceed the memory limit of 1.0 KiB (the limit given) before any point is read; raise it with --max-memory"]).plus(&["--max-memory", "1K"]),
        case("--max-memory not a size", "good.xyz", good_text.clone(), 2, &["invalid value '8Q' for '--max-memory <SIZE>'"]).plus(&["--max-memory", "8Q"]),
        case("triangulate on a flat wall (every triangulating command validates)", "wall.xyz", (0..100).map(|i| format!("{} 1 {}\n", i % 10, i / 10)).collect::<String>(), 2, &["wall.xyz", "coplanar"]).with_args(&["triangulate", "$IN", "-q"]),
        case("interval on a cut LAS", "cut.las", las[..las.len() - 50].to_vec(), 2, &["cut.las", "declares 400 points"]).with_args(&["interval", "$IN", "-q"]),
        // Controls: hostile-looking but valid.
        case("valid cloud (control)", "good.xyz", good_text.clone(), 0, &[]),
        case("georeferenced cloud near (5e5, 5e6) (control)", "geo.csv", format!("X,Y,Z\n{}", text(&geo).replace(' ', ",")), 0, &[]),
        case("valid LAZ (control)", "good.laz", laz.clone(), 0, &[]),
    ];
    cases.sort_by_key(|c| c.code == 0);
    cases
}

fn substitute(arg: &str, dir: &Path, input: &Path, output: &Path) -> String {
    arg.replace("$IN", &input.display().to_string())
        .replace("$OUT", &output.display().to_string())
        .replace("$DIR", &dir.display().to_string())
}

/// Names in `dir`, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// The outcome of one case, for the table.
struct Row {
    name: &'static str,
    command: String,
    code: i32,
    first_line: String,
    seconds: f64,
}

fn run_case(c: &Case, root: &Path, k: usize) -> Row {
    let dir = root.join(format!("case{k:02}"));
    std::fs::create_dir(&dir).unwrap();
    let input = dir.join(c.input.0);
    match &c.input.1 {
        Some(bytes) => std::fs::write(&input, bytes).unwrap(),
        None if c.input.0.starts_with("folder") => std::fs::create_dir(&input).unwrap(),
        None => {}
    }
    let output = dir.join("crown.ply");
    std::fs::write(&output, OLD_OUTPUT).unwrap();
    let before = listing(&dir);
    let args: Vec<String> = c
        .args
        .iter()
        .map(|a| substitute(a, &dir, &input, &output))
        .collect();
    let start = Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_crownshape"))
        .args(&args)
        .output()
        .unwrap();
    let seconds = start.elapsed().as_secs_f64();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let first_line = stderr.lines().next().unwrap_or("").to_string();
    let code = out.status.code().unwrap_or(-1);
    let what = format!("case {k} ({}): {args:?}\nstderr: {stderr}", c.name);

    assert_eq!(code, c.code, "{what}");
    assert!(!stderr.contains("panicked"), "{what}");
    assert!(!stderr.contains("RUST_BACKTRACE"), "{what}");
    for e in &c.expect {
        assert!(first_line.contains(e), "{what}\nfirst line lacks {e:?}");
    }
    if c.code != 0 {
        assert!(
            first_line.starts_with("crownshape: error: ") || first_line.starts_with("error: "),
            "{what}"
        );
        // Nothing written, nothing left behind, the earlier output as it was.
        assert_eq!(std::fs::read(&output).unwrap(), OLD_OUTPUT, "{what}");
        assert_eq!(listing(&dir), before, "{what}");
    } else {
        let bytes = std::fs::read(&output).unwrap();
        assert!(
            bytes.starts_with(b"ply\nformat binary_little_endian"),
            "{what}"
        );
        let mesh = read_mesh(&output).unwrap_or_else(|e| panic!("{what}: {e}"));
        assert!(!mesh.faces.is_empty(), "{what}");
        assert_eq!(listing(&dir), before, "{what}");
    }
    let shown = |s: &str| s.replace(&dir.display().to_string(), "$DIR");
    Row {
        name: c.name,
        command: args.iter().map(|a| shown(a)).collect::<Vec<_>>().join(" "),
        code,
        first_line: shown(&first_line),
        seconds,
    }
}

fn markdown(rows: &[Row]) -> String {
    let mut out = String::from(
        "| # | hostile case | command (`$DIR`: the case's folder) | exit | first line of stderr | s |\n\
         |---:|---|---|---:|---|---:|\n",
    );
    let cell = |s: &str| s.replace('|', "\\|");
    for (k, r) in rows.iter().enumerate() {
        writeln!(
            out,
            // Double backticks: some messages quote with single ones.
            "| {} | {} | ``crownshape {}`` | {} | ``{}`` | {:.2} |",
            k + 1,
            cell(r.name),
            cell(&r.command),
            r.code,
            cell(&r.first_line),
            r.seconds
        )
        .unwrap();
    }
    out
}

#[test]
fn hostile_cases_end_in_a_clear_error_and_leave_outputs_intact() {
    let root = tempfile::tempdir().unwrap();
    let cases = cases();
    assert!(cases.len() >= 40, "{}", cases.len());
    let mut rows = Vec::new();
    let mut failures = Vec::new();
    for (k, c) in cases.iter().enumerate() {
        match std::panic::catch_unwind(|| run_case(c, root.path(), k + 1)) {
            Ok(row) => rows.push(row),
            Err(e) => failures.push(
                e.downcast_ref::<String>()
                    .cloned()
                    .unwrap_or_else(|| c.name.to_string()),
            ),
        }
    }
    assert!(
        failures.is_empty(),
        "{} failed:\n{}",
        failures.len(),
        failures.join("\n\n")
    );
    // A million copies of one point are refused quickly (a linear scan, not a triangulation).
    let million = rows.iter().find(|r| r.name.contains("million")).unwrap();
    assert!(million.seconds < 10.0, "{}", million.seconds);
    if let Some(path) = std::env::var_os("CROWNSHAPE_HOSTILE_TABLE") {
        std::fs::write(PathBuf::from(path), markdown(&rows)).unwrap();
    }
}
