//! Whole-training throughput: environment steps per second of flat training
//! on the four-rooms grid maze, learner updates included, one job on one
//! core — median of 5 runs. `cargo bench --bench train`.
//!
//! The ratios printed are against the first wave's Stable-Baselines3 figures
//! for the same network sizes and settings on another host (DQN, batch 100,
//! an update every step: 636 steps/s; PPO, n_steps 2048: 1,747/s; A2C
//! 1,395/s). Only a ratio measured on the same host holds:
//! `benches/side_by_side.py` runs this binary and then
//! `benches/anchors/bench_sb3.py` (SB3 on the same env, written in Python)
//! one after the other.
//!
//! Then one RGL seed as the paper runs it: 100,000 interactions on
//! four-rooms, 100 pretraining episodes in the 40 × 40 playground counted,
//! 30-goal accuracy evaluations every 1,000 interactions included — wall
//! time per seed on one core, median of 5 seeds. The anchor is the issue's:
//! the authors' Python code takes 40–156 s per seed with the same budget and
//! evaluation on this machine kind (not re-measured here).

use std::time::Instant;

use reach::check::{check_source, MemoryLoader};
use reach::run::{self, RunOptions};

const SCRIPT: &str = r#"
use std::mazes::{four_rooms}
use std::rewards::{sparse}
env maze = grid_maze(four_rooms) {
  actions: nsew
  start: from_map
  goals: uniform_free
  max_steps: 100
}
agent dqn_sb3 {
  policy: dqn(hidden: [64, 64], batch: 100, buffer: 100_000, her: none, input: concat)
}
agent dqn_her {
  policy: dqn(hidden: [64, 64], batch: 100, buffer: 100_000, her: future(4), input: tilo)
}
agent ppo_sb3 {
  policy: ppo(hidden: [64, 64], activation: tanh, n_steps: 2048, batch: 64, epochs: 10)
}
agent a2c_sb3 {
  policy: a2c(hidden: [64, 64], activation: tanh, n_steps: 5)
}
env field = playground(40, 40) {
  motion: grid
  max_steps: 70
}
agent rgl {
  policy: dqn(hidden: [64, 64], lr: 1e-3, gamma: 0.95, tau: 1e-3, buffer: 100_000, batch: 100,
              updates_per_step: 2, her: future(4), relabel: rgl_ratio)
  pretrain: 100 episodes in field
  freeze: true
  planner: rgl(eta_node: 0.1, eta_edge: 0.2, eta_reach: 1.0,
               reach_steps: 50, explore_steps: 90, explore_range: 5,
               explore_patience: 8, explore_around: last_goal)
}
experiment dqn { env: maze rewards: sparse agents: [dqn_sb3, dqn_her] seeds: [0] budget: 20_000 steps }
experiment rgl_seed {
  env: maze
  rewards: sparse
  agents: [rgl]
  seeds: [0]
  budget: 100_000 steps
  every 1_000 steps: evaluate accuracy(goals: 30)
}
experiment ppo { env: maze rewards: sparse agents: [ppo_sb3] seeds: [0] budget: 40_960 steps }
experiment a2c { env: maze rewards: sparse agents: [a2c_sb3] seeds: [0] budget: 40_000 steps }
"#;

fn main() {
    // `cargo bench` passes `--bench`; any other argument filters by name
    let filter: Option<String> = std::env::args().skip(1).find(|a| !a.starts_with("--"));
    let checked = check_source("train.reach", SCRIPT, &MemoryLoader::default());
    let spec = checked.spec.expect("the bench script checks");
    let opts = RunOptions {
        jobs: 1,
        ..RunOptions::new(".")
    };
    println!(
        "whole-training throughput, four_rooms grid maze, 1 job; cores: {}",
        reach::learn::threads::cores()
    );
    for (exp, agent, anchor) in [
        ("dqn", "dqn_sb3", 636.0),
        ("dqn", "dqn_her", 636.0),
        ("ppo", "ppo_sb3", 1747.0),
        ("a2c", "a2c_sb3", 1395.0),
    ] {
        if filter.as_ref().is_some_and(|f| !agent.contains(f.as_str())) {
            continue;
        }
        let mut rates = Vec::new();
        for seed in 0..5 {
            let t = Instant::now();
            let (out, _) = run::train(&spec, exp, agent, seed, &opts).expect("training runs");
            rates.push(out.steps as f64 / t.elapsed().as_secs_f64());
        }
        rates.sort_by(f64::total_cmp);
        let median = rates[rates.len() / 2];
        println!(
            "{agent:>8}: median {median:>8.0} env steps/s (runs: {}) = {:.1}x the SB3 anchor {anchor}",
            rates.iter().map(|r| format!("{r:.0}")).collect::<Vec<_>>().join(", "),
            median / anchor
        );
    }
    if filter.as_ref().is_some_and(|f| !"rgl".contains(f.as_str())) {
        return;
    }
    let (mut secs, mut accuracy) = (Vec::new(), Vec::new());
    for seed in 0..5 {
        let t = Instant::now();
        let (out, _) = run::train(&spec, "rgl_seed", "rgl", seed, &opts).expect("RGL runs");
        secs.push(t.elapsed().as_secs_f64());
        let last = out.evals.iter().rev().find(|e| e.metric == "accuracy");
        accuracy.push(last.map_or(f64::NAN, |e| e.value));
    }
    let mut sorted = secs.clone();
    sorted.sort_by(f64::total_cmp);
    println!(
        "     rgl: median {:.2} s per seed of 100k interactions with evaluations (runs: {}; accuracy at 100k: {}); \
         the authors' code: 40-156 s",
        sorted[sorted.len() / 2],
        secs.iter().map(|s| format!("{s:.2}")).collect::<Vec<_>>().join(", "),
        accuracy
            .iter()
            .map(|a| format!("{a:.2}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
}
