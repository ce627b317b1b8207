//! `crownshape forest`: every tree of a segmented plot, pooled across tiles, in parallel, the
//! same bytes for any thread count, point order and file order; failures isolated; the folder
//! refused, overwritten or resumed; Ctrl-C leaving only complete trees; a valid map layer.
#![cfg(all(feature = "cgal", feature = "cli"))]

mod common;

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use glam::DVec3;

fn forest(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_crownshape"))
        .arg("forest")
        .args(args)
        .output()
        .unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A file's text with every `seconds` value (the CSV's last column, the JSON keys) removed.
fn without_seconds(path: &Path) -> String {
    let text = fs::read_to_string(path).unwrap();
    if path.extension().is_some_and(|e| e == "csv") {
        return text
            .lines()
            .map(|l| l.rsplit_once(',').map_or(l, |(head, _)| head).to_string())
            .collect::<Vec<_>>()
            .join("\n");
    }
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    fn strip(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(o) => {
                o.remove("seconds");
                o.values_mut().for_each(strip);
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(strip),
            _ => {}
        }
    }
    strip(&mut v);
    v.to_string()
}

/// Every output of a run but the timings, and the meshes' bytes.
fn outputs(dir: &Path, with_run: bool) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    for t in ["crowns.csv", "crowns.geojson"] {
        out.push((t.to_string(), without_seconds(&dir.join(t)).into_bytes()));
    }
    let mut json: serde_json::Value =
        serde_json::from_str(&without_seconds(&dir.join("crowns.json"))).unwrap();
    if !with_run {
        json.as_object_mut().unwrap().remove("run");
    }
    out.push(("crowns.json".into(), json.to_string().into_bytes()));
    let mut meshes: Vec<PathBuf> = fs::read_dir(dir.join("trees"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ply"))
        .collect();
    meshes.sort();
    for m in meshes {
        out.push((
            m.file_name().unwrap().to_string_lossy().into_owned(),
            fs::read(&m).unwrap(),
        ));
    }
    out
}

fn read_rows(dir: &Path) -> Vec<Vec<String>> {
    let text = fs::read_to_string(dir.join("crowns.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 24, "{header:?}");
    lines
        .map(|l| {
            // Reasons are quoted when they hold commas.
            let mut fields = Vec::new();
            let (mut field, mut quoted) = (String::new(), false);
            for c in l.chars() {
                match c {
                    '"' => quoted = !quoted,
                    ',' if !quoted => fields.push(std::mem::take(&mut field)),
                    c => field.push(c),
                }
            }
            fields.push(field);
            assert_eq!(fields.len(), 24, "{l}");
            fields
        })
        .collect()
}

/// The lidR plot's points that have a tree, as `x y z treeID` text lines (ground points out,
/// as the default classes would drop them), in file order.
fn plot_lines() -> Option<Vec<(DVec3, f64)>> {
    let path = common::data::scan("lidr_mixedconifer_als_plot.laz")?;
    let cloud = crownshape::read_points(&path).unwrap();
    let ids = crownshape::points::ids::read_tree_ids(&path, None).unwrap();
    assert_eq!(ids.attribute, "treeID");
    let classes = cloud.classes.unwrap();
    Some(
        cloud
            .points
            .iter()
            .zip(&ids.values)
            .zip(&classes)
            .filter(|((_, id), &c)| !id.is_nan() && c != 2)
            .map(|((p, id), _)| (*p, *id))
            .collect(),
    )
}

fn write_text(path: &Path, points: &[(DVec3, f64)]) {
    let mut text = String::from("x y z treeID\n");
    for (p, id) in points {
        text.push_str(&format!("{} {} {} {}\n", p.x, p.y, p.z, id));
    }
    fs::write(path, text).unwrap();
}

#[test]
fn the_lidr_plot_gives_a_row_per_tree_and_the_tiny_trees_fail_alone() {
    let Some(plot) = common::data::scan("lidr_mixedconifer_als_plot.laz") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = forest(&[s(&plot), "-o", s(&out)]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    // Some trees have under four points: exit 4, every other tree written.
    assert_eq!(o.status.code(), Some(4), "{stderr}");
    assert!(
        stderr.contains("205 trees (ids from treeID), 8296 of 37657 points without a tree"),
        "{stderr}"
    );
    let rows = read_rows(&out);
    assert_eq!(rows.len(), 205);
    let ids: Vec<f64> = rows.iter().map(|r| r[0].parse().unwrap()).collect();
    assert!(ids.windows(2).all(|w| w[0] < w[1]), "sorted by id");
    let failed: Vec<&Vec<String>> = rows.iter().filter(|r| r[1] == "failed").collect();
    // The 5 trees of 1 to 3 points, and tree 117, whose 4 points are 2 once the ground is out.
    let failed_ids: Vec<&str> = failed.iter().map(|r| r[0].as_str()).collect();
    assert_eq!(failed_ids, ["12", "66", "74", "117", "121", "149"]);
    // Keeping the ground points: 200 crowns, the 5 tiny trees fail.
    let all = dir.path().join("all");
    let o = forest(&[s(&plot), "-o", s(&all), "--drop-classes", "none", "-q"]);
    assert_eq!(o.status.code(), Some(4));
    let kept = read_rows(&all);
    assert_eq!(kept.iter().filter(|r| r[1] == "ok").count(), 200);
    let tiny: Vec<&str> = kept
        .iter()
        .filter(|r| r[1] == "failed")
        .map(|r| r[0].as_str())
        .collect();
    assert_eq!(tiny, ["12", "66", "74", "121", "149"]);
    for r in &failed {
        assert!(!r[2].is_empty(), "a reason: {r:?}");
        let points: usize = r[3].parse().unwrap();
        assert!(points <= 4, "{r:?}");
        assert!(!out.join(format!("trees/{}.ply", r[0])).exists());
    }
    for r in rows.iter().filter(|r| r[1] == "ok") {
        let mesh = crownshape::read_mesh(&out.join(format!("trees/{}.ply", r[0]))).unwrap();
        let check = common::mesh_check::check_mesh(&mesh.vertices, &mesh.faces);
        assert!(check.is_closed_oriented_manifold(), "tree {}", r[0]);
        assert_eq!(mesh.faces.len(), r[20].parse::<usize>().unwrap());
        let volume: f64 = r[9].parse().unwrap();
        assert!(volume > 0.0);
    }
    // One tree's crown is reconstruct's on that tree's points.
    let json: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("crowns.json")).unwrap()).unwrap();
    assert_eq!(json["run"]["points_without_tree"], 8296);
    assert_eq!(json["run"]["crs"], "EPSG:26912");
    let tree = rows
        .iter()
        .find(|r| r[1] == "ok" && r[3].parse::<usize>().unwrap() > 300)
        .unwrap();
    let points: Vec<(DVec3, f64)> = {
        let cloud = crownshape::read_points(&plot).unwrap();
        let ids = crownshape::points::ids::read_tree_ids(&plot, None).unwrap();
        let classes = cloud.classes.unwrap();
        cloud
            .points
            .iter()
            .zip(&ids.values)
            .zip(&classes)
            .filter(|((_, id), &c)| format!("{id}") == tree[0] && c != 2)
            .map(|((p, _), _)| (*p, 0.0))
            .collect()
    };
    // In the forest's order (by coordinates), so that even the sums run in the same order.
    let mut points = points;
    points.sort_by(|a, b| {
        (a.0.x.total_cmp(&b.0.x))
            .then(a.0.y.total_cmp(&b.0.y))
            .then(a.0.z.total_cmp(&b.0.z))
    });
    let one = dir.path().join("one.xyz");
    let text: String = points
        .iter()
        .map(|(p, _)| format!("{} {} {}\n", p.x, p.y, p.z))
        .collect();
    fs::write(&one, text).unwrap();
    let report = dir.path().join("one.json");
    let o = Command::new(env!("CARGO_BIN_EXE_crownshape"))
        .args([
            "reconstruct",
            s(&one),
            "-o",
            s(&dir.path().join("one.ply")),
            "--report",
            s(&report),
            "-q",
        ])
        .output()
        .unwrap();
    assert!(o.status.success());
    let r: serde_json::Value = serde_json::from_str(&fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(
        r["metrics"]["crown_volume"].as_f64().unwrap(),
        tree[9].parse::<f64>().unwrap()
    );
    assert_eq!(
        r["alpha"].as_f64().unwrap(),
        tree[19].parse::<f64>().unwrap()
    );
    check_geojson(&[out.join("crowns.geojson")]);
}

/// Check GeoJSON files with the Khronos-style validator scripts/test installs
/// (@placemarkio/check-geojson): mandatory under CROWNSHAPE_REQUIRE_DATA=1.
fn check_geojson(files: &[PathBuf]) {
    let module = std::env::var_os("CROWNSHAPE_CHECK_GEOJSON")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("target/npm/node_modules/@placemarkio/check-geojson")
        });
    if !module.is_dir() {
        assert!(
            std::env::var("CROWNSHAPE_REQUIRE_DATA").as_deref() != Ok("1"),
            "the GeoJSON validator is missing at {}",
            module.display()
        );
        eprintln!(
            "skipping the GeoJSON validator: not installed at {}",
            module.display()
        );
        return;
    }
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/tools/check_geojson.cjs");
    let o = Command::new("node")
        .arg(&script)
        .arg(&module)
        .args(files)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stdout));
    // The validator rejects what it should: an open ring.
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.geojson");
    fs::write(&bad, r#"{"type":"FeatureCollection","features":[{"type":"Feature","properties":{},"geometry":{"type":"Polygon","coordinates":[[[0,0],[1,0],[1,1]]]}}]}"#).unwrap();
    let o = Command::new("node")
        .arg(&script)
        .arg(&module)
        .arg(&bad)
        .output()
        .unwrap();
    assert!(!o.status.success());
}

#[test]
fn the_same_bytes_for_any_thread_count_point_order_and_file_order() {
    let Some(mut points) = plot_lines() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_text(&d.join("plot.txt"), &points);
    // The same points shuffled (a fixed permutation), and cut into two tiles at x = 481290:
    // trees on the border are pooled back into one.
    let n = points.len();
    let mut shuffled = Vec::with_capacity(n);
    let mut k = 0usize;
    for _ in 0..n {
        k = (k + 7919) % n;
        shuffled.push(points[k]);
    }
    assert_eq!(shuffled.len(), n);
    write_text(&d.join("shuffled.txt"), &shuffled);
    points.sort_by(|a, b| b.0.y.total_cmp(&a.0.y));
    let (west, east): (Vec<_>, Vec<_>) = points.iter().partition(|(p, _)| p.x < 481290.0);
    write_text(&d.join("west.txt"), &west);
    write_text(&d.join("east.txt"), &east);
    let run_with = |name: &str, inputs: &[&str], threads: &str, extra: &[&str]| {
        let out = d.join(name);
        let mut args: Vec<&str> = inputs.to_vec();
        let o = s(&out).to_string();
        args.extend(["-o", &o, "--threads", threads, "-q"]);
        args.extend(extra);
        let r = forest(&args);
        assert!(
            matches!(r.status.code(), Some(0 | 4)),
            "{}",
            String::from_utf8_lossy(&r.stderr)
        );
        out
    };
    let run = |name: &str, inputs: &[&str], threads: &str| run_with(name, inputs, threads, &[]);
    let plot = d.join("plot.txt");
    let base = outputs(&run("one", &[s(&plot)], "2"), true);
    assert!(base.len() > 150, "meshes written");
    assert_eq!(outputs(&run("threads1", &[s(&plot)], "1"), true), base);
    // The default backend (auto: by tree size) gives the bytes of either backend for every tree
    // (the run's options, which name the backend, left out).
    for backend in ["cgal", "rust"] {
        let out = run_with(backend, &[s(&plot)], "2", &["--backend", backend]);
        assert_eq!(
            outputs(&out, false),
            outputs(&d.join("one"), false),
            "{backend}"
        );
    }
    let shuffled = d.join("shuffled.txt");
    assert_eq!(
        outputs(&run("shuffled", &[s(&shuffled)], "2"), false),
        outputs(&d.join("one"), false)
    );
    let (w, e) = (d.join("west.txt"), d.join("east.txt"));
    let tiles = outputs(&run("we", &[s(&w), s(&e)], "2"), true);
    assert_eq!(outputs(&run("ew", &[s(&e), s(&w)], "1"), true), tiles);
    assert_eq!(
        outputs(&d.join("we"), false),
        outputs(&d.join("one"), false)
    );
}

/// A plot of three trees and some points without one: a tree of 3 points, a flat tree, a ball.
fn small_plot(dir: &Path) -> PathBuf {
    let mut text = String::from("x,y,z,tree_id\n");
    for i in 0..3 {
        text.push_str(&format!("{i},0,0,1\n"));
    }
    for i in 0..10 {
        text.push_str(&format!("{},{},5,2\n", 10 + i % 4, i / 4));
    }
    for p in common::clouds::sphere(300, DVec3::new(20.0, 0.0, 3.0), 1.0) {
        text.push_str(&format!("{},{},{},3\n", p.x, p.y, p.z));
    }
    for i in 0..7 {
        text.push_str(&format!("{i},9,9,NaN\n"));
    }
    let path = dir.join("small.csv");
    fs::write(&path, text).unwrap();
    path
}

#[test]
fn failures_are_rows_and_the_folder_is_refused_overwritten_and_resumed() {
    let dir = tempfile::tempdir().unwrap();
    let plot = small_plot(dir.path());
    let out = dir.path().join("out");
    let o = forest(&[s(&plot), "-o", s(&out), "-q"]);
    assert_eq!(
        o.status.code(),
        Some(4),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let r = read_rows(&out);
    assert_eq!(
        r.iter()
            .map(|r| (r[0].as_str(), r[1].as_str()))
            .collect::<Vec<_>>(),
        [("1", "failed"), ("2", "failed"), ("3", "ok")]
    );
    assert!(r[0][2].contains("4 distinct points"), "{:?}", r[0]);
    assert!(
        r[1][2].contains("plane") || r[1][2].contains("coplanar"),
        "{:?}",
        r[1]
    );
    let json: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("crowns.json")).unwrap()).unwrap();
    assert_eq!(json["run"]["points_without_tree"], 7);
    assert_eq!(json["run"]["tree_id"], "tree_id");
    assert_eq!(json["totals"]["failed"], 2);
    // Another run into the same folder is refused.
    let again = forest(&[s(&plot), "-o", s(&out), "-q"]);
    assert_eq!(again.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&again.stderr).contains("--overwrite"));
    let first = outputs(&out, true);
    // --overwrite replaces; --resume recomputes only what is missing.
    assert_eq!(
        forest(&[s(&plot), "-o", s(&out), "-q", "--overwrite"])
            .status
            .code(),
        Some(4)
    );
    assert_eq!(outputs(&out, true), first);
    // Tree 3's row cut short at the journal's end, as a run killed while writing it leaves it:
    // --resume grows tree 3 again, and only it, and its new row is a line of its own.
    let journal = out.join("trees/journal.jsonl");
    let text = fs::read_to_string(&journal).unwrap();
    assert_eq!(text.lines().count(), 3, "{text}");
    let (three, others): (Vec<&str>, Vec<&str>) =
        text.lines().partition(|l| l.contains("\"tree_id\":\"3\""));
    assert_eq!(three.len(), 1, "{text}");
    let torn = format!("{}\n{}", others.join("\n"), &three[0][..three[0].len() / 2]);
    fs::write(&journal, torn).unwrap();
    let resumed = forest(&[s(&plot), "-o", s(&out), "-v", "--resume"]);
    let log = String::from_utf8_lossy(&resumed.stderr);
    assert!(log.contains("tree 3:") && !log.contains("tree 1:"), "{log}");
    assert_eq!(outputs(&out, true), first);
    let text = fs::read_to_string(&journal).unwrap();
    let last: serde_json::Value = serde_json::from_str(text.lines().last().unwrap()).unwrap();
    assert_eq!(last["tree_id"], "3", "{text}");
    // A tree whose mesh is gone is grown again too.
    fs::remove_file(out.join("trees/3.ply")).unwrap();
    let resumed = forest(&[s(&plot), "-o", s(&out), "-v", "--resume"]);
    let log = String::from_utf8_lossy(&resumed.stderr);
    assert!(log.contains("tree 3:") && !log.contains("tree 2:"), "{log}");
    assert_eq!(outputs(&out, true), first);
    // Only the ball: every tree has a crown, exit 0.
    let ball = dir.path().join("ball.csv");
    let text = fs::read_to_string(&plot).unwrap();
    let lines: String = text
        .lines()
        .filter(|l| l.ends_with(",3") || l.starts_with('x'))
        .map(|l| format!("{l}\n"))
        .collect();
    fs::write(&ball, lines).unwrap();
    assert_eq!(
        forest(&[s(&ball), "-o", s(&dir.path().join("ball")), "-q"])
            .status
            .code(),
        Some(0)
    );
    // A plot without ids names the flag and lists what the file has.
    let bare = dir.path().join("bare.csv");
    fs::write(
        &bare,
        "x,y,z,intensity\n0,0,0,1\n1,0,0,1\n0,1,0,1\n0,0,1,1\n",
    )
    .unwrap();
    let o = forest(&[s(&bare), "-o", s(&dir.path().join("bare")), "-q"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--tree-id") && err.contains("intensity"),
        "{err}"
    );
    // By a 1-based column number.
    let o = forest(&[
        s(&bare),
        "-o",
        s(&dir.path().join("bare4")),
        "-q",
        "--tree-id",
        "4",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn per_tree_files_and_ctrl_c_leave_only_complete_trees() {
    let Some(data) = common::data::data_dir() else {
        return;
    };
    let scans = [
        "treegraph_wood38m_leafoff.txt",
        "pytlidar_palm1_leafon.las",
        "rtls_pc_tree_leafon.txt",
        "adtree_lille_2.xyz",
        "archi_tree1_leafoff.las",
        "rtwig_coffeetree_leafoff.txt",
    ];
    let inputs: Vec<PathBuf> = scans.iter().map(|n| data.join(n)).collect();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cut");
    let mut child = Command::new(env!("CARGO_BIN_EXE_crownshape"))
        .arg("forest")
        .args(&inputs)
        .args(["-o", s(&out), "-q", "--threads", "1"])
        .spawn()
        .unwrap();
    // Interrupt once the first tree is complete.
    let journal = out.join("trees/journal.jsonl");
    let first = std::time::Instant::now();
    loop {
        let done = fs::metadata(&journal).is_ok_and(|m| m.len() > 0);
        if done || first.elapsed().as_secs() > 60 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    let status = child.wait().unwrap();
    let files: Vec<String> = fs::read_dir(out.join("trees"))
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert!(files.iter().all(|f| !f.contains(".tmp")), "{files:?}");
    // Every journal line is a whole row, and every ok row's mesh is there.
    let text = fs::read_to_string(&journal).unwrap();
    assert!(text.ends_with('\n'), "{text}");
    for line in text.lines() {
        let row: serde_json::Value = serde_json::from_str(line).unwrap();
        let mesh = format!("{}.ply", row["tree_id"].as_str().unwrap());
        assert!(
            row["status"] != "ok" || files.contains(&mesh),
            "{mesh} journaled without its mesh: {files:?}"
        );
    }
    if status.code() == Some(130) {
        assert!(!out.join("crowns.csv").exists());
        assert!(
            text.lines().count() < scans.len(),
            "interrupted before the end: {text}"
        );
    }
    // --resume finishes the run; the tables are a clean run's.
    let mut args: Vec<&str> = inputs.iter().map(|p| s(p)).collect();
    args.extend(["-o", s(&out), "-q", "--resume"]);
    assert_eq!(forest(&args).status.code(), Some(0));
    let clean = dir.path().join("clean");
    let mut args: Vec<&str> = inputs.iter().map(|p| s(p)).collect();
    args.extend(["-o", s(&clean), "-q"]);
    assert_eq!(forest(&args).status.code(), Some(0));
    assert_eq!(outputs(&out, true), outputs(&clean, true));
    let r = read_rows(&clean);
    let ids: Vec<&str> = r.iter().map(|r| r[0].as_str()).collect();
    let mut stems: Vec<&str> = scans
        .iter()
        .map(|n| n.rsplit_once('.').unwrap().0)
        .collect();
    stems.sort();
    assert_eq!(ids, stems);
}

#[test]
fn thousands_of_trees_on_two_threads_and_a_one_point_tree_file() {
    // 3,000 trees (tetrahedra) side by side: a pool per tree nested in the forest's pool once
    // recursed until the stack overflowed (on 20,500 trees); one thread per tree now runs on
    // the forest's worker itself.
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from("x y z tree_id\n");
    for t in 0..3000 {
        let (x, y) = ((t % 60) as f64 * 3.0, (t / 60) as f64 * 3.0);
        for (dx, dy, dz) in [
            (0.0, 0.0, 0.0),
            (1.0, 0.0, 0.0),
            (0.0, 1.0, 0.0),
            (0.0, 0.0, 1.0),
            (0.3, 0.3, 0.3),
        ] {
            text.push_str(&format!("{} {} {} {t}\n", x + dx, y + dy, dz));
        }
    }
    let plot = dir.path().join("many.txt");
    fs::write(&plot, text).unwrap();
    let out = dir.path().join("many");
    let o = forest(&[s(&plot), "-o", s(&out), "-q", "--threads", "2"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(read_rows(&out).len(), 3000);
    // Per-tree files: a file of one point is a failed tree, not a failed run.
    let (a, b) = (dir.path().join("a.xyz"), dir.path().join("b.xyz"));
    fs::write(&a, "0 0 0\n").unwrap();
    fs::write(&b, "0 0 0\n1 0 0\n0 1 0\n0 0 1\n0.2 0.2 0.2\n").unwrap();
    let out = dir.path().join("files");
    let o = forest(&[s(&a), s(&b), "-o", s(&out), "-q"]);
    assert_eq!(
        o.status.code(),
        Some(4),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let r = read_rows(&out);
    assert_eq!((r[0][0].as_str(), r[0][1].as_str()), ("a", "failed"));
    assert_eq!((r[1][0].as_str(), r[1][1].as_str()), ("b", "ok"));
}

#[test]
fn files_are_read_side_by_side_and_the_first_bad_one_is_named_whatever_the_threads() {
    let dir = tempfile::tempdir().unwrap();
    let good = small_plot(dir.path());
    let bad = |name: &str, text: &str| {
        let p = dir.path().join(name);
        fs::write(&p, text).unwrap();
        p
    };
    let first = bad("b_first.csv", "x,y,z,tree_id\n1,2,oops,1\n");
    let second = bad("a_second.csv", "x,y,z,tree_id\n1,2,3\n4,5\n");
    for threads in ["1", "2"] {
        let out = dir.path().join(format!("run{threads}"));
        let o = forest(&[
            s(&good),
            s(&first),
            s(&second),
            "-o",
            s(&out),
            "--threads",
            threads,
        ]);
        assert_eq!(o.status.code(), Some(2), "threads {threads}");
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(
            stderr.contains("b_first.csv"),
            "threads {threads}: {stderr}"
        );
        assert!(
            !stderr.contains("a_second.csv"),
            "threads {threads}: {stderr}"
        );
    }
}

/// The forest reads a plot once for its points and ids (`read_points_and_ids`): its points are
/// what the points' reader gives, its ids are lidR's (one per point, 8,296 with no tree, 205
/// trees), by the usual name or by name, and a text plot of the same trees gives the same ids.
#[test]
fn one_read_for_points_and_ids_gives_the_points_and_lidrs_ids() {
    let Some(lines) = plot_lines() else { return };
    let laz = common::data::scan("lidr_mixedconifer_als_plot.laz").unwrap();
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let (cloud, ids) = crownshape::points::read_points_and_ids(&laz, None).unwrap();
    let ids = ids.unwrap();
    let alone = crownshape::points::read_points_any_shape(&laz).unwrap();
    assert_eq!(cloud.points, alone.points);
    assert_eq!(cloud.classes, alone.classes);
    assert_eq!(ids.attribute, "treeID");
    assert_eq!(ids.values.len(), 37_657);
    assert_eq!(ids.values.iter().filter(|v| v.is_nan()).count(), 8_296);
    let trees: std::collections::BTreeSet<u64> = ids
        .values
        .iter()
        .filter(|v| !v.is_nan())
        .map(|v| v.to_bits())
        .collect();
    assert_eq!(trees.len(), 205);
    let (_, by_name) = crownshape::points::read_points_and_ids(&laz, Some("treeID")).unwrap();
    assert_eq!(bits(&by_name.unwrap().values), bits(&ids.values));
    // The text plot holds the points that have a tree, ground out, in file order.
    let dir = tempfile::tempdir().unwrap();
    let text = dir.path().join("plot.txt");
    write_text(&text, &lines);
    let (text_cloud, text_ids) =
        crownshape::points::read_points_and_ids(&text, Some("treeID")).unwrap();
    let text_ids = text_ids.unwrap();
    assert_eq!(text_ids.values.len(), text_cloud.points.len());
    let classes = cloud.classes.as_ref().unwrap();
    let kept: Vec<f64> = ids
        .values
        .iter()
        .zip(classes)
        .filter(|(v, &c)| !v.is_nan() && c != 2)
        .map(|(v, _)| *v)
        .collect();
    assert_eq!(bits(&text_ids.values), bits(&kept));
    // An attribute the file does not have: the points are read, the ids' error names it.
    let (cloud, ids) = crownshape::points::read_points_and_ids(&laz, Some("stem")).unwrap();
    assert!(!cloud.points.is_empty());
    let e = ids.unwrap_err().to_string();
    assert!(
        e.contains("no attribute 'stem'") && e.contains("treeID"),
        "{e}"
    );
}
