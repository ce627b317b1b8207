//! The library's one call: [`reconstruct`] a cloud's points into a [`Crown`], the validated mesh
//! with everything measured on the way. It runs the [`pipeline`](crate::pipeline) (prepare, then
//! the global search or the local repair, then the mesh in the input's coordinates) and keeps
//! only the results, so the triangulation is freed before it returns.
#![warn(missing_docs)]

use std::path::{Path, PathBuf};
use std::time::Instant;

use glam::DVec3;
use serde::Serialize;

use crate::alpha_search::{last_covered, Alpha0, Criterion, LocalOptions, LocalStats, Step};
use crate::boundary::Mesh;
use crate::classification::Interval;
use crate::error::{Error, SelectionError};
use crate::manifold::ManifoldReport;
use crate::metrics::{measure, Heights, Hull, Metrics, Projection};
use crate::output::{write_mesh, write_points, WriteOptions};
use crate::params::{Method, Params, ParamsError, Progress, Stage};
use crate::pipeline::{prepare_with, Extracted, Prepared, Search};
use crate::points::{Cloud, Spread};
use crate::selection::{lowest, select, Selected, SelectionReport};
use crate::triangulation::{Backend, TriangulationError, NO_CELL};

/// Seconds per stage. [`reconstruct`] fills the stages it runs; `read_s` and `write_s` are the
/// caller's (the command line sets them), `total_s` is their sum unless the caller sets it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Timings {
    /// Reading the input (the caller's).
    pub read_s: f64,
    /// The point selection (classes, height range, outliers, crown base).
    pub select_s: f64,
    /// The Delaunay triangulation, read out in canonical order.
    pub triangulate_s: f64,
    /// The radii and the vertex stars.
    pub classify_s: f64,
    /// The interval `[A, B]`, which the exact search does not need: computed for the report.
    pub interval_s: f64,
    /// The search and the extraction (for the local method: the repair).
    pub search_s: f64,
    /// The metrics: the projection, the diameters, the convex hull.
    pub metrics_s: f64,
    /// Writing the outputs (the caller's).
    pub write_s: f64,
    /// The whole run.
    pub total_s: f64,
}

/// The global method's crown beside the local one ([`Method::Local`] with `compare_global`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GlobalComparison {
    /// The global method's exact alpha.
    pub alpha: f64,
    /// Its crown's volume.
    pub volume: f64,
    /// Its crown's faces.
    pub faces: usize,
    /// Its crown's genus.
    pub genus: Option<i64>,
    /// Local volume over global volume.
    pub volume_ratio: f64,
}

/// An input point: its index (0-based, in file order) and its coordinates, the input's bit for
/// bit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct InputPoint {
    /// The index in the input.
    pub index: u32,
    /// The x coordinate.
    pub x: f64,
    /// The y coordinate.
    pub y: f64,
    /// The z coordinate.
    pub z: f64,
}

impl InputPoint {
    pub(crate) fn of(index: u32, p: DVec3) -> InputPoint {
        InputPoint {
            index,
            x: p.x,
            y: p.y,
            z: p.z,
        }
    }
}

/// How the crown was found.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Outcome {
    Global {
        search: Search,
        criterion: Criterion,
        /// Every full manifold test of the search, in order.
        steps: Vec<Step>,
        /// Spectrum values swept (exact) or alphas classified (bisect).
        candidates: usize,
        /// See [`crate::Report::alpha_squared`]; computed when [`Params::report`] is set.
        alpha_squared: Option<f64>,
        /// The smallest alpha at which every point is covered.
        covering_alpha: f64,
        /// The last points to become covered ([`crate::alpha_search::last_covered`]).
        alpha_set_by: Vec<InputPoint>,
    },
    Local {
        stats: LocalStats,
        rule: Alpha0,
        global: Option<GlobalComparison>,
    },
}

/// A reconstructed crown: the mesh in the input's coordinates (bit for bit: its vertices are
/// input points), the validity report, the measures and how the crown was found. Made by
/// [`reconstruct`]; [`Crown::report`] gives what `--report` writes.
#[derive(Debug, Clone, PartialEq)]
pub struct Crown {
    pub(crate) mesh: Mesh,
    pub(crate) vertex_points: Vec<u32>,
    pub(crate) manifold: ManifoldReport,
    pub(crate) valid: bool,
    pub(crate) alpha: f64,
    pub(crate) volume: f64,
    pub(crate) area: f64,
    pub(crate) outcome: Outcome,
    pub(crate) points: usize,
    pub(crate) unique_points: usize,
    pub(crate) backend: Backend,
    pub(crate) source: Option<PathBuf>,
    pub(crate) interval: Option<Interval>,
    pub(crate) timings: Timings,
    pub(crate) selection: SelectionReport,
    pub(crate) outliers: Vec<InputPoint>,
    pub(crate) metrics: Option<(Metrics, Projection)>,
}

impl Crown {
    /// The mesh: outward-oriented triangles over the boundary points, in the input's
    /// coordinates; for the local method with each face's local alpha.
    pub fn mesh(&self) -> &Mesh {
        &self.mesh
    }

    /// The mesh, taken out of the crown.
    pub fn into_mesh(self) -> Mesh {
        self.mesh
    }

    /// The input index (0-based, the first of duplicate points) of every mesh vertex, ascending.
    pub fn vertex_points(&self) -> &[u32] {
        &self.vertex_points
    }

    /// The manifold test of the crown: every defect counted, the first few named.
    pub fn validity(&self) -> &ManifoldReport {
        &self.manifold
    }

    /// Whether the crown meets the criterion: a non-empty closed 2-manifold enclosing every
    /// point (and one component if asked). Always true but for a [`Search::Fixed`] alpha.
    pub fn is_valid(&self) -> bool {
        self.valid
    }

    /// The enclosed volume (cubic input units).
    pub fn volume(&self) -> f64 {
        self.volume
    }

    /// The surface area (square input units).
    pub fn area(&self) -> f64 {
        self.area
    }

    /// Connected components of the surface.
    pub fn components(&self) -> usize {
        self.manifold.components
    }

    /// The total genus of the surface (holes through it), where it is a closed manifold.
    pub fn genus(&self) -> Option<i64> {
        self.manifold.genus
    }

    /// The alpha of the global method's crown; the local method's base radius `alpha0`.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// The local method's base radius; `None` for the global method.
    pub fn alpha0(&self) -> Option<f64> {
        match &self.outcome {
            Outcome::Local { stats, .. } => Some(stats.alpha0),
            Outcome::Global { .. } => None,
        }
    }

    /// `exact`, `bisect`, `fixed` or `local`.
    pub fn method(&self) -> &'static str {
        match &self.outcome {
            Outcome::Global { search, .. } => search.name(),
            Outcome::Local { .. } => "local",
        }
    }

    /// The global search's full manifold tests, in order (empty for the local method).
    pub fn steps(&self) -> &[Step] {
        match &self.outcome {
            Outcome::Global { steps, .. } => steps,
            Outcome::Local { .. } => &[],
        }
    }

    /// The global method's covering alpha: below it some point lies outside every interior cell,
    /// so no crown below it encloses every point. `None` for the local method.
    pub fn covering_alpha(&self) -> Option<f64> {
        match &self.outcome {
            Outcome::Global { covering_alpha, .. } => Some(*covering_alpha),
            Outcome::Local { .. } => None,
        }
    }

    /// The last points to become covered as alpha grows: the ones the covering alpha waits for
    /// (empty for the local method). Where [`Crown::alpha`] is the covering alpha, these points
    /// alone set it; a stray point far from the tree shows up here.
    pub fn alpha_set_by(&self) -> &[InputPoint] {
        match &self.outcome {
            Outcome::Global { alpha_set_by, .. } => alpha_set_by,
            Outcome::Local { .. } => &[],
        }
    }

    /// Whether the global alpha is the covering alpha and fewer than 1% of the points set it:
    /// the crown is as loose as it is for the sake of those few points.
    pub fn alpha_set_by_few(&self) -> bool {
        self.covering_alpha() == Some(self.alpha)
            && !self.alpha_set_by().is_empty()
            && self.alpha_set_by().len() * 100 < self.points
    }

    /// What the local method did; `None` for the global method.
    pub fn local(&self) -> Option<&LocalStats> {
        match &self.outcome {
            Outcome::Local { stats, .. } => Some(stats),
            Outcome::Global { .. } => None,
        }
    }

    /// The global crown beside the local one, when it was asked for and exists.
    pub fn global_comparison(&self) -> Option<&GlobalComparison> {
        match &self.outcome {
            Outcome::Local { global, .. } => global.as_ref(),
            Outcome::Global { .. } => None,
        }
    }

    /// The local alpha of every face (the mesh's order), for the local method.
    pub fn face_alpha(&self) -> Option<&[f64]> {
        self.mesh.face_alpha.as_deref()
    }

    /// The alpha interval `[A, B]`, when [`Params::report`] asked for it.
    pub fn interval(&self) -> Option<Interval> {
        self.interval
    }

    /// The input's points (duplicates included).
    pub fn points(&self) -> usize {
        self.points
    }

    /// The input's distinct points.
    pub fn unique_points(&self) -> usize {
        self.unique_points
    }

    /// The backend that triangulated the points.
    pub fn backend(&self) -> Backend {
        self.backend
    }

    /// The file the points came from ([`reconstruct_cloud`]).
    pub fn source(&self) -> Option<&Path> {
        self.source.as_deref()
    }

    /// Seconds per stage.
    pub fn timings(&self) -> &Timings {
        &self.timings
    }

    /// What the point selection kept and left out.
    pub fn selection(&self) -> &SelectionReport {
        &self.selection
    }

    /// The points removed as statistical outliers, in input order.
    pub fn outliers(&self) -> &[InputPoint] {
        &self.outliers
    }

    /// The crown's metrics; `None` when [`Params::metrics`] was off.
    pub fn metrics(&self) -> Option<&Metrics> {
        self.metrics.as_ref().map(|(m, _)| m)
    }

    /// The crown's horizontal projection; `None` when [`Params::metrics`] was off.
    pub fn projection(&self) -> Option<&Projection> {
        self.metrics.as_ref().map(|(_, p)| p)
    }

    /// Write the mesh to `path` in the format its extension names (`.ply` binary, `.obj`,
    /// `.off`), atomically: a failure leaves no file and an existing one untouched.
    ///
    /// # Errors
    /// [`Error::Write`].
    pub fn write(&self, path: impl AsRef<Path>) -> Result<(), Error> {
        self.write_with(path, &WriteOptions::default())
    }

    /// [`Crown::write`] with options (ASCII PLY).
    ///
    /// # Errors
    /// [`Error::Write`].
    pub fn write_with(&self, path: impl AsRef<Path>, options: &WriteOptions) -> Result<(), Error> {
        Ok(write_mesh(path.as_ref(), &self.mesh, options)?)
    }

    /// Write the boundary points (the mesh's vertices) as a point cloud, by extension (`.xyz`,
    /// `.csv`, `.ply`), atomically.
    ///
    /// # Errors
    /// [`Error::Write`].
    pub fn write_boundary_points(
        &self,
        path: impl AsRef<Path>,
        options: &WriteOptions,
    ) -> Result<(), Error> {
        Ok(write_points(path.as_ref(), &self.mesh.vertices, options)?)
    }
}

/// Read a point cloud, the reader chosen by the extension (`.xyz .txt .csv .asc .ply .las
/// .laz`); see [`crate::points::read_points`] for what each accepts.
///
/// # Errors
/// [`Error::Read`], naming the file and the line or point.
pub fn read_points(path: impl AsRef<Path>) -> Result<Cloud, Error> {
    Ok(crate::points::read_points(path.as_ref())?)
}

/// Reconstruct the crown of `points` (in any coordinates: georeferenced clouds are recentred
/// exactly inside). The answer does not depend on the thread count or the backend.
///
/// ```
/// # fn main() -> Result<(), crownshape::Error> {
/// // The corners of a unit cube and its centre.
/// let mut points: Vec<glam::DVec3> = (0..8)
///     .map(|i| glam::DVec3::new((i & 1) as f64, (i >> 1 & 1) as f64, (i >> 2) as f64))
///     .collect();
/// points.push(glam::DVec3::splat(0.5));
/// let params = crownshape::Params::default().with_backend(crownshape::Backend::Rust);
/// let crown = crownshape::reconstruct(&points, &params)?;
/// assert!(crown.is_valid());
/// assert!((crown.volume() - 1.0).abs() < 1e-12);
/// assert_eq!(crown.genus(), Some(0));
/// # Ok(())
/// # }
/// ```
///
/// # Errors
/// [`Error::Params`] before any work; [`Error::Limit`] for a cloud over
/// [`Params::limits`]; [`Error::Triangulation`] for points with no 3D triangulation or a
/// failed backend; [`Error::NoValidAlpha`] when the global search finds no valid alpha.
pub fn reconstruct(points: &[DVec3], params: &Params) -> Result<Crown, Error> {
    run(Input::borrowed(points), 0, params)
}

/// [`reconstruct`] points with their LAS classes, `classes[i]` the class of `points[i]` (as
/// [`Cloud::classes`]): the selection's classes apply, and the metrics' ground is the class-2
/// points', as for a LAS file's cloud.
///
/// # Errors
/// As [`reconstruct`]; [`Error::Params`] when `classes` is not one per point.
pub fn reconstruct_classified(
    points: &[DVec3],
    classes: &[u8],
    params: &Params,
) -> Result<Crown, Error> {
    if classes.len() != points.len() {
        return Err(Error::Params(ParamsError::Classes {
            points: points.len(),
            classes: classes.len(),
        }));
    }
    let mut input = Input::borrowed(points);
    input.classes = Some(classes.to_vec());
    run(input, 0, params)
}

/// [`reconstruct`] a cloud read by [`read_points`], taking it: its points are freed once they
/// are triangulated, the crown remembers the file, the memory limit counts what the reader
/// held, and the selection's classes apply (a LAS file's classification).
///
/// # Errors
/// As [`reconstruct`].
pub fn reconstruct_cloud(cloud: Cloud, params: &Params) -> Result<Crown, Error> {
    let held = cloud.held_bytes;
    run(Input::owned(cloud), held, params)
}

/// What [`run`] reconstructs.
pub(crate) struct Input<'a> {
    points: Points<'a>,
    classes: Option<Vec<u8>>,
    source: Option<PathBuf>,
}

impl<'a> Input<'a> {
    /// The caller's points.
    pub(crate) fn borrowed(points: &'a [DVec3]) -> Input<'a> {
        Input {
            points: Points::Borrowed(points),
            classes: None,
            source: None,
        }
    }

    /// A cloud's points, classes and file.
    pub(crate) fn owned(cloud: Cloud) -> Input<'a> {
        Input {
            points: Points::Owned(cloud.points),
            classes: cloud.classes,
            source: Some(cloud.source),
        }
    }
}

/// The points to reconstruct: the caller's, or ours to free after the triangulation.
enum Points<'a> {
    Borrowed(&'a [DVec3]),
    Owned(Vec<DVec3>),
}

impl Points<'_> {
    fn as_slice(&self) -> &[DVec3] {
        match self {
            Points::Borrowed(p) => p,
            Points::Owned(p) => p,
        }
    }
}

fn run(input: Input<'_>, held_bytes: u64, params: &Params) -> Result<Crown, Error> {
    let mut once = Some(params.method);
    let crowns = run_planned(input, held_bytes, params, &mut |_| once.take())?;
    Ok(crowns
        .into_iter()
        .next()
        .expect("a plan of one method gives one crown"))
}

/// Which crown to make next on the one triangulation, given the crowns made so far; `None` ends.
pub(crate) type Plan<'a> = dyn FnMut(&[Crown]) -> Option<Method> + Send + 'a;

/// One triangulation of the selected points, then a crown for each method `plan` gives.
pub(crate) fn run_planned(
    input: Input<'_>,
    held_bytes: u64,
    params: &Params,
    plan: &mut Plan<'_>,
) -> Result<Vec<Crown>, Error> {
    params.validate()?;
    params.check_cancel()?;
    let n = input.points.as_slice().len() as u64;
    params.limits.check(n, held_bytes, params.backend)?;
    let threads = params.threads;
    // On a worker of a rayon pool, one thread means this worker: a pool of its own would let the
    // waiting worker take up the next crown of its pool inside this one, and so on, without
    // bound (the forest's 20,500 trees overflowed the stack that way).
    let on_worker = threads == 1 && rayon::current_thread_index().is_some();
    if threads == 0 || threads == rayon::current_num_threads() || on_worker {
        return selected(input, params, plan);
    }
    // The crown does not depend on the thread count: where no pool of that size can be had,
    // the current one gives the same answer.
    match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
        Ok(pool) => pool.install(|| selected(input, params, plan)),
        Err(_) => selected(input, params, plan),
    }
}

/// Select the crown's points, reconstruct them, and give the crowns input indices.
fn selected(input: Input<'_>, params: &Params, plan: &mut Plan<'_>) -> Result<Vec<Crown>, Error> {
    let start = Instant::now();
    let all = input.points.as_slice();
    let selection = select(all, input.classes.as_deref(), &params.selection);
    let report = &selection.report;
    // Whether the selection left points out: then the crown is built on a copy of the kept
    // points, and its indices are mapped back to the input's.
    let narrowed = report.points_used < report.points_in;
    if narrowed && report.points_used < 4 {
        return Err(SelectionError {
            file: input.source,
            report: selection.report,
        }
        .into());
    }
    let outliers: Vec<InputPoint> = selection
        .outliers
        .iter()
        .map(|&i| InputPoint::of(i, all[i as usize]))
        .collect();
    let subset = narrowed.then(|| {
        selection
            .kept
            .iter()
            .map(|&i| all[i as usize])
            .collect::<Vec<_>>()
    });
    // The whole input when nothing was left out: no copy.
    let points = match subset {
        Some(subset) => Points::Owned(subset),
        None => input.points,
    };
    let select_s = start.elapsed().as_secs_f64();
    let mut crowns = build(points, &selection, params, plan)?;
    for crown in &mut crowns {
        crown.timings.select_s = select_s;
        crown.timings.total_s += select_s;
        crown.source.clone_from(&input.source);
        crown.outliers.clone_from(&outliers);
        if narrowed {
            let kept = &selection.kept;
            for v in &mut crown.vertex_points {
                *v = kept[*v as usize];
            }
            if let Outcome::Global { alpha_set_by, .. } = &mut crown.outcome {
                for p in alpha_set_by {
                    p.index = kept[p.index as usize];
                }
            }
        }
    }
    Ok(crowns)
}

/// `f` as the stage `stage`, announced to the progress callback.
fn staged<T>(params: &Params, stage: Stage, f: impl FnOnce() -> T) -> T {
    params.notify(Progress::Started(stage));
    let out = f();
    params.notify(Progress::Finished(stage));
    out
}

fn build(
    points: Points<'_>,
    selection: &Selected,
    params: &Params,
    plan: &mut Plan<'_>,
) -> Result<Vec<Crown>, Error> {
    let stage = Stage::Triangulate {
        points: points.as_slice().len(),
    };
    // Auto picks by the size of what is triangulated, the selected points.
    let backend = params.backend.for_points(points.as_slice().len());
    let prepared = staged(params, stage, || {
        let prepared = prepare_with(points.as_slice(), backend, params.threads)?;
        // Exactly degenerate points are the triangulation's error; points a few ulps off a
        // line or plane triangulate, into slivers that are no crown.
        let spread = Spread::of(points.as_slice());
        match spread.degenerate_dimension() {
            Some(dimension) => Err(TriangulationError::NearlyDegenerate { dimension, spread }),
            None => Ok(prepared),
        }
    })?;
    let heights = Heights {
        ground_z: selection.report.ground_z,
        top_z: selection.top_z,
        base_z: selection
            .report
            .crown_base
            .z
            .unwrap_or_else(|| lowest(points.as_slice())),
    };
    // The recentred copy is all the rest needs.
    drop(points);
    params.check_cancel()?;
    let start = Instant::now();
    let interval = params.report.then(|| prepared.interval());
    let interval_s = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let hull = params.metrics.then(|| convex_hull(&prepared));
    let hull_s = start.elapsed().as_secs_f64();
    let mut crowns = Vec::new();
    while let Some(method) = plan(&crowns) {
        let start = Instant::now();
        let (extracted, outcome) = match method {
            Method::Global { search, criterion } => global(&prepared, params, search, criterion)?,
            Method::Local {
                options,
                compare_global,
            } => local(&prepared, params, options, compare_global),
        };
        let search_s = start.elapsed().as_secs_f64();
        params.check_cancel()?;
        let start = Instant::now();
        let mut crown = assemble(
            &prepared,
            extracted,
            outcome,
            backend,
            interval,
            selection.report.clone(),
        );
        crown.metrics = hull
            .as_ref()
            .map(|hull| measure(&crown.mesh, crown.volume, crown.area, hull, heights));
        let metrics_s = hull_s + start.elapsed().as_secs_f64();
        crown.timings = Timings {
            triangulate_s: prepared.triangulate_s,
            classify_s: prepared.classify_s,
            interval_s,
            search_s,
            metrics_s,
            total_s: prepared.triangulate_s
                + prepared.classify_s
                + interval_s
                + search_s
                + metrics_s,
            ..Timings::default()
        };
        crowns.push(crown);
    }
    Ok(crowns)
}

/// The convex hull of the triangulated points: the union of the Delaunay cells, so its volume
/// is theirs summed, and its vertices are those of the facets with no cell beyond.
fn convex_hull(prepared: &Prepared) -> Hull {
    let t = &prepared.triangulation;
    let points = &prepared.recentred.points;
    let at = |v: u32| t.position(points, v);
    let mut on_hull = vec![false; t.num_vertices()];
    let mut volume = 0.0;
    for (cell, neighbors) in t.cells.iter().zip(&t.neighbors) {
        let [a, b, c, d] = cell.map(at);
        volume += (b - a).dot((c - a).cross(d - a)).abs() / 6.0;
        for (i, &n) in neighbors.iter().enumerate() {
            if n == NO_CELL {
                for (j, &v) in cell.iter().enumerate() {
                    if j != i {
                        on_hull[v as usize] = true;
                    }
                }
            }
        }
    }
    let vertices = (0..t.num_vertices() as u32)
        .filter(|&v| on_hull[v as usize])
        .map(|v| prepared.original(t.point_of_vertex[v as usize]))
        .collect();
    Hull { volume, vertices }
}

/// The global method's crown and how it was found.
fn global(
    prepared: &Prepared,
    params: &Params,
    search: Search,
    criterion: Criterion,
) -> Result<(Extracted, Outcome), Error> {
    let mut fraction = |f| params.notify(Progress::Fraction(f));
    let mut e = staged(params, Stage::Search(search), || {
        prepared.crown(search, criterion, &mut fraction)
    })?;
    let t = &prepared.triangulation;
    let alpha_squared = params
        .report
        .then(|| prepared.radii.squared_alpha_for(t, e.found.alpha));
    let (covering_alpha, last) = last_covered(t, &prepared.complex, &prepared.radii);
    let alpha_set_by = last
        .into_iter()
        .map(|index| InputPoint::of(index, prepared.original(index)))
        .collect();
    let outcome = Outcome::Global {
        search,
        criterion,
        steps: std::mem::take(&mut e.found.steps),
        candidates: e.found.candidates,
        alpha_squared,
        covering_alpha,
        alpha_set_by,
    };
    Ok((e, outcome))
}

/// The local method's crown and what it did, with the global crown beside it if asked.
fn local(
    prepared: &Prepared,
    params: &Params,
    options: LocalOptions,
    compare_global: bool,
) -> (Extracted, Outcome) {
    let local = staged(params, Stage::LocalRepair, || prepared.local(options));
    let global = compare_global
        .then(|| {
            staged(params, Stage::GlobalComparison, || {
                prepared.crown(Search::Exact, Criterion::default(), &mut |_| {})
            })
            .ok()
        })
        .flatten()
        .map(|g| GlobalComparison {
            alpha: g.found.alpha,
            volume: g.volume,
            faces: g.faces.len(),
            genus: g.found.report.genus,
            volume_ratio: local.crown.volume / g.volume,
        });
    let outcome = Outcome::Local {
        stats: local.local,
        rule: options.alpha0,
        global,
    };
    (local.crown, outcome)
}

fn assemble(
    prepared: &Prepared,
    extracted: Extracted,
    outcome: Outcome,
    backend: Backend,
    interval: Option<Interval>,
    selection: SelectionReport,
) -> Crown {
    let mesh = prepared.mesh(&extracted);
    let t = &prepared.triangulation;
    Crown {
        mesh,
        vertex_points: extracted.vertex_points,
        manifold: extracted.found.report,
        valid: extracted.found.valid,
        alpha: extracted.found.alpha,
        volume: extracted.volume,
        area: extracted.area,
        outcome,
        points: t.vertex_of_point.len(),
        unique_points: t.num_vertices(),
        backend,
        source: None,
        interval,
        timings: Timings::default(),
        selection,
        outliers: Vec::new(),
        metrics: None,
    }
}
