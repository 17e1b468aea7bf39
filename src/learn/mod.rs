//! Learning: the data side of the learners, independent of any network
//! library — replay buffers, hindsight relabelling, goal-conditioned inputs
//! (concatenation or TILO) and exploration schedules. The networks and
//! update rules (candle) build on these.

pub mod agent;
pub mod checkpoint;
pub mod dqn;
pub mod her;
pub mod input;
pub mod net;
mod offpolicy;
pub mod optim;
pub mod pg;
pub mod random;
pub mod replay;
pub mod sac;
pub mod schedule;
pub mod tc;
pub mod threads;
