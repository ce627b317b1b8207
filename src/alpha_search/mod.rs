//! The search for the smallest alpha whose boundary is a valid crown.
//!
//! - [`exact`] sweeps the alpha spectrum upward: cells turn interior in radius order, each turn
//!   makes what was known about its four vertices stale, a candidate is rejected as soon as one
//!   vertex is known to fail the star test, and the full manifold test runs only where every
//!   vertex passes. It returns the smallest spectrum value that meets the criterion. The
//!   criterion is not monotone in alpha, so no bisection can promise that.
//! - [`bisect`] is the paper's search: start at `(A + B) / 2`, lower alpha while the boundary is
//!   valid, raise it while not, stop when the interior set no longer changes.
//! - [`fixed`] evaluates one given alpha.

use serde::Serialize;

pub mod local;
pub mod spectrum;

pub use local::{local, Alpha0, LocalFound, LocalOptions, LocalStats};

use crate::classification::{Interval, Radii};
use crate::manifold::local::boundary_disk_at;
use crate::manifold::{self, ManifoldCounts, ManifoldReport};
use rayon::prelude::*;

use crate::triangulation::{Complex, Triangulation};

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

/// One evaluated alpha: its verdict and the manifold test's counts (serialised flat beside
/// `alpha` and `valid`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Step {
    pub alpha: f64,
    pub valid: bool,
    #[serde(flatten)]
    pub counts: ManifoldCounts,
}

impl Step {
    fn new(alpha: f64, valid: bool, r: &ManifoldReport) -> Step {
        Step {
            alpha,
            valid,
            counts: r.counts,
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
    /// The boundary faces at `alpha`, as [`crate::boundary::boundary_faces`] gives them.
    pub faces: Vec<[u32; 3]>,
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

impl NoValidAlpha {
    /// The error for a search over `interval` whose full evaluations were `steps`.
    pub fn new(interval: Interval, criterion: Criterion, steps: Vec<Step>) -> Self {
        NoValidAlpha {
            interval,
            criterion: criterion.name(),
            evaluations: steps.len(),
            steps,
        }
    }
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
    let (report, faces) = manifold::check_with_faces(t, complex, &interior);
    let valid = criterion.accepts(&report);
    Found {
        alpha,
        steps: vec![Step::new(alpha, valid, &report)],
        interior,
        faces,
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
    let mut best: Option<Found> = None;
    let found = |alpha, interior, faces, report| Found {
        alpha,
        interior,
        faces,
        report,
        valid: true,
        steps: Vec::new(),
        candidates: 0,
    };
    let mut steps = Vec::new();
    let mut alpha = 0.5 * (lo + hi);
    // Each step halves [lo, hi]; 2100 halvings exhaust any pair of finite doubles.
    for _ in 0..2100 {
        let interior = radii.classify(alpha);
        let (report, faces) = manifold::check_with_faces(t, complex, &interior);
        let valid = criterion.accepts(&report);
        steps.push(Step::new(alpha, valid, &report));
        if valid {
            hi = alpha;
            best = Some(found(alpha, interior, faces, report));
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
        let (report, faces) = manifold::check_with_faces(t, complex, &interior);
        let valid = criterion.accepts(&report);
        steps.push(Step::new(interval.b, valid, &report));
        if valid {
            best = Some(found(interval.b, interior, faces, report));
        }
    }
    let candidates = steps.len();
    match best {
        Some(best) => Ok(Found {
            steps,
            candidates,
            ..best
        }),
        None => Err(NoValidAlpha::new(interval, criterion, steps)),
    }
}

/// What the sweep knows about one vertex's star.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Known {
    /// Changed since its last test.
    Unknown,
    /// Passed its last test: covered, one interior piece and at most one exterior piece.
    Good,
    /// Failed it.
    Bad,
}

/// Vertex tests at one candidate are run in batches, most recently changed vertex first, from
/// this size, doubling while none fails: a defect that is still there is usually found in the
/// first batch, and the rest wait until a candidate needs them.
const FIRST_BATCH: usize = 16;

/// Batches at least this large are tested in parallel.
const PARALLEL_BATCH: usize = 512;

/// The incremental state of the sweep: the interior set, and what is known about the boundary
/// around each vertex. The boundary is a closed 2-manifold covering every point exactly when
/// every vertex passes the test of [`boundary_disk_at`] (see [`crate::manifold::local`]);
/// a vertex's result holds until a cell of its star turns interior. So a candidate with a
/// vertex known to fail is rejected at once, and only vertices changed since their last test are
/// tested again.
struct Sweep<'a> {
    t: &'a Triangulation,
    complex: &'a Complex,
    interior: Vec<bool>,
    known: Vec<Known>,
    /// The [`Known::Unknown`] vertices, in the order they changed.
    dirty: Vec<u32>,
    /// Vertices known to fail ([`Known::Bad`]).
    bad: usize,
    batch: Vec<u32>,
    links: Vec<[u32; 2]>,
}

impl<'a> Sweep<'a> {
    /// No interior cell: every vertex fails (it is uncovered).
    fn new(t: &'a Triangulation, complex: &'a Complex) -> Sweep<'a> {
        let nv = t.num_vertices();
        Sweep {
            t,
            complex,
            interior: vec![false; t.num_cells()],
            known: vec![Known::Bad; nv],
            dirty: Vec::new(),
            bad: nv,
            batch: Vec::new(),
            links: Vec::new(),
        }
    }

    /// The cells with radius up to `alpha` interior, every vertex still to be tested.
    fn at(t: &'a Triangulation, complex: &'a Complex, radii: &Radii, alpha: f64) -> Sweep<'a> {
        let nv = t.num_vertices();
        Sweep {
            t,
            complex,
            interior: radii.classify(alpha),
            known: vec![Known::Unknown; nv],
            // Popped from the end: tested in id order.
            dirty: (0..nv as u32).rev().collect(),
            bad: 0,
            batch: Vec::new(),
            links: Vec::new(),
        }
    }

    /// Make cell `c` interior: what was known about its vertices no longer holds.
    fn add(&mut self, c: usize) {
        self.interior[c] = true;
        for v in self.t.cells[c] {
            let known = &mut self.known[v as usize];
            match *known {
                Known::Unknown => continue,
                Known::Bad => self.bad -= 1,
                Known::Good => {}
            }
            *known = Known::Unknown;
            self.dirty.push(v);
        }
    }

    /// Test changed vertices until one fails or none is left; whether every vertex passes.
    fn settle(&mut self) -> bool {
        let (t, complex) = (self.t, self.complex);
        let mut size = FIRST_BATCH;
        while self.bad == 0 {
            if self.dirty.is_empty() {
                return true;
            }
            let from = self.dirty.len().saturating_sub(size);
            self.batch.clear();
            self.batch.extend(self.dirty.drain(from..).rev());
            let interior = &self.interior;
            let passed: Vec<bool> = if self.batch.len() >= PARALLEL_BATCH {
                self.batch
                    .par_iter()
                    .map_init(Vec::new, |links, &v| {
                        boundary_disk_at(t, complex, interior, v, links)
                    })
                    .collect()
            } else {
                let links = &mut self.links;
                self.batch
                    .iter()
                    .map(|&v| boundary_disk_at(t, complex, interior, v, links))
                    .collect()
            };
            for (&v, pass) in self.batch.iter().zip(passed) {
                self.known[v as usize] = if pass { Known::Good } else { Known::Bad };
                self.bad += usize::from(!pass);
            }
            size *= 2;
        }
        false
    }

    /// The full test at the current state when every vertex passes its star test; `Some` when
    /// it meets the criterion.
    fn evaluate(
        &mut self,
        alpha: f64,
        criterion: Criterion,
        steps: &mut Vec<Step>,
    ) -> Option<Found> {
        if !self.settle() {
            return None;
        }
        let (report, faces) = manifold::check_with_faces(self.t, self.complex, &self.interior);
        let valid = criterion.accepts(&report);
        steps.push(Step::new(alpha, valid, &report));
        valid.then(|| Found {
            alpha,
            interior: self.interior.clone(),
            faces,
            report,
            valid,
            steps: steps.clone(),
            candidates: 0,
        })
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

/// The points the covering alpha waits for: the input indices (ascending, duplicates included)
/// of the points whose smallest surrounding cell radius is the covering alpha, the last points
/// to become covered as alpha grows. Below the covering alpha they lie outside every interior
/// cell, so an exact answer at the covering alpha is set by them alone.
pub fn last_covered(t: &Triangulation, complex: &Complex, radii: &Radii) -> (f64, Vec<u32>) {
    let alpha = covering_alpha(complex, radii);
    // A vertex first covered at `alpha` lies on a cell of that radius: only those cells' vertices
    // need their stars looked at.
    let mut last: Vec<u32> = radii
        .cell
        .par_iter()
        .enumerate()
        .filter(|&(_, &r)| r == alpha)
        .flat_map_iter(|(c, _)| t.cells[c])
        .filter(|&v| smallest_radius_around(complex, radii, v) == alpha)
        .collect();
    last.sort_unstable();
    last.dedup();
    let points = (0..t.vertex_of_point.len() as u32)
        .filter(|&p| last.binary_search(&t.vertex_of_point[p as usize]).is_ok())
        .collect();
    (alpha, points)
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
    sweep(t, complex, radii, criterion, start, progress)
        .map_err(|steps| NoValidAlpha::new(interval, criterion, steps))
}

/// The sweep of [`exact_from`] without the interval, which only its error names (so a caller
/// that needs no interval never computes it): `Err` holds every full evaluation when no spectrum
/// value meets `criterion`.
pub fn sweep(
    t: &Triangulation,
    complex: &Complex,
    radii: &Radii,
    criterion: Criterion,
    start: Start,
    progress: Progress<'_>,
) -> Result<Found, Vec<Step>> {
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
            if next.is_multiple_of(tick) {
                progress(next as f64 / n as f64);
            }
        }
        alpha = Some(a);
    }
    Err(steps)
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
        // Vertex 0's star is two cells that share no facet, which no real triangulation has, so
        // the star test's shortcut for an all-interior star passes it; the full check does not.
        assert!(e.evaluations <= 1, "{e:?}");
        assert!(
            e.steps
                .iter()
                .all(|s| !s.valid && s.counts.nonmanifold_vertices == 1),
            "{e:?}"
        );
        let b = bisect(&t, &k, &radii, interval(), Criterion::default()).unwrap_err();
        assert!(b.evaluations > 0 && b.steps.iter().all(|s| !s.valid));
        assert!(b.to_string().contains("no alpha in"), "{b}");
    }
}
