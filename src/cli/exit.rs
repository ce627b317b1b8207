//! The exit codes, in one place.

use std::process::ExitCode;

/// Success.
pub const SUCCESS: u8 = 0;
/// The search found no alpha meeting the criterion (nothing was written).
pub const NO_VALID_ALPHA: u8 = 1;
/// Bad input or usage: unreadable or invalid point cloud, bad arguments, unwritable output.
pub const BAD_INPUT: u8 = 2;
/// Internal or resource error: over `--max-points` or `--max-memory`, a backend failure, a bug
/// (a panic is caught and reported with this code).
pub const INTERNAL: u8 = 3;
/// `forest`: some trees failed (each has a row with its reason); the others were written.
pub const SOME_TREES_FAILED: u8 = 4;
/// Interrupted by SIGINT (Ctrl-C): 128 + 2, as shells report it. Unfinished outputs are removed.
pub const INTERRUPTED: u8 = 130;
/// Terminated by SIGTERM: 128 + 15.
pub const TERMINATED: u8 = 143;

/// The exit codes as `--help` shows them (README has the same table).
pub const HELP: &str = "Exit codes:
  0    success
  1    no alpha in [A, B] meets the criterion (nothing is written)
  2    bad input or usage: unreadable or invalid point cloud (the message names the file and
       the line or point), bad arguments, unwritable output, output would overwrite the input
  3    internal or resource error: over --max-points or --max-memory, a backend failure, a bug
  4    forest: some trees failed (their rows in crowns.csv say why); every other tree was
       written
  130  interrupted (Ctrl-C, SIGINT): unfinished outputs are removed, existing files are left
       as they were
  143  terminated (SIGTERM): the same";

/// The process exit code for one of the constants above.
pub fn code(c: u8) -> ExitCode {
    ExitCode::from(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_are_distinct_and_clap_usage_errors_match_bad_input() {
        let all = [
            SUCCESS,
            NO_VALID_ALPHA,
            BAD_INPUT,
            INTERNAL,
            SOME_TREES_FAILED,
            INTERRUPTED,
            TERMINATED,
        ];
        for (i, a) in all.iter().enumerate() {
            for b in &all[i + 1..] {
                assert_ne!(a, b);
            }
        }
        // clap exits with 2 on usage errors: the same code as bad input.
        let err = <super::super::args::Cli as clap::Parser>::try_parse_from(["crownshape", "nope"])
            .unwrap_err();
        assert_eq!(err.exit_code(), i32::from(BAD_INPUT));
        // The help lists every code.
        for c in all {
            assert!(HELP.contains(&format!("\n  {c} ")), "{c}");
        }
    }
}
