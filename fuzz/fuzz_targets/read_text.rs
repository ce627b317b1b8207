//! Fuzz target for the text reader: any bytes give a cloud that meets the reader's promises
//! (non-empty, finite, in range, four distinct points spanning 3D) or an error naming the file,
//! never a panic; a cloud written back as text reads back bit for bit. See `common.rs`.
//!
//! Run: `cd fuzz && RUSTC_BOOTSTRAP=1 cargo fuzz run read_text corpus/read_text seeds/read_text`.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    common::init();
    let _ = common::read_text(data);
});
