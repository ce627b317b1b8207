//! Local alpha: start from the cells interior at a base value `alpha0`, then repair every defect
//! of the boundary where it is, by making the smallest nearby exterior cell interior.
//!
//! Defects are the sites where the boundary is not a closed 2-manifold covering the points
//! (see [`crate::manifold::local`]): an edge on more than two boundary faces, a vertex whose
//! interior or exterior cells are not one connected piece, a point on no interior cell. They wait
//! in a priority queue keyed by the smallest circumradius among the exterior cells around them.
//! The cheapest defect is repaired first, by the exterior cell around it that lowers the local
//! defect count (or, if none does, the smallest); only the sites of that cell are re-examined.
//! Growing is monotone and the convex hull (every cell interior) is a closed manifold, so the
//! repair ends. Then internal cavities are filled and the added cells that are no longer needed
//! are taken out again, largest first.
//!
//! Every cell the repair adds raises the local alpha of its vertices to its circumradius: a face's
//! local alpha is the largest local alpha of its three vertices, `alpha0` where nothing was added.

use std::cmp::{Ordering, Reverse};
use std::collections::BinaryHeap;

use rayon::prelude::*;
use serde::Serialize;

use crate::classification::{neighbour_interior, Radii};
use crate::manifold::local::LocalStars;
use crate::manifold::{self, ManifoldReport};
use crate::triangulation::{Complex, Triangulation, NO_CELL};

/// How `alpha0` is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "rule", content = "value", rename_all = "snake_case")]
pub enum Alpha0 {
    /// A given radius.
    Given(f64),
    /// This multiple of the median distance from a point to its nearest neighbour.
    SpacingMultiple(f64),
    /// This quantile (in `(0, 1]`) of the finite cell circumradii.
    Quantile(f64),
    /// This quantile (in `(0, 1]`) over the points of the radius at which each is first covered
    /// (the smallest circumradius of a cell on it): that share of the points is covered at
    /// `alpha0`. Its maximum (`1`) is the covering alpha, set by the single worst point.
    Coverage(f64),
    /// The larger of [`Alpha0::SpacingMultiple`] and [`Alpha0::Coverage`].
    Auto {
        spacing_multiple: f64,
        coverage: f64,
    },
}

impl Alpha0 {
    /// The rule in words, as the report's `alpha0_rule` names it.
    pub fn describe(&self) -> String {
        match *self {
            Alpha0::Given(r) => format!("given {r}"),
            Alpha0::SpacingMultiple(m) => format!("{m} x median nearest-neighbour spacing"),
            Alpha0::Quantile(q) => format!("{q} quantile of the cell radii"),
            Alpha0::Coverage(q) => format!("radius covering a share {q} of the points"),
            Alpha0::Auto {
                spacing_multiple,
                coverage,
            } => format!(
                "max({spacing_multiple} x median nearest-neighbour spacing, radius covering a \
                 share {coverage} of the points)"
            ),
        }
    }

    /// The default rule; see `docs/LOCAL_ALPHA.md` for the measurements behind it.
    pub const DEFAULT: Alpha0 = Alpha0::Auto {
        spacing_multiple: DEFAULT_SPACING_MULTIPLE,
        coverage: DEFAULT_COVERAGE,
    };

    /// The radius this rule gives on `t`.
    pub fn resolve(
        &self,
        t: &Triangulation,
        complex: &Complex,
        points: &[glam::DVec3],
        radii: &Radii,
    ) -> f64 {
        match *self {
            Alpha0::Given(r) => r,
            Alpha0::SpacingMultiple(m) => m * median_spacing(t, complex, points),
            Alpha0::Quantile(q) => quantile(
                radii
                    .cell
                    .iter()
                    .copied()
                    .filter(|r| r.is_finite())
                    .collect(),
                q,
            ),
            Alpha0::Auto {
                spacing_multiple,
                coverage,
            } => Alpha0::SpacingMultiple(spacing_multiple)
                .resolve(t, complex, points, radii)
                .max(Alpha0::Coverage(coverage).resolve(t, complex, points, radii)),
            Alpha0::Coverage(q) => quantile(
                (0..t.num_vertices() as u32)
                    .into_par_iter()
                    .map(|v| super::smallest_radius_around(complex, radii, v))
                    .collect(),
                q,
            ),
        }
    }
}

/// The `q`-quantile of `values` (the smallest value with at least that share at or below it).
fn quantile(mut values: Vec<f64>, q: f64) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    let n = values.len();
    let k = ((q.clamp(0.0, 1.0) * n as f64).ceil() as usize).clamp(1, n) - 1;
    let (_, x, _) = values.select_nth_unstable_by(k, f64::total_cmp);
    *x
}

/// See [`Alpha0::DEFAULT`].
pub const DEFAULT_SPACING_MULTIPLE: f64 = 4.0;
/// See [`Alpha0::DEFAULT`].
pub const DEFAULT_COVERAGE: f64 = 0.9999;

/// The median over the vertices of the distance to the nearest other vertex (always a Delaunay
/// neighbour, so it is read off the vertex stars).
///
/// Over at most [`SPACING_SAMPLE`] vertices, evenly spaced in id order (input order).
pub fn median_spacing(t: &Triangulation, complex: &Complex, points: &[glam::DVec3]) -> f64 {
    let nv = t.num_vertices();
    let step = nv.div_ceil(SPACING_SAMPLE).max(1);
    let mut nn: Vec<f64> = (0..nv as u32)
        .into_par_iter()
        .step_by(step)
        .map(|v| {
            let p = t.position(points, v);
            complex
                .star(v)
                .iter()
                .flat_map(|&c| t.cells[c as usize])
                .filter(|&w| w != v)
                .map(|w| p.distance_squared(t.position(points, w)))
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    if nn.is_empty() {
        return 0.0;
    }
    let mid = nn.len() / 2;
    let (_, x, _) = nn.select_nth_unstable_by(mid, f64::total_cmp);
    x.sqrt()
}

/// Vertices sampled by [`median_spacing`].
pub const SPACING_SAMPLE: usize = 4096;

/// Options of the local method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalOptions {
    pub alpha0: Alpha0,
    /// Leave internal cavities (exterior regions cut off from the outside) as they are.
    pub keep_cavities: bool,
    /// Take out added cells that the final shape no longer needs.
    pub shrink: bool,
    /// Before repairing, take out start cells where that lowers the defect count.
    pub carve: bool,
    /// Among the smallest this many exterior cells around a defect, prefer one that lowers the
    /// local defect count (1: always the smallest).
    pub lookahead: usize,
}

impl Default for LocalOptions {
    fn default() -> Self {
        LocalOptions {
            alpha0: Alpha0::DEFAULT,
            keep_cavities: false,
            shrink: true,
            carve: false,
            lookahead: 1,
        }
    }
}

/// What the local method did: its base radius, its counts and its times. Serialised with the
/// report's key names (`cells_added`, `cells_removed`, `cells_carved`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LocalStats {
    /// The base radius.
    pub alpha0: f64,
    /// Cells interior at `alpha0`.
    pub start_cells: usize,
    /// Cells the repair made interior (and kept).
    #[serde(rename = "cells_added")]
    pub added: usize,
    /// Cells the repair made interior and the shrink took out again.
    #[serde(rename = "cells_removed")]
    pub removed: usize,
    /// Exterior cells filled because they were cut off from the outside.
    pub cavity_cells: usize,
    /// Start cells taken out before the repair ([`LocalOptions::carve`]).
    #[serde(rename = "cells_carved")]
    pub carved: usize,
    /// Defective vertices repaired (queue entries that led to an added cell).
    pub repairs: usize,
    /// Rounds of repair, fill and shrink (a round ends with the full manifold test).
    pub rounds: usize,
    /// Seconds spent choosing `alpha0` and classifying the cells at it.
    pub start_s: f64,
    /// Seconds spent on the repair proper: finding the defects, repairing them, filling
    /// cavities, shrinking.
    pub repair_s: f64,
    /// Seconds spent on the full manifold test of the result.
    pub check_s: f64,
}

/// The outcome of the local method.
#[derive(Debug, Clone)]
pub struct LocalFound {
    /// What the method did.
    pub stats: LocalStats,
    /// Interior flags of the result.
    pub interior: Vec<bool>,
    /// The local alpha of every vertex: `alpha0`, or the largest circumradius of a cell the
    /// repair added (and kept) around it.
    pub vertex_alpha: Vec<f64>,
    /// The full manifold test of the result.
    pub report: ManifoldReport,
    /// The boundary faces of the result, as [`crate::boundary::boundary_faces`] gives them.
    pub faces: Vec<[u32; 3]>,
}

impl LocalFound {
    /// A non-empty closed manifold covering every point (the repair's promise).
    pub fn valid(&self) -> bool {
        self.report.is_valid_crown()
    }
}

/// A radius ordered by `total_cmp`, for the heaps.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Key(f64);
impl Eq for Key {}
impl PartialOrd for Key {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Key {
    fn cmp(&self, other: &Self) -> Ordering {
        self.0.total_cmp(&other.0)
    }
}

/// What the repair knows of a vertex since its star last changed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Known {
    Unknown,
    Clean,
    Defective,
}

/// The repair's state: the interior set (twice: by cell, and in the stars for the local tests),
/// the queue of defective vertices, and which cells it added.
struct Repair<'a> {
    t: &'a Triangulation,
    complex: &'a Complex,
    radii: &'a Radii,
    interior: Vec<bool>,
    stars: LocalStars,
    known: Vec<Known>,
    added: Vec<bool>,
    added_order: Vec<u32>,
    /// Defective vertices keyed by the smallest exterior cell around them, smallest first,
    /// with that cell and the vertex's star version when it was queued.
    heap: BinaryHeap<Reverse<(Key, u32, u32, u32)>>,
    /// How many cells of each vertex's star the repair has added: an entry of the queue is
    /// current while its vertex's version is the one it was queued with.
    version: Vec<u32>,
    candidates: Vec<u32>,
    lookahead: usize,
    repairs: usize,
}

impl<'a> Repair<'a> {
    /// Make `c` interior or exterior; the verdicts of its four vertices (the only stars it is
    /// in) are forgotten.
    fn set(&mut self, c: u32, inside: bool) {
        self.interior[c as usize] = inside;
        for v in self.t.cells[c as usize] {
            self.known[v as usize] = Known::Unknown;
        }
    }

    /// Whether `v`'s star is not a disk, from the cache while no cell of the star changed.
    fn defective(&mut self, v: u32) -> bool {
        match self.known[v as usize] {
            Known::Clean => false,
            Known::Defective => true,
            Known::Unknown => {
                let bad = !self
                    .stars
                    .parts(self.t, self.complex, &self.interior, v)
                    .is_manifold();
                self.known[v as usize] = if bad { Known::Defective } else { Known::Clean };
                bad
            }
        }
    }

    /// The exterior cells around `v` that touch its interior cells (all its cells if it has
    /// none), into `self.candidates`, in the star's order.
    fn fill_frontier(&mut self, v: u32) {
        self.candidates.clear();
        self.stars.frontier(
            self.t,
            self.complex,
            &self.interior,
            v,
            &mut self.candidates,
        );
    }

    /// The exterior cells around `v` that touch its interior cells (all its cells if it has
    /// none), into `self.candidates`, sorted by radius (ties by id), for the look-ahead.
    fn gather_candidates(&mut self, v: u32) {
        self.fill_frontier(v);
        let r = &self.radii.cell;
        self.candidates
            .sort_unstable_by(|&x, &y| r[x as usize].total_cmp(&r[y as usize]).then(x.cmp(&y)));
    }

    /// The defective vertices of cell `c`.
    fn local_defects(&mut self, c: u32) -> usize {
        let cell = self.t.cells[c as usize];
        cell.iter().filter(|&&v| self.defective(v)).count()
    }

    /// Queue `v` if it is defective, keyed by its smallest exterior cell.
    fn examine(&mut self, v: u32) {
        if !self.defective(v) {
            return;
        }
        self.fill_frontier(v);
        let r = &self.radii.cell;
        let smallest = self
            .candidates
            .iter()
            .copied()
            .min_by(|&x, &y| r[x as usize].total_cmp(&r[y as usize]).then(x.cmp(&y)));
        if let Some(c) = smallest {
            let key = Key(r[c as usize]);
            self.heap
                .push(Reverse((key, v, self.version[v as usize], c)));
        }
    }

    fn add(&mut self, c: u32) {
        for v in self.t.cells[c as usize] {
            self.version[v as usize] += 1;
        }
        self.set(c, true);
        self.added[c as usize] = true;
        self.added_order.push(c);
    }

    /// Empty the queue: repair defects in key order.
    ///
    /// Only `add` changes the interior set while the queue is in use, and it re-examines the
    /// four vertices whose stars it changed, so an entry whose vertex's star has changed since
    /// has a successor in the queue and is dropped; a current entry's vertex is still defective
    /// and its cell still the cheapest around it.
    fn run(&mut self) {
        while let Some(Reverse((_, v, version, smallest))) = self.heap.pop() {
            if version != self.version[v as usize] {
                continue;
            }
            let mut choice = smallest;
            if self.lookahead > 1 {
                self.gather_candidates(v);
                let mut best_gain = 0isize;
                for k in 0..self.candidates.len().min(self.lookahead) {
                    let c = self.candidates[k];
                    let before = self.local_defects(c) as isize;
                    let saved = self.t.cells[c as usize].map(|w| self.known[w as usize]);
                    self.set(c, true);
                    let after = self.local_defects(c) as isize;
                    self.set(c, false);
                    for (w, k) in self.t.cells[c as usize].into_iter().zip(saved) {
                        self.known[w as usize] = k;
                    }
                    if before - after > best_gain {
                        best_gain = before - after;
                        choice = c;
                    }
                }
            }
            self.add(choice);
            self.repairs += 1;
            for w in self.t.cells[choice as usize] {
                self.examine(w);
            }
        }
    }

    /// Queue every defective vertex of the current interior set.
    fn seed(&mut self) {
        let (t, complex, interior) = (self.t, self.complex, &self.interior);
        self.known = self
            .stars
            .survey(t, complex, interior)
            .into_iter()
            .map(|p| {
                if p.is_manifold() {
                    Known::Clean
                } else {
                    Known::Defective
                }
            })
            .collect();
        for v in 0..t.num_vertices() as u32 {
            if self.known[v as usize] == Known::Defective {
                self.examine(v);
            }
        }
    }

    /// Make every exterior cell that the outside cannot reach through exterior cells interior.
    fn fill_cavities(&mut self) -> usize {
        let t = self.t;
        let nc = t.num_cells();
        let mut reached = vec![false; nc];
        let mut stack: Vec<u32> = (0..nc as u32)
            .filter(|&c| !self.interior[c as usize] && t.neighbors[c as usize].contains(&NO_CELL))
            .collect();
        for &c in &stack {
            reached[c as usize] = true;
        }
        while let Some(c) = stack.pop() {
            for &n in &t.neighbors[c as usize] {
                if n != NO_CELL && !self.interior[n as usize] && !reached[n as usize] {
                    reached[n as usize] = true;
                    stack.push(n);
                }
            }
        }
        let cavity: Vec<u32> = (0..nc as u32)
            .filter(|&c| !self.interior[c as usize] && !reached[c as usize])
            .collect();
        for &c in &cavity {
            self.set(c, true);
        }
        cavity.len()
    }

    /// Take out start cells around defective vertices, largest first, where that strictly lowers
    /// the number of defective vertices of the cell and leaves every point covered. Returns how
    /// many went.
    fn carve(&mut self) -> usize {
        let t = self.t;
        let r = &self.radii.cell;
        let bad: Vec<u32> = (0..t.num_vertices() as u32)
            .filter(|&v| self.known[v as usize] == Known::Defective)
            .collect();
        let mut carved = 0;
        let mut cells = Vec::new();
        for v in bad {
            if !self.defective(v) {
                continue;
            }
            cells.clear();
            cells.extend(
                self.complex
                    .star(v)
                    .iter()
                    .copied()
                    .filter(|&c| self.interior[c as usize] && !self.added[c as usize]),
            );
            cells
                .sort_unstable_by(|&x, &y| r[y as usize].total_cmp(&r[x as usize]).then(y.cmp(&x)));
            for &c in &cells {
                let before = self.local_defects(c);
                let saved = t.cells[c as usize].map(|w| self.known[w as usize]);
                self.set(c, false);
                let covered = t.cells[c as usize].iter().all(|&w| {
                    self.complex
                        .star(w)
                        .iter()
                        .any(|&d| self.interior[d as usize])
                });
                if covered && self.local_defects(c) < before {
                    carved += 1;
                    if !self.defective(v) {
                        break;
                    }
                } else {
                    self.set(c, true);
                    for (w, kn) in t.cells[c as usize].into_iter().zip(saved) {
                        self.known[w as usize] = kn;
                    }
                }
            }
        }
        carved
    }

    /// Whether the four vertices of cell `c` are all free of defects.
    fn clean(&mut self, c: u32) -> bool {
        let cell = self.t.cells[c as usize];
        cell.iter().all(|&v| !self.defective(v))
    }

    /// Take out added cells, largest first, where the boundary stays a manifold covering every
    /// point and no cavity opens (the cell touches the exterior). Returns how many went.
    fn shrink(&mut self) -> usize {
        let t = self.t;
        let r = &self.radii.cell;
        let mut heap: BinaryHeap<(Key, u32)> = self
            .added_order
            .iter()
            .filter(|&&c| self.interior[c as usize])
            .map(|&c| (Key(r[c as usize]), c))
            .collect();
        let mut removed = 0;
        while let Some((_, c)) = heap.pop() {
            let cu = c as usize;
            if !self.interior[cu] {
                continue;
            }
            if (0..4).all(|i| neighbour_interior(t, &self.interior, cu, i)) {
                // Enclosed: taking it out would open a cavity. A neighbour's removal re-queues it.
                continue;
            }
            let saved = t.cells[cu].map(|w| self.known[w as usize]);
            self.set(c, false);
            if !self.clean(c) {
                self.set(c, true);
                for (w, k) in t.cells[cu].into_iter().zip(saved) {
                    self.known[w as usize] = k;
                }
                continue;
            }
            removed += 1;
            // Its added neighbours may touch the exterior now.
            for &n in &t.neighbors[cu] {
                if n != NO_CELL && self.added[n as usize] && self.interior[n as usize] {
                    heap.push((Key(r[n as usize]), n));
                }
            }
        }
        removed
    }
}

/// The local method on a prepared triangulation.
pub fn local(
    t: &Triangulation,
    complex: &Complex,
    radii: &Radii,
    points: &[glam::DVec3],
    options: LocalOptions,
) -> LocalFound {
    let start = std::time::Instant::now();
    let alpha0 = options.alpha0.resolve(t, complex, points, radii);
    let interior = radii.classify(alpha0);
    let start_cells = interior.iter().filter(|&&b| b).count();
    let start_s = start.elapsed().as_secs_f64();
    let (mut repair_s, mut check_s) = (0.0, 0.0);
    let stars = LocalStars::new(t);
    let mut repair = Repair {
        t,
        complex,
        radii,
        interior,
        stars,
        known: vec![Known::Unknown; t.num_vertices()],
        added: vec![false; t.num_cells()],
        added_order: Vec::new(),
        heap: BinaryHeap::new(),
        version: vec![0; t.num_vertices()],
        candidates: Vec::new(),
        lookahead: options.lookahead,
        repairs: 0,
    };
    let mut cavity_cells = 0;
    let mut removed = 0;
    let mut carved = 0;
    // Repair, fill, shrink, check. Filling cavities and the shrink keep a manifold a manifold,
    // so a second round runs only if the full check disagrees (it has not on any input tried).
    let (mut report, mut faces);
    let mut rounds = 0;
    loop {
        rounds += 1;
        let clock = std::time::Instant::now();
        repair.seed();
        if options.carve && rounds == 1 {
            carved += repair.carve();
            repair.heap.clear();
            repair.seed();
        }
        repair.run();
        if !options.keep_cavities {
            cavity_cells += repair.fill_cavities();
        }
        if options.shrink {
            removed += repair.shrink();
        }
        repair_s += clock.elapsed().as_secs_f64();
        let clock = std::time::Instant::now();
        (report, faces) = manifold::check_with_faces(t, complex, &repair.interior);
        check_s += clock.elapsed().as_secs_f64();
        if report.is_valid_crown() || rounds == MAX_ROUNDS {
            break;
        }
    }
    let interior = repair.interior;
    let added = repair
        .added_order
        .iter()
        .filter(|&&c| interior[c as usize])
        .count();
    let mut vertex_alpha = vec![alpha0; t.num_vertices()];
    for &c in &repair.added_order {
        if interior[c as usize] {
            let rc = radii.cell[c as usize];
            for v in t.cells[c as usize] {
                let a = &mut vertex_alpha[v as usize];
                *a = a.max(rc);
            }
        }
    }
    LocalFound {
        stats: LocalStats {
            alpha0,
            start_cells,
            added,
            removed,
            cavity_cells,
            carved,
            repairs: repair.repairs,
            rounds,
            start_s,
            repair_s,
            check_s,
        },
        interior,
        vertex_alpha,
        report,
        faces,
    }
}

/// Rounds of repair, fill and shrink before the local method gives up (one has always sufficed).
const MAX_ROUNDS: usize = 4;
