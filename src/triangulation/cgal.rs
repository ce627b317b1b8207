//! The CGAL backend: `CGAL::Delaunay_triangulation_3` over the exact-predicates kernel, through the
//! crate's one `#[cxx::bridge]` (the C++ side is `cpp/crownshape.h` and `cpp/crownshape.cpp`).
//!
//! One bridge call builds the whole triangulation and returns it as flat arrays; C++ exceptions
//! arrive as `Err`. Without the `cgal` feature the bridge is not compiled and [`CgalTriangulator`]
//! reports [`TriangulationError::BackendUnavailable`].

use glam::DVec3;

use super::{Triangulation, TriangulationError, Triangulator};

const BACKEND: &str = "cgal";

#[cfg(feature = "cgal")]
#[allow(unsafe_code)] // cxx expands to unsafe FFI glue; the functions it declares are safe to call.
#[cxx::bridge(namespace = "crownshape")]
mod ffi {
    /// CGAL's triangulation as flat arrays, numbered in CGAL's iteration order.
    struct CgalTriangulation {
        /// `Triangulation_3::dimension()`: 3, or less for degenerate input (then `cells` is empty).
        dimension: i32,
        /// For every input point, its vertex id (duplicate points share a vertex).
        vertex_of_point: Vec<u32>,
        /// For every vertex, the smallest input index on it.
        point_of_vertex: Vec<u32>,
        /// Four vertex ids per finite cell, in CGAL's (positive) order.
        cells: Vec<u32>,
        /// Four cell ids per finite cell: the cell opposite vertex `i`, `u32::MAX` if infinite.
        neighbors: Vec<u32>,
        /// `CGAL::squared_radius` of every finite cell.
        sq_circumradius: Vec<f64>,
    }

    unsafe extern "C++" {
        include!("crownshape/cpp/crownshape.h");

        fn triangulate(xyz: &[f64]) -> Result<CgalTriangulation>;
        fn alpha_shape_regular_facets(xyz: &[f64], sq_alpha: f64) -> Result<Vec<u32>>;
        fn alpha_shape_optimal(xyz: &[f64]) -> Result<f64>;
    }
}

/// The CGAL backend ([`Backend::Cgal`](super::Backend::Cgal)).
#[derive(Debug, Clone, Copy, Default)]
pub struct CgalTriangulator;

impl Triangulator for CgalTriangulator {
    fn name(&self) -> &'static str {
        BACKEND
    }

    #[cfg(feature = "cgal")]
    fn triangulate(&self, points: &[DVec3]) -> Result<Triangulation, TriangulationError> {
        let raw = ffi::triangulate(&interleave(points)).map_err(backend_error)?;
        from_raw(raw, points.len())
    }

    #[cfg(not(feature = "cgal"))]
    fn triangulate(&self, _points: &[DVec3]) -> Result<Triangulation, TriangulationError> {
        Err(TriangulationError::BackendUnavailable {
            backend: BACKEND,
            reason: "crownshape was built without the `cgal` feature; rebuild with default \
                     features after installing libcgal-dev"
                .to_owned(),
        })
    }
}

/// Test and benchmark oracle: the REGULAR facets of CGAL's own `Alpha_shape_3` (REGULARIZED mode)
/// at squared alpha `sq_alpha`.
///
/// Each facet is three input indices (the first occurrence of each point, as in
/// [`Triangulation::point_of_vertex`]), ascending; the facets are sorted. CGAL counts a cell whose
/// squared radius equals `sq_alpha` as interior; to compare with another classification without
/// rounding ties, pick `sq_alpha` strictly between two values of the spectrum.
#[cfg(feature = "cgal")]
pub fn alpha_shape_regular_facets(
    points: &[DVec3],
    sq_alpha: f64,
) -> Result<Vec<[u32; 3]>, TriangulationError> {
    let flat =
        ffi::alpha_shape_regular_facets(&interleave(points), sq_alpha).map_err(backend_error)?;
    Ok(flat.chunks_exact(3).map(|f| [f[0], f[1], f[2]]).collect())
}

/// Benchmark oracle: the squared alpha of CGAL's `Alpha_shape_3::find_optimal_alpha(1)`, the
/// smallest alpha whose alpha solid is one component containing every point.
#[cfg(feature = "cgal")]
pub fn alpha_shape_optimal_sq_alpha(points: &[DVec3]) -> Result<f64, TriangulationError> {
    ffi::alpha_shape_optimal(&interleave(points)).map_err(backend_error)
}

#[cfg(feature = "cgal")]
fn interleave(points: &[DVec3]) -> Vec<f64> {
    points.iter().flat_map(|p| p.to_array()).collect()
}

#[cfg(feature = "cgal")]
fn backend_error(err: cxx::Exception) -> TriangulationError {
    TriangulationError::Backend {
        backend: BACKEND,
        message: err.what().to_owned(),
    }
}

/// Checks the shape of the bridge's arrays and regroups them, one array at a time so that at most
/// one flat array and its regrouped copy are alive together.
#[cfg(feature = "cgal")]
fn from_raw(
    raw: ffi::CgalTriangulation,
    n_points: usize,
) -> Result<Triangulation, TriangulationError> {
    let ffi::CgalTriangulation {
        dimension,
        vertex_of_point,
        point_of_vertex,
        cells,
        neighbors,
        sq_circumradius,
    } = raw;
    if dimension < 3 {
        return Err(TriangulationError::lower_dimensional(
            dimension,
            point_of_vertex.len(),
        ));
    }
    let nc = sq_circumradius.len();
    if vertex_of_point.len() != n_points || cells.len() != 4 * nc || neighbors.len() != 4 * nc {
        return Err(TriangulationError::Backend {
            backend: BACKEND,
            message: format!(
                "malformed result: {} point ids for {n_points} points, {} cell and {} neighbour \
                 ids for {nc} cells",
                vertex_of_point.len(),
                cells.len(),
                neighbors.len()
            ),
        });
    }
    let cells = quadruples(cells);
    let neighbors = quadruples(neighbors);
    Ok(Triangulation {
        vertex_of_point,
        point_of_vertex,
        cells,
        neighbors,
        sq_circumradius,
    })
}

#[cfg(feature = "cgal")]
fn quadruples(flat: Vec<u32>) -> Vec<[u32; 4]> {
    flat.chunks_exact(4)
        .map(|q| [q[0], q[1], q[2], q[3]])
        .collect()
}

#[cfg(all(test, feature = "cgal"))]
mod tests {
    use approx::assert_relative_eq;

    use super::*;
    use crate::synthetic::SplitMix64;
    use crate::triangulation::{check_invariants, NO_CELL};

    fn point(rng: &mut SplitMix64, scale: f64) -> DVec3 {
        DVec3::new(rng.unit(), rng.unit(), rng.unit()) * scale
    }

    fn cloud(seed: u64, n: usize) -> Vec<DVec3> {
        let mut rng = SplitMix64(seed);
        (0..n).map(|_| point(&mut rng, 10.0)).collect()
    }

    fn triangulate(points: &[DVec3]) -> Result<Triangulation, TriangulationError> {
        CgalTriangulator.triangulate(points)
    }

    fn valid(points: &[DVec3]) -> Triangulation {
        let t = triangulate(points).expect("triangulation");
        check_invariants(&t, points).expect("invariants");
        t
    }

    #[test]
    fn single_tetrahedron() {
        let points = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(0.0, 2.0, 0.0),
            DVec3::new(0.0, 0.0, 2.0),
        ];
        let t = valid(&points);
        assert_eq!(t.num_vertices(), 4);
        assert_eq!(t.num_cells(), 1);
        assert_eq!(t.neighbors[0], [NO_CELL; 4]);
        // The circumcentre is (1, 1, 1): squared radius 3.
        assert_relative_eq!(t.sq_circumradius[0], 3.0, max_relative = 1e-14);
        let mut vertices = t.cells[0];
        vertices.sort_unstable();
        assert_eq!(vertices, [0, 1, 2, 3]);
    }

    #[test]
    fn cube_corners_are_cospherical_but_triangulate() {
        let points: Vec<DVec3> = (0..8)
            .map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64))
            .collect();
        let t = valid(&points);
        assert_eq!(t.num_vertices(), 8);
        // Any triangulation of the cube has 5 or 6 tetrahedra, each with the cube's circumsphere.
        assert!((5..=6).contains(&t.num_cells()), "{} cells", t.num_cells());
        for &r in &t.sq_circumradius {
            assert_relative_eq!(r, 0.75, max_relative = 1e-14);
        }
        let hull_facets = t
            .neighbors
            .iter()
            .flatten()
            .filter(|&&n| n == NO_CELL)
            .count();
        assert_eq!(hull_facets, 12, "two triangles per face of the cube");
    }

    #[test]
    fn duplicates_map_to_their_first_occurrence() {
        let base = cloud(7, 50);
        // Every point three times: first in order, then reversed, then in order again.
        let points: Vec<DVec3> = base
            .iter()
            .chain(base.iter().rev())
            .chain(base.iter())
            .copied()
            .collect();
        let t = valid(&points);
        assert_eq!(t.num_vertices(), base.len());
        let n = base.len();
        for (i, &v) in t.vertex_of_point.iter().enumerate() {
            let original = match i / n {
                0 | 2 => i % n,
                _ => n - 1 - i % n,
            };
            assert_eq!(
                t.point_of_vertex[v as usize] as usize, original,
                "point {i}"
            );
        }
        // The duplicated cloud triangulates like the plain one.
        let plain = valid(&base);
        assert_eq!(
            crate::triangulation::canonical_tets(&t),
            crate::triangulation::canonical_tets(&plain)
        );
    }

    /// From `voxr_treecloud2013_sapling.xyz`: in decimal the four points are a parallelogram
    /// (p0 + p1 = p2 + p3), in binary they are just off one plane.
    #[test]
    fn nearly_flat_cell_has_a_huge_or_infinite_radius() {
        let points = [
            DVec3::new(0.029409, 0.011623, 0.96),
            DVec3::new(0.030642, 0.025712, 0.97),
            DVec3::new(0.03707, 0.018051, 0.96),
            DVec3::new(0.022981, 0.019284, 0.97),
        ];
        let t = valid(&points);
        assert_eq!(t.num_cells(), 1);
        let r = t.sq_circumradius[0];
        assert!(r > 1e20, "squared radius {r}");
    }

    #[test]
    fn too_few_points() {
        let points = cloud(3, 3);
        match triangulate(&points) {
            Err(TriangulationError::TooFewPoints { distinct: 3 }) => {}
            other => panic!("expected TooFewPoints, got {other:?}"),
        }
        // Ten copies of three points are still three distinct points.
        let repeated: Vec<DVec3> = points.iter().cycle().take(30).copied().collect();
        assert!(matches!(
            triangulate(&repeated),
            Err(TriangulationError::TooFewPoints { distinct: 3 })
        ));
        assert!(matches!(
            triangulate(&[]),
            Err(TriangulationError::TooFewPoints { distinct: 0 })
        ));
    }

    #[test]
    fn coplanar_points_are_degenerate() {
        let mut rng = SplitMix64(11);
        // On the plane x + 2y - z = 3, with exactly representable coordinates.
        let points: Vec<DVec3> = (0..100)
            .map(|_| {
                let x = (rng.next_u64() % 1000) as f64;
                let y = (rng.next_u64() % 1000) as f64;
                DVec3::new(x, y, x + 2.0 * y - 3.0)
            })
            .collect();
        let distinct = {
            let mut keys: Vec<[u64; 3]> = points
                .iter()
                .map(|p| p.to_array().map(f64::to_bits))
                .collect();
            keys.sort_unstable();
            keys.dedup();
            keys.len()
        };
        match triangulate(&points) {
            Err(err @ TriangulationError::Degenerate { dimension: 2, .. }) => {
                assert!(
                    err.to_string()
                        .contains(&format!("all {distinct} distinct points are coplanar")),
                    "{err}"
                );
            }
            other => panic!("expected Degenerate dimension 2, got {other:?}"),
        }
    }

    #[test]
    fn collinear_points_are_degenerate() {
        let points: Vec<DVec3> = (0..20)
            .map(|i| DVec3::new(1.0, 2.0, 3.0) + DVec3::new(1.0, -2.0, 0.5) * i as f64)
            .collect();
        match triangulate(&points) {
            Err(TriangulationError::Degenerate {
                dimension: 1,
                distinct: 20,
            }) => {}
            other => panic!("expected Degenerate dimension 1, got {other:?}"),
        }
    }

    #[test]
    fn non_finite_coordinates_are_a_backend_error() {
        let mut points = cloud(5, 10);
        points[4].y = f64::NAN;
        match triangulate(&points) {
            Err(TriangulationError::Backend {
                backend: "cgal",
                message,
            }) => {
                assert!(message.contains("point 4"), "{message}");
            }
            other => panic!("expected a backend error, got {other:?}"),
        }
    }

    #[test]
    fn random_cloud_passes_the_invariants() {
        let points = cloud(2024, 2000);
        let t = valid(&points);
        assert_eq!(t.num_vertices(), 2000);
        // About 6.5 tetrahedra per point in a uniform cloud, fewer near the hull.
        assert!(t.num_cells() > 4 * 2000, "{} cells", t.num_cells());
    }

    #[test]
    fn oracle_agrees_with_the_cells_radii() {
        let points = cloud(99, 1500);
        let t = valid(&points);
        let mut spectrum = t.sq_circumradius.clone();
        spectrum.sort_unstable_by(f64::total_cmp);
        spectrum.dedup();
        for q in [0.25, 0.5, 0.9] {
            let k = (q * spectrum.len() as f64) as usize;
            // Strictly between two spectrum values: no ties.
            let sq_alpha = 0.5 * (spectrum[k] + spectrum[k + 1]);
            let expected = regular_facets_from_radii(&t, sq_alpha);
            let oracle = alpha_shape_regular_facets(&points, sq_alpha).expect("oracle");
            assert!(!oracle.is_empty());
            assert_eq!(oracle, expected, "sq_alpha = {sq_alpha}");
        }
        let optimal = alpha_shape_optimal_sq_alpha(&points).expect("optimal alpha");
        assert!(optimal > 0.0 && optimal <= *spectrum.last().unwrap());
    }

    #[test]
    fn oracle_rejects_flat_input() {
        let points: Vec<DVec3> = (0..10)
            .map(|i| DVec3::new(i as f64, (i * i) as f64, 0.0))
            .collect();
        assert!(matches!(
            alpha_shape_regular_facets(&points, 1.0),
            Err(TriangulationError::Backend { .. })
        ));
    }

    /// REGULARIZED regular facets: exactly one side is a finite cell with radius <= alpha.
    fn regular_facets_from_radii(t: &Triangulation, sq_alpha: f64) -> Vec<[u32; 3]> {
        let interior = |c: u32| c != NO_CELL && t.sq_circumradius[c as usize] <= sq_alpha;
        let mut facets = Vec::new();
        for (c, cell) in t.cells.iter().enumerate() {
            for i in 0..4 {
                let n = t.neighbors[c][i];
                // Visit each interior facet once, from its lower-numbered cell.
                if n != NO_CELL && (n as usize) < c {
                    continue;
                }
                if interior(c as u32) != interior(n) {
                    let mut f = [0; 3];
                    let mut k = 0;
                    for (j, &v) in cell.iter().enumerate() {
                        if j != i {
                            f[k] = t.point_of_vertex[v as usize];
                            k += 1;
                        }
                    }
                    f.sort_unstable();
                    facets.push(f);
                }
            }
        }
        facets.sort_unstable();
        facets
    }
}
