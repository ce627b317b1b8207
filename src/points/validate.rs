//! Validation at the door: what every reader's points must satisfy before anything is built on
//! them.
//!
//! - Every coordinate is finite.
//! - Every coordinate is `0` or has a magnitude in [`MIN_COORDINATE`, `MAX_COORDINATE`], where
//!   the exact predicates are exact ([`super::range`] says why).
//! - There are at least four distinct points, and they span 3D space: not all on one line or one
//!   plane. This is decided exactly (the `robust` predicates, within the range above), so it agrees
//!   with the triangulation's own view, and in one pass that stops at the first four points spanning
//!   a tetrahedron: on a real scan that is the first few points, and a million copies of one point
//!   are rejected in one linear scan.

use std::path::Path;

use glam::DVec3;
use robust::{Coord, Coord3D};

use super::error::ReadError;
use super::range::{MAX_COORDINATE, MIN_COORDINATE};

/// What is wrong with one coordinate, if anything.
pub(crate) fn coordinate_problem(p: DVec3) -> Option<(f64, CoordinateProblem)> {
    for v in p.to_array() {
        if !v.is_finite() {
            return Some((v, CoordinateProblem::NonFinite));
        }
        let m = v.abs();
        if m > MAX_COORDINATE {
            return Some((v, CoordinateProblem::TooLarge));
        }
        if m != 0.0 && m < MIN_COORDINATE {
            return Some((v, CoordinateProblem::TooSmall));
        }
    }
    None
}

/// Why a coordinate is refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum CoordinateProblem {
    NonFinite,
    TooLarge,
    TooSmall,
}

/// The error for point `index` (on `line`, when the reader knows it) with a bad coordinate.
pub(crate) fn coordinate_error(
    path: &Path,
    index: usize,
    line: Option<usize>,
    point: DVec3,
    value: f64,
    problem: CoordinateProblem,
) -> ReadError {
    let path = path.to_path_buf();
    match problem {
        CoordinateProblem::NonFinite => ReadError::NonFinite {
            path,
            index,
            line,
            point,
        },
        CoordinateProblem::TooLarge | CoordinateProblem::TooSmall => ReadError::OutOfRange {
            path,
            index,
            line,
            point,
            value,
        },
    }
}

/// Checks a whole cloud: not empty, every coordinate in range, four distinct points spanning 3D.
pub(crate) fn validate(path: &Path, points: &[DVec3]) -> Result<(), ReadError> {
    validate_coordinates(path, points)?;
    check_spans_3d(path, points)
}

/// Checks every point: not empty, every coordinate in range.
pub(crate) fn validate_coordinates(path: &Path, points: &[DVec3]) -> Result<(), ReadError> {
    if points.is_empty() {
        return Err(ReadError::NoPoints {
            path: path.to_path_buf(),
        });
    }
    for (index, &p) in points.iter().enumerate() {
        if let Some((value, problem)) = coordinate_problem(p) {
            return Err(coordinate_error(path, index, None, p, value, problem));
        }
    }
    Ok(())
}

fn c2(a: f64, b: f64) -> Coord<f64> {
    Coord { x: a, y: b }
}

fn c3(p: DVec3) -> Coord3D<f64> {
    Coord3D {
        x: p.x,
        y: p.y,
        z: p.z,
    }
}

/// Whether `a`, `b`, `c` lie on one line, exactly: all three coordinate projections of the triangle
/// have zero signed area (they are the components of the cross product `(b - a) x (c - a)`).
fn collinear(a: DVec3, b: DVec3, c: DVec3) -> bool {
    robust::orient2d(c2(a.x, a.y), c2(b.x, b.y), c2(c.x, c.y)) == 0.0
        && robust::orient2d(c2(a.y, a.z), c2(b.y, b.z), c2(c.y, c.z)) == 0.0
        && robust::orient2d(c2(a.z, a.x), c2(b.z, b.x), c2(c.z, c.x)) == 0.0
}

/// Whether `d` lies on the plane through `a`, `b`, `c`, exactly.
fn coplanar(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> bool {
    robust::orient3d(c3(a), c3(b), c3(c), c3(d)) == 0.0
}

/// The number of distinct points, counted up to `limit`.
fn distinct_up_to(points: &[DVec3], limit: usize) -> usize {
    let mut seen: Vec<DVec3> = Vec::with_capacity(limit);
    for &p in points {
        // `==` on finite values: -0.0 and 0.0 are one point, as for the triangulation.
        if !seen.contains(&p) {
            seen.push(p);
            if seen.len() == limit {
                break;
            }
        }
    }
    seen.len()
}

/// Finds four points spanning a tetrahedron, or says why there are none.
fn check_spans_3d(path: &Path, points: &[DVec3]) -> Result<(), ReadError> {
    let too_few = || {
        let distinct = distinct_up_to(points, 4);
        (distinct < 4).then(|| ReadError::TooFewDistinct {
            path: path.to_path_buf(),
            points: points.len(),
            distinct,
        })
    };
    let degenerate = |dimension: u8, spanning: Vec<usize>| {
        too_few().unwrap_or_else(|| ReadError::Degenerate {
            path: path.to_path_buf(),
            points: points.len(),
            dimension,
            spanning,
        })
    };
    let a = points[0];
    let Some(i) = points.iter().position(|&p| p != a) else {
        return Err(degenerate(0, vec![0]));
    };
    let b = points[i];
    let Some(j) = points[i + 1..]
        .iter()
        .position(|&p| !collinear(a, b, p))
        .map(|k| k + i + 1)
    else {
        return Err(degenerate(1, vec![0, i]));
    };
    let c = points[j];
    if !points[j + 1..].iter().any(|&p| !coplanar(a, b, c, p)) {
        return Err(degenerate(2, vec![0, i, j]));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> DVec3 {
        DVec3::new(x, y, z)
    }

    fn check(points: &[DVec3]) -> Result<(), ReadError> {
        validate(Path::new("t.xyz"), points)
    }

    #[test]
    fn a_tetrahedron_passes_and_its_degenerate_relatives_do_not() {
        let tet = [v(0., 0., 0.), v(1., 0., 0.), v(0., 1., 0.), v(0., 0., 1.)];
        assert!(check(&tet).is_ok());
        let err = check(&[tet[0]; 1000]).unwrap_err();
        assert!(
            matches!(
                err,
                ReadError::TooFewDistinct {
                    points: 1000,
                    distinct: 1,
                    ..
                }
            ),
            "{err:?}"
        );
        let err = check(&[tet[0], tet[1], tet[2], tet[1], tet[0]]).unwrap_err();
        assert!(
            matches!(err, ReadError::TooFewDistinct { distinct: 3, .. }),
            "{err:?}"
        );
        // Collinear, with a duplicate first: the line is named by points 0 and 2.
        let line: Vec<DVec3> = [0., 0., 1., 2., 3., 4.]
            .iter()
            .map(|&t| v(1. + t, 2. + 2. * t, -t))
            .collect();
        let err = check(&line).unwrap_err();
        assert!(
            matches!(err, ReadError::Degenerate { dimension: 1, ref spanning, .. } if spanning == &[0, 2]),
            "{err:?}"
        );
        assert!(err.to_string().contains("collinear"), "{err}");
        // A tilted plane whose points are exactly on it.
        let plane: Vec<DVec3> = (0..50)
            .map(|k| {
                let (s, t) = (f64::from(k % 7), f64::from(k / 7));
                v(s, t, 3.0 * s - 2.0 * t + 0.5)
            })
            .collect();
        let err = check(&plane).unwrap_err();
        assert!(
            matches!(
                err,
                ReadError::Degenerate {
                    dimension: 2,
                    points: 50,
                    ..
                }
            ),
            "{err:?}"
        );
        assert!(err.to_string().contains("coplanar"), "{err}");
        // One point off the plane, last, makes it 3D.
        let mut lifted = plane.clone();
        lifted.push(v(0., 0., 1.));
        assert!(check(&lifted).is_ok());
    }

    #[test]
    fn a_plane_an_ulp_off_is_three_dimensional() {
        // Exactness: a point one ulp off the plane z = 1 is off it.
        let mut points = vec![v(0., 0., 1.), v(1., 0., 1.), v(0., 1., 1.), v(1., 1., 1.)];
        assert!(matches!(
            check(&points),
            Err(ReadError::Degenerate { dimension: 2, .. })
        ));
        points[3].z = f64::from_bits(1f64.to_bits() + 1);
        assert!(check(&points).is_ok());
    }

    #[test]
    fn the_coordinate_range_is_enforced() {
        let ok = [v(0., 0., 0.), v(1., 0., 0.), v(0., 1., 0.), v(0., 0., 1.)];
        for (bad, is_range) in [
            (1e31, true),
            (-2e30, true),
            (1e-31, true),
            (-5e-324, true),
            (f64::NAN, false),
            (f64::NEG_INFINITY, false),
        ] {
            let mut points = ok.to_vec();
            points.push(v(0.5, bad, 0.5));
            let err = check(&points).unwrap_err();
            if is_range {
                assert!(
                    matches!(
                        err,
                        ReadError::OutOfRange {
                            index: 4,
                            line: None,
                            ..
                        }
                    ),
                    "{bad}: {err:?}"
                );
            } else {
                assert!(
                    matches!(err, ReadError::NonFinite { index: 4, .. }),
                    "{bad}: {err:?}"
                );
            }
        }
        let mut edge = ok.to_vec();
        edge.push(v(MAX_COORDINATE, -MAX_COORDINATE, MIN_COORDINATE));
        edge.push(v(-MIN_COORDINATE, 0.0, -0.0));
        assert!(check(&edge).is_ok());
    }

    #[test]
    fn a_million_copies_of_one_point_are_refused_quickly() {
        let points = vec![v(5e5, 5e6, 12.5); 1_000_000];
        let start = std::time::Instant::now();
        let err = check(&points).unwrap_err();
        assert!(
            matches!(err, ReadError::TooFewDistinct { distinct: 1, .. }),
            "{err:?}"
        );
        // A linear scan: well under a second even in a debug build.
        assert!(start.elapsed().as_secs_f64() < 2.0, "{:?}", start.elapsed());
    }
}
