//! Exact recentring: move a georeferenced cloud near the origin without changing it.
//!
//! A shift changes the triangulation unless every subtraction is exact (see `STYLE.md`): the exact
//! predicates would see a different input. Sterbenz's lemma gives exactness: for floating-point
//! numbers `x` and `c` with `c / 2 <= x <= 2c`, `x - c` is representable, so the computed
//! difference is the true one. So per axis, with every value in `[lo, hi]`, `0 < lo`, a shift `c`
//! works for the whole axis when `c / 2 <= lo` and `hi <= 2c`, that is `c` in `[hi / 2, 2 lo]`,
//! which is non-empty exactly when `hi <= 4 lo`. Negative axes are the mirror image. Any other axis
//! (values of both signs, or zero, or a spread of more than a factor of four) lies near the origin
//! already, relative to its extent, and gets no shift.

use glam::DVec3;

/// A point cloud moved by an exact shift: `points[i] == original[i] - shift` with no rounding,
/// so `shift + points[i] == original[i]` exactly too.
///
/// Exactly as values; as bits, one case differs: on an axis with no shift the points are copied
/// unchanged, and `0.0 + -0.0` is `+0.0`, so a `-0.0` in the input (real scans have them, written
/// `-0.000`) comes back from `shift + p` as `0.0`. [`Recentred::restore`] gives the original bits
/// back in every case.
#[derive(Debug, Clone, PartialEq)]
pub struct Recentred {
    /// The shifted points, in input order.
    pub points: Vec<DVec3>,
    /// The shift that was subtracted; zero on axes that needed none or allowed none.
    pub shift: DVec3,
}

impl Recentred {
    /// Undoes the shift on one point: `p + shift`, except on axes with no shift, where `p`'s
    /// coordinate is returned as it is. For the recentred input points this gives back the
    /// original coordinates bit for bit; for any other point (a circumcentre, say) it is the
    /// correctly rounded sum.
    pub fn restore(&self, p: DVec3) -> DVec3 {
        let axis = |v: f64, shift: f64| if shift == 0.0 { v } else { v + shift };
        DVec3::new(
            axis(p.x, self.shift.x),
            axis(p.y, self.shift.y),
            axis(p.z, self.shift.z),
        )
    }
}

/// Shifts the cloud towards the origin, per axis, by a value for which every subtraction is exact
/// (see the module documentation). The shift is the bounding box's centre where that is exact for
/// all points, else the exact value nearest to it, else zero.
///
/// Coordinates are expected finite (the readers guarantee it); an axis holding a non-finite
/// value gets no shift.
pub fn recentre(points: &[DVec3]) -> Recentred {
    let shift = DVec3::new(
        exact_shift(points.iter().map(|p| p.x)),
        exact_shift(points.iter().map(|p| p.y)),
        exact_shift(points.iter().map(|p| p.z)),
    );
    let points = if shift == DVec3::ZERO {
        points.to_vec()
    } else {
        points.iter().map(|&p| p - shift).collect()
    };
    Recentred { points, shift }
}

/// Far enough from the subnormal range and from overflow that halving and doubling are exact.
const SAFE_MIN: f64 = 1e-290;
const SAFE_MAX: f64 = 1e290;

/// The shift for one axis: a `c` with `x - c` exact for every value `x`, or 0.
fn exact_shift(values: impl Iterator<Item = f64>) -> f64 {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in values {
        if !v.is_finite() {
            return 0.0;
        }
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > 0.0 {
        positive_shift(lo, hi)
    } else if hi < 0.0 {
        -positive_shift(-hi, -lo)
    } else {
        // Empty, or values of both signs, or zero: near the origin already.
        0.0
    }
}

/// For `0 < lo <= hi`: the bounding-box centre, pulled down to `2 lo` if it is above; 0 unless
/// the result satisfies `c / 2 <= lo` and `hi <= 2 c` (Sterbenz for every value in `[lo, hi]`).
fn positive_shift(lo: f64, hi: f64) -> f64 {
    // fl(lo + hi) >= hi since rounding is monotonic, so the centre is >= hi / 2 already; the
    // checks below are exact (halving and doubling in the safe range) and decide alone.
    let centre = (lo + hi) * 0.5;
    let c = centre.min(lo * 2.0);
    let in_range = (SAFE_MIN..=SAFE_MAX).contains(&c);
    if in_range && c * 0.5 <= lo && hi <= c * 2.0 {
        c
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synthetic::SplitMix64;

    /// Whether `a - b` is exact, by the error term of Knuth's TwoSum (exact in binary64).
    fn difference_is_exact(a: f64, b: f64) -> bool {
        let s = a - b;
        let nb = -b;
        let bb = s - a;
        let err = (a - (s - bb)) + (nb - bb);
        err == 0.0
    }

    fn assert_exact(original: &[DVec3], r: &Recentred) {
        assert_eq!(original.len(), r.points.len());
        for (o, p) in original.iter().zip(&r.points) {
            assert_eq!(
                r.restore(*p).to_array().map(f64::to_bits),
                o.to_array().map(f64::to_bits)
            );
            for axis in 0..3 {
                let (x, c, d) = (o[axis], r.shift[axis], p[axis]);
                assert_eq!(c + d, x, "axis {axis}: {x} - {c} = {d}");
                if !(x == 0.0 && x.is_sign_negative()) {
                    // Bit for bit too, but for -0.0 (see `Recentred`).
                    assert_eq!(
                        (c + d).to_bits(),
                        x.to_bits(),
                        "axis {axis}: {x} - {c} = {d}"
                    );
                }
                assert!(difference_is_exact(x, c), "axis {axis}: {x} - {c} inexact");
                assert_eq!(d.to_bits(), (x - c).to_bits());
            }
        }
    }

    /// A cm-rounded cloud of `n` points in a box of `extent` metres at `offset`.
    fn cloud(rng: &mut SplitMix64, n: usize, offset: DVec3, extent: DVec3) -> Vec<DVec3> {
        (0..n)
            .map(|_| {
                let u = rng.unit_point();
                let p = offset + u * extent;
                (p * 100.0).round() / 100.0
            })
            .collect()
    }

    #[test]
    fn the_checker_sees_inexact_differences() {
        assert!(difference_is_exact(5e5 + 0.01, 5e5));
        assert!(!difference_is_exact(1.0, 1e-20));
        assert!(!difference_is_exact(0.1, -1e6));
    }

    #[test]
    fn georeferenced_clouds_are_shifted_exactly() {
        let mut rng = SplitMix64(0x00c0_ffee);
        let offsets = [
            DVec3::new(5e5, 5e6, 1e6),
            DVec3::new(1_176_120.0, 2_857_140.0, 250.0),
            DVec3::new(121_907.4, 487_427.9, 1.86e3),
            DVec3::new(-5e5, -5e6, -1e6),
            DVec3::new(-121_907.4, 5e6, -300.0),
        ];
        for (k, &offset) in offsets.iter().enumerate() {
            for &extent in &[DVec3::new(12.0, 17.0, 38.0), DVec3::new(0.3, 2e3, 25.0)] {
                let points = cloud(&mut rng, 20_000, offset, extent);
                let r = recentre(&points);
                assert_exact(&points, &r);
                assert!(r.shift.abs().min_element() > 0.0, "offset {k}: {}", r.shift);
                // Centred: the shifted box straddles the origin on every axis.
                let lo = r.points.iter().fold(DVec3::INFINITY, |a, &p| a.min(p));
                let hi = r.points.iter().fold(DVec3::NEG_INFINITY, |a, &p| a.max(p));
                assert!(
                    lo.max_element() <= 0.0 && hi.min_element() >= 0.0,
                    "{lo} {hi}"
                );
            }
        }
    }

    #[test]
    fn arbitrary_bit_patterns_within_a_factor_of_four_are_shifted_exactly() {
        let mut rng = SplitMix64(7);
        for _ in 0..200 {
            let lo = 10f64.powf(rng.unit() * 40.0 - 20.0);
            let spread = 1.0 + 3.0 * rng.unit();
            let points: Vec<DVec3> = (0..200)
                .map(|_| {
                    let v = lo * (1.0 + (spread - 1.0) * rng.unit());
                    DVec3::new(v, -v, v * 0.75)
                })
                .collect();
            let r = recentre(&points);
            assert_exact(&points, &r);
            assert!(r.shift.x > 0.0 && r.shift.y < 0.0 && r.shift.z > 0.0);
        }
        // The widest spread allowed, at its edges.
        let points = [
            DVec3::splat(1.0),
            DVec3::splat(4.0),
            DVec3::splat(f64::from_bits(4.0f64.to_bits() - 1)),
        ];
        let r = recentre(&points);
        assert_exact(&points, &r);
        assert_eq!(r.shift, DVec3::splat(2.0));
    }

    #[test]
    fn clouds_near_the_origin_get_no_shift() {
        let mut rng = SplitMix64(42);
        let points = cloud(
            &mut rng,
            5_000,
            DVec3::new(-3.0, -3.0, 0.0),
            DVec3::new(6.3, 6.1, 6.0),
        );
        let r = recentre(&points);
        assert_eq!(r.shift, DVec3::ZERO);
        assert_eq!(r.points, points);
        // Positive, but spread over more than a factor of four: z from 0.001 m to 6 m.
        let points = [DVec3::new(-1.0, 1.0, 0.001), DVec3::new(1.0, -1.0, 6.0)];
        assert_eq!(recentre(&points).shift, DVec3::ZERO);
    }

    #[test]
    fn mixed_axes_shift_only_where_exact() {
        // x georeferenced, y across the origin, z a tree on a hill (253.9 m to 257.6 m).
        let points = [
            DVec3::new(487_434.07, -2.0, 253.9),
            DVec3::new(487_446.71, 3.0, 257.6),
            DVec3::new(487_440.00, 0.5, 255.0),
        ];
        let r = recentre(&points);
        assert_exact(&points, &r);
        assert_eq!(r.shift.y, 0.0);
        assert!(r.shift.x > 487_000.0 && r.shift.z > 250.0);
    }

    #[test]
    fn degenerate_inputs() {
        assert_eq!(recentre(&[]).shift, DVec3::ZERO);
        let one = [DVec3::new(5e5, -5e6, 0.0)];
        let r = recentre(&one);
        assert_exact(&one, &r);
        assert_eq!(r.points[0], DVec3::ZERO);
        let tiny = [
            DVec3::splat(f64::MIN_POSITIVE),
            DVec3::splat(f64::MIN_POSITIVE * 2.0),
        ];
        assert_exact(&tiny, &recentre(&tiny));
        let huge = [DVec3::splat(f64::MAX), DVec3::splat(f64::MAX / 2.0)];
        assert_exact(&huge, &recentre(&huge));
        // Signed zeros survive `restore`, though not `shift + p`.
        let zeros = [DVec3::new(-0.0, 5e5, -0.0), DVec3::new(1.0, 5e5 + 1.0, 0.0)];
        let r = recentre(&zeros);
        assert_exact(&zeros, &r);
        assert_eq!(r.points[0].x.to_bits(), (-0.0f64).to_bits());
        assert_eq!((r.shift + r.points[0]).x.to_bits(), 0.0f64.to_bits());
        let nan = [DVec3::new(f64::NAN, 1.0, 1.0), DVec3::new(1.0, 2.0, 2.0)];
        assert_eq!(recentre(&nan).shift.x, 0.0);
    }
}
