//! Every input the fuzz targets found a failure with, replayed through the same target bodies
//! (`fuzz/fuzz_targets/common.rs`) in a normal test run, so CI keeps them fixed. The inputs live in
//! `fuzz/regressions/<target>/`; see docs/FUZZING.md.

use std::path::{Path, PathBuf};

use crownshape::points::ReadError;

#[path = "../fuzz/fuzz_targets/common.rs"]
mod common;

/// The inputs kept for `target`, sorted by name.
fn inputs(target: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/regressions")
        .join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map(|d| d.filter_map(|e| e.ok()).map(|e| e.path()).collect())
        .unwrap_or_default();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let bytes = std::fs::read(&p).unwrap();
            (p, bytes)
        })
        .collect()
}

#[test]
fn read_text_regressions() {
    common::init();
    for (path, bytes) in inputs("read_text") {
        eprintln!("{}", path.display());
        let _ = common::read_text(&bytes);
    }
}

#[test]
fn read_ply_regressions() {
    common::init();
    for (path, bytes) in inputs("read_ply") {
        eprintln!("{}", path.display());
        let _ = common::read_ply(&bytes);
    }
}

#[test]
fn read_las_regressions() {
    common::init();
    let kept = inputs("read_las");
    assert!(!kept.is_empty(), "the layer-size OOM input is kept");
    for (path, bytes) in kept {
        eprintln!("{}", path.display());
        let result = common::read_las(&bytes).expect("non-empty input");
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if name.starts_with("oom-layer-size") {
            // Refused by the chunk check before `laz` allocates the layer (up to 4 GiB).
            let err = result.as_ref().expect_err(&name);
            assert!(
                matches!(err, ReadError::LasHeader { problem, .. } if problem.contains("past the end of the file")),
                "{name}: {err:?}"
            );
        }
        if name.starts_with("stack-overflow") {
            // laz recurses once per decoded "switch sequence" symbol: deep enough here to
            // overflow a 2 MiB test-thread stack (and the fuzzer's 8 MiB main stack under ASan)
            // before the data runs out. On the reader's deep-stack decoder thread it ends in an
            // error: the data's end (`LasTruncated`), or the stack bound ("recursed too deep").
            let err = result.as_ref().expect_err(&name);
            let text = chain(err);
            assert!(
                text.contains("recursed too deep") || matches!(err, ReadError::LasTruncated { .. }),
                "{name}: {text}"
            );
        }
    }
}

/// An error and its sources, one string.
fn chain(err: &dyn std::error::Error) -> String {
    let mut out = err.to_string();
    let mut source = err.source();
    while let Some(s) = source {
        out.push_str(": ");
        out.push_str(&s.to_string());
        source = s.source();
    }
    out
}

#[test]
fn pipeline_regressions() {
    common::init();
    for (path, bytes) in inputs("pipeline") {
        eprintln!("{}", path.display());
        let _ = common::pipeline(&bytes);
    }
}
