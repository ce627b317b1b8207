//! Statistical outlier removal: a point whose mean distance to its `k` nearest neighbours
//! exceeds the mean of that distance over all points by `sigmas` standard deviations is an
//! outlier. The neighbours come from a k-d tree (`kiddo`).
#![warn(missing_docs)]

use std::num::NonZero;

use glam::DVec3;
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rayon::prelude::*;

/// The neighbours of the default removal.
pub const DEFAULT_K: usize = 8;
/// The standard deviations of the default removal.
pub const DEFAULT_SIGMAS: f64 = 3.0;

/// Statistical outlier removal's two settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Outliers {
    /// Neighbours per point (the point itself not counted).
    pub k: usize,
    /// How many standard deviations above the mean a point's mean neighbour distance must be.
    pub sigmas: f64,
}

impl Default for Outliers {
    fn default() -> Self {
        Outliers {
            k: DEFAULT_K,
            sigmas: DEFAULT_SIGMAS,
        }
    }
}

impl Outliers {
    /// The outliers among `points[i]` for `i` in `among` (ascending input indices), as input
    /// indices, ascending. Duplicate points are neighbours at distance zero. Fewer than `k + 1`
    /// points: none.
    pub fn find(&self, points: &[DVec3], among: &[u32]) -> Vec<u32> {
        let Some(k) = NonZero::new(self.k + 1) else {
            return Vec::new();
        };
        if among.len() < k.get() {
            return Vec::new();
        }
        // Relative to one of the points, so that georeferenced coordinates keep their digits.
        let origin = points[among[0] as usize];
        let local: Vec<[f64; 3]> = among
            .iter()
            .map(|&i| (points[i as usize] - origin).to_array())
            .collect();
        let Ok(tree) = ImmutableKdTree::<f64, 3>::new_from_slice(&local) else {
            return Vec::new();
        };
        let mean_distance: Vec<f64> = local
            .par_iter()
            .map(|q| {
                let near = tree
                    .query(q)
                    .nearest_n::<SquaredEuclidean<f64>>(k)
                    .execute();
                // The nearest is the point itself (or a duplicate of it: distance zero either way).
                let sum: f64 = near.iter().skip(1).map(|n| n.distance.sqrt()).sum();
                sum / self.k as f64
            })
            .collect();
        let n = mean_distance.len() as f64;
        let mean = mean_distance.iter().sum::<f64>() / n;
        let var = mean_distance
            .iter()
            .map(|d| (d - mean).powi(2))
            .sum::<f64>()
            / n;
        let limit = mean + self.sigmas * var.sqrt();
        among
            .iter()
            .zip(&mean_distance)
            .filter(|(_, &d)| d > limit)
            .map(|(&i, _)| i)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_far_point_is_an_outlier_and_a_regular_grid_has_none() {
        let mut points: Vec<DVec3> = (0..1000)
            .map(|i| DVec3::new((i % 10) as f64, (i / 10 % 10) as f64, (i / 100) as f64) * 0.1)
            .collect();
        let all: Vec<u32> = (0..points.len() as u32).collect();
        // On a grid only its corners stand out (their neighbours are farther than inside).
        let grid = Outliers::default().find(&points, &all);
        assert!(grid.len() <= 8, "{grid:?}");
        points.push(DVec3::new(50.0, 0.0, 0.0));
        let all: Vec<u32> = (0..points.len() as u32).collect();
        // The far point raises the mean and the deviation: it alone is out.
        assert_eq!(Outliers::default().find(&points, &all), vec![1000]);
        // Only the points asked about are looked at.
        assert_eq!(Outliers::default().find(&points, &all[..1000]), grid);
    }
}
