//! Every input the fuzz targets found a failure with, replayed through the same target bodies
//! (`fuzz/fuzz_targets/common.rs`) in a normal test run, so CI keeps them fixed. The inputs live in
//! `fuzz/regressions/<target>/`; see docs/FUZZING.md.

use std::path::{Path, PathBuf};

use crownshape::points::ReadError;

#[path = "../fuzz/fuzz_targets/common.rs"]
mod common;

/// The inputs kept for `target`, sorted by name. A regression test with nothing to replay
/// proves nothing, so a missing or empty folder fails the test.
fn inputs(target: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/regressions")
        .join(target);
    let entries = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("no inputs for {target}: {}: {e}", dir.display()));
    let mut files: Vec<PathBuf> = entries.map(|e| e.unwrap().path()).collect();
    assert!(
        !files.is_empty(),
        "no inputs for {target}: {} is empty",
        dir.display()
    );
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
#[should_panic(expected = "no inputs for no_such_target")]
fn a_missing_regression_folder_fails() {
    inputs("no_such_target");
}

/// Replays a reader's kept inputs: each keeps the reader's promises (checked inside `read`),
/// and the file's name says the outcome it must have: `refused-*` an error, `accepted-*` a
/// cloud.
fn replay_reader(target: &str, read: fn(&[u8]) -> Result<crownshape::Cloud, ReadError>) {
    common::init();
    for (path, bytes) in inputs(target) {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let result = read(&bytes);
        eprintln!("{name}: {:?}", result.as_ref().map(|c| c.points.len()));
        if name.starts_with("refused-") {
            assert!(result.is_err(), "{name} was read as a cloud");
        } else {
            assert!(
                name.starts_with("accepted-"),
                "{name}: say refused- or accepted-"
            );
            assert!(result.is_ok(), "{name}: {}", chain(&result.unwrap_err()));
        }
    }
}

#[test]
fn read_text_regressions() {
    replay_reader("read_text", common::read_text);
}

#[test]
fn read_ply_regressions() {
    replay_reader("read_ply", common::read_ply);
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
