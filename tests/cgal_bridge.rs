//! The CGAL bridge on real scans from the shared data directory (`$CROWNSHAPE_DATA`, else
//! `../shared/data` beside the crate). Without the data the tests print "skipping: ..." and pass,
//! unless `CROWNSHAPE_REQUIRE_DATA=1`.
#![cfg(feature = "cgal")]

use std::time::Instant;

use common::synthetic::SplitMix64;
use crownshape::triangulation::{
    alpha_shape_regular_facets, canonical_tets, check_invariants, CgalTriangulator, Triangulation,
    Triangulator, NO_CELL,
};
use glam::DVec3;

mod common;

/// A shared scan's points, read by the library's reader.
fn load(name: &str) -> Option<Vec<DVec3>> {
    let path = common::data::scan(name)?;
    let cloud = crownshape::read_points(&path).unwrap_or_else(|err| panic!("{err}"));
    Some(cloud.points)
}

fn triangulate_checked(name: &str, points: &[DVec3]) -> Triangulation {
    let start = Instant::now();
    let t = CgalTriangulator.triangulate(points).expect("triangulation");
    let elapsed = start.elapsed();
    check_invariants(&t, points).unwrap_or_else(|err| panic!("{name}: {err}"));
    eprintln!(
        "{name}: {} points, {} vertices, {} cells, triangulated in {:.3} s",
        points.len(),
        t.num_vertices(),
        t.num_cells(),
        elapsed.as_secs_f64()
    );
    t
}

/// The REGULARIZED regular facets from the cells' radii: one side interior (radius <= alpha), the
/// other exterior or infinite.
fn regular_facets(t: &Triangulation, sq_alpha: f64) -> Vec<[u32; 3]> {
    let interior = |c: u32| c != NO_CELL && t.sq_circumradius[c as usize] <= sq_alpha;
    let mut facets = Vec::new();
    for (c, cell) in t.cells.iter().enumerate() {
        for (i, &n) in t.neighbors[c].iter().enumerate() {
            if (n == NO_CELL || c < n as usize) && interior(c as u32) != interior(n) {
                let mut f = [0u32; 3];
                let others = (0..4)
                    .filter(|&j| j != i)
                    .map(|j| t.point_of_vertex[cell[j] as usize]);
                for (slot, v) in f.iter_mut().zip(others) {
                    *slot = v;
                }
                f.sort_unstable();
                facets.push(f);
            }
        }
    }
    facets.sort_unstable();
    facets
}

/// Triangulates, checks, and compares CGAL's alpha shape with the cells' radii near the median.
fn scan_round_trip(name: &str) {
    let Some(points) = load(name) else { return };
    let t = triangulate_checked(name, &points);

    let mut spectrum = t.sq_circumradius.clone();
    spectrum.sort_unstable_by(f64::total_cmp);
    let median = spectrum[spectrum.len() / 2];
    let at_median = alpha_shape_regular_facets(&points, median).expect("oracle");
    assert!(
        !at_median.is_empty(),
        "{name}: no regular facets at the median"
    );

    // Strictly between two distinct radii next to the median, so no cell ties with alpha.
    spectrum.dedup();
    let k = spectrum.partition_point(|&r| r < median);
    let between = 0.5 * (spectrum[k] + spectrum[k + 1]);
    let oracle = alpha_shape_regular_facets(&points, between).expect("oracle");
    let ours = regular_facets(&t, between);
    assert_eq!(
        oracle.len(),
        ours.len(),
        "{name}: regular facet count at {between}"
    );
    assert!(oracle == ours, "{name}: regular facets differ at {between}");
    eprintln!(
        "{name}: {} regular facets at sq alpha {between:.6e}",
        ours.len()
    );
}

#[test]
fn rtwig_coffeetree() {
    scan_round_trip("rtwig_coffeetree_leafoff.txt");
}

#[test]
fn rtls_pc_tree() {
    scan_round_trip("rtls_pc_tree_leafon.txt");
}

/// 70% of the lines duplicate other lines: every one must map to its first occurrence.
#[test]
fn voxr_sapling_duplicates() {
    let name = "voxr_treecloud2013_sapling.xyz";
    let Some(points) = load(name) else { return };
    let t = triangulate_checked(name, &points);
    assert!(
        t.num_vertices() < points.len() / 2,
        "{} vertices",
        t.num_vertices()
    );
}

/// CGAL's symbolic perturbation makes the triangulation a function of the point set alone, so a
/// shuffled input (with duplicates appended) gives the same tetrahedra.
#[test]
fn shuffled_input_gives_the_same_tetrahedra() {
    let name = "rtwig_coffeetree_leafoff.txt";
    let Some(points) = load(name) else { return };
    let t = triangulate_checked(name, &points);

    let mut rng = SplitMix64(0xC0FFEE);
    let mut order: Vec<u32> = (0..points.len() as u32).collect();
    for i in (1..order.len()).rev() {
        order.swap(i, (rng.next_u64() % (i as u64 + 1)) as usize);
    }
    // Every tenth point again, at the end.
    order.extend((0..points.len() as u32).step_by(10));
    let shuffled: Vec<DVec3> = order.iter().map(|&i| points[i as usize]).collect();
    let s = triangulate_checked("shuffled", &shuffled);

    // Express both as vertex ids of `t`.
    let to_t = |tets: Vec<[u32; 4]>, via: &[u32]| -> Vec<[u32; 4]> {
        let mut out: Vec<[u32; 4]> = tets
            .into_iter()
            .map(|tet| {
                let mut q = tet.map(|p| t.vertex_of_point[via[p as usize] as usize]);
                q.sort_unstable();
                q
            })
            .collect();
        out.sort_unstable();
        out
    };
    let identity: Vec<u32> = (0..points.len() as u32).collect();
    assert!(to_t(canonical_tets(&t), &identity) == to_t(canonical_tets(&s), &order));
}
