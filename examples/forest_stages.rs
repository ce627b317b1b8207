//! Where a forest's per-tree time goes (docs/BENCHMARKS.md): every tree of the input plots
//! reconstructed as `crownshape forest` does (on the one worker of a pool, no report), with the
//! library's per-stage timings summed over the trees, then each tree's triangulation alone three
//! ways: CGAL's bare insertion, the CGAL backend (insertion and canonical export), the Rust
//! backend. The tables and meshes are not written.
//!
//! Usage: `cargo run --release --example forest_stages -- PLOT...` (plots with a tree id); the
//! crowns on the forest's default backend (auto), or on `CROWNSHAPE_BACKEND=cgal|rust|auto`.
use std::path::PathBuf;
use std::time::Instant;

use crownshape::triangulation::Backend;
use crownshape::triangulation::Triangulator;
use crownshape::triangulation::{bench_cgal_delaunay, CgalTriangulator, RustTriangulator};
use crownshape::{forest, reconstruct_cloud, Cloud, Format, Params, Timings};

type Result<T> = std::result::Result<T, Box<dyn std::error::Error + Send + Sync>>;

fn main() -> Result<()> {
    let inputs: Vec<PathBuf> = std::env::args().skip(1).map(PathBuf::from).collect();
    if inputs.is_empty() {
        return Err("usage: forest_stages PLOT...".into());
    }
    // One worker, as the forest runs each small tree (a crown asked for one thread anywhere
    // else builds a pool of its own).
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    pool.install(|| run(&inputs))
}

fn run(inputs: &[PathBuf]) -> Result<()> {
    let start = Instant::now();
    let plot = forest::gather(inputs, None)?;
    println!(
        "read: {} trees, {} points, {:.3} s",
        plot.trees.len(),
        plot.points,
        start.elapsed().as_secs_f64()
    );
    // The forest command's default backend (auto: by tree size), or the one named by
    // CROWNSHAPE_BACKEND.
    let backend = match std::env::var("CROWNSHAPE_BACKEND") {
        Ok(name) => name.parse::<Backend>()?,
        Err(_) => Backend::Auto,
    };
    let params = Params {
        threads: 1,
        report: false,
        backend,
        ..Params::default()
    };
    let mut sum = Timings::default();
    let (mut ok, mut failed) = (0, 0);
    let start = Instant::now();
    for tree in &plot.trees {
        let cloud = Cloud {
            source: PathBuf::from(format!("tree {}", tree.id.label)),
            points: tree.points.clone(),
            classes: tree.classes.clone(),
            format: Format::Text,
            held_bytes: 0,
            crs: None,
        };
        match reconstruct_cloud(cloud, &params) {
            Ok(crown) => {
                ok += 1;
                let t = crown.timings();
                sum.select_s += t.select_s;
                sum.triangulate_s += t.triangulate_s;
                sum.classify_s += t.classify_s;
                sum.search_s += t.search_s;
                sum.metrics_s += t.metrics_s;
                sum.total_s += t.total_s;
            }
            Err(_) => failed += 1,
        }
    }
    println!(
        "crowns: {ok} ok, {failed} failed, {:.3} s; stages (s): select {:.3} triangulate {:.3} \
         classify {:.3} search {:.3} metrics {:.3}, total {:.3}",
        start.elapsed().as_secs_f64(),
        sum.select_s,
        sum.triangulate_s,
        sum.classify_s,
        sum.search_s,
        sum.metrics_s,
        sum.total_s
    );
    let trees: Vec<_> = plot.trees.iter().filter(|t| t.points.len() >= 4).collect();
    let mut bare = 0.0;
    for tree in &trees {
        bare += bench_cgal_delaunay(&tree.points, 1).unwrap_or(0.0);
    }
    let time = |triangulator: &dyn Triangulator| {
        let start = Instant::now();
        for tree in &trees {
            let _ = triangulator.triangulate(&tree.points);
        }
        start.elapsed().as_secs_f64()
    };
    let cgal = time(&CgalTriangulator::with_threads(1));
    let rust = time(&RustTriangulator);
    println!(
        "triangulations of the {} trees of 4 points or more (s): CGAL's bare insertion {bare:.3}, \
         CGAL backend {cgal:.3}, Rust backend {rust:.3}",
        trees.len()
    );
    Ok(())
}
