//! A closed stdout ends the program quietly, as other command-line tools do:
//! `ies decompose --json | head -1` exits 0 with nothing on stderr.
//!
//! Rust ignores SIGPIPE, so a write to a closed pipe fails with `ErrorKind::BrokenPipe`. A
//! subcommand that writes with `writeln!` returns that error up its chain (possibly inside a
//! `serde_json::Error`); [`is_broken_pipe`] finds it there. `println!` panics instead;
//! [`quiet_broken_pipe_panics`] turns exactly that panic into a silent exit 0.

use std::error::Error;
use std::io::ErrorKind;

/// Whether `err` or one of its causes is a failed write to a closed pipe.
pub fn is_broken_pipe(err: &(dyn Error + 'static)) -> bool {
    let mut current: Option<&(dyn Error + 'static)> = Some(err);
    while let Some(e) = current {
        let kind = e
            .downcast_ref::<std::io::Error>()
            .map(std::io::Error::kind)
            .or_else(|| {
                e.downcast_ref::<serde_json::Error>()
                    .and_then(serde_json::Error::io_error_kind)
            });
        if kind == Some(ErrorKind::BrokenPipe) {
            return true;
        }
        current = e.source();
    }
    false
}

/// Installs a panic hook that exits 0 without a message when the panic is `println!`'s
/// "failed printing to stdout" on a broken pipe; every other panic is reported as before.
pub fn quiet_broken_pipe_panics() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let payload = info.payload();
        let message = payload
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| payload.downcast_ref::<&str>().copied())
            .unwrap_or("");
        if message.starts_with("failed printing to stdout") && message.contains("Broken pipe") {
            std::process::exit(0);
        }
        default(info);
    }));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, thiserror::Error)]
    #[error("writing the report")]
    struct Wrapper(#[source] std::io::Error);

    #[test]
    fn finds_a_broken_pipe_anywhere_in_the_chain() {
        let pipe = || std::io::Error::from(ErrorKind::BrokenPipe);
        assert!(is_broken_pipe(&pipe()));
        assert!(is_broken_pipe(&Wrapper(pipe())));
        let json = serde_json::Error::io(pipe());
        assert!(is_broken_pipe(&json));
        assert!(!is_broken_pipe(&Wrapper(std::io::Error::from(
            ErrorKind::PermissionDenied
        ))));
    }
}
