//! Fuzz target for the LAS/LAZ reader: a cloud that meets the reader's promises or an error
//! naming the file, never a panic that escapes (panics inside the `las`/`laz` crates are caught
//! by the reader's guard and become `ReadError::ParserPanicked`, as they do for a user), and no
//! allocation beyond libFuzzer's limit. See `common.rs`.
//!
//! Run: `cd fuzz && RUSTC_BOOTSTRAP=1 cargo fuzz run read_las corpus/read_las seeds/read_las`.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    common::init();
    let _ = common::read_las(data);
});
