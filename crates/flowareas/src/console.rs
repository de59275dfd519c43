//! Messages to stdout and stderr that never panic.
//!
//! `println!` and `eprintln!` panic when the stream is closed (EPIPE, e.g.
//! `flowareas mesh ... 2>&1 | head -1` or `| true`), which would abort the command half-way
//! with exit status 101 and leave its files unwritten. A message nobody reads is not an
//! error of the command: these macros write with `writeln!` and drop a write error, so the
//! command finishes its files and exits with its own status.

/// Like `println!`, but a closed or failing stdout is ignored.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

/// Like `print!`, but a closed or failing stdout is ignored.
macro_rules! say_raw {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($arg)*);
    }};
}

/// Like `eprintln!`, but a closed or failing stderr is ignored.
macro_rules! tell {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}
