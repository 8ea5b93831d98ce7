//! Writing to standard output without panicking when it is closed.
//!
//! `println!` panics when the reader of a pipe has gone (`phorce model ... | head -1`). The
//! commands print through [`text`] instead: once the output is closed, the rest of it is
//! dropped quietly and the command carries on to its end, so that the files it writes are
//! complete and its exit code is its own (an audit's verdict survives `| head`); any other
//! write error exits 2 with a message.

use std::io::{ErrorKind, Write as _};
use std::sync::atomic::{AtomicBool, Ordering};

use super::EXIT_BAD_INPUT;

/// Set once a write found standard output closed: later output is dropped.
static CLOSED: AtomicBool = AtomicBool::new(false);

/// Writes `s` to standard output and flushes it (see the module docs for a closed output).
pub fn text(s: &str) {
    if CLOSED.load(Ordering::Relaxed) {
        return;
    }
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(s.as_bytes()).and_then(|()| out.flush()) {
        if e.kind() == ErrorKind::BrokenPipe {
            CLOSED.store(true, Ordering::Relaxed);
            return;
        }
        let _ = writeln!(
            std::io::stderr(),
            "error: cannot write to standard output: {e}"
        );
        std::process::exit(EXIT_BAD_INPUT);
    }
}

/// Writes `s` and a newline to standard output (see [`text`]).
pub fn line(s: &str) {
    let mut owned = String::with_capacity(s.len() + 1);
    owned.push_str(s);
    owned.push('\n');
    text(&owned);
}

/// `println!` through [`line`]: never panics on a closed standard output.
#[macro_export]
#[doc(hidden)]
macro_rules! say {
    () => { $crate::cli::output::line("") };
    ($($t:tt)*) => { $crate::cli::output::line(&format!($($t)*)) };
}
