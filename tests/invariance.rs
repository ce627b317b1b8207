//! Invariance of the crown under rigid motions, on two real scans (`rtls_pc_tree_leafon.txt`,
//! near the origin, and `pytlidar_palm1_leafon.las`, georeferenced):
//!
//! - a rotation about an oblique axis by 0.7 rad about the cloud's centre, then a translation of
//!   the centre to (5e5, 5e6, 0) m, rounds every coordinate once: the triangulation may differ
//!   where the scan has ties (cospherical points on its grid), so alpha is compared with a
//!   relative tolerance and the face count with a bound, both measured (docs/HOSTILE.md);
//! - a translation by exactly representable offsets, for which every coordinate's sum is exact,
//!   gives bit-identical results: the exact recentring moves both clouds to the same points;
//! - in every run the mesh's vertices are input points bit for bit.
//!
//! Skipped with a notice when the scans are missing, unless `CROWNSHAPE_REQUIRE_DATA=1`.
#![cfg(feature = "cgal")]

mod common;

use crownshape::alpha_search::Criterion;
use crownshape::pipeline::{prepare_with, Search};
use crownshape::points::read_points;
use crownshape::triangulation::Backend;
use glam::{DMat3, DVec3};

/// The outcome of one reconstruction.
#[derive(Debug, Clone, PartialEq)]
struct Outcome {
    alpha: f64,
    faces: usize,
    boundary_points: usize,
    volume: f64,
    area: f64,
    /// The recentred points, bit for bit.
    recentred: Vec<[u64; 3]>,
    /// The sorted faces, as input point indices.
    face_set: Vec<[u32; 3]>,
}

fn bits(p: DVec3) -> [u64; 3] {
    p.to_array().map(f64::to_bits)
}

fn reconstruct(points: &[DVec3]) -> Outcome {
    let prepared = prepare_with(points, Backend::Cgal, 0).unwrap();
    let crown = prepared
        .crown(Search::Exact, Criterion::default(), &mut |_| {})
        .unwrap();
    assert!(crown.found.valid);
    let mesh = prepared.mesh(&crown);
    // Output coordinates are the input's, bit for bit.
    for (k, &i) in crown.vertex_points.iter().enumerate() {
        assert_eq!(bits(mesh.vertices[k]), bits(points[i as usize]));
    }
    let mut face_set: Vec<[u32; 3]> = crown
        .faces
        .iter()
        .map(|f| {
            let mut g = f.map(|v| crown.vertex_points[v as usize]);
            // Rotate so the smallest index is first (orientation kept).
            let m = (0..3).min_by_key(|&k| g[k]).unwrap();
            g.rotate_left(m);
            g
        })
        .collect();
    face_set.sort_unstable();
    Outcome {
        alpha: crown.found.alpha,
        faces: crown.faces.len(),
        boundary_points: crown.vertex_points.len(),
        volume: crown.volume,
        area: crown.area,
        recentred: prepared.recentred.points.iter().map(|&p| bits(p)).collect(),
        face_set,
    }
}

/// Rotation by `angle` about `axis` (Rodrigues).
fn rotation(axis: DVec3, angle: f64) -> DMat3 {
    DMat3::from_axis_angle(axis.normalize(), angle)
}

fn centre(points: &[DVec3]) -> DVec3 {
    let (lo, hi) = points.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    (lo + hi) * 0.5
}

/// `points + t`, asserting that every sum is exact (`(p + t) - t == p` and `(p + t) - p == t`,
/// which for sums in one binade is exactness).
fn translate_exactly(points: &[DVec3], t: DVec3) -> Vec<DVec3> {
    points
        .iter()
        .map(|&p| {
            let q = p + t;
            assert_eq!(bits(q - t), bits(p), "inexact translation of {p}");
            assert_eq!(bits(q - p), bits(t), "inexact translation of {p}");
            q
        })
        .collect()
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs())
}

fn report(name: &str, what: &str, o: &Outcome) {
    eprintln!(
        "{name}: {what}: alpha {:.17e}, faces {}, boundary points {}, volume {:.6}, area {:.6}",
        o.alpha, o.faces, o.boundary_points, o.volume, o.area
    );
}

/// The bounds of the rotated runs: alpha within 1e-9 relative (measured 2.6e-11 and 1.1e-10,
/// docs/HOSTILE.md); the face count within 1%, the slack for ties the rotation's rounding could
/// break differently (measured: none, the faces are the same).
const ALPHA_TOLERANCE: f64 = 1e-9;
const FACE_TOLERANCE: f64 = 0.01;

fn check_scan(name: &str) {
    let Some(path) = common::data::scan(name) else {
        return;
    };
    let points = read_points(&path).unwrap().points;
    let base = reconstruct(&points);
    report(name, "as read", &base);

    // Rigid motion: rotate about the centre, move the centre to (5e5, 5e6, 0).
    let c = centre(&points);
    let r = rotation(DVec3::new(1.0, 2.0, 3.0), 0.7);
    let target = DVec3::new(5e5, 5e6, 0.0);
    let moved: Vec<DVec3> = points.iter().map(|&p| r * (p - c) + target).collect();
    let rotated = reconstruct(&moved);
    report(
        name,
        "rotated 0.7 rad about (1,2,3), centre at (5e5, 5e6, 0)",
        &rotated,
    );
    let da = relative(base.alpha, rotated.alpha);
    let df = relative(base.faces as f64, rotated.faces as f64);
    let dv = relative(base.volume, rotated.volume);
    eprintln!(
        "{name}: rotated vs as read: alpha rel. diff {da:.3e}, faces {} vs {} (rel. {df:.3e}), \
         volume rel. diff {dv:.3e}",
        rotated.faces, base.faces
    );
    assert!(da <= ALPHA_TOLERANCE, "{name}: alpha {da:e}");
    // Measured: the same faces, as input point indices (the rounding breaks no tie that matters
    // here); a change would have to stay within the bound below.
    let same_faces = rotated.face_set == base.face_set;
    eprintln!("{name}: rotated run has the same faces as input indices: {same_faces}");
    assert!(df <= FACE_TOLERANCE, "{name}: faces {df:e}");
    assert!(same_faces, "{name}: the rotated crown has other faces");

    // Exact translations: of the cloud as read (if its coordinates allow one) and of the moved
    // cloud, whose coordinates all lie in one binade per axis.
    let t = DVec3::new(1024.0, -2048.0, 0.0);
    for (what, cloud, outcome) in [("as read", &points, &base), ("moved", &moved, &rotated)] {
        if what == "as read" && c.x.abs() < 1e5 {
            // Near the origin, no offset keeps every sum exact.
            continue;
        }
        let shifted = translate_exactly(cloud, t);
        let again = reconstruct(&shifted);
        report(name, &format!("{what} + (1024, -2048, 0) exactly"), &again);
        assert_eq!(again.recentred, outcome.recentred, "{name}: {what}");
        assert_eq!(
            again.alpha.to_bits(),
            outcome.alpha.to_bits(),
            "{name}: {what}"
        );
        assert_eq!(again.face_set, outcome.face_set, "{name}: {what}");
        assert_eq!(
            again.volume.to_bits(),
            outcome.volume.to_bits(),
            "{name}: {what}"
        );
        assert_eq!(
            again.area.to_bits(),
            outcome.area.to_bits(),
            "{name}: {what}"
        );
    }
}

#[test]
fn rtls_tree_is_invariant_under_rigid_motion() {
    check_scan("rtls_pc_tree_leafon.txt");
}

#[test]
fn pytlidar_palm_is_invariant_under_rigid_motion() {
    check_scan("pytlidar_palm1_leafon.las");
}
