//! The forest benchmark's inputs (docs/BENCHMARKS.md): an N x N tiling of a segmented plot,
//! tile (i, j) shifted by the plot's extent plus 1 m and its ids made unique as
//! id + 1000 (N i + j).
//!
//!     cargo run --release --example tile_plot -- PLOT.laz OUT_DIR [N] [tiles|files|merged]
//!
//! `tiles` (default) writes N x N LAZ tiles with the ids as LAS 1.4 extra bytes (`treeID`,
//! float64) and the classes; `files` writes one `.xyz` per tree (its non-ground points, named by
//! its id); `merged` writes every point as one LAZ (for the bare triangulation it is compared
//! with).

#[allow(dead_code)]
#[path = "../tests/common/las.rs"]
mod las_files;

use std::path::PathBuf;

use crownshape::DVec3;
use las_files::{write_plot, IdField};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        eprintln!("usage: tile_plot PLOT.laz OUT_DIR [N] [tiles|files|merged]");
        std::process::exit(2);
    }
    let plot = PathBuf::from(&args[1]);
    let out = PathBuf::from(&args[2]);
    let n: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(10);
    let mode = args.get(4).map_or("tiles", String::as_str);
    std::fs::create_dir_all(&out).expect("the output folder");
    let cloud = crownshape::read_points(&plot).expect("the plot");
    let ids = crownshape::points::ids::read_tree_ids(&plot, None).expect("the plot's ids");
    let classes = cloud
        .classes
        .clone()
        .unwrap_or_else(|| vec![1; cloud.points.len()]);
    let lo = cloud
        .points
        .iter()
        .fold(DVec3::splat(f64::MAX), |a, p| a.min(*p));
    let hi = cloud
        .points
        .iter()
        .fold(DVec3::splat(f64::MIN), |a, p| a.max(*p));
    let step = hi - lo + DVec3::new(1.0, 1.0, 0.0);
    let field = IdField::Extra {
        name: "treeID",
        kind: 10,
        no_data: None,
    };
    let mut all = (Vec::new(), Vec::new(), Vec::new());
    let mut trees: std::collections::BTreeMap<u64, Vec<DVec3>> = Default::default();
    for i in 0..n {
        for j in 0..n {
            let shift = DVec3::new(i as f64 * step.x, j as f64 * step.y, 0.0);
            let points: Vec<DVec3> = cloud.points.iter().map(|p| *p + shift).collect();
            let tile_ids: Vec<f64> = ids
                .values
                .iter()
                .map(|&v| v + 1000.0 * (n * i + j) as f64)
                .collect();
            match mode {
                "tiles" => write_plot(
                    &out.join(format!("tile_{i}_{j}.laz")),
                    &points,
                    &classes,
                    &tile_ids,
                    field,
                ),
                "files" => {
                    for ((p, &id), &c) in points.iter().zip(&tile_ids).zip(&classes) {
                        if !id.is_nan() && c != 2 {
                            trees.entry(id as u64).or_default().push(*p);
                        }
                    }
                }
                _ => {
                    all.0.extend(points);
                    all.1.extend(&classes);
                    all.2.extend(tile_ids);
                }
            }
        }
    }
    match mode {
        "files" => {
            for (id, points) in &trees {
                let text: String = points
                    .iter()
                    .map(|p| format!("{} {} {}\n", p.x, p.y, p.z))
                    .collect();
                std::fs::write(out.join(format!("{id}.xyz")), text).expect("a tree file");
            }
            eprintln!("{} tree files in {}", trees.len(), out.display());
        }
        "merged" => {
            write_plot(&out.join("merged.laz"), &all.0, &all.1, &all.2, field);
            eprintln!(
                "{} points in {}",
                all.0.len(),
                out.join("merged.laz").display()
            );
        }
        _ => eprintln!("{} tiles in {}", n * n, out.display()),
    }
}
