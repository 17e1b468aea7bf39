//! The reachability graph RGL learns (Algorithm 1 of the RGL paper): nodes
//! are goal-space waypoints, directed edges say "the policy gets from here
//! to there", weighted by the policy's distance d^π.
//!
//! Invariants the planner relies on:
//! - a failed traversal sets its edge's cost to +∞; the edge is kept, so it
//!   is never created again, and paths only use finite edges;
//! - `grow` adds a candidate unless some node is within `eta_node` of it
//!   in both directions, and only with at least one incoming edge (a node
//!   nothing can reach would be useless for planning);
//! - everything is deterministic: ties go to the lowest node index.

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};

use petgraph::graph::{DiGraph, EdgeIndex, NodeIndex};
use petgraph::visit::{Bfs, EdgeFiltered, EdgeRef};
use petgraph::Direction;

/// A waypoint.
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    pub goal: Vec<f32>,
    /// Times this node was selected for exploration.
    pub explored: u32,
}

/// A directed edge; `cost` is +∞ once a traversal failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Edge {
    pub cost: f64,
}

/// Batched distances d(from_k, to_k) for `n` pairs of goals (row-major).
pub trait Distance {
    fn distances(&mut self, from: &[f32], to: &[f32], n: usize, out: &mut [f32]);

    /// `Some(stamp)` when the distances are a function of their arguments
    /// alone for as long as the stamp stays the same (a frozen learner's
    /// values), so that [`ReachGraph::grow`] may keep them between calls;
    /// `None` (the default) keeps nothing.
    fn stamp(&mut self) -> Option<u64> {
        None
    }
}

impl<F: FnMut(&[f32], &[f32]) -> f32> Distance for F {
    fn distances(&mut self, from: &[f32], to: &[f32], n: usize, out: &mut [f32]) {
        let d = from.len() / n.max(1);
        for k in 0..n {
            out[k] = self(&from[k * d..(k + 1) * d], &to[k * d..(k + 1) * d]);
        }
    }
}

/// Thresholds of `grow`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GrowRule {
    /// A candidate farther than this from every node (both ways) is new.
    pub eta_node: f32,
    /// Edges link a new node to nodes within this distance.
    pub eta_edge: f32,
    /// Keep a candidate that is near a node when it would link some node
    /// `u` (an in-edge `u → c`) to some node `w` (`c → w`) that no finite
    /// path leads from `u` to. d^π cannot see walls, so in a 1-wide corridor
    /// the corner between two nodes is "near" both; once the edge round the
    /// corner fails (a greedy policy pushes into the wall) nothing else
    /// joins the two sides, and without this the graph never grows past it.
    pub bridge: bool,
    /// `Some(reach)`: a candidate near a node (both ways, by the distance)
    /// is redundant only if the agent travelled between them: it is within
    /// `reach` of the node, or the explored trail leading to it passes
    /// within `reach` of the node and every state on the way since was near
    /// the node too. d^π cannot see walls, so it calls two parallel 1-wide
    /// corridors (the teeth of a comb, the rings of a spiral) near; a walk
    /// between them leaves the node's neighbourhood, so under this rule a
    /// state in the next corridor becomes a node. `None`: the paper's rule.
    pub travelled: Option<f32>,
}

fn euclid(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f32>().sqrt()
}

/// The graph.
#[derive(Clone, Debug, Default)]
pub struct ReachGraph {
    g: DiGraph<Node, Edge>,
    kept: Kept,
}

/// Candidates kept at most, each with its distances to and from the nodes.
const KEPT_CANDIDATES: usize = 4096;

/// Distances between candidates and the nodes, kept by `grow` while the
/// [`Distance::stamp`] holds: exploration revisits states (a grid maze has
/// few), and a frozen policy's distances of a state never change, so each
/// (node, candidate) pair is measured once. A kept distance is the bits the
/// batched call gives, since every row of it is computed alone.
#[derive(Clone, Debug, Default)]
struct Kept {
    stamp: Option<u64>,
    /// Per candidate (its bits), d(node k → c) and d(c → node k) for the
    /// first nodes.
    rows: HashMap<Vec<u32>, (Vec<f32>, Vec<f32>)>,
}

impl ReachGraph {
    pub fn new() -> ReachGraph {
        ReachGraph::default()
    }

    pub fn node_count(&self) -> usize {
        self.g.node_count()
    }

    pub fn edge_count(&self) -> usize {
        self.g.edge_count()
    }

    /// Edges that have not been pruned.
    pub fn finite_edge_count(&self) -> usize {
        self.g.edge_weights().filter(|e| e.cost.is_finite()).count()
    }

    pub fn node(&self, v: NodeIndex) -> &Node {
        &self.g[v]
    }

    pub fn nodes(&self) -> impl Iterator<Item = (NodeIndex, &Node)> {
        self.g.node_indices().map(|i| (i, &self.g[i]))
    }

    /// Every edge as (from, to, cost).
    pub fn edges(&self) -> impl Iterator<Item = (NodeIndex, NodeIndex, f64)> + '_ {
        self.g
            .edge_references()
            .map(|e| (e.source(), e.target(), e.weight().cost))
    }

    pub fn add_node(&mut self, goal: Vec<f32>) -> NodeIndex {
        self.g.add_node(Node { goal, explored: 0 })
    }

    /// Set how often node `v` was selected for exploration (a planner that
    /// keeps its own graph mirrors its counts here).
    pub fn set_explored(&mut self, v: NodeIndex, times: u32) {
        self.g[v].explored = times;
    }

    fn find_edge(&self, a: NodeIndex, b: NodeIndex) -> Option<EdgeIndex> {
        self.g.find_edge(a, b)
    }

    /// The cost of edge a → b, if there is one.
    pub fn cost(&self, a: NodeIndex, b: NodeIndex) -> Option<f64> {
        self.find_edge(a, b).map(|e| self.g[e].cost)
    }

    /// Create edge a → b with `cost` unless an edge a → b exists already
    /// (a pruned one included: pruned edges are never re-created). Returns
    /// whether an edge was created.
    pub fn link(&mut self, a: NodeIndex, b: NodeIndex, cost: f64) -> bool {
        if a == b || self.find_edge(a, b).is_some() {
            return false;
        }
        self.g.add_edge(a, b, Edge { cost });
        true
    }

    /// A traversal a → b failed: its cost becomes +∞ for good.
    pub fn prune(&mut self, a: NodeIndex, b: NodeIndex) {
        if let Some(e) = self.find_edge(a, b) {
            self.g[e].cost = f64::INFINITY;
        }
    }

    /// The cheapest path a → … → b through finite edges (Dijkstra via
    /// petgraph's A* with a zero heuristic), nodes included at both ends.
    pub fn shortest_path(&self, a: NodeIndex, b: NodeIndex) -> Option<(f64, Vec<NodeIndex>)> {
        self.shortest_path_avoiding(a, b, &[])
    }

    /// [`ReachGraph::shortest_path`] without the edges `avoid` (a task's
    /// own failures, which a test task must not prune).
    pub fn shortest_path_avoiding(
        &self,
        a: NodeIndex,
        b: NodeIndex,
        avoid: &[(NodeIndex, NodeIndex)],
    ) -> Option<(f64, Vec<NodeIndex>)> {
        let finite = EdgeFiltered::from_fn(&self.g, |e: petgraph::graph::EdgeReference<'_, Edge>| {
            e.weight().cost.is_finite() && !avoid.contains(&(e.source(), e.target()))
        });
        petgraph::algo::astar(&finite, a, |n| n == b, |e| e.weight().cost, |_| 0.0)
    }

    /// The least explored node reachable from `from` through finite edges
    /// (`from` itself included), counting the selection.
    pub fn select_exploration_node(&mut self, from: NodeIndex) -> NodeIndex {
        let finite = EdgeFiltered::from_fn(&self.g, |e: petgraph::graph::EdgeReference<'_, Edge>| {
            e.weight().cost.is_finite()
        });
        let mut bfs = Bfs::new(&finite, from);
        let mut best = from;
        while let Some(v) = bfs.next(&finite) {
            let (ev, eb) = (self.g[v].explored, self.g[best].explored);
            if ev < eb || (ev == eb && v.index() < best.index()) {
                best = v;
            }
        }
        self.g[best].explored += 1;
        best
    }

    /// The node nearest to `goal` by `distance` (from the goal to the node
    /// when `towards` is false, from the node to the goal otherwise), with
    /// that distance; `None` for an empty graph.
    pub fn nearest(&self, goal: &[f32], towards: bool, distance: &mut dyn Distance) -> Option<(NodeIndex, f32)> {
        self.nearest_except(goal, towards, distance, &[])
    }

    /// The node nearest `goal` in plain goal-space distance, if one lies
    /// within `radius` (the agent at `goal` has reached it), skipping `except`.
    pub fn within(&self, goal: &[f32], radius: f32, except: &[NodeIndex]) -> Option<NodeIndex> {
        let mut best: Option<(f32, NodeIndex)> = None;
        for v in self.g.node_indices().filter(|v| !except.contains(v)) {
            let d = self.g[v]
                .goal
                .iter()
                .zip(goal)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f32>()
                .sqrt();
            if d <= radius && best.is_none_or(|(b, _)| d < b) {
                best = Some((d, v));
            }
        }
        best.map(|(_, v)| v)
    }

    /// [`ReachGraph::nearest`] among the nodes not in `except`.
    pub fn nearest_except(
        &self,
        goal: &[f32],
        towards: bool,
        distance: &mut dyn Distance,
        except: &[NodeIndex],
    ) -> Option<(NodeIndex, f32)> {
        let n = self.g.node_count();
        if n == 0 {
            return None;
        }
        let (from, to) = self.pairs(goal, towards);
        let mut out = vec![0f32; n];
        distance.distances(&from, &to, n, &mut out);
        let mut best: Option<usize> = None;
        for k in (0..n).filter(|&k| !except.contains(&NodeIndex::new(k))) {
            if best.is_none_or(|b| out[k] < out[b]) {
                best = Some(k);
            }
        }
        best.map(|b| (NodeIndex::new(b), out[b]))
    }

    /// Rows pairing `goal` with every node: (node, goal) when `towards`,
    /// (goal, node) otherwise.
    fn pairs(&self, goal: &[f32], towards: bool) -> (Vec<f32>, Vec<f32>) {
        self.pairs_from(goal, towards, 0)
    }

    /// [`ReachGraph::pairs`] with the nodes from index `first` on.
    fn pairs_from(&self, goal: &[f32], towards: bool, first: usize) -> (Vec<f32>, Vec<f32>) {
        let n = self.g.node_count() - first;
        let mut nodes = Vec::with_capacity(n * goal.len());
        for v in self.g.node_indices().skip(first) {
            nodes.extend_from_slice(&self.g[v].goal);
        }
        let repeated: Vec<f32> = goal.iter().copied().cycle().take(n * goal.len()).collect();
        if towards {
            (nodes, repeated)
        } else {
            (repeated, nodes)
        }
    }

    /// Grow the graph from the goals `candidates` visited while exploring
    /// (row-major, in visit order). Each candidate costs one batched call of
    /// 2·|V| distances (to and from every node). Returns the nodes added.
    /// Once `halt` is set (the stall guard), the candidates left are skipped.
    pub fn grow(
        &mut self,
        candidates: &[f32],
        goal_dim: usize,
        rule: GrowRule,
        distance: &mut dyn Distance,
        halt: &AtomicBool,
    ) -> Vec<NodeIndex> {
        self.grow_trail(None, candidates, goal_dim, rule, distance, halt)
    }

    /// [`ReachGraph::grow`] from a trail that began at `origin` (where the
    /// exploration started; not itself a candidate), which
    /// [`GrowRule::travelled`] reads as the trail's first state.
    pub fn grow_trail(
        &mut self,
        origin: Option<&[f32]>,
        candidates: &[f32],
        goal_dim: usize,
        rule: GrowRule,
        distance: &mut dyn Distance,
        halt: &AtomicBool,
    ) -> Vec<NodeIndex> {
        let stamp = distance.stamp();
        if stamp.is_none() || stamp != self.kept.stamp {
            self.kept = Kept {
                stamp,
                rows: HashMap::new(),
            };
        }
        let mut added = Vec::new();
        // rule.travelled: the trail so far, each state with which nodes it was near
        let mut trail: Vec<(&[f32], Vec<bool>)> = Vec::new();
        if let (Some(_), Some(o)) = (rule.travelled, origin) {
            if self.g.node_count() > 0 && o.len() == goal_dim {
                let (_, near) = self.distances_both(o, rule, distance);
                trail.push((o, near));
            }
        }
        for c in candidates.chunks_exact(goal_dim) {
            if halt.load(Ordering::Relaxed) {
                break;
            }
            let n = self.g.node_count();
            if n == 0 {
                added.push(self.add_node(c.to_vec()));
                trail.push((c, Vec::new()));
                continue;
            }
            let (d, near) = match rule.travelled {
                Some(reach) => {
                    // every state of the trail is measured, even one on a node,
                    // so the trail stays contiguous
                    let (d, near_each) = self.distances_both(c, rule, distance);
                    let on_node = self.within(c, 0.0, &[]).is_some();
                    let near = (0..n).any(|k| near_each[k] && self.travelled_to(k, c, &trail, reach));
                    trail.push((c, near_each));
                    if on_node {
                        continue;
                    }
                    (d, near)
                }
                None => {
                    // A node's own state is redundant whatever d^π says of it: V(g, g)
                    // is never trained, so d^π(g, g) can exceed η_node, and without
                    // this a grid maze's few cells became thousands of copies, linked
                    // near-completely (2,071 nodes and 4.1 M edges on a 40-cell maze),
                    // every grow slower than the last: a run that seemed to hang.
                    if self.within(c, 0.0, &[]).is_some() {
                        continue;
                    }
                    let (d, near_each) = self.distances_both(c, rule, distance);
                    // Algorithm 1: a node close both ways makes the candidate redundant
                    (d, near_each.iter().any(|&x| x))
                }
            };
            let (d_in, d_out) = d.split_at(n);
            let ins: Vec<usize> = (0..n).filter(|&k| d_in[k] < rule.eta_edge).collect();
            let outs: Vec<usize> = (0..n).filter(|&k| d_out[k] < rule.eta_edge).collect();
            if ins.is_empty() || (near && !(rule.bridge && self.bridges(&ins, &outs))) {
                continue;
            }
            let v = self.add_node(c.to_vec());
            for k in ins {
                self.link(NodeIndex::new(k), v, f64::from(d_in[k]));
            }
            for k in outs {
                self.link(v, NodeIndex::new(k), f64::from(d_out[k]));
            }
            added.push(v);
        }
        added
    }

    /// d(node → c) for every node, then d(c → node), in one batched call,
    /// and whether each node is within `eta_node` of `c` both ways.
    /// With a [`Distance::stamp`], only the pairs of nodes not yet kept for
    /// `c` are measured.
    fn distances_both(&mut self, c: &[f32], rule: GrowRule, distance: &mut dyn Distance) -> (Vec<f32>, Vec<bool>) {
        let n = self.g.node_count();
        let key: Vec<u32> = c.iter().map(|v| v.to_bits()).collect();
        let keep = self.kept.stamp.is_some();
        let (mut d_in, mut d_out) = match keep {
            true => self.kept.rows.remove(&key).unwrap_or_default(),
            false => Default::default(),
        };
        let known = d_in.len().min(n);
        d_in.truncate(known);
        d_out.truncate(known);
        if known < n {
            // one call: rows 0..m are node → c, rows m..2m are c → node
            let m = n - known;
            let (into_from, into_to) = self.pairs_from(c, true, known);
            let (out_from, out_to) = self.pairs_from(c, false, known);
            let from = [into_from, out_from].concat();
            let to = [into_to, out_to].concat();
            let mut fresh = vec![0f32; 2 * m];
            distance.distances(&from, &to, 2 * m, &mut fresh);
            d_in.extend_from_slice(&fresh[..m]);
            d_out.extend_from_slice(&fresh[m..]);
        }
        let d = [&d_in[..], &d_out[..]].concat();
        if keep {
            if self.kept.rows.len() >= KEPT_CANDIDATES {
                self.kept.rows.clear();
            }
            self.kept.rows.insert(key, (d_in, d_out));
        }
        let near = (0..n)
            .map(|k| d[k] <= rule.eta_node && d[n + k] <= rule.eta_node)
            .collect();
        (d, near)
    }

    /// [`GrowRule::travelled`]: whether `c` is within `reach` of node `k`,
    /// or the `trail` before it, walked back, comes within `reach` of `k`
    /// before it leaves `k`'s neighbourhood. A node added during this grow
    /// is not in the flags of the states before it, but walking back meets
    /// its own state (on it) first.
    fn travelled_to(&self, k: usize, c: &[f32], trail: &[(&[f32], Vec<bool>)], reach: f32) -> bool {
        let node = &self.g[NodeIndex::new(k)].goal;
        let on = |s: &[f32]| euclid(s, node) <= reach;
        if on(c) {
            return true;
        }
        for (s, near) in trail.iter().rev() {
            if on(s) {
                return true;
            }
            if !near.get(k).copied().unwrap_or(false) {
                return false;
            }
        }
        false
    }

    /// Whether some node of `outs` cannot be reached over finite edges from
    /// some node of `ins` (other than itself).
    fn bridges(&self, ins: &[usize], outs: &[usize]) -> bool {
        let finite = EdgeFiltered::from_fn(&self.g, |e: petgraph::graph::EdgeReference<'_, Edge>| {
            e.weight().cost.is_finite()
        });
        let mut seen = vec![false; self.g.node_count()];
        ins.iter().any(|&u| {
            seen.fill(false);
            let mut bfs = Bfs::new(&finite, NodeIndex::new(u));
            while let Some(x) = bfs.next(&finite) {
                seen[x.index()] = true;
            }
            outs.iter().any(|&w| w != u && !seen[w])
        })
    }

    /// Nodes with an edge into `v`.
    pub fn predecessors(&self, v: NodeIndex) -> Vec<NodeIndex> {
        let mut p: Vec<NodeIndex> = self.g.neighbors_directed(v, Direction::Incoming).collect();
        p.sort();
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Euclidean distance in a world with a wall on x = 0 that d^π cannot
    /// see (as a value function smooths over thin walls).
    fn euclid(a: &[f32], b: &[f32]) -> f32 {
        a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f32>().sqrt()
    }

    #[test]
    fn a_wall_between_two_nodes_gets_its_edge_pruned_after_one_failed_traversal() {
        let mut g = ReachGraph::new();
        let a = g.add_node(vec![-0.5, 0.0]);
        let b = g.add_node(vec![0.5, 0.0]);
        let c = g.add_node(vec![-0.5, 2.0]);
        let d = g.add_node(vec![0.5, 2.0]);
        // the value function links a and b across the wall; the detour goes through the gap at y = 2
        for (x, y, w) in [(a, b, 1.0), (a, c, 2.0), (c, d, 1.0), (d, b, 2.0)] {
            assert!(g.link(x, y, w));
        }
        assert_eq!(g.shortest_path(a, b).unwrap().1, vec![a, b]);
        // the policy fails to cross the wall once
        g.prune(a, b);
        assert_eq!(g.cost(a, b), Some(f64::INFINITY));
        let (cost, path) = g.shortest_path(a, b).expect("the detour");
        assert_eq!(path, vec![a, c, d, b]);
        assert_eq!(cost, 5.0);
        assert_eq!((g.edge_count(), g.finite_edge_count()), (4, 3));
    }

    #[test]
    fn pruned_edges_are_never_recreated() {
        let mut g = ReachGraph::new();
        let a = g.add_node(vec![0.0]);
        let b = g.add_node(vec![1.0]);
        assert!(g.link(a, b, 0.3));
        g.prune(a, b);
        assert!(!g.link(a, b, 0.1), "a pruned edge must stay pruned");
        assert_eq!(g.cost(a, b), Some(f64::INFINITY));
        assert!(g.shortest_path(a, b).is_none());
        // grow near b does not resurrect it either
        let mut dist = |x: &[f32], y: &[f32]| euclid(x, y);
        g.grow(
            &[5.0],
            1,
            GrowRule {
                eta_node: 0.5,
                eta_edge: 10.0,
                bridge: false,
                travelled: None,
            },
            &mut dist,
            &AtomicBool::new(false),
        );
        assert_eq!(g.cost(a, b), Some(f64::INFINITY));
    }

    #[test]
    fn no_node_is_added_without_an_incoming_edge() {
        let mut g = ReachGraph::new();
        g.add_node(vec![0.0, 0.0]);
        // a one-way world: nothing can reach a candidate, though it can reach the node
        let mut one_way = |from: &[f32], to: &[f32]| if to[0] > from[0] { 100.0 } else { 0.2 * euclid(from, to) };
        let rule = GrowRule {
            eta_node: 0.1,
            eta_edge: 0.5,
            bridge: false,
            travelled: None,
        };
        let added = g.grow(&[1.0, 0.0], 2, rule, &mut one_way, &AtomicBool::new(false));
        assert!(added.is_empty() && g.node_count() == 1, "no in-edge, no node");
        // the reverse world reaches it: added, with an in-edge
        let mut reachable = |from: &[f32], to: &[f32]| 0.2 * euclid(from, to);
        let added = g.grow(&[1.0, 0.0], 2, rule, &mut reachable, &AtomicBool::new(false));
        assert_eq!(added.len(), 1);
        assert_eq!(g.predecessors(added[0]), vec![NodeIndex::new(0)]);
    }

    #[test]
    fn grow_adds_only_candidates_farther_than_eta_node_from_every_node() {
        let mut g = ReachGraph::new();
        let mut dist = |x: &[f32], y: &[f32]| euclid(x, y);
        let rule = GrowRule {
            eta_node: 1.0,
            eta_edge: 2.0,
            bridge: false,
            travelled: None,
        };
        // a trajectory along a line, every 0.5
        let path: Vec<f32> = (0..=10).map(|k| k as f32 * 0.5).collect();
        let added = g.grow(&path, 1, rule, &mut dist, &AtomicBool::new(false));
        let goals: Vec<f32> = added.iter().map(|&v| g.node(v).goal[0]).collect();
        assert_eq!(goals, vec![0.0, 1.5, 3.0, 4.5]);
        // consecutive nodes are linked both ways, far ones not at all
        assert!(g.cost(NodeIndex::new(0), NodeIndex::new(1)).is_some());
        assert!(g.cost(NodeIndex::new(1), NodeIndex::new(0)).is_some());
        assert!(g.cost(NodeIndex::new(0), NodeIndex::new(2)).is_none());
    }

    /// An asymmetric distance that counts the pairs it measures and those it
    /// measured before, with a stamp.
    struct Counted {
        pairs: usize,
        again: usize,
        seen: std::collections::HashSet<(u32, u32)>,
        stamp: Option<u64>,
    }

    impl Distance for Counted {
        fn distances(&mut self, from: &[f32], to: &[f32], n: usize, out: &mut [f32]) {
            self.pairs += n;
            for k in 0..n {
                if !self.seen.insert((from[k].to_bits(), to[k].to_bits())) {
                    self.again += 1;
                }
                out[k] = (to[k] - from[k]).abs() * if to[k] > from[k] { 0.9 } else { 1.1 };
            }
        }

        fn stamp(&mut self) -> Option<u64> {
            self.stamp
        }
    }

    #[test]
    fn kept_distances_grow_the_same_graph_measuring_each_pair_once() {
        let rule = |travelled| GrowRule {
            eta_node: 0.9,
            eta_edge: 2.0,
            bridge: false,
            travelled,
        };
        // trails back and forth over the same few states, as exploration in a
        // grid maze walks
        let trails: Vec<Vec<f32>> = vec![
            vec![0.0, 0.5, 1.0, 1.5, 1.0, 0.5, 1.0, 1.5, 2.0],
            vec![2.0, 2.5, 3.0, 2.5, 2.0, 2.5, 3.0, 3.5],
            vec![3.5, 3.0, 2.5, 2.0, 1.5, 1.0, 4.0, 4.5, 4.0],
        ];
        for travelled in [None, Some(0.6)] {
            let grown = |stamps: [Option<u64>; 3]| {
                let mut g = ReachGraph::new();
                let mut d = Counted {
                    pairs: 0,
                    again: 0,
                    seen: Default::default(),
                    stamp: None,
                };
                for (trail, stamp) in trails.iter().zip(stamps) {
                    d.stamp = stamp;
                    g.grow_trail(
                        Some(&trail[..1]),
                        trail,
                        1,
                        rule(travelled),
                        &mut d,
                        &AtomicBool::new(false),
                    );
                }
                let nodes: Vec<f32> = g.nodes().map(|(_, n)| n.goal[0]).collect();
                let edges: Vec<(usize, usize, u64)> =
                    g.edges().map(|(a, b, c)| (a.index(), b.index(), c.to_bits())).collect();
                (nodes, edges, d.pairs, d.again)
            };
            let (nodes, edges, measured, again) = grown([None; 3]);
            assert!(again > 0, "{travelled:?}: the trails revisit states");
            assert!(nodes.len() >= 4, "{travelled:?}: the trails grow a graph ({nodes:?})");
            let kept = grown([Some(7); 3]);
            assert_eq!(
                (&kept.0, &kept.1),
                (&nodes, &edges),
                "{travelled:?}: the same graph, bit for bit"
            );
            assert!(
                kept.2 < measured,
                "{travelled:?}: revisited states are not measured again ({} pairs, {measured} without)",
                kept.2
            );
            // a new stamp (other weights) measures afresh
            let fresh = grown([Some(7), Some(8), Some(9)]);
            assert_eq!((&fresh.0, &fresh.1), (&nodes, &edges));
            assert!(
                kept.2 < fresh.2 && fresh.2 <= measured,
                "{travelled:?}: a changed stamp keeps nothing from before ({} pairs)",
                fresh.2
            );
        }
    }

    #[test]
    fn a_candidate_on_a_node_is_redundant_whatever_the_distance_says() {
        let mut g = ReachGraph::new();
        // d^π(g, g) is never trained: here every pair, equal or not, looks 0.15 apart
        let mut untrained = |_: &[f32], _: &[f32]| 0.15;
        let rule = GrowRule {
            eta_node: 0.1,
            eta_edge: 0.2,
            bridge: false,
            travelled: None,
        };
        // an exploration that walks back and forth over three cells, 100 times
        let walk: Vec<f32> = (0..300).map(|k| (k % 3) as f32).collect();
        let added = g.grow(&walk, 1, rule, &mut untrained, &AtomicBool::new(false));
        assert_eq!(added.len(), 3, "one node per distinct state");
        assert_eq!(g.node_count(), 3);
        assert_eq!(g.edge_count(), 6, "each pair linked both ways, once");
    }

    #[test]
    fn exploration_picks_the_least_explored_reachable_node() {
        let mut g = ReachGraph::new();
        let a = g.add_node(vec![0.0]);
        let b = g.add_node(vec![1.0]);
        let c = g.add_node(vec![2.0]);
        let island = g.add_node(vec![9.0]);
        g.link(a, b, 1.0);
        g.link(b, c, 1.0);
        g.link(a, island, 1.0);
        g.prune(a, island);
        let picks: Vec<NodeIndex> = (0..6).map(|_| g.select_exploration_node(a)).collect();
        assert_eq!(
            picks,
            vec![a, b, c, a, b, c],
            "round robin by counts, never the unreachable island"
        );
        assert_eq!(g.node(island).explored, 0);
    }

    #[test]
    fn nearest_uses_the_direction_asked_for() {
        let mut g = ReachGraph::new();
        g.add_node(vec![0.0]);
        g.add_node(vec![3.0]);
        let mut one_way = |from: &[f32], to: &[f32]| if to[0] >= from[0] { to[0] - from[0] } else { 10.0 };
        // from the goal 2.0 to the nodes: only 3.0 is ahead
        assert_eq!(g.nearest(&[2.0], false, &mut one_way), Some((NodeIndex::new(1), 1.0)));
        // from the nodes to the goal: 0.0 reaches it in 2
        assert_eq!(g.nearest(&[2.0], true, &mut one_way), Some((NodeIndex::new(0), 2.0)));
        assert!(ReachGraph::new().nearest(&[0.0], true, &mut one_way).is_none());
    }

    #[test]
    fn a_halted_grow_adds_nothing() {
        let mut g = ReachGraph::new();
        g.add_node(vec![0.0]);
        let rule = GrowRule {
            eta_node: 0.5,
            eta_edge: 2.0,
            bridge: false,
            travelled: None,
        };
        let mut dist = |x: &[f32], y: &[f32]| euclid(x, y);
        let added = g.grow(&[1.0, 2.0], 1, rule, &mut dist, &AtomicBool::new(true));
        assert!(added.is_empty());
        assert_eq!(g.node_count(), 1);
    }

    /// A 1-wide corridor turning a corner: a at (0, 3), the corner at
    /// (0, 0), b at (3, 0), and d^π Euclidean (blind to the wall between a
    /// and b). With a → b failed (pruned), the corner is near both a and b,
    /// so the paper's rule drops it and b stays cut off from a; `bridge`
    /// keeps it, with an edge in from a and out to b.
    #[test]
    fn a_bridge_rejoins_the_two_sides_of_a_failed_corner_edge() {
        let build = || {
            let mut g = ReachGraph::new();
            let a = g.add_node(vec![0.0, 3.0]);
            let b = g.add_node(vec![3.0, 0.0]);
            g.link(a, b, 4.2);
            g.link(b, a, 4.2);
            g.prune(a, b);
            (g, a, b)
        };
        let mut dist = |x: &[f32], y: &[f32]| euclid(x, y);
        let rule = |bridge| GrowRule {
            eta_node: 3.5,
            eta_edge: 5.0,
            bridge,
            travelled: None,
        };
        let corner = [0.0, 0.0];
        let (mut paper, a, b) = build();
        assert!(
            paper
                .grow(&corner, 2, rule(false), &mut dist, &AtomicBool::new(false))
                .is_empty(),
            "near both: dropped"
        );
        assert!(paper.shortest_path(a, b).is_none(), "and b stays cut off");
        let (mut bridged, a, b) = build();
        let added = bridged.grow(&corner, 2, rule(true), &mut dist, &AtomicBool::new(false));
        assert_eq!(added.len(), 1);
        let (_, path) = bridged.shortest_path(a, b).expect("a path round the corner");
        assert_eq!(path, vec![a, added[0], b]);
        // A near candidate that joins nothing new is still dropped.
        assert!(bridged
            .grow(&[0.0, 0.5], 2, rule(true), &mut dist, &AtomicBool::new(false))
            .is_empty());
    }

    /// Two parallel 1-wide corridors (comb teeth) along y = 0 and y = 2,
    /// joined by a spine at x = 0, and d^π Euclidean (blind to the wall
    /// between them). Nodes: e at the entrance of tooth B (0, 2) and a deep
    /// in tooth A (4, 0). The agent explores tooth B from e to its end. The
    /// paper's rule calls every state of tooth B near e or a and adds none;
    /// `travelled` drops only what the walk from e stays near, and adds the
    /// first state the walk reaches beyond e's neighbourhood, though d^π
    /// calls it near a: the agent never went from a to it.
    #[test]
    fn travelled_keeps_a_state_of_the_next_corridor_that_the_value_calls_near() {
        let build = || {
            let mut g = ReachGraph::new();
            let e = g.add_node(vec![0.0, 2.0]);
            let a = g.add_node(vec![4.0, 0.0]);
            g.link(e, a, 4.5);
            g.link(a, e, 4.5);
            g
        };
        let mut dist = |x: &[f32], y: &[f32]| euclid(x, y);
        let rule = |travelled| GrowRule {
            eta_node: 2.5,
            eta_edge: 5.0,
            bridge: false,
            travelled,
        };
        let walk = [1.0, 2.0, 2.0, 2.0, 3.0, 2.0, 4.0, 2.0, 5.0, 2.0];
        let origin = [0.0, 2.0];
        let no = AtomicBool::new(false);
        let mut paper = build();
        assert!(
            paper
                .grow_trail(Some(&origin), &walk, 2, rule(None), &mut dist, &no)
                .is_empty(),
            "the paper's rule: every state of tooth B is near e or a"
        );
        let mut travelled = build();
        let added = travelled.grow_trail(Some(&origin), &walk, 2, rule(Some(0.5)), &mut dist, &no);
        let goals: Vec<&[f32]> = added.iter().map(|&v| &travelled.node(v).goal[..]).collect();
        assert_eq!(
            goals,
            vec![&[3.0, 2.0][..]],
            "(1, 2) and (2, 2) were walked to from e; (4, 2) and (5, 2) from the new node"
        );
        // without the origin nothing says the walk began at e, so its first state is new
        let mut no_origin = build();
        let added = no_origin.grow_trail(None, &walk, 2, rule(Some(0.5)), &mut dist, &no);
        assert_eq!(no_origin.node(added[0]).goal, vec![1.0, 2.0]);
        // the radius: a walk that began one tile beside e passed e within 1.5, not within 0.5
        let beside = [0.0, 3.0];
        let mut wide = build();
        let added = wide.grow_trail(Some(&beside), &walk, 2, rule(Some(1.5)), &mut dist, &no);
        assert_eq!(wide.node(added[0]).goal, vec![3.0, 2.0]);
        let mut narrow = build();
        let added = narrow.grow_trail(Some(&beside), &walk, 2, rule(Some(0.5)), &mut dist, &no);
        assert_eq!(narrow.node(added[0]).goal, vec![1.0, 2.0]);
    }
}
