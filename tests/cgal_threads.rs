//! CGAL's parallel triangulation gives the same [`Triangulation`] as the sequential one, bit for bit
//! (every array, the squared radii included), for any thread count: CGAL's Delaunay triangulation
//! with symbolic perturbation is unique, and the bridge exports it in canonical form.
//!
//! The timings behind [`PARALLEL_MIN_POINTS`](crownshape::triangulation::PARALLEL_MIN_POINTS) are
//! measured by `crownshape bench --threads 1,2` (see docs/BENCHMARKS.md), not by tests.
#![cfg(feature = "cgal")]

mod common;

use std::time::Instant;

use common::data::scan;
use common::synthetic::SplitMix64;
use crownshape::points::{read_points, recentre};
use crownshape::triangulation::{
    bench_cgal_alpha_shape, bench_cgal_delaunay, check_invariants, CgalTriangulator, Triangulation,
    Triangulator,
};
use glam::DVec3;

/// `threads` threads, whatever the cloud's size.
fn always_parallel(threads: usize) -> CgalTriangulator {
    CgalTriangulator {
        threads,
        parallel_min_points: 0,
    }
}

fn random_cloud(seed: u64, n: usize) -> Vec<DVec3> {
    let mut rng = SplitMix64(seed);
    (0..n)
        .map(|_| {
            DVec3::new(
                rng.range(-20.0, 20.0),
                rng.range(-20.0, 20.0),
                rng.unit() * 15.0,
            )
        })
        .collect()
}

/// Asserts `a == b` array by array, radii by their bits, naming the first difference.
fn assert_identical(what: &str, a: &Triangulation, b: &Triangulation) {
    assert_eq!(
        a.vertex_of_point, b.vertex_of_point,
        "{what}: vertex_of_point"
    );
    assert_eq!(
        a.point_of_vertex, b.point_of_vertex,
        "{what}: point_of_vertex"
    );
    assert_eq!(a.cells.len(), b.cells.len(), "{what}: cell count");
    if let Some(c) = (0..a.cells.len()).find(|&c| a.cells[c] != b.cells[c]) {
        panic!("{what}: cell {c} is {:?} and {:?}", a.cells[c], b.cells[c]);
    }
    if let Some(c) = (0..a.cells.len()).find(|&c| a.neighbors[c] != b.neighbors[c]) {
        panic!(
            "{what}: neighbours of cell {c} are {:?} and {:?}",
            a.neighbors[c], b.neighbors[c]
        );
    }
    let bits =
        |t: &Triangulation| -> Vec<u64> { t.sq_circumradius.iter().map(|r| r.to_bits()).collect() };
    assert!(bits(a) == bits(b), "{what}: sq_circumradius differs");
}

/// The canonical form itself: vertex ids follow the input, cells are sorted and start with their
/// two smallest vertices.
fn assert_canonical(t: &Triangulation) {
    assert!(t.point_of_vertex.windows(2).all(|w| w[0] < w[1]));
    assert!(t.cells.windows(2).all(|w| w[0] < w[1]), "cells sorted");
    for cell in &t.cells {
        assert!(
            cell[0] < cell[1] && cell[1] < cell[2].min(cell[3]),
            "{cell:?}"
        );
    }
}

fn assert_same_for_all_thread_counts(what: &str, points: &[DVec3]) {
    let clock = Instant::now();
    let sequential = always_parallel(1).triangulate(points).expect("sequential");
    eprintln!(
        "{what}: {} points, {} cells; sequential in {:.2} s",
        points.len(),
        sequential.num_cells(),
        clock.elapsed().as_secs_f64()
    );
    assert_canonical(&sequential);
    for threads in [2, 4] {
        let clock = Instant::now();
        let parallel = always_parallel(threads)
            .triangulate(points)
            .expect("parallel");
        eprintln!(
            "{what}: {threads} threads in {:.2} s",
            clock.elapsed().as_secs_f64()
        );
        assert_identical(
            &format!("{what}, 1 vs {threads} threads"),
            &sequential,
            &parallel,
        );
        // Below the parallel insertion's threshold the insertion is sequential and only the
        // export runs on `threads` threads: the same arrays again.
        let split = CgalTriangulator::with_threads(threads);
        if split.threads_for(points.len()) == 1 {
            let t = split.triangulate(points).expect("sequential insertion");
            assert_identical(
                &format!("{what}, 1 vs {threads} export threads"),
                &sequential,
                &t,
            );
        }
    }
}

#[test]
fn random_cloud_is_identical_for_1_2_and_4_threads() {
    let points = random_cloud(20_261_213, 300_000);
    assert_same_for_all_thread_counts("random 300k", &points);
}

#[test]
fn rtls_scan_is_identical_for_1_2_and_4_threads() {
    let Some(path) = scan("rtls_pc_tree_leafon.txt") else {
        return;
    };
    let cloud = read_points(&path).unwrap();
    let points = recentre(&cloud.points).points;
    assert_same_for_all_thread_counts("rtls_pc_tree_leafon.txt", &points);
}

#[test]
fn parallel_triangulation_passes_the_invariants_with_duplicates() {
    let base = random_cloud(77, 20_000);
    // Every point twice, the copies in reverse order: vertex k is still the k-th point.
    let points: Vec<DVec3> = base.iter().chain(base.iter().rev()).copied().collect();
    let t = always_parallel(2).triangulate(&points).unwrap();
    check_invariants(&t, &points).unwrap();
    assert_canonical(&t);
    assert_eq!(t.num_vertices(), base.len());
    assert!(t
        .point_of_vertex
        .iter()
        .enumerate()
        .all(|(k, &p)| p as usize == k));
    let n = base.len();
    assert!((0..n).all(|i| t.vertex_of_point[2 * n - 1 - i] == i as u32));
}

#[test]
fn small_clouds_triangulate_sequentially() {
    let t = CgalTriangulator::with_threads(4);
    assert_eq!(t.threads_for(1000), 1);
    assert_eq!(t.threads_for(t.parallel_min_points), 4);
    assert_eq!(CgalTriangulator::with_threads(1).threads_for(usize::MAX), 1);
    assert!(CgalTriangulator::default().threads_for(usize::MAX) >= 1);
}

#[test]
fn bench_functions_report_times_and_the_optimal_alpha() {
    let points = random_cloud(5, 5_000);
    for threads in [1, 2] {
        let s = bench_cgal_delaunay(&points, threads).unwrap();
        assert!(s > 0.0 && s < 60.0, "{s}");
    }
    let b = bench_cgal_alpha_shape(&points).unwrap();
    let sum = b.triangulation_s + b.alpha_shape_s + b.optimal_alpha_s;
    assert!((b.seconds - sum).abs() <= 1e-9 * sum.max(1.0), "{b:?}");
    assert!(
        b.optimal_sq_alpha > 0.0 && b.optimal_sq_alpha.is_finite(),
        "{b:?}"
    );
    // Flat input has no alpha shape.
    let flat: Vec<DVec3> = (0..10)
        .map(|i| DVec3::new(i as f64, (i * i) as f64, 0.0))
        .collect();
    assert!(bench_cgal_alpha_shape(&flat).is_err());
}

/// The whole pipeline (triangulation, classification, sweep, extraction) gives the same crown,
/// bit for bit, on one thread and on four.
#[test]
fn the_crown_is_identical_for_1_and_4_threads() {
    let Some(path) = common::data::scan("rtls_pc_tree_leafon.txt") else {
        return;
    };
    let cloud = crownshape::points::read_points(&path).unwrap();
    let crown_with = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let prepared = crownshape::pipeline::prepare_with(
                &cloud.points,
                crownshape::triangulation::Backend::Cgal,
                threads,
            )
            .unwrap();
            let crown = prepared
                .crown(
                    crownshape::pipeline::Search::Exact,
                    crownshape::alpha_search::Criterion::default(),
                    &mut |_| {},
                )
                .unwrap();
            (
                crown.found.alpha.to_bits(),
                crown.faces,
                crown.vertex_points,
                crown.volume.to_bits(),
                crown.area.to_bits(),
                crown.found.candidates,
            )
        })
    };
    assert!(crown_with(1) == crown_with(4));
}
