//! The search for the smallest alpha whose boundary is a valid crown.
//!
//! - [`exact`] sweeps the alpha spectrum upward: cells turn interior in radius order, the boundary
//!   and its defect counts are updated locally, and the full manifold test runs only where the
//!   cheap counts are clean. It returns the smallest spectrum value that meets the criterion. The
//!   criterion is not monotone in alpha, so no bisection can promise that.
//! - [`bisect`] is the paper's search: start at `(A + B) / 2`, lower alpha while the boundary is
//!   valid, raise it while not, stop when the interior set no longer changes.
//! - [`fixed`] evaluates one given alpha.

use serde::Serialize;

pub mod local;
pub mod spectrum;

pub use local::{local, Alpha0, LocalFound, LocalOptions};

use crate::classification::{Interval, Radii};
use crate::manifold::{self, vertex_fans, FanScratch, ManifoldReport};
use rayon::prelude::*;

use crate::boundary::boundary_faces;
use crate::triangulation::complex::{edge_key, EdgeMap, CELL_EDGES};
use crate::triangulation::{Complex, Triangulation, NO_CELL};

/// What a valid crown must satisfy beyond being a closed 2-manifold that covers every point.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Criterion {
    /// The boundary must be one connected surface.
    pub single_component: bool,
}

impl Criterion {
    /// Whether `report` meets the criterion.
    pub fn accepts(&self, report: &ManifoldReport) -> bool {
        report.is_valid_crown() && (!self.single_component || report.components == 1)
    }

    /// A short name for reports: `manifold+covered[+single-component]`.
    pub fn name(&self) -> &'static str {
        if self.single_component {
            "closed-manifold+all-points-covered+single-component"
        } else {
            "closed-manifold+all-points-covered"
        }
    }
}

/// One evaluated alpha.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Step {
    pub alpha: f64,
    pub valid: bool,
    pub open_edges: usize,
    pub nonmanifold_edges: usize,
    pub nonmanifold_vertices: usize,
    pub uncovered_points: usize,
    pub components: usize,
}

impl Step {
    fn new(alpha: f64, valid: bool, r: &ManifoldReport) -> Step {
        Step {
            alpha,
            valid,
            open_edges: r.open_edges,
            nonmanifold_edges: r.nonmanifold_edges,
            nonmanifold_vertices: r.nonmanifold_vertices,
            uncovered_points: r.uncovered_points,
            components: r.components,
        }
    }
}

/// The outcome of a search.
#[derive(Debug, Clone)]
pub struct Found {
    /// The chosen alpha.
    pub alpha: f64,
    /// Interior flags of the cells at `alpha`.
    pub interior: Vec<bool>,
    /// The manifold test at `alpha`.
    pub report: ManifoldReport,
    /// Whether `report` meets the criterion (always true for the searches, maybe not for
    /// [`fixed`]).
    pub valid: bool,
    /// Every full evaluation, in order.
    pub steps: Vec<Step>,
    /// Spectrum values swept (exact search) or alphas classified (bisection).
    pub candidates: usize,
}

/// No alpha in the interval meets the criterion.
#[derive(Debug, Clone, thiserror::Error)]
#[error("no alpha in [{a}, {b}] gives a {criterion} boundary ({evaluations} evaluated)", a = interval.a, b = interval.b)]
pub struct NoValidAlpha {
    pub interval: Interval,
    pub criterion: &'static str,
    pub evaluations: usize,
    pub steps: Vec<Step>,
}

/// Progress callback: fraction of the work done, in `[0, 1]`.
pub type Progress<'a> = &'a mut dyn FnMut(f64);

/// Evaluate one alpha.
pub fn fixed(
    t: &Triangulation,
    complex: &Complex,
    radii: &Radii,
    alpha: f64,
    criterion: Criterion,
) -> Found {
    let interior = radii.classify(alpha);
    let report = manifold::check(t, complex, &interior);
    let valid = criterion.accepts(&report);
    Found {
        alpha,
        steps: vec![Step::new(alpha, valid, &report)],
        interior,
        report,
        valid,
        candidates: 1,
    }
}

/// The paper's bisection over `[A, B]`.
pub fn bisect(
    t: &Triangulation,
    complex: &Complex,
    radii: &Radii,
    interval: Interval,
    criterion: Criterion,
) -> Result<Found, NoValidAlpha> {
    let spectrum = radii.spectrum();
    let rank = |x: f64| spectrum.partition_point(|&s| s <= x);
    let (mut lo, mut hi) = (interval.a, interval.b);
    let mut best: Option<(f64, Vec<bool>, ManifoldReport)> = None;
    let mut steps = Vec::new();
    let mut alpha = 0.5 * (lo + hi);
    // Each step halves [lo, hi]; 2100 halvings exhaust any pair of finite doubles.
    for _ in 0..2100 {
        let interior = radii.classify(alpha);
        let report = manifold::check(t, complex, &interior);
        let valid = criterion.accepts(&report);
        steps.push(Step::new(alpha, valid, &report));
        if valid {
            hi = alpha;
            best = Some((alpha, interior, report));
        } else {
            lo = alpha;
        }
        if rank(lo) == rank(hi) {
            break;
        }
        let next = 0.5 * (lo + hi);
        if next <= lo || next >= hi {
            break;
        }
        alpha = next;
    }
    if best.is_none() {
        // hi is still B, never evaluated: all cells interior, the convex hull.
        let interior = radii.classify(interval.b);
        let report = manifold::check(t, complex, &interior);
        let valid = criterion.accepts(&report);
        steps.push(Step::new(interval.b, valid, &report));
        if valid {
            best = Some((interval.b, interior, report));
        }
    }
    let candidates = steps.len();
    match best {
        Some((alpha, interior, report)) => Ok(Found {
            alpha,
            interior,
            report,
            valid: true,
            steps,
            candidates,
        }),
        None => Err(NoValidAlpha {
            interval,
            criterion: criterion.name(),
            evaluations: candidates,
            steps,
        }),
    }
}

/// The incremental state of the sweep: the interior set and its cheap defect counts.
struct Sweep<'a> {
    t: &'a Triangulation,
    complex: &'a Complex,
    interior: Vec<bool>,
    /// Boundary faces on each edge that has any.
    edge_faces: EdgeMap<u32>,
    open_edges: usize,
    nonmanifold_edges: usize,
    /// Interior cells around each vertex.
    interior_star: Vec<u32>,
    multiplicity: Vec<u32>,
    uncovered_points: usize,
    /// Whether each vertex was last seen with more than one fan.
    vertex_bad: Vec<bool>,
    nonmanifold_vertices: usize,
    /// Vertices whose star changed since their fans were last counted.
    dirty: Vec<u32>,
    is_dirty: Vec<bool>,
    scratch: FanScratch,
}

impl<'a> Sweep<'a> {
    fn new(t: &'a Triangulation, complex: &'a Complex) -> Sweep<'a> {
        let nv = t.num_vertices();
        let multiplicity = manifold::multiplicity(t);
        Sweep {
            t,
            complex,
            interior: vec![false; t.num_cells()],
            edge_faces: EdgeMap::default(),
            open_edges: 0,
            nonmanifold_edges: 0,
            interior_star: vec![0; nv],
            uncovered_points: t.vertex_of_point.len(),
            multiplicity,
            vertex_bad: vec![false; nv],
            nonmanifold_vertices: 0,
            dirty: Vec::new(),
            is_dirty: vec![false; nv],
            scratch: FanScratch::default(),
        }
    }

    /// Make cell `c` interior: each of its four facets toggles between boundary and not.
    fn add(&mut self, c: usize) {
        let t = self.t;
        self.interior[c] = true;
        let cell = t.cells[c];
        // +1 where the facet opposite local vertex i becomes a boundary face, -1 where it stops.
        let mut toggle = [0i32; 4];
        for (i, s) in toggle.iter_mut().enumerate() {
            let n = t.neighbors[c][i];
            *s = if n != NO_CELL && self.interior[n as usize] {
                -1
            } else {
                1
            };
        }
        for [j, k] in CELL_EDGES {
            // The edge (j, k) lies on the two facets opposite the other two local vertices.
            let delta: i32 = (0..4)
                .filter(|&i| i != j && i != k)
                .map(|i| toggle[i])
                .sum();
            if delta == 0 {
                continue;
            }
            let key = edge_key(cell[j], cell[k]);
            let before = self.edge_faces.get(&key).copied().unwrap_or(0);
            let after = (before as i32 + delta) as u32;
            if after == 0 {
                self.edge_faces.remove(&key);
            } else {
                self.edge_faces.insert(key, after);
            }
            self.open_edges = self.open_edges + (after % 2) as usize - (before % 2) as usize;
            self.nonmanifold_edges =
                self.nonmanifold_edges + usize::from(after > 2) - usize::from(before > 2);
        }
        for &v in &cell {
            let vi = v as usize;
            if self.interior_star[vi] == 0 {
                self.uncovered_points -= self.multiplicity[vi] as usize;
            }
            self.interior_star[vi] += 1;
            if !self.is_dirty[vi] {
                self.is_dirty[vi] = true;
                self.dirty.push(v);
            }
        }
    }

    /// The state at `alpha`, built in bulk: the classification, coverage and fans in parallel,
    /// the edge counts from the boundary faces alone.
    fn at(t: &'a Triangulation, complex: &'a Complex, radii: &Radii, alpha: f64) -> Sweep<'a> {
        let mut s = Sweep::new(t, complex);
        s.interior = radii.classify(alpha);
        let interior = &s.interior;
        s.interior_star = (0..t.num_vertices() as u32)
            .into_par_iter()
            .map(|v| {
                complex
                    .star(v)
                    .iter()
                    .filter(|&&c| interior[c as usize])
                    .count() as u32
            })
            .collect();
        s.uncovered_points = s
            .interior_star
            .iter()
            .zip(&s.multiplicity)
            .filter(|(&n, _)| n == 0)
            .map(|(_, &m)| m as usize)
            .sum();
        let faces = boundary_faces(t, interior);
        let mut on_boundary = Vec::with_capacity(3 * faces.len());
        s.edge_faces.reserve(2 * faces.len());
        for tri in &faces {
            for k in 0..3 {
                *s.edge_faces
                    .entry(edge_key(tri[k], tri[(k + 1) % 3]))
                    .or_default() += 1;
                on_boundary.push(tri[k]);
            }
        }
        s.open_edges = s.edge_faces.values().filter(|&&n| n % 2 == 1).count();
        s.nonmanifold_edges = s.edge_faces.values().filter(|&&n| n > 2).count();
        on_boundary.par_sort_unstable();
        on_boundary.dedup();
        let bad: Vec<u32> = on_boundary
            .par_iter()
            .map_init(FanScratch::default, |scratch, &v| {
                (v, vertex_fans(t, complex, interior, v, scratch) > 1)
            })
            .filter(|&(_, bad)| bad)
            .map(|(v, _)| v)
            .collect();
        for &v in &bad {
            s.vertex_bad[v as usize] = true;
        }
        s.nonmanifold_vertices = bad.len();
        s
    }

    /// The full test at the current state when the cheap counts are clean; `Some` when it meets
    /// the criterion.
    fn evaluate(
        &mut self,
        alpha: f64,
        criterion: Criterion,
        steps: &mut Vec<Step>,
    ) -> Option<Found> {
        if self.open_edges != 0 || self.nonmanifold_edges != 0 || self.uncovered_points != 0 {
            return None;
        }
        self.settle_vertices();
        if self.nonmanifold_vertices != 0 {
            return None;
        }
        let report = manifold::check(self.t, self.complex, &self.interior);
        let valid = criterion.accepts(&report);
        steps.push(Step::new(alpha, valid, &report));
        valid.then(|| Found {
            alpha,
            interior: self.interior.clone(),
            report,
            valid,
            steps: steps.clone(),
            candidates: 0,
        })
    }

    /// Recount the fans of every vertex touched since the last call.
    fn settle_vertices(&mut self) {
        let (t, complex, interior) = (self.t, self.complex, &self.interior);
        // Few dirty vertices: count here; many (after a long run of unclean candidates): in
        // parallel.
        let fans: Vec<(u32, bool)> = if self.dirty.len() < 256 {
            let scratch = &mut self.scratch;
            self.dirty
                .iter()
                .map(|&v| (v, vertex_fans(t, complex, interior, v, scratch) > 1))
                .collect()
        } else {
            self.dirty
                .par_iter()
                .map_init(FanScratch::default, |scratch, &v| {
                    (v, vertex_fans(t, complex, interior, v, scratch) > 1)
                })
                .collect()
        };
        self.dirty.clear();
        for (v, bad) in fans {
            let vi = v as usize;
            self.is_dirty[vi] = false;
            if bad != self.vertex_bad[vi] {
                self.vertex_bad[vi] = bad;
                if bad {
                    self.nonmanifold_vertices += 1;
                } else {
                    self.nonmanifold_vertices -= 1;
                }
            }
        }
    }
}

/// Where the exact sweep starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Start {
    /// With no interior cell: every spectrum value is a candidate.
    Empty,
    /// At [`covering_alpha`]: below it some point is on no interior cell, so no smaller spectrum
    /// value can be valid. The cells up to it are classified in bulk, in parallel.
    Covering,
}

/// The smallest alpha at which every point is on an interior cell: the largest, over the
/// vertices, of the smallest radius around each. Coverage only grows with alpha, so no smaller
/// alpha can give a valid crown.
pub fn covering_alpha(complex: &Complex, radii: &Radii) -> f64 {
    let nv = complex.star_offsets.len().saturating_sub(1);
    (0..nv as u32)
        .into_par_iter()
        .map(|v| smallest_radius_around(complex, radii, v))
        .reduce(|| 0.0, f64::max)
}

/// The smallest circumradius among the cells around vertex `v`: the alpha from which `v` is on
/// an interior cell.
pub(crate) fn smallest_radius_around(complex: &Complex, radii: &Radii, v: u32) -> f64 {
    complex
        .star(v)
        .iter()
        .map(|&c| radii.cell[c as usize])
        .fold(f64::INFINITY, f64::min)
}

/// The smallest spectrum value whose boundary meets `criterion`, by one upward sweep from
/// [`covering_alpha`].
pub fn exact(
    t: &Triangulation,
    complex: &Complex,
    radii: &Radii,
    interval: Interval,
    criterion: Criterion,
    progress: Progress<'_>,
) -> Result<Found, NoValidAlpha> {
    exact_from(
        t,
        complex,
        radii,
        interval,
        criterion,
        Start::Covering,
        progress,
    )
}

/// [`exact`] with a choice of start; both starts give the same answer (tested), `Covering`
/// sweeps far fewer cells.
pub fn exact_from(
    t: &Triangulation,
    complex: &Complex,
    radii: &Radii,
    interval: Interval,
    criterion: Criterion,
    start: Start,
    progress: Progress<'_>,
) -> Result<Found, NoValidAlpha> {
    // At the covering start, the start itself is the first candidate.
    let (mut sweep, order, mut alpha) = match start {
        Start::Empty => (Sweep::new(t, complex), radii.order(), None),
        Start::Covering => {
            let alpha = covering_alpha(complex, radii);
            let sweep = Sweep::at(t, complex, radii, alpha);
            (sweep, radii.order_above(alpha), Some(alpha))
        }
    };
    let mut steps = Vec::new();
    let mut candidates = 0usize;
    let mut next = 0usize;
    let n = order.len();
    let tick = (n / 200).max(1);
    loop {
        if let Some(alpha) = alpha {
            candidates += 1;
            if let Some(found) = sweep.evaluate(alpha, criterion, &mut steps) {
                progress(1.0);
                return Ok(Found {
                    candidates,
                    ..found
                });
            }
        }
        if next >= n {
            break;
        }
        let a = radii.cell[order[next] as usize];
        while next < n && radii.cell[order[next] as usize] == a {
            sweep.add(order[next] as usize);
            next += 1;
            if next % tick == 0 {
                progress(next as f64 / n as f64);
            }
        }
        alpha = Some(a);
    }
    Err(NoValidAlpha {
        interval,
        criterion: criterion.name(),
        evaluations: steps.len(),
        steps,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two tets glued on a facet, with radii 1 and 2: valid at 1 (one tet) and at 2 (both).
    fn two_tets() -> Triangulation {
        crate::triangulation::fixtures::two_tets([1.0, 4.0])
    }

    fn interval() -> Interval {
        Interval {
            r_min: 0.5,
            r_max: 2.0,
            a: 0.45,
            b: 2.2,
        }
    }

    #[test]
    fn exact_needs_every_point_covered() {
        let t = two_tets();
        let k = Complex::new(&t);
        let radii = Radii::new(&t);
        assert_eq!(covering_alpha(&k, &radii), 2.0);
        for (start, candidates) in [(Start::Empty, 2), (Start::Covering, 1)] {
            let found = exact_from(
                &t,
                &k,
                &radii,
                interval(),
                Criterion::default(),
                start,
                &mut |_| {},
            )
            .unwrap();
            // at alpha 1 vertex 4 is uncovered, so the answer is 2
            assert_eq!(found.alpha, 2.0);
            assert_eq!(found.report.faces, 6);
            assert_eq!(found.interior, vec![true, true]);
            assert_eq!(found.candidates, candidates, "{start:?}");
        }
        let fixed1 = fixed(&t, &k, &radii, 1.0, Criterion::default());
        assert!(!fixed1.valid);
        assert_eq!(fixed1.report.uncovered_points, 1);
    }

    #[test]
    fn bisection_finds_a_valid_alpha_no_smaller_than_exact() {
        let t = two_tets();
        let k = Complex::new(&t);
        let radii = Radii::new(&t);
        let b = bisect(&t, &k, &radii, interval(), Criterion::default()).unwrap();
        assert!(b.valid);
        assert!(b.alpha >= 2.0 && b.alpha <= 2.2);
        assert_eq!(b.interior, vec![true, true]);
    }

    #[test]
    fn a_pinched_pair_has_no_valid_alpha() {
        let t = crate::triangulation::fixtures::bowtie();
        let k = Complex::new(&t);
        let radii = Radii::new(&t);
        let e = exact(
            &t,
            &k,
            &radii,
            interval(),
            Criterion::default(),
            &mut |_| {},
        )
        .unwrap_err();
        assert_eq!(
            e.evaluations, 0,
            "no candidate even passed the cheap counts"
        );
        let b = bisect(&t, &k, &radii, interval(), Criterion::default()).unwrap_err();
        assert!(b.evaluations > 0 && b.steps.iter().all(|s| !s.valid));
        assert!(b.to_string().contains("no alpha in"), "{b}");
    }
}
