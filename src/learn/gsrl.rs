//! GSRL's goal generation on the state-transition graph (paper 004,
//! appendices B–D): the boundary divided into groups by hop distance from
//! the last visited state, an attention network over the groups' features
//! that picks one (eq. 2), the highest-valued state of that group as the
//! episode's goal (eq. 3), and the optimal goal of Definition 2, found by
//! planning on the next episode's graph, as the attention's supervised
//! target (eq. 4).
//!
//! Groups (appendix D.3, "extending from neighbour nodes"): with N groups,
//! C_1 holds the boundary states within one hop of s_last (s_last itself
//! included), C_n for 1 < n < N those exactly n hops away, and C_N every
//! other boundary state (N hops or more, or not reachable from s_last
//! along stored edges).
//!
//! Definition 2, as appendix C.2 computes it: in G^{e+1}_0 take the
//! shortest path from the episode's start to the highest-valued state;
//! walking it backwards, the first state already in G^e_0 is g*_e.

use candle_core::{Device, Tensor};

use super::learner::{LearnError, LearnResult, Learner};
use super::net::{Activation, Init, Mlp};
use super::optim::{Adam, AdamConfig};
use super::transition_graph::TransitionGraph;
use crate::rng::Rng;
use crate::signature::Signature;
use crate::spec::{BuildError, Params};

/// The goals of a job's training episodes, chosen by the generator instead
/// of the env (`goals:` of an agent). The runtime calls [`GoalGenerator::begin`]
/// after each training episode's reset, [`GoalGenerator::record`] after each
/// of its steps and [`GoalGenerator::finish`] at its end.
pub trait GoalGenerator: Send {
    /// The goal of the episode about to start from `achieved` (P(s_0)) and
    /// `observation`, with the env's own goal `env_goal`; `None` keeps the
    /// env's goal.
    fn begin(
        &mut self,
        achieved: &[f32],
        observation: &[f32],
        env_goal: &[f32],
        learner: &mut dyn Learner,
    ) -> LearnResult<Option<Vec<f32>>>;
    /// The episode reached `achieved` (P(s_{t+1})) with `observation`.
    fn record(&mut self, achieved: &[f32], observation: &[f32]);
    /// The episode's last step was recorded and the learner is about to
    /// learn from the trajectory: hand it the experience to learn from
    /// ([`Learner::relate`]). Generators without such a rule leave the
    /// learner's sampling alone.
    fn relate(&mut self, learner: &mut dyn Learner) {
        let _ = learner;
    }
    /// The episode ended: learn from it.
    fn finish(&mut self, learner: &mut dyn Learner) -> LearnResult<()>;
    /// Nodes and edges of the generator's graph (E.4's log).
    fn graph_size(&self) -> (usize, usize);
}

/// The box of the goal space a generator is built for.
#[derive(Clone, Debug, PartialEq)]
pub struct GoalBox {
    pub lo: Vec<f32>,
    pub hi: Vec<f32>,
}

/// How a goal generator is built from its checked parameters, for an env
/// whose goal space is `GoalBox`, drawing its weights from the rng.
pub type GoalsBuilder = fn(Params<'_>, GoalBox, &mut Rng) -> Result<Box<dyn GoalGenerator>, BuildError>;

/// A goal generator as the registry lists it.
pub struct GoalsDescriptor {
    pub signature: fn() -> Signature,
    pub build: GoalsBuilder,
}

/// Features per group: mean and max value, mean certainty, mean hop
/// distance over the deepest, the group's share of the boundary, and the
/// offset of its mean centre from the env's goal per axis (over the box).
pub fn feature_width(dims: usize) -> usize {
    5 + dims
}

/// The boundary of `graph` divided into `n` groups by hop distance from
/// `last` (see the module's doc). Each group is sorted by cell.
pub fn groups_by_hops(graph: &TransitionGraph, last: u32, n: usize, hops: &mut Vec<u32>) -> Vec<Vec<u32>> {
    let n = n.max(1);
    graph.hops_from(last, hops);
    let mut groups = vec![Vec::new(); n];
    for &c in graph.boundary() {
        let h = hops[c as usize];
        let k = if h == u32::MAX {
            n - 1
        } else {
            (h.max(1) as usize - 1).min(n - 1)
        };
        groups[k].push(c);
    }
    for g in &mut groups {
        g.sort_unstable();
    }
    groups
}

/// The neighbourhood eq. (6) relates experience by: `at` and its
/// successors in `graph`, sorted.
pub fn related_cells(graph: &TransitionGraph, at: u32) -> Vec<u32> {
    let mut cells: Vec<u32> = graph.successors(at).to_vec();
    cells.push(at);
    cells.sort_unstable();
    cells.dedup();
    cells
}

/// The shortest path in `graph` from `from` to `to` along edges (breadth
/// first, ties to the lower cell), `from` first; `None` when `to` is not
/// reachable.
pub fn shortest_path(graph: &TransitionGraph, from: u32, to: u32, hops: &mut Vec<u32>) -> Option<Vec<u32>> {
    // distances to `to` are what a backward walk needs; BFS forward from
    // `from`, then walk back choosing predecessors one hop nearer
    graph.hops_from(from, hops);
    if hops.get(to as usize).is_none_or(|&h| h == u32::MAX) {
        return None;
    }
    let mut path = vec![to];
    let mut at = to;
    while at != from {
        let d = hops[at as usize];
        // a predecessor of `at` one hop nearer `from`
        let prev = graph
            .nodes()
            .iter()
            .copied()
            .filter(|&p| hops[p as usize].checked_add(1) == Some(d) && graph.successors(p).binary_search(&at).is_ok())
            .min()?;
        path.push(prev);
        at = prev;
    }
    path.reverse();
    Some(path)
}

/// Definition 2's optimal goal of episode e: on `after` (G^{e+1}_0), the
/// shortest path from `start` to the node of highest `value` (ties to the
/// lower cell); walking it backwards, the first node `before` holds
/// (`before(c)`: c was in G^e_0). `None` when `after` has no path there.
pub fn optimal_goal(
    after: &TransitionGraph,
    before: impl Fn(u32) -> bool,
    start: u32,
    value: impl Fn(u32) -> f32,
    hops: &mut Vec<u32>,
) -> Option<u32> {
    let best = after
        .nodes()
        .iter()
        .copied()
        .max_by(|&a, &b| value(a).total_cmp(&value(b)).then(b.cmp(&a)))?;
    let path = shortest_path(after, start, best, hops)?;
    path.iter().rev().copied().find(|&c| before(c))
}

/// The attention of eq. (2): a score per group from its features, softmax
/// over the non-empty groups; trained by cross-entropy toward the group of
/// the optimal goal (eq. 4).
pub struct Attention {
    net: Mlp,
    opt: Adam,
    width: usize,
}

impl Attention {
    pub fn new(width: usize, lr: f64, rng: &mut Rng) -> candle_core::Result<Attention> {
        let net = Mlp::new(&[width, 64, 1], Activation::Relu, Init::Torch, rng)?;
        Ok(Attention {
            opt: Adam::new(net.vars(), AdamConfig::adam(lr)),
            net,
            width,
        })
    }

    /// Softmax scores of `groups` rows of features (row-major); rows whose
    /// `present` is false get 0.
    pub fn weights(&self, features: &[f32], present: &[bool]) -> candle_core::Result<Vec<f32>> {
        let n = present.len();
        let mut scores = vec![0f32; n];
        let fast = self.net.to_fast()?;
        fast.forward_batch(features, n, &mut scores);
        let max = (0..n)
            .filter(|&k| present[k])
            .map(|k| scores[k])
            .fold(f32::NEG_INFINITY, f32::max);
        let mut w: Vec<f32> = (0..n)
            .map(|k| if present[k] { (scores[k] - max).exp() } else { 0.0 })
            .collect();
        let sum: f32 = w.iter().sum();
        if sum > 0.0 {
            for v in &mut w {
                *v /= sum;
            }
        }
        Ok(w)
    }

    /// One Adam step on −log softmax(score)[target] over the present groups;
    /// returns the loss before the step.
    pub fn train(&mut self, features: &[f32], present: &[bool], target: usize) -> candle_core::Result<f32> {
        let n = present.len();
        let x = Tensor::from_slice(features, (n, self.width), &Device::Cpu)?;
        let scores = self.net.forward(&x)?.flatten_all()?;
        let mask: Vec<f32> = present.iter().map(|&p| if p { 0.0 } else { -1e9 }).collect();
        let scores = (scores + Tensor::from_vec(mask, n, &Device::Cpu)?)?;
        let logp = candle_nn::ops::log_softmax(&scores, 0)?;
        let loss = logp.get(target)?.neg()?;
        let value = loss.to_scalar::<f32>()?;
        self.opt.step(&loss.backward()?)?;
        Ok(value)
    }
}

/// The features of each group (see [`feature_width`]) into `out`, rows in
/// group order; `value(c)` is V(s_c, g_env), `goal` the env's goal.
pub fn group_features(
    graph: &TransitionGraph,
    groups: &[Vec<u32>],
    hops: &[u32],
    value: impl Fn(u32) -> f32,
    goal: &[f32],
    extent: &[f32],
    out: &mut Vec<f32>,
) {
    let d = graph.dims();
    let total: usize = groups.iter().map(Vec::len).sum::<usize>().max(1);
    let deepest = groups
        .iter()
        .flatten()
        .map(|&c| hops[c as usize])
        .filter(|&h| h != u32::MAX)
        .max()
        .unwrap_or(0) as f32
        + 1.0;
    out.clear();
    let mut centre = vec![0f32; d];
    for g in groups {
        let m = g.len().max(1) as f32;
        let (mut mean_v, mut max_v, mut cert, mut hop) = (0f32, f32::NEG_INFINITY, 0f32, 0f32);
        let mut mean_c = vec![0f32; d];
        for &c in g {
            let v = value(c);
            mean_v += v / m;
            max_v = max_v.max(v);
            cert += graph.certainty(c) / m;
            let h = hops[c as usize];
            hop += if h == u32::MAX { 1.0 } else { h as f32 / deepest } / m;
            graph.centre(c, &mut centre);
            for i in 0..d {
                mean_c[i] += centre[i] / m;
            }
        }
        if g.is_empty() {
            max_v = 0.0;
        }
        out.extend([mean_v, max_v, cert, hop, g.len() as f32 / total as f32]);
        for i in 0..d {
            out.push((mean_c[i] - goal[i]) / extent[i].max(f32::MIN_POSITIVE));
        }
    }
}

/// Where an episode's goal came from, kept for its end.
struct Chosen {
    groups: Vec<Vec<u32>>,
    features: Vec<f32>,
    present: Vec<bool>,
    start: u32,
    env_goal: Vec<f32>,
    /// Nodes of G^e_0: cells whose first-visit rank is below this.
    nodes_before: u32,
}

/// `goals: gsrl(…)`: GSRL's goal generation (Algorithm 1, lines 3–4, 11,
/// 17–18).
pub struct Gsrl {
    graph: TransitionGraph,
    attention: Attention,
    groups: usize,
    /// Per cell: its first-visit rank (`u32::MAX`: not a node).
    rank: Vec<u32>,
    /// Per cell: the last observation and achieved goal seen in it.
    observation: Vec<Vec<f32>>,
    achieved: Vec<Vec<f32>>,
    /// The cell of the last recorded state.
    at: Option<u32>,
    /// s_last: where the previous episode ended.
    last: Option<u32>,
    chosen: Option<Chosen>,
    extent: Vec<f32>,
    hops: Vec<u32>,
    values: Vec<f32>,
    /// The attention's supervised steps so far.
    pub trained: u64,
}

fn candle(e: candle_core::Error) -> LearnError {
    LearnError::Candle(e)
}

impl Gsrl {
    pub fn new(bounds: &GoalBox, bins: usize, groups: usize, lr: f64, rng: &mut Rng) -> Result<Gsrl, String> {
        let graph = TransitionGraph::new(&bounds.lo, &bounds.hi, bins).map_err(|e| e.to_string())?;
        let cells = bins.pow(graph.dims() as u32);
        Ok(Gsrl {
            attention: Attention::new(feature_width(graph.dims()), lr, rng).map_err(|e| e.to_string())?,
            groups,
            rank: vec![u32::MAX; cells],
            observation: vec![Vec::new(); cells],
            achieved: vec![Vec::new(); cells],
            at: None,
            last: None,
            chosen: None,
            extent: bounds.lo.iter().zip(&bounds.hi).map(|(l, h)| h - l).collect(),
            hops: Vec::new(),
            values: vec![0.0; cells],
            trained: 0,
            graph,
        })
    }

    pub fn graph(&self) -> &TransitionGraph {
        &self.graph
    }

    fn note(&mut self, c: u32, achieved: &[f32], observation: &[f32]) {
        if self.rank[c as usize] == u32::MAX {
            self.rank[c as usize] = self.graph.node_count() as u32 - 1;
        }
        self.observation[c as usize] = observation.to_vec();
        self.achieved[c as usize] = achieved.to_vec();
    }

    /// V(s, goal) of every node, from the learner, into `values` (per cell).
    fn evaluate(&mut self, goal: &[f32], learner: &mut dyn Learner) {
        let nodes = self.graph.nodes();
        let n = nodes.len();
        if n == 0 {
            return;
        }
        let mut obs = Vec::with_capacity(n * self.observation[nodes[0] as usize].len());
        let mut goals = Vec::with_capacity(n * goal.len());
        for &c in nodes {
            obs.extend_from_slice(&self.observation[c as usize]);
            goals.extend_from_slice(goal);
        }
        let mut out = vec![0f32; n];
        learner.values(&obs, &goals, n, &mut out);
        for (&c, v) in nodes.iter().zip(out) {
            self.values[c as usize] = v;
        }
    }
}

impl GoalGenerator for Gsrl {
    fn begin(
        &mut self,
        achieved: &[f32],
        observation: &[f32],
        env_goal: &[f32],
        learner: &mut dyn Learner,
    ) -> LearnResult<Option<Vec<f32>>> {
        self.graph.insert_state(achieved);
        let start = self.graph.cell(achieved);
        self.note(start, achieved, observation);
        self.at = Some(start);
        self.chosen = None;
        if self.graph.boundary().is_empty() || self.graph.node_count() < 2 {
            return Ok(None);
        }
        self.evaluate(env_goal, learner);
        let last = self.last.unwrap_or(start);
        let groups = groups_by_hops(&self.graph, last, self.groups, &mut self.hops);
        let mut features = Vec::new();
        let values = &self.values;
        group_features(
            &self.graph,
            &groups,
            &self.hops,
            |c| values[c as usize],
            env_goal,
            &self.extent,
            &mut features,
        );
        let present: Vec<bool> = groups.iter().map(|g| !g.is_empty()).collect();
        // eq. (2): the group of highest attention; eq. (3): its highest-valued state
        let weights = self.attention.weights(&features, &present).map_err(candle)?;
        let Some(k) = (0..groups.len())
            .filter(|&k| present[k])
            .max_by(|&a, &b| weights[a].total_cmp(&weights[b]).then(b.cmp(&a)))
        else {
            return Ok(None);
        };
        let Some(best) = groups[k]
            .iter()
            .copied()
            .max_by(|&a, &b| values[a as usize].total_cmp(&values[b as usize]).then(b.cmp(&a)))
        else {
            return Ok(None);
        };
        let goal = self.achieved[best as usize].clone();
        self.chosen = Some(Chosen {
            groups,
            features,
            present,
            start,
            env_goal: env_goal.to_vec(),
            nodes_before: self.graph.node_count() as u32,
        });
        Ok(Some(goal))
    }

    fn record(&mut self, achieved: &[f32], observation: &[f32]) {
        let c = self.graph.cell(achieved);
        match self.at {
            Some(prev) => {
                let mut from = vec![0f32; achieved.len()];
                self.graph.centre(prev, &mut from);
                self.graph.insert(&from, achieved);
            }
            None => self.graph.insert_state(achieved),
        }
        self.note(c, achieved, observation);
        self.at = Some(c);
    }

    /// Eq. (6)'s related experience (Algorithm 1, line 13; appendix B: "the
    /// agent samples related trajectories that contain at least one
    /// neighbour state of the current state"): the stored episodes through
    /// the current state's cell or one of its successors in the graph.
    fn relate(&mut self, learner: &mut dyn Learner) {
        let Some(at) = self.at else {
            return;
        };
        let cells = related_cells(&self.graph, at);
        let graph = &self.graph;
        learner.relate(&|g: &[f32]| cells.binary_search(&graph.cell(g)).is_ok());
    }

    fn finish(&mut self, learner: &mut dyn Learner) -> LearnResult<()> {
        self.last = self.at;
        let Some(chosen) = self.chosen.take() else {
            return Ok(());
        };
        // Definition 2 on G^{e+1}_0, the graph as this episode left it
        self.evaluate(&chosen.env_goal, learner);
        let (rank, values) = (&self.rank, &self.values);
        let before = |c: u32| rank[c as usize] < chosen.nodes_before;
        let Some(best) = optimal_goal(
            &self.graph,
            before,
            chosen.start,
            |c| values[c as usize],
            &mut self.hops,
        ) else {
            return Ok(());
        };
        // eq. (4): toward the group that held g*_e (none when it was not on the boundary)
        if let Some(target) = chosen.groups.iter().position(|g| g.binary_search(&best).is_ok()) {
            if chosen.present.iter().filter(|&&p| p).count() > 1 {
                let loss = self
                    .attention
                    .train(&chosen.features, &chosen.present, target)
                    .map_err(candle)?;
                super::learner::finite_value(loss, "gsrl attention", self.trained, "cross-entropy")?;
                self.trained += 1;
            }
        }
        Ok(())
    }

    fn graph_size(&self) -> (usize, usize) {
        (self.graph.node_count(), self.graph.edge_count())
    }
}

/// `gsrl`: the registry's descriptor.
pub static GSRL: GoalsDescriptor = GoalsDescriptor { signature, build };

fn signature() -> Signature {
    use crate::signature::params::{component, int, p, positive};
    use crate::signature::{Default as D, Family};
    component(
        "gsrl",
        Family::Goals,
        "GSRL's goals (paper 004): the boundary of a state-transition graph over the replay buffer in groups by hop \
         distance from the last visited state, a group chosen by attention, its highest-valued state the goal",
        vec![
            p(
                "groups",
                int(1, 64),
                D::Int(3),
                "groups the boundary is divided into (N)",
            ),
            p(
                "bins",
                int(1, 1024),
                D::Int(20),
                "bins per goal dimension of the graph's discretisation (K)",
            ),
            p(
                "lr",
                positive(),
                D::Float(1e-3),
                "Adam learning rate of the attention network",
            ),
        ],
    )
}

fn build(p: Params<'_>, bounds: GoalBox, rng: &mut Rng) -> Result<Box<dyn GoalGenerator>, BuildError> {
    let g = Gsrl::new(&bounds, p.size("bins")?, p.size("groups")?, p.float("lr")?, rng).map_err(|e| p.fault(e))?;
    Ok(Box::new(g))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng as _, SeedableRng};

    fn at(x: usize, y: usize) -> [f32; 2] {
        [x as f32 + 0.5, y as f32 + 0.5]
    }

    /// Every move of every cell of an n × n open grid: the fully explored
    /// graph of a deterministic 9-move world.
    fn full(n: usize) -> TransitionGraph {
        let mut g = TransitionGraph::new(&[0.0, 0.0], &[n as f32, n as f32], n).unwrap();
        for x in 0..n {
            for y in 0..n {
                for dx in -1i32..=1 {
                    for dy in -1i32..=1 {
                        let (x2, y2) = (x as i32 + dx, y as i32 + dy);
                        if (0..n as i32).contains(&x2) && (0..n as i32).contains(&y2) {
                            g.insert(&at(x, y), &at(x2 as usize, y2 as usize));
                        }
                    }
                }
            }
        }
        g
    }

    #[test]
    fn groups_by_hop_distance_against_a_hand_count() {
        // a 6 × 6 grid over 6 × 3 units (rows half a unit high): a corridor
        // walked east along the bottom row, (0,0) → … → (5,0), then back west
        // from (5,0) to (3,0), the last visited state
        let mut g = TransitionGraph::new(&[0.0, 0.0], &[6.0, 3.0], 6).unwrap();
        for x in 0..5 {
            g.insert(&[x as f32 + 0.5, 0.25], &[x as f32 + 1.5, 0.25]);
        }
        g.insert(&[5.5, 0.25], &[4.5, 0.25]);
        g.insert(&[4.5, 0.25], &[3.5, 0.25]);
        let mut hops = Vec::new();
        // by hand: every node is on the boundary (none took all its moves);
        // along the edges from (3,0), (4,0) is one hop and (5,0) two, and
        // (0,0)–(2,0) cannot be reached (no edge leads west of (3,0))
        let groups = groups_by_hops(&g, g.cell(&[3.5, 0.25]), 3, &mut hops);
        let cell = |x: f32| g.cell(&[x + 0.5, 0.25]);
        assert_eq!(groups[0], vec![cell(3.0), cell(4.0)], "C1: s_last and its successor");
        assert_eq!(groups[1], vec![cell(5.0)], "C2: two hops");
        assert_eq!(groups[2], vec![cell(0.0), cell(1.0), cell(2.0)], "C3: the rest");
        assert_eq!(groups.iter().map(Vec::len).sum::<usize>(), g.boundary().len());
        // one group holds the whole boundary
        let one = groups_by_hops(&g, cell(3.0), 1, &mut hops);
        assert_eq!(one[0].len(), 6);
    }

    #[test]
    fn proposition_2_the_optimal_goal_lies_in_the_boundary() {
        // Q = Q*: the value of a cell is minus its Chebyshev distance to the
        // terminal corner; G^{e+1}_0 is the fully explored 8 × 8 grid and G^e_0
        // a random walk from the start, 200 times over
        let n = 8;
        let after = full(n);
        let terminal = after.cell(&at(n - 1, n - 1));
        let value = |c: u32| {
            let (x, y) = (after.coordinate(c, 0) as f32, after.coordinate(c, 1) as f32);
            -((n as f32 - 1.0 - x).max(n as f32 - 1.0 - y))
        };
        let mut rng = Rng::seed_from_u64(11);
        let mut hops = Vec::new();
        let mut checked = 0;
        for trial in 0..200 {
            let mut before = TransitionGraph::new(&[0.0, 0.0], &[n as f32, n as f32], n).unwrap();
            let (mut x, mut y) = (0usize, 0usize);
            before.insert_state(&at(x, y));
            for _ in 0..rng.random_range(1..120) {
                let (nx, ny) = (
                    (x as i32 + rng.random_range(-1..=1)).clamp(0, n as i32 - 1) as usize,
                    (y as i32 + rng.random_range(-1..=1)).clamp(0, n as i32 - 1) as usize,
                );
                before.insert(&at(x, y), &at(nx, ny));
                (x, y) = (nx, ny);
            }
            if before.contains(terminal) {
                continue;
            }
            let start = before.cell(&at(0, 0));
            let g = optimal_goal(&after, |c| before.contains(c), start, value, &mut hops)
                .unwrap_or_else(|| panic!("trial {trial}: no optimal goal"));
            assert!(before.contains(g));
            assert!(
                before.on_boundary(g),
                "trial {trial}: the optimal goal {g} is not on the boundary of G^e_0"
            );
            checked += 1;
        }
        assert!(checked > 150, "only {checked} trials left the terminal unexplored");
        // on the full graph itself the optimal goal is the terminal state
        let g = optimal_goal(&after, |c| after.contains(c), 0, value, &mut hops);
        assert_eq!(g, Some(terminal));
    }

    #[test]
    fn related_cells_are_the_state_and_its_successors() {
        // 0 -> 1 -> 2 and 0 -> 3 on a 4 x 4 graph over [0, 4)^2
        let mut g = TransitionGraph::new(&[0.0, 0.0], &[4.0, 4.0], 4).unwrap();
        g.insert(&at(0, 0), &at(1, 0));
        g.insert(&at(1, 0), &at(2, 0));
        g.insert(&at(0, 0), &at(0, 1));
        let (c0, c1, c3) = (g.cell(&at(0, 0)), g.cell(&at(1, 0)), g.cell(&at(0, 1)));
        let mut want = vec![c0, c1, c3];
        want.sort_unstable();
        assert_eq!(related_cells(&g, c0), want);
        assert_eq!(related_cells(&g, c3), vec![c3], "a sink relates only to itself");
    }

    #[test]
    fn shortest_paths_follow_edges() {
        let g = full(5);
        let mut hops = Vec::new();
        let p = shortest_path(&g, g.cell(&at(0, 0)), g.cell(&at(4, 2)), &mut hops).unwrap();
        assert_eq!(p.len(), 5, "four diagonal-or-straight moves: {p:?}");
        for w in p.windows(2) {
            assert!(g.successors(w[0]).contains(&w[1]));
        }
    }

    #[test]
    fn the_attention_learns_to_pick_the_optimal_goal_s_group() {
        let mut rng = Rng::seed_from_u64(3);
        let mut a = Attention::new(feature_width(2), 1e-2, &mut rng).unwrap();
        // three groups; the target is always the one with the highest max value
        let present = [true, true, true];
        let mut last = 0.0;
        let mut cases = Vec::new();
        for _ in 0..64 {
            let mut f = Vec::new();
            let mut best = (0, f32::NEG_INFINITY);
            for k in 0..3 {
                let v: f32 = rng.random_range(-5.0..0.0);
                if v > best.1 {
                    best = (k, v);
                }
                f.extend([v, v, rng.random(), rng.random(), 1.0 / 3.0, rng.random(), rng.random()]);
            }
            cases.push((f, best.0));
        }
        for epoch in 0..60 {
            let mut total = 0.0;
            for (f, t) in &cases {
                total += a.train(f, &present, *t).unwrap();
            }
            if epoch == 0 {
                last = total;
            }
            if epoch == 59 {
                assert!(total < last * 0.5, "the loss fell from {last} to only {total}");
            }
        }
        let right = cases
            .iter()
            .filter(|(f, t)| {
                let w = a.weights(f, &present).unwrap();
                (0..3).max_by(|&i, &j| w[i].total_cmp(&w[j])) == Some(*t)
            })
            .count();
        assert!(
            right >= 56,
            "the attention picks the target group in {right} of 64 cases"
        );
        // an absent group gets no weight
        let w = a.weights(&cases[0].0, &[true, false, true]).unwrap();
        assert_eq!(w[1], 0.0);
        assert!((w[0] + w[2] - 1.0).abs() < 1e-5);
    }
}
