//! What a maze picture shows, as plain data: the maze and its overlays
//! (trajectories, a planner's graph, a grid world's agent) in map coordinates.

use serde::{Deserialize, Serialize};

use crate::spec;

/// What to draw: a maze and the overlays on it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    pub maze: spec::Maze,
    /// Paths taken, drawn on top of everything, in list order.
    pub trajectories: Vec<Trajectory>,
    /// A planner's graph (RGL's reachability graph, SGM's, SoRB's).
    pub graph: Option<Graph>,
    /// A grid world's agent (issue 18), drawn over the maze's objects.
    #[serde(default)]
    pub agent: Option<spec::GridAgent>,
}

impl Scene {
    /// The maze alone.
    pub fn new(maze: spec::Maze) -> Scene {
        Scene {
            maze,
            trajectories: Vec::new(),
            graph: None,
            agent: None,
        }
    }

    /// A grid world's state: its maze as it stands and the agent.
    pub fn of_state(state: &spec::GridState) -> Scene {
        Scene {
            agent: Some(state.agent.clone()),
            ..Scene::new(state.maze.clone())
        }
    }
}

/// A path through the maze, in map coordinates.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    pub points: Vec<spec::Point>,
    /// The goal the episode was given, if any: drawn as a diamond.
    pub goal: Option<spec::Point>,
}

/// A graph over the maze: nodes in map coordinates, edges by node index.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Graph {
    pub nodes: Vec<spec::Point>,
    pub edges: Vec<Edge>,
    /// The current plan: node indices in the order they are visited, drawn
    /// as a thick polyline over the edges. Empty when there is no plan.
    #[serde(default)]
    pub plan: Vec<usize>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Edge {
    pub from: usize,
    pub to: usize,
    /// Pruned, or failed when the agent tried it (weight +∞): drawn in red;
    /// finite edges are green.
    pub failed: bool,
}
