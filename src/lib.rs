//! crownshape: the shape of a tree crown from a scanned point cloud, as a closed, outward-oriented,
//! 2-manifold triangle mesh that encloses every point, by alpha shapes over a 3D Delaunay
//! triangulation.
//!
//! # One crown
//!
//! ```
//! # fn main() -> Result<(), crownshape::Error> {
//! let cloud = crownshape::read_points("data/sample_tree.xyz")?; // .xyz .txt .csv .ply .las .laz
//! let crown = crownshape::reconstruct_cloud(cloud, &crownshape::Params::default())?;
//! let out = std::env::temp_dir().join("crownshape-doc-crown.ply");
//! crown.write(&out)?; // the format by extension: .ply, .obj, .off
//! println!("{} m^3, alpha {}", crown.volume(), crown.alpha());
//! # assert!(crown.is_valid() && crown.volume() > 0.0);
//! # std::fs::remove_file(&out).ok();
//! # Ok(())
//! # }
//! ```
//!
//! [`reconstruct`] takes any points (`&[DVec3]`); [`reconstruct_cloud`] takes a read cloud,
//! frees its points once triangulated and remembers the file for the report. [`Params`] chooses
//! the backend, the method ([`Method::Global`] with its [`Search`] and [`Criterion`], or
//! [`Method::Local`] with its [`LocalOptions`]), the threads, the limits and a progress
//! callback. A [`Crown`] holds the mesh in the input's coordinates, its validity report
//! ([`Crown::validity`]), volume, area, genus, alpha and how it was found; [`Crown::report`] is
//! the JSON report of `crownshape reconstruct --report`. Every failure is one [`Error`].
//!
//! # The local method
//!
//! One alpha is set by the cloud's worst spot; the local method starts at a small `alpha0` and
//! repairs each defect where it is, so the crown follows gaps and branches more tightly:
//!
//! ```
//! # fn main() -> Result<(), crownshape::Error> {
//! use crownshape::{Alpha0, LocalOptions, Method, Params};
//! let cloud = crownshape::read_points("data/sample_tree.xyz")?;
//! let params = Params::default().with_method(Method::Local {
//!     options: LocalOptions { alpha0: Alpha0::DEFAULT, ..LocalOptions::default() },
//!     compare_global: true,
//! });
//! let crown = crownshape::reconstruct_cloud(cloud, &params)?;
//! let local = crown.local().expect("the local method's stats");
//! let global = crown.global_comparison().expect("a valid global alpha");
//! println!(
//!     "alpha0 {}: {} cells added, {:.1} m^3 ({:.0}% of the global crown's)",
//!     local.alpha0, local.added, crown.volume(), 100.0 * global.volume_ratio
//! );
//! // Every face carries its local alpha: alpha0, or more where the repair grew the crown.
//! let alphas = crown.face_alpha().expect("per-face alphas");
//! assert!(alphas.iter().all(|&a| a >= local.alpha0));
//! # assert!(crown.is_valid() && global.volume_ratio < 1.0);
//! # Ok(())
//! # }
//! ```
//!
//! # Reading the validity report
//!
//! A fixed alpha may not give a valid crown; [`Crown::validity`] counts every defect and names
//! the first few, by input point index:
//!
//! ```
//! # fn main() -> Result<(), crownshape::Error> {
//! use crownshape::{Criterion, Defect, Method, Params, Search};
//! let cloud = crownshape::read_points("data/sample_tree.xyz")?;
//! let points = cloud.points.clone();
//! let fixed = Method::Global { search: Search::Fixed(0.2), criterion: Criterion::default() };
//! let crown = crownshape::reconstruct_cloud(cloud, &Params::default().with_method(fixed))?;
//! let report = crown.validity();
//! if !crown.is_valid() {
//!     println!(
//!         "{} uncovered points, {} non-manifold edges, {} non-manifold vertices",
//!         report.uncovered_points, report.nonmanifold_edges, report.nonmanifold_vertices
//!     );
//!     for defect in &report.examples {
//!         if let Defect::UncoveredPoint { point } = defect {
//!             println!("point {point} at {} is outside the solid", points[*point as usize]);
//!         }
//!     }
//! }
//! # assert!(!crown.is_valid() && report.uncovered_points > 0);
//! # Ok(())
//! # }
//! ```
//!
//! # The stages
//!
//! The pipeline reads top to bottom in the module tree, each stage public for experts:
//! [`points`] (read, validate, recentre) -> [`triangulation`] (CGAL or pure Rust) ->
//! [`classification`] (circumradii, the alpha interval and spectrum) -> [`boundary`] (outward faces)
//! -> [`manifold`] (a typed report of every defect) -> [`alpha_search`] (exact sweep, the paper's
//! bisection, the local repair) -> [`pipeline`] (the stages wired together) -> [`output`] (mesh
//! and point writers). [`reconstruct`] runs them; [`report`] is the report built from its result.
#![deny(unsafe_code)]

pub mod alpha_search;
pub mod appearance;
pub mod boundary;
pub mod classification;
mod crown;
mod error;
pub mod forest;
pub mod limits;
mod lod;
pub mod manifold;
pub mod metrics;
pub mod output;
mod params;
pub mod pipeline;
pub mod points;
pub mod render;
pub mod report;
pub mod selection;
mod synthetic;
pub mod triangulation;

pub use alpha_search::{Alpha0, Criterion, LocalOptions, LocalStats, NoValidAlpha, Step};
pub use boundary::Mesh;
pub use classification::Interval;
pub use crown::{
    read_points, reconstruct, reconstruct_classified, reconstruct_cloud, Crown, GlobalComparison,
    InputPoint, Timings,
};
pub use error::{Error, SelectionError};
/// The vector type of every point and vertex (the `glam` crate's), re-exported so callers need
/// no dependency of their own.
pub use glam::DVec3;
pub use limits::Limits;
pub use lod::{reconstruct_lod, reconstruct_lod_points, MAX_LEVELS};
pub use manifold::{Defect, ManifoldCounts, ManifoldReport};
pub use metrics::{Metrics, Projection};
pub use output::{read_mesh, MeshFormat, MeshReadError, WriteOptions};
pub use params::{
    Cancel, Method, MethodOptions, MisplacedOption, Params, ParamsError, Progress, ProgressFn,
    Stage,
};
pub use pipeline::Search;
pub use points::{Cloud, Format};
pub use report::{LocalReport, Report, SearchReport};
pub use selection::{BadCrownBase, Classes, CrownBase, Outliers, Selection, SelectionReport};
pub use triangulation::Backend;
