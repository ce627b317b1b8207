//! `crownshape forest`: a crown for every tree of segmented plots (or of one file per tree),
//! written tree by tree into a folder, then one table, its JSON and a map layer.

use std::collections::{BTreeMap, HashMap};
use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use serde::Serialize;

use crownshape::appearance::{Colouring, Look};
use crownshape::forest::table::{file_stem, write_csv, write_geojson, Row};
use crownshape::forest::{gather, grow, Forest, Grown};
use crownshape::output::{write_json, GltfNode, GltfScene};
use crownshape::render::{forest_preview, PreviewTree};
use crownshape::{DVec3, Method, Params, WriteOptions};

use super::args::{ForestArgs, MeshFormatArg};
use super::progress::{note, Indicator};
use super::reconstruct::{method, selection};
use super::{backend, exit, limits, UsageError};

/// In `DIR/trees`: the rows of the finished trees, one JSON line each, in the order the trees
/// finished (so it depends on the threads, unlike the tables), each appended after the tree's
/// mesh is in place. `--resume` reads it. One file, not a row beside every mesh: creating and
/// renaming a second file per tree was 6% of a one-thread forest of small trees.
const JOURNAL: &str = "journal.jsonl";

/// The files a run writes at the top of its folder (the scene only with glTF trees).
const TABLES: [&str; 6] = [
    "crowns.csv",
    "crowns.json",
    "crowns.geojson",
    "crowns.glb",
    "crowns.gltf",
    "crowns.bin",
];

pub fn run(a: ForestArgs) -> Result<ExitCode> {
    let total = Instant::now();
    super::progress::set_verbose(a.verbose);
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads)
        .build_global();
    let params = params(&a)?;
    let trees_dir = prepare_folder(&a)?;
    super::signals::set_hint(format!(
        "the trees finished are complete in {}; run again with --resume to do the rest",
        trees_dir.display()
    ));
    let reading = Indicator::spinner(a.quiet, &format!("reading {} input(s)", a.inputs.len()));
    let forest = gather(&a.inputs, a.tree_id.as_deref());
    reading.finish();
    let forest = forest?;
    note(
        a.quiet,
        &format!("read and pooled in {:.2} s", total.elapsed().as_secs_f64()),
    );
    if !a.quiet {
        eprintln!(
            "crownshape: {} trees (ids from {}), {} of {} points without a tree",
            forest.trees.len(),
            forest.attribute,
            forest.without_tree,
            forest.points
        );
    }
    let summary = Summary::of(&forest, &a);
    // The preview draws every tree's points, and marks a failed tree at its points' centre.
    let preview = a.preview.as_ref().map(|_| Preview::of(&forest));
    let extension = extension(a.format);
    let (forest, mut rows) = resumed(forest, &trees_dir, extension, &a)?;
    let look = look(&a, &params);
    let scene = matches!(a.format, MeshFormatArg::Glb | MeshFormatArg::Gltf)
        .then(|| Mutex::new(GltfScene::new(look)));
    let bar = Indicator::trees(a.quiet, forest.trees.len() as u64);
    let points_done = AtomicUsize::new(0);
    let write_failures = Mutex::new(BTreeMap::new());
    let journal = Journal::open(&trees_dir.join(JOURNAL))?;
    let new_rows = grow(forest, &params, |grown: Grown| {
        let mut row = Row::of(&grown);
        if let (Some(scene), Ok(crown)) = (&scene, &grown.crown) {
            // Encoded on this tree's thread; only the push holds the lock.
            let node = GltfNode::new(look, &grown.id.label, &[crown.mesh()]);
            if let Ok(mut scene) = scene.lock() {
                scene.push(grown.id.clone(), node);
            }
        }
        if let Err(e) = write_tree(&trees_dir, &grown, &row, &journal, extension, look) {
            write_failures
                .lock()
                .map(|mut f| f.insert(row.tree_id.clone(), format!("{e:#}")))
                .ok();
            row.status = "failed".into();
            row.reason = format!("{e:#}");
        }
        let done = points_done.fetch_add(grown.points, Ordering::Relaxed) + grown.points;
        let rate = done as f64 / total.elapsed().as_secs_f64().max(1e-9);
        if a.verbose {
            bar.println(&format!(
                "crownshape: tree {}: {} points, {}{}, {:.2} s",
                row.tree_id,
                row.points,
                row.status,
                if row.reason.is_empty() {
                    String::new()
                } else {
                    format!(" ({})", row.reason)
                },
                row.seconds
            ));
        }
        bar.advance(format!("{rate:.0} points/s"));
        // The mesh is written; only the row is kept.
        row
    });
    bar.finish();
    note(
        a.quiet,
        &format!("every tree done at {:.2} s", total.elapsed().as_secs_f64()),
    );
    rows.extend(new_rows);
    rows.sort_by_key(|r| summary.order(&r.tree_id));
    write_tables(&a.output, &rows, &summary, &params)?;
    if let Some(scene) = scene {
        let scene = scene
            .into_inner()
            .map_err(|_| anyhow::anyhow!("a tree's thread panicked"))?;
        let path = a.output.join(format!("crowns.{extension}"));
        scene.write(&path, true)?;
        note(
            a.quiet,
            &format!(
                "wrote {} ({} crowns)",
                path.display(),
                rows.iter().filter(|r| r.is_ok()).count()
            ),
        );
    }
    if let (Some(path), Some(preview)) = (&a.preview, preview) {
        preview.write(path, &rows, a.quiet)?;
    }
    let failed = rows.iter().filter(|r| !r.is_ok()).count();
    if !a.quiet {
        eprintln!(
            "crownshape: {} trees: {} crowns, {} failed; {:.2} s -> {}",
            rows.len(),
            rows.len() - failed,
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

/// The arguments as checked parameters: the reconstruct command's, for every tree.
fn params(a: &ForestArgs) -> Result<Params> {
    let method = match method(&a.method)? {
        // The global comparison is the report's, which the forest does not write.
        Method::Local { options, .. } => Method::Local {
            options,
            compare_global: false,
        },
        m => m,
    };
    let params = Params {
        backend: backend(a.backend),
        method,
        threads: a.threads,
        limits: limits(&a.limits),
        report: false,
        selection: selection(&a.selection),
        metrics: true,
        progress: None,
        cancel: Default::default(),
    };
    params.validate().map_err(|e| UsageError(format!("{e}")))?;
    if a.resume && matches!(a.format, MeshFormatArg::Glb | MeshFormatArg::Gltf) {
        bail!(UsageError(
            "--resume cannot rebuild the glTF scene from the trees an earlier run wrote: run \
             --format glb or gltf without --resume (or resume with ply, obj or off)"
                .into()
        ));
    }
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

fn extension(f: MeshFormatArg) -> &'static str {
    match f {
        MeshFormatArg::Ply => "ply",
        MeshFormatArg::Obj => "obj",
        MeshFormatArg::Off => "off",
        MeshFormatArg::Glb => "glb",
        MeshFormatArg::Gltf => "gltf",
    }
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

/// What `--preview` needs from the forest before its trees are grown.
struct Preview {
    points: Vec<DVec3>,
    centres: BTreeMap<String, [f64; 2]>,
}

impl Preview {
    fn of(forest: &Forest) -> Preview {
        let centres = forest
            .trees
            .iter()
            .map(|t| {
                let n = t.points.len().max(1) as f64;
                let c = t
                    .points
                    .iter()
                    .fold([0.0; 2], |c, p| [c[0] + p.x, c[1] + p.y]);
                (t.id.label.clone(), [c[0] / n, c[1] / n])
            })
            .collect();
        Preview {
            points: forest
                .trees
                .iter()
                .flat_map(|t| t.points.iter().copied())
                .collect(),
            centres,
        }
    }

    /// The top view: every crown outlined, every failed tree crossed out.
    fn write(&self, path: &Path, rows: &[Row], quiet: bool) -> Result<()> {
        let trees: Vec<PreviewTree> = rows
            .iter()
            .filter_map(|r| {
                if r.is_ok() {
                    Some(PreviewTree::Crown(r.projection.clone()))
                } else {
                    self.centres
                        .get(&r.tree_id)
                        .map(|&c| PreviewTree::Failed(c))
                }
            })
            .collect();
        let image = forest_preview(&self.points, &trees, PREVIEW_WIDTH);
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

/// Create the folder; refuse one that holds another run's outputs unless `--overwrite` (which
/// clears them) or `--resume` (which keeps them). Returns `DIR/trees`.
fn prepare_folder(a: &ForestArgs) -> Result<PathBuf> {
    let dir = &a.output;
    let trees = dir.join("trees");
    let held: Vec<String> = TABLES
        .iter()
        .filter(|t| dir.join(t).exists())
        .map(|t| t.to_string())
        .chain(
            std::fs::read_dir(&trees)
                .map(|d| d.count())
                .ok()
                .filter(|&n| n > 0)
                .map(|n| format!("trees/ ({n} files)")),
        )
        .collect();
    if !held.is_empty() && !a.overwrite && !a.resume {
        bail!(UsageError(format!(
            "{} holds another run's outputs ({}): --overwrite replaces them, --resume continues \
             that run",
            dir.display(),
            held.join(", ")
        )));
    }
    if a.overwrite {
        for t in TABLES {
            let _ = std::fs::remove_file(dir.join(t));
        }
        if let Ok(entries) = std::fs::read_dir(&trees) {
            for e in entries.flatten() {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
    std::fs::create_dir_all(&trees)
        .with_context(|| format!("cannot create {}", trees.display()))
        .map_err(|e| UsageError(format!("{e:#}")))?;
    Ok(trees)
}

/// With `--resume`, the trees whose row is in the journal (a failed tree's, or an ok tree's whose
/// mesh is in the folder): their rows, and the forest without them. A line that does not parse
/// (the last one of a run cut off while writing it) is skipped; of two rows of one tree, the
/// later holds.
fn resumed(
    mut forest: Forest,
    trees: &Path,
    extension: &str,
    a: &ForestArgs,
) -> Result<(Forest, Vec<Row>)> {
    if !a.resume {
        return Ok((forest, Vec::new()));
    }
    let text = std::fs::read_to_string(trees.join(JOURNAL)).unwrap_or_default();
    let mut journaled: HashMap<String, Row> = text
        .lines()
        .filter_map(|line| serde_json::from_str::<Row>(line).ok())
        .map(|r| (r.tree_id.clone(), r))
        .collect();
    let mut rows = Vec::new();
    forest.trees.retain(|t| {
        let row = journaled.remove(&t.id.label).filter(|r| {
            r.points == t.points.len()
                && (!r.is_ok()
                    || trees
                        .join(format!("{}.{extension}", file_stem(&t.id)))
                        .is_file())
        });
        match row {
            Some(r) => {
                rows.push(r);
                false
            }
            None => true,
        }
    });
    note(
        a.quiet,
        &format!(
            "resuming: {} trees done, {} to go",
            rows.len(),
            forest.trees.len()
        ),
    );
    Ok((forest, rows))
}

/// [`JOURNAL`], open for appending.
struct Journal {
    file: Mutex<File>,
    path: PathBuf,
}

impl Journal {
    /// Open (or create) the journal at `path`; a last line cut short by an interrupted run is
    /// ended, so the next row starts a line of its own.
    fn open(path: &Path) -> Result<Journal> {
        let context = || format!("cannot open {}", path.display());
        let mut file = OpenOptions::new()
            .create(true)
            .append(true)
            .read(true)
            .open(path)
            .with_context(context)?;
        let len = file.metadata().with_context(context)?.len();
        if len > 0 {
            let mut last = [0u8];
            file.seek(SeekFrom::Start(len - 1)).with_context(context)?;
            file.read_exact(&mut last).with_context(context)?;
            if last[0] != b'\n' {
                file.write_all(b"\n").with_context(context)?;
            }
        }
        Ok(Journal {
            file: Mutex::new(file),
            path: path.to_path_buf(),
        })
    }

    /// Append `row` as one line, in one write.
    fn append(&self, row: &Row) -> Result<()> {
        let mut line = serde_json::to_vec(row)?;
        line.push(b'\n');
        let mut file = self
            .file
            .lock()
            .map_err(|_| anyhow::anyhow!("a tree's thread panicked"))?;
        file.write_all(&line)
            .with_context(|| format!("cannot write to {}", self.path.display()))
    }
}

/// A tree's mesh, then its row in the journal (whose presence says the tree is complete).
fn write_tree(
    trees: &Path,
    grown: &Grown,
    row: &Row,
    journal: &Journal,
    extension: &str,
    look: Look,
) -> Result<()> {
    let stem = file_stem(&grown.id);
    if let Ok(crown) = &grown.crown {
        // Renamed into place whole, but not flushed one by one: a crash of the machine (not of
        // the program) may cost the last trees, which --resume then redoes.
        let options = WriteOptions {
            no_sync: true,
            look,
            ..WriteOptions::default()
        };
        crown.write_with(trees.join(format!("{stem}.{extension}")), &options)?;
    }
    journal.append(row)
}

/// What the run was asked and found, for `crowns.json`; the same bytes for any thread count and
/// any order of the inputs.
#[derive(Serialize)]
struct Summary {
    inputs: Vec<String>,
    tree_id: String,
    trees: usize,
    points: usize,
    points_without_tree: usize,
    crs: Option<String>,
    method: String,
    backend: String,
    selection: String,
    #[serde(skip)]
    order: BTreeMap<String, usize>,
}

impl Summary {
    fn of(forest: &Forest, a: &ForestArgs) -> Summary {
        let mut inputs: Vec<String> = a.inputs.iter().map(|p| p.display().to_string()).collect();
        inputs.sort();
        Summary {
            inputs,
            tree_id: forest.attribute.clone(),
            trees: forest.trees.len(),
            points: forest.points,
            points_without_tree: forest.without_tree,
            crs: forest.crs.clone(),
            method: format!("{:?}", a.method.method).to_lowercase(),
            backend: format!("{:?}", a.backend).to_lowercase(),
            selection: format!("{:?}", selection(&a.selection)),
            order: forest
                .trees
                .iter()
                .enumerate()
                .map(|(k, t)| (t.id.label.clone(), k))
                .collect(),
        }
    }

    fn order(&self, id: &str) -> usize {
        self.order.get(id).copied().unwrap_or(usize::MAX)
    }
}

#[derive(Serialize)]
struct Totals {
    crowns: usize,
    failed: usize,
    crown_volume: f64,
    projected_area: f64,
}

fn write_tables(dir: &Path, rows: &[Row], summary: &Summary, params: &Params) -> Result<()> {
    let alpha = match params.method {
        Method::Local { .. } => "alpha0",
        Method::Global { .. } => "alpha",
    };
    let json = || {
        let ok: Vec<&Row> = rows.iter().filter(|r| r.is_ok()).collect();
        let totals = Totals {
            crowns: ok.len(),
            failed: rows.len() - ok.len(),
            crown_volume: ok
                .iter()
                .filter_map(|r| r.metrics)
                .map(|m| m.crown_volume)
                .sum(),
            projected_area: ok
                .iter()
                .filter_map(|r| r.metrics)
                .map(|m| m.projected_area)
                .sum(),
        };
        let plain: Vec<Row> = rows
            .iter()
            .map(|r| Row {
                projection: Vec::new(),
                ..r.clone()
            })
            .collect();
        write_json(
            &dir.join("crowns.json"),
            &serde_json::json!({ "run": summary, "totals": totals, "trees": plain }),
            true,
        )
    };
    // The map layer, the longest (20,500 rows: 0.43 s, against 0.22 s for the CSV and 0.28 s for
    // the JSON, one after another), on one thread and the other two on the other; an error is
    // reported in the order csv, json, geojson whatever finished first.
    let (geojson, (csv, json)) = rayon::join(
        || write_geojson(&dir.join("crowns.geojson"), rows, summary.crs.as_deref()),
        || (write_csv(&dir.join("crowns.csv"), rows, alpha), json()),
    );
    csv?;
    json?;
    geojson?;
    Ok(())
}
