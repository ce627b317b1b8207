//! Seeded synthetic clouds for tests that need many varied inputs.

use super::synthetic::SplitMix64;
use glam::DVec3;

/// How many kinds [`cloud`] makes.
pub const KINDS: usize = 5;

/// A seeded synthetic cloud of one of [`KINDS`] kinds (between 200 and 2,000 points): a box, a
/// noisy sphere shell, three far-apart clusters, a stick-and-blob "tree", a flat slab on a grid.
pub fn cloud(kind: usize, seed: u64) -> Vec<DVec3> {
    cloud_of(kind, seed, 200, 2000)
}

/// [`cloud`] with between `min` and `max` points (`min < max`).
pub fn cloud_of(kind: usize, seed: u64, min: usize, max: usize) -> Vec<DVec3> {
    let mut rng = SplitMix64(seed);
    let n = min + rng.below((max - min) as u64) as usize;
    let mut u = || rng.unit();
    (0..n)
        .map(|i| match kind {
            // uniform in a box
            0 => DVec3::new(u(), u(), u() * 0.5),
            // a noisy sphere shell
            1 => {
                let (z, phi) = (2.0 * u() - 1.0, std::f64::consts::TAU * u());
                let r = (1.0 - z * z).sqrt();
                DVec3::new(r * phi.cos(), r * phi.sin(), z) * (1.0 + 0.05 * u())
            }
            // three clusters far apart, of different densities
            2 => {
                let c = [
                    DVec3::ZERO,
                    DVec3::new(5.0, 0.0, 0.0),
                    DVec3::new(0.0, 7.0, 3.0),
                ][i % 3];
                c + DVec3::new(u(), u(), u()) * (1.0 + (i % 3) as f64)
            }
            // a "tree": a noisy stem and branches as line segments, plus a blob of leaves
            3 => {
                let t = u();
                match i % 4 {
                    0 => DVec3::new(0.02 * u(), 0.02 * u(), 3.0 * t),
                    1 => DVec3::new(t, 0.3 * t, 2.0 + t) + DVec3::splat(0.03 * u()),
                    2 => DVec3::new(-0.8 * t, t, 2.5 + 0.5 * t) + DVec3::splat(0.03 * u()),
                    _ => {
                        DVec3::new(0.0, 0.0, 3.2)
                            + DVec3::new(u() - 0.5, u() - 0.5, u() - 0.5) * 1.5
                    }
                }
            }
            // a nearly flat slab with a few points off it, on a coarse grid (many ties)
            _ => DVec3::new(
                (u() * 20.0).floor() / 20.0,
                (u() * 20.0).floor() / 20.0,
                if i % 17 == 0 {
                    u()
                } else {
                    0.01 * (u() * 4.0).floor()
                },
            ),
        })
        .collect()
}

/// `n` points evenly spread on a sphere (a Fibonacci spiral).
pub fn sphere(n: usize, centre: DVec3, radius: f64) -> Vec<DVec3> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let phi = golden * i as f64;
            centre + radius * DVec3::new(r * phi.cos(), r * phi.sin(), z)
        })
        .collect()
}
