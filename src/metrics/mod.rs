//! What a forester cites about a crown, measured on the validated mesh and on the crown's points:
//! heights, volume and area, the projected area and the projection polygon ([`projection`]), the
//! crown's diameters, the convex hull's volume and projected area, and the centroid. Every
//! number is defined in `docs/METRICS.md`.
#![warn(missing_docs)]

pub mod projection;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::boundary::Mesh;
pub use projection::{Diameters, Projection, DIRECTIONS};

/// A crown's metrics (metres, square and cubic metres), as the report's `metrics` gives them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// The highest point of the tree above the ground.
    pub tree_height: f64,
    /// The crown base above the ground.
    pub crown_base_height: f64,
    /// From the crown base to the top.
    pub crown_length: f64,
    /// `crown_length / tree_height`.
    pub crown_ratio: f64,
    /// The volume the mesh encloses.
    pub crown_volume: f64,
    /// The mesh's surface area.
    pub crown_area: f64,
    /// The area of the union of the mesh's triangles projected on the horizontal plane.
    pub projected_area: f64,
    /// The largest horizontal distance between two points of the projection.
    pub diameter_max: f64,
    /// The mean over [`DIRECTIONS`] horizontal directions of the projection's extent.
    pub diameter_mean: f64,
    /// The volume of the convex hull of the crown's points.
    pub hull_volume: f64,
    /// The area of the convex hull of the crown's points projected on the horizontal plane.
    pub hull_projected_area: f64,
    /// The centroid of the solid the mesh encloses (the input's coordinates).
    pub centroid: [f64; 3],
}

/// A metric column: its name and the value it names.
pub type MetricColumn = (&'static str, fn(&Metrics) -> f64);

/// The metrics as a table's columns, in order: each column's name (the report's `metrics`
/// names, the centroid as three) and the value it names. The forest's tables and the front ends'
/// data frames take their metric columns from this one list.
pub const COLUMNS: [MetricColumn; 14] = [
    ("tree_height", |m| m.tree_height),
    ("crown_base_height", |m| m.crown_base_height),
    ("crown_length", |m| m.crown_length),
    ("crown_ratio", |m| m.crown_ratio),
    ("crown_volume", |m| m.crown_volume),
    ("crown_area", |m| m.crown_area),
    ("projected_area", |m| m.projected_area),
    ("diameter_max", |m| m.diameter_max),
    ("diameter_mean", |m| m.diameter_mean),
    ("hull_volume", |m| m.hull_volume),
    ("hull_projected_area", |m| m.hull_projected_area),
    ("centroid_x", |m| m.centroid[0]),
    ("centroid_y", |m| m.centroid[1]),
    ("centroid_z", |m| m.centroid[2]),
];

impl Metrics {
    /// The values in the order of [`COLUMNS`].
    pub fn columns(&self) -> [f64; 14] {
        COLUMNS.map(|(_, value)| value(self))
    }
}

/// The heights the metrics are measured between (the input's z).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Heights {
    /// The ground under the tree.
    pub ground_z: f64,
    /// The tree's highest point.
    pub top_z: f64,
    /// The crown base (the crown's lowest point where no crown base was set).
    pub base_z: f64,
}

/// The convex hull of the crown's points: its volume, and its vertices (the input's
/// coordinates).
#[derive(Debug, Clone, PartialEq, Default)]
pub(crate) struct Hull {
    pub volume: f64,
    pub vertices: Vec<DVec3>,
}

/// The metrics of the crown `mesh` (enclosing `volume`, of surface `area`), whose points have the
/// convex hull `hull`, and its projection.
pub(crate) fn measure(
    mesh: &Mesh,
    volume: f64,
    area: f64,
    hull: &Hull,
    heights: Heights,
) -> (Metrics, Projection) {
    let projection = Projection::of_mesh(mesh);
    let diameters = projection.diameters();
    let tree_height = heights.top_z - heights.ground_z;
    let crown_length = heights.top_z - heights.base_z;
    let metrics = Metrics {
        tree_height,
        crown_base_height: heights.base_z - heights.ground_z,
        crown_length,
        crown_ratio: if tree_height > 0.0 {
            crown_length / tree_height
        } else {
            0.0
        },
        crown_volume: volume,
        crown_area: area,
        projected_area: projection.area(),
        diameter_max: diameters.max,
        diameter_mean: diameters.mean,
        hull_volume: hull.volume,
        hull_projected_area: projection::hull_area(&hull.vertices),
        centroid: centroid(mesh).to_array(),
    };
    (metrics, projection)
}

/// The centroid of the solid a closed, outward-oriented mesh encloses: the volume-weighted mean
/// of the centroids of the tetrahedra from a vertex to every face. The vertices' mean for a mesh
/// that encloses nothing.
pub fn centroid(mesh: &Mesh) -> DVec3 {
    let Some(&origin) = mesh.vertices.first() else {
        return DVec3::splat(f64::NAN);
    };
    let (mut moment, mut volume) = (DVec3::ZERO, 0.0);
    for f in &mesh.faces {
        let [a, b, c] = f.map(|v| mesh.vertices[v as usize] - origin);
        let v = a.dot(b.cross(c)) / 6.0;
        moment += v * (a + b + c) / 4.0;
        volume += v;
    }
    if volume.abs() > 0.0 {
        origin + moment / volume
    } else {
        let sum: DVec3 = mesh.vertices.iter().map(|p| *p - origin).sum();
        origin + sum / mesh.vertices.len() as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The unit cube [0, 1]^3 shifted by `at`, outward.
    pub(crate) fn cube(at: DVec3) -> Mesh {
        let vertices = (0..8)
            .map(|i| at + DVec3::new((i & 1) as f64, (i >> 1 & 1) as f64, (i >> 2) as f64))
            .collect();
        let faces = vec![
            [0, 2, 1],
            [1, 2, 3],
            [4, 5, 6],
            [5, 7, 6],
            [0, 1, 4],
            [1, 5, 4],
            [2, 6, 3],
            [3, 6, 7],
            [0, 4, 2],
            [2, 4, 6],
            [1, 3, 5],
            [3, 7, 5],
        ];
        Mesh {
            vertices,
            faces,
            face_alpha: None,
        }
    }

    #[test]
    fn the_cube_measures_as_it_should() {
        let at = DVec3::new(5e5, -3e5, 10.0);
        let mesh = cube(at);
        let hull = Hull {
            volume: 1.0,
            vertices: mesh.vertices.clone(),
        };
        let heights = Heights {
            ground_z: 9.0,
            top_z: 11.0,
            base_z: 10.0,
        };
        let (m, projection) = measure(&mesh, 1.0, 6.0, &hull, heights);
        assert!((m.projected_area - 1.0).abs() < 1e-9, "{m:?}");
        assert!((m.hull_projected_area - 1.0).abs() < 1e-9);
        assert!((m.diameter_max - 2f64.sqrt()).abs() < 1e-9);
        // The square's width over directions 0, 10, ..., 170 degrees: |cos| + |sin|.
        let mean = (0..18)
            .map(|k| {
                let t = (k as f64 * 10.0).to_radians();
                t.cos().abs() + t.sin().abs()
            })
            .sum::<f64>()
            / 18.0;
        assert!((m.diameter_mean - mean).abs() < 1e-9);
        assert_eq!(
            (m.tree_height, m.crown_length, m.crown_base_height),
            (2.0, 1.0, 1.0)
        );
        assert_eq!(m.crown_ratio, 0.5);
        let c = DVec3::from_array(m.centroid) - at;
        assert!((c - DVec3::splat(0.5)).length() < 1e-9, "{c}");
        assert_eq!(projection.polygons().len(), 1);
    }
}
