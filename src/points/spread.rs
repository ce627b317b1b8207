//! How far a cloud reaches off a line and off a plane: the test that refuses a crown of points
//! that are collinear or coplanar up to the rounding of their coordinates.
//!
//! The exact predicates see through rounding: twelve points on a line, stored as LAS scaled
//! integers near x = 5e5 m, are a few ulps off it, so they have a 3D Delaunay triangulation and
//! a "crown" of slivers (alpha 1.8e11 m, volume 1e-16 m^3). No user wants that crown, so a crown's
//! points must reach off every line and every plane by at least [`MIN_SPREAD`] of their length
//! (and by [`MIN_SPREAD_ULPS`] spacings of the doubles at their largest coordinate).
//!
//! The three extents are found greedily, as in a rank test with a tolerance: the length is the
//! distance between the point farthest from the bounding box's centre and the point farthest
//! from that one; the width, the largest distance of a point from the line through those two;
//! the thickness, the largest distance of a point from the plane through the three. Each is
//! within a small constant factor of the cloud's true extent in that direction, which is all a
//! tolerance of a millionth needs. Ties go to the lexicographically largest point, so the three
//! depend on the set of points only, never on their order.

use std::cmp::Ordering;

use glam::DVec3;

/// The least a crown's points must reach off every line and plane, as a fraction of their
/// length: 1e-6 (20 µm for a 20 m tree; real scans reach off by centimetres at least).
pub const MIN_SPREAD: f64 = 1e-6;

/// The least the same must be in spacings of the doubles at the largest coordinate magnitude
/// (the coordinates' resolution), for clouds so small that a millionth of them is rounding.
pub const MIN_SPREAD_ULPS: f64 = 64.0;

/// A cloud's three greedy extents ([module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spread {
    /// The distance between the two points found farthest apart.
    pub length: f64,
    /// The largest distance of a point from the line through those two.
    pub width: f64,
    /// The largest distance of a point from the plane through those and the widest point.
    pub thickness: f64,
    /// The smallest width and thickness a crown may have: [`MIN_SPREAD`] of the length, and at
    /// least [`MIN_SPREAD_ULPS`] ulps of the largest coordinate magnitude.
    pub tolerance: f64,
}

impl Spread {
    /// The extents of `points` (non-empty, finite).
    pub fn of(points: &[DVec3]) -> Spread {
        let (lo, hi) = points.iter().fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), &p| (lo.min(p), hi.max(p)),
        );
        let centre = (lo + hi) / 2.0;
        let a = farthest(points, |p| p.distance_squared(centre));
        let b = farthest(points, |p| p.distance_squared(a));
        let length = a.distance(b);
        let along = (b - a).normalize_or_zero();
        let c = farthest(points, |p| (p - a).cross(along).length_squared());
        let width = (c - a).cross(along).length();
        let normal = (b - a).cross(c - a).normalize_or_zero();
        let d = farthest(points, |p| (p - a).dot(normal).abs());
        let thickness = (d - a).dot(normal).abs();
        let largest = lo.abs().max(hi.abs()).max_element();
        let ulp = f64::from_bits(largest.to_bits() + 1) - largest;
        Spread {
            length,
            width,
            thickness,
            tolerance: (MIN_SPREAD * length).max(MIN_SPREAD_ULPS * ulp),
        }
    }

    /// 1 when the points lie on a line to within the tolerance, 2 when on a plane, else `None`.
    pub fn degenerate_dimension(&self) -> Option<u8> {
        if self.width < self.tolerance {
            Some(1)
        } else if self.thickness < self.tolerance {
            Some(2)
        } else {
            None
        }
    }
}

/// The point with the largest `key` (ties: the lexicographically largest point).
fn farthest(points: &[DVec3], key: impl Fn(DVec3) -> f64) -> DVec3 {
    let lexicographic = |p: DVec3, q: DVec3| {
        p.x.total_cmp(&q.x)
            .then(p.y.total_cmp(&q.y))
            .then(p.z.total_cmp(&q.z))
    };
    let mut best = points[0];
    let mut best_key = key(best);
    for &p in &points[1..] {
        let k = key(p);
        match k.total_cmp(&best_key) {
            Ordering::Greater => (best, best_key) = (p, k),
            Ordering::Equal if lexicographic(p, best) == Ordering::Greater => best = p,
            _ => {}
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> DVec3 {
        DVec3::new(x, y, z)
    }

    /// Twelve points on a line, as LAS scaled integers (scale 1 mm) near x = 5e5 m give them:
    /// a few ulps off the line after the scaling.
    fn las_line() -> Vec<DVec3> {
        let base = v(500_000.0, 4_100_000.0, 1_500.0);
        [3, 41, 90, 211, 305, 477, 512, 800, 1203, 1500, 2044, 2999]
            .iter()
            .map(|&k| base + v(2.0, 1.0, 3.0) * (f64::from(k) * 0.001))
            .collect()
    }

    #[test]
    fn a_line_up_to_rounding_is_one_dimensional_and_a_tree_is_not() {
        let line = las_line();
        let s = Spread::of(&line);
        assert_eq!(s.degenerate_dimension(), Some(1), "{s:?}");
        assert!(s.width < 1e-9 && s.length > 10.0, "{s:?}");
        // Half a millimetre off that line over its 11 m is a solid (a 20 m tree's crown is
        // centimetres thick at the least).
        let mut thick = line.clone();
        thick.push(line[5] + v(0.0, 0.0005, 0.0));
        thick.push(line[7] + v(0.0005, 0.0, -0.0005));
        assert_eq!(Spread::of(&thick).degenerate_dimension(), None);
    }

    #[test]
    fn a_plane_up_to_rounding_is_two_dimensional() {
        let base = v(481_300.0, 3_812_900.0, 20.0);
        let plane: Vec<DVec3> = (0..30)
            .map(|k| {
                let (i, j) = (f64::from(k % 6), f64::from(k / 6));
                base + v(0.7 * i, 0.3 * j, 0.1 * i + 0.2 * j) * 1.000_000_000_1
            })
            .collect();
        let s = Spread::of(&plane);
        assert_eq!(s.degenerate_dimension(), Some(2), "{s:?}");
        assert!(s.width > 0.1, "{s:?}");
    }

    #[test]
    fn the_extents_do_not_depend_on_the_points_order() {
        let mut points = las_line();
        points.push(points[3] + v(0.0, 0.0, 0.25));
        points.push(points[0]);
        let s = Spread::of(&points);
        for shift in 1..points.len() {
            points.rotate_left(1);
            assert_eq!(Spread::of(&points), s, "rotated by {shift}");
            points.reverse();
            assert_eq!(Spread::of(&points), s, "reversed after {shift}");
        }
    }

    #[test]
    fn a_unit_cube_spreads_as_a_cube() {
        let cube: Vec<DVec3> = (0..8)
            .map(|k| v(f64::from(k & 1), f64::from((k >> 1) & 1), f64::from(k >> 2)))
            .collect();
        let s = Spread::of(&cube);
        assert!((s.length - 3f64.sqrt()).abs() < 1e-12, "{s:?}");
        assert!(s.width > 0.5 && s.thickness > 0.5, "{s:?}");
        assert_eq!(s.degenerate_dimension(), None);
    }
}
