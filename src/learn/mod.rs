//! Learning: the data side of the learners, independent of any network
//! library — replay buffers, hindsight relabelling, goal-conditioned inputs
//! (concatenation or TILO) and exploration schedules. The networks and
//! update rules (candle) build on these.

pub mod her;
pub mod input;
pub mod replay;
pub mod schedule;
