//! Goal-conditioned learning on a `grid_world` whose goals are images
//! (`goal: observation` with `observation: pixels(…)`, issue 18): a DQN with
//! HER trained from a script, the goal and its relabelled goals whole
//! images of the world, the same bytes for the same seed.

use reach::build::{self, Worlds};
use reach::check::{check_source, MemoryLoader};
use reach::results;
use reach::run::{self, RunOptions};
use reach::spec::Spec;

const SCRIPT: &str = r#"
use std::rewards::{sparse}
env door_key = grid_world(door_key(5)) {
  observation: pixels(10, 10)
  goal: observation
  max_steps: 50
}
agent her_dqn {
  policy: dqn(hidden: [32], lr: 1e-3, gamma: 0.9, buffer: 5_000, batch: 16,
              her: future(4), input: concat)
}
experiment images {
  env: door_key
  rewards: sparse
  agents: [her_dqn]
  seeds: [0]
  budget: 1_500 steps
}
"#;

fn spec() -> Spec {
    let checked = check_source("goals.reach", SCRIPT, &MemoryLoader::default());
    assert!(checked.diagnostics.is_empty(), "{:#?}", checked.diagnostics);
    checked.spec.expect("the script checks")
}

fn opts() -> RunOptions {
    RunOptions {
        jobs: 1,
        ..RunOptions::new(".")
    }
}

#[test]
fn dqn_her_trains_on_image_goals_from_a_script() {
    let spec = spec();
    let env = build::env(&spec, "door_key", &mut Worlds::default()).expect("the env builds");
    assert_eq!(env.observation_dim(), 10 * 10 * 3);
    assert_eq!(env.goal_dim(), 10 * 10 * 3, "the goal is an image");
    assert_eq!(env.reach_threshold(), 0.5 / 255.0);
    let (out, learner) = run::train(&spec, "images", "her_dqn", 0, &opts()).expect("training runs");
    assert_eq!(out.steps, 1_500);
    assert!(learner.updates() > 1_000, "{} updates", learner.updates());
    // The Q network reads the image and the goal image side by side.
    let shapes: Vec<Vec<usize>> = learner.weights().iter().map(|(_, w)| w.dims().to_vec()).collect();
    assert!(
        shapes.iter().any(|d| d == &[32, 600] || d == &[600, 32]),
        "no 600-input layer among {shapes:?}"
    );
}

#[test]
fn image_goals_give_the_same_csv_bytes_for_a_seed() {
    let spec = spec();
    let mut bytes = Vec::new();
    for k in 0..2 {
        let dir = std::env::temp_dir().join(format!("reach-grid-goals-{k}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let o = results::Options {
            run: opts(),
            plots: false,
            output: Some(dir.clone()),
            ..results::Options::new(".")
        };
        let report = results::run(&spec, "images", &o).expect("runs");
        assert!(report.errors.is_empty(), "{:?}", report.errors);
        let episodes = std::fs::read_to_string(dir.join("episodes.csv")).expect("episodes.csv");
        assert!(episodes.lines().count() > 10, "{episodes}");
        bytes.push(episodes);
        let _ = std::fs::remove_dir_all(&dir);
    }
    assert_eq!(bytes[0], bytes[1]);
}

#[test]
fn a_sokoban_level_with_spare_targets_has_no_observation_goal() {
    let script = r#"
maze spare {
  map: """
    #######
    #S$.T.#
    #...T.#
    #######
  """
}
env push = grid_world(spare) { motion: compass, goal: observation }
env push_to = grid_world(spare) { motion: compass }
"#;
    let checked = check_source("spare.reach", script, &MemoryLoader::default());
    assert!(checked.diagnostics.is_empty(), "{:#?}", checked.diagnostics);
    let spec = checked.spec.expect("the script checks");
    let Err(e) = build::env(&spec, "push", &mut Worlds::default()) else {
        panic!("an observation goal on a level with more targets than boxes was built");
    };
    assert!(e.to_string().contains("1 boxes and 2 targets"), "{e}");
    assert!(
        build::env(&spec, "push_to", &mut Worlds::default()).is_ok(),
        "position goals need no such match"
    );
}
