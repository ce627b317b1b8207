//! Fuzz target for the pure-Rust triangulator: any input gives either a triangulation that passes
//! the invariant checker (incl. the perturbed Delaunay property) or a typed error, never a panic.
//!
//! The first byte picks the decoding: small integer grids (full of coplanar, cocircular and
//! cospherical subsets and duplicates), grid points scaled and offset like a georeferenced scan,
//! or raw f64 coordinates (NaN, infinities, huge and tiny values included).
//!
//! Run: `cd fuzz && RUSTC_BOOTSTRAP=1 cargo fuzz run triangulate` (cargo-fuzz needs nightly
//! features; RUSTC_BOOTSTRAP=1 enables them on a stable toolchain).
#![no_main]

use crownshape::triangulation::{check_invariants, RustTriangulator, Triangulator};
use glam::DVec3;
use libfuzzer_sys::fuzz_target;

fn decode(data: &[u8]) -> Vec<DVec3> {
    let Some((&mode, rest)) = data.split_first() else {
        return Vec::new();
    };
    match mode % 3 {
        0 => rest
            .chunks_exact(3)
            .take(200)
            .map(|c| {
                DVec3::new(
                    f64::from(c[0] % 5),
                    f64::from(c[1] % 5),
                    f64::from(c[2] % 5),
                )
            })
            .collect(),
        1 => rest
            .chunks_exact(3)
            .take(200)
            .map(|c| {
                DVec3::new(
                    5e5 + 0.001 * f64::from(c[0]),
                    5e6 + 0.001 * f64::from(c[1]),
                    100.0 + 0.001 * f64::from(c[2] % 16),
                )
            })
            .collect(),
        _ => rest
            .chunks_exact(24)
            .take(100)
            .map(|c| {
                let f = |k: usize| {
                    let mut b = [0u8; 8];
                    b.copy_from_slice(&c[8 * k..8 * k + 8]);
                    f64::from_le_bytes(b)
                };
                DVec3::new(f(0), f(1), f(2))
            })
            .collect(),
    }
}

fuzz_target!(|data: &[u8]| {
    let points = decode(data);
    if let Ok(t) = RustTriangulator.triangulate(&points) {
        if let Err(e) = check_invariants(&t, &points) {
            panic!("invariants: {e}\npoints: {points:?}");
        }
    }
});
