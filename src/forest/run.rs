//! The forest engine: one run's rules, for every front end. [`Run`] takes the reconstruct
//! parameters and a memory budget; [`Run::open`] indexes the inputs ([`Catalogue`]) and
//! [`Run::grow`] grows every tree, a group of inputs at a time, and hands each tree's row to a
//! [`Sink`]: the command line's output folder ([`super::folder::Folder`]), or rows collected in
//! memory for a notebook ([`Collect`]).
//!
//! The rules live here and only here: a forest writes no report and runs no global comparison;
//! the alpha column is `alpha0` for the local method; a tree whose outputs cannot be written is
//! a failed row with the write's error as its reason; a row's status is [`Status`].

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use glam::DVec3;

use super::catalogue::{Budget, Catalogue, Streamed};
use super::table::Row;
use super::{from_points, grow, ForestError, Grown, Tree, TreeId};
use crate::boundary::Mesh;
use crate::limits::bytes_per_point;
use crate::output::WriteOptions;
use crate::params::{Method, Params};

pub use super::table::Status;

/// What a run does with each tree besides growing it.
pub trait Sink: Sync {
    /// Whether the tree (of `points` points) is done already (an earlier run's row): it is then
    /// not grown again, and the sink keeps that row.
    fn done(&self, id: &TreeId, points: usize) -> bool {
        let _ = (id, points);
        false
    }

    /// The tree's points, before it grows or is found done (for a picture of the plot).
    fn before(&self, tree: &Tree) {
        let _ = tree;
    }

    /// Write the tree's outputs (its mesh, its node of a scene). An error fails the tree's row
    /// with this text as its reason.
    ///
    /// # Errors
    /// The write's, as text.
    fn keep(&self, grown: &Grown) -> Result<(), String>;

    /// The tree's final row.
    fn record(&self, id: TreeId, row: Row);
}

/// A forest run: the reconstruct parameters every tree is grown with, and the memory budget.
#[derive(Debug, Clone)]
pub struct Run {
    params: Params,
    budget: Budget,
}

/// What [`Run::grow`] did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Grew {
    /// Trees grown.
    pub grown: usize,
    /// Trees an earlier run had done ([`Sink::done`]).
    pub resumed: usize,
    /// How the inputs were read.
    pub streamed: Streamed,
}

impl Run {
    /// A run with `params` for every tree, under the forest's rules: no report, no global
    /// comparison, metrics on. Its memory budget is `params.limits.max_memory` (the whole run's:
    /// the points it holds and the trees growing), which also still limits each crown.
    pub fn new(params: &Params) -> Run {
        let mut params = Params {
            report: false,
            metrics: true,
            progress: None,
            ..params.clone()
        };
        if let Method::Local { compare_global, .. } = &mut params.method {
            *compare_global = false;
        }
        let budget = Budget {
            bytes: params.limits.max_memory,
            is_default: params.limits.memory_is_default,
            growth_per_point: bytes_per_point(params.backend),
        };
        Run { params, budget }
    }

    /// The parameters every tree is grown with.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The tables' alpha column: `alpha`, or `alpha0` for the local method.
    pub fn alpha_column(&self) -> &'static str {
        match self.params.method {
            Method::Local { .. } => "alpha0",
            Method::Global { .. } => "alpha",
        }
    }

    /// Index the inputs: see [`Catalogue::open`].
    ///
    /// # Errors
    /// As [`Catalogue::open`].
    pub fn open(
        &self,
        inputs: &[PathBuf],
        tree_id: Option<&str>,
    ) -> Result<Catalogue, ForestError> {
        Catalogue::open(inputs, tree_id, self.budget)
    }

    /// The trees of points in memory: see [`from_points`].
    ///
    /// # Errors
    /// As [`from_points`].
    pub fn points(
        &self,
        points: &[DVec3],
        ids: &[f64],
        classes: Option<&[u8]>,
        attribute: &str,
    ) -> Result<Catalogue, ForestError> {
        from_points(points, ids, classes, attribute).map(Catalogue::whole)
    }

    /// Grow every tree of `catalogue` (those `sink` has not done already), in parallel on the
    /// current thread pool, and give each row to `sink`. The rows do not depend on the thread
    /// count, the inputs' order or their points' order.
    ///
    /// # Errors
    /// An input that cannot be read again, or a catalogue whose waiting trees overrun the
    /// budget ([`Catalogue::read`]); a tree's own failure is its row.
    pub fn grow(&self, catalogue: Catalogue, sink: &dyn Sink) -> Result<Grew, ForestError> {
        let mut grew = Grew::default();
        let streamed = catalogue.read(|mut forest| {
            for tree in &forest.trees {
                sink.before(tree);
            }
            let before = forest.trees.len();
            forest.trees.retain(|t| !sink.done(&t.id, t.points.len()));
            grew.resumed += before - forest.trees.len();
            grew.grown += forest.trees.len();
            grow(forest, &self.params, |grown| {
                let mut row = Row::of(&grown);
                if grown.crown.is_ok() {
                    if let Err(reason) = sink.keep(&grown) {
                        row.fail(reason);
                    }
                }
                sink.record(grown.id, row);
            });
            Ok(())
        })?;
        grew.streamed = streamed;
        Ok(grew)
    }
}

/// The rows kept in memory (a notebook's table), and, as asked, each crown's mesh written into a
/// folder or kept too.
#[derive(Debug)]
pub struct Collect {
    meshes_dir: Option<PathBuf>,
    extension: &'static str,
    keep_meshes: bool,
    rows: Mutex<Vec<(TreeId, Row)>>,
    meshes: Mutex<Vec<(TreeId, Mesh)>>,
}

/// A tree's mesh kept by [`Collect`]: its id and mesh.
pub type KeptMesh = (String, Mesh);

impl Collect {
    /// Rows only; with `meshes_dir`, each crown also written there as `<id>.<extension>`
    /// (`ply`, `obj` or `off`; the folder is created); with `keep_meshes`, kept in memory.
    ///
    /// # Errors
    /// A folder that cannot be created.
    pub fn new(
        meshes_dir: Option<&Path>,
        extension: &'static str,
        keep_meshes: bool,
    ) -> std::io::Result<Collect> {
        if let Some(dir) = meshes_dir {
            std::fs::create_dir_all(dir)?;
        }
        Ok(Collect {
            meshes_dir: meshes_dir.map(Path::to_path_buf),
            extension,
            keep_meshes,
            rows: Mutex::new(Vec::new()),
            meshes: Mutex::new(Vec::new()),
        })
    }

    /// The rows and the kept meshes, by tree id.
    pub fn finish(self) -> (Vec<Row>, Vec<KeptMesh>) {
        let mut rows = self.rows.into_inner().unwrap_or_else(|e| e.into_inner());
        rows.sort_by(|a, b| a.0.cmp(&b.0));
        let mut meshes = self.meshes.into_inner().unwrap_or_else(|e| e.into_inner());
        meshes.sort_by(|a, b| a.0.cmp(&b.0));
        (
            rows.into_iter().map(|(_, r)| r).collect(),
            meshes.into_iter().map(|(id, m)| (id.label, m)).collect(),
        )
    }
}

impl Sink for Collect {
    fn keep(&self, grown: &Grown) -> Result<(), String> {
        let Ok(crown) = &grown.crown else {
            return Ok(());
        };
        if self.keep_meshes {
            let mut meshes = self.meshes.lock().unwrap_or_else(|e| e.into_inner());
            meshes.push((grown.id.clone(), crown.mesh().clone()));
        }
        if let Some(dir) = &self.meshes_dir {
            let path = dir.join(format!(
                "{}.{}",
                super::table::file_stem(&grown.id),
                self.extension
            ));
            let options = WriteOptions {
                no_sync: true,
                ..WriteOptions::default()
            };
            crown
                .write_with(&path, &options)
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    }

    fn record(&self, id: TreeId, row: Row) {
        let mut rows = self.rows.lock().unwrap_or_else(|e| e.into_inner());
        rows.push((id, row));
    }
}
