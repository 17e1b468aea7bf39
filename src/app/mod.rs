//! The application layer: what the CLI and the REPL do with a checked
//! script, above the checker, the runtime and the renderer.

pub mod named;
