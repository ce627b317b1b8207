//! Exact geometric predicates (Shewchuk's adaptive arithmetic, from the `robust` crate), with every
//! sign convention fixed here, in CGAL's sense.
//!
//! `robust::orient3d(a, b, c, d)` is positive when `d` lies *below* the plane of `a, b, c` seen
//! counter-clockwise, while `CGAL::orientation(p, q, r, s)` is positive when `det(q-p, r-p, s-p) > 0`:
//! the signs are opposite for the same four points. Code outside this file uses only
//! [`orientation`] and [`side_of_sphere`], never the raw determinants.

use glam::DVec3;
use robust::Coord3D;

/// The orientation of four points, as `CGAL::orientation` reports it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Orientation {
    /// `det(p1 - p0, p2 - p0, p3 - p0) > 0`: the orientation of CGAL's finite cells.
    Positive,
    Negative,
    /// The four points are coplanar.
    Zero,
}

/// Where a point lies relative to the circumsphere of a tetrahedron.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SphereSide {
    Inside,
    On,
    Outside,
}

#[inline]
fn coord(p: DVec3) -> Coord3D<f64> {
    Coord3D {
        x: p.x,
        y: p.y,
        z: p.z,
    }
}

/// Exact orientation of `p0, p1, p2, p3` in CGAL's convention: [`Orientation::Positive`] when
/// `det(p1 - p0, p2 - p0, p3 - p0) > 0`, e.g. for `(0,0,0), (1,0,0), (0,1,0), (0,0,1)`.
#[inline]
pub fn orientation(p0: DVec3, p1: DVec3, p2: DVec3, p3: DVec3) -> Orientation {
    // Shewchuk's orient3d is det(p0 - p3, p1 - p3, p2 - p3) = -det(p1 - p0, p2 - p0, p3 - p0).
    let det = orient3d(p0, p1, p2, p3);
    if det < 0.0 {
        Orientation::Positive
    } else if det > 0.0 {
        Orientation::Negative
    } else {
        Orientation::Zero
    }
}

/// Relative error bound of Shewchuk's orient3d determinant in doubles, `(7 + 56 eps) eps` with
/// `eps = 2^-53`, taken over its permanent (Shewchuk 1997, `o3derrboundA`).
const ORIENT_ERROR: f64 = (7.0 + 56.0 * f64::EPSILON / 2.0) * (f64::EPSILON / 2.0);
/// A bound of orient3d's permanent by the largest difference `m`: three 2x2 minors of at most
/// `2 m^2`, each times a difference, so `6 m^3`; 7 covers the rounding of `m^3` and of the
/// products.
const ORIENT_PERMANENT_PER_M3: f64 = 7.0;

/// Shewchuk's orient3d determinant of `p0..p3` in doubles, evaluated as his is, when its sign is
/// certain: the semi-static filter of [`filtered_insphere`] for orient3d. `None` when it is not
/// (the caller then takes the exact determinant).
#[inline]
fn filtered_orient3d(p0: DVec3, p1: DVec3, p2: DVec3, p3: DVec3) -> Option<f64> {
    let (a, b, c) = (p0 - p3, p1 - p3, p2 - p3);
    let m = a.abs().max(b.abs()).max(c.abs()).max_element();
    let det = a.z * (b.x * c.y - c.x * b.y)
        + b.z * (c.x * a.y - a.x * c.y)
        + c.z * (a.x * b.y - b.x * a.y);
    let bound = ORIENT_ERROR * ORIENT_PERMANENT_PER_M3 * (m * m * m);
    certain(det, bound, m)
}

/// Shewchuk's orient3d determinant, exact in sign: the filter's when it is certain, else the
/// exact one.
#[inline]
fn orient3d(p0: DVec3, p1: DVec3, p2: DVec3, p3: DVec3) -> f64 {
    filtered_orient3d(p0, p1, p2, p3).unwrap_or_else(|| exact_orient3d(p0, p1, p2, p3))
}

/// Shewchuk's orient3d, exact in sign (`robust`'s adaptive evaluation).
#[cold]
#[inline(never)]
fn exact_orient3d(p0: DVec3, p1: DVec3, p2: DVec3, p3: DVec3) -> f64 {
    robust::orient3d(coord(p0), coord(p1), coord(p2), coord(p3))
}

/// Exact position of `q` relative to the circumsphere of the tetrahedron `p0, p1, p2, p3`, which
/// may have either orientation but must not be flat (then the answer is [`SphereSide::On`]).
#[inline]
pub fn side_of_sphere(p0: DVec3, p1: DVec3, p2: DVec3, p3: DVec3, q: DVec3) -> SphereSide {
    // Shewchuk's insphere is positive for `q` inside when orient3d(p0, p1, p2, p3) > 0, and its
    // sign flips with the orientation.
    let orient = orient3d(p0, p1, p2, p3);
    let det = robust::insphere(coord(p0), coord(p1), coord(p2), coord(p3), coord(q));
    if orient == 0.0 || det == 0.0 {
        SphereSide::On
    } else if (det > 0.0) == (orient > 0.0) {
        SphereSide::Inside
    } else {
        SphereSide::Outside
    }
}

/// Exact position of `q` relative to the circumsphere of a cell `p` that is positively oriented in
/// CGAL's sense (one insphere evaluation, no orientation test). [`SphereSide::On`] when `q` is
/// exactly on the sphere.
#[inline]
pub fn side_of_positive_sphere(p: &[DVec3; 4], q: DVec3) -> SphereSide {
    match filtered_insphere(p, q) {
        Some(det) if det < 0.0 => SphereSide::Inside,
        Some(_) => SphereSide::Outside,
        None => exact_side_of_positive_sphere(p, q),
    }
}

/// Relative error bound of Shewchuk's insphere determinant in doubles, `(16 + 224 eps) eps` with
/// `eps = 2^-53`, taken over its permanent (Shewchuk 1997, `isperrboundA`).
const INSPHERE_ERROR: f64 = (16.0 + 224.0 * f64::EPSILON / 2.0) * (f64::EPSILON / 2.0);
/// A bound of the permanent by the largest difference `m`: four lifts of at most `3 m^2`, each
/// times a 3x3 minor whose permanent is at most `6 m^3`, so `72 m^5`; 73 covers the rounding of
/// `m^5` and of the product.
const PERMANENT_PER_M5: f64 = 73.0;
/// Below this largest difference the filter could see underflowed products: it declines.
const FILTER_MIN_M: f64 = 1e-50;

/// Shewchuk's insphere determinant of `p` and `q` in doubles, when its sign is certain: `|det|`
/// above a bound of its rounding error (Shewchuk's relative bound over a bound of the permanent
/// by the largest coordinate difference, a semi-static filter). `None` when the sign is not
/// certain (or the bound overflows); the caller then takes the exact determinant. Negative is
/// inside for a CGAL-positive cell.
#[inline]
fn filtered_insphere(p: &[DVec3; 4], q: DVec3) -> Option<f64> {
    let [a, b, c, d] = p.map(|x| x - q);
    let m = a.abs().max(b.abs()).max(c.abs()).max(d.abs()).max_element();
    let ab = a.x * b.y - b.x * a.y;
    let bc = b.x * c.y - c.x * b.y;
    let cd = c.x * d.y - d.x * c.y;
    let da = d.x * a.y - a.x * d.y;
    let ac = a.x * c.y - c.x * a.y;
    let bd = b.x * d.y - d.x * b.y;
    let abc = a.z * bc - b.z * ac + c.z * ab;
    let bcd = b.z * cd - c.z * bd + d.z * bc;
    let cda = c.z * da + d.z * ac + a.z * cd;
    let dab = d.z * ab + a.z * bd + b.z * da;
    let det = (d.length_squared() * abc - c.length_squared() * dab)
        + (b.length_squared() * cda - a.length_squared() * bcd);
    let m2 = m * m;
    let bound = INSPHERE_ERROR * PERMANENT_PER_M5 * (m2 * m2 * m);
    certain(det, bound, m)
}

/// `det` when its sign is certain: above the error `bound` of its evaluation, with the bound
/// finite and the largest difference `m` large enough that no product underflowed. The one test
/// of both semi-static filters.
#[inline]
fn certain(det: f64, bound: f64, m: f64) -> Option<f64> {
    (m >= FILTER_MIN_M && det.abs() > bound && bound.is_finite()).then_some(det)
}

/// [`side_of_positive_sphere`] by the exact determinant alone.
#[cold]
#[inline(never)]
fn exact_side_of_positive_sphere(p: &[DVec3; 4], q: DVec3) -> SphereSide {
    // A CGAL-positive cell is negative for Shewchuk's orient3d, so its insphere is negative inside.
    let det = robust::insphere(coord(p[0]), coord(p[1]), coord(p[2]), coord(p[3]), coord(q));
    if det < 0.0 {
        SphereSide::Inside
    } else if det > 0.0 {
        SphereSide::Outside
    } else {
        SphereSide::On
    }
}

/// `CGAL::Delaunay_triangulation_3::side_of_oriented_sphere(p0, p1, p2, p3, q, perturb = true)`:
/// the side of `q` relative to the circumsphere of the CGAL-positive cell `p`, never
/// [`SphereSide::On`].
///
/// `rank` and `q_rank` order the points lexicographically by `(x, y, z)` (CGAL's
/// `Perturbation_order`, `compare_xyz`); any integers in that order will do. In the degenerate case
/// the lifted points are perturbed symbolically, the greatest point the most: taking the five
/// points from the greatest down, if it is `q` then `q` is outside; if it is `p[i]`, the sign of the
/// orientation of `p` with `p[i]` replaced by `q` decides (inside when positive), unless that is
/// zero, when the next point is taken. `rank` is called only for that tie, so a caller need not
/// gather the ranks for the usual case.
#[inline]
pub fn perturbed_side_of_sphere(
    p: &[DVec3; 4],
    rank: impl FnOnce() -> [u32; 4],
    q: DVec3,
    q_rank: u32,
) -> SphereSide {
    match side_of_positive_sphere(p, q) {
        SphereSide::On => perturb_sphere(p, &rank(), q, q_rank),
        side => side,
    }
}

#[cold]
fn perturb_sphere(p: &[DVec3; 4], rank: &[u32; 4], q: DVec3, q_rank: u32) -> SphereSide {
    // Indices 0..4 are the cell's vertices, 4 is q; greatest rank first.
    let mut order = [0usize, 1, 2, 3, 4];
    let key = |i: usize| if i == 4 { q_rank } else { rank[i] };
    order.sort_unstable_by_key(|&i| std::cmp::Reverse(key(i)));
    for i in order {
        if i == 4 {
            return SphereSide::Outside;
        }
        let mut r = *p;
        r[i] = q;
        match orientation(r[0], r[1], r[2], r[3]) {
            Orientation::Positive => return SphereSide::Inside,
            Orientation::Negative => return SphereSide::Outside,
            Orientation::Zero => {}
        }
    }
    // Unreachable for a non-flat cell (CGAL asserts); CGAL's release fallback.
    SphereSide::Outside
}

/// `CGAL::coplanar_orientation(p, q, r)`: the orientation of three points in their plane, read in
/// the first of the xy, yz, xz projections where they are not collinear; [`Orientation::Zero`]
/// exactly when they are collinear. The sign is consistent for all triples of one plane.
#[inline]
pub fn coplanar_orientation(p: DVec3, q: DVec3, r: DVec3) -> Orientation {
    let o2 = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        let det = robust::orient2d(
            robust::Coord { x: a[0], y: a[1] },
            robust::Coord { x: b[0], y: b[1] },
            robust::Coord { x: c[0], y: c[1] },
        );
        // Shewchuk's orient2d and CGAL's orientationC2 agree: positive is counter-clockwise.
        if det > 0.0 {
            Orientation::Positive
        } else if det < 0.0 {
            Orientation::Negative
        } else {
            Orientation::Zero
        }
    };
    let xy = o2([p.x, p.y], [q.x, q.y], [r.x, r.y]);
    if xy != Orientation::Zero {
        return xy;
    }
    let yz = o2([p.y, p.z], [q.y, q.z], [r.y, r.z]);
    if yz != Orientation::Zero {
        return yz;
    }
    o2([p.x, p.z], [q.x, q.z], [r.x, r.z])
}

/// `CGAL::Delaunay_triangulation_3::coplanar_side_of_bounded_circle(p0, p1, p2, q, perturb =
/// true)`: the side of `q`, which lies on the plane of the triangle `t`, relative to the circumcircle
/// of `t`; never [`SphereSide::On`]. `apex` is any point off that plane (the circle is the plane's
/// section of the sphere through `t` and `apex`, so the unperturbed test is exact). `rank` and
/// `q_rank` are as for [`perturbed_side_of_sphere`]; the degenerate case follows CGAL's 2D rule.
pub fn perturbed_side_of_circle(
    t: &[DVec3; 3],
    rank: &[u32; 3],
    apex: DVec3,
    q: DVec3,
    q_rank: u32,
) -> SphereSide {
    match side_of_sphere(t[0], t[1], t[2], apex, q) {
        SphereSide::On => perturb_circle(t, rank, q, q_rank),
        side => side,
    }
}

#[cold]
fn perturb_circle(t: &[DVec3; 3], rank: &[u32; 3], q: DVec3, q_rank: u32) -> SphereSide {
    let local = coplanar_orientation(t[0], t[1], t[2]);
    let sign = |o: Orientation| match o {
        Orientation::Positive => 1,
        Orientation::Negative => -1,
        Orientation::Zero => 0,
    };
    let mut order = [0usize, 1, 2, 3];
    let key = |i: usize| if i == 3 { q_rank } else { rank[i] };
    order.sort_unstable_by_key(|&i| std::cmp::Reverse(key(i)));
    // CGAL looks at the three greatest points only.
    for &i in &order[..3] {
        if i == 3 {
            return SphereSide::Outside;
        }
        let mut r = *t;
        r[i] = q;
        let o = coplanar_orientation(r[0], r[1], r[2]);
        if o != Orientation::Zero {
            return if sign(o) * sign(local) > 0 {
                SphereSide::Inside
            } else {
                SphereSide::Outside
            };
        }
    }
    // CGAL returns Bounded_side(-local) here.
    if sign(local) < 0 {
        SphereSide::Inside
    } else {
        SphereSide::Outside
    }
}

/// The lexicographic `(x, y, z)` order of CGAL's `compare_xyz` (0.0 and -0.0 are equal), for the
/// ranks the perturbed predicates take. The points must be finite.
#[inline]
pub fn compare_xyz(a: DVec3, b: DVec3) -> std::cmp::Ordering {
    let key = |p: DVec3| [p.x + 0.0, p.y + 0.0, p.z + 0.0];
    let (ka, kb) = (key(a), key(b));
    ka[0]
        .total_cmp(&kb[0])
        .then(ka[1].total_cmp(&kb[1]))
        .then(ka[2].total_cmp(&kb[2]))
}

#[cfg(test)]
mod tests {
    use super::*;

    const O: DVec3 = DVec3::ZERO;
    const X: DVec3 = DVec3::X;
    const Y: DVec3 = DVec3::Y;
    const Z: DVec3 = DVec3::Z;

    #[test]
    fn orientation_follows_cgal_on_the_unit_tetrahedron() {
        assert_eq!(orientation(O, X, Y, Z), Orientation::Positive);
        assert_eq!(orientation(O, Y, X, Z), Orientation::Negative);
        assert_eq!(orientation(O, X, Y, X + Y), Orientation::Zero);
    }

    #[test]
    fn orientation_is_exact_near_degeneracy() {
        // Four points on the plane z = x with awkward coordinates: exactly coplanar, although a
        // float determinant of them is not exactly zero.
        let on_plane = |x: f64, y: f64| DVec3::new(x, y, x);
        let [a, b, c] = [
            on_plane(0.1, 0.7),
            on_plane(12.3, -4.1),
            on_plane(-7.7, 3.3),
        ];
        let d = on_plane(1e3 + 0.3, 2.2);
        assert_eq!(orientation(a, b, c, d), Orientation::Zero);
        // One ulp off the plane on either side.
        let up = DVec3::new(d.x, d.y, f64::from_bits(d.z.to_bits() + 1));
        let down = DVec3::new(d.x, d.y, f64::from_bits(d.z.to_bits() - 1));
        let (o_up, o_down) = (orientation(a, b, c, up), orientation(a, b, c, down));
        assert_ne!(o_up, Orientation::Zero);
        assert_ne!(o_down, Orientation::Zero);
        assert_ne!(o_up, o_down);
    }

    #[test]
    fn side_of_sphere_either_orientation() {
        let centre = DVec3::splat(0.25);
        let outside = DVec3::splat(2.0);
        let on = X + Y; // (1,1,0) is on the circumsphere of O, X, Y, Z (centre (0.5,0.5,0.5))
        for (a, b) in [(X, Y), (Y, X)] {
            assert_eq!(side_of_sphere(O, a, b, Z, centre), SphereSide::Inside);
            assert_eq!(side_of_sphere(O, a, b, Z, outside), SphereSide::Outside);
            assert_eq!(side_of_sphere(O, a, b, Z, on), SphereSide::On);
        }
    }

    /// The filter never answers against the exact determinant, and declines on the sphere: random
    /// cells, points on the sphere of lattice points `|p| = 5` (exactly cospherical), and those
    /// points moved by one ulp, at scales from 1e-20 to 1e40 and far from the origin.
    #[test]
    fn filtered_insphere_agrees_with_the_exact_sign() {
        let on_sphere = [
            DVec3::new(5.0, 0.0, 0.0),
            DVec3::new(0.0, 3.0, 4.0),
            DVec3::new(-3.0, 0.0, 4.0),
            DVec3::new(0.0, -4.0, -3.0),
            DVec3::new(4.0, 3.0, 0.0),
            DVec3::new(-4.0, 0.0, -3.0),
        ];
        let ulp =
            |x: f64, up: bool| f64::from_bits(if up { x.to_bits() + 1 } else { x.to_bits() - 1 });
        let mut rng = crate::synthetic::SplitMix64(11);
        let (mut checked, mut declined) = (0, 0);
        for scale in [1e-20, 1e-3, 1.0, 7.3, 1e6, 1e40] {
            for offset in [DVec3::ZERO, DVec3::new(4.5e5, 5.3e6, 120.0)] {
                let mut cells: Vec<([DVec3; 4], DVec3)> = Vec::new();
                for _ in 0..200 {
                    let pts = rng.unit_cube(5);
                    cells.push(([pts[0], pts[1], pts[2], pts[3]], pts[4]));
                }
                let s = |p: DVec3| p * scale + offset;
                let [a, b, c, d, e, f] = on_sphere.map(s);
                for q in [
                    e,
                    f,
                    DVec3::new(e.x, e.y, ulp(e.z, true)),
                    DVec3::new(ulp(f.x, false), f.y, f.z),
                ] {
                    cells.push(([a, b, c, d], q));
                }
                for (mut p, q) in cells {
                    if orientation(p[0], p[1], p[2], p[3]) == Orientation::Negative {
                        p.swap(0, 1);
                    }
                    if orientation(p[0], p[1], p[2], p[3]) != Orientation::Positive {
                        continue;
                    }
                    let exact = exact_side_of_positive_sphere(&p, q);
                    assert_eq!(side_of_positive_sphere(&p, q), exact, "{p:?} {q:?}");
                    match filtered_insphere(&p, q) {
                        Some(det) => assert_eq!(det < 0.0, exact == SphereSide::Inside),
                        None => declined += 1,
                    }
                    if exact == SphereSide::On {
                        assert!(filtered_insphere(&p, q).is_none());
                    }
                    checked += 1;
                }
            }
        }
        assert!(checked > 2000, "{checked}");
        // Most of the 48 queries on or next to a sphere decline (35 did when this was written),
        // the 2,400 random ones almost never.
        assert!(
            (24..100).contains(&declined),
            "{declined} of {checked} declined"
        );
    }

    /// The orientation filter never answers against the exact determinant, and declines on a
    /// plane: random quadruples at scales from 1e-20 to 1e40, and points exactly on the plane
    /// `z = x` (with coordinates no float determinant gets exactly zero) and those moved by one
    /// ulp, at those scales and far from the origin.
    #[test]
    fn filtered_orient3d_agrees_with_the_exact_sign() {
        let ulp =
            |x: f64, up: bool| f64::from_bits(if up { x.to_bits() + 1 } else { x.to_bits() - 1 });
        let mut rng = crate::synthetic::SplitMix64(12);
        let (mut checked, mut declined, mut zero) = (0, 0, 0);
        for scale in [1e-20, 1e-3, 1.0, 7.3, 1e6, 1e40] {
            for offset in [DVec3::ZERO, DVec3::new(4.5e5, 5.3e6, 120.0)] {
                let s = |p: DVec3| p * scale + offset;
                let mut sets: Vec<[DVec3; 4]> = (0..200)
                    .map(|_| {
                        // Scaled, not moved: an offset would flatten the smallest sets.
                        let p = rng.unit_cube(4);
                        [p[0], p[1], p[2], p[3]].map(|p| p * scale)
                    })
                    .collect();
                let on_plane = |x: f64, y: f64| s(DVec3::new(x, y, x));
                let [a, b, c] = [
                    on_plane(0.1, 0.7),
                    on_plane(12.3, -4.1),
                    on_plane(-7.7, 3.3),
                ];
                let d = on_plane(1e3 + 0.3, 2.2);
                for q in [
                    d,
                    DVec3::new(d.x, d.y, ulp(d.z, true)),
                    DVec3::new(d.x, d.y, ulp(d.z, false)),
                    DVec3::new(ulp(d.x, true), d.y, d.z),
                ] {
                    sets.push([a, b, c, q]);
                }
                for p in sets {
                    let exact = exact_orient3d(p[0], p[1], p[2], p[3]);
                    match filtered_orient3d(p[0], p[1], p[2], p[3]) {
                        Some(det) => {
                            assert_ne!(exact, 0.0, "{p:?}");
                            assert_eq!(det < 0.0, exact < 0.0, "{p:?}");
                        }
                        None => declined += 1,
                    }
                    zero += usize::from(exact == 0.0);
                    checked += 1;
                }
            }
        }
        assert!(checked > 2000, "{checked}");
        // Every exactly coplanar set declines, and so do most of those one ulp off the plane
        // (44 of the 2,448 sets declined when this was written); the random ones almost never.
        assert!(zero >= 12, "{zero} of {checked} coplanar");
        assert!(
            (zero..100).contains(&declined),
            "{declined} of {checked} declined"
        );
    }

    /// CGAL's finite cells are positive in CGAL's sense: check our convention against its output.
    #[cfg(feature = "cgal")]
    #[test]
    fn orientation_agrees_with_cgal_cells() {
        use crate::triangulation::{CgalTriangulator, Triangulator};

        let mut state = 0x5EED_u64;
        let mut next = || {
            // A small LCG is enough for a test cloud here.
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let points: Vec<DVec3> = (0..300)
            .map(|_| DVec3::new(next(), next(), next()))
            .collect();
        let t = CgalTriangulator.triangulate(&points).unwrap();
        assert!(t.num_cells() > 0);
        for cell in &t.cells {
            let [a, b, c, d] = cell.map(|v| t.position(&points, v));
            assert_eq!(orientation(a, b, c, d), Orientation::Positive);
            assert_eq!(orientation(b, a, c, d), Orientation::Negative);
        }
    }
}
