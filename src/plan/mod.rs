//! Graph planners. `graph` is the reachability graph (petgraph inside):
//! waypoints, directed edges weighted by a learned distance, pruning by +∞
//! costs, shortest paths, count-based exploration and growth from
//! exploration trajectories. `distance` measures goals with the learner's
//! values (d^π, or steps) or TC-RGL's network; `planner` is the controller
//! the runtime drives, and `variant` the trait for what its variants
//! decide, one file each: `rgl`, `po_rgl`, `tc_rgl`, `sorb`, `sgm`.

pub mod amdp;
pub mod distance;
pub mod graph;
pub mod kinds;
pub mod order;
pub mod orderers;
pub mod planner;
pub mod po_rgl;
pub mod rgl;
pub mod sgm;
pub mod skill_graph;
pub mod skill_planner;
pub mod sorb;
pub mod tc_rgl;
mod variant;

pub use planner::{Change, Direct, Outcome, Planner, PlannerKind, Settings, Target, Task};
pub use sgm::two_way_consistent;
pub use tc_rgl::TcSettings;
