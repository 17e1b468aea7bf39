//! `grid_world` stepping speed, single thread: MiniGrid DoorKey-8x8 (layouts
//! drawn per episode by `door_key(8)`, egocentric motion), random actions
//! over the 7 (drawn before timing), reset on `done` or truncation (640
//! steps). Three observations, each read after every step: `symbolic`
//! (31 values), `egocentric_view(7)` (147) and `pixels(64, 64)` (12,288);
//! and the step alone.
//!
//! Run with `cargo bench --bench grid_world`. The issue quotes MiniGrid
//! DoorKey-8x8 at about 7 k steps/s on this machine kind (not re-measured here).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use rand::{Rng as _, SeedableRng};

use reach::env::grid_world::generators::Generator;
use reach::env::grid_world::{GridWorld, Motion, Observation, Source};
use reach::env::{GoalEnv, Rng};

fn actions(n: usize, seed: u64) -> Vec<usize> {
    let mut rng = Rng::seed_from_u64(seed);
    (0..n).map(|_| rng.random_range(0..7)).collect()
}

fn door_key(observation: Observation) -> GridWorld {
    GridWorld::new(
        Source::Generated(Generator::DoorKey { size: 8 }),
        Motion::Egocentric,
        observation,
        None,
    )
}

fn bench(c: &mut Criterion) {
    let n = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    println!("machine: {n} cores; all benches single-threaded");
    let acts = actions(1 << 16, 1);
    let cases = [
        ("step only", Observation::Symbolic, false, 1 << 20),
        ("symbolic", Observation::Symbolic, true, 1 << 20),
        ("egocentric_view(7)", Observation::Egocentric { size: 7 }, true, 1 << 18),
        (
            "pixels(64, 64)",
            Observation::Pixels { width: 64, height: 64 },
            true,
            1 << 12,
        ),
    ];
    let mut group = c.benchmark_group("grid_world door_key(8)");
    for (name, observation, observe, steps) in cases {
        group.throughput(Throughput::Elements(steps as u64));
        group.bench_function(name, |b| {
            let mut env = door_key(observation);
            let mut obs = vec![0.0; env.observation_dim()];
            let mut rng = Rng::seed_from_u64(2);
            env.reset(&mut rng);
            b.iter(|| {
                let mut events = 0u32;
                for i in 0..steps {
                    let out = env.step_action(acts[i & (acts.len() - 1)]);
                    events ^= out.events.0;
                    if observe {
                        env.observe(&mut obs);
                    }
                    if out.done || out.truncated {
                        env.reset(&mut rng);
                    }
                }
                black_box((events, obs[0]))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
