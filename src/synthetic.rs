//! A seeded generator: the Rust triangulator's reproducible insertion shuffle
//! (`triangulation::rust::sort`), and the synthetic clouds of the unit tests, integration tests,
//! benches and examples, instead of a `rand` dependency, so a failing case is named by its seed
//! alone.
//!
//! Crate-private: not part of the library's API. The integration tests (`tests/common/mod.rs`),
//! the benches (`benches/common/mod.rs`) and the examples include this one file with `#[path]`;
//! each uses a subset of it, hence the `dead_code` allowance.
#![allow(dead_code)]

use glam::DVec3;

/// The splitmix64 generator (Steele, Lea and Flood): 64 bits of state, one multiply-xorshift
/// finaliser per output. `SplitMix64(seed)` starts a stream.
#[derive(Debug, Clone)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`, on the 2^-53 grid.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Uniform in the unit cube `[0, 1)^3` (x, then y, then z drawn).
    pub fn unit_point(&mut self) -> DVec3 {
        DVec3::new(self.unit(), self.unit(), self.unit())
    }

    /// `n` points uniform in the unit cube.
    pub fn unit_cube(&mut self, n: usize) -> Vec<DVec3> {
        (0..n).map(|_| self.unit_point()).collect()
    }

    /// Uniform in `0..n` (`0` when `n` is 0); the modulo bias is negligible for small `n`.
    pub fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n.max(1)
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn streams_are_reproducible_and_in_range() {
        // Imported here, not at the module's top: a bench that includes this file by `#[path]`
        // drops the test and would find the import unused.
        use super::SplitMix64;
        let (mut a, mut b) = (SplitMix64(5), SplitMix64(5));
        for _ in 0..1000 {
            assert_eq!(a.next_u64(), b.next_u64());
            let u = a.unit();
            assert!((0.0..1.0).contains(&u));
            assert!(a.below(7) < 7);
            let r = a.range(-2.0, 3.0);
            assert!((-2.0..3.0).contains(&r));
            b.unit();
            b.below(7);
            b.range(-2.0, 3.0);
        }
        assert_ne!(SplitMix64(5).next_u64(), SplitMix64(6).next_u64());
    }
}
