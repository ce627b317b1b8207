//! A forest run's output folder: `trees/<id>.<ext>` (each mesh renamed into place whole), the
//! journal `trees/journal.jsonl` (a row per finished tree, appended after its mesh, which
//! resuming reads), and at the end `crowns.csv`, `crowns.json`, `crowns.geojson` and, with glTF
//! meshes, one scene of every crown. The tables are written from the journal, a row at a time
//! in tree order, so the rows of a catalogue of any size never sit in memory together.

use std::collections::HashMap;
use std::fs::{File, OpenOptions};
use std::io::{self, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use serde::Serialize;

use super::catalogue::Catalogue;
use super::run::{Run, Sink};
use super::table::{file_stem, CsvWriter, GeojsonWriter, Row};
use super::{Grown, TreeId};
use crate::appearance::Look;
use crate::output::{write_atomically, GltfNode, GltfScene, MeshFormat, WriteError, WriteOptions};
use crate::params::Method;
use crate::selection::Selection;

/// In `DIR/trees`: the rows of the finished trees, one JSON line each, in the order the trees
/// finished (so it depends on the threads, unlike the tables), each appended after the tree's
/// mesh is in place. Resuming reads it. One file, not a row beside every mesh: creating and
/// renaming a second file per tree was 6% of a one-thread forest of small trees.
pub const JOURNAL: &str = "journal.jsonl";

/// The files a run writes at the top of its folder (the scene only with glTF trees).
pub const TABLES: [&str; 6] = [
    "crowns.csv",
    "crowns.json",
    "crowns.geojson",
    "crowns.glb",
    "crowns.gltf",
    "crowns.bin",
];

/// What to do with a folder that holds another run's outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reuse {
    /// Refuse it.
    Refuse,
    /// Clear those outputs first.
    Overwrite,
    /// Keep the trees that run finished and do the rest.
    Resume,
}

/// Why a folder cannot take a run's outputs.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FolderError {
    /// The folder holds another run's outputs, and [`Reuse::Refuse`].
    #[error("{} holds another run's outputs ({})", .dir.display(), .held.join(", "))]
    Occupied {
        /// The folder.
        dir: PathBuf,
        /// What it holds.
        held: Vec<String>,
    },
    /// Resuming with glTF meshes: the scene cannot be rebuilt from the trees already written.
    #[error("the glTF scene cannot be rebuilt from the trees an earlier run wrote: resume with ply, obj or off meshes, or start again")]
    ResumeScene,
    /// A file or folder of the run could not be made, read or written.
    #[error("{}: {source}", .path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The system's error.
        source: io::Error,
    },
    /// A table or the scene could not be written.
    #[error(transparent)]
    Write(#[from] WriteError),
}

/// Where a tree's row is: at a place in the journal, or (when the journal could not take it) here.
#[derive(Debug)]
enum Kept {
    Journal { at: u64, len: u32 },
    Here(Box<Row>),
}

/// A finished tree, for the tables: its row's place and what the totals add.
#[derive(Debug)]
struct Entry {
    id: TreeId,
    row: Kept,
    ok: bool,
    volume: f64,
    area: f64,
}

/// A journaled row an earlier run left, for resuming.
#[derive(Debug)]
struct Earlier {
    at: u64,
    len: u32,
    points: usize,
    ok: bool,
    volume: f64,
    area: f64,
}

/// The output folder of a forest run: a [`Sink`] that writes each tree's mesh and journals its
/// row, then [`Folder::finish`] writes the tables.
pub struct Folder {
    dir: PathBuf,
    trees: PathBuf,
    format: MeshFormat,
    look: Look,
    journal: Mutex<(File, u64)>,
    earlier: Mutex<HashMap<String, Earlier>>,
    entries: Mutex<Vec<Entry>>,
    scene: Option<Mutex<GltfScene<TreeId>>>,
}

/// What the run was asked and found, for `crowns.json`'s `run`.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// The inputs, sorted.
    pub inputs: Vec<String>,
    /// Where the ids came from.
    pub tree_id: String,
    /// The trees.
    pub trees: usize,
    /// Points read.
    pub points: usize,
    /// Points with no tree.
    pub points_without_tree: usize,
    /// The inputs' coordinate reference system.
    pub crs: Option<String>,
    /// `global` or `local`.
    pub method: String,
    /// The backend asked for.
    pub backend: String,
    /// The points each crown is made of.
    pub selection: Selection,
}

/// What [`Folder::finish`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Finished {
    /// Rows in the tables.
    pub rows: usize,
    /// Trees with a crown.
    pub crowns: usize,
    /// The scene, when one was written.
    pub scene: Option<PathBuf>,
}

impl Summary {
    /// The summary of a run of `run` over `inputs`, as `catalogue` indexed them: the inputs
    /// sorted (so the file does not depend on their order), the method and backend by name, the
    /// selection as its values.
    pub fn new(run: &Run, catalogue: &Catalogue, inputs: &[PathBuf]) -> Summary {
        let mut inputs: Vec<String> = inputs.iter().map(|p| p.display().to_string()).collect();
        inputs.sort();
        let params = run.params();
        Summary {
            inputs,
            tree_id: catalogue.attribute.clone(),
            trees: catalogue.trees,
            points: catalogue.points,
            points_without_tree: catalogue.without_tree,
            crs: catalogue.crs.clone(),
            method: match params.method {
                Method::Global { .. } => "global",
                Method::Local { .. } => "local",
            }
            .to_string(),
            backend: params.backend.as_str().to_string(),
            selection: params.selection.clone(),
        }
    }
}

#[derive(Serialize)]
struct Totals {
    crowns: usize,
    failed: usize,
    crown_volume: f64,
    projected_area: f64,
}

impl Folder {
    /// Make `dir` (and `dir/trees`) ready for a run writing `format` meshes with `look`.
    ///
    /// # Errors
    /// [`FolderError::Occupied`] with [`Reuse::Refuse`] when the folder holds another run's
    /// outputs; [`FolderError::ResumeScene`]; a folder or journal that cannot be made.
    pub fn prepare(
        dir: &Path,
        format: MeshFormat,
        look: Look,
        reuse: Reuse,
    ) -> Result<Folder, FolderError> {
        let scene = matches!(format, MeshFormat::Glb | MeshFormat::Gltf);
        if scene && reuse == Reuse::Resume {
            return Err(FolderError::ResumeScene);
        }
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
        if !held.is_empty() && reuse == Reuse::Refuse {
            return Err(FolderError::Occupied {
                dir: dir.to_path_buf(),
                held,
            });
        }
        if reuse == Reuse::Overwrite {
            for t in TABLES {
                let _ = std::fs::remove_file(dir.join(t));
            }
            if let Ok(entries) = std::fs::read_dir(&trees) {
                for e in entries.flatten() {
                    let _ = std::fs::remove_file(e.path());
                }
            }
        }
        std::fs::create_dir_all(&trees).map_err(|source| FolderError::Io {
            path: trees.clone(),
            source,
        })?;
        let journal_path = trees.join(JOURNAL);
        let io = |source| FolderError::Io {
            path: journal_path.clone(),
            source,
        };
        let (file, len, earlier) =
            open_journal(&journal_path, reuse == Reuse::Resume).map_err(io)?;
        Ok(Folder {
            dir: dir.to_path_buf(),
            trees,
            format,
            look,
            journal: Mutex::new((file, len)),
            earlier: Mutex::new(earlier),
            entries: Mutex::new(Vec::new()),
            scene: scene.then(|| Mutex::new(GltfScene::new(look))),
        })
    }

    /// `DIR/trees`.
    pub fn trees_dir(&self) -> &Path {
        &self.trees
    }

    /// The meshes' format.
    pub fn format(&self) -> MeshFormat {
        self.format
    }

    /// Trees an earlier run left in the journal, not yet claimed by this run.
    pub fn earlier(&self) -> usize {
        self.earlier.lock().map_or(0, |e| e.len())
    }

    /// Append `row` to the journal in one write; where it is.
    fn journal(&self, row: &Row) -> io::Result<(u64, u32)> {
        let mut line = serde_json::to_vec(row).map_err(io::Error::other)?;
        line.push(b'\n');
        let len = u32::try_from(line.len()).map_err(io::Error::other)?;
        let mut journal = self.journal.lock().unwrap_or_else(|e| e.into_inner());
        let at = journal.1;
        journal.0.write_all(&line)?;
        journal.1 += line.len() as u64;
        Ok((at, len))
    }

    /// Write the tables, a row at a time in tree order (ids in numeric order, then named ones),
    /// and the scene; `summary` is `crowns.json`'s `run`; the alpha column is named
    /// `alpha_column`.
    ///
    /// # Errors
    /// A row that cannot be read back from the journal, or a table that cannot be written.
    pub fn finish(self, summary: &Summary, alpha_column: &str) -> Result<Finished, FolderError> {
        let mut entries = self.entries.into_inner().unwrap_or_else(|e| e.into_inner());
        entries.sort_by(|a, b| a.id.cmp(&b.id));
        let journal_path = self.trees.join(JOURNAL);
        let io = |source| FolderError::Io {
            path: journal_path.clone(),
            source,
        };
        let mut journal = self
            .journal
            .into_inner()
            .unwrap_or_else(|e| e.into_inner())
            .0;
        journal.flush().map_err(io)?;
        let crowns = entries.iter().filter(|e| e.ok).count();
        let totals = Totals {
            crowns,
            failed: entries.len() - crowns,
            crown_volume: entries.iter().filter(|e| e.ok).map(|e| e.volume).sum(),
            projected_area: entries.iter().filter(|e| e.ok).map(|e| e.area).sum(),
        };
        let head = json_head(summary, &totals).map_err(|e| FolderError::Io {
            path: self.dir.join("crowns.json"),
            source: io::Error::other(e),
        })?;
        let rows = RowReader {
            file: &journal,
            path: &journal_path,
        };
        // The three tables side by side, each reading the rows back on its own.
        let csv = || {
            write_atomically(&self.dir.join("crowns.csv"), |w| {
                let mut csv = CsvWriter::new(w, alpha_column)?;
                entries.iter().try_for_each(|e| csv.row(&rows.get(e)?))
            })
        };
        let json = || {
            write_atomically(&self.dir.join("crowns.json"), |w| {
                w.write_all(head.as_bytes())?;
                write_json_rows(w, &entries, &rows)
            })
        };
        let geojson = || {
            write_atomically(&self.dir.join("crowns.geojson"), |w| {
                let mut layer = GeojsonWriter::new(w, summary.crs.as_deref())?;
                for e in entries.iter().filter(|e| e.ok) {
                    layer.row(&rows.get(e)?)?;
                }
                layer.finish()
            })
        };
        let (geojson, (csv, json)) = rayon::join(geojson, || rayon::join(csv, json));
        csv?;
        json?;
        geojson?;
        let scene = match self.scene {
            Some(scene) => {
                let scene = scene.into_inner().unwrap_or_else(|e| e.into_inner());
                let path = self.dir.join(format!("crowns.{}", self.format.extension()));
                scene.write(&path, true)?;
                Some(path)
            }
            None => None,
        };
        Ok(Finished {
            rows: entries.len(),
            crowns,
            scene,
        })
    }
}

impl Folder {
    /// [`Sink::done`], and the earlier run's row of the tree, read back from the journal.
    pub fn claim(&self, id: &TreeId, points: usize) -> Option<Row> {
        if !self.done(id, points) {
            return None;
        }
        let entries = self.entries.lock().unwrap_or_else(|e| e.into_inner());
        let journal = self.journal.lock().unwrap_or_else(|e| e.into_inner());
        let path = self.trees.join(JOURNAL);
        let reader = RowReader {
            file: &journal.0,
            path: &path,
        };
        entries
            .iter()
            .rev()
            .find(|e| &e.id == id)
            .and_then(|e| reader.get(e).ok())
    }
}

impl Sink for Folder {
    fn done(&self, id: &TreeId, points: usize) -> bool {
        let mut earlier = self.earlier.lock().unwrap_or_else(|e| e.into_inner());
        let Some(e) = earlier.get(&id.label) else {
            return false;
        };
        let complete = e.points == points
            && (!e.ok
                || self
                    .trees
                    .join(format!("{}.{}", file_stem(id), self.format.extension()))
                    .is_file());
        if !complete {
            return false;
        }
        if let Some(e) = earlier.remove(&id.label) {
            let mut entries = self.entries.lock().unwrap_or_else(|e| e.into_inner());
            entries.push(Entry {
                id: id.clone(),
                row: Kept::Journal {
                    at: e.at,
                    len: e.len,
                },
                ok: e.ok,
                volume: e.volume,
                area: e.area,
            });
        }
        true
    }

    fn keep(&self, grown: &Grown) -> Result<(), String> {
        let Ok(crown) = &grown.crown else {
            return Ok(());
        };
        if let Some(scene) = &self.scene {
            // Encoded on this tree's thread; only the push holds the lock.
            let node = GltfNode::new(self.look, &grown.id.label, &[crown.mesh()]);
            let mut scene = scene.lock().unwrap_or_else(|e| e.into_inner());
            scene.push(grown.id.clone(), node);
        }
        // Renamed into place whole, but not flushed one by one: a crash of the machine (not of
        // the program) may cost the last trees, which resuming then redoes.
        let options = WriteOptions {
            no_sync: true,
            look: self.look,
            ..WriteOptions::default()
        };
        let path = self.trees.join(format!(
            "{}.{}",
            file_stem(&grown.id),
            self.format.extension()
        ));
        crown
            .write_with(path, &options)
            .map_err(|e| with_causes(&e))
    }

    fn record(&self, id: TreeId, mut row: Row) {
        let (volume, area) = row
            .metrics
            .map_or((0.0, 0.0), |m| (m.crown_volume, m.projected_area));
        let mut ok = row.is_ok();
        let kept = match self.journal(&row) {
            Ok((at, len)) => Kept::Journal { at, len },
            Err(e) => {
                ok = false;
                row.fail(format!(
                    "cannot write to {}: {e}",
                    self.trees.join(JOURNAL).display()
                ));
                Kept::Here(Box::new(row))
            }
        };
        let mut entries = self.entries.lock().unwrap_or_else(|e| e.into_inner());
        entries.push(Entry {
            id,
            row: kept,
            ok,
            volume,
            area,
        });
    }
}

/// An error and its causes, as `error: cause: cause`.
fn with_causes(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        text.push_str(": ");
        text.push_str(&c.to_string());
        cause = c.source();
    }
    text
}

/// Open (or create) the journal for appending; a last line cut short by an interrupted run is
/// ended, so the next row starts a line of its own. With `resume`, the rows it holds: a line
/// that does not parse (the last one of a run cut off while writing it) is skipped; of two rows
/// of one tree, the later holds. Returns the file, its length and those rows.
fn open_journal(path: &Path, resume: bool) -> io::Result<(File, u64, HashMap<String, Earlier>)> {
    let mut file = OpenOptions::new()
        .create(true)
        .append(true)
        .read(true)
        .open(path)?;
    let mut len = file.metadata()?.len();
    let mut earlier = HashMap::new();
    if resume && len > 0 {
        let mut text = Vec::new();
        file.seek(SeekFrom::Start(0))?;
        file.read_to_end(&mut text)?;
        let mut at = 0u64;
        for line in text.split_inclusive(|&b| b == b'\n') {
            let start = at;
            at += line.len() as u64;
            let Ok(row) = serde_json::from_slice::<Row>(line) else {
                continue;
            };
            let Ok(line_len) = u32::try_from(line.len()) else {
                continue;
            };
            let (volume, area) = row
                .metrics
                .map_or((0.0, 0.0), |m| (m.crown_volume, m.projected_area));
            earlier.insert(
                row.tree_id.clone(),
                Earlier {
                    at: start,
                    len: line_len,
                    points: row.points,
                    ok: row.is_ok(),
                    volume,
                    area,
                },
            );
        }
    }
    if len > 0 {
        let mut last = [0u8];
        file.seek(SeekFrom::Start(len - 1))?;
        file.read_exact(&mut last)?;
        if last[0] != b'\n' {
            file.write_all(b"\n")?;
            len += 1;
        }
    }
    Ok((file, len, earlier))
}

/// Reads rows back from the journal by their place.
struct RowReader<'a> {
    file: &'a File,
    path: &'a Path,
}

impl RowReader<'_> {
    fn get(&self, e: &Entry) -> io::Result<Row> {
        use std::os::unix::fs::FileExt;
        match &e.row {
            Kept::Here(row) => Ok((**row).clone()),
            Kept::Journal { at, len } => {
                let mut line = vec![0u8; *len as usize];
                self.file.read_exact_at(&mut line, *at)?;
                serde_json::from_slice(&line).map_err(|err| {
                    io::Error::other(format!(
                        "{}: the row of tree {} at byte {at} does not read back: {err}",
                        self.path.display(),
                        e.id.label
                    ))
                })
            }
        }
    }
}

/// `crowns.json` up to its rows: the pretty form of `{"run": .., "totals": .., "trees": [`,
/// every object's keys in order (as a `serde_json::Value` writes them).
fn json_head(summary: &Summary, totals: &Totals) -> serde_json::Result<String> {
    let pretty = |v: serde_json::Value| serde_json::to_string_pretty(&v);
    let run = indent(&pretty(serde_json::to_value(summary)?)?, "  ");
    let totals = indent(&pretty(serde_json::to_value(totals)?)?, "  ");
    Ok(format!(
        "{{\n  \"run\": {run},\n  \"totals\": {totals},\n  \"trees\": "
    ))
}

/// Every line but the first of `text` indented by `by`.
fn indent(text: &str, by: &str) -> String {
    text.replace('\n', &format!("\n{by}"))
}

/// The rows of `crowns.json` (without their projections, which the map layer has) and its end:
/// the bytes `serde_json`'s pretty form of the whole document gives.
fn write_json_rows(w: &mut dyn Write, entries: &[Entry], rows: &RowReader<'_>) -> io::Result<()> {
    if entries.is_empty() {
        return w.write_all(b"[]\n}\n");
    }
    w.write_all(b"[")?;
    for (k, e) in entries.iter().enumerate() {
        let row = Row {
            projection: Vec::new(),
            ..rows.get(e)?
        };
        let text = serde_json::to_value(&row)
            .and_then(|v| serde_json::to_string_pretty(&v))
            .map_err(io::Error::other)?;
        w.write_all(if k == 0 { b"\n    " } else { b",\n    " })?;
        w.write_all(indent(&text, "    ").as_bytes())?;
    }
    w.write_all(b"\n  ]\n}\n")
}
