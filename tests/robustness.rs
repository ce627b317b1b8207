//! Seeded mutation tests: damaged files of every format must give errors, never panics.
//!
//! Each sample file is written in memory, then copies with a few random bytes overwritten (often
//! in the header) and some cut short are read back. The one known escape is the `laz` decoder,
//! which asserts on corrupt compressed data; the readers' guard turns that into
//! [`ReadError::ParserPanicked`], and these tests check that nothing else ever needs it.
//!
//! Only the public reader API is used; the LAS files come from the helper `hostile.rs` uses too.

use std::path::Path;

use glam::DVec3;

use crownshape::points::{read_points, ReadError};

mod common;

use common::las::las_bytes;
use common::synthetic::SplitMix64;

fn sample_points(n: usize) -> Vec<DVec3> {
    (0..n)
        .map(|i| {
            let t = i as f64;
            DVec3::new(
                5e5 + (t * 0.37) % 12.0,
                5e6 + (t * 0.91) % 9.0,
                (t * 0.13) % 20.0,
            )
        })
        .collect()
}

/// The LAS (or, `compressed`, LAZ) file the damage starts from: 500 georeferenced points.
fn good_las(compressed: bool) -> Vec<u8> {
    let points: Vec<[f64; 3]> = sample_points(500).iter().map(|p| p.to_array()).collect();
    las_bytes(&points, (1, 4), [5e5, 5e6, 0.0], compressed)
}

fn ply_bytes(binary: bool) -> Vec<u8> {
    let format = if binary { "binary_big_endian" } else { "ascii" };
    let mut out = format!(
        "ply\nformat {format} 1.0\nelement vertex 40\nproperty float x\nproperty double y\n\
         property float z\nproperty uchar red\nelement face 8\n\
         property list uchar int vertex_indices\nend_header\n"
    )
    .into_bytes();
    for (i, p) in sample_points(40).iter().enumerate() {
        if binary {
            out.extend((p.x as f32).to_be_bytes());
            out.extend(p.y.to_be_bytes());
            out.extend((p.z as f32).to_be_bytes());
            out.push(i as u8);
        } else {
            out.extend(format!("{} {} {} {i}\n", p.x as f32, p.y, p.z as f32).bytes());
        }
    }
    for _ in 0..8 {
        if binary {
            out.push(3);
            for j in 0..3i32 {
                out.extend(j.to_be_bytes());
            }
        } else {
            out.extend(b"3 0 1 2\n");
        }
    }
    out
}

fn text_bytes() -> Vec<u8> {
    let mut out = b"X Y Z intensity\n".to_vec();
    for (i, p) in sample_points(60).iter().enumerate() {
        out.extend(format!("{}\t{},{};{i}\n", p.x, p.y, p.z).bytes());
    }
    out
}

/// Reads `rounds` damaged copies of `good` and returns the panics the guard caught.
fn mutate_and_read(dir: &Path, name: &str, good: &[u8], rounds: usize, seed: u64) -> Vec<String> {
    let mut rng = SplitMix64(seed);
    let path = dir.join(name);
    let mut panics = Vec::new();
    for round in 0..rounds {
        let mut bytes = good.to_vec();
        for _ in 0..1 + rng.below(6) as usize {
            // Half of the damage lands in the first 400 bytes, where the headers are.
            let pos = if rng.below(2) == 0 {
                rng.below(400.min(bytes.len()) as u64) as usize
            } else {
                rng.below(bytes.len() as u64) as usize
            };
            if let Some(b) = bytes.get_mut(pos) {
                *b = rng.next_u64() as u8;
            }
        }
        if round % 4 == 0 {
            let keep = rng.below(bytes.len() as u64) as usize;
            bytes.truncate(keep);
        }
        std::fs::write(&path, &bytes).unwrap();
        match read_points(&path) {
            Err(ReadError::ParserPanicked {
                library, message, ..
            }) => {
                panics.push(format!("{library}: {message}"));
            }
            Err(e) => assert_eq!(e.path(), path, "{e}"),
            Ok(cloud) => assert!(!cloud.points.is_empty()),
        }
    }
    panics
}

#[test]
fn damaged_text_and_ply_files_are_errors_not_panics() {
    let dir = tempfile::tempdir().unwrap();
    for (name, good) in [
        ("t.xyz", text_bytes()),
        ("a.ply", ply_bytes(false)),
        ("b.ply", ply_bytes(true)),
    ] {
        let panics = mutate_and_read(dir.path(), name, &good, 300, 11);
        assert!(panics.is_empty(), "{name}: {panics:?}");
    }
}

#[test]
fn damaged_las_files_are_errors_not_panics() {
    let dir = tempfile::tempdir().unwrap();
    let good = good_las(false);
    let panics = mutate_and_read(dir.path(), "m.las", &good, 300, 12);
    assert!(panics.is_empty(), "{panics:?}");
}

#[test]
fn damaged_laz_files_are_errors_and_only_the_laz_decoder_panics() {
    let dir = tempfile::tempdir().unwrap();
    let good = good_las(true);
    let panics = mutate_and_read(dir.path(), "m.laz", &good, 300, 13);
    // laz 0.13 asserts in its arithmetic decoder on corrupt data; anything else is new.
    for p in &panics {
        assert!(p.starts_with("las: assertion failed"), "{p}");
    }
}
