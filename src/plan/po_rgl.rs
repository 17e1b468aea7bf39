//! PO-RGL: the graph is built once, before training, on `nodes` goals
//! drawn uniformly over free space, with an edge wherever d^π is at most
//! `eta_edge`; a training task reaches the env's goal through the graph,
//! and a failed traversal prunes its edge.

use super::planner::Settings;
use super::variant::{Shared, Variant};
use crate::learn::agent::{LearnError, Learner};

/// PO-RGL.
pub(crate) struct PoRgl;

impl Variant for PoRgl {
    fn uniform_goals(&self, s: &Settings) -> usize {
        s.nodes
    }

    fn prepare(&mut self, shared: &mut Shared, learner: &mut dyn Learner, uniform: &[f32]) -> Result<(), LearnError> {
        let goals = &uniform[..uniform.len().min(shared.s.nodes * shared.goal_dim)];
        let limit = shared.s.eta_edge;
        shared.complete_graph(learner, goals, |d| d <= limit);
        Ok(())
    }
}
