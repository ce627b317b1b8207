//! Helpers shared by the integration tests.
#![allow(dead_code)]

pub mod clouds;
pub mod crown_check;
pub mod data;
pub mod las;
pub mod mesh_check;
pub mod self_intersection;
// The library's seeded generator (crate-private there), shared by path: one file, no copy.
#[path = "../../src/synthetic.rs"]
pub mod synthetic;
