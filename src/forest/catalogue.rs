//! A catalogue of inputs (a plot's tiles, or files of one tree each) read in bounded memory.
//!
//! The design: **an index pass, then the tiles in a fixed order.** When every input fits in one
//! read ([`BATCH_POINTS`] and the budget), the inputs are read once and pooled whole
//! ([`super::gather`]). Otherwise a first pass reads each input and keeps only its tree ids:
//! for each tree, how many points it has and the last input (in the order of the inputs' paths)
//! that holds any of them. The second pass reads the inputs in that order, a group at a time,
//! pools their points by tree, and hands on every tree whose last input has been read; a tree
//! cut by tile borders, or whose id comes back in a tile far away, waits, whole, until its last
//! input. Tile bounds would be cheaper than the first pass but cannot see an id that comes back
//! far away, and the inputs' own order would make memory depend on the order they were given.
//! The trees are the ones [`super::gather`] pools, point for point, so the crowns are too.

use std::collections::{BTreeMap, HashMap};
use std::ops::Range;
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use super::{
    canonical_order, gather, ids_attribute, input_ids, join, per_file, pool_cloud, Forest,
    ForestError, Pooling, Tree, TreeId,
};
use crate::points::ids::TreeIds;
use crate::points::{read_ids_only, read_points_and_ids};
use crate::points::{Cloud, Format};

/// Bytes a point costs while its input is read and pooled: the cloud's point and class, its
/// id, and its copy in the pool, with the containers' slack.
pub const READ_BYTES_PER_POINT: u64 = 64;

/// Bytes a point of a tree that waits for a later input costs (its point and class in the pool).
pub const HELD_BYTES_PER_POINT: u64 = 32;

/// The inputs read at once hold at most about this many points (fewer when the budget says so):
/// enough trees between two reads to keep every thread busy, and the same memory for a
/// catalogue of any size. A catalogue of at most this many points is read whole, once.
pub const BATCH_POINTS: u64 = 4_000_000;

/// What a run may hold, and what a tree costs while it grows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Budget {
    /// The most bytes the run's points and growing trees may take (`None`: no limit).
    pub bytes: Option<u64>,
    /// Whether that is the machine's default rather than the caller's.
    pub is_default: bool,
    /// A growing tree's peak bytes per point ([`crate::limits::bytes_per_point`]).
    pub growth_per_point: u64,
}

/// How a catalogue is read, and what its index found.
#[derive(Debug)]
pub struct Catalogue {
    /// Where the ids came from: the attribute's name, or `file` for one file per tree.
    pub attribute: String,
    /// The trees.
    pub trees: usize,
    /// Points read in all.
    pub points: usize,
    /// Points with no tree.
    pub without_tree: usize,
    /// The coordinate reference system of the first LAS input that names one.
    pub crs: Option<String>,
    /// The groups of inputs read one after another (1: read whole).
    pub batches: usize,
    source: Source,
}

#[derive(Debug)]
enum Source {
    /// Every input read at once.
    Whole(Forest),
    /// Read a group at a time.
    Stream(Stream),
}

#[derive(Debug)]
struct Stream {
    /// The inputs in the order they are read (by path).
    inputs: Vec<PathBuf>,
    tree_id: Option<String>,
    /// One tree per file.
    per_file: bool,
    /// Whether every input has classes.
    keep_classes: bool,
    /// Each tree's last input (its position in `inputs`), by the id's bits.
    last: HashMap<u64, usize>,
    /// Each input's estimated points.
    estimates: Vec<u64>,
    groups: Vec<Range<usize>>,
    budget: Budget,
}

/// What [`Catalogue::read`] did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Streamed {
    /// Groups of inputs read.
    pub batches: usize,
    /// Trees handed on before the last group was read: released, their points freed, while
    /// inputs were still to come.
    pub released_early: usize,
    /// The most points held at once by trees waiting for a later input.
    pub peak_held_points: usize,
}

impl Catalogue {
    /// The trees of points already in memory, pooled whole.
    pub(crate) fn whole(forest: Forest) -> Catalogue {
        Catalogue {
            attribute: forest.attribute.clone(),
            trees: forest.trees.len(),
            points: forest.points,
            without_tree: forest.without_tree,
            crs: forest.crs.clone(),
            batches: 1,
            source: Source::Whole(forest),
        }
    }

    /// Index the inputs (see the module's notes): read whole when they fit in one read, else
    /// their ids first.
    ///
    /// # Errors
    /// Those of [`super::gather`], for the first input in the order given that has one; and
    /// [`ForestError::TreeOverBudget`] when the largest tree alone would not fit the budget.
    pub fn open(
        inputs: &[PathBuf],
        tree_id: Option<&str>,
        budget: Budget,
    ) -> Result<Catalogue, ForestError> {
        let mut order: Vec<usize> = (0..inputs.len()).collect();
        order.sort_by(|&a, &b| inputs[a].cmp(&inputs[b]).then(a.cmp(&b)));
        let sorted: Vec<PathBuf> = order.iter().map(|&k| inputs[k].clone()).collect();
        let estimates: Vec<u64> = sorted.iter().map(|p| estimate_points(p)).collect();
        let per_read = budget.bytes.map_or(BATCH_POINTS, |b| {
            (b / READ_BYTES_PER_POINT).min(BATCH_POINTS)
        });
        let groups = groups(&estimates, per_read);
        if groups.len() <= 1 {
            return Ok(Catalogue::whole(gather(inputs, tree_id)?));
        }
        let index = index(inputs, tree_id)?;
        let (last, sizes) = index.trees(&order);
        index.check_largest(inputs, &sizes, budget)?;
        let trees = if index.per_file {
            inputs.len()
        } else {
            sizes.len()
        };
        let batches = groups.len();
        Ok(Catalogue {
            attribute: index.attribute,
            trees,
            points: index.inputs.iter().map(|i| i.points).sum(),
            without_tree: index.inputs.iter().map(|i| i.without_tree).sum(),
            crs: index.inputs.iter().find_map(|i| i.crs.clone()),
            batches,
            source: Source::Stream(Stream {
                inputs: sorted,
                tree_id: tree_id.map(str::to_string),
                per_file: index.per_file,
                keep_classes: index.inputs.iter().all(|i| i.classes),
                last,
                estimates,
                groups,
                budget,
            }),
        })
    }

    /// Hand on the trees, a forest at a time, each tree whole and in the canonical order of
    /// [`super::gather`]'s; `each` grows them. Whole catalogues are one forest.
    ///
    /// # Errors
    /// An input that cannot be read again, or trees waiting for later inputs that would hold more
    /// than the budget; and `each`'s.
    pub fn read(
        self,
        mut each: impl FnMut(Forest) -> Result<(), ForestError>,
    ) -> Result<Streamed, ForestError> {
        match self.source {
            Source::Whole(forest) => {
                each(forest)?;
                Ok(Streamed {
                    batches: 1,
                    ..Streamed::default()
                })
            }
            Source::Stream(stream) => stream.read(&self.attribute, each),
        }
    }
}

impl Stream {
    fn read(
        self,
        attribute: &str,
        mut each: impl FnMut(Forest) -> Result<(), ForestError>,
    ) -> Result<Streamed, ForestError> {
        let mut pending: BTreeMap<u64, Pooling> = BTreeMap::new();
        let mut held = 0usize;
        let mut out = Streamed::default();
        let groups = self.groups.len();
        for (g, group) in self.groups.iter().enumerate() {
            if let Some(limit) = self.budget.bytes {
                let reading: u64 = self.estimates[group.clone()].iter().sum();
                let needs = (held as u64)
                    .saturating_mul(HELD_BYTES_PER_POINT)
                    .saturating_add(reading.saturating_mul(READ_BYTES_PER_POINT));
                if g > 0 && needs > limit {
                    return Err(ForestError::HeldOverBudget {
                        trees: pending.len(),
                        points: held,
                        next: self.inputs[group.start].clone(),
                        budget: limit,
                    });
                }
            }
            let paths = &self.inputs[group.clone()];
            let clouds = read_group(paths, self.tree_id.as_deref(), self.per_file)?;
            let ready = if self.per_file {
                let clouds: Vec<Cloud> = clouds.into_iter().map(|(c, _)| c).collect();
                per_file(paths, clouds)?.trees
            } else {
                held += self.pool(clouds, &mut pending);
                let ready = self.ready(group.end, &mut pending);
                held -= ready.iter().map(|t| t.points.len()).sum::<usize>();
                ready
            };
            out.peak_held_points = out.peak_held_points.max(held);
            if g + 1 < groups {
                out.released_early += ready.len();
            }
            out.batches += 1;
            each(Forest {
                trees: ready,
                attribute: attribute.to_string(),
                without_tree: 0,
                points: 0,
                crs: None,
            })?;
        }
        Ok(out)
    }
}

impl Stream {
    /// Pool a group's clouds into `pending`; the points added.
    fn pool(
        &self,
        clouds: Vec<(Cloud, Option<TreeIds>)>,
        pending: &mut BTreeMap<u64, Pooling>,
    ) -> usize {
        let pools: Vec<_> = clouds
            .into_par_iter()
            .map(|(cloud, ids)| {
                let ids = ids.unwrap_or_else(|| TreeIds {
                    attribute: String::new(),
                    values: Vec::new(),
                });
                pool_cloud(&cloud, &ids, self.keep_classes).0
            })
            .collect();
        pools.into_iter().map(|pool| join(pending, pool)).sum()
    }

    /// The pending trees whose last input is before `end`, taken out, sorted by id, each in
    /// canonical order.
    fn ready(&self, end: usize, pending: &mut BTreeMap<u64, Pooling>) -> Vec<Tree> {
        let done: Vec<u64> = pending
            .keys()
            .filter(|k| self.last.get(k).is_none_or(|&l| l < end))
            .copied()
            .collect();
        let mut ready: Vec<Tree> = done
            .into_iter()
            .filter_map(|key| pending.remove(&key))
            .map(|(id, points, classes)| Tree {
                id: TreeId::number(id),
                points,
                classes: self.keep_classes.then_some(classes),
            })
            .collect();
        ready.sort_by(|a, b| a.id.cmp(&b.id));
        ready.par_iter_mut().for_each(canonical_order);
        ready
    }
}

/// A group's inputs read side by side; the first error in their order is the one reported.
fn read_group(
    paths: &[PathBuf],
    tree_id: Option<&str>,
    per_file: bool,
) -> Result<Vec<(Cloud, Option<TreeIds>)>, ForestError> {
    let read: Vec<_> = paths
        .par_iter()
        .map(|path| read_points_and_ids(path, tree_id))
        .collect();
    let mut clouds = Vec::with_capacity(read.len());
    for (path, r) in paths.iter().zip(read) {
        let (cloud, ids) = r?;
        let ids = if per_file {
            None
        } else {
            input_ids(path, cloud.points.len(), ids, tree_id, true)?
        };
        clouds.push((cloud, ids));
    }
    Ok(clouds)
}

/// What the index pass keeps of one input.
#[derive(Debug)]
struct Indexed {
    points: usize,
    classes: bool,
    crs: Option<String>,
    without_tree: usize,
    /// Its trees: the id's bits -> (the id, its points here).
    trees: BTreeMap<u64, (f64, usize)>,
}

#[derive(Debug)]
struct Index {
    inputs: Vec<Indexed>,
    attribute: String,
    per_file: bool,
}

impl Index {
    /// Each tree's last input (its position in the reading `order`) and its id and points.
    #[allow(clippy::type_complexity)]
    fn trees(&self, order: &[usize]) -> (HashMap<u64, usize>, BTreeMap<u64, (f64, usize)>) {
        let mut position = vec![0; order.len()];
        for (k, &i) in order.iter().enumerate() {
            position[i] = k;
        }
        let mut last: HashMap<u64, usize> = HashMap::new();
        let mut sizes: BTreeMap<u64, (f64, usize)> = BTreeMap::new();
        for (i, input) in self.inputs.iter().enumerate() {
            for (&key, &(id, n)) in &input.trees {
                let at = last.entry(key).or_insert(position[i]);
                *at = (*at).max(position[i]);
                sizes.entry(key).or_insert((id, 0)).1 += n;
            }
        }
        (last, sizes)
    }

    /// [`ForestError::TreeOverBudget`] when the largest tree would not fit the budget pooled
    /// and growing.
    fn check_largest(
        &self,
        inputs: &[PathBuf],
        sizes: &BTreeMap<u64, (f64, usize)>,
        budget: Budget,
    ) -> Result<(), ForestError> {
        let Some(limit) = budget.bytes else {
            return Ok(());
        };
        let largest = if self.per_file {
            self.inputs
                .iter()
                .zip(inputs)
                .max_by_key(|(i, _)| i.points)
                .map(|(i, p)| (stem(p), i.points))
        } else {
            sizes
                .values()
                .max_by_key(|(_, n)| *n)
                .map(|&(id, n)| (TreeId::number(id).label, n))
        };
        let Some((tree, points)) = largest else {
            return Ok(());
        };
        let needs = (points as u64).saturating_mul(HELD_BYTES_PER_POINT + budget.growth_per_point);
        if needs > limit {
            return Err(ForestError::TreeOverBudget {
                tree,
                points,
                needs,
                budget: limit,
                is_default: budget.is_default,
            });
        }
        Ok(())
    }
}

/// The index pass: each input read (side by side) and reduced to its trees' sizes at once, so
/// it holds the points of as many inputs as there are threads. Errors as [`super::gather`]'s.
fn index(inputs: &[PathBuf], tree_id: Option<&str>) -> Result<Index, ForestError> {
    let several = inputs.len() > 1;
    type One = Result<(Indexed, Option<String>), ForestError>;
    let read: Vec<One> = inputs
        .par_iter()
        .map(|path| {
            if let Some((points, crs, ids)) = read_ids_only(path, tree_id)? {
                let ids = input_ids(path, points, ids, tree_id, several)?;
                let (trees, without_tree) = ids.as_ref().map(pool_counts).unwrap_or_default();
                let indexed = Indexed {
                    points,
                    classes: true,
                    crs,
                    without_tree,
                    trees,
                };
                return Ok((indexed, ids.map(|i| i.attribute)));
            }
            let (cloud, ids) = read_points_and_ids(path, tree_id)?;
            let ids = input_ids(path, cloud.points.len(), ids, tree_id, several);
            let (trees, without_tree, attribute) = match ids {
                Ok(Some(ids)) => {
                    let (pool, without) = pool_counts(&ids);
                    (pool, without, Some(ids.attribute))
                }
                Ok(None) => (BTreeMap::new(), 0, None),
                Err(e) => return Err(e),
            };
            let indexed = Indexed {
                points: cloud.points.len(),
                classes: cloud.classes.is_some(),
                crs: cloud.crs.clone(),
                without_tree,
                trees,
            };
            Ok((indexed, attribute))
        })
        .collect();
    // Read errors first, in input order, as gather reports them.
    let mut indexed = Vec::with_capacity(inputs.len());
    let mut attributes = Vec::with_capacity(inputs.len());
    for r in read {
        let (i, a) = r?;
        indexed.push(i);
        attributes.push(a);
    }
    let names: Vec<Option<&str>> = attributes.iter().map(Option::as_deref).collect();
    let attribute = ids_attribute(inputs, &names)?;
    if attribute.is_none() {
        let mut stems: BTreeMap<String, &PathBuf> = BTreeMap::new();
        for path in inputs {
            let id = stem(path);
            if let Some(first) = stems.get(&id) {
                return Err(ForestError::DuplicateStem {
                    first: (*first).clone(),
                    second: path.clone(),
                    id,
                });
            }
            stems.insert(id, path);
        }
    }
    Ok(Index {
        inputs: indexed,
        per_file: attribute.is_none(),
        attribute: attribute.unwrap_or_else(|| "file".to_string()),
    })
}

/// An input's trees' sizes and its points with no tree, as [`pool_cloud`] would pool them.
fn pool_counts(ids: &TreeIds) -> (BTreeMap<u64, (f64, usize)>, usize) {
    let mut trees: BTreeMap<u64, (f64, usize)> = BTreeMap::new();
    let mut without = 0;
    for &id in &ids.values {
        if id.is_nan() {
            without += 1;
            continue;
        }
        trees.entry((id + 0.0).to_bits()).or_insert((id + 0.0, 0)).1 += 1;
    }
    (trees, without)
}

/// A per-tree file's id: its stem.
fn stem(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// Consecutive inputs grouped so that each group holds at most `per_read` estimated points (a
/// larger input is a group of its own).
fn groups(estimates: &[u64], per_read: u64) -> Vec<Range<usize>> {
    let mut groups = Vec::new();
    let mut start = 0;
    let mut sum = 0u64;
    for (k, &e) in estimates.iter().enumerate() {
        if k > start && sum.saturating_add(e) > per_read {
            groups.push(start..k);
            start = k;
            sum = 0;
        }
        sum = sum.saturating_add(e);
    }
    if start < estimates.len() {
        groups.push(start..estimates.len());
    }
    groups
}

/// An input's points, estimated without reading it: a LAS or LAZ header's count, else from the
/// file's size (20 bytes a text line, 12 a PLY vertex: more points than most files hold, so a
/// catalogue is read whole only when it surely fits). An input that cannot be opened counts as
/// none here; its read reports it.
fn estimate_points(path: &Path) -> u64 {
    let size = std::fs::metadata(path).map_or(0, |m| m.len());
    match Format::from_path(path) {
        Some(Format::Las | Format::Laz) => las_count(path).unwrap_or(size / 20),
        Some(Format::Ply) => size / 12,
        _ => size / 20,
    }
}

/// A LAS or LAZ header's point count.
fn las_count(path: &Path) -> Option<u64> {
    let mut file = std::io::BufReader::new(std::fs::File::open(path).ok()?);
    let raw = las::raw::Header::read_from(&mut file).ok()?;
    Some(
        u64::from(raw.number_of_point_records)
            .max(raw.large_file.map_or(0, |l| l.number_of_point_records)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_hold_at_most_the_points_of_one_read_or_one_input() {
        assert_eq!(groups(&[3, 3, 3, 10, 1], 6), [0..2, 2..3, 3..4, 4..5]);
        assert_eq!(groups(&[1, 1], 6).len(), 1);
        assert!(groups(&[], 6).is_empty());
    }
}
