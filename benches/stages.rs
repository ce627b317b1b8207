//! The Rust-side stages after the triangulation, one by one, on `rtls_pc_tree_leafon.txt` and
//! `treegraph_wood38m_leafoff.txt` (read from `$CROWNSHAPE_DATA` or `../shared/data`, skipped
//! when missing) and on a seeded uniform cloud: the vertex stars, the radii, the interval, the
//! exact search (covering alpha, sweep, full check), the full manifold check alone, extracting
//! the crown (volume, area, compact mesh) and encoding it as binary PLY. Each scan is triangulated
//! once, by the first backend this build has (CGAL when it is there). Run:
//! `cargo bench --bench stages`.

mod common;

use std::time::Duration;

use common::{backends, scan, uniform_cloud};
use criterion::{criterion_group, criterion_main, Criterion};
use crownshape::alpha_search::{exact, Criterion as Accept};
use crownshape::classification::{Interval, Radii};
use crownshape::manifold;
use crownshape::output::{encode_mesh, MeshFormat, WriteOptions};
use crownshape::pipeline::{prepare, Search};
use crownshape::triangulation::Complex;
use glam::DVec3;

fn bench_stages(c: &mut Criterion, group: &str, points: &[DVec3]) {
    let Some(&backend) = backends().first() else {
        eprintln!("skipping {group}: no backend");
        return;
    };
    let p = prepare(points, backend).expect("triangulation");
    let (t, k, r) = (&p.triangulation, &p.complex, &p.radii);
    let pts = &p.recentred.points;
    let search = || exact(t, k, r, p.interval(), Accept::default(), &mut |_| {});
    let found = search().expect("a valid alpha");
    let crown = p.extract(found.clone());
    let mesh = p.mesh(&crown);

    let mut g = c.benchmark_group(group);
    g.sample_size(20)
        .measurement_time(Duration::from_secs(4))
        .warm_up_time(Duration::from_millis(500));
    g.bench_function("stars", |b| b.iter(|| Complex::new(t)));
    g.bench_function("radii", |b| b.iter(|| Radii::new(t)));
    g.bench_function("interval", |b| b.iter(|| Interval::new(t, pts, r)));
    g.bench_function("exact_search", |b| b.iter(search));
    g.bench_function("full_check", |b| {
        b.iter(|| manifold::check(t, k, &found.interior))
    });
    g.bench_function("extract", |b| b.iter(|| p.extract(found.clone())));
    g.bench_function("crown_default", |b| {
        b.iter(|| p.crown(Search::Exact, Accept::default(), &mut |_| {}))
    });
    g.bench_function("encode_ply", |b| {
        b.iter(|| {
            let mut bytes = Vec::new();
            let name = std::path::Path::new("crown.ply");
            encode_mesh(
                &mut bytes,
                &mesh,
                MeshFormat::Ply,
                &WriteOptions::default(),
                name,
            )
            .expect("encode");
            bytes
        })
    });
    g.finish();
}

fn stages(c: &mut Criterion) {
    let uniform = uniform_cloud(100_000);
    bench_stages(c, "stages_uniform", &uniform);
    for (group, file) in [
        ("stages_rtls", "rtls_pc_tree_leafon.txt"),
        ("stages_treegraph", "treegraph_wood38m_leafoff.txt"),
    ] {
        if let Some(points) = scan(file) {
            bench_stages(c, group, &points);
        }
    }
}

criterion_group!(benches, stages);
criterion_main!(benches);
