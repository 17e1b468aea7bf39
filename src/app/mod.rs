//! The application layer: what the command line and the REPL do, put
//! together from the checker, the runtime, the results and the live view.

pub mod named;
pub mod select;
pub mod slurm;
