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

use super::boundary_links;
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

/// [`VertexParts::is_manifold`] at `v`, read off the boundary faces through `v` instead of the
/// star's pieces: `v` is covered, and those faces form one disk around it (their link edges one
/// simple cycle; none at all when every cell around `v` is interior and `v` is inside the hull).
/// No adjacency is worked out, so this is the cheaper test for a vertex looked at once or twice;
/// [`LocalStars`] pays off for one looked at many times. `links` is scratch.
pub fn boundary_disk_at(
    t: &Triangulation,
    complex: &Complex,
    interior: &[bool],
    v: u32,
    links: &mut Vec<[u32; 2]>,
) -> bool {
    let star = complex.star(v);
    // One kind only: uncovered, or (as for every cell around a vertex of a real triangulation,
    // connected through its facets) one interior piece, the infinite side the only exterior one.
    let inside = star.iter().filter(|&&c| interior[c as usize]).count();
    if inside == 0 || inside == star.len() {
        return inside > 0;
    }
    boundary_links(t, complex, interior, v, links);
    // Both kinds meet at some facet through v, so there is a boundary face.
    !links.is_empty() && one_cycle(links)
}

/// Whether the edges `links` (at least one) form one simple cycle: walked from the first edge,
/// every node met has exactly one other edge, and the walk closes after using them all.
fn one_cycle(links: &[[u32; 2]]) -> bool {
    let m = links.len();
    let start = links[0][0];
    let (mut node, mut edge, mut walked) = (links[0][1], 0usize, 1usize);
    loop {
        let mut next = None;
        for (e, l) in links.iter().enumerate() {
            if e != edge && (l[0] == node || l[1] == node) {
                if next.is_some() {
                    return false; // three or more boundary faces on the edge to `node`
                }
                next = Some(e);
            }
        }
        let Some(e) = next else {
            return false; // an open edge
        };
        if node == start {
            return e == 0 && walked == m;
        }
        if walked == m {
            return false;
        }
        let l = links[e];
        node = if l[0] == node { l[1] } else { l[0] };
        edge = e;
        walked += 1;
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

/// A set of places in a star (its cells, then the infinite side) as the bits of an unsigned
/// integer: `u64` for stars of fewer than 64 cells, `u128` for fewer than 128.
trait Mask:
    Copy
    + Eq
    + std::ops::BitAnd<Output = Self>
    + std::ops::BitOr<Output = Self>
    + std::ops::BitOrAssign
    + std::ops::BitAndAssign
    + std::ops::Not<Output = Self>
{
    const BITS: usize;
    const ZERO: Self;
    fn bit(k: usize) -> Self;
    /// The lowest set bit alone.
    fn lowest(self) -> Self;
    /// Clear the lowest set bit and return its place.
    fn pop_lowest(&mut self) -> usize;
    /// The `n` lowest bits (`n < BITS`).
    fn low(n: usize) -> Self;
}

macro_rules! impl_mask {
    ($t:ty) => {
        impl Mask for $t {
            const BITS: usize = <$t>::BITS as usize;
            const ZERO: Self = 0;
            fn bit(k: usize) -> Self {
                1 << k
            }
            fn lowest(self) -> Self {
                self & self.wrapping_neg()
            }
            fn pop_lowest(&mut self) -> usize {
                let b = self.trailing_zeros() as usize;
                *self &= *self - 1;
                b
            }
            fn low(n: usize) -> Self {
                (1 << n) - 1
            }
        }
    };
}
impl_mask!(u64);
impl_mask!(u128);

/// For the star of `v` (ascending cell ids, fewer than `M::BITS` cells), the neighbours through
/// the facets through `v` of each cell as a mask over the star's places, the infinite side as
/// place `n`, and then the infinite side's own mask: `n + 1` masks appended to `out`.
fn star_masks<M: Mask>(t: &Triangulation, star: &[u32], v: u32, out: &mut Vec<M>) {
    let n = star.len();
    debug_assert!(n < M::BITS);
    let base = out.len();
    out.resize(base + n + 1, M::ZERO);
    for (k, &c) in star.iter().enumerate() {
        let c = c as usize;
        for (i, &w) in t.cells[c].iter().enumerate() {
            if w == v {
                continue;
            }
            // The cell across a facet through v has v too, so it is in the star.
            let across = t.neighbors[c][i];
            let j = if across == NO_CELL {
                n
            } else {
                star.binary_search(&across).unwrap_or(n)
            };
            out[base + k] |= M::bit(j);
            if j == n {
                out[base + n] |= M::bit(k);
            }
        }
    }
}

/// The places of the star's interior cells.
fn inside_mask<M: Mask>(star: &[u32], interior: &[bool]) -> M {
    let mut inside = M::ZERO;
    for (k, &c) in star.iter().enumerate() {
        if interior[c as usize] {
            inside |= M::bit(k);
        }
    }
    inside
}

/// The pieces of a star from its [`star_masks`] and its cells' interior flags.
fn parts_from_masks<M: Mask>(star: &[u32], interior: &[bool], masks: &[M]) -> VertexParts {
    let n = star.len();
    let inside: M = inside_mask(star, interior);
    let mut outside = !inside & M::low(n);
    if masks[n] != M::ZERO {
        outside |= M::bit(n);
    }
    VertexParts {
        interior: pieces(masks, inside),
        exterior: pieces(masks, outside),
    }
}

/// The connected pieces of the places in `kind`, joined through `adj`, each grown by a
/// breadth-first search over masks.
fn pieces<M: Mask>(adj: &[M], kind: M) -> u32 {
    let mut left = kind;
    let mut count = 0;
    while left != M::ZERO {
        count += 1;
        let mut frontier = left.lowest();
        left &= !frontier;
        while frontier != M::ZERO {
            let mut next = M::ZERO;
            let mut f = frontier;
            while f != M::ZERO {
                next |= adj[f.pop_lowest()];
            }
            frontier = next & left;
            left &= !frontier;
        }
    }
    count
}

/// The exterior cells of a star that share a facet through the vertex with an interior one,
/// from its [`star_masks`], into `out`.
fn frontier_from_masks<M: Mask>(star: &[u32], interior: &[bool], masks: &[M], out: &mut Vec<u32>) {
    let inside: M = inside_mask(star, interior);
    // (The infinite side's place is never in `inside`.)
    let mut outside = !inside & M::low(star.len());
    while outside != M::ZERO {
        let k = outside.pop_lowest();
        if masks[k] & inside != M::ZERO {
            out.push(star[k]);
        }
    }
}

/// The exterior cells of a star that share a facet through the vertex with an interior one,
/// from its [`star_adjacency`], into `out`.
fn frontier_from_places(
    star: &[u32],
    interior: &[bool],
    adjacent: &[[u32; 3]],
    out: &mut Vec<u32>,
) {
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

/// The pieces of a star by union-find over its places, for stars of any size.
fn parts_by_union_find(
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

/// The interior and exterior pieces of the star of `v` at `interior`, by union-find over the
/// star's places (the slow, plain way; [`LocalStars`] is the fast one, and tests hold the two
/// to each other).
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
    parts_by_union_find(star, interior, &scratch.adjacent, &mut scratch.parent)
}

/// [`vertex_parts`] for many calls on the same triangulation: each star's adjacency is worked
/// out once, when first needed, and kept (as bit masks for stars of fewer than 128 cells, as
/// places for larger ones), so a repeated test reads only the star, its adjacency and the
/// interior flags.
#[derive(Debug, Clone)]
pub struct LocalStars {
    /// Where each vertex's adjacency starts in the store for its star's size (`u32::MAX`: not
    /// yet worked out).
    start: Vec<u32>,
    masks64: Vec<u64>,
    masks128: Vec<u128>,
    adjacent: Vec<[u32; 3]>,
    /// Whether each vertex is on the convex hull.
    on_hull: Vec<bool>,
    parent: Vec<u32>,
}

/// A star's adjacency, in the form its size calls for.
enum Adjacency<S64, S128, SP> {
    M64(S64),
    M128(S128),
    Places(SP),
}

/// Borrowed from [`LocalStars`].
type Kept<'s> = Adjacency<&'s [u64], &'s [u128], &'s [[u32; 3]]>;
/// Worked out by the parallel survey, to be kept.
type Found = Adjacency<Vec<u64>, Vec<u128>, Vec<[u32; 3]>>;

impl Found {
    fn work_out(t: &Triangulation, star: &[u32], v: u32) -> Found {
        let n = star.len();
        if n < 64 {
            let mut m = Vec::with_capacity(n + 1);
            star_masks(t, star, v, &mut m);
            Adjacency::M64(m)
        } else if n < 128 {
            let mut m = Vec::with_capacity(n + 1);
            star_masks(t, star, v, &mut m);
            Adjacency::M128(m)
        } else {
            let mut a = Vec::with_capacity(n);
            star_adjacency(t, star, v, &mut a);
            Adjacency::Places(a)
        }
    }

    fn kept(&self) -> Kept<'_> {
        match self {
            Adjacency::M64(m) => Adjacency::M64(m),
            Adjacency::M128(m) => Adjacency::M128(m),
            Adjacency::Places(a) => Adjacency::Places(a),
        }
    }
}

impl Kept<'_> {
    fn parts(&self, star: &[u32], interior: &[bool], parent: &mut Vec<u32>) -> VertexParts {
        match self {
            Adjacency::M64(m) => parts_from_masks(star, interior, m),
            Adjacency::M128(m) => parts_from_masks(star, interior, m),
            Adjacency::Places(a) => parts_by_union_find(star, interior, a, parent),
        }
    }

    fn frontier(&self, star: &[u32], interior: &[bool], out: &mut Vec<u32>) {
        match self {
            Adjacency::M64(m) => frontier_from_masks(star, interior, m, out),
            Adjacency::M128(m) => frontier_from_masks(star, interior, m, out),
            Adjacency::Places(adjacent) => frontier_from_places(star, interior, adjacent, out),
        }
    }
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
            masks64: Vec::new(),
            masks128: Vec::new(),
            adjacent: Vec::new(),
            on_hull,
            parent: Vec::new(),
        }
    }

    /// The adjacency of the star of `v` kept so far, if any.
    fn kept(&self, star: &[u32], v: u32) -> Option<Kept<'_>> {
        let at = self.start[v as usize];
        if at == u32::MAX {
            return None;
        }
        let (at, n) = (at as usize, star.len());
        Some(if n < 64 {
            Adjacency::M64(&self.masks64[at..=at + n])
        } else if n < 128 {
            Adjacency::M128(&self.masks128[at..=at + n])
        } else {
            Adjacency::Places(&self.adjacent[at..at + n])
        })
    }

    /// Keep a star's adjacency.
    fn keep(&mut self, v: u32, found: &Found) {
        let at = match found {
            Adjacency::M64(m) => {
                self.masks64.extend_from_slice(m);
                self.masks64.len() - m.len()
            }
            Adjacency::M128(m) => {
                self.masks128.extend_from_slice(m);
                self.masks128.len() - m.len()
            }
            Adjacency::Places(a) => {
                self.adjacent.extend_from_slice(a);
                self.adjacent.len() - a.len()
            }
        };
        self.start[v as usize] = at as u32;
    }

    /// The adjacency of the star of `v`, worked out and kept if it was not yet.
    fn adjacency(&mut self, t: &Triangulation, star: &[u32], v: u32) -> Kept<'_> {
        if self.start[v as usize] == u32::MAX {
            let found = Found::work_out(t, star, v);
            self.keep(v, &found);
        }
        self.kept(star, v).expect("kept just now")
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
        let mut parent = std::mem::take(&mut self.parent);
        // A kept adjacency answers for stars of one kind too (a real star is connected through
        // its facets), in the same pass; without one, such a star needs none.
        let p = match self.kept(star, v) {
            Some(kept) => kept.parts(star, interior, &mut parent),
            None => {
                uniform_parts(star, interior, || self.on_hull[v as usize]).unwrap_or_else(|| {
                    self.adjacency(t, star, v)
                        .parts(star, interior, &mut parent)
                })
            }
        };
        self.parent = parent;
        p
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
        let found: Vec<(VertexParts, Option<Found>)> = (0..t.num_vertices() as u32)
            .into_par_iter()
            .map_init(Vec::new, |parent, v| {
                let star = complex.star(v);
                if let Some(kept) = this.kept(star, v) {
                    return (kept.parts(star, interior, parent), None);
                }
                if let Some(p) = uniform_parts(star, interior, || this.on_hull[v as usize]) {
                    return (p, None);
                }
                let found = Found::work_out(t, star, v);
                (found.kept().parts(star, interior, parent), Some(found))
            })
            .collect();
        let mut parts = Vec::with_capacity(found.len());
        for (v, (p, adjacency)) in found.into_iter().enumerate() {
            if let Some(a) = adjacency {
                self.keep(v as u32, &a);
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
        self.adjacency(t, star, v).frontier(star, interior, out);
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
        let points = rng.unit_cube(300);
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
                assert_eq!(
                    boundary_disk_at(&t, &k, &interior, v, &mut Vec::new()),
                    p.is_manifold(),
                    "density {density}, vertex {v}: {p:?}"
                );
                pinched += usize::from(!p.is_manifold() && covered);
                // The three ways of counting pieces agree wherever they apply.
                let star = k.star(v);
                let mut adjacent = Vec::new();
                star_adjacency(&t, star, v, &mut adjacent);
                let plain = parts_by_union_find(star, &interior, &adjacent, &mut Vec::new());
                if star.len() < 128 {
                    let mut m128: Vec<u128> = Vec::new();
                    star_masks(&t, star, v, &mut m128);
                    assert_eq!(parts_from_masks(star, &interior, &m128), plain);
                }
                if star.len() < 64 {
                    let mut m64: Vec<u64> = Vec::new();
                    star_masks(&t, star, v, &mut m64);
                    assert_eq!(parts_from_masks(star, &interior, &m64), plain);
                }
                // The frontier read off the kept adjacency is the one read off the places.
                let mut frontier = Vec::new();
                stars.frontier(&t, &k, &interior, v, &mut frontier);
                let mut expected = Vec::new();
                if star.iter().any(|&c| interior[c as usize]) {
                    frontier_from_places(star, &interior, &adjacent, &mut expected);
                } else {
                    expected.extend_from_slice(star);
                }
                assert_eq!(frontier, expected, "vertex {v}");
            }
            // The sets are random enough to exercise the failing side too.
            assert!(pinched > 0, "density {density}");
        }
    }

    /// The centre of points on a sphere has a star of hundreds of cells: the union-find store,
    /// and the u128 masks of the middle-sized stars on the way, agree with the plain test.
    #[test]
    fn stars_of_every_size_agree_with_the_plain_test() {
        let mut rng = SplitMix64(11);
        let mut points = vec![glam::DVec3::ZERO];
        for n in [40usize, 90, 400] {
            points.truncate(1);
            for _ in 0..n {
                let p = glam::DVec3::new(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5);
                points.push(p.normalize());
            }
            let t = RustTriangulator.triangulate(&points).unwrap();
            let k = Complex::new(&t);
            let centre = t.vertex_of_point[0];
            let size = k.star(centre).len();
            assert!(size >= 2 * n - 4, "{n} points: star of {size}");
            let mut stars = LocalStars::new(&t);
            for density in [0.2, 0.5, 0.8] {
                let interior: Vec<bool> =
                    (0..t.num_cells()).map(|_| rng.unit() < density).collect();
                let plain = vertex_parts(&t, &k, &interior, centre, &mut StarScratch::default());
                assert_eq!(
                    stars.parts(&t, &k, &interior, centre),
                    plain,
                    "{n} {density}"
                );
                let mut frontier = Vec::new();
                stars.frontier(&t, &k, &interior, centre, &mut frontier);
                let star = k.star(centre);
                let mut adjacent = Vec::new();
                star_adjacency(&t, star, centre, &mut adjacent);
                let mut expected = Vec::new();
                frontier_from_places(star, &interior, &adjacent, &mut expected);
                assert_eq!(frontier, expected, "{n} {density}");
            }
        }
    }
}
