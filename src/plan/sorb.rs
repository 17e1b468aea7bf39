//! SoRB (Eysenbach et al. 2019): the graph is built once, on `nodes` states
//! drawn uniformly from everything the agent visited in pretraining, with
//! an edge wherever the policy predicts at most `max_edge` steps (values
//! read as steps); a training task reaches the env's goal, and the graph
//! stays fixed.

use rand::Rng as _;

use super::distance::Scale;
use super::kinds::{replans, PlannerDescriptor};
use super::planner::PlannerKind;
use super::planner::Settings;
use super::variant::{Shared, Variant};
use crate::learn::learner::{LearnError, Learner};
use crate::signature::params::{component, p, positive, positive_int};
use crate::signature::{Default as D, Family};

/// A uniform sample of `nodes` of the P(s) recorded, by reservoir
/// sampling on the planner's stream (SoRB's and SGM's candidate nodes).
#[derive(Default)]
pub(crate) struct Reservoir {
    /// The sample, row-major.
    pub goals: Vec<f32>,
    seen: u64,
}

impl Reservoir {
    pub fn record(&mut self, shared: &mut Shared, achieved: &[f32]) {
        self.seen += 1;
        let (cap, gd) = (shared.s.nodes, shared.goal_dim);
        if self.goals.len() < cap * gd {
            self.goals.extend_from_slice(achieved);
        } else {
            let k = shared.rng.random_range(0..self.seen) as usize;
            if k < cap {
                self.goals[k * gd..(k + 1) * gd].copy_from_slice(achieved);
            }
        }
    }
}

/// Values as predicted steps under the policy's discount (SoRB, SGM).
pub(crate) fn steps(s: &Settings) -> Scale {
    Scale::Steps { gamma: s.gamma }
}

/// SoRB.
#[derive(Default)]
pub(crate) struct Sorb {
    reservoir: Reservoir,
}

impl Variant for Sorb {
    fn prunes(&self) -> bool {
        false
    }

    fn scale(&self, s: &Settings) -> Scale {
        steps(s)
    }

    fn direct_limit(&self, s: &Settings) -> (&'static str, f32) {
        ("max_edge", s.max_edge)
    }

    fn record(&mut self, shared: &mut Shared, achieved: &[f32], _first: bool) {
        self.reservoir.record(shared, achieved);
    }

    fn prepare(&mut self, shared: &mut Shared, learner: &mut dyn Learner, _uniform: &[f32]) -> Result<(), LearnError> {
        let limit = shared.s.max_edge;
        shared.complete_graph(learner, &self.reservoir.goals, |d| d <= limit);
        Ok(())
    }
}

/// The planner as the registry lists it.
pub static SORB: PlannerDescriptor = PlannerDescriptor {
    signature: || {
        component(
            "sorb",
            Family::Planner,
            "search on the replay buffer: a graph over random buffer states",
            vec![
                p("nodes", positive_int(), D::Int(1000), "buffer states in the graph"),
                p(
                    "max_edge",
                    positive(),
                    D::Float(5.0),
                    "longest edge, in predicted steps",
                ),
                p("reach_steps", positive_int(), D::Int(20), "steps allowed per subgoal (and for the final goal); the planner's tasks end by these, not by the env's `max_steps`"),
                replans(),
            ],
        )
    },
    kind: PlannerKind::Sorb,
};
