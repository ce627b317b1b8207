//! The crown metrics (docs/METRICS.md): analytic shapes with closed forms, independent checks on
//! every shared scan (a raster of the projected triangles, a second convex hull), the palm's
//! stray point, and invariance under translation and rotation.
#![cfg(all(feature = "cgal", feature = "cli"))]

mod common;

use std::f64::consts::PI;
use std::path::Path;
use std::process::Command;

use crownshape::{
    read_points, reconstruct, reconstruct_cloud, Backend, Crown, CrownBase, Method, Metrics,
    Outliers, Params, Selection,
};
use glam::DVec3;

fn params() -> Params {
    Params::default().with_backend(Backend::Rust)
}

fn metrics(crown: &Crown) -> Metrics {
    *crown.metrics().expect("metrics are on by default")
}

fn sphere(n: usize, r: f64) -> Vec<DVec3> {
    common::clouds::sphere(n, DVec3::ZERO, r)
}

#[test]
fn a_sphere_measures_as_its_closed_forms() {
    let r = 2.0;
    let points = sphere(4000, r);
    for method in [Method::GLOBAL, Method::local()] {
        let crown = reconstruct(&points, &params().with_method(method)).unwrap();
        assert!(crown.is_valid());
        let m = metrics(&crown);
        // An inscribed polyhedron of 4000 vertices: within 0.5% of the sphere.
        let close = |got: f64, want: f64| (got - want).abs() / want < 5e-3;
        assert!(close(m.projected_area, PI * r * r), "{m:?}");
        assert!(close(m.crown_volume, 4.0 / 3.0 * PI * r.powi(3)), "{m:?}");
        assert!(close(m.diameter_max, 2.0 * r), "{m:?}");
        assert!(close(m.diameter_mean, 2.0 * r), "{m:?}");
        // All points lie on the hull: the global crown is the hull (the local one may leave
        // dents: it needs no more than covers every point).
        if crown.local().is_none() {
            assert!((m.hull_volume - m.crown_volume).abs() < 1e-9 * m.hull_volume);
        }
        assert!(m.hull_volume >= m.crown_volume * (1.0 - 1e-12));
        assert!(close(m.hull_projected_area, PI * r * r), "{m:?}");
        assert!(DVec3::from_array(m.centroid).length() < 1e-3 * r, "{m:?}");
        // The spiral's first and last points sit 1/n of the radius inside the poles.
        assert!((m.tree_height - 2.0 * r).abs() < 2.0 * r / 1000.0, "{m:?}");
        assert_eq!(m.crown_ratio, 1.0);
    }
}

#[test]
fn a_cube_measures_exactly() {
    let mut points: Vec<DVec3> = (0..8)
        .map(|i| DVec3::new((i & 1) as f64, (i >> 1 & 1) as f64, (i >> 2) as f64) * 2.0)
        .collect();
    points.push(DVec3::splat(1.0));
    let m = metrics(&reconstruct(&points, &params()).unwrap());
    assert!((m.projected_area - 4.0).abs() < 1e-12, "{m:?}");
    assert!((m.hull_projected_area - 4.0).abs() < 1e-12);
    assert!((m.crown_volume - 8.0).abs() < 1e-12);
    assert!((m.hull_volume - 8.0).abs() < 1e-12);
    assert!((m.diameter_max - 8f64.sqrt()).abs() < 1e-12);
    let mean = (0..18)
        .map(|k| {
            let t = (k as f64 * 10.0).to_radians();
            2.0 * (t.cos().abs() + t.sin().abs())
        })
        .sum::<f64>()
        / 18.0;
    assert!((m.diameter_mean - mean).abs() < 1e-12);
    assert!((DVec3::from_array(m.centroid) - DVec3::ONE).length() < 1e-12);
}

/// A stem (a cylinder of radius 0.15 up to `junction`) under a crown (a cone of base radius 2
/// from `junction` to `junction + 5`), both sampled on their surfaces and inside.
fn stem_under_cone(junction: f64) -> Vec<DVec3> {
    let mut points = Vec::new();
    let golden = PI * (3.0 - 5f64.sqrt());
    for i in 0..6000 {
        let t = golden * i as f64;
        let z = junction * i as f64 / 6000.0;
        points.push(DVec3::new(0.15 * t.cos(), 0.15 * t.sin(), z));
    }
    for i in 0..30000usize {
        let t = golden * i as f64;
        let h = 5.0 * ((i * 7919) % 30000) as f64 / 30000.0;
        let radius = 2.0 * (1.0 - h / 5.0);
        let inside = ((i * 104_729) % 1000) as f64 / 1000.0;
        let r = if i % 3 == 0 {
            radius * inside.sqrt()
        } else {
            radius
        };
        points.push(DVec3::new(r * t.cos(), r * t.sin(), junction + h));
    }
    points
}

#[test]
fn auto_crown_base_finds_the_junction_of_a_stem_under_a_cone() {
    let junction = 3.0;
    let points = stem_under_cone(junction);
    let selection = Selection {
        crown_base: CrownBase::Auto,
        ..Selection::default()
    };
    for method in [Method::GLOBAL, Method::local()] {
        let p = params()
            .with_method(method)
            .with_selection(selection.clone());
        let crown = reconstruct(&points, &p).unwrap();
        let s = crown.selection();
        let base = s.crown_base.z.expect("a crown base");
        let slice = s.crown_base.slice.unwrap();
        assert!((base - junction).abs() <= slice, "{s:?}");
        let m = metrics(&crown);
        assert!((m.crown_base_height - (base - s.ground_z)).abs() < 1e-12);
        assert!((m.tree_height - (junction + 5.0)).abs() < 0.01, "{m:?}");
        assert!((m.crown_length + m.crown_base_height - m.tree_height).abs() < 1e-9);
        // The stem's points are out: the crown is the cone, projected a disc of radius 2.
        assert_eq!(s.stem_points, points.iter().filter(|p| p.z < base).count());
        assert!(
            (m.projected_area - 4.0 * PI).abs() < 0.05 * 4.0 * PI,
            "{m:?}"
        );
        assert!((m.diameter_max - 4.0).abs() < 0.05, "{m:?}");
        // The cone's volume, pi r^2 h / 3, which the hull of its points is close to.
        assert!(
            (m.hull_volume - PI * 4.0 * 5.0 / 3.0).abs() < 0.05 * 20.9,
            "{m:?}"
        );
    }
}

/// The area covered by the upward triangles of `crown`'s mesh projected on the plane, counted
/// on a raster of `n` x `n` cells over the mesh's horizontal bounding box (cell centres inside a
/// triangle, edges included).
fn raster_area(crown: &Crown, n: usize) -> f64 {
    let mesh = crown.mesh();
    let o = mesh.vertices[0];
    let flat: Vec<(f64, f64)> = mesh
        .vertices
        .iter()
        .map(|p| (p.x - o.x, p.y - o.y))
        .collect();
    let (mut lo, mut hi) = ((f64::MAX, f64::MAX), (f64::MIN, f64::MIN));
    for &(x, y) in &flat {
        lo = (lo.0.min(x), lo.1.min(y));
        hi = (hi.0.max(x), hi.1.max(y));
    }
    let h = (hi.0 - lo.0).max(hi.1 - lo.1) / n as f64;
    let mut covered = vec![false; n * n];
    let cross = |a: (f64, f64), b: (f64, f64), p: (f64, f64)| {
        (b.0 - a.0) * (p.1 - a.1) - (b.1 - a.1) * (p.0 - a.0)
    };
    for f in &mesh.faces {
        let [a, b, c] = f.map(|v| flat[v as usize]);
        if cross(a, b, c) <= 0.0 {
            continue;
        }
        let cell = |v: f64, lo: f64| (((v - lo) / h - 0.5).max(0.0) as usize).min(n - 1);
        let (i0, i1) = (
            cell(a.0.min(b.0).min(c.0), lo.0),
            cell(a.0.max(b.0).max(c.0), lo.0) + 1,
        );
        let (j0, j1) = (
            cell(a.1.min(b.1).min(c.1), lo.1),
            cell(a.1.max(b.1).max(c.1), lo.1) + 1,
        );
        for j in j0..=j1.min(n - 1) {
            for i in i0..=i1.min(n - 1) {
                let p = (lo.0 + (i as f64 + 0.5) * h, lo.1 + (j as f64 + 0.5) * h);
                if cross(a, b, p) >= 0.0 && cross(b, c, p) >= 0.0 && cross(c, a, p) >= 0.0 {
                    covered[j * n + i] = true;
                }
            }
        }
    }
    covered.iter().filter(|&&c| c).count() as f64 * h * h
}

/// The convex hull volume of `points` by quickhull (`chull`), relative to the first point.
/// The points strictly inside the hull of the 26 extreme points in the directions of
/// {-1, 0, 1}^3 cannot be hull vertices (Akl and Toussaint's filter): they are left out first,
/// which leaves the hull as it is.
fn quickhull_volume(points: &[DVec3]) -> f64 {
    let o = points[0];
    let local: Vec<DVec3> = points.iter().map(|p| *p - o).collect();
    let mut extremes: Vec<DVec3> = Vec::new();
    for d in (0..27).filter(|&k| k != 13) {
        let dir = DVec3::new(
            (d % 3) as f64 - 1.0,
            (d / 3 % 3) as f64 - 1.0,
            (d / 9) as f64 - 1.0,
        );
        let best = local
            .iter()
            .max_by(|a, b| a.dot(dir).total_cmp(&b.dot(dir)))
            .unwrap();
        if !extremes.contains(best) {
            extremes.push(*best);
        }
    }
    let as_vecs =
        |ps: &[DVec3]| -> Vec<Vec<f64>> { ps.iter().map(|p| p.to_array().to_vec()).collect() };
    let inner = chull::ConvexHullWrapper::try_new(&as_vecs(&extremes), None).expect("a 3D hull");
    let (vertices, indices) = inner.vertices_indices();
    let v: Vec<DVec3> = vertices
        .iter()
        .map(|p| DVec3::new(p[0], p[1], p[2]))
        .collect();
    let centre = v.iter().copied().sum::<DVec3>() / v.len() as f64;
    let planes: Vec<(DVec3, f64)> = indices
        .chunks_exact(3)
        .map(|t| {
            let (a, b, c) = (v[t[0]], v[t[1]], v[t[2]]);
            let mut n = (b - a).cross(c - a).normalize();
            if n.dot(centre - a) > 0.0 {
                n = -n;
            }
            (n, n.dot(a))
        })
        .collect();
    let scale = local
        .iter()
        .map(|p| p.abs().max_element())
        .fold(0.0, f64::max);
    let kept: Vec<DVec3> = local
        .iter()
        .copied()
        .filter(|p| planes.iter().any(|(n, d)| n.dot(*p) >= d - 1e-9 * scale))
        .chain(extremes.iter().copied())
        .collect();
    chull::ConvexHullWrapper::try_new(&as_vecs(&kept), None)
        .expect("a 3D hull")
        .volume()
}

#[test]
fn every_shared_scan_projected_area_and_hull_check_out() {
    let Some(dir) = common::data::data_dir() else {
        return;
    };
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| crownshape::Format::from_path(Path::new(n)).is_some())
        .collect();
    names.sort();
    assert!(names.len() >= 11, "{names:?}");
    for name in &names {
        let cloud = read_points(dir.join(name)).unwrap();
        let points = cloud.points.clone();
        let crown = reconstruct_cloud(cloud, &Params::default()).unwrap();
        let m = metrics(&crown);
        // The raster converges to the exact union: within 1% at 1000 x 1000 cells, closer than
        // at 250 x 250 (or both already within 0.2%).
        let coarse = (raster_area(&crown, 250) - m.projected_area).abs() / m.projected_area;
        let fine = (raster_area(&crown, 1000) - m.projected_area).abs() / m.projected_area;
        assert!(
            fine < 0.01,
            "{name}: raster {fine} off {}",
            m.projected_area
        );
        assert!(fine <= coarse || fine < 0.002, "{name}: {coarse} -> {fine}");
        // The hull of the crown's points, by quickhull, against the Delaunay cells' sum.
        let used: Vec<DVec3> = if crown.selection().points_used == points.len() {
            points
        } else {
            // The plot's ground points (class 2) are not in the crown.
            let cloud = read_points(dir.join(name)).unwrap();
            let classes = cloud.classes.unwrap();
            points
                .iter()
                .zip(&classes)
                .filter(|(_, &c)| ![2, 7, 18].contains(&c))
                .map(|(p, _)| *p)
                .collect()
        };
        assert_eq!(used.len(), crown.selection().points_used, "{name}");
        let hull = quickhull_volume(&used);
        assert!(
            (hull - m.hull_volume).abs() < 1e-6 * hull,
            "{name}: quickhull {hull}, triangulation {}",
            m.hull_volume
        );
        // (The union's coordinates are snapped to i_overlay's integer grid: 1e-9 relative.)
        assert!(m.hull_volume >= m.crown_volume * (1.0 - 1e-12));
        assert!(
            m.hull_projected_area >= m.projected_area * (1.0 - 1e-9),
            "{name}: {m:?}"
        );
        assert!(m.diameter_max >= m.diameter_mean && m.diameter_mean > 0.0);
        eprintln!(
            "{name}: projected {:.4} (raster {coarse:.2e} -> {fine:.2e}), hull {:.4}",
            m.projected_area, m.hull_volume
        );
    }
}

#[test]
fn outlier_removal_frees_the_palm_from_its_stray_point() {
    let Some(path) = common::data::scan("pytlidar_palm1_leafon.las") else {
        return;
    };
    let plain = reconstruct_cloud(read_points(&path).unwrap(), &Params::default()).unwrap();
    let stray = plain.alpha_set_by();
    assert_eq!(stray.len(), 1, "{stray:?}");
    assert!(plain.alpha() > 7.0);
    let selection = Selection {
        outliers: Some(Outliers::default()),
        ..Selection::default()
    };
    for method in [Method::GLOBAL, Method::local()] {
        let p = Params::default()
            .with_method(method)
            .with_selection(selection.clone());
        let crown = reconstruct_cloud(read_points(&path).unwrap(), &p).unwrap();
        assert!(crown.outliers().iter().any(|o| o.index == stray[0].index));
        assert_eq!(crown.selection().outliers, crown.outliers().len());
        if crown.local().is_none() {
            assert!(crown.alpha() < 2.0, "alpha {}", crown.alpha());
        }
        // The mesh's vertices are named by their index in the file.
        let v = crown.vertex_points()[0] as usize;
        let points = read_points(&path).unwrap().points;
        assert!(crown.mesh().vertices.contains(&points[v]));
    }
}

#[test]
fn metrics_do_not_move_with_the_tree() {
    let Some(path) = common::data::scan("rtwig_coffeetree_leafoff.txt") else {
        return;
    };
    let points = read_points(&path).unwrap().points;
    let selection = Selection {
        crown_base: CrownBase::Auto,
        ..Selection::default()
    };
    let p = params().with_selection(selection);
    let base = metrics(&reconstruct(&points, &p).unwrap());
    let shift = DVec3::new(5e5, -5e5, 0.0);
    let moved: Vec<DVec3> = points.iter().map(|q| *q + shift).collect();
    let (s, c) = 37f64.to_radians().sin_cos();
    let turned: Vec<DVec3> = points
        .iter()
        .map(|q| DVec3::new(c * q.x - s * q.y, s * q.x + c * q.y, q.z))
        .collect();
    for (what, cloud, tolerance) in [("translated", moved, 1e-6), ("rotated", turned, 1e-6)] {
        let m = metrics(&reconstruct(&cloud, &p).unwrap());
        let close = |a: f64, b: f64, t: f64| (a - b).abs() <= t * b.abs().max(1.0);
        for (name, a, b) in [
            ("tree_height", m.tree_height, base.tree_height),
            (
                "crown_base_height",
                m.crown_base_height,
                base.crown_base_height,
            ),
            ("crown_length", m.crown_length, base.crown_length),
            ("crown_volume", m.crown_volume, base.crown_volume),
            ("crown_area", m.crown_area, base.crown_area),
            ("projected_area", m.projected_area, base.projected_area),
            ("hull_volume", m.hull_volume, base.hull_volume),
            (
                "hull_projected_area",
                m.hull_projected_area,
                base.hull_projected_area,
            ),
            ("diameter_max", m.diameter_max, base.diameter_max),
        ] {
            assert!(close(a, b, tolerance), "{what} {name}: {a} vs {b}");
        }
        // 18 directions sample the extent: a rotation moves them, by under 2%.
        assert!(close(m.diameter_mean, base.diameter_mean, 0.02), "{what}");
        if what == "translated" {
            let c = DVec3::from_array(m.centroid) - shift;
            assert!((c - DVec3::from_array(base.centroid)).length() < 1e-6);
        }
    }
}

fn crownshape(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_crownshape"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn the_command_line_reports_selection_and_metrics_and_writes_the_projection() {
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/sample_tree.xyz");
    let dir = tempfile::tempdir().unwrap();
    let out = |n: &str| dir.path().join(n).to_string_lossy().into_owned();
    let o = crownshape(&[
        "reconstruct",
        sample.to_str().unwrap(),
        "-o",
        &out("c.ply"),
        "--report",
        &out("r.json"),
        "--projection",
        &out("p.geojson"),
        "--outliers",
        "--outliers-out",
        &out("o.xyz"),
        "--z-min",
        "0.2",
        "--crown-base",
        "0.5",
        "-q",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out("r.json")).unwrap()).unwrap();
    let s = &report["selection"];
    let n = |v: &serde_json::Value| v.as_u64().unwrap() as usize;
    assert_eq!(
        n(&s["points_in"]),
        n(&s["points_used"]) + n(&s["outside_z_range"]) + n(&s["outliers"]) + n(&s["stem_points"])
    );
    assert!(n(&s["outside_z_range"]) > 0 && n(&s["stem_points"]) > 0);
    assert_eq!(s["crown_base"]["rule"], "height");
    let outliers = std::fs::read_to_string(out("o.xyz")).unwrap();
    assert_eq!(outliers.lines().count(), n(&s["outliers"]));
    let m = &report["metrics"];
    for key in [
        "tree_height",
        "crown_base_height",
        "crown_length",
        "crown_ratio",
        "crown_volume",
        "crown_area",
        "projected_area",
        "diameter_max",
        "diameter_mean",
        "hull_volume",
        "hull_projected_area",
    ] {
        assert!(m[key].as_f64().is_some(), "{key}");
    }
    assert_eq!(m["centroid"].as_array().unwrap().len(), 3);
    assert_eq!(m["crown_volume"], report["volume"]);
    // The projection: a FeatureCollection whose polygons' area (outer rings counter-clockwise,
    // holes clockwise) is the reported projected area.
    let text = std::fs::read_to_string(out("p.geojson")).unwrap();
    let fc: geojson::FeatureCollection = text.parse().unwrap();
    let geometry = fc.features[0].geometry.as_ref().unwrap();
    let geojson::GeometryValue::MultiPolygon { coordinates } = &geometry.value else {
        panic!("not a MultiPolygon: {text}");
    };
    let o = &coordinates[0][0][0];
    let signed = |ring: &Vec<geojson::Position>| {
        assert_eq!(ring.first(), ring.last());
        ring.windows(2)
            .map(|w| {
                let (a, b) = (&w[0], &w[1]);
                ((a[0] - o[0]) * (b[1] - o[1]) - (b[0] - o[0]) * (a[1] - o[1])) / 2.0
            })
            .sum::<f64>()
    };
    let mut area = 0.0;
    for polygon in coordinates {
        for (k, ring) in polygon.iter().enumerate() {
            let a = signed(ring);
            assert!(if k == 0 { a > 0.0 } else { a < 0.0 });
            area += a;
        }
    }
    let want = m["projected_area"].as_f64().unwrap();
    assert!((area - want).abs() < 1e-9 * want, "{area} vs {want}");
    assert_eq!(
        fc.features[0].property("projected_area").unwrap(),
        &m["projected_area"]
    );

    // Bad selections are usage errors (exit 2) that name the flag's value.
    let bad_ply = out("bad.ply");
    for bad in [
        &["--crown-base", "high"][..],
        &["--z-min", "3", "--z-max", "1"],
        &["--drop-classes", "2,x"],
        &["--outliers-k", "4"],
    ] {
        let mut args = vec!["reconstruct", sample.to_str().unwrap(), "-o", &bad_ply];
        args.extend_from_slice(bad);
        let o = crownshape(&args);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{bad:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(!dir.path().join("bad.ply").exists());
    }
    // A selection that leaves nothing: an error naming the file and what was dropped.
    let o = crownshape(&[
        "reconstruct",
        sample.to_str().unwrap(),
        "-o",
        &out("none.ply"),
        "--z-min",
        "1000",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("sample_tree.xyz") && err.contains("outside the height range"),
        "{err}"
    );
}

#[test]
fn ground_points_of_a_classified_plot_are_dropped_by_default() {
    let Some(path) = common::data::scan("lidr_mixedconifer_als_plot.laz") else {
        return;
    };
    let cloud = read_points(&path).unwrap();
    let ground = cloud
        .classes
        .as_ref()
        .unwrap()
        .iter()
        .filter(|&&c| c == 2)
        .count();
    assert_eq!(ground, 5820);
    let crown = reconstruct_cloud(cloud, &Params::default()).unwrap();
    let s = crown.selection();
    assert_eq!(s.dropped_classes.get(&2), Some(&ground));
    assert_eq!(s.points_used, s.points_in - ground);
    assert_eq!(s.ground, "ground points");
    let m = metrics(&crown);
    // Heights from the ground under the plot, not from its lowest vegetation point.
    assert!(m.tree_height > 20.0 && m.tree_height < 40.0, "{m:?}");
    let keep_all = Params::default().with_selection(Selection {
        classes: crownshape::Classes::Drop(vec![]),
        ..Selection::default()
    });
    let all = reconstruct_cloud(read_points(&path).unwrap(), &keep_all).unwrap();
    assert_eq!(all.selection().points_used, s.points_in);
}

#[test]
fn points_with_their_classes_give_the_read_clouds_crown() {
    // reconstruct_classified (the R package's path for a table with a Classification column)
    // against reconstruct_cloud of the file: the same selection, ground and crown.
    let Some(path) = common::data::scan("lidr_mixedconifer_als_plot.laz") else {
        return;
    };
    let cloud = read_points(&path).unwrap();
    let (points, classes) = (cloud.points.clone(), cloud.classes.clone().unwrap());
    assert!(classes.contains(&2));
    let params = Params::default();
    let from_file = reconstruct_cloud(cloud, &params).unwrap();
    let given = crownshape::reconstruct_classified(&points, &classes, &params).unwrap();
    assert_eq!(given.mesh(), from_file.mesh());
    assert_eq!(given.selection(), from_file.selection());
    assert_eq!(given.metrics(), from_file.metrics());
    assert_eq!(given.selection().ground, "ground points");
    // Without the classes the ground is the lowest point's.
    let unclassified = crownshape::reconstruct(&points, &params).unwrap();
    assert_eq!(unclassified.selection().ground, "lowest point");
    let e = crownshape::reconstruct_classified(&points, &classes[1..], &params).unwrap_err();
    assert!(matches!(e, crownshape::Error::Params(_)), "{e}");
    assert_eq!(
        e.to_string(),
        format!(
            "{} points but {} classes: give one class per point",
            points.len(),
            points.len() - 1
        )
    );
}
