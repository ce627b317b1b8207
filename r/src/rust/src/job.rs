//! A reconstruction running on rayon's pool while R waits for it in short steps (`R/job.R`), so
//! that R sees Ctrl-C between the steps and can raise the library's cancel flag. The pool's
//! threads live on from call to call, so their allocator arenas stay warm, as a Rust caller's
//! thread does. A panic in the work is a failure, never a crash of R.

use std::panic::AssertUnwindSafe;
use std::sync::mpsc::{channel, Receiver, RecvTimeoutError};
use std::time::Duration;

use crownshape::forest::table::Row;
use crownshape::{Cancel, Crown};
use extendr_api::prelude::*;

use crate::convert::Failure;

/// What a job gives.
pub enum Outcome {
    /// One crown.
    Crown(Box<Result<Crown, Failure>>),
    /// A forest's rows, the inputs' CRS and the table's alpha column.
    Forest(Result<(Vec<Row>, Option<String>, &'static str), Failure>),
    /// The work panicked.
    Panicked(Failure),
}

/// A running or finished job.
pub struct Job {
    done: Receiver<Outcome>,
    cancel: Cancel,
    result: Option<Outcome>,
}

impl Job {
    /// Start `work` on rayon's global pool; the job as an R external pointer.
    pub fn start(cancel: Cancel, work: impl FnOnce() -> Outcome + Send + 'static) -> Robj {
        let (tx, rx) = channel();
        rayon::spawn(move || {
            let outcome = std::panic::catch_unwind(AssertUnwindSafe(work)).unwrap_or_else(|p| {
                let what = p
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| p.downcast_ref::<String>().cloned())
                    .unwrap_or_default();
                Outcome::Panicked(Failure::new(
                    "crownshape_error",
                    format!("crownshape panicked (a bug; please report it): {what}"),
                ))
            });
            // R may have let go of the job (an error between start and wait): nothing to tell.
            let _ = tx.send(outcome);
        });
        let job = Job {
            done: rx,
            cancel,
            result: None,
        };
        ExternalPtr::new(job).into()
    }

    /// Wait up to `ms` milliseconds; whether the job is done.
    pub fn wait(&mut self, ms: u64) -> bool {
        if self.result.is_some() {
            return true;
        }
        match self.done.recv_timeout(Duration::from_millis(ms)) {
            Ok(outcome) => {
                self.result = Some(outcome);
                true
            }
            Err(RecvTimeoutError::Timeout) => false,
            Err(RecvTimeoutError::Disconnected) => {
                self.result = Some(Outcome::Panicked(Failure::new(
                    "crownshape_error",
                    "the job ended without a result".to_string(),
                )));
                true
            }
        }
    }

    /// Raise the cancel flag and wait until the work has stopped (at the library's next check:
    /// between a crown's stages, between a forest's trees).
    pub fn cancel(&mut self) {
        self.cancel.cancel();
        if self.result.is_none() {
            self.result = self.done.recv().ok();
        }
    }

    /// The result, once: `None` before the job is done or after it was taken.
    pub fn take(&mut self) -> Option<Outcome> {
        self.result.take()
    }
}
