//! Turning errors into one message and an exit code.
//!
//! Bad input — a malformed file, a value out of range, an output that would overwrite an
//! input — exits with 2; anything else (an I/O failure while writing, a bug) with 1. A panic
//! is a bug: it is reported in one line, without a backtrace, and exits with 1.

use std::process::ExitCode;

/// Marks an error as the user's input being wrong (exit code 2).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct BadInput(pub String);

/// Shorthand: an input error with this message.
pub fn bad_input(message: impl Into<String>) -> anyhow::Error {
    BadInput(message.into()).into()
}

/// True when the error (or one of its causes) is about the input rather than morphkit.
fn is_input_error(e: &anyhow::Error) -> bool {
    e.chain()
        .any(|c| c.is::<BadInput>() || morphkit::is_input_error(c))
}

/// Prints `error: …` (with its causes) and returns the exit code.
pub fn report(e: &anyhow::Error) -> ExitCode {
    eprintln!("error: {}", message(e));
    ExitCode::from(if is_input_error(e) { 2 } else { 1 })
}

/// The error and its causes in one line. A cause whose text the line holds already (an
/// error that quotes its source, as "cannot read: No such file…" does) is not repeated.
fn message(e: &anyhow::Error) -> String {
    let mut message = e.to_string();
    for cause in e.chain().skip(1) {
        let cause = cause.to_string();
        if !message.contains(&cause) {
            message.push_str(": ");
            message.push_str(&cause);
        }
    }
    message
}

/// Reports a panic as an internal error in one line.
pub fn install_panic_hook() {
    std::panic::set_hook(Box::new(|info| {
        let location = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        let payload = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_default();
        eprintln!("error: internal failure{location}: {payload} (this is a bug in morphkit; please report it)");
        std::process::exit(1);
    }));
}

#[cfg(test)]
mod tests {
    use super::*;
    use anyhow::Context;

    #[test]
    fn a_cause_is_not_repeated() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        let quoting = morphkit::raster::io::ImageIoError::Read {
            file: "a.png".into(),
            source: io,
        };
        let e = anyhow::Error::from(quoting).context("warping");
        assert_eq!(message(&e), "warping: a.png: cannot read: no such file");
        let e = Err::<(), _>(bad_input("inner"))
            .context("outer")
            .unwrap_err();
        assert_eq!(message(&e), "outer: inner");
    }
}
