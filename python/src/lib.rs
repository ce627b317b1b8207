//! `crownshape._crownshape`: the native half of the Python package. It turns numpy arrays and
//! keyword options into the library's types, runs the library with the GIL released on a
//! thread of its own (so Ctrl-C reaches the caller, who raises the library's cancel flag), and
//! turns the library's errors into the package's exceptions. The Python half
//! (`crownshape/__init__.py`) holds the conversions of array-likes, the dataclasses and the
//! optional `trimesh`/`open3d` exports.
#![deny(unsafe_code)]

use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use crownshape::forest::table::csv_header;
use crownshape::forest::{Collect, Run};
use crownshape::points::check_points;
use crownshape::points::ids::IdError;
use crownshape::{
    Backend, Cancel, CrownBase, DVec3, Error, MeshFormat, MethodOptions, Outliers, Params,
    Selection, WriteOptions,
};
use numpy::ndarray::Array2;
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::create_exception;
use pyo3::exceptions::{
    PyException, PyKeyboardInterrupt, PyMemoryError, PyOSError, PyRuntimeError, PyValueError,
};
use pyo3::prelude::*;

create_exception!(
    _crownshape,
    InputError,
    PyValueError,
    "The input cannot make a crown: bad points (NaN, infinite, too few, coplanar), a bad \
     option, an unreadable file. The message is the library's."
);
create_exception!(
    _crownshape,
    NoValidAlpha,
    PyException,
    "The global method's search found no alpha giving a closed 2-manifold crown that encloses \
     every point (the local method always ends with one)."
);
create_exception!(
    _crownshape,
    LimitError,
    PyMemoryError,
    "The cloud is over a limit: more points than 32-bit cell ids allow, or more memory than \
     the estimate allows."
);

/// The library's error as the package's exception, with the library's message.
fn to_py(e: Error) -> PyErr {
    let message = e.to_string();
    match e {
        Error::NoValidAlpha(_) => NoValidAlpha::new_err(message),
        Error::Limit(_) => LimitError::new_err(message),
        Error::Write(_) => PyOSError::new_err(message),
        Error::Cancelled => PyKeyboardInterrupt::new_err(message),
        e if e.is_bad_input() => InputError::new_err(message),
        _ => PyRuntimeError::new_err(message),
    }
}

fn input_error(message: impl Into<String>) -> PyErr {
    InputError::new_err(message.into())
}

/// Run `work` as a job of rayon's global pool while the calling thread waits with the GIL
/// released, looking for Ctrl-C (the interpreter's pending signals) every 50 ms; on one, raise
/// `cancel` so the library stops at its next check, wait for it, and return the signal's
/// exception (KeyboardInterrupt). The pool's threads live on, so their allocator arenas stay
/// warm from call to call as a Rust caller's thread does (a thread spawned per call cost 50 ms
/// more per crown on rtls, 13%). A panic in the work is a RuntimeError, never a crash of the
/// interpreter.
fn interruptible<T: Send>(
    py: Python<'_>,
    cancel: &Cancel,
    work: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    let finished = AtomicBool::new(false);
    let mut out = None;
    let mut interrupted = None;
    let caller = std::thread::current();
    rayon::in_place_scope(|s| {
        let (finished, out) = (&finished, &mut out);
        s.spawn(move |_| {
            *out = Some(std::panic::catch_unwind(AssertUnwindSafe(work)));
            finished.store(true, Ordering::Release);
            caller.unpark();
        });
        loop {
            py.detach(|| {
                if !finished.load(Ordering::Acquire) {
                    std::thread::park_timeout(Duration::from_millis(50));
                }
            });
            if finished.load(Ordering::Acquire) {
                break;
            }
            if interrupted.is_none() {
                if let Err(e) = py.check_signals() {
                    cancel.cancel();
                    interrupted = Some(e);
                }
            }
        }
    });
    let out = out
        .and_then(Result::ok)
        .ok_or_else(|| PyRuntimeError::new_err("crownshape: the reconstruction panicked"))?;
    match interrupted {
        Some(e) => Err(e),
        None => Ok(out),
    }
}

/// An (N, 3) C-contiguous, aligned float64 array as points, borrowed: DVec3 is three f64
/// (`repr(C)`, Pod through glam's `bytemuck` feature), so the cast checks length and alignment
/// and copies nothing.
fn as_points<'a>(array: &'a PyReadonlyArray2<'_, f64>) -> PyResult<&'a [DVec3]> {
    let shape = array.shape();
    if shape.len() != 2 || shape[1] != 3 {
        return Err(input_error(format!(
            "points must be an (N, 3) array, not of shape {shape:?}"
        )));
    }
    let flat = borrowed("points", array)?;
    bytemuck::try_cast_slice(flat)
        .map_err(|e| input_error(format!("points cannot be read as (x, y, z) triples: {e}")))
}

/// A C-contiguous, aligned array's elements, borrowed; the error says which of the two it is
/// not (the package's `_native` makes every array-like both, copying at most once). An
/// F-ordered array is refused, not read in the wrong order.
fn borrowed<'a, T: numpy::Element, D: numpy::ndarray::Dimension>(
    what: &str,
    array: &'a numpy::PyReadonlyArray<'_, T, D>,
) -> PyResult<&'a [T]> {
    if !array.is_c_contiguous() {
        return Err(input_error(format!(
            "{what} must be a C-ordered array (numpy.ascontiguousarray makes one)"
        )));
    }
    array.as_slice().map_err(|_| {
        input_error(format!(
            "{what}: the array's data is not aligned to its element size (as after unpickling \
             from a byte buffer at an odd offset); numpy.array({what}, copy=True) aligns it"
        ))
    })
}

/// Whether `value` is the second of the two `names` the option `what` takes (false for the
/// first); an input error for any other value.
fn one_of(what: &str, value: &str, names: [&str; 2]) -> PyResult<bool> {
    match names.iter().position(|&n| n == value) {
        Some(k) => Ok(k == 1),
        None => Err(input_error(format!(
            "{what} must be '{}' or '{}', not {value:?}",
            names[0], names[1]
        ))),
    }
}

/// The `backend` option as the library's choice: `None` is this build's default (CGAL where it
/// is built in, else Rust); a backend this build lacks is an InputError naming the ones it has,
/// before any work.
fn chosen_backend(name: Option<&str>) -> PyResult<Backend> {
    let Some(name) = name else {
        return Ok(Backend::default());
    };
    let backend = name
        .parse::<Backend>()
        .map_err(|e| input_error(e.to_string()))?;
    if Backend::available().contains(&backend) {
        Ok(backend)
    } else {
        Err(input_error(format!(
            "backend='{backend}' is not in this build of crownshape (the pure-Rust wheel, or a \
             build without the cgal feature); use backend='rust', which returns the same \
             tetrahedra, or 'auto' (crownshape.backends() lists this build's: {})",
            backends().join(", ")
        )))
    }
}

/// The triangulation backends this build has, by name: ('cgal', 'rust', 'auto') where CGAL is
/// built in, ('rust', 'auto') in the pure-Rust wheel.
#[pyfunction]
fn backends() -> Vec<&'static str> {
    Backend::available().iter().map(|b| b.as_str()).collect()
}

/// The keyword options shared by `reconstruct` and `forest`, as the library's parameters, with
/// the command line's rules (an option of the other method is refused).
#[allow(clippy::too_many_arguments)]
fn params(
    method: &str,
    alpha: Option<f64>,
    search: &str,
    alpha0: Option<f64>,
    backend: Option<&str>,
    crown_base: Option<&Bound<'_, PyAny>>,
    outliers: bool,
    threads: usize,
    limits: (Option<u64>, Option<u64>),
) -> PyResult<Params> {
    let backend = chosen_backend(backend)?;
    let local = one_of("method", method, ["global", "local"])?;
    let bisect = one_of("search", search, ["exact", "bisect"])?;
    // The library's rule of which option belongs to which method, as the command line's.
    let method = MethodOptions {
        local,
        alpha,
        bisect,
        alpha0,
        // As the command line: the report's comparison with the global crown (the forest turns
        // it off, as its command does).
        compare_global: true,
        ..MethodOptions::default()
    }
    .method()
    .map_err(|e| input_error(format!("{} applies to method='{}'", e.option, e.method)))?;
    // The library's spelling, as the command line's `--crown-base`: 'auto', 'none' or a height
    // (also as a string, "2.5"); a number is a height, checked by `Params::validate`.
    let crown_base = match crown_base {
        None => CrownBase::None,
        Some(v) => {
            if let Ok(s) = v.extract::<String>() {
                s.parse::<CrownBase>()
                    .map_err(|e| input_error(format!("crown_base: {e}")))?
            } else if let Ok(h) = v.extract::<f64>() {
                CrownBase::Height(h)
            } else {
                return Err(input_error(
                    "crown_base must be 'auto', 'none', a height in metres or None",
                ));
            }
        }
    };
    let mut params = Params {
        backend,
        method,
        threads,
        report: true,
        metrics: true,
        selection: Selection {
            outliers: outliers.then(Outliers::default),
            crown_base,
            ..Selection::default()
        },
        ..Params::default()
    };
    let (max_points, max_memory) = limits;
    if let Some(n) = max_points {
        params.limits.max_points = Some(n);
    }
    params.limits.max_memory = max_memory;
    params.validate().map_err(|e| input_error(e.to_string()))?;
    Ok(params)
}

fn vertices_array<'py>(py: Python<'py>, vertices: &[DVec3]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = bytemuck::cast_slice(vertices).to_vec();
    Array2::from_shape_vec((vertices.len(), 3), flat)
        .expect("three coordinates per vertex")
        .into_pyarray(py)
}

fn faces_array<'py>(py: Python<'py>, faces: &[[u32; 3]]) -> Bound<'py, PyArray2<u32>> {
    let flat: Vec<u32> = faces.iter().flatten().copied().collect();
    Array2::from_shape_vec((faces.len(), 3), flat)
        .expect("three corners per face")
        .into_pyarray(py)
}

/// A reconstructed crown (the native object behind `crownshape.Crown`).
#[pyclass(frozen, module = "crownshape._crownshape")]
struct NativeCrown {
    crown: crownshape::Crown,
}

#[pymethods]
impl NativeCrown {
    /// The mesh's vertices, (M, 3) float64, in the input's coordinates (they are input points).
    fn vertices<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        vertices_array(py, &self.crown.mesh().vertices)
    }

    /// The mesh's triangles, (F, 3) uint32, counter-clockwise seen from outside.
    fn faces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<u32>> {
        faces_array(py, &self.crown.mesh().faces)
    }

    /// The input index of every vertex (uint32).
    fn vertex_points<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        self.crown.vertex_points().to_vec().into_pyarray(py)
    }

    /// The local alpha of every face (local method), else None.
    fn face_alpha<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.crown.face_alpha().map(|a| a.to_vec().into_pyarray(py))
    }

    #[getter]
    fn alpha(&self) -> f64 {
        self.crown.alpha()
    }

    #[getter]
    fn volume(&self) -> f64 {
        self.crown.volume()
    }

    #[getter]
    fn area(&self) -> f64 {
        self.crown.area()
    }

    #[getter]
    fn valid(&self) -> bool {
        self.crown.is_valid()
    }

    #[getter]
    fn genus(&self) -> Option<i64> {
        self.crown.genus()
    }

    #[getter]
    fn components(&self) -> usize {
        self.crown.components()
    }

    #[getter]
    fn method(&self) -> &'static str {
        self.crown.method()
    }

    /// The metrics as JSON (the report's `metrics`).
    fn metrics_json(&self) -> PyResult<Option<String>> {
        self.crown
            .metrics()
            .map(serde_json::to_string)
            .transpose()
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    /// The report as JSON: the content of `crownshape reconstruct --report`.
    fn report_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.crown.report())
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    /// Write the mesh, the format by extension (.ply binary, or ASCII with `ascii`; .obj; .off),
    /// atomically.
    #[pyo3(signature = (path, ascii = false))]
    fn write(&self, py: Python<'_>, path: PathBuf, ascii: bool) -> PyResult<()> {
        let crown = &self.crown;
        py.detach(|| crown.write_with(&path, &WriteOptions::ascii(ascii)))
            .map_err(to_py)
    }
}

/// Reconstruct the crown of an (N, 3) C-contiguous float64 array, borrowed.
#[pyfunction]
#[pyo3(signature = (points, *, method = "global", alpha = None, search = "exact", alpha0 = None,
    backend = None, crown_base = None, outliers = false, threads = 0, max_points = None,
    max_memory = None))]
#[allow(clippy::too_many_arguments)]
fn reconstruct(
    py: Python<'_>,
    points: PyReadonlyArray2<'_, f64>,
    method: &str,
    alpha: Option<f64>,
    search: &str,
    alpha0: Option<f64>,
    backend: Option<&str>,
    crown_base: Option<Bound<'_, PyAny>>,
    outliers: bool,
    threads: usize,
    max_points: Option<u64>,
    max_memory: Option<u64>,
) -> PyResult<NativeCrown> {
    let params = params(
        method,
        alpha,
        search,
        alpha0,
        backend,
        crown_base.as_ref(),
        outliers,
        threads,
        (max_points, max_memory),
    )?;
    let points = as_points(&points)?;
    let crown = interruptible(py, &params.cancel, || {
        check_points(Path::new("points"), points, true)?;
        crownshape::reconstruct(points, &params)
    })?
    .map_err(to_py)?;
    Ok(NativeCrown { crown })
}

/// Read a cloud: (points (N, 3) float64, classes uint8 or None, tree ids float64 or None,
/// the ids' attribute or None). `with_ids`: look for tree ids (`tree_id` names the attribute);
/// `whole`: the facade's reader, which refuses a cloud with no 3D shape.
#[pyfunction]
#[pyo3(signature = (path, *, with_ids = false, tree_id = None, whole = true))]
#[allow(clippy::type_complexity)]
fn read_cloud<'py>(
    py: Python<'py>,
    path: PathBuf,
    with_ids: bool,
    tree_id: Option<String>,
    whole: bool,
) -> PyResult<(
    Bound<'py, PyArray2<f64>>,
    Option<Bound<'py, PyArray1<u8>>>,
    Option<Bound<'py, PyArray1<f64>>>,
    Option<String>,
)> {
    let read = |path: &Path| -> Result<_, PyErr> {
        let read_error = |e| to_py(Error::Read(e));
        if !(with_ids || tree_id.is_some()) {
            let cloud = if whole {
                crownshape::read_points(path).map_err(to_py)?
            } else {
                crownshape::points::read_points_any_shape(path).map_err(read_error)?
            };
            return Ok((cloud, None));
        }
        // One read of the file (one decoding of a LAZ) for the points and the ids.
        let (cloud, ids) = crownshape::points::read_points_and_ids(path, tree_id.as_deref())
            .map_err(read_error)?;
        if whole {
            crownshape::points::check_points(path, &cloud.points, true).map_err(read_error)?;
        }
        let ids = match ids {
            Ok(ids) => Some(ids),
            Err(IdError::NoAttribute { .. }) if tree_id.is_none() => None,
            Err(e) => return Err(input_error(e.to_string())),
        };
        Ok((cloud, ids))
    };
    let (cloud, ids) = py.detach(|| read(&path))?;
    if let Some(ids) = &ids {
        if ids.values.len() != cloud.points.len() {
            return Err(input_error(format!(
                "{}: {} points but {} tree ids",
                path.display(),
                cloud.points.len(),
                ids.values.len()
            )));
        }
    }
    let points = vertices_array(py, &cloud.points);
    let classes = cloud.classes.map(|c| c.into_pyarray(py));
    let (values, attribute) = match ids {
        Some(t) => (Some(t.values.into_pyarray(py)), Some(t.attribute)),
        None => (None, None),
    };
    Ok((points, classes, values, attribute))
}

/// A crown for every tree: (the CSV's header, one JSON object per row in tree-id order, the
/// meshes kept when `keep_meshes`).
#[pyfunction]
#[pyo3(signature = (points, tree_ids, classes = None, *, method = "global", alpha = None,
    search = "exact", alpha0 = None, backend = "auto", crown_base = None, outliers = false,
    threads = 0, max_points = None, max_memory = None, attribute = "tree_id", meshes_dir = None,
    mesh_format = "ply", keep_meshes = false))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
fn forest<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'_, f64>,
    tree_ids: PyReadonlyArray1<'_, f64>,
    classes: Option<PyReadonlyArray1<'_, u8>>,
    method: &str,
    alpha: Option<f64>,
    search: &str,
    alpha0: Option<f64>,
    backend: &str,
    crown_base: Option<Bound<'_, PyAny>>,
    outliers: bool,
    threads: usize,
    max_points: Option<u64>,
    max_memory: Option<u64>,
    attribute: &str,
    meshes_dir: Option<PathBuf>,
    mesh_format: &str,
    keep_meshes: bool,
) -> PyResult<(
    String,
    Vec<String>,
    Vec<(String, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<u32>>)>,
)> {
    let params = params(
        method,
        alpha,
        search,
        alpha0,
        Some(backend),
        crown_base.as_ref(),
        outliers,
        threads,
        (max_points, max_memory),
    )?;
    let format = match mesh_format {
        "ply" => MeshFormat::Ply,
        "obj" => MeshFormat::Obj,
        "off" => MeshFormat::Off,
        _ => {
            return Err(input_error(format!(
                "mesh_format must be 'ply', 'obj' or 'off', not {mesh_format:?}"
            )))
        }
    };
    let run = Run::new(&params);
    let header = csv_header(run.alpha_column());
    let xyz = as_points(&points)?;
    let ids = borrowed("tree_ids", &tree_ids)?;
    let classes = match &classes {
        Some(c) => Some(borrowed("classes", c)?),
        None => None,
    };
    let sink =
        Collect::new(meshes_dir.as_deref(), format.extension(), keep_meshes).map_err(|e| {
            let dir = meshes_dir.as_deref().unwrap_or(Path::new("")).display();
            PyOSError::new_err(format!("cannot create {dir}: {e}"))
        })?;
    let work = || -> Result<(), PyErr> {
        check_points(Path::new("points"), xyz, false).map_err(|e| to_py(Error::Read(e)))?;
        let catalogue = run
            .points(xyz, ids, classes, attribute)
            .map_err(|e| input_error(e.to_string()))?;
        let grown = if threads == 0 {
            run.grow(catalogue, &sink)
        } else {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .map_err(|e| PyRuntimeError::new_err(format!("no thread pool: {e}")))?;
            pool.install(|| run.grow(catalogue, &sink))
        };
        grown.map(|_| ()).map_err(|e| input_error(e.to_string()))
    };
    interruptible(py, &run.params().cancel, work)??;
    let (rows, meshes) = sink.finish();
    let rows = rows
        .iter()
        .map(|r| serde_json::Value::Object(r.properties()).to_string())
        .collect();
    let meshes = meshes
        .into_iter()
        .map(|(id, m)| {
            (
                id,
                vertices_array(py, &m.vertices),
                faces_array(py, &m.faces),
            )
        })
        .collect();
    Ok((header, rows, meshes))
}

/// The native half of crownshape; use the `crownshape` package.
#[pymodule]
fn _crownshape(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("InputError", py.get_type::<InputError>())?;
    m.add("NoValidAlpha", py.get_type::<NoValidAlpha>())?;
    m.add("LimitError", py.get_type::<LimitError>())?;
    m.add_class::<NativeCrown>()?;
    m.add_function(wrap_pyfunction!(reconstruct, m)?)?;
    m.add_function(wrap_pyfunction!(read_cloud, m)?)?;
    m.add_function(wrap_pyfunction!(forest, m)?)?;
    m.add_function(wrap_pyfunction!(backends, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
