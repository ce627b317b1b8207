//! The alpha spectrum as a curve: at sampled critical values, whether the boundary is a valid
//! crown and what it measures. It shows where the shape is stable.

use glam::DVec3;
use serde::Serialize;

use super::Criterion;
use crate::classification::Radii;
use crate::manifold::{self, ManifoldCounts};
use crate::triangulation::{Complex, Triangulation};

/// One sampled spectrum value: its verdict, the interior cells and their volume, and the
/// manifold test's counts (serialised flat).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpectrumRow {
    pub alpha: f64,
    pub valid: bool,
    pub interior_cells: usize,
    pub volume: f64,
    #[serde(flatten)]
    pub counts: ManifoldCounts,
}

/// The spectrum values to sample: about `samples` values evenly spaced in `log(alpha)` between
/// the smallest and largest finite radius, each snapped down to a spectrum value, plus `extra`
/// values (e.g. the exact search's answer), ascending and distinct.
pub fn sample_values(radii: &Radii, samples: usize, extra: &[f64]) -> Vec<f64> {
    let spectrum: Vec<f64> = radii
        .spectrum()
        .into_iter()
        .filter(|r| r.is_finite() && *r > 0.0)
        .collect();
    let (Some(&lo), Some(&hi)) = (spectrum.first(), spectrum.last()) else {
        return Vec::new();
    };
    let mut values = Vec::with_capacity(samples + extra.len() + 1);
    let n = samples.max(2);
    for k in 0..n {
        let target = lo * (hi / lo).powf(k as f64 / (n - 1) as f64);
        let at = spectrum.partition_point(|&s| s <= target).max(1) - 1;
        values.push(spectrum[at]);
    }
    values.push(hi);
    values.extend(extra.iter().copied().filter(|a| a.is_finite()));
    values.sort_unstable_by(f64::total_cmp);
    values.dedup();
    values
}

/// At most `most` of the spectrum values in `[lo, hi]`, evenly spread by rank: a close look at
/// one stretch of alpha (where the searches land).
pub fn window_values(radii: &Radii, lo: f64, hi: f64, most: usize) -> Vec<f64> {
    let inside: Vec<f64> = radii
        .spectrum()
        .into_iter()
        .filter(|r| r.is_finite() && *r >= lo && *r <= hi)
        .collect();
    if inside.len() <= most {
        return inside;
    }
    let step = (inside.len() - 1) as f64 / (most.max(2) - 1) as f64;
    (0..most.max(2))
        .map(|k| inside[((k as f64 * step).round() as usize).min(inside.len() - 1)])
        .collect()
}

/// The curve at `values` (ascending): one full manifold test per value, cells added in radius
/// order between them.
pub fn curve(
    t: &Triangulation,
    complex: &Complex,
    radii: &Radii,
    points: &[DVec3],
    values: &[f64],
    criterion: Criterion,
    progress: super::Progress<'_>,
) -> Vec<SpectrumRow> {
    let order = radii.order();
    let mut interior = vec![false; t.num_cells()];
    let mut interior_cells = 0usize;
    let mut volume = 0.0;
    let mut next = 0usize;
    let mut rows = Vec::with_capacity(values.len());
    for (k, &alpha) in values.iter().enumerate() {
        while next < order.len() && radii.cell[order[next] as usize] <= alpha {
            let c = order[next] as usize;
            interior[c] = true;
            interior_cells += 1;
            let p = t.cells[c].map(|v| t.position(points, v));
            volume += (p[1] - p[0]).cross(p[2] - p[0]).dot(p[3] - p[0]).abs() / 6.0;
            next += 1;
        }
        let r = manifold::check(t, complex, &interior);
        rows.push(SpectrumRow {
            alpha,
            valid: criterion.accepts(&r),
            interior_cells,
            volume,
            counts: r.counts,
        });
        progress((k + 1) as f64 / values.len() as f64);
    }
    rows
}

/// The CSV header for [`SpectrumRow`]s.
pub const CSV_HEADER: &str = "alpha,valid,interior_cells,faces,boundary_points,open_edges,\
nonmanifold_edges,nonmanifold_vertices,uncovered_points,components,genus,volume";

impl SpectrumRow {
    /// The row as a CSV line (no newline); an undefined genus is empty.
    pub fn csv(&self) -> String {
        let c = &self.counts;
        format!(
            "{},{},{},{},{},{},{},{},{},{},{},{}",
            self.alpha,
            self.valid,
            self.interior_cells,
            c.faces,
            c.vertices,
            c.open_edges,
            c.nonmanifold_edges,
            c.nonmanifold_vertices,
            c.uncovered_points,
            c.components,
            c.genus.map_or_else(String::new, |g| g.to_string()),
            self.volume
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::classification::Radii;
    use crate::triangulation::fixtures::two_tets;

    #[test]
    fn samples_are_spectrum_values_and_the_curve_matches_fixed_evaluations() {
        let t = two_tets([1.0, 4.0]);
        let k = Complex::new(&t);
        let radii = Radii::new(&t);
        let values = sample_values(&radii, 5, &[2.0]);
        assert_eq!(values, vec![1.0, 2.0]);
        let points = vec![
            DVec3::new(0.0, 0.0, -1.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(-1.0, -1.0, 0.0),
            DVec3::new(0.0, 0.0, 1.0),
        ];
        let rows = curve(
            &t,
            &k,
            &radii,
            &points,
            &values,
            Criterion::default(),
            &mut |_| {},
        );
        assert_eq!(rows.len(), 2);
        assert!(
            !rows[0].valid && rows[0].counts.uncovered_points == 1 && rows[0].counts.faces == 4
        );
        assert!(rows[1].valid && rows[1].counts.faces == 6 && rows[1].counts.components == 1);
        assert!(rows[1].volume > rows[0].volume);
        for (row, &alpha) in rows.iter().zip(&values) {
            let f = super::super::fixed(&t, &k, &radii, alpha, Criterion::default());
            assert_eq!(row.valid, f.valid);
            assert_eq!(row.counts.faces, f.report.faces);
        }
        assert_eq!(
            rows[1].csv().split(',').count(),
            CSV_HEADER.split(',').count()
        );
    }
}
