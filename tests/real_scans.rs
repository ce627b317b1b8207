//! The default reconstruction on every shared real scan: a closed, outward-oriented, edge- and
//! vertex-manifold mesh, free of self-intersections, enclosing every input point, whose faces are
//! exactly CGAL `Alpha_shape_3`'s REGULAR facets at the reported alpha; and the exact search's
//! alpha is never larger than the paper's bisection's. The local method's crown passes the same
//! checks. CGAL's `Fixed_alpha_shape_3` gives the same facets too; on the 1.5M-point forest plot it
//! is the only oracle (`Alpha_shape_3` with exact comparisons took about 500 s there).
#![cfg(feature = "cgal")]

mod common;

use std::time::Instant;

use common::crown_check::assert_valid_crown;
use common::data::{scan, NAMED_SCANS, OTHER_SCANS};
use crownshape::alpha_search::{exact_from, Criterion, LocalOptions, Start};
use crownshape::pipeline::{prepare, Search};
use crownshape::points::read_points;
use crownshape::triangulation::{alpha_shape_regular_facets, fixed_alpha_shape_regular_facets};
use crownshape::triangulation::{canonical_tets, Backend};

/// Which of CGAL's alpha shapes check the faces.
#[derive(Clone, Copy)]
enum Oracles {
    /// `Alpha_shape_3` (exact comparisons) and `Fixed_alpha_shape_3`.
    Both,
    /// `Fixed_alpha_shape_3` alone.
    Fixed,
}

fn verify_scan(name: &str) {
    verify_scan_with(name, Oracles::Both);
}

fn verify_scan_with(name: &str, oracles: Oracles) {
    let Some(path) = scan(name) else { return };
    let clock = Instant::now();
    let cloud = read_points(&path).unwrap();
    let prepared = prepare(&cloud.points, Backend::Cgal).unwrap();
    let crown = prepared
        .crown(Search::Exact, Criterion::default(), &mut |_| {})
        .unwrap();
    let found = &crown.found;
    let seconds = clock.elapsed().as_secs_f64();

    assert_valid_crown(name, &prepared, &crown, &cloud.points);
    let t = &prepared.triangulation;

    // CGAL's own alpha shapes at the same (squared) alpha have exactly these faces.
    let sq_alpha = prepared.radii.squared_alpha_for(t, found.alpha);
    let fixed = fixed_alpha_shape_regular_facets(&prepared.recentred.points, sq_alpha).unwrap();
    let oracle = match oracles {
        Oracles::Both => {
            let oracle = alpha_shape_regular_facets(&prepared.recentred.points, sq_alpha).unwrap();
            assert!(
                oracle == fixed,
                "{name}: Alpha_shape_3 and Fixed_alpha_shape_3 differ"
            );
            oracle
        }
        Oracles::Fixed => fixed,
    };
    let mut ours: Vec<[u32; 3]> = crown
        .faces
        .iter()
        .map(|f| {
            let mut g = f.map(|v| crown.vertex_points[v as usize]);
            g.sort_unstable();
            g
        })
        .collect();
    ours.sort_unstable();
    assert_eq!(ours.len(), oracle.len(), "{name}: face count vs CGAL");
    assert!(
        ours == oracle,
        "{name}: faces differ from CGAL's REGULAR facets"
    );

    // Starting the sweep from nothing instead of the covering alpha changes nothing.
    let from_empty = exact_from(
        t,
        &prepared.complex,
        &prepared.radii,
        prepared.interval(),
        Criterion::default(),
        Start::Empty,
        &mut |_| {},
    )
    .unwrap();
    assert_eq!(from_empty.alpha, found.alpha, "{name}");
    assert!(from_empty.interior == found.interior, "{name}");

    // The paper's bisection finds a valid alpha, never smaller than the exact one.
    let bisected = prepared
        .crown(Search::Bisect, Criterion::default(), &mut |_| {})
        .unwrap();
    assert!(bisected.found.valid, "{name}");
    assert!(
        found.alpha <= bisected.found.alpha,
        "{name}: exact {} > bisect {}",
        found.alpha,
        bisected.found.alpha
    );
    // The local method: a valid crown too, with faces carrying local alphas >= alpha0.
    let local = prepared.local(LocalOptions::default());
    assert_valid_crown(
        &format!("{name} (local)"),
        &prepared,
        &local.crown,
        &cloud.points,
    );
    let face_alpha = local.crown.face_alpha.as_ref().unwrap();
    assert_eq!(face_alpha.len(), local.crown.faces.len(), "{name}");
    assert!(
        face_alpha.iter().all(|&a| a >= local.local.alpha0),
        "{name}"
    );
    eprintln!(
        "{name} (local): alpha0 {:.6}, {} cells added, {} removed, {} cavity cells, {} faces, \
         volume {:.4} (global {:.4}), genus {:?}",
        local.local.alpha0,
        local.local.added,
        local.local.removed,
        local.local.cavity_cells,
        local.crown.faces.len(),
        local.crown.volume,
        crown.volume,
        local.crown.found.report.genus
    );
    eprintln!(
        "{name}: {} points, alpha {:.6} (bisect {:.6}), {} boundary points, {} faces, volume {:.4}, genus {:?}, {:.2} s",
        cloud.points.len(),
        found.alpha,
        bisected.found.alpha,
        crown.vertex_points.len(),
        crown.faces.len(),
        crown.volume,
        found.report.genus,
        seconds
    );
}

#[test]
fn rtls_pc_tree_leafon() {
    verify_scan(NAMED_SCANS[0]);
}

#[test]
fn treegraph_wood38m_leafoff() {
    verify_scan(NAMED_SCANS[1]);
}

#[test]
fn adtree_lille_2() {
    verify_scan(NAMED_SCANS[2]);
}

#[test]
fn archi_tree1_leafoff() {
    verify_scan(NAMED_SCANS[3]);
}

#[test]
fn every_other_single_tree_scan() {
    for name in OTHER_SCANS {
        verify_scan(name);
    }
}

#[test]
fn exact_recentring_keeps_the_triangulation() {
    let cgal = Backend::Cgal.triangulator();
    for name in common::data::single_tree_scans() {
        let Some(path) = scan(name) else { return };
        let cloud = read_points(&path).unwrap();
        let shifted = crownshape::points::recentre(&cloud.points);
        let raw = canonical_tets(&cgal.triangulate(&cloud.points).unwrap());
        let moved = canonical_tets(&cgal.triangulate(&shifted.points).unwrap());
        assert!(
            raw == moved,
            "{name}: shift {:?} changed the triangulation",
            shifted.shift
        );
    }
}

#[test]
fn treeiso_lpine_forest_plot_of_1_5_million_points() {
    verify_scan_with("treeiso_lpine_plot.laz", Oracles::Fixed);
}
