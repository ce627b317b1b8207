//! The forest on plots built here: shared single-tree scans side by side on a ground of class-2
//! points, the ids in LAS 1.4 extra bytes, in `point_source_id` and as per-tree files; every
//! tree's crown is `reconstruct`'s on that tree's points, bit for bit. And hostile ids: every
//! extra-bytes type, NaN, huge and negative ids, no-data values, trees that all fail, a missing
//! attribute, two plots with different id types.
#![cfg(all(feature = "cgal", feature = "cli"))]

mod common;

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::las::{write_plot, IdField};
use glam::DVec3;

const TREE_ID: IdField = IdField::Extra {
    name: "treeID",
    kind: 10,
    no_data: None,
};

fn crownshape(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_crownshape"))
        .args(args)
        .output()
        .unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The CSV's rows without the `seconds` column.
fn table(dir: &Path) -> Vec<String> {
    fs::read_to_string(dir.join("crowns.csv"))
        .unwrap()
        .lines()
        .map(|l| l.rsplit_once(',').unwrap().0.to_string())
        .collect()
}

fn forest(inputs: &[&Path], out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["forest"];
    args.extend(inputs.iter().map(|p| s(p)));
    args.extend(["-o", s(out), "-q"]);
    args.extend_from_slice(extra);
    crownshape(&args)
}

/// Three scans side by side (ids 7, 42, 1000), each standing 0.3 m above a 1 m grid of ground
/// points, with 10 ground points under each tree carrying its id (as segmentation often leaves
/// them): the points, classes and ids.
fn plot() -> Option<(Vec<DVec3>, Vec<u8>, Vec<f64>)> {
    let data = common::data::data_dir()?;
    let scans = [
        ("rtwig_coffeetree_leafoff.txt", 7.0),
        ("ams_ahn_121913_487434.las", 42.0),
        ("archi_tree1_leafoff.las", 1000.0),
    ];
    let (mut points, mut classes, mut ids) = (Vec::new(), Vec::new(), Vec::new());
    let mut x = 0.0;
    let mut depth: f64 = 0.0;
    for (name, id) in scans {
        let cloud = crownshape::read_points(data.join(name)).unwrap();
        let lo = cloud
            .points
            .iter()
            .fold(DVec3::splat(f64::MAX), |a, p| a.min(*p));
        let hi = cloud
            .points
            .iter()
            .fold(DVec3::splat(f64::MIN), |a, p| a.max(*p));
        let shift = DVec3::new(500_000.0 + x, 4_000_000.0, 100.3) - lo;
        for p in &cloud.points {
            points.push(*p + shift);
            classes.push(5);
            ids.push(id);
        }
        for k in 0..10 {
            let f = k as f64 / 10.0;
            points.push(DVec3::new(
                500_000.0 + x + f * (hi.x - lo.x),
                4_000_000.0 + f * (hi.y - lo.y),
                100.0,
            ));
            classes.push(2);
            ids.push(id);
        }
        x += hi.x - lo.x + 3.0;
        depth = depth.max(hi.y - lo.y);
    }
    for i in 0..(x as usize) {
        for j in 0..(depth as usize) {
            points.push(DVec3::new(
                500_000.25 + i as f64,
                4_000_000.25 + j as f64,
                100.0,
            ));
            classes.push(2);
            ids.push(f64::NAN);
        }
    }
    Some((points, classes, ids))
}

/// The points of tree `id` as the LAS file holds them (millimetres), ground out, in the
/// forest's order (by coordinates).
fn tree_points(las: &Path, id: f64) -> Vec<DVec3> {
    let cloud = crownshape::read_points(las).unwrap();
    let ids = crownshape::points::ids::read_tree_ids(las, Some("treeID")).unwrap();
    let classes = cloud.classes.unwrap();
    let mut points: Vec<DVec3> = cloud
        .points
        .iter()
        .zip(&ids.values)
        .zip(&classes)
        .filter(|((_, &t), &c)| t == id && c != 2)
        .map(|((p, _), _)| *p)
        .collect();
    points.sort_by(|a, b| {
        a.x.total_cmp(&b.x)
            .then(a.y.total_cmp(&b.y))
            .then(a.z.total_cmp(&b.z))
    });
    points
}

fn write_xyz(path: &Path, points: &[DVec3]) {
    let text: String = points
        .iter()
        .map(|p| format!("{} {} {}\n", p.x, p.y, p.z))
        .collect();
    fs::write(path, text).unwrap();
}

#[test]
fn every_tree_is_reconstruct_on_its_own_points_whatever_the_order() {
    let Some((points, classes, ids)) = plot() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let las = d.join("plot.las");
    write_plot(&las, &points, &classes, &ids, TREE_ID);
    let out = d.join("extra");
    let o = forest(&[&las], &out, &[]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let rows = table(&out);
    assert_eq!(rows.len(), 4, "{rows:?}");
    for (k, id) in [7.0, 42.0, 1000.0].into_iter().enumerate() {
        let row: Vec<&str> = rows[k + 1].split(',').collect();
        assert_eq!(row[0], format!("{id}"));
        // The tree's 10 ground points are counted, then dropped by class.
        let mine = tree_points(&las, id);
        assert_eq!(row[3].parse::<usize>().unwrap(), mine.len() + 10);
        assert_eq!(row[4].parse::<usize>().unwrap(), mine.len());
        let alone = d.join(format!("alone_{id}.xyz"));
        write_xyz(&alone, &mine);
        let (mesh, report) = (
            d.join(format!("alone_{id}.ply")),
            d.join(format!("alone_{id}.json")),
        );
        let r = crownshape(&[
            "reconstruct",
            s(&alone),
            "-o",
            s(&mesh),
            "--report",
            s(&report),
            "-q",
        ]);
        assert!(r.status.success());
        assert_eq!(
            fs::read(&mesh).unwrap(),
            fs::read(out.join(format!("trees/{id}.ply"))).unwrap(),
            "tree {id}"
        );
        let report: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(&report).unwrap()).unwrap();
        let m = &report["metrics"];
        for (col, key) in [
            (9, "crown_volume"),
            (10, "crown_area"),
            (11, "projected_area"),
            (12, "diameter_max"),
            (14, "hull_volume"),
        ] {
            assert_eq!(
                row[col].parse::<f64>().unwrap(),
                m[key].as_f64().unwrap(),
                "tree {id} {key}"
            );
        }
        assert_eq!(
            row[19].parse::<f64>().unwrap(),
            report["alpha"].as_f64().unwrap()
        );
        // Heights from the ground points under the tree: it stands 0.3 m above them.
        let top = mine.iter().map(|p| p.z).fold(f64::MIN, f64::max);
        assert!(
            (row[5].parse::<f64>().unwrap() - (top - 100.0)).abs() < 1e-9,
            "{row:?}"
        );
    }
    // The same plot with the ids in point_source_id, as per-tree files, shuffled, in two tiles
    // either way round, on one thread: the same meshes, and the same table where it can be.
    let psid = d.join("psid.laz");
    write_plot(&psid, &points, &classes, &ids, IdField::PointSourceId);
    let o = forest(&[&psid], &d.join("psid"), &["--tree-id", "point_source_id"]);
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(table(&d.join("psid")), rows);
    let n = points.len();
    let order: Vec<usize> = (0..n).map(|k| (k * 7919 + 13) % n).collect();
    let pick = |v: &[f64]| order.iter().map(|&k| v[k]).collect::<Vec<_>>();
    let shuffled_points: Vec<DVec3> = order.iter().map(|&k| points[k]).collect();
    let shuffled_classes: Vec<u8> = order.iter().map(|&k| classes[k]).collect();
    let shuffled = d.join("shuffled.las");
    write_plot(
        &shuffled,
        &shuffled_points,
        &shuffled_classes,
        &pick(&ids),
        TREE_ID,
    );
    assert_eq!(
        forest(&[&shuffled], &d.join("shuffled"), &["--threads", "1"])
            .status
            .code(),
        Some(0)
    );
    assert_eq!(table(&d.join("shuffled")), rows);
    let cut = 500_010.0;
    let part = |west: bool| -> (Vec<DVec3>, Vec<u8>, Vec<f64>) {
        let keep: Vec<usize> = (0..n).filter(|&k| (points[k].x < cut) == west).collect();
        (
            keep.iter().map(|&k| points[k]).collect(),
            keep.iter().map(|&k| classes[k]).collect(),
            keep.iter().map(|&k| ids[k]).collect(),
        )
    };
    let (w, e) = (d.join("west.las"), d.join("east.laz"));
    let (wp, wc, wi) = part(true);
    write_plot(&w, &wp, &wc, &wi, TREE_ID);
    let (ep, ec, ei) = part(false);
    write_plot(&e, &ep, &ec, &ei, TREE_ID);
    assert_eq!(forest(&[&e, &w], &d.join("ew"), &[]).status.code(), Some(0));
    assert_eq!(
        forest(&[&w, &e], &d.join("we"), &["--threads", "1"])
            .status
            .code(),
        Some(0)
    );
    assert_eq!(table(&d.join("ew")), rows);
    assert_eq!(table(&d.join("we")), rows);
    for id in ["7", "42", "1000"] {
        let want = fs::read(out.join(format!("trees/{id}.ply"))).unwrap();
        for run in ["psid", "shuffled", "ew", "we"] {
            assert_eq!(
                fs::read(d.join(format!("{run}/trees/{id}.ply"))).unwrap(),
                want,
                "{run} {id}"
            );
        }
    }
    // Per-tree files (no ground under them): the same meshes.
    let files: Vec<PathBuf> = [7.0, 42.0, 1000.0]
        .iter()
        .map(|&id| {
            let p = d.join(format!("{id}.xyz"));
            write_xyz(&p, &tree_points(&las, id));
            p
        })
        .collect();
    let refs: Vec<&Path> = files.iter().map(|p| p.as_path()).collect();
    assert_eq!(forest(&refs, &d.join("files"), &[]).status.code(), Some(0));
    for id in ["7", "42", "1000"] {
        assert_eq!(
            fs::read(d.join(format!("files/trees/{id}.ply"))).unwrap(),
            fs::read(out.join(format!("trees/{id}.ply"))).unwrap()
        );
    }
}

/// Three balls of 150 points (ids 1, 2 and `third`), a one-point tree (id 9) and points with the
/// "no tree" value `none`.
fn small(third: f64, none: f64) -> (Vec<DVec3>, Vec<u8>, Vec<f64>) {
    let (mut p, mut c, mut ids) = (Vec::new(), Vec::new(), Vec::new());
    for (k, id) in [1.0, 2.0, third].into_iter().enumerate() {
        for q in common::clouds::sphere(150, DVec3::new(10.0 * k as f64, 0.0, 5.0), 2.0) {
            p.push(q);
            c.push(1);
            ids.push(id);
        }
    }
    p.push(DVec3::new(50.0, 0.0, 0.0));
    c.push(1);
    ids.push(9.0);
    for k in 0..5 {
        p.push(DVec3::new(k as f64, 20.0, 0.0));
        c.push(1);
        ids.push(none);
    }
    (p, c, ids)
}

#[test]
fn hostile_ids() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let run = |name: &str,
               (p, c, ids): (Vec<DVec3>, Vec<u8>, Vec<f64>),
               field: IdField,
               extra: &[&str]| {
        let las = d.join(format!("{name}.las"));
        write_plot(&las, &p, &c, &ids, field);
        let out = d.join(name);
        let o = forest(&[&las], &out, extra);
        (o, out)
    };
    // Every extra-bytes type gives the same trees; the one-point tree fails alone (exit 4).
    let mut first: Option<Vec<String>> = None;
    for kind in 1..=10u8 {
        let none = match kind {
            9 | 10 => f64::NAN,
            _ => 100.0,
        };
        let field = IdField::Extra {
            name: "treeID",
            kind,
            no_data: (kind < 9).then_some(100.0),
        };
        let (o, out) = run(&format!("type{kind}"), small(3.0, none), field, &[]);
        assert_eq!(
            o.status.code(),
            Some(4),
            "type {kind}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let t = table(&out);
        assert_eq!(t.len(), 5, "type {kind}: {t:?}");
        assert!(t[4].starts_with("9,failed,"), "{t:?}");
        let json: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(out.join("crowns.json")).unwrap()).unwrap();
        assert_eq!(json["run"]["points_without_tree"], 5, "type {kind}");
        match &first {
            None => first = Some(t),
            Some(f) => assert_eq!(&t, f, "type {kind}"),
        }
    }
    // Negative ids in the signed types; NaN, infinite and huge ids are no tree.
    for kind in [2u8, 4, 6, 8, 9, 10] {
        let field = IdField::Extra {
            name: "treeID",
            kind,
            no_data: Some(100.0),
        };
        let (_, out) = run(&format!("neg{kind}"), small(-3.0, 100.0), field, &[]);
        let t = table(&out);
        assert!(t[1].starts_with("-3,ok,"), "type {kind}: {t:?}");
    }
    for none in [f64::NAN, f64::INFINITY, f64::MAX, -1e300] {
        let (_, out) = run("huge", small(3.0, none), TREE_ID, &["--overwrite"]);
        let json: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(out.join("crowns.json")).unwrap()).unwrap();
        assert_eq!(json["run"]["points_without_tree"], 5, "{none}");
    }
    // A plot where every tree fails: exit 4, a row for each, the tables written.
    let tiny = (
        // (The plot as a whole is not flat: a file of coplanar points is refused as input.)
        vec![
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(0.0, 1.0, 1.0),
            DVec3::new(5.0, 0.0, 3.0),
            DVec3::new(6.0, 0.0, 0.0),
        ],
        vec![1; 5],
        vec![1.0, 1.0, 1.0, 2.0, 2.0],
    );
    let (o, out) = run("allfail", tiny, TREE_ID, &[]);
    assert_eq!(o.status.code(), Some(4));
    let t = table(&out);
    assert_eq!(t.len(), 3);
    assert!(t[1..].iter().all(|r| r.contains(",failed,")), "{t:?}");
    assert!(out.join("crowns.geojson").is_file());
    // An id attribute that does not exist: exit 2, the file's attributes listed.
    let (o, _) = run(
        "missing",
        small(3.0, f64::NAN),
        TREE_ID,
        &["--tree-id", "species"],
    );
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("no attribute 'species'")
            && err.contains("treeID")
            && err.contains("point_source_id"),
        "{err}"
    );
    // Two plots with different id types pool by value: tree 2 is one tree.
    let (p, c, ids) = small(3.0, f64::NAN);
    let half = p.len() / 2;
    let (a, b) = (d.join("u16.las"), d.join("f64.laz"));
    write_plot(
        &a,
        &p[..half],
        &c[..half],
        &ids[..half]
            .iter()
            .map(|&v| if v.is_nan() { 100.0 } else { v })
            .collect::<Vec<_>>(),
        IdField::Extra {
            name: "treeID",
            kind: 3,
            no_data: Some(100.0),
        },
    );
    write_plot(&b, &p[half..], &c[half..], &ids[half..], TREE_ID);
    let mixed = d.join("mixed");
    assert_eq!(forest(&[&a, &b], &mixed, &[]).status.code(), Some(4));
    assert_eq!(table(&mixed), first.unwrap());
}
