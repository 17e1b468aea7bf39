//! SGM (Emmons et al. 2020): SoRB's candidates, merged by two-way
//! consistency (`prune`, in steps) before edges up to `max_edge` steps are
//! added; a training task reaches the env's goal, and a failed traversal
//! removes its edge (cleanup).

use petgraph::graph::NodeIndex;

use super::distance::Scale;
use super::kinds::{replans, PlannerDescriptor};
use super::planner::PlannerKind;
use super::planner::Settings;
use super::sorb::{steps, Reservoir};
use super::variant::{Shared, Variant};
use crate::learn::learner::{LearnError, Learner};
use crate::signature::params::{component, p, positive, positive_int};
use crate::signature::{Default as D, Family};

/// SGM.
#[derive(Default)]
pub(crate) struct Sgm {
    reservoir: Reservoir,
}

impl Variant for Sgm {
    fn scale(&self, s: &Settings) -> Scale {
        steps(s)
    }

    fn direct_limit(&self, s: &Settings) -> (&'static str, f32) {
        ("max_edge", s.max_edge)
    }

    fn record(&mut self, shared: &mut Shared, achieved: &[f32], _first: bool) {
        self.reservoir.record(shared, achieved);
    }

    /// The candidates merged by two-way consistency, then edges up to `max_edge`.
    fn prepare(&mut self, shared: &mut Shared, learner: &mut dyn Learner, _uniform: &[f32]) -> Result<(), LearnError> {
        let goals = &self.reservoir.goals;
        let gd = shared.goal_dim;
        let n = goals.len() / gd;
        let d = shared.matrix(learner, goals);
        let kept = two_way_consistent(&d, n, shared.s.prune);
        let ids: Vec<NodeIndex> = kept
            .iter()
            .map(|&i| shared.graph.add_node(goals[i * gd..(i + 1) * gd].to_vec()))
            .collect();
        for (a, &i) in kept.iter().enumerate() {
            for (b, &j) in kept.iter().enumerate() {
                if i != j && d[i * n + j] <= shared.s.max_edge {
                    shared.graph.link(ids[a], ids[b], f64::from(d[i * n + j]));
                }
            }
        }
        Ok(())
    }
}

/// SGM's node merging (Emmons et al. 2020): candidates in order, each kept
/// unless some kept node is two-way consistent with it, i.e. both
/// max_w |d(c, w) − d(v, w)| and max_w |d(w, c) − d(w, v)| over the kept
/// nodes w are at most `tau`. `d` is the n×n distance matrix.
pub fn two_way_consistent(d: &[f32], n: usize, tau: f32) -> Vec<usize> {
    let mut kept: Vec<usize> = Vec::new();
    for c in 0..n {
        let redundant = kept.iter().any(|&v| {
            kept.iter()
                .all(|&w| (d[c * n + w] - d[v * n + w]).abs() <= tau && (d[w * n + c] - d[w * n + v]).abs() <= tau)
        });
        if !redundant {
            kept.push(c);
        }
    }
    kept
}

/// The planner as the registry lists it.
pub static SGM: PlannerDescriptor = PlannerDescriptor {
    signature: || {
        component(
            "sgm",
            Family::Planner,
            "sparse graphical memory: SoRB with two-way-consistency pruning and edge cleanup",
            vec![
                p("nodes", positive_int(), D::Int(1000), "candidate buffer states"),
                p(
                    "prune",
                    positive(),
                    D::Float(2.0),
                    "two-way consistency threshold for merging nodes",
                ),
                p(
                    "max_edge",
                    positive(),
                    D::Float(9.0),
                    "longest edge, in predicted steps",
                ),
                p("reach_steps", positive_int(), D::Int(20), "steps allowed per subgoal (and for the final goal); the planner's tasks end by these, not by the env's `max_steps`"),
                replans(),
            ],
        )
    },
    kind: PlannerKind::Sgm,
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_way_consistency_merges_interchangeable_candidates_only() {
        // 0 and 1 are interchangeable (same distances to everything); 2 is far from both
        let d = [
            0.0, 0.2, 5.0, //
            0.2, 0.0, 5.1, //
            5.0, 5.1, 0.0,
        ];
        assert_eq!(two_way_consistent(&d, 3, 0.5), vec![0, 2]);
        assert_eq!(two_way_consistent(&d, 3, 0.05), vec![0, 1, 2]);
    }
}
