//! What the criterion benches share: finding the real scans and the backends this build has.

use crownshape::points::{read_points, recentre};
use crownshape::triangulation::Backend;
use glam::DVec3;

// The one data-folder lookup, shared with the integration tests.
#[path = "../../tests/common/data.rs"]
#[allow(dead_code)]
mod data;

// The library's seeded generator (crate-private there), shared by path.
#[path = "../../src/synthetic.rs"]
mod synthetic;

use synthetic::SplitMix64;

/// The scan `name`'s points, recentred as the pipeline does; `None` (with a notice) when the
/// scans folder or the file is not there. A missing folder fails under `CROWNSHAPE_REQUIRE_DATA=1`
/// ([`data::data_dir`]).
pub fn scan(name: &str) -> Option<Vec<DVec3>> {
    let path = data::data_dir()?.join(name);
    if !path.is_file() {
        eprintln!("skipping {name}: not found at {}", path.display());
        return None;
    }
    Some(recentre(&read_points(&path).ok()?.points).points)
}

/// Only the backends this build has.
pub fn backends() -> Vec<Backend> {
    Backend::ALL
        .into_iter()
        .filter(|b| {
            b.triangulator()
                .triangulate(&[DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z])
                .is_ok()
        })
        .collect()
}

/// `n` seeded points uniform in a 10 m cube: the synthetic cloud every bench also runs on.
pub fn uniform_cloud(n: usize) -> Vec<DVec3> {
    let mut rng = SplitMix64(1);
    (0..n).map(|_| rng.unit_point() * 10.0).collect()
}
