//! Target ordering for the road-network courier: the order in which an
//! agent visits several target nodes from its current node, chosen over a
//! cost matrix (shortest-path lengths in the road graph or a learned value;
//! possibly asymmetric, possibly +∞ for unreachable pairs).
//!
//! Tours are open paths: start → every target once, no return to the start.
//!
//! Invariants:
//! - every orderer returns a permutation of the targets, whatever the costs
//!   (+∞, NaN, zero, repeated targets, the start among the targets);
//! - a cost that is not finite marks an unreachable leg. Orderers compare
//!   tours first by their number of unreachable legs, then by the sum of
//!   their finite legs, so when no finite tour exists they still prefer
//!   tours with fewer unreachable legs; `tour_cost` is the plain sum;
//! - only ACO draws from the rng; everything else is deterministic, ties go
//!   to the lowest position in `targets`, and the same rng state gives the
//!   same order.

use std::fmt;

use rand::Rng as _;

use crate::rng::Rng;
use crate::spec::MAX_EXACT;

/// Segment lengths or-opt moves (1 to 3 consecutive targets).
const OR_OPT_MAX: usize = 3;

/// n×n costs, row-major: `cost(i, j)` is the cost of going from i to j (f64, may be +inf).
#[derive(Clone, Debug, PartialEq)]
pub struct Costs {
    n: usize,
    d: Vec<f64>,
}

impl Costs {
    /// Costs of `n` nodes from a row-major `d`, which must hold `n * n` entries.
    pub fn new(n: usize, d: Vec<f64>) -> Result<Costs, OrderError> {
        if d.len() != n * n {
            return Err(OrderError::Size {
                nodes: n,
                entries: d.len(),
            });
        }
        Ok(Costs { n, d })
    }

    /// Costs of `n` nodes with `cost(i, j) = f(i, j)`.
    pub fn from_fn(n: usize, mut f: impl FnMut(usize, usize) -> f64) -> Costs {
        let d = (0..n * n).map(|k| f(k / n, k % n)).collect();
        Costs { n, d }
    }

    /// The number of nodes.
    pub fn n(&self) -> usize {
        self.n
    }

    /// The cost of going from `i` to `j`. Panics if either is not below `n()`.
    pub fn cost(&self, i: usize, j: usize) -> f64 {
        assert!(
            i < self.n && j < self.n,
            "node ({i}, {j}) outside a cost matrix of {} nodes",
            self.n
        );
        self.d[i * self.n + j]
    }
}

/// How the visiting order is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Orderer {
    /// Visit the cheapest remaining target next (ties: the first in
    /// `targets`); `two_opt` refines the tour with local search.
    NearestNeighbour { two_opt: bool },
    /// Dorigo's Ant System on open paths from the start: `ants` paths per
    /// iteration, next target j drawn ∝ τ^α · (1/cost)^β, evaporation
    /// τ ← (1 − ρ)τ, then every ant deposits 1/L on its arcs, with τ kept
    /// above a floor against stagnation. The result is the best path found,
    /// never worse than nearest neighbour; `two_opt` refines it with local
    /// search.
    Aco {
        /// Paths built per iteration.
        ants: usize,
        /// Iterations (evaporation and deposit rounds).
        iterations: usize,
        /// The pheromone exponent α.
        alpha: f64,
        /// The heuristic exponent β (of 1 / cost).
        beta: f64,
        /// The evaporation rate ρ, read clamped to [0, 1].
        rho: f64,
        /// Refine the best path with local search.
        two_opt: bool,
    },
    /// The shortest open tour by Held–Karp dynamic programming over subsets;
    /// at most `MAX_EXACT` targets.
    Exact,
    /// Nearest neighbour refined with local search: 2-opt (segment
    /// reversals) and or-opt (moving 1 to 3 consecutive targets, either way
    /// round), each move evaluated on the full asymmetric cost.
    TwoOpt,
}

/// Why no order was produced.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum OrderError {
    /// `Orderer::Exact` was given more than `max` targets.
    TooManyTargets {
        /// The number of targets given.
        targets: usize,
        /// `MAX_EXACT`.
        max: usize,
    },
    /// A cost matrix whose entries are not `nodes * nodes`.
    Size { nodes: usize, entries: usize },
}

impl fmt::Display for OrderError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OrderError::TooManyTargets { targets, max } => write!(
                f,
                "the exact orderer handles at most {max} targets, got {targets} \
                 (its time grows as 2^targets); use `aco` or `nearest_neighbour` for more"
            ),
            OrderError::Size { nodes, entries } => write!(
                f,
                "a cost matrix of {nodes} nodes needs {} entries, got {entries}",
                nodes * nodes
            ),
        }
    }
}

impl std::error::Error for OrderError {}

/// The visiting order of `targets` (indices into the costs) from `start`: a permutation of `targets`.
///
/// Only `Orderer::Aco` draws from `rng`. An empty `targets` gives an empty
/// order for every orderer. Panics if `start` or a target is not below
/// `costs.n()` (a caller bug).
pub fn order(
    orderer: &Orderer,
    costs: &Costs,
    start: usize,
    targets: &[usize],
    rng: &mut Rng,
) -> Result<Vec<usize>, OrderError> {
    if matches!(orderer, Orderer::Exact) && targets.len() > MAX_EXACT {
        return Err(OrderError::TooManyTargets {
            targets: targets.len(),
            max: MAX_EXACT,
        });
    }
    if targets.is_empty() {
        return Ok(Vec::new());
    }
    let local = Local::new(costs, start, targets);
    let path = match *orderer {
        Orderer::NearestNeighbour { two_opt } => {
            let mut path = nearest(&local);
            if two_opt {
                improve(&local, &mut path);
            }
            path
        }
        Orderer::Aco {
            ants,
            iterations,
            alpha,
            beta,
            rho,
            two_opt,
        } => {
            let mut path = aco(
                &local,
                &AcoParams {
                    ants,
                    iterations,
                    alpha,
                    beta,
                    rho,
                },
                rng,
            );
            if two_opt {
                improve(&local, &mut path);
            }
            path
        }
        Orderer::Exact => held_karp(&local),
        Orderer::TwoOpt => {
            let mut path = nearest(&local);
            improve(&local, &mut path);
            path
        }
    };
    debug_assert!(is_open_tour(&path, local.m), "not a tour: {path:?}");
    Ok(path[1..].iter().map(|&v| targets[v - 1]).collect())
}

/// Cost of visiting `order` from `start` (sum of consecutive costs).
pub fn tour_cost(costs: &Costs, start: usize, order: &[usize]) -> f64 {
    let mut here = start;
    let mut sum = 0.0;
    for &v in order {
        sum += costs.cost(here, v);
        here = v;
    }
    sum
}

/// The problem in local indices: node 0 is the start, node p + 1 is
/// `targets[p]`. Paths are `Vec`s of local nodes beginning with 0.
struct Local {
    m: usize,
    c: Vec<f64>,
}

impl Local {
    fn new(costs: &Costs, start: usize, targets: &[usize]) -> Local {
        let m = targets.len() + 1;
        let node = |a: usize| if a == 0 { start } else { targets[a - 1] };
        let c = (0..m * m).map(|k| costs.cost(node(k / m), node(k % m))).collect();
        Local { m, c }
    }

    #[inline]
    fn c(&self, i: usize, j: usize) -> f64 {
        self.c[i * self.m + j]
    }

    /// The length of a path, legs summed in path order.
    fn len(&self, path: &[usize]) -> Len {
        path.windows(2).fold(Len::ZERO, |l, w| l.plus(self.c(w[0], w[1])))
    }
}

/// The length of a path: unreachable (non-finite) legs, then the sum of
/// the finite ones; compared in that order.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Len {
    unreachable: u32,
    sum: f64,
}

impl Len {
    const ZERO: Len = Len {
        unreachable: 0,
        sum: 0.0,
    };
    /// Longer than every real path (Held–Karp's "not yet reached").
    const UNSET: Len = Len {
        unreachable: u32::MAX,
        sum: f64::INFINITY,
    };

    #[inline]
    fn plus(self, c: f64) -> Len {
        if c.is_finite() {
            Len {
                unreachable: self.unreachable,
                sum: self.sum + c,
            }
        } else {
            Len {
                unreachable: self.unreachable + 1,
                sum: self.sum,
            }
        }
    }

    #[inline]
    fn shorter(self, other: Len) -> bool {
        self.unreachable < other.unreachable || (self.unreachable == other.unreachable && self.sum < other.sum)
    }
}

/// The change in `Len` a local-search move would make, used to screen
/// moves before their full evaluation.
#[derive(Clone, Copy, Debug, Default)]
struct Delta {
    unreachable: i64,
    sum: f64,
}

impl Delta {
    #[inline]
    fn add(&mut self, c: f64) {
        if c.is_finite() {
            self.sum += c;
        } else {
            self.unreachable += 1;
        }
    }

    #[inline]
    fn sub(&mut self, c: f64) {
        if c.is_finite() {
            self.sum -= c;
        } else {
            self.unreachable -= 1;
        }
    }

    /// Worth a full evaluation: fewer unreachable legs, or as many and a
    /// sum lower by more than rounding noise (`tol`).
    #[inline]
    fn promising(self, tol: f64) -> bool {
        self.unreachable < 0 || (self.unreachable == 0 && self.sum < -tol)
    }
}

fn is_open_tour(path: &[usize], m: usize) -> bool {
    let mut seen = vec![false; m];
    path.len() == m && path.first() == Some(&0) && path.iter().all(|&v| v < m && !std::mem::replace(&mut seen[v], true))
}

/// Nearest neighbour from the start: the cheapest unvisited target next,
/// ties to the lowest local index (the first in `targets`).
fn nearest(local: &Local) -> Vec<usize> {
    let m = local.m;
    let mut visited = vec![false; m];
    visited[0] = true;
    let mut path = Vec::with_capacity(m);
    path.push(0);
    let mut here = 0;
    for _ in 1..m {
        let mut best: Option<(usize, Len)> = None;
        for (j, _) in visited.iter().enumerate().skip(1).filter(|(_, &v)| !v) {
            let l = Len::ZERO.plus(local.c(here, j));
            if best.is_none_or(|(_, b)| l.shorter(b)) {
                best = Some((j, l));
            }
        }
        #[allow(
            clippy::expect_used,
            reason = "invariant: the loop runs m - 1 times over m - 1 targets, so one is unvisited"
        )]
        let (j, _) = best.expect("an unvisited target remains while the path is short");
        visited[j] = true;
        path.push(j);
        here = j;
    }
    path
}

/// Held–Karp for open paths from the start: `dp[S][j]` is the shortest path
/// from the start through exactly the targets of S, ending at j.
fn held_karp(local: &Local) -> Vec<usize> {
    let k = local.m - 1;
    debug_assert!((1..=MAX_EXACT).contains(&k));
    let full = (1usize << k) - 1;
    let mut dp = vec![Len::UNSET; (full + 1) * k];
    let mut parent = vec![u8::MAX; (full + 1) * k];
    for j in 0..k {
        dp[(1 << j) * k + j] = Len::ZERO.plus(local.c(0, j + 1));
    }
    for mask in 1..=full {
        for j in 0..k {
            if mask & (1 << j) == 0 {
                continue;
            }
            let here = dp[mask * k + j];
            for nx in 0..k {
                if mask & (1 << nx) != 0 {
                    continue;
                }
                let cand = here.plus(local.c(j + 1, nx + 1));
                let slot = (mask | (1 << nx)) * k + nx;
                if cand.shorter(dp[slot]) {
                    dp[slot] = cand;
                    parent[slot] = j as u8;
                }
            }
        }
    }
    let mut last = 0;
    for j in 1..k {
        if dp[full * k + j].shorter(dp[full * k + last]) {
            last = j;
        }
    }
    let mut path = vec![0; k + 1];
    let mut mask = full;
    for slot in (1..=k).rev() {
        path[slot] = last + 1;
        let prev = parent[mask * k + last];
        mask &= !(1 << last);
        if mask == 0 {
            break;
        }
        last = usize::from(prev);
    }
    path
}

/// Local search until no move improves: 2-opt reversals and or-opt segment
/// moves, each screened by its O(1) change and accepted only if the full
/// re-evaluated length is strictly shorter (so rounding cannot cycle).
fn improve(local: &Local, path: &mut Vec<usize>) {
    if path.len() < 3 {
        return;
    }
    let mut best = local.len(path);
    let mut trial = Vec::with_capacity(path.len());
    loop {
        let reversed = two_opt(local, path, &mut best, &mut trial);
        let moved = or_opt(local, path, &mut best, &mut trial);
        if !reversed && !moved {
            break;
        }
    }
}

/// Rounding noise below which a screened change is ignored.
fn tolerance(best: Len) -> f64 {
    1e-12 * best.sum.abs()
}

/// One pass of 2-opt for open asymmetric paths: reversing `path[i..=j]`
/// replaces the arcs into and out of the segment and reverses every arc
/// inside it. True if some move was accepted.
fn two_opt(local: &Local, path: &mut Vec<usize>, best: &mut Len, trial: &mut Vec<usize>) -> bool {
    let m = path.len();
    let mut any = false;
    let mut i = 1;
    while i + 1 < m {
        let a = path[i - 1];
        let mut inner = Delta::default();
        let mut accepted = false;
        for j in i + 1..m {
            inner.add(local.c(path[j], path[j - 1]));
            inner.sub(local.c(path[j - 1], path[j]));
            let mut d = inner;
            d.sub(local.c(a, path[i]));
            d.add(local.c(a, path[j]));
            if j + 1 < m {
                d.sub(local.c(path[j], path[j + 1]));
                d.add(local.c(path[i], path[j + 1]));
            }
            if !d.promising(tolerance(*best)) {
                continue;
            }
            trial.clear();
            trial.extend_from_slice(path);
            trial[i..=j].reverse();
            let l = local.len(trial);
            if l.shorter(*best) {
                std::mem::swap(path, trial);
                *best = l;
                accepted = true;
                break;
            }
        }
        if accepted {
            any = true; // try the same i again on the new path
        } else {
            i += 1;
        }
    }
    any
}

/// Or-opt: move `path[i..i + l]` (l ≤ 3) to after `path[q]`, as it is or
/// reversed. Accepts the first strictly improving move; true if one was.
fn or_opt(local: &Local, path: &mut Vec<usize>, best: &mut Len, trial: &mut Vec<usize>) -> bool {
    let m = path.len();
    for l in 1..=OR_OPT_MAX.min(m - 2) {
        for i in 1..=m - l {
            let (s0, se) = (path[i], path[i + l - 1]);
            let mut removal = Delta::default();
            removal.sub(local.c(path[i - 1], s0));
            if i + l < m {
                removal.sub(local.c(se, path[i + l]));
                removal.add(local.c(path[i - 1], path[i + l]));
            }
            // reversing the segment's own arcs
            let mut flip = Delta::default();
            for t in i..i + l - 1 {
                flip.add(local.c(path[t + 1], path[t]));
                flip.sub(local.c(path[t], path[t + 1]));
            }
            for q in 0..m {
                if q + 1 >= i && q < i + l {
                    continue; // the segment's own place, or inside it
                }
                let x = path[q];
                let y = path.get(q + 1).copied();
                for rev in [false, true] {
                    if rev && l == 1 {
                        continue;
                    }
                    let (h, t) = if rev { (se, s0) } else { (s0, se) };
                    let mut d = removal;
                    if rev {
                        d.unreachable += flip.unreachable;
                        d.sum += flip.sum;
                    }
                    d.add(local.c(x, h));
                    if let Some(y) = y {
                        d.sub(local.c(x, y));
                        d.add(local.c(t, y));
                    }
                    if !d.promising(tolerance(*best)) {
                        continue;
                    }
                    trial.clear();
                    for (pos, &v) in path.iter().enumerate() {
                        if (i..i + l).contains(&pos) {
                            continue;
                        }
                        trial.push(v);
                        if pos == q {
                            if rev {
                                trial.extend(path[i..i + l].iter().rev());
                            } else {
                                trial.extend_from_slice(&path[i..i + l]);
                            }
                        }
                    }
                    let len = local.len(trial);
                    if len.shorter(*best) {
                        std::mem::swap(path, trial);
                        *best = len;
                        return true;
                    }
                }
            }
        }
    }
    false
}

/// The parameters of `Orderer::Aco`.
struct AcoParams {
    ants: usize,
    iterations: usize,
    alpha: f64,
    beta: f64,
    rho: f64,
}

/// `x^p` in logs, with `x^0 = 1` even for x = 0.
#[inline]
fn ln_pow(p: f64, ln_x: f64) -> f64 {
    if p == 0.0 {
        0.0
    } else {
        p * ln_x
    }
}

/// Ant System on open paths from the start.
///
/// τ lives on start→target and target→target arcs, τ0 = ants / L_nn
/// (Dorigo & Stützle's setting for Ant System). The heuristic is
/// 1 / (max(cost, 0) + ε), ε = 10⁻⁹ of the largest finite |cost| (1 if all
/// are zero), so zero costs divide by nothing; a non-finite cost has
/// probability 0 unless every remaining option is non-finite, then the
/// choice is uniform. Weights τ^α η^β are computed once per iteration in
/// logs, normalised by their row's maximum (which leaves the probabilities
/// unchanged and cannot overflow). After evaporation an ant deposits
/// 1 / (L + ε) when its path has as few unreachable legs as the best so far
/// (with all paths finite this is plain Ant System: an unreachable path's L
/// is +∞ and deposits 0).
///
/// One departure from plain Ant System: τ is kept above a floor (as the
/// lower trail limit of MAX–MIN Ant System), 1 / (2k) of the trail
/// ants / (ρ L_best) that an arc every ant takes settles at. Plain Ant
/// System with ρ = 0.5 makes every ant follow one path within about 25
/// iterations; with the registry's defaults (20 ants, 100 iterations,
/// α 1, β 2, ρ 0.5) on 200 instances of 12 random Euclidean targets it ended
/// more than 5 % above the optimum on 14 % of them, with the floor on 4 %.
fn aco(local: &Local, p: &AcoParams, rng: &mut Rng) -> Vec<usize> {
    let m = local.m;
    let mut best = nearest(local);
    let mut best_len = local.len(&best);
    if m < 3 || p.ants == 0 || p.iterations == 0 {
        return best;
    }
    let scale = local
        .c
        .iter()
        .filter(|c| c.is_finite())
        .fold(0.0f64, |s, c| s.max(c.abs()));
    let eps = if scale > 0.0 { scale * 1e-9 } else { 1.0 };
    let ln_eta: Vec<f64> = local
        .c
        .iter()
        .map(|&c| {
            if c.is_finite() {
                -(c.max(0.0) + eps).ln()
            } else {
                f64::NEG_INFINITY
            }
        })
        .collect();
    let keep = if p.rho.is_nan() {
        1.0
    } else {
        1.0 - p.rho.clamp(0.0, 1.0)
    };
    let targets = (m - 1) as f64;
    let tau0 = p.ants as f64 / (best_len.sum.max(0.0) + eps);
    let mut tau = vec![tau0; m * m];
    let mut lw = vec![f64::NEG_INFINITY; m * m];
    let mut w = vec![0.0; m * m];
    let mut visited = vec![false; m];
    let mut paths: Vec<Vec<usize>> = vec![Vec::with_capacity(m); p.ants];
    let mut lens = vec![Len::ZERO; p.ants];
    for _ in 0..p.iterations {
        for i in 0..m {
            let row = i * m..(i + 1) * m;
            let mut top = f64::NEG_INFINITY;
            for j in 1..m {
                let k = i * m + j;
                lw[k] = if j == i || ln_eta[k] == f64::NEG_INFINITY {
                    f64::NEG_INFINITY
                } else {
                    ln_pow(p.alpha, tau[k].ln()) + ln_pow(p.beta, ln_eta[k])
                };
                top = top.max(lw[k]);
            }
            for k in row {
                w[k] = if top.is_finite() { (lw[k] - top).exp() } else { 0.0 };
            }
        }
        for (path, len) in paths.iter_mut().zip(lens.iter_mut()) {
            visited.fill(false);
            visited[0] = true;
            path.clear();
            path.push(0);
            let mut here = 0;
            *len = Len::ZERO;
            for _ in 1..m {
                let row = here * m..(here + 1) * m;
                let next = choose(&w[row.clone()], &lw[row.clone()], &local.c[row], &visited, rng);
                visited[next] = true;
                path.push(next);
                *len = len.plus(local.c(here, next));
                here = next;
            }
        }
        for (path, &len) in paths.iter().zip(&lens) {
            if len.shorter(best_len) {
                best.clone_from(path);
                best_len = len;
            }
        }
        for t in &mut tau {
            *t *= keep;
        }
        for (path, len) in paths.iter().zip(&lens) {
            if len.unreachable != best_len.unreachable {
                continue;
            }
            let deposit = 1.0 / (len.sum.max(0.0) + eps);
            for arc in path.windows(2) {
                tau[arc[0] * m + arc[1]] += deposit;
            }
        }
        if keep < 1.0 {
            // the floor: 1 / (2k) of the trail an arc taken by every ant of a best path settles at
            let floor = p.ants as f64 / (2.0 * targets * (1.0 - keep) * (best_len.sum.max(0.0) + eps));
            for t in &mut tau {
                *t = t.max(floor);
            }
        }
    }
    best
}

/// One ant's next node from a row: by the precomputed weights `w`; if they
/// all vanish among the unvisited, by the log weights `lw` renormalised
/// over the unvisited; failing that uniformly over the unvisited with a
/// finite cost, or over all the unvisited.
#[allow(
    clippy::expect_used,
    reason = "invariant: `pick` is drawn below the count of the options it indexes"
)]
fn choose(w: &[f64], lw: &[f64], c: &[f64], visited: &[bool], rng: &mut Rng) -> usize {
    let open = || (1..w.len()).filter(|&j| !visited[j]);
    let total: f64 = open().map(|j| w[j]).sum();
    if total > 0.0 {
        return roulette(open().map(|j| (j, w[j])), total, rng);
    }
    let top = open().map(|j| lw[j]).fold(f64::NEG_INFINITY, f64::max);
    if top.is_finite() {
        let total: f64 = open().map(|j| (lw[j] - top).exp()).sum();
        return roulette(open().map(|j| (j, (lw[j] - top).exp())), total, rng);
    }
    let finite = open().filter(|&j| c[j].is_finite()).count();
    if finite > 0 {
        let pick = rng.random_range(0..finite);
        return open()
            .filter(|&j| c[j].is_finite())
            .nth(pick)
            .expect("pick < the finite options");
    }
    let count = open().count();
    let pick = rng.random_range(0..count);
    open()
        .nth(pick)
        .expect("an unvisited node remains while the path is short")
}

/// A draw ∝ weight; `total` is the sum of the weights (> 0).
#[allow(
    clippy::expect_used,
    reason = "invariant: callers pass a positive total, so some weight is positive"
)]
fn roulette(options: impl Iterator<Item = (usize, f64)>, total: f64, rng: &mut Rng) -> usize {
    let r = rng.random::<f64>() * total;
    let mut acc = 0.0;
    let mut last = None;
    for (j, wj) in options {
        if wj <= 0.0 {
            continue;
        }
        acc += wj;
        last = Some(j);
        if r < acc {
            return j;
        }
    }
    last.expect("a positive weight exists when the total is positive")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;
    use proptest::prelude::{any, prop, prop_assert_eq, prop_oneof, proptest, Just, ProptestConfig};
    use rand::SeedableRng;

    fn rng(seed: u64) -> Rng {
        Rng::seed_from_u64(seed)
    }

    fn points(n: usize, rng: &mut Rng) -> Vec<[f64; 2]> {
        (0..n).map(|_| [rng.random::<f64>(), rng.random::<f64>()]).collect()
    }

    fn euclidean(p: &[[f64; 2]]) -> Costs {
        Costs::from_fn(p.len(), |i, j| {
            ((p[i][0] - p[j][0]).powi(2) + (p[i][1] - p[j][1]).powi(2)).sqrt()
        })
    }

    /// Nodes on a line at the given coordinates, |x_i − x_j| costs.
    fn line(xs: &[f64]) -> Costs {
        Costs::from_fn(xs.len(), |i, j| (xs[i] - xs[j]).abs())
    }

    fn sorted(mut v: Vec<usize>) -> Vec<usize> {
        v.sort_unstable();
        v
    }

    fn aco(two_opt: bool) -> Orderer {
        Orderer::Aco {
            ants: 20,
            iterations: 100,
            alpha: 1.0,
            beta: 2.0,
            rho: 0.5,
            two_opt,
        }
    }

    fn all_orderers() -> Vec<Orderer> {
        vec![
            Orderer::NearestNeighbour { two_opt: false },
            Orderer::NearestNeighbour { two_opt: true },
            Orderer::Aco {
                ants: 4,
                iterations: 5,
                alpha: 1.0,
                beta: 2.0,
                rho: 0.5,
                two_opt: false,
            },
            Orderer::Aco {
                ants: 4,
                iterations: 5,
                alpha: 1.0,
                beta: 2.0,
                rho: 0.5,
                two_opt: true,
            },
            Orderer::Exact,
            Orderer::TwoOpt,
        ]
    }

    /// Every permutation of `targets`: the smallest `tour_cost`, and the
    /// fewest unreachable legs.
    fn brute_force(costs: &Costs, start: usize, targets: &[usize]) -> (f64, u32) {
        fn go(costs: &Costs, start: usize, rest: &mut Vec<usize>, prefix: &mut Vec<usize>, best: &mut (f64, u32)) {
            if rest.is_empty() {
                let cost = tour_cost(costs, start, prefix);
                let mut here = start;
                let mut unreachable = 0;
                for &v in prefix.iter() {
                    unreachable += u32::from(!costs.cost(here, v).is_finite());
                    here = v;
                }
                best.0 = best.0.min(cost);
                best.1 = best.1.min(unreachable);
                return;
            }
            for k in 0..rest.len() {
                let v = rest.remove(k);
                prefix.push(v);
                go(costs, start, rest, prefix, best);
                prefix.pop();
                rest.insert(k, v);
            }
        }
        let mut best = (f64::INFINITY, u32::MAX);
        go(costs, start, &mut targets.to_vec(), &mut Vec::new(), &mut best);
        best
    }

    fn unreachable_legs(costs: &Costs, start: usize, order: &[usize]) -> u32 {
        let mut here = start;
        let mut count = 0;
        for &v in order {
            count += u32::from(!costs.cost(here, v).is_finite());
            here = v;
        }
        count
    }

    /// A random case of 8 nodes: a random start and the other 7 as targets,
    /// in random order.
    fn random_case(r: &mut Rng, costs: impl FnOnce(&mut Rng) -> Costs) -> (Costs, usize, Vec<usize>) {
        let costs = costs(r);
        let start = r.random_range(0..costs.n());
        let mut targets: Vec<usize> = (0..costs.n()).filter(|&v| v != start).collect();
        for k in (1..targets.len()).rev() {
            targets.swap(k, r.random_range(0..=k));
        }
        (costs, start, targets)
    }

    #[test]
    fn tour_cost_sums_consecutive_legs_from_the_start() {
        let costs = Costs::new(3, vec![0.0, 1.0, 5.0, 2.0, 0.0, 3.0, 7.0, 4.0, 0.0]).unwrap();
        assert_eq!(tour_cost(&costs, 0, &[1, 2]), 1.0 + 3.0);
        assert_eq!(tour_cost(&costs, 0, &[2, 1]), 5.0 + 4.0);
        assert_eq!(tour_cost(&costs, 2, &[]), 0.0);
        let blocked = Costs::new(2, vec![0.0, f64::INFINITY, 1.0, 0.0]).unwrap();
        assert_eq!(tour_cost(&blocked, 0, &[1]), f64::INFINITY);
    }

    #[test]
    fn costs_of_the_wrong_size_are_refused() {
        let e = Costs::new(3, vec![0.0; 8]).expect_err("8 entries for 3 nodes");
        assert_eq!(e, OrderError::Size { nodes: 3, entries: 8 });
        assert!(e.to_string().contains("needs 9 entries, got 8"), "{e}");
    }

    #[test]
    fn exact_equals_brute_force_on_random_asymmetric_costs() {
        let mut r = rng(1);
        for case in 0..300 {
            let (costs, start, targets) = random_case(&mut r, |r| Costs::from_fn(8, |_, _| r.random::<f64>()));
            let order = order(&Orderer::Exact, &costs, start, &targets, &mut rng(0)).expect("7 targets");
            assert_eq!(sorted(order.clone()), sorted(targets.clone()), "case {case}");
            let (best, _) = brute_force(&costs, start, &targets);
            let got = tour_cost(&costs, start, &order);
            assert!(
                (got - best).abs() <= 1e-12 * best,
                "case {case}: exact {got}, brute force {best}"
            );
        }
    }

    #[test]
    fn exact_equals_brute_force_on_random_euclidean_costs() {
        let mut r = rng(2);
        for case in 0..200 {
            let (costs, start, targets) = random_case(&mut r, |r| euclidean(&points(8, r)));
            let order = order(&Orderer::Exact, &costs, start, &targets, &mut rng(0)).expect("7 targets");
            let (best, _) = brute_force(&costs, start, &targets);
            let got = tour_cost(&costs, start, &order);
            assert!(
                (got - best).abs() <= 1e-12 * best,
                "case {case}: exact {got}, brute force {best}"
            );
        }
    }

    #[test]
    fn exact_minimises_unreachable_legs_then_cost_with_infinite_costs() {
        let mut r = rng(3);
        let (mut finite, mut infinite) = (0, 0);
        for case in 0..200 {
            // 30 % to 90 % of the arcs unreachable: some cases have a finite tour, some do not
            let (costs, start, targets) = random_case(&mut r, |r| {
                let blocked = 0.3 + 0.6 * r.random::<f64>();
                Costs::from_fn(8, |_, _| {
                    if r.random::<f64>() < blocked {
                        f64::INFINITY
                    } else {
                        r.random::<f64>()
                    }
                })
            });
            let order = order(&Orderer::Exact, &costs, start, &targets, &mut rng(0)).expect("7 targets");
            assert_eq!(sorted(order.clone()), sorted(targets.clone()), "case {case}");
            let (best, fewest) = brute_force(&costs, start, &targets);
            assert_eq!(unreachable_legs(&costs, start, &order), fewest, "case {case}");
            let got = tour_cost(&costs, start, &order);
            if best.is_finite() {
                finite += 1;
                assert!(
                    (got - best).abs() <= 1e-12 * best,
                    "case {case}: exact {got}, brute force {best}"
                );
            } else {
                infinite += 1;
                assert_eq!(got, f64::INFINITY);
            }
        }
        assert!(
            finite > 10 && infinite > 10,
            "both kinds of case occur: {finite} finite, {infinite} not"
        );
    }

    #[test]
    fn aco_is_within_five_percent_of_exact_on_twelve_euclidean_targets() {
        let mut nn_far = 0;
        for seed in 0..6 {
            let mut r = rng(100 + seed);
            let costs = euclidean(&points(13, &mut r));
            let targets: Vec<usize> = (1..13).collect();
            let exact = order(&Orderer::Exact, &costs, 0, &targets, &mut rng(0)).expect("12 targets");
            let exact = tour_cost(&costs, 0, &exact);
            let ants = order(&aco(false), &costs, 0, &targets, &mut rng(seed)).expect("aco never fails");
            let ants = tour_cost(&costs, 0, &ants);
            assert!(ants <= exact * 1.05, "seed {seed}: aco {ants}, exact {exact}");
            let nn = order(
                &Orderer::NearestNeighbour { two_opt: false },
                &costs,
                0,
                &targets,
                &mut rng(0),
            )
            .expect("nearest neighbour never fails");
            nn_far += usize::from(tour_cost(&costs, 0, &nn) > exact * 1.05);
        }
        // the bound is not met by ACO's nearest-neighbour start alone
        assert!(
            nn_far >= 3,
            "nearest neighbour is already within 5 % on {} of 6 seeds",
            6 - nn_far
        );
    }

    #[test]
    fn nearest_neighbour_takes_the_cheapest_next_target() {
        // nodes on a line: start 0 at x = 0, then x = 5, 1, 3, -2
        let costs = line(&[0.0, 5.0, 1.0, 3.0, -2.0]);
        let nn = Orderer::NearestNeighbour { two_opt: false };
        let got = order(&nn, &costs, 0, &[1, 2, 3, 4], &mut rng(0)).expect("never fails");
        assert_eq!(got, vec![2, 3, 1, 4]);
        assert_eq!(tour_cost(&costs, 0, &got), 1.0 + 2.0 + 2.0 + 7.0);
        // asymmetric: the row of the current node decides
        let costs = Costs::new(3, vec![0.0, 2.0, 1.0, 9.0, 0.0, 9.0, 9.0, 1.0, 0.0]).unwrap();
        assert_eq!(
            order(&nn, &costs, 0, &[1, 2], &mut rng(0)).expect("never fails"),
            vec![2, 1]
        );
    }

    #[test]
    fn nearest_neighbour_breaks_ties_by_position_in_targets() {
        let costs = line(&[0.0, 1.0, -1.0]);
        let nn = Orderer::NearestNeighbour { two_opt: false };
        assert_eq!(
            order(&nn, &costs, 0, &[1, 2], &mut rng(0)).expect("never fails"),
            vec![1, 2]
        );
        assert_eq!(
            order(&nn, &costs, 0, &[2, 1], &mut rng(0)).expect("never fails"),
            vec![2, 1]
        );
    }

    #[test]
    fn two_opt_fixes_a_bad_nearest_neighbour_tour() {
        // nearest neighbour runs right first and pays 7 to come back for x = -2
        let costs = line(&[0.0, 5.0, 1.0, 3.0, -2.0]);
        let targets = [1, 2, 3, 4];
        let nn = order(
            &Orderer::NearestNeighbour { two_opt: false },
            &costs,
            0,
            &targets,
            &mut rng(0),
        )
        .expect("ok");
        let two = order(&Orderer::TwoOpt, &costs, 0, &targets, &mut rng(0)).expect("never fails");
        assert_eq!(tour_cost(&costs, 0, &nn), 12.0);
        assert_eq!(two, vec![4, 2, 3, 1]);
        assert_eq!(tour_cost(&costs, 0, &two), 9.0);
        // the same with `two_opt: true` on nearest neighbour
        let refined = order(
            &Orderer::NearestNeighbour { two_opt: true },
            &costs,
            0,
            &targets,
            &mut rng(0),
        );
        assert_eq!(refined, Ok(two));
    }

    #[test]
    fn two_opt_reversal_undoes_a_crossing() {
        // start (0,0); nearest neighbour goes (1,0), (2,1), (2,0), (3,1): the legs cross
        let p = [[0.0, 0.0], [1.0, 0.0], [2.0, 1.0], [2.1, 0.0], [3.0, 1.0]];
        let costs = euclidean(&p);
        let mut path = vec![0, 1, 2, 3, 4];
        let local = Local::new(&costs, 0, &[1, 2, 3, 4]);
        let mut best = local.len(&path);
        let before = best.sum;
        assert!(two_opt(&local, &mut path, &mut best, &mut Vec::new()));
        assert!(best.sum < before);
        assert_eq!(best, local.len(&path));
        assert_eq!(path, vec![0, 1, 3, 2, 4]);
    }

    #[test]
    fn local_search_is_never_worse_than_nearest_neighbour() {
        let mut r = rng(4);
        let mut better = 0;
        for case in 0..200 {
            let n = r.random_range(2..30);
            let costs = if case % 2 == 0 {
                Costs::from_fn(n, |_, _| r.random::<f64>())
            } else {
                euclidean(&points(n, &mut r))
            };
            let targets: Vec<usize> = (1..n).collect();
            let nn = order(
                &Orderer::NearestNeighbour { two_opt: false },
                &costs,
                0,
                &targets,
                &mut rng(0),
            )
            .expect("ok");
            let two = order(&Orderer::TwoOpt, &costs, 0, &targets, &mut rng(0)).expect("never fails");
            assert_eq!(sorted(two.clone()), targets, "case {case}");
            let (nn, two) = (tour_cost(&costs, 0, &nn), tour_cost(&costs, 0, &two));
            assert!(two <= nn, "case {case}: 2-opt {two}, nearest neighbour {nn}");
            better += usize::from(two < nn);
        }
        assert!(better > 100, "2-opt improved only {better} of 200 tours");
    }

    #[test]
    fn local_search_stays_within_reach_of_exact_on_asymmetric_costs() {
        let mut r = rng(5);
        let mut total = (0.0, 0.0);
        for case in 0..50 {
            let (costs, start, targets) = random_case(&mut r, |r| Costs::from_fn(8, |_, _| r.random::<f64>()));
            let two = order(&Orderer::TwoOpt, &costs, start, &targets, &mut rng(0)).expect("never fails");
            let (best, _) = brute_force(&costs, start, &targets);
            let got = tour_cost(&costs, start, &two);
            assert!(got >= best - 1e-12, "case {case}: below the optimum?");
            total.0 += got;
            total.1 += best;
        }
        // a broken move evaluation under asymmetry would drift far from the optimum
        assert!(
            total.0 <= total.1 * 1.15,
            "2-opt {} vs exact {} in total",
            total.0,
            total.1
        );
    }

    /// Every 2-opt reversal and every or-opt move of 1 to 3 targets (either
    /// way round) of `path`, as whole paths.
    fn neighbours(path: &[usize]) -> Vec<Vec<usize>> {
        let m = path.len();
        let mut out = Vec::new();
        for i in 1..m {
            for j in i + 1..m {
                let mut p = path.to_vec();
                p[i..=j].reverse();
                out.push(p);
            }
        }
        for l in 1..=3.min(m - 1) {
            for i in 1..=m - l {
                let seg = &path[i..i + l];
                let mut rest = path.to_vec();
                rest.drain(i..i + l);
                for q in 0..rest.len() {
                    for rev in [false, true] {
                        let mut p = rest.clone();
                        let mut s = seg.to_vec();
                        if rev {
                            s.reverse();
                        }
                        p.splice(q + 1..q + 1, s);
                        out.push(p);
                    }
                }
            }
        }
        out
    }

    #[test]
    fn local_search_ends_where_no_move_improves() {
        let mut r = rng(13);
        for case in 0..300 {
            let n = r.random_range(3..20);
            let costs = match case % 3 {
                0 => Costs::from_fn(n, |_, _| r.random::<f64>()),
                1 => euclidean(&points(n, &mut r)),
                // nearly symmetric: where reversing a segment changes its cost a little
                _ => {
                    let e = euclidean(&points(n, &mut r));
                    Costs::from_fn(n, |i, j| e.cost(i, j) * (1.0 + 0.3 * r.random::<f64>()))
                }
            };
            let targets: Vec<usize> = (1..n).collect();
            let two = order(&Orderer::TwoOpt, &costs, 0, &targets, &mut rng(0)).expect("never fails");
            let here = tour_cost(&costs, 0, &two);
            let path: Vec<usize> = std::iter::once(0).chain(two).collect();
            for p in neighbours(&path) {
                let there = tour_cost(&costs, 0, &p[1..]);
                assert!(there >= here - 1e-9, "case {case}: {path:?} ({here}) → {p:?} ({there})");
            }
        }
    }

    #[test]
    fn exact_refuses_more_than_max_exact_targets() {
        let costs = Costs::from_fn(41, |i, j| (i as f64 - j as f64).abs());
        let targets: Vec<usize> = (1..41).collect();
        let err = order(&Orderer::Exact, &costs, 0, &targets, &mut rng(0)).expect_err("40 > 15");
        assert_eq!(err, OrderError::TooManyTargets { targets: 40, max: 15 });
        let text = err.to_string();
        assert!(
            text.contains("40") && text.contains("15") && text.contains("aco"),
            "{text}"
        );
        // the others take them
        for o in all_orderers().into_iter().filter(|o| *o != Orderer::Exact) {
            let got = order(&o, &costs, 0, &targets, &mut rng(0)).expect("only exact refuses");
            assert_eq!(sorted(got), targets, "{o:?}");
        }
    }

    #[test]
    fn exact_takes_max_exact_targets() {
        let costs = euclidean(&points(16, &mut rng(6)));
        let targets: Vec<usize> = (1..16).collect();
        let exact = order(&Orderer::Exact, &costs, 0, &targets, &mut rng(0)).expect("15 targets are allowed");
        let two = order(&Orderer::TwoOpt, &costs, 0, &targets, &mut rng(0)).expect("never fails");
        assert_eq!(sorted(exact.clone()), targets);
        assert!(tour_cost(&costs, 0, &exact) <= tour_cost(&costs, 0, &two) + 1e-12);
    }

    #[test]
    fn empty_targets_give_an_empty_order_without_drawing() {
        let costs = line(&[0.0, 1.0]);
        for o in all_orderers().into_iter().chain([aco(true)]) {
            let mut r = rng(7);
            assert_eq!(order(&o, &costs, 0, &[], &mut r), Ok(vec![]), "{o:?}");
            assert_eq!(r, rng(7), "{o:?} drew from the rng");
        }
    }

    #[test]
    fn only_aco_draws_from_the_rng() {
        let costs = euclidean(&points(10, &mut rng(8)));
        let targets: Vec<usize> = (1..10).collect();
        for o in all_orderers() {
            let mut r = rng(9);
            order(&o, &costs, 0, &targets, &mut r).expect("9 targets");
            let drew = r != rng(9);
            assert_eq!(drew, matches!(o, Orderer::Aco { .. }), "{o:?}");
        }
    }

    #[test]
    fn aco_is_deterministic_for_a_seed() {
        let mut r = rng(10);
        let costs = Costs::from_fn(21, |_, _| r.random::<f64>());
        let targets: Vec<usize> = (1..21).rev().collect();
        for seed in 0..3 {
            let (mut r1, mut r2) = (rng(seed), rng(seed));
            let a = order(&aco(false), &costs, 0, &targets, &mut r1).expect("never fails");
            let b = order(&aco(false), &costs, 0, &targets, &mut r2).expect("never fails");
            assert_eq!(a, b, "seed {seed}");
            assert_eq!(r1, r2, "seed {seed}: the same number of draws");
        }
    }

    #[test]
    fn orderers_find_the_only_finite_tour_among_infinite_costs() {
        // a chain 0 → 3 → 1 → 4 → 2 is the only way; every other arc is unreachable
        let chain = [0, 3, 1, 4, 2];
        let costs = Costs::from_fn(5, |i, j| {
            let next = chain.iter().position(|&v| v == i).and_then(|p| chain.get(p + 1));
            if next == Some(&j) {
                1.0
            } else {
                f64::INFINITY
            }
        });
        for o in all_orderers().into_iter().chain([aco(false)]) {
            let got = order(&o, &costs, 0, &[1, 2, 3, 4], &mut rng(11)).expect("4 targets");
            assert_eq!(got, vec![3, 1, 4, 2], "{o:?}");
            assert_eq!(tour_cost(&costs, 0, &got), 4.0);
        }
    }

    #[test]
    fn orderers_cope_with_all_infinite_and_all_zero_costs() {
        let targets = [3, 1, 2, 4];
        for value in [f64::INFINITY, 0.0, f64::NAN] {
            let costs = Costs::from_fn(5, |_, _| value);
            for o in all_orderers().into_iter().chain([aco(true)]) {
                let got = order(&o, &costs, 0, &targets, &mut rng(12)).expect("4 targets");
                assert_eq!(sorted(got), vec![1, 2, 3, 4], "{o:?} on costs {value}");
            }
        }
        // an unreachable target: the rest still ordered well
        let costs = Costs::from_fn(5, |i, j| {
            if j == 4 {
                f64::INFINITY
            } else {
                (i as f64 - j as f64).abs()
            }
        });
        let exact = order(&Orderer::Exact, &costs, 0, &[4, 3, 2, 1], &mut rng(0)).expect("4 targets");
        assert_eq!(unreachable_legs(&costs, 0, &exact), 1);
        assert_eq!(exact[..3], [1, 2, 3]);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        #[test]
        fn every_orderer_returns_a_permutation_of_the_targets(
            n in 1usize..8,
            raw in prop::collection::vec(
                prop_oneof![Just(f64::INFINITY), Just(f64::NAN), Just(0.0), -1.0f64..0.0, 0.0f64..10.0],
                64,
            ),
            start in 0usize..8,
            picks in prop::collection::vec(0usize..8, 0..12),
            seed in any::<u64>(),
        ) {
            let costs = Costs::new(n, raw[..n * n].to_vec()).unwrap();
            let start = start % n;
            let targets: Vec<usize> = picks.iter().map(|&t| t % n).collect();
            for o in all_orderers() {
                let got = order(&o, &costs, start, &targets, &mut rng(seed)).expect("at most 11 targets");
                prop_assert_eq!(sorted(got), sorted(targets.clone()), "{:?}", o);
            }
        }
    }
}
