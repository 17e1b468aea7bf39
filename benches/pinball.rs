//! `pinball` stepping speed, single thread (issue 18's goal: ≥ 2 M steps/s).
//!
//! `std::tables::pinball_hard_single` (18 polygons) with RLPy's noise 0.1:
//! uniformly random actions drawn before timing, reset on reaching the
//! target or truncation (1,000 steps), observing `(x, y, ẋ, ẏ)` every
//! step; once through the `GoalEnv` trait object the runtime uses, once
//! through `PinballEnv::step_index`. The simple and box tables are stepped
//! the same way through the trait, and the hard table once more observing a
//! 64 × 64 RGB image (`observation: pixels(64, 64)`) every step.
//!
//! Run with `cargo bench --bench pinball`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use rand::{Rng as _, SeedableRng};

use reach::check::{check_source, MemoryLoader};
use reach::env::{Action, GoalEnv, PinballEnv, PinballSettings, Rng};
use reach::spec::Spec;

fn spec() -> Spec {
    let text = "use std::tables::{pinball_hard_single, pinball_simple_single, pinball_box}\n\
                env hard = pinball(pinball_hard_single)\n\
                env simple = pinball(pinball_simple_single)\n\
                env boxed = pinball(pinball_box)\n\
                env seen = pinball(pinball_hard_single, observation: pixels(64, 64))\n";
    check_source("bench.reach", text, &MemoryLoader::new())
        .spec
        .expect("the stdlib tables check")
}

fn actions(n: usize, seed: u64) -> Vec<usize> {
    let mut rng = Rng::seed_from_u64(seed);
    (0..n).map(|_| rng.random_range(0..5)).collect()
}

const STEPS: usize = 1 << 16;

fn cores(c: &mut Criterion) {
    let n = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    println!("machine: {n} cores; all benches single-threaded");
    let _ = c;
}

fn through_the_trait(c: &mut Criterion) {
    let spec = spec();
    let acts = actions(1 << 14, 1);
    let mut group = c.benchmark_group("pinball");
    group.throughput(Throughput::Elements(STEPS as u64));
    for (id, name) in [
        ("hard", "hard (GoalEnv)"),
        ("simple", "simple (GoalEnv)"),
        ("boxed", "boxed (GoalEnv)"),
        ("seen", "hard pixels 64x64 (GoalEnv)"),
    ] {
        let mut env = reach::build::env(&spec, id, &mut reach::build::Worlds::default()).expect("builds");
        let mut obs = vec![0.0; env.observation_dim()];
        group.bench_function(name, |b| {
            let mut rng = Rng::seed_from_u64(2);
            env.reset(&mut rng);
            b.iter(|| {
                let mut ends = 0u32;
                for i in 0..STEPS {
                    let out = env.step(Action::Discrete(acts[i & (acts.len() - 1)]), &mut rng);
                    env.observe(&mut obs);
                    if out.truncated || out.events.0 & 1 != 0 {
                        ends += 1;
                        env.reset(&mut rng);
                    }
                }
                black_box((ends, obs[0]))
            })
        });
    }
    group.finish();
}

fn direct(c: &mut Criterion) {
    let spec = spec();
    let table = &spec.tables["std::tables::pinball_hard_single"];
    let world = std::sync::Arc::new(reach::world::PinballWorld::new(table).expect("a table"));
    let settings = PinballSettings {
        starts: table.starts.iter().map(|s| [s.x, s.y]).collect(),
        target: [table.target.x, table.target.y],
        target_radius: table.target_radius,
        goals: reach::env::pinball::GoalRule::Target,
        noise: 0.1,
        max_steps: 1000,
        observation: reach::env::pinball::Observation::State,
        goal: reach::env::pinball::GoalKind::Position,
    };
    let mut env = PinballEnv::new(world, settings).expect("an env");
    let acts = actions(1 << 14, 3);
    let mut group = c.benchmark_group("pinball");
    group.throughput(Throughput::Elements(STEPS as u64));
    group.bench_function("hard (step_index)", |b| {
        let mut rng = Rng::seed_from_u64(4);
        env.reset(&mut rng);
        b.iter(|| {
            let mut ends = 0u32;
            for i in 0..STEPS {
                let out = env.step_index(acts[i & (acts.len() - 1)], &mut rng);
                if out.truncated || out.events.0 & 1 != 0 {
                    ends += 1;
                    env.reset(&mut rng);
                }
            }
            black_box((ends, env.pos[0]))
        })
    });
    group.finish();
}

criterion_group!(benches, cores, through_the_trait, direct);
criterion_main!(benches);
