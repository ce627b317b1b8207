//! The binary as a user runs it: outputs, report, stdout/stderr discipline, exit codes.
#![cfg(all(feature = "cgal", feature = "cli"))]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crownshape::output::read_mesh;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_crownshape"))
}

fn sample() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/sample_tree.xyz")
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A JSON file written by the binary.
fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn reconstruct_writes_mesh_report_and_boundary_points() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("crown.ply");
    let report = dir.path().join("crown.json");
    let boundary = dir.path().join("boundary.xyz");
    let o = run(&[
        "reconstruct",
        s(&sample()),
        "-o",
        s(&mesh),
        "--report",
        s(&report),
        "--boundary-points",
        s(&boundary),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(o.stdout.is_empty(), "stdout carries data only");
    let err = stderr(&o);
    assert!(err.contains("points on boundary"), "{err}");

    let json = read_json(&report);
    for key in [
        "input",
        "points",
        "unique_points",
        "backend",
        "alpha",
        "interval",
        "search",
        "faces",
        "boundary_points",
        "components",
        "genus",
        "volume",
        "area",
        "timings",
    ] {
        assert!(json.get(key).is_some(), "report lacks {key}");
    }
    assert_eq!(json["points"], 19999);
    assert_eq!(json["backend"], "cgal");
    assert_eq!(json["search"]["method"], "exact");
    assert_eq!(json["valid"], true);
    let a = json["interval"]["a"].as_f64().unwrap();
    let b = json["interval"]["b"].as_f64().unwrap();
    let alpha = json["alpha"].as_f64().unwrap();
    assert!(a <= alpha && alpha <= b);
    let step = &json["search"]["steps"][0];
    for key in [
        "alpha",
        "valid",
        "open_edges",
        "nonmanifold_edges",
        "nonmanifold_vertices",
        "uncovered_points",
    ] {
        assert!(step.get(key).is_some(), "step lacks {key}");
    }
    for key in [
        "read_s",
        "triangulate_s",
        "classify_s",
        "interval_s",
        "search_s",
        "write_s",
        "total_s",
    ] {
        assert!(json["timings"][key].as_f64().unwrap() >= 0.0);
    }

    // The binary PLY: its counts agree with the report.
    assert!(std::fs::read(&mesh)
        .unwrap()
        .starts_with(b"ply\nformat binary_little_endian 1.0\n"));
    let crown = read_mesh(&mesh).unwrap();
    let faces = json["faces"].as_u64().unwrap();
    let bp = json["boundary_points"].as_u64().unwrap();
    assert_eq!(crown.faces.len() as u64, faces);
    assert_eq!(crown.vertices.len() as u64, bp);
    let lines = std::fs::read_to_string(&boundary).unwrap();
    assert_eq!(lines.lines().filter(|l| !l.is_empty()).count() as u64, bp);

    // Passing the reported alpha back reproduces the same crown.
    let again = dir.path().join("again.off");
    let o = run(&[
        "reconstruct",
        s(&sample()),
        "-o",
        s(&again),
        "--alpha",
        &alpha.to_string(),
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(o.stderr.is_empty(), "-q is quiet: {}", stderr(&o));
    let again = read_mesh(&again).unwrap();
    assert_eq!(
        [again.vertices.len(), again.faces.len()].map(|n| n as u64),
        [bp, faces]
    );
}

#[test]
fn bisect_alpha_is_never_below_exact() {
    let dir = tempfile::tempdir().unwrap();
    let mut alphas = Vec::new();
    for method in ["exact", "bisect"] {
        let report = dir.path().join(format!("{method}.json"));
        let o = run(&[
            "reconstruct",
            s(&sample()),
            "-o",
            s(&dir.path().join(format!("{method}.obj"))),
            "--search",
            method,
            "--report",
            s(&report),
            "-q",
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let json = read_json(&report);
        assert_eq!(json["search"]["method"], method);
        alphas.push(json["alpha"].as_f64().unwrap());
    }
    assert!(alphas[0] <= alphas[1], "{alphas:?}");
}

#[test]
fn interval_and_triangulate_print_data_on_stdout() {
    let o = run(&["interval", s(&sample()), "-q"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    let keys: Vec<&str> = out
        .lines()
        .map(|l| l.split_whitespace().next().unwrap())
        .collect();
    assert_eq!(keys, ["r_min", "r_max", "A", "B"]);
    let vals: Vec<f64> = out
        .lines()
        .map(|l| l.split_whitespace().nth(1).unwrap().parse().unwrap())
        .collect();
    assert!((vals[2] - 0.9 * vals[0]).abs() <= 1e-12 * vals[2].abs());
    assert!((vals[3] - 1.1 * vals[1]).abs() <= 1e-12 * vals[3].abs());

    let dir = tempfile::tempdir().unwrap();
    let tets = dir.path().join("tets.txt");
    let o = run(&["triangulate", s(&sample()), "--tets", s(&tets), "-q"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    let cells: usize = out
        .lines()
        .find_map(|l| l.strip_prefix("cells "))
        .unwrap()
        .parse()
        .unwrap();
    let text = std::fs::read_to_string(&tets).unwrap();
    let rows: Vec<Vec<u32>> = text
        .lines()
        .map(|l| l.split(' ').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), cells);
    assert!(rows
        .iter()
        .all(|r| r.len() == 4 && r.windows(2).all(|w| w[0] < w[1])));
    assert!(
        rows.windows(2).all(|w| w[0] < w[1]),
        "lines sorted, no repeats"
    );
    assert!(rows.iter().flatten().all(|&i| i < 19999));
}

#[test]
fn bad_input_exits_2_and_names_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.ply");

    let missing = dir.path().join("nope.xyz");
    let o = run(&["reconstruct", s(&missing), "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("nope.xyz"), "{}", stderr(&o));

    let bad = dir.path().join("bad.xyz");
    std::fs::write(&bad, "0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 1 x\n").unwrap();
    let o = run(&["reconstruct", s(&bad), "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("bad.xyz") && e.contains('5'), "{e}");

    let flat = dir.path().join("flat.xyz");
    std::fs::write(&flat, "0 0 0\n1 0 0\n0 1 0\n1 1 0\n2 3 0\n").unwrap();
    let o = run(&["reconstruct", s(&flat), "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("coplanar"), "{}", stderr(&o));
    assert!(!out.exists(), "nothing written on failure");

    let o = run(&[
        "reconstruct",
        s(&sample()),
        "-o",
        s(&dir.path().join("x.stl")),
    ]);
    assert_eq!(o.status.code(), Some(2));

    let o = run(&["reconstruct", s(&sample()), "--alpha", "-1", "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));

    let o = run(&["frobnicate"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn refuses_to_overwrite_the_input_and_keeps_old_outputs_on_failure() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("cloud.xyz");
    std::fs::copy(sample(), &input).unwrap();
    let before = std::fs::read(&input).unwrap();
    let o = run(&["reconstruct", s(&input), "-o", s(&input)]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(std::fs::read(&input).unwrap(), before);

    // A good mesh stays untouched when a later run fails on bad input.
    let mesh = dir.path().join("crown.obj");
    std::fs::write(&mesh, "good").unwrap();
    let bad = dir.path().join("bad.txt");
    std::fs::write(&bad, "x y z\n1 2 3\n4 5 nan\n").unwrap();
    let o = run(&["reconstruct", s(&bad), "-o", s(&mesh)]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(std::fs::read_to_string(&mesh).unwrap(), "good");
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains("tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn spectrum_prints_the_curve_and_writes_csv() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("curve.csv");
    let report = dir.path().join("r.json");
    let o = run(&[
        "reconstruct",
        s(&sample()),
        "-o",
        s(&dir.path().join("m.ply")),
        "--report",
        s(&report),
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let json = read_json(&report);
    let exact_alpha = json["alpha"].as_f64().unwrap();

    let o = run(&[
        "spectrum",
        s(&sample()),
        "--samples",
        "12",
        "--csv",
        s(&csv),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let table = String::from_utf8(o.stdout).unwrap();
    assert!(table.lines().next().unwrap().contains("alpha"));
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<Vec<&str>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert!(rows.len() >= 12, "{}", rows.len());
    assert_eq!(table.lines().count(), rows.len() + 1);
    let alphas: Vec<f64> = rows.iter().map(|r| r[0].parse().unwrap()).collect();
    assert!(alphas.windows(2).all(|w| w[0] < w[1]));
    // The exact search's alpha is sampled, valid, with the same face count; nothing below it is
    // valid.
    let at = alphas.iter().position(|&a| a == exact_alpha).unwrap();
    assert_eq!(rows[at][1], "true");
    assert_eq!(rows[at][3], json["faces"].to_string());
    assert!(rows[..at].iter().all(|r| r[1] == "false"));
}

#[test]
fn local_method_writes_face_alphas_and_reports_what_it_did() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("local.ply");
    let report = dir.path().join("local.json");
    let o = run(&[
        "reconstruct",
        s(&sample()),
        "--method",
        "local",
        "-o",
        s(&mesh),
        "--report",
        s(&report),
        "--ascii",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(o.stdout.is_empty());
    let err = stderr(&o);
    for part in ["method local", "alpha0", "cells added", "global alpha"] {
        assert!(err.contains(part), "{part}: {err}");
    }

    let json = read_json(&report);
    assert_eq!(json["valid"], true);
    assert_eq!(json["search"]["method"], "local");
    assert!(json["alpha_squared"].is_null(), "no alpha shape: {json}");
    let local = &json["local"];
    let alpha0 = local["alpha0"].as_f64().unwrap();
    assert!(alpha0 > 0.0);
    assert_eq!(json["alpha"].as_f64().unwrap(), alpha0);
    for key in [
        "start_cells",
        "cells_added",
        "cells_removed",
        "cavity_cells",
    ] {
        assert!(local[key].as_u64().is_some(), "{key}: {local}");
    }
    let faces = json["faces"].as_u64().unwrap();
    let histogram = local["face_alpha_histogram"].as_array().unwrap();
    let binned: u64 = histogram.iter().map(|b| b["faces"].as_u64().unwrap()).sum();
    assert_eq!(binned, faces);
    assert_eq!(histogram[0]["from"].as_f64().unwrap(), alpha0);
    let global = &local["global"];
    let ratio = global["volume_ratio"].as_f64().unwrap();
    let volume = json["volume"].as_f64().unwrap();
    approx::assert_relative_eq!(
        ratio,
        volume / global["volume"].as_f64().unwrap(),
        max_relative = 1e-12
    );

    // The ASCII PLY carries one alpha per face, none below alpha0, the largest as reported.
    assert!(std::fs::read(&mesh)
        .unwrap()
        .starts_with(b"ply\nformat ascii 1.0\n"));
    let alphas = read_mesh(&mesh)
        .unwrap()
        .face_alpha
        .expect("an alpha per face");
    assert_eq!(alphas.len() as u64, faces);
    assert!(alphas.iter().all(|&a| a >= alpha0));
    let max = alphas.iter().copied().fold(0.0, f64::max);
    assert_eq!(max, local["max_face_alpha"].as_f64().unwrap());

    // A given alpha0 is used as given.
    let o = run(&[
        "reconstruct",
        s(&sample()),
        "--method",
        "local",
        "--alpha0",
        "0.5",
        "-o",
        s(&mesh),
        "--report",
        s(&report),
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let json = read_json(&report);
    assert_eq!(json["local"]["alpha0"].as_f64(), Some(0.5));
}

#[test]
fn method_options_are_refused_where_they_do_not_apply() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("m.ply");
    let input = sample();
    for (args, named) in [
        (vec!["--method", "local", "--alpha", "1"], "--alpha"),
        (
            vec!["--method", "local", "--single-component"],
            "--single-component",
        ),
        (vec!["--method", "local", "--search", "bisect"], "--search"),
        (vec!["--alpha0", "1"], "--alpha0"),
        (vec!["--keep-cavities"], "--keep-cavities"),
        (vec!["--method", "local", "--alpha0=0"], "--alpha0"),
    ] {
        let mut all = vec!["reconstruct", s(&input), "-o", s(&mesh)];
        all.extend(args.iter().copied());
        let o = run(&all);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(named), "{args:?}: {}", stderr(&o));
        assert!(!mesh.exists(), "{args:?} wrote a mesh");
    }
}

/// A random cloud of `n` points in a 20 m cube, written as text: big enough that triangulating
/// it and writing its tetrahedra take seconds.
fn big_cloud(path: &Path, n: usize) {
    use std::io::Write;
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 * 20.0
    };
    let mut w = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    for _ in 0..n {
        writeln!(w, "{:.4} {:.4} {:.4}", next(), next(), next()).unwrap();
    }
    w.flush().unwrap();
}

/// Sends `signal` (`INT`, `TERM`) to `pid` with the system's `kill`.
#[cfg(unix)]
fn send(signal: &str, pid: u32) {
    let status = Command::new("kill")
        .args([&format!("-{signal}"), &pid.to_string()])
        .status()
        .unwrap();
    assert!(status.success());
}

fn temp_files(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect()
}

/// Ctrl-C while an output is being written: the temporary file is removed, the previous output
/// keeps its bytes, a message says so, exit code 130. The signal is sent once the temporary file
/// exists (polled), so the test does not depend on timing.
#[cfg(unix)]
#[test]
fn ctrl_c_while_writing_removes_the_temporary_file_and_keeps_the_old_output() {
    use std::process::Stdio;
    let dir = tempfile::tempdir().unwrap();
    let cloud = dir.path().join("big.xyz");
    big_cloud(&cloud, 1_000_000);
    let tets = dir.path().join("tets.txt");
    let old = b"an earlier run's tetrahedra\n".repeat(100);
    std::fs::write(&tets, &old).unwrap();
    let child = bin()
        .args(["triangulate", s(&cloud), "--tets", s(&tets), "-q"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    loop {
        if !temp_files(dir.path()).is_empty() {
            break;
        }
        assert!(
            start.elapsed().as_secs() < 120,
            "no temporary file appeared"
        );
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    send("INT", child.id());
    let out = child.wait_with_output().unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(
        err.contains("interrupted (SIGINT): removed 1 unfinished output file"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(
        std::fs::read(&tets).unwrap(),
        old,
        "the old output is intact"
    );
    assert!(
        temp_files(dir.path()).is_empty(),
        "{:?}",
        temp_files(dir.path())
    );
}

/// Ctrl-C during the triangulation (long before anything is written): exit code 130, the
/// previous mesh and report untouched, nothing left behind. The signal is sent after the
/// `--verbose` stage line for the triangulation appears.
#[cfg(unix)]
#[test]
fn ctrl_c_while_triangulating_leaves_the_previous_outputs_intact() {
    signal_while_triangulating("INT", 130, "interrupted (SIGINT)");
}

/// SIGTERM likewise, with exit code 143.
#[cfg(unix)]
#[test]
fn sigterm_while_triangulating_leaves_the_previous_outputs_intact() {
    signal_while_triangulating("TERM", 143, "terminated (SIGTERM)");
}

#[cfg(unix)]
fn signal_while_triangulating(signal: &str, code: i32, message: &str) {
    use std::io::BufRead;
    use std::process::Stdio;
    let dir = tempfile::tempdir().unwrap();
    let cloud = dir.path().join("big.xyz");
    big_cloud(&cloud, 1_000_000);
    let mesh = dir.path().join("crown.ply");
    let report = dir.path().join("crown.json");
    std::fs::write(&mesh, b"old mesh").unwrap();
    std::fs::write(&report, b"{\"old\": true}").unwrap();
    let mut child = bin()
        .args([
            "reconstruct",
            s(&cloud),
            "-o",
            s(&mesh),
            "--report",
            s(&report),
            "--verbose",
        ])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = std::io::BufReader::new(child.stderr.take().unwrap()).lines();
    let mut seen = Vec::new();
    for line in lines.by_ref() {
        let line = line.unwrap();
        let started = line.starts_with("crownshape: triangulating");
        seen.push(line);
        if started {
            break;
        }
    }
    assert!(
        seen.last()
            .is_some_and(|l| l.contains("triangulating 1000000 points")),
        "{seen:?}"
    );
    send(signal, child.id());
    let rest: Vec<String> = lines.map(|l| l.unwrap()).collect();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(code), "{seen:?} {rest:?}");
    assert!(rest.iter().any(|l| l.contains(message)), "{rest:?}");
    assert!(!rest.iter().any(|l| l.contains("panicked")), "{rest:?}");
    assert_eq!(std::fs::read(&mesh).unwrap(), b"old mesh");
    assert_eq!(std::fs::read(&report).unwrap(), b"{\"old\": true}");
    assert!(temp_files(dir.path()).is_empty());
}

#[test]
fn help_documents_every_exit_code() {
    let o = run(&["--help"]);
    assert_eq!(o.status.code(), Some(0));
    let help = String::from_utf8(o.stdout).unwrap();
    for code in ["0 ", "1 ", "2 ", "3 ", "130 ", "143 "] {
        assert!(help.contains(&format!("\n  {code}")), "{code}: {help}");
    }
    assert!(help.contains("--max-memory"), "{help}");
}

#[test]
fn resource_limits_exit_3_before_triangulating() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m.ply");
    let o = run(&[
        "reconstruct",
        s(&sample()),
        "-o",
        s(&out),
        "--max-points",
        "19998",
    ]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("19999 points exceed the limit of 19998 points"));
    let o = run(&["interval", s(&sample()), "--max-memory", "10M", "-q"]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(o.stdout.is_empty());
    let e = stderr(&o);
    assert!(
        e.contains(
            "above the memory limit of 10.0 MiB (the limit given); raise it with --max-memory"
        ),
        "{e}"
    );
    // A limit that fits: the same run succeeds.
    let o = run(&["interval", s(&sample()), "--max-memory", "1G", "-q"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(!out.exists());
}

/// A reader that stops early (`| head -1`) closes stdout: crownshape exits 0, silently.
#[test]
fn a_closed_stdout_exits_quietly() {
    use std::io::BufRead;
    use std::process::Stdio;
    // About 110 KB of rows: more than a pipe holds, so writing meets the closed pipe.
    let mut child = bin()
        .args(["spectrum", s(&sample()), "--samples", "1000", "-q"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    std::io::BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    assert!(first.contains("alpha"), "{first}");
    // The reader is dropped here: the pipe's read end is closed.
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(out.stderr.is_empty(), "{}", stderr(&out));
}
