//! The command line: parse, validate, run the pipeline, report. Library errors arrive typed and
//! are given context here; [`exit_code_for`] maps them to the documented exit codes.

mod args;
mod bench;
pub mod exit;
mod forest;
mod progress;
mod reconstruct;
mod render;
mod signals;

use std::io::Write;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::Parser;

use crownshape::alpha_search::{covering_alpha, exact, spectrum, Criterion, NoValidAlpha};
use crownshape::limits::{available_memory, Limits, ResourceError};
use crownshape::output::{check_target, same_file, write_atomically, WriteError};
use crownshape::pipeline::{prepare_with, Prepared, Search};
use crownshape::points::{quiet_parser_panics, read_points, Cloud, ReadError};
use crownshape::render::{spectrum_plot, PlotError, PlotFormat, PlotMark};
use crownshape::triangulation::{canonical_tets, write_tets, Backend, TriangulationError};

use args::{BackendArg, Cli, Command, InputArgs, LimitArgs, SpectrumArgs, TriangulateArgs};
use progress::{note, Indicator};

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
            match hint_for(&err) {
                Some(hint) => eprintln!("crownshape: error: {err:#}; {hint}"),
                None => eprintln!("crownshape: error: {err:#}"),
            }
            exit::code(exit_code_for(&err))
        }
    }
}

fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Reconstruct(a) => reconstruct::run(*a),
        Command::Interval(a) => interval(a),
        Command::Triangulate(a) => triangulate(a),
        Command::Spectrum(a) => spectrum(a),
        Command::Forest(a) => forest::run(*a),
        Command::Render(a) => render::run(a),
        Command::Bench(a) => {
            bench::run(a)?;
            Ok(exit::code(exit::SUCCESS))
        }
    }
}

/// The option that mends an error, in the command line's words (the library's messages name
/// none, as a Python or R caller has other names for them).
pub fn hint_for(err: &anyhow::Error) -> Option<&'static str> {
    use crownshape::forest::ForestError;
    use crownshape::points::ids::IdError;
    let resource = |r: &ResourceError| match r {
        ResourceError::TooManyPoints { .. } => "raise it with --max-points N (0: no limit)",
        _ => "raise it with --max-memory SIZE (e.g. 16G; 0: no limit)",
    };
    let ids = |i: &IdError| match i {
        IdError::NoAttribute { .. } => Some("name the attribute with --tree-id"),
        _ => None,
    };
    for cause in err.chain() {
        if let Some(e) = cause.downcast_ref::<crownshape::Error>() {
            match e {
                crownshape::Error::Limit(r) => return Some(resource(r)),
                crownshape::Error::Selection(_) => return Some(SELECTION_HINT),
                _ => {}
            }
        }
        if let Some(r) = cause.downcast_ref::<ResourceError>() {
            return Some(resource(r));
        }
        if cause.is::<crownshape::SelectionError>() {
            return Some(SELECTION_HINT);
        }
        if let Some(i) = cause.downcast_ref::<IdError>() {
            return ids(i);
        }
        if let Some(f) = cause.downcast_ref::<ForestError>() {
            return match f {
                ForestError::Ids(i) => ids(i),
                ForestError::Mixed { .. } => Some("or name the attribute with --tree-id"),
                ForestError::TreeOverBudget { .. } | ForestError::HeldOverBudget { .. } => {
                    Some("the budget is --max-memory SIZE (e.g. 16G; 0: no limit)")
                }
                _ => None,
            };
        }
    }
    None
}

/// What loosens a selection that left too few points.
const SELECTION_HINT: &str =
    "loosen --classes/--drop-classes, --z-min/--z-max, --outliers or --crown-base";

/// The documented exit code for an error chain.
pub fn exit_code_for(err: &anyhow::Error) -> u8 {
    for cause in err.chain() {
        if let Some(e) = cause.downcast_ref::<crownshape::Error>() {
            return match e {
                crownshape::Error::NoValidAlpha(_) => exit::NO_VALID_ALPHA,
                e if e.is_bad_input() => exit::BAD_INPUT,
                // Limits, the backend, and variants a newer library adds.
                _ => exit::INTERNAL,
            };
        }
        if cause.is::<NoValidAlpha>() {
            return exit::NO_VALID_ALPHA;
        }
        if cause.is::<ResourceError>() {
            return exit::INTERNAL;
        }
        if cause.is::<ReadError>()
            || cause.is::<WriteError>()
            || cause.is::<PlotError>()
            || cause.is::<crownshape::output::MeshReadError>()
            || cause.is::<UsageError>()
        {
            return exit::BAD_INPUT;
        }
        if let Some(f) = cause.downcast_ref::<crownshape::forest::ForestError>() {
            use crownshape::forest::ForestError;
            if matches!(
                f,
                ForestError::TreeOverBudget { .. } | ForestError::HeldOverBudget { .. }
            ) {
                return exit::INTERNAL;
            }
            return exit::BAD_INPUT;
        }
        if let Some(t) = cause.downcast_ref::<TriangulationError>() {
            return if t.is_bad_input() {
                exit::BAD_INPUT
            } else {
                exit::INTERNAL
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
        BackendArg::Auto => Backend::Auto,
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

/// A library error with the context the command line gives it: which input could not be
/// triangulated or has no crown (read errors name their file themselves).
fn in_context(e: crownshape::Error, input: &Path) -> anyhow::Error {
    let what = match &e {
        crownshape::Error::Limit(_) | crownshape::Error::Triangulation(_) => "cannot triangulate",
        crownshape::Error::NoValidAlpha(_) => "no crown for",
        _ => return anyhow::Error::new(e),
    };
    anyhow::Error::new(e).context(format!("{what} {}", input.display()))
}

/// Read the input with a spinner, after the file-size limit; returns the cloud and the read
/// time. Sets the thread pool and `--verbose` for the whole run.
fn read_cloud(common: &InputArgs) -> Result<(Cloud, f64)> {
    progress::set_verbose(common.verbose);
    // The global pool can be set once; a second call (tests in one process) keeps the first.
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(common.threads)
        .build_global();
    limits(&common.limits)
        .check_file(&common.input)
        .with_context(|| format!("cannot read {}", common.input.display()))?;
    let start = Instant::now();
    let indicator =
        Indicator::spinner(common.quiet, &format!("reading {}", common.input.display()));
    let cloud = read_points(&common.input);
    indicator.finish();
    Ok((cloud?, start.elapsed().as_secs_f64()))
}

/// Read and triangulate (the commands that look at the triangulation itself); returns the
/// prepared cloud and the read time.
fn read_and_prepare(common: &InputArgs) -> Result<(Prepared, f64)> {
    let (cloud, read_s) = read_cloud(common)?;
    let limits = limits(&common.limits);
    let prepared = limits
        .check(
            cloud.points.len() as u64,
            cloud.held_bytes,
            backend(common.backend),
        )
        .map_err(crownshape::Error::from)
        .and_then(|()| {
            let indicator = Indicator::spinner(
                common.quiet,
                &format!("triangulating {} points", cloud.points.len()),
            );
            let prepared = prepare_with(&cloud.points, backend(common.backend), common.threads);
            indicator.finish();
            Ok(prepared?)
        })
        .map_err(|e| in_context(e, &common.input))?;
    Ok((prepared, read_s))
}

pub(crate) fn refuse_input(input: &Path, target: &Path, what: &str) -> Result<()> {
    if same_file(input, target) {
        bail!(UsageError(format!(
            "{what} {} is the input file; refusing to overwrite it",
            target.display()
        )));
    }
    Ok(())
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

/// The spectrum plot's size in pixels.
const PLOT_SIZE: (u32, u32) = (1000, 860);
/// Spectrum values sampled around the searches' alphas for the plot's close-up.
const ZOOM_SAMPLES: usize = 300;

fn spectrum(a: SpectrumArgs) -> Result<ExitCode> {
    for p in a.csv.iter().chain(&a.plot) {
        refuse_input(&a.common.input, p, "output")?;
        check_target(p)?;
    }
    if let Some(p) = &a.plot {
        // Refused before the work, by the rule the plot itself applies.
        PlotFormat::of(p).map_err(|e| UsageError(e.to_string()))?;
    }
    let criterion = Criterion {
        single_component: a.single_component,
    };
    let (prepared, _) = read_and_prepare(&a.common)?;
    let (t, k, r) = (&prepared.triangulation, &prepared.complex, &prepared.radii);
    let found = exact(t, k, r, prepared.interval(), criterion, &mut |_| {}).ok();
    let mut extra = vec![covering_alpha(k, r)];
    extra.extend(found.as_ref().map(|f| f.alpha));
    // The paper's bisection, to mark where it lands against the smallest valid alpha.
    let bisected = a
        .plot
        .as_ref()
        .and_then(|_| prepared.crown(Search::Bisect, criterion, &mut |_| {}).ok())
        .map(|c| c.found.alpha);
    extra.extend(bisected);
    if a.plot.is_some() {
        // A close look where the searches land: every spectrum value there, up to a few hundred.
        let (lo, hi) = extra.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        });
        extra.extend(spectrum::window_values(r, 0.9 * lo, 1.1 * hi, ZOOM_SAMPLES));
    }
    let values = spectrum::sample_values(r, a.samples, &extra);
    let stage = Indicator::bar(a.common.quiet, "sampling the spectrum");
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
    if let Some(p) = &a.plot {
        let mut marks = vec![PlotMark {
            label: format!("covering {:.4}", extra[0]),
            alpha: extra[0],
            rgb: [120, 120, 120],
        }];
        marks.extend(found.as_ref().map(|f| PlotMark {
            label: format!("exact {:.4}", f.alpha),
            alpha: f.alpha,
            rgb: [0, 90, 200],
        }));
        marks.extend(bisected.map(|alpha| PlotMark {
            label: format!("bisection {alpha:.4}"),
            alpha,
            rgb: [220, 110, 0],
        }));
        spectrum_plot(p, &rows, &marks, PLOT_SIZE.0, PLOT_SIZE.1)?;
        note(a.common.quiet, &format!("wrote {}", p.display()));
    }
    print_spectrum(&rows)?;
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

/// The spectrum's rows as a table on stdout.
fn print_spectrum(rows: &[spectrum::SpectrumRow]) -> Result<()> {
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
    for row in rows {
        writeln!(
            out,
            "{:>14.6} {:>5} {:>9} {:>8} {:>8} {:>8} {:>8} {:>9} {:>6} {:>5} {:>12.4}",
            row.alpha,
            if row.valid { "yes" } else { "no" },
            row.counts.faces,
            row.counts.vertices,
            row.counts.nonmanifold_edges,
            row.counts.nonmanifold_vertices,
            row.counts.uncovered_points,
            row.interior_cells,
            row.counts.components,
            row.counts
                .genus
                .map_or_else(|| "-".to_string(), |g| g.to_string()),
            row.volume
        )?;
    }
    out.flush()?;
    Ok(())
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
    let used = backend(a.common.backend).for_points(t.vertex_of_point.len());
    writeln!(out, "backend {}", used.as_str())?;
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
