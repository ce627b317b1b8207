//! Writes an N x N tiling of a point cloud (translated copies side by side in x and y, with a gap
//! of 10% of the extent) as binary PLY: large benchmark inputs made from a real scan.
//!
//! `cargo run --release --example tile_cloud -- IN OUT.ply [N]` (default N = 2).

use std::path::PathBuf;
use std::process::ExitCode;

use crownshape::output::{write_points, WriteOptions};
use crownshape::points::read_points;
use glam::DVec3;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(input), Some(output)) = (args.first(), args.get(1)) else {
        eprintln!("usage: tile_cloud IN OUT.ply [N]");
        return ExitCode::from(2);
    };
    let n: usize = match args.get(2).map(|s| s.parse()) {
        None => 2,
        Some(Ok(n)) if n >= 1 => n,
        Some(_) => {
            eprintln!("tile_cloud: N must be a positive integer");
            return ExitCode::from(2);
        }
    };
    let cloud = match read_points(&PathBuf::from(input)) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("tile_cloud: {e:#}");
            return ExitCode::from(2);
        }
    };
    let (lo, hi) = cloud.points.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let step = (hi - lo) * 1.1;
    let mut tiled = Vec::with_capacity(cloud.points.len() * n * n);
    for i in 0..n {
        for j in 0..n {
            let offset = DVec3::new(step.x * i as f64, step.y * j as f64, 0.0);
            tiled.extend(cloud.points.iter().map(|p| *p + offset));
        }
    }
    if let Err(e) = write_points(&PathBuf::from(output), &tiled, &WriteOptions::default()) {
        eprintln!("tile_cloud: {e:#}");
        return ExitCode::from(2);
    }
    eprintln!("tile_cloud: {} points -> {output}", tiled.len());
    ExitCode::SUCCESS
}
