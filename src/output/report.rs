//! The JSON run report (`--report FILE.json`).

use std::path::Path;

use serde::Serialize;

use crate::alpha_search::Step;
use crate::manifold::Defect;
use crate::pipeline::{Crown, Prepared};

use super::{write_atomically, WriteError};

/// The alpha interval as reported.
#[derive(Debug, Clone, Serialize)]
pub struct IntervalReport {
    pub a: f64,
    pub b: f64,
    pub r_min: f64,
    pub r_max: f64,
}

/// How alpha was chosen.
#[derive(Debug, Clone, Serialize)]
pub struct SearchReport {
    /// `exact`, `bisect` or `fixed`.
    pub method: String,
    /// What a valid crown must satisfy.
    pub criterion: String,
    /// Full manifold tests run.
    pub evaluations: usize,
    /// Spectrum values swept (exact) or alphas classified (bisect).
    pub candidates: usize,
    /// Every full manifold test, in order.
    pub steps: Vec<Step>,
}

/// Seconds per stage.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Timings {
    pub read_s: f64,
    pub triangulate_s: f64,
    pub classify_s: f64,
    pub search_s: f64,
    pub write_s: f64,
    pub total_s: f64,
}

/// Everything a run measured.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub input: String,
    pub points: usize,
    pub unique_points: usize,
    pub backend: String,
    pub alpha: f64,
    /// A squared alpha midway between the interior cells' largest squared circumradius and the
    /// exterior cells' smallest: CGAL's `Alpha_shape_3` at this squared alpha has exactly this
    /// crown's faces as its `REGULAR` facets.
    pub alpha_squared: f64,
    pub interval: IntervalReport,
    pub search: SearchReport,
    /// Whether the crown meets the criterion.
    pub valid: bool,
    pub faces: usize,
    pub boundary_points: usize,
    pub components: usize,
    pub genus: Option<i64>,
    pub euler_characteristic: i64,
    pub open_edges: usize,
    pub nonmanifold_edges: usize,
    pub nonmanifold_vertices: usize,
    pub orientation_conflicts: usize,
    pub uncovered_points: usize,
    /// The first few defects, by input point index.
    pub defects: Vec<Defect>,
    pub volume: f64,
    pub area: f64,
    pub timings: Timings,
}

impl Report {
    /// Gather the report of one run.
    pub fn new(
        input: &Path,
        backend: &str,
        prepared: &Prepared,
        crown: &Crown,
        search_method: &str,
        criterion: &str,
        timings: Timings,
    ) -> Report {
        let t = &prepared.triangulation;
        let found = &crown.found;
        let r = &found.report;
        let i = prepared.interval;
        Report {
            input: input.display().to_string(),
            points: t.vertex_of_point.len(),
            unique_points: t.num_vertices(),
            backend: backend.to_string(),
            alpha: found.alpha,
            alpha_squared: prepared.radii.squared_alpha_for(t, found.alpha),
            interval: IntervalReport {
                a: i.a,
                b: i.b,
                r_min: i.r_min,
                r_max: i.r_max,
            },
            search: SearchReport {
                method: search_method.to_string(),
                criterion: criterion.to_string(),
                evaluations: found.steps.len(),
                candidates: found.candidates,
                steps: found.steps.clone(),
            },
            valid: found.valid,
            faces: crown.faces.len(),
            boundary_points: crown.vertex_points.len(),
            components: r.components,
            genus: r.genus,
            euler_characteristic: r.euler_characteristic,
            open_edges: r.open_edges,
            nonmanifold_edges: r.nonmanifold_edges,
            nonmanifold_vertices: r.nonmanifold_vertices,
            orientation_conflicts: r.orientation_conflicts,
            uncovered_points: r.uncovered_points,
            defects: r.examples.clone(),
            volume: crown.volume,
            area: crown.area,
            timings,
        }
    }

    /// Write the report as pretty JSON, atomically.
    pub fn write(&self, path: &Path) -> Result<(), WriteError> {
        write_atomically(path, |w| {
            serde_json::to_writer_pretty(&mut *w, self).map_err(std::io::Error::other)?;
            w.write_all(b"\n")
        })
    }
}
