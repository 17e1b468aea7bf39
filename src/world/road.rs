//! Static road-network geometry: nodes, directed edges, compass action
//! slots, turn classes and hop distances.
//!
//! A [`RoadWorld`] is built once from a checked [`spec::Road`] and then only
//! queried (envs share it through an `Arc`). It works in **road
//! coordinates** as the spec gives them: x to the right, y *down* (as maze
//! map coordinates; the `grid(w, h)` generator's row y grows downwards, as
//! in paper 002's render), so a clockwise turn on screen is a right turn.
//!
//! # Actions
//!
//! An action is a compass *slot*. With four slots they are, in paper 002's
//! order, `[−x, −y, +x, +y]`; `stay` is the action after the last slot
//! (action count = slots + 1). Each node's outgoing edges are assigned to
//! slots by angle: every (edge, slot) pair is ranked by the angle between the
//! edge direction and the slot direction (ties: lower slot index, then the
//! edge's order in the spec), and pairs are taken greedily while both the
//! edge and the slot are free. A slot left without an edge is a self-edge:
//! taking it leaves the road and the agent stays. On `grid(5, 5)` this is
//! exactly the paper's action table (node = y·5 + x; 0: x−1, 1: y−1,
//! 2: x+1, 3: y+1, 4: stay; out-of-bounds moves stay).
//!
//! If some node has more than four outgoing edges, every node gets eight
//! slots, 45° apart, going clockwise on screen from −x:
//! `[−x, −x−y, −y, +x−y, +x, +x+y, +y, −x+y]` — the four slots of the
//! four-slot order sit at the even indices, in the same order. More than
//! eight outgoing edges at a node is an error.
//!
//! # Distances
//!
//! Hop distances (edges on a shortest directed path) come from BFS. For
//! networks of at most [`ALL_PAIRS_MAX_NODES`] nodes the whole n × n table is
//! computed when the world is built (4 bytes per pair: 64 MiB at the limit)
//! and [`RoadWorld::hops`] is a lookup; larger networks keep no table,
//! `hops` runs one BFS per call (allocating), and envs keep their own
//! BFS buffers ([`RoadWorld::bfs`]).

use std::collections::HashMap;
use std::f64::consts::FRAC_PI_4;

use petgraph::graph::{DiGraph, NodeIndex};
use petgraph::Direction;

use super::{Point, Vector};
use crate::spec;

/// Networks up to this many nodes get the all-pairs hop table.
pub const ALL_PAIRS_MAX_NODES: usize = 4096;

/// Marks "no edge" in the `next` tables and "unreachable" in hop tables.
const NONE: u32 = u32::MAX;

/// Slot directions with four slots: −x, −y, +x, +y (paper 002's order).
const SLOTS_4: [(f64, f64); 4] = [(-1.0, 0.0), (0.0, -1.0), (1.0, 0.0), (0.0, 1.0)];

/// Slot directions with eight slots, clockwise on screen (y down) from −x.
const SLOTS_8: [(f64, f64); 8] = [
    (-1.0, 0.0),
    (-1.0, -1.0),
    (0.0, -1.0),
    (1.0, -1.0),
    (1.0, 0.0),
    (1.0, 1.0),
    (0.0, 1.0),
    (-1.0, 1.0),
];

/// Slack on the 45° / 135° class boundaries, so that exact diagonals fall
/// on the documented side whatever atan2 rounds to.
const ANGLE_EPS: f64 = 1e-12;

/// The class of a move relative to the heading it continues.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Turn {
    /// |θ| ≤ 45°, or no heading.
    Straight,
    /// 45° < |θ| < 135°, counter-clockwise on screen (y down).
    Left,
    /// 45° < |θ| < 135°, clockwise on screen (y down).
    Right,
    /// |θ| ≥ 135°: back the way the agent came (a U-turn).
    Back,
}

/// The turn class of moving along `m` after heading along `h`:
/// θ = atan2(cross(h, m), dot(h, m)), cross = h.x·m.y − h.y·m.x. A zero
/// heading or move is straight.
pub fn turn_class(h: Vector, m: Vector) -> Turn {
    if h.norm_squared() == 0.0 || m.norm_squared() == 0.0 {
        return Turn::Straight;
    }
    let cross = h.x * m.y - h.y * m.x;
    let theta = cross.atan2(h.dot(&m)).abs();
    if theta <= FRAC_PI_4 + ANGLE_EPS {
        Turn::Straight
    } else if theta >= 3.0 * FRAC_PI_4 - ANGLE_EPS {
        Turn::Back
    } else if cross > 0.0 {
        Turn::Right
    } else {
        Turn::Left
    }
}

/// A road network ready for queries.
#[derive(Clone, Debug)]
pub struct RoadWorld {
    names: Vec<String>,
    index: HashMap<String, usize>,
    positions: Vec<Point>,
    lights: Vec<Option<spec::Light>>,
    /// Node `i` is `NodeIndex::new(i)`; edge `j` (of [`RoadWorld::edges`]) is
    /// `EdgeIndex::new(j)`, weighted by its slot.
    graph: DiGraph<(), u8>,
    edges: Vec<(usize, usize)>,
    slots: usize,
    /// `next[node * slots + slot]`: the edge's head, or `NONE`.
    next: Vec<u32>,
    /// `next_edge[node * slots + slot]`: the edge index, or `NONE`.
    next_edge: Vec<u32>,
    /// `turns[edge * slots + slot]`: the turn class of taking `slot` at the
    /// head of `edge` after arriving along it (meaningful where the slot has
    /// an edge).
    turns: Vec<Turn>,
    /// Row-major `hops[from * n + to]`, `NONE` when unreachable; only for
    /// networks of at most [`ALL_PAIRS_MAX_NODES`] nodes.
    hops: Option<Vec<u32>>,
    max_hops: u32,
}

impl RoadWorld {
    /// Build from a road of the spec. Fails, with a message naming the node
    /// or edge, on what the checker rules out (hand-edited specs) and on
    /// geometry the action slots cannot express: an edge index out of range,
    /// a self-loop, a non-finite position, an edge of zero length, a node
    /// with more than eight outgoing edges.
    pub fn new(road: &spec::Road) -> Result<RoadWorld, String> {
        let n = road.nodes.len();
        if n == 0 {
            return Err("the road has no nodes".into());
        }
        if n >= NONE as usize {
            return Err(format!("the road has {n} nodes; too many"));
        }
        let mut index = HashMap::with_capacity(n);
        for (i, node) in road.nodes.iter().enumerate() {
            if !node.position.x.is_finite() || !node.position.y.is_finite() {
                return Err(format!(
                    "node `{}` lies at a non-finite position ({}, {})",
                    node.name, node.position.x, node.position.y
                ));
            }
            if let Some(l) = &node.light {
                if l.green == 0 || l.red == 0 {
                    return Err(format!(
                        "node `{}` has a light with green {} and red {}; both must be at least 1",
                        node.name, l.green, l.red
                    ));
                }
            }
            if index.insert(node.name.clone(), i).is_some() {
                return Err(format!("node `{}` is defined twice", node.name));
            }
        }
        let names: Vec<String> = road.nodes.iter().map(|r| r.name.clone()).collect();
        let positions: Vec<Point> = road
            .nodes
            .iter()
            .map(|r| Point::new(r.position.x, r.position.y))
            .collect();
        let lights = road.nodes.iter().map(|r| r.light.clone()).collect();

        // Edges, deduplicated in spec order.
        let mut edges: Vec<(usize, usize)> = Vec::with_capacity(road.edges.len());
        let mut seen = std::collections::HashSet::with_capacity(road.edges.len());
        let mut out: Vec<Vec<usize>> = vec![Vec::new(); n];
        for &(a, b) in &road.edges {
            if a >= n || b >= n {
                return Err(format!("edge ({a}, {b}) names a node beyond the {n} nodes"));
            }
            if a == b {
                return Err(format!("edge from `{}` to itself", names[a]));
            }
            if positions[a] == positions[b] {
                return Err(format!(
                    "edge `{}` -> `{}` has zero length (both at ({}, {})); its direction is undefined",
                    names[a], names[b], positions[a].x, positions[a].y
                ));
            }
            if seen.insert((a, b)) {
                out[a].push(edges.len());
                edges.push((a, b));
            }
        }
        if let Some((node, list)) = out.iter().enumerate().find(|(_, l)| l.len() > SLOTS_8.len()) {
            return Err(format!(
                "node `{}` has {} outgoing edges; at most {} fit the compass action slots",
                names[node],
                list.len(),
                SLOTS_8.len()
            ));
        }
        let eight = out.iter().any(|l| l.len() > SLOTS_4.len());
        let dirs: Vec<Vector> = if eight { &SLOTS_8[..] } else { &SLOTS_4[..] }
            .iter()
            .map(|&(x, y)| Vector::new(x, y).normalize())
            .collect();
        let slots = dirs.len();

        // Slot assignment, greedy by angle.
        let mut next = vec![NONE; n * slots];
        let mut next_edge = vec![NONE; n * slots];
        let mut slot_of = vec![0u8; edges.len()];
        let mut pairs: Vec<(i64, usize, usize)> = Vec::new();
        for (node, list) in out.iter().enumerate() {
            pairs.clear();
            for (order, &e) in list.iter().enumerate() {
                let d = positions[edges[e].1] - positions[node];
                for (s, dir) in dirs.iter().enumerate() {
                    let cross = d.x * dir.y - d.y * dir.x;
                    let angle = cross.abs().atan2(d.dot(dir));
                    // Quantised so that equal angles (up to rounding) tie.
                    pairs.push(((angle * 1e9).round() as i64, s, order));
                }
            }
            pairs.sort_unstable();
            let mut edge_done = [false; 8];
            for &(_, s, order) in &pairs {
                let k = node * slots + s;
                if next[k] == NONE && !edge_done[order] {
                    edge_done[order] = true;
                    let e = list[order];
                    next[k] = edges[e].1 as u32;
                    next_edge[k] = e as u32;
                    slot_of[e] = s as u8;
                }
            }
        }

        let mut graph = DiGraph::with_capacity(n, edges.len());
        for _ in 0..n {
            graph.add_node(());
        }
        for (e, &(a, b)) in edges.iter().enumerate() {
            graph.add_edge(NodeIndex::new(a), NodeIndex::new(b), slot_of[e]);
        }

        let mut world = RoadWorld {
            names,
            index,
            positions,
            lights,
            graph,
            edges,
            slots,
            next,
            next_edge,
            turns: Vec::new(),
            hops: None,
            max_hops: 0,
        };
        let mut turns = vec![Turn::Straight; world.edges.len() * slots];
        for (e, &(p, c)) in world.edges.iter().enumerate() {
            for s in 0..slots {
                if let Some(q) = world.next(c, s) {
                    turns[e * slots + s] = world.turn(p, c, q);
                }
            }
        }
        world.turns = turns;
        world.compute_hops();
        Ok(world)
    }

    fn compute_hops(&mut self) {
        let n = self.node_count();
        let mut dist = vec![NONE; n];
        let mut queue = Vec::with_capacity(n);
        if n <= ALL_PAIRS_MAX_NODES {
            let mut table = vec![NONE; n * n];
            for s in 0..n {
                self.bfs(s, false, &mut dist, &mut queue);
                table[s * n..(s + 1) * n].copy_from_slice(&dist);
            }
            self.max_hops = table.iter().copied().filter(|&d| d != NONE).max().unwrap_or(0);
            self.hops = Some(table);
        } else {
            // A lower bound on the largest finite distance from a few sweeps:
            // each BFS starts where the previous one ended farthest.
            let mut source = 0;
            let mut best = 0;
            for _ in 0..4 {
                self.bfs(source, false, &mut dist, &mut queue);
                let (far, d) = dist
                    .iter()
                    .enumerate()
                    .filter(|(_, &d)| d != NONE)
                    .max_by_key(|(i, &d)| (d, std::cmp::Reverse(*i)))
                    .map(|(i, &d)| (i, d))
                    .unwrap_or((source, 0));
                best = best.max(d);
                source = far;
            }
            self.max_hops = best;
        }
    }

    pub fn node_count(&self) -> usize {
        self.names.len()
    }

    pub fn edge_count(&self) -> usize {
        self.edges.len()
    }

    pub fn name(&self, node: usize) -> &str {
        &self.names[node]
    }

    /// The index of the node called `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.index.get(name).copied()
    }

    pub fn position(&self, node: usize) -> Point {
        self.positions[node]
    }

    /// The node's own light (`node b (..) light(green: 4, red: 2)`).
    pub fn light(&self, node: usize) -> Option<&spec::Light> {
        self.lights[node].as_ref()
    }

    /// Compass slots per node: 4, or 8 when some node has more than four
    /// outgoing edges. The action count is `slots() + 1` (`stay` last).
    pub fn slots(&self) -> usize {
        self.slots
    }

    /// The node reached by taking `slot` at `node`; `None` for a slot without
    /// an edge (leaving the road) or out of range.
    #[inline]
    pub fn next(&self, node: usize, slot: usize) -> Option<usize> {
        if slot >= self.slots {
            return None;
        }
        match self.next[node * self.slots + slot] {
            NONE => None,
            q => Some(q as usize),
        }
    }

    /// The slot edge `edge` (an index into [`RoadWorld::edges`]) occupies at its tail.
    pub fn slot_of_edge(&self, edge: usize) -> usize {
        usize::from(self.graph[petgraph::graph::EdgeIndex::new(edge)])
    }

    /// The directed edges as (from, to), deduplicated, in spec order; the
    /// position in this sequence is the edge index.
    pub fn edges(&self) -> impl ExactSizeIterator<Item = (usize, usize)> + '_ {
        self.edges.iter().copied()
    }

    /// The network as a petgraph graph (node `i` is `NodeIndex::new(i)`, edge
    /// `j` is `EdgeIndex::new(j)` with its slot as weight).
    pub fn graph(&self) -> &DiGraph<(), u8> {
        &self.graph
    }

    /// The turn class of moving `cur → next` after arriving `prev → cur`
    /// (straight when `prev == cur`: no heading).
    pub fn turn(&self, prev: usize, cur: usize, next: usize) -> Turn {
        let h = self.positions[cur] - self.positions[prev];
        let m = self.positions[next] - self.positions[cur];
        turn_class(h, m)
    }

    /// Hops of a shortest directed path from `a` to `b`; `None` when `b`
    /// cannot be reached. A table lookup up to [`ALL_PAIRS_MAX_NODES`] nodes,
    /// one allocating BFS otherwise.
    pub fn hops(&self, a: usize, b: usize) -> Option<u32> {
        let d = match &self.hops {
            Some(t) => t[a * self.node_count() + b],
            None => {
                let mut dist = vec![NONE; self.node_count()];
                let mut queue = Vec::new();
                self.bfs(a, false, &mut dist, &mut queue);
                dist[b]
            }
        };
        (d != NONE).then_some(d)
    }

    /// Whether [`RoadWorld::hops`] is a table lookup.
    pub fn has_hop_table(&self) -> bool {
        self.hops.is_some()
    }

    /// The largest finite hop distance between two nodes (0 for a network
    /// without paths). Exact with the hop table; without it, a lower bound
    /// from four BFS sweeps.
    pub fn max_hops(&self) -> u32 {
        self.max_hops
    }

    /// BFS hop distances from `source` into `dist` (length `node_count`),
    /// `u32::MAX` where unreachable; with `reverse`, distances *to* `source`
    /// along the edges. `queue` is scratch; nothing allocates once its
    /// capacity reaches `node_count`.
    pub fn bfs(&self, source: usize, reverse: bool, dist: &mut [u32], queue: &mut Vec<u32>) {
        let dir = if reverse {
            Direction::Incoming
        } else {
            Direction::Outgoing
        };
        dist.fill(NONE);
        queue.clear();
        dist[source] = 0;
        queue.push(source as u32);
        let mut head = 0;
        while head < queue.len() {
            let u = queue[head] as usize;
            head += 1;
            let d = dist[u] + 1;
            for v in self.graph.neighbors_directed(NodeIndex::new(u), dir) {
                let v = v.index();
                if dist[v] == NONE {
                    dist[v] = d;
                    queue.push(v as u32);
                }
            }
        }
    }

    // ---------------------------------------------------------- hot tables

    /// `next` as the raw table entry: the head, or `u32::MAX`.
    #[inline]
    pub(crate) fn next_raw(&self, node: usize, slot: usize) -> (u32, u32) {
        let k = node * self.slots + slot;
        (self.next[k], self.next_edge[k])
    }

    /// The turn class of taking `slot` after arriving along `edge`.
    #[inline]
    pub(crate) fn turn_after(&self, edge: u32, slot: usize) -> Turn {
        self.turns[edge as usize * self.slots + slot]
    }

    /// The raw hop table entry (`u32::MAX` unreachable); only with the table.
    #[inline]
    pub(crate) fn hop_table(&self) -> Option<&[u32]> {
        self.hops.as_deref()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::{Road, RoadNode};

    fn road(nodes: &[(&str, f64, f64)], edges: &[(usize, usize)]) -> Road {
        Road {
            doc: None,
            nodes: nodes
                .iter()
                .map(|&(name, x, y)| RoadNode {
                    name: name.into(),
                    position: spec::Point { x, y },
                    light: None,
                })
                .collect(),
            edges: edges.to_vec(),
            generator: None,
            targets: crate::spec::RoadTargets::DEFAULT,
            lights: crate::spec::RoadLights::None,
            start: crate::spec::RoadStart::RandomFree,
        }
    }

    fn grid_road(w: usize, h: usize) -> Road {
        let text = format!("road city = grid({w}, {h})\nenv e = road_env(city)\n");
        let spec = crate::check::check_source("t.reach", &text, &crate::check::MemoryLoader::new())
            .spec
            .expect("checks");
        spec.roads.into_values().next().expect("one road")
    }

    #[test]
    fn grid_5x5_matches_the_paper_action_table() {
        let world = RoadWorld::new(&grid_road(5, 5)).unwrap();
        assert_eq!(world.node_count(), 25);
        assert_eq!(world.slots(), 4);
        for i in 0..25 {
            let (x, y) = (i % 5, i / 5);
            assert_eq!(world.name(i), format!("n{x}_{y}"));
            let expect = [
                if x > 0 { i - 1 } else { i },
                if y > 0 { i - 5 } else { i },
                if x < 4 { i + 1 } else { i },
                if y < 4 { i + 5 } else { i },
            ];
            for (slot, &want) in expect.iter().enumerate() {
                assert_eq!(world.next(i, slot).unwrap_or(i), want, "node {i} slot {slot}");
            }
            // Slot 4 is `stay`: no edge.
            assert_eq!(world.next(i, 4), None);
        }
    }

    #[test]
    fn hops_and_diameter_on_a_grid() {
        let world = RoadWorld::new(&grid_road(5, 5)).unwrap();
        assert!(world.has_hop_table());
        assert_eq!(world.hops(0, 24), Some(8));
        assert_eq!(world.hops(7, 7), Some(0));
        assert_eq!(world.hops(6, 13), Some(3));
        assert_eq!(world.max_hops(), 8);
    }

    #[test]
    fn one_way_edges_make_directed_hops() {
        // a -> b -> c, c -> a: a triangle one way round.
        let w = RoadWorld::new(&road(
            &[("a", 0.0, 0.0), ("b", 1.0, 0.0), ("c", 0.0, 1.0)],
            &[(0, 1), (1, 2), (2, 0)],
        ))
        .unwrap();
        assert_eq!(w.hops(0, 2), Some(2));
        assert_eq!(w.hops(2, 1), Some(2));
        assert_eq!(w.hops(1, 0), Some(2));
        let w = RoadWorld::new(&road(&[("a", 0.0, 0.0), ("b", 1.0, 0.0)], &[(0, 1)])).unwrap();
        assert_eq!(w.hops(1, 0), None);
        assert_eq!(w.max_hops(), 1);
    }

    #[test]
    fn turn_classes_with_y_down() {
        let w = RoadWorld::new(&road(
            &[
                ("w", -1.0, 0.0),
                ("c", 0.0, 0.0),
                ("e", 1.0, 0.0),
                ("s", 0.0, 1.0),
                ("n", 0.0, -1.0),
            ],
            &[],
        ))
        .unwrap();
        // Heading east (+x); y grows down the screen.
        assert_eq!(w.turn(0, 1, 2), Turn::Straight);
        assert_eq!(w.turn(0, 1, 3), Turn::Right, "east then south (down) is clockwise");
        assert_eq!(w.turn(0, 1, 4), Turn::Left, "east then north (up) is counter-clockwise");
        assert_eq!(w.turn(0, 1, 0), Turn::Back);
        // No heading.
        assert_eq!(w.turn(1, 1, 3), Turn::Straight);
        // Exact boundaries: 45° is straight, 135° is back.
        let h = Vector::new(1.0, 0.0);
        assert_eq!(turn_class(h, Vector::new(1.0, 1.0)), Turn::Straight);
        assert_eq!(turn_class(h, Vector::new(1.0, -1.0)), Turn::Straight);
        assert_eq!(turn_class(h, Vector::new(-1.0, 1.0)), Turn::Back);
        assert_eq!(turn_class(h, Vector::new(1.0, 1.1)), Turn::Right);
        assert_eq!(turn_class(h, Vector::new(-1.0, -1.1)), Turn::Left);
        assert_eq!(turn_class(h, Vector::new(-1.0, -0.9)), Turn::Back);
    }

    /// Node c with edges at 30°, 100°, 280° (y down, angles clockwise on
    /// screen from +x) and back to where it came from.
    fn star() -> RoadWorld {
        let at = |deg: f64| {
            let r = deg.to_radians();
            (r.cos(), r.sin())
        };
        let (a, b, e) = (at(30.0), at(100.0), at(280.0));
        RoadWorld::new(&road(
            &[
                ("p", -1.0, 0.0),
                ("c", 0.0, 0.0),
                ("a", a.0, a.1),
                ("b", b.0, b.1),
                ("e", e.0, e.1),
            ],
            &[(0, 1), (1, 2), (1, 3), (1, 4), (1, 0)],
        ))
        .unwrap()
    }

    #[test]
    fn slots_are_assigned_by_angle_on_a_non_grid_node() {
        let w = star();
        assert_eq!(w.slots(), 4);
        // p is at 180° (−x), e at 280° (−y, 10° off), a at 30° (+x), b at 100° (+y, 10° off).
        assert_eq!(w.next(1, 0), Some(0));
        assert_eq!(w.next(1, 1), Some(4));
        assert_eq!(w.next(1, 2), Some(2));
        assert_eq!(w.next(1, 3), Some(3));
        // p's single edge goes east: +x.
        assert_eq!(w.next(0, 2), Some(1));
        assert_eq!((0..4).filter(|&s| w.next(0, s).is_some()).count(), 1);
        assert_eq!(w.slot_of_edge(0), 2);
    }

    #[test]
    fn turn_classes_on_a_non_grid_node() {
        let w = star();
        // Arrived heading east (p → c).
        assert_eq!(w.turn(0, 1, 2), Turn::Straight, "30° off the heading");
        assert_eq!(w.turn(0, 1, 3), Turn::Right, "100° clockwise");
        assert_eq!(w.turn(0, 1, 4), Turn::Left, "80° counter-clockwise");
        assert_eq!(w.turn(0, 1, 0), Turn::Back, "straight back");
        // The precomputed table agrees.
        for s in 0..4 {
            if let Some(q) = w.next(1, s) {
                assert_eq!(w.turn_after(0, s), w.turn(0, 1, q));
            }
        }
        // 200° from east is 20° off straight back.
        let r = 200f64.to_radians();
        assert_eq!(
            turn_class(Vector::new(1.0, 0.0), Vector::new(r.cos(), r.sin())),
            Turn::Back
        );
    }

    #[test]
    fn five_edges_give_eight_slots_and_nine_are_an_error() {
        let mut nodes = vec![("c", 0.0, 0.0)];
        let names = ["w", "nw", "n", "ne", "e", "se", "s", "sw", "x"];
        let dirs = [
            (-1.0, 0.0),
            (-1.0, -1.0),
            (0.0, -1.0),
            (1.0, -1.0),
            (1.0, 0.0),
            (1.0, 1.0),
            (0.0, 1.0),
            (-1.0, 1.0),
            (2.0, 0.5),
        ];
        for (n, d) in names.iter().zip(dirs) {
            nodes.push((n, d.0, d.1));
        }
        let five: Vec<(usize, usize)> = [5, 7, 1, 3, 4].iter().map(|&k| (0, k)).collect();
        let w = RoadWorld::new(&road(&nodes[..9], &five)).unwrap();
        assert_eq!(w.slots(), 8);
        // Node k (1-based) lies in 8-slot direction k − 1.
        for &(_, k) in &five {
            assert_eq!(w.next(0, k - 1), Some(k));
        }
        let nine: Vec<(usize, usize)> = (1..=9).map(|k| (0, k)).collect();
        let err = RoadWorld::new(&road(&nodes, &nine)).unwrap_err();
        assert!(err.contains("node `c` has 9 outgoing edges"), "{err}");
    }

    #[test]
    fn bad_roads_are_errors() {
        let two = [("a", 0.0, 0.0), ("b", 0.0, 0.0)];
        let err = RoadWorld::new(&road(&two, &[(0, 1)])).unwrap_err();
        assert!(err.contains("zero length"), "{err}");
        let err = RoadWorld::new(&road(&two, &[(0, 5)])).unwrap_err();
        assert!(err.contains("beyond"), "{err}");
        let err = RoadWorld::new(&road(&two, &[(1, 1)])).unwrap_err();
        assert!(err.contains("itself"), "{err}");
        assert!(RoadWorld::new(&road(&[], &[])).is_err());
    }

    #[test]
    fn large_networks_use_bfs() {
        let world = RoadWorld::new(&grid_road(70, 60)).unwrap();
        assert!(!world.has_hop_table());
        assert_eq!(world.hops(0, 70 * 60 - 1), Some(69 + 59));
        assert_eq!(world.max_hops(), 69 + 59);
        let mut dist = vec![0; world.node_count()];
        let mut queue = Vec::new();
        world.bfs(5, true, &mut dist, &mut queue);
        assert_eq!(dist[0], 5);
    }
}
