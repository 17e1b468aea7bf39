//! The temporal-correlation (TC) network of TC-RGL: a learned reachability
//! score in `[0, 1]` that replaces RGL's value distance d^π (the RGL paper's
//! variant inspired by STC, Ruan et al. 2022; hyperparameters in its Table 8
//! and `shared/REFERENCE.md` §1).
//!
//! The network is translation invariant: its input is the goal difference
//! `g' − g`, through ReLU hidden layers (125, 100 by default) to one logit
//! and a sigmoid. It learns from pairs of achieved goals `(P(s_i), P(s_j))`
//! of one trajectory, `i < j` and in that order: label 1 ("far apart") when
//! `j − i ≥ edge_length`, label 0 ("close") when `j − i < edge_length`
//! (a share 1/edge_length of the negatives are a state with itself). A
//! minibatch is half positives and half negatives when the buffer holds
//! both; the loss is binary cross-entropy on the logits, the optimiser Adam.
//!
//! Pairs are drawn uniformly among all pairs of a label in the buffer (a
//! trajectory weighs as much as the pairs it holds), decoded from one
//! integer draw, so sampling costs O(log trajectories) whatever their length.
//! The authors' code (`tc_rgl.py`) instead stores `len/2` random pairs per
//! trajectory, in either order, and fits the sigmoid with a squared error.

use candle_core::{Device, Tensor};
use rand::Rng as _;

use super::learner::{LearnError, LearnResult};
use super::net::{with_f32, Activation, FastMlp, Init, Mlp};
use super::optim::{Adam, AdamConfig};
use crate::rng::Rng;

/// The name errors report the network under.
const NAME: &str = "tc_rgl";

/// Losses averaged in the value [`TcNet::train`] returns.
const RECENT: usize = 100;

/// Trajectories of goals, stored back to back, and the pairs they offer.
#[derive(Clone, Debug)]
pub(crate) struct Pairs {
    goal_dim: usize,
    /// The smallest gap of a positive pair (at least 1).
    edge: usize,
    goals: Vec<f32>,
    /// Per trajectory, its first goal (in goals, not floats) and its length.
    bounds: Vec<(usize, usize)>,
    /// Running totals of positive and negative pairs, per trajectory (inclusive).
    pos_cum: Vec<u64>,
    neg_cum: Vec<u64>,
}

/// Rows with `n, n − 1, …, 1` entries (`n(n+1)/2` in all): the row and the
/// offset within it of entry `r`.
fn triangle(r: u64, n: u64) -> (u64, u64) {
    let back = n * (n + 1) / 2 - 1 - r;
    // rows counted from the end have 1, 2, … entries; `q` is the one holding `back`
    let q = ((8 * back + 1).isqrt() - 1) / 2;
    (n - 1 - q, back - q * (q + 1) / 2)
}

impl Pairs {
    pub(crate) fn new(goal_dim: usize, edge_length: usize) -> Pairs {
        Pairs {
            goal_dim,
            edge: edge_length.max(1),
            goals: Vec::new(),
            bounds: Vec::new(),
            pos_cum: Vec::new(),
            neg_cum: Vec::new(),
        }
    }

    /// The most a negative pair's gap can be in a trajectory of `len` goals.
    fn max_negative_gap(&self, len: u64) -> u64 {
        (self.edge as u64 - 1).min(len.saturating_sub(1))
    }

    /// Pairs `i < j` with `j − i ≥ edge` in a trajectory of `len` goals.
    fn positives_in(&self, len: u64) -> u64 {
        let m = len.saturating_sub(self.edge as u64);
        m * (m + 1) / 2
    }

    /// Pairs `i < j` with `j − i < edge` in a trajectory of `len` goals.
    fn negatives_in(&self, len: u64) -> u64 {
        let d = self.max_negative_gap(len);
        d * len - d * (d + 1) / 2
    }

    /// Append a trajectory (whole goals only; an empty one is ignored).
    pub(crate) fn add(&mut self, goals: &[f32]) {
        let len = goals.len() / self.goal_dim;
        debug_assert_eq!(goals.len(), len * self.goal_dim, "a trajectory holds whole goals");
        if len == 0 {
            return;
        }
        self.bounds.push((self.goals.len() / self.goal_dim, len));
        self.goals.extend_from_slice(&goals[..len * self.goal_dim]);
        let (p, n) = (self.positives_in(len as u64), self.negatives_in(len as u64));
        self.pos_cum.push(self.positives() + p);
        self.neg_cum.push(self.negatives() + n);
    }

    pub(crate) fn trajectories(&self) -> usize {
        self.bounds.len()
    }

    pub(crate) fn goals(&self) -> usize {
        self.goals.len() / self.goal_dim
    }

    pub(crate) fn positives(&self) -> u64 {
        self.pos_cum.last().copied().unwrap_or(0)
    }

    pub(crate) fn negatives(&self) -> u64 {
        self.neg_cum.last().copied().unwrap_or(0)
    }

    /// Pair `r` of a trajectory of `len` goals, as indices within it.
    fn decode(&self, positive: bool, r: u64, len: u64) -> (u64, u64) {
        if positive {
            let m = len - self.edge as u64;
            let (i, off) = triangle(r, m);
            (i, i + self.edge as u64 + off)
        } else {
            let d = self.max_negative_gap(len);
            // every start up to len − d − 1 has all d gaps; the rest fewer
            let full = (len - d) * d;
            if r < full {
                let i = r / d;
                (i, i + 1 + r % d)
            } else {
                let (t, off) = triangle(r - full, d - 1);
                let i = len - d + t;
                (i, i + 1 + off)
            }
        }
    }

    /// A uniformly drawn positive (or negative) pair `(i, j)` of goal
    /// indices into the buffer, `i` the earlier; `None` if there is none.
    pub(crate) fn sample(&self, positive: bool, rng: &mut Rng) -> Option<(usize, usize)> {
        let cum = if positive { &self.pos_cum } else { &self.neg_cum };
        let total = cum.last().copied().unwrap_or(0);
        if total == 0 {
            return None;
        }
        let r = rng.random_range(0..total);
        let t = cum.partition_point(|&c| c <= r);
        let before = if t == 0 { 0 } else { cum[t - 1] };
        let &(start, len) = self.bounds.get(t)?;
        let (i, j) = self.decode(positive, r - before, len as u64);
        Some((start + i as usize, start + j as usize))
    }

    /// Goal `k` of the buffer.
    pub(crate) fn goal(&self, k: usize) -> &[f32] {
        &self.goals[k * self.goal_dim..(k + 1) * self.goal_dim]
    }
}

/// σ(x) without overflow for large |x|.
#[inline]
fn sigmoid(x: f32) -> f32 {
    if x >= 0.0 {
        1.0 / (1.0 + (-x).exp())
    } else {
        let e = x.exp();
        e / (1.0 + e)
    }
}

/// The temporal-correlation network and its training data.
pub struct TcNet {
    goal_dim: usize,
    batch: usize,
    net: Mlp,
    /// Inference copy of `net`, refreshed after each [`TcNet::train`].
    fast: FastMlp,
    opt: Adam,
    pairs: Pairs,
    /// Minibatch inputs, labels and loss gradients (reused).
    x: Vec<f32>,
    y: Vec<f32>,
    grad: Vec<f32>,
    /// Inputs and logits of [`TcNet::distances`] (grown, never shrunk).
    query_x: Vec<f32>,
    query_y: Vec<f32>,
    updates: u64,
}

impl TcNet {
    /// `hidden`: hidden sizes; the input is goal_dim wide (g' − g), output 1 logit.
    pub fn new(
        goal_dim: usize,
        hidden: &[usize],
        lr: f64,
        batch: usize,
        edge_length: usize,
        rng: &mut Rng,
    ) -> Result<TcNet, LearnError> {
        if batch == 0 {
            return Err(LearnError::Checkpoint(
                "the temporal-correlation network needs a minibatch of at least one pair".into(),
            ));
        }
        let mut sizes = vec![goal_dim];
        sizes.extend_from_slice(hidden);
        sizes.push(1);
        let net = Mlp::new(&sizes, Activation::Relu, Init::Torch, rng)?;
        let fast = net.to_fast()?;
        let opt = Adam::new(net.vars(), AdamConfig::adam(lr));
        Ok(TcNet {
            goal_dim,
            batch,
            net,
            fast,
            opt,
            pairs: Pairs::new(goal_dim, edge_length),
            x: vec![0.0; batch * goal_dim],
            y: vec![0.0; batch],
            grad: vec![0.0; batch],
            query_x: Vec::new(),
            query_y: Vec::new(),
            updates: 0,
        })
    }

    /// Add one trajectory of achieved goals, row-major (len = steps * goal_dim).
    pub fn add_trajectory(&mut self, goals: &[f32]) {
        self.pairs.add(goals);
    }

    /// Number of stored trajectories (empty ones are not stored).
    pub fn trajectories(&self) -> usize {
        self.pairs.trajectories()
    }

    /// Number of stored goals, over all trajectories.
    pub fn goals(&self) -> usize {
        self.pairs.goals()
    }

    /// Run `updates` minibatch updates; returns the mean loss of the last 100
    /// updates (or of all if fewer). Errors with [`LearnError::NonFinite`] on
    /// a NaN/inf loss (the weights keep their last finite values). With no
    /// trajectory of at least 2 goals, or `updates == 0`, returns `Ok(None)`
    /// without updating.
    pub fn train(&mut self, updates: usize, rng: &mut Rng) -> Result<Option<f32>, LearnError> {
        if updates == 0 || self.pairs.positives() + self.pairs.negatives() == 0 {
            return Ok(None);
        }
        let mut recent = [0f32; RECENT];
        let mut done = 0usize;
        let mut result = Ok(());
        for _ in 0..updates {
            match self.update(rng) {
                Ok(loss) => {
                    recent[done % RECENT] = loss;
                    done += 1;
                }
                Err(e) => {
                    result = Err(e);
                    break;
                }
            }
        }
        self.net.refresh(&mut self.fast)?;
        result?;
        let kept = done.min(RECENT);
        let mean = recent[..kept].iter().map(|&l| f64::from(l)).sum::<f64>() / kept as f64;
        Ok(Some(mean as f32))
    }

    /// One Adam step on a fresh minibatch; returns its loss.
    fn update(&mut self, rng: &mut Rng) -> LearnResult<f32> {
        let n = self.batch;
        let d = self.goal_dim;
        let (has_pos, has_neg) = (self.pairs.positives() > 0, self.pairs.negatives() > 0);
        let n_pos = match (has_pos, has_neg) {
            (true, true) => n / 2,
            (true, false) => n,
            _ => 0,
        };
        for k in 0..n {
            let positive = k < n_pos;
            let Some((i, j)) = self.pairs.sample(positive, rng) else {
                return Err(LearnError::Candle(candle_core::Error::Msg(
                    "temporal-correlation network: a minibatch pair could not be drawn".into(),
                )));
            };
            // A state is close to itself: gap 0 is one more negative gap,
            // drawn as often as each other one. Without it the score of a
            // zero displacement is left to the far pairs of an agent stuck
            // at a wall, and comes out well above that of a step.
            let j = if !positive && rng.random_range(0..self.pairs.edge) == 0 {
                i
            } else {
                j
            };
            let (from, to) = (self.pairs.goal(i), self.pairs.goal(j));
            for ((x, a), b) in self.x[k * d..(k + 1) * d].iter_mut().zip(from).zip(to) {
                *x = b - a;
            }
            self.y[k] = if positive { 1.0 } else { 0.0 };
        }
        let x = Tensor::from_slice(&self.x, (n, d), &Device::Cpu)?;
        let logits = self.net.forward(&x)?;
        // BCE on logits, max(x,0) − x·y + log(1 + e^−|x|), and its gradient (σ(x) − y)/n
        let scale = 1.0 / n as f32;
        let total = with_f32(&logits, |z| {
            let mut total = 0f64;
            for ((g, &z), &y) in self.grad.iter_mut().zip(z).zip(&self.y) {
                total += f64::from(z.max(0.0) - z * y + (-z.abs()).exp().ln_1p());
                *g = (sigmoid(z) - y) * scale;
            }
            total
        })?;
        let loss = (total / n as f64) as f32;
        if !loss.is_finite() {
            return Err(LearnError::NonFinite {
                learner: NAME.to_string(),
                update: self.updates,
                loss: "temporal-correlation",
                value: loss,
            });
        }
        // Σ logits ⊙ ∂L/∂logits has the loss's gradient with respect to every weight
        let g = Tensor::from_slice(&self.grad, (n, 1), &Device::Cpu)?;
        let grads = (logits * g)?.sum_all()?.backward()?;
        self.opt.step(&grads)?;
        self.updates += 1;
        Ok(loss)
    }

    /// Batched scores σ(f(to_k − from_k)) for n pairs, row-major goal
    /// vectors, into `out[..n]`: near 0 for goals a few steps apart, near 1
    /// for goals `edge_length` steps or more apart.
    ///
    /// # Panics
    /// If `from` or `to` is shorter than `n` goals or `out` than `n` (a caller bug).
    pub fn distances(&mut self, from: &[f32], to: &[f32], n: usize, out: &mut [f32]) {
        let d = self.goal_dim;
        if self.query_x.len() < n * d {
            self.query_x.resize(n * d, 0.0);
        }
        if self.query_y.len() < n {
            self.query_y.resize(n, 0.0);
        }
        for ((x, a), b) in self.query_x[..n * d].iter_mut().zip(&from[..n * d]).zip(&to[..n * d]) {
            *x = b - a;
        }
        self.fast
            .forward_batch(&self.query_x[..n * d], n, &mut self.query_y[..n]);
        for (o, &z) in out[..n].iter_mut().zip(&self.query_y[..n]) {
            *o = sigmoid(z);
        }
    }

    /// Minibatch updates performed so far.
    pub fn updates(&self) -> u64 {
        self.updates
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    type PairList = Vec<(u64, u64)>;

    /// Every pair `i < j` of a trajectory of `len` goals, by label.
    fn brute(len: usize, edge: usize) -> (PairList, PairList) {
        let (mut pos, mut neg) = (Vec::new(), Vec::new());
        for i in 0..len as u64 {
            for j in i + 1..len as u64 {
                if j - i >= edge as u64 {
                    pos.push((i, j));
                } else {
                    neg.push((i, j));
                }
            }
        }
        (pos, neg)
    }

    #[test]
    fn pair_decoding_enumerates_every_pair_of_its_label_once() {
        for edge in [1, 2, 3, 5, 20] {
            for len in 1..30usize {
                let p = Pairs::new(1, edge);
                let (mut pos, mut neg) = brute(len, edge);
                let np = p.positives_in(len as u64);
                let nn = p.negatives_in(len as u64);
                assert_eq!(
                    (np as usize, nn as usize),
                    (pos.len(), neg.len()),
                    "len {len} edge {edge}"
                );
                let mut got_pos: Vec<_> = (0..np).map(|r| p.decode(true, r, len as u64)).collect();
                let mut got_neg: Vec<_> = (0..nn).map(|r| p.decode(false, r, len as u64)).collect();
                for v in [&mut pos, &mut neg, &mut got_pos, &mut got_neg] {
                    v.sort_unstable();
                }
                assert_eq!(got_pos, pos, "positives, len {len} edge {edge}");
                assert_eq!(got_neg, neg, "negatives, len {len} edge {edge}");
            }
        }
    }

    #[test]
    fn sampled_pairs_have_the_right_labels_and_order() {
        let edge = 4;
        let mut p = Pairs::new(2, edge);
        // goal k of the buffer is (trajectory, step): labels can be read off the goals
        let lens = [10usize, 1, 3, 4, 5, 7];
        for (t, &len) in lens.iter().enumerate() {
            let goals: Vec<f32> = (0..len).flat_map(|s| [t as f32, s as f32]).collect();
            p.add(&goals);
        }
        p.add(&[]);
        assert_eq!(p.trajectories(), lens.len());
        assert_eq!(p.goals(), lens.iter().sum::<usize>());
        let mut rng = Rng::seed_from_u64(5);
        let mut seen = std::collections::HashSet::new();
        for positive in [true, false] {
            for _ in 0..5000 {
                let Some((i, j)) = p.sample(positive, &mut rng) else {
                    panic!("the buffer has pairs of both labels")
                };
                let (a, b) = (p.goal(i), p.goal(j));
                assert_eq!(a[0], b[0], "a pair stays in one trajectory");
                let gap = b[1] - a[1];
                assert!(gap >= 1.0, "earlier goal first: {a:?} → {b:?}");
                if positive {
                    assert!(gap >= edge as f32, "positive with gap {gap}");
                } else {
                    assert!(gap < edge as f32, "negative with gap {gap}");
                }
                seen.insert((positive, i, j));
            }
        }
        // uniform draws reach every pair of the buffer
        let (mut np, mut nn) = (0, 0);
        for &len in &lens {
            let (pos, neg) = brute(len, edge);
            np += pos.len();
            nn += neg.len();
        }
        assert_eq!(seen.len(), np + nn);
        assert_eq!((p.positives() as usize, p.negatives() as usize), (np, nn));
    }

    #[test]
    fn short_trajectories_give_only_negatives() {
        let mut p = Pairs::new(1, 20);
        p.add(&(0..20).map(|k| k as f32).collect::<Vec<_>>());
        assert_eq!(p.positives(), 0);
        let mut rng = Rng::seed_from_u64(1);
        assert_eq!(p.sample(true, &mut rng), None);
        assert!(p.sample(false, &mut rng).is_some());
        p.add(&(0..21).map(|k| k as f32).collect::<Vec<_>>());
        assert_eq!(p.positives(), 1);
        let Some((i, j)) = p.sample(true, &mut rng) else {
            panic!("one positive pair")
        };
        assert_eq!((p.goal(i)[0], p.goal(j)[0]), (0.0, 20.0));
    }

    /// Constant-velocity runs of 60 unit steps in random directions.
    fn straight_runs(net: &mut TcNet, runs: usize, rng: &mut Rng) {
        for _ in 0..runs {
            let angle = rng.random_range(0.0..std::f32::consts::TAU);
            let (dx, dy) = (angle.cos(), angle.sin());
            let (x0, y0) = (rng.random_range(-5.0..5.0f32), rng.random_range(-5.0..5.0f32));
            let goals: Vec<f32> = (0..60).flat_map(|s| [x0 + s as f32 * dx, y0 + s as f32 * dy]).collect();
            net.add_trajectory(&goals);
        }
    }

    fn trained(seed: u64, updates: usize) -> (TcNet, Option<f32>) {
        let mut rng = Rng::seed_from_u64(seed);
        let mut net = TcNet::new(2, &[125, 100], 1e-3, 250, 20, &mut rng).unwrap();
        straight_runs(&mut net, 200, &mut rng);
        let loss = net.train(updates, &mut rng).unwrap();
        (net, loss)
    }

    /// Scores of displacements of length `r` in 16 directions.
    fn ring(net: &mut TcNet, r: f32) -> Vec<f32> {
        let n = 16;
        let from: Vec<f32> = (0..n).flat_map(|k| [k as f32 * 0.5, -3.0]).collect();
        let to: Vec<f32> = (0..n)
            .flat_map(|k| {
                let a = k as f32 * std::f32::consts::TAU / n as f32;
                [k as f32 * 0.5 + r * a.cos(), -3.0 + r * a.sin()]
            })
            .collect();
        let mut out = vec![0f32; n];
        net.distances(&from, &to, n, &mut out);
        out
    }

    #[test]
    fn learns_that_far_means_many_steps() {
        let t = std::time::Instant::now();
        let (mut net, loss) = trained(7, 1500);
        let elapsed = t.elapsed();
        assert_eq!(net.updates(), 1500);
        assert_eq!(net.trajectories(), 200);
        let loss = loss.unwrap();
        let near = ring(&mut net, 2.0);
        let far = ring(&mut net, 40.0);
        eprintln!("1500 updates in {elapsed:?}; loss {loss}; near {near:?}; far {far:?}");
        assert!(near.iter().all(|&s| s < 0.3), "length 2 scores {near:?}");
        assert!(far.iter().all(|&s| s > 0.7), "length 40 scores {far:?}");
        assert!(loss < 0.3, "final loss {loss}");
    }

    #[test]
    fn scores_keep_the_direction_of_travel() {
        // a current: along +x the agent moves 2 per step, along −x 0.5, so
        // +20 is 10 steps (close) and −20 is 40 steps (far)
        let mut rng = Rng::seed_from_u64(8);
        let mut net = TcNet::new(2, &[125, 100], 1e-3, 250, 20, &mut rng).unwrap();
        for run in 0..100 {
            let v = if run % 2 == 0 { 2.0 } else { -0.5 };
            let (x0, y0) = (rng.random_range(-5.0..5.0f32), rng.random_range(-5.0..5.0f32));
            let goals: Vec<f32> = (0..60).flat_map(|s| [x0 + s as f32 * v, y0]).collect();
            net.add_trajectory(&goals);
        }
        net.train(800, &mut rng).unwrap();
        let mut out = [0f32; 2];
        net.distances(&[1.0, 1.0, 1.0, 1.0], &[21.0, 1.0, -19.0, 1.0], 2, &mut out);
        assert!(out[0] < 0.3 && out[1] > 0.7, "+20: {}, −20: {}", out[0], out[1]);
    }

    #[test]
    fn the_same_seed_gives_the_same_scores() {
        let (mut a, la) = trained(11, 30);
        let (mut b, lb) = trained(11, 30);
        let (mut c, _) = trained(12, 30);
        assert_eq!(la.map(f32::to_bits), lb.map(f32::to_bits));
        let (sa, sb, sc) = (ring(&mut a, 10.0), ring(&mut b, 10.0), ring(&mut c, 10.0));
        assert_eq!(
            sa.iter().map(|s| s.to_bits()).collect::<Vec<_>>(),
            sb.iter().map(|s| s.to_bits()).collect::<Vec<_>>()
        );
        assert_ne!(sa, sc, "another seed should give other weights");
    }

    #[test]
    fn training_without_pairs_does_nothing() {
        let mut rng = Rng::seed_from_u64(2);
        let mut net = TcNet::new(2, &[8], 1e-3, 16, 20, &mut rng).unwrap();
        let before = ring(&mut net, 5.0);
        assert!(net.train(10, &mut rng).unwrap().is_none());
        net.add_trajectory(&[1.0, 2.0]); // one goal: no pair
        assert_eq!(net.trajectories(), 1);
        assert!(net.train(10, &mut rng).unwrap().is_none());
        assert_eq!(net.updates(), 0);
        assert_eq!(ring(&mut net, 5.0), before);
        // a two-goal trajectory has one (negative) pair: training starts
        net.add_trajectory(&[0.0, 0.0, 1.0, 0.0]);
        assert!(net.train(3, &mut rng).unwrap().is_some());
        assert_eq!(net.updates(), 3);
        assert_ne!(ring(&mut net, 5.0), before, "inference copy refreshed after training");
    }

    #[test]
    fn scores_are_refreshed_only_by_training() {
        let (mut net, _) = trained(3, 5);
        let a = ring(&mut net, 30.0);
        let mut rng = Rng::seed_from_u64(9);
        straight_runs(&mut net, 3, &mut rng);
        assert_eq!(ring(&mut net, 30.0), a, "adding data leaves the weights alone");
        assert!(net.train(1, &mut rng).unwrap().is_some());
        assert_ne!(ring(&mut net, 30.0), a);
    }

    #[test]
    fn the_loss_is_stable_binary_cross_entropy() {
        // a 1-layer net with zero weights and bias b: every logit is b
        let mut rng = Rng::seed_from_u64(4);
        let mut net = TcNet::new(1, &[], 0.0, 4, 2, &mut rng).unwrap();
        for v in net.net.vars() {
            v.set(&v.as_tensor().zeros_like().unwrap()).unwrap();
        }
        // one trajectory of 3 goals: 1 positive, 2 negatives; batch half and half
        net.add_trajectory(&[0.0, 1.0, 2.0]);
        let loss = net.train(1, &mut rng).unwrap().unwrap();
        assert!((loss - std::f32::consts::LN_2).abs() < 1e-6, "{loss}");
        for (b, want) in [(50.0f32, 25.0f32), (-50.0, 25.0)] {
            net.net.b[0].set(&Tensor::new(&[b], &Device::Cpu).unwrap()).unwrap();
            let loss = net.train(1, &mut rng).unwrap().unwrap();
            // half the labels are wrong by a margin of 50: mean loss 25, finite
            assert!((loss - want).abs() < 1e-4, "bias {b}: {loss}");
        }
    }
}
