//! Squared circumradii of cells, accurate whatever the cell's shape: the one place both backends
//! compute them. Each backend hands its canonical cells to [`squared_circumradii`] (the CGAL
//! backend after the bridge returns its arrays, the pure-Rust one after its own export), so the
//! two return the same value, bit for bit, for the same cell in the same (canonical) vertex order,
//! on any number of threads. The rule, [`squared_circumradius`]:
//!
//! - a well-shaped cell gets CGAL's double formula `squared_radiusC3` ([`kernel_squared_radius`]),
//!   accurate to a few ulps;
//! - a nearly flat cell ([`is_nearly_flat`]: `|det| <= 1e-6 |a| |b| |c|` for the edge vectors
//!   `a, b, c` from the first vertex, in doubles), or one whose double formula is not finite, gets
//!   the exact value rounded to the nearest double ([`exact_squared_circumradius`]), as CGAL's
//!   exact-constructions kernel followed by `to_double` would give it. For such a cell the double
//!   determinant has lost most of its digits: the double formula depends on the vertex order, is
//!   off by any amount, and can be `+inf` where the true radius is small (four points of a decimal
//!   grid on one plane are only non-coplanar after rounding to binary).
//!
//! The exact evaluation needs no epsilon: the twelve coordinates are integers times `2^e` for the
//! smallest exponent `e` among them, so the circumcentre numerator and the determinant are exact
//! integer polynomials in them, evaluated with the minimal unsigned big integers of this module
//! (`Nat`); the quotient `|num|^2 / (4 det^2)` is then rounded once, to nearest, ties to even.

use std::cmp::Ordering;

use glam::DVec3;
use rayon::prelude::*;

/// The conditioning threshold of [`is_nearly_flat`]: below this ratio of `|det|` to the product of
/// the edge lengths, the double determinant may have lost more than ten of its sixteen digits.
pub const FLATNESS_THRESHOLD: f64 = 1e-6;

/// The fewest cells one rayon job of [`squared_circumradii`] takes: a small tree's radii stay on
/// its own thread.
const PAR_MIN_CELLS: usize = 1 << 12;

/// The squared circumradius of every cell, in the order of `cells`, by [`squared_circumradius`] of
/// its vertices in the order given: `points[point_of_vertex[v]]` for each vertex id `v`. Both
/// backends call it on their canonical cells (each starting at its smallest vertex), so a radius
/// depends only on the cell, never on the backend or the thread count; runs on rayon's threads.
///
/// Panics if a vertex id or a point index is out of range.
pub fn squared_circumradii(
    cells: &[[u32; 4]],
    point_of_vertex: &[u32],
    points: &[DVec3],
) -> Vec<f64> {
    cells
        .par_iter()
        .with_min_len(PAR_MIN_CELLS)
        .map(|c| squared_circumradius(c.map(|v| points[point_of_vertex[v as usize] as usize])))
        .collect()
}

/// The squared circumradius of the cell `p`, accurate for every shape: the double formula for a
/// well-shaped cell, the exact value rounded to nearest for a nearly flat one (see the module
/// documentation). `+inf` only for four coplanar points (no circumsphere) or when the exact value
/// overflows; never NaN for finite input.
pub fn squared_circumradius(p: [DVec3; 4]) -> f64 {
    if !is_nearly_flat(p) {
        let r = kernel_squared_radius(p);
        if r.is_finite() {
            return r;
        }
    }
    exact_squared_circumradius(p)
}

/// Whether the cell takes the exact path of [`squared_circumradius`]: `|det| <= 1e-6 |a| |b| |c|`
/// (or the product of the lengths is not finite), `a, b, c = p1 - p0, p2 - p0, p3 - p0`, every
/// operation in doubles, in this order (the radii of both backends depend on it, bit for bit).
pub fn is_nearly_flat([p0, p1, p2, p3]: [DVec3; 4]) -> bool {
    let (ax, ay, az) = (p1.x - p0.x, p1.y - p0.y, p1.z - p0.z);
    let (bx, by, bz) = (p2.x - p0.x, p2.y - p0.y, p2.z - p0.z);
    let (cx, cy, cz) = (p3.x - p0.x, p3.y - p0.y, p3.z - p0.z);
    let det = ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx);
    let scale = ((ax * ax + ay * ay + az * az)
        * (bx * bx + by * by + bz * bz)
        * (cx * cx + cy * cy + cz * cz))
        .sqrt();
    !(scale.is_finite() && det.abs() > FLATNESS_THRESHOLD * scale)
}

/// CGAL's `squared_radiusC3` in doubles, operation for operation (`p0` translated to the origin,
/// the 3x3 determinants expanded as CGAL's `determinant` does). Accurate to a few ulps for a
/// well-shaped cell; for a nearly flat one it depends on the vertex order and can be `+inf` or
/// NaN.
pub fn kernel_squared_radius([p, q, r, s]: [DVec3; 4]) -> f64 {
    let (qpx, qpy, qpz) = (q.x - p.x, q.y - p.y, q.z - p.z);
    let qp2 = qpx * qpx + qpy * qpy + qpz * qpz;
    let (rpx, rpy, rpz) = (r.x - p.x, r.y - p.y, r.z - p.z);
    let rp2 = rpx * rpx + rpy * rpy + rpz * rpz;
    let (spx, spy, spz) = (s.x - p.x, s.y - p.y, s.z - p.z);
    let sp2 = spx * spx + spy * spy + spz * spz;
    let num_x = det3([qpy, qpz, qp2], [rpy, rpz, rp2], [spy, spz, sp2]);
    let num_y = det3([qpx, qpz, qp2], [rpx, rpz, rp2], [spx, spz, sp2]);
    let num_z = det3([qpx, qpy, qp2], [rpx, rpy, rp2], [spx, spy, sp2]);
    let den = det3([qpx, qpy, qpz], [rpx, rpy, rpz], [spx, spy, spz]);
    (num_x * num_x + num_y * num_y + num_z * num_z) / ((2.0 * den) * (2.0 * den))
}

/// CGAL's `determinant(a00, a01, a02, a10, ..., a22)` of the rows `a`, `b`, `c`.
#[inline]
fn det3(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    let m01 = a[0] * b[1] - b[0] * a[1];
    let m02 = a[0] * c[1] - c[0] * a[1];
    let m12 = b[0] * c[1] - c[0] * b[1];
    m01 * c[2] - m02 * b[2] + m12 * a[2]
}

/// The exact squared circumradius of the cell `p`, rounded to the nearest double (ties to even):
/// independent of the vertex order. `+inf` for four coplanar points and on overflow.
///
/// Panics on a non-finite coordinate.
pub fn exact_squared_circumradius(p: [DVec3; 4]) -> f64 {
    let coords: Vec<f64> = p.iter().flat_map(|v| v.to_array()).collect();
    let parts: Vec<(bool, u64, i64)> = coords
        .iter()
        .map(|&x| {
            assert!(x.is_finite(), "non-finite coordinate {x}");
            decompose(x)
        })
        .collect();
    // Every coordinate is an integer times 2^e0.
    let e0 = parts
        .iter()
        .filter(|&&(_, m, _)| m != 0)
        .map(|&(_, _, e)| e)
        .min()
        .unwrap_or(0);
    let int: Vec<Int> = parts
        .iter()
        .map(|&(neg, m, e)| Int::new(neg, Nat::from_u64(m).shl((e - e0) as usize)))
        .collect();
    let point = |k: usize| [&int[3 * k], &int[3 * k + 1], &int[3 * k + 2]];
    let p0 = point(0);
    // Edge vectors from p0 and their squared lengths, all exact (units of 2^e0 and 2^(2 e0)).
    let edge = |k: usize| {
        let q = point(k);
        let d = [q[0].sub(p0[0]), q[1].sub(p0[1]), q[2].sub(p0[2])];
        let sq = d[0].mul(&d[0]).add(&d[1].mul(&d[1])).add(&d[2].mul(&d[2]));
        (d, sq)
    };
    let ([ax, ay, az], a2) = edge(1);
    let ([bx, by, bz], b2) = edge(2);
    let ([cx, cy, cz], c2) = edge(3);
    let den = det3_exact([&ax, &ay, &az], [&bx, &by, &bz], [&cx, &cy, &cz]);
    if den.mag.is_zero() {
        return f64::INFINITY;
    }
    // The circumcentre is num / (2 det): num = |a|^2 (b x c) + |b|^2 (c x a) + |c|^2 (a x b).
    let num_x = det3_exact([&ay, &az, &a2], [&by, &bz, &b2], [&cy, &cz, &c2]);
    let num_y = det3_exact([&ax, &az, &a2], [&bx, &bz, &b2], [&cx, &cz, &c2]);
    let num_z = det3_exact([&ax, &ay, &a2], [&bx, &by, &b2], [&cx, &cy, &c2]);
    // R^2 = |num|^2 / (4 det^2): degree 8 over degree 6 in units of 2^e0, so 2^(2 e0) overall.
    let n = num_x
        .mag
        .mul(&num_x.mag)
        .add(&num_y.mag.mul(&num_y.mag))
        .add(&num_z.mag.mul(&num_z.mag));
    let d = den.mag.mul(&den.mag).shl(2);
    ratio_to_f64(&n, &d, 2 * e0)
}

/// `(negative, m, e)` with `x = (-1)^negative m 2^e`, `m` odd or zero.
fn decompose(x: f64) -> (bool, u64, i64) {
    let bits = x.to_bits();
    let neg = bits >> 63 == 1;
    let biased = ((bits >> 52) & 0x7ff) as i64;
    let frac = bits & ((1 << 52) - 1);
    let (m, e) = if biased == 0 {
        (frac, -1074)
    } else {
        (frac | (1 << 52), biased - 1075)
    };
    if m == 0 {
        return (neg, 0, 0);
    }
    let tz = m.trailing_zeros();
    (neg, m >> tz, e + i64::from(tz))
}

/// The 3x3 determinant of the rows `a`, `b`, `c`, exactly.
fn det3_exact(a: [&Int; 3], b: [&Int; 3], c: [&Int; 3]) -> Int {
    let minor = |u: [&Int; 3], v: [&Int; 3]| u[0].mul(v[1]).sub(&v[0].mul(u[1]));
    let m01 = minor(a, b);
    let m02 = minor(a, c);
    let m12 = minor(b, c);
    m01.mul(c[2]).sub(&m02.mul(b[2])).add(&m12.mul(a[2]))
}

/// `n / d * 2^exp2` rounded to the nearest double, ties to even (`d > 0`): subnormal results are
/// rounded at their own precision, overflow gives `+inf`.
fn ratio_to_f64(n: &Nat, d: &Nat, exp2: i64) -> f64 {
    debug_assert!(!d.is_zero());
    if n.is_zero() {
        return 0.0;
    }
    // e = floor(log2(n / d)): bits(n) - bits(d) or one less.
    let mut e = n.bits() as i64 - d.bits() as i64;
    let scaled_cmp = |e: i64| {
        if e >= 0 {
            n.cmp(&d.shl(e as usize))
        } else {
            n.shl((-e) as usize).cmp(d)
        }
    };
    if scaled_cmp(e) == Ordering::Less {
        e -= 1;
    }
    let exponent = e + exp2; // 2^exponent <= value < 2^(exponent + 1)
    if exponent > 1023 {
        return f64::INFINITY;
    }
    // Significant bits the result has at this exponent: 53, fewer for a subnormal.
    let precision = if exponent >= -1022 {
        53
    } else {
        exponent + 1075
    };
    if precision <= 0 {
        // Below 2^-1074: at most half the smallest subnormal, which rounds to 0 (a tie goes to
        // the even 0), unless the value exceeds 2^-1075.
        return if precision == 0 && scaled_cmp(e) == Ordering::Greater {
            f64::from_bits(1)
        } else {
            0.0
        };
    }
    // q = floor(n 2^s / d) has exactly `precision` bits.
    let s = precision - 1 - e;
    let (num, den) = if s >= 0 {
        (n.shl(s as usize), d.clone())
    } else {
        (n.clone(), d.shl((-s) as usize))
    };
    let (mut q, rem) = num.div_small_quotient(&den, precision as u32);
    match rem.shl(1).cmp(&den) {
        Ordering::Greater => q += 1,
        Ordering::Equal => q += q & 1,
        Ordering::Less => {}
    }
    // q <= 2^53 is exact in a double, and so is the product (the scale is a power of two in
    // range and the result representable, or it overflows to +inf as it should).
    q as f64 * pow2(exponent - precision + 1)
}

/// `2^k` for `-1074 <= k <= 1023`.
fn pow2(k: i64) -> f64 {
    debug_assert!((-1074..=1023).contains(&k));
    if k >= -1022 {
        f64::from_bits(((k + 1023) as u64) << 52)
    } else {
        f64::from_bits(1 << (k + 1074))
    }
}

/// An unsigned big integer: little-endian 64-bit limbs, no high zero limbs (zero is empty).
#[derive(Debug, Clone, PartialEq, Eq)]
struct Nat(Vec<u64>);

impl Nat {
    fn from_u64(x: u64) -> Self {
        let mut n = Nat(vec![x]);
        n.trim();
        n
    }

    fn trim(&mut self) {
        while self.0.last() == Some(&0) {
            self.0.pop();
        }
    }

    fn is_zero(&self) -> bool {
        self.0.is_empty()
    }

    /// The number of significant bits (0 for zero).
    fn bits(&self) -> usize {
        self.0
            .last()
            .map_or(0, |&top| 64 * self.0.len() - top.leading_zeros() as usize)
    }

    fn add(&self, other: &Nat) -> Nat {
        let (long, short) = if self.0.len() >= other.0.len() {
            (self, other)
        } else {
            (other, self)
        };
        let mut out = Vec::with_capacity(long.0.len() + 1);
        let mut carry = false;
        for (k, &x) in long.0.iter().enumerate() {
            let y = short.0.get(k).copied().unwrap_or(0);
            let (s1, c1) = x.overflowing_add(y);
            let (s2, c2) = s1.overflowing_add(u64::from(carry));
            out.push(s2);
            carry = c1 || c2;
        }
        if carry {
            out.push(1);
        }
        Nat(out)
    }

    /// `self - other`, for `self >= other`.
    fn sub(&self, other: &Nat) -> Nat {
        debug_assert!(self.cmp(other) != Ordering::Less);
        let mut out = Vec::with_capacity(self.0.len());
        let mut borrow = false;
        for (k, &x) in self.0.iter().enumerate() {
            let y = other.0.get(k).copied().unwrap_or(0);
            let (d1, b1) = x.overflowing_sub(y);
            let (d2, b2) = d1.overflowing_sub(u64::from(borrow));
            out.push(d2);
            borrow = b1 || b2;
        }
        debug_assert!(!borrow);
        let mut n = Nat(out);
        n.trim();
        n
    }

    fn mul(&self, other: &Nat) -> Nat {
        if self.is_zero() || other.is_zero() {
            return Nat(Vec::new());
        }
        let mut out = vec![0u64; self.0.len() + other.0.len()];
        for (i, &x) in self.0.iter().enumerate() {
            let mut carry = 0u128;
            for (j, &y) in other.0.iter().enumerate() {
                let t = u128::from(x) * u128::from(y) + u128::from(out[i + j]) + carry;
                out[i + j] = t as u64;
                carry = t >> 64;
            }
            out[i + other.0.len()] = carry as u64;
        }
        let mut n = Nat(out);
        n.trim();
        n
    }

    fn shl(&self, bits: usize) -> Nat {
        if self.is_zero() {
            return Nat(Vec::new());
        }
        let (limbs, rest) = (bits / 64, (bits % 64) as u32);
        let mut out = vec![0u64; limbs];
        out.reserve(self.0.len() + 1);
        if rest == 0 {
            out.extend_from_slice(&self.0);
        } else {
            let mut high = 0u64;
            for &x in &self.0 {
                out.push((x << rest) | high);
                high = x >> (64 - rest);
            }
            out.push(high);
        }
        let mut n = Nat(out);
        n.trim();
        n
    }

    fn cmp(&self, other: &Nat) -> Ordering {
        self.0
            .len()
            .cmp(&other.0.len())
            .then_with(|| self.0.iter().rev().cmp(other.0.iter().rev()))
    }

    /// `(q, r)` with `self = q d + r`, `r < d`, for a quotient known to be below `2^bits`
    /// (`bits <= 63`): binary long division.
    fn div_small_quotient(&self, d: &Nat, bits: u32) -> (u64, Nat) {
        debug_assert!(bits <= 63 && self.cmp(&d.shl(bits as usize)) == Ordering::Less);
        let mut q = 0u64;
        let mut r = self.clone();
        for i in (0..bits).rev() {
            let t = d.shl(i as usize);
            if r.cmp(&t) != Ordering::Less {
                r = r.sub(&t);
                q |= 1 << i;
            }
        }
        (q, r)
    }
}

/// A signed big integer: sign and magnitude (zero is never negative).
#[derive(Debug, Clone, PartialEq, Eq)]
struct Int {
    neg: bool,
    mag: Nat,
}

impl Int {
    fn new(neg: bool, mag: Nat) -> Self {
        let neg = neg && !mag.is_zero();
        Int { neg, mag }
    }

    fn add(&self, other: &Int) -> Int {
        if self.neg == other.neg {
            return Int::new(self.neg, self.mag.add(&other.mag));
        }
        match self.mag.cmp(&other.mag) {
            Ordering::Less => Int::new(other.neg, other.mag.sub(&self.mag)),
            _ => Int::new(self.neg, self.mag.sub(&other.mag)),
        }
    }

    fn sub(&self, other: &Int) -> Int {
        self.add(&Int::new(!other.neg, other.mag.clone()))
    }

    fn mul(&self, other: &Int) -> Int {
        Int::new(self.neg != other.neg, self.mag.mul(&other.mag))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synthetic::SplitMix64;

    /// The flat sapling cell of `voxr_treecloud2013_sapling.xyz` (the CGAL backend's test
    /// `nearly_flat_cell_gets_its_exact_radius`): reference from Python's `fractions.Fraction`.
    const SAPLING: [DVec3; 4] = [
        DVec3::new(0.029409, 0.011623, 0.96),
        DVec3::new(0.030642, 0.025712, 0.97),
        DVec3::new(0.03707, 0.018051, 0.96),
        DVec3::new(0.022981, 0.019284, 0.97),
    ];
    const SAPLING_SQ_RADIUS: f64 = 2.441_368_417_583_223_6e-4;

    /// The 24 orderings of four vertices.
    fn permutations() -> Vec<[usize; 4]> {
        let mut out = Vec::new();
        for a in 0..4 {
            for b in 0..4 {
                for c in 0..4 {
                    for d in 0..4 {
                        let p = [a, b, c, d];
                        let mut s = p;
                        s.sort_unstable();
                        if s == [0, 1, 2, 3] {
                            out.push(p);
                        }
                    }
                }
            }
        }
        out
    }

    fn ulps(a: f64, b: f64) -> u64 {
        assert!(a > 0.0 && b > 0.0);
        a.to_bits().abs_diff(b.to_bits())
    }

    #[test]
    fn flat_sapling_cell_gets_its_exact_radius() {
        assert!(is_nearly_flat(SAPLING));
        let r = squared_circumradius(SAPLING);
        approx::assert_relative_eq!(r, SAPLING_SQ_RADIUS, max_relative = 1e-12);
        // The double formula is far off (or infinite) in some vertex order.
        let worst = permutations()
            .into_iter()
            .map(|p| kernel_squared_radius(p.map(|k| SAPLING[k])))
            .map(|k| {
                if k.is_finite() {
                    (k / r - 1.0).abs()
                } else {
                    f64::INFINITY
                }
            })
            .fold(0.0, f64::max);
        assert!(worst > 1e-3, "{worst}");
    }

    #[test]
    fn permutations_agree_on_flat_cells() {
        let mut rng = SplitMix64(5);
        let mut cells = vec![SAPLING];
        // Four points of a decimal grid on (or next to) the plane z = 0.3 x + 0.7 y + 0.1.
        while cells.len() < 200 {
            let cell = [(); 4].map(|()| {
                let x = rng.below(1000) as f64 * 0.001;
                let y = rng.below(1000) as f64 * 0.001;
                DVec3::new(x, y, 0.3 * x + 0.7 * y + 0.1)
            });
            if is_nearly_flat(cell) && exact_squared_circumradius(cell).is_finite() {
                cells.push(cell);
            }
        }
        for cell in cells {
            let r = squared_circumradius(cell);
            assert!(r.is_finite() && r > 0.0);
            for p in permutations() {
                let q = p.map(|k| cell[k]);
                if is_nearly_flat(q) {
                    assert_eq!(squared_circumradius(q).to_bits(), r.to_bits(), "{q:?}");
                }
                assert_eq!(
                    exact_squared_circumradius(q).to_bits(),
                    r.to_bits(),
                    "{q:?}"
                );
            }
        }
    }

    /// `|det| / (|a| |b| |c|)` of the cell, in doubles: 1 for three orthogonal edges, the flatness
    /// test's ratio.
    fn quality([p0, p1, p2, p3]: [DVec3; 4]) -> f64 {
        let (a, b, c) = (p1 - p0, p2 - p0, p3 - p0);
        a.dot(b.cross(c)).abs() / (a.length() * b.length() * c.length())
    }

    #[test]
    fn well_shaped_cells_agree_with_the_double_formula() {
        let mut rng = SplitMix64(17);
        let mut tested = 0;
        let mut worst = 0;
        for k in 0..4_000 {
            // Cells near the origin, and far from it (offsets large against the extent make
            // the coordinate differences exact, Sterbenz). Well-shaped: |det| >= 0.3 |a| |b| |c|.
            let (scale, offset) = [
                (1e-3, 0.0),
                (1.0, 0.0),
                (37.5, 0.0),
                (1e3, 3e5),
                (0.25, 700.0),
            ][k % 5];
            let cell = [(); 4].map(|()| rng.unit_point() * scale + DVec3::splat(offset));
            if is_nearly_flat(cell) {
                continue;
            }
            let fast = kernel_squared_radius(cell);
            assert_eq!(squared_circumradius(cell), fast);
            if quality(cell) < 0.3 {
                continue;
            }
            tested += 1;
            let exact = exact_squared_circumradius(cell);
            worst = worst.max(ulps(fast, exact));
        }
        assert!(tested > 1_500, "{tested}");
        assert!(worst <= 16, "the double formula is {worst} ulps off");
        eprintln!("{tested} cells, double formula at most {worst} ulps from the exact value");
    }

    #[test]
    fn regular_tetrahedron() {
        // Alternate corners of the cube [-1, 1]^3: edge 2 sqrt 2, R^2 = 3.
        let cell = [
            DVec3::new(1.0, 1.0, 1.0),
            DVec3::new(1.0, -1.0, -1.0),
            DVec3::new(-1.0, 1.0, -1.0),
            DVec3::new(-1.0, -1.0, 1.0),
        ];
        assert_eq!(exact_squared_circumradius(cell), 3.0);
        assert_eq!(squared_circumradius(cell), 3.0);
        // Scaled by 2^-40 and shifted: exact arithmetic keeps it exact.
        let small = cell.map(|p| p * 2f64.powi(-40) + DVec3::splat(0.75));
        assert_eq!(exact_squared_circumradius(small), 3.0 * 2f64.powi(-80));
        // Edge 1: R^2 = 3/8, rounded to nearest.
        let s = 0.5f64.sqrt();
        let unit = cell.map(|p| p * (s / 2.0));
        approx::assert_relative_eq!(squared_circumradius(unit), 0.375, max_relative = 1e-15);
    }

    #[test]
    fn coplanar_cell_is_infinite() {
        let cell = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0)];
        assert!(is_nearly_flat(cell));
        assert_eq!(squared_circumradius(cell), f64::INFINITY);
    }

    #[test]
    fn rounding_is_to_nearest_even() {
        let n = |x: u64| Nat::from_u64(x);
        // 1/3: 0x3FD5555555555555.
        assert_eq!(ratio_to_f64(&n(1), &n(3), 0), 1.0 / 3.0);
        assert_eq!(ratio_to_f64(&n(2), &n(3), 10), 2.0 / 3.0 * 1024.0);
        // Ties: (2^53 + 1) / 2^53 is halfway between 1 and 1 + 2^-52: to even, 1.
        let big = n(1 << 53);
        assert_eq!(ratio_to_f64(&big.add(&n(1)), &big, 0), 1.0);
        // (2^53 + 3) / 2^53: halfway between 1 + 2^-52 and 1 + 2^-51: to even, 1 + 2^-51.
        assert_eq!(ratio_to_f64(&big.add(&n(3)), &big, 0), 1.0 + 2f64.powi(-51));
        // Just above a tie rounds up.
        let big2 = big.shl(10);
        let above = big2.add(&n(1 << 10)).add(&n(1));
        assert_eq!(ratio_to_f64(&above, &big2, 0), 1.0 + 2f64.powi(-52));
        // Extremes: overflow, subnormal, underflow.
        assert_eq!(ratio_to_f64(&n(1), &n(1), 1024), f64::INFINITY);
        assert_eq!(ratio_to_f64(&n(1), &n(1), -1074), f64::from_bits(1));
        assert_eq!(ratio_to_f64(&n(3), &n(1), -1074), f64::from_bits(3));
        assert_eq!(ratio_to_f64(&n(1), &n(2), -1074), 0.0);
        assert_eq!(ratio_to_f64(&n(3), &n(4), -1074), f64::from_bits(1));
        // Random quotients against f64 division of exactly representable operands.
        let mut rng = SplitMix64(3);
        for _ in 0..10_000 {
            let (a, b) = (rng.next_u64() >> 11, (rng.next_u64() >> 11) | 1);
            assert_eq!(ratio_to_f64(&n(a), &n(b), 0), a as f64 / b as f64);
        }
    }

    #[test]
    fn big_integer_arithmetic() {
        let mut rng = SplitMix64(9);
        for _ in 0..1_000 {
            let (a, b) = (rng.next_u64() >> 1, rng.next_u64() >> 1);
            let (x, y) = (Nat::from_u64(a), Nat::from_u64(b));
            let p = u128::from(a) * u128::from(b);
            let prod = x.mul(&y);
            let mut expect = Nat(vec![p as u64, (p >> 64) as u64]);
            expect.trim();
            assert_eq!(prod, expect);
            assert_eq!(prod.add(&x).sub(&x), prod);
            let (ia, ib) = (Int::new(false, x.clone()), Int::new(true, y.clone()));
            let s = ia.add(&ib); // a - b
            let expect = i128::from(a) - i128::from(b);
            assert_eq!(s.neg, expect < 0);
            assert_eq!(s.mag, Nat::from_u64(expect.unsigned_abs() as u64));
            assert_eq!(x.shl(70).bits(), x.bits() + 70);
        }
    }
}
