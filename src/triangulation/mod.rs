//! Delaunay triangulation of the (recentred) points, behind the [`Triangulator`] trait.
//!
//! Vocabulary follows CGAL's `Triangulation_3`: a cell has four vertices `0..4`; its facet `i` is the
//! one opposite vertex `i`, shared with `neighbors[c][i]`; a hull facet has [`NO_CELL`] there (CGAL's
//! infinite cell). Every finite cell is positively oriented in CGAL's sense
//! (`CGAL::orientation(p0, p1, p2, p3) == POSITIVE`, see [`predicates`]).
//!
//! Both backends export the same canonical form (vertex `k` is the `k`-th distinct input point,
//! each cell starts at its smallest vertex by an even permutation, cells sorted), and the same
//! squared circumradii, bit for bit: the kernel's double formula in that vertex order, or for a
//! nearly flat cell (where the double determinant has lost its digits) the exact value rounded to
//! nearest ([`radius`]). So a triangulation, its radii and everything computed from them do not
//! depend on the backend or the thread count.

use std::fmt;
use std::str::FromStr;

use glam::DVec3;

mod cgal;
mod check;
pub mod predicates;
pub mod radius;
mod rust;
mod tets;

#[cfg(feature = "cgal")]
pub use cgal::{
    alpha_shape_optimal_solid, alpha_shape_optimal_sq_alpha, alpha_shape_regular_facets,
    fixed_alpha_shape_regular_facets,
};
pub use cgal::{
    bench_cgal_alpha_shape, bench_cgal_delaunay, AlphaShapeTiming, CgalTriangulator, OptimalSolid,
    PARALLEL_MIN_POINTS,
};
pub use check::{check_invariants, InvariantViolation};
pub use rust::RustTriangulator;
pub use tets::{canonical_tets, write_tets};

pub mod complex;
pub use complex::Complex;
#[cfg(test)]
pub(crate) mod fixtures;

/// The neighbour id of a hull facet: the far side is CGAL's infinite cell.
pub const NO_CELL: u32 = u32::MAX;

/// A 3D Delaunay triangulation exported as flat arrays (structure of arrays, u32 ids).
#[derive(Debug, Clone, Default)]
pub struct Triangulation {
    /// For every input point, its vertex id (duplicate points share one vertex).
    pub vertex_of_point: Vec<u32>,
    /// For every vertex, the input index of its first occurrence in the input.
    pub point_of_vertex: Vec<u32>,
    /// The finite cells, four vertex ids each, positively oriented.
    pub cells: Vec<[u32; 4]>,
    /// `neighbors[c][i]` is the cell across the facet opposite vertex `i` of cell `c`, or [`NO_CELL`].
    pub neighbors: Vec<[u32; 4]>,
    /// Squared circumradius of every finite cell, from its vertices in the order of `cells`:
    /// [`radius::squared_circumradii`], the same function for both backends.
    pub sq_circumradius: Vec<f64>,
}

impl Triangulation {
    pub fn num_vertices(&self) -> usize {
        self.point_of_vertex.len()
    }
    pub fn num_cells(&self) -> usize {
        self.cells.len()
    }
    /// Position of vertex `v` among `points` (the input points, indexed by input index).
    #[inline]
    pub fn position(&self, points: &[DVec3], v: u32) -> DVec3 {
        points[self.point_of_vertex[v as usize] as usize]
    }
}

/// A 3D Delaunay triangulation backend.
pub trait Triangulator {
    /// The backend's name as the command line spells it (`"cgal"`, `"rust"`).
    fn name(&self) -> &'static str;
    /// The Delaunay triangulation of `points` (indexed by input index; duplicates allowed).
    ///
    /// Input that spans fewer than three dimensions is an error, never an empty triangulation.
    fn triangulate(&self, points: &[DVec3]) -> Result<Triangulation, TriangulationError>;
}

/// Why a triangulation could not be built.
#[derive(Debug, thiserror::Error)]
pub enum TriangulationError {
    /// The backend is not part of this build (or not written yet).
    #[error("the {backend} triangulation backend is unavailable: {reason}")]
    BackendUnavailable {
        backend: &'static str,
        reason: String,
    },
    /// Fewer than 4 distinct points: no tetrahedron exists.
    #[error("a 3D triangulation needs at least 4 distinct points, the input has {distinct}")]
    TooFewPoints { distinct: usize },
    /// At least 4 distinct points, all on one plane (`dimension` 2) or one line (`dimension` 1).
    #[error("{}", degenerate_message(*.dimension, *.distinct))]
    Degenerate { dimension: u8, distinct: usize },
    /// The points lie on a line (`dimension` 1) or a plane (2) up to the rounding of their
    /// coordinates: a triangulation of slivers exists, but no crown
    /// ([`crate::points::Spread`]; checked before a crown's triangulation).
    #[error("{}", nearly_degenerate_message(*.dimension, .spread))]
    NearlyDegenerate {
        dimension: u8,
        spread: crate::points::Spread,
    },
    /// The backend itself failed (for CGAL: the `what()` of a C++ exception).
    #[error("the {backend} triangulation failed: {message}")]
    Backend {
        backend: &'static str,
        message: String,
    },
}

fn degenerate_message(dimension: u8, distinct: usize) -> String {
    let what = match dimension {
        0 => "the same point",
        1 => "collinear",
        2 => "coplanar",
        _ => "degenerate",
    };
    format!("all {distinct} distinct points are {what}: the input has no 3D triangulation")
}

fn nearly_degenerate_message(dimension: u8, s: &crate::points::Spread) -> String {
    let (what, off) = if dimension == 1 {
        ("a line", s.width)
    } else {
        ("a plane", s.thickness)
    };
    format!(
        "the points lie on {what} to within {off:.3e} over a length of {:.3e} (in the input's \
         units; {:.1e} of it): too thin for a crown, which must reach at least {:.3e} off every \
         line and plane (a millionth of its length)",
        s.length,
        off / s.length,
        s.tolerance
    )
}

impl TriangulationError {
    /// Whether the caller is to blame (too few distinct points, all coplanar or collinear, a
    /// backend this build lacks) rather than the backend, which failed.
    pub fn is_bad_input(&self) -> bool {
        match self {
            Self::TooFewPoints { .. }
            | Self::Degenerate { .. }
            | Self::NearlyDegenerate { .. }
            | Self::BackendUnavailable { .. } => true,
            Self::Backend { .. } => false,
        }
    }

    /// The error for a backend that produced a triangulation of `dimension` < 3 over `distinct`
    /// distinct points.
    pub fn lower_dimensional(dimension: i32, distinct: usize) -> Self {
        if distinct < 4 {
            Self::TooFewPoints { distinct }
        } else {
            Self::Degenerate {
                dimension: dimension.clamp(0, 2) as u8,
                distinct,
            }
        }
    }
}

/// The triangulation backends, as chosen on the command line (`--backend cgal|rust|auto`). The
/// default is CGAL where the build has it (feature `cgal`), else the pure-Rust backend.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Backend {
    /// CGAL's `Delaunay_triangulation_3` through the C++ bridge (feature `cgal`).
    #[cfg_attr(feature = "cgal", default)]
    Cgal,
    /// The pure-Rust backend.
    #[cfg_attr(not(feature = "cgal"), default)]
    Rust,
    /// The faster of the two for the cloud's size ([`Backend::for_points`]): the Rust backend
    /// below [`AUTO_RUST_BELOW`] points, CGAL from there (Rust in a build without CGAL). Both
    /// return the same tetrahedra, so the choice changes only the time.
    Auto,
}

/// Below this many points [`Backend::Auto`] takes the Rust backend: measured faster on the small
/// trees of an airborne plot (14% on the 2,000 trees of ten tiles) and within noise at 4,000
/// points. Above it CGAL stays: it is faster on voxelized scans full of cospherical points, where
/// the exact predicates do most of the work (docs/BENCHMARKS.md).
pub const AUTO_RUST_BELOW: usize = 10_000;

impl Backend {
    /// The two triangulators (not [`Backend::Auto`], which picks one of them).
    pub const ALL: [Backend; 2] = [Backend::Cgal, Backend::Rust];

    /// The choices this build can run: every one with the `cgal` feature; without it
    /// [`Backend::Rust`] and [`Backend::Auto`] (which then always takes Rust), since
    /// [`Backend::Cgal`] fails with [`TriangulationError::BackendUnavailable`].
    pub fn available() -> &'static [Backend] {
        if cfg!(feature = "cgal") {
            &[Backend::Cgal, Backend::Rust, Backend::Auto]
        } else {
            &[Backend::Rust, Backend::Auto]
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            Backend::Cgal => "cgal",
            Backend::Rust => "rust",
            Backend::Auto => "auto",
        }
    }

    /// The triangulator this choice takes for a cloud of `points` points: itself, or for
    /// [`Backend::Auto`] the Rust backend below [`AUTO_RUST_BELOW`] points (and in a build without
    /// CGAL), CGAL from there.
    pub fn for_points(self, points: usize) -> Backend {
        match self {
            Backend::Auto if points < AUTO_RUST_BELOW || !cfg!(feature = "cgal") => Backend::Rust,
            Backend::Auto => Backend::Cgal,
            b => b,
        }
    }

    /// The backend with its default threads: all cores ([`default_threads`]).
    pub fn triangulator(self) -> Box<dyn Triangulator> {
        self.triangulator_with(0)
    }

    /// The backend with `threads` threads (`0`: all cores, `1`: sequential). The result is the
    /// same for every thread count.
    pub fn triangulator_with(self, threads: usize) -> Box<dyn Triangulator> {
        match self {
            Backend::Cgal => Box::new(CgalTriangulator::with_threads(threads)),
            Backend::Rust => Box::new(RustTriangulator),
            Backend::Auto => Box::new(AutoTriangulator { threads }),
        }
    }
}

/// [`Backend::Auto`]: each cloud to the backend [`Backend::for_points`] picks for its size.
struct AutoTriangulator {
    threads: usize,
}

impl Triangulator for AutoTriangulator {
    fn name(&self) -> &'static str {
        Backend::Auto.as_str()
    }

    fn triangulate(&self, points: &[DVec3]) -> Result<Triangulation, TriangulationError> {
        Backend::Auto
            .for_points(points.len())
            .triangulator_with(self.threads)
            .triangulate(points)
    }
}

/// All cores: `std::thread::available_parallelism()`, or 1 when it is unknown.
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
}

impl fmt::Display for Backend {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A backend name that is neither `cgal`, `rust` nor `auto`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown triangulation backend `{0}`, expected `cgal`, `rust` or `auto`")]
pub struct UnknownBackend(pub String);

impl FromStr for Backend {
    type Err = UnknownBackend;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        [Backend::Cgal, Backend::Rust, Backend::Auto]
            .into_iter()
            .find(|b| b.as_str() == s)
            .ok_or_else(|| UnknownBackend(s.to_owned()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_picks_by_size_and_names_what_it_picked() {
        let big = if cfg!(feature = "cgal") {
            Backend::Cgal
        } else {
            Backend::Rust
        };
        assert_eq!(Backend::Auto.for_points(AUTO_RUST_BELOW - 1), Backend::Rust);
        assert_eq!(Backend::Auto.for_points(AUTO_RUST_BELOW), big);
        for b in Backend::ALL {
            assert_eq!(b.for_points(4), b);
            assert_eq!(b.for_points(1 << 30), b);
        }
        // Auto triangulates as the backend it picks, errors included.
        let cube: Vec<DVec3> = (0..8)
            .map(|k| DVec3::new(f64::from(k & 1), f64::from((k >> 1) & 1), f64::from(k >> 2)))
            .collect();
        let auto = Backend::Auto.triangulator().triangulate(&cube).unwrap();
        let direct = RustTriangulator.triangulate(&cube).unwrap();
        assert_eq!(auto.cells, direct.cells);
        let err = Backend::Auto
            .triangulator()
            .triangulate(&cube[..3])
            .unwrap_err();
        assert!(matches!(
            err,
            TriangulationError::TooFewPoints { distinct: 3 }
        ));
    }

    #[test]
    fn every_available_backend_triangulates_and_the_default_is_one_of_them() {
        let cube: Vec<DVec3> = (0..8)
            .map(|k| DVec3::new(f64::from(k & 1), f64::from((k >> 1) & 1), f64::from(k >> 2)))
            .collect();
        assert!(Backend::available().contains(&Backend::default()));
        for b in [Backend::Cgal, Backend::Rust, Backend::Auto] {
            let made = b.triangulator().triangulate(&cube);
            assert_eq!(
                made.is_ok(),
                Backend::available().contains(&b),
                "{b}: {:?}",
                made.err()
            );
        }
    }

    #[test]
    fn backend_names_round_trip() {
        for b in [Backend::Cgal, Backend::Rust, Backend::Auto] {
            assert_eq!(b.to_string().parse::<Backend>(), Ok(b));
            assert_eq!(b.triangulator().name(), b.as_str());
        }
        let err = "qhull".parse::<Backend>().unwrap_err();
        assert!(err.to_string().contains("`qhull`"), "{err}");
    }

    #[test]
    fn rust_backend_is_available() {
        let err = Backend::Rust.triangulator().triangulate(&[]).unwrap_err();
        assert!(matches!(
            err,
            TriangulationError::TooFewPoints { distinct: 0 }
        ));
    }

    #[test]
    fn lower_dimensional_errors() {
        assert!(matches!(
            TriangulationError::lower_dimensional(2, 3),
            TriangulationError::TooFewPoints { distinct: 3 }
        ));
        let err = TriangulationError::lower_dimensional(2, 10);
        assert_eq!(
            err.to_string(),
            "all 10 distinct points are coplanar: the input has no 3D triangulation"
        );
        let err = TriangulationError::lower_dimensional(1, 5);
        assert!(err
            .to_string()
            .contains("all 5 distinct points are collinear"));
    }
}
