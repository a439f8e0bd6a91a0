//! Panics inside the FMU go to the instance's logger, never to stderr.
//!
//! Every entry point runs its body through [`catch`]. The first call installs, once per process
//! (per copy of the Rust standard library: the cdylib `ies.so` carries its own, so a Rust host
//! that loads it keeps its hook untouched), a panic hook that chains to the hook found at
//! installation: a panic on a thread that is inside [`catch`] is recorded for the caller, which
//! logs it through the FMI logger; any other panic goes to the previous hook as before. A host
//! that links this crate as a Rust library and sets its own hook after the FMU's was installed
//! replaces it (the FMU's panics then reach that hook); hooks set before are kept.

use std::any::Any;
use std::cell::{Cell, RefCell};
use std::panic::{self, AssertUnwindSafe, PanicHookInfo};
use std::sync::Once;

thread_local! {
    /// How many [`catch`] calls are active on this thread.
    static DEPTH: Cell<u32> = const { Cell::new(0) };
    /// The message of the last panic caught on this thread, with its location.
    static LAST: RefCell<Option<String>> = const { RefCell::new(None) };
}

static INSTALL: Once = Once::new();

fn describe(info: &PanicHookInfo<'_>) -> String {
    let text = payload_text(info.payload());
    match info.location() {
        Some(l) => format!("{text} at {}:{}", l.file(), l.line()),
        None => text,
    }
}

/// The text of a panic payload (`&str` or `String`; otherwise a placeholder).
#[must_use]
pub fn payload_text(payload: &(dyn Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic payload".to_owned())
}

/// Installs the chaining hook (once per process).
pub fn install() {
    INSTALL.call_once(|| {
        let previous = panic::take_hook();
        panic::set_hook(Box::new(move |info| {
            if DEPTH.with(Cell::get) > 0 {
                let text = describe(info);
                LAST.with(|last| *last.borrow_mut() = Some(text));
            } else {
                previous(info);
            }
        }));
    });
}

/// Runs `body`; a panic becomes `Err` with its message and location, written nowhere.
pub fn catch<R>(body: impl FnOnce() -> R) -> Result<R, String> {
    install();
    DEPTH.with(|d| d.set(d.get() + 1));
    let result = panic::catch_unwind(AssertUnwindSafe(body));
    DEPTH.with(|d| d.set(d.get().saturating_sub(1)));
    result.map_err(|payload| {
        LAST.with(|last| last.borrow_mut().take())
            .unwrap_or_else(|| payload_text(payload.as_ref()))
    })
}
