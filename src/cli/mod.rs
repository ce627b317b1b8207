//! The command line: parse, validate, run the pipeline, report. Library errors arrive typed and
//! are given context here; [`exit_code_for`] maps them to the documented exit codes.

mod args;
mod bench;
pub mod exit;
mod progress;
mod signals;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::Parser;

use crownshape::alpha_search::{
    covering_alpha, exact, spectrum, Alpha0, Criterion, LocalOptions, NoValidAlpha,
};
use crownshape::limits::{available_memory, Limits, ResourceError};
use crownshape::output::{
    check_target, same_file, write_atomically, write_mesh, write_points, MeshFormat, PointFormat,
    Report, Timings, WriteError, WriteOptions,
};
use crownshape::pipeline::{prepare_with, Prepared, Search};
use crownshape::points::{quiet_parser_panics, read_points, Format, ReadError};
use crownshape::triangulation::{canonical_tets, write_tets, Backend, TriangulationError};

use args::{
    BackendArg, Cli, Command, InputArgs, LimitArgs, MethodArg, ReconstructArgs, SearchArg,
    SpectrumArgs, TriangulateArgs,
};
use progress::{note, Stage};

/// A mistake in the arguments, found before any work.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(String);

/// Parse the arguments and run; every error has been turned into an exit code and a message.
pub fn main() -> ExitCode {
    // Panics inside the guarded third-party parsers are reported as read errors: keep their
    // panic text off stderr. Any other panic is a bug: printed in full, then exit code 3.
    quiet_parser_panics();
    signals::install();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // --help and --version print to stdout and succeed; usage errors exit 2.
            let _ = e.print();
            return ExitCode::from(e.exit_code().clamp(0, 255) as u8);
        }
    };
    let outcome = std::panic::catch_unwind(|| run(cli)).unwrap_or_else(|_| {
        Err(anyhow::anyhow!(
            "internal error (a bug in crownshape; the panic message is above): please report it"
        ))
    });
    match outcome {
        Ok(code) => code,
        Err(err) => {
            if is_broken_pipe(&err) {
                return exit::code(exit::SUCCESS);
            }
            eprintln!("crownshape: error: {err:#}");
            exit::code(exit_code_for(&err))
        }
    }
}

fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Reconstruct(a) => reconstruct(a),
        Command::Interval(a) => interval(a),
        Command::Triangulate(a) => triangulate(a),
        Command::Spectrum(a) => spectrum(a),
        Command::Bench(a) => {
            bench::run(a)?;
            Ok(exit::code(exit::SUCCESS))
        }
    }
}

/// The documented exit code for an error chain.
pub fn exit_code_for(err: &anyhow::Error) -> u8 {
    for cause in err.chain() {
        if cause.is::<NoValidAlpha>() {
            return exit::NO_VALID_ALPHA;
        }
        if cause.is::<ResourceError>() {
            return exit::INTERNAL;
        }
        if cause.is::<ReadError>() || cause.is::<WriteError>() || cause.is::<UsageError>() {
            return exit::BAD_INPUT;
        }
        if let Some(t) = cause.downcast_ref::<TriangulationError>() {
            return match t {
                TriangulationError::Backend { .. } => exit::INTERNAL,
                _ => exit::BAD_INPUT,
            };
        }
    }
    exit::INTERNAL
}

fn is_broken_pipe(err: &anyhow::Error) -> bool {
    err.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

fn backend(b: BackendArg) -> Backend {
    match b {
        BackendArg::Cgal => Backend::Cgal,
        BackendArg::Rust => Backend::Rust,
    }
}

fn backend_name(b: BackendArg) -> &'static str {
    match b {
        BackendArg::Cgal => "cgal",
        BackendArg::Rust => "rust",
    }
}

/// The limits the arguments ask for: `0` is no limit; without `--max-memory`, the memory
/// available now.
pub fn limits(a: &LimitArgs) -> Limits {
    let (max_memory, memory_is_default) = match a.max_memory {
        Some(0) => (None, false),
        Some(m) => (Some(m), false),
        None => (available_memory(), true),
    };
    Limits {
        max_points: (a.max_points > 0).then_some(a.max_points),
        max_memory,
        memory_is_default,
    }
}

/// The bytes of `input` its reader holds in memory while parsing: the whole file for text and
/// PLY, nothing beyond the points for LAS/LAZ (read in batches).
fn held_file_bytes(input: &Path) -> u64 {
    match Format::from_path(input) {
        Some(Format::Text | Format::Ply) => std::fs::metadata(input).map_or(0, |m| m.len()),
        _ => 0,
    }
}

/// Refuse a cloud over the limits, before it is triangulated.
fn check_limits(limits: &Limits, input: &Path, points: usize, b: BackendArg) -> Result<()> {
    limits
        .check(points as u64, held_file_bytes(input), backend(b))
        .with_context(|| format!("cannot triangulate {}", input.display()))
}

/// Read and triangulate, with spinners; returns the prepared cloud and the read time.
fn read_and_prepare(common: &InputArgs) -> Result<(Prepared, f64)> {
    progress::set_verbose(common.verbose);
    // The global pool can be set once; a second call (tests in one process) keeps the first.
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(common.threads)
        .build_global();
    let limits = limits(&common.limits);
    limits
        .check_file(&common.input)
        .with_context(|| format!("cannot read {}", common.input.display()))?;
    let start = Instant::now();
    let stage = Stage::spinner(common.quiet, &format!("reading {}", common.input.display()));
    let cloud = read_points(&common.input);
    stage.finish();
    let cloud = cloud?;
    let read_s = start.elapsed().as_secs_f64();
    check_limits(&limits, &common.input, cloud.points.len(), common.backend)?;
    let stage = Stage::spinner(
        common.quiet,
        &format!("triangulating {} points", cloud.points.len()),
    );
    let prepared = prepare_with(&cloud.points, backend(common.backend), common.threads);
    stage.finish();
    let prepared =
        prepared.with_context(|| format!("cannot triangulate {}", common.input.display()))?;
    Ok((prepared, read_s))
}

fn refuse_input(input: &Path, target: &Path, what: &str) -> Result<()> {
    if same_file(input, target) {
        bail!(UsageError(format!(
            "{what} {} is the input file; refusing to overwrite it",
            target.display()
        )));
    }
    Ok(())
}

fn default_output(input: &Path) -> PathBuf {
    let stem = input
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "crown".to_string());
    PathBuf::from(format!("{stem}.crown.ply"))
}

fn reconstruct(a: ReconstructArgs) -> Result<ExitCode> {
    let total = Instant::now();
    let input = a.common.input.clone();
    let output = a.output.clone().unwrap_or_else(|| default_output(&input));
    refuse_input(&input, &output, "output mesh")?;
    check_target(&output)?;
    let format = MeshFormat::from_path(&output)?;
    if a.ascii && format != MeshFormat::Ply {
        bail!(UsageError(format!(
            "--ascii applies to PLY output only, not {}",
            output.display()
        )));
    }
    if let Some(p) = &a.report {
        refuse_input(&input, p, "report")?;
        check_target(p)?;
    }
    if let Some(p) = &a.boundary_points {
        refuse_input(&input, p, "boundary points file")?;
        PointFormat::from_path(p)?;
        check_target(p)?;
    }
    let search = match (a.alpha, a.search) {
        (Some(alpha), _) if !(alpha.is_finite() && alpha > 0.0) => {
            bail!(UsageError(format!(
                "--alpha must be a positive finite radius, not {alpha}"
            )))
        }
        (Some(alpha), _) => Search::Fixed(alpha),
        (None, SearchArg::Exact) => Search::Exact,
        (None, SearchArg::Bisect) => Search::Bisect,
    };
    let criterion = Criterion {
        single_component: a.single_component,
    };
    let local = match a.method {
        MethodArg::Global => {
            for (given, name) in [
                (a.alpha0.is_some(), "--alpha0"),
                (a.keep_cavities, "--keep-cavities"),
                (a.no_shrink, "--no-shrink"),
                (a.carve, "--carve"),
            ] {
                if given {
                    bail!(UsageError(format!("{name} applies to --method local")));
                }
            }
            None
        }
        MethodArg::Local => {
            for (given, name) in [
                (a.alpha.is_some(), "--alpha"),
                (a.search != SearchArg::Exact, "--search"),
                (a.single_component, "--single-component"),
            ] {
                if given {
                    bail!(UsageError(format!("{name} applies to --method global")));
                }
            }
            let alpha0 = match a.alpha0 {
                Some(r) if !(r.is_finite() && r > 0.0) => bail!(UsageError(format!(
                    "--alpha0 must be a positive finite radius, not {r}"
                ))),
                Some(r) => Alpha0::Given(r),
                None => Alpha0::DEFAULT,
            };
            Some(LocalOptions {
                alpha0,
                keep_cavities: a.keep_cavities,
                shrink: !a.no_shrink,
                carve: a.carve,
                ..LocalOptions::default()
            })
        }
    };

    let (prepared, read_s) = read_and_prepare(&a.common)?;
    if let Some(options) = local {
        return reconstruct_local(&a, &output, prepared, read_s, options, total);
    }
    let start = Instant::now();
    let stage = Stage::bar(a.common.quiet, &format!("{} alpha search", search.name()));
    let crown = prepared.crown(search, criterion, &mut |f| stage.set_fraction(f));
    stage.finish();
    let crown = crown.with_context(|| format!("no crown for {}", input.display()))?;
    let search_s = start.elapsed().as_secs_f64();
    if !crown.found.valid {
        let r = &crown.found.report;
        eprintln!(
            "crownshape: warning: at alpha {} the boundary is not a valid crown: {} non-manifold \
             edges, {} non-manifold vertices, {} uncovered points, {} components; writing it anyway",
            crown.found.alpha,
            r.nonmanifold_edges,
            r.nonmanifold_vertices,
            r.uncovered_points,
            r.components
        );
    }

    let start = Instant::now();
    let mesh = prepared.mesh(&crown);
    let opts = WriteOptions { ascii: a.ascii };
    note(a.common.quiet, &format!("writing {}", output.display()));
    write_mesh(&output, &mesh, &opts)?;
    if let Some(p) = &a.boundary_points {
        note(a.common.quiet, &format!("writing {}", p.display()));
        write_points(p, &mesh.vertices, &opts)?;
    }
    let write_s = start.elapsed().as_secs_f64();
    let interval_s = interval_for_report(&prepared, a.report.is_some());
    let total_s = total.elapsed().as_secs_f64();
    let timings = Timings {
        read_s,
        triangulate_s: prepared.triangulate_s,
        classify_s: prepared.classify_s,
        interval_s,
        search_s,
        write_s,
        total_s,
    };
    if let Some(p) = &a.report {
        let report = Report::new(
            &input,
            backend_name(a.common.backend),
            &prepared,
            &crown,
            search.name(),
            criterion.name(),
            timings,
        );
        report.write(p)?;
    }
    if !a.common.quiet {
        eprintln!(
            "crownshape: {}: {} points, alpha {:.6}, {} points on boundary, {} faces, volume {:.4}, \
             area {:.4}, genus {}, {:.2} s -> {}",
            input.display(),
            prepared.triangulation.vertex_of_point.len(),
            crown.found.alpha,
            crown.vertex_points.len(),
            crown.faces.len(),
            crown.volume,
            crown.area,
            crown
                .found
                .report
                .genus
                .map_or_else(|| "-".to_string(), |g| g.to_string()),
            total_s,
            output.display()
        );
    }
    Ok(exit::code(exit::SUCCESS))
}

fn alpha0_rule(rule: Alpha0) -> String {
    match rule {
        Alpha0::Given(r) => format!("given {r}"),
        Alpha0::SpacingMultiple(m) => format!("{m} x median nearest-neighbour spacing"),
        Alpha0::Quantile(q) => format!("{q} quantile of the cell radii"),
        Alpha0::Coverage(q) => format!("radius covering a share {q} of the points"),
        Alpha0::Auto {
            spacing_multiple,
            coverage,
        } => format!(
            "max({spacing_multiple} x median nearest-neighbour spacing, radius covering a share \
             {coverage} of the points)"
        ),
    }
}

fn reconstruct_local(
    a: &ReconstructArgs,
    output: &Path,
    prepared: Prepared,
    read_s: f64,
    options: LocalOptions,
    total: Instant,
) -> Result<ExitCode> {
    let input = &a.common.input;
    let start = Instant::now();
    let stage = Stage::spinner(a.common.quiet, "local alpha repair");
    let local = prepared.local(options);
    stage.finish();
    let local_s = start.elapsed().as_secs_f64();
    let stage = Stage::spinner(a.common.quiet, "global alpha, for comparison");
    let global = prepared
        .crown(Search::Exact, Criterion::default(), &mut |_| {})
        .ok();
    stage.finish();
    let crown = &local.crown;
    if !crown.found.valid {
        // The repair ends at the convex hull at worst, which is valid: this is a bug.
        let r = &crown.found.report;
        bail!(
            "the local method left {} non-manifold edges, {} non-manifold vertices and {} \
             uncovered points in {}",
            r.nonmanifold_edges,
            r.nonmanifold_vertices,
            r.uncovered_points,
            input.display()
        );
    }

    let start = Instant::now();
    let mesh = prepared.mesh(crown);
    let opts = WriteOptions { ascii: a.ascii };
    write_mesh(output, &mesh, &opts)?;
    if let Some(p) = &a.boundary_points {
        write_points(p, &mesh.vertices, &opts)?;
    }
    let write_s = start.elapsed().as_secs_f64();
    let interval_s = interval_for_report(&prepared, a.report.is_some());
    let total_s = total.elapsed().as_secs_f64();
    let timings = Timings {
        read_s,
        triangulate_s: prepared.triangulate_s,
        classify_s: prepared.classify_s,
        interval_s,
        search_s: local_s,
        write_s,
        total_s,
    };
    if let Some(p) = &a.report {
        let report = Report::new(
            input,
            backend_name(a.common.backend),
            &prepared,
            crown,
            "local",
            Criterion::default().name(),
            timings,
        )
        .for_local(&local, alpha0_rule(options.alpha0), global.as_ref());
        report.write(p)?;
    }
    if !a.common.quiet {
        let l = &local.local;
        let versus = match &global {
            Some(g) => format!(
                "global alpha {:.6}: volume {:.4}, {} faces",
                g.found.alpha,
                g.volume,
                g.faces.len()
            ),
            None => "no valid global alpha".to_string(),
        };
        eprintln!(
            "crownshape: {}: {} points, method local, alpha0 {:.6}, {} cells added, {} removed, {} \
             cavity cells filled, {} faces, volume {:.4} ({versus}), area {:.4}, genus {}, {:.2} s \
             -> {}",
            input.display(),
            prepared.triangulation.vertex_of_point.len(),
            l.alpha0,
            l.added,
            l.removed,
            l.cavity_cells,
            crown.faces.len(),
            crown.volume,
            crown.area,
            crown
                .found
                .report
                .genus
                .map_or_else(|| "-".to_string(), |g| g.to_string()),
            total_s,
            output.display()
        );
    }
    Ok(exit::code(exit::SUCCESS))
}

/// Seconds to compute the interval when a report (which names it) is wanted; nothing else in
/// `reconstruct` needs it.
fn interval_for_report(prepared: &Prepared, wanted: bool) -> f64 {
    let start = Instant::now();
    if wanted {
        prepared.interval();
    }
    start.elapsed().as_secs_f64()
}

fn interval(a: InputArgs) -> Result<ExitCode> {
    let (prepared, _) = read_and_prepare(&a)?;
    let i = prepared.interval();
    let mut out = std::io::stdout().lock();
    writeln!(out, "r_min {}", i.r_min)?;
    writeln!(out, "r_max {}", i.r_max)?;
    writeln!(out, "A {}", i.a)?;
    writeln!(out, "B {}", i.b)?;
    out.flush()?;
    Ok(exit::code(exit::SUCCESS))
}

fn spectrum(a: SpectrumArgs) -> Result<ExitCode> {
    if let Some(p) = &a.csv {
        refuse_input(&a.common.input, p, "CSV file")?;
        check_target(p)?;
    }
    let criterion = Criterion {
        single_component: a.single_component,
    };
    let (prepared, _) = read_and_prepare(&a.common)?;
    let (t, k, r) = (&prepared.triangulation, &prepared.complex, &prepared.radii);
    let found = exact(t, k, r, prepared.interval(), criterion, &mut |_| {}).ok();
    let mut extra = vec![covering_alpha(k, r)];
    extra.extend(found.as_ref().map(|f| f.alpha));
    let values = spectrum::sample_values(r, a.samples, &extra);
    let stage = Stage::bar(a.common.quiet, "sampling the spectrum");
    let rows = spectrum::curve(
        t,
        k,
        r,
        &prepared.recentred.points,
        &values,
        criterion,
        &mut |f| stage.set_fraction(f),
    );
    stage.finish();
    if let Some(p) = &a.csv {
        write_atomically(p, |w| {
            writeln!(w, "{}", spectrum::CSV_HEADER)?;
            for row in &rows {
                writeln!(w, "{}", row.csv())?;
            }
            Ok(())
        })?;
    }
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "{:>14} {:>5} {:>9} {:>8} {:>8} {:>8} {:>8} {:>9} {:>6} {:>5} {:>12}",
        "alpha",
        "valid",
        "faces",
        "bpoints",
        "nm_edges",
        "nm_verts",
        "uncover",
        "cells",
        "comps",
        "genus",
        "volume"
    )?;
    for row in &rows {
        writeln!(
            out,
            "{:>14.6} {:>5} {:>9} {:>8} {:>8} {:>8} {:>8} {:>9} {:>6} {:>5} {:>12.4}",
            row.alpha,
            if row.valid { "yes" } else { "no" },
            row.faces,
            row.boundary_points,
            row.nonmanifold_edges,
            row.nonmanifold_vertices,
            row.uncovered_points,
            row.interior_cells,
            row.components,
            row.genus.map_or_else(|| "-".to_string(), |g| g.to_string()),
            row.volume
        )?;
    }
    out.flush()?;
    if !a.common.quiet {
        match &found {
            Some(f) => eprintln!(
                "crownshape: {}: smallest valid alpha {} (exact search); every point covered from {}",
                a.common.input.display(),
                f.alpha,
                extra[0]
            ),
            None => eprintln!(
                "crownshape: {}: no valid alpha in the spectrum",
                a.common.input.display()
            ),
        }
    }
    Ok(exit::code(exit::SUCCESS))
}

fn triangulate(a: TriangulateArgs) -> Result<ExitCode> {
    if let Some(p) = &a.tets {
        refuse_input(&a.common.input, p, "tetrahedra file")?;
        check_target(p)?;
    }
    let (prepared, read_s) = read_and_prepare(&a.common)?;
    let t = &prepared.triangulation;
    if let Some(p) = &a.tets {
        let canonical = canonical_tets(t);
        note(a.common.quiet, &format!("writing {}", p.display()));
        write_atomically(p, |w| write_tets(&canonical, w))?;
    }
    let mut out = std::io::stdout().lock();
    writeln!(out, "backend {}", backend_name(a.common.backend))?;
    writeln!(out, "points {}", t.vertex_of_point.len())?;
    writeln!(out, "unique_points {}", t.num_vertices())?;
    writeln!(out, "cells {}", t.num_cells())?;
    writeln!(out, "read_s {read_s:.3}")?;
    writeln!(out, "triangulate_s {:.3}", prepared.triangulate_s)?;
    out.flush()?;
    Ok(exit::code(exit::SUCCESS))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crownshape::classification::Interval;

    #[test]
    fn errors_map_to_the_documented_exit_codes() {
        let none = NoValidAlpha {
            interval: Interval {
                r_min: 1.0,
                r_max: 2.0,
                a: 0.9,
                b: 2.2,
            },
            criterion: Criterion::default().name(),
            evaluations: 0,
            steps: Vec::new(),
        };
        let e = anyhow::Error::new(none).context("no crown for x.xyz");
        assert_eq!(exit_code_for(&e), exit::NO_VALID_ALPHA);
        let flat = anyhow::Error::new(TriangulationError::Degenerate {
            dimension: 2,
            distinct: 5,
        });
        assert_eq!(exit_code_for(&flat), exit::BAD_INPUT);
        let cpp = anyhow::Error::new(TriangulationError::Backend {
            backend: "cgal",
            message: "boom".into(),
        });
        assert_eq!(exit_code_for(&cpp), exit::INTERNAL);
        let usage = anyhow::Error::new(UsageError("bad".into()));
        assert_eq!(exit_code_for(&usage), exit::BAD_INPUT);
        let over = anyhow::Error::new(ResourceError::TooManyPoints {
            points: 10,
            limit: 5,
        })
        .context("cannot triangulate x.xyz");
        assert_eq!(exit_code_for(&over), exit::INTERNAL);
        let other = anyhow::anyhow!("something else");
        assert_eq!(exit_code_for(&other), exit::INTERNAL);
        let pipe = anyhow::Error::new(std::io::Error::from(std::io::ErrorKind::BrokenPipe));
        assert!(is_broken_pipe(&pipe.context("writing stdout")));
    }
}
