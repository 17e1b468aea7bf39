//! reach: a declarative experiment language for goal-based RL navigation.
//!
//! See `ARCHITECTURE.md` for the layers and their invariants.

pub mod diag;
pub mod span;
pub mod spec;
pub mod registry;
pub mod syntax;
