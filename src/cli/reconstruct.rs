//! `crownshape reconstruct`: the arguments become checked [`Params`] and output paths before
//! any work, the library's facade does the work, and this module prints and writes.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{bail, Result};

use crownshape::appearance::{Colouring, Look};
use crownshape::output::{check_target, MeshFormat, PointFormat};
use crownshape::{
    reconstruct_cloud, Classes, Crown, Method, MethodOptions, Outliers, Params, ParamsError,
    Selection, WriteOptions,
};

use super::args::{MethodArg, MethodArgs, ReconstructArgs, SearchArg, SelectionArgs};
use super::progress::{note, reporter};
use super::{backend, exit, in_context, limits, read_cloud, refuse_input, UsageError};

mod lod;

/// Where the results go, checked before any work.
pub(super) struct Outputs {
    pub mesh: PathBuf,
    pub report: Option<PathBuf>,
    pub boundary_points: Option<PathBuf>,
    pub projection: Option<PathBuf>,
    pub outliers: Option<PathBuf>,
    pub options: WriteOptions,
}

pub fn run(a: ReconstructArgs) -> Result<ExitCode> {
    let total = Instant::now();
    let outputs = outputs(&a)?;
    let params = params(&a)?;
    let (cloud, read_s) = read_cloud(&a.common)?;
    if let Some(levels) = a.lod {
        return lod::run(&a, cloud, &params, levels as usize, &outputs, total, read_s);
    }
    let crown = reconstruct_cloud(cloud, &params).map_err(|e| in_context(e, &a.common.input))?;
    check_validity(&crown, &a.common.input)?;

    let start = Instant::now();
    note(
        a.common.quiet,
        &format!("writing {}", outputs.mesh.display()),
    );
    crown.write_with(&outputs.mesh, &outputs.options)?;
    if let Some(p) = &outputs.boundary_points {
        note(a.common.quiet, &format!("writing {}", p.display()));
        crown.write_boundary_points(p, &outputs.options)?;
    }
    write_selection_outputs(&crown, &outputs, a.common.quiet)?;
    let write_s = start.elapsed().as_secs_f64();
    let total_s = total.elapsed().as_secs_f64();
    if let Some(p) = &outputs.report {
        let mut report = crown.report();
        report.timings.read_s = read_s;
        report.timings.write_s = write_s;
        report.timings.total_s = total_s;
        report.write(p)?;
    }
    if !a.common.quiet {
        eprintln!("crownshape: {}", summary(&crown, total_s, &outputs.mesh));
    }
    Ok(exit::code(exit::SUCCESS))
}

/// The output paths: none may be the input, each must be writable, formats known.
fn outputs(a: &ReconstructArgs) -> Result<Outputs> {
    let input = &a.common.input;
    let mesh = a.output.clone().unwrap_or_else(|| default_output(input));
    refuse_input(input, &mesh, "output mesh")?;
    check_target(&mesh)?;
    if a.ascii && MeshFormat::from_path(&mesh)? != MeshFormat::Ply {
        bail!(UsageError(format!(
            "--ascii applies to PLY output only, not {}",
            mesh.display()
        )));
    }
    if let Some(p) = &a.report {
        refuse_input(input, p, "report")?;
        check_target(p)?;
    }
    for (p, what) in [
        (&a.boundary_points, "boundary points file"),
        (&a.selection.outliers_out, "outliers file"),
    ] {
        if let Some(p) = p {
            refuse_input(input, p, what)?;
            PointFormat::from_path(p)?;
            check_target(p)?;
        }
    }
    if let Some(p) = &a.projection {
        refuse_input(input, p, "projection")?;
        check_target(p)?;
    }
    let format = MeshFormat::from_path(&mesh)?;
    let gltf = matches!(format, MeshFormat::Glb | MeshFormat::Gltf);
    if !gltf && (a.look.colour.is_some() || a.look.opacity != 1.0) {
        bail!(UsageError(format!(
            "--colour and --opacity apply to glTF output (.glb, .gltf), not {}",
            mesh.display()
        )));
    }
    if let Some(levels) = a.lod {
        for level in lod::files(&mesh, levels as usize) {
            refuse_input(input, &level, "level of detail")?;
            check_target(&level)?;
        }
    }
    let local = a.method.method == MethodArg::Local || a.lod.is_some();
    let look = Look {
        colour: a.look.colour.unwrap_or(Colouring::default_for(local)),
        opacity: a.look.opacity,
    };
    Ok(Outputs {
        mesh,
        report: a.report.clone(),
        boundary_points: a.boundary_points.clone(),
        projection: a.projection.clone(),
        outliers: a.selection.outliers_out.clone(),
        options: WriteOptions {
            look,
            ..WriteOptions::ascii(a.ascii)
        },
    })
}

fn default_output(input: &Path) -> PathBuf {
    let stem = input
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "crown".to_string());
    PathBuf::from(format!("{stem}.crown.ply"))
}

/// The method's flags, refused where they belong to the other method.
pub(super) fn method(a: &MethodArgs) -> Result<Method> {
    let options = MethodOptions {
        local: a.method == MethodArg::Local,
        alpha: a.alpha,
        bisect: a.search == SearchArg::Bisect,
        single_component: a.single_component,
        alpha0: a.alpha0,
        keep_cavities: a.keep_cavities,
        no_shrink: a.no_shrink,
        carve: a.carve,
        compare_global: true,
    };
    options.method().map_err(|e| {
        let flag = e.option.replace('_', "-");
        UsageError(format!("--{flag} applies to --method {}", e.method)).into()
    })
}

/// The arguments as checked parameters.
fn params(a: &ReconstructArgs) -> Result<Params> {
    let params = Params {
        backend: backend(a.common.backend),
        method: method(&a.method)?,
        threads: a.common.threads,
        limits: limits(&a.common.limits),
        // Only the report names the interval and alpha_squared.
        report: a.report.is_some(),
        selection: selection(&a.selection),
        // Only the report and the projection show them.
        metrics: a.report.is_some() || a.projection.is_some(),
        progress: None,
        cancel: Default::default(),
    }
    .on_progress(reporter(a.common.quiet));
    params.validate().map_err(|e| {
        // The two radii are flags of the same name.
        let flag = matches!(e, ParamsError::Alpha(_) | ParamsError::Alpha0(_));
        UsageError(format!("{}{e}", if flag { "--" } else { "" }))
    })?;
    Ok(params)
}

/// The selection flags as a [`Selection`].
pub(super) fn selection(a: &SelectionArgs) -> Selection {
    let classes = match (&a.classes, &a.drop_classes) {
        (Some(keep), _) => Classes::Keep(keep.clone()),
        (None, Some(drop)) => Classes::Drop(drop.0.clone()),
        (None, None) => Classes::default(),
    };
    Selection {
        classes,
        z_min: a.z_min,
        z_max: a.z_max,
        outliers: a.outliers.then_some(Outliers {
            k: a.outliers_k,
            sigmas: a.outliers_sigmas,
        }),
        crown_base: a.crown_base,
    }
}

/// The projection's GeoJSON and the outliers' points, where asked for.
pub(super) fn write_selection_outputs(crown: &Crown, outputs: &Outputs, quiet: bool) -> Result<()> {
    if let (Some(p), Some(projection)) = (&outputs.projection, crown.projection()) {
        note(quiet, &format!("writing {}", p.display()));
        let mut properties = geojson::JsonObject::new();
        if let Some(m) = crown.metrics() {
            if let serde_json::Value::Object(m) = serde_json::to_value(m)? {
                properties = m;
            }
        }
        if let Some(source) = crown.source() {
            properties.insert("source".into(), source.display().to_string().into());
        }
        projection.write_geojson(p, Some(properties))?;
    }
    if let Some(p) = &outputs.outliers {
        note(
            quiet,
            &format!(
                "writing {} outliers to {}",
                crown.outliers().len(),
                p.display()
            ),
        );
        let points: Vec<crownshape::DVec3> = crown
            .outliers()
            .iter()
            .map(|q| crownshape::DVec3::new(q.x, q.y, q.z))
            .collect();
        crownshape::output::write_points(p, &points, &outputs.options)?;
    }
    Ok(())
}

/// A fixed alpha may give an invalid boundary: written, with a warning. The local method's
/// repair ends at the convex hull at worst, which is valid: an invalid one is a bug.
pub(super) fn check_validity(crown: &Crown, input: &Path) -> Result<()> {
    if crown.is_valid() {
        return Ok(());
    }
    let r = crown.validity();
    if crown.local().is_some() {
        bail!(
            "the local method left {} non-manifold edges, {} non-manifold vertices and {} \
             uncovered points in {}",
            r.nonmanifold_edges,
            r.nonmanifold_vertices,
            r.uncovered_points,
            input.display()
        );
    }
    eprintln!(
        "crownshape: warning: at alpha {} the boundary is not a valid crown: {} non-manifold \
         edges, {} non-manifold vertices, {} uncovered points, {} components; writing it anyway",
        crown.alpha(),
        r.nonmanifold_edges,
        r.nonmanifold_vertices,
        r.uncovered_points,
        r.components
    );
    Ok(())
}

/// The one-line summary of a run, for both methods.
fn summary(crown: &Crown, total_s: f64, output: &Path) -> String {
    let input = crown.source().unwrap_or(Path::new("-")).display();
    let genus = crown
        .genus()
        .map_or_else(|| "-".to_string(), |g| g.to_string());
    let (method, versus) = match crown.local() {
        None => (
            format!(
                "alpha {:.6}, {} points on boundary",
                crown.alpha(),
                crown.vertex_points().len()
            ),
            String::new(),
        ),
        Some(l) => (
            format!(
                "method local, alpha0 {:.6}, {} cells added, {} removed, {} cavity cells filled",
                l.alpha0, l.added, l.removed, l.cavity_cells
            ),
            match crown.global_comparison() {
                Some(g) => format!(
                    " (global alpha {:.6}: volume {:.4}, {} faces)",
                    g.alpha, g.volume, g.faces
                ),
                None => " (no valid global alpha)".to_string(),
            },
        ),
    };
    format!(
        "{input}: {} points{}, {method}, {} faces, volume {:.4}{versus}, area {:.4}, genus {genus}, \
         {total_s:.2} s -> {}{}",
        crown.points(),
        left_out(crown),
        crown.mesh().faces.len(),
        crown.volume(),
        crown.area(),
        output.display(),
        set_by_few(crown)
    )
}

/// What the point selection left out, where it left anything out.
pub(super) fn left_out(crown: &Crown) -> String {
    let s = crown.selection();
    if s.points_used == s.points_in {
        return String::new();
    }
    let parts = s.left_out();
    format!(" of {} (left out: {})", s.points_in, parts.join(", "))
}

/// Where fewer than 1% of the points set the global alpha (the last to be covered): which.
fn set_by_few(crown: &Crown) -> String {
    if !crown.alpha_set_by_few() {
        return String::new();
    }
    const NAMED: usize = 4;
    let set_by = crown.alpha_set_by();
    let named: Vec<String> = set_by
        .iter()
        .take(NAMED)
        .map(|p| format!("point {} at ({}, {}, {})", p.index, p.x, p.y, p.z))
        .collect();
    let more = if set_by.len() > NAMED { ", ..." } else { "" };
    format!(
        "; alpha is set by the coverage of {} of the {} points (under 1%): {}{more}",
        set_by.len(),
        crown.points(),
        named.join(", ")
    )
}
