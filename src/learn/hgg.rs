//! Hindsight Goal Generation (Ren et al. 2019; the HGG part of paper 004;
//! REFERENCE.md §6, the official `learner/hgg.py`): the goals of a cycle of
//! `batch` training episodes are achieved goals of past trajectories, chosen
//! by a min-cost bipartite matching between the cycle's target tasks and a
//! pool of the `pool` most recent trajectories (the Wasserstein matching of
//! Theorem 1, eq. 6).
//!
//! The cost of giving target task i = (s_0^i, g^i) trajectory j, whose
//! achieved goals are a_j[0..=T] from its start observation o_j, is
//!
//!   w(i, j) = c · ‖a_j[0] − P(s_0^i)‖ + min_t ( ‖a_j[t] − g^i‖ − V(o_j, a_j[t]) / (L / D / (1 − γ)) )
//!
//! where V is the learner's value clipped to [−1/(1 − γ), 0] and D the
//! largest distance between two goals (here the goal box's diagonal, where
//! the official code takes the largest of 1,000 reset distances); the
//! episode's goal is the minimising a_j[t]. The matching is solved exactly by
//! `pathfinding`'s Kuhn–Munkres on the costs scaled to integers (1e-6).
//!
//! The targets: the official code resets `batch` envs at a cycle's start and
//! matches their tasks before running them. Here the env resets one episode
//! at a time, so a cycle matches the tasks of the previous cycle's
//! episodes (the same distribution; the same tasks when starts and goals
//! are fixed) and gives episode k of the cycle the goal of task k. Until the
//! pool holds `batch` trajectories, and in the first cycle, episodes keep
//! the env's goals (the official code uses the desired goals then).

use pathfinding::kuhn_munkres::kuhn_munkres_min;
use pathfinding::matrix::Matrix;

use super::gsrl::{GoalBox, GoalGenerator, GoalsDescriptor};
use super::learner::{LearnResult, Learner};
use crate::rng::Rng;
use crate::signature::Signature;
use crate::spec::{BuildError, Params};

/// HGG's settings (REFERENCE.md §6: c 3.0, L 5.0, pool 1000, 50 episodes a cycle).
#[derive(Clone, Debug, PartialEq)]
pub struct HggConfig {
    pub c: f32,
    pub lipschitz: f32,
    pub pool: usize,
    pub batch: usize,
    pub gamma: f32,
}

/// One stored trajectory: its start observation and achieved goals.
struct Trajectory {
    observation: Vec<f32>,
    /// P(s_0), …, P(s_T), row-major.
    achieved: Vec<f32>,
}

/// A target task: P(s_0) and the env's goal.
#[derive(Clone, Debug, PartialEq)]
pub struct Task {
    pub start: Vec<f32>,
    pub goal: Vec<f32>,
}

/// `goals: hgg(…)`.
pub struct Hgg {
    cfg: HggConfig,
    dims: usize,
    /// The goal box's diagonal (D).
    max_distance: f32,
    pool: std::collections::VecDeque<Trajectory>,
    running: Option<Trajectory>,
    /// Tasks of the running cycle's episodes so far.
    tasks: Vec<Task>,
    /// The goals of the running cycle, by episode.
    goals: Vec<Vec<f32>>,
    /// Episode index within the cycle.
    k: usize,
}

fn distance(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f32>().sqrt()
}

/// The matching's cost matrix (targets × trajectories, row-major) and each
/// entry's chosen achieved goal index; `values[j][t]` is V(o_j, a_j[t]).
pub fn costs(
    tasks: &[Task],
    achieved: &[&[f32]],
    values: &[&[f32]],
    dims: usize,
    cfg: &HggConfig,
    max_distance: f32,
) -> (Vec<f32>, Vec<usize>) {
    let scale = cfg.lipschitz / max_distance.max(f32::MIN_POSITIVE) / (1.0 - cfg.gamma);
    let (n, m) = (tasks.len(), achieved.len());
    let mut cost = vec![0f32; n * m];
    let mut pick = vec![0usize; n * m];
    for (i, task) in tasks.iter().enumerate() {
        for j in 0..m {
            let a = achieved[j];
            let (mut best, mut at) = (f32::INFINITY, 0);
            for (t, g) in a.chunks_exact(dims).enumerate() {
                let v = values[j][t].clamp(-1.0 / (1.0 - cfg.gamma), 0.0);
                let r = distance(g, &task.goal) - v / scale;
                if r < best {
                    (best, at) = (r, t);
                }
            }
            cost[i * m + j] = best + cfg.c * distance(&a[..dims], &task.start);
            pick[i * m + j] = at;
        }
    }
    (cost, pick)
}

/// The min-cost assignment of `n` rows to distinct columns of the `n × m`
/// (n ≤ m) cost matrix, by Kuhn–Munkres on costs rounded to 1e-6; returns
/// each row's column.
///
/// # Panics
/// If `n > m` (callers match only when the pool holds `n` trajectories).
pub fn assign(cost: &[f32], n: usize, m: usize) -> Vec<usize> {
    assert!(n <= m, "a matching of {n} rows needs at least as many columns, not {m}");
    let weights: Vec<i64> = cost
        .iter()
        .map(|&c| {
            let c = if c.is_finite() { c } else { 1e9 };
            (f64::from(c) * 1e6).round().clamp(-1e15, 1e15) as i64
        })
        .collect();
    #[allow(clippy::expect_used)] // n × m values by construction
    let matrix = Matrix::from_vec(n, m, weights).expect("n × m costs");
    kuhn_munkres_min(&matrix).1
}

impl Hgg {
    pub fn new(bounds: &GoalBox, cfg: HggConfig) -> Hgg {
        let max_distance = distance(&bounds.lo, &bounds.hi);
        Hgg {
            dims: bounds.lo.len(),
            max_distance,
            pool: std::collections::VecDeque::with_capacity(cfg.pool.min(4096)),
            running: None,
            tasks: Vec::new(),
            goals: Vec::new(),
            k: 0,
            cfg,
        }
    }

    /// Match `tasks` against the pool: each task's goal.
    pub fn match_goals(&self, tasks: &[Task], learner: &mut dyn Learner) -> Vec<Vec<f32>> {
        let d = self.dims;
        let mut obs = Vec::new();
        let mut goals = Vec::new();
        for tr in &self.pool {
            for g in tr.achieved.chunks_exact(d) {
                obs.extend_from_slice(&tr.observation);
                goals.extend_from_slice(g);
            }
        }
        let rows = goals.len() / d.max(1);
        let mut flat = vec![0f32; rows];
        if rows > 0 {
            learner.values(&obs, &goals, rows, &mut flat);
        }
        let mut values: Vec<&[f32]> = Vec::with_capacity(self.pool.len());
        let mut rest = flat.as_slice();
        for tr in &self.pool {
            let (head, tail) = rest.split_at(tr.achieved.len() / d);
            values.push(head);
            rest = tail;
        }
        let achieved: Vec<&[f32]> = self.pool.iter().map(|t| t.achieved.as_slice()).collect();
        let (cost, pick) = costs(tasks, &achieved, &values, d, &self.cfg, self.max_distance);
        let m = achieved.len();
        let columns = assign(&cost, tasks.len(), m);
        columns
            .iter()
            .enumerate()
            .map(|(i, &j)| {
                let t = pick[i * m + j];
                achieved[j][t * d..(t + 1) * d].to_vec()
            })
            .collect()
    }
}

impl GoalGenerator for Hgg {
    fn begin(
        &mut self,
        achieved: &[f32],
        observation: &[f32],
        env_goal: &[f32],
        learner: &mut dyn Learner,
    ) -> LearnResult<Option<Vec<f32>>> {
        if self.k == self.cfg.batch {
            // a new cycle: match the last cycle's tasks
            self.goals = if self.pool.len() >= self.cfg.batch {
                self.match_goals(&self.tasks, learner)
            } else {
                Vec::new()
            };
            self.tasks.clear();
            self.k = 0;
        }
        self.tasks.push(Task {
            start: achieved.to_vec(),
            goal: env_goal.to_vec(),
        });
        self.running = Some(Trajectory {
            observation: observation.to_vec(),
            achieved: achieved.to_vec(),
        });
        let goal = self.goals.get(self.k).cloned();
        self.k += 1;
        Ok(goal)
    }

    fn record(&mut self, achieved: &[f32], _observation: &[f32]) {
        if let Some(t) = self.running.as_mut() {
            t.achieved.extend_from_slice(achieved);
        }
    }

    fn finish(&mut self, _learner: &mut dyn Learner) -> LearnResult<()> {
        if let Some(t) = self.running.take() {
            if self.pool.len() == self.cfg.pool {
                self.pool.pop_front();
            }
            self.pool.push_back(t);
        }
        Ok(())
    }

    fn graph_size(&self) -> (usize, usize) {
        (0, 0)
    }
}

/// `hgg`: the registry's descriptor.
pub static HGG: GoalsDescriptor = GoalsDescriptor { signature, build };

fn signature() -> Signature {
    use crate::signature::params::{component, int, non_negative, p, positive, unit_interval};
    use crate::signature::{Default as D, Family};
    component(
        "hgg",
        Family::Goals,
        "Hindsight Goal Generation (HGG): each cycle's goals are achieved goals of past trajectories, matched to \
         the target tasks by min-cost bipartite matching (Kuhn-Munkres) on distance, start similarity and value",
        vec![
            p(
                "c",
                non_negative(),
                D::Float(3.0),
                "weight of the start-state distance in the matching cost",
            ),
            p(
                "L",
                positive(),
                D::Float(5.0),
                "Lipschitz constant: the value term is divided by L / D / (1 - gamma)",
            ),
            p(
                "pool",
                int(1, 100_000),
                D::Int(1000),
                "trajectories kept as candidates (the most recent)",
            ),
            p(
                "batch",
                int(1, 10_000),
                D::Int(50),
                "episodes per cycle, each given one matched goal (at most `pool`)",
            ),
            p(
                "gamma",
                unit_interval(),
                D::Float(0.98),
                "discount of the learner's values (their clip to [-1/(1 - gamma), 0])",
            ),
        ],
    )
}

fn build(p: Params<'_>, bounds: GoalBox, _rng: &mut Rng) -> Result<Box<dyn GoalGenerator>, BuildError> {
    let cfg = HggConfig {
        c: p.float("c")? as f32,
        lipschitz: p.float("L")? as f32,
        pool: p.size("pool")?,
        batch: p.size("batch")?,
        gamma: p.float("gamma")? as f32,
    };
    if cfg.batch > cfg.pool {
        return Err(p.fault(format!(
            "`hgg` matches `batch` ({}) tasks to distinct trajectories of a `pool` of {}: the pool must be at least the batch",
            cfg.batch, cfg.pool
        )));
    }
    if cfg.gamma >= 1.0 {
        return Err(p.fault("`hgg` needs `gamma` below 1".to_string()));
    }
    Ok(Box::new(Hgg::new(&bounds, cfg)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng as _, SeedableRng};

    /// Every assignment of n rows to distinct columns of m, by enumeration.
    fn brute_force(cost: &[f32], n: usize, m: usize) -> f32 {
        fn go(cost: &[f32], n: usize, m: usize, row: usize, used: &mut Vec<bool>, sum: f32, best: &mut f32) {
            if row == n {
                *best = best.min(sum);
                return;
            }
            for j in 0..m {
                if !used[j] {
                    used[j] = true;
                    go(cost, n, m, row + 1, used, sum + cost[row * m + j], best);
                    used[j] = false;
                }
            }
        }
        let mut best = f32::INFINITY;
        go(cost, n, m, 0, &mut vec![false; m], 0.0, &mut best);
        best
    }

    #[test]
    fn the_matching_is_the_brute_force_optimum_on_small_instances() {
        let mut rng = Rng::seed_from_u64(11);
        for trial in 0..200 {
            let n = rng.random_range(1..=4);
            let m = rng.random_range(n..=6);
            let cost: Vec<f32> = (0..n * m).map(|_| rng.random_range(-5.0f32..5.0)).collect();
            let columns = assign(&cost, n, m);
            let mut seen = columns.clone();
            seen.sort_unstable();
            seen.dedup();
            assert_eq!(seen.len(), n, "trial {trial}: distinct columns");
            let total: f32 = columns.iter().enumerate().map(|(i, &j)| cost[i * m + j]).sum();
            let best = brute_force(&cost, n, m);
            assert!(
                (total - best).abs() < 1e-4,
                "trial {trial} ({n} x {m}): matched {total}, the optimum is {best}"
            );
        }
    }

    #[test]
    fn costs_weigh_goal_distance_value_and_start_distance() {
        let cfg = HggConfig {
            c: 3.0,
            lipschitz: 5.0,
            pool: 2,
            batch: 1,
            gamma: 0.5,
        };
        // one 1-D trajectory a = [0, 1, 2], values [-2, -1, 0] (clipped at -2);
        // D = 10: the value term is v / (5 / 10 / 0.5) = v
        let tasks = [Task {
            start: vec![1.0],
            goal: vec![3.0],
        }];
        let (cost, pick) = costs(&tasks, &[&[0.0, 1.0, 2.0]], &[&[-5.0, -1.0, 0.0]], 1, &cfg, 10.0);
        // t: |a - 3| - v = 3 + 2, 2 + 1, 1 + 0: t = 2; plus 3 · |0 - 1|
        assert_eq!(pick, vec![2]);
        assert!((cost[0] - 4.0).abs() < 1e-6, "{cost:?}");
    }
}
