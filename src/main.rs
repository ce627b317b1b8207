//! The `crownshape` command line; see `crownshape --help`.

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
