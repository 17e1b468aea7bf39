//! `lidar_nav` end to end: scripts checked by the real front end and built
//! by `build::env`, `std::rewards::turtle_shaping` scored on the env, and
//! `reach run` of a small PPO experiment repeating its CSV bytes.

use std::path::PathBuf;
use std::process::Command;

use rand::SeedableRng;

use reach::build::{self, Worlds};
use reach::check::{check_source, MemoryLoader};
use reach::diag::{render_human, ColorMode};
use reach::env::{lidar_event, Action, ActionSpace, GoalEnv, Rng, LIDAR_EVENTS, LIDAR_SIGNALS};
use reach::registry::{Family, Registry};
use reach::reward::RewardProgram;
use reach::spec::Spec;

fn spec_of(name: &str, text: &str) -> Spec {
    let checked = check_source(name, text, &MemoryLoader::new());
    match checked.spec {
        Some(spec) => spec,
        None => panic!(
            "{name} does not check:\n{}",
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

#[test]
fn the_turtle_experiments_envs_build_with_the_reference_state() {
    let text = std::fs::read_to_string("experiments/turtle.reach").unwrap();
    let spec = spec_of("turtle.reach", &text);
    let signature = Registry::get().find(Family::Env, "lidar_nav").unwrap();
    let ids = [
        "turtle",
        "turtle_stage_2",
        "maze_1_nav",
        "maze_3_nav",
        "maze_1_noisy_nav",
        "maze_2_noisy_nav",
        "maze_3_noisy_nav",
        "turtle_robotis",
    ];
    for id in ids {
        let mut env = env_of(&spec, id);
        assert_eq!(env.observation_dim(), 366, "{id}: 360 beams + 6");
        let actions = if id == "turtle_robotis" { 5 } else { 4 };
        assert_eq!(env.action_space(), ActionSpace::Discrete(actions), "{id}");
        assert_eq!(env.event_names(), LIDAR_EVENTS);
        assert_eq!(env.signal_names(), &signature.signal_names()[..]);
        assert_eq!(env.reach_threshold(), 0.2);
        let mut rng = Rng::seed_from_u64(0);
        env.reset(&mut rng);
        let mut obs = vec![f64::NAN; 366];
        env.observe(&mut obs);
        assert!(obs.iter().all(|x| x.is_finite() && x.abs() <= 1.0), "{id}: {obs:?}");
    }
    // the home maze's fixed start: the world origin shifted by (2.8, 1.4)
    let env = env_of(&spec, "turtle");
    let mut achieved = [0.0; 2];
    env.achieved(&mut achieved);
    assert_eq!(achieved, [2.8, 1.4]);
    assert_eq!(LIDAR_SIGNALS.len(), signature.signals.len());
}

fn signals(env: &dyn GoalEnv) -> Vec<f64> {
    (0..env.signal_names().len()).map(|i| env.signal(i)).collect()
}

#[test]
fn hand_edited_arena_faults_are_build_errors_naming_the_arena() {
    let text = std::fs::read_to_string("experiments/turtle.reach").unwrap();
    let spec = spec_of("turtle.reach", &text);
    let fault = |edit: &dyn Fn(&mut reach::spec::Arena)| {
        let mut spec = spec.clone();
        edit(spec.arenas.get_mut("std::arenas::home_maze").unwrap());
        match build::env(&spec, "turtle", &mut Worlds::default()) {
            Ok(_) => panic!("the edited spec built"),
            Err(e) => e.to_string(),
        }
    };
    let e = fault(&|a| a.robot.radius = -0.1);
    assert!(e.contains("`std::arenas::home_maze`") && e.contains("radius"), "{e}");
    let e = fault(&|a| a.lidar.beams = 0);
    assert!(e.contains("`std::arenas::home_maze`") && e.contains("no beams"), "{e}");
    let e = fault(&|a| a.width = -1.0);
    assert!(
        e.contains("`std::arenas::home_maze`") && e.contains("arena of -1"),
        "{e}"
    );
    let e = fault(&|a| {
        a.goals = reach::spec::ArenaGoals::UniformFree { clearance: 100.0 };
    });
    assert!(e.contains("no point 100 m"), "{e}");
}

const CORRIDOR: &str = r#"
use std::rewards::{turtle_shaping}
arena corridor {
  size: (4.0, 1.0)
  robot: diff_drive(wheel_speed: 0.4, radius: 0.105)
  lidar: beams(36, range: 0.12..3.5)
  goals: fixed(x: 3.5, y: 0.5)
  start: (1.0, 0.5)
}
env corridor_nav = lidar_nav(corridor) { max_steps: 100 }
"#;

#[test]
fn turtle_shaping_rewards_progress_and_punishes_standing_still_and_collisions() {
    let spec = spec_of("corridor.reach", CORRIDOR);
    let rewards = &spec.rewards["std::rewards::turtle_shaping"];
    let mut env = env_of(&spec, "corridor_nav");
    let mut program = RewardProgram::compile(rewards, env.event_names(), env.signal_names()).unwrap();
    let mut rng = Rng::seed_from_u64(0);
    env.reset(&mut rng);
    program.begin_episode(&signals(env.as_ref()));
    let mut score = |env: &mut Box<dyn GoalEnv + Send>, action: usize, rng: &mut Rng| {
        let out = env.step(Action::Discrete(action), rng);
        (out, program.step(out.events, &signals(env.as_ref()), rng))
    };
    // facing the goal, 0.08 m of progress: 200 · 0.08 · f(0) with f(0) = 1
    let (_, o) = score(&mut env, 3, &mut rng);
    assert!((o.reward - 16.0).abs() < 1e-9, "{o:?}");
    assert!(!o.end);
    // a turn pivots about one wheel (paper 003): the centre gains a little
    // on the goal, less than driving straight; `cw` turns the heading back
    let (_, o) = score(&mut env, 2, &mut rng);
    assert!(o.reward > 0.0 && o.reward < 16.0, "{o:?}");
    let (_, o) = score(&mut env, 1, &mut rng);
    assert!(o.reward > 0.0 && o.reward < 16.0, "{o:?}");
    // standing still makes no progress: −10
    let (_, o) = score(&mut env, 0, &mut rng);
    assert_eq!(o.reward, -10.0);
    // drive on: every step progresses, and the last reaches the goal (+200, end)
    let mut last = None;
    for _ in 0..40 {
        let (out, o) = score(&mut env, 3, &mut rng);
        if out.events.has(lidar_event::REACH_GOAL) {
            last = Some(o);
            break;
        }
        assert!(o.reward > 14.0, "{o:?}");
    }
    let o = last.expect("the goal is reached");
    assert_eq!((o.reward, o.end), (200.0, true));

    // turned towards the near wall, the robot collides: −200 and the end
    let mut program = RewardProgram::compile(rewards, env.event_names(), env.signal_names()).unwrap();
    env.reset(&mut rng);
    program.begin_episode(&signals(env.as_ref()));
    let mut score = |env: &mut Box<dyn GoalEnv + Send>, action: usize, rng: &mut Rng| {
        let out = env.step(Action::Discrete(action), rng);
        (out, program.step(out.events, &signals(env.as_ref()), rng))
    };
    score(&mut env, 2, &mut rng);
    score(&mut env, 2, &mut rng);
    let mut collided = None;
    for _ in 0..20 {
        let (out, o) = score(&mut env, 3, &mut rng);
        if out.events.has(lidar_event::COLLIDE) {
            collided = Some(o);
            break;
        }
    }
    let o = collided.expect("the robot meets the wall");
    assert_eq!((o.reward, o.end), (-200.0, true));
}

const RUN: &str = r#"
use std::rewards::{turtle_shaping}
arena room {
  size: (3.0, 3.0)
  cylinder (1.5, 1.5) radius 0.2
  lidar: beams(24, range: 0.12..3.5)
  goals: uniform_free(clearance: 0.3)
}
env room_nav = lidar_nav(room) { max_steps: 100 }
agent tiny_ppo {
  policy: ppo(hidden: [16, 16], lr: 2e-4, gamma: 0.99, n_steps: 200, epochs: 2, batch: 50, input: state)
}
experiment small {
  env: room_nav
  rewards: turtle_shaping
  agents: [tiny_ppo]
  seeds: 0..1
  budget: 2_000 steps
  every 1_000 steps: evaluate goal_rate(episodes: 5)
  every 1_000 steps: evaluate mean_reward(episodes: 3)
  output: "out"
}
"#;

fn run_once(name: &str) -> (String, String) {
    let dir = std::env::temp_dir().join(format!("reach-lidar-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("room.reach"), RUN).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_reach"))
        .current_dir(&dir)
        .args(["run", "room.reach", "-q", "--no-plots"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let results: PathBuf = dir.join("out");
    let metrics = std::fs::read_to_string(results.join("metrics.csv")).unwrap();
    let episodes = std::fs::read_to_string(results.join("episodes.csv")).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    (metrics, episodes)
}

#[test]
fn reach_run_trains_ppo_on_lidar_nav_and_repeats_its_bytes() {
    let (metrics, episodes) = run_once("a");
    let goal_rates: Vec<&str> = metrics.lines().filter(|l| l.contains(",goal_rate,")).collect();
    assert_eq!(goal_rates.len(), 3, "{metrics}");
    assert!(
        goal_rates.iter().all(|l| l.starts_with("small,room_nav,tiny_ppo,0,")),
        "{metrics}"
    );
    assert!(metrics.contains(",2000,mean_reward,"), "{metrics}");
    assert!(episodes.lines().count() > 20, "{episodes}");
    assert_eq!(
        run_once("b"),
        (metrics, episodes),
        "the same script and seed, other bytes"
    );
}

#[test]
fn trajectories_are_drawn_over_the_arena_and_change_no_metric() {
    let dir = std::env::temp_dir().join(format!("reach-lidar-paths-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let with = RUN.replace(
        "  output: \"out\"",
        "  every 1_000 steps: snapshot trajectories(episodes: 2)\n  output: \"out\"",
    );
    assert_ne!(with, RUN);
    std::fs::write(dir.join("room.reach"), with).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_reach"))
        .current_dir(&dir)
        .args(["run", "room.reach", "-q"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let metrics = std::fs::read_to_string(dir.join("out/metrics.csv")).unwrap();
    assert_eq!(
        metrics,
        run_once("without-paths").0,
        "drawing test episodes changes no metric"
    );
    let svg = std::fs::read_to_string(dir.join("out/trajectories/tiny_ppo-seed0-step2000.svg")).unwrap();
    assert!(dir.join("out/trajectories/tiny_ppo-seed0-step0.png").exists());
    assert!(
        svg.contains("small: tiny_ppo seed 0, test episodes at step 2000"),
        "{svg}"
    );
    // two episodes, each with its start dot and a key in its colour, and paths drawn
    let mut longest = 0;
    for (k, colour) in ["#1E88E5", "#8E24AA"].iter().enumerate() {
        assert!(
            svg.split("<circle").any(|c| c.contains(&format!("fill=\"{colour}\""))),
            "episode {} begins with a dot of its colour",
            k + 1
        );
        assert!(svg.contains(&format!("episode {}: ", k + 1)), "{svg}");
        longest = svg
            .split("<polyline")
            .filter(|p| p.contains(&format!("stroke=\"{colour}\"")))
            .filter_map(|p| p.split("points=\"").nth(1))
            .map(|p| p.split('"').next().unwrap_or("").split_whitespace().count())
            .fold(longest, usize::max);
    }
    assert!(longest > 2, "a test episode's path is drawn ({longest} points)");
    assert!(svg.contains("obstacle"), "{svg}");
    // the first episode's middle step's LiDAR rays, in their own colour and keyed
    assert!(svg.contains("LiDAR beams, episode 1&apos;s middle step"), "{svg}");
    let rays = svg
        .split("<polyline")
        .filter(|p| p.contains("stroke=\"#EF9A9A\""))
        .count();
    assert!(rays >= 24, "a line per beam of the arena's 24, and the key's: {rays}");
    let (pixels, _, _) = decode(&dir.join("out/trajectories/tiny_ppo-seed0-step2000.png"));
    let lit = pixels.chunks(3).filter(|p| p == &[0xEF, 0x9A, 0x9A]).count();
    assert!(lit > 100, "ray pixels lit: {lit}");
    // the first episode animated: a frame for its reset and each of its steps
    let steps: usize = svg
        .split("episode 1: ")
        .nth(1)
        .and_then(|t| t.split(" step").next())
        .and_then(|t| t.rsplit(", ").next())
        .and_then(|n| n.parse().ok())
        .expect("episode 1's steps in the legend");
    let file = std::fs::File::open(dir.join("out/episodes/tiny_ppo-seed0-step2000.png")).unwrap();
    let mut reader = png::Decoder::new(std::io::BufReader::new(file)).read_info().unwrap();
    let frames = reader.info().animation_control.expect("an APNG").num_frames;
    assert_eq!(frames as usize, steps + 1, "a frame per point");
    let mut buf = vec![0; reader.output_buffer_size()];
    let mut decoded = 0;
    let mut first = Vec::new();
    while reader.next_frame(&mut buf).is_ok() {
        if decoded == 0 {
            first = buf.clone();
        }
        decoded += 1;
    }
    assert_eq!(decoded, steps + 1);
    assert!(
        first.chunks(3).any(|p| p == [0xEF, 0x9A, 0x9A]),
        "rays in the first frame"
    );
    for frame in [&first, &buf] {
        assert!(
            frame.chunks(3).any(|p| p == [0x1E, 0x88, 0xE5]),
            "the robot in the first and last frames"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A PNG's RGB pixels, width and height.
fn decode(path: &std::path::Path) -> (Vec<u8>, u32, u32) {
    let file = std::fs::File::open(path).unwrap();
    let mut reader = png::Decoder::new(std::io::BufReader::new(file)).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (buf, info.width, info.height)
}

const TRANSFER: &str = r#"
use std::rewards::{turtle_full}
arena room {
  size: (3.0, 3.0)
  cylinder (1.5, 1.5) radius 0.2
  lidar: beams(24, range: 0.12..3.5)
  goals: uniform_free(clearance: 0.3)
}
arena hall {
  size: (6.0, 2.0)
  box (3.0, 1.0) size (0.15, 1.0)
  lidar: beams(24, range: 0.12..3.5)
  goals: uniform_free(clearance: 0.3)
  start: (1.0, 1.0)
}
env room_nav = lidar_nav(room) { max_steps: 30 }
env hall_nav = lidar_nav(hall) { max_steps: 30 }
agent tiny_ppo {
  policy: ppo(hidden: [16, 16], lr: 2e-4, gamma: 0.99, n_steps: 60, epochs: 2, batch: 30, input: state)
}
experiment transfer {
  env: room_nav
  rewards: turtle_full
  agents: [tiny_ppo]
  seeds: 0..2
  budget: 12 episodes
  every 4 episodes: evaluate goal_rate(episodes: 3) in [room_nav, hall_nav]
  every 300 steps: evaluate mean_reward(episodes: 2)
  output: "out"
}
"#;

/// `budget: N episodes` ends training after N episodes; `evaluate … in [ENV, …]` measures in
/// each env in turn, writes an `eval_env` column, and draws a panel per env.
#[test]
fn train_here_evaluate_elsewhere_by_episodes() {
    let dir = std::env::temp_dir().join(format!("reach-lidar-transfer-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("t.reach"), TRANSFER).unwrap();
    let run = || {
        let out = Command::new(env!("CARGO_BIN_EXE_reach"))
            .current_dir(&dir)
            .args(["run", "t.reach", "-q"])
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        (
            std::fs::read_to_string(dir.join("out/metrics.csv")).unwrap(),
            std::fs::read_to_string(dir.join("out/episodes.csv")).unwrap(),
        )
    };
    let (metrics, episodes) = run();
    let mut lines = metrics.lines();
    assert_eq!(
        lines.next(),
        Some("experiment,env,agent,seed,step,metric,eval_env,value")
    );
    for seed in 0..2 {
        let train: Vec<&str> = episodes
            .lines()
            .filter(|l| l.starts_with(&format!("tiny_ppo,{seed},train,")))
            .collect();
        assert_eq!(train.len(), 12, "{episodes}");
        let rate = |env: &str| {
            metrics
                .lines()
                .filter(|l| l.starts_with(&format!("transfer,room_nav,tiny_ppo,{seed},")))
                .filter(|l| l.contains(&format!(",goal_rate,{env},")))
                .count()
        };
        // episodes 0, 4, 8 and 12, in each env
        assert_eq!((rate("room_nav"), rate("hall_nav")), (4, 4), "{metrics}");
        // a metric of the experiment's own env names it; phase rows name none
        assert!(
            metrics.contains(&format!("transfer,room_nav,tiny_ppo,{seed},0,phase_train,,0")),
            "{metrics}"
        );
        assert!(
            metrics.contains(&format!("transfer,room_nav,tiny_ppo,{seed},0,mean_reward,room_nav,")),
            "{metrics}"
        );
    }
    let svg = std::fs::read_to_string(dir.join("out/goal_rate.svg")).unwrap();
    assert!(
        svg.contains("goal_rate in room_nav") && svg.contains("goal_rate in hall_nav"),
        "a panel per env"
    );
    // budgeted in episodes: the training figures, 3 panels over training episodes
    let training = std::fs::read_to_string(dir.join("out/training.svg")).unwrap();
    for title in [
        "transfer: goal rate, last 100 episodes",
        "transfer: cumulative goals",
        "transfer: mean reward, last 100 episodes",
    ] {
        assert!(training.contains(title), "{title}");
    }
    assert!(training.contains("training episodes"));
    assert!(dir.join("out/training.png").exists());
    assert_eq!(run(), (metrics, episodes), "the same script and seed, other bytes");
    let _ = std::fs::remove_dir_all(&dir);
}
