//! reach: a declarative experiment language for goal-based RL navigation.
//!
//! See `ARCHITECTURE.md` for the layers and their invariants.
//!
//! No `unwrap` or `expect` on anything a user controls: faults are
//! [`diag::Diagnostic`]s (or errors that become one). The few invariants
//! that may panic carry a named `#[allow]` with the reason.
#![deny(clippy::unwrap_used, clippy::expect_used)]

/// `println!` that never panics: when stdout is closed (`reach run … | head`)
/// the line is dropped. What it reports is already on disk; a run must not
/// die of its own progress report.
#[macro_export]
macro_rules! outln {
    ($($arg:tt)*) => {{
        use ::std::io::Write as _;
        let _ = ::std::writeln!(::std::io::stdout(), $($arg)*);
    }};
}

/// `print!` that never panics (see [`outln!`]).
#[macro_export]
macro_rules! out {
    ($($arg:tt)*) => {{
        use ::std::io::Write as _;
        let mut stdout = ::std::io::stdout();
        let _ = ::std::write!(stdout, $($arg)*);
        let _ = stdout.flush();
    }};
}

/// `eprintln!` that never panics: a closed stderr drops the line, so
/// progress printed by a training thread cannot stop the training.
#[macro_export]
macro_rules! errln {
    ($($arg:tt)*) => {{
        use ::std::io::Write as _;
        let _ = ::std::writeln!(::std::io::stderr(), $($arg)*);
    }};
}

pub mod app;
pub mod build;
pub mod check;
pub mod diag;
pub mod durable;
pub mod embed;
pub mod env;
pub mod learn;
pub mod live;
pub mod metric;
pub mod plan;
pub mod registry;
pub mod render;
pub mod repl;
pub mod results;
pub mod reward;
pub mod rng;
pub mod run;
pub mod signature;
pub mod space;
pub mod span;
pub mod spec;
pub mod stdlib;
pub mod syntax;
pub mod world;
