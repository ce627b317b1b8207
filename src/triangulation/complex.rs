//! The combinatorial index over a triangulation that the later stages share: one id per edge, and
//! the star (incident cells) of every vertex. (Facets need no ids: a boundary face is found from
//! its interior cell, and each facet is enumerated once from its lower-id cell.)
//!
//! Built once per triangulation in O(cells) time and memory, with u32 ids and flat arrays, so the
//! classification, the boundary, the manifold test and the alpha sweep never hash a face or an edge.

use rayon::prelude::*;

use super::Triangulation;

/// CGAL's `vertex_triple_index`: the vertices of facet `i` of a cell, ordered so that the facet
/// faces into the cell (its normal by the right-hand rule points to vertex `i`).
const FACET_INWARD: [[usize; 3]; 4] = [[1, 3, 2], [0, 2, 3], [0, 3, 1], [0, 1, 2]];

/// The six edges of a cell as pairs of local vertex indices.
pub const CELL_EDGES: [[usize; 2]; 6] = [[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]];

/// The vertices of facet `i` of `cell`, oriented to face away from the cell: seen from outside the
/// cell they run counter-clockwise.
#[inline]
pub fn outward_facet(cell: &[u32; 4], i: usize) -> [u32; 3] {
    let t = FACET_INWARD[i];
    [cell[t[0]], cell[t[2]], cell[t[1]]]
}

/// Edge ids and vertex stars over a [`Triangulation`].
#[derive(Debug, Clone, Default)]
pub struct Complex {
    /// CSR offsets into `star_cells`, one per vertex plus one.
    pub star_offsets: Vec<u32>,
    /// The cells incident to each vertex, ascending.
    pub star_cells: Vec<u32>,
    /// CSR offsets into `edge_targets`, one per vertex plus one: the edge id of `(u, v)`, `u < v`, is
    /// `edge_offsets[u]` plus the position of `v` in `u`'s slice.
    pub edge_offsets: Vec<u32>,
    /// For every vertex `u`, its neighbours `v > u`, ascending.
    pub edge_targets: Vec<u32>,
}

impl Complex {
    /// Index `t`'s edges and vertex stars.
    pub fn new(t: &Triangulation) -> Complex {
        let nc = t.cells.len();
        let nv = t.num_vertices();

        let mut star_offsets = vec![0u32; nv + 1];
        for cell in &t.cells {
            for &v in cell {
                star_offsets[v as usize + 1] += 1;
            }
        }
        for v in 0..nv {
            star_offsets[v + 1] += star_offsets[v];
        }
        let mut fill = star_offsets.clone();
        let mut star_cells = vec![0u32; 4 * nc];
        for (c, cell) in t.cells.iter().enumerate() {
            for &v in cell {
                let slot = &mut fill[v as usize];
                star_cells[*slot as usize] = c as u32;
                *slot += 1;
            }
        }

        // Edges: each vertex's higher neighbours, sorted, in parallel over blocks of vertices.
        const BLOCK: usize = 4096;
        let blocks: Vec<(Vec<u32>, Vec<u32>)> = (0..nv.div_ceil(BLOCK))
            .into_par_iter()
            .map(|b| {
                let (lo, hi) = (b * BLOCK, ((b + 1) * BLOCK).min(nv));
                let mut counts = Vec::with_capacity(hi - lo);
                let mut targets = Vec::with_capacity(7 * (hi - lo));
                let mut scratch = Vec::new();
                for u in lo..hi {
                    scratch.clear();
                    let star = &star_cells[star_offsets[u] as usize..star_offsets[u + 1] as usize];
                    for &c in star {
                        for &w in &t.cells[c as usize] {
                            if w as usize > u {
                                scratch.push(w);
                            }
                        }
                    }
                    scratch.sort_unstable();
                    scratch.dedup();
                    targets.extend_from_slice(&scratch);
                    counts.push(scratch.len() as u32);
                }
                (counts, targets)
            })
            .collect();
        let total: usize = blocks.iter().map(|(_, t)| t.len()).sum();
        let mut edge_offsets = Vec::with_capacity(nv + 1);
        let mut edge_targets = Vec::with_capacity(total);
        edge_offsets.push(0u32);
        for (counts, targets) in blocks {
            for n in counts {
                let last = *edge_offsets.last().unwrap_or(&0);
                edge_offsets.push(last + n);
            }
            edge_targets.extend_from_slice(&targets);
        }

        Complex {
            star_offsets,
            star_cells,
            edge_offsets,
            edge_targets,
        }
    }

    /// Number of edges.
    pub fn num_edges(&self) -> usize {
        self.edge_targets.len()
    }

    /// The cells incident to vertex `v`.
    #[inline]
    pub fn star(&self, v: u32) -> &[u32] {
        let v = v as usize;
        &self.star_cells[self.star_offsets[v] as usize..self.star_offsets[v + 1] as usize]
    }

    /// The id of the edge between vertices `a` and `b`, if the triangulation has it.
    #[inline]
    pub fn edge_id(&self, a: u32, b: u32) -> Option<u32> {
        let (u, v) = if a < b { (a, b) } else { (b, a) };
        let lo = self.edge_offsets[u as usize] as usize;
        let hi = self.edge_offsets[u as usize + 1] as usize;
        self.edge_targets[lo..hi]
            .binary_search(&v)
            .ok()
            .map(|k| (lo + k) as u32)
    }

    /// The two endpoints of every edge id, smaller first (built on demand; O(edges)).
    pub fn edge_endpoints(&self) -> Vec<[u32; 2]> {
        let mut out = Vec::with_capacity(self.num_edges());
        for u in 0..self.edge_offsets.len().saturating_sub(1) {
            let (lo, hi) = (self.edge_offsets[u], self.edge_offsets[u + 1]);
            for k in lo..hi {
                out.push([u as u32, self.edge_targets[k as usize]]);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::triangulation::fixtures::two_tets;

    #[test]
    fn edges_and_stars_of_two_glued_tets() {
        let t = two_tets([1.0, 1.0]);
        let k = Complex::new(&t);
        // 5 vertices: edges 0-1,0-2,0-3,1-2,1-3,2-3,1-4,2-4,3-4
        assert_eq!(k.num_edges(), 9);
        assert!(k.edge_id(0, 4).is_none());
        assert_eq!(k.edge_id(3, 1), k.edge_id(1, 3));
        assert_eq!(k.star(1), &[0, 1]);
        assert_eq!(k.star(4), &[1]);
        let ends = k.edge_endpoints();
        for (e, [a, b]) in ends.iter().enumerate() {
            assert_eq!(k.edge_id(*a, *b), Some(e as u32));
        }
    }

    #[test]
    fn outward_facets_point_away_from_the_cell() {
        use glam::DVec3;
        // CGAL-positive: det[p1-p0, p2-p0, p3-p0] > 0.
        let p = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(0.0, 0.0, 1.0),
        ];
        assert!((p[1] - p[0]).cross(p[2] - p[0]).dot(p[3] - p[0]) > 0.0);
        let cell = [0u32, 1, 2, 3];
        let centroid = (p[0] + p[1] + p[2] + p[3]) / 4.0;
        for i in 0..4 {
            let [a, b, c] = outward_facet(&cell, i);
            assert!(!(a as usize == i || b as usize == i || c as usize == i));
            let (a, b, c) = (p[a as usize], p[b as usize], p[c as usize]);
            let normal = (b - a).cross(c - a);
            assert!(normal.dot(a - centroid) > 0.0, "facet {i} faces inward");
        }
    }
}
