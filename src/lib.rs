//! crownshape: the shape of a tree crown from a scanned point cloud, as a closed, outward-oriented,
//! 2-manifold triangle mesh, by alpha shapes over a 3D Delaunay triangulation.
//!
//! The pipeline reads top to bottom in the module tree:
//! [`points`] (read, validate, recentre) -> [`triangulation`] (CGAL or pure Rust) ->
//! [`classification`] (circumradii, the alpha interval and spectrum) -> [`boundary`] (outward faces)
//! -> [`manifold`] (a typed report of every defect) -> [`alpha_search`] (exact sweep or the paper's
//! bisection) -> [`output`] (mesh writers and the JSON report).
#![deny(unsafe_code)]

pub mod alpha_search;
pub mod boundary;
pub mod classification;
pub mod limits;
pub mod manifold;
pub mod output;
pub mod pipeline;
pub mod points;
mod synthetic;
pub mod triangulation;
