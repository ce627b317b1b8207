//! Helpers shared by the integration tests.
#![allow(dead_code)]

pub mod self_intersection;
pub mod data;
pub mod mesh_check;
