//! Forests: a crown for every tree of a segmented plot. [`gather`] pools the points of one or
//! more plots by their tree id (or takes one file per tree), [`grow`] reconstructs every tree
//! through the library's facade ([`crate::reconstruct_cloud`]), in parallel, each tree's
//! failure its own, and [`table`] writes the rows, the map layer and the meshes.
#![warn(missing_docs)]

pub mod catalogue;
pub mod folder;
pub mod run;
pub mod table;

pub use catalogue::{Budget, Catalogue, Streamed};
pub use folder::{Folder, FolderError, Reuse, Summary};
pub use run::{Collect, Grew, Run, Sink};
pub use table::{Row, Status};

use std::cmp::Ordering;
use std::collections::btree_map::Entry;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use glam::DVec3;
use rayon::prelude::*;

use crate::crown::{reconstruct_cloud, Crown};
use crate::error::Error;
use crate::limits::format_size;
use crate::params::Params;
use crate::points::ids::{is_no_tree, IdError, TreeIds};
use crate::points::{read_points_and_ids, Cloud, Format, ReadError};

/// A tree's id: a number from a plot's id attribute, or a per-tree file's stem.
#[derive(Debug, Clone, PartialEq)]
pub struct TreeId {
    /// The id as written in the outputs (`12`, `3.5`, `oak_07`).
    pub label: String,
    /// The numeric id, for ids from an attribute.
    pub number: Option<f64>,
}

impl TreeId {
    fn number(v: f64) -> TreeId {
        TreeId {
            label: format!("{v}"),
            number: Some(v),
        }
    }
}

impl Eq for TreeId {}

impl Ord for TreeId {
    /// Numeric ids in numeric order, before named ones in byte order.
    fn cmp(&self, other: &Self) -> Ordering {
        match (self.number, other.number) {
            (Some(a), Some(b)) => a.total_cmp(&b),
            (Some(_), None) => Ordering::Less,
            (None, Some(_)) => Ordering::Greater,
            (None, None) => self.label.cmp(&other.label),
        }
    }
}

impl PartialOrd for TreeId {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// One tree's points (with their LAS classes where the files have them), in a canonical order:
/// sorted by coordinates, so the crown does not depend on the input's point or file order.
#[derive(Debug, Clone, PartialEq)]
pub struct Tree {
    /// The tree's id.
    pub id: TreeId,
    /// Its points.
    pub points: Vec<DVec3>,
    /// Their classes, where every file the tree came from has them.
    pub classes: Option<Vec<u8>>,
}

/// The trees of a run's inputs.
#[derive(Debug, Clone, PartialEq)]
pub struct Forest {
    /// The trees, sorted by id.
    pub trees: Vec<Tree>,
    /// Where the ids came from: the attribute's name, or `file` for one file per tree.
    pub attribute: String,
    /// Points with no tree (no id, NaN, infinite, the attribute's no-data value, or 0 for
    /// `point_source_id` and `user_data`): counted, never meshed.
    pub without_tree: usize,
    /// Points read in all.
    pub points: usize,
    /// The coordinate reference system of the first LAS input that names one (`EPSG:32611`).
    pub crs: Option<String>,
}

/// Why the inputs give no forest.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ForestError {
    /// An input could not be read.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// An input's tree ids could not be read.
    #[error(transparent)]
    Ids(#[from] IdError),
    /// Some inputs have tree ids and others not.
    #[error("{}: no tree id attribute, while {} has '{attribute}': give every plot its ids, or name the attribute", .path.display(), .other.display())]
    Mixed {
        /// The input without ids.
        path: PathBuf,
        /// An input with them.
        other: PathBuf,
        /// Its attribute.
        attribute: String,
    },
    /// In-memory points and their ids (or classes) of different lengths ([`from_points`]).
    #[error("{points} points but {what} {count}: give one per point")]
    Lengths {
        /// The points.
        points: usize,
        /// `tree ids` or `classes`.
        what: &'static str,
        /// How many of those.
        count: usize,
    },
    /// The largest tree alone needs more memory than the run's budget.
    #[error("tree {tree} has {points} points, which need an estimated {} to pool and grow, above the memory budget of {} ({})", format_size(*.needs), format_size(*.budget), if *.is_default { "the memory available now" } else { "the budget given" })]
    TreeOverBudget {
        /// The tree's id.
        tree: String,
        /// Its points.
        points: usize,
        /// The estimate, in bytes.
        needs: u64,
        /// The budget, in bytes.
        budget: u64,
        /// Whether the budget is the machine's default.
        is_default: bool,
    },
    /// Trees waiting for later inputs would hold more than the budget with the next inputs read.
    #[error("{trees} trees that continue in later inputs hold {points} points, which with the inputs from {} would pass the memory budget of {}: give each tree's points in fewer, nearer inputs, or a larger budget", .next.display(), format_size(*.budget))]
    HeldOverBudget {
        /// The trees waiting.
        trees: usize,
        /// Their points.
        points: usize,
        /// The next input to read.
        next: PathBuf,
        /// The budget, in bytes.
        budget: u64,
    },
    /// Two per-tree files have the same stem.
    #[error("{} and {}: two per-tree files with the same name give the tree id '{id}' twice", .first.display(), .second.display())]
    DuplicateStem {
        /// The first file.
        first: PathBuf,
        /// The second.
        second: PathBuf,
        /// The stem.
        id: String,
    },
}

/// Read the inputs and pool their points by tree id.
///
/// - With `tree_id`, every input is a plot and that attribute holds the ids.
/// - Without it, a plot's ids come from the first of the usual names
///   ([`crate::points::ids::USUAL_NAMES`]) it has. If no input has one and there are several
///   inputs, each input is one tree, its id the file stem; a single input with none is an error
///   that lists its attributes.
///
/// # Errors
/// [`ForestError`], naming the file.
pub fn gather(inputs: &[PathBuf], tree_id: Option<&str>) -> Result<Forest, ForestError> {
    // The files are read side by side; the first error in input order is the one reported, so
    // it does not depend on the thread count.
    type Read = Result<(Cloud, Result<TreeIds, IdError>), ReadError>;
    let read: Vec<Read> = inputs
        .par_iter()
        .map(|path| read_points_and_ids(path, tree_id))
        .collect();
    let several = inputs.len() > 1;
    let mut clouds = Vec::with_capacity(inputs.len());
    let mut read_ids = Vec::with_capacity(inputs.len());
    for r in read {
        let (cloud, ids) = r?;
        clouds.push(cloud);
        read_ids.push(ids);
    }
    let mut ids: Vec<Option<TreeIds>> = Vec::with_capacity(inputs.len());
    for ((path, cloud), read) in inputs.iter().zip(&clouds).zip(read_ids) {
        ids.push(input_ids(path, cloud.points.len(), read, tree_id, several)?);
    }
    let attributes: Vec<Option<&str>> = ids
        .iter()
        .map(|t| t.as_ref().map(|t| t.attribute.as_str()))
        .collect();
    let attribute = ids_attribute(inputs, &attributes)?;
    let crs = clouds.iter().find_map(|c| c.crs.clone());
    let points = clouds.iter().map(|c| c.points.len()).sum();
    let mut forest = match attribute {
        None => per_file(inputs, clouds)?,
        Some(attribute) => pooled(clouds, ids.into_iter().flatten().collect(), attribute),
    };
    forest.crs = crs;
    forest.points = points;
    forest.trees.par_iter_mut().for_each(canonical_order);
    Ok(forest)
}

/// An input's ids as read beside its `points` points: `None` when it has no id attribute and
/// may be one tree of one file per tree (no attribute named and `several` inputs).
///
/// # Errors
/// A count that is not the points', or an attribute missing where one is needed.
pub(crate) fn input_ids(
    path: &Path,
    points: usize,
    read: Result<TreeIds, IdError>,
    tree_id: Option<&str>,
    several: bool,
) -> Result<Option<TreeIds>, ForestError> {
    match read {
        Ok(t) if t.values.len() == points => Ok(Some(t)),
        Ok(t) => Err(ReadError::LasCountMismatch {
            path: path.to_path_buf(),
            declared: points as u64,
            found: t.values.len() as u64,
        }
        .into()),
        Err(IdError::NoAttribute { .. }) if tree_id.is_none() && several => Ok(None),
        Err(e) => Err(e.into()),
    }
}

/// Where the trees' ids come from, given each input's attribute (`None`: it has none): the
/// attribute of the first input with one, or `None` for one file per tree.
///
/// # Errors
/// [`ForestError::Mixed`] when some inputs have ids and others not.
pub(crate) fn ids_attribute(
    inputs: &[PathBuf],
    attributes: &[Option<&str>],
) -> Result<Option<String>, ForestError> {
    let with_ids = attributes.iter().position(Option::is_some);
    let without = attributes.iter().position(Option::is_none);
    match (with_ids, without) {
        (Some(w), Some(n)) => Err(ForestError::Mixed {
            path: inputs[n].clone(),
            other: inputs[w].clone(),
            attribute: attributes[w].unwrap_or_default().to_string(),
        }),
        (None, _) => Ok(None),
        (Some(w), None) => Ok(attributes[w].map(str::to_string)),
    }
}

/// The trees of points already in memory (a notebook's arrays): point `i` belongs to the tree
/// `ids[i]`, an id for which [`crate::points::ids::is_no_tree`] holds meaning no tree; pooled and
/// ordered as [`gather`] pools a plot's, so the crowns are those of `crownshape forest` on a
/// file with these points and ids. `attribute` names where the ids came from.
///
/// # Errors
/// [`ForestError::Lengths`] when `ids` or `classes` is not one per point.
pub fn from_points(
    points: &[DVec3],
    ids: &[f64],
    classes: Option<&[u8]>,
    attribute: &str,
) -> Result<Forest, ForestError> {
    let lengths = |what, count| ForestError::Lengths {
        points: points.len(),
        what,
        count,
    };
    if ids.len() != points.len() {
        return Err(lengths("tree ids", ids.len()));
    }
    if let Some(c) = classes.filter(|c| c.len() != points.len()) {
        return Err(lengths("classes", c.len()));
    }
    let cloud = Cloud {
        source: PathBuf::from("points"),
        points: points.to_vec(),
        classes: classes.map(<[u8]>::to_vec),
        format: Format::Text,
        held_bytes: 0,
        crs: None,
    };
    let values = ids
        .iter()
        .map(|&v| if is_no_tree(v) { f64::NAN } else { v })
        .collect();
    let ids = TreeIds {
        attribute: attribute.to_string(),
        values,
    };
    let mut forest = pooled(vec![cloud], vec![ids], attribute.to_string());
    forest.points = points.len();
    forest.trees.par_iter_mut().for_each(canonical_order);
    Ok(forest)
}

fn per_file(inputs: &[PathBuf], clouds: Vec<Cloud>) -> Result<Forest, ForestError> {
    let mut by_id: BTreeMap<String, (PathBuf, Cloud)> = BTreeMap::new();
    for (path, cloud) in inputs.iter().zip(clouds) {
        let id = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        if let Some((first, _)) = by_id.get(&id) {
            return Err(ForestError::DuplicateStem {
                first: first.clone(),
                second: path.clone(),
                id,
            });
        }
        by_id.insert(id, (path.clone(), cloud));
    }
    let mut trees: Vec<Tree> = by_id
        .into_iter()
        .map(|(label, (_, cloud))| Tree {
            id: TreeId {
                number: None,
                label,
            },
            points: cloud.points,
            classes: cloud.classes,
        })
        .collect();
    trees.sort_by(|a, b| a.id.cmp(&b.id));
    Ok(Forest {
        trees,
        attribute: "file".to_string(),
        without_tree: 0,
        points: 0,
        crs: None,
    })
}

/// A tree being pooled: its id, its points, their classes.
type Pooling = (f64, Vec<DVec3>, Vec<u8>);

/// One cloud's trees by id (the id's bits, -0.0 made 0.0), and the number of points with no
/// tree.
type Pool = (BTreeMap<u64, Pooling>, usize);

fn pooled(clouds: Vec<Cloud>, ids: Vec<TreeIds>, attribute: String) -> Forest {
    let all_classified = clouds.iter().all(|c| c.classes.is_some());
    // Each cloud is pooled on its own, side by side; the trees are then joined across the
    // clouds in input order. The order of a tree's points is not kept (canonical_order sorts
    // them), so neither the file order nor the thread count shows in the trees.
    let pools: Vec<Pool> = clouds
        .into_par_iter()
        .zip(ids)
        .map(|(cloud, ids)| pool_cloud(&cloud, &ids, all_classified))
        .collect();
    let mut by_id: BTreeMap<u64, Pooling> = BTreeMap::new();
    let mut without_tree = 0;
    for (pool, without) in pools {
        without_tree += without;
        join(&mut by_id, pool);
    }
    let mut trees: Vec<Tree> = by_id
        .into_values()
        .map(|(id, points, classes)| Tree {
            id: TreeId::number(id),
            points,
            classes: all_classified.then_some(classes),
        })
        .collect();
    trees.sort_by(|a, b| a.id.cmp(&b.id));
    Forest {
        trees,
        attribute,
        without_tree,
        points: 0,
        crs: None,
    }
}

/// Join one cloud's trees into `by_id` (a tree already there gets the new points appended);
/// returns the points joined.
fn join(by_id: &mut BTreeMap<u64, Pooling>, pool: BTreeMap<u64, Pooling>) -> usize {
    let mut joined_points = 0;
    for (key, mut tree) in pool {
        joined_points += tree.1.len();
        match by_id.entry(key) {
            Entry::Vacant(e) => {
                e.insert(tree);
            }
            Entry::Occupied(mut e) => {
                let joined = e.get_mut();
                joined.1.append(&mut tree.1);
                joined.2.append(&mut tree.2);
            }
        }
    }
    joined_points
}

/// The pool of one cloud (see [`Pool`]); classes are kept only when every cloud has them.
fn pool_cloud(cloud: &Cloud, ids: &TreeIds, keep_classes: bool) -> Pool {
    let mut by_id: BTreeMap<u64, Pooling> = BTreeMap::new();
    let mut without_tree = 0;
    for (i, (p, id)) in cloud.points.iter().zip(&ids.values).enumerate() {
        if id.is_nan() {
            without_tree += 1;
            continue;
        }
        // -0.0 and 0.0 are one tree.
        let key = (id + 0.0).to_bits();
        let entry = by_id
            .entry(key)
            .or_insert_with(|| (*id + 0.0, Vec::new(), Vec::new()));
        entry.1.push(*p);
        if keep_classes {
            entry.2.push(cloud.classes.as_ref().map_or(0, |c| c[i]));
        }
    }
    (by_id, without_tree)
}

/// Sort a tree's points (and classes) by x, then y, then z, then class. Points that compare
/// equal are the same bits, so an unstable sort gives the one order.
fn canonical_order(tree: &mut Tree) {
    let by_coordinates = |p: &DVec3, q: &DVec3| {
        p.x.total_cmp(&q.x)
            .then(p.y.total_cmp(&q.y))
            .then(p.z.total_cmp(&q.z))
    };
    match tree.classes.take() {
        None => tree.points.sort_unstable_by(by_coordinates),
        Some(classes) => {
            let mut pairs: Vec<(DVec3, u8)> = tree.points.iter().copied().zip(classes).collect();
            pairs.sort_unstable_by(|(p, a), (q, b)| by_coordinates(p, q).then(a.cmp(b)));
            let (points, classes) = pairs.into_iter().unzip();
            tree.points = points;
            tree.classes = Some(classes);
        }
    }
}

/// One tree's outcome.
#[derive(Debug)]
pub struct Grown {
    /// The tree's id.
    pub id: TreeId,
    /// The tree's points.
    pub points: usize,
    /// The crown, or why there is none.
    pub crown: Result<Crown, Error>,
    /// Seconds for this tree.
    pub seconds: f64,
}

/// Trees of at least this many points are reconstructed one after another on every thread,
/// after the smaller ones, which run side by side on one thread each.
pub const BIG_TREE: usize = 200_000;

/// Reconstruct every tree with `params` (its backend, method, selection), smaller trees side by
/// side on one thread each, the big ones after them on all threads. `done` turns each tree's
/// outcome into what the caller keeps (it runs on any thread, as each tree ends, so a caller can
/// write the tree's outputs and drop its mesh). The results come back in the forest's order
/// (by id) and do not depend on the thread count.
pub fn grow<R, F>(forest: Forest, params: &Params, done: F) -> Vec<R>
where
    R: Send,
    F: Fn(Grown) -> R + Sync,
{
    let one = |(k, tree): (usize, Tree), threads: usize| {
        let start = Instant::now();
        let cloud = Cloud {
            source: PathBuf::from(format!("tree {}", tree.id.label)),
            points: tree.points,
            classes: tree.classes,
            format: Format::Text,
            held_bytes: 0,
            crs: None,
        };
        let n = cloud.points.len();
        let p = Params {
            threads,
            progress: None,
            ..params.clone()
        };
        let crown = reconstruct_cloud(cloud, &p);
        let grown = Grown {
            id: tree.id,
            points: n,
            crown,
            seconds: start.elapsed().as_secs_f64(),
        };
        (k, done(grown))
    };
    let (big, small): (Vec<_>, Vec<_>) = forest
        .trees
        .into_iter()
        .enumerate()
        .partition(|(_, t)| t.points.len() >= BIG_TREE);
    let mut out: Vec<(usize, R)> = small.into_par_iter().map(|t| one(t, 1)).collect();
    out.extend(big.into_iter().map(|t| one(t, params.threads)));
    out.sort_by_key(|(k, _)| *k);
    out.into_iter().map(|(_, r)| r).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn from_points_pools_by_id_in_canonical_order_and_counts_the_treeless() {
        let p = |x: f64| DVec3::new(x, 0.0, 0.0);
        let points = [p(3.0), p(1.0), p(2.0), p(0.5), p(9.0), p(8.0)];
        // -0.0 and 0.0 are one tree; NaN, infinite and lidR's NA are no tree.
        let ids = [0.0, 7.0, -0.0, f64::NAN, f64::INFINITY, 1.7e308];
        let forest = from_points(&points, &ids, None, "treeID").unwrap();
        assert_eq!(forest.points, 6);
        assert_eq!(forest.without_tree, 3);
        assert_eq!(forest.attribute, "treeID");
        let labels: Vec<&str> = forest.trees.iter().map(|t| t.id.label.as_str()).collect();
        assert_eq!(labels, ["0", "7"]);
        assert_eq!(forest.trees[0].points, [p(2.0), p(3.0)]);
        // The same points in another order give the same forest.
        let (rp, ri): (Vec<DVec3>, Vec<f64>) = points.iter().zip(ids).rev().unzip();
        assert_eq!(from_points(&rp, &ri, None, "treeID").unwrap(), forest);
        let classes = [2u8, 5, 5, 1, 1, 1];
        let with = from_points(&points, &ids, Some(&classes), "treeID").unwrap();
        assert_eq!(with.trees[0].classes.as_deref(), Some(&[5u8, 2][..]));
    }

    #[test]
    fn from_points_refuses_ids_or_classes_not_one_per_point() {
        let points = [DVec3::ZERO; 3];
        let e = from_points(&points, &[1.0; 2], None, "id").unwrap_err();
        assert_eq!(e.to_string(), "3 points but tree ids 2: give one per point");
        let e = from_points(&points, &[1.0; 3], Some(&[0; 4]), "id").unwrap_err();
        assert!(
            matches!(
                e,
                ForestError::Lengths {
                    what: "classes",
                    count: 4,
                    ..
                }
            ),
            "{e}"
        );
    }
}
