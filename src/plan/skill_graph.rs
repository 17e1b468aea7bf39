//! The skill graph of IM-DSG (paper 001 §3.1–3.2): its nodes, edges and
//! the rules that grow it, as plain data the agent's controller drives.
//!
//! * Nodes are option subgoals, each a termination classifier β (eq. 2):
//!   symbolic equality on chosen state variables, or a template match of
//!   images (eq. 9, OpenCV's `TM_CCOEFF_NORMED` score of two images of one
//!   size, accepted at or above a threshold). N(s) is the set of nodes whose
//!   classifier accepts s; a state no node accepts is φ.
//! * Edge probabilities are optimistic (eq. 6): p⁺ = v + c/√(N[i,j] + 1),
//!   v the UVFA's value E_{s∼i}[V_j(s)] and N[i,j] the executions of
//!   option j from node i.
//! * An edge exists once a transition i → j within H steps was observed, or
//!   when the value clears the threshold with the uncertainty penalty
//!   (eq. 7): v − c/√min(N[i], N[j]) > τ.
//! * D(n) are the nodes reachable from n along edges (eq. 3), here along
//!   edges whose p⁺ exceeds the descendant threshold (Table 3).
//! * The expansion node is drawn from D(s_t) with probability proportional
//!   to its utility U(n) = E_{s∼n}[V_novelty(s)] (eq. 4).
//! * A new node is the most novel state of an exploration trajectory, when
//!   its novelty exceeds the running mean + k·std of every novelty seen
//!   (eq. 8, Welford).
//! * [`SkillGraph::amdp`] turns the graph into the abstract MDP of §3.2.4
//!   (`amdp.rs`), with the Monte Carlo returns of each edge (appendix C).

use std::collections::VecDeque;

use super::amdp::{Amdp, Edge, Returns};
use crate::learn::novelty::Welford;

/// The constants of IM-DSG, with the paper's values as defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct Constants {
    /// τ of eq. 7 (Table 2: 0.7, 0.8 or 0.9, tuned).
    pub tau: f64,
    /// c of eqs. 6 and 7 (Table 2: 0.1 or 0.2, tuned).
    pub c: f64,
    /// k of eq. 8 (Table 2: 1 or 2; the text uses 1).
    pub k: f64,
    /// The option horizon H (Table 3: DoorKey 200, KeyCorridor 400, Taxi 50,
    /// Pinball 200, Sokoban 50).
    pub horizon: u32,
    /// The descendant threshold (Table 3: 0, Taxi 0.3).
    pub descendant_threshold: f64,
    /// κ, the scale of extrinsic reward in the AMDP (§3.2.4).
    pub kappa: f64,
}

impl Default for Constants {
    fn default() -> Constants {
        Constants {
            tau: 0.8,
            c: 0.1,
            k: 1.0,
            horizon: 200,
            descendant_threshold: 0.0,
            kappa: 1.0,
        }
    }
}

/// A node's termination classifier β.
#[derive(Clone, Debug, PartialEq)]
pub enum Classifier {
    /// Accepts a state whose entries `dims` equal `values`.
    Equal { dims: Vec<usize>, values: Vec<f32> },
    /// Accepts an image whose normalised correlation with `template` (one
    /// size) is at least `threshold` (eq. 9).
    Template { template: Vec<f32>, threshold: f64 },
}

impl Classifier {
    /// Symbolic equality on `dims` of state `s`.
    pub fn equal_on(dims: &[usize], s: &[f32]) -> Classifier {
        Classifier::Equal {
            dims: dims.to_vec(),
            values: dims.iter().map(|&d| s.get(d).copied().unwrap_or(f32::NAN)).collect(),
        }
    }

    /// β(s).
    pub fn accepts(&self, s: &[f32]) -> bool {
        match self {
            Classifier::Equal { dims, values } => dims
                .iter()
                .zip(values)
                .all(|(&d, &v)| s.get(d).is_some_and(|&x| x == v)),
            Classifier::Template { template, threshold } => match_template(s, template) >= *threshold,
        }
    }
}

/// OpenCV's `matchTemplate` with `TM_CCOEFF_NORMED` for a template the size
/// of the image (one position): the correlation coefficient of the two
/// images' pixels, in [−1, 1]; two constant images match when equal.
pub fn match_template(image: &[f32], template: &[f32]) -> f64 {
    if image.len() != template.len() || image.is_empty() {
        return -1.0;
    }
    let n = image.len() as f64;
    let mi = image.iter().map(|&x| f64::from(x)).sum::<f64>() / n;
    let mt = template.iter().map(|&x| f64::from(x)).sum::<f64>() / n;
    let (mut st, mut si, mut sit) = (0.0, 0.0, 0.0);
    for (&a, &b) in image.iter().zip(template) {
        let (a, b) = (f64::from(a) - mi, f64::from(b) - mt);
        si += a * a;
        st += b * b;
        sit += a * b;
    }
    if si == 0.0 || st == 0.0 {
        return if image == template { 1.0 } else { 0.0 };
    }
    sit / (si * st).sqrt()
}

/// An n × n row-major table grown to (n + 1) × (n + 1), new cells `fill`.
fn grow<T: Copy>(old: &[T], n: usize, fill: T) -> Vec<T> {
    let mut new = vec![fill; (n + 1) * (n + 1)];
    for i in 0..n {
        new[i * (n + 1)..i * (n + 1) + n].copy_from_slice(&old[i * n..(i + 1) * n]);
    }
    new
}

/// Eq. 6: the optimistic success probability of an edge with value `v`
/// and `executions` = N[i, j].
pub fn optimistic(v: f64, executions: u64, c: f64) -> f64 {
    v + c / ((executions as f64) + 1.0).sqrt()
}

/// Eq. 7: whether the value `v` of i → j, less the uncertainty penalty of
/// the nodes' visits, clears τ. A node never visited is too uncertain.
pub fn value_edge(v: f64, visits_i: u64, visits_j: u64, c: f64, tau: f64) -> bool {
    let fewer = visits_i.min(visits_j);
    if fewer == 0 {
        return false;
    }
    v - c / (fewer as f64).sqrt() > tau
}

/// Eq. 8: the index of the most novel state of a trajectory whose novelties
/// are `novelty`, when it exceeds `stats`' mean + k·std; `None` (φ) else.
/// The first of equal maxima wins.
pub fn novel_state(novelty: &[f64], stats: &Welford, k: f64) -> Option<usize> {
    let (at, best) = novelty
        .iter()
        .copied()
        .enumerate()
        .fold(None, |acc: Option<(usize, f64)>, (i, x)| match acc {
            Some((_, b)) if b >= x => acc,
            _ => Some((i, x)),
        })?;
    (best > stats.mean() + k * stats.std()).then_some(at)
}

/// One execution of an option: whether it reached its subgoal, its length
/// and its extrinsic return.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Execution {
    pub reached: bool,
    pub steps: u32,
    pub extrinsic: f64,
}

/// One node: its classifier, the subgoal the goal-conditioned policy is
/// given for it, and its visits N[n].
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    pub classifier: Classifier,
    pub goal: Vec<f32>,
    pub visits: u64,
}

/// The graph: nodes, per ordered pair the executions N[i, j], whether the
/// edge exists, and the Monte Carlo returns of its executions.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SkillGraph {
    pub nodes: Vec<Node>,
    /// Row-major n × n.
    executions: Vec<u64>,
    edges: Vec<bool>,
    returns: Vec<Returns>,
}

impl SkillGraph {
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Add a node; its index.
    pub fn add(&mut self, classifier: Classifier, goal: Vec<f32>) -> usize {
        let n = self.nodes.len();
        self.executions = grow(&self.executions, n, 0u64);
        self.edges = grow(&self.edges, n, false);
        self.returns = grow(&self.returns, n, Returns::default());
        self.nodes.push(Node {
            classifier,
            goal,
            visits: 0,
        });
        n
    }

    fn at(&self, i: usize, j: usize) -> usize {
        i * self.nodes.len() + j
    }

    /// N(s): the nodes whose classifier accepts `s` (empty: φ).
    pub fn nodes_of(&self, s: &[f32]) -> Vec<usize> {
        (0..self.nodes.len())
            .filter(|&n| self.nodes[n].classifier.accepts(s))
            .collect()
    }

    /// A visit to state `s`: N[n] grows for every node that accepts it.
    pub fn visit(&mut self, s: &[f32]) -> Vec<usize> {
        let ns = self.nodes_of(s);
        for &n in &ns {
            self.nodes[n].visits += 1;
        }
        ns
    }

    pub fn has_edge(&self, i: usize, j: usize) -> bool {
        self.edges[self.at(i, j)]
    }

    pub fn executions(&self, i: usize, j: usize) -> u64 {
        self.executions[self.at(i, j)]
    }

    pub fn returns(&self, i: usize, j: usize) -> Returns {
        self.returns[self.at(i, j)]
    }

    /// An execution `e` of option j from node i, discounted by `gamma` per
    /// step: N[i, j] grows, the returns are recorded, and a success within
    /// the horizon makes the edge (the observed-transition rule of §3.2.3).
    pub fn executed(&mut self, i: usize, j: usize, e: Execution, gamma: f64, horizon: u32) {
        let at = self.at(i, j);
        self.executions[at] += 1;
        self.returns[at].record(e.extrinsic, e.steps, gamma);
        if e.reached && e.steps <= horizon && i != j {
            self.edges[at] = true;
        }
    }

    /// A transition from node i to node j observed `steps` steps apart:
    /// an edge when within the horizon.
    pub fn observed(&mut self, i: usize, j: usize, steps: u32, horizon: u32) {
        if i != j && steps <= horizon {
            let at = self.at(i, j);
            self.edges[at] = true;
        }
    }

    /// Eq. 7 for every pair without an edge, with values `v` (row-major
    /// n × n, v[i·n + j] = E_{s∼i}[V_j(s)]); the edges it added.
    pub fn link_by_value(&mut self, v: &[f64], k: &Constants) -> usize {
        let n = self.nodes.len();
        let mut added = 0;
        for i in 0..n {
            for j in 0..n {
                let at = i * n + j;
                if i != j
                    && !self.edges[at]
                    && value_edge(v[at], self.nodes[i].visits, self.nodes[j].visits, k.c, k.tau)
                {
                    self.edges[at] = true;
                    added += 1;
                }
            }
        }
        added
    }

    /// The optimistic probability p⁺ of edge i → j with value `v`.
    pub fn probability(&self, i: usize, j: usize, v: f64, c: f64) -> f64 {
        optimistic(v, self.executions(i, j), c).clamp(0.0, 1.0)
    }

    /// D(from): the nodes reachable from any of `from` along edges whose p⁺
    /// (values `v`, row-major) exceeds the descendant threshold, `from`
    /// included, in index order (eq. 3).
    pub fn descendants(&self, from: &[usize], v: &[f64], k: &Constants) -> Vec<usize> {
        let n = self.nodes.len();
        let mut seen = vec![false; n];
        let mut queue: VecDeque<usize> = VecDeque::new();
        for &f in from {
            if f < n && !seen[f] {
                seen[f] = true;
                queue.push_back(f);
            }
        }
        while let Some(i) = queue.pop_front() {
            for j in 0..n {
                if !seen[j]
                    && self.edges[i * n + j]
                    && self.probability(i, j, v[i * n + j], k.c) > k.descendant_threshold
                {
                    seen[j] = true;
                    queue.push_back(j);
                }
            }
        }
        (0..n).filter(|&j| seen[j]).collect()
    }

    /// Eq. 4: the expansion probabilities over `candidates` = D(s_t), from
    /// each node's utility U(n) (`utility[n]`), clipped at 0; uniform when
    /// every utility is 0.
    pub fn expansion_probabilities(candidates: &[usize], utility: &[f64]) -> Vec<f64> {
        let u: Vec<f64> = candidates
            .iter()
            .map(|&n| {
                utility
                    .get(n)
                    .copied()
                    .filter(|x| x.is_finite())
                    .unwrap_or(0.0)
                    .max(0.0)
            })
            .collect();
        let total: f64 = u.iter().sum();
        if total <= 0.0 {
            let m = candidates.len().max(1) as f64;
            return vec![1.0 / m; candidates.len()];
        }
        u.iter().map(|x| x / total).collect()
    }

    /// The AMDP of §3.2.4 over the graph's edges, with T̄ = p⁺ (values `v`,
    /// row-major), κ·R̄ext and γ̄ from each edge's Monte Carlo returns
    /// (`prior_gamma` before any execution).
    pub fn amdp(&self, v: &[f64], k: &Constants, prior_gamma: f64) -> Amdp {
        let n = self.nodes.len();
        let mut edges = Vec::new();
        for i in 0..n {
            for j in 0..n {
                if i != j && self.edges[i * n + j] {
                    let r = self.returns(i, j);
                    edges.push((
                        i,
                        Edge {
                            to: j,
                            p: self.probability(i, j, v[i * n + j], k.c),
                            reward: k.kappa * r.mean_return,
                            gamma: r.discount(prior_gamma),
                        },
                    ));
                }
            }
        }
        Amdp::new(n, edges)
    }

    /// Falling off the graph (s ∈ φ): the node the policy values most from
    /// `values` (V_{β_o}(s) per node), the first of equal maxima (§3.2.5).
    pub fn closest(values: &[f64]) -> Option<usize> {
        values
            .iter()
            .copied()
            .enumerate()
            .filter(|(_, x)| x.is_finite())
            .fold(None, |acc: Option<(usize, f64)>, (i, x)| match acc {
                Some((_, b)) if b >= x => acc,
                _ => Some((i, x)),
            })
            .map(|(i, _)| i)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `n` nodes, node `x` the one-variable state `[x]` (equal on it).
    fn graph_of(n: usize) -> SkillGraph {
        let mut g = SkillGraph::default();
        for x in 0..n {
            g.add(Classifier::equal_on(&[0], &[x as f32]), vec![x as f32]);
        }
        g
    }

    #[test]
    fn optimism_decays_with_counts() {
        // eq. 6: v + c / sqrt(N + 1)
        let c = 0.2;
        let p: Vec<f64> = [0u64, 3, 99, 9999].iter().map(|&n| optimistic(0.5, n, c)).collect();
        assert_eq!(p[0], 0.7);
        assert!((p[1] - 0.6).abs() < 1e-15);
        assert!((p[2] - 0.52).abs() < 1e-15);
        assert!((p[3] - 0.502).abs() < 1e-15);
        assert!(p.windows(2).all(|w| w[0] > w[1]), "{p:?}");
        // through the graph: executions of the option raise N[i, j]
        let mut g = SkillGraph::default();
        let a = g.add(
            Classifier::Equal {
                dims: vec![0],
                values: vec![0.0],
            },
            vec![0.0],
        );
        let b = g.add(
            Classifier::Equal {
                dims: vec![0],
                values: vec![1.0],
            },
            vec![1.0],
        );
        assert_eq!(g.probability(a, b, 0.5, c), 0.7);
        for _ in 0..3 {
            g.executed(
                a,
                b,
                Execution {
                    reached: false,
                    steps: 10,
                    extrinsic: 0.0,
                },
                0.99,
                200,
            );
        }
        assert!((g.probability(a, b, 0.5, c) - 0.6).abs() < 1e-15);
        assert!(!g.has_edge(a, b), "failures make no edge");
        // optimism above 1 is clamped as a probability
        assert_eq!(g.probability(a, b, 0.95, 0.2), 1.0);
    }

    #[test]
    fn edges_from_observed_transitions_and_from_values() {
        let mut g = graph_of(3);
        let k = Constants::default(); // tau 0.8, c 0.1, H 200
        g.observed(0, 1, 201, k.horizon);
        assert!(!g.has_edge(0, 1), "beyond H steps");
        g.observed(0, 1, 200, k.horizon);
        assert!(g.has_edge(0, 1));
        g.executed(
            1,
            2,
            Execution {
                reached: true,
                steps: 50,
                extrinsic: 0.0,
            },
            0.99,
            k.horizon,
        );
        assert!(g.has_edge(1, 2), "a successful execution within H");
        // eq. 7: 0.9 - 0.1/sqrt(min(N)) > 0.8 needs min(N) > 1
        let mut v = vec![0.0; 9];
        v[2 * 3] = 0.9; // 2 -> 0
        g.visit(&[2.0]);
        g.visit(&[0.0]);
        assert_eq!(g.link_by_value(&v, &k), 0, "0.9 - 0.1 = 0.8 is not above 0.8");
        g.visit(&[2.0]);
        g.visit(&[0.0]);
        assert_eq!(g.link_by_value(&v, &k), 1, "0.9 - 0.1/sqrt(2) > 0.8");
        assert!(g.has_edge(2, 0));
        assert!(
            !value_edge(0.99, 0, 100, 0.1, 0.8),
            "an unvisited node is too uncertain"
        );
    }

    /// Eq. 8 on a hand-made trajectory: after novelties 0.5, 0.3, 0.2, 0.4,
    /// 0.1 (mean 0.3, std √0.02 ≈ 0.1414), a trajectory whose best state is
    /// 0.45 clears mean + 1·std (0.4414) but not mean + 2·std (0.5828).
    #[test]
    fn eq_8_makes_a_node_of_the_most_novel_state() {
        let mut stats = Welford::default();
        for x in [0.5, 0.3, 0.2, 0.4, 0.1] {
            stats.push(x);
        }
        assert!((stats.mean() - 0.3).abs() < 1e-15);
        assert!((stats.std() - 0.02f64.sqrt()).abs() < 1e-15);
        let trajectory = [0.2, 0.45, 0.1, 0.44];
        assert_eq!(novel_state(&trajectory, &stats, 1.0), Some(1));
        assert_eq!(novel_state(&trajectory, &stats, 2.0), None);
        assert_eq!(novel_state(&[0.3, 0.3], &stats, 0.0), None, "not above the mean");
        assert_eq!(
            novel_state(&[0.6, 0.6], &stats, 1.0),
            Some(0),
            "the first of equal maxima"
        );
        assert_eq!(novel_state(&[], &stats, 1.0), None);
        // the state becomes a node that accepts it (symbolic equality on x, y)
        let states = [[1.0f32, 1.0, 0.0], [3.0, 2.0, 1.0], [1.0, 2.0, 0.0], [3.0, 1.0, 1.0]];
        let mut g = SkillGraph::default();
        let at = novel_state(&trajectory, &stats, 1.0).unwrap_or(0);
        let n = g.add(Classifier::equal_on(&[0, 1], &states[at]), states[at].to_vec());
        assert_eq!(g.nodes_of(&[3.0, 2.0, 7.0]), [n], "equal on the chosen variables only");
        assert!(g.nodes_of(&[3.0, 1.0, 1.0]).is_empty(), "phi");
    }

    #[test]
    fn descendants_and_expansion_probabilities() {
        let mut g = graph_of(4);
        g.observed(0, 1, 1, 200);
        g.observed(1, 2, 1, 200);
        // 3 is not reachable
        let v = vec![0.5; 16];
        let k = Constants::default();
        assert_eq!(g.descendants(&[0], &v, &k), [0, 1, 2]);
        assert_eq!(g.descendants(&[2], &v, &k), [2]);
        // Taxi's descendant threshold 0.3 against p+ = v + c (no executions): 0.25 + 0.1 is kept, 0.15 + 0.1 is not
        let mut w = vec![0.25; 16];
        w[4 + 2] = 0.15; // 1 -> 2
        let taxi = Constants {
            descendant_threshold: 0.3,
            ..Constants::default()
        };
        assert_eq!(g.descendants(&[0], &w, &taxi), [0, 1]);
        // eq. 4: U proportional, over D(s_t)
        let p = SkillGraph::expansion_probabilities(&[0, 1, 2], &[1.0, 3.0, 4.0, 100.0]);
        assert_eq!(p, [0.125, 0.375, 0.5]);
        assert_eq!(SkillGraph::expansion_probabilities(&[0, 1], &[0.0, -1.0]), [0.5, 0.5]);
    }

    #[test]
    fn the_amdp_of_a_graph_plans_over_optimistic_edges() {
        // Figure 7's shape: i (0) -> j (1) -> n_e (2), i -> n_e; values as there less c
        let mut g = graph_of(3);
        g.observed(0, 1, 1, 200);
        g.observed(1, 2, 1, 200);
        g.observed(0, 2, 1, 200);
        let k = Constants::default(); // c 0.1, no executions yet: p+ = v + 0.1
        let mut v = vec![0.0; 9];
        v[1] = 0.8; // 0 -> 1: 0.9
        v[5] = 0.7; // 1 -> 2: 0.8
        v[2] = 0.4; // 0 -> 2: 0.5
        let s = g.amdp(&v, &k, 0.9).solve(2, 1.0, 1e-12, 100);
        assert!((s.values[0] - 0.648).abs() < 1e-12, "{:?}", s.values);
        assert_eq!(s.policy[0], Some(1));
        // falling off the graph: the node the policy values most
        assert_eq!(SkillGraph::closest(&[0.1, 0.7, f64::NAN, 0.7]), Some(1));
        assert_eq!(SkillGraph::closest(&[]), None);
    }

    #[test]
    fn template_matching_accepts_the_same_picture() {
        let a = [0.0f32, 1.0, 0.0, 1.0, 0.5, 0.2];
        let mut b = a;
        assert!((match_template(&a, &b) - 1.0).abs() < 1e-12);
        // brighter by a constant: still a perfect correlation
        for x in &mut b {
            *x += 0.1;
        }
        assert!((match_template(&a, &b) - 1.0).abs() < 1e-6);
        let c = [1.0f32, 0.0, 1.0, 0.0, 0.5, 0.8];
        assert!(match_template(&a, &c) < 0.0);
        let t = Classifier::Template {
            template: a.to_vec(),
            threshold: 0.99,
        };
        assert!(t.accepts(&a) && !t.accepts(&c));
        assert_eq!(match_template(&a, &a[..3]), -1.0, "sizes differ");
    }
}
