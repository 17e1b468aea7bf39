//! Environment stepping speed, single thread.
//!
//! - `grid_maze` on four_rooms: one env, and a batch of 8 copies;
//! - `point_maze` on hard, RGL dynamics (reject) with σ = 1 scalar noise.
//! - `road_env` on paper 002's 5 × 5 grid city: random targets (p 0.1, at
//!   least 1) and lights (p 0.6), random actions over the 5 slots, reset on
//!   `done` or truncation (100 steps).
//! - `lidar_nav` on `experiments/turtle.reach`'s stage arena (360 beams):
//!   random actions over the 4 moves, reset on `collide`, `reach goal` or
//!   truncation (500 steps), observing every step.
//!
//! Run with `cargo bench --bench envs`. Reference figures quoted in the
//! issue for the same machine: a hand-written Python grid env 1.03 M steps/s,
//! MiniGrid FourRooms 7.0 k steps/s, gymnasium-robotics PointMaze 37 k
//! steps/s (not re-measured by this bench).

use std::hint::black_box;
use std::sync::Arc;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use rand::{Rng as _, SeedableRng};

use reach::check::{check_source, MemoryLoader};
use reach::env::{
    Dynamics, GoalEnv, GridBatch, GridMaze, LightRule, Noise, PointMaze, PointRule, PointSettings, Rng, RoadEnv,
    RoadObservation, RoadSettings, StartRule, StepOut, TargetRule, TileRule,
};
use reach::spec::Maze;
use reach::world::{Frame, MazeWorld, RoadWorld};

fn stdlib_maze(name: &str) -> Maze {
    let text = format!("use std::mazes::{{{name}}}\nenv e = point_maze({name})\n");
    let spec = check_source("bench.reach", &text, &MemoryLoader::new())
        .spec
        .expect("stdlib maze checks");
    spec.mazes.into_values().next().expect("one maze")
}

/// Pseudo-random actions, drawn before timing.
fn actions(n: usize, seed: u64) -> Vec<usize> {
    let mut rng = Rng::seed_from_u64(seed);
    (0..n).map(|_| rng.random_range(0..4)).collect()
}

fn grid(c: &mut Criterion) {
    let world = Arc::new(MazeWorld::new(&stdlib_maze("four_rooms"), 0.0));
    let acts = actions(1 << 16, 1);
    let mut group = c.benchmark_group("grid_maze four_rooms");
    const STEPS: usize = 1 << 20;
    group.throughput(Throughput::Elements(STEPS as u64));
    group.bench_function("single env", |b| {
        let mut env = GridMaze::new(
            world.clone(),
            Frame::Centered,
            TileRule::UniformFree,
            TileRule::UniformFree,
            100,
        );
        let mut rng = Rng::seed_from_u64(2);
        env.reset(&mut rng);
        b.iter(|| {
            let mut reached = 0u32;
            for i in 0..STEPS {
                let out = env.step_move(acts[i & (acts.len() - 1)]);
                reached += out.events.0 & 1;
                if out.truncated {
                    env.reset(&mut rng);
                }
            }
            black_box(reached)
        })
    });
    group.bench_function("batch of 8", |b| {
        let mut batch = GridBatch::new(world.clone(), 8, 100);
        let mut rng = Rng::seed_from_u64(3);
        for i in 0..8 {
            batch.reset(i, &TileRule::UniformFree, &TileRule::UniformFree, &mut rng);
        }
        let mut out = [StepOut {
            events: reach::env::Events::NONE,
            truncated: false,
            done: false,
        }; 8];
        b.iter(|| {
            let mut reached = 0u32;
            for t in 0..STEPS / 8 {
                let base = (t * 8) & (acts.len() - 1);
                batch.step(&acts[base..base + 8], &mut out);
                for (i, o) in out.iter().enumerate() {
                    reached += o.events.0 & 1;
                    if o.truncated {
                        batch.reset(i, &TileRule::UniformFree, &TileRule::UniformFree, &mut rng);
                    }
                }
            }
            black_box(reached)
        })
    });
    group.finish();
}

fn point(c: &mut Criterion) {
    let world = Arc::new(MazeWorld::new(&stdlib_maze("hard"), 0.0));
    let mut rng = Rng::seed_from_u64(4);
    let acts: Vec<[f64; 2]> = (0..1 << 16)
        .map(|_| [rng.random_range(-1.0..=1.0), rng.random_range(-1.0..=1.0)])
        .collect();
    let mut group = c.benchmark_group("point_maze hard");
    const STEPS: usize = 1 << 16;
    group.throughput(Throughput::Elements(STEPS as u64));
    for (name, dynamics) in [("reject", Dynamics::Reject), ("slide", Dynamics::Slide)] {
        group.bench_function(name, |b| {
            let mut env = PointMaze::new(
                world.clone(),
                PointSettings {
                    frame: Frame::Centered,
                    noise: Noise::Scalar(1.0),
                    dynamics,
                    substeps: 10,
                    dt: 0.1,
                    start: PointRule::UniformFree,
                    goals: PointRule::UniformFree,
                    goal_threshold: 0.7,
                    max_steps: 500,
                },
            );
            let mut rng = Rng::seed_from_u64(5);
            env.reset(&mut rng);
            b.iter(|| {
                let mut reached = 0u32;
                for a in &acts {
                    let out = env.step_action(*a, &mut rng);
                    reached += out.events.0 & 1;
                    if out.truncated {
                        env.reset(&mut rng);
                    }
                }
                black_box(reached)
            })
        });
    }
    group.finish();
}

fn road(c: &mut Criterion) {
    let text = "road city = grid(5, 5)\nenv e = road_env(city)\n";
    let spec = check_source("bench.reach", text, &MemoryLoader::new())
        .spec
        .expect("grid road checks");
    let world = Arc::new(RoadWorld::new(spec.roads.values().next().expect("one road")).expect("road builds"));
    let mut rng = Rng::seed_from_u64(6);
    let acts: Vec<usize> = (0..1 << 16).map(|_| rng.random_range(0..5)).collect();
    let mut group = c.benchmark_group("road_env grid 5x5");
    const STEPS: usize = 1 << 20;
    group.throughput(Throughput::Elements(STEPS as u64));
    for (name, observation) in [
        ("single env", None),
        ("with one_hot observe", Some(RoadObservation::OneHot)),
    ] {
        group.bench_function(name, |b| {
            let settings = RoadSettings {
                targets: TargetRule::Random { p: 0.1, at_least: 1 },
                lights: LightRule::Random {
                    p: 0.6,
                    green: 10,
                    red: 10,
                },
                start: StartRule::RandomFree,
                observation: observation.unwrap_or(RoadObservation::OneHot),
                max_steps: 100,
            };
            let mut env = RoadEnv::new(world.clone(), settings).expect("settings fit");
            let mut obs = vec![0.0; env.observation_dim()];
            let mut rng = Rng::seed_from_u64(7);
            env.reset(&mut rng);
            b.iter(|| {
                let mut reached = 0u32;
                for i in 0..STEPS {
                    let out = env.step_move(acts[i & (acts.len() - 1)]);
                    reached += out.events.0 & 1;
                    if observation.is_some() {
                        env.observe(&mut obs);
                    }
                    if out.truncated || out.done {
                        env.reset(&mut rng);
                    }
                }
                black_box((reached, obs[0]))
            })
        });
    }
    group.finish();
}

fn cores(c: &mut Criterion) {
    let n = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    println!("machine: {n} cores; all benches single-threaded");
    let _ = c;
}

fn lidar(c: &mut Criterion) {
    let text = std::fs::read_to_string("experiments/turtle.reach").expect("experiments/turtle.reach");
    let spec = check_source("turtle.reach", &text, &MemoryLoader::new())
        .spec
        .expect("turtle.reach checks");
    let mut env = reach::build::env(&spec, "turtle", &mut reach::build::Worlds::default()).expect("turtle builds");
    let acts = actions(1 << 12, 8);
    let mut obs = vec![0.0; env.observation_dim()];
    let mut group = c.benchmark_group("lidar_nav stage 360 beams");
    group.sample_size(10);
    const STEPS: usize = 1 << 12;
    group.throughput(Throughput::Elements(STEPS as u64));
    group.bench_function("single env", |b| {
        let mut rng = Rng::seed_from_u64(9);
        env.reset(&mut rng);
        b.iter(|| {
            let mut ends = 0u32;
            for i in 0..STEPS {
                let out = env.step(reach::env::Action::Discrete(acts[i & (acts.len() - 1)]), &mut rng);
                env.observe(&mut obs);
                if out.truncated || out.events.0 & 0b11 != 0 {
                    ends += 1;
                    env.reset(&mut rng);
                }
            }
            black_box((ends, obs[0]))
        })
    });
    group.finish();
}

/// `reach.make_vec(…, 64)` without Python: `embed::Batch` over the Python
/// package's test envs (`python/tests/data/envs.reach`), 64 copies on one
/// thread, random actions drawn before timing, Gymnasium's autoreset.
fn batch(c: &mut Criterion) {
    use reach::embed::{Actions, Batch, Out, Script};
    const N: usize = 64;
    const CALLS: usize = 1 << 12;
    let script = Script::check(std::path::Path::new("python/tests/data/envs.reach")).expect("envs.reach checks");
    let mut group = c.benchmark_group("make_vec 64 copies");
    group.throughput(Throughput::Elements((N * CALLS) as u64));
    for env in ["grid", "small", "point"] {
        let mut batch = Batch::open(&script, env, None, N, 0).expect("the env opens");
        let (o, g) = (batch.model().observation_dim(), batch.model().goal_dim());
        let (mut obs, mut ach, mut des) = (vec![0.0; N * o], vec![0.0; N * g], vec![0.0; N * g]);
        let (mut rew, mut term, mut trunc, mut ev) = (vec![0.0; N], vec![false; N], vec![false; N], vec![0u32; N]);
        let mut rng = Rng::seed_from_u64(11);
        let discrete: Vec<i64> = (0..N * CALLS).map(|_| rng.random_range(0..4)).collect();
        let continuous: Vec<f64> = (0..N * CALLS * 2).map(|_| rng.random_range(-1.0..1.0)).collect();
        let fast = if batch.is_grid_fast_path() {
            " (grid table path)"
        } else {
            ""
        };
        group.bench_function(format!("{env}{fast}"), |b| {
            b.iter(|| {
                for k in 0..CALLS {
                    let mut out = Out {
                        observation: &mut obs,
                        achieved: &mut ach,
                        desired: &mut des,
                        reward: &mut rew,
                        terminated: &mut term,
                        truncated: &mut trunc,
                        events: &mut ev,
                    };
                    let actions = if env == "point" {
                        Actions::Continuous(&continuous[k * N * 2..(k + 1) * N * 2])
                    } else {
                        Actions::Discrete(&discrete[k * N..(k + 1) * N])
                    };
                    batch.step(actions, &mut out).expect("in the space");
                }
                black_box(rew[0])
            })
        });
    }
    group.finish();
}

criterion_group!(benches, cores, grid, point, road, lidar, batch);
criterion_main!(benches);
