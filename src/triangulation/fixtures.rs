//! Tiny hand-made triangulations for the unit tests of the later stages.

use glam::DVec3;

use super::{canonical_tets, Triangulation, NO_CELL};

/// One tetrahedron over points 0..4 with the given squared circumradius.
pub fn one_tet(sq_radius: f64) -> Triangulation {
    Triangulation {
        vertex_of_point: vec![0, 1, 2, 3],
        point_of_vertex: vec![0, 1, 2, 3],
        cells: vec![[0, 1, 2, 3]],
        neighbors: vec![[NO_CELL; 4]],
        sq_circumradius: vec![sq_radius],
    }
}

/// Two tetrahedra glued on facet (1, 2, 3): cell 0 = [0, 1, 2, 3], cell 1 = [4, 1, 3, 2], with the
/// given squared circumradii.
pub fn two_tets(sq_radii: [f64; 2]) -> Triangulation {
    Triangulation {
        vertex_of_point: vec![0, 1, 2, 3, 4],
        point_of_vertex: vec![0, 1, 2, 3, 4],
        cells: vec![[0, 1, 2, 3], [4, 1, 3, 2]],
        neighbors: vec![
            [1, NO_CELL, NO_CELL, NO_CELL],
            [0, NO_CELL, NO_CELL, NO_CELL],
        ],
        sq_circumradius: sq_radii.to_vec(),
    }
}

/// Two tetrahedra sharing only vertex 0 (point 7 duplicates point 0): with both interior, vertex 0
/// is pinched; with one, the other's points are uncovered. No alpha gives a valid crown.
pub fn bowtie() -> Triangulation {
    Triangulation {
        vertex_of_point: vec![0, 1, 2, 3, 4, 5, 6, 0],
        point_of_vertex: vec![0, 1, 2, 3, 4, 5, 6],
        cells: vec![[0, 1, 2, 3], [0, 4, 5, 6]],
        neighbors: vec![[NO_CELL; 4], [NO_CELL; 4]],
        sq_circumradius: vec![1.0, 4.0],
    }
}

/// Any backend: every point of `base` given three times (in order, reversed, in order again)
/// maps to its first occurrence, and the cloud triangulates like `base` alone. `valid`
/// triangulates and checks the invariants.
pub fn assert_duplicates_map_to_first_occurrence(
    base: &[DVec3],
    valid: impl Fn(&[DVec3]) -> Triangulation,
) {
    let points: Vec<DVec3> = base
        .iter()
        .chain(base.iter().rev())
        .chain(base.iter())
        .copied()
        .collect();
    let t = valid(&points);
    assert_eq!(t.num_vertices(), base.len());
    let n = base.len();
    for (i, &v) in t.vertex_of_point.iter().enumerate() {
        let original = match i / n {
            0 | 2 => i % n,
            _ => n - 1 - i % n,
        };
        assert_eq!(
            t.point_of_vertex[v as usize] as usize, original,
            "point {i}"
        );
    }
    assert_eq!(canonical_tets(&t), canonical_tets(&valid(base)));
}
