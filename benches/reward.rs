//! Reward-engine speed: one `RewardProgram::step` of `std::rewards`'
//! `turtle_shaping` (the heaviest formula the papers use: a condition, three
//! `delta`s, `%`, `frac`, `abs`), over a ring of signal values that takes
//! both branches; plus `traffic_rules` with a probabilistic end firing.
//!
//! Run with `cargo bench --bench reward`. Besides criterion's report it
//! prints ns per evaluation from a plain timed loop and the core count (the
//! engine is single-threaded; one program runs per env).

use std::f64::consts::PI;
use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};
use rand::SeedableRng;

use reach::check::{check_source, MemoryLoader};
use reach::env::{Events, Rng, ROAD_EVENTS, ROAD_SIGNALS};
use reach::reward::RewardProgram;
use reach::spec::Rewards;

const LIDAR_EVENTS: [&str; 3] = ["reach goal", "collide", "timeout"];
const LIDAR_SIGNALS: [&str; 5] = [
    "goal_distance",
    "goal_heading",
    "obstacle_distance",
    "obstacle_heading",
    "step",
];

fn stdlib_rewards(block: &str) -> Rewards {
    let (file, text) = reach::stdlib::module("std::rewards").expect("std::rewards is embedded");
    let checked = check_source(file, text, &MemoryLoader::new());
    let mut spec = checked.spec.expect("the stdlib checks");
    spec.rewards.remove(block).expect("the block exists")
}

/// Signal rows for successive steps: the distance shrinks by 0.1 on most
/// steps (shaped branch), grows on every fifth (the -10 branch); the heading
/// sweeps the circle.
fn turtle_rows() -> Vec<[f64; 5]> {
    (0..1024)
        .map(|i| {
            let t = f64::from(i);
            let distance = 50.0 - 0.1 * t + if i % 5 == 0 { 0.3 } else { 0.0 };
            let heading = (t * 0.37).sin() * PI;
            [distance, heading, 1.0, 0.5, t]
        })
        .collect()
}

fn turtle_program() -> RewardProgram {
    RewardProgram::compile(&stdlib_rewards("turtle_shaping"), &LIDAR_EVENTS, &LIDAR_SIGNALS)
        .expect("turtle_shaping compiles for lidar_nav")
}

/// The same reward written directly in Rust, as a yardstick for the
/// interpreter: returns ns per evaluation over `n` steps.
fn ns_per_direct(rows: &[[f64; 5]], n: usize) -> f64 {
    let heading_factor = |theta: f64| {
        let x = (0.5 * (theta + PI)).rem_euclid(2.0 * PI) / PI;
        1.0 - 4.0 * (0.5 - (x - x.floor())).abs()
    };
    let mut previous = rows[0][0];
    let start = Instant::now();
    let mut sum = 0.0;
    for i in 0..n {
        let row = black_box(&rows[i % rows.len()]);
        let progress = previous - row[0];
        sum += if progress <= 0.0 || progress > 0.5 {
            -10.0
        } else {
            200.0 * progress * heading_factor(row[1])
        };
        previous = row[0];
    }
    let elapsed = start.elapsed();
    black_box(sum);
    elapsed.as_secs_f64() * 1e9 / n as f64
}

/// ns per `step`, timed over `n` steps in a plain loop.
fn ns_per_step(program: &mut RewardProgram, rows: &[[f64; 5]], n: usize) -> f64 {
    let mut rng = Rng::seed_from_u64(0);
    program.begin_episode(&rows[0]);
    let start = Instant::now();
    let mut sum = 0.0;
    for i in 0..n {
        let row = &rows[i % rows.len()];
        sum += program.step(black_box(Events::NONE), black_box(row), &mut rng).reward;
    }
    let elapsed = start.elapsed();
    black_box(sum);
    elapsed.as_secs_f64() * 1e9 / n as f64
}

fn bench(c: &mut Criterion) {
    let rows = turtle_rows();
    let mut program = turtle_program();
    let mut rng = Rng::seed_from_u64(0);
    program.begin_episode(&rows[0]);
    let mut i = 0usize;
    c.bench_function("turtle_shaping step", |b| {
        b.iter(|| {
            i = (i + 1) % rows.len();
            program.step(black_box(Events::NONE), black_box(&rows[i]), &mut rng)
        })
    });

    let mut traffic = RewardProgram::compile(&stdlib_rewards("traffic_rules"), &ROAD_EVENTS, &ROAD_SIGNALS)
        .expect("traffic_rules compiles for road_env");
    let signals = [3.0, 4.0, 0.0];
    traffic.begin_episode(&signals);
    // u_turn and run_red(left): two rules fire, two draws.
    let events = Events::NONE.with(4).with(6);
    c.bench_function("traffic_rules step, two probabilistic ends", |b| {
        b.iter(|| traffic.step(black_box(events), black_box(&signals), &mut rng))
    });

    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut program = turtle_program();
    ns_per_step(&mut program, &rows, 1_000_000); // warm up
    let ns = ns_per_step(&mut program, &rows, 20_000_000);
    let direct = ns_per_direct(&rows, 20_000_000);
    println!(
        "turtle_shaping: {ns:.1} ns per evaluation (RewardProgram::step, {} ops; the formula as plain Rust: \
         {direct:.1} ns), {cores} cores",
        program.op_count()
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
