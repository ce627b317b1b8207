//! The manifold condition checked at one vertex, for algorithms that change the interior set a
//! cell at a time (the local-alpha repair).
//!
//! The boundary of a set of cells is a closed 2-manifold covering the points exactly when around
//! every vertex the interior cells form one connected piece and the exterior cells (the infinite
//! side counts as one exterior cell) form at most one, joined through the facets through the
//! vertex: on the vertex's link sphere the interior region is then a disk (or the whole sphere).
//! An edge on more than two boundary faces needs no test of its own: the interior runs around it
//! are joined, if at all, by a loop through the link that cuts the exterior at both its ends in
//! two, so both ends fail the vertex test.
//!
//! [`LocalStars`] keeps the facet adjacency of each star it has tested, so a repeated test reads
//! the star, that adjacency and the interior flags, and no cell array.

use rayon::prelude::*;

use crate::triangulation::{Complex, Triangulation, NO_CELL};

/// How the star of a vertex splits into interior and exterior pieces.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct VertexParts {
    /// Connected pieces of interior cells around the vertex (0: the point is uncovered).
    pub interior: u32,
    /// Connected pieces of exterior cells (the infinite side included) around the vertex.
    pub exterior: u32,
}

impl VertexParts {
    /// Covered, and the boundary around the vertex is at most one disk.
    pub fn is_manifold(&self) -> bool {
        self.interior == 1 && self.exterior <= 1
    }
}

/// No neighbour in the star: the facet is on the convex hull (the infinite side).
const HULL: u32 = u32::MAX;

/// For the star of `v` (ascending cell ids), the three facets through `v` of each cell: the place
/// in the star of the cell across, or [`HULL`]. Appended to `out`.
fn star_adjacency(t: &Triangulation, star: &[u32], v: u32, out: &mut Vec<[u32; 3]>) {
    for &c in star {
        let c = c as usize;
        let mut adj = [HULL; 3];
        let mut k = 0;
        for (i, &w) in t.cells[c].iter().enumerate() {
            if w == v {
                continue;
            }
            let n = t.neighbors[c][i];
            // The cell across a facet through v has v too, so it is in the star.
            if n != NO_CELL {
                adj[k] = star.binary_search(&n).map_or(HULL, |j| j as u32);
            }
            k += 1;
        }
        out.push(adj);
    }
}

/// The pieces of a star given its cells' interior flags and its adjacency.
fn parts_of(
    star: &[u32],
    interior: &[bool],
    adjacent: &[[u32; 3]],
    parent: &mut Vec<u32>,
) -> VertexParts {
    if star.len() < 64 {
        parts_of_64(star, interior, adjacent)
    } else if star.len() < 128 {
        parts_of_128(star, interior, adjacent)
    } else {
        parts_of_large(star, interior, adjacent, parent)
    }
}

/// Defines a [`parts_of`] for stars of fewer than `$n` cells whose nodes (the cells, then the
/// infinite side as node `n`) are the bits of a `$bits`; each piece is grown by a breadth-first
/// search over masks.
macro_rules! parts_of_bits {
    ($name:ident, $bits:ty, $n:expr) => {
        fn $name(star: &[u32], interior: &[bool], adjacent: &[[u32; 3]]) -> VertexParts {
            let n = star.len();
            let infinite = (1 as $bits) << n;
            let mut inside: $bits = 0;
            for (k, &c) in star.iter().enumerate() {
                if interior[c as usize] {
                    inside |= 1 << k;
                }
            }
            // Neighbours of each node through a facet through the vertex.
            let mut adj: [$bits; $n] = [0; $n];
            let mut hull: $bits = 0;
            for (k, a) in adjacent.iter().enumerate() {
                for &j in a {
                    if j == HULL {
                        hull |= 1 << k;
                    } else {
                        adj[k] |= 1 << j;
                    }
                }
            }
            let mut outside = !inside & (infinite - 1);
            if hull != 0 {
                // The infinite side touches every cell with a hull facet through the vertex.
                adj[n] = hull;
                for (k, a) in adj.iter_mut().enumerate().take(n) {
                    if hull >> k & 1 == 1 {
                        *a |= infinite;
                    }
                }
                outside |= infinite;
            }
            let pieces = |mut left: $bits| -> u32 {
                let kind = left;
                let mut count = 0;
                while left != 0 {
                    count += 1;
                    let mut frontier = left & left.wrapping_neg();
                    left &= !frontier;
                    while frontier != 0 {
                        let mut next = (0 as $bits);
                        let mut f = frontier;
                        while f != 0 {
                            let b = f.trailing_zeros() as usize;
                            f &= f - 1;
                            next |= adj[b];
                        }
                        frontier = next & left & kind;
                        left &= !frontier;
                    }
                }
                count
            };
            VertexParts {
                interior: pieces(inside),
                exterior: pieces(outside),
            }
        }
    };
}

parts_of_bits!(parts_of_64, u64, 64);
parts_of_bits!(parts_of_128, u128, 128);

/// [`parts_of`] by union-find, for stars of any size.
fn parts_of_large(
    star: &[u32],
    interior: &[bool],
    adjacent: &[[u32; 3]],
    parent: &mut Vec<u32>,
) -> VertexParts {
    let n = star.len();
    let mut parts = VertexParts::default();
    parent.clear();
    parent.extend(0..=n as u32);
    // The infinite side is one more node, exterior.
    let infinite = n as u32;
    let mut hull_seen = false;
    for &c in star {
        if interior[c as usize] {
            parts.interior += 1;
        } else {
            parts.exterior += 1;
        }
    }
    for (k, &c) in star.iter().enumerate() {
        let kind = interior[c as usize];
        for &a in &adjacent[k] {
            let other = if a == HULL {
                if !hull_seen {
                    hull_seen = true;
                    parts.exterior += 1;
                }
                if kind {
                    continue;
                }
                infinite
            } else {
                // Each facet once, from its lower place; only cells of one kind join.
                if (a as usize) < k || interior[star[a as usize] as usize] != kind {
                    continue;
                }
                a
            };
            let (ra, rb) = (find(parent, k as u32), find(parent, other));
            if ra != rb {
                parent[ra as usize] = rb;
                if kind {
                    parts.interior -= 1;
                } else {
                    parts.exterior -= 1;
                }
            }
        }
    }
    parts
}

/// The pieces of a star whose cells are all of one kind, without its adjacency: `None` if it
/// has both kinds. `on_hull` says whether the vertex is on the convex hull.
fn uniform_parts(
    star: &[u32],
    interior: &[bool],
    on_hull: impl FnOnce() -> bool,
) -> Option<VertexParts> {
    let inside = star.iter().filter(|&&c| interior[c as usize]).count();
    if inside == 0 {
        return Some(VertexParts {
            interior: 0,
            exterior: 1,
        });
    }
    if inside < star.len() {
        return None;
    }
    Some(VertexParts {
        interior: 1,
        exterior: u32::from(on_hull()),
    })
}

/// Whether `v` is on a hull facet, read off its star.
fn star_on_hull(t: &Triangulation, star: &[u32], v: u32) -> bool {
    star.iter().any(|&c| {
        let c = c as usize;
        (0..4).any(|i| t.cells[c][i] != v && t.neighbors[c][i] == NO_CELL)
    })
}

/// Reusable buffers for [`vertex_parts`].
#[derive(Debug, Default, Clone)]
pub struct StarScratch {
    adjacent: Vec<[u32; 3]>,
    parent: Vec<u32>,
}

/// The interior and exterior pieces of the star of `v` at `interior`.
pub fn vertex_parts(
    t: &Triangulation,
    complex: &Complex,
    interior: &[bool],
    v: u32,
    scratch: &mut StarScratch,
) -> VertexParts {
    let star = complex.star(v);
    if let Some(p) = uniform_parts(star, interior, || star_on_hull(t, star, v)) {
        return p;
    }
    scratch.adjacent.clear();
    star_adjacency(t, star, v, &mut scratch.adjacent);
    parts_of(star, interior, &scratch.adjacent, &mut scratch.parent)
}

/// [`vertex_parts`] for many calls on the same triangulation: each star's adjacency is worked
/// out once, when first needed, and kept, so a repeated test reads only the star, its adjacency
/// and the interior flags.
#[derive(Debug, Clone)]
pub struct LocalStars {
    /// Where each vertex's adjacency starts in `adjacent` (`u32::MAX`: not yet worked out).
    start: Vec<u32>,
    adjacent: Vec<[u32; 3]>,
    /// Whether each vertex is on the convex hull.
    on_hull: Vec<bool>,
    parent: Vec<u32>,
}

impl LocalStars {
    pub fn new(t: &Triangulation) -> LocalStars {
        let mut on_hull = vec![false; t.num_vertices()];
        for (cell, nb) in t.cells.iter().zip(&t.neighbors) {
            for (i, &n) in nb.iter().enumerate() {
                if n == NO_CELL {
                    for (j, &v) in cell.iter().enumerate() {
                        if j != i {
                            on_hull[v as usize] = true;
                        }
                    }
                }
            }
        }
        LocalStars {
            start: vec![u32::MAX; t.num_vertices()],
            adjacent: Vec::new(),
            on_hull,
            parent: Vec::new(),
        }
    }

    /// The interior and exterior pieces of the star of `v` at `interior`.
    pub fn parts(
        &mut self,
        t: &Triangulation,
        complex: &Complex,
        interior: &[bool],
        v: u32,
    ) -> VertexParts {
        let star = complex.star(v);
        if let Some(p) = uniform_parts(star, interior, || self.on_hull[v as usize]) {
            return p;
        }
        let mut at = self.start[v as usize];
        if at == u32::MAX {
            at = self.adjacent.len() as u32;
            star_adjacency(t, star, v, &mut self.adjacent);
            self.start[v as usize] = at;
        }
        let adjacent = &self.adjacent[at as usize..at as usize + star.len()];
        parts_of(star, interior, adjacent, &mut self.parent)
    }

    /// [`LocalStars::parts`] of every vertex, in parallel, keeping the adjacency of every star
    /// that has both kinds of cells (the ones a repair will look at again).
    pub fn survey(
        &mut self,
        t: &Triangulation,
        complex: &Complex,
        interior: &[bool],
    ) -> Vec<VertexParts> {
        let this = &*self;
        let found: Vec<(VertexParts, Option<Vec<[u32; 3]>>)> = (0..t.num_vertices() as u32)
            .into_par_iter()
            .map_init(Vec::new, |parent, v| {
                let star = complex.star(v);
                if let Some(p) = uniform_parts(star, interior, || this.on_hull[v as usize]) {
                    return (p, None);
                }
                let at = this.start[v as usize];
                if at != u32::MAX {
                    let adjacent = &this.adjacent[at as usize..at as usize + star.len()];
                    return (parts_of(star, interior, adjacent, parent), None);
                }
                let mut adjacent = Vec::with_capacity(star.len());
                star_adjacency(t, star, v, &mut adjacent);
                (parts_of(star, interior, &adjacent, parent), Some(adjacent))
            })
            .collect();
        let mut parts = Vec::with_capacity(found.len());
        for (v, (p, adjacent)) in found.into_iter().enumerate() {
            if let Some(a) = adjacent {
                self.start[v] = self.adjacent.len() as u32;
                self.adjacent.extend_from_slice(&a);
            }
            parts.push(p);
        }
        parts
    }

    /// The exterior cells of the star of `v` that share a facet through `v` with an interior
    /// one, into `out`; every cell of the star if none is interior.
    pub fn frontier(
        &mut self,
        t: &Triangulation,
        complex: &Complex,
        interior: &[bool],
        v: u32,
        out: &mut Vec<u32>,
    ) {
        let star = complex.star(v);
        if !star.iter().any(|&c| interior[c as usize]) {
            out.extend_from_slice(star);
            return;
        }
        let mut at = self.start[v as usize];
        if at == u32::MAX {
            at = self.adjacent.len() as u32;
            star_adjacency(t, star, v, &mut self.adjacent);
            self.start[v as usize] = at;
        }
        let adjacent = &self.adjacent[at as usize..at as usize + star.len()];
        for (k, &c) in star.iter().enumerate() {
            if !interior[c as usize]
                && adjacent[k]
                    .iter()
                    .any(|&a| a != HULL && interior[star[a as usize] as usize])
            {
                out.push(c);
            }
        }
    }
}

/// Union-find root with path halving.
fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let p = parent[parent[x as usize] as usize];
        parent[x as usize] = p;
        x = p;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::manifold::{vertex_fans, FanScratch};
    use crate::synthetic::SplitMix64;
    use crate::triangulation::fixtures::{bowtie, two_tets};
    use crate::triangulation::{RustTriangulator, Triangulator};

    fn parts_at(t: &Triangulation, interior: &[bool], v: u32) -> VertexParts {
        let k = Complex::new(t);
        let p = vertex_parts(t, &k, interior, v, &mut StarScratch::default());
        assert_eq!(LocalStars::new(t).parts(t, &k, interior, v), p);
        p
    }

    #[test]
    fn two_glued_tets_have_manifold_stars() {
        let t = two_tets([1.0, 1.0]);
        let k = Complex::new(&t);
        for interior in [[true, true], [true, false], [false, true]] {
            let mut stars = LocalStars::new(&t);
            for v in 0..t.num_vertices() as u32 {
                let p = stars.parts(&t, &k, &interior, v);
                let covered = k.star(v).iter().any(|&c| interior[c as usize]);
                assert_eq!(p.is_manifold(), covered, "{interior:?} {v} {p:?}");
                assert!(p.exterior <= 1);
            }
        }
    }

    /// (The bowtie's apex star is not connected through its facets, as no real triangulation's
    /// is, so only mixed sets are asked of it: a star of one kind is taken as one piece.)
    #[test]
    fn bowtie_apex_with_one_cell_in() {
        let t = bowtie();
        let p = parts_at(&t, &[true, false], 0);
        assert_eq!(
            p,
            VertexParts {
                interior: 1,
                exterior: 1
            }
        );
        assert_eq!(parts_at(&t, &[false, false], 0).interior, 0);
    }

    /// On random clouds and random interior sets the vertex test agrees with the fan count of
    /// the full manifold test, and `set` keeps the copy of the flags in step.
    #[test]
    fn vertex_test_agrees_with_fans_on_random_sets() {
        let mut rng = SplitMix64(7);
        let points: Vec<glam::DVec3> = (0..300)
            .map(|_| glam::DVec3::new(rng.unit(), rng.unit(), rng.unit()))
            .collect();
        let t = RustTriangulator.triangulate(&points).unwrap();
        let k = Complex::new(&t);
        let mut scratch = FanScratch::default();
        for density in [0.3, 0.6, 0.9] {
            let interior: Vec<bool> = (0..t.num_cells()).map(|_| rng.unit() < density).collect();
            // Worked out once at another interior set, the cached adjacency still serves.
            let mut stars = LocalStars::new(&t);
            for v in 0..t.num_vertices() as u32 {
                stars.parts(&t, &k, &vec![density < 0.5; t.num_cells()], v);
            }
            let mut pinched = 0;
            for v in 0..t.num_vertices() as u32 {
                let p = stars.parts(&t, &k, &interior, v);
                assert_eq!(
                    p,
                    vertex_parts(&t, &k, &interior, v, &mut StarScratch::default())
                );
                let fans = vertex_fans(&t, &k, &interior, v, &mut scratch);
                let covered = k.star(v).iter().any(|&c| interior[c as usize]);
                // Boundary faces on each edge at v.
                let mut on_edge = std::collections::HashMap::<u32, u32>::new();
                for &c in k.star(v) {
                    let c = c as usize;
                    if !interior[c] {
                        continue;
                    }
                    for i in 0..4 {
                        let w = t.cells[c][i];
                        let n = t.neighbors[c][i];
                        if w == v || (n != NO_CELL && interior[n as usize]) {
                            continue;
                        }
                        for (j, &x) in t.cells[c].iter().enumerate() {
                            if j != i && x != v {
                                *on_edge.entry(x).or_default() += 1;
                            }
                        }
                    }
                }
                let edges_ok = on_edge.values().all(|&n| n <= 2);
                // One interior piece and at most one exterior piece: covered, one fan at most,
                // and no edge at v on more than two faces.
                assert_eq!(
                    p.is_manifold(),
                    covered && fans <= 1 && edges_ok,
                    "density {density}, vertex {v}: {p:?}, {fans} fans"
                );
                assert_eq!(p.interior == 0, !covered);
                pinched += usize::from(!p.is_manifold() && covered);
                // The three ways of counting pieces agree wherever they apply.
                let star = k.star(v);
                let mut adjacent = Vec::new();
                star_adjacency(&t, star, v, &mut adjacent);
                let large = parts_of_large(star, &interior, &adjacent, &mut Vec::new());
                assert_eq!(parts_of_128(star, &interior, &adjacent), large);
                if star.len() < 64 {
                    assert_eq!(parts_of_64(star, &interior, &adjacent), large);
                }
            }
            // The sets are random enough to exercise the failing side too.
            assert!(pinched > 0, "density {density}");
        }
    }
}
