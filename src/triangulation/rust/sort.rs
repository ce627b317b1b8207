//! Insertion order: biased randomized insertion order (BRIO) rounds, each sorted along a Hilbert
//! curve, as CGAL's `spatial_sort` does (`Multiscale_sort` over `Hilbert_sort_3`, ratio 1/8,
//! rounds of at most 64 points not split further).
//!
//! The order only affects speed: the perturbed Delaunay triangulation is unique, so it does not
//! depend on the insertion order. Here the Hilbert order is the order of 63-bit Hilbert keys on a
//! 2^21 grid over the bounding box (Skilling's transpose algorithm) rather than CGAL's median
//! splits; both are Hilbert curve orders, and the result is reproducible (the shuffle is seeded).

use glam::DVec3;

use crate::synthetic::SplitMix64;

/// Bits per axis of the finest Hilbert grid (3 x 21 = 63 bits of key).
const BITS: u32 = 21;
/// Bits per axis of the coarsest grid: 2^12 cells, for clouds of fewer than 64 points.
const MIN_BITS: u32 = 4;
/// CGAL's `Multiscale_sort` ratio: each round keeps the first 1/8 for the coarser rounds.
const RATIO_DENOMINATOR: usize = 8;
/// CGAL's `Multiscale_sort` threshold: below it a prefix is not split further.
const THRESHOLD: usize = 64;
const SHUFFLE_SEED: u64 = 0xC0FF_EE00_B210;

/// A BRIO permutation of `points`' indices: a seeded shuffle, then rounds `[n/8^(k+1), n/8^k)`
/// (the smallest prefix whole), each sorted along the Hilbert curve of the bounding box.
pub fn brio_order(points: &[DVec3]) -> Vec<u32> {
    let n = points.len();
    let mut order: Vec<u32> = (0..n as u32).collect();
    let mut rng = SplitMix64(SHUFFLE_SEED);
    for i in (1..n).rev() {
        let j = rng.below(i as u64 + 1) as usize;
        order.swap(i, j);
    }
    let Some(grid) = Grid::new(points, grid_bits(n)) else {
        return order;
    };
    let mut keyed: Vec<(u64, u32)> = order
        .iter()
        .map(|&i| (grid.key(points[i as usize]), i))
        .collect();
    let mut end = n;
    loop {
        let begin = if end > THRESHOLD {
            end / RATIO_DENOMINATOR
        } else {
            0
        };
        keyed[begin..end].sort_unstable();
        if begin == 0 {
            break;
        }
        end = begin;
    }
    keyed.into_iter().map(|(_, i)| i).collect()
}

/// Bits per axis for `n` points: 64 to 512 grid cells per point (two bits beyond `log8 n`), so a
/// small tree's keys take a few steps, not 21, while cells holding several points stay rare.
fn grid_bits(n: usize) -> u32 {
    let log8 = (usize::BITS - n.leading_zeros()).div_ceil(3);
    (log8 + 2).clamp(MIN_BITS, BITS)
}

/// The bounding box mapped onto the integer grid `0..2^bits` on each axis.
struct Grid {
    lo: DVec3,
    scale: DVec3,
    bits: u32,
}

impl Grid {
    fn new(points: &[DVec3], bits: u32) -> Option<Self> {
        let first = *points.first()?;
        let (lo, hi) = points
            .iter()
            .fold((first, first), |(lo, hi), &p| (lo.min(p), hi.max(p)));
        let extent = hi - lo;
        let cells = ((1u64 << bits) - 1) as f64;
        let scale = DVec3::new(
            axis_scale(extent.x, cells),
            axis_scale(extent.y, cells),
            axis_scale(extent.z, cells),
        );
        Some(Self { lo, scale, bits })
    }

    fn key(&self, p: DVec3) -> u64 {
        let max = (1u32 << self.bits) - 1;
        let g = (p - self.lo) * self.scale;
        let axis = |v: f64| {
            // Clamped, so rounding at the top of the box (or a non-finite extent) stays on the grid.
            if v.is_finite() {
                (v.max(0.0) as u32).min(max)
            } else {
                0
            }
        };
        hilbert_key([axis(g.x), axis(g.y), axis(g.z)], self.bits)
    }
}

fn axis_scale(extent: f64, cells: f64) -> f64 {
    if extent > 0.0 && extent.is_finite() {
        cells / extent
    } else {
        0.0
    }
}

/// The index of grid point `x` (each coordinate below 2^bits, bits <= 21) along the 3D Hilbert
/// curve, by Skilling's "Programming the Hilbert curve" (2004): axes to transpose, then bit
/// interleaving.
fn hilbert_key(mut x: [u32; 3], bits: u32) -> u64 {
    let m = 1u32 << (bits - 1);
    // Inverse undo excess work.
    let mut q = m;
    while q > 1 {
        let p = q - 1;
        for i in 0..3 {
            if x[i] & q != 0 {
                x[0] ^= p;
            } else {
                let t = (x[0] ^ x[i]) & p;
                x[0] ^= t;
                x[i] ^= t;
            }
        }
        q >>= 1;
    }
    // Gray encode.
    x[1] ^= x[0];
    x[2] ^= x[1];
    let mut t = 0;
    let mut q = m;
    while q > 1 {
        if x[2] & q != 0 {
            t ^= q - 1;
        }
        q >>= 1;
    }
    for v in &mut x {
        *v ^= t;
    }
    // Interleave, most significant bit first, axis 0 first.
    let mut key = 0u64;
    for b in (0..bits).rev() {
        for v in x {
            key = (key << 1) | u64::from((v >> b) & 1);
        }
    }
    key
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Consecutive points of the Hilbert curve are grid neighbours (it is a continuous curve).
    #[test]
    fn hilbert_keys_walk_the_grid_by_unit_steps() {
        // On the coarse sub-grid of the top 3 bits the curve visits the 512 cells in unit steps.
        let shift = BITS - 3;
        let mut cells: Vec<(u64, [i64; 3])> = Vec::new();
        for x in 0..8u32 {
            for y in 0..8u32 {
                for z in 0..8u32 {
                    let k = hilbert_key([x << shift, y << shift, z << shift], BITS);
                    assert_eq!(hilbert_key([x, y, z], 3), k >> (3 * shift), "coarse grid");
                    cells.push((k, [x, y, z].map(i64::from)));
                }
            }
        }
        cells.sort_unstable();
        cells.dedup_by_key(|c| c.0);
        assert_eq!(cells.len(), 512, "keys are distinct");
        for w in cells.windows(2) {
            let d: i64 = (0..3).map(|i| (w[0].1[i] - w[1].1[i]).abs()).sum();
            assert_eq!(d, 1, "{:?} -> {:?}", w[0].1, w[1].1);
        }
    }

    #[test]
    fn brio_is_a_permutation_with_sorted_rounds() {
        let mut rng = SplitMix64(3);
        let points = rng.unit_cube(5000);
        let order = brio_order(&points);
        let mut seen = order.clone();
        seen.sort_unstable();
        assert_eq!(seen, (0..5000).collect::<Vec<u32>>());
        let grid = Grid::new(&points, grid_bits(points.len())).unwrap();
        let keys: Vec<u64> = order
            .iter()
            .map(|&i| grid.key(points[i as usize]))
            .collect();
        // The last round is [625, 5000).
        assert!(keys[625..].windows(2).all(|w| w[0] <= w[1]));
        assert_eq!(brio_order(&points), order, "seeded");
        assert!(brio_order(&[]).is_empty());
        assert_eq!(brio_order(&[DVec3::ONE; 3]).len(), 3);
    }
}
