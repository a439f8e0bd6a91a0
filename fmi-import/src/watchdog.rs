//! `fmi2DoStep` with a time limit, for steps that may never return.
//!
//! FMI 2.0 gives an importer no way to interrupt a call in progress (`fmi2CancelStep` is for
//! asynchronous steps only, FMI 2.0.5 §4.2.4, and the importer could not call it while the step
//! holds the instance anyway). So the step runs on a thread of its own and the caller waits for
//! it at most the limit. A step still running then is left to itself: its instance is
//! *abandoned* ([`crate::Phase::Abandoned`]): no FMI function is called on it again, it is never
//! freed, and everything the running call may touch stays alive for the life of the process
//! (the loaded binary, the callbacks, the log environment), because the thread holds them.
//!
//! A program that abandoned an instance should end without running the exit handlers of the
//! libraries still loaded (the stuck thread is still inside one of them), after removing the
//! extraction folders ([`crate::remove_extraction_folders`]); [`abandoned_instances`] tells it.

use std::os::raw::c_int;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{mpsc, Arc};
use std::time::Duration;

use crate::ffi::{CallbackFunctions, Component};
use crate::logging::LogEnv;
use crate::shared::Shared;

static ABANDONED: AtomicUsize = AtomicUsize::new(0);

/// How many instances of this process were abandoned by a step that did not return within its
/// limit (their calls may still be running).
pub fn abandoned_instances() -> usize {
    ABANDONED.load(Ordering::Relaxed)
}

/// Everything a running `fmi2DoStep` may use, kept alive by the thread that makes the call.
pub(crate) struct StepCall {
    pub shared: Arc<Shared>,
    pub callbacks: Arc<CallbackFunctions>,
    pub log_env: Arc<LogEnv>,
    pub component: Component,
    pub time: f64,
    pub step: f64,
}

// SAFETY: the call is the only use of `component` while it runs: the instance that owns it waits
// for the result and, when it gives up waiting, never calls the FMU again (FMI 2.0.5 §2.1 allows
// an instance to be called from another thread as long as calls are not concurrent). The
// callbacks and the log environment are only kept alive here, never read; the log environment
// is itself thread-safe (a mutex).
unsafe impl Send for StepCall {}

impl StepCall {
    /// Makes the call; what it used is released only when it returned (for a step that never
    /// returns, never).
    fn run(self) -> c_int {
        // SAFETY: a valid component (see above); plain values.
        let raw = unsafe { (self.shared.api.do_step)(self.component, self.time, self.step, 0) };
        drop((self.callbacks, self.log_env, self.shared));
        raw
    }
}

/// What became of a step with a limit.
pub(crate) enum Outcome {
    /// The step returned this raw status within the limit.
    Returned(c_int),
    /// The step was still running at the limit (the thread making it is left running).
    StillRunning,
}

/// Runs the step on a thread of its own and waits for it at most `limit`.
///
/// # Errors
/// The operating system refused to start a thread (the step was not made).
pub(crate) fn do_step(call: StepCall, limit: Duration) -> std::io::Result<Outcome> {
    let (done, result) = mpsc::sync_channel(1);
    std::thread::Builder::new()
        .name("fmi2DoStep".into())
        .spawn(move || {
            // The caller may have stopped waiting: then nobody reads this.
            let _ = done.send(call.run());
        })?;
    Ok(match result.recv_timeout(limit) {
        Ok(raw) => Outcome::Returned(raw),
        // Still running at the limit, or (disconnected) the thread ended without sending, which
        // only a foreign unwind out of the FMU could cause: either way nothing about the
        // instance is known any more.
        Err(mpsc::RecvTimeoutError::Timeout | mpsc::RecvTimeoutError::Disconnected) => {
            ABANDONED.fetch_add(1, Ordering::Relaxed);
            Outcome::StillRunning
        }
    })
}
