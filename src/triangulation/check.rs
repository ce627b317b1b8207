//! Invariant checks for a [`Triangulation`], used by every backend test: the structure must be a
//! consistent Delaunay triangulation of the points, with every input index accounted for.

use std::collections::{HashMap, HashSet};

use glam::DVec3;

use super::predicates::{
    compare_xyz, orientation, perturbed_side_of_circle, perturbed_side_of_sphere, side_of_sphere,
    Orientation, SphereSide,
};
use super::{Triangulation, NO_CELL};

/// Checks that `t` is a valid Delaunay triangulation of `points` (indexed by input index):
///
/// - array lengths agree and every id is in range;
/// - `vertex_of_point` and `point_of_vertex` agree: a point and its vertex's point are exactly
///   equal, `point_of_vertex[v]` is the first input index on `v`, and no two vertices coincide;
/// - every cell has four distinct vertices and is positively oriented in CGAL's sense, with a
///   non-negative squared circumradius (+inf allowed, see the [module docs](super)); every vertex
///   belongs to some cell;
/// - neighbours are symmetric: if `n = neighbors[c][i]` is not [`NO_CELL`] then `neighbors[n][j] == c`
///   for some `j`, and the two facets have the same three vertices;
/// - the triangulation is locally (hence globally) Delaunay: across every interior facet, the far
///   vertex is not strictly inside the cell's circumsphere (exact predicate), and it is outside
///   under CGAL's symbolic perturbation, as are the far vertices of coplanar hull facets for the
///   perturbed circumcircle: the triangulation is the unique perturbed one both backends build;
/// - the cells form a ball: `V - E + F - C == 1`.
///
/// The error names the first violation found.
pub fn check_invariants(t: &Triangulation, points: &[DVec3]) -> Result<(), InvariantViolation> {
    check_lengths(t, points)
        .and_then(|()| check_vertex_maps(t, points))
        .and_then(|()| check_cells(t, points))
        .and_then(|()| check_neighbours(t))
        .and_then(|()| check_delaunay(t, points))
        .and_then(|()| check_euler(t))
        .map_err(InvariantViolation)
}

/// The first invariant a triangulation breaks, in words naming the cell, vertex or point.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("triangulation invariant violated: {0}")]
pub struct InvariantViolation(pub String);

fn check_lengths(t: &Triangulation, points: &[DVec3]) -> Result<(), String> {
    if t.vertex_of_point.len() != points.len() {
        return Err(format!(
            "vertex_of_point has {} entries for {} points",
            t.vertex_of_point.len(),
            points.len()
        ));
    }
    let nc = t.cells.len();
    if t.neighbors.len() != nc || t.sq_circumradius.len() != nc {
        return Err(format!(
            "{nc} cells but {} neighbour rows and {} radii",
            t.neighbors.len(),
            t.sq_circumradius.len()
        ));
    }
    if nc >= NO_CELL as usize || t.num_vertices() >= u32::MAX as usize {
        return Err(format!(
            "{nc} cells or {} vertices overflow u32 ids",
            t.num_vertices()
        ));
    }
    Ok(())
}

/// Bit pattern of a position, with -0.0 and 0.0 identified (they are the same point).
fn position_key(p: DVec3) -> [u64; 3] {
    (p + DVec3::ZERO).to_array().map(f64::to_bits)
}

fn check_vertex_maps(t: &Triangulation, points: &[DVec3]) -> Result<(), String> {
    let nv = t.num_vertices();
    for (v, &p) in t.point_of_vertex.iter().enumerate() {
        if p as usize >= points.len() {
            return Err(format!("vertex {v} names point {p}, out of range"));
        }
    }
    let mut seen = vec![false; nv];
    for (p, &v) in t.vertex_of_point.iter().enumerate() {
        if v as usize >= nv {
            return Err(format!(
                "point {p} has vertex {v}, out of range ({nv} vertices)"
            ));
        }
        let first = t.point_of_vertex[v as usize];
        if points[first as usize] != points[p] {
            return Err(format!(
                "point {p} at {} has vertex {v}, whose point {first} is at {}",
                points[p], points[first as usize]
            ));
        }
        if !seen[v as usize] {
            seen[v as usize] = true;
            if first as usize != p {
                return Err(format!(
                    "vertex {v} names point {first}, but point {p} is its first occurrence"
                ));
            }
        }
    }
    if let Some(v) = seen.iter().position(|&s| !s) {
        return Err(format!("vertex {v} is the vertex of no input point"));
    }
    let mut at: HashMap<[u64; 3], usize> = HashMap::with_capacity(nv);
    for (v, &p) in t.point_of_vertex.iter().enumerate() {
        if let Some(w) = at.insert(position_key(points[p as usize]), v) {
            return Err(format!(
                "vertices {w} and {v} are at the same position {}",
                points[p as usize]
            ));
        }
    }
    Ok(())
}

fn check_cells(t: &Triangulation, points: &[DVec3]) -> Result<(), String> {
    let nv = t.num_vertices();
    let mut used = vec![false; nv];
    for (c, cell) in t.cells.iter().enumerate() {
        for (i, &v) in cell.iter().enumerate() {
            if v as usize >= nv {
                return Err(format!(
                    "cell {c} has vertex {v}, out of range ({nv} vertices)"
                ));
            }
            if cell[..i].contains(&v) {
                return Err(format!("cell {c} has vertex {v} twice: {cell:?}"));
            }
            used[v as usize] = true;
        }
        let [a, b, d, e] = cell.map(|v| t.position(points, v));
        let o = orientation(a, b, d, e);
        if o != Orientation::Positive {
            return Err(format!(
                "cell {c} {cell:?} is not positively oriented: {o:?}"
            ));
        }
        // +inf is allowed: a nearly flat cell's radius can overflow the kernel's construction.
        let r = t.sq_circumradius[c];
        if r.is_nan() || r < 0.0 {
            return Err(format!("cell {c} has squared circumradius {r}"));
        }
    }
    if let Some(v) = used.iter().position(|&u| !u) {
        return Err(format!("vertex {v} belongs to no cell"));
    }
    Ok(())
}

/// The facet of `cell` opposite its vertex `i`, as a sorted vertex triple.
fn facet(cell: &[u32; 4], i: usize) -> [u32; 3] {
    let mut f = [0; 3];
    let mut k = 0;
    for (j, &v) in cell.iter().enumerate() {
        if j != i {
            f[k] = v;
            k += 1;
        }
    }
    f.sort_unstable();
    f
}

fn check_neighbours(t: &Triangulation) -> Result<(), String> {
    let nc = t.num_cells();
    for (c, row) in t.neighbors.iter().enumerate() {
        for (i, &n) in row.iter().enumerate() {
            if n == NO_CELL {
                continue;
            }
            if n as usize >= nc || n as usize == c {
                return Err(format!(
                    "cell {c} has neighbour {n} across facet {i} ({nc} cells)"
                ));
            }
            let Some(j) = t.neighbors[n as usize]
                .iter()
                .position(|&m| m as usize == c)
            else {
                return Err(format!(
                    "cell {c} has neighbour {n} across facet {i}, but {n} does not have {c}"
                ));
            };
            let (fc, fnb) = (facet(&t.cells[c], i), facet(&t.cells[n as usize], j));
            if fc != fnb || t.cells[c].contains(&t.cells[n as usize][j]) {
                return Err(format!(
                    "cells {c} {:?} and {n} {:?} are neighbours across facets {i} and {j} \
                     with vertices {fc:?} and {fnb:?}",
                    t.cells[c], t.cells[n as usize]
                ));
            }
        }
    }
    Ok(())
}

/// Lexicographic ranks of the vertices (CGAL's perturbation order).
fn vertex_ranks(t: &Triangulation, points: &[DVec3]) -> Vec<u32> {
    let mut order: Vec<u32> = (0..t.num_vertices() as u32).collect();
    order.sort_unstable_by(|&a, &b| compare_xyz(t.position(points, a), t.position(points, b)));
    let mut rank = vec![0; order.len()];
    for (r, &v) in order.iter().enumerate() {
        rank[v as usize] = r as u32;
    }
    rank
}

/// Locally Delaunay under CGAL's perturbed predicates: across every interior facet the far vertex
/// is outside the cell's perturbed circumsphere (which never has a point on it), and across every
/// hull edge whose two hull facets are coplanar, the far vertex is outside the perturbed
/// circumcircle (CGAL's `coplanar_side_of_bounded_circle`). That fixes the triangulation uniquely.
fn check_delaunay(t: &Triangulation, points: &[DVec3]) -> Result<(), String> {
    let rank = vertex_ranks(t, points);
    for (c, row) in t.neighbors.iter().enumerate() {
        let cell = t.cells[c];
        let p = cell.map(|v| t.position(points, v));
        let r = cell.map(|v| rank[v as usize]);
        for (i, &n) in row.iter().enumerate() {
            if n == NO_CELL {
                continue;
            }
            // The vertex of n that is not on the shared facet (found by check_neighbours).
            let far = t.cells[n as usize]
                .iter()
                .copied()
                .find(|v| !cell.contains(v))
                .expect("neighbours share exactly one facet");
            let q = t.position(points, far);
            if side_of_sphere(p[0], p[1], p[2], p[3], q) == SphereSide::Inside {
                return Err(format!(
                    "not Delaunay: vertex {far} of cell {n} is inside the circumsphere of cell \
                     {c} {cell:?} (across its facet {i})"
                ));
            }
            if perturbed_side_of_sphere(&p, || r, q, rank[far as usize]) != SphereSide::Outside {
                return Err(format!(
                    "not Delaunay under CGAL's perturbation: vertex {far} of cell {n} is on the \
                     circumsphere of cell {c} {cell:?} (across its facet {i}) and inside it \
                     once perturbed"
                ));
            }
        }
    }
    // Hull facets by edge: the hull is a closed surface, so every edge has exactly two.
    let mut by_edge: HashMap<(u32, u32), Vec<(usize, usize)>> = HashMap::new();
    for (c, row) in t.neighbors.iter().enumerate() {
        for (i, &n) in row.iter().enumerate() {
            if n != NO_CELL {
                continue;
            }
            let f = facet(&t.cells[c], i);
            for (a, b) in [(f[0], f[1]), (f[0], f[2]), (f[1], f[2])] {
                by_edge.entry((a, b)).or_default().push((c, i));
            }
        }
    }
    for (edge, facets) in &by_edge {
        let &[(c, i), (d, j)] = facets.as_slice() else {
            return Err(format!(
                "hull edge {edge:?} is on {} hull facets, not 2",
                facets.len()
            ));
        };
        let fc = facet(&t.cells[c], i);
        let fd = facet(&t.cells[d], j);
        let Some(&far) = fd.iter().find(|v| !fc.contains(v)) else {
            return Err(format!("hull facets {fc:?} and {fd:?} coincide"));
        };
        let tri = fc.map(|v| t.position(points, v));
        let q = t.position(points, far);
        if orientation(tri[0], tri[1], tri[2], q) != Orientation::Zero {
            continue;
        }
        let apex = t.position(points, t.cells[c][i]);
        let r = fc.map(|v| rank[v as usize]);
        if perturbed_side_of_circle(&tri, &r, apex, q, rank[far as usize]) != SphereSide::Outside {
            return Err(format!(
                "not Delaunay on the hull: coplanar hull facets {fc:?} and {fd:?} share edge \
                 {edge:?}, and vertex {far} is inside the perturbed circumcircle of {fc:?}"
            ));
        }
    }
    Ok(())
}

fn check_euler(t: &Triangulation) -> Result<(), String> {
    let cells = t.num_cells() as i64;
    let hull = t
        .neighbors
        .iter()
        .flatten()
        .filter(|&&n| n == NO_CELL)
        .count() as i64;
    let facets = (4 * cells + hull) / 2;
    let mut edges: HashSet<(u32, u32)> = HashSet::with_capacity(t.num_cells() * 2);
    for cell in &t.cells {
        for i in 0..4 {
            for j in i + 1..4 {
                let (a, b) = (cell[i].min(cell[j]), cell[i].max(cell[j]));
                edges.insert((a, b));
            }
        }
    }
    let chi = t.num_vertices() as i64 - edges.len() as i64 + facets - cells;
    if chi != 1 {
        return Err(format!(
            "V - E + F - C = {} - {} + {facets} - {cells} = {chi}, not 1: the cells are not a ball",
            t.num_vertices(),
            edges.len()
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_tet() -> (Triangulation, Vec<DVec3>) {
        let points = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
        let t = Triangulation {
            vertex_of_point: vec![0, 1, 2, 3],
            point_of_vertex: vec![0, 1, 2, 3],
            cells: vec![[0, 1, 2, 3]],
            neighbors: vec![[NO_CELL; 4]],
            sq_circumradius: vec![0.75],
        };
        (t, points)
    }

    /// Two tetrahedra glued along {0, 1, 2}: apexes Z and -Z.
    fn two_tets() -> (Triangulation, Vec<DVec3>) {
        let points = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z, -DVec3::Z];
        let t = Triangulation {
            vertex_of_point: vec![0, 1, 2, 3, 4],
            point_of_vertex: vec![0, 1, 2, 3, 4],
            // (0, 2, 1, 4) is positive: det(Y, X, -Z) = 1.
            cells: vec![[0, 1, 2, 3], [0, 2, 1, 4]],
            neighbors: vec![
                [NO_CELL, NO_CELL, NO_CELL, 1],
                [NO_CELL, NO_CELL, NO_CELL, 0],
            ],
            sq_circumradius: vec![0.75, 0.75],
        };
        (t, points)
    }

    #[test]
    fn valid_triangulations_pass() {
        let (t, p) = unit_tet();
        check_invariants(&t, &p).unwrap();
        let (t, p) = two_tets();
        check_invariants(&t, &p).unwrap();
    }

    #[test]
    fn negative_cell_is_reported() {
        let (mut t, p) = unit_tet();
        t.cells[0].swap(0, 1);
        let err = check_invariants(&t, &p).unwrap_err();
        assert!(err.0.contains("not positively oriented"), "{err}");
    }

    #[test]
    fn asymmetric_neighbour_is_reported() {
        let (mut t, p) = two_tets();
        t.neighbors[1][3] = NO_CELL;
        let err = check_invariants(&t, &p).unwrap_err();
        assert!(err.0.contains("does not have 0"), "{err}");
    }

    #[test]
    fn duplicate_mapping_is_checked() {
        let (mut t, mut p) = unit_tet();
        // A fifth point duplicating point 1 must map to vertex 1...
        p.push(DVec3::X);
        t.vertex_of_point.push(1);
        check_invariants(&t, &p).unwrap();
        // ...and not to a vertex elsewhere.
        t.vertex_of_point[4] = 2;
        let err = check_invariants(&t, &p).unwrap_err();
        assert!(err.0.contains("point 4"), "{err}");
        // The vertex must name the first occurrence.
        t.vertex_of_point[4] = 1;
        t.point_of_vertex[1] = 4;
        let err = check_invariants(&t, &p).unwrap_err();
        assert!(err.0.contains("first occurrence"), "{err}");
    }

    #[test]
    fn non_delaunay_pair_is_reported() {
        // Apex at -0.1 Z is inside the first cell's circumsphere (centre (0.5, 0.5, 0.5)).
        let (t, mut p) = two_tets();
        p[4] = DVec3::new(0.3, 0.3, -0.1);
        let err = check_invariants(&t, &p).unwrap_err();
        assert!(err.0.contains("not Delaunay"), "{err}");
    }

    #[test]
    fn unused_vertex_is_reported() {
        let (mut t, mut p) = unit_tet();
        p.push(DVec3::splat(5.0));
        t.vertex_of_point.push(4);
        t.point_of_vertex.push(4);
        let err = check_invariants(&t, &p).unwrap_err();
        assert!(err.0.contains("belongs to no cell"), "{err}");
    }
}
