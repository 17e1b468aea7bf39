//! What a planner variant decides, behind one trait, and the state every
//! variant shares.
//!
//! The controller in `planner.rs` owns tasks, subgoal following, replanning
//! and the graph's bookkeeping; it asks its [`Variant`] only what differs:
//! whether training tasks explore and grow the graph, whether a failed
//! traversal prunes its edge, how values become distances, how near a goal
//! must be to be pursued directly, what pretraining data to keep, how to
//! build the first graph, and whether it measures with a distance of its
//! own. Each variant is one file: `rgl.rs`, `po_rgl.rs`, `tc_rgl.rs`,
//! `sorb.rs`, `sgm.rs`.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use petgraph::graph::NodeIndex;

use super::distance::{Scale, ValueDistance};
use super::graph::{Distance, ReachGraph};
use super::planner::Settings;
use crate::learn::learner::{LearnError, Learner};
use crate::rng::Rng;

/// What differs between planners. Every method but `record`, `prepare` and
/// `distance` answers from the settings alone. The defaults: training tasks
/// pursue the env's goal, failed edges are pruned, distances are d^π, goals
/// within `eta_edge` are pursued directly, nothing is kept from pretraining
/// and the graph starts empty.
pub(crate) trait Variant: Send {
    /// Whether training tasks have no goal of their own: they explore from
    /// the least explored node, and `finish` grows the graph from what they
    /// visited (RGL's Algorithm 1). Otherwise they pursue the env's goal.
    fn grows(&self) -> bool {
        false
    }

    /// Whether a failed training traversal prunes its edge.
    fn prunes(&self) -> bool {
        true
    }

    /// How the learner's values become distances, until `prepare` (which
    /// normalises a [`Scale::Normalised`] by the widest completed
    /// pretraining episode).
    fn scale(&self, s: &Settings) -> Scale {
        Scale::Normalised {
            norm: 1.0 / (1.0 - s.gamma).max(1e-6),
        }
    }

    /// The distance below which a goal is pursued directly, and the
    /// parameter that sets it.
    fn direct_limit(&self, s: &Settings) -> (&'static str, f32) {
        ("eta_edge", s.eta_edge)
    }

    /// How many goals drawn uniformly over free space `prepare` wants.
    fn uniform_goals(&self, _s: &Settings) -> usize {
        0
    }

    /// A state of the policy's training; `first` marks an episode's start.
    fn record(&mut self, _shared: &mut Shared, _achieved: &[f32], _first: bool) {}

    /// The policy is final: fit a distance of the variant's own and build
    /// the first graph. `uniform` holds `uniform_goals` goals, row-major.
    fn prepare(
        &mut self,
        _shared: &mut Shared,
        _learner: &mut dyn Learner,
        _uniform: &[f32],
    ) -> Result<(), LearnError> {
        Ok(())
    }

    /// A distance of the variant's own, used instead of d^π once there is one.
    fn distance(&mut self) -> Option<&mut dyn Distance> {
        None
    }
}

/// What every planner holds: its settings, the graph, how states are made
/// from goals (P̄), the distance scale, its random stream and the
/// pretraining episodes the policy completed.
pub(crate) struct Shared {
    pub s: Settings,
    pub graph: ReachGraph,
    pub goal_dim: usize,
    pub template: Vec<f32>,
    pub goal_dims: Vec<usize>,
    pub scale: Scale,
    pub rng: Rng,
    /// Pretraining episodes the policy completed: start observations and goals.
    pub success_obs: Vec<f32>,
    pub success_goals: Vec<f32>,
    /// Set by the run's stall guard: long work (building or growing the
    /// graph) stops at its next unit.
    pub halt: Arc<AtomicBool>,
}

impl Shared {
    /// d^π from `learner`'s values at P̄(g).
    pub fn values<'a>(&'a self, learner: &'a mut dyn Learner) -> ValueDistance<'a> {
        ValueDistance {
            learner,
            template: &self.template,
            goal_dims: &self.goal_dims,
            scale: self.scale,
        }
    }

    /// Run `f` on the graph with the distance `own`, or d^π without one.
    pub fn with_distance<R>(
        &mut self,
        own: Option<&mut dyn Distance>,
        learner: &mut dyn Learner,
        f: impl FnOnce(&mut ReachGraph, &mut dyn Distance, &Settings) -> R,
    ) -> R {
        match own {
            Some(d) => f(&mut self.graph, d, &self.s),
            None => {
                let mut d = ValueDistance {
                    learner,
                    template: &self.template,
                    goal_dims: &self.goal_dims,
                    scale: self.scale,
                };
                f(&mut self.graph, &mut d, &self.s)
            }
        }
    }

    /// d^π between every ordered pair of `goals` (row-major n×n).
    pub fn matrix(&self, learner: &mut dyn Learner, goals: &[f32]) -> Vec<f32> {
        let gd = self.goal_dim;
        let n = goals.len() / gd;
        let mut out = vec![0f32; n * n];
        let mut d = self.values(learner);
        // one row of pairs per call keeps memory at O(n)
        let mut from = Vec::with_capacity(n * gd);
        let mut to = Vec::with_capacity(n * gd);
        for i in 0..n {
            if self.halt.load(Ordering::Relaxed) {
                break; // the job is being stopped: the rest is never used
            }
            from.clear();
            to.clear();
            for j in 0..n {
                from.extend_from_slice(&goals[i * gd..(i + 1) * gd]);
                to.extend_from_slice(&goals[j * gd..(j + 1) * gd]);
            }
            d.distances(&from, &to, n, &mut out[i * n..(i + 1) * n]);
        }
        out
    }

    /// Nodes at `goals`, an edge i → j wherever `keep(d^π(i, j))`.
    pub fn complete_graph(&mut self, learner: &mut dyn Learner, goals: &[f32], keep: impl Fn(f32) -> bool) {
        let gd = self.goal_dim;
        let n = goals.len() / gd;
        let d = self.matrix(learner, goals);
        if self.halt.load(Ordering::Relaxed) {
            return;
        }
        let ids: Vec<NodeIndex> = (0..n)
            .map(|i| self.graph.add_node(goals[i * gd..(i + 1) * gd].to_vec()))
            .collect();
        for i in 0..n {
            for j in 0..n {
                if i != j && keep(d[i * n + j]) {
                    self.graph.link(ids[i], ids[j], f64::from(d[i * n + j]));
                }
            }
        }
    }
}
