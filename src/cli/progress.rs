//! Progress on stderr: spinners for stages that cannot report, a bar for the alpha sweep. Drawn
//! only on a terminal and never with `--quiet`.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::Duration;

use crownshape::{Progress, Stage};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// `--verbose`: stages are also announced as plain lines.
static VERBOSE: AtomicBool = AtomicBool::new(false);

/// Turn the plain stage lines of `--verbose` on or off.
pub fn set_verbose(on: bool) {
    VERBOSE.store(on, Ordering::Relaxed);
}

/// Announce a stage on its own line when `--verbose` is on (never with `--quiet`).
pub fn note(quiet: bool, message: &str) {
    if !quiet && VERBOSE.load(Ordering::Relaxed) {
        eprintln!("crownshape: {message}");
    }
}

/// A stage's progress indicator.
pub struct Indicator {
    bar: ProgressBar,
}

impl Indicator {
    /// A spinner with `message`, ticking by itself.
    pub fn spinner(quiet: bool, message: &str) -> Indicator {
        note(quiet, message);
        let bar = ProgressBar::with_draw_target(None, target(quiet));
        bar.set_style(
            ProgressStyle::with_template("{spinner} {msg} {elapsed}")
                .unwrap_or_else(|_| ProgressStyle::default_spinner()),
        );
        bar.set_message(message.to_string());
        bar.enable_steady_tick(Duration::from_millis(120));
        Indicator { bar }
    }

    /// A bar from 0 to 1000 with `message`.
    pub fn bar(quiet: bool, message: &str) -> Indicator {
        note(quiet, message);
        let bar = ProgressBar::with_draw_target(Some(1000), target(quiet));
        bar.set_style(
            ProgressStyle::with_template("{msg} [{bar:40}] {percent}% {elapsed}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        bar.set_message(message.to_string());
        Indicator { bar }
    }

    /// A bar of `total` trees, with the points per second and the time left.
    pub fn trees(quiet: bool, total: u64) -> Indicator {
        let bar = ProgressBar::with_draw_target(Some(total), target(quiet));
        bar.set_style(
            ProgressStyle::with_template(
                "trees [{bar:40}] {pos}/{len} {msg} {elapsed}, about {eta} left",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        Indicator { bar }
    }

    /// One more item done; `message` replaces the bar's message.
    pub fn advance(&self, message: String) {
        self.bar.inc(1);
        self.bar.set_message(message);
    }

    /// Print a line above the bar (or plainly where no bar is drawn).
    pub fn println(&self, line: &str) {
        if self.bar.is_hidden() {
            eprintln!("{line}");
        } else {
            self.bar.println(line);
        }
    }

    /// Set the fraction done, in `[0, 1]`.
    pub fn set_fraction(&self, f: f64) {
        self.bar.set_position((f.clamp(0.0, 1.0) * 1000.0) as u64);
    }

    /// Remove the indicator from the terminal.
    pub fn finish(self) {
        self.bar.finish_and_clear();
    }
}

fn target(quiet: bool) -> ProgressDrawTarget {
    if quiet {
        ProgressDrawTarget::hidden()
    } else {
        // indicatif draws nothing when stderr is not a terminal.
        ProgressDrawTarget::stderr()
    }
}

/// The library's progress events drawn as indicators: a bar for a stage that reports fractions,
/// a spinner for the others.
pub fn reporter(quiet: bool) -> impl Fn(Progress) + Send + Sync + 'static {
    let current: Mutex<Option<Indicator>> = Mutex::new(None);
    move |event| {
        let mut current = current.lock().unwrap_or_else(|e| e.into_inner());
        match event {
            Progress::Started(stage) => {
                let message = stage.describe();
                // The search reports fractions; the other stages cannot.
                *current = Some(if matches!(stage, Stage::Search(_)) {
                    Indicator::bar(quiet, &message)
                } else {
                    Indicator::spinner(quiet, &message)
                });
            }
            Progress::Fraction(f) => {
                if let Some(indicator) = current.as_ref() {
                    indicator.set_fraction(f);
                }
            }
            Progress::Finished(_) => {
                if let Some(indicator) = current.take() {
                    indicator.finish();
                }
            }
            // Events a newer library adds are not drawn.
            _ => {}
        }
    }
}
