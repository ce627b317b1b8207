//! The JSON run report (`--report FILE.json`).

use std::path::Path;

use serde::Serialize;

use crate::alpha_search::Step;
use crate::manifold::Defect;
use crate::pipeline::{Crown, LocalCrown, Prepared};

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
    /// The radii and the vertex stars.
    pub classify_s: f64,
    /// The interval `[A, B]`, which the exact search does not need: computed for the report.
    pub interval_s: f64,
    /// The search and the extraction.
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
    /// crown's faces as its `REGULAR` facets. None for the local method, whose crown is no
    /// alpha shape.
    pub alpha_squared: Option<f64>,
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
    /// What the local method did (`--method local`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub local: Option<LocalReport>,
}

/// The local method's part of the report.
#[derive(Debug, Clone, Serialize)]
pub struct LocalReport {
    /// The base radius and how it was chosen.
    pub alpha0: f64,
    pub alpha0_rule: String,
    /// Cells interior at `alpha0`.
    pub start_cells: usize,
    /// Cells the repair made interior and kept.
    pub cells_added: usize,
    /// Cells the repair made interior and the shrink took out again.
    pub cells_removed: usize,
    /// Cells of internal cavities filled.
    pub cavity_cells: usize,
    /// Start cells taken out before the repair (`--carve`).
    pub cells_carved: usize,
    pub repairs: usize,
    pub rounds: usize,
    pub repair_s: f64,
    pub check_s: f64,
    /// Faces by local alpha: log-spaced bins from `alpha0` to the largest face alpha.
    pub face_alpha_histogram: Vec<AlphaBin>,
    /// The largest local alpha of any face.
    pub max_face_alpha: f64,
    /// The global method's crown at its exact alpha, for comparison (None if it has none).
    pub global: Option<GlobalComparison>,
}

/// Faces whose local alpha lies in `[from, to]` (`from` exclusive but for the first bin).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct AlphaBin {
    pub from: f64,
    pub to: f64,
    pub faces: usize,
}

/// The global method's crown beside the local one.
#[derive(Debug, Clone, Serialize)]
pub struct GlobalComparison {
    pub alpha: f64,
    pub volume: f64,
    pub faces: usize,
    pub genus: Option<i64>,
    /// Local volume over global volume.
    pub volume_ratio: f64,
}

/// Bins of the face-alpha histogram.
pub const ALPHA_BINS: usize = 12;

/// A histogram of `values` (all `>= lo`) over [`ALPHA_BINS`] log-spaced bins from `lo` to the
/// largest value; faces at exactly `lo` (nothing added around them) fill the first bin.
pub fn alpha_histogram(values: &[f64], lo: f64) -> Vec<AlphaBin> {
    let hi = values.iter().copied().fold(lo, f64::max);
    if values.is_empty() || lo.is_nan() || lo <= 0.0 || hi <= lo {
        return vec![AlphaBin {
            from: lo,
            to: hi,
            faces: values.len(),
        }];
    }
    let ratio = (hi / lo).ln();
    let edge = |k: usize| lo * (ratio * k as f64 / ALPHA_BINS as f64).exp();
    let mut bins: Vec<AlphaBin> = (0..ALPHA_BINS)
        .map(|k| AlphaBin {
            from: edge(k),
            to: if k + 1 == ALPHA_BINS { hi } else { edge(k + 1) },
            faces: 0,
        })
        .collect();
    for &v in values {
        let k = bins.partition_point(|b| b.to < v).min(ALPHA_BINS - 1);
        bins[k].faces += 1;
    }
    bins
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
        let i = prepared.interval();
        Report {
            input: input.display().to_string(),
            points: t.vertex_of_point.len(),
            unique_points: t.num_vertices(),
            backend: backend.to_string(),
            alpha: found.alpha,
            alpha_squared: Some(prepared.radii.squared_alpha_for(t, found.alpha)),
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
            local: None,
        }
    }

    /// The report of a local-method run, with the global crown beside it.
    pub fn for_local(mut self, local: &LocalCrown, rule: String, global: Option<&Crown>) -> Report {
        let l = &local.local;
        let alphas = local.crown.face_alpha.as_deref().unwrap_or(&[]);
        self.alpha_squared = None;
        self.local = Some(LocalReport {
            alpha0: l.alpha0,
            alpha0_rule: rule,
            start_cells: l.start_cells,
            cells_added: l.added,
            cells_removed: l.removed,
            cavity_cells: l.cavity_cells,
            cells_carved: l.carved,
            repairs: l.repairs,
            rounds: l.rounds,
            repair_s: l.repair_s,
            check_s: l.check_s,
            face_alpha_histogram: alpha_histogram(alphas, l.alpha0),
            max_face_alpha: alphas.iter().copied().fold(l.alpha0, f64::max),
            global: global.map(|g| GlobalComparison {
                alpha: g.found.alpha,
                volume: g.volume,
                faces: g.faces.len(),
                genus: g.found.report.genus,
                volume_ratio: local.crown.volume / g.volume,
            }),
        });
        self
    }

    /// Write the report as pretty JSON, atomically.
    pub fn write(&self, path: &Path) -> Result<(), WriteError> {
        write_atomically(path, |w| {
            serde_json::to_writer_pretty(&mut *w, self).map_err(std::io::Error::other)?;
            w.write_all(b"\n")
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histogram_bins_every_value_once_in_log_spaced_bins() {
        let values = [1.0, 1.0, 1.5, 2.0, 4.0, 8.0, 8.0];
        let bins = alpha_histogram(&values, 1.0);
        assert_eq!(bins.len(), ALPHA_BINS);
        assert_eq!(bins.iter().map(|b| b.faces).sum::<usize>(), values.len());
        assert_eq!(bins[0].from, 1.0);
        assert_eq!(bins[ALPHA_BINS - 1].to, 8.0);
        assert_eq!(bins[0].faces, 2);
        assert_eq!(bins[ALPHA_BINS - 1].faces, 2);
        // Log-spaced: every bin spans the same ratio.
        let r0 = bins[0].to / bins[0].from;
        for b in &bins {
            approx::assert_relative_eq!(b.to / b.from, r0, epsilon = 1e-12);
        }
        // Nothing above alpha0: one bin.
        assert_eq!(
            alpha_histogram(&[0.5, 0.5], 0.5),
            vec![AlphaBin {
                from: 0.5,
                to: 0.5,
                faces: 2
            }]
        );
    }
}
