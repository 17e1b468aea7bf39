//! The reward engine end to end: rewards written in reach source (or taken
//! from `std::rewards`), checked by the real front end, compiled for an env
//! kind's vocabulary and stepped. Expected values are worked out by hand or
//! by a direct Rust transcription of the papers' formulas.

use std::collections::BTreeMap;
use std::f64::consts::PI;

use rand::{Rng as _, SeedableRng};

use reach::check::{check_source, MemoryLoader};
use reach::diag::{render_human, ColorMode};
use reach::env::{maze_event, Events, Rng, MAZE_EVENTS, MAZE_SIGNALS};
use reach::registry::{Family, Registry};
use reach::reward::{event_text, Outcome, RewardProgram};
use reach::spec::{self, EventSpec};

// ------------------------------------------------------------------ helpers

/// Every rewards block of a checked script.
fn checked_rewards(name: &str, text: &str) -> BTreeMap<String, spec::Rewards> {
    let checked = check_source(name, text, &MemoryLoader::new());
    match checked.spec {
        Some(spec) => spec.rewards,
        None => panic!(
            "{name} does not check:\n{}",
            render_human(&checked.sources, &checked.diagnostics, ColorMode::Never)
        ),
    }
}

fn rewards_in(text: &str, block: &str) -> spec::Rewards {
    match checked_rewards("test.reach", text).remove(block) {
        Some(r) => r,
        None => panic!("no rewards `{block}`"),
    }
}

/// A block of `std::rewards`, checked from the embedded stdlib text.
fn stdlib_rewards(block: &str) -> spec::Rewards {
    let Some((file, text)) = reach::stdlib::module("std::rewards") else {
        panic!("no std::rewards");
    };
    match checked_rewards(file, text).remove(block) {
        Some(r) => r,
        None => panic!("no std::rewards::{block}"),
    }
}

/// The event vocabulary an env kind's registry signature describes, each
/// form in canonical text.
fn vocabulary(kind: &str) -> Vec<String> {
    let Some(signature) = Registry::get().find(Family::Env, kind) else {
        panic!("no env kind {kind}");
    };
    let options = |values: &[&str]| -> Vec<Option<String>> {
        if values.is_empty() {
            vec![None]
        } else {
            values.iter().map(|v| Some(v.to_string())).collect()
        }
    };
    let mut names = Vec::new();
    for sig in &signature.events {
        for object in options(sig.objects) {
            for arg in options(sig.args) {
                for at in options(sig.at) {
                    names.push(event_text(&EventSpec {
                        name: sig.name.to_string(),
                        object: object.clone(),
                        arg: arg.clone(),
                        at,
                    }));
                }
            }
        }
    }
    names
}

fn signals_of(kind: &str) -> Vec<&'static str> {
    match Registry::get().find(Family::Env, kind) {
        Some(signature) => signature.signal_names(),
        None => panic!("no env kind {kind}"),
    }
}

fn compile_for(rewards: &spec::Rewards, kind: &str) -> RewardProgram {
    let events = vocabulary(kind);
    let events: Vec<&str> = events.iter().map(String::as_str).collect();
    match RewardProgram::compile(rewards, &events, &signals_of(kind)) {
        Ok(p) => p,
        Err(e) => panic!("{e}"),
    }
}

/// The bit of `event` in `kind`'s vocabulary.
fn bit(kind: &str, event: &str) -> Events {
    match vocabulary(kind).iter().position(|e| e == event) {
        Some(i) => Events::NONE.with(i as u32),
        None => panic!("{kind} has no event {event}"),
    }
}

fn rng(seed: u64) -> Rng {
    Rng::seed_from_u64(seed)
}

/// The signals of `lidar_nav`, the richest vocabulary, in order.
const LIDAR: [&str; 5] = [
    "goal_distance",
    "goal_heading",
    "obstacle_distance",
    "obstacle_heading",
    "step",
];

/// `formula` as the one `each step` formula of a block checked by the front
/// end, evaluated once with `lidar_nav` signals `now` after `prev`.
fn value_with(formula: &str, prev: [f64; 5], now: [f64; 5]) -> f64 {
    let rewards = rewards_in(&format!("rewards t {{\n  each step: {formula}\n}}\n"), "t");
    let mut program = match RewardProgram::compile(&rewards, &[], &LIDAR) {
        Ok(p) => p,
        Err(e) => panic!("{formula}: {e}"),
    };
    program.begin_episode(&prev);
    program.step(Events::NONE, &now, &mut rng(0)).reward
}

fn value(formula: &str) -> f64 {
    value_with(formula, [0.0; 5], [0.0; 5])
}

// ------------------------------------------------------------------ vocabulary

#[test]
fn maze_envs_name_their_events_in_canonical_text() {
    for kind in ["grid_maze", "point_maze", "playground"] {
        let mut registry = vocabulary(kind);
        registry.sort();
        let mut env: Vec<String> = MAZE_EVENTS.iter().map(|s| s.to_string()).collect();
        env.sort();
        assert_eq!(registry, env, "{kind}");
        assert_eq!(signals_of(kind), MAZE_SIGNALS, "{kind}");
    }
    assert_eq!(MAZE_EVENTS[maze_event::REACH_GOAL as usize], "reach goal");
    assert_eq!(MAZE_EVENTS[maze_event::HIT_WALL as usize], "hit wall");
    assert_eq!(MAZE_EVENTS[maze_event::TIMEOUT as usize], "timeout");
}

#[test]
fn every_stdlib_block_compiles_for_its_env_kind() {
    let kinds = [
        ("sparse", "grid_maze"),
        ("traffic_rules", "road_env"),
        ("traffic_rules_always", "road_env"),
        ("traffic_rules_same", "road_env"),
        ("traffic_rules_different", "road_env"),
        ("traffic_rules_dqn", "road_env"),
        ("turtle_shaping", "lidar_nav"),
        ("turtle_full", "lidar_nav"),
        ("robotis_dqn", "lidar_nav"),
    ];
    for (block, kind) in kinds {
        compile_for(&stdlib_rewards(block), kind);
    }
}

// ------------------------------------------------------------------ sparse

#[test]
fn sparse_is_minus_one_per_step_and_zero_with_end_at_the_goal() {
    let mut program = compile_for(&stdlib_rewards("sparse"), "grid_maze");
    let mut rng = rng(1);
    let before = rng.clone();
    let signals = [3.0, 0.0];
    program.begin_episode(&signals);
    let plain = Outcome {
        reward: -1.0,
        end: false,
    };
    assert_eq!(program.step(Events::NONE, &signals, &mut rng), plain);
    assert_eq!(program.step(bit("grid_maze", "hit wall"), &signals, &mut rng), plain);
    assert_eq!(program.step(bit("grid_maze", "timeout"), &signals, &mut rng), plain);
    let goal = Events::NONE.with(maze_event::REACH_GOAL);
    assert_eq!(
        program.step(goal, &signals, &mut rng),
        Outcome { reward: 0.0, end: true }
    );
    assert_eq!(
        program.step(goal.with(maze_event::TIMEOUT), &signals, &mut rng),
        Outcome { reward: 0.0, end: true }
    );
    // Nothing probabilistic: the run's stream is untouched.
    assert_eq!(rng, before);
}

#[test]
fn a_firing_rule_replaces_each_step_and_fired_rules_add_up() {
    let rewards = rewards_in(
        "rewards r {\n  each step: -1\n  each step: -0.5\n  on hit wall: -2\n  on timeout: 7\n}\n",
        "r",
    );
    let mut program = compile_for(&rewards, "grid_maze");
    let mut rng = rng(0);
    program.begin_episode(&[0.0, 0.0]);
    let step = |p: &mut RewardProgram, events, rng: &mut Rng| p.step(events, &[0.0, 0.0], rng).reward;
    assert_eq!(step(&mut program, Events::NONE, &mut rng), -1.5);
    assert_eq!(step(&mut program, bit("grid_maze", "reach goal"), &mut rng), -1.5);
    assert_eq!(step(&mut program, bit("grid_maze", "hit wall"), &mut rng), -2.0);
    let both = Events(bit("grid_maze", "hit wall").0 | bit("grid_maze", "timeout").0);
    assert_eq!(step(&mut program, both, &mut rng), 5.0);
}

// ------------------------------------------------------------------ probabilistic ends

fn traffic() -> RewardProgram {
    compile_for(&stdlib_rewards("traffic_rules"), "road_env")
}

const ROAD_SIGNALS: [f64; 3] = [3.0, 4.0, 0.0];

#[test]
fn traffic_rules_end_sequence_for_a_fixed_seed() {
    let mut program = traffic();
    program.begin_episode(&ROAD_SIGNALS);
    let u_turn = bit("road_env", "u_turn");
    let mut run = rng(2024);
    let ends: Vec<bool> = (0..24)
        .map(|_| {
            let outcome = program.step(u_turn, &ROAD_SIGNALS, &mut run);
            assert_eq!(outcome.reward, -2.0);
            outcome.end
        })
        .collect();
    // The same decisions, drawn by hand: one uniform per step, end below 0.8.
    let mut reference = rng(2024);
    let by_hand: Vec<bool> = (0..24).map(|_| reference.random::<f64>() < 0.8).collect();
    assert_eq!(ends, by_hand);
    // And pinned, so a change to the draw order or the RNG shows up here.
    let pinned = "TFTFTTTTTFFTTTTTTTTFTTFF";
    let got: String = ends.iter().map(|&e| if e { 'T' } else { 'F' }).collect();
    assert_eq!(got, pinned);
    assert_eq!(run, reference);
}

#[test]
fn draws_follow_source_order_only_for_fired_rules_with_p_strictly_between() {
    let mut program = traffic();
    program.begin_episode(&ROAD_SIGNALS);
    let e = |event| bit("road_env", event).0;
    // leave road (end, p 1: no draw), u_turn (p 0.8), run_red(right) (p 0.4),
    // reach target (no end): two draws, u_turn's first.
    let events = Events(e("reach target") | e("leave road") | e("u_turn") | e("run_red(right)"));
    for seed in 0..200 {
        let mut run = rng(seed);
        let outcome = program.step(events, &ROAD_SIGNALS, &mut run);
        assert_eq!(outcome.reward, 10.0 - 2.0 - 2.0 - 5.0);
        assert!(outcome.end, "leave road always ends");
        let mut reference = rng(seed);
        reference.random::<f64>();
        reference.random::<f64>();
        assert_eq!(run, reference, "exactly two draws");
    }
    // Which rule ended it: without `leave road`, the episode ends exactly when
    // u_turn's draw (first) is below 0.8 or run_red(right)'s (second) below 0.4.
    let events = Events(e("u_turn") | e("run_red(right)"));
    for seed in 0..200 {
        let mut run = rng(seed);
        let outcome = program.step(events, &ROAD_SIGNALS, &mut run);
        let mut reference = rng(seed);
        let (first, second) = (reference.random::<f64>(), reference.random::<f64>());
        assert_eq!(outcome.end, first < 0.8 || second < 0.4, "seed {seed}");
    }
    // No draw for rules that end surely, never end, or did not fire.
    for events in [
        Events::NONE,
        Events(e("reach target")),
        Events(e("leave road")),
        Events(e("stop at red") | e("timeout")),
    ] {
        let mut run = rng(5);
        program.step(events, &ROAD_SIGNALS, &mut run);
        assert_eq!(run, rng(5), "{events:?}");
    }
}

#[test]
fn end_frequency_matches_the_probability() {
    let mut program = traffic();
    program.begin_episode(&ROAD_SIGNALS);
    let mut run = rng(99);
    for (event, p) in [
        ("u_turn", 0.8),
        ("run_red(right)", 0.4),
        ("run_red(left)", 0.8),
        ("run_red(straight)", 0.9),
        ("run_red(back)", 0.95),
    ] {
        let events = bit("road_env", event);
        let n = 100_000;
        let ends = (0..n)
            .filter(|_| program.step(events, &ROAD_SIGNALS, &mut run).end)
            .count();
        let frequency = ends as f64 / n as f64;
        // within three standard deviations of a binomial frequency
        let sigma = (p * (1.0 - p) / n as f64).sqrt();
        assert!(
            (frequency - p).abs() <= 3.0 * sigma,
            "{event}: {frequency} vs {p} (3σ = {})",
            3.0 * sigma
        );
    }
}

#[test]
fn probability_zero_never_ends_and_never_draws() {
    let rewards = rewards_in("rewards r {\n  on hit wall: -1, end with p 0\n}\n", "r");
    let mut program = compile_for(&rewards, "grid_maze");
    let mut run = rng(3);
    program.begin_episode(&[0.0, 0.0]);
    for _ in 0..100 {
        assert!(!program.step(bit("grid_maze", "hit wall"), &[0.0, 0.0], &mut run).end);
    }
    assert_eq!(run, rng(3));
}

#[test]
fn same_seed_same_outcomes() {
    let events = [
        "u_turn",
        "run_red(left)",
        "run_red(straight)",
        "reach target",
        "run_red(back)",
    ];
    let outcomes = |seed| {
        let mut program = traffic();
        program.begin_episode(&ROAD_SIGNALS);
        let mut run = rng(seed);
        (0..1000)
            .map(|i| program.step(bit("road_env", events[i % events.len()]), &ROAD_SIGNALS, &mut run))
            .collect::<Vec<_>>()
    };
    assert_eq!(outcomes(11), outcomes(11));
    assert_ne!(outcomes(11), outcomes(12));
}

// ------------------------------------------------------------------ state

#[test]
fn delta_and_prev_across_steps_and_episodes() {
    let rewards = rewards_in(
        "rewards d {\n  each step: delta(goal_distance) + 100 * prev(step)\n  on hit wall: prev(goal_distance)\n}\n",
        "d",
    );
    let mut program = compile_for(&rewards, "grid_maze");
    let mut run = rng(0);
    let wall = bit("grid_maze", "hit wall");
    // grid_maze signals: goal_distance, path_distance, step
    let mut step = |p: &mut RewardProgram, events, signals: [f64; 3]| p.step(events, &signals, &mut run).reward;

    // Before any episode there is no previous value.
    assert!(step(&mut program, Events::NONE, [1.0, 0.0, 1.0]).is_nan());

    program.begin_episode(&[5.0, 0.0, 0.0]);
    assert_eq!(step(&mut program, Events::NONE, [4.0, 0.0, 1.0]), 1.0); // (5 - 4) + 100 * 0
    assert_eq!(step(&mut program, Events::NONE, [4.5, 0.0, 2.0]), 99.5); // (4 - 4.5) + 100 * 1
                                                                         // A rule fires: each step is skipped, but the state still moves on.
    assert_eq!(step(&mut program, wall, [4.5, 0.0, 3.0]), 4.5); // prev(goal_distance)
    assert_eq!(step(&mut program, Events::NONE, [2.5, 0.0, 4.0]), 302.0); // (4.5 - 2.5) + 100 * 3

    // A new episode forgets the old one.
    program.begin_episode(&[10.0, 0.0, 0.0]);
    assert_eq!(step(&mut program, Events::NONE, [7.0, 0.0, 1.0]), 3.0);
    assert_eq!(step(&mut program, wall, [7.0, 0.0, 2.0]), 7.0);

    // Missing values read as NaN; extra ones are ignored.
    program.begin_episode(&[1.0]);
    assert!(step(&mut program, Events::NONE, [1.0, 0.0, 1.0]).is_nan());
    program.begin_episode(&[1.0, 0.0, 0.0, 99.0]);
    assert_eq!(
        program.step(Events::NONE, &[0.5, 0.0, 1.0, 98.0], &mut rng(0)).reward,
        0.5
    );
}

#[test]
fn clones_keep_separate_state() {
    let rewards = rewards_in("rewards d {\n  each step: delta(goal_distance)\n}\n", "d");
    let mut a = compile_for(&rewards, "grid_maze");
    let mut b = a.clone();
    a.begin_episode(&[10.0, 0.0]);
    b.begin_episode(&[20.0, 0.0]);
    assert_eq!(a.step(Events::NONE, &[9.0, 1.0], &mut rng(0)).reward, 1.0);
    assert_eq!(b.step(Events::NONE, &[9.0, 1.0], &mut rng(0)).reward, 11.0);
}

// ------------------------------------------------------------------ TurtleBot shaping

/// REFERENCE.md §4: f(θ) = 1 − 4|0.5 − frac(((0.5·(θ+π)) mod 2π)/π)|, with
/// Python's `%` (the Euclidean remainder for the positive 2π).
fn heading_factor(theta: f64) -> f64 {
    let wrapped = (0.5 * (theta + PI)).rem_euclid(2.0 * PI);
    let x = wrapped / PI;
    1.0 - 4.0 * (0.5 - (x - x.floor())).abs()
}

/// Paper 003's goal term, transcribed: −10 without progress or with a jump
/// of more than 0.5, else 200 · progress · f(heading).
fn goal_term(previous_distance: f64, distance: f64, heading: f64) -> f64 {
    let progress = previous_distance - distance;
    if progress <= 0.0 || progress > 0.5 {
        -10.0
    } else {
        200.0 * progress * heading_factor(heading)
    }
}

/// The obstacle term of `turtle_full`.
fn obstacle_term(previous_distance: f64, distance: f64, heading: f64) -> f64 {
    let approach = previous_distance - distance;
    if approach <= 0.0 {
        5.0
    } else {
        -400.0 * approach * heading_factor(heading)
    }
}

#[test]
fn heading_factor_by_hand() {
    let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
    assert!(close(heading_factor(0.0), 1.0)); // facing the goal
    assert!(close(heading_factor(PI), -1.0)); // facing away
    assert!(close(heading_factor(-PI), -1.0));
    assert!(close(heading_factor(PI / 2.0), 0.0));
    assert!(close(heading_factor(-PI / 2.0), 0.0));
    assert!(close(heading_factor(PI / 4.0), 0.5));
    assert!(close(heading_factor(2.0 * PI), 1.0)); // periodic in 2π
}

#[test]
fn turtle_shaping_matches_the_paper_formula() {
    let mut program = compile_for(&stdlib_rewards("turtle_shaping"), "lidar_nav");
    let mut run = rng(0);
    let distances = [
        (2.0, 1.9),
        (2.0, 1.75),
        (1.0, 0.5),   // progress exactly 0.5: shaped
        (1.0, 0.499), // more than 0.5: -10
        (1.0, 1.0),   // no progress
        (1.0, 1.2),   // moving away
        (0.3, 0.2999),
    ];
    let mut checked = 0;
    for (previous, distance) in distances {
        for i in -400..=400 {
            let heading = f64::from(i) * (4.0 * PI / 400.0) + 0.001;
            program.begin_episode(&[previous, 0.0, 1.0, 0.0, 0.0]);
            let outcome = program.step(Events::NONE, &[distance, heading, 1.0, 0.0, 1.0], &mut run);
            let expected = goal_term(previous, distance, heading);
            assert_eq!(outcome.reward, expected, "d {previous} -> {distance}, θ {heading}");
            assert!(!outcome.end);
            checked += 1;
        }
    }
    assert_eq!(checked, 7 * 801);

    // By hand: progress 0.1 facing the goal is 200 * 0.1 * 1 = 20.
    program.begin_episode(&[2.0, 0.0, 1.0, 0.0, 0.0]);
    let r = program.step(Events::NONE, &[1.9, 0.0, 1.0, 0.0, 1.0], &mut run).reward;
    assert!((r - 20.0).abs() < 1e-9, "{r}");

    let collide = program.step(bit("lidar_nav", "collide"), &[1.8, 0.0, 0.1, 0.0, 2.0], &mut run);
    assert_eq!(
        collide,
        Outcome {
            reward: -200.0,
            end: true
        }
    );
    let goal = program.step(bit("lidar_nav", "reach goal"), &[0.1, 0.0, 1.0, 0.0, 3.0], &mut run);
    assert_eq!(
        goal,
        Outcome {
            reward: 200.0,
            end: true
        }
    );
}

#[test]
fn turtle_full_matches_the_paper_formula() {
    let mut program = compile_for(&stdlib_rewards("turtle_full"), "lidar_nav");
    let mut run = rng(0);
    for i in 0..500 {
        let t = f64::from(i);
        let (previous, distance) = (2.0 + (t * 0.37).sin(), 2.0 + (t * 0.37 + 0.2).sin());
        let (previous_obstacle, obstacle) = (1.0 + (t * 0.11).cos() * 0.3, 1.0 + (t * 0.11 + 0.5).cos() * 0.3);
        let (heading, obstacle_heading) = ((t * 0.713).sin() * PI, (t * 0.291).cos() * PI);
        program.begin_episode(&[previous, 0.0, previous_obstacle, 0.0, 0.0]);
        let reward = program
            .step(
                Events::NONE,
                &[distance, heading, obstacle, obstacle_heading, 1.0],
                &mut run,
            )
            .reward;
        let expected =
            goal_term(previous, distance, heading) + obstacle_term(previous_obstacle, obstacle, obstacle_heading);
        assert_eq!(reward, expected, "case {i}");
    }
    let collide = program.step(bit("lidar_nav", "collide"), &[1.0; 5], &mut run);
    assert_eq!(
        collide,
        Outcome {
            reward: -1000.0,
            end: true
        }
    );
}

/// Source quirk 1 by hand: the first step's goal progress is the reset's smallest-beam index
/// minus the goal distance; from the second step on it is `turtle_full` exactly.
#[test]
fn turtle_full_reference_starts_from_the_obstacle_index() {
    let mut quirk = compile_for(&stdlib_rewards("turtle_full_reference"), "lidar_nav");
    let mut full = compile_for(&stdlib_rewards("turtle_full"), "lidar_nav");
    let mut run = rng(0);
    // signals: goal_distance, goal_heading, obstacle_distance, obstacle_heading, step, obstacle_index
    let reset = [2.0, 0.0, 1.0, PI, 0.0, 180.0];
    let first = [1.92, 0.0, 1.08, PI, 1.0, 180.0];
    quirk.begin_episode(&reset);
    full.begin_episode(&reset);
    // turtle_full: 200 * 0.08 * f(0) = 16, plus 5 for leaving the obstacle behind
    let r = full.step(Events::NONE, &first, &mut run).reward;
    assert!((r - 21.0).abs() < 1e-9, "{r}");
    // the quirk: 180 - 1.92 > 0.5, so -10, plus the same 5
    assert_eq!(quirk.step(Events::NONE, &first, &mut run).reward, -5.0);
    // an index of 2 at 1.92 m: 0.08 of "progress", 16 again (+5)
    quirk.begin_episode(&[2.0, 0.0, 1.0, PI, 0.0, 2.0]);
    let r = quirk.step(Events::NONE, &first, &mut run).reward;
    assert!((r - 21.0).abs() < 1e-9, "{r}");
    // an index of 0: 0 - 1.92 <= 0, -10 (+5)
    quirk.begin_episode(&[2.0, 0.0, 1.0, PI, 0.0, 0.0]);
    assert_eq!(quirk.step(Events::NONE, &first, &mut run).reward, -5.0);
    // step 2: both read delta(goal_distance); 0.08 closer facing 45° off: 200 * 0.08 * 0.5 = 8,
    // and 0.08 nearer an obstacle dead ahead: -400 * 0.08 * f(0) = -32
    let second = [1.84, PI / 4.0, 1.0, 0.0, 2.0, 0.0];
    let (a, b) = (
        quirk.step(Events::NONE, &second, &mut run).reward,
        full.step(Events::NONE, &second, &mut run).reward,
    );
    assert!((a - (8.0 - 32.0)).abs() < 1e-9 && (b - a).abs() < 1e-12, "{a} {b}");
}

/// ROBOTIS's `setReward` by hand (values from its Python, `round(yaw[a] * 5, 2) * 2 ** (d / d0)`):
/// straight at a goal dead ahead, halfway there, is 5 * 2^0.5; a hard left with the goal ahead
/// scores half the yaw term; `round` to two places matters (4.7049… is 4.7); a goal behind is
/// -5 * 2^(d / d0). The collision ends with -200; the goal gives +200 and goes on.
#[test]
fn robotis_dqn_matches_the_robotis_reward_by_hand() {
    let mut program = compile_for(&stdlib_rewards("robotis_dqn"), "lidar_nav");
    let mut run = rng(0);
    // (heading, action, d, d0, ROBOTIS's reward)
    let cases = [
        (0.0, 2.0, 1.0, 2.0, 7.0710678118654755),
        (0.0, 0.0, 1.0, 2.0, 3.5355339059327378),
        (0.3, 1.0, 1.5, 1.5, 9.4),
        (-2.5, 4.0, 0.4, 3.1, -0.503037558028961),
        (PI, 2.0, 2.0, 1.0, -20.0),
        (1.0, 3.0, 0.25, 0.5, 0.8061017305526642),
    ];
    for (heading, action, d, d0, expected) in cases {
        // signals: goal_distance, goal_heading, obstacle_distance, obstacle_heading, step,
        // obstacle_index, action, goal_spawn_distance
        let now = [d, heading, 1.0, 0.0, 1.0, 0.0, action, d0];
        program.begin_episode(&[d, heading, 1.0, 0.0, 0.0, 0.0, -1.0, d0]);
        let outcome = program.step(Events::NONE, &now, &mut run);
        assert!(
            (outcome.reward - expected).abs() < 1e-12,
            "θ {heading}, a {action}: {} against {expected}",
            outcome.reward
        );
        assert!(!outcome.end);
    }
    let now = [1.0, 0.0, 0.1, 0.0, 2.0, 0.0, 2.0, 2.0];
    let collide = program.step(bit("lidar_nav", "collide"), &now, &mut run);
    assert_eq!(
        collide,
        Outcome {
            reward: -200.0,
            end: true
        }
    );
    let goal = program.step(bit("lidar_nav", "reach goal"), &now, &mut run);
    assert_eq!(
        goal,
        Outcome {
            reward: 200.0,
            end: false
        }
    );
}

/// `round(x, digits)` is Python's: ties to even on the exact value (2.675 is
/// 2.67499999… in binary), negative numbers alike; `pow` is `powf`.
#[test]
fn round_and_pow_are_pythons() {
    let cases = [
        ("round(0.125, 2)", 0.12),
        ("round(0.135, 2)", 0.14),
        ("round(2.675, 2)", 2.67),
        ("round(-0.125, 2)", -0.12),
        ("round(4.7049296585513725, 2)", 4.7),
        ("round(2.5, 0)", 2.0),
        ("round(3.5, 0)", 4.0),
        ("round(1234.5678, 3)", 1234.568),
        ("pow(2, 0.5)", 2f64.sqrt()),
        ("pow(2, 10)", 1024.0),
    ];
    for (formula, expected) in cases {
        assert_eq!(value(formula), expected, "{formula}");
    }
}

// ------------------------------------------------------------------ formulas

#[test]
fn conditions_and_or_not_if() {
    let yes_no = |c: &str| value(&format!("if {c} then 1 else 0"));
    assert_eq!(yes_no("true"), 1.0);
    assert_eq!(yes_no("false"), 0.0);
    assert_eq!(yes_no("not true"), 0.0);
    assert_eq!(yes_no("true and false"), 0.0);
    assert_eq!(yes_no("true and true"), 1.0);
    assert_eq!(yes_no("false or true"), 1.0);
    assert_eq!(yes_no("false or false"), 0.0);
    assert_eq!(yes_no("1 < 2"), 1.0);
    assert_eq!(yes_no("2 < 2"), 0.0);
    assert_eq!(yes_no("2 <= 2"), 1.0);
    assert_eq!(yes_no("3 > 2"), 1.0);
    assert_eq!(yes_no("2 >= 3"), 0.0);
    assert_eq!(yes_no("2 == 2"), 1.0);
    assert_eq!(yes_no("2 != 2"), 0.0);
    assert_eq!(yes_no("(1 < 2) == (3 < 4)"), 1.0);
    assert_eq!(yes_no("(1 < 2) != true"), 0.0);

    // With signals, so nothing folds: prev = (0.5, 2, ...), now = (1, -1, ...).
    let prev = [0.5, 2.0, 3.0, 0.0, 0.0];
    let now = [1.0, -1.0, 3.0, 0.0, 1.0];
    let with = |c: &str| value_with(&format!("if {c} then 1 else 0"), prev, now);
    assert_eq!(with("goal_distance > 0.5 and goal_heading < 0"), 1.0);
    assert_eq!(with("goal_distance > 1 or goal_heading < -1"), 0.0);
    assert_eq!(with("not goal_distance > 1"), 1.0);
    assert_eq!(with("goal_distance == 1 and not (step != 1)"), 1.0);
    assert_eq!(with("delta(goal_distance) < 0 and delta(obstacle_distance) == 0"), 1.0);
    assert_eq!(with("prev(goal_heading) == 2"), 1.0);
    assert_eq!(
        value_with(
            "if goal_distance > 2 then 1 else if goal_heading > 0 then 2 else 3",
            prev,
            now
        ),
        3.0
    );
    assert_eq!(
        value_with(
            "if goal_distance >= 1 then (if goal_heading > 0 then 10 else 20) else 30",
            prev,
            now
        ),
        20.0
    );
    assert_eq!(
        value_with("(if step > 0 then goal_distance else 0) + 1", prev, now),
        2.0
    );
}

#[test]
fn precedence_through_the_front_end() {
    let cases = [
        ("1 + 2 * 3", 7.0),
        ("(1 + 2) * 3", 9.0),
        ("10 - 4 - 3", 3.0),
        ("8 / 4 / 2", 1.0),
        ("2 * 3 % 4", 2.0), // (2 * 3) % 4, left to right like Python
        ("2 * (3 % 4)", 6.0),
        ("9 % 4 * 2", 2.0),
        ("1 + 7 % 4", 4.0),
        ("-7 % 3", 2.0), // (-7) % 3, Euclidean
        ("7 % -3", 1.0),
        ("-2 * -3", 6.0),
        ("- 2 - 3", -5.0),
        ("2 * pi / pi", 2.0),
        ("if true or false and false then 1 else 0", 1.0), // and binds tighter than or
        ("if not true or true then 1 else 0", 1.0),        // not binds tighter than or
        ("if not false and false then 1 else 0", 0.0),     // ... and than and
        ("if not 1 > 2 then 1 else 0", 1.0),               // ... but looser than >
        ("if 1 + 1 == 2 then 1 else 0", 1.0),
        ("if 1 < 2 == true then 1 else 0", 1.0), // comparisons chain left to right
        ("if true then 1 else 0 + 5", 1.0),      // `else` takes the rest
    ];
    for (formula, expected) in cases {
        assert_eq!(value(formula), expected, "{formula}");
    }
    // The same formulas over signals (nothing folds) agree with the folded ones.
    let now = [1.0, 2.0, 3.0, 4.0, 7.0];
    let with = |f: &str| value_with(f, now, now);
    assert_eq!(with("goal_distance + goal_heading * obstacle_distance"), 7.0);
    assert_eq!(with("obstacle_heading * goal_heading % obstacle_distance"), 2.0);
    assert_eq!(with("-step % obstacle_distance"), 2.0);
    assert_eq!(with("step % -obstacle_distance"), 1.0);
    assert_eq!(with("step - obstacle_heading - obstacle_distance"), 0.0);
    assert_eq!(with("obstacle_heading / goal_heading / goal_heading"), 1.0);
    assert_eq!(with("10 - step"), 3.0);
    assert_eq!(with("28 / step"), 4.0);
    assert_eq!(with("if 3 < step then 1 else 0"), 1.0);
    assert_eq!(
        with("if 7 <= step and 7 >= step and 7 == step and not 8 != 8 then 1 else 0"),
        1.0
    );
}

#[test]
fn functions() {
    let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
    assert_eq!(value("abs(-3)"), 3.0);
    assert_eq!(value("min(2, -1)"), -1.0);
    assert_eq!(value("max(2, -1)"), 2.0);
    assert_eq!(value("clip(5, 0, 1)"), 1.0);
    assert_eq!(value("clip(-5, 0, 1)"), 0.0);
    assert_eq!(value("clip(0.25, 0, 1)"), 0.25);
    assert_eq!(value("frac(2.75)"), 0.75);
    assert_eq!(value("frac(-0.25)"), 0.75);
    assert_eq!(value("sqrt(9)"), 3.0);
    assert_eq!(value("exp(0)"), 1.0);
    assert!(close(value("atan2(1, 1)"), PI / 4.0));
    assert!(close(value("atan2(1, -1)"), 3.0 * PI / 4.0)); // y first
    assert!(close(value("atan2(-1, 0)"), -PI / 2.0));
    // Over signals: (1, 2, 3, 4, 7).
    let now = [1.0, 2.0, 3.0, 4.0, 7.0];
    let with = |f: &str| value_with(f, now, now);
    assert_eq!(with("clip(step, goal_distance, obstacle_heading)"), 4.0);
    assert_eq!(with("clip(goal_distance, goal_heading, step)"), 2.0);
    assert_eq!(with("min(step, goal_heading) + max(step, goal_heading)"), 9.0);
    assert!(close(with("atan2(goal_distance, goal_distance)"), PI / 4.0));
    assert_eq!(with("frac(step / obstacle_heading)"), 0.75);
}

#[test]
fn ieee_corner_cases_are_reported_as_non_finite() {
    for (formula, signals) in [
        ("1 / 0", [0.0; 5]),
        ("1 / step", [0.0; 5]),
        ("-1 / step", [0.0; 5]),
        ("0 / 0", [0.0; 5]),
        ("goal_distance / step", [0.0; 5]),
        ("sqrt(-1)", [0.0; 5]),
        ("sqrt(goal_heading)", [0.0, -1.0, 0.0, 0.0, 0.0]),
        ("step % 0", [0.0, 0.0, 0.0, 0.0, 3.0]),
        ("exp(1000)", [0.0; 5]),
        ("min(goal_distance / step, 1)", [0.0; 5]),
        ("max(1, goal_distance / step)", [0.0; 5]),
    ] {
        let reward = value_with(formula, signals, signals);
        let outcome = Outcome { reward, end: false };
        assert!(!outcome.is_finite(), "{formula}: {reward}");
        let Err(error) = outcome.finite("std::rewards::turtle_shaping") else {
            panic!("{formula} is finite");
        };
        assert!(
            error
                .to_string()
                .starts_with("rewards `std::rewards::turtle_shaping` gave a reward of"),
            "{error}"
        );
    }
    assert_eq!(value("1 / 0"), f64::INFINITY);
    assert_eq!(value("-1 / 0"), f64::NEG_INFINITY);
    // A NaN comparison is false, except `!=`.
    let nan = [f64::NAN; 5];
    assert_eq!(value_with("if goal_distance < 1 then 1 else 0", nan, nan), 0.0);
    assert_eq!(value_with("if goal_distance >= 1 then 1 else 0", nan, nan), 0.0);
    assert_eq!(
        value_with("if goal_distance == goal_distance then 1 else 0", nan, nan),
        0.0
    );
    assert_eq!(
        value_with("if goal_distance != goal_distance then 1 else 0", nan, nan),
        1.0
    );
    let fine = Outcome {
        reward: -1.0,
        end: true,
    };
    assert_eq!(fine.finite("x"), Ok(fine));
}

// ------------------------------------------------------------------ path_distance

/// An experiment in an env of `kind` (built by `env_line`) whose rewards
/// shape by `path_distance`; the codes of its diagnostics.
fn path_distance_codes(world: &str, env_line: &str) -> Vec<&'static str> {
    let text = format!(
        "{world}\n{env_line}\nrewards shaped {{\n  each step: -0.1 * path_distance\n  on reach goal: 0, end\n}}\n\
         agent a {{ policy: ppo }}\n\
         experiment x {{\n  env: e\n  rewards: shaped\n  agents: [a]\n  budget: 1_000 steps\n}}\n"
    );
    let checked = check_source("path.reach", &text, &MemoryLoader::new());
    checked.diagnostics.iter().map(|d| d.code).collect()
}

#[test]
fn path_distance_is_provided_by_the_maze_kinds_and_refused_elsewhere() {
    let maze = "use std::mazes::{four_rooms}";
    for env in [
        "env e = grid_maze(four_rooms)",
        "env e = point_maze(four_rooms)",
        "env e = playground(10, 10)",
        "env e = corridor(8)",
    ] {
        assert_eq!(path_distance_codes(maze, env), Vec::<&str>::new(), "{env}");
    }
    let arena = "arena stage {\n  size: (4.0, 4.0)\n}";
    assert_eq!(path_distance_codes(arena, "env e = lidar_nav(stage)"), ["E0408"]);
    let road = "road city = grid(3, 3)";
    let codes = path_distance_codes(road, "env e = road_env(city)");
    assert!(codes.contains(&"E0408"), "{codes:?}");
    for kind in ["grid_maze", "point_maze", "playground", "corridor"] {
        assert!(signals_of(kind).contains(&"path_distance"), "{kind}");
    }
    for kind in ["lidar_nav", "road_env"] {
        assert!(!signals_of(kind).contains(&"path_distance"), "{kind}");
    }
}
