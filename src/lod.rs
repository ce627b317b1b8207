//! Levels of detail: crowns of one tree from tight to coarse, every one a closed 2-manifold
//! enclosing every point, for viewers and engines that swap models by distance. The tightest is
//! the local method at its `alpha0`; the next ones are the local method at an `alpha0` growing
//! geometrically toward the global alpha; the coarsest is the global crown. One triangulation
//! serves them all.

use glam::DVec3;

use crate::alpha_search::{Alpha0, Criterion, LocalOptions};
use crate::crown::{run_planned, Input};
use crate::error::Error;
use crate::params::{Method, Params};
use crate::pipeline::Search;
use crate::points::Cloud;
use crate::Crown;

/// The most levels [`reconstruct_lod`] makes.
pub const MAX_LEVELS: usize = 8;

/// `levels` crowns of `cloud` (2 to [`MAX_LEVELS`]), tightest first, the last the global crown
/// (exact search, the default criterion). The local levels take their options from
/// `params.method` where it is the local method (its `alpha0` sets the tightest level), else the
/// defaults; every other parameter applies to all levels.
///
/// ```
/// # fn main() -> Result<(), crownshape::Error> {
/// let cloud = crownshape::read_points("data/sample_tree.xyz")?;
/// let levels = crownshape::reconstruct_lod(cloud, &crownshape::Params::default(), 3)?;
/// assert_eq!(levels.len(), 3);
/// assert!(levels.iter().all(|c| c.is_valid()));
/// assert!(levels[0].volume() <= levels[2].volume());
/// # Ok(())
/// # }
/// ```
///
/// # Errors
/// As [`crate::reconstruct`]; [`Error::NoValidAlpha`] when the global crown has no valid alpha.
///
/// # Panics
/// If `levels` is not within 2 to [`MAX_LEVELS`].
pub fn reconstruct_lod(cloud: Cloud, params: &Params, levels: usize) -> Result<Vec<Crown>, Error> {
    let held = cloud.held_bytes;
    lod(Input::owned(cloud), held, params, levels)
}

/// [`reconstruct_lod`] on any points.
///
/// # Errors
/// As [`reconstruct_lod`].
///
/// # Panics
/// As [`reconstruct_lod`].
pub fn reconstruct_lod_points(
    points: &[DVec3],
    params: &Params,
    levels: usize,
) -> Result<Vec<Crown>, Error> {
    lod(Input::borrowed(points), 0, params, levels)
}

fn lod(input: Input<'_>, held: u64, params: &Params, levels: usize) -> Result<Vec<Crown>, Error> {
    assert!(
        (2..=MAX_LEVELS).contains(&levels),
        "levels of detail: 2 to {MAX_LEVELS}, not {levels}"
    );
    let options = match params.method {
        Method::Local { options, .. } => options,
        Method::Global { .. } => LocalOptions::default(),
    };
    let local = |alpha0: Alpha0| Method::Local {
        options: LocalOptions { alpha0, ..options },
        compare_global: false,
    };
    // Made in this order: the global crown (its alpha bounds the others), the tightest, then
    // the levels between.
    let mut plan = |made: &[Crown]| -> Option<Method> {
        match made.len() {
            0 => Some(Method::Global {
                search: Search::Exact,
                criterion: Criterion::default(),
            }),
            1 => Some(local(options.alpha0)),
            k if k < levels => {
                let (top, low) = (made[0].alpha(), made[1].alpha0()?);
                let t = (k - 1) as f64 / (levels - 1) as f64;
                Some(local(Alpha0::Given(low * (top / low).powf(t))))
            }
            _ => None,
        }
    };
    let mut crowns = run_planned(input, held, params, &mut plan)?;
    // Tight to coarse: the local levels, then the global crown.
    let global = crowns.remove(0);
    crowns.push(global);
    Ok(crowns)
}
