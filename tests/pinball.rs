//! Pinball (issue 18, item 5): `std::tables` against RLPy's configuration
//! files (`tests/data/pinball/*.cfg`), reach's `pinball` env against a
//! hand port of the reference step (`tests/data/pinball/reference.py`, run
//! with the system python3 and its standard library), and the ball never
//! ending a step inside a polygon.

use std::path::{Path, PathBuf};
use std::process::Command;

use rand::{Rng as _, SeedableRng};

use reach::build::{self, Worlds};
use reach::check::{check_source, MemoryLoader};
use reach::diag::{render_human, ColorMode};
use reach::env::{pinball_event, Action, GoalEnv, Rng};
use reach::spec::{Point, Spec, Table};
use reach::world::PinballWorld;

const TABLES: [&str; 3] = ["pinball_simple_single", "pinball_hard_single", "pinball_box"];

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/pinball")
        .join(name)
}

fn spec_of(text: &str) -> Spec {
    let checked = check_source("pinball.reach", text, &MemoryLoader::new());
    match checked.spec {
        Some(spec) => spec,
        None => panic!(
            "does not check:\n{}",
            render_human(&checked.sources, &checked.diagnostics, ColorMode::Never)
        ),
    }
}

fn env_of(spec: &Spec, id: &str) -> Box<dyn GoalEnv + Send> {
    match build::env(spec, id, &mut Worlds::default()) {
        Ok(env) => env,
        Err(e) => panic!("{id}: {e}"),
    }
}

/// A configuration file as the reference reads it.
fn read_cfg(path: &Path) -> Table {
    let text = std::fs::read_to_string(path).expect("a shipped cfg");
    let mut table = Table {
        doc: None,
        ball: 0.01,
        target: Point { x: 0.0, y: 0.0 },
        target_radius: 0.01,
        starts: Vec::new(),
        polygons: Vec::new(),
    };
    let points = |xs: &[f64]| -> Vec<Point> { xs.chunks(2).map(|c| Point { x: c[0], y: c[1] }).collect() };
    for line in text.lines() {
        let tokens: Vec<&str> = line.split_whitespace().collect();
        let Some((head, rest)) = tokens.split_first() else {
            continue;
        };
        let xs: Vec<f64> = rest.iter().map(|t| t.parse().expect("a number")).collect();
        match *head {
            "ball" => table.ball = xs[0],
            "target" => {
                table.target = Point { x: xs[0], y: xs[1] };
                table.target_radius = xs[2];
            }
            "start" => table.starts = points(&xs),
            "polygon" => table.polygons.push(points(&xs)),
            other => panic!("unknown cfg line `{other}`"),
        }
    }
    table
}

#[test]
fn the_stdlib_tables_are_the_shipped_configurations() {
    let uses = TABLES.join(", ");
    let spec = spec_of(&format!("use std::tables::{{{uses}}}\n"));
    for name in TABLES {
        let cfg = read_cfg(&data(&format!("{name}.cfg")));
        let ours = spec
            .tables
            .get(&format!("std::tables::{name}"))
            .expect("a stdlib table");
        assert!(ours.doc.is_some(), "{name} is documented");
        let ours = Table {
            doc: None,
            ..ours.clone()
        };
        // exact: the same decimal text parses to the same doubles
        assert_eq!(ours, cfg, "{name}");
    }
    let hard = &spec.tables["std::tables::pinball_hard_single"];
    assert_eq!((hard.polygons.len(), hard.ball, hard.target_radius), (18, 0.015, 0.04));
}

/// 1,000 action sequences of 100 steps: runs of one action of 1 to 20
/// steps, from a fixed seed, so the ball travels and hits polygons.
fn sequences() -> Vec<Vec<usize>> {
    let mut rng = Rng::seed_from_u64(18);
    (0..1000)
        .map(|_| {
            let mut seq = Vec::with_capacity(100);
            while seq.len() < 100 {
                let a = rng.random_range(0..5);
                let run = rng.random_range(1..=20);
                seq.extend(std::iter::repeat_n(a, run.min(100 - seq.len())));
            }
            seq
        })
        .collect()
}

#[test]
fn trajectories_match_the_reference_step_on_the_hard_table() {
    let seqs = sequences();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("pinball");
    std::fs::create_dir_all(&dir).expect("scratch directory");
    let actions = dir.join("actions.txt");
    let text: String = seqs
        .iter()
        .map(|s| s.iter().map(|a| a.to_string()).collect::<Vec<_>>().join(" ") + "\n")
        .collect();
    std::fs::write(&actions, text).expect("actions written");
    let out = Command::new("python3")
        .arg(data("reference.py"))
        .arg(data("pinball_hard_single.cfg"))
        .arg(&actions)
        .output()
        .expect("python3 runs (CI has it)");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let reference = String::from_utf8(out.stdout).expect("utf-8");
    let mut blocks: Vec<Vec<[f64; 4]>> = vec![Vec::new()];
    for line in reference.lines() {
        if line == "end" {
            blocks.push(Vec::new());
            continue;
        }
        let state: Vec<f64> = line.split(' ').map(hex_float).collect();
        blocks
            .last_mut()
            .expect("a block")
            .push([state[0], state[1], state[2], state[3]]);
    }
    blocks.pop();
    assert_eq!(blocks.len(), seqs.len());

    let spec = spec_of("use std::tables::{pinball_hard_single}\nenv e = pinball(pinball_hard_single, noise: 0)\n");
    let mut env = env_of(&spec, "e");
    let mut rng = Rng::seed_from_u64(0);
    let (mut worst, mut steps, mut reached, mut bounces) = (0.0f64, 0usize, 0usize, 0usize);
    let mut obs = [0.0; 4];
    for (k, (seq, expected)) in seqs.iter().zip(&blocks).enumerate() {
        env.reset(&mut rng);
        let mut ours = Vec::new();
        for &a in seq {
            let out = env.step(Action::Discrete(a), &mut rng);
            env.observe(&mut obs);
            ours.push(obs);
            bounces += usize::from(out.events.has(pinball_event::BOUNCE));
            if out.events.has(pinball_event::REACH_GOAL) {
                reached += 1;
                break;
            }
        }
        assert_eq!(
            ours.len(),
            expected.len(),
            "sequence {k}: the episode ends at the same step"
        );
        for (t, (a, b)) in ours.iter().zip(expected).enumerate() {
            for i in 0..4 {
                let d = (a[i] - b[i]).abs();
                assert!(
                    d <= 1e-9,
                    "sequence {k}, step {t}, entry {i}: reach {} vs reference {}",
                    a[i],
                    b[i]
                );
                worst = worst.max(d);
            }
        }
        steps += ours.len();
    }
    // the sequences exercise the collisions, not only free flight
    assert!(bounces > 10_000, "{bounces} bouncing steps");
    assert!(steps > 90_000, "{steps} steps compared");
    eprintln!("{steps} steps, {bounces} with a bounce, {reached} reached the target; largest difference {worst:e}");
}

/// `0x1.8p-1` and friends, as Python's `float.hex` writes them.
fn hex_float(s: &str) -> f64 {
    let (neg, s) = match s.strip_prefix('-') {
        Some(rest) => (true, rest),
        None => (false, s),
    };
    if s == "inf" {
        return if neg { f64::NEG_INFINITY } else { f64::INFINITY };
    }
    let s = s.strip_prefix("0x").expect("a hex float");
    let (mantissa, exp) = s.split_once('p').expect("an exponent");
    let (int, frac) = mantissa.split_once('.').unwrap_or((mantissa, ""));
    let mut bits = u64::from_str_radix(int, 16).expect("hex digits");
    for c in frac.chars() {
        bits = (bits << 4) | u64::from(c.to_digit(16).expect("a hex digit"));
    }
    let exp: i32 = exp.parse().expect("an exponent");
    let value = bits as f64 * 2f64.powi(exp - 4 * frac.len() as i32);
    if neg {
        -value
    } else {
        value
    }
}

/// 10^6 noisy random steps on each stdlib table (episodes of 1,000 steps
/// from the table's start, actions uniform, RLPy's noise 0.1): no step ends
/// with the ball's centre inside a polygon. In the debug test build this
/// takes about a second per table.
#[test]
fn the_ball_never_ends_a_step_inside_a_polygon() {
    let uses = TABLES.join(", ");
    let mut text = format!("use std::tables::{{{uses}}}\n");
    for (k, name) in TABLES.iter().enumerate() {
        text.push_str(&format!("env e{k} = pinball({name}, max_steps: 1000)\n"));
    }
    let spec = spec_of(&text);
    for (k, name) in TABLES.iter().enumerate() {
        let world = PinballWorld::new(&spec.tables[&format!("std::tables::{name}")]).expect("a table");
        let mut env = env_of(&spec, &format!("e{k}"));
        let mut rng = Rng::seed_from_u64(k as u64);
        let mut obs = [0.0; 4];
        let mut seen = [false; 2];
        env.reset(&mut rng);
        for step in 0..1_000_000u32 {
            let out = env.step(Action::Discrete(rng.random_range(0..5)), &mut rng);
            env.observe(&mut obs);
            assert!(
                !world.inside([obs[0], obs[1]], 0.0),
                "{name}, step {step}: the ball ends at ({}, {}) inside a polygon",
                obs[0],
                obs[1]
            );
            assert!((0.0..=1.0).contains(&obs[0]) && (0.0..=1.0).contains(&obs[1]));
            seen[0] |= out.events.has(pinball_event::BOUNCE);
            if out.truncated || out.events.has(pinball_event::REACH_GOAL) {
                seen[1] |= out.events.has(pinball_event::REACH_GOAL);
                env.reset(&mut rng);
            }
        }
        assert!(seen[0], "{name}: the ball bounced");
    }
}

/// A goal-conditioned agent on pixels (issue 18, items 3 and 5): DQN with
/// hindsight relabelling on 16 × 16 images of the table, its goals images
/// of the ball at the target, from a `.reach` script through `reach run`.
/// The start lies near the target, so episodes reach it; reaching is the
/// position disc's test, whatever the goal looks like to the agent.
const PIXEL_RUN: &str = r#"
table near {
  ball: 0.03
  target: (0.5, 0.5, 0.12)
  start: [(0.3, 0.5)]
  polygon [(0.0, 0.0), (0.0, 0.05), (1.0, 0.05), (1.0, 0.0)]
  polygon [(0.0, 1.0), (0.0, 0.95), (1.0, 0.95), (1.0, 1.0)]
  polygon [(0.7, 0.2), (0.9, 0.2), (0.8, 0.4)]
}

env seen = pinball(near, observation: pixels(16, 16), goal: pixels, noise: 0.1, max_steps: 60)

agent looker {
  policy: dqn(hidden: [32], buffer: 2_000, batch: 32, epsilon_delay: 200, epsilon_period: 1_000,
              her: future(4), input: concat)
}

experiment pictures {
  env: seen
  agents: [looker]
  budget: 1_500 steps
  every 500 steps: evaluate goal_rate(episodes: 5)
  output: "out"
}
"#;

fn pixel_run(name: &str) -> (String, String) {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("pinball-pixels-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch directory");
    std::fs::write(dir.join("pixels.reach"), PIXEL_RUN).expect("script written");
    let out = Command::new(env!("CARGO_BIN_EXE_reach"))
        .current_dir(&dir)
        .args(["run", "pixels.reach", "-q", "--no-plots"])
        .output()
        .expect("reach runs");
    assert!(
        out.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let read = |f: &str| std::fs::read_to_string(dir.join("out").join(f)).expect("a table written");
    (read("metrics.csv"), read("episodes.csv"))
}

#[test]
fn a_goal_conditioned_agent_runs_on_pixel_observations_and_pixel_goals() {
    let spec = spec_of(PIXEL_RUN);
    let env = env_of(&spec, "seen");
    assert_eq!((env.observation_dim(), env.goal_dim()), (16 * 16 * 3, 16 * 16 * 3));
    let (metrics, episodes) = pixel_run("a");
    let rates: Vec<&str> = metrics.lines().filter(|l| l.contains(",goal_rate,")).collect();
    assert_eq!(rates.len(), 4, "{metrics}");
    let header: Vec<&str> = episodes.lines().next().expect("a header").split(',').collect();
    let end = header.iter().position(|c| *c == "end").expect("an `end` column");
    let ends: Vec<&str> = episodes.lines().skip(1).filter_map(|l| l.split(',').nth(end)).collect();
    let goals = ends.iter().filter(|e| **e == "goal").count();
    assert!(
        goals >= 5,
        "{goals} of {} training episodes reached the disc",
        ends.len()
    );
    assert_eq!(
        pixel_run("b"),
        (metrics, episodes),
        "the same script and seed, other bytes"
    );
}
