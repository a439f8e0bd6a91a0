//! An error and its causes as one line of text, for messages and result files. Apart from the
//! error types so that a module that only prints errors need not depend on what they name.

use std::error::Error;

/// `error` and its causes on one line, each cause once (a cause whose text its parent already
/// shows is left out).
pub fn error_chain(error: &dyn Error) -> String {
    let mut text = error.to_string();
    let mut source = error.source();
    while let Some(cause) = source {
        let c = cause.to_string();
        if !text.contains(&c) {
            text.push_str(": ");
            text.push_str(&c);
        }
        source = cause.source();
    }
    text
}
