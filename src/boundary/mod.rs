//! The boundary of the interior cells: the crown mesh `M`.
//!
//! A facet is a boundary face when exactly one of its two cells is interior (the infinite cell
//! beyond a hull facet is exterior). It is oriented outward: counter-clockwise seen from the
//! exterior side, i.e. away from its interior cell (CGAL's `REGULAR` facets in `REGULARIZED` mode).

use glam::DVec3;
use rayon::prelude::*;

use crate::classification::neighbour_interior;
use crate::triangulation::complex::outward_facet;
use crate::triangulation::Triangulation;

/// The outward-oriented boundary faces at the given classification, as vertex-id triples: each
/// is found once, from its interior cell, in cell order (in parallel).
pub fn boundary_faces(t: &Triangulation, interior: &[bool]) -> Vec<[u32; 3]> {
    (0..t.num_cells())
        .into_par_iter()
        .filter(|&c| interior[c])
        .flat_map_iter(|c| {
            (0..4)
                .filter(move |&i| !neighbour_interior(t, interior, c, i))
                .map(move |i| outward_facet(&t.cells[c], i))
        })
        .collect()
}

/// Cells per chunk of [`volume`]'s sum: fixed, so the sum does not depend on the thread count.
const VOLUME_CHUNK: usize = 1 << 14;

/// Volume of the solid: the sum of the interior cells' volumes, summed in parallel over chunks of
/// `VOLUME_CHUNK` cells, then the chunks' sums in order (the same bits on any thread count).
pub fn volume(t: &Triangulation, points: &[DVec3], interior: &[bool]) -> f64 {
    let sums: Vec<f64> = t
        .cells
        .par_chunks(VOLUME_CHUNK)
        .zip(interior.par_chunks(VOLUME_CHUNK))
        .map(|(cells, inside)| {
            cells
                .iter()
                .zip(inside)
                .filter(|(_, &inside)| inside)
                .map(|(cell, _)| {
                    let p = cell.map(|v| t.position(points, v));
                    (p[1] - p[0]).cross(p[2] - p[0]).dot(p[3] - p[0]).abs() / 6.0
                })
                .sum::<f64>()
        })
        .collect();
    sums.iter().sum()
}

/// Volume enclosed by outward-oriented `faces` (the boundary of some cells): by the divergence
/// theorem, the sum of the signed tetrahedra each face spans with one point of the boundary.
/// For the boundary of a set of cells this is that set's [`volume`], inner shells of cavities
/// counting negative, whether or not the boundary is a manifold; it costs a pass over the
/// boundary instead of over every interior cell. Summed in face order: the same bits for the same
/// faces.
pub fn enclosed_volume(t: &Triangulation, points: &[DVec3], faces: &[[u32; 3]]) -> f64 {
    let Some(first) = faces.first() else {
        return 0.0;
    };
    // A point of the boundary as the apex keeps every term of the size of the crown.
    let apex = t.position(points, first[0]);
    faces
        .iter()
        .map(|f| {
            let [a, b, c] = f.map(|v| t.position(points, v) - apex);
            a.dot(b.cross(c))
        })
        .sum::<f64>()
        / 6.0
}

/// Total area of the faces.
pub fn area(t: &Triangulation, points: &[DVec3], faces: &[[u32; 3]]) -> f64 {
    faces
        .iter()
        .map(|f| {
            let [a, b, c] = f.map(|v| t.position(points, v));
            (b - a).cross(c - a).length() / 2.0
        })
        .sum()
}

/// The boundary as a compact mesh over input indices: its vertices are the input indices of the
/// boundary points, ascending, and each face indexes that list, rotated to start at its smallest
/// index (orientation kept), faces sorted. The result does not depend on the backend's numbering.
pub fn compact(t: &Triangulation, faces: &[[u32; 3]]) -> (Vec<u32>, Vec<[u32; 3]>) {
    let mut used: Vec<u32> = faces
        .iter()
        .flatten()
        .map(|&v| t.point_of_vertex[v as usize])
        .collect();
    used.sort_unstable();
    used.dedup();
    let local = |v: u32| -> u32 {
        let p = t.point_of_vertex[v as usize];
        // `used` holds every point of every face, so the search always succeeds.
        used.binary_search(&p).unwrap_or(0) as u32
    };
    let mut out: Vec<[u32; 3]> = faces
        .iter()
        .map(|f| {
            let g = f.map(local);
            let k = (0..3).min_by_key(|&k| g[k]).unwrap_or(0);
            [g[k], g[(k + 1) % 3], g[(k + 2) % 3]]
        })
        .collect();
    out.sort_unstable();
    (used, out)
}

/// A triangle mesh: the crown's boundary as written ([`crate::output::write_mesh`]) and read
/// back ([`crate::output::read_mesh`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions in the original (input) coordinates, not recentred ones.
    pub vertices: Vec<DVec3>,
    /// Triangles as indices into `vertices`, counter-clockwise seen from outside.
    pub faces: Vec<[u32; 3]>,
    /// Optional value per face, written as the PLY face property `alpha` (`double`); one per face
    /// when present. OBJ and OFF cannot carry it and leave it out.
    pub face_alpha: Option<Vec<f64>>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one_tet() -> (Triangulation, Vec<DVec3>) {
        let t = crate::triangulation::fixtures::one_tet(0.75);
        let p = vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(0.0, 0.0, 1.0),
        ];
        (t, p)
    }

    #[test]
    fn single_interior_tet_is_its_four_outward_facets() {
        let (t, p) = one_tet();
        assert!(boundary_faces(&t, &[false]).is_empty());
        let faces = boundary_faces(&t, &[true]);
        assert_eq!(faces.len(), 4);
        // Divergence theorem: the outward faces enclose +volume.
        let signed: f64 = faces
            .iter()
            .map(|f| {
                let [a, b, c] = f.map(|v| p[v as usize]);
                a.dot(b.cross(c)) / 6.0
            })
            .sum();
        approx::assert_relative_eq!(signed, 1.0 / 6.0, epsilon = 1e-15);
        approx::assert_relative_eq!(volume(&t, &p, &[true]), 1.0 / 6.0, epsilon = 1e-15);
        approx::assert_relative_eq!(enclosed_volume(&t, &p, &faces), 1.0 / 6.0, epsilon = 1e-15);
        assert_eq!(enclosed_volume(&t, &p, &[]), 0.0);
        approx::assert_relative_eq!(
            area(&t, &p, &faces),
            1.5 + 3f64.sqrt() / 2.0,
            epsilon = 1e-12
        );
        let (used, compacted) = compact(&t, &faces);
        assert_eq!(used, vec![0, 1, 2, 3]);
        assert!(compacted.iter().all(|f| f[0] < f[1] && f[0] < f[2]));
    }
}
