//! The stages wired together: recentred points -> triangulation -> classification -> search ->
//! boundary, for callers that want the intermediate structures (the triangulation, the radii,
//! the search's interior set). [`crate::reconstruct`] is the one call over it.

use std::sync::OnceLock;
use std::time::Instant;

use glam::DVec3;

use crate::alpha_search::{self, Criterion, Found, LocalOptions, LocalStats, NoValidAlpha, Start};
use crate::boundary::{self, Mesh};
use crate::classification::{Interval, Radii};
use crate::points::{recentre, Recentred};
use crate::triangulation::{Backend, Complex, Triangulation, TriangulationError};

/// How to choose alpha.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Search {
    /// The smallest spectrum value meeting the criterion (an upward sweep).
    Exact,
    /// The paper's bisection from `(A + B) / 2`.
    Bisect,
    /// A given alpha.
    Fixed(f64),
}

impl Search {
    /// `exact`, `bisect` or `fixed`.
    pub fn name(&self) -> &'static str {
        match self {
            Search::Exact => "exact",
            Search::Bisect => "bisect",
            Search::Fixed(_) => "fixed",
        }
    }
}

/// The triangulated, classified cloud: everything that does not depend on alpha.
#[derive(Debug)]
pub struct Prepared {
    /// The points shifted by `recentred.shift` (exactly).
    pub recentred: Recentred,
    pub triangulation: Triangulation,
    pub complex: Complex,
    pub radii: Radii,
    /// The interval, computed on first use ([`Prepared::interval`]): the exact search needs it
    /// only for its error, so a run that asks for no report does not compute it.
    interval: OnceLock<Interval>,
    /// Seconds spent triangulating.
    pub triangulate_s: f64,
    /// Seconds spent on the radii and the vertex stars (the interval is not included).
    pub classify_s: f64,
}

/// Recentre, triangulate and classify `points`, on all cores.
pub fn prepare(points: &[DVec3], backend: Backend) -> Result<Prepared, TriangulationError> {
    prepare_with(points, backend, 0)
}

/// [`prepare`] with `threads` threads for the triangulation (`0`: all cores). The result does
/// not depend on it.
pub fn prepare_with(
    points: &[DVec3],
    backend: Backend,
    threads: usize,
) -> Result<Prepared, TriangulationError> {
    let recentred = recentre(points);
    let start = Instant::now();
    let triangulation = backend
        .triangulator_with(threads)
        .triangulate(&recentred.points)?;
    let triangulate_s = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let radii = Radii::new(&triangulation);
    let complex = Complex::new(&triangulation);
    let classify_s = start.elapsed().as_secs_f64();
    Ok(Prepared {
        recentred,
        triangulation,
        complex,
        radii,
        interval: OnceLock::new(),
        triangulate_s,
        classify_s,
    })
}

/// The boundary at the chosen alpha, over the input's indices.
#[derive(Debug, Clone)]
pub struct Extracted {
    /// The search's outcome (alpha, interior cells, manifold report, steps).
    pub found: Found,
    /// Input indices of the boundary points, ascending: the mesh's vertices.
    pub vertex_points: Vec<u32>,
    /// Outward faces over `vertex_points`.
    pub faces: Vec<[u32; 3]>,
    /// Volume of the interior cells (enclosed by the boundary faces).
    pub volume: f64,
    /// Area of the boundary.
    pub area: f64,
    /// The local alpha of every face (same order as `faces`), for the local method.
    pub face_alpha: Option<Vec<f64>>,
}

/// The crown by the local method, with what the method did.
#[derive(Debug, Clone)]
pub struct LocalCrown {
    /// The crown; `crown.found.alpha` is `alpha0`.
    pub crown: Extracted,
    /// What the local method did (its interior set is in `crown.found`).
    pub local: LocalStats,
}

impl Prepared {
    /// The alpha interval `[A, B]` over every cell and face radius (computed once, on first use).
    pub fn interval(&self) -> Interval {
        *self
            .interval
            .get_or_init(|| Interval::new(&self.triangulation, &self.recentred.points, &self.radii))
    }

    /// Choose alpha and extract the crown.
    pub fn crown(
        &self,
        search: Search,
        criterion: Criterion,
        progress: alpha_search::Progress<'_>,
    ) -> Result<Extracted, NoValidAlpha> {
        let (t, k, r) = (&self.triangulation, &self.complex, &self.radii);
        let found = match search {
            Search::Exact => alpha_search::sweep(t, k, r, criterion, Start::Covering, progress)
                .map_err(|steps| NoValidAlpha::new(self.interval(), criterion, steps))?,
            Search::Bisect => alpha_search::bisect(t, k, r, self.interval(), criterion)?,
            Search::Fixed(alpha) => alpha_search::fixed(t, k, r, alpha, criterion),
        };
        Ok(self.extract(found))
    }

    /// The crown by the local method: the cells interior at `alpha0`, each defect repaired
    /// where it is (see [`alpha_search::local()`]).
    pub fn local(&self, options: LocalOptions) -> LocalCrown {
        let (t, k, r) = (&self.triangulation, &self.complex, &self.radii);
        let l = alpha_search::local(t, k, r, &self.recentred.points, options);
        let local = l.stats;
        let valid = l.valid();
        let vertex_alpha = l.vertex_alpha;
        let found = Found {
            alpha: local.alpha0,
            interior: l.interior,
            faces: l.faces,
            report: l.report,
            valid,
            steps: Vec::new(),
            candidates: 0,
        };
        let mut crown = self.extract(found);
        // Mesh vertices are input indices; their vertices carry the local alphas.
        let alpha_of = |i: u32| {
            vertex_alpha[t.vertex_of_point[crown.vertex_points[i as usize] as usize] as usize]
        };
        crown.face_alpha = Some(
            crown
                .faces
                .iter()
                .map(|f| f.iter().map(|&i| alpha_of(i)).fold(local.alpha0, f64::max))
                .collect(),
        );
        LocalCrown { crown, local }
    }

    /// The boundary mesh, volume and area of a search's classification.
    pub fn extract(&self, found: Found) -> Extracted {
        let t = &self.triangulation;
        let points = &self.recentred.points;
        let volume = boundary::enclosed_volume(t, points, &found.faces);
        let area = boundary::area(t, points, &found.faces);
        let (vertex_points, faces) = boundary::compact(t, &found.faces);
        Extracted {
            found,
            vertex_points,
            faces,
            volume,
            area,
            face_alpha: None,
        }
    }

    /// The crown as a mesh in the input's own coordinates.
    pub fn mesh(&self, crown: &Extracted) -> Mesh {
        Mesh {
            vertices: crown
                .vertex_points
                .iter()
                .map(|&i| self.original(i))
                .collect(),
            faces: crown.faces.clone(),
            face_alpha: crown.face_alpha.clone(),
        }
    }

    /// The input point `i` in the input's own coordinates, bit for bit (the shift is exact).
    pub fn original(&self, i: u32) -> DVec3 {
        self.recentred.restore(self.recentred.points[i as usize])
    }
}
