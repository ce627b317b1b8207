//! The local method against its targets: on the four named scans its volume against CGAL's own
//! `find_optimal_alpha(1)` solid (at most 1.05 on the leaf-on trees, 1.20 on the leafless ones),
//! its stability under +-0.5 mm jitter (volume moves less than 1%), and on seeded synthetic
//! clouds of many kinds a valid crown every time. (Validity on every shared scan is in
//! `real_scans.rs`, beside the global method's.)

mod common;

use common::clouds::{cloud, KINDS};
use common::crown_check::assert_valid_crown;
use crownshape::alpha_search::{Alpha0, LocalOptions};
use crownshape::pipeline::prepare;
use crownshape::triangulation::Backend;

#[cfg(feature = "cgal")]
mod scans {
    use super::*;
    use common::data::scan;
    use common::synthetic::SplitMix64;
    use crownshape::points::read_points;
    use crownshape::triangulation::alpha_shape_optimal_solid;
    use glam::DVec3;

    /// The four named scans with their volume bound: leaf-on 1.05, leafless 1.20.
    const TARGETS: [(&str, f64); 4] = [
        ("rtls_pc_tree_leafon.txt", 1.05),
        ("adtree_lille_2.xyz", 1.05),
        ("treegraph_wood38m_leafoff.txt", 1.20),
        ("archi_tree1_leafoff.las", 1.20),
    ];

    #[test]
    fn volume_against_cgal_optimal_solid() {
        for (name, bound) in TARGETS {
            let Some(path) = scan(name) else { return };
            let cloud = read_points(&path).unwrap();
            let prepared = prepare(&cloud.points, Backend::Cgal).unwrap();
            let local = prepared.local(LocalOptions::default());
            assert!(local.crown.found.valid, "{name}");
            let cgal = alpha_shape_optimal_solid(&prepared.recentred.points).unwrap();
            let ratio = local.crown.volume / cgal.volume;
            eprintln!(
                "{name}: local volume {:.3}, CGAL optimal solid {:.3} (alpha {:.4}, {} cells): \
                 ratio {ratio:.3}",
                local.crown.volume,
                cgal.volume,
                cgal.sq_alpha.sqrt(),
                cgal.interior_cells
            );
            assert!(cgal.volume > 0.0, "{name}");
            assert!(ratio <= bound, "{name}: ratio {ratio} above {bound}");
        }
    }

    fn jittered(points: &[DVec3], seed: u64) -> Vec<DVec3> {
        let mut rng = SplitMix64(seed);
        let mut j = || rng.range(-0.0005, 0.0005);
        points
            .iter()
            .map(|p| *p + DVec3::new(j(), j(), j()))
            .collect()
    }

    #[test]
    fn jitter_of_half_a_millimetre_moves_the_volume_less_than_one_percent() {
        for (name, _) in TARGETS {
            let Some(path) = scan(name) else { return };
            let cloud = read_points(&path).unwrap();
            let volume = |points: &[DVec3]| {
                let prepared = prepare(points, Backend::Cgal).unwrap();
                let local = prepared.local(LocalOptions::default());
                assert!(local.crown.found.valid, "{name}");
                local.crown.volume
            };
            let base = volume(&cloud.points);
            for seed in 1..=5 {
                let v = volume(&jittered(&cloud.points, seed));
                let change = (v - base).abs() / base;
                eprintln!("{name}: seed {seed}: volume {v:.3} against {base:.3}, {change:.4}");
                assert!(
                    change < 0.01,
                    "{name}: seed {seed} moved the volume by {change}"
                );
            }
        }
    }
}

#[test]
fn local_crown_is_valid_on_seeded_synthetic_clouds() {
    let backend = if cfg!(feature = "cgal") {
        Backend::Cgal
    } else {
        Backend::Rust
    };
    let mut cases = 0;
    for kind in 0..KINDS {
        for seed in 0..8u64 {
            let points = cloud(kind, 1000 * kind as u64 + seed);
            let Ok(prepared) = prepare(&points, backend) else {
                continue;
            };
            let spacing = crownshape::alpha_search::local::median_spacing(
                &prepared.triangulation,
                &prepared.complex,
                &prepared.recentred.points,
            );
            let base = LocalOptions::default();
            for options in [
                base,
                LocalOptions {
                    alpha0: Alpha0::Given(spacing),
                    ..base
                },
                LocalOptions {
                    alpha0: Alpha0::Given(2.0 * spacing),
                    keep_cavities: true,
                    shrink: false,
                    ..base
                },
                LocalOptions {
                    alpha0: Alpha0::Quantile(0.5),
                    shrink: false,
                    carve: true,
                    ..base
                },
                LocalOptions {
                    alpha0: Alpha0::Given(1.5 * spacing),
                    carve: true,
                    lookahead: 4,
                    ..base
                },
            ] {
                let local = prepared.local(options);
                let what = format!("kind {kind}, seed {seed}, {options:?}");
                assert_valid_crown(&what, &prepared, &local.crown, &points);
                if !options.keep_cavities {
                    // One outer surface per solid piece: no inner shells.
                    assert!(
                        local.crown.found.report.components
                            <= solid_pieces(&prepared, &local.crown.found.interior),
                        "{what}"
                    );
                }
                cases += 1;
            }
        }
    }
    assert!(cases >= 190, "only {cases} cases ran");
}

/// Connected pieces of the solid (interior cells joined through facets).
fn solid_pieces(prepared: &crownshape::pipeline::Prepared, interior: &[bool]) -> usize {
    let t = &prepared.triangulation;
    let mut seen = vec![false; t.num_cells()];
    let mut pieces = 0;
    for start in 0..t.num_cells() {
        if !interior[start] || seen[start] {
            continue;
        }
        pieces += 1;
        seen[start] = true;
        let mut stack = vec![start];
        while let Some(c) = stack.pop() {
            for &n in &t.neighbors[c] {
                let n = n as usize;
                if n < t.num_cells() && interior[n] && !seen[n] {
                    seen[n] = true;
                    stack.push(n);
                }
            }
        }
    }
    pieces
}
