//! Pictures: every PNG is a valid PNG of the requested size; a mesh's top-view silhouette (the
//! pixels that are not background) matches a raster of its projected triangles computed here,
//! within 1% of its area; the spectrum plot and the forest preview draw what they say.
#![cfg(all(feature = "cgal", feature = "cli"))]

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use crownshape::appearance::Colouring;
use crownshape::render::{render, Picture, RenderOptions, View};
use crownshape::{read_points, reconstruct_cloud, Mesh, Params};
use glam::DVec3;

fn crownshape() -> Command {
    Command::new(env!("CARGO_BIN_EXE_crownshape"))
}

fn sample() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data/sample_tree.xyz")
}

/// Decodes a PNG: (width, height, RGB bytes).
fn decode_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().expect("a PNG header");
    let mut buf = vec![0; reader.output_buffer_size().expect("a size")];
    let info = reader.next_frame(&mut buf).expect("PNG data");
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

fn run_ok(cmd: &mut Command) -> String {
    let o = cmd.output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{cmd:?}: {stderr}");
    stderr
}

/// The pixels inside a projected triangle of `mesh`, by a point-in-triangle test at each of a
/// pixel's `ss` x `ss` sample points (written here, independent of the renderer): a panel-sized
/// mask of the pixels any sample of which is inside.
fn projected_mask(picture: &Picture, mesh: &Mesh, ss: u32) -> Vec<bool> {
    let panel = &picture.panels[0];
    let (w, h) = (panel.width as usize, panel.height as usize);
    let mut mask = vec![false; w * h];
    let screen: Vec<[f64; 2]> = mesh.vertices.iter().map(|&p| panel.to_pixel(p)).collect();
    for f in &mesh.faces {
        let [a, b, c] = f.map(|v| screen[v as usize]);
        let area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        if area == 0.0 {
            continue;
        }
        let x0 = a[0].min(b[0]).min(c[0]).floor().max(0.0) as usize;
        let x1 = (a[0].max(b[0]).max(c[0]).ceil() as usize).min(w);
        let y0 = a[1].min(b[1]).min(c[1]).floor().max(0.0) as usize;
        let y1 = (a[1].max(b[1]).max(c[1]).ceil() as usize).min(h);
        let side = |p: [f64; 2], q: [f64; 2], s: [f64; 2]| {
            ((q[0] - p[0]) * (s[1] - p[1]) - (q[1] - p[1]) * (s[0] - p[0])) * area.signum()
        };
        let offsets: Vec<f64> = (0..ss)
            .map(|k| (f64::from(k) + 0.5) / f64::from(ss))
            .collect();
        for y in y0..y1 {
            for x in x0..x1 {
                let hit = offsets.iter().any(|dy| {
                    offsets.iter().any(|dx| {
                        let s = [x as f64 + dx, y as f64 + dy];
                        side(a, b, s) >= 0.0 && side(b, c, s) >= 0.0 && side(c, a, s) >= 0.0
                    })
                });
                mask[y * w + x] |= hit;
            }
        }
    }
    mask
}

/// The share of the silhouette's area where the picture and the projected triangles disagree.
fn silhouette_mismatch(mesh: &Mesh, supersample: u32) -> f64 {
    let opts = RenderOptions {
        views: vec![View::Top],
        width: 700,
        height: 744,
        colour: Colouring::default(),
        supersample,
        ..RenderOptions::default()
    };
    let picture = render(&[mesh], None, &opts).unwrap();
    assert_eq!((picture.image.width, picture.image.height), (700, 744));
    let panel = &picture.panels[0];
    let mask = projected_mask(&picture, mesh, supersample);
    let (mut drawn, mut expected, mut differ) = (0usize, 0usize, 0usize);
    for y in 0..panel.height {
        for x in 0..panel.width {
            let ink = picture.image.pixel(panel.x + x, panel.y + y) != [255, 255, 255];
            let want = mask[(y * panel.width + x) as usize];
            drawn += usize::from(ink);
            expected += usize::from(want);
            differ += usize::from(ink != want);
        }
    }
    assert!(
        expected > 50_000,
        "the crown fills the view: {expected} pixels"
    );
    eprintln!(
        "top view at {supersample}x{supersample} samples: {drawn} pixels drawn, {expected} \
         projected, {differ} differ ({:.3}%)",
        100.0 * differ as f64 / expected as f64
    );
    differ as f64 / expected as f64
}

#[test]
fn the_top_view_silhouette_is_the_projected_triangles() {
    let mut scans = vec![sample()];
    // A georeferenced scan: coordinates near 1.2e6 m.
    scans.extend(common::data::scan("pytlidar_palm1_leafon.las"));
    for scan in scans {
        let crown = reconstruct_cloud(read_points(&scan).unwrap(), &Params::default()).unwrap();
        for ss in [1, 2] {
            let share = silhouette_mismatch(crown.mesh(), ss);
            assert!(share < 0.01, "{}: {share}", scan.display());
        }
    }
}

#[test]
fn every_picture_is_a_png_of_the_requested_size() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("tree.ply");
    let local = dir.path().join("local.ply");
    run_ok(
        crownshape()
            .arg("reconstruct")
            .arg(sample())
            .arg("-o")
            .arg(&mesh)
            .arg("-q"),
    );
    run_ok(
        crownshape()
            .arg("reconstruct")
            .arg(sample())
            .args(["--method", "local", "-q", "-o"])
            .arg(&local),
    );
    for (args, size) in [
        (vec!["--view", "iso"], (640, 684)),
        (vec!["--view", "all", "--size", "900x400"], (900, 400)),
        (
            vec![
                "--view", "side,top", "--colour", "height", "--size", "500x300",
            ],
            (500, 300),
        ),
        (
            vec!["--colour", "#3366cc", "--supersample", "1"],
            (640, 684),
        ),
    ] {
        let out = dir.path().join("tree.png");
        let stderr = run_ok(
            crownshape()
                .arg("render")
                .arg(&mesh)
                .args(["-o"])
                .arg(&out)
                .args(&args)
                .arg("--points")
                .arg(sample()),
        );
        assert!(stderr.contains("wrote"), "{stderr}");
        let (w, h, rgb) = decode_png(&out);
        assert_eq!((w, h), size, "{args:?}");
        assert!(
            rgb.chunks(3).any(|p| p != [255, 255, 255]),
            "{args:?}: blank"
        );
    }
    // Two crowns compared: each in its own views, named, at one scale.
    let out = dir.path().join("apart.png");
    run_ok(
        crownshape()
            .arg("render")
            .arg(&mesh)
            .arg(&local)
            .args(["--apart", "--view", "side,top", "-q", "-o"])
            .arg(&out),
    );
    assert_eq!(decode_png(&out).0, 4 * 640 + 3 * 2);
    // The local crown coloured by its face alphas: the ramp's ends show, and the colour bar
    // is labelled.
    let out = dir.path().join("local.png");
    let stderr = run_ok(crownshape().arg("render").arg(&local).arg("-o").arg(&out));
    assert!(stderr.contains("colours from"), "{stderr}");
    let (_, _, rgb) = decode_png(&out);
    let has = |c: [u8; 3]| rgb.chunks(3).any(|p| p == c);
    assert!(
        has([68, 1, 84]) && has([253, 231, 37]),
        "the colour bar's ends"
    );
    // Bad requests: a clear error, exit 2, and no picture.
    let bad = dir.path().join("bad.png");
    for (args, says) in [
        (vec!["--size", "10x10"], "not a size"),
        (vec!["--size", "100x60", "--view", "all"], "needs at least"),
        (vec!["--view", "front"], "unknown view"),
        (vec!["--colour", "red"], "#RRGGBB"),
    ] {
        let o = crownshape()
            .arg("render")
            .arg(&mesh)
            .arg("-o")
            .arg(&bad)
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(
            String::from_utf8_lossy(&o.stderr).contains(says),
            "{args:?}"
        );
        assert!(!bad.exists());
    }
    let o = crownshape()
        .arg("render")
        .arg(dir.path().join("missing.ply"))
        .arg("-o")
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing.ply"));
}

#[test]
fn a_picture_shows_where_the_mesh_is_and_nothing_where_it_is_not() {
    // A unit cube far from the origin, seen from the side: its square lands where the panel's
    // mapping says, and the legend's scale bar has a round length.
    let c = DVec3::new(5.0e5, 4.0e6, 100.0);
    let corner = |i: u32| c + DVec3::new((i & 1) as f64, (i >> 1 & 1) as f64, (i >> 2) as f64);
    let faces = vec![
        [0, 2, 1],
        [1, 2, 3],
        [4, 5, 6],
        [5, 7, 6],
        [0, 1, 4],
        [1, 5, 4],
        [2, 6, 3],
        [3, 6, 7],
        [0, 4, 2],
        [2, 4, 6],
        [1, 3, 5],
        [3, 7, 5],
    ];
    let cube = Mesh {
        vertices: (0..8).map(corner).collect(),
        faces,
        face_alpha: None,
    };
    let opts = RenderOptions {
        views: vec![View::Side, View::Top],
        width: 402,
        height: 244,
        colour: Colouring::default(),
        supersample: 1,
        ..RenderOptions::default()
    };
    let picture = render(&[&cube], None, &opts).unwrap();
    assert!(picture.back_share < Picture::BACK_FACE_WARNING);
    for panel in &picture.panels {
        let centre = panel.to_pixel(c + DVec3::splat(0.5));
        let inside = picture.image.pixel(centre[0] as u32, centre[1] as u32);
        assert_ne!(inside, [255, 255, 255], "{:?}", panel.view);
        let outside = panel.to_pixel(c + DVec3::new(-0.2, -0.2, -0.2));
        assert_eq!(
            picture.image.pixel(outside[0] as u32, outside[1] as u32),
            [255, 255, 255]
        );
    }
    // An inside-out cube shows its back faces, and says so.
    let mut inside_out = cube.clone();
    inside_out.faces.iter_mut().for_each(|f| f.swap(1, 2));
    let picture = render(&[&inside_out], None, &opts).unwrap();
    assert!(picture.back_share > 0.5, "{}", picture.back_share);
}

#[test]
fn the_spectrum_plot_marks_the_searches() {
    let dir = tempfile::tempdir().unwrap();
    let scan = common::data::scan("adtree_lille_2.xyz").unwrap_or_else(sample);
    let png = dir.path().join("spectrum.png");
    let svg = dir.path().join("spectrum.svg");
    let stderr = run_ok(
        crownshape()
            .arg("spectrum")
            .arg(&scan)
            .arg("--plot")
            .arg(&png)
            .args(["--samples", "40"]),
    );
    assert!(stderr.contains("smallest valid alpha"), "{stderr}");
    let (w, h, rgb) = decode_png(&png);
    assert_eq!((w, h), (1000, 860));
    let has = |c: [u8; 3]| rgb.chunks(3).filter(|p| *p == c).count();
    // The exact (blue) and bisection (orange) marks, the valid (green) and invalid bands.
    assert!(has([0, 90, 200]) > 100 && has([220, 110, 0]) > 100);
    assert!(has([150, 210, 150]) > 1000 && has([240, 190, 190]) > 1000);
    run_ok(
        crownshape()
            .arg("spectrum")
            .arg(&scan)
            .arg("--plot")
            .arg(&svg)
            .arg("-q"),
    );
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.trim_end().ends_with("</svg>"));
    assert!(text.contains("exact") && text.contains("bisection"));
    let o = crownshape()
        .arg("spectrum")
        .arg(&scan)
        .arg("--plot")
        .arg(dir.path().join("s.jpg"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains(".png or .svg"));
}

#[test]
fn the_forest_preview_outlines_the_crowns_and_crosses_out_the_failures() {
    let Some(plot) = common::data::scan("lidr_mixedconifer_als_plot.laz") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let preview = dir.path().join("preview.png");
    let o = crownshape()
        .arg("forest")
        .arg(&plot)
        .arg("-o")
        .arg(dir.path().join("run"))
        .arg("--preview")
        .arg(&preview)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(4),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let (w, h, rgb) = decode_png(&preview);
    assert_eq!(w, 1000);
    assert!(h > 500, "{h}");
    let red = rgb.chunks(3).filter(|p| *p == [220, 0, 0]).count();
    let csv = std::fs::read_to_string(dir.path().join("run/crowns.csv")).unwrap();
    let failed = csv.lines().filter(|l| l.contains(",failed,")).count();
    assert!(
        failed > 0 && red > 40 * failed,
        "{failed} failed, {red} red pixels"
    );
}
