//! Unit tests of the pure-Rust backend that need no CGAL: the invariants (incl. the perturbed
//! Delaunay property, which makes the triangulation unique) on random and degenerate sets, the
//! typed errors, duplicates, and independence from the input order.

use approx::assert_relative_eq;
use glam::DVec3;

use super::*;
use crate::synthetic::SplitMix64;
use crate::triangulation::{canonical_tets, check_invariants, NO_CELL};

fn valid(points: &[DVec3]) -> Triangulation {
    let t = RustTriangulator.triangulate(points).expect("triangulation");
    if let Err(e) = check_invariants(&t, points) {
        panic!("invariants: {e}");
    }
    t
}

fn uniform(seed: u64, n: usize) -> Vec<DVec3> {
    let mut rng = SplitMix64(seed);
    (0..n).map(|_| rng.unit_point() * 10.0).collect()
}

fn lattice(k: usize) -> Vec<DVec3> {
    let mut points = Vec::new();
    for x in 0..k {
        for y in 0..k {
            for z in 0..k {
                points.push(DVec3::new(x as f64, y as f64, z as f64));
            }
        }
    }
    points
}

/// The canonical tets of a permuted input, mapped back to the original input indices.
fn tets_of_permutation(points: &[DVec3], perm: &[usize]) -> Vec<[u32; 4]> {
    let permuted: Vec<DVec3> = perm.iter().map(|&i| points[i]).collect();
    let t = valid(&permuted);
    let mut tets: Vec<[u32; 4]> = canonical_tets(&t)
        .into_iter()
        .map(|tet| {
            let mut m = tet.map(|k| perm[k as usize] as u32);
            m.sort_unstable();
            m
        })
        .collect();
    tets.sort_unstable();
    tets
}

#[test]
fn single_tetrahedron() {
    let points = [DVec3::ZERO, DVec3::X * 2.0, DVec3::Y * 2.0, DVec3::Z * 2.0];
    let t = valid(&points);
    assert_eq!(t.num_cells(), 1);
    assert_eq!(t.neighbors[0], [NO_CELL; 4]);
    assert_relative_eq!(t.sq_circumradius[0], 3.0, max_relative = 1e-14);
}

#[test]
fn random_clouds() {
    for (seed, n) in [(1, 5), (2, 20), (3, 200), (4, 3000)] {
        let points = uniform(seed, n);
        let t = valid(&points);
        assert_eq!(t.num_vertices(), n);
    }
}

#[test]
fn cube_and_lattices() {
    for k in 2..=6 {
        let t = valid(&lattice(k));
        assert_eq!(t.num_vertices(), k * k * k);
        // Every unit cube is cut into the same number of cells: 5 or 6 (perturbation decides).
        for &r in &t.sq_circumradius {
            assert_relative_eq!(r, 0.75, max_relative = 1e-14);
        }
        if k == 2 {
            assert!((5..=6).contains(&t.num_cells()));
        }
    }
}

#[test]
fn lattice_does_not_depend_on_the_input_order() {
    let points = lattice(4);
    let identity: Vec<usize> = (0..points.len()).collect();
    let reference = tets_of_permutation(&points, &identity);
    let mut rng = SplitMix64(17);
    for _ in 0..5 {
        let mut perm = identity.clone();
        for i in (1..perm.len()).rev() {
            perm.swap(i, rng.below(i as u64 + 1) as usize);
        }
        assert_eq!(tets_of_permutation(&points, &perm), reference);
    }
    let reversed: Vec<usize> = identity.iter().rev().copied().collect();
    assert_eq!(tets_of_permutation(&points, &reversed), reference);
}

#[test]
fn small_integer_grid_sets() {
    // 4 to 30 points on a 3x3x3 or 4x4x4 grid: full of coplanar and cospherical subsets.
    let mut rng = SplitMix64(2025);
    let mut triangulated = 0;
    for case in 0..400 {
        let side = 3 + (case % 2) as u64;
        let n = 4 + rng.below(27) as usize;
        let points: Vec<DVec3> = (0..n)
            .map(|_| {
                DVec3::new(
                    rng.below(side) as f64,
                    rng.below(side) as f64,
                    rng.below(side) as f64,
                )
            })
            .collect();
        match RustTriangulator.triangulate(&points) {
            Ok(t) => {
                if let Err(e) = check_invariants(&t, &points) {
                    panic!("case {case} {points:?}: {e}");
                }
                triangulated += 1;
            }
            Err(
                TriangulationError::TooFewPoints { .. } | TriangulationError::Degenerate { .. },
            ) => {}
            Err(e) => panic!("case {case}: {e}"),
        }
    }
    assert!(triangulated > 300, "{triangulated}");
}

#[test]
fn cospherical_and_cocircular_sets() {
    // Integer points on the sphere x^2 + y^2 + z^2 = 50 (many cospherical subsets).
    let mut sphere = Vec::new();
    for x in -7i32..=7 {
        for y in -7i32..=7 {
            for z in -7i32..=7 {
                if x * x + y * y + z * z == 50 {
                    sphere.push(DVec3::new(x as f64, y as f64, z as f64));
                }
            }
        }
    }
    assert!(sphere.len() > 50);
    valid(&sphere);
    // Stacked regular 8-gons ("a scanned stem"): cocircular rings in parallel planes.
    let ring = [
        (1.0, 0.0),
        (0.0, 1.0),
        (-1.0, 0.0),
        (0.0, -1.0),
        (0.6, 0.8),
        (-0.6, 0.8),
        (-0.6, -0.8),
        (0.6, -0.8),
    ];
    let stem: Vec<DVec3> = (0..6)
        .flat_map(|h| {
            ring.iter()
                .map(move |&(x, y)| DVec3::new(x * 5.0, y * 5.0, h as f64))
        })
        .collect();
    valid(&stem);
}

#[test]
fn duplicates_map_to_their_first_occurrence() {
    crate::triangulation::fixtures::assert_duplicates_map_to_first_occurrence(
        &uniform(7, 50),
        valid,
    );
    // -0.0 and 0.0 are one point.
    let mut signed = lattice(2);
    signed.push(DVec3::new(-0.0, 0.0, -0.0));
    let t = valid(&signed);
    assert_eq!(t.vertex_of_point[8], t.vertex_of_point[0]);
}

#[test]
fn too_few_and_degenerate_inputs_are_typed_errors() {
    let tri = |p: &[DVec3]| RustTriangulator.triangulate(p).unwrap_err();
    assert!(matches!(
        tri(&[]),
        TriangulationError::TooFewPoints { distinct: 0 }
    ));
    let three = uniform(3, 3);
    let repeated: Vec<DVec3> = three.iter().cycle().take(30).copied().collect();
    assert!(matches!(
        tri(&repeated),
        TriangulationError::TooFewPoints { distinct: 3 }
    ));
    let coplanar: Vec<DVec3> = (0..100)
        .map(|i| {
            let (x, y) = ((i * 37 % 101) as f64, (i * 11 % 53) as f64);
            DVec3::new(x, y, x + 2.0 * y - 3.0)
        })
        .collect();
    let err = tri(&coplanar);
    assert!(
        matches!(
            err,
            TriangulationError::Degenerate {
                dimension: 2,
                distinct: 100
            }
        ),
        "{err:?}"
    );
    assert!(err.to_string().contains("coplanar"));
    let collinear: Vec<DVec3> = (0..20)
        .map(|i| DVec3::new(1.0, 2.0, 3.0) + DVec3::new(1.0, -2.0, 0.5) * i as f64)
        .collect();
    assert!(matches!(
        tri(&collinear),
        TriangulationError::Degenerate {
            dimension: 1,
            distinct: 20
        }
    ));
    let same = vec![DVec3::ONE; 10];
    assert!(matches!(
        tri(&same),
        TriangulationError::TooFewPoints { distinct: 1 }
    ));
}

#[test]
fn bad_coordinates_are_backend_errors() {
    for bad in [f64::NAN, f64::INFINITY, 1e300, 1e-200] {
        let mut points = lattice(2);
        points[4].y = bad;
        match RustTriangulator.triangulate(&points) {
            Err(TriangulationError::Backend {
                backend: "rust",
                message,
            }) => {
                assert!(message.contains("point 4"), "{message}");
            }
            other => panic!("{bad}: expected a backend error, got {other:?}"),
        }
    }
}

#[test]
fn georeferenced_offsets_and_input_order() {
    let mut rng = SplitMix64(55);
    let points: Vec<DVec3> = (0..2000)
        .map(|_| {
            DVec3::new(
                5e5 + rng.range(0.0, 30.0),
                5e6 + rng.range(0.0, 30.0),
                100.0 + rng.range(0.0, 20.0),
            )
        })
        .collect();
    let t = valid(&points);
    assert_eq!(t.num_vertices(), 2000);
    let reversed: Vec<usize> = (0..points.len()).rev().collect();
    assert_eq!(tets_of_permutation(&points, &reversed), canonical_tets(&t));
}

/// The flat sapling cell (see `radius`): the double formula gives +inf or values off by any
/// amount depending on the vertex order; the backend gives the exact radius, rounded.
#[test]
fn nearly_flat_cell_gets_its_exact_radius() {
    let points = [
        DVec3::new(0.029409, 0.011623, 0.96),
        DVec3::new(0.030642, 0.025712, 0.97),
        DVec3::new(0.03707, 0.018051, 0.96),
        DVec3::new(0.022981, 0.019284, 0.97),
    ];
    let t = valid(&points);
    assert_eq!(t.num_cells(), 1);
    assert_relative_eq!(
        t.sq_circumradius[0],
        2.441_368_417_583_223_6e-4,
        max_relative = 1e-12
    );
}

/// The export is in the CGAL backend's canonical form: vertices numbered by first input
/// occurrence, each cell starting at its smallest vertex then the smallest of the rest, the cells
/// sorted, neighbours consistent.
#[test]
fn export_is_canonical() {
    let mut points = uniform(8, 3_000);
    // Duplicates, so first occurrences are not all the points.
    points.extend_from_within(100..400);
    points.rotate_right(150);
    let t = valid(&points);
    let mut seen = 0u32;
    for (i, &v) in t.vertex_of_point.iter().enumerate() {
        if t.point_of_vertex[v as usize] == i as u32 {
            assert_eq!(v, seen, "vertex ids follow first occurrences");
            seen += 1;
        } else {
            assert!(v < seen);
        }
    }
    assert_eq!(seen as usize, t.num_vertices());
    for c in &t.cells {
        assert!(
            c[0] < c[1].min(c[2]).min(c[3]) && c[1] < c[2].min(c[3]),
            "{c:?}"
        );
    }
    assert!(t.cells.windows(2).all(|w| w[0] < w[1]), "cells sorted");
    for (c, nb) in t.neighbors.iter().enumerate() {
        for (i, &n) in nb.iter().enumerate() {
            if n == NO_CELL {
                continue;
            }
            let mut f: Vec<u32> = (0..4).filter(|&k| k != i).map(|k| t.cells[c][k]).collect();
            f.sort_unstable();
            let back = t.neighbors[n as usize].iter().position(|&m| m == c as u32);
            let j = back.expect("neighbour relation is symmetric");
            let mut g: Vec<u32> = (0..4)
                .filter(|&k| k != j)
                .map(|k| t.cells[n as usize][k])
                .collect();
            g.sort_unstable();
            assert_eq!(f, g);
        }
    }
}
