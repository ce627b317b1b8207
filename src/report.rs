//! The JSON run report (`--report FILE.json`), built from a [`Crown`]'s typed values: the
//! manifold counts, the local method's stats and the interval are embedded (flattened where the
//! keys sit at the top level), not copied field by field.
#![warn(missing_docs)]

use std::path::Path;

use serde::Serialize;

use crate::alpha_search::{Criterion, LocalStats, Step};
use crate::classification::Interval;
use crate::crown::{Crown, GlobalComparison, InputPoint, Outcome, Timings};
use crate::manifold::ManifoldReport;
use crate::metrics::Metrics;
use crate::output::{write_json, WriteError};
use crate::selection::SelectionReport;

/// How alpha was chosen.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SearchReport {
    /// `exact`, `bisect`, `fixed` or `local`.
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

/// Everything a run measured. The top-level keys are the run's (`input`, `points`, `alpha`,
/// ...), then the manifold test's counts and `defects` ([`ManifoldReport`], flattened).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// The input file, as given; empty for points that came from no file.
    pub input: String,
    /// The input's points, duplicates included.
    pub points: usize,
    /// The input's distinct points.
    pub unique_points: usize,
    /// `cgal` or `rust`.
    pub backend: String,
    /// The global method's alpha; the local method's `alpha0`.
    pub alpha: f64,
    /// A squared alpha midway between the interior cells' largest squared circumradius and the
    /// exterior cells' smallest: CGAL's `Alpha_shape_3` at this squared alpha has exactly this
    /// crown's faces as its `REGULAR` facets. None for the local method, whose crown is no
    /// alpha shape (and where [`crate::Params::report`] was off).
    pub alpha_squared: Option<f64>,
    /// The alpha interval `[A, B]` (None where [`crate::Params::report`] was off).
    pub interval: Option<Interval>,
    /// The global method's covering alpha: below it some point is outside every interior cell.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub covering_alpha: Option<f64>,
    /// The global method's last points to become covered, by input index and coordinates: the
    /// points the covering alpha waits for (where `alpha` equals `covering_alpha`, they set it).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alpha_set_by: Option<Vec<InputPoint>>,
    /// How alpha was chosen.
    pub search: SearchReport,
    /// Whether the crown meets the criterion.
    pub valid: bool,
    /// The manifold test: `faces`, `edges`, `vertices`, `open_edges`, `nonmanifold_edges`,
    /// `nonmanifold_vertices`, `orientation_conflicts`, `uncovered_points`, `components`,
    /// `euler_characteristic`, `genus` and the first few `defects`.
    #[serde(flatten)]
    pub manifold: ManifoldReport,
    /// Points on the boundary: the mesh's vertices.
    pub boundary_points: usize,
    /// The enclosed volume.
    pub volume: f64,
    /// The surface area.
    pub area: f64,
    /// Which points made the crown and what was left out.
    pub selection: SelectionReport,
    /// The crown's metrics (None where [`crate::Params::metrics`] was off).
    pub metrics: Option<Metrics>,
    /// Seconds per stage.
    pub timings: Timings,
    /// What the local method did (`--method local`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub local: Option<LocalReport>,
}

/// The local method's part of the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LocalReport {
    /// `alpha0`, the counts and the times ([`LocalStats`], flattened: `cells_added`, ...).
    #[serde(flatten)]
    pub stats: LocalStats,
    /// How the base radius was chosen.
    pub alpha0_rule: String,
    /// Faces by local alpha: log-spaced bins from `alpha0` to the largest face alpha.
    pub face_alpha_histogram: Vec<AlphaBin>,
    /// The largest local alpha of any face.
    pub max_face_alpha: f64,
    /// The global method's crown at its exact alpha, for comparison (None if it has none or it
    /// was not asked for).
    pub global: Option<GlobalComparison>,
}

/// Faces whose local alpha lies in `[from, to]` (`from` exclusive but for the first bin).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct AlphaBin {
    /// The bin's lower edge.
    pub from: f64,
    /// The bin's upper edge.
    pub to: f64,
    /// Faces in the bin.
    pub faces: usize,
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

impl Crown {
    /// The report of this crown, as `--report` writes it. `input` is the file the points came
    /// from ([`crate::reconstruct_cloud`]); `timings.read_s` and `write_s` are the caller's to
    /// fill.
    pub fn report(&self) -> Report {
        let (search, alpha_squared, local) = match &self.outcome {
            Outcome::Global {
                criterion,
                steps,
                candidates,
                alpha_squared,
                ..
            } => (
                SearchReport {
                    method: self.method().to_string(),
                    criterion: criterion.name().to_string(),
                    evaluations: steps.len(),
                    candidates: *candidates,
                    steps: steps.clone(),
                },
                *alpha_squared,
                None,
            ),
            Outcome::Local {
                stats,
                rule,
                global,
            } => {
                let alphas = self.face_alpha().unwrap_or(&[]);
                let local = LocalReport {
                    stats: *stats,
                    alpha0_rule: rule.describe(),
                    face_alpha_histogram: alpha_histogram(alphas, stats.alpha0),
                    max_face_alpha: alphas.iter().copied().fold(stats.alpha0, f64::max),
                    global: *global,
                };
                let search = SearchReport {
                    method: self.method().to_string(),
                    criterion: Criterion::default().name().to_string(),
                    evaluations: 0,
                    candidates: 0,
                    steps: Vec::new(),
                };
                (search, None, Some(local))
            }
        };
        Report {
            input: self
                .source()
                .map_or_else(String::new, |p| p.display().to_string()),
            points: self.points,
            unique_points: self.unique_points,
            backend: self.backend.as_str().to_string(),
            alpha: self.alpha,
            alpha_squared,
            interval: self.interval,
            covering_alpha: self.covering_alpha(),
            alpha_set_by: self.covering_alpha().map(|_| self.alpha_set_by().to_vec()),
            search,
            valid: self.valid,
            manifold: self.manifold.clone(),
            boundary_points: self.vertex_points.len(),
            selection: self.selection.clone(),
            metrics: self.metrics().copied(),
            volume: self.volume,
            area: self.area,
            timings: self.timings,
            local,
        }
    }
}

impl Report {
    /// Write the report as pretty JSON, atomically.
    ///
    /// # Errors
    /// The [`WriteError`]s of [`write_json`].
    pub fn write(&self, path: &Path) -> Result<(), WriteError> {
        write_json(path, self, true)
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
