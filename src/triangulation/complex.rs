//! The combinatorial index over a triangulation that the later stages share: the star (incident
//! cells) of every vertex, in CSR form, built in O(cells). Facets need no ids: a boundary face is
//! found from its interior cell, and each facet is enumerated once from its lower-id cell. Edges
//! need no ids either: the full manifold test groups the boundary's edges by [`edge_key`].

use std::sync::atomic::{AtomicU32, Ordering};

use rayon::prelude::*;

use super::Triangulation;

/// Below this many cells [`Complex::new`] runs on one thread.
pub const PARALLEL_MIN_CELLS: usize = 1 << 16;
/// At most this many threads share [`Complex::new`] (each counts into an array per vertex).
const MAX_PARTS: usize = 8;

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
    /// Index `t`'s vertex stars, on all of rayon's threads from [`PARALLEL_MIN_CELLS`] cells.
    /// The result is the same for any thread count.
    pub fn new(t: &Triangulation) -> Complex {
        let parts = if t.cells.len() < PARALLEL_MIN_CELLS {
            1
        } else {
            rayon::current_num_threads().clamp(1, MAX_PARTS)
        };
        Self::in_parts(t, parts)
    }

    /// [`Complex::new`] split into `parts` (at least 1) pieces of work.
    fn in_parts(t: &Triangulation, parts: usize) -> Complex {
        let nc = t.cells.len();
        let nv = t.num_vertices();
        let parts = parts.max(1);

        // Star sizes, counted over `parts` slices of the cells at once.
        let chunk = nc.div_ceil(parts).max(1);
        let mut next: Vec<Vec<u32>> = t
            .cells
            .par_chunks(chunk)
            .map(|cells| {
                let mut count = vec![0u32; nv];
                for cell in cells {
                    for &v in cell {
                        count[v as usize] += 1;
                    }
                }
                count
            })
            .collect();
        // Each slice's counts become the slots where its cells go in each star: after those of
        // the slices before it, so every star ascends.
        let mut star_offsets = vec![0u32; nv + 1];
        let mut slot = 0u32;
        for v in 0..nv {
            star_offsets[v] = slot;
            for count in &mut next {
                let size = count[v];
                count[v] = slot;
                slot += size;
            }
        }
        star_offsets[nv] = slot;

        // Every slot is written once, by the slice that owns it (relaxed stores are plain ones).
        let star_cells: Vec<AtomicU32> = (0..slot).map(|_| AtomicU32::new(0)).collect();
        t.cells
            .par_chunks(chunk)
            .zip(next.par_iter_mut())
            .enumerate()
            .for_each(|(part, (cells, next))| {
                for (i, cell) in cells.iter().enumerate() {
                    let c = (part * chunk + i) as u32;
                    for &v in cell {
                        let s = &mut next[v as usize];
                        star_cells[*s as usize].store(c, Ordering::Relaxed);
                        *s += 1;
                    }
                }
            });
        let star_cells = star_cells.into_iter().map(AtomicU32::into_inner).collect();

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
    use crate::synthetic::SplitMix64;
    use crate::triangulation::fixtures::two_tets;
    use crate::triangulation::{RustTriangulator, Triangulator};

    /// The pieces of work only split the filling: any number of them gives the same stars, each
    /// ascending, and every cell is in the star of each of its vertices.
    #[test]
    fn stars_are_the_same_in_any_number_of_parts() {
        let mut rng = SplitMix64(7);
        let points = rng.unit_cube(400);
        let t = RustTriangulator.triangulate(&points).unwrap();
        let one = Complex::in_parts(&t, 1);
        for (c, cell) in t.cells.iter().enumerate() {
            for &v in cell {
                assert!(one.star(v).contains(&(c as u32)));
            }
        }
        for v in 0..t.num_vertices() as u32 {
            assert!(one.star(v).windows(2).all(|w| w[0] < w[1]));
        }
        assert_eq!(one.star_cells.len(), 4 * t.cells.len());
        for parts in [2, 3, 8, 1000] {
            let k = Complex::in_parts(&t, parts);
            assert_eq!(k.star_offsets, one.star_offsets, "{parts} parts");
            assert_eq!(k.star_cells, one.star_cells, "{parts} parts");
        }
    }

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
