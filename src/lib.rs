//! crownshape: the shape of a tree crown from a scanned point cloud, as a closed, outward-oriented,
//! 2-manifold triangle mesh that encloses every point, by alpha shapes over a 3D Delaunay
//! triangulation.
//!
//! # One crown
//!
//! ```no_run
//! # fn main() -> Result<(), crownshape::Error> {
//! let cloud = crownshape::read_points("tree.laz")?;
//! let crown = crownshape::reconstruct_cloud(cloud, &crownshape::Params::default())?;
//! crown.write("crown.ply")?; // the format by extension: .ply, .obj, .off
//! println!("{} m^3, alpha {}", crown.volume(), crown.alpha());
//! # Ok(())
//! # }
//! ```
//!
//! [`reconstruct`] takes any points (`&[glam::DVec3]`); [`reconstruct_cloud`] also remembers
//! the file for the report. [`Params`] chooses the backend, the method ([`Method::Global`] with
//! its [`Search`] and [`Criterion`], or [`Method::Local`] with its [`LocalOptions`]), the
//! threads, the limits and a progress callback. A [`Crown`] holds the mesh in the input's
//! coordinates, its validity report ([`Crown::validity`]), volume, area, genus, alpha and how it
//! was found; [`Crown::report`] is the JSON report of `crownshape reconstruct --report`. Every
//! failure is one [`Error`]. `docs/LIBRARY.md` shows the common uses.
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
pub mod boundary;
pub mod classification;
mod crown;
mod error;
pub mod limits;
pub mod manifold;
pub mod output;
mod params;
pub mod pipeline;
pub mod points;
pub mod report;
pub mod synthetic;
pub mod triangulation;

pub use alpha_search::{Alpha0, Criterion, LocalOptions, LocalStats, NoValidAlpha, Step};
pub use boundary::Mesh;
pub use classification::Interval;
pub use crown::{read_points, reconstruct, reconstruct_cloud, Crown, GlobalComparison, Timings};
pub use error::Error;
/// The vector type of every point and vertex (the `glam` crate's), re-exported so callers need
/// no dependency of their own.
pub use glam::DVec3;
pub use limits::Limits;
pub use manifold::{Defect, ManifoldCounts, ManifoldReport};
pub use output::{MeshFormat, WriteOptions};
pub use params::{Method, Params, ParamsError, Progress, ProgressFn, Stage};
pub use pipeline::Search;
pub use points::{Cloud, Format};
pub use report::{LocalReport, Report, SearchReport};
pub use triangulation::Backend;
