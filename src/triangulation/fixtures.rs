//! Tiny hand-made triangulations for the unit tests of the later stages.

use super::{Triangulation, NO_CELL};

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
