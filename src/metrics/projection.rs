//! The crown projection: the union of the mesh's triangles projected on the horizontal plane,
//! computed exactly by polygon clipping (`geo`'s union, `i_overlay` inside), not by rasterising;
//! its area, its diameters, and its GeoJSON.
#![warn(missing_docs)]

use std::path::Path;

use geo::orient::{Direction, Orient};
use geo::{unary_union, Area, ConvexHull, Coord, LineString, MultiPoint, MultiPolygon, Polygon};
use glam::{DVec2, DVec3};

use crate::boundary::Mesh;
use crate::output::{write_atomically, WriteError};

/// The directions over which [`Diameters::mean`] averages the projection's extent: every
/// `180 / DIRECTIONS` degrees from the x axis.
pub const DIRECTIONS: usize = 18;

/// The horizontal projection of a crown: polygons with holes, kept relative to an origin so that
/// georeferenced coordinates keep their digits.
#[derive(Debug, Clone, PartialEq)]
pub struct Projection {
    origin: DVec2,
    local: MultiPolygon<f64>,
}

/// A projection's diameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Diameters {
    /// The largest distance between two of its points.
    pub max: f64,
    /// The mean over [`DIRECTIONS`] directions of its extent (the width between the two lines
    /// perpendicular to the direction that touch it).
    pub mean: f64,
}

impl Projection {
    /// The union of the projections of `mesh`'s triangles. For a closed mesh the triangles that
    /// face upward already cover the whole projection (a vertical line through it enters the
    /// solid through one of them), so only those are united; they project counter-clockwise.
    pub fn of_mesh(mesh: &Mesh) -> Projection {
        let origin = mesh
            .vertices
            .first()
            .map_or(DVec2::ZERO, |p| DVec2::new(p.x, p.y));
        let flat: Vec<DVec2> = mesh
            .vertices
            .iter()
            .map(|p| DVec2::new(p.x, p.y) - origin)
            .collect();
        let triangles: Vec<Polygon<f64>> = mesh
            .faces
            .iter()
            .filter_map(|f| {
                let [a, b, c] = f.map(|v| flat[v as usize]);
                ((b - a).perp_dot(c - a) > 0.0).then(|| {
                    let ring = [a, b, c].map(|p| Coord { x: p.x, y: p.y });
                    Polygon::new(LineString::from(ring.to_vec()), vec![])
                })
            })
            .collect();
        let local = unary_union(&triangles).orient(Direction::Default);
        Projection { origin, local }
    }

    /// The projection's area.
    pub fn area(&self) -> f64 {
        self.local.unsigned_area()
    }

    /// The polygons in the input's coordinates: for each, its rings (closed: the last point is
    /// the first), the outer one first and counter-clockwise, the holes clockwise.
    pub fn polygons(&self) -> Vec<Vec<Vec<[f64; 2]>>> {
        let ring = |r: &LineString<f64>| -> Vec<[f64; 2]> {
            r.coords()
                .map(|c| [c.x + self.origin.x, c.y + self.origin.y])
                .collect()
        };
        self.local
            .iter()
            .map(|p| {
                std::iter::once(p.exterior())
                    .chain(p.interiors())
                    .map(ring)
                    .collect()
            })
            .collect()
    }

    /// The largest and the mean extent ([`Diameters`]); zero for an empty projection.
    pub fn diameters(&self) -> Diameters {
        let hull: Vec<DVec2> = self
            .local
            .convex_hull()
            .exterior()
            .coords()
            .map(|c| DVec2::new(c.x, c.y))
            .collect();
        extents(&hull)
    }

    /// The projection as a GeoJSON Feature with `properties`: a MultiPolygon in the input's
    /// coordinates (RFC 7946 ring order).
    pub fn to_feature(&self, properties: Option<geojson::JsonObject>) -> geojson::Feature {
        geojson::Feature {
            bbox: None,
            geometry: Some(geojson::Geometry::new_multi_polygon(self.polygons())),
            id: None,
            properties,
            foreign_members: None,
        }
    }

    /// Write the projection as a GeoJSON FeatureCollection of one Feature, atomically.
    ///
    /// # Errors
    /// The errors of [`write_atomically`].
    pub fn write_geojson(
        &self,
        path: &Path,
        properties: Option<geojson::JsonObject>,
    ) -> Result<(), WriteError> {
        let collection = geojson::FeatureCollection {
            bbox: None,
            features: vec![self.to_feature(properties)],
            foreign_members: None,
        };
        let text = collection.to_string();
        write_atomically(path, |w| {
            w.write_all(text.as_bytes())?;
            w.write_all(b"\n")
        })
    }
}

/// The largest pairwise distance of `hull`'s points, and their mean extent over
/// [`DIRECTIONS`] directions.
fn extents(hull: &[DVec2]) -> Diameters {
    if hull.is_empty() {
        return Diameters {
            max: 0.0,
            mean: 0.0,
        };
    }
    let mut max = 0.0f64;
    for (i, a) in hull.iter().enumerate() {
        for b in &hull[i + 1..] {
            max = max.max(a.distance(*b));
        }
    }
    let sum: f64 = (0..DIRECTIONS)
        .map(|k| {
            let t = (k as f64 * 180.0 / DIRECTIONS as f64).to_radians();
            let u = DVec2::new(t.cos(), t.sin());
            let (lo, hi) = hull
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                    let s = p.dot(u);
                    (lo.min(s), hi.max(s))
                });
            hi - lo
        })
        .sum();
    Diameters {
        max,
        mean: sum / DIRECTIONS as f64,
    }
}

/// The area of the convex hull of `points` projected on the horizontal plane.
pub fn hull_area(points: &[DVec3]) -> f64 {
    let Some(first) = points.first() else {
        return 0.0;
    };
    let flat: MultiPoint<f64> = points
        .iter()
        .map(|p| geo::Point::new(p.x - first.x, p.y - first.y))
        .collect();
    flat.convex_hull().unsigned_area()
}
