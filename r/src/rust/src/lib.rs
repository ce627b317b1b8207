//! The native half of the R package `crownshape` (extendr). It turns R vectors and the option list
//! of `R/options.R` into the library's types, runs the library as a job on rayon's pool while R
//! waits (so Ctrl-C reaches R, which raises the library's cancel flag: `R/job.R`), and gives back
//! plain R values: vectors, matrices, lists, and a failure as `list(error_class, message)` that
//! the R half raises as a classed condition. No R object is touched off R's thread.
#![deny(unsafe_code)]

/// mimalloc for every allocation of the Rust half (see Cargo.toml); R's own stay with R's.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

mod convert;
mod job;
mod options;

use std::path::PathBuf;

use crownshape::forest::table::column_names;
use crownshape::forest::{Collect, Run};
use crownshape::points::ids::IdError;
use crownshape::points::{check_points, read_points_and_ids};
use crownshape::{Backend, DVec3, Error, MeshFormat, WriteOptions};
use extendr_api::prelude::*;

use convert::{crown_list, failure, forest_columns, interleave, Failure};
use job::{Job, Outcome};

/// The triangulation backends of this build, by name.
#[extendr]
fn cs_backends() -> Vec<String> {
    Backend::available()
        .iter()
        .map(|b| b.as_str().to_string())
        .collect()
}

/// A file's cloud: `list(X, Y, Z, Classification, ids, attribute, crs)` (NULL where the file has
/// none), or a failure.
#[extendr]
fn cs_read_cloud(path: &str, tree_id: Robj) -> Robj {
    let tree_id = tree_id.as_str().map(str::to_string);
    let read = read_points_and_ids(std::path::Path::new(path), tree_id.as_deref());
    let (cloud, ids) = match read {
        Ok(r) => r,
        Err(e) => return failure(&Failure::of_error(&Error::Read(e))),
    };
    let ids = match ids {
        Ok(ids) => Some(ids),
        Err(IdError::NoAttribute { .. }) if tree_id.is_none() => None,
        Err(e) => return failure(&Failure::input(e.to_string())),
    };
    let column = |k: usize| -> Robj {
        cloud
            .points
            .iter()
            .map(|p| p[k])
            .collect::<Vec<f64>>()
            .into()
    };
    let classes: Robj = match &cloud.classes {
        Some(c) => c.iter().map(|&v| i32::from(v)).collect::<Vec<i32>>().into(),
        None => ().into(),
    };
    let (values, attribute): (Robj, Robj) = match ids {
        Some(t) => (t.values.into(), t.attribute.into()),
        None => (().into(), ().into()),
    };
    let crs: Robj = cloud.crs.clone().map_or_else(|| ().into(), Robj::from);
    list!(
        X = column(0),
        Y = column(1),
        Z = column(2),
        Classification = classes,
        ids = values,
        attribute = attribute,
        crs = crs
    )
    .into()
}

/// Start the crown of the points `x`, `y`, `z` (with `classes` or NULL), or of the file `path`
/// when `x` is NULL; a job for `cs_job_wait`, or a failure.
#[extendr]
fn cs_reconstruct_start(
    x: Robj,
    y: Robj,
    z: Robj,
    classes: Robj,
    path: Robj,
    options: List,
) -> Robj {
    reconstruct_start(&x, &y, &z, &classes, &path, &options).unwrap_or_else(|f| failure(&f))
}

fn reconstruct_start(
    x: &Robj,
    y: &Robj,
    z: &Robj,
    classes: &Robj,
    path: &Robj,
    options: &List,
) -> Result<Robj, Failure> {
    let params = options::params(options, false)?;
    let cancel = params.cancel.clone();
    if let Some(path) = path.as_str() {
        let path = PathBuf::from(path);
        return Ok(Job::start(cancel, move || {
            let crown = crownshape::read_points(&path)
                .and_then(|cloud| crownshape::reconstruct_cloud(cloud, &params));
            Outcome::Crown(Box::new(crown.map_err(|e| Failure::of_error(&e))))
        }));
    }
    let (points, classes) = points_and_classes(x, y, z, classes)?;
    Ok(Job::start(cancel, move || {
        let crown = check_points(std::path::Path::new("x"), &points, true)
            .map_err(Error::Read)
            .and_then(|()| match &classes {
                Some(c) => crownshape::reconstruct_classified(&points, c, &params),
                None => crownshape::reconstruct(&points, &params),
            });
        Outcome::Crown(Box::new(crown.map_err(|e| Failure::of_error(&e))))
    }))
}

/// The points from three columns (or a matrix) and their classes (or NULL), checked.
fn points_and_classes(
    x: &Robj,
    y: &Robj,
    z: &Robj,
    classes: &Robj,
) -> Result<(Vec<DVec3>, Option<Vec<u8>>), Failure> {
    let points = interleave(x, y, z)?;
    let classes = convert::classes(classes, points.len())?;
    Ok((points, classes))
}

/// Start a crown for every tree: of the points `x`, `y`, `z` with their `ids` (and `classes` or
/// NULL), or of the files `paths` when `x` is NULL. `meshes`: a folder for each crown's mesh, or
/// NULL. A job for `cs_job_wait`, or a failure.
#[extendr]
#[allow(clippy::too_many_arguments)]
fn cs_forest_start(
    x: Robj,
    y: Robj,
    z: Robj,
    ids: Robj,
    classes: Robj,
    tree_id: Robj,
    paths: Robj,
    meshes: Robj,
    options: List,
) -> Robj {
    let source = match paths.as_str_vector() {
        Some(paths) => Ok(Source::Files(
            paths.into_iter().map(PathBuf::from).collect(),
        )),
        None => points_and_classes(&x, &y, &z, &classes).and_then(|(points, classes)| {
            let ids = convert::ids(&ids, points.len())?;
            Ok(Source::Points(points, ids, classes))
        }),
    };
    source
        .and_then(|source| forest_start(source, tree_id.as_str(), meshes.as_str(), &options))
        .unwrap_or_else(|f| failure(&f))
}

fn forest_start(
    catalogue: Source,
    tree_id: Option<&str>,
    meshes: Option<&str>,
    options: &List,
) -> Result<Robj, Failure> {
    let params = options::params(options, true)?;
    let format = options::mesh_format(options)?;
    let run = Run::new(&params);
    let tree_id = tree_id.map(str::to_string);
    let sink =
        Collect::new(meshes.map(std::path::Path::new), format.extension(), false).map_err(|e| {
            let dir = meshes.unwrap_or_default();
            Failure::new(
                "crownshape_write_error",
                format!("cannot create {dir}: {e}"),
            )
        })?;
    let threads = params.threads;
    let cancel = params.cancel.clone();
    Ok(Job::start(cancel, move || {
        let grow = || -> std::result::Result<Option<String>, Failure> {
            let (catalogue, crs) = match catalogue {
                Source::Files(paths) => {
                    let c = run
                        .open(&paths, tree_id.as_deref())
                        .map_err(|e| Failure::of_forest(&e))?;
                    let crs = c.crs.clone();
                    (c, crs)
                }
                Source::Points(points, ids, classes) => {
                    check_points(std::path::Path::new("x"), &points, false)
                        .map_err(|e| Failure::of_error(&Error::Read(e)))?;
                    let attribute = tree_id.as_deref().unwrap_or("treeID");
                    let c = run
                        .points(&points, &ids, classes.as_deref(), attribute)
                        .map_err(|e| Failure::of_forest(&e))?;
                    (c, None)
                }
            };
            let grown = if threads == 0 {
                run.grow(catalogue, &sink)
            } else {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .map_err(|e| Failure::new("crownshape_error", format!("no thread pool: {e}")))?
                    .install(|| run.grow(catalogue, &sink))
            };
            grown.map_err(|e| Failure::of_forest(&e))?;
            Ok(crs)
        };
        let crs = grow();
        let alpha_column = run.alpha_column();
        Outcome::Forest(crs.map(|crs| (sink.finish().0, crs, alpha_column)))
    }))
}

/// What a forest is grown from.
enum Source {
    Files(Vec<PathBuf>),
    Points(Vec<DVec3>, Vec<f64>, Option<Vec<u8>>),
}

/// Wait up to `ms` milliseconds for the job; whether it is done.
#[extendr]
fn cs_job_wait(mut job: ExternalPtr<Job>, ms: i32) -> bool {
    job.addr_mut().wait(u64::try_from(ms).unwrap_or(0))
}

/// Raise the job's cancel flag and wait for it to stop (R was interrupted).
#[extendr]
fn cs_job_cancel(mut job: ExternalPtr<Job>) {
    job.addr_mut().cancel();
}

/// A done job's result: a crown's list, a forest's columns, or a failure.
#[extendr]
fn cs_job_result(mut job: ExternalPtr<Job>) -> Robj {
    match job.addr_mut().take() {
        None => failure(&Failure::new(
            "crownshape_error",
            "the job has no result (taken, or not done)".into(),
        )),
        Some(Outcome::Crown(crown)) => match *crown {
            Ok(crown) => crown_list(&crown),
            Err(f) => failure(&f),
        },
        Some(Outcome::Forest(Err(f)) | Outcome::Panicked(f)) => failure(&f),
        Some(Outcome::Forest(Ok((rows, crs, alpha)))) => {
            let names = column_names(alpha);
            forest_columns(&rows, &names, crs)
        }
    }
}

/// Write a mesh (`vertices` an (M, 3) matrix, `faces` an (F, 3) 1-based integer matrix,
/// `face_alpha` NULL or one per face) to `path`, the format by its extension (.ply, .obj, .off,
/// .gltf, .glb), atomically; NULL, or a failure.
#[extendr]
fn cs_write_mesh(vertices: Robj, faces: Robj, face_alpha: Robj, path: &str, ascii: bool) -> Robj {
    let mesh = match convert::mesh(&vertices, &faces, &face_alpha) {
        Ok(m) => m,
        Err(f) => return failure(&f),
    };
    let path = std::path::Path::new(path);
    if let Err(e) = MeshFormat::from_path(path) {
        return failure(&Failure::input(e.to_string()));
    }
    match crownshape::output::write_mesh(path, &mesh, &WriteOptions::ascii(ascii)) {
        Ok(()) => ().into(),
        Err(e) => failure(&Failure::new("crownshape_write_error", e.to_string())),
    }
}

extendr_module! {
    mod crownshape;
    fn cs_backends;
    fn cs_read_cloud;
    fn cs_reconstruct_start;
    fn cs_forest_start;
    fn cs_job_wait;
    fn cs_job_cancel;
    fn cs_job_result;
    fn cs_write_mesh;
}
