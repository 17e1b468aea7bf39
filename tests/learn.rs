//! Learning tests: each learner, trained from a script with a fixed seed,
//! must reach what the papers' agents reach, deterministically.

use std::path::PathBuf;

use rand::{Rng as _, SeedableRng};
use reach::build::{self, Worlds};
use reach::check::{check_source, MemoryLoader};
use reach::env::{maze_event, Action, ActionSpace, GoalEnv, Rng};
use reach::learn::learner::{ActionBuf, Learner};
use reach::results;
use reach::run::{self, RunOptions};
use reach::spec::Spec;

fn spec_of(source: &str) -> Spec {
    let checked = check_source("learn.reach", source, &MemoryLoader::default());
    assert!(checked.diagnostics.is_empty(), "{:#?}", checked.diagnostics);
    checked.spec.expect("the script checks")
}

fn opts() -> RunOptions {
    RunOptions {
        jobs: 1,
        ..RunOptions::new(".")
    }
}

/// [`opts`], keeping results but drawing no plots.
fn kept() -> results::Options {
    results::Options {
        run: opts(),
        plots: false,
        ..results::Options::new(".")
    }
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("reach-learn-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Greedy success rate on `n` goals drawn uniformly among free positions
/// within `radius` of each start (and not already reached at the start).
fn success_near(env: &mut dyn GoalEnv, learner: &mut dyn Learner, radius: f64, n: usize, seed: u64) -> f64 {
    let mut rng = Rng::seed_from_u64(seed);
    let (od, gd) = (env.observation_dim(), env.goal_dim());
    let (mut obs, mut start, mut goal) = (vec![0.0; od], vec![0.0; gd], vec![0.0; gd]);
    let (mut obs32, mut goal32) = (vec![0f32; od], vec![0f32; gd]);
    let mut action = ActionBuf::new(env.action_space());
    let mut hits = 0;
    for _ in 0..n {
        env.reset(&mut rng);
        env.achieved(&mut start);
        loop {
            for (g, s) in goal.iter_mut().zip(&start) {
                *g = s + rng.random_range(-radius..=radius);
            }
            if env.action_space() == ActionSpace::Discrete(4) {
                // grid: tile centres
                for g in goal.iter_mut() {
                    *g = (*g - 0.5).round() + 0.5;
                }
            }
            let d = goal
                .iter()
                .zip(&start)
                .map(|(g, s)| (g - s).powi(2))
                .sum::<f64>()
                .sqrt();
            if d <= radius && d > env.reach_threshold() && env.goal_is_free(&goal) {
                break;
            }
        }
        env.set_goal(&goal);
        for (t, f) in goal32.iter_mut().zip(&goal) {
            *t = *f as f32;
        }
        loop {
            env.observe(&mut obs);
            for (t, f) in obs32.iter_mut().zip(&obs) {
                *t = *f as f32;
            }
            learner.act(&obs32, &goal32, false, &mut rng, &mut action);
            let a = match env.action_space() {
                ActionSpace::Discrete(_) => Action::Discrete(action.discrete),
                ActionSpace::Continuous(_) => Action::Continuous(&action.continuous),
            };
            let out = env.step(a, &mut rng);
            if out.events.has(maze_event::REACH_GOAL) {
                hits += 1;
                break;
            }
            if out.truncated {
                break;
            }
        }
    }
    hits as f64 / n as f64
}

const GRID: &str = r#"
use std::rewards::{sparse}
env field = playground(20, 20) {
  motion: grid
  max_steps: 40
}
agent dqn_tilo {
  policy: dqn(hidden: [64, 64], lr: 1e-3, gamma: 0.95, tau: 5e-3, buffer: 100_000, batch: 64,
              her: future(4), input: tilo)
}
agent c51_tilo {
  policy: c51(atoms: 41, v_min: -40, v_max: 0, hidden: [64, 64], lr: 1e-3, gamma: 0.95, tau: 5e-3,
              ensemble: 1, buffer: 100_000, batch: 64, her: future(4), input: tilo)
}
experiment grid {
  env: field
  rewards: sparse
  agents: [dqn_tilo, c51_tilo]
  seeds: [0]
  budget: 5_000 steps
}
"#;

fn grid_success(agent: &str) -> f64 {
    let spec = spec_of(GRID);
    let (out, mut learner) = run::train(&spec, "grid", agent, 0, &opts()).expect("training runs");
    assert_eq!(out.steps, 5_000);
    assert!(learner.updates() > 4_000, "{} updates", learner.updates());
    let mut env = build::env(&spec, "field", &mut Worlds::default()).unwrap();
    let rate = success_near(env.as_mut(), learner.as_mut(), 8.0, 200, 99);
    eprintln!("{agent}: {rate:.3} of goals within 8 tiles after 5,000 steps");
    rate
}

#[test]
fn dqn_her_with_tilo_reaches_nine_in_ten_goals_within_8_tiles() {
    let rate = grid_success("dqn_tilo");
    assert!(rate >= 0.9, "DQN+HER+TILO reached {rate:.3} of goals within 8 tiles");
}

#[test]
fn c51_matches_dqn_on_the_same_task() {
    let rate = grid_success("c51_tilo");
    assert!(rate >= 0.9, "C51+HER+TILO reached {rate:.3} of goals within 8 tiles");
}

#[test]
fn sac_her_reaches_nine_in_ten_goals_within_radius_3() {
    let spec = spec_of(
        r#"
env field = playground(20, 20) {
  motion: point
  max_steps: 30
}
agent sac_tilo {
  policy: sac(hidden: [64, 64], batch: 64, her: future(4), input: tilo)
}
experiment point {
  env: field
  agents: [sac_tilo]
  seeds: [0]
  budget: 3_000 steps
}
"#,
    );
    let (_, mut learner) = run::train(&spec, "point", "sac_tilo", 0, &opts()).expect("training runs");
    let mut env = build::env(&spec, "field", &mut Worlds::default()).unwrap();
    let rate = success_near(env.as_mut(), learner.as_mut(), 3.0, 200, 7);
    eprintln!("sac: {rate:.3} of goals within radius 3 after 3,000 steps");
    assert!(rate >= 0.9, "SAC+HER reached {rate:.3} of goals within radius 3");
}

#[test]
fn ddpg_her_reaches_nine_in_ten_goals_within_radius_3() {
    let spec = spec_of(
        r#"
env field = playground(20, 20) {
  motion: point
  max_steps: 30
}
agent ddpg_her {
  policy: ddpg(hidden: [64, 64], batch: 64, batches: 40, input: tilo)
}
experiment point {
  env: field
  agents: [ddpg_her]
  seeds: [0]
  budget: 3_000 steps
}
"#,
    );
    let (_, mut learner) = run::train(&spec, "point", "ddpg_her", 0, &opts()).expect("training runs");
    // at least 100 trajectories (of at most 30 steps), 40 minibatches after
    // each once the buffer holds a batch, none inside one
    assert_eq!(learner.updates() % 40, 0);
    assert!(learner.updates() >= 98 * 40, "{} updates", learner.updates());
    let mut env = build::env(&spec, "field", &mut Worlds::default()).unwrap();
    let rate = success_near(env.as_mut(), learner.as_mut(), 3.0, 200, 7);
    eprintln!("ddpg: {rate:.3} of goals within radius 3 after 3,000 steps");
    assert!(rate >= 0.9, "DDPG+HER reached {rate:.3} of goals within radius 3");
}

/// `goals: gsrl` and `goals: hgg` pick the training episodes' goals: the
/// same seed writes the same bytes, and the episodes are not those of the
/// env's own goals.
#[test]
fn gsrl_and_hgg_goals_are_deterministic_and_change_the_training_episodes() {
    let spec = spec_of(
        r#"
env field = playground(10, 10) {
  motion: point
  max_steps: 30
}
agent plain {
  policy: ddpg(hidden: [32, 32], batch: 32, batches: 5)
}
agent graph {
  policy: ddpg(hidden: [32, 32], batch: 32, batches: 5)
  goals: gsrl(groups: 3, bins: 10)
}
agent matched {
  policy: ddpg(hidden: [32, 32], batch: 32, batches: 5)
  goals: hgg(pool: 10, batch: 5)
}
experiment e {
  env: field
  agents: [plain, graph, matched]
  seeds: [0]
  budget: 1_500 steps
}
"#,
    );
    let mut runs = Vec::new();
    for k in 0..2 {
        let dir = temp_dir(&format!("gsrl{k}"));
        let mut o = kept();
        o.output = Some(dir.clone());
        let report = results::run(&spec, "e", &o).expect("runs");
        assert!(report.errors.is_empty(), "{:?}", report.errors);
        runs.push(std::fs::read_to_string(dir.join("episodes.csv")).unwrap());
        let _ = std::fs::remove_dir_all(&dir);
    }
    assert_eq!(runs[0], runs[1], "same seed, different episodes");
    let rows = |agent: &str| -> Vec<String> {
        let mut lines = runs[0].lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let col = header.iter().position(|h| *h == "agent").expect("an agent column");
        lines
            .filter(|l| l.split(',').nth(col) == Some(agent))
            .map(|l| {
                l.split(',')
                    .enumerate()
                    .filter(|(i, _)| *i != col)
                    .map(|(_, v)| v)
                    .collect::<Vec<_>>()
                    .join(",")
            })
            .collect()
    };
    let (plain, graph, matched) = (rows("plain"), rows("graph"), rows("matched"));
    assert!(
        plain.len() > 40 && graph.len() > 40 && matched.len() > 40,
        "{}, {} and {} episodes",
        plain.len(),
        graph.len(),
        matched.len()
    );
    assert_ne!(plain, graph, "the generated goals must change the training episodes");
    // HGG's first cycle (5 episodes) keeps the env's goals; later ones are matched
    assert_eq!(plain[..5], matched[..5], "the first cycle runs the env's goals");
    assert_ne!(plain, matched, "matched goals must change the training episodes");
}

const CORRIDOR: &str = r#"
use std::rewards::{sparse}
maze corridor {
  map: """
    ############
    #S........G#
    ############
  """
}
env hall = grid_maze(corridor) {
  actions: nsew
  start: from_map
  goals: from_map
  max_steps: 50
}
agent ppo_agent {
  policy: ppo(n_steps: 512, batch: 64)
}
agent a2c_agent {
  policy: a2c()
}
agent random_agent {
  policy: random
}
experiment hall_run {
  env: hall
  rewards: sparse
  agents: [ppo_agent, a2c_agent, random_agent]
  seeds: [0]
  budget: 20_000 steps
  every 20_000 steps: evaluate mean_reward(episodes: 5)
}
"#;

/// The greedy return in the corridor: -8 is the shortest path (9 moves, the
/// last one rewarded 0).
fn corridor_return(agent: &str) -> f64 {
    let spec = spec_of(CORRIDOR);
    let (out, _) = run::train(&spec, "hall_run", agent, 0, &opts()).expect("training runs");
    let last = out.evals.last().expect("an evaluation at the end");
    assert_eq!((last.step, last.metric.as_str()), (20_000, "mean_reward"));
    last.value
}

#[test]
fn ppo_solves_the_corridor() {
    assert_eq!(corridor_return("ppo_agent"), -8.0);
}

#[test]
fn a2c_solves_the_corridor() {
    assert_eq!(corridor_return("a2c_agent"), -8.0);
}

#[test]
fn random_actions_do_not_solve_the_corridor() {
    // the test above can fail: a random walk rarely crosses 10 tiles in 50 steps
    assert!(corridor_return("random_agent") < -30.0);
}

fn weights_after(agent: &str, seed: u64) -> Vec<(String, Vec<f32>)> {
    let spec = spec_of(&GRID.replace("budget: 5_000 steps", "budget: 400 steps"));
    let (_, learner) = run::train(&spec, "grid", agent, seed, &opts()).expect("training runs");
    assert!(learner.updates() >= 300);
    learner
        .weights()
        .into_iter()
        .map(|(n, t)| (n, t.flatten_all().unwrap().to_vec1::<f32>().unwrap()))
        .collect()
}

#[test]
fn the_same_seed_gives_identical_weights_after_hundreds_of_updates() {
    for agent in ["dqn_tilo", "c51_tilo"] {
        let a = weights_after(agent, 5);
        let b = weights_after(agent, 5);
        assert_eq!(a, b, "{agent}: same seed, different weights");
        let c = weights_after(agent, 6);
        assert_ne!(a, c, "{agent}: another seed must give other weights");
    }
}

#[test]
fn the_same_script_and_seed_write_the_same_csv_bytes() {
    let spec = spec_of(&CORRIDOR.replace("budget: 20_000 steps", "budget: 3_000 steps"));
    let mut bytes = Vec::new();
    for k in 0..2 {
        let dir = temp_dir(&format!("csv{k}"));
        let mut o = kept();
        o.output = Some(dir.clone());
        o.run.jobs = 2;
        let report = results::run(&spec, "hall_run", &o).expect("runs");
        assert!(report.errors.is_empty(), "{:?}", report.errors);
        let evals = std::fs::read(dir.join("metrics.csv")).unwrap();
        let episodes = std::fs::read(dir.join("episodes.csv")).unwrap();
        assert!(episodes.len() > 1000);
        bytes.push((evals, episodes));
        let _ = std::fs::remove_dir_all(&dir);
    }
    assert_eq!(bytes[0], bytes[1]);
}

#[test]
fn a_nan_loss_stops_the_run_naming_learner_update_and_loss_and_keeps_results() {
    let spec = spec_of(
        r#"
env field = playground(10, 10) {
  motion: grid
  max_steps: 20
}
agent unstable {
  policy: dqn(lr: 1e30, batch: 8, her: none)
}
experiment blowup {
  env: field
  agents: [unstable]
  seeds: [0]
  budget: 5_000 steps
  every 5 steps: evaluate accuracy(goals: 2)
  output: "unused"
}
"#,
    );
    let dir = temp_dir("nan");
    let mut o = kept();
    o.output = Some(dir.clone());
    let report = results::run(&spec, "blowup", &o).expect("the run itself completes");
    assert_eq!(report.errors.len(), 1, "{:?}", report.errors);
    let e = &report.errors[0];
    assert_eq!(e.code, "E1003", "a job's fault: {e:?}");
    let e = &e.message;
    assert!(
        e.contains("learner `dqn`") && e.contains("TD loss") && e.contains("at update"),
        "{e}"
    );
    let job = &report.jobs[0];
    assert!(job.steps < 5_000, "training stopped early");
    let csv = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    assert!(csv.lines().count() > 2, "evaluations before the fault are kept:\n{csv}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn checkpoints_round_trip_and_a_wrong_shape_names_both_shapes() {
    let small = GRID.replace("budget: 5_000 steps", "budget: 300 steps");
    let spec = spec_of(&small);
    let dir = temp_dir("ckpt");
    let mut o = kept();
    o.save = Some(dir.clone());
    let (_, trained) = results::train(&spec, "grid", "dqn_tilo", 0, &o).expect("training runs");
    let file = dir.join("dqn_tilo-seed0.safetensors");
    assert!(file.exists() && dir.join("dqn_tilo-seed0.ron").exists());
    let header = std::fs::read_to_string(dir.join("dqn_tilo-seed0.ron")).unwrap();
    assert!(
        header.contains("algorithm: \"dqn\"") && header.contains("step: 300"),
        "{header}"
    );

    // a script that loads it gets the same weights before any training
    let load = format!(
        "{}\nagent loaded {{\n  policy: dqn(hidden: [64, 64], batch: 64, her: future(4), input: tilo)\n  load: \"{}\"\n  freeze: true\n}}\n\
         experiment again {{\n  env: field\n  agents: [loaded]\n  seeds: [0]\n  budget: 1 steps\n}}\n",
        small,
        file.display()
    );
    let spec2 = spec_of(&load);
    let (_, loaded) = run::train(&spec2, "again", "loaded", 0, &opts()).expect("loads");
    let w = |l: &dyn Learner| -> Vec<Vec<f32>> {
        l.weights()
            .into_iter()
            .filter(|(n, _)| n.starts_with("q."))
            .map(|(_, t)| t.flatten_all().unwrap().to_vec1::<f32>().unwrap())
            .collect()
    };
    assert_eq!(w(trained.as_ref()), w(loaded.as_ref()));

    // other hidden sizes: a clear error with both shapes
    let wrong = load.replace("dqn(hidden: [64, 64], batch: 64", "dqn(hidden: [32, 64], batch: 64");
    let spec3 = spec_of(&wrong);
    let e = run::train(&spec3, "again", "loaded", 0, &opts())
        .err()
        .expect("shape mismatch")
        .0;
    assert!(e.contains("[2, 64]") && e.contains("[2, 32]"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn ppo_and_a2c_learn_continuous_goal_reaching() {
    let spec = spec_of(
        r#"
use std::rewards::{sparse}
env field = playground(6, 6) {
  motion: point
  max_steps: 30
}
agent ppo_box {
  policy: ppo(n_steps: 1024, batch: 64)
}
agent a2c_box {
  policy: a2c(n_steps: 8)
}
agent random_box {
  policy: random
}
experiment box {
  env: field
  rewards: sparse
  agents: [ppo_box, a2c_box, random_box]
  seeds: [0]
  budget: 20_000 steps
  every 20_000 steps: evaluate accuracy(goals: 100)
}
"#,
    );
    let accuracy = |agent: &str| {
        let (out, _) = run::train(&spec, "box", agent, 0, &opts()).expect("training runs");
        out.evals.last().expect("a final evaluation").value
    };
    let (ppo, a2c, random) = (accuracy("ppo_box"), accuracy("a2c_box"), accuracy("random_box"));
    eprintln!("continuous playground: ppo {ppo:.2}, a2c {a2c:.2}, random {random:.2}");
    assert!(ppo >= 0.9 && a2c >= 0.9, "ppo {ppo:.2}, a2c {a2c:.2}");
    assert!(random < 0.6, "random {random:.2}: the task must not be trivial");
}

#[test]
fn evaluations_do_not_disturb_training() {
    // evaluations fall mid-episode; training must not see their observations or goals
    let episodes = |every: &str| {
        let spec = spec_of(&GRID.replace("budget: 5_000 steps", &format!("budget: 600 steps\n  {every}")));
        let (out, learner) = run::train(&spec, "grid", "dqn_tilo", 3, &opts()).expect("training runs");
        let w: Vec<Vec<f32>> = learner
            .weights()
            .into_iter()
            .map(|(_, t)| t.flatten_all().unwrap().to_vec1::<f32>().unwrap())
            .collect();
        (out.episodes, w)
    };
    let (quiet, w1) = episodes("every 1_000 steps: evaluate accuracy(goals: 1)");
    let (busy, w2) = episodes("every 7 steps: evaluate accuracy(goals: 3)");
    assert_eq!(quiet, busy);
    assert_eq!(w1, w2);
}

#[test]
fn a_buffer_smaller_than_the_batch_is_refused() {
    // the checker refuses it in a script …
    let script = GRID.replace(
        "buffer: 100_000, batch: 64,\n              her",
        "buffer: 10, batch: 64,\n              her",
    );
    let checked = check_source("learn.reach", &script, &MemoryLoader::default());
    assert!(checked.spec.is_none());
    assert!(
        checked
            .diagnostics
            .iter()
            .any(|d| d.code == "E0204" && d.message.contains("`batch` at most `buffer`")),
        "{:#?}",
        checked.diagnostics
    );
    // … and the runtime in a spec edited by hand
    let mut spec = spec_of(GRID);
    let policy = spec.agents.get_mut("dqn_tilo").unwrap().policy.as_mut().unwrap();
    policy.params.insert("buffer".into(), reach::spec::Value::Int(10));
    let e = run::train(&spec, "grid", "dqn_tilo", 0, &opts())
        .err()
        .expect("refused")
        .0;
    assert!(
        e.contains("buffer of 10 transitions, smaller than its batch of 64"),
        "{e}"
    );
}

#[test]
fn an_agent_listed_twice_in_a_hand_edited_spec_is_refused() {
    // the checker refuses it in scripts; a spec edited by hand reaches the runtime
    let mut spec = spec_of(GRID);
    spec.experiments.get_mut("grid").unwrap().agents.push("dqn_tilo".into());
    let e = run::run(&spec, "grid", &opts()).expect_err("refused").0;
    assert!(e.contains("lists agent `dqn_tilo` twice"), "{e}");
}
