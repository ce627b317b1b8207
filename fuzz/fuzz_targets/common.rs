//! The bodies of the reader and pipeline fuzz targets, shared by the targets (`#[path]`) and by
//! `tests/fuzz_regressions.rs`, which replays every input kept under `fuzz/regressions/` through
//! them in a normal `cargo test`.
#![allow(dead_code)]

use std::collections::HashSet;
use std::fmt::Write;
use std::path::Path;

use crownshape::alpha_search::Criterion;
use crownshape::output::{encode_mesh, MeshFormat, WriteOptions};
use crownshape::pipeline::{prepare_with, Search};
use crownshape::points::{
    read_points_from, Cloud, Format, ReadError, MAX_COORDINATE, MIN_COORDINATE,
};
use crownshape::triangulation::{check_invariants, Backend};

/// Quiet, not aborting, for panics inside the readers' guarded third-party parsers (they become
/// `ReadError::ParserPanicked`, as for a user); libFuzzer's aborting hook for every other panic.
pub fn init() {
    crownshape::points::quiet_parser_panics();
}

/// What every reader promises: an error names the file; a cloud is non-empty, every coordinate
/// finite and in range, at least four distinct points.
pub fn check_read(name: &Path, result: &Result<Cloud, ReadError>) {
    match result {
        Err(e) => {
            assert_eq!(e.path(), name, "{e}");
            let msg = e.to_string();
            assert!(
                msg.starts_with(&name.display().to_string()),
                "the message names the file first: {msg}"
            );
        }
        Ok(cloud) => {
            assert!(cloud.points.len() >= 4);
            for p in &cloud.points {
                for v in p.to_array() {
                    assert!(v.is_finite(), "{p}");
                    let m = v.abs();
                    assert!(
                        m == 0.0 || (MIN_COORDINATE..=MAX_COORDINATE).contains(&m),
                        "{p}"
                    );
                }
            }
            let first = cloud.points[0];
            assert!(cloud.points.iter().any(|&p| p != first));
        }
    }
}

fn bits(points: &[glam::DVec3]) -> Vec<[u64; 3]> {
    points
        .iter()
        .map(|p| p.to_array().map(f64::to_bits))
        .collect()
}

/// `read_text`: any bytes read as a text file; a cloud written back as text reads back bit for
/// bit.
pub fn read_text(data: &[u8]) -> Result<Cloud, ReadError> {
    let name = Path::new("fuzz.xyz");
    let result = read_points_from(data, Format::Text, name);
    check_read(name, &result);
    if let Ok(cloud) = &result {
        let mut text = String::new();
        for p in &cloud.points {
            // Display is the shortest decimal that parses back to the same f64.
            writeln!(text, "{} {} {}", p.x, p.y, p.z).unwrap();
        }
        let again = read_points_from(text.as_bytes(), Format::Text, name).unwrap();
        assert_eq!(bits(&again.points), bits(&cloud.points));
    }
    result
}

/// `read_ply`: any bytes read as a PLY file.
pub fn read_ply(data: &[u8]) -> Result<Cloud, ReadError> {
    let name = Path::new("fuzz.ply");
    let result = read_points_from(data, Format::Ply, name);
    check_read(name, &result);
    if let Ok(cloud) = &result {
        assert_eq!(cloud.format, Format::Ply);
    }
    result
}

/// `read_las`: the first byte picks the extension (`.las` or `.laz`; the header decides the
/// compression either way), the rest is the file.
pub fn read_las(data: &[u8]) -> Option<Result<Cloud, ReadError>> {
    let (&mode, bytes) = data.split_first()?;
    let (format, name) = if mode % 2 == 0 {
        (Format::Las, Path::new("fuzz.las"))
    } else {
        (Format::Laz, Path::new("fuzz.laz"))
    };
    let result = read_points_from(bytes, format, name);
    check_read(name, &result);
    if let Ok(cloud) = &result {
        assert!(matches!(cloud.format, Format::Las | Format::Laz));
    }
    Some(result)
}

/// Larger clouds only slow the pipeline target down; the readers have their own targets.
pub const PIPELINE_MAX_POINTS: usize = 400;

/// `pipeline`: the first byte picks the reader (even: text, odd: PLY), the rest is the file; an
/// accepted cloud of at most [`PIPELINE_MAX_POINTS`] goes through the whole pipeline. Returns the
/// number of crown faces when a crown was found.
pub fn pipeline(data: &[u8]) -> Option<usize> {
    let (&mode, bytes) = data.split_first()?;
    let (format, name) = if mode % 2 == 0 {
        (Format::Text, Path::new("fuzz.xyz"))
    } else {
        (Format::Ply, Path::new("fuzz.ply"))
    };
    let result = read_points_from(bytes, format, name);
    check_read(name, &result);
    let cloud = result.ok()?;
    if cloud.points.len() > PIPELINE_MAX_POINTS {
        return None;
    }
    let prepared = prepare_with(&cloud.points, Backend::Rust, 1)
        .unwrap_or_else(|e| panic!("an accepted cloud must triangulate: {e}"));
    if let Err(e) = check_invariants(&prepared.triangulation, &prepared.recentred.points) {
        panic!("invariants: {e}");
    }
    let crown = prepared
        .crown(Search::Exact, Criterion::default(), &mut |_| {})
        .ok()?;
    assert!(crown.found.valid && crown.found.report.is_valid_crown());
    // The volume is a sum of double determinants: a valid but nearly flat crown (four points
    // an ulp off one plane; found by this target) has a volume that rounds to 0, or a hair below.
    let extent = cloud.points.iter().fold(0.0f64, |m, p| {
        m.max((*p - cloud.points[0]).abs().max_element())
    });
    assert!(
        crown.volume.is_finite() && crown.volume >= -1e-12 * extent.powi(3),
        "volume {} for extent {extent}",
        crown.volume
    );
    assert!(crown.area.is_finite() && crown.area > 0.0, "{}", crown.area);

    // Closed and consistently oriented: every directed edge once, and its reverse once.
    let mut directed = HashSet::new();
    for f in &crown.faces {
        for k in 0..3 {
            let e = (f[k], f[(k + 1) % 3]);
            assert!(e.0 != e.1, "degenerate face {f:?}");
            assert!(directed.insert(e), "directed edge {e:?} twice");
        }
    }
    for &(a, b) in &directed {
        assert!(directed.contains(&(b, a)), "open edge ({a}, {b})");
    }

    let mesh = prepared.mesh(&crown);
    for (k, &i) in crown.vertex_points.iter().enumerate() {
        assert_eq!(bits(&[mesh.vertices[k]]), bits(&[cloud.points[i as usize]]));
    }
    let mut ply = Vec::new();
    encode_mesh(
        &mut ply,
        &mesh,
        MeshFormat::Ply,
        &WriteOptions::default(),
        name,
    )
    .unwrap_or_else(|e| panic!("encoding a valid crown: {e}"));
    let back = read_points_from(&ply, Format::Ply, Path::new("mesh.ply"))
        .unwrap_or_else(|e| panic!("the mesh's PLY reads back: {e}"));
    assert_eq!(bits(&back.points), bits(&mesh.vertices));
    Some(crown.faces.len())
}
