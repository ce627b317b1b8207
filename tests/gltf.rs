//! glTF 2.0 output: every file the tests write passes the Khronos glTF-Validator with zero errors
//! (the npm package `gltf-validator`, installed by scripts/test into target/npm), and reloads
//! through an independent reader (the `gltf` crate) to the PLY's coordinates within 1 mm. Levels
//! of detail: each a closed, outward 2-manifold free of self-intersections enclosing every point,
//! volumes non-increasing from coarse to tight.
#![cfg(all(feature = "cgal", feature = "cli"))]

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use crownshape::appearance::{Colouring, Look};
use crownshape::output::{read_mesh, write_mesh, GltfScene};
use crownshape::{read_points, reconstruct_cloud, Backend, Mesh, Method, Params, WriteOptions};
use glam::DVec3;

/// What the validator said about one file.
#[derive(Debug)]
struct Validation {
    errors: u64,
    warnings: u64,
    line: String,
}

/// Runs the validator on `files`; `None` (with a notice) where it is not installed, which
/// CROWNSHAPE_REQUIRE_DATA=1 (CI) turns into a failure.
fn validate(files: &[PathBuf]) -> Option<Vec<Validation>> {
    let module = std::env::var_os("CROWNSHAPE_GLTF_VALIDATOR")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            Path::new(env!("CARGO_MANIFEST_DIR")).join("target/npm/node_modules/gltf-validator")
        });
    if !module.is_dir() {
        assert!(
            std::env::var("CROWNSHAPE_REQUIRE_DATA").as_deref() != Ok("1"),
            "the glTF validator is missing at {}",
            module.display()
        );
        eprintln!(
            "skipping the glTF validator: not installed at {}",
            module.display()
        );
        return None;
    }
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/tools/validate_gltf.cjs");
    let o = Command::new("node")
        .arg(&script)
        .arg(&module)
        .args(files)
        .output()
        .expect("node runs");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.code().is_some_and(|c| c <= 1),
        "the validator failed to run: {stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let lines: Vec<Validation> = stdout
        .lines()
        .map(|line| {
            let v: serde_json::Value = serde_json::from_str(line).expect("a JSON line");
            Validation {
                errors: v["errors"].as_u64().expect("errors"),
                warnings: v["warnings"].as_u64().expect("warnings"),
                line: line.to_owned(),
            }
        })
        .collect();
    assert_eq!(lines.len(), files.len(), "{stdout}");
    Some(lines)
}

/// Asserts the validator finds no error (nor warning) in any of `files`.
fn assert_valid(files: &[PathBuf]) {
    if let Some(reports) = validate(files) {
        for r in reports {
            eprintln!("{}", r.line);
            assert_eq!((r.errors, r.warnings), (0, 0), "{}", r.line);
        }
    }
}

/// One node as reloaded: its name and levels.
struct Reloaded {
    name: String,
    levels: Vec<Level>,
}

/// A level's world positions (f32 positions plus the translation), triangles, and the `_ALPHA`
/// attribute where present.
struct Level {
    positions: Vec<DVec3>,
    faces: Vec<[u32; 3]>,
    alpha: Option<Vec<f32>>,
}

/// Loads `path` (`.glb`, or `.gltf` with its `.bin`) with the `gltf` crate: every node of the
/// scene, with the coarser levels its `MSFT_lod` extension lists.
fn reload(path: &Path) -> Vec<Reloaded> {
    let bytes = std::fs::read(path).unwrap();
    let file = gltf::Gltf::from_slice(&bytes).expect("a glTF the crate reads");
    let buffer: Vec<u8> = match file.blob.clone() {
        Some(blob) => blob,
        None => std::fs::read(path.with_extension("bin")).expect("the .bin"),
    };
    let doc = &file.document;
    let level = |node: &gltf::Node| {
        let t = node.transform().decomposed().0;
        let t = DVec3::new(t[0] as f64, t[1] as f64, t[2] as f64);
        let Some(mesh) = node.mesh() else {
            return Level {
                positions: Vec::new(),
                faces: Vec::new(),
                alpha: None,
            };
        };
        let prim = mesh.primitives().next().expect("one primitive");
        let reader = prim.reader(|_| Some(&buffer[..]));
        let positions: Vec<DVec3> = reader
            .read_positions()
            .expect("positions")
            .map(|p| DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64) + t)
            .collect();
        let idx: Vec<u32> = reader.read_indices().expect("indices").into_u32().collect();
        let faces = idx.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
        let alpha = prim
            .attributes()
            .find(|(s, _)| *s == gltf::Semantic::Extras("ALPHA".to_owned()))
            .map(|(_, accessor)| {
                let view = accessor.view().expect("a view");
                let start = view.offset() + accessor.offset();
                buffer[start..start + 4 * accessor.count()]
                    .chunks(4)
                    .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                    .collect()
            });
        Level {
            positions,
            faces,
            alpha,
        }
    };
    let scene = doc.default_scene().expect("a default scene");
    scene
        .nodes()
        .map(|node| {
            let mut levels = vec![level(&node)];
            if let Some(lod) = node.extension_value("MSFT_lod") {
                for id in lod["ids"].as_array().expect("ids") {
                    let n = doc
                        .nodes()
                        .nth(id.as_u64().unwrap() as usize)
                        .expect("a node");
                    levels.push(level(&n));
                }
            }
            Reloaded {
                name: node.name().unwrap_or_default().to_owned(),
                levels,
            }
        })
        .collect()
}

/// The triangles of a mesh as world-coordinate triples, for comparing meshes whose vertices are
/// numbered differently: each reloaded triangle must lie within `tol` of the original's.
fn assert_same_triangles(what: &str, want: &Mesh, got: &Level, tol: f64) -> f64 {
    let (positions, faces) = (&got.positions, &got.faces);
    assert_eq!(faces.len(), want.faces.len(), "{what}: triangle count");
    let mut worst: f64 = 0.0;
    for (f, (g, w)) in faces.iter().zip(&want.faces).enumerate() {
        for k in 0..3 {
            let d = (positions[g[k] as usize] - want.vertices[w[k] as usize]).abs();
            worst = worst.max(d.max_element());
            assert!(
                d.max_element() <= tol,
                "{what}: face {f} corner {k} off by {d}"
            );
        }
    }
    worst
}

fn write(path: &Path, mesh: &Mesh, look: Look) {
    let opts = WriteOptions {
        look,
        ..WriteOptions::default()
    };
    write_mesh(path, mesh, &opts).expect("written");
}

#[test]
fn a_crown_as_glb_and_gltf_validates_and_reloads_to_the_ply_within_a_millimetre() {
    let dir = tempfile::tempdir().unwrap();
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/sample_tree.xyz");
    let mut scans = vec![sample];
    // A georeferenced scan (x near 1.2e6 m): where float positions alone would lose decimetres.
    scans.extend(common::data::scan("pytlidar_palm1_leafon.las"));
    let mut files = Vec::new();
    for scan in &scans {
        let crown = reconstruct_cloud(read_points(scan).unwrap(), &Params::default()).unwrap();
        let ply = dir.path().join("crown.ply");
        crown.write(&ply).unwrap();
        let mesh = read_mesh(&ply).unwrap();
        for ext in ["glb", "gltf"] {
            let out = dir.path().join(format!(
                "{}.{ext}",
                scan.file_stem().unwrap().to_string_lossy()
            ));
            write(&out, &mesh, Look::default());
            let nodes = reload(&out);
            assert_eq!(nodes.len(), 1);
            assert_eq!(nodes[0].name, scan.file_stem().unwrap().to_string_lossy());
            let worst =
                assert_same_triangles(&out.display().to_string(), &mesh, &nodes[0].levels[0], 1e-3);
            eprintln!("{}: worst coordinate error {worst:.2e} m", out.display());
            files.push(out);
        }
    }
    // The .gltf's buffer sits beside it.
    assert!(dir.path().join("sample_tree.bin").is_file());
    assert_valid(&files);
}

#[test]
fn the_local_crown_carries_its_face_alphas_and_colours() {
    let dir = tempfile::tempdir().unwrap();
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/sample_tree.xyz");
    let params = Params::default()
        .with_backend(Backend::Rust)
        .with_method(Method::local());
    let crown = reconstruct_cloud(read_points(&sample).unwrap(), &params).unwrap();
    let mesh = crown.mesh().clone();
    let alphas = crown.face_alpha().expect("face alphas").to_vec();
    let mut files = Vec::new();
    for (name, colour, opacity) in [
        ("alpha.glb", Colouring::Alpha, 1.0),
        ("height.glb", Colouring::Height, 0.6),
        ("red.gltf", Colouring::Uniform([200, 30, 30]), 0.5),
    ] {
        let out = dir.path().join(name);
        write(&out, &mesh, Look { colour, opacity });
        let node = &reload(&out)[0];
        assert_same_triangles(name, &mesh, &node.levels[0], 1e-3);
        let got = &node.levels[0].alpha;
        if colour == Colouring::Alpha {
            let got = got.as_ref().expect("_ALPHA");
            // One value per corner, the face's.
            assert_eq!(got.len(), 3 * alphas.len());
            for (f, a) in alphas.iter().enumerate() {
                assert!(
                    got[3 * f..3 * f + 3].iter().all(|&g| g == *a as f32),
                    "face {f}"
                );
            }
        } else {
            assert!(got.is_none(), "{name}: _ALPHA only where coloured by alpha");
        }
        // The material says what was asked.
        let file = gltf::Gltf::open(&out).unwrap();
        let material = file.document.materials().next().expect("a material");
        let base = material.pbr_metallic_roughness().base_color_factor();
        assert_eq!(base[3], opacity);
        assert_eq!(
            material.alpha_mode(),
            if opacity < 1.0 {
                gltf::material::AlphaMode::Blend
            } else {
                gltf::material::AlphaMode::Opaque
            }
        );
        files.push(out);
    }
    assert_valid(&files);
}

#[test]
fn a_scene_is_sorted_by_key_and_the_validator_catches_a_broken_file() {
    let dir = tempfile::tempdir().unwrap();
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/sample_tree.xyz");
    let crown = reconstruct_cloud(read_points(&sample).unwrap(), &Params::default()).unwrap();
    let mesh = crown.mesh();
    let shifted = |d: f64| Mesh {
        vertices: mesh
            .vertices
            .iter()
            .map(|p| *p + DVec3::new(d, 0.0, 0.0))
            .collect(),
        faces: mesh.faces.clone(),
        face_alpha: None,
    };
    let (a, b) = (shifted(0.0), shifted(30.0));
    let empty = Mesh {
        vertices: Vec::new(),
        faces: Vec::new(),
        face_alpha: None,
    };
    let mut orders = Vec::new();
    for order in [[0usize, 1, 2], [2, 0, 1]] {
        let mut scene = GltfScene::new(Look::default());
        let trees = [(7u64, "7", &a), (12, "12", &b), (9, "9", &empty)];
        for &i in &order {
            let (key, name, mesh) = trees[i];
            scene.add(key, name, &[mesh]);
        }
        let out = dir.path().join(format!("scene{}.glb", orders.len()));
        scene.write(&out, true).unwrap();
        orders.push(std::fs::read(&out).unwrap());
        let nodes = reload(&out);
        let names: Vec<&str> = nodes.iter().map(|n| n.name.as_str()).collect();
        assert_eq!(names, ["7", "9", "12"]);
        assert_same_triangles("7", &a, &nodes[0].levels[0], 1e-3);
        assert!(
            nodes[1].levels[0].faces.is_empty(),
            "an empty tree is a node without a mesh"
        );
        assert_same_triangles("12", &b, &nodes[2].levels[0], 1e-3);
        assert_valid(&[out]);
    }
    assert_eq!(
        orders[0], orders[1],
        "the order trees are added in does not matter"
    );
    // The validator does reject a broken file: the same scene with its BIN chunk cut short.
    let mut broken = orders[0].clone();
    broken.truncate(broken.len() - 400);
    let bad = dir.path().join("broken.glb");
    std::fs::write(&bad, broken).unwrap();
    if let Some(r) = validate(&[bad]) {
        assert!(r[0].errors > 0, "{}", r[0].line);
    }
}

/// The generalised winding number of a closed mesh around `p` (1 inside, 0 outside): the sum
/// of the faces' solid angles (Van Oosterom and Strackee), written here, independent of the
/// library.
fn winding_number(vertices: &[DVec3], faces: &[[u32; 3]], p: DVec3) -> f64 {
    let mut total = 0.0;
    for f in faces {
        let [a, b, c] = f.map(|v| vertices[v as usize] - p);
        let (la, lb, lc) = (a.length(), b.length(), c.length());
        let num = a.dot(b.cross(c));
        let den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
        total += 2.0 * num.atan2(den);
    }
    total / (4.0 * std::f64::consts::PI)
}

#[test]
fn levels_of_detail_are_valid_crowns_shrinking_from_coarse_to_tight() {
    let mut scans = vec![Path::new(env!("CARGO_MANIFEST_DIR")).join("data/sample_tree.xyz")];
    scans.extend(common::data::scan("rtwig_coffeetree_leafoff.txt"));
    let dir = tempfile::tempdir().unwrap();
    for scan in &scans {
        let name = scan.file_name().unwrap().to_string_lossy().into_owned();
        let cloud = read_points(scan).unwrap();
        let points = cloud.points.clone();
        let levels = crownshape::reconstruct_lod(cloud, &Params::default(), 4).unwrap();
        assert_eq!(levels.len(), 4);
        assert!(
            levels[3].local().is_none(),
            "{name}: the coarsest is the global crown"
        );
        let mut table = Vec::new();
        for (k, crown) in levels.iter().enumerate() {
            let what = format!("{name} level {k}");
            assert!(crown.is_valid(), "{what}: {:?}", crown.validity());
            assert_eq!(crown.validity().uncovered_points, 0, "{what}");
            let mesh = crown.mesh();
            let check = common::mesh_check::check_mesh(&mesh.vertices, &mesh.faces);
            assert!(check.is_closed_oriented_manifold(), "{what}: {check:?}");
            assert!((check.signed_volume - crown.volume()).abs() < 1e-6 * crown.volume());
            let hits =
                common::self_intersection::find_self_intersections(&mesh.vertices, &mesh.faces, 5);
            assert!(hits.is_empty(), "{what}: self-intersecting faces {hits:?}");
            // Every point is a vertex or inside: the winding number of a sample of them.
            let on: std::collections::HashSet<[u64; 3]> = mesh
                .vertices
                .iter()
                .map(|v| v.to_array().map(f64::to_bits))
                .collect();
            for p in points.iter().step_by(points.len() / 300 + 1) {
                if !on.contains(&p.to_array().map(f64::to_bits)) {
                    let w = winding_number(&mesh.vertices, &mesh.faces, *p);
                    assert!(w > 0.5, "{what}: point {p} outside (winding {w})");
                }
            }
            table.push((
                crown.alpha0().unwrap_or(crown.alpha()),
                mesh.faces.len(),
                crown.volume(),
            ));
        }
        eprintln!("{name}: levels (alpha0 or alpha, faces, volume) {table:?}");
        for w in table.windows(2) {
            assert!(
                w[0].2 <= w[1].2 * (1.0 + 1e-12),
                "{name}: volumes {table:?}"
            );
            assert!(w[0].0 < w[1].0, "{name}: radii {table:?}");
        }
        // The command line: one glTF with MSFT_lod, levels tight to coarse, the report's table.
        let glb = dir.path().join(format!("{name}.glb"));
        let report = dir.path().join(format!("{name}.json"));
        let o = Command::new(env!("CARGO_BIN_EXE_crownshape"))
            .arg("reconstruct")
            .arg(scan)
            .arg("-o")
            .arg(&glb)
            .args(["--lod", "4", "--report"])
            .arg(&report)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let nodes = reload(&glb);
        assert_eq!(
            nodes.len(),
            1,
            "one node in the scene, the others its levels"
        );
        assert_eq!(nodes[0].levels.len(), 4);
        for (k, (level, crown)) in nodes[0].levels.iter().zip(&levels).enumerate() {
            assert_same_triangles(&format!("{name} level {k}"), crown.mesh(), level, 1e-3);
            // Coloured by alpha at every level, the global one at its one alpha.
            let alpha = level.alpha.as_ref().expect("_ALPHA");
            assert_eq!(alpha.len(), 3 * crown.mesh().faces.len());
        }
        let r: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
        let lod = r["lod"].as_array().expect("the report's levels");
        assert_eq!(lod.len(), 4);
        for (l, crown) in lod.iter().zip(&levels) {
            assert_eq!(l["faces"].as_u64(), Some(crown.mesh().faces.len() as u64));
            assert_eq!(l["volume"].as_f64(), Some(crown.volume()));
        }
        assert_valid(&[glb]);
        // Or one file per level.
        let ply = dir.path().join(format!("{name}.ply"));
        let o = Command::new(env!("CARGO_BIN_EXE_crownshape"))
            .arg("reconstruct")
            .arg(scan)
            .arg("-o")
            .arg(&ply)
            .args(["--lod", "3", "-q"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        for k in 0..3 {
            let level = read_mesh(&dir.path().join(format!("{name}.lod{k}.ply"))).unwrap();
            assert!(!level.faces.is_empty());
        }
    }
}

#[test]
fn the_forest_scene_has_a_node_per_crown_named_by_its_id() {
    let Some(plot) = common::data::scan("lidr_mixedconifer_als_plot.laz") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let run = |out: &Path, threads: &str| {
        let o = Command::new(env!("CARGO_BIN_EXE_crownshape"))
            .arg("forest")
            .arg(&plot)
            .arg("-o")
            .arg(out)
            .args(["--format", "glb", "--threads", threads, "-q"])
            .output()
            .unwrap();
        assert_eq!(
            o.status.code(),
            Some(4),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
    };
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    run(&a, "1");
    run(&b, "2");
    let scene = std::fs::read(a.join("crowns.glb")).unwrap();
    assert_eq!(
        scene,
        std::fs::read(b.join("crowns.glb")).unwrap(),
        "any thread count"
    );
    let csv = std::fs::read_to_string(a.join("crowns.csv")).unwrap();
    let ok: Vec<&str> = csv
        .lines()
        .skip(1)
        .filter(|l| l.split(',').nth(1) == Some("ok"))
        .map(|l| l.split(',').next().unwrap())
        .collect();
    let nodes = reload(&a.join("crowns.glb"));
    let names: Vec<&str> = nodes.iter().map(|n| n.name.as_str()).collect();
    assert_eq!(names, ok, "one node per crown, in the table's order");
    // Each node is its tree's mesh, in the plot's coordinates.
    for (node, id) in nodes.iter().zip(&ok).step_by(40) {
        let tree = read_mesh(&a.join(format!("trees/{id}.glb")).with_extension("glb"));
        assert!(tree.is_err(), "glTF is written, not read");
        let tree = gltf::Gltf::open(a.join(format!("trees/{id}.glb"))).unwrap();
        assert_eq!(tree.document.nodes().count(), 1);
        assert!(!node.levels[0].faces.is_empty());
    }
    let mut files: Vec<PathBuf> = vec![a.join("crowns.glb")];
    files.extend(
        ok.iter()
            .take(5)
            .map(|id| a.join(format!("trees/{id}.glb"))),
    );
    assert_valid(&files);
    // --resume cannot rebuild the scene: refused up front.
    let o = Command::new(env!("CARGO_BIN_EXE_crownshape"))
        .arg("forest")
        .arg(&plot)
        .arg("-o")
        .arg(&a)
        .args(["--format", "glb", "--resume"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--resume"));
}
