//! The `crownshape` command line; see `crownshape --help`.
#![deny(unsafe_code)]

mod cli;

/// mimalloc instead of the system allocator for the command line (the library leaves the
/// choice to its callers). The forest's thousands of small crowns, grown on every core, ran
/// 8% faster on two threads and peaked lower with it (docs/BENCHMARKS.md); a single big cloud
/// runs the same.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> std::process::ExitCode {
    cli::main()
}
