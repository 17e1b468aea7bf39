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
//!
//! Last, the TurtleBot study as a user runs it: `experiments/turtle.reach`'s
//! `turtle_goal_seeking` (`std::agents::turtle_ppo`: 366-256-256-4 networks,
//! 500-step rollouts, 50 epochs), cut to 20,000 steps, `turtle_ppo` only, its
//! goal-rate evaluation at the end (20 episodes), seeds 0 and 1 as two jobs
//! at once on two cores (`reach run --jobs 2`): env steps per second a job,
//! wall time, median of 3 runs. The issue's goal is ≥ 400 a job.

use std::time::Instant;

use reach::check::{check_source, DiskLoader, MemoryLoader};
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
    if filter.as_ref().is_none_or(|f| "turtle".contains(f.as_str())) {
        turtle();
    }
    if filter.as_ref().is_some_and(|f| !"rgl".contains(f.as_str())) {
        return;
    }
    let (mut secs, mut cpu, mut accuracy) = (Vec::new(), Vec::new(), Vec::new());
    for seed in 0..5 {
        let (t, c) = (Instant::now(), cpu_seconds());
        let (out, _) = run::train(&spec, "rgl_seed", "rgl", seed, &opts).expect("RGL runs");
        secs.push(t.elapsed().as_secs_f64());
        cpu.push(cpu_seconds() - c);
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
    cpu.sort_by(f64::total_cmp);
    println!(
        "     rgl: median {:.2} s of CPU time per seed (runs, sorted: {}), which waiting for a \
         busy core does not inflate",
        cpu[cpu.len() / 2],
        cpu.iter().map(|s| format!("{s:.2}")).collect::<Vec<_>>().join(", ")
    );
}

/// The process's CPU time in seconds (one job with one compute thread: the
/// time it computed, without the time it waited for a busy core).
fn cpu_seconds() -> f64 {
    let mut t = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `t` is a valid timespec to write into.
    unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut t) };
    t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
}

/// `turtle_goal_seeking` cut to 20,000 steps of `turtle_ppo`, two seeds as two
/// jobs at once.
fn turtle() {
    const STEPS: u64 = 20_000;
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/experiments/turtle.reach");
    let text = std::fs::read_to_string(path).expect("experiments/turtle.reach");
    let cut = text
        .replace("agents: [turtle_ppo, random_agent]", "agents: [turtle_ppo]")
        .replace("budget: 300_000 steps", &format!("budget: {STEPS} steps"))
        .replace(
            "every 25_000 steps: evaluate goal_rate(episodes: 20)",
            &format!("every {STEPS} steps: evaluate goal_rate(episodes: 20)"),
        )
        .replace("  every 25_000 steps: evaluate mean_reward(episodes: 10)\n", "");
    assert_ne!(cut, text, "the cuts apply to experiments/turtle.reach");
    let checked = check_source(path, &cut, &DiskLoader);
    let spec = checked.spec.expect("turtle.reach checks");
    let opts = RunOptions {
        jobs: 2,
        seeds: Some(vec![0, 1]),
        ..RunOptions::new(concat!(env!("CARGO_MANIFEST_DIR"), "/experiments"))
    };
    let mut rates = Vec::new();
    for _ in 0..3 {
        let t = Instant::now();
        let report = run::run(&spec, "turtle_goal_seeking", &opts).expect("the TurtleBot study runs");
        let secs = t.elapsed().as_secs_f64();
        assert_eq!(report.jobs.len(), 2, "two jobs");
        rates.push(STEPS as f64 / secs);
    }
    rates.sort_by(f64::total_cmp);
    println!(
        "  turtle: median {:.0} env steps/s a job, 2 jobs on 2 cores (runs: {}); the issue's goal: 400",
        rates[1],
        rates.iter().map(|r| format!("{r:.0}")).collect::<Vec<_>>().join(", ")
    );
}
