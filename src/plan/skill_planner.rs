//! The `skill_graph` planner: IM-DSG's controller (paper 001, Algorithm 1),
//! which drives the skill graph of `skill_graph.rs` over the AMDP of
//! `amdp.rs` step by step.
//!
//! A training task is one env episode:
//!
//! 1. the nodes N(s₀) of the start (the node the policy values most when s₀
//!    is in none, §3.2.5) and their descendants D (eq. 3); the expansion
//!    node is drawn from D with probability ∝ U(n) = V_novelty(s_n) (eq. 4),
//!    V_novelty being the learner's value of the node's state under the
//!    env's goal, which the experiment's rewards (R + b·r_novelty) train;
//! 2. at each node the AMDP towards the expansion node is solved by value
//!    iteration and π̄'s option is executed: the goal-conditioned policy
//!    pursues the option's subgoal for at most `horizon` steps, rewarded by
//!    β_o (1 when the subgoal's classifier accepts the state, the end of the
//!    option); off the graph it targets the closest node (the highest
//!    V_{β_o}(s)). Without `plan` (the ablation of Figure 5, left) the
//!    expansion node's option is executed directly, no AMDP;
//! 3. at the expansion node the policy explores under the env's goal and
//!    rewards (πnovelty) for `explore_steps` steps or to the episode's end;
//! 4. `finish`: the most novel explored state becomes a node when its
//!    novelty exceeds the running mean + k·std of every bonus (eq. 8), and
//!    value edges are added by eq. 7; executions counted N[i, j] and their
//!    Monte Carlo returns on the way, transitions within `horizon` steps
//!    made edges, nodes' visits N[i] counted every step.
//!
//! A test task (an evaluation towards goal g) targets the node closest to
//! g, argmax_n V_g(s_n) (eq. 10), reaches it through the AMDP, then pursues
//! g itself for at most `horizon` steps; it learns nothing.
//!
//! Values V(s, g) come from the learner at P̄(g) (the planner's template
//! observation with its goal entries set), so nodes are points of the goal
//! space P(s) and their classifiers compare chosen entries of P(s).

use rand::Rng as _;

use super::amdp::Solution;
use super::graph::ReachGraph;
use super::skill_graph::{novel_state, Classifier, Constants, Execution, SkillGraph};
use crate::learn::learner::Learner;
use crate::learn::novelty::Welford;
use crate::rng::Rng;

/// The `skill_graph` planner's own parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct SkillSettings {
    pub constants: Constants,
    /// The entries of P(s) a node's classifier compares (empty: all).
    pub dims: Vec<usize>,
    /// Exploration steps from the expansion node (0: to the episode's end).
    pub explore_steps: u32,
    /// Plan over the AMDP (false: the ablation, straight to the expansion node).
    pub plan: bool,
    /// R̄int: the reward of reaching the AMDP's target.
    pub intrinsic: f64,
    /// Value iteration's tolerance and sweep limit.
    pub tolerance: f64,
    pub sweeps: usize,
    /// The policy's discount (γ̄ of edges never executed).
    pub gamma: f64,
    /// Test tasks: failed options before the task gives up (the env's
    /// time limit does not end a planner's test episode).
    pub failures: u32,
}

/// Where a skill task is.
#[derive(Clone, Debug, PartialEq)]
enum Phase {
    /// Following options towards `target` (training: the expansion node;
    /// test: the node of eq. 10).
    Navigate,
    /// Training: exploring with πnovelty from the expansion node.
    Explore { taken: u32 },
    /// Test: pursuing the goal itself.
    Final { taken: u32 },
}

/// One option under way: from node `from` (None: off the graph), to `to`.
#[derive(Clone, Debug, PartialEq)]
struct Running {
    from: Option<usize>,
    to: usize,
    steps: u32,
    extrinsic: f64,
}

/// A skill task's state.
#[derive(Clone, Debug)]
pub struct SkillTask {
    training: bool,
    phase: Phase,
    target: Option<usize>,
    /// The env's goal (training: what πnovelty pursues; test: the goal).
    goal: Vec<f32>,
    option: Option<Running>,
    /// π̄ towards the target, solved once when the task began (Algorithm 1, lines 7–8).
    policy: Vec<Option<usize>>,
    /// The node the agent was last in, and the step it was there.
    last_node: Option<(usize, u32)>,
    steps: u32,
    /// Exploration: P(s) of each state reached and its novelty bonus.
    explored: Vec<f32>,
    bonuses: Vec<f64>,
    /// The novelty module's running statistics, as of the last step.
    stats: Welford,
    /// Options executed (successes, attempts).
    pub successes: u32,
    pub attempts: u32,
    /// Whether the expansion (or test) node was reached.
    pub arrived: bool,
}

impl SkillTask {
    /// The node the task is heading for.
    pub fn target(&self) -> Option<usize> {
        self.target
    }

    /// The subgoal node of the option under way.
    pub fn option_node(&self) -> Option<usize> {
        self.option.as_ref().map(|o| o.to)
    }

    pub fn exploring(&self) -> bool {
        matches!(self.phase, Phase::Explore { .. })
    }
}

/// What the skill planner decided for the next step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SkillTarget {
    /// Pursue the subgoal (or test goal) written out.
    Option,
    /// Explore under the env's goal (πnovelty).
    Explore,
}

/// The controller: settings, the skill graph, and what the last plan saw.
pub struct SkillPlanner {
    pub s: SkillSettings,
    pub graph: SkillGraph,
    /// Per node: N(selected) as expansion node, the last expansion
    /// probabilities (eq. 4) and abstract values (value iteration).
    pub expanded: Vec<u32>,
    pub expansion: Vec<f64>,
    pub value: Vec<f64>,
    solution: Solution,
    /// The value matrix of the last begin or finish (for the mirror).
    last_v: Vec<f64>,
    template: Vec<f32>,
    goal_dims: Vec<usize>,
    goal_dim: usize,
}

impl SkillPlanner {
    pub fn new(s: SkillSettings, goal_dim: usize) -> SkillPlanner {
        SkillPlanner {
            s,
            graph: SkillGraph::default(),
            expanded: Vec::new(),
            expansion: Vec::new(),
            value: Vec::new(),
            solution: Solution::default(),
            last_v: Vec::new(),
            template: Vec::new(),
            goal_dims: (0..goal_dim).collect(),
            goal_dim,
        }
    }

    pub fn set_template(&mut self, template: &[f32], goal_dims: &[usize]) {
        self.template = template.to_vec();
        self.goal_dims = goal_dims.to_vec();
    }

    /// P̄(g): the template observation with its goal entries set to `g`.
    fn state_of(&self, g: &[f32], out: &mut Vec<f32>) {
        if self.template.is_empty() {
            out.extend_from_slice(g);
            return;
        }
        let at = out.len();
        out.extend_from_slice(&self.template);
        for (&d, &x) in self.goal_dims.iter().zip(g) {
            if let Some(slot) = out.get_mut(at + d) {
                *slot = x;
            }
        }
    }

    /// V(P̄(from_k), goal) for every state `from` (row-major goals).
    fn values_to(&self, learner: &mut dyn Learner, from: &[f32], goal: &[f32]) -> Vec<f64> {
        let gd = self.goal_dim.max(1);
        let n = from.len() / gd;
        if n == 0 {
            return Vec::new();
        }
        let mut obs = Vec::with_capacity(n * self.template.len().max(gd));
        let mut goals = Vec::with_capacity(n * gd);
        for k in 0..n {
            self.state_of(&from[k * gd..(k + 1) * gd], &mut obs);
            goals.extend_from_slice(goal);
        }
        let mut out = vec![0f32; n];
        learner.values(&obs, &goals, n, &mut out);
        out.into_iter().map(f64::from).collect()
    }

    /// V(P̄(s), goal_n) for every node n: how well the policy reaches each node from `s`.
    fn values_from(&self, learner: &mut dyn Learner, s: &[f32]) -> Vec<f64> {
        let n = self.graph.len();
        if n == 0 {
            return Vec::new();
        }
        let mut obs = Vec::new();
        let mut goals = Vec::with_capacity(n * self.goal_dim);
        for node in &self.graph.nodes {
            self.state_of(s, &mut obs);
            goals.extend_from_slice(&node.goal);
        }
        let mut out = vec![0f32; n];
        learner.values(&obs, &goals, n, &mut out);
        out.into_iter().map(f64::from).collect()
    }

    /// v[i·n + j] = E_{s∼i}[V_j(s)], the learner's value of reaching node
    /// j from node i's state, clamped to [0, 1] (its pseudo reward β is 1
    /// at the subgoal, so the value is a discounted success probability).
    pub fn value_matrix(&self, learner: &mut dyn Learner) -> Vec<f64> {
        let n = self.graph.len();
        let gd = self.goal_dim;
        let mut obs = Vec::new();
        let mut goals = Vec::with_capacity(n * n * gd);
        for i in 0..n {
            for j in 0..n {
                self.state_of(&self.graph.nodes[i].goal, &mut obs);
                goals.extend_from_slice(&self.graph.nodes[j].goal);
            }
        }
        let mut out = vec![0f32; n * n];
        if n > 0 {
            learner.values(&obs, &goals, n * n, &mut out);
        }
        out.into_iter()
            .map(|v| {
                if v.is_finite() {
                    f64::from(v).clamp(0.0, 1.0)
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// A classifier for state `s`: equality on the chosen entries.
    fn classifier(&self, s: &[f32]) -> Classifier {
        let dims: Vec<usize> = if self.s.dims.is_empty() {
            (0..s.len()).collect()
        } else {
            self.s.dims.clone()
        };
        Classifier::equal_on(&dims, s)
    }

    /// A node at state `s` (P(s)), unless a node already accepts it.
    pub fn add_node(&mut self, s: &[f32]) -> Option<usize> {
        if !self.graph.nodes_of(s).is_empty() {
            return None;
        }
        let c = self.classifier(s);
        let n = self.graph.add(c, s.to_vec());
        self.expanded.push(0);
        self.expansion.push(0.0);
        self.value.push(0.0);
        Some(n)
    }

    /// The node the agent is in: of N(s), the first; off the graph, `None`.
    fn node_of(&self, s: &[f32]) -> Option<usize> {
        self.graph.nodes_of(s).first().copied()
    }

    /// Begin a task from P(s₀) = `start`. Training (`goal` the env's): the
    /// start becomes a node when none accepts it, and the expansion node is
    /// drawn by eq. 4. Test: the node of eq. 10 for `goal`.
    pub fn begin(
        &mut self,
        start: &[f32],
        goal: &[f32],
        training: bool,
        learner: &mut dyn Learner,
        rng: &mut Rng,
    ) -> SkillTask {
        let mut task = SkillTask {
            training,
            phase: Phase::Navigate,
            target: None,
            goal: goal.to_vec(),
            option: None,
            policy: Vec::new(),
            last_node: None,
            steps: 0,
            explored: Vec::new(),
            bonuses: Vec::new(),
            stats: Welford::default(),
            successes: 0,
            attempts: 0,
            arrived: false,
        };
        if training {
            self.add_node(start);
        }
        let v = self.value_matrix(learner);
        if training {
            let from: Vec<usize> = match self.node_of(start) {
                Some(n) => vec![n],
                None => SkillGraph::closest(&self.values_from(learner, start))
                    .into_iter()
                    .collect(),
            };
            let candidates = self.graph.descendants(&from, &v, &self.s.constants);
            // eq. 4: U(n) = V_novelty(s_n), the value under the env's goal and rewards
            let mut states = Vec::with_capacity(candidates.len() * self.goal_dim);
            for &c in &candidates {
                states.extend_from_slice(&self.graph.nodes[c].goal);
            }
            let u_of = self.values_to(learner, &states, goal);
            let mut utility = vec![0.0; self.graph.len()];
            for (&c, &u) in candidates.iter().zip(&u_of) {
                utility[c] = u;
            }
            let p = SkillGraph::expansion_probabilities(&candidates, &utility);
            self.expansion.iter_mut().for_each(|x| *x = 0.0);
            for (&c, &q) in candidates.iter().zip(&p) {
                self.expansion[c] = q;
            }
            let draw: f64 = rng.random();
            let mut acc = 0.0;
            let mut chosen = candidates.last().copied();
            for (&c, &q) in candidates.iter().zip(&p) {
                acc += q;
                if draw < acc {
                    chosen = Some(c);
                    break;
                }
            }
            task.target = chosen;
            if let Some(t) = chosen {
                self.expanded[t] += 1;
            }
        } else if !self.graph.is_empty() {
            // eq. 10: the node whose state the policy values most under the test goal
            let mut states = Vec::with_capacity(self.graph.len() * self.goal_dim);
            for node in &self.graph.nodes {
                states.extend_from_slice(&node.goal);
            }
            task.target = SkillGraph::closest(&self.values_to(learner, &states, goal));
        }
        self.last_v.clone_from(&v);
        if let (Some(t), true) = (task.target, self.s.plan) {
            self.solve(t, &v);
            task.policy.clone_from(&self.solution.policy);
        }
        if task.target.is_none() {
            task.phase = if training {
                Phase::Explore { taken: 0 }
            } else {
                Phase::Final { taken: 0 }
            };
        }
        task
    }

    /// Solve the AMDP towards `target` (values v): π̄ and V into `self`.
    fn solve(&mut self, target: usize, v: &[f64]) {
        let amdp = self.graph.amdp(v, &self.s.constants, self.s.gamma);
        amdp.solve_into(
            target,
            self.s.intrinsic,
            self.s.tolerance,
            self.s.sweeps,
            &mut self.solution,
        );
        self.value.clone_from(&self.solution.values);
    }

    /// The option to execute from P(s) = `s` towards the task's target.
    fn choose(&mut self, task: &SkillTask, s: &[f32], learner: &mut dyn Learner) -> Option<Running> {
        let target = task.target?;
        let from = self.node_of(s);
        let to = match from {
            // off the graph: the closest node
            None => SkillGraph::closest(&self.values_from(learner, s))?,
            Some(i) if !self.s.plan => {
                if i == target {
                    return None;
                }
                target
            }
            Some(i) => {
                if i == target {
                    return None;
                }
                // no route in the graph (or a node newer than the plan): try the target itself
                task.policy.get(i).copied().flatten().unwrap_or(target)
            }
        };
        Some(Running {
            from,
            to,
            steps: 0,
            extrinsic: 0.0,
        })
    }

    /// The goal to pursue from P(s) = `s`, written to `goal`, or `None`
    /// when the task is over.
    pub fn next(
        &mut self,
        task: &mut SkillTask,
        s: &[f32],
        goal: &mut [f32],
        learner: &mut dyn Learner,
    ) -> Option<SkillTarget> {
        let horizon = self.s.constants.horizon;
        // a bounded loop: each pass either returns or changes the phase or the option
        for _ in 0..self.graph.len() + 4 {
            match task.phase {
                Phase::Explore { ref mut taken } => {
                    if self.s.explore_steps > 0 && *taken >= self.s.explore_steps {
                        return None;
                    }
                    *taken += 1;
                    goal.copy_from_slice(&task.goal);
                    return Some(SkillTarget::Explore);
                }
                Phase::Final { ref mut taken } => {
                    if *taken >= horizon {
                        return None;
                    }
                    *taken += 1;
                    goal.copy_from_slice(&task.goal);
                    return Some(SkillTarget::Option);
                }
                Phase::Navigate => {}
            }
            if let Some(o) = &task.option {
                if o.steps < horizon && !self.graph.nodes[o.to].classifier.accepts(s) {
                    goal.copy_from_slice(&self.graph.nodes[o.to].goal);
                    if let Some(o) = task.option.as_mut() {
                        o.steps += 1;
                    }
                    return Some(SkillTarget::Option);
                }
                // the option ended: at its subgoal, or out of time
                let reached = self.graph.nodes[o.to].classifier.accepts(s);
                if let (true, Some(from)) = (task.training, o.from) {
                    let e = Execution {
                        reached,
                        steps: o.steps,
                        extrinsic: o.extrinsic,
                    };
                    self.graph.executed(from, o.to, e, self.s.gamma, horizon);
                }
                task.attempts += 1;
                task.successes += u32::from(reached);
                task.option = None;
                // a test gives up after `failures` failed options, or once it has
                // executed more options than a plan through every node takes (π̄
                // and the closest-node rule can cycle)
                let failed = task.attempts - task.successes;
                let most = self.graph.len() as u32 + self.s.failures + 1;
                if !task.training && (failed > self.s.failures || task.attempts > most) {
                    return None;
                }
            }
            match self.choose(task, s, learner) {
                Some(o) => task.option = Some(o),
                None => {
                    // at the target
                    task.arrived = true;
                    task.phase = if task.training {
                        Phase::Explore { taken: 0 }
                    } else {
                        Phase::Final { taken: 0 }
                    };
                }
            }
        }
        None
    }

    /// Whether the option under way has reached its subgoal at P(s) = `s`
    /// (its pseudo reward β_o(s)).
    pub fn option_reached(&self, task: &SkillTask, s: &[f32]) -> bool {
        task.option
            .as_ref()
            .is_some_and(|o| self.graph.nodes[o.to].classifier.accepts(s))
    }

    /// After a training step to P(s') = `s` with extrinsic `reward` and
    /// novelty `bonus` (the module's statistics `stats`): visits counted,
    /// transitions within the horizon made edges, exploration recorded.
    pub fn stepped(&mut self, task: &mut SkillTask, s: &[f32], reward: f64, bonus: f64, stats: &Welford) {
        task.steps += 1;
        let gamma = self.s.gamma;
        if let Some(o) = task.option.as_mut() {
            o.extrinsic += gamma.powi(o.steps.saturating_sub(1) as i32) * reward;
        }
        if !task.training {
            return;
        }
        let here = self.graph.visit(s);
        if let Some(&j) = here.first() {
            if let Some((i, at)) = task.last_node {
                if i != j {
                    self.graph.observed(i, j, task.steps - at, self.s.constants.horizon);
                }
            }
            task.last_node = Some((j, task.steps));
        }
        if task.exploring() {
            task.explored.extend_from_slice(s);
            task.bonuses.push(bonus);
            task.stats.clone_from(stats);
        }
    }

    /// The task is over: eq. 8's new node from the exploration, eq. 7's
    /// value edges. Returns the nodes added.
    pub fn finish(&mut self, task: SkillTask, learner: &mut dyn Learner) -> usize {
        if !task.training {
            return 0;
        }
        let mut added = 0;
        if let Some(at) = novel_state(&task.bonuses, &task.stats, self.s.constants.k) {
            let gd = self.goal_dim;
            let s = task.explored[at * gd..(at + 1) * gd].to_vec();
            added += usize::from(self.add_node(&s).is_some());
        }
        let v = self.value_matrix(learner);
        self.graph.link_by_value(&v, &self.s.constants);
        self.last_v = v;
        added
    }

    /// The graph as a [`ReachGraph`] (nodes at their subgoals, N(expanded)
    /// as their exploration count, edges of cost 1 − p⁺), for the live
    /// publisher and the snapshots.
    pub fn mirror(&self) -> ReachGraph {
        let v = &self.last_v;
        let mut g = ReachGraph::new();
        let ids: Vec<_> = self.graph.nodes.iter().map(|n| g.add_node(n.goal.clone())).collect();
        for (&v, &e) in ids.iter().zip(&self.expanded) {
            g.set_explored(v, e);
        }
        let n = self.graph.len();
        for i in 0..n {
            for j in 0..n {
                if i != j && self.graph.has_edge(i, j) {
                    let p = self
                        .graph
                        .probability(i, j, v.get(i * n + j).copied().unwrap_or(0.0), self.s.constants.c);
                    g.link(ids[i], ids[j], 1.0 - p);
                }
            }
        }
        g
    }
}

/// `skill_graph`'s variant of the shared controller: training tasks explore
/// and grow the graph; nothing is pruned (failures lower p⁺ through N[i, j]).
pub(crate) struct SkillVariant;

impl super::variant::Variant for SkillVariant {
    fn grows(&self) -> bool {
        true
    }

    fn prunes(&self) -> bool {
        false
    }
}

/// The option horizon's parameter name (its located error, E0532).
pub const HORIZON: &str = "horizon";

/// `skill_graph`'s settings from its checked parameters; `gamma` is the policy's.
pub(super) fn settings(p: &crate::spec::Params<'_>, gamma: f64) -> Result<SkillSettings, crate::spec::BuildError> {
    let horizon = p.uint(HORIZON)?;
    if horizon == 0 {
        return Err(p.fault(
            "`horizon` is 0: an option must be allowed at least one step (Table 3 of IM-DSG: DoorKey 200, KeyCorridor 400, Taxi 50)",
        ));
    }
    let dims = if p.has("dims") { p.ints("dims")? } else { Vec::new() };
    Ok(SkillSettings {
        constants: Constants {
            tau: p.float("tau")?,
            c: p.float("c")?,
            k: p.float("k")?,
            horizon,
            descendant_threshold: p.float("descendant_threshold")?,
            kappa: p.float("kappa")?,
        },
        dims,
        explore_steps: p.uint("explore_steps")?,
        plan: p.boolean("plan")?,
        intrinsic: p.float("intrinsic")?,
        tolerance: p.float("tolerance")?,
        sweeps: p.size("sweeps")?,
        gamma,
        failures: p.uint("failures")?,
    })
}

fn signature() -> crate::signature::Signature {
    use crate::signature::params::{component, float, int, optional, p, positive, unit_interval};
    use crate::signature::{Default as D, Family, Ty};
    component(
        "skill_graph",
        Family::Planner,
        "IM-DSG's skill graph (paper 001, Algorithm 1): nodes are option subgoals found by novelty (eq. 8), edges optimistic success probabilities (eqs. 6, 7), the expansion node drawn by novelty value (eq. 4) and reached by value iteration over the abstract MDP; the options are the policy's goal-conditioned learner, which keeps learning as the planner drives it. Needs a `novelty:` stage",
        vec![
            p("tau", unit_interval(), D::Float(0.8), "τ of eq. 7: a value edge needs v − c/√min(N[i], N[j]) above it (Table 2: 0.7, 0.8 or 0.9)"),
            p("c", float(0.0, 10.0), D::Float(0.1), "c of eqs. 6 and 7: the optimism bonus and uncertainty penalty (Table 2: 0.1 or 0.2)"),
            p("k", float(0.0, 100.0), D::Float(1.0), "k of eq. 8: a new node's novelty must exceed the running mean + k·std (Table 2: 1 or 2)"),
            p(HORIZON, int(0, 1_000_000), D::Int(200), "H, the option horizon in steps: an option that has not reached its subgoal by then fails, and transitions within H steps make edges (Table 3: DoorKey 200, KeyCorridor 400, Taxi 50, Pinball 200, Sokoban 50)"),
            p("descendant_threshold", unit_interval(), D::Float(0.0), "D(n) follows edges whose p⁺ exceeds it (Table 3: 0; Taxi 0.3)"),
            p("kappa", float(0.0, 1000.0), D::Float(1.0), "κ, the scale of the extrinsic return in the AMDP (§3.2.4)"),
            optional("dims", Ty::IntList { min_len: 1 }, "the entries of P(s) a node's classifier compares (absent: all of them, symbolic equality on the whole goal-space state)"),
            p("explore_steps", int(0, 1_000_000), D::Int(0), "steps of πnovelty from the expansion node (0: to the episode's end, as Algorithm 1 rolls it out)"),
            p("plan", Ty::Bool, D::Bool(true), "plan over the AMDP by value iteration; false is Figure 5's ablation: the expansion node's option is executed straight away, no chaining through the graph"),
            p("intrinsic", positive(), D::Float(1.0), "R̄int, the AMDP's reward for reaching the expansion node"),
            p("tolerance", positive(), D::Float(1e-6), "value iteration stops when no value moves by more"),
            p("sweeps", int(1, 1_000_000), D::Int(1000), "value iteration's sweep limit"),
            p("failures", int(0, 1000), D::Int(3), "evaluation: failed options before a test task gives up (a planner's test episode is not ended by the env's `max_steps`; reach's addition)"),
        ],
    )
}

/// The planner as the registry lists it.
pub static SKILL_GRAPH: super::kinds::PlannerDescriptor = super::kinds::PlannerDescriptor {
    signature,
    kind: super::planner::PlannerKind::SkillGraph,
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::input::Layout;
    use crate::learn::learner::{ActionBuf, Experience, LearnResult, Named, Spaces};
    use crate::space::ActionSpace;
    use rand::SeedableRng;

    /// A policy on a line whose value of reaching g from s is 0.9^|s − g|.
    struct Line(Spaces);

    impl Learner for Line {
        fn algorithm(&self) -> &'static str {
            "line"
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
                out[k] = 0.9f32.powf((obs[k] - goals[k]).abs());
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

    fn settings(plan: bool) -> SkillSettings {
        SkillSettings {
            constants: Constants {
                horizon: 5,
                ..Constants::default()
            },
            dims: Vec::new(),
            explore_steps: 3,
            plan,
            intrinsic: 1.0,
            tolerance: 1e-9,
            sweeps: 100,
            gamma: 0.9,
            failures: 1,
        }
    }

    fn line() -> Line {
        Line(Spaces {
            layout: Layout::position(1),
            action: ActionSpace::Discrete(2),
        })
    }

    /// Nodes at 0, 4 and 8 on a line, edges 0 → 4 → 8 and 0 → 8.
    fn planner(plan: bool) -> SkillPlanner {
        let mut p = SkillPlanner::new(settings(plan), 1);
        for x in [0.0, 4.0, 8.0] {
            assert!(p.add_node(&[x]).is_some());
        }
        assert_eq!(p.add_node(&[4.0]), None, "a state a node accepts is no new node");
        p.graph.observed(0, 1, 4, 5);
        p.graph.observed(1, 2, 4, 5);
        p.graph.observed(0, 2, 4, 5);
        p
    }

    /// Drive a task with the agent jumping to each subgoal it is given.
    fn follow(p: &mut SkillPlanner, task: &mut SkillTask, mut at: f32, l: &mut Line) -> Vec<f32> {
        let mut goals = Vec::new();
        let mut goal = [0f32];
        while let Some(t) = p.next(task, &[at], &mut goal, l) {
            goals.push(goal[0]);
            if t == SkillTarget::Option {
                at = goal[0];
            }
            p.stepped(task, &[at], 0.0, 0.0, &Welford::default());
            assert!(goals.len() < 50, "the task never ends");
        }
        goals
    }

    #[test]
    fn a_test_goal_picks_the_node_of_eq_10_and_plans_through_the_graph() {
        let mut l = line();
        let mut p = planner(true);
        let mut rng = Rng::seed_from_u64(0);
        // g = 9: V(s_n, 9) = 0.9^9, 0.9^5, 0.9^1, so node 2 (at 8)
        let mut task = p.begin(&[0.0], &[9.0], false, &mut l, &mut rng);
        assert_eq!(task.target(), Some(2));
        // v(0 → 4) = v(4 → 8) = 0.9^4 ≈ 0.656, v(0 → 8) = 0.9^8 ≈ 0.430; p⁺ = v + 0.1.
        // Via 4: 0.756 · (γ̄ 0.9) · 0.756 ≈ 0.514, below direct 0.530, so π̄(0) = 2.
        assert!((p.value[0] - (0.9f64.powi(8) + 0.1)).abs() < 1e-6, "{:?}", p.value);
        let goals = follow(&mut p, &mut task, 0.0, &mut l);
        // straight to node 2's subgoal, then the test goal itself for up to H = 5 steps
        assert_eq!(goals, [8.0, 9.0, 9.0, 9.0, 9.0, 9.0]);
        assert!(task.arrived);
        // tests learn nothing
        assert_eq!(p.graph.executions(0, 2), 0);
    }

    #[test]
    fn training_draws_an_expansion_node_by_novelty_value_then_explores() {
        let mut l = line();
        let mut p = planner(true);
        let mut rng = Rng::seed_from_u64(3);
        // the env goal at 8: U(n) = 0.9^|x − 8| over D(0) = {0, 1, 2}
        let task = p.begin(&[0.0], &[8.0], true, &mut l, &mut rng);
        let u = [0.9f64.powi(8), 0.9f64.powi(4), 1.0];
        let total: f64 = u.iter().sum();
        for (e, x) in p.expansion.iter().zip(u) {
            assert!((e - x / total).abs() < 1e-6, "{:?}", p.expansion);
        }
        let target = task.target().expect("an expansion node");
        assert_eq!(p.expanded[target], 1);
        // draws over many tasks follow eq. 4
        let mut counts = [0u32; 3];
        for _ in 0..3000 {
            let t = p.begin(&[0.0], &[8.0], true, &mut l, &mut rng);
            counts[t.target().expect("a node")] += 1;
        }
        for (&c, x) in counts.iter().zip(u) {
            let share = f64::from(c) / 3000.0;
            assert!((share - x / total).abs() < 0.03, "{counts:?}");
        }
        // a task to node 2 from 0: executes an option, then explores under the env's goal
        let mut task = p.begin(&[0.0], &[8.0], true, &mut l, &mut rng);
        while task.target() != Some(2) {
            task = p.begin(&[0.0], &[8.0], true, &mut l, &mut rng);
        }
        let goals = follow(&mut p, &mut task, 0.0, &mut l);
        assert_eq!(goals.last(), Some(&8.0));
        assert!(task.arrived);
        assert_eq!(task.successes, 1);
        assert_eq!(p.graph.executions(0, 2), 1, "the execution is counted");
    }

    #[test]
    fn an_option_that_fails_within_its_horizon_is_counted_and_lowers_optimism() {
        let mut l = line();
        let mut p = planner(false);
        let mut rng = Rng::seed_from_u64(0);
        let mut task = p.begin(&[0.0], &[9.0], false, &mut l, &mut rng);
        // the agent is stuck at 0: the option to node 2 runs H = 5 steps, fails; one more
        // try (failures: 1), then the test task gives up
        let mut goal = [0f32];
        let mut steps = 0;
        while p.next(&mut task, &[0.0], &mut goal, &mut l).is_some() {
            steps += 1;
            assert!(steps < 100);
        }
        assert_eq!(steps, 10);
        assert_eq!((task.attempts, task.successes), (2, 0));
        // a training failure counts N[i, j]: p⁺ falls from v + c to v + c/√2
        let mut train = p.begin(&[0.0], &[9.0], true, &mut l, &mut rng);
        train.target = Some(2);
        train.phase = Phase::Navigate;
        for _ in 0..6 {
            p.next(&mut train, &[0.0], &mut goal, &mut l);
        }
        assert_eq!(p.graph.executions(0, 2), 1);
        let v = 0.9f64.powi(8);
        assert!((p.graph.probability(0, 2, v, 0.1) - (v + 0.1 / 2f64.sqrt())).abs() < 1e-12);
    }

    #[test]
    fn eq_8_makes_the_most_novel_explored_state_a_node() {
        let mut l = line();
        let mut p = SkillPlanner::new(settings(true), 1);
        let mut rng = Rng::seed_from_u64(0);
        let mut task = p.begin(&[0.0], &[8.0], true, &mut l, &mut rng);
        assert_eq!(p.graph.len(), 1, "the start is the first node");
        let mut stats = Welford::default();
        for x in [0.5, 0.5, 0.5, 0.5] {
            stats.push(x);
        }
        let mut goal = [0f32];
        // at the start node, which is the only candidate: explore for 3 steps
        let mut at = 0.0;
        for bonus in [0.2, 0.9, 0.4] {
            assert_eq!(p.next(&mut task, &[at], &mut goal, &mut l), Some(SkillTarget::Explore));
            at += 1.0;
            stats.push(bonus);
            p.stepped(&mut task, &[at], 0.0, bonus, &stats);
        }
        assert_eq!(p.next(&mut task, &[at], &mut goal, &mut l), None);
        assert_eq!(p.finish(task, &mut l), 1);
        assert_eq!(p.graph.nodes[1].goal, [2.0], "the state of bonus 0.9");
        // a trajectory no more novel than the running mean + k·std adds none
        let mut task = p.begin(&[0.0], &[8.0], true, &mut l, &mut rng);
        task.phase = Phase::Explore { taken: 0 };
        for _ in 0..3 {
            p.next(&mut task, &[5.0], &mut goal, &mut l);
            p.stepped(&mut task, &[5.0], 0.0, 0.1, &stats);
        }
        assert_eq!(p.finish(task, &mut l), 0);
    }
}
