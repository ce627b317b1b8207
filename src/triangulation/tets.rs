//! The canonical, backend-independent form of a triangulation's cells, and its `--tets` text form.

use std::io::{self, BufWriter, Write};

use super::Triangulation;

/// Every cell as its four input indices (first occurrence of each point), ascending within a cell,
/// the cells sorted: equal for two triangulations exactly when they have the same tetrahedra,
/// whatever the vertex and cell numbering.
pub fn canonical_tets(t: &Triangulation) -> Vec<[u32; 4]> {
    let mut tets: Vec<[u32; 4]> = t
        .cells
        .iter()
        .map(|cell| {
            let mut tet = cell.map(|v| t.point_of_vertex[v as usize]);
            tet.sort_unstable();
            tet
        })
        .collect();
    tets.sort_unstable();
    tets
}

/// Writes `tets` in the `--tets` form: one line per tetrahedron, four space-separated indices.
pub fn write_tets(tets: &[[u32; 4]], out: &mut dyn Write) -> io::Result<()> {
    let mut out = BufWriter::new(out);
    for [a, b, c, d] in tets {
        writeln!(out, "{a} {b} {c} {d}")?;
    }
    out.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn canonical_form_ignores_numbering() {
        // Two cells sharing the facet {0, 1, 2}; vertex 3 is a duplicate-free renumbering.
        let t = Triangulation {
            vertex_of_point: vec![2, 0, 1, 3, 4],
            point_of_vertex: vec![1, 2, 0, 3, 4],
            cells: vec![[4, 0, 1, 2], [3, 2, 1, 0]],
            neighbors: vec![
                [1, u32::MAX, u32::MAX, u32::MAX],
                [0, u32::MAX, u32::MAX, u32::MAX],
            ],
            sq_circumradius: vec![1.0, 1.0],
        };
        assert_eq!(canonical_tets(&t), vec![[0, 1, 2, 3], [0, 1, 2, 4]]);
    }

    #[test]
    fn tets_text_form() {
        let mut out = Vec::new();
        write_tets(&[[0, 1, 2, 3], [0, 1, 2, 10]], &mut out).unwrap();
        assert_eq!(String::from_utf8(out).unwrap(), "0 1 2 3\n0 1 2 10\n");
    }
}
