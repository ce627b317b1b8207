//! `crownshape bench`: CGAL's bare triangulation, CGAL's alpha shapes, and crownshape end to end,
//! side by side in one process, as medians of several runs.

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};

use crownshape::alpha_search::LocalOptions;
use crownshape::pipeline::prepare_with;
use crownshape::points::{read_points, recentre};
use crownshape::triangulation::{
    bench_cgal_alpha_shape, bench_cgal_delaunay, default_threads, Backend,
};
use crownshape::Params;

use super::args::{BenchArgs, BenchPart};

/// The median of `xs` (the mean of the middle two for an even count).
pub fn median(xs: &mut [f64]) -> f64 {
    xs.sort_unstable_by(f64::total_cmp);
    let n = xs.len();
    match n {
        0 => f64::NAN,
        _ if n % 2 == 1 => xs[n / 2],
        _ => 0.5 * (xs[n / 2 - 1] + xs[n / 2]),
    }
}

/// One measurement of the side-by-side table.
#[derive(Debug, Clone, Copy)]
enum Item {
    /// CGAL's bare triangulation on this many threads.
    Delaunay(usize),
    /// CGAL's alpha shape and `find_optimal_alpha(1)`.
    AlphaShape,
    /// crownshape end to end with this backend and thread count.
    Crownshape(Backend, usize),
}

/// One end-to-end run: read, triangulate, exact search, write; seconds.
fn end_to_end(input: &Path, output: &Path, backend: Backend, threads: usize) -> Result<f64> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start the thread pool")?;
    // What `reconstruct` does without --report: the facade, no interval.
    let params = Params {
        backend,
        threads,
        report: false,
        ..Params::default()
    };
    pool.install(|| {
        let start = Instant::now();
        let cloud = crownshape::read_points(input)?;
        let crown = crownshape::reconstruct_cloud(cloud, &params)?;
        crown.write(output)?;
        Ok(start.elapsed().as_secs_f64())
    })
}

/// The thread counts to measure: `--threads` as given, else 1 and all cores.
fn thread_counts(a: &BenchArgs) -> Vec<usize> {
    let mut t: Vec<usize> = if a.threads.is_empty() {
        vec![1, default_threads()]
    } else {
        a.threads
            .iter()
            .map(|&n| if n == 0 { default_threads() } else { n })
            .collect()
    };
    t.sort_unstable();
    t.dedup();
    t
}

pub fn run(a: BenchArgs) -> Result<()> {
    let runs = a.runs.max(1);
    let threads = thread_counts(&a);
    let want = |p: BenchPart| a.only.is_empty() || a.only.contains(&p);
    let scratch = std::env::temp_dir().join(format!("crownshape-bench-{}", std::process::id()));
    std::fs::create_dir_all(&scratch)
        .with_context(|| format!("cannot create {}", scratch.display()))?;
    let mesh_path = scratch.join("crown.ply");
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "| scan | points | what | backend | threads | median s | runs | vs CGAL Delaunay (1 thread) | vs CGAL alpha shape |"
    )?;
    writeln!(out, "|---|---:|---|---|---:|---:|---:|---:|---:|")?;
    let result = (|| -> Result<()> {
        let limits = super::limits(&a.limits);
        for file in &a.files {
            limits
                .check_file(file)
                .with_context(|| format!("cannot read {}", file.display()))?;
            let cloud = read_points(file)?;
            let n = cloud.points.len();
            // The CGAL backend's estimate, the larger one, covers every part of the bench.
            limits
                .check(n as u64, cloud.held_bytes, Backend::Cgal)
                .with_context(|| format!("cannot triangulate {}", file.display()))?;
            let points = recentre(&cloud.points).points;
            drop(cloud);
            let name = file.file_name().map_or_else(
                || file.display().to_string(),
                |s| s.to_string_lossy().into(),
            );
            let mut delaunay_1 = f64::NAN;
            let mut alpha_shape = f64::NAN;
            let row = |out: &mut dyn Write,
                       what: &str,
                       backend: &str,
                       t: usize,
                       s: f64,
                       d: f64,
                       al: f64|
             -> Result<()> {
                let ratio = |base: f64| {
                    if base.is_finite() {
                        format!("{:.2}", s / base)
                    } else {
                        "-".to_string()
                    }
                };
                writeln!(
                    out,
                    "| {name} | {n} | {what} | {backend} | {t} | {s:.3} | {runs} | {} | {} |",
                    ratio(d),
                    ratio(al)
                )?;
                Ok(())
            };
            // Every measurement once per round, round after round, so that a machine whose speed
            // drifts (a VM's does, by up to 40% here) slows all of them alike and the ratios hold.
            let mut items = Vec::new();
            if want(BenchPart::Delaunay) {
                items.extend(threads.iter().map(|&t| Item::Delaunay(t)));
            }
            if want(BenchPart::AlphaShape) {
                items.push(Item::AlphaShape);
            }
            if want(BenchPart::Crownshape) {
                for backend in [Backend::Cgal, Backend::Rust] {
                    if a.backends.is_empty() || a.backends.contains(&backend.as_str().to_string()) {
                        items.extend(threads.iter().map(|&t| Item::Crownshape(backend, t)));
                    }
                }
            }
            let mut seconds = vec![Vec::with_capacity(runs); items.len()];
            for _ in 0..runs {
                for (item, xs) in items.iter().zip(&mut seconds) {
                    xs.push(match *item {
                        Item::Delaunay(t) => bench_cgal_delaunay(&points, t)?,
                        Item::AlphaShape => bench_cgal_alpha_shape(&points)?.seconds,
                        Item::Crownshape(backend, t) => end_to_end(file, &mesh_path, backend, t)?,
                    });
                }
            }
            let medians: Vec<f64> = seconds.iter_mut().map(|xs| median(xs)).collect();
            for (item, &m) in items.iter().zip(&medians) {
                match *item {
                    Item::Delaunay(1) => delaunay_1 = m,
                    Item::AlphaShape => alpha_shape = m,
                    _ => {}
                }
            }
            for (item, &m) in items.iter().zip(&medians) {
                match *item {
                    Item::Delaunay(t) => row(
                        &mut out,
                        "CGAL Delaunay_triangulation_3",
                        "cgal",
                        t,
                        m,
                        delaunay_1,
                        f64::NAN,
                    )?,
                    Item::AlphaShape => row(
                        &mut out,
                        "CGAL Alpha_shape_3 + find_optimal_alpha(1)",
                        "cgal",
                        1,
                        m,
                        delaunay_1,
                        f64::NAN,
                    )?,
                    Item::Crownshape(backend, t) => row(
                        &mut out,
                        "crownshape end to end (read, triangulate, exact search, write)",
                        backend.as_str(),
                        t,
                        m,
                        delaunay_1,
                        alpha_shape,
                    )?,
                }
            }
            if want(BenchPart::Local) {
                let prepared = prepare_with(&points, Backend::Cgal, 0)?;
                let (mut start, mut repair, mut check) = (Vec::new(), Vec::new(), Vec::new());
                for _ in 0..runs {
                    let l = prepared.local(LocalOptions::default()).local;
                    start.push(l.start_s);
                    repair.push(l.repair_s);
                    check.push(l.check_s);
                }
                for (what, xs) in [
                    (
                        "local method: alpha0 (the default rule) and the start set",
                        &mut start,
                    ),
                    (
                        "local method: repair (survey, queue, cavities, shrink)",
                        &mut repair,
                    ),
                    ("local method: full manifold test of the result", &mut check),
                ] {
                    let m = median(xs);
                    row(
                        &mut out,
                        what,
                        "cgal",
                        default_threads(),
                        m,
                        delaunay_1,
                        f64::NAN,
                    )?;
                }
            }
            out.flush()?;
        }
        Ok(())
    })();
    let _ = std::fs::remove_dir_all(&scratch);
    result
}

#[cfg(test)]
mod tests {
    use super::median;

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
        assert!(median(&mut []).is_nan());
    }
}
