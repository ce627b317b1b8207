//! Ctrl-C and SIGTERM end the run cleanly: unfinished output files are removed, existing ones
//! are left as they were, a message says so, and the exit code is 128 + the signal (130, 143).
//!
//! A thread waits for the signal (signal-hook's iterator: the handler itself only writes to a
//! pipe), then removes every temporary file in flight while holding the writers' registry lock,
//! so no write can rename its file into place in between, and ends the process with `_exit`
//! (through signal-hook's safe wrapper): no destructors run while other threads may be inside
//! CGAL or TBB.

use signal_hook::consts::{SIGINT, SIGTERM};
use signal_hook::iterator::Signals;

use crownshape::output::remove_temp_files_then;

use super::exit;

/// A line the current command adds to the interruption message (what was kept, how to go on).
static HINT: std::sync::OnceLock<String> = std::sync::OnceLock::new();

/// Set the line the interruption message ends with.
pub fn set_hint(hint: String) {
    let _ = HINT.set(hint);
}

/// Starts the signal thread. Without it (if the handler cannot be installed) the signals keep
/// their default action: the process ends at once, and temporary files may be left behind, but
/// never a damaged output.
pub fn install() {
    let Ok(mut signals) = Signals::new([SIGINT, SIGTERM]) else {
        return;
    };
    let _ = std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || {
            if let Some(signal) = signals.forever().next() {
                let (name, code) = if signal == SIGINT {
                    ("interrupted (SIGINT)", exit::INTERRUPTED)
                } else {
                    ("terminated (SIGTERM)", exit::TERMINATED)
                };
                remove_temp_files_then(|removed| {
                    eprintln!(
                        "crownshape: {name}: removed {removed} unfinished output file(s); \
                         existing outputs are untouched"
                    );
                    if let Some(hint) = HINT.get() {
                        eprintln!("crownshape: {hint}");
                    }
                    signal_hook::low_level::exit(i32::from(code))
                })
            }
        });
}
