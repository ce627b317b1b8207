//! Analytic cases with known answers: a sphere, two far clusters, lattices.
#![cfg(feature = "cgal")]

mod common;

use std::f64::consts::PI;

use glam::DVec3;

use crownshape::alpha_search::Criterion;
use crownshape::pipeline::{prepare, Search};
use crownshape::triangulation::Backend;

use common::clouds::sphere;

#[test]
fn points_on_a_sphere_give_one_genus_zero_ball() {
    let mut last_ratio = 0.0;
    for n in [500, 4000] {
        let points = sphere(n, DVec3::new(3.0, -2.0, 7.0), 2.0);
        let prepared = prepare(&points, Backend::Cgal).unwrap();
        let crown = prepared
            .crown(Search::Exact, Criterion::default(), &mut |_| {})
            .unwrap();
        let r = &crown.found.report;
        assert!(crown.found.valid, "{r:?}");
        assert_eq!(r.components, 1);
        assert_eq!(r.genus, Some(0));
        assert_eq!(crown.vertex_points.len(), n, "every point on the surface");
        let ratio = crown.volume / (4.0 / 3.0 * PI * 8.0);
        assert!(ratio < 1.0 && ratio > last_ratio, "n {n}: ratio {ratio}");
        last_ratio = ratio;
    }
    assert!(last_ratio > 0.995, "{last_ratio}");
}

#[test]
fn two_far_clusters_are_two_components_at_small_alpha() {
    let mut points = sphere(800, DVec3::ZERO, 1.0);
    points.extend(sphere(800, DVec3::new(20.0, 0.0, 0.0), 1.0));
    let prepared = prepare(&points, Backend::Cgal).unwrap();
    let small = prepared
        .crown(Search::Fixed(1.5), Criterion::default(), &mut |_| {})
        .unwrap();
    assert!(small.found.valid, "{:?}", small.found.report);
    assert_eq!(small.found.report.components, 2);
    assert_eq!(small.found.report.genus, Some(0));

    let exact = prepared
        .crown(Search::Exact, Criterion::default(), &mut |_| {})
        .unwrap();
    assert_eq!(exact.found.report.components, 2);
    assert!(exact.found.alpha <= 1.5);

    let single = Criterion {
        single_component: true,
    };
    let joined = prepared.crown(Search::Exact, single, &mut |_| {}).unwrap();
    assert_eq!(joined.found.report.components, 1);
    assert!(joined.found.alpha > 5.0, "{}", joined.found.alpha);
}

fn lattice(nx: i32, ny: i32, nz: i32, keep: impl Fn(i32, i32, i32) -> bool) -> Vec<DVec3> {
    let mut p = Vec::new();
    for x in 0..nx {
        for y in 0..ny {
            for z in 0..nz {
                if keep(x, y, z) {
                    p.push(DVec3::new(x as f64, y as f64, z as f64));
                }
            }
        }
    }
    p
}

#[test]
fn a_cubic_lattice_is_a_box() {
    let points = lattice(6, 6, 6, |_, _, _| true);
    let prepared = prepare(&points, Backend::Cgal).unwrap();
    let crown = prepared
        .crown(Search::Exact, Criterion::default(), &mut |_| {})
        .unwrap();
    let r = &crown.found.report;
    assert!(crown.found.valid, "{r:?}");
    assert_eq!(r.genus, Some(0));
    assert!((crown.volume - 125.0).abs() < 1e-9, "{}", crown.volume);
    assert!((crown.area - 150.0).abs() < 1e-9, "{}", crown.area);
}

#[test]
fn a_lattice_slab_with_a_hole_is_a_genus_one_ring() {
    let points = lattice(8, 8, 3, |x, y, _| {
        !((3..=4).contains(&x) && (3..=4).contains(&y))
    });
    let prepared = prepare(&points, Backend::Cgal).unwrap();
    let crown = prepared
        .crown(Search::Fixed(0.9), Criterion::default(), &mut |_| {})
        .unwrap();
    let r = &crown.found.report;
    assert!(crown.found.valid, "{r:?}");
    assert_eq!(r.components, 1);
    assert_eq!(r.genus, Some(1));
    // 7 x 7 x 2, minus the 3 x 3 x 2 column of cubes that lost a corner, plus the half cube
    // (a prism of six lattice points on the cube's circumsphere) left at each of its 4 corners.
    assert!(
        (crown.volume - (98.0 - 18.0 + 4.0 * 0.5 * 2.0)).abs() < 1e-9,
        "{}",
        crown.volume
    );
}
