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
        metrics: false,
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
    let scratch = std::env::temp_dir().join(format!("crownshape-bench-{}", std::process::id()));
    std::fs::create_dir_all(&scratch)
        .with_context(|| format!("cannot create {}", scratch.display()))?;
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "| scan | points | what | backend | threads | median s | runs | vs CGAL Delaunay (1 thread) | vs CGAL alpha shape |"
    )?;
    writeln!(out, "|---|---:|---|---|---:|---:|---:|---:|---:|")?;
    let result = a
        .files
        .iter()
        .try_for_each(|file| bench_file(&a, file, &scratch.join("crown.ply"), &mut out));
    let _ = std::fs::remove_dir_all(&scratch);
    result
}

/// The rows of one scan, written under the table's header.
struct Rows<'a> {
    name: String,
    points: usize,
    runs: usize,
    out: &'a mut dyn Write,
}

impl Rows<'_> {
    /// One row: `s` seconds, as ratios to `delaunay` and `alpha_shape` where they are known.
    fn row(
        &mut self,
        what: &str,
        backend: &str,
        threads: usize,
        s: f64,
        delaunay: f64,
        alpha_shape: f64,
    ) -> Result<()> {
        let ratio = |base: f64| {
            if base.is_finite() {
                format!("{:.2}", s / base)
            } else {
                "-".to_string()
            }
        };
        let (name, n, runs) = (&self.name, self.points, self.runs);
        writeln!(
            self.out,
            "| {name} | {n} | {what} | {backend} | {threads} | {s:.3} | {runs} | {} | {} |",
            ratio(delaunay),
            ratio(alpha_shape)
        )?;
        Ok(())
    }
}

/// The measurements `--only` asks for, in the order they run in each round.
fn items(a: &BenchArgs) -> Vec<Item> {
    let want = |p: BenchPart| a.only.is_empty() || a.only.contains(&p);
    let threads = thread_counts(a);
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
    items
}

/// The median seconds of every item over `runs` rounds. Every measurement runs once per round,
/// round after round, so that a machine whose speed drifts (a VM's does, by up to 40% here)
/// slows all of them alike and the ratios hold.
fn measure(
    items: &[Item],
    runs: usize,
    points: &[glam::DVec3],
    file: &Path,
    mesh_path: &Path,
) -> Result<Vec<f64>> {
    let mut seconds = vec![Vec::with_capacity(runs); items.len()];
    for _ in 0..runs {
        for (item, xs) in items.iter().zip(&mut seconds) {
            xs.push(match *item {
                Item::Delaunay(t) => bench_cgal_delaunay(points, t)?,
                Item::AlphaShape => bench_cgal_alpha_shape(points)?.seconds,
                Item::Crownshape(backend, t) => end_to_end(file, mesh_path, backend, t)?,
            });
        }
    }
    Ok(seconds.iter_mut().map(|xs| median(xs)).collect())
}

/// Every measurement of one scan, as rows.
fn bench_file(a: &BenchArgs, file: &Path, mesh_path: &Path, out: &mut dyn Write) -> Result<()> {
    let runs = a.runs.max(1);
    let limits = super::limits(&a.limits);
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
    let mut rows = Rows {
        name,
        points: n,
        runs,
        out,
    };
    let items = items(a);
    let medians = measure(&items, runs, &points, file, mesh_path)?;
    let median_of = |wanted: fn(&Item) -> bool| {
        items
            .iter()
            .zip(&medians)
            .find(|(item, _)| wanted(item))
            .map_or(f64::NAN, |(_, &m)| m)
    };
    let delaunay_1 = median_of(|i| matches!(i, Item::Delaunay(1)));
    let alpha_shape = median_of(|i| matches!(i, Item::AlphaShape));
    for (item, &m) in items.iter().zip(&medians) {
        match *item {
            Item::Delaunay(t) => rows.row(
                "CGAL Delaunay_triangulation_3",
                "cgal",
                t,
                m,
                delaunay_1,
                f64::NAN,
            )?,
            Item::AlphaShape => rows.row(
                "CGAL Alpha_shape_3 + find_optimal_alpha(1)",
                "cgal",
                1,
                m,
                delaunay_1,
                f64::NAN,
            )?,
            Item::Crownshape(backend, t) => rows.row(
                "crownshape end to end (read, triangulate, exact search, write)",
                backend.as_str(),
                t,
                m,
                delaunay_1,
                alpha_shape,
            )?,
        }
    }
    if a.only.is_empty() || a.only.contains(&BenchPart::Local) {
        bench_local(&points, &mut rows, delaunay_1)?;
    }
    rows.out.flush()?;
    Ok(())
}

/// The local method's three stages, on the CGAL triangulation of `points`.
fn bench_local(points: &[glam::DVec3], rows: &mut Rows<'_>, delaunay_1: f64) -> Result<()> {
    let prepared = prepare_with(points, Backend::Cgal, 0)?;
    let (mut start, mut repair, mut check) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..rows.runs {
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
        rows.row(what, "cgal", default_threads(), m, delaunay_1, f64::NAN)?;
    }
    Ok(())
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
