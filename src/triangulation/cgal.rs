//! The CGAL backend: `CGAL::Delaunay_triangulation_3` over the exact-predicates kernel, through the
//! crate's one `#[cxx::bridge]` (the C++ side is `cpp/crownshape.h` and `cpp/crownshape.cpp`).
//!
//! One bridge call builds the whole triangulation and returns it as flat arrays; C++ exceptions
//! arrive as `Err`. With more than one thread (and a cloud of at least [`PARALLEL_MIN_POINTS`]
//! points) CGAL's parallel triangulation over TBB builds it; the export (reading the cells out,
//! sorting them) uses the threads at any size. It is canonical, so the [`Triangulation`] is the
//! same, bit for bit, for every thread count. The squared radii are not computed in C++: the Rust
//! side computes them from the exported arrays with
//! [`squared_circumradii`](super::radius::squared_circumradii), as the Rust backend does. Without the `cgal` feature
//! the bridge is not compiled and every entry point reports
//! [`TriangulationError::BackendUnavailable`].

use glam::DVec3;

#[cfg(feature = "cgal")]
use super::radius::squared_circumradii;
use super::{default_threads, Triangulation, TriangulationError, Triangulator};

const BACKEND: &str = "cgal";

/// Clouds with fewer points triangulate sequentially whatever the thread count: below this CGAL's
/// parallel insertion (TBB, a lock grid, a concurrent data structure) saves nothing.
///
/// Measured on this project's idle 2-core machine, 2026-12-15 (the whole bridge call, insertion
/// and export, median of 5, sequential against parallel insertion with a 2-thread export): even at
/// 5,000 points (24.5 ms against 24.0 ms), 10,000 points 47-52 ms against 41-52 ms, 20,000 points
/// 106-127 ms against 80-92 ms, rtls (75,812 points) 420-580 ms against 345-383 ms, and every
/// shared scan from 14,667 points up no slower in parallel. Under load (another process holding
/// the second core) two threads lost at every size up to a million points (measured 2026-12-13,
/// best of three); `--threads 1` is the setting for such machines (docs/BENCHMARKS.md).
pub const PARALLEL_MIN_POINTS: usize = 10_000;

/// Clouds with fewer points are also exported (numbered, sorted) on one thread: below it the TBB
/// arena costs more than it saves. Measured 2026-12-22 on this machine (the whole call on random
/// clouds, sequential insertion, one-thread against two-thread export, medians of 9 alternated):
/// 0.15 ms against 1.85 ms at 30 points, 1.87 against 2.07 ms at 300, 23.2 against 21.8 ms at
/// 3,000, 80.0 against 77.1 ms at 10,000. A test that triangulates thousands of tiny sets spent
/// 80% of its time in TBB before this.
#[cfg(feature = "cgal")]
const PARALLEL_EXPORT_MIN_POINTS: usize = 1_000;

#[cfg(feature = "cgal")]
#[allow(unsafe_code)] // cxx expands to unsafe FFI glue; the functions it declares are safe to call.
#[cxx::bridge(namespace = "crownshape")]
mod ffi {
    /// Seconds of CGAL's alpha-shape pipeline, stage by stage.
    struct AlphaShapeBench {
        seconds: f64,
        triangulation_s: f64,
        alpha_shape_s: f64,
        optimal_alpha_s: f64,
        optimal_sq_alpha: f64,
    }

    /// CGAL's own solid at `find_optimal_alpha(1)`.
    struct AlphaShapeSolid {
        sq_alpha: f64,
        interior_cells: u64,
        volume: f64,
    }

    unsafe extern "C++" {
        include!("crownshape/cpp/crownshape.h");

        /// CGAL's triangulation, taken out of CGAL (and CGAL's structure freed) in canonical
        /// form, waiting for `export_into`.
        type TriangulationExport;
        /// `Triangulation_3::dimension()`: 3, or less for degenerate input (then no cells).
        fn dimension(self: &TriangulationExport) -> i32;
        fn num_vertices(self: &TriangulationExport) -> usize;
        fn num_cells(self: &TriangulationExport) -> usize;

        /// The Delaunay triangulation of the points `xyz` (x, y, z interleaved), inserted
        /// sequentially for `insert_threads <= 1`, in parallel over TBB otherwise; read out and
        /// sorted on `export_threads` threads.
        fn triangulate(
            xyz: &[f64],
            insert_threads: u32,
            export_threads: u32,
        ) -> Result<UniquePtr<TriangulationExport>>;
        /// Writes the triangulation into arrays sized from its counts (four ids per cell) and
        /// frees the export; see `export` below for the layout.
        fn export_into(
            t: Pin<&mut TriangulationExport>,
            vertex_of_point: &mut [u32],
            point_of_vertex: &mut [u32],
            cells: &mut [u32],
            neighbors: &mut [u32],
        ) -> Result<()>;
        fn alpha_shape_regular_facets(xyz: &[f64], sq_alpha: f64) -> Result<Vec<u32>>;
        fn fixed_alpha_shape_regular_facets(xyz: &[f64], sq_alpha: f64) -> Result<Vec<u32>>;
        fn bench_delaunay(xyz: &[f64], threads: u32) -> Result<f64>;
        fn bench_alpha_shape(xyz: &[f64]) -> Result<AlphaShapeBench>;
        fn alpha_shape_optimal_solid(xyz: &[f64]) -> Result<AlphaShapeSolid>;
    }
}

/// The CGAL backend ([`Backend::Cgal`](super::Backend::Cgal)).
///
/// `CgalTriangulator` also names a constant, [`CgalTriangulator::DEFAULT`], so that
/// `CgalTriangulator.triangulate(points)` triangulates with the defaults.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CgalTriangulator {
    /// Threads for CGAL's parallel triangulation: `0` means all cores
    /// ([`default_threads`]), `1` the sequential triangulation.
    pub threads: usize,
    /// Clouds with fewer points triangulate sequentially whatever `threads` says.
    pub parallel_min_points: usize,
}

/// [`CgalTriangulator::DEFAULT`] as a value: `CgalTriangulator.triangulate(points)`.
#[allow(non_upper_case_globals)]
pub const CgalTriangulator: CgalTriangulator = CgalTriangulator::DEFAULT;

impl CgalTriangulator {
    /// All cores, for clouds of at least [`PARALLEL_MIN_POINTS`] points.
    pub const DEFAULT: Self = Self {
        threads: 0,
        parallel_min_points: PARALLEL_MIN_POINTS,
    };

    /// `threads` threads (`0`: all cores) for clouds of at least [`PARALLEL_MIN_POINTS`] points.
    pub fn with_threads(threads: usize) -> Self {
        Self {
            threads,
            ..Self::DEFAULT
        }
    }

    /// The threads a cloud of `n_points` points is triangulated with.
    pub fn threads_for(&self, n_points: usize) -> usize {
        if n_points < self.parallel_min_points {
            1
        } else {
            resolve_threads(self.threads)
        }
    }
}

impl Default for CgalTriangulator {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl Triangulator for CgalTriangulator {
    fn name(&self) -> &'static str {
        BACKEND
    }

    #[cfg(feature = "cgal")]
    fn triangulate(&self, points: &[DVec3]) -> Result<Triangulation, TriangulationError> {
        let insert_threads = bridge_threads(self.threads_for(points.len()));
        let export_threads = bridge_threads(if points.len() < PARALLEL_EXPORT_MIN_POINTS {
            1
        } else {
            resolve_threads(self.threads)
        });
        let xyz = interleave(points);
        let mut raw =
            ffi::triangulate(&xyz, insert_threads, export_threads).map_err(backend_error)?;
        drop(xyz);
        export(raw.pin_mut(), points)
    }

    #[cfg(not(feature = "cgal"))]
    fn triangulate(&self, _points: &[DVec3]) -> Result<Triangulation, TriangulationError> {
        Err(unavailable())
    }
}

/// Seconds of CGAL's bare `Delaunay_triangulation_3` build over `points` (a plain range of points;
/// CGAL merges duplicates itself), sequential for `threads == 1`, parallel otherwise (`0`: all
/// cores; no size threshold). Copying the points in and freeing the triangulation are not timed.
pub fn bench_cgal_delaunay(points: &[DVec3], threads: usize) -> Result<f64, TriangulationError> {
    #[cfg(feature = "cgal")]
    {
        let threads = bridge_threads(resolve_threads(threads));
        ffi::bench_delaunay(&interleave(points), threads).map_err(backend_error)
    }
    #[cfg(not(feature = "cgal"))]
    {
        let _ = (points, threads);
        Err(unavailable())
    }
}

/// Wall-clock seconds of CGAL's alpha-shape pipeline on one cloud (see [`bench_cgal_alpha_shape`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlphaShapeTiming {
    /// The whole: `triangulation_s + alpha_shape_s + optimal_alpha_s`.
    pub seconds: f64,
    /// The sequential `Delaunay_triangulation_3` (with the alpha-shape vertex and cell bases).
    pub triangulation_s: f64,
    /// `Alpha_shape_3`'s constructor in REGULARIZED mode (the spectrum, every face classified).
    pub alpha_shape_s: f64,
    /// `find_optimal_alpha(1)`.
    pub optimal_alpha_s: f64,
    /// Its result: the smallest squared alpha whose alpha solid is one component containing every
    /// point.
    pub optimal_sq_alpha: f64,
}

/// Times CGAL's own alpha-shape pipeline: the triangulation of the distinct points, `Alpha_shape_3`
/// built from it in REGULARIZED mode, and `find_optimal_alpha(1)`. Finding the duplicates and
/// copying the points in are not timed.
pub fn bench_cgal_alpha_shape(points: &[DVec3]) -> Result<AlphaShapeTiming, TriangulationError> {
    #[cfg(feature = "cgal")]
    {
        let b = ffi::bench_alpha_shape(&interleave(points)).map_err(backend_error)?;
        Ok(AlphaShapeTiming {
            seconds: b.seconds,
            triangulation_s: b.triangulation_s,
            alpha_shape_s: b.alpha_shape_s,
            optimal_alpha_s: b.optimal_alpha_s,
            optimal_sq_alpha: b.optimal_sq_alpha,
        })
    }
    #[cfg(not(feature = "cgal"))]
    {
        let _ = points;
        Err(unavailable())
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
    Ok(triples(&flat))
}

/// Test oracle: the same facets as [`alpha_shape_regular_facets`], from CGAL's
/// `Fixed_alpha_shape_3`, which classifies every simplex for the one alpha by the kernel's exact
/// predicate and builds no spectrum.
///
/// Ties count as interior, as in `Alpha_shape_3`. On big clouds it is far faster: on the 1.5M-point
/// forest plot `Alpha_shape_3` with exact comparisons took about 500 s.
#[cfg(feature = "cgal")]
pub fn fixed_alpha_shape_regular_facets(
    points: &[DVec3],
    sq_alpha: f64,
) -> Result<Vec<[u32; 3]>, TriangulationError> {
    let flat = ffi::fixed_alpha_shape_regular_facets(&interleave(points), sq_alpha)
        .map_err(backend_error)?;
    Ok(triples(&flat))
}

#[cfg(feature = "cgal")]
fn triples(flat: &[u32]) -> Vec<[u32; 3]> {
    flat.chunks_exact(3).map(|f| [f[0], f[1], f[2]]).collect()
}

/// Benchmark oracle: the squared alpha of CGAL's `Alpha_shape_3::find_optimal_alpha(1)`, the
/// smallest alpha whose alpha solid is one component containing every point.
#[cfg(feature = "cgal")]
pub fn alpha_shape_optimal_sq_alpha(points: &[DVec3]) -> Result<f64, TriangulationError> {
    bench_cgal_alpha_shape(points).map(|b| b.optimal_sq_alpha)
}

/// Test oracle: CGAL's own solid at `find_optimal_alpha(1)` (`Alpha_shape_3`, REGULARIZED, exact
/// comparisons), classified by CGAL: its squared alpha, number of `INTERIOR` cells and their total
/// volume.
#[cfg(feature = "cgal")]
pub fn alpha_shape_optimal_solid(points: &[DVec3]) -> Result<OptimalSolid, TriangulationError> {
    let s = ffi::alpha_shape_optimal_solid(&interleave(points)).map_err(backend_error)?;
    Ok(OptimalSolid {
        sq_alpha: s.sq_alpha,
        interior_cells: s.interior_cells as usize,
        volume: s.volume,
    })
}

/// What [`alpha_shape_optimal_solid`] measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OptimalSolid {
    pub sq_alpha: f64,
    pub interior_cells: usize,
    pub volume: f64,
}

/// `0` means all cores.
fn resolve_threads(threads: usize) -> usize {
    if threads == 0 {
        default_threads()
    } else {
        threads
    }
}

#[cfg(feature = "cgal")]
fn bridge_threads(threads: usize) -> u32 {
    u32::try_from(threads).unwrap_or(u32::MAX)
}

#[cfg(not(feature = "cgal"))]
fn unavailable() -> TriangulationError {
    TriangulationError::BackendUnavailable {
        backend: BACKEND,
        reason: "crownshape was built without the `cgal` feature; rebuild with default features \
                 after installing libcgal-dev and libtbb-dev"
            .to_owned(),
    }
}

#[cfg(feature = "cgal")]
fn interleave(points: &[DVec3]) -> Vec<f64> {
    let mut xyz = Vec::with_capacity(3 * points.len());
    xyz.extend(points.iter().flat_map(|p| p.to_array()));
    xyz
}

#[cfg(feature = "cgal")]
fn backend_error(err: cxx::Exception) -> TriangulationError {
    TriangulationError::Backend {
        backend: BACKEND,
        message: err.what().to_owned(),
    }
}

/// The triangulation's arrays, allocated here (zeroed pages, touched only as C++ writes them) and
/// filled by one bridge call, so nothing is copied or pushed element by element across the bridge.
/// The layout is canonical, the same for any thread count:
/// - vertex `k` is the `k`-th distinct point in input order (`point_of_vertex` ascends);
/// - every cell starts with its smallest vertex, then the smallest of the other three (an even
///   permutation of CGAL's order, so still positively oriented), and the cells are sorted by that
///   tuple, their neighbours renumbered to match;
/// - `sq_circumradius` is [`squared_circumradii`](super::radius::squared_circumradii) of the
///   vertices in that order, computed here from `points` (the cloud CGAL triangulated) after the
///   bridge call, on rayon's threads, exactly as the Rust backend computes it.
#[cfg(feature = "cgal")]
fn export(
    mut raw: std::pin::Pin<&mut ffi::TriangulationExport>,
    points: &[DVec3],
) -> Result<Triangulation, TriangulationError> {
    let dimension = raw.dimension();
    let nv = raw.num_vertices();
    if dimension < 3 {
        return Err(TriangulationError::lower_dimensional(dimension, nv));
    }
    let nc = raw.num_cells();
    let mut t = Triangulation {
        vertex_of_point: vec![0; points.len()],
        point_of_vertex: vec![0; nv],
        cells: vec![[0; 4]; nc],
        neighbors: vec![[0; 4]; nc],
        sq_circumradius: Vec::new(),
    };
    ffi::export_into(
        raw.as_mut(),
        &mut t.vertex_of_point,
        &mut t.point_of_vertex,
        t.cells.as_flattened_mut(),
        t.neighbors.as_flattened_mut(),
    )
    .map_err(backend_error)?;
    t.sq_circumradius = squared_circumradii(&t.cells, &t.point_of_vertex, points);
    Ok(t)
}

#[cfg(all(test, feature = "cgal"))]
mod tests {
    use approx::assert_relative_eq;

    use super::*;
    use crate::synthetic::SplitMix64;
    use crate::triangulation::{check_invariants, NO_CELL};

    fn point(rng: &mut SplitMix64, scale: f64) -> DVec3 {
        rng.unit_point() * scale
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
        crate::triangulation::fixtures::assert_duplicates_map_to_first_occurrence(
            &cloud(7, 50),
            valid,
        );
    }

    /// From `voxr_treecloud2013_sapling.xyz`: in decimal the four points are a rectangle (equal
    /// diagonals, p0 + p1 = p2 + p3), in binary they are just off one plane and one circle. The
    /// double formula loses every digit of the determinant (it gave +inf, or other values in other
    /// vertex orders); the exact circumradius is small. Reference: the same formula evaluated in
    /// exact rationals (Python `fractions.Fraction` of the four doubles): det = 1.3289716549458326e-22,
    /// R^2 = 2.4413684175832236e-4.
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
        let r = t.sq_circumradius[0];
        assert_relative_eq!(r, 2.441_368_417_583_223_6e-4, max_relative = 1e-12);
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
            let fixed = fixed_alpha_shape_regular_facets(&points, sq_alpha).expect("fixed");
            assert_eq!(fixed, expected, "fixed, sq_alpha = {sq_alpha}");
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
        assert!(matches!(
            fixed_alpha_shape_regular_facets(&points, 1.0),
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
