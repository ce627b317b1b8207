//! The exit codes, in one place.

use std::process::ExitCode;

/// Success.
pub const SUCCESS: u8 = 0;
/// The search found no alpha meeting the criterion (nothing was written).
pub const NO_VALID_ALPHA: u8 = 1;
/// Bad input or usage: unreadable or invalid point cloud, bad arguments, unwritable output.
pub const BAD_INPUT: u8 = 2;
/// Internal or resource error: a backend failure, out of memory, a bug.
pub const INTERNAL: u8 = 3;

/// The process exit code for one of the constants above.
pub fn code(c: u8) -> ExitCode {
    ExitCode::from(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_are_distinct_and_clap_usage_errors_match_bad_input() {
        let all = [SUCCESS, NO_VALID_ALPHA, BAD_INPUT, INTERNAL];
        for (i, a) in all.iter().enumerate() {
            for b in &all[i + 1..] {
                assert_ne!(a, b);
            }
        }
        // clap exits with 2 on usage errors: the same code as bad input.
        let err = <super::super::args::Cli as clap::Parser>::try_parse_from(["crownshape", "nope"])
            .unwrap_err();
        assert_eq!(err.exit_code(), i32::from(BAD_INPUT));
    }
}
