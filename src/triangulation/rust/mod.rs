//! The pure-Rust backend ([`Backend::Rust`](super::Backend::Rust)): an incremental 3D Delaunay
//! triangulation that reproduces CGAL's `Delaunay_triangulation_3` exactly.
//!
//! - Exact predicates (`robust`'s adaptive orient3d and insphere) with CGAL's conventions, and
//!   CGAL's symbolic perturbation of the degenerate cases ([`predicates`](super::predicates)): the
//!   lifted points are perturbed by their lexicographic rank, so the triangulation is a function
//!   of the point set alone, equal to CGAL's for every input (compare with
//!   [`canonical_tets`](super::canonical_tets)).
//! - Duplicates merged as the CGAL shim does: one lexicographic sort, every duplicate mapped to
//!   the vertex of its first occurrence, `point_of_vertex` the smallest input index on a vertex.
//! - Insertion in BRIO order over a Hilbert curve ([`sort`]), point location by a visibility walk
//!   from the last new cell, Bowyer-Watson cavities ([`delaunay`]).
//! - Exported in the CGAL backend's canonical form: vertex `k` is the `k`-th distinct point in
//!   input order, each cell rotated by an even permutation to start at its smallest vertex and
//!   then the smallest of the rest, the cells sorted by vertex tuple. So the two backends return
//!   the same arrays, not only the same tetrahedra.
//! - Squared circumradii by [`squared_circumradii`](super::radius::squared_circumradii) from
//!   that canonical vertex order: CGAL's double formula for well-shaped cells, the exact value for
//!   nearly flat ones. The CGAL backend calls the same function on the same arrays, so the radii
//!   are the same bit for bit.

mod delaunay;
mod sort;

use std::cmp::Ordering;

use glam::DVec3;

use rayon::prelude::*;

use super::predicates::compare_xyz;
use super::radius::squared_circumradii;
use super::{Triangulation, TriangulationError, Triangulator, NO_CELL};
use delaunay::{Delaunay, LowerDimensional};

const BACKEND: &str = "rust";

/// The fewest cells (or buckets, times 8) one rayon job takes: a small tree's export runs on its
/// own thread, with no job split off to another.
const PAR_MIN_LEN: usize = 1 << 13;

/// The largest coordinate magnitude the exact predicates take without overflow (degree-5
/// products of differences stay below 2^1023).
const MAX_COORD: f64 = 1.606_938_044_258_990_3e60; // 2^200
/// The smallest non-zero coordinate magnitude they take without underflow (every product of five
/// differences is then a multiple of 2^-760).
const MIN_COORD: f64 = 7.888_609_052_210_118e-31; // 2^-100

/// The pure-Rust backend.
#[derive(Debug, Clone, Copy, Default)]
pub struct RustTriangulator;

impl Triangulator for RustTriangulator {
    fn name(&self) -> &'static str {
        BACKEND
    }

    fn triangulate(&self, points: &[DVec3]) -> Result<Triangulation, TriangulationError> {
        triangulate(points)
    }
}

fn backend_error(message: String) -> TriangulationError {
    TriangulationError::Backend {
        backend: BACKEND,
        message,
    }
}

fn triangulate(points: &[DVec3]) -> Result<Triangulation, TriangulationError> {
    check_input(points)?;
    let Distinct { first_of, lex } = distinct(points);
    let nv = lex.len();
    if nv < 4 {
        return Err(TriangulationError::TooFewPoints { distinct: nv });
    }
    let lex_pos: Vec<DVec3> = lex.iter().map(|&i| points[i as usize]).collect();
    // Vertex ids in insertion order; `rank[v]` is the vertex's lexicographic rank.
    let rank = sort::brio_order(&lex_pos);
    let pos: Vec<DVec3> = rank.iter().map(|&r| lex_pos[r as usize]).collect();
    drop(lex_pos);
    // The first input index on each vertex, by insertion-order vertex id.
    let point_of_insertion: Vec<u32> = rank.iter().map(|&r| lex[r as usize]).collect();
    drop(lex);

    let (mut dt, first) = Delaunay::new(pos, rank).map_err(|LowerDimensional(dimension)| {
        TriangulationError::lower_dimensional(i32::from(dimension), nv)
    })?;
    for v in 0..nv as u32 {
        if !first.contains(&v) {
            dt.insert(v).map_err(backend_error)?;
        }
    }
    let (cells, neighbors) = dt.into_finite_cells();

    // Canonical vertex ids, as the CGAL backend numbers them: the k-th first occurrence in input
    // order is vertex k (`first_of[i] <= i`, so it is renumbered before `i` is reached).
    let mut vertex_of_point = first_of;
    let mut point_of_vertex = Vec::with_capacity(nv);
    for i in 0..vertex_of_point.len() {
        let first = vertex_of_point[i] as usize;
        vertex_of_point[i] = if first == i {
            point_of_vertex.push(i as u32);
            (point_of_vertex.len() - 1) as u32
        } else {
            vertex_of_point[first]
        };
    }
    let canonical_id: Vec<u32> = point_of_insertion
        .iter()
        .map(|&i| vertex_of_point[i as usize])
        .collect();
    drop(point_of_insertion);
    let (cells, neighbors) = canonical_cells(cells, neighbors, &canonical_id);
    drop(canonical_id);

    let sq_circumradius = squared_circumradii(&cells, &point_of_vertex, points);
    Ok(Triangulation {
        vertex_of_point,
        point_of_vertex,
        cells,
        neighbors,
        sq_circumradius,
    })
}

/// The cells in the CGAL backend's canonical form (`extract_canonical` in `cpp/crownshape.cpp`):
/// vertices renamed by `canonical_id`, each cell's vertices (and neighbours with them) in
/// [`canonical_order`], the cells sorted by their vertex tuple and the neighbours renumbered.
fn canonical_cells(
    mut cells: Vec<[u32; 4]>,
    mut neighbors: Vec<[u32; 4]>,
    canonical_id: &[u32],
) -> (Vec<[u32; 4]>, Vec<[u32; 4]>) {
    cells
        .par_iter_mut()
        .zip(neighbors.par_iter_mut())
        .with_min_len(PAR_MIN_LEN)
        .for_each(|(v, nb)| {
            *v = v.map(|x| canonical_id[x as usize]);
            canonical_order(v, nb);
        });
    // A counting sort on the smallest vertex, then each bucket (six or seven cells on average)
    // sorted on the rest. order[new id] = old id.
    let nv = canonical_id.len();
    let mut start = vec![0u32; nv + 1];
    for v in &cells {
        start[v[0] as usize + 1] += 1;
    }
    for v in 0..nv {
        start[v + 1] += start[v];
    }
    let mut order = vec![0u32; cells.len()];
    {
        let mut next = start[..nv].to_vec();
        for (c, v) in cells.iter().enumerate() {
            order[next[v[0] as usize] as usize] = c as u32;
            next[v[0] as usize] += 1;
        }
    }
    let mut buckets: Vec<&mut [u32]> = Vec::with_capacity(nv);
    let mut rest = order.as_mut_slice();
    for v in 0..nv {
        let (bucket, tail) = rest.split_at_mut((start[v + 1] - start[v]) as usize);
        buckets.push(bucket);
        rest = tail;
    }
    buckets
        .par_iter_mut()
        .with_min_len(PAR_MIN_LEN / 8)
        .for_each(|b| b.sort_unstable_by_key(|&c| cells[c as usize]));
    drop(buckets);
    let mut new_id = vec![0u32; cells.len()];
    for (k, &c) in order.iter().enumerate() {
        new_id[c as usize] = k as u32;
    }
    let sorted_cells = order
        .par_iter()
        .with_min_len(PAR_MIN_LEN)
        .map(|&c| cells[c as usize])
        .collect();
    drop(cells);
    let sorted_neighbors = order
        .par_iter()
        .with_min_len(PAR_MIN_LEN)
        .map(|&c| {
            neighbors[c as usize].map(|n| {
                if n == NO_CELL {
                    NO_CELL
                } else {
                    new_id[n as usize]
                }
            })
        })
        .collect();
    (sorted_cells, sorted_neighbors)
}

/// The even permutation of a cell's vertices (and, with them, its neighbours) that puts the
/// smallest vertex id first and the smallest of the other three second: CGAL's export's
/// `canonical_order`. Even, so the cell stays positively oriented; unique, because the parity
/// fixes the last two places.
fn canonical_order(v: &mut [u32; 4], nb: &mut [u32; 4]) {
    // Double transpositions taking place m to the front.
    const TO_FRONT: [[usize; 4]; 4] = [[0, 1, 2, 3], [1, 0, 3, 2], [2, 3, 0, 1], [3, 2, 1, 0]];
    // 3-cycles of the last three places taking place 2 or 3 to place 1.
    const ROTATE: [[usize; 4]; 2] = [[0, 2, 3, 1], [0, 3, 1, 2]];
    let apply = |v: &mut [u32; 4], nb: &mut [u32; 4], p: [usize; 4]| {
        let (v0, nb0) = (*v, *nb);
        *v = p.map(|k| v0[k]);
        *nb = p.map(|k| nb0[k]);
    };
    let m = (0..4).min_by_key(|&k| v[k]).unwrap_or(0);
    apply(v, nb, TO_FRONT[m]);
    let m2 = (1..4).min_by_key(|&k| v[k]).unwrap_or(1);
    if m2 != 1 {
        apply(v, nb, ROTATE[m2 - 2]);
    }
}

/// Finite coordinates in the range where the predicates are exact, and u32 ids.
fn check_input(points: &[DVec3]) -> Result<(), TriangulationError> {
    if points.len() >= (u32::MAX - 2) as usize {
        return Err(backend_error(format!(
            "too many points for 32-bit indices: {}",
            points.len()
        )));
    }
    for (i, p) in points.iter().enumerate() {
        for x in p.to_array() {
            if !x.is_finite() {
                return Err(backend_error(format!(
                    "point {i} has a non-finite coordinate"
                )));
            }
            let a = x.abs();
            if a > MAX_COORD || (a != 0.0 && a < MIN_COORD) {
                return Err(backend_error(format!(
                    "point {i} has the coordinate {x:e}, outside the range of the exact \
                     predicates (0 or 2^-100 <= |x| <= 2^200)"
                )));
            }
        }
    }
    Ok(())
}

/// The distinct points: `lex` are the first occurrences in lexicographic order (CGAL's
/// perturbation order), `first_of[i]` the first occurrence of point `i`'s position.
struct Distinct {
    first_of: Vec<u32>,
    lex: Vec<u32>,
}

fn distinct(points: &[DVec3]) -> Distinct {
    let n = points.len();
    let mut order: Vec<u32> = (0..n as u32).collect();
    // Ties by index, so a run of equal points starts with its first occurrence.
    order.sort_unstable_by(|&a, &b| {
        compare_xyz(points[a as usize], points[b as usize]).then(a.cmp(&b))
    });
    let mut first_of = vec![0u32; n];
    let mut lex = Vec::with_capacity(n);
    for k in 0..n {
        let i = order[k];
        if k > 0
            && compare_xyz(points[order[k - 1] as usize], points[i as usize]) == Ordering::Equal
        {
            first_of[i as usize] = first_of[order[k - 1] as usize];
        } else {
            first_of[i as usize] = i;
            lex.push(i);
        }
    }
    Distinct { first_of, lex }
}

#[cfg(test)]
mod tests;
