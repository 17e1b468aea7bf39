//! Front-end speed: parsing, and parsing plus checking, of a generated script
//! of 10,000 lines that looks like `experiments/*.reach` written out at length
//! (block and thin-wall mazes, grid and point environments, arenas, roads,
//! rewards with formulas, DQN/SAC agents with RGL planners, experiments, and
//! `let`s with arithmetic).
//!
//! Run with `cargo bench --bench front_end`; the target is at most 100 ms for
//! one parse + check.

use std::fmt::Write as _;
use std::time::Duration;

use criterion::{black_box, criterion_group, criterion_main, Criterion, SamplingMode, Throughput};

use reach::check::{check_source, MemoryLoader};
use reach::diag::{render_human, ColorMode};
use reach::span::FileId;

/// Lines of the generated script: at least this many, and at most one
/// group of items more.
const LINES: usize = 10_000;

/// A block maze of `w` x `h` tiles: walls around, a wall across the middle
/// with a door, `S` top left and `G` bottom right; different per `i`.
fn block_map(out: &mut String, i: usize, w: usize, h: usize) {
    let door = 1 + i % (w - 2);
    let cross = h / 2;
    out.push_str("  map: \"\"\"\n");
    for y in 0..h {
        out.push_str("    ");
        for x in 0..w {
            let wall = x == 0 || y == 0 || x == w - 1 || y == h - 1 || (y == cross && x != door);
            let c = if wall {
                '#'
            } else if (x, y) == (1, 1) {
                'S'
            } else if (x, y) == (w - 2, h - 2) {
                'G'
            } else if (x * 7 + y * 3 + i) % 23 == 0 && y != cross - 1 && y != cross + 1 {
                '#'
            } else {
                '.'
            };
            out.push(c);
        }
        out.push('\n');
    }
    out.push_str("  \"\"\"\n");
}

/// A thin-wall maze of `w` x `h` cells with one inner wall segment row.
fn thin_map(out: &mut String, i: usize, w: usize, h: usize) {
    let gap = i % w;
    out.push_str("  thin: \"\"\"\n");
    for y in 0..=h {
        // Corner row.
        out.push_str("    ");
        for x in 0..w {
            let inner = y == h / 2 && x != gap;
            let wall = y == 0 || y == h || inner;
            out.push_str(if wall { "+--" } else { "+  " });
        }
        out.push_str("+\n");
        if y == h {
            break;
        }
        // Cell row.
        out.push_str("    ");
        for x in 0..w {
            out.push_str(if x == 0 { "|  " } else { "   " });
        }
        out.push_str("|\n");
    }
    out.push_str("  \"\"\"\n");
}

/// One group of items, numbered `i`: each kind of item the language has, with
/// references between them the way experiment files have them.
fn group(out: &mut String, i: usize) {
    let w = 14 + i % 9;
    let h = 10 + i % 7;
    let _ = writeln!(out, "/// Hyper-parameters of group {i}.");
    let _ = writeln!(out, "let eta_{i} = 0.05 + 0.01 * {}", i % 5);
    let _ = writeln!(out, "let budget_{i} = 10_000 * (2 + {}) - 500", i % 7);
    let _ = writeln!(out, "let lr_{i} = 1e-3 / (1 + {} % 3)", i);
    let _ = writeln!(out);

    let _ = writeln!(out, "/// A {w} x {h} block maze with a door in its middle wall.");
    let _ = writeln!(out, "maze rooms_{i} {{");
    block_map(out, i, w, h);
    let _ = writeln!(out, "}}\n");

    if i % 2 == 0 {
        let _ = writeln!(out, "/// Thin walls between cells.");
        let _ = writeln!(out, "maze thin_{i} {{");
        thin_map(out, i, 6 + i % 4, 4 + i % 3);
        let _ = writeln!(out, "  start: (0, 0)");
        let _ = writeln!(out, "}}\n");
    } else {
        let _ = writeln!(out, "/// Walls by their end points.");
        let _ = writeln!(out, "maze thin_{i} {{");
        let _ = writeln!(out, "  size: (12, 12)");
        let _ = writeln!(out, "  wall (0, 6) -> (5, 6)");
        let _ = writeln!(out, "  wall (7, 6) -> (12, 6)");
        let _ = writeln!(out, "  wall (6, 0) -> (6, {})", 3 + i % 3);
        let _ = writeln!(out, "  start: (0, 0)");
        let _ = writeln!(out, "}}\n");
    }

    let _ = writeln!(out, "/// Grid-maze dynamics on rooms_{i}.");
    let _ = writeln!(out, "env grid_{i} = grid_maze(rooms_{i}) {{");
    let _ = writeln!(out, "  actions: nsew");
    let _ = writeln!(out, "  start: from_map");
    let _ = writeln!(out, "  goals: uniform_free");
    let _ = writeln!(out, "  max_steps: 100 + {} * 10", i % 4);
    let _ = writeln!(out, "}}\n");

    let _ = writeln!(out, "env thin_grid_{i} = grid_maze(thin_{i}) {{");
    let _ = writeln!(out, "  start: from_map");
    let _ = writeln!(out, "  goals: uniform_free");
    let _ = writeln!(out, "  max_steps: 100");
    let _ = writeln!(out, "}}\n");

    let _ = writeln!(out, "/// Point-mass dynamics on the same maze.");
    let _ = writeln!(out, "env point_{i} = point_maze(rooms_{i}) {{");
    let _ = writeln!(out, "  action_noise: gaussian(1.0)");
    let _ = writeln!(out, "  noise: scalar");
    let _ = writeln!(out, "  dynamics: reject");
    let _ = writeln!(out, "  start: uniform_free");
    let _ = writeln!(out, "  goals: uniform_free");
    let _ = writeln!(out, "  goal_threshold: 0.7");
    let _ = writeln!(out, "  max_steps: 500");
    let _ = writeln!(out, "}}\n");

    let _ = writeln!(out, "env field_{i} = playground({}, {}) {{", 2 * w, 2 * h);
    let _ = writeln!(out, "  motion: grid");
    let _ = writeln!(out, "  max_steps: 70");
    let _ = writeln!(out, "}}\n");

    let _ = writeln!(out, "/// Sparse reward with a small distance shaping.");
    let _ = writeln!(out, "rewards shaped_{i} {{");
    let _ = writeln!(out, "  each step:");
    let _ = writeln!(
        out,
        "    (if delta(goal_distance) <= 0 then -1 else -1 + 0.5 * delta(goal_distance) / (1 + {}))",
        i % 3
    );
    let _ = writeln!(out, "  on reach goal: 0, end");
    let _ = writeln!(out, "  on hit wall: -0.1 * (1 + {}), end with p 0.{}", i % 2, 1 + i % 9);
    let _ = writeln!(out, "}}\n");

    let _ = writeln!(out, "/// RGL on DQN+HER, pretrained in the open field.");
    let _ = writeln!(out, "agent rgl_{i} {{");
    let _ = writeln!(
        out,
        "  policy: dqn(hidden: [64, 64], lr: lr_{i}, gamma: 0.95, tau: 1e-3,"
    );
    let _ = writeln!(out, "              buffer: 100_000, batch: 100, her: future(4))");
    let _ = writeln!(out, "  pretrain: {} episodes in field_{i}", 100 + i % 50);
    let _ = writeln!(out, "  freeze: true");
    let _ = writeln!(
        out,
        "  planner: rgl(eta_node: eta_{i}, eta_edge: 2 * eta_{i}, eta_reach: 1.0,"
    );
    let _ = writeln!(
        out,
        "               reach_steps: 50, explore_steps: 90, explore_range: 2)"
    );
    let _ = writeln!(out, "}}\n");

    let _ = writeln!(out, "agent sgm_{i} {{");
    let _ = writeln!(
        out,
        "  policy: c51(atoms: 20, hidden: [64, 64], lr: 1e-3, gamma: 0.95, tau: 1e-3,"
    );
    let _ = writeln!(out, "              buffer: 100_000, batch: 100, her: future(4))");
    let _ = writeln!(out, "  pretrain: 300 episodes in grid_{i}");
    let _ = writeln!(
        out,
        "  planner: sgm(nodes: 1400, prune: 2, max_edge: 5, reach_steps: 20)"
    );
    let _ = writeln!(out, "}}\n");

    let _ = writeln!(out, "agent sac_{i} {{");
    let _ = writeln!(
        out,
        "  policy: sac(hidden: [250, 150], actor_lr: 5e-4, critic_lr: 5e-4, alpha_critic: 0.6,"
    );
    let _ = writeln!(
        out,
        "              alpha_actor: 0.05, gamma: 0.99, tau: 5e-3, reward_scale: 15,"
    );
    let _ = writeln!(out, "              buffer: 100_000, batch: 100, her: future(4))");
    let _ = writeln!(out, "}}\n");

    let _ = writeln!(out, "/// RGL against SGM and the flat baseline.");
    let _ = writeln!(out, "experiment grid_run_{i} {{");
    let _ = writeln!(out, "  env: grid_{i}");
    let _ = writeln!(out, "  rewards: shaped_{i}");
    let _ = writeln!(out, "  agents: [rgl_{i}, sgm_{i}, dqn_her]");
    let _ = writeln!(out, "  seeds: 0..{}", 2 + i % 8);
    let _ = writeln!(out, "  budget: budget_{i} steps");
    let _ = writeln!(out, "  every 1_000 steps: evaluate accuracy(goals: 30)");
    let _ = writeln!(out, "  every 10_000 steps: snapshot graph");
    let _ = writeln!(out, "  output: \"results/grid_{i}\"");
    let _ = writeln!(out, "}}\n");

    let _ = writeln!(out, "experiment thin_run_{i} {{");
    let _ = writeln!(out, "  env: thin_grid_{i}");
    let _ = writeln!(out, "  rewards: sparse");
    let _ = writeln!(out, "  agents: [rgl_{i}, dqn_her]");
    let _ = writeln!(out, "  seeds: 0..3");
    let _ = writeln!(out, "  budget: 30_000 steps");
    let _ = writeln!(out, "  every 1_000 steps: evaluate accuracy(goals: 30)");
    let _ = writeln!(out, "  output: \"results/thin_{i}\"");
    let _ = writeln!(out, "}}\n");

    let _ = writeln!(out, "experiment point_run_{i} {{");
    let _ = writeln!(out, "  env: point_{i}");
    let _ = writeln!(out, "  rewards: sparse");
    let _ = writeln!(out, "  agents: [sac_{i}, sac_her]");
    let _ = writeln!(out, "  seeds: 0..3");
    let _ = writeln!(out, "  budget: 200_000 steps");
    let _ = writeln!(out, "  every 1_000 steps: evaluate accuracy(goals: 30)");
    let _ = writeln!(out, "  output: \"results/point_{i}\"");
    let _ = writeln!(out, "  publish: \"reach/point_{i}\" every 1_000 steps");
    let _ = writeln!(out, "}}\n");
}

/// Items a script has once: imports, an arena with a lidar env and shaping,
/// and a road network.
const PRELUDE: &str = r#"// A generated benchmark script in the style of experiments/*.reach.

use std::agents::{dqn_her, sac_her, turtle_ppo, ppo_agent, random_agent}
use std::rewards::{sparse, traffic_rules, turtle_shaping}

arena stage {
  size: (12.5, 8.0)
  box (4.0, 2.0) size (1.0, 3.0)
  wall (8.0, 0.0) -> (8.0, 5.0)
  robot: diff_drive(wheel_speed: 0.4, radius: 0.105)
  lidar: beams(360, range: 0.12..3.5)
  goals: uniform_free(clearance: 0.3)
  start: (1.0, 1.0)
}

env turtle = lidar_nav(stage) {
  max_steps: 500
  actions: [stop, cw, ccw, forward]
  goal_threshold: 0.2
  collision_distance: 0.13
}

rewards heading {
  each step:
    (if delta(goal_distance) <= 0 or delta(goal_distance) > 0.5 then -10
     else 200 * delta(goal_distance) * (1 - 4 * abs(0.5 - frac(0.5 * (goal_heading + pi) % (2 * pi) / pi))))
  on collide: -200, end
  on reach goal: +200, end
}

experiment turtle_run {
  env: turtle
  rewards: heading
  agents: [turtle_ppo, random_agent]
  seeds: 0..3
  budget: 300_000 steps
  every 25_000 steps: evaluate goal_rate(episodes: 20)
  output: "results/turtle"
}

road city = grid(5, 5) {
  targets: random(p: 0.1, at_least: 1)
  lights: random(p: 0.6, green: 10, red: 10)
  start: random_free
}

env traffic = road_env(city) {
  observation: one_hot
  max_steps: 100
}

experiment road_run {
  env: traffic
  rewards: traffic_rules
  agents: [ppo_agent, random_agent]
  seeds: 0..3
  budget: 100_000 steps
  every 10_000 steps: evaluate score(episodes: 100)
  output: "results/road"
}

"#;

/// The generated script: the prelude, then groups until `LINES` lines.
fn script() -> String {
    let mut out = String::from(PRELUDE);
    let mut i = 0;
    while out.lines().count() < LINES {
        group(&mut out, i);
        i += 1;
    }
    out
}

/// CPU time of this process (user + system), from `/proc/self/stat`.
fn process_cpu() -> Option<Duration> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name; utime and stime are the
    // 14th and 15th fields of the whole line, in clock ticks (100 per second).
    let rest = &stat[stat.rfind(')')? + 2..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks: u64 = fields.get(11)?.parse::<u64>().ok()? + fields.get(12)?.parse::<u64>().ok()?;
    Some(Duration::from_millis(ticks * 10))
}

/// Mean CPU milliseconds of `runs` calls of `f` (the parser's own thread included).
fn cpu_ms_per_run(runs: u32, f: &dyn Fn()) -> Option<f64> {
    let before = process_cpu()?;
    for _ in 0..runs {
        f();
    }
    let after = process_cpu()?;
    Some((after - before).as_secs_f64() * 1000.0 / f64::from(runs))
}

fn front_end(c: &mut Criterion) {
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    println!("front_end: {cores} cores available (std::thread::available_parallelism)");

    let text = script();
    let lines = text.lines().count();
    let loader = MemoryLoader::new();
    let checked = check_source("bench.reach", &text, &loader);
    assert!(
        checked.error_count() == 0 && checked.spec.is_some(),
        "the generated script does not check:\n{}",
        render_human(&checked.sources, &checked.diagnostics, ColorMode::Never)
    );
    let spec = checked.spec.as_ref().expect("checked above");
    println!(
        "front_end: script of {lines} lines, {} bytes, {} warnings; spec with {} mazes, {} envs, {} agents, {} experiments",
        text.len(),
        checked.diagnostics.len(),
        spec.mazes.len(),
        spec.envs.len(),
        spec.agents.len(),
        spec.experiments.len()
    );

    // On a shared machine wall time depends on the load; CPU time much less.
    let parse = || drop(reach::syntax::parse(FileId(0), &text));
    let parse_and_check = || drop(check_source("bench.reach", &text, &loader));
    let runs: [(&str, &dyn Fn()); 2] = [("parse", &parse), ("parse + check", &parse_and_check)];
    for (name, run) in runs {
        if let Some(ms) = cpu_ms_per_run(20, run) {
            println!("front_end: {name}: {ms:.1} ms of CPU per run (mean of 20)");
        }
    }

    let mut group = c.benchmark_group("front_end");
    group.throughput(Throughput::Bytes(text.len() as u64));
    // Tens of milliseconds per iteration: the same number of iterations in
    // every sample, rather than criterion's linear ramp.
    group.sampling_mode(SamplingMode::Flat);
    group.sample_size(50);
    group.measurement_time(Duration::from_secs(10));
    group.bench_function("parse_10k_lines", |b| {
        b.iter(|| reach::syntax::parse(FileId(0), black_box(&text)))
    });
    group.bench_function("parse_and_check_10k_lines", |b| {
        b.iter(|| check_source("bench.reach", black_box(&text), &loader))
    });
    group.finish();
}

criterion_group!(benches, front_end);
criterion_main!(benches);
