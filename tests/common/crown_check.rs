//! Every check a crown must pass, on the mesh as a user gets it.

use crownshape::pipeline::{Extracted, Prepared};
use glam::DVec3;

use super::mesh_check::check_mesh;
use super::self_intersection::find_self_intersections;

/// Asserts that `crown` is what the product promises: the library's own report says valid; the
/// mesh's vertices are input points bit for bit; an independent check of the mesh alone finds a
/// closed, consistently oriented edge- and vertex-manifold whose enclosed volume is the cells';
/// no two faces intersect; every input point is a vertex of an interior cell.
pub fn assert_valid_crown(what: &str, prepared: &Prepared, crown: &Extracted, input: &[DVec3]) {
    let found = &crown.found;
    assert!(found.valid, "{what}: {:?}", found.report);
    assert!(found.report.is_valid_crown(), "{what}: {:?}", found.report);
    assert_eq!(found.report.uncovered_points, 0, "{what}");
    assert!(found.report.genus.is_some(), "{what}");
    assert_eq!(found.report.faces, crown.faces.len(), "{what}");

    let vertices: Vec<DVec3> = crown
        .vertex_points
        .iter()
        .map(|&i| prepared.original(i))
        .collect();
    for (&i, v) in crown.vertex_points.iter().zip(&vertices) {
        let bits = |p: DVec3| p.to_array().map(f64::to_bits);
        assert_eq!(bits(*v), bits(input[i as usize]), "{what}: point {i} moved");
    }
    let check = check_mesh(&vertices, &crown.faces);
    assert!(check.is_closed_oriented_manifold(), "{what}: {check:?}");
    let rel = (check.signed_volume - crown.volume).abs() / crown.volume;
    assert!(
        rel < 1e-6,
        "{what}: enclosed volume {} vs cells {}",
        check.signed_volume,
        crown.volume
    );
    // The crown's volume (from its faces) is the interior cells' summed one by one.
    let t = &prepared.triangulation;
    let cells = crownshape::boundary::volume(t, &prepared.recentred.points, &found.interior);
    assert!(
        (cells - crown.volume).abs() <= 1e-9 * cells,
        "{what}: volume {} vs the cells' {cells}",
        crown.volume
    );
    let hits = find_self_intersections(&vertices, &crown.faces, 5);
    assert!(hits.is_empty(), "{what}: self-intersecting faces {hits:?}");

    let mut covered = vec![false; t.num_vertices()];
    for (cell, &inside) in t.cells.iter().zip(&found.interior) {
        if inside {
            for &v in cell {
                covered[v as usize] = true;
            }
        }
    }
    for (p, &v) in t.vertex_of_point.iter().enumerate() {
        assert!(covered[v as usize], "{what}: point {p} outside the crown");
    }
}
