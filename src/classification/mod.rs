//! Circumradii, the alpha interval `[A, B]`, the alpha spectrum, and the interior/exterior
//! classification of cells at a given alpha.
//!
//! Everything is in the radius domain: a cell's radius is `R(T) = sqrt(R²(T))` of the backend's
//! squared circumradius, and a cell is interior at `alpha` iff `R(T) <= alpha` (ties inside, as in
//! CGAL). The spectrum is the sorted list of distinct `R(T)`; passing a spectrum value back as
//! `--alpha` reproduces the same classification bit for bit.

use glam::DVec3;
use rayon::prelude::*;

use crate::triangulation::{Triangulation, NO_CELL};

/// The paper's factors: `A = 0.9 r_min`, `B = 1.1 r_max`.
pub const INTERVAL_LOWER_FACTOR: f64 = 0.9;
/// See [`INTERVAL_LOWER_FACTOR`].
pub const INTERVAL_UPPER_FACTOR: f64 = 1.1;

/// The cells' circumradii and the derived spectrum.
#[derive(Debug, Clone)]
pub struct Radii {
    /// `R(T)` for every finite cell.
    pub cell: Vec<f64>,
}

impl Radii {
    /// The radii from the backend's squared circumradii.
    pub fn new(t: &Triangulation) -> Radii {
        Radii {
            cell: t.sq_circumradius.par_iter().map(|&s| s.sqrt()).collect(),
        }
    }

    /// The sorted distinct cell radii: the values of alpha at which the alpha shape changes.
    pub fn spectrum(&self) -> Vec<f64> {
        let mut s: Vec<f64> = self.cell.iter().copied().filter(|r| !r.is_nan()).collect();
        s.sort_unstable_by(f64::total_cmp);
        s.dedup();
        s
    }

    /// The cell ids sorted by radius (ascending, ties by id): the order in which cells turn
    /// interior as alpha grows.
    pub fn order(&self) -> Vec<u32> {
        let mut order: Vec<u32> = (0..self.cell.len() as u32).collect();
        self.sort_by_radius(&mut order);
        order
    }

    /// The ids of the cells with `R(T) > alpha`, in [`Radii::order`]'s order.
    pub fn order_above(&self, alpha: f64) -> Vec<u32> {
        let mut order: Vec<u32> = (0..self.cell.len() as u32)
            .filter(|&c| {
                let r = self.cell[c as usize];
                r > alpha || r.is_nan()
            })
            .collect();
        self.sort_by_radius(&mut order);
        order
    }

    fn sort_by_radius(&self, order: &mut [u32]) {
        order.par_sort_unstable_by(|&a, &b| {
            self.cell[a as usize]
                .total_cmp(&self.cell[b as usize])
                .then(a.cmp(&b))
        });
    }

    /// Interior flags at `alpha`: `R(T) <= alpha`.
    pub fn classify(&self, alpha: f64) -> Vec<bool> {
        self.cell.par_iter().map(|&r| r <= alpha).collect()
    }

    /// A squared alpha that separates the cells interior at `alpha` from the others: midway
    /// between the largest squared radius inside and the smallest outside. CGAL's
    /// `Alpha_shape_3`, which compares squared radii that it computes itself (from its own vertex
    /// order, so possibly an ulp away from ours), gives the same interior set there.
    pub fn squared_alpha_for(&self, t: &Triangulation, alpha: f64) -> f64 {
        let (inside, outside) = self
            .cell
            .par_iter()
            .zip(&t.sq_circumradius)
            .fold(
                || (0.0f64, f64::INFINITY),
                |(i, o), (&r, &s)| {
                    if r <= alpha {
                        (i.max(s), o)
                    } else {
                        (i, o.min(s))
                    }
                },
            )
            .reduce(|| (0.0, f64::INFINITY), |a, b| (a.0.max(b.0), a.1.min(b.1)));
        if outside.is_finite() {
            inside + (outside - inside) / 2.0
        } else {
            inside
        }
    }
}

/// The paper's interval of meaningful alpha values.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Interval {
    /// Smallest radius over all cell circumspheres and face circumcircles.
    pub r_min: f64,
    /// Largest radius over all cell circumspheres and face circumcircles.
    pub r_max: f64,
    /// `0.9 r_min`.
    pub a: f64,
    /// `1.1 r_max`.
    pub b: f64,
}

impl Interval {
    /// The interval over the cells' radii and the circumradii of all their faces.
    ///
    /// A face's circumcircle is a section of each incident cell's circumsphere, so `r(F) <= R(T)`:
    /// `r_max` is always a cell radius, while `r_min` is a face radius. Non-finite radii (cells
    /// flat to within rounding) are left out.
    pub fn new(t: &Triangulation, points: &[DVec3], radii: &Radii) -> Interval {
        let mut r_min = f64::INFINITY;
        let mut r_max: f64 = 0.0;
        // A cell so flat that its circumradius overflows (the kernel returns +inf) is interior at
        // no finite alpha; it would make B infinite, so the interval spans the finite radii.
        for &r in radii.cell.iter().filter(|r| r.is_finite()) {
            r_min = r_min.min(r);
            r_max = r_max.max(r);
        }
        // Every facet once: from its lower-id cell, or from its only cell on the hull.
        let (f_min, f_max) = (0..t.num_cells())
            .into_par_iter()
            .flat_map_iter(|c| {
                (0..4).filter_map(move |i| {
                    let n = t.neighbors[c][i];
                    (n == NO_CELL || (c as u32) < n).then(|| {
                        let [a, b, d] =
                            crate::triangulation::complex::outward_facet(&t.cells[c], i);
                        triangle_circumradius(
                            t.position(points, a),
                            t.position(points, b),
                            t.position(points, d),
                        )
                    })
                })
            })
            .filter(|r| r.is_finite())
            .fold(
                || (f64::INFINITY, 0.0f64),
                |(lo, hi), r| (lo.min(r), hi.max(r)),
            )
            .reduce(
                || (f64::INFINITY, 0.0f64),
                |a, b| (a.0.min(b.0), a.1.max(b.1)),
            );
        r_min = r_min.min(f_min);
        r_max = r_max.max(f_max);
        Interval {
            r_min,
            r_max,
            a: INTERVAL_LOWER_FACTOR * r_min,
            b: INTERVAL_UPPER_FACTOR * r_max,
        }
    }
}

/// Circumradius of triangle `abc`: `|ab| |bc| |ca| / (4 area)`.
pub fn triangle_circumradius(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let (u, v) = (b - a, c - a);
    let w = c - b;
    let twice_area = u.cross(v).length();
    if twice_area == 0.0 {
        return f64::INFINITY;
    }
    u.length() * v.length() * w.length() / (2.0 * twice_area)
}

/// Whether the cell across facet `i` of cell `c` is interior (the infinite side never is).
#[inline]
pub fn neighbour_interior(t: &Triangulation, interior: &[bool], c: usize, i: usize) -> bool {
    let n = t.neighbors[c][i];
    n != NO_CELL && interior[n as usize]
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn equilateral_triangle_circumradius() {
        let s = 2.0;
        let a = DVec3::ZERO;
        let b = DVec3::new(s, 0.0, 0.0);
        let c = DVec3::new(s / 2.0, s * 3f64.sqrt() / 2.0, 0.0);
        assert_relative_eq!(
            triangle_circumradius(a, b, c),
            s / 3f64.sqrt(),
            epsilon = 1e-12
        );
        // right triangle: hypotenuse / 2
        let r = triangle_circumradius(a, DVec3::new(3.0, 0.0, 0.0), DVec3::new(0.0, 4.0, 0.0));
        assert_relative_eq!(r, 2.5, epsilon = 1e-12);
        assert!(triangle_circumradius(a, a, b).is_infinite());
    }

    #[test]
    fn spectrum_is_sorted_distinct_and_classify_counts_ties_inside() {
        let radii = Radii {
            cell: vec![3.0, 1.0, 2.0, 1.0, 5.0],
        };
        assert_eq!(radii.spectrum(), vec![1.0, 2.0, 3.0, 5.0]);
        assert_eq!(radii.order(), vec![1, 3, 2, 0, 4]);
        assert_eq!(radii.classify(2.0), vec![false, true, true, true, false]);
        assert_eq!(radii.classify(0.5), vec![false; 5]);
    }
}
