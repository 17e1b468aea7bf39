//! Snapshot kinds: what `every N steps: snapshot KIND` draws.
//!
//! `graph` keeps the planner's graph (drawn into `graphs/`); `trajectories`
//! runs a few greedy test episodes of their own and keeps their paths
//! (drawn over the maze or arena into `trajectories/`). Like a metric, a
//! kind knows nothing of agents or envs: the runtime does the work.

use crate::signature::params::{component, int, p};
use crate::signature::{Default as D, Family, Signature};
use crate::spec::Params;

/// A snapshot kind as the registry lists it.
pub struct SnapshotDescriptor {
    pub signature: fn() -> Signature,
    /// The test episodes one snapshot runs (0 for `graph`), for the cost model.
    pub episodes: fn(Params<'_>) -> u64,
}

/// The most test episodes one `trajectories` snapshot may draw.
pub const MAX_TRAJECTORIES: i64 = 32;

/// The default of `trajectories(episodes:)`.
pub const DEFAULT_TRAJECTORIES: i64 = 5;

pub static GRAPH: SnapshotDescriptor = SnapshotDescriptor {
    signature: || {
        component(
            "graph",
            Family::Snapshot,
            "the planner's graph over the maze (nodes, finite and pruned edges, the plan), drawn to graphs/AGENT-seedK-stepN.png and .svg",
            vec![],
        )
    },
    episodes: |_| 0,
};

pub static TRAJECTORIES: SnapshotDescriptor = SnapshotDescriptor {
    signature: || {
        component(
            "trajectories",
            Family::Snapshot,
            "greedy test episodes of their own random stream (training and metrics are left as they were), their paths drawn over the maze or arena to trajectories/AGENT-seedK-stepN.png and .svg",
            vec![p(
                "episodes",
                int(1, MAX_TRAJECTORIES),
                D::Int(DEFAULT_TRAJECTORIES),
                "test episodes drawn, 1 to 32",
            )],
        )
    },
    episodes: |p| super::episodes_of(&p, "episodes"),
};
