//! The library as a caller meets it: `read_points` -> `reconstruct` -> `Crown`, one `Error`,
//! the same crown as the command line's, whatever the thread count, with progress events.
#![cfg(all(feature = "cgal", feature = "cli"))]

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Arc, Mutex};

use crownshape::{
    reconstruct, reconstruct_cloud, Backend, Criterion, Error, Limits, Method, Params, Progress,
    Search, Stage,
};

fn sample() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/sample_tree.xyz")
}

/// The crown as `Crown::write` writes it, as bytes.
fn ply_bytes(crown: &crownshape::Crown) -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("facade.ply");
    crown.write(&path).unwrap();
    std::fs::read(&path).unwrap()
}

/// The command line's mesh of `input` with `args`, as bytes.
fn cli_mesh(input: &Path, args: &[&str]) -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("crown.ply");
    let o = Command::new(env!("CARGO_BIN_EXE_crownshape"))
        .arg("reconstruct")
        .arg(input)
        .arg("-o")
        .arg(&out)
        .arg("-q")
        .args(args)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    std::fs::read(&out).unwrap()
}

#[test]
fn the_facade_writes_the_command_lines_mesh_for_both_methods() {
    let mut inputs = vec![sample()];
    inputs.extend(common::data::scan("rtwig_coffeetree_leafoff.txt"));
    for input in &inputs {
        let params = Params::default();
        let crown = reconstruct_cloud(crownshape::read_points(input).unwrap(), &params).unwrap();
        assert!(crown.is_valid());
        assert_eq!(crown.source(), Some(input.as_path()));
        assert_eq!(
            ply_bytes(&crown),
            cli_mesh(input, &[]),
            "{}",
            input.display()
        );

        let local = params.with_method(Method::local());
        let crown = reconstruct_cloud(crownshape::read_points(input).unwrap(), &local).unwrap();
        assert!(crown.is_valid() && crown.alpha0() == Some(crown.alpha()));
        assert_eq!(
            ply_bytes(&crown),
            cli_mesh(input, &["--method", "local"]),
            "{} (local)",
            input.display()
        );
    }
}

#[test]
fn crown_and_report_do_not_depend_on_threads_or_on_how_the_points_came() {
    let cloud = crownshape::read_points(sample()).unwrap();
    let base = Params {
        backend: Backend::Rust,
        ..Params::default()
    };
    let one = reconstruct(
        &cloud.points,
        &Params {
            threads: 1,
            ..base.clone()
        },
    )
    .unwrap();
    let two = reconstruct(
        &cloud.points,
        &Params {
            threads: 2,
            ..base.clone()
        },
    )
    .unwrap();
    let owned = reconstruct_cloud(cloud.clone(), &base).unwrap();
    assert_eq!(one.mesh(), two.mesh());
    assert_eq!(one.mesh(), owned.mesh());
    let strip = |c: &crownshape::Crown| {
        let mut r = c.report();
        r.timings = Default::default();
        r.input = String::new();
        r
    };
    assert_eq!(strip(&one), strip(&two));
    assert_eq!(strip(&one), strip(&owned));
    assert_eq!(owned.report().input, sample().display().to_string());
    // Without the report's extras the interval and alpha_squared are left out, nothing else.
    let lean = reconstruct(
        &cloud.points,
        &Params {
            report: false,
            ..base
        },
    )
    .unwrap();
    assert_eq!(lean.mesh(), one.mesh());
    assert_eq!(lean.interval(), None);
    assert!(one.interval().is_some() && one.report().alpha_squared.is_some());
    assert_eq!(lean.report().alpha_squared, None);
}

#[test]
fn every_failure_is_one_error_type_with_the_stage_detail() {
    // A missing file: a read error naming it.
    let missing = Path::new("no/such/tree.xyz");
    match crownshape::read_points(missing) {
        Err(e @ Error::Read(_)) => {
            assert!(e.is_bad_input());
            assert!(e.to_string().contains("no/such/tree.xyz"), "{e}");
        }
        other => panic!("{other:?}"),
    }
    // Points on one plane: no 3D triangulation, the caller's fault.
    let flat: Vec<crownshape::DVec3> = (0..20)
        .map(|i| crownshape::DVec3::new(i as f64, (i * i % 7) as f64, 0.0))
        .collect();
    let params = Params::default().with_backend(Backend::Rust);
    match reconstruct(&flat, &params) {
        Err(e @ Error::Triangulation(_)) => assert!(e.is_bad_input(), "{e}"),
        other => panic!("{other:?}"),
    }
    // Over the point limit: refused before any work, not the caller's input.
    let cloud = crownshape::read_points(sample()).unwrap();
    let small = Params {
        limits: Limits {
            max_points: Some(100),
            ..Limits::default()
        },
        ..params.clone()
    };
    match reconstruct(&cloud.points, &small) {
        Err(e @ Error::Limit(_)) => assert!(!e.is_bad_input(), "{e}"),
        other => panic!("{other:?}"),
    }
    // A bad fixed alpha: refused by validation.
    let bad = params.with_method(Method::Global {
        search: Search::Fixed(-1.0),
        criterion: Criterion::default(),
    });
    match reconstruct(&cloud.points, &bad) {
        Err(e @ Error::Params(_)) => assert!(e.to_string().contains("-1"), "{e}"),
        other => panic!("{other:?}"),
    }
    // An unknown output extension: a write error, and no file.
    let crown = reconstruct(
        &cloud.points,
        &Params::default().with_backend(Backend::Rust),
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("crown.stl");
    assert!(matches!(crown.write(&target), Err(Error::Write(_))));
    assert!(!target.exists());
}

#[test]
fn progress_events_come_in_started_fraction_finished_order() {
    let events = Arc::new(Mutex::new(Vec::new()));
    let seen = Arc::clone(&events);
    let params = Params::default()
        .with_backend(Backend::Rust)
        .on_progress(move |p| seen.lock().unwrap().push(p));
    let cloud = crownshape::read_points(sample()).unwrap();
    reconstruct(&cloud.points, &params).unwrap();
    let events = events.lock().unwrap().clone();
    let stages: Vec<Progress> = events
        .iter()
        .copied()
        .filter(|e| !matches!(e, Progress::Fraction(_)))
        .collect();
    let triangulate = Stage::Triangulate {
        points: cloud.points.len(),
    };
    let search = Stage::Search(Search::Exact);
    assert_eq!(
        stages,
        vec![
            Progress::Started(triangulate),
            Progress::Finished(triangulate),
            Progress::Started(search),
            Progress::Finished(search),
        ]
    );
    let fractions: Vec<f64> = events
        .iter()
        .filter_map(|e| match e {
            Progress::Fraction(f) => Some(*f),
            _ => None,
        })
        .collect();
    assert!(!fractions.is_empty());
    assert!(fractions.iter().all(|f| (0.0..=1.0).contains(f)));
    // Fractions only inside the search.
    let start = events
        .iter()
        .position(|e| *e == Progress::Started(search))
        .unwrap();
    let end = events
        .iter()
        .position(|e| *e == Progress::Finished(search))
        .unwrap();
    assert!(events
        .iter()
        .enumerate()
        .all(|(i, e)| !matches!(e, Progress::Fraction(_)) || (start < i && i < end)));
}

/// The report names the points the covering alpha waits for: below it they are outside the
/// solid; a stray point far from the tree is named alone, in the summary line too.
#[test]
fn the_points_that_set_alpha_are_named() {
    let mut cloud = crownshape::read_points(sample()).unwrap();
    let top = cloud.points.iter().map(|p| p.z).fold(f64::MIN, f64::max);
    let stray = cloud.points.len() as u32;
    cloud
        .points
        .push(crownshape::DVec3::new(0.3, -0.2, top + 25.0));
    let params = Params::default();
    let crown = reconstruct(&cloud.points, &params).unwrap();
    assert_eq!(crown.covering_alpha(), Some(crown.alpha()));
    let named: Vec<u32> = crown.alpha_set_by().iter().map(|p| p.index).collect();
    assert_eq!(named, vec![stray]);
    assert_eq!(crown.alpha_set_by()[0].z, top + 25.0);
    assert!(crown.alpha_set_by_few());
    // Just below the covering alpha the named point is outside the solid.
    let below = Method::Global {
        search: Search::Fixed(crown.alpha() * (1.0 - 1e-9)),
        criterion: Criterion::default(),
    };
    let under = reconstruct(&cloud.points, &params.clone().with_method(below)).unwrap();
    assert!(under
        .validity()
        .examples
        .contains(&crownshape::Defect::UncoveredPoint { point: stray }));
    // Without the stray point the crown is tighter.
    cloud.points.pop();
    let tree = reconstruct(&cloud.points, &params).unwrap();
    assert!(tree.alpha() < crown.alpha());
}

#[test]
fn the_palms_stray_point_is_named_in_report_and_summary() {
    let Some(palm) = common::data::scan("pytlidar_palm1_leafon.las") else {
        return;
    };
    let points = crownshape::read_points(&palm).unwrap().points;
    let dir = tempfile::tempdir().unwrap();
    let report = dir.path().join("palm.json");
    let o = Command::new(env!("CARGO_BIN_EXE_crownshape"))
        .arg("reconstruct")
        .arg(&palm)
        .arg("-o")
        .arg(dir.path().join("palm.ply"))
        .arg("--report")
        .arg(&report)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(json["alpha"], json["covering_alpha"]);
    let set_by = json["alpha_set_by"].as_array().unwrap();
    assert_eq!(set_by.len(), 1, "{set_by:?}");
    let i = set_by[0]["index"].as_u64().unwrap() as usize;
    let p = points[i];
    assert_eq!(set_by[0]["x"].as_f64(), Some(p.x));
    assert_eq!(set_by[0]["z"].as_f64(), Some(p.z));
    // It is a stray point: metres from any other point of the scan.
    let nearest = points
        .iter()
        .enumerate()
        .filter(|&(j, _)| j != i)
        .map(|(_, q)| q.distance(p))
        .fold(f64::INFINITY, f64::min);
    assert!(nearest > 5.0, "{nearest}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&format!(
            "alpha is set by the coverage of 1 of the {} points",
            points.len()
        )) && err.contains(&format!("point {i} at")),
        "{err}"
    );
}

#[test]
fn a_raised_cancel_flag_stops_the_run_between_stages() {
    let cloud = crownshape::read_points(sample()).unwrap();
    // Raised by the progress callback as the triangulation ends: the search never starts.
    let cancel = crownshape::Cancel::default();
    let events = Arc::new(Mutex::new(Vec::new()));
    let (flag, seen) = (cancel.clone(), events.clone());
    let params = Params {
        backend: Backend::Rust,
        cancel: cancel.clone(),
        ..Params::default()
    }
    .on_progress(move |p| {
        seen.lock().unwrap().push(p);
        if matches!(p, Progress::Finished(Stage::Triangulate { .. })) {
            flag.cancel();
        }
    });
    let result = reconstruct(&cloud.points, &params);
    assert!(matches!(result, Err(Error::Cancelled)), "{result:?}");
    assert!(!result.unwrap_err().is_bad_input());
    let seen = std::mem::take(&mut *events.lock().unwrap());
    assert!(
        seen.iter()
            .any(|p| matches!(p, Progress::Finished(Stage::Triangulate { .. }))),
        "{seen:?}"
    );
    assert!(
        !seen
            .iter()
            .any(|p| matches!(p, Progress::Started(Stage::Search(_)))),
        "{seen:?}"
    );
    // The same parameters with a flag nobody raised give the crown.
    let fresh = Params {
        cancel: crownshape::Cancel::default(),
        ..params.clone()
    };
    assert!(reconstruct(&cloud.points, &fresh).unwrap().is_valid());
    // A forest's trees, once raised: every one fails as cancelled.
    let forest = crownshape::forest::Forest {
        trees: vec![crownshape::forest::Tree {
            id: crownshape::forest::TreeId {
                label: "1".into(),
                number: Some(1.0),
            },
            points: cloud.points.clone(),
            classes: None,
        }],
        attribute: "test".into(),
        without_tree: 0,
        points: cloud.points.len(),
        crs: None,
    };
    let rows = crownshape::forest::grow(forest, &params, |g| g.crown.map(|_| ()));
    assert!(matches!(rows[..], [Err(Error::Cancelled)]), "{rows:?}");
}
