//! The incremental Delaunay structure: Bowyer-Watson cavities under CGAL's perturbed predicates,
//! over flat arrays with u32 ids and an infinite vertex closing the hull.
//!
//! Cells are four vertex ids; [`INF`] is the infinite vertex. A finite cell is positively oriented
//! in CGAL's sense; an infinite cell is positive when its infinite vertex, replaced by a point
//! strictly beyond its hull facet, gives a positive tetrahedron. `nbr[c][i]` is the cell across the
//! facet opposite vertex `i`. Inserting a point finds one cell in conflict by a visibility walk
//! from the last new cell, grows the conflict region (the cavity) by a depth-first search, and
//! replaces it with the cone of its boundary facets from the new vertex: the new cell of boundary
//! facet `(c, i)` is `c` with vertex `i` replaced, which keeps the orientation. Freed cells go on a
//! free list; nothing is allocated per cell, and every scratch buffer is reused.

use glam::DVec3;

use crate::triangulation::predicates::{
    orientation, perturbed_side_of_circle, perturbed_side_of_sphere, Orientation, SphereSide,
};
use crate::triangulation::NO_CELL;

/// The infinite vertex.
pub const INF: u32 = u32::MAX;
/// `cells[c][0]` of a cell on the free list.
const FREE: u32 = u32::MAX - 1;

/// A facet of the cavity's boundary and the new cell it makes.
#[derive(Clone, Copy)]
struct Boundary {
    /// The new cell's vertices (the cavity cell's, with the new vertex at `at`).
    verts: [u32; 4],
    /// The index of the new vertex in `verts` (the facet's index in the cavity cell).
    at: u8,
    /// The cell outside the cavity across the facet, and the facet's index in it.
    outside: u32,
    mirror: u8,
}

/// The incremental triangulation.
pub struct Delaunay {
    /// Vertex positions and lexicographic ranks (the perturbation order), by vertex id.
    pos: Vec<DVec3>,
    rank: Vec<u32>,
    pub cells: Vec<[u32; 4]>,
    pub nbr: Vec<[u32; 4]>,
    /// Per cell: the stamp of the last cavity search that tested it.
    mark: Vec<u32>,
    free: Vec<u32>,
    stamp: u32,
    hint: u32,
    rng: u32,
    stack: Vec<u32>,
    cavity: Vec<u32>,
    boundary: Vec<Boundary>,
    edges: EdgeTable,
}

/// Why the first tetrahedron could not be found: the dimension the points span.
pub struct LowerDimensional(pub u8);

impl Delaunay {
    /// The triangulation of the first non-degenerate tetrahedron among `pos` (positions and ranks
    /// by vertex id, all distinct), or the dimension the points span. Returns the four vertices.
    pub fn new(pos: Vec<DVec3>, rank: Vec<u32>) -> Result<(Self, [u32; 4]), LowerDimensional> {
        let tet = first_tetrahedron(&pos)?;
        let n = pos.len();
        let mut dt = Delaunay {
            pos,
            rank,
            cells: Vec::with_capacity(n.saturating_mul(7) + 16),
            nbr: Vec::with_capacity(n.saturating_mul(7) + 16),
            mark: Vec::with_capacity(n.saturating_mul(7) + 16),
            free: Vec::new(),
            stamp: 2,
            hint: 0,
            rng: 0x9E37_79B9,
            stack: Vec::new(),
            cavity: Vec::new(),
            boundary: Vec::new(),
            edges: EdgeTable::default(),
        };
        let [a, b, c, d] = tet;
        dt.cells.push(tet);
        // Infinite cell i: the tetrahedron with vertex i replaced by INF and two others swapped.
        for i in 0..4 {
            let mut cell = [a, b, c, d];
            cell[i] = INF;
            cell.swap((i + 1) & 3, (i + 2) & 3);
            dt.cells.push(cell);
        }
        dt.nbr = vec![[NO_CELL; 4]; 5];
        dt.mark = vec![0; 5];
        for x in 0..5 {
            for i in 0..4 {
                let fx = sorted_facet(&dt.cells[x], i);
                for y in 0..5 {
                    if y == x {
                        continue;
                    }
                    for j in 0..4 {
                        if sorted_facet(&dt.cells[y], j) == fx {
                            dt.nbr[x][i] = y as u32;
                        }
                    }
                }
            }
        }
        Ok((dt, tet))
    }

    #[inline]
    fn p(&self, v: u32) -> DVec3 {
        self.pos[v as usize]
    }

    /// The positions of a finite cell's vertices (written out: `array::map` copies here).
    #[inline]
    fn corners(&self, cell: [u32; 4]) -> [DVec3; 4] {
        [
            self.p(cell[0]),
            self.p(cell[1]),
            self.p(cell[2]),
            self.p(cell[3]),
        ]
    }

    #[inline]
    fn next_rand(&mut self) -> u32 {
        // xorshift32: a stochastic walk cannot cycle.
        let mut x = self.rng;
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        self.rng = x;
        x
    }

    /// Whether `q` (of rank `q_rank`) is in conflict with cell `c` under CGAL's perturbed
    /// `side_of_sphere`: inside a finite cell's circumsphere, or strictly beyond an infinite cell's
    /// hull facet, or on its plane and inside its circumcircle.
    fn in_conflict(&self, c: u32, q: DVec3, q_rank: u32) -> bool {
        let cell = self.cells[c as usize];
        match cell.iter().position(|&v| v == INF) {
            None => {
                let p = self.corners(cell);
                let rank = || cell.map(|v| self.rank[v as usize]);
                perturbed_side_of_sphere(&p, rank, q, q_rank) == SphereSide::Inside
            }
            Some(k) => {
                let mut p = [q; 4];
                for (i, &v) in cell.iter().enumerate() {
                    if i != k {
                        p[i] = self.p(v);
                    }
                }
                match orientation(p[0], p[1], p[2], p[3]) {
                    Orientation::Positive => true,
                    Orientation::Negative => false,
                    Orientation::Zero => self.coplanar_conflict(c, k, q, q_rank),
                }
            }
        }
    }

    #[cold]
    fn coplanar_conflict(&self, c: u32, k: usize, q: DVec3, q_rank: u32) -> bool {
        let cell = self.cells[c as usize];
        let mut t = [DVec3::ZERO; 3];
        let mut r = [0; 3];
        let mut m = 0;
        for (i, &v) in cell.iter().enumerate() {
            if i != k {
                t[m] = self.p(v);
                r[m] = self.rank[v as usize];
                m += 1;
            }
        }
        // The finite cell across the hull facet has its fourth vertex off the facet's plane.
        let n = self.nbr[c as usize][k];
        let Some(apex) = self.cells[n as usize]
            .iter()
            .copied()
            .find(|v| !cell.contains(v))
        else {
            return false;
        };
        perturbed_side_of_circle(&t, &r, self.p(apex), q, q_rank) == SphereSide::Inside
    }

    /// A cell in conflict with `q`: the finite cell containing it, or the infinite cell whose hull
    /// facet it sees, by a stochastic visibility walk from the last new cell.
    fn locate(&mut self, q: DVec3, q_rank: u32) -> Option<u32> {
        let mut c = self.hint;
        if let Some(k) = self.cells[c as usize].iter().position(|&v| v == INF) {
            c = self.nbr[c as usize][k];
        }
        let mut prev = NO_CELL;
        // A visibility walk in a Delaunay triangulation cannot cycle; the cap only guards the
        // fallback below against a structure broken by a bug.
        let cap = 4 * self.cells.len() + 64;
        'walk: for _ in 0..cap {
            let cell = self.cells[c as usize];
            if cell.contains(&INF) {
                return Some(c);
            }
            let p = self.corners(cell);
            let start = self.next_rand() as usize;
            for j in 0..4 {
                let i = (start + j) & 3;
                let n = self.nbr[c as usize][i];
                if n == prev {
                    continue;
                }
                let mut r = p;
                r[i] = q;
                if orientation(r[0], r[1], r[2], r[3]) == Orientation::Negative {
                    prev = c;
                    c = n;
                    continue 'walk;
                }
            }
            return Some(c);
        }
        (0..self.cells.len() as u32)
            .find(|&c| self.cells[c as usize][0] != FREE && self.in_conflict(c, q, q_rank))
    }

    /// Inserts vertex `v` (not yet in the triangulation, at a position distinct from every vertex).
    pub fn insert(&mut self, v: u32) -> Result<(), String> {
        let q = self.p(v);
        let q_rank = self.rank[v as usize];
        let start = self
            .locate(q, q_rank)
            .ok_or_else(|| format!("no cell is in conflict with vertex {v}"))?;
        if self.stamp >= u32::MAX - 2 {
            self.mark.fill(0);
            self.stamp = 2;
        }
        let (inside, outside) = (self.stamp, self.stamp + 1);
        self.stamp += 2;

        self.stack.clear();
        self.cavity.clear();
        self.boundary.clear();
        self.mark[start as usize] = inside;
        self.stack.push(start);
        self.cavity.push(start);
        while let Some(c) = self.stack.pop() {
            for i in 0..4 {
                let n = self.nbr[c as usize][i];
                let m = self.mark[n as usize];
                if m == inside {
                    continue;
                }
                if m != outside && self.in_conflict(n, q, q_rank) {
                    self.mark[n as usize] = inside;
                    self.stack.push(n);
                    self.cavity.push(n);
                    continue;
                }
                self.mark[n as usize] = outside;
                let Some(mirror) = self.nbr[n as usize].iter().position(|&x| x == c) else {
                    return Err(format!("cells {c} and {n} are not mutual neighbours"));
                };
                let mut verts = self.cells[c as usize];
                verts[i] = v;
                self.boundary.push(Boundary {
                    verts,
                    at: i as u8,
                    outside: n,
                    mirror: mirror as u8,
                });
            }
        }

        // New cells reuse the cavity's slots, then the free list, then grow the arrays.
        let nb = self.boundary.len();
        for &c in &self.cavity[nb.min(self.cavity.len())..] {
            self.cells[c as usize][0] = FREE;
            self.free.push(c);
        }
        self.edges.reset(nb);
        for k in 0..nb {
            let b = self.boundary[k];
            let id = if k < self.cavity.len() {
                self.cavity[k]
            } else if let Some(f) = self.free.pop() {
                f
            } else {
                let id = self.cells.len();
                if id >= NO_CELL as usize - 1 {
                    return Err(format!("more than {id} cells overflow 32-bit cell ids"));
                }
                self.cells.push([FREE; 4]);
                self.nbr.push([NO_CELL; 4]);
                self.mark.push(0);
                id as u32
            };
            let (at, out) = (b.at as usize, b.outside as usize);
            self.cells[id as usize] = b.verts;
            self.nbr[id as usize] = [NO_CELL; 4];
            self.nbr[id as usize][at] = b.outside;
            self.nbr[out][b.mirror as usize] = id;
            // The three facets through the new vertex: glue along their other two vertices.
            for (i, &[j, k]) in OTHER_TWO[at].iter().enumerate() {
                if i == at {
                    continue;
                }
                let (a, c) = (b.verts[j], b.verts[k]);
                if let Some((other, oi)) = self.edges.take_or_put(a, c, id, i as u8) {
                    self.nbr[id as usize][i] = other;
                    self.nbr[other as usize][oi as usize] = id;
                }
            }
            self.hint = id;
        }
        Ok(())
    }

    /// The finite cells, compacted in place and renumbered, with neighbour ids in the new numbering
    /// ([`NO_CELL`] across hull facets). Returns `(cells, neighbours)`.
    pub fn into_finite_cells(self) -> (Vec<[u32; 4]>, Vec<[u32; 4]>) {
        let Delaunay {
            mut cells,
            mut nbr,
            mark,
            ..
        } = self;
        drop(mark);
        let mut remap: Vec<u32> = Vec::with_capacity(cells.len());
        let mut next = 0u32;
        for cell in &cells {
            if cell[0] == FREE || cell.contains(&INF) {
                remap.push(NO_CELL);
            } else {
                remap.push(next);
                next += 1;
            }
        }
        let mut w = 0;
        for c in 0..cells.len() {
            if remap[c] == NO_CELL {
                continue;
            }
            cells[w] = cells[c];
            nbr[w] = nbr[c].map(|n| remap[n as usize]);
            w += 1;
        }
        cells.truncate(w);
        nbr.truncate(w);
        cells.shrink_to_fit();
        nbr.shrink_to_fit();
        (cells, nbr)
    }
}

/// `OTHER_TWO[a][b]`: the two places of a cell other than `a` and `b` (`a != b`), in order.
const OTHER_TWO: [[[usize; 2]; 4]; 4] = {
    let mut t = [[[0; 2]; 4]; 4];
    let mut a = 0;
    while a < 4 {
        let mut b = 0;
        while b < 4 {
            let mut m = 0;
            let mut j = 0;
            while j < 4 {
                if j != a && j != b && m < 2 {
                    t[a][b][m] = j;
                    m += 1;
                }
                j += 1;
            }
            b += 1;
        }
        a += 1;
    }
    t
};

/// The facet of `cell` opposite `i`, sorted.
fn sorted_facet(cell: &[u32; 4], i: usize) -> [u32; 3] {
    let mut f = [0; 3];
    let mut m = 0;
    for (j, &v) in cell.iter().enumerate() {
        if j != i {
            f[m] = v;
            m += 1;
        }
    }
    f.sort_unstable();
    f
}

/// The first four affinely independent vertices (in id order for each role), positively
/// oriented, or the dimension spanned.
fn first_tetrahedron(pos: &[DVec3]) -> Result<[u32; 4], LowerDimensional> {
    if pos.len() < 2 {
        return Err(LowerDimensional(0));
    }
    let (a, b) = (pos[0], pos[1]);
    let Some(c) = (2..pos.len()).find(|&k| !collinear(a, b, pos[k])) else {
        return Err(LowerDimensional(1));
    };
    let mut d_orient = Orientation::Zero;
    let Some(d) = (2..pos.len()).find(|&k| {
        d_orient = orientation(a, b, pos[c], pos[k]);
        d_orient != Orientation::Zero
    }) else {
        return Err(LowerDimensional(2));
    };
    let (c, d) = (c as u32, d as u32);
    Ok(if d_orient == Orientation::Positive {
        [0, 1, c, d]
    } else {
        [1, 0, c, d]
    })
}

/// Exact collinearity: all three coordinate projections are collinear.
fn collinear(a: DVec3, b: DVec3, c: DVec3) -> bool {
    use crate::triangulation::predicates::coplanar_orientation;
    coplanar_orientation(a, b, c) == Orientation::Zero
}

/// The edge table's last generation before its slots are cleared: a slot packs its generation
/// and a facet index (two bits) into 32 bits.
const MAX_GENERATION: u32 = (1 << 30) - 1;

/// A small open-addressing table from an edge (two vertex ids) to the new cell facet waiting for
/// its twin, cleared in O(1) by a generation stamp.
#[derive(Default)]
struct EdgeTable {
    /// `(key, generation << 2 | facet, cell)`; a taken slot keeps its key, with [`NO_CELL`].
    slots: Vec<(u64, u32, u32)>,
    generation: u32,
    mask: usize,
}

impl EdgeTable {
    /// Prepares for the `facets` new cells of one cavity (3 facets each, 2 per edge).
    fn reset(&mut self, facets: usize) {
        let need = (facets * 4).next_power_of_two().max(64);
        if self.slots.len() < need || self.generation == MAX_GENERATION {
            self.slots = vec![(0, 0, 0); need];
            self.mask = need - 1;
            self.generation = 0;
        }
        self.generation += 1;
    }

    /// The facet already waiting on edge `e` (removing it), or `None` after storing `(cell, i)`.
    #[inline]
    fn take_or_put(&mut self, a: u32, b: u32, cell: u32, i: u8) -> Option<(u32, u8)> {
        let (a, b) = (a.min(b), a.max(b));
        let key = (u64::from(a) << 32) | u64::from(b);
        let mut h = (key.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 40) as usize & self.mask;
        loop {
            let slot = &mut self.slots[h];
            if slot.1 >> 2 != self.generation {
                *slot = (key, (self.generation << 2) | u32::from(i), cell);
                return None;
            }
            if slot.0 == key && slot.2 != NO_CELL {
                let found = (slot.2, (slot.1 & 3) as u8);
                // Leave a tombstone so later probes pass over it.
                slot.2 = NO_CELL;
                return Some(found);
            }
            h = (h + 1) & self.mask;
        }
    }
}
