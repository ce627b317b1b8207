//! Fuzz target for the PLY reader (ASCII and binary): a cloud that meets the reader's promises
//! or an error naming the file, never a panic. See `common.rs`.
//!
//! Run: `cd fuzz && RUSTC_BOOTSTRAP=1 cargo fuzz run read_ply corpus/read_ply seeds/read_ply`.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    common::init();
    let _ = common::read_ply(data);
});
