//! `grid_world` stepping speed, single thread: MiniGrid DoorKey-8x8 (layouts
//! drawn per episode by `door_key(8)`, egocentric motion), random actions
//! over the 7 (drawn before timing), reset on `done` or truncation (640
//! steps). Three observations, each read after every step: `symbolic`
//! (31 values), `egocentric_view(7)` (147) and `pixels(64, 64)` (12,288);
//! and the step alone.
//!
//! What is measured: the env keeps its observation current as it steps
//! (`observe::Cache`: a step redraws only what it changed — a moving
//! agent's symbolic entries, the egocentric view when the agent moved,
//! turned or changed a tile, the pixel tiles changed plus the agent's old
//! and new tile), so each step's figure is the step, that upkeep, and
//! `observe` copying the whole observation into the bench's buffer. The
//! "step only" case keeps the symbolic observation current too.
//!
//! Then, when `target/minigrid-venv` holds MiniGrid 3.3
//! (`python3 -m venv target/minigrid-venv && target/minigrid-venv/bin/pip
//! install 'minigrid==3.3.*'`), MiniGrid-DoorKey-8x8-v0 itself on the same
//! protocol (`benches/anchors/bench_minigrid.py`, its 7 × 7 × 3 image read
//! every step, median of 5 runs of 20,000 steps) beside reach's
//! egocentric stepping timed the same way; without the venv it says it
//! skipped and how to install it.
//!
//! Run with `cargo bench --bench grid_world`. In a quiet sitting (every
//! other process stopped, 2026-12-24, `benches/side_by_side.txt` sitting F),
//! criterion medians: step only 34.5 M steps/s, symbolic 31.3 M,
//! egocentric_view(7) 7.7 M, pixels(64, 64) 559 k; MiniGrid in the same run
//! 6.6 k steps/s, reach's egocentric loop beside it 7.5 M (1,129×). On the
//! same 2 cores shared with other builds (load 7–9), before → after keeping
//! the observation current: step only 39.1 M → 13.7–15.9 M (the step now
//! keeps the observation current), symbolic 4.4 M → 11.9–13.5 M,
//! egocentric 2.1 M → 3.0–3.2 M, pixels 17 k → 206–330 k.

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

/// MiniGrid itself on the same protocol, when `target/minigrid-venv` holds
/// it (`benches/anchors/bench_minigrid.py`), beside reach's egocentric
/// stepping timed the same way (median of 5 runs) for the ratio.
fn minigrid(_: &mut Criterion) {
    let args: Vec<String> = std::env::args().collect();
    if args.iter().any(|a| a == "--list" || a == "--test") {
        return;
    }
    // A filter (`cargo bench --bench grid_world pixels`) that does not name MiniGrid skips it.
    const VALUED: [&str; 14] = [
        "--warm-up-time",
        "--measurement-time",
        "--sample-size",
        "--save-baseline",
        "--baseline",
        "--load-baseline",
        "--output-format",
        "--color",
        "--plotting-backend",
        "--nresamples",
        "--noise-threshold",
        "--confidence-level",
        "--significance-level",
        "--profile-time",
    ];
    let filters: Vec<&String> = args
        .iter()
        .enumerate()
        .skip(1)
        .filter(|&(k, a)| !a.starts_with('-') && !VALUED.contains(&args[k - 1].as_str()))
        .map(|(_, a)| a)
        .collect();
    if !filters.is_empty() && !filters.iter().any(|f| "minigrid".contains(&f.to_lowercase())) {
        return;
    }
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let python = root.join("target/minigrid-venv/bin/python");
    if !python.exists() {
        println!(
            "MiniGrid DoorKey-8x8: skipped, {} is absent; install it with\n  \
             python3 -m venv target/minigrid-venv && target/minigrid-venv/bin/pip install 'minigrid==3.3.*'",
            python.display()
        );
        return;
    }
    let out = std::process::Command::new(&python)
        .arg(root.join("benches/anchors/bench_minigrid.py"))
        .output();
    let text = match &out {
        Ok(o) if o.status.success() => String::from_utf8_lossy(&o.stdout).into_owned(),
        Ok(o) => {
            println!(
                "MiniGrid DoorKey-8x8: the script failed: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            return;
        }
        Err(e) => {
            println!("MiniGrid DoorKey-8x8: could not run {}: {e}", python.display());
            return;
        }
    };
    let Some(theirs) = text
        .lines()
        .find_map(|l| l.strip_prefix("median_steps_per_s "))
        .and_then(|v| v.trim().parse::<f64>().ok())
    else {
        println!("MiniGrid DoorKey-8x8: no median in the script's output:\n{text}");
        return;
    };
    let acts = actions(1 << 16, 1);
    let mut rates = Vec::new();
    for run in 0..5 {
        let mut env = door_key(Observation::Egocentric { size: 7 });
        let mut obs = vec![0.0; env.observation_dim()];
        let mut rng = Rng::seed_from_u64(2 + run);
        env.reset(&mut rng);
        let steps = 1 << 20;
        let mut sum = 0.0;
        let t = std::time::Instant::now();
        for i in 0..steps {
            let out = env.step_action(acts[i & (acts.len() - 1)]);
            env.observe(&mut obs);
            sum += obs[0];
            if out.done || out.truncated {
                env.reset(&mut rng);
            }
        }
        rates.push(steps as f64 / t.elapsed().as_secs_f64());
        black_box(sum);
    }
    rates.sort_by(f64::total_cmp);
    let ours = rates[rates.len() / 2];
    println!(
        "MiniGrid DoorKey-8x8 (Python, its 7x7x3 image read every step): {:.0} steps/s, median of 5 runs\n\
         reach grid_world egocentric_view(7), the same protocol: {:.0} steps/s, median of 5 runs ({:.0}x)",
        theirs,
        ours,
        ours / theirs
    );
}

criterion_group!(benches, bench, minigrid);
criterion_main!(benches);
