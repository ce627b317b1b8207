//! The combinatorial index over a triangulation that the later stages share: the star (incident
//! cells) of every vertex, in CSR form, built in O(cells). Facets need no ids: a boundary face is
//! found from its interior cell, and each facet is enumerated once from its lower-id cell. Edges
//! need no ids either: the full manifold test groups the boundary's edges by [`edge_key`].

use super::Triangulation;

/// CGAL's `vertex_triple_index`: the vertices of facet `i` of a cell, ordered so that the facet
/// faces into the cell (its normal by the right-hand rule points to vertex `i`).
const FACET_INWARD: [[usize; 3]; 4] = [[1, 3, 2], [0, 2, 3], [0, 3, 1], [0, 1, 2]];

/// The vertices of facet `i` of `cell`, oriented to face away from the cell: seen from outside the
/// cell they run counter-clockwise.
#[inline]
pub fn outward_facet(cell: &[u32; 4], i: usize) -> [u32; 3] {
    let t = FACET_INWARD[i];
    [cell[t[0]], cell[t[2]], cell[t[1]]]
}

/// The vertex stars of a [`Triangulation`].
#[derive(Debug, Clone, Default)]
pub struct Complex {
    /// CSR offsets into `star_cells`, one per vertex plus one.
    pub star_offsets: Vec<u32>,
    /// The cells incident to each vertex, ascending.
    pub star_cells: Vec<u32>,
}

impl Complex {
    /// Index `t`'s vertex stars.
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

        Complex {
            star_offsets,
            star_cells,
        }
    }

    /// The cells incident to vertex `v`.
    #[inline]
    pub fn star(&self, v: u32) -> &[u32] {
        let v = v as usize;
        &self.star_cells[self.star_offsets[v] as usize..self.star_offsets[v + 1] as usize]
    }
}

/// An undirected edge as one 64-bit key: the smaller vertex id in the high half.
#[inline]
pub fn edge_key(a: u32, b: u32) -> u64 {
    let (u, v) = if a < b { (a, b) } else { (b, a) };
    (u64::from(u) << 32) | u64::from(v)
}

/// The two vertex ids of an [`edge_key`], smaller first.
#[inline]
pub fn edge_ends(key: u64) -> [u32; 2] {
    [(key >> 32) as u32, key as u32]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::triangulation::fixtures::two_tets;

    #[test]
    fn stars_of_two_glued_tets_and_edge_keys() {
        let t = two_tets([1.0, 1.0]);
        let k = Complex::new(&t);
        assert_eq!(k.star(1), &[0, 1]);
        assert_eq!(k.star(4), &[1]);
        assert_eq!(k.star(0), &[0]);
        assert_eq!(edge_key(3, 1), edge_key(1, 3));
        assert_ne!(edge_key(1, 3), edge_key(1, 4));
        assert_eq!(edge_ends(edge_key(7, 2)), [2, 7]);
        let mut keys: Vec<u64> = (0..100u32)
            .flat_map(|a| (a + 1..100).map(move |b| edge_key(b, a)))
            .collect();
        keys.sort_unstable();
        keys.dedup();
        assert_eq!(keys.len(), 4950);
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
