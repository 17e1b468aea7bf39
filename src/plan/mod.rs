//! Graph planners. `graph` is the reachability graph of RGL (petgraph
//! inside): waypoints, directed edges weighted by the policy's distance,
//! pruning by +∞ costs, shortest paths, count-based exploration and
//! growth from exploration trajectories. The planners that drive it (RGL,
//! PO-RGL, TC-RGL, SoRB, SGM) and their place in the runtime build on it.

pub mod graph;
