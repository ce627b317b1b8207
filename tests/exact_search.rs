//! The exact search against brute force: on seeded synthetic clouds, the answer of the incremental
//! sweep (from the covering alpha and from nothing) is the first spectrum value at which the full
//! manifold test of a fresh classification meets the criterion.

mod common;

use common::clouds::{cloud_of, KINDS};
use crownshape::alpha_search::{exact_from, fixed, Criterion, Start};
use crownshape::pipeline::{prepare, Prepared};
use crownshape::triangulation::Backend;

fn backend() -> Backend {
    if cfg!(feature = "cgal") {
        Backend::Cgal
    } else {
        Backend::Rust
    }
}

/// The first spectrum value whose classification meets `criterion`, each tested from scratch.
fn brute_force(p: &Prepared, criterion: Criterion) -> Option<f64> {
    let (t, k, r) = (&p.triangulation, &p.complex, &p.radii);
    r.spectrum()
        .into_iter()
        .find(|&alpha| fixed(t, k, r, alpha, criterion).valid)
}

#[test]
fn the_sweep_finds_the_first_valid_spectrum_value() {
    let mut compared = 0;
    let mut differ_from_covering = 0;
    for kind in 0..KINDS {
        for seed in 0..8u64 {
            let points = cloud_of(kind, 7000 + 100 * kind as u64 + seed, 40, 240);
            let Ok(p) = prepare(&points, backend()) else {
                continue;
            };
            for single_component in [false, true] {
                let criterion = Criterion { single_component };
                let expected = brute_force(&p, criterion);
                for start in [Start::Covering, Start::Empty] {
                    let what = format!("kind {kind}, seed {seed}, {criterion:?}, {start:?}");
                    let found = exact_from(
                        &p.triangulation,
                        &p.complex,
                        &p.radii,
                        p.interval(),
                        criterion,
                        start,
                        &mut |_| {},
                    );
                    match (expected, found) {
                        (Some(alpha), Ok(found)) => {
                            assert_eq!(found.alpha, alpha, "{what}");
                            assert!(found.valid, "{what}");
                            let again =
                                fixed(&p.triangulation, &p.complex, &p.radii, alpha, criterion);
                            assert!(again.interior == found.interior, "{what}");
                            assert_eq!(again.report, found.report, "{what}");
                            let covering =
                                crownshape::alpha_search::covering_alpha(&p.complex, &p.radii);
                            differ_from_covering += usize::from(alpha > covering);
                        }
                        (None, Err(_)) => {}
                        (expected, found) => panic!(
                            "{what}: brute force {expected:?}, sweep {:?}",
                            found.map(|f| f.alpha)
                        ),
                    }
                    compared += 1;
                }
            }
        }
    }
    assert!(compared >= 140, "only {compared} comparisons");
    // The sweep had to pass over invalid candidates in most cases, not just take its start.
    assert!(
        differ_from_covering >= compared / 4,
        "{differ_from_covering} of {compared}"
    );
}
