//! `crownshape forest`: a crown for every tree of segmented plots (or of one file per tree),
//! written tree by tree into a folder, then one table, its JSON and a map layer. The run itself
//! is the library's forest engine ([`crownshape::forest::Run`] into a
//! [`crownshape::forest::Folder`]); this is its arguments, progress and messages.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use anyhow::{bail, Result};

use crownshape::appearance::{Colouring, Look};
use crownshape::forest::{
    Catalogue, Folder, FolderError, Grown, Reuse, Row, Run, Sink, Summary, Tree, TreeId,
};
use crownshape::render::{forest_preview, PreviewTree};
use crownshape::{DVec3, MeshFormat, Method, Params};

use super::args::{ForestArgs, MeshFormatArg};
use super::progress::{note, Indicator};
use super::reconstruct::{method, selection};
use super::{backend, exit, limits, UsageError};

pub fn run(a: ForestArgs) -> Result<ExitCode> {
    let total = Instant::now();
    super::progress::set_verbose(a.verbose);
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads)
        .build_global();
    let run = Run::new(&params(&a)?);
    let folder = prepare_folder(&a, look(&a, run.params()))?;
    super::signals::set_hint(format!(
        "the trees finished are complete in {}; run again with --resume to do the rest",
        folder.trees_dir().display()
    ));
    let reading = Indicator::spinner(a.quiet, &format!("reading {} input(s)", a.inputs.len()));
    let catalogue = run.open(&a.inputs, a.tree_id.as_deref());
    reading.finish();
    let catalogue = catalogue?;
    announce(&a, &catalogue, &folder, total);
    let summary = Summary::new(&run, &catalogue, &a.inputs);
    let sink = Progress {
        folder,
        bar: Indicator::trees(a.quiet, catalogue.trees as u64),
        verbose: a.verbose,
        points_done: AtomicUsize::new(0),
        start: total,
        preview: a.preview.as_ref().map(|_| Preview::default()),
    };
    let grew = run.grow(catalogue, &sink)?;
    let Progress {
        folder,
        bar,
        preview,
        ..
    } = sink;
    bar.finish();
    note(
        a.quiet,
        &format!(
            "every tree done at {:.2} s ({} grown, {} from the journal; {} group(s) of inputs, \
             {} trees released before the last, at most {} points waiting)",
            total.elapsed().as_secs_f64(),
            grew.grown,
            grew.resumed,
            grew.streamed.batches,
            grew.streamed.released_early,
            grew.streamed.peak_held_points
        ),
    );
    let finished = folder.finish(&summary, run.alpha_column())?;
    if let Some(path) = &finished.scene {
        note(
            a.quiet,
            &format!("wrote {} ({} crowns)", path.display(), finished.crowns),
        );
    }
    if let (Some(path), Some(preview)) = (&a.preview, preview) {
        preview.write(path, a.quiet)?;
    }
    let failed = finished.rows - finished.crowns;
    if !a.quiet {
        eprintln!(
            "crownshape: {} trees: {} crowns, {} failed; {:.2} s -> {}",
            finished.rows,
            finished.crowns,
            failed,
            total.elapsed().as_secs_f64(),
            a.output.display()
        );
    }
    Ok(exit::code(if failed == 0 {
        exit::SUCCESS
    } else {
        exit::SOME_TREES_FAILED
    }))
}

/// What the run found in its inputs, on stderr.
fn announce(a: &ForestArgs, catalogue: &Catalogue, folder: &Folder, start: Instant) {
    let how = if catalogue.batches > 1 {
        format!("indexed ({} groups of inputs to read)", catalogue.batches)
    } else {
        "read and pooled".to_string()
    };
    note(
        a.quiet,
        &format!("{how} in {:.2} s", start.elapsed().as_secs_f64()),
    );
    if !a.quiet {
        eprintln!(
            "crownshape: {} trees (ids from {}), {} of {} points without a tree",
            catalogue.trees, catalogue.attribute, catalogue.without_tree, catalogue.points
        );
    }
    if a.resume {
        note(
            a.quiet,
            &format!("resuming: {} trees in the journal", folder.earlier()),
        );
    }
}

/// The arguments as checked parameters: the reconstruct command's, for every tree.
fn params(a: &ForestArgs) -> Result<Params> {
    let params = Params {
        backend: backend(a.backend),
        method: method(&a.method)?,
        threads: a.threads,
        limits: limits(&a.limits),
        report: false,
        selection: selection(&a.selection),
        metrics: true,
        progress: None,
        cancel: Default::default(),
    };
    params.validate().map_err(|e| UsageError(format!("{e}")))?;
    if let Some(p) = &a.preview {
        if !p.extension().is_some_and(|e| e.eq_ignore_ascii_case("png")) {
            bail!(UsageError(format!(
                "{}: the preview is written as .png",
                p.display()
            )));
        }
    }
    if a.selection.outliers_out.is_some() {
        bail!(UsageError(
            "--outliers-out applies to reconstruct; forest counts each tree's outliers".into()
        ));
    }
    Ok(params)
}

/// The glTF look: as asked, else the local method's face alphas or one green.
fn look(a: &ForestArgs, params: &Params) -> Look {
    let local = matches!(params.method, Method::Local { .. });
    let colour = a.look.colour.unwrap_or(Colouring::default_for(local));
    Look {
        colour,
        opacity: a.look.opacity,
    }
}

fn mesh_format(f: MeshFormatArg) -> MeshFormat {
    match f {
        MeshFormatArg::Ply => MeshFormat::Ply,
        MeshFormatArg::Obj => MeshFormat::Obj,
        MeshFormatArg::Off => MeshFormat::Off,
        MeshFormatArg::Glb => MeshFormat::Glb,
        MeshFormatArg::Gltf => MeshFormat::Gltf,
    }
}

/// The output folder: refused when it holds another run's outputs unless `--overwrite` (which
/// clears them) or `--resume` (which keeps them).
fn prepare_folder(a: &ForestArgs, look: Look) -> Result<Folder> {
    let reuse = if a.overwrite {
        Reuse::Overwrite
    } else if a.resume {
        Reuse::Resume
    } else {
        Reuse::Refuse
    };
    Folder::prepare(&a.output, mesh_format(a.format), look, reuse).map_err(|e| {
        let message = match &e {
            FolderError::Occupied { .. } => {
                format!("{e}: --overwrite replaces them, --resume continues that run")
            }
            FolderError::ResumeScene => "--resume cannot rebuild the glTF scene from the trees \
                an earlier run wrote: run --format glb or gltf without --resume (or resume \
                with ply, obj or off)"
                .to_string(),
            FolderError::Io { path, source } => {
                format!("cannot create {}: {source}", path.display())
            }
            _ => e.to_string(),
        };
        anyhow::Error::new(UsageError(message))
    })
}

/// The folder, with the bar, the `--verbose` lines and what `--preview` draws.
struct Progress {
    folder: Folder,
    bar: Indicator,
    verbose: bool,
    points_done: AtomicUsize,
    start: Instant,
    preview: Option<Preview>,
}

impl Sink for Progress {
    fn done(&self, id: &TreeId, points: usize) -> bool {
        match &self.preview {
            None => self.folder.done(id, points),
            Some(p) => match self.folder.claim(id, points) {
                Some(row) => {
                    p.record(id, &row);
                    true
                }
                None => false,
            },
        }
    }

    fn before(&self, tree: &Tree) {
        if let Some(p) = &self.preview {
            p.before(tree);
        }
    }

    fn keep(&self, grown: &Grown) -> Result<(), String> {
        self.folder.keep(grown)
    }

    fn record(&self, id: TreeId, row: Row) {
        if let Some(p) = &self.preview {
            p.record(&id, &row);
        }
        let done = self.points_done.fetch_add(row.points, Ordering::Relaxed) + row.points;
        let rate = done as f64 / self.start.elapsed().as_secs_f64().max(1e-9);
        if self.verbose {
            let reason = row.reason();
            self.bar.println(&format!(
                "crownshape: tree {}: {} points, {}{}, {:.2} s",
                row.tree_id,
                row.points,
                row.status_word(),
                if reason.is_empty() {
                    String::new()
                } else {
                    format!(" ({reason})")
                },
                row.seconds
            ));
        }
        self.bar.advance(format!("{rate:.0} points/s"));
        self.folder.record(id, row);
    }
}

/// What `--preview` draws: every tree's points (held until the end: the picture is of the whole
/// catalogue), every crown's outline, a cross at each failed tree's points' centre.
#[derive(Default)]
struct Preview {
    points: Mutex<Vec<(TreeId, Vec<DVec3>)>>,
    centres: Mutex<BTreeMap<String, [f64; 2]>>,
    trees: Mutex<Vec<(TreeId, PreviewTree)>>,
}

impl Preview {
    fn before(&self, tree: &Tree) {
        let n = tree.points.len().max(1) as f64;
        let c = tree
            .points
            .iter()
            .fold([0.0; 2], |c, p| [c[0] + p.x, c[1] + p.y]);
        if let Ok(mut centres) = self.centres.lock() {
            centres.insert(tree.id.label.clone(), [c[0] / n, c[1] / n]);
        }
        if let Ok(mut points) = self.points.lock() {
            points.push((tree.id.clone(), tree.points.clone()));
        }
    }

    fn record(&self, id: &TreeId, row: &Row) {
        let tree = if row.is_ok() {
            Some(PreviewTree::Crown(row.projection.clone()))
        } else {
            self.centres
                .lock()
                .ok()
                .and_then(|c| c.get(&id.label).copied())
                .map(PreviewTree::Failed)
        };
        if let (Some(tree), Ok(mut trees)) = (tree, self.trees.lock()) {
            trees.push((id.clone(), tree));
        }
    }

    /// The top view: every crown outlined, every failed tree crossed out.
    fn write(self, path: &Path, quiet: bool) -> Result<()> {
        let mut points = self.points.into_inner().unwrap_or_default();
        points.sort_by(|a, b| a.0.cmp(&b.0));
        let points: Vec<DVec3> = points.into_iter().flat_map(|(_, p)| p).collect();
        let mut trees = self.trees.into_inner().unwrap_or_default();
        trees.sort_by(|a, b| a.0.cmp(&b.0));
        let trees: Vec<PreviewTree> = trees.into_iter().map(|(_, t)| t).collect();
        let image = forest_preview(&points, &trees, PREVIEW_WIDTH);
        image.write_png(path)?;
        note(
            quiet,
            &format!(
                "wrote {} ({} x {} px)",
                path.display(),
                image.width,
                image.height
            ),
        );
        Ok(())
    }
}

/// The preview's width in pixels.
const PREVIEW_WIDTH: u32 = 1000;
