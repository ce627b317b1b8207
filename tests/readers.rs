//! The readers on the real scans of the shared data folder: point counts, exact recentring, and
//! read times (printed; run with `--release -- --nocapture` for meaningful numbers).
//!
//! The folder is `$CROWNSHAPE_DATA`, else `../shared/data` beside the crate. When it is missing the
//! tests print a notice and pass, unless `CROWNSHAPE_REQUIRE_DATA=1`, when they fail.

use std::path::Path;
use std::time::Instant;

use crownshape::points::{read_points, recentre, Cloud, Format};
use glam::DVec3;

mod common;

use common::data::data_dir;

/// Reads one scan, checks its point count and format, and prints the read time.
fn read_scan(name: &str, count: usize, format: Format) -> Option<Cloud> {
    let path = data_dir()?.join(name);
    assert!(path.is_file(), "missing scan {}", path.display());
    let start = Instant::now();
    let cloud = read_points(&path).unwrap_or_else(|e| panic!("{e:#}"));
    let elapsed = start.elapsed();
    let bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
    eprintln!(
        "read {name}: {} points, {:.1} ms ({:.0} MB/s, {:.2} M points/s)",
        cloud.points.len(),
        elapsed.as_secs_f64() * 1e3,
        bytes as f64 / 1e6 / elapsed.as_secs_f64(),
        cloud.points.len() as f64 / 1e6 / elapsed.as_secs_f64(),
    );
    assert_eq!(cloud.points.len(), count, "{name}");
    assert_eq!(cloud.format, format, "{name}");
    assert!(cloud.points.iter().all(|p| p.is_finite()), "{name}");
    Some(cloud)
}

/// `restore(recentred) == original` bit for bit, `shift + recentred == original` exactly (bit for
/// bit but for `-0.0`, which a zero shift turns into `0.0`), and `recentred == original - shift`
/// exactly (TwoSum's error term is zero).
fn assert_recentring_exact(name: &str, points: &[DVec3]) -> DVec3 {
    let r = recentre(points);
    assert_eq!(r.points.len(), points.len());
    let mut negative_zeros = 0;
    for (i, (o, p)) in points.iter().zip(&r.points).enumerate() {
        assert_eq!(
            r.restore(*p).to_array().map(f64::to_bits),
            o.to_array().map(f64::to_bits),
            "{name}: point {i}"
        );
        for axis in 0..3 {
            let (x, c, d) = (o[axis], r.shift[axis], p[axis]);
            assert_eq!(c + d, x, "{name}: point {i} axis {axis}: {x} - {c} = {d}");
            if x == 0.0 && x.is_sign_negative() {
                negative_zeros += 1;
            } else {
                assert_eq!(
                    (c + d).to_bits(),
                    x.to_bits(),
                    "{name}: point {i} axis {axis}"
                );
            }
            let bb = d - x;
            let err = (x - (d - bb)) + (-c - bb);
            assert_eq!(err, 0.0, "{name}: point {i} axis {axis}: inexact");
        }
    }
    eprintln!(
        "recentre {name}: shift {} ({negative_zeros} coordinates are -0.0)",
        r.shift
    );
    r.shift
}

/// An independent, simple parse of a whitespace-separated file without a header.
fn naive_text(path: &Path, skip: usize) -> Vec<DVec3> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .skip(skip)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l
                .split_whitespace()
                .take(3)
                .map(|f| f.parse().unwrap())
                .collect();
            DVec3::new(v[0], v[1], v[2])
        })
        .collect()
}

fn check_text(name: &str, count: usize, header_lines: usize) {
    let Some(cloud) = read_scan(name, count, Format::Text) else {
        return;
    };
    let path = data_dir().unwrap().join(name);
    let naive = naive_text(&path, header_lines);
    assert_eq!(naive.len(), cloud.points.len());
    for (i, (a, b)) in cloud.points.iter().zip(&naive).enumerate() {
        assert_eq!(
            a.to_array().map(f64::to_bits),
            b.to_array().map(f64::to_bits),
            "{name}: point {i}"
        );
    }
    assert_recentring_exact(name, &cloud.points);
}

fn check_las(name: &str, count: usize, format: Format) -> Option<DVec3> {
    let cloud = read_scan(name, count, format)?;
    Some(assert_recentring_exact(name, &cloud.points))
}

#[test]
fn rtls_pc_tree_leafon() {
    check_text("rtls_pc_tree_leafon.txt", 75_812, 1);
}

#[test]
fn treegraph_wood38m_leafoff() {
    check_text("treegraph_wood38m_leafoff.txt", 96_603, 0);
}

#[test]
fn adtree_lille_2() {
    check_text("adtree_lille_2.xyz", 28_993, 0);
}

#[test]
fn rtwig_coffeetree_leafoff() {
    check_text("rtwig_coffeetree_leafoff.txt", 14_667, 0);
}

#[test]
fn voxr_treecloud2013_sapling() {
    check_text("voxr_treecloud2013_sapling.xyz", 120_376, 0);
}

#[test]
fn archi_tree1_leafoff() {
    check_las("archi_tree1_leafoff.las", 20_198, Format::Las);
}

#[test]
fn pytlidar_palm1_leafon() {
    // Georeferenced (offsets ~1.18e6, 2.86e6): both horizontal axes must be shifted.
    if let Some(shift) = check_las("pytlidar_palm1_leafon.las", 90_239, Format::Las) {
        assert!(shift.x > 1e6 && shift.y > 2e6, "{shift}");
    }
}

#[test]
fn ams_ahn_121913_487434() {
    // Dutch national grid (~121,900, 487,400).
    if let Some(shift) = check_las("ams_ahn_121913_487434.las", 4_040, Format::Las) {
        assert!(shift.x > 1e5 && shift.y > 4e5, "{shift}");
    }
}

#[test]
fn treeiso_lpine_plot() {
    check_las("treeiso_lpine_plot.laz", 1_544_202, Format::Laz);
}

#[test]
fn treels_spruce_clip() {
    check_las("treels_spruce_clip.laz", 83_392, Format::Laz);
}

/// The points of the smallest LAS scan agree with the `las` crate's own point iterator.
#[test]
fn las_points_match_the_las_crate() {
    let Some(cloud) = read_scan("ams_ahn_121913_487434.las", 4_040, Format::Las) else {
        return;
    };
    let path = data_dir().unwrap().join("ams_ahn_121913_487434.las");
    let mut reader = las::Reader::from_path(&path).unwrap();
    let data = reader.read_all().unwrap();
    let reference: Vec<DVec3> = data
        .points()
        .map(|p| {
            let p = p.unwrap();
            DVec3::new(p.x, p.y, p.z)
        })
        .collect();
    assert_eq!(cloud.points, reference);
}
