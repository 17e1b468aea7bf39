//! Spec → environments: every maze env of the shipped experiments builds,
//! steps, and is deterministic under a seed.

use rand::SeedableRng;

use reach::build::{self, Worlds};
use reach::check::{check_path, check_source, DiskLoader, MemoryLoader};
use reach::env::{Action, ActionSpace, GoalEnv, Rng};

/// Observations and goals along a fixed action sequence.
fn trajectory(env: &mut dyn GoalEnv, seed: u64, steps: usize) -> Vec<[f64; 4]> {
    let mut rng = Rng::seed_from_u64(seed);
    env.reset(&mut rng);
    let mut out = Vec::new();
    let mut obs = [0.0; 2];
    let mut goal = [0.0; 2];
    for t in 0..steps {
        let out_step = match env.action_space() {
            ActionSpace::Discrete(n) => env.step(Action::Discrete(t % n), &mut rng),
            ActionSpace::Continuous(_) => env.step(Action::Continuous(&[0.7, -0.3]), &mut rng),
        };
        env.observe(&mut obs);
        env.goal(&mut goal);
        out.push([obs[0], obs[1], goal[0], goal[1]]);
        if out_step.truncated {
            env.reset(&mut rng);
        }
    }
    out
}

#[test]
fn every_maze_env_of_the_experiments_builds_and_is_deterministic() {
    let mut built = 0;
    for entry in std::fs::read_dir("experiments").expect("experiments/") {
        let path = entry.expect("entry").path();
        let spec = check_path(&path, &DiskLoader).expect("readable").spec.expect("checks");
        let mut worlds = Worlds::default();
        for (id, env) in &spec.envs {
            if !["grid_maze", "point_maze", "playground"].contains(&env.kind.name.as_str()) {
                continue;
            }
            let mut a = build::env(&spec, id, &mut worlds).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            let mut b = build::env(&spec, id, &mut worlds).expect("builds twice");
            assert!(
                trajectory(a.as_mut(), 9, 300) == trajectory(b.as_mut(), 9, 300),
                "{id} is deterministic"
            );
            assert!(
                trajectory(a.as_mut(), 9, 300) != trajectory(b.as_mut(), 10, 300),
                "{id} depends on the seed"
            );
            built += 1;
        }
    }
    assert!(built >= 5, "built {built} maze envs");
}

#[test]
fn env_options_reach_the_dynamics() {
    let script = r#"
maze box {
  map: """
    ......
    .S....
    ......
  """
}
env fixed = grid_maze(box) { start: fixed(4, 2), goals: fixed(0, 0), frame: row_col, max_steps: 3 }
env point = point_maze(box) { action_noise: none, start: from_map, goals: fixed(0, 0), max_steps: 2 }
"#;
    let spec = check_source("opts.reach", script, &MemoryLoader::new())
        .spec
        .expect("checks");
    let mut worlds = Worlds::default();
    let mut rng = Rng::seed_from_u64(0);

    let mut grid = build::env(&spec, "fixed", &mut worlds).expect("builds");
    grid.reset(&mut rng);
    let mut v = [0.0; 2];
    grid.observe(&mut v);
    assert_eq!(v, [2.5, 4.5], "row_col frame: (row, col) of tile (4, 2)'s centre");
    grid.goal(&mut v);
    assert_eq!(v, [0.5, 0.5]);
    assert!(!grid.step(Action::Discrete(0), &mut rng).truncated);
    assert!(!grid.step(Action::Discrete(0), &mut rng).truncated);
    assert!(grid.step(Action::Discrete(0), &mut rng).truncated, "max_steps: 3");

    let mut point = build::env(&spec, "point", &mut worlds).expect("builds");
    point.reset(&mut rng);
    point.observe(&mut v);
    // S at tile (1, 1) of a 6 x 3 maze: centre (1.5, 1.5) → centred (-1.5, 0).
    assert_eq!(v, [-1.5, 0.0]);
    point.step(Action::Continuous(&[1.0, 0.0]), &mut rng);
    point.observe(&mut v);
    assert!(
        (v[0] - -0.5).abs() < 1e-9 && v[1].abs() < 1e-9,
        "no noise: moved exactly 1 right, got {v:?}"
    );
}

#[test]
fn a_hand_edited_spec_is_a_build_error_not_a_panic() {
    let script = "maze m { size: (3, 3) }\nenv e = grid_maze(m) { start: uniform_free }\n";
    let mut spec = check_source("bad.reach", script, &MemoryLoader::new())
        .spec
        .expect("checks");
    spec.envs.get_mut("e").expect("env").kind.params.remove("max_steps");
    let err = build::env(&spec, "e", &mut Worlds::default())
        .err()
        .expect("missing parameter");
    assert!(err.to_string().contains("max_steps"), "{err}");
    let err = build::env(&spec, "nope", &mut Worlds::default())
        .err()
        .expect("unknown env");
    assert!(err.to_string().contains("nope"), "{err}");
    // A start tile off the map, as a hand-edited RON spec could have it.
    let script = "maze m { map: \"\"\"\n  S.\n\"\"\" }\nenv e = grid_maze(m)\n";
    let mut spec = check_source("bad.reach", script, &MemoryLoader::new())
        .spec
        .expect("checks");
    spec.mazes.get_mut("m").expect("maze").starts[0].col = 9;
    let err = build::env(&spec, "e", &mut Worlds::default()).err().expect("bad tile");
    assert!(err.to_string().contains("start tile (9, 0)"), "{err}");
    spec.mazes.get_mut("m").expect("maze").starts[0].col = 0;
    if let reach::spec::Layout::Blocks { rows } = &mut spec.mazes.get_mut("m").expect("maze").layout {
        rows[0] = "Sx".into();
    }
    let err = build::env(&spec, "e", &mut Worlds::default()).err().expect("bad glyph");
    assert!(err.to_string().contains("row 0"), "{err}");
    spec.mazes.get_mut("m").expect("maze").width = 0;
    let err = build::env(&spec, "e", &mut Worlds::default())
        .err()
        .expect("zero width");
    assert!(err.to_string().contains("0 x 1"), "{err}");
}

#[test]
fn a_grid_episode_under_sparse_rewards_scores_minus_the_steps_before_the_goal() {
    use reach::reward::RewardProgram;
    let script = r#"
use std::rewards::{sparse}
maze corridor {
  map: """
    #######
    #S...G#
    #######
  """
}
env line = grid_maze(corridor) { goals: from_map, max_steps: 50 }
"#;
    let checked = check_source("episode.reach", script, &MemoryLoader::new());
    let spec = checked.spec.clone().expect("checks");
    let mut env = build::env(&spec, "line", &mut Worlds::default()).expect("builds");
    let rewards = &spec.rewards[&checked.names["sparse"]];
    let mut program = RewardProgram::compile(rewards, env.event_names(), env.signal_names()).expect("compiles");
    let mut rng = Rng::seed_from_u64(0);
    env.reset(&mut rng);
    let signals = |env: &dyn GoalEnv| -> Vec<f64> { (0..env.signal_names().len()).map(|i| env.signal(i)).collect() };
    program.begin_episode(&signals(env.as_ref()));
    let mut rewards_seen = Vec::new();
    // LEFT into the wall once, then RIGHT four times to the goal.
    for action in [2, 3, 3, 3, 3] {
        let out = env.step(Action::Discrete(action), &mut rng);
        let o = program.step(out.events, &signals(env.as_ref()), &mut rng);
        rewards_seen.push((o.reward, o.end));
        if o.end {
            break;
        }
    }
    assert_eq!(
        rewards_seen,
        [(-1.0, false), (-1.0, false), (-1.0, false), (-1.0, false), (0.0, true)]
    );
}
