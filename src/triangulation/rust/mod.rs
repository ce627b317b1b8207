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
//! - Squared circumradii by CGAL's own double formula (`squared_radiusC3`), so they agree with
//!   the CGAL backend's to the last bits or so (the cell's vertex order may differ).

mod delaunay;
mod sort;

use std::cmp::Ordering;

use glam::DVec3;

use super::predicates::compare_xyz;
use super::{Triangulation, TriangulationError, Triangulator};
use delaunay::{Delaunay, LowerDimensional, INF};

const BACKEND: &str = "rust";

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
    let mut vertex_of_rank = vec![0u32; nv];
    for (v, &r) in rank.iter().enumerate() {
        vertex_of_rank[r as usize] = v as u32;
    }
    let point_of_vertex: Vec<u32> = rank.iter().map(|&r| lex[r as usize]).collect();

    let (mut dt, first) = Delaunay::new(pos, rank).map_err(|LowerDimensional(dimension)| {
        TriangulationError::lower_dimensional(i32::from(dimension), nv)
    })?;
    for v in 0..nv as u32 {
        if !first.contains(&v) {
            dt.insert(v).map_err(backend_error)?;
        }
    }
    let (cells, neighbors) = dt.into_finite_cells();

    // vertex_of_point: the vertex of each point's first occurrence (reusing `first_of`).
    let mut vertex_of_point = first_of;
    {
        // lex[r] is the first input index of rank r: map it back to its vertex.
        let mut vertex_of_input = vec![INF; points.len()];
        for (r, &i) in lex.iter().enumerate() {
            vertex_of_input[i as usize] = vertex_of_rank[r];
        }
        for v in &mut vertex_of_point {
            *v = vertex_of_input[*v as usize];
        }
    }
    let sq_circumradius = cells
        .iter()
        .map(|c| squared_radius(c.map(|v| points[point_of_vertex[v as usize] as usize])))
        .collect();
    Ok(Triangulation {
        vertex_of_point,
        point_of_vertex,
        cells,
        neighbors,
        sq_circumradius,
    })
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

/// CGAL's `squared_radiusC3` in doubles (p translated to the origin, 3x3 determinants expanded as
/// CGAL's `determinant` does); +inf for a cell so flat that the determinant rounds to zero.
fn squared_radius([p, q, r, s]: [DVec3; 4]) -> f64 {
    let (qp, rp, sp) = (q - p, r - p, s - p);
    let (qp2, rp2, sp2) = (
        qp.length_squared(),
        rp.length_squared(),
        sp.length_squared(),
    );
    let num_x = det3([qp.y, qp.z, qp2], [rp.y, rp.z, rp2], [sp.y, sp.z, sp2]);
    let num_y = det3([qp.x, qp.z, qp2], [rp.x, rp.z, rp2], [sp.x, sp.z, sp2]);
    let num_z = det3([qp.x, qp.y, qp2], [rp.x, rp.y, rp2], [sp.x, sp.y, sp2]);
    let den = det3([qp.x, qp.y, qp.z], [rp.x, rp.y, rp.z], [sp.x, sp.y, sp.z]);
    let r = (num_x * num_x + num_y * num_y + num_z * num_z) / ((2.0 * den) * (2.0 * den));
    if r.is_nan() {
        f64::INFINITY
    } else {
        r
    }
}

/// CGAL's `determinant(a00, a01, a02, a10, ..., a22)` of the rows `a`, `b`, `c`.
#[inline]
fn det3(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    let m01 = a[0] * b[1] - b[0] * a[1];
    let m02 = a[0] * c[1] - c[0] * a[1];
    let m12 = b[0] * c[1] - c[0] * b[1];
    m01 * c[2] - m02 * b[2] + m12 * a[2]
}

#[cfg(test)]
mod tests;
