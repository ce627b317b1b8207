//! The local method measured per scan, as markdown tables on stdout (docs/LOCAL_ALPHA.md).
//!
//! ```sh
//! cargo run --release --example local_alpha_table -- FILES...           # the per-scan table
//! cargo run --release --example local_alpha_table -- --jitter FILES...  # +-0.5 mm, 5 seeds
//! ```
//!
//! The per-scan table puts the global exact crown, the local crown and CGAL's own
//! `find_optimal_alpha(1)` solid side by side, with the repair's seconds (fastest of three runs,
//! the machine may be shared) over CGAL's triangulation's (fastest of three). `CROWNSHAPE_ALPHA0`
//! replaces the default rule by a list of rules to compare, e.g.
//! `spacing:4,coverage:0.9999,auto:4,given:0.3`.

use std::path::Path;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use crownshape::alpha_search::{Alpha0, Criterion, LocalOptions};
use crownshape::pipeline::{prepare, Prepared, Search};
use crownshape::points::read_points;
use crownshape::triangulation::{alpha_shape_optimal_solid, Backend};
use glam::DVec3;

// The library's seeded generator (crate-private there), shared by path.
#[path = "../src/synthetic.rs"]
mod synthetic;

use synthetic::SplitMix64;

/// Half-width of the uniform jitter, metres.
const JITTER: f64 = 0.0005;
const SEEDS: u64 = 5;
const RUNS: usize = 3;

fn rules() -> Result<Vec<Alpha0>> {
    let Ok(spec) = std::env::var("CROWNSHAPE_ALPHA0") else {
        return Ok(vec![Alpha0::DEFAULT]);
    };
    spec.split(',')
        .map(|r| {
            let (kind, v) = r
                .split_once(':')
                .with_context(|| format!("rule {r}: expected kind:value"))?;
            let v: f64 = v.parse().with_context(|| format!("rule {r}"))?;
            Ok(match kind {
                "spacing" => Alpha0::SpacingMultiple(v),
                "quantile" => Alpha0::Quantile(v),
                "coverage" => Alpha0::Coverage(v),
                "auto" => Alpha0::Auto {
                    spacing_multiple: v,
                    coverage: crownshape::alpha_search::local::DEFAULT_COVERAGE,
                },
                "given" => Alpha0::Given(v),
                _ => bail!("unknown rule {kind}"),
            })
        })
        .collect()
}

fn name(path: &str) -> String {
    Path::new(path)
        .file_name()
        .map_or_else(|| path.to_string(), |n| n.to_string_lossy().into_owned())
}

fn options(alpha0: Alpha0) -> LocalOptions {
    LocalOptions {
        alpha0,
        shrink: std::env::var_os("CROWNSHAPE_NO_SHRINK").is_none(),
        carve: std::env::var_os("CROWNSHAPE_CARVE").is_some(),
        lookahead: std::env::var("CROWNSHAPE_LOOKAHEAD")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(1),
        ..LocalOptions::default()
    }
}

/// The fastest of [`RUNS`] triangulations, and the prepared cloud.
fn prepare_timed(points: &[DVec3]) -> Result<(Prepared, f64)> {
    let mut best = f64::INFINITY;
    let mut prepared = None;
    for _ in 0..RUNS {
        let p = prepare(points, Backend::Cgal)?;
        best = best.min(p.triangulate_s);
        prepared = Some(p);
    }
    Ok((prepared.expect("RUNS > 0"), best))
}

fn table(files: &[String]) -> Result<()> {
    println!(
        "| scan | global alpha | global volume | global faces | alpha0 | cells added | removed | \
         cavity cells | local volume | faces | genus | components | CGAL optimal volume | \
         local / CGAL | repair s | check s | triangulation s | repair / triangulation |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for f in files {
        let cloud = read_points(Path::new(f))?;
        let (prepared, tri_s) = prepare_timed(&cloud.points)?;
        let global = prepared
            .crown(Search::Exact, Criterion::default(), &mut |_| {})
            .ok();
        let (ga, gv, gf) = global.as_ref().map_or((f64::NAN, f64::NAN, 0), |g| {
            (g.found.alpha, g.volume, g.faces.len())
        });
        let cgal = alpha_shape_optimal_solid(&prepared.recentred.points)?;
        for rule in rules()? {
            let (mut repair_s, mut check_s) = (f64::INFINITY, f64::INFINITY);
            let mut local = None;
            for _ in 0..RUNS {
                let l = prepared.local(options(rule));
                repair_s = repair_s.min(l.local.start_s + l.local.repair_s);
                check_s = check_s.min(l.local.check_s);
                local = Some(l);
            }
            let local = local.expect("RUNS > 0");
            let (l, c) = (&local.local, &local.crown);
            let rep = &c.found.report;
            if !c.found.valid {
                bail!("{f}: the local crown is not valid: {rep:?}");
            }
            println!(
                "| {} | {ga:.4} | {gv:.2} | {gf} | {:.4} | {} | {} | {} | {:.2} | {} | {} | {} | \
                 {:.2} | {:.3} | {repair_s:.3} | {check_s:.3} | {tri_s:.3} | {:.0}% |",
                name(f),
                l.alpha0,
                l.added,
                l.removed,
                l.cavity_cells,
                c.volume,
                c.faces.len(),
                rep.genus.map_or("-".into(), |g| g.to_string()),
                rep.components,
                cgal.volume,
                c.volume / cgal.volume,
                100.0 * repair_s / tri_s,
            );
        }
    }
    Ok(())
}

fn jitter(points: &[DVec3], seed: u64) -> Vec<DVec3> {
    let mut rng = SplitMix64(seed);
    points
        .iter()
        .map(|p| {
            *p + DVec3::new(
                rng.range(-JITTER, JITTER),
                rng.range(-JITTER, JITTER),
                rng.range(-JITTER, JITTER),
            )
        })
        .collect()
}

fn jitter_table(files: &[String]) -> Result<()> {
    println!(
        "| scan | seed | alpha0 | local volume | local faces | global alpha | global volume | \
         global faces |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|");
    for f in files {
        let cloud = read_points(Path::new(f))?;
        let mut rows = Vec::new();
        for seed in 0..=SEEDS {
            let points = if seed == 0 {
                cloud.points.clone()
            } else {
                jitter(&cloud.points, seed)
            };
            let prepared = prepare(&points, Backend::Cgal)?;
            let rule = rules()?[0];
            let local = prepared.local(options(rule));
            let global = prepared
                .crown(Search::Exact, Criterion::default(), &mut |_| {})
                .ok();
            let (ga, gv, gf) = global.as_ref().map_or((f64::NAN, f64::NAN, 0), |g| {
                (g.found.alpha, g.volume, g.faces.len())
            });
            let seed_name = if seed == 0 {
                "none".to_string()
            } else {
                seed.to_string()
            };
            println!(
                "| {} | {seed_name} | {:.4} | {:.3} | {} | {ga:.4} | {gv:.2} | {gf} |",
                name(f),
                local.local.alpha0,
                local.crown.volume,
                local.crown.faces.len()
            );
            if std::env::var_os("CROWNSHAPE_VERBOSE").is_some() {
                let t = &prepared.triangulation;
                let pts = &prepared.recentred.points;
                let start = prepared.radii.classify(local.local.alpha0);
                eprintln!(
                    "  start volume {:.3}, added {}, removed {}, cavity cells {}",
                    crownshape::boundary::volume(t, pts, &start),
                    local.local.added,
                    local.local.removed,
                    local.local.cavity_cells
                );
            }
            rows.push((local.local.alpha0, local.crown.volume, ga, gv, gf as f64));
        }
        let spread = |k: usize| {
            let v = |r: &(f64, f64, f64, f64, f64)| [r.0, r.1, r.2, r.3, r.4][k];
            let base = v(&rows[0]);
            rows.iter()
                .map(|r| (v(r) - base).abs() / base)
                .fold(0.0, f64::max)
        };
        println!(
            "| {} | largest change | {:.2}% | {:.2}% | | {:.1}% | {:.1}% | {:.1}% |",
            name(f),
            100.0 * spread(0),
            100.0 * spread(1),
            100.0 * spread(2),
            100.0 * spread(3),
            100.0 * spread(4)
        );
    }
    Ok(())
}

fn main() -> Result<()> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let jitter_mode = args.first().is_some_and(|a| a == "--jitter");
    if jitter_mode {
        args.remove(0);
    }
    if args.is_empty() {
        bail!("usage: local_alpha_table [--jitter] FILES...");
    }
    let start = Instant::now();
    if jitter_mode {
        jitter_table(&args)?;
    } else {
        table(&args)?;
    }
    eprintln!("{:.1} s", start.elapsed().as_secs_f64());
    Ok(())
}
