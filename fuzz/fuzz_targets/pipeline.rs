//! Fuzz target for the whole pipeline on small clouds: bytes -> reader -> recentring -> pure-Rust
//! triangulation -> classification -> exact alpha search -> mesh -> binary PLY, read back.
//!
//! Invariants: a cloud the reader accepts always triangulates (the door's checks are exactly the
//! triangulation's preconditions) into a triangulation that passes the invariant checker; the
//! search either fails with its typed error or returns a valid crown: a closed, consistently
//! oriented 2-manifold with positive finite volume and area whose vertices are input points bit
//! for bit, and its encoded PLY reads back to the same vertices. See `common.rs`.
//!
//! Run: `cd fuzz && RUSTC_BOOTSTRAP=1 cargo fuzz run pipeline corpus/pipeline seeds/pipeline`.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    common::init();
    let _ = common::pipeline(data);
});
