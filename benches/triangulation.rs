//! Triangulation speed, both backends: a seeded uniform cloud, `rtls_pc_tree_leafon.txt` (75,812
//! points) and, with `CROWNSHAPE_BENCH_PLOT=1`, the 1,544,202-point `treeiso_lpine_plot.laz`
//! (about 15 s per run, so 10 samples per backend take minutes). Real scans are read from
//! `$CROWNSHAPE_DATA` or `../shared/data` and skipped when missing. The points are recentred as
//! the pipeline does. Run: `cargo bench --bench triangulation`.

mod common;

use std::time::Duration;

use common::{backends, scan, uniform_cloud};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use glam::DVec3;

fn bench_set(c: &mut Criterion, group: &str, points: &[DVec3], samples: usize, secs: u64) {
    let mut g = c.benchmark_group(group);
    g.sample_size(samples)
        .measurement_time(Duration::from_secs(secs))
        .warm_up_time(Duration::from_millis(500));
    for backend in backends() {
        g.bench_with_input(
            BenchmarkId::new(backend.as_str(), points.len()),
            points,
            |b, p| {
                let t = backend.triangulator();
                b.iter(|| t.triangulate(p).expect("triangulation"));
            },
        );
    }
    g.finish();
}

fn triangulation(c: &mut Criterion) {
    let uniform = uniform_cloud(100_000);
    bench_set(c, "uniform", &uniform, 10, 8);
    if let Some(points) = scan("rtls_pc_tree_leafon.txt") {
        bench_set(c, "rtls_pc_tree_leafon", &points, 10, 8);
    }
    if std::env::var("CROWNSHAPE_BENCH_PLOT").as_deref() == Ok("1") {
        if let Some(points) = scan("treeiso_lpine_plot.laz") {
            bench_set(c, "treeiso_lpine_plot", &points, 10, 150);
        }
    }
}

criterion_group!(benches, triangulation);
criterion_main!(benches);
