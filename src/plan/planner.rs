//! The graph planners: RGL (Algorithm 1 of the RGL paper), its variants
//! PO-RGL and TC-RGL, and the baselines SoRB and SGM.
//!
//! A planner is a controller the runtime drives step by step. A *task* is
//! one env episode: [`Planner::begin`] plans it from the start state (and
//! the goal, when there is one), [`Planner::next`] is called before every
//! env step with the current P(s) and answers which goal the policy should
//! pursue now (or `None`: the planner is done with this episode), and
//! [`Planner::finish`] learns from what happened. Tasks are values the
//! caller owns, so an evaluation can run in the middle of a training task.
//!
//! What the variants share, here: a [`ReachGraph`] over goal-space
//! waypoints, shortest paths computed once per task, subgoals that count as
//! reached within `eta_reach` of P(s) (goal-space distance, the reference
//! code's `tolerance_radius`), `reach_steps` steps per subgoal, replanning
//! of test tasks around their own failures. What differs is a [`Variant`],
//! one file each:
//!
//! | kind | nodes | training task | distance |
//! | --- | --- | --- | --- |
//! | RGL (`rgl.rs`) | the start, then `grow` from exploration | node on reset, count-based exploration node, follow the plan (a failed edge becomes +∞), explore `explore_steps` steps towards random goals within `explore_range`, grow | d^π |
//! | PO-RGL (`po_rgl.rs`) | `nodes` goals drawn uniformly over free space, edges below `eta_edge` | reach the env's goal through the graph, prune failed edges | d^π |
//! | TC-RGL (`tc_rgl.rs`) | as RGL | as RGL | temporal-correlation network |
//! | SoRB (`sorb.rs`) | `nodes` states drawn from everything the agent visited in pretraining, edges up to `max_edge` steps | reach the env's goal; the graph is fixed | V in steps |
//! | SGM (`sgm.rs`) | as SoRB, then nodes merged by two-way consistency (`prune`) | reach the env's goal; failed edges removed (cleanup) | V in steps |

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use petgraph::graph::NodeIndex;
use rand::SeedableRng;

use super::distance::Scale;
use super::graph::{Distance, GrowRule, ReachGraph};
use super::po_rgl::PoRgl;
use super::rgl::{Explore, Rgl};
use super::sgm::Sgm;
use super::skill_planner::{SkillPlanner, SkillSettings, SkillTarget, SkillTask, SkillVariant};
use super::sorb::Sorb;
use super::tc_rgl::{TcRgl, TcSettings};
use super::variant::{Shared, Variant};
use crate::learn::learner::{LearnError, Learner};
use crate::learn::novelty::Welford;
use crate::rng::Rng;

/// Which planner.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlannerKind {
    Rgl,
    PoRgl,
    TcRgl,
    Sorb,
    Sgm,
    SkillGraph,
}

impl PlannerKind {
    pub fn name(self) -> &'static str {
        match self {
            PlannerKind::Rgl => "rgl",
            PlannerKind::PoRgl => "po_rgl",
            PlannerKind::TcRgl => "tc_rgl",
            PlannerKind::Sorb => "sorb",
            PlannerKind::Sgm => "sgm",
            PlannerKind::SkillGraph => "skill_graph",
        }
    }

    /// What this kind decides, for `settings`.
    fn variant(self, settings: &Settings) -> Box<dyn Variant> {
        match self {
            PlannerKind::Rgl => Box::new(Rgl),
            PlannerKind::PoRgl => Box::new(PoRgl),
            PlannerKind::TcRgl => Box::new(TcRgl::new(settings.tc.clone())),
            PlannerKind::Sorb => Box::new(Sorb::default()),
            PlannerKind::Sgm => Box::new(Sgm::default()),
            PlannerKind::SkillGraph => Box::new(SkillVariant),
        }
    }
}

/// Every planner parameter (those a kind does not use are ignored).
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    pub kind: PlannerKind,
    /// RGL: a candidate farther than this from every node becomes a node.
    pub eta_node: f32,
    /// RGL, PO-RGL: nodes closer than this are linked.
    pub eta_edge: f32,
    /// Goal-space distance within which a subgoal counts as reached.
    pub eta_reach: f32,
    pub reach_steps: u32,
    /// Test tasks: how often to replan after a failed subgoal before giving up.
    pub replans: u32,
    pub explore_steps: u32,
    pub explore_range: f32,
    /// RGL: after reaching an exploration goal, draw the next one around
    /// where the agent is rather than around the exploration node.
    pub explore_chain: bool,
    /// RGL: steps spent on one exploration goal before another is drawn
    /// (0: until it is reached or the exploration ends).
    pub explore_patience: u32,
    /// RGL: `grow` keeps a near candidate that links two nodes no finite
    /// path joins ([`GrowRule::bridge`]).
    pub bridge: bool,
    /// RGL: `grow` calls a candidate near a node redundant only if the agent
    /// travelled between them, passing within this radius of the node
    /// ([`GrowRule::travelled`]).
    pub travelled: Option<f32>,
    /// PO-RGL, SoRB, SGM: initial or candidate nodes.
    pub nodes: usize,
    /// SGM: two-way consistency threshold, in steps.
    pub prune: f32,
    /// SoRB, SGM: the longest edge, in predicted steps.
    pub max_edge: f32,
    /// The policy's discount (SoRB, SGM read values as steps).
    pub gamma: f32,
    pub tc: Option<TcSettings>,
    /// `skill_graph`'s own settings.
    pub skill: Option<SkillSettings>,
}

/// What the policy should do for the next step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    /// Pursue the goal written out, greedily.
    Reach,
    /// Pursue it with the learner's exploration (RGL's explore phase).
    Explore,
}

/// How a task ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Still running.
    Running,
    /// A subgoal (or the final goal) was not reached in `reach_steps`.
    Failed,
    /// RGL: the exploration node was reached and explored.
    Explored,
}

/// Why a task with a goal was planned without waypoints: the policy goes
/// straight for the goal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Direct {
    /// The goal is within reach of the start: its distance is at most the
    /// planner's direct limit (`param`, `eta_edge` or `max_edge`, of value
    /// `limit`), so no waypoint is needed.
    Near {
        distance: f32,
        param: &'static str,
        limit: f32,
    },
    /// The graph has no node to plan through.
    EmptyGraph,
    /// No path of finite edges leads from the node nearest the start
    /// (`from`) to the node nearest the goal (`to`).
    NoRoute { from: NodeIndex, to: NodeIndex },
    /// A test task that replanned: every node near the start or the goal
    /// already failed in it.
    Exhausted,
}

/// One episode's plan and progress.
#[derive(Clone, Debug)]
pub struct Task {
    training: bool,
    path: Vec<NodeIndex>,
    /// Why `path` is empty, for a task with a goal.
    direct: Option<Direct>,
    /// Index in `path` of the current subgoal; `path.len()` means the final goal.
    at: usize,
    steps: u32,
    goal: Option<Vec<f32>>,
    explore: Option<Explore>,
    /// P(s) of the states visited while exploring, row-major.
    visited: Vec<f32>,
    /// P(s) where the exploration began (empty before it does).
    origin: Vec<f32>,
    outcome: Outcome,
    /// Test tasks: edges and last nodes that failed in this task, and the replans so far.
    failed_edges: Vec<(NodeIndex, NodeIndex)>,
    failed_first: Vec<NodeIndex>,
    failed_last: Vec<NodeIndex>,
    replans: u32,
    /// Edges this task pruned.
    pruned: usize,
    /// `skill_graph`'s task.
    skill: Option<SkillTask>,
}

impl Task {
    /// The planned waypoints.
    pub fn path(&self) -> &[NodeIndex] {
        &self.path
    }

    /// Why the plan (to a goal) has no waypoints; `None` when it has some,
    /// or for a task without a goal.
    pub fn direct(&self) -> Option<Direct> {
        self.direct
    }

    pub fn outcome(&self) -> Outcome {
        self.outcome
    }

    /// `skill_graph`'s task (`None` for the other planners).
    pub fn skill(&self) -> Option<&SkillTask> {
        self.skill.as_ref()
    }
}

/// What `finish` changed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Change {
    pub nodes_added: usize,
    pub edges_pruned: usize,
    /// `skill_graph`: edges made (observed transitions, eq. 7).
    pub edges_added: usize,
}

impl Change {
    pub fn any(&self) -> bool {
        self.nodes_added + self.edges_pruned + self.edges_added > 0
    }
}

/// A graph planner: the shared controller and its variant.
pub struct Planner {
    shared: Shared,
    variant: Box<dyn Variant>,
    /// `skill_graph`: its controller, which keeps its own graph and mirrors
    /// it into `shared.graph` for the sinks.
    skill: Option<SkillPlanner>,
}

pub(crate) fn euclid(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f32>().sqrt()
}

impl Planner {
    /// A planner for goals of `goal_dim` entries, drawing from `rng` (its own stream).
    pub fn new(settings: Settings, goal_dim: usize, rng: Rng) -> Planner {
        let variant = settings.kind.variant(&settings);
        let scale = variant.scale(&settings);
        let skill = settings.skill.clone().map(|s| SkillPlanner::new(s, goal_dim));
        Planner {
            skill,
            shared: Shared {
                s: settings,
                graph: ReachGraph::new(),
                goal_dim,
                template: Vec::new(),
                goal_dims: (0..goal_dim).collect(),
                scale,
                rng,
                success_obs: Vec::new(),
                success_goals: Vec::new(),
                halt: Arc::default(),
            },
            variant,
        }
    }

    /// A flag that, once set (by the run's stall guard), stops long work
    /// such as growing the graph at its next unit.
    pub fn set_halt(&mut self, halt: Arc<AtomicBool>) {
        self.shared.halt = halt;
    }

    pub fn kind(&self) -> PlannerKind {
        self.shared.s.kind
    }

    pub fn settings(&self) -> &Settings {
        &self.shared.s
    }

    pub fn graph(&self) -> &ReachGraph {
        &self.shared.graph
    }

    /// Whether training tasks explore and grow the graph (they are begun
    /// without a goal and run to the planner's end, not the env's goal).
    pub fn grows(&self) -> bool {
        self.variant.grows()
    }

    /// Whether the policy keeps learning while the planner drives it
    /// (`skill_graph`: its options are the learner's goal-conditioned
    /// policy, trained as it plans); the others fix it after pretraining.
    pub fn learns(&self) -> bool {
        self.skill.is_some()
    }

    /// `skill_graph`'s controller.
    pub fn skill(&self) -> Option<&SkillPlanner> {
        self.skill.as_ref()
    }

    /// `skill_graph`: whether the option under way in `task` reached its
    /// subgoal at P(s) = `achieved` (the option's pseudo reward).
    pub fn option_reached(&self, task: &Task, achieved: &[f32]) -> bool {
        match (&self.skill, &task.skill) {
            (Some(sk), Some(st)) => sk.option_reached(st, achieved),
            _ => false,
        }
    }

    /// `skill_graph`: a training step reached P(s') = `achieved` with
    /// extrinsic `reward` and novelty `bonus` (the novelty module's
    /// statistics `stats`).
    pub fn stepped(&mut self, task: &mut Task, achieved: &[f32], reward: f64, bonus: f64, stats: &Welford) {
        if let (Some(sk), Some(st)) = (self.skill.as_mut(), task.skill.as_mut()) {
            sk.stepped(st, achieved, reward, bonus, stats);
        }
    }

    /// How many goals drawn uniformly over free space `prepare` wants.
    pub fn uniform_goals(&self) -> usize {
        self.variant.uniform_goals(&self.shared.s)
    }

    /// A state of the policy's training (pretraining, or flat training
    /// before the planner takes over): `first` marks an episode's start.
    pub fn record(&mut self, achieved: &[f32], first: bool) {
        self.variant.record(&mut self.shared, achieved, first);
    }

    /// A pretraining episode that reached its goal, from observation `start`.
    pub fn record_success(&mut self, start: &[f32], goal: &[f32]) {
        self.shared.success_obs.extend_from_slice(start);
        self.shared.success_goals.extend_from_slice(goal);
    }

    /// How states are made from goals (P̄): `template` is an observation
    /// of the env whose entries `goal_dims` are overwritten by the goal.
    pub fn set_template(&mut self, template: &[f32], goal_dims: &[usize]) {
        if let Some(sk) = self.skill.as_mut() {
            sk.set_template(template, goal_dims);
        }
        self.shared.template = template.to_vec();
        self.shared.goal_dims = goal_dims.to_vec();
    }

    /// The policy is final: fix the distance and build the initial graph.
    /// `uniform` holds goals drawn uniformly over free space (PO-RGL's nodes).
    pub fn prepare(&mut self, learner: &mut dyn Learner, uniform: &[f32]) -> Result<(), LearnError> {
        let sh = &mut self.shared;
        if let Scale::Normalised { norm } = sh.scale {
            let n = sh.success_goals.len() / sh.goal_dim.max(1);
            if n > 0 {
                let mut v = vec![0f32; n];
                learner.values(&sh.success_obs, &sh.success_goals, n, &mut v);
                let widest = v.iter().map(|x| -x).fold(0f32, f32::max);
                if widest.is_finite() && widest > 0.0 {
                    sh.scale = Scale::Normalised { norm: widest };
                } else {
                    sh.scale = Scale::Normalised { norm };
                }
            }
        }
        self.variant.prepare(sh, learner, uniform)
    }

    /// Run `f` with the planner's distance.
    fn with_distance<R>(
        &mut self,
        learner: &mut dyn Learner,
        f: impl FnOnce(&mut ReachGraph, &mut dyn Distance, &Settings) -> R,
    ) -> R {
        self.shared.with_distance(self.variant.distance(), learner, f)
    }

    /// Plan a task from P(s₀) = `start`. With a `goal`, the plan leads
    /// there (evaluation, and the training tasks of PO-RGL, SoRB and SGM);
    /// without one (RGL and TC-RGL training), the planner adds a node at
    /// the start when no node is near, selects the least explored node it
    /// can reach and plans to it, to explore from there.
    pub fn begin(&mut self, start: &[f32], goal: Option<&[f32]>, training: bool, learner: &mut dyn Learner) -> Task {
        let mut task = Task {
            training,
            path: Vec::new(),
            direct: None,
            at: 0,
            steps: 0,
            goal: goal.map(<[f32]>::to_vec),
            explore: None,
            visited: Vec::new(),
            origin: Vec::new(),
            outcome: Outcome::Running,
            failed_edges: Vec::new(),
            failed_first: Vec::new(),
            failed_last: Vec::new(),
            replans: 0,
            pruned: 0,
            skill: None,
        };
        if let Some(sk) = self.skill.as_mut() {
            let zeros = vec![0f32; self.shared.goal_dim];
            let g = goal.unwrap_or(&zeros);
            task.skill = Some(sk.begin(start, g, training, learner, &mut self.shared.rng));
            self.shared.graph = sk.mirror();
            task.path = task
                .skill
                .as_ref()
                .and_then(SkillTask::target)
                .map(NodeIndex::new)
                .into_iter()
                .collect();
            return task;
        }
        match goal {
            None => {
                let grows = self.variant.grows();
                task.path = self.with_distance(learner, |g, d, s| {
                    // a node the agent stands on wins: V(s, s) is never trained, so
                    // d^π(g, g) can exceed the distance to a node behind a wall
                    let near = match g.within(start, s.eta_reach, &[]) {
                        Some(v) => Some((v, 0.0)),
                        None => g.nearest(start, false, d),
                    };
                    let v0 = match near {
                        Some((v, dist)) if dist <= s.eta_edge || !grows => v,
                        _ if grows => g.add_node(start.to_vec()),
                        _ => return Vec::new(),
                    };
                    let target = g.select_exploration_node(v0);
                    g.shortest_path(v0, target).map(|(_, p)| p).unwrap_or_else(|| vec![v0])
                });
            }
            Some(goal) => (task.path, task.direct) = self.route(start, goal, &task, learner),
        }
        task
    }

    /// A path from the node nearest `start` to the node nearest `goal`,
    /// avoiding what failed earlier in `task`; empty to go straight for the
    /// goal, with the reason (it is near, the graph is empty, or there is no
    /// path).
    fn route(
        &mut self,
        start: &[f32],
        goal: &[f32],
        task: &Task,
        learner: &mut dyn Learner,
    ) -> (Vec<NodeIndex>, Option<Direct>) {
        let (param, limit) = self.variant.direct_limit(&self.shared.s);
        let first_try = task.replans == 0;
        self.with_distance(learner, |g, d, s| {
            let mut direct = [0f32];
            d.distances(start, goal, 1, &mut direct);
            if first_try && direct[0] <= limit {
                let near = Direct::Near {
                    distance: direct[0],
                    param,
                    limit,
                };
                return (Vec::new(), Some(near));
            }
            if g.node_count() == 0 {
                return (Vec::new(), Some(Direct::EmptyGraph));
            }
            // nodes within reach of the start or the goal win over the value's nearest
            let v0 = g
                .within(start, s.eta_reach, &task.failed_first)
                .or_else(|| g.nearest_except(start, false, d, &task.failed_first).map(|(v, _)| v));
            let vg = g
                .within(goal, s.eta_reach, &task.failed_last)
                .or_else(|| g.nearest_except(goal, true, d, &task.failed_last).map(|(v, _)| v));
            let (Some(v0), Some(vg)) = (v0, vg) else {
                return (Vec::new(), Some(Direct::Exhausted));
            };
            // d^π saturates with distance, so sums of hops cannot be
            // compared with one long hop: plan to the node nearest the goal
            match g.shortest_path_avoiding(v0, vg, &task.failed_edges) {
                Some((_, path)) => (path, None),
                None => (Vec::new(), Some(Direct::NoRoute { from: v0, to: vg })),
            }
        })
    }

    /// A test task failed a subgoal (or its last hop): replan from P(s)
    /// around the failure, if replans are left. Returns whether it did.
    fn replan(&mut self, task: &mut Task, achieved: &[f32], learner: &mut dyn Learner) -> bool {
        let Some(goal) = task.goal.clone() else {
            return false;
        };
        if task.training || task.replans >= self.shared.s.replans {
            return false;
        }
        if task.at >= task.path.len() {
            // (with no path the goal itself was tried directly: go through the graph now)
            if let Some(&v) = task.path.last() {
                task.failed_last.push(v);
            }
        } else if task.at > 0 {
            task.failed_edges.push((task.path[task.at - 1], task.path[task.at]));
        } else {
            // the first waypoint was out of reach (behind a wall the value cannot see)
            task.failed_first.push(task.path[0]);
        }
        task.replans += 1;
        (task.path, task.direct) = self.route(achieved, &goal, task, learner);
        task.at = 0;
        task.steps = 0;
        true
    }

    /// The goal to pursue from P(s) = `achieved`, written to `goal`, or
    /// `None` when the task is over.
    pub fn next(
        &mut self,
        task: &mut Task,
        achieved: &[f32],
        goal: &mut [f32],
        learner: &mut dyn Learner,
    ) -> Option<Target> {
        if task.outcome != Outcome::Running {
            return None;
        }
        if let (Some(sk), Some(st)) = (self.skill.as_mut(), task.skill.as_mut()) {
            let target = sk.next(st, achieved, goal, learner);
            if target.is_none() {
                task.outcome = if st.arrived { Outcome::Explored } else { Outcome::Failed };
            }
            return target.map(|t| match t {
                SkillTarget::Option => Target::Reach,
                SkillTarget::Explore => Target::Explore,
            });
        }
        // Exploring (RGL): record the state the last step reached.
        if task.explore.is_some() {
            return self.explore_step(task, achieved, goal);
        }
        while task.at < task.path.len() {
            let v = task.path[task.at];
            if euclid(achieved, &self.shared.graph.node(v).goal) <= self.shared.s.eta_reach {
                task.at += 1;
                task.steps = 0;
                continue;
            }
            if task.steps >= self.shared.s.reach_steps {
                if task.training && task.at > 0 && self.variant.prunes() {
                    self.shared.graph.prune(task.path[task.at - 1], v);
                    task.pruned += 1;
                }
                if self.replan(task, achieved, learner) {
                    continue;
                }
                task.outcome = Outcome::Failed;
                return None;
            }
            task.steps += 1;
            goal.copy_from_slice(&self.shared.graph.node(v).goal);
            return Some(Target::Reach);
        }
        if task.goal.is_some() {
            // The final goal: the env says when it is reached.
            if task.steps >= self.shared.s.reach_steps {
                if self.replan(task, achieved, learner) {
                    return self.next(task, achieved, goal, learner);
                }
                task.outcome = Outcome::Failed;
                return None;
            }
            task.steps += 1;
            goal.copy_from_slice(task.goal.as_deref()?);
            return Some(Target::Reach);
        }
        // RGL: the exploration node is reached (or the plan was empty).
        let center = match task.path.last() {
            Some(&v) => self.shared.graph.node(v).goal.clone(),
            None => achieved.to_vec(),
        };
        task.explore = Some(Explore::around(center, &self.shared.s, &mut self.shared.rng));
        task.origin = achieved.to_vec();
        self.explore_step(task, achieved, goal)
    }

    fn explore_step(&mut self, task: &mut Task, achieved: &[f32], goal: &mut [f32]) -> Option<Target> {
        let ex = task.explore.as_mut()?;
        let target = ex.step(achieved, goal, &mut task.visited, &self.shared.s, &mut self.shared.rng);
        if target.is_none() {
            task.outcome = Outcome::Explored;
        }
        target
    }

    /// The task is over: RGL grows the graph from the explored states.
    pub fn finish(&mut self, task: Task, learner: &mut dyn Learner) -> Change {
        let mut change = Change {
            nodes_added: 0,
            edges_pruned: task.pruned,
            edges_added: 0,
        };
        if let (Some(sk), Some(st)) = (self.skill.as_mut(), task.skill) {
            let edges = self.shared.graph.edge_count();
            change.nodes_added = sk.finish(st, learner);
            self.shared.graph = sk.mirror();
            change.edges_added = self.shared.graph.edge_count().saturating_sub(edges);
            return change;
        }
        if task.training && self.variant.grows() && !task.visited.is_empty() {
            let rule = GrowRule {
                eta_node: self.shared.s.eta_node,
                eta_edge: self.shared.s.eta_edge,
                bridge: self.shared.s.bridge,
                travelled: self.shared.s.travelled,
            };
            let gd = self.shared.goal_dim;
            let halt = self.shared.halt.clone();
            let origin = (!task.origin.is_empty()).then_some(&task.origin[..]);
            change.nodes_added = self.with_distance(learner, |g, d, _| {
                g.grow_trail(origin, &task.visited, gd, rule, d, &halt).len()
            });
        }
        change
    }
}

/// A planner rng stream of a job seed.
pub fn planner_rng(seed: u64) -> Rng {
    let mut r = Rng::seed_from_u64(seed);
    r.set_stream(4);
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::input::Layout;
    use crate::learn::learner::{ActionBuf, Experience, LearnResult, Named, Spaces};
    use crate::space::ActionSpace;

    /// A policy whose value is minus the straight-line distance: it sees no
    /// walls, as a TILO value function does not.
    struct Straight(Spaces);

    impl Learner for Straight {
        fn algorithm(&self) -> &'static str {
            "straight"
        }
        fn spaces(&self) -> &Spaces {
            &self.0
        }
        fn act(&mut self, _: &[f32], _: &[f32], _: bool, _: &mut Rng, _: &mut ActionBuf) {}
        fn observe(&mut self, _: &Experience<'_>, _: &mut Rng) -> LearnResult<()> {
            Ok(())
        }
        fn end_episode(&mut self) {}
        fn values(&mut self, obs: &[f32], goals: &[f32], n: usize, out: &mut [f32]) {
            for k in 0..n {
                out[k] = -euclid(&obs[2 * k..2 * k + 2], &goals[2 * k..2 * k + 2]);
            }
        }
        fn updates(&self) -> u64 {
            0
        }
        fn set_frozen(&mut self, _: bool) {}
        fn frozen(&self) -> bool {
            true
        }
        fn weights(&self) -> Vec<Named> {
            Vec::new()
        }
        fn load_weights(&mut self, _: &[Named]) -> LearnResult<()> {
            Ok(())
        }
    }

    fn straight() -> Straight {
        Straight(Spaces {
            layout: Layout::position(2),
            action: ActionSpace::Discrete(4),
        })
    }

    /// Settings where d = Euclidean distance (γ = 0 gives V_max − V_min = 1).
    fn settings(kind: PlannerKind) -> Settings {
        Settings {
            kind,
            eta_node: 1.0,
            eta_edge: 6.0,
            eta_reach: 0.5,
            reach_steps: 3,
            replans: 1,
            explore_steps: 8,
            explore_range: 4.0,
            explore_chain: false,
            explore_patience: 0,
            bridge: false,
            travelled: None,
            nodes: 2,
            prune: 0.5,
            max_edge: 6.0,
            gamma: 0.0,
            tc: None,
            skill: None,
        }
    }

    fn planner(kind: PlannerKind, learner: &mut dyn Learner, uniform: &[f32]) -> Planner {
        let mut p = Planner::new(settings(kind), 2, planner_rng(0));
        p.set_template(&[0.0, 0.0], &[0, 1]);
        p.prepare(learner, uniform).expect("prepare");
        p
    }

    /// Drive `task` with P(s) fixed at `at` (the agent is stuck) until the planner stops.
    fn stuck(p: &mut Planner, task: &mut Task, at: &[f32], learner: &mut dyn Learner) -> usize {
        let mut goal = [0f32; 2];
        let mut steps = 0;
        while p.next(task, at, &mut goal, learner).is_some() {
            steps += 1;
            assert!(steps < 100, "the planner never gives up");
        }
        steps
    }

    #[test]
    fn a_wall_edge_is_pruned_after_one_failed_training_traversal_but_not_by_a_test() {
        let mut l = straight();
        // two nodes 5 apart, linked both ways; the goal lies beyond the second
        let mut p = planner(PlannerKind::PoRgl, &mut l, &[0.0, 0.0, 5.0, 0.0]);
        let (a, b) = (NodeIndex::new(0), NodeIndex::new(1));
        assert_eq!(p.graph().cost(a, b), Some(5.0));
        // a test task from a: the agent is stuck behind a wall the value cannot see
        let mut test = p.begin(&[0.0, 0.0], Some(&[10.0, 0.0]), false, &mut l);
        assert_eq!(test.path(), &[a, b]);
        stuck(&mut p, &mut test, &[0.0, 0.0], &mut l);
        assert_eq!(test.outcome(), Outcome::Failed);
        assert_eq!(p.graph().cost(a, b), Some(5.0), "tests do not learn");
        // the same traversal in training prunes the edge, and only that one
        let mut train = p.begin(&[0.0, 0.0], Some(&[10.0, 0.0]), true, &mut l);
        let steps = stuck(&mut p, &mut train, &[0.0, 0.0], &mut l);
        assert_eq!(steps, 3, "reach_steps steps towards b, then the edge fails");
        let change = p.finish(train, &mut l);
        assert_eq!(change.edges_pruned, 1);
        assert_eq!(p.graph().cost(a, b), Some(f64::INFINITY));
        assert_eq!(p.graph().cost(b, a), Some(5.0));
        // with the edge pruned, the plan no longer uses it
        let again = p.begin(&[0.0, 0.0], Some(&[10.0, 0.0]), false, &mut l);
        assert!(again.path().is_empty(), "no finite path: straight for the goal");
        assert_eq!(again.direct(), Some(Direct::NoRoute { from: a, to: b }));
    }

    #[test]
    fn a_plan_without_waypoints_says_why() {
        let mut l = straight();
        // no node at all: nothing to plan through
        let mut empty = planner(PlannerKind::PoRgl, &mut l, &[]);
        assert_eq!(empty.graph().node_count(), 0);
        let task = empty.begin(&[0.0, 0.0], Some(&[10.0, 0.0]), false, &mut l);
        assert!(task.path().is_empty());
        assert_eq!(task.direct(), Some(Direct::EmptyGraph));
        // a goal within eta_edge (6) of the start needs no waypoint, graph or not
        let mut p = planner(PlannerKind::PoRgl, &mut l, &[0.0, 0.0, 5.0, 0.0]);
        let near = p.begin(&[0.0, 0.0], Some(&[3.0, 0.0]), false, &mut l);
        assert!(near.path().is_empty());
        assert_eq!(
            near.direct(),
            Some(Direct::Near {
                distance: 3.0,
                param: "eta_edge",
                limit: 6.0
            })
        );
        let task = empty.begin(&[0.0, 0.0], Some(&[3.0, 0.0]), false, &mut l);
        assert!(matches!(task.direct(), Some(Direct::Near { .. })));
        // a goal beyond it goes through the graph, and says nothing
        let far = p.begin(&[0.0, 0.0], Some(&[10.0, 0.0]), false, &mut l);
        assert_eq!(far.path(), &[NodeIndex::new(0), NodeIndex::new(1)]);
        assert_eq!(far.direct(), None);
        // SoRB's limit is max_edge
        let mut sorb = planner(PlannerKind::Sorb, &mut l, &[]);
        let task = sorb.begin(&[0.0, 0.0], Some(&[0.0, 0.0]), false, &mut l);
        assert!(matches!(task.direct(), Some(Direct::Near { param: "max_edge", .. })));
    }

    #[test]
    fn rgl_adds_the_start_explores_at_the_range_and_grows_nodes_with_in_edges() {
        let mut l = straight();
        let mut p = planner(PlannerKind::Rgl, &mut l, &[]);
        assert_eq!(p.graph().node_count(), 0);
        let mut task = p.begin(&[0.0, 0.0], None, true, &mut l);
        assert_eq!(p.graph().node_count(), 1, "a node at the first start");
        // at the start node: exploration begins, towards a goal explore_range away
        let mut goal = [0f32; 2];
        assert_eq!(p.next(&mut task, &[0.0, 0.0], &mut goal, &mut l), Some(Target::Explore));
        assert!((euclid(&goal, &[0.0, 0.0]) - 4.0).abs() < 1e-4, "{goal:?}");
        // the agent walks along x, one unit per step: it reaches 1, 2, …, 8
        let mut x = 1.0;
        while p.next(&mut task, &[x, 0.0], &mut goal, &mut l).is_some() {
            x += 1.0;
        }
        assert_eq!(task.outcome(), Outcome::Explored);
        assert_eq!(x, 8.0, "explore_steps steps in all");
        let change = p.finish(task, &mut l);
        // candidates 1..8: a node wherever the nearest is more than eta_node = 1 away
        let xs: Vec<f32> = p.graph().nodes().map(|(_, n)| n.goal[0]).collect();
        assert_eq!(xs, vec![0.0, 2.0, 4.0, 6.0, 8.0]);
        assert_eq!(change.nodes_added, 4);
        for (v, _) in p.graph().nodes().skip(1) {
            assert!(!p.graph().predecessors(v).is_empty(), "node {v:?} has no in-edge");
        }
        // the next task starts at the node of the start and picks a node never explored
        let next = p.begin(&[0.0, 0.0], None, true, &mut l);
        assert_eq!(p.graph().node_count(), 5, "the start is near a node: none added");
        assert_eq!(next.path().first(), Some(&NodeIndex::new(0)));
        assert_eq!(
            next.path().last(),
            Some(&NodeIndex::new(1)),
            "least explored, lowest index"
        );
    }

    #[test]
    fn an_exploration_goal_out_of_reach_is_replaced_after_explore_patience_steps() {
        let mut l = straight();
        let mut targets = |patience: u32| {
            let mut s = settings(PlannerKind::Rgl);
            s.explore_patience = patience;
            let mut p = Planner::new(s, 2, planner_rng(0));
            p.set_template(&[0.0, 0.0], &[0, 1]);
            p.prepare(&mut l, &[]).expect("prepare");
            let mut task = p.begin(&[0.0, 0.0], None, true, &mut l);
            // the agent is walled in at the node: no exploration goal is ever reached
            let mut goal = [0f32; 2];
            let mut seen: Vec<[f32; 2]> = Vec::new();
            while p.next(&mut task, &[0.0, 0.0], &mut goal, &mut l).is_some() {
                seen.push(goal);
            }
            assert_eq!(seen.len(), 8, "explore_steps steps in all");
            for g in &seen {
                assert!(
                    (euclid(g, &[0.0, 0.0]) - 4.0).abs() < 1e-4,
                    "drawn around the node: {g:?}"
                );
            }
            seen
        };
        // without patience the first goal is pursued to the end of the exploration
        let waited = targets(0);
        assert!(waited.iter().all(|g| g == &waited[0]));
        // with patience 3 a new direction is drawn every 3 steps
        let tried = targets(3);
        for k in 0..8 {
            assert_eq!(
                tried[k],
                tried[k - k % 3],
                "step {k} keeps the goal of step {}",
                k - k % 3
            );
        }
        assert_ne!(tried[0], tried[3]);
        assert_ne!(tried[3], tried[6]);
    }

    #[test]
    fn a_failed_last_hop_in_a_test_replans_to_another_node() {
        let mut l = straight();
        // b is nearest the goal but (say) behind a wall; c is the other way round
        let mut p = planner(PlannerKind::PoRgl, &mut l, &[0.0, 0.0, 5.0, 0.0]);
        let mut task = p.begin(&[0.0, 0.0], Some(&[9.0, 0.0]), false, &mut l);
        let mut goal = [0f32; 2];
        // a is reached at once: on to b
        assert_eq!(p.next(&mut task, &[0.0, 0.0], &mut goal, &mut l), Some(Target::Reach));
        assert_eq!(goal, [5.0, 0.0]);
        // reach b, then get stuck on the last hop
        let mut replanned = false;
        for _ in 0..20 {
            if p.next(&mut task, &[5.0, 0.0], &mut goal, &mut l).is_none() {
                break;
            }
            replanned |= task.replans > 0;
        }
        assert!(replanned, "one replan was allowed");
        assert_eq!(task.outcome(), Outcome::Failed);
        assert_eq!(task.failed_last, vec![NodeIndex::new(1)]);
    }

    #[test]
    fn steps_planners_read_values_as_steps_and_link_up_to_max_edge() {
        let mut l = straight();
        let mut p = Planner::new(
            Settings {
                gamma: 0.9,
                max_edge: 3.0,
                nodes: 3,
                ..settings(PlannerKind::Sorb)
            },
            2,
            planner_rng(0),
        );
        p.set_template(&[0.0, 0.0], &[0, 1]);
        // the reservoir keeps a uniform sample of what was visited
        for k in 0..3 {
            p.record(&[2.0 * k as f32, 0.0], k == 0);
        }
        p.prepare(&mut l, &[]).expect("prepare");
        assert_eq!(p.graph().node_count(), 3);
        // V = −2 at distance 2 is k = ln(1 − 0.1·2)/ln 0.9 ≈ 2.1 steps; V = −4 is 4.8 steps
        let (a, b, c) = (NodeIndex::new(0), NodeIndex::new(1), NodeIndex::new(2));
        assert!(p.graph().cost(a, b).is_some_and(|k| (k - 2.118).abs() < 0.01));
        assert!(p.graph().cost(a, c).is_none(), "4.8 steps > max_edge");
        assert!(p.graph().cost(b, c).is_some());
    }
}
