//! The crown projection: the union of the mesh's triangles projected on the horizontal plane,
//! computed exactly by polygon clipping (`geo`'s union, `i_overlay` inside), not by rasterising;
//! its area, its diameters, and its GeoJSON.
#![warn(missing_docs)]

use std::path::Path;

use geo::orient::{Direction, Orient};
use geo::{Area, ConvexHull, Coord, LineString, MultiPoint, MultiPolygon, Polygon};
use glam::{DVec2, DVec3};
use i_overlay::core::fill_rule::FillRule;
use i_overlay::core::overlay_rule::OverlayRule;
use i_overlay::core::solver::Solver;
use i_overlay::float::overlay::FloatOverlay;
use i_overlay::float::overlay::OverlayOptions;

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
    /// solid through one of them), so only those count; they project counter-clockwise. Their
    /// union is the positive winding region of the boundary of the upward set ([`silhouette`]):
    /// each upward triangle adds one to the winding number of the points it covers, the edges two
    /// of them share cancel, so the clipping sees the silhouette's few edges, not every triangle.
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
        let up = mesh.faces.iter().copied().filter(|f| {
            let [a, b, c] = f.map(|v| flat[v as usize]);
            (b - a).perp_dot(c - a) > 0.0
        });
        let loops: Vec<Vec<[f64; 2]>> = silhouette(up)
            .into_iter()
            .map(|l| l.iter().map(|&v| flat[v as usize].to_array()).collect())
            .collect();
        let shapes =
            FloatOverlay::with_subj_custom(&loops, OverlayOptions::ogc(), Solver::default())
                .overlay(OverlayRule::Subject, FillRule::Positive);
        let ring = |c: Vec<[f64; 2]>| {
            let mut coords: Vec<Coord<f64>> = c.into_iter().map(|[x, y]| Coord { x, y }).collect();
            if let Some(&first) = coords.first() {
                coords.push(first);
            }
            LineString::new(coords)
        };
        // Each shape: its outer ring, then its holes.
        let local: MultiPolygon<f64> = shapes
            .into_iter()
            .filter_map(|shape| {
                let mut rings = shape.into_iter().map(ring);
                let exterior = rings.next()?;
                Some(Polygon::new(exterior, rings.collect()))
            })
            .collect();
        Projection {
            origin,
            local: local.orient(Direction::Default),
        }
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

/// The boundary of a set of consistently oriented triangles, as closed loops of vertex ids: each
/// edge counted once per triangle in its direction and negatively against it, the edges whose
/// count is not zero kept that many times, then chained. The loops are a function of the set of
/// triangles (the edges are sorted before they are chained), whatever order they come in; every
/// vertex has as many kept edges leaving as entering, so the chaining always closes.
fn silhouette(triangles: impl Iterator<Item = [u32; 3]>) -> Vec<Vec<u32>> {
    let mut signed: Vec<(u32, u32, bool)> = Vec::new();
    for [a, b, c] in triangles {
        for (p, q) in [(a, b), (b, c), (c, a)] {
            signed.push((p.min(q), p.max(q), p < q));
        }
    }
    signed.sort_unstable();
    let mut edges: Vec<(u32, u32)> = Vec::new();
    for run in signed.chunk_by(|x, y| (x.0, x.1) == (y.0, y.1)) {
        let (p, q, _) = run[0];
        let net: i64 = run
            .iter()
            .map(|&(_, _, forward)| if forward { 1 } else { -1 })
            .sum();
        let edge = if net > 0 { (p, q) } else { (q, p) };
        edges.extend(std::iter::repeat_n(edge, net.unsigned_abs() as usize));
    }
    edges.sort_unstable();
    // `cursor[v]`: where the edges leaving vertex v start, then the first of them not yet used
    // (every edge of v's before it is used).
    let vertices = edges
        .iter()
        .map(|e| e.0.max(e.1) as usize + 1)
        .max()
        .unwrap_or(0);
    let mut cursor: Vec<usize> = (0..vertices)
        .map(|v| edges.partition_point(|e| (e.0 as usize) < v))
        .collect();
    let mut used = vec![false; edges.len()];
    let mut loops = Vec::new();
    for k in 0..edges.len() {
        if used[k] {
            continue;
        }
        let start = edges[k].0;
        let mut ring = Vec::new();
        let mut at = k;
        loop {
            used[at] = true;
            ring.push(edges[at].0);
            let to = edges[at].1;
            if to == start {
                break;
            }
            // The next unused edge leaving `to`.
            let c = &mut cursor[to as usize];
            while *c < edges.len() && edges[*c].0 == to && used[*c] {
                *c += 1;
            }
            if *c >= edges.len() || edges[*c].0 != to {
                break; // unbalanced (not a boundary): keep what was chained
            }
            at = *c;
        }
        loops.push(ring);
    }
    loops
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synthetic::SplitMix64;

    /// The union of the upward triangles by `geo`'s own union of every one of them: what
    /// [`Projection::of_mesh`] computed before it united the silhouette.
    fn union_of_triangles(mesh: &Mesh, origin: DVec2) -> MultiPolygon<f64> {
        let triangles: Vec<Polygon<f64>> = mesh
            .faces
            .iter()
            .filter_map(|f| {
                let [a, b, c] = f.map(|v| {
                    let p = mesh.vertices[v as usize];
                    DVec2::new(p.x, p.y) - origin
                });
                ((b - a).perp_dot(c - a) > 0.0).then(|| {
                    let ring = [a, b, c].map(|p| Coord { x: p.x, y: p.y });
                    Polygon::new(LineString::from(ring.to_vec()), vec![])
                })
            })
            .collect();
        geo::unary_union(&triangles)
    }

    #[test]
    fn the_silhouette_unites_to_the_union_of_the_upward_triangles() {
        // A solid torus lying flat (its projection is a ring, with a hole) and a heap of points
        // (a crown whose upward faces overlap in projection where it folds).
        let mut rng = SplitMix64(7);
        let torus: Vec<DVec3> = std::iter::from_fn(|| Some((rng.unit_point() * 2.0 - 1.0) * 4.0))
            .filter(|p| {
                let ring = (p.x.hypot(p.y) - 3.0).hypot(p.z);
                ring <= 1.0
            })
            .take(4000)
            .collect();
        let heap: Vec<DVec3> = (0..800).map(|_| rng.unit_point() * 5.0).collect();
        for (name, points, holes) in [("torus", torus, Some(1)), ("heap", heap, None)] {
            // The local method keeps the torus's hole open.
            let params = crate::Params {
                threads: 1,
                report: false,
                method: crate::Method::Local {
                    options: crate::LocalOptions::default(),
                    compare_global: false,
                },
                ..crate::Params::default()
            };
            let crown = crate::reconstruct(&points, &params).unwrap();
            let mesh = crown.mesh();
            let projection = Projection::of_mesh(mesh);
            let expected = union_of_triangles(mesh, projection.origin);
            let (got, want) = (projection.area(), expected.unsigned_area());
            assert!(
                (got - want).abs() <= 1e-9 * want,
                "{name}: area {got} against {want}"
            );
            assert_eq!(projection.local.0.len(), expected.0.len(), "{name}");
            if let Some(holes) = holes {
                assert_eq!(projection.local.0.len(), 1, "{name}");
                assert_eq!(projection.local.0[0].interiors().len(), holes, "{name}");
            }
        }
    }

    #[test]
    fn the_silhouette_of_loose_triangles_is_their_outline() {
        let p = |x: f64, y: f64| DVec3::new(x, y, 0.0);
        // Two upward triangles sharing an edge (a unit square), one downward one elsewhere.
        let mesh = Mesh {
            vertices: vec![
                p(0.0, 0.0),
                p(1.0, 0.0),
                p(1.0, 1.0),
                p(0.0, 1.0),
                p(5.0, 5.0),
            ],
            faces: vec![[0, 1, 2], [0, 2, 3], [4, 1, 2]],
            face_alpha: None,
        };
        let loops = silhouette(mesh.faces[..2].iter().copied());
        assert_eq!(loops, vec![vec![0, 1, 2, 3]]);
        let projection = Projection::of_mesh(&mesh);
        assert!(
            (projection.area() - 1.0).abs() < 1e-12,
            "{}",
            projection.area()
        );
        // An edge used twice the same way is kept twice: the chain is the sum of the boundaries.
        assert_eq!(
            silhouette([[0, 1, 2], [0, 1, 3]].into_iter())
                .concat()
                .len(),
            6
        );
    }
}
