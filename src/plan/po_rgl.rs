//! PO-RGL: the graph is built once, before training, on `nodes` goals
//! drawn uniformly over free space, with an edge wherever d^π is at most
//! `eta_edge`; a training task reaches the env's goal through the graph,
//! and a failed traversal prunes its edge.

use super::kinds::{rgl_params, PlannerDescriptor};
use super::planner::PlannerKind;
use super::planner::Settings;
use super::variant::{Shared, Variant};
use crate::learn::learner::{LearnError, Learner};
use crate::signature::params::{component, p, positive_int};
use crate::signature::{Default as D, Family};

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

/// The planner as the registry lists it.
pub static PO_RGL: PlannerDescriptor = PlannerDescriptor {
    signature: || {
        let mut po = vec![p(
            "nodes",
            positive_int(),
            D::Int(200),
            "initial nodes drawn uniformly over free space (reach's choice; not in the code)",
        )];
        // PO-RGL never grows, so `bridge` and `travelled` (rules of `grow`) are not its parameters
        po.extend(
            rgl_params()
                .into_iter()
                .filter(|p| p.name != "bridge" && p.name != "travelled"),
        );
        component(
            "po_rgl",
            Family::Planner,
            "pruning-only RGL: N nodes drawn over free space, edges only pruned",
            po,
        )
    },
    kind: PlannerKind::PoRgl,
};
