//! Graph planners. `graph` is the reachability graph (petgraph inside):
//! waypoints, directed edges weighted by a learned distance, pruning by +∞
//! costs, shortest paths, count-based exploration and growth from
//! exploration trajectories. `distance` measures goals with the learner's
//! values (d^π, or steps) or TC-RGL's network; `planner` is the controller
//! the runtime drives: RGL, PO-RGL, TC-RGL, SoRB and SGM.

pub mod distance;
pub mod graph;
pub mod kinds;
pub mod order;
pub mod orderers;
pub mod planner;

pub use planner::{Change, Kind, Outcome, Planner, Settings, Target, Task, TcSettings};
