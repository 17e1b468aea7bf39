//! `reach run` end to end, as a user runs it.

use std::path::{Path, PathBuf};
use std::process::Command;

fn reach() -> Command {
    Command::new(env!("CARGO_BIN_EXE_reach"))
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("reach-run-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const SCRIPT: &str = r#"
use std::rewards::{sparse}
env field = playground(8, 8) {
  motion: grid
  max_steps: 20
}
agent quick {
  policy: dqn(batch: 16, her: future(4), input: tilo)
  pretrain: 5 episodes in field
}
agent coin {
  policy: random
}
experiment small {
  env: field
  rewards: sparse
  agents: [quick, coin]
  seeds: 0..2
  budget: 600 steps
  every 200 steps: evaluate accuracy(goals: 5)
  output: "out"
}
"#;

fn write_script(dir: &Path, text: &str) -> PathBuf {
    let path = dir.join("small.reach");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn run_trains_every_agent_and_seed_and_writes_tidy_csv() {
    let dir = temp_dir("ok");
    write_script(&dir, SCRIPT);
    let out = reach()
        .current_dir(&dir)
        .args(["run", "small.reach", "--save", "ckpt"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("experiment `small`: 4 jobs, 2400 env steps"),
        "{stdout}"
    );
    let csv = std::fs::read_to_string(dir.join("out/metrics.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "experiment,env,agent,seed,step,metric,value");
    let accuracy: Vec<&&str> = lines.iter().filter(|l| l.contains(",accuracy,")).collect();
    // 2 agents x 2 seeds x evaluations at steps 0, 200, 400, 600
    assert_eq!(accuracy.len(), 16, "{csv}");
    assert!(accuracy[0].starts_with("small,field,quick,0,0,accuracy,"), "{csv}");
    assert!(
        lines.iter().any(|l| l.starts_with("small,field,coin,1,600,accuracy,")),
        "{csv}"
    );
    // the phases: quick pretrains then trains; coin only trains
    assert!(lines.contains(&"small,field,quick,0,0,phase_pretrain,0"), "{csv}");
    assert!(lines.contains(&"small,field,coin,0,0,phase_train,0"), "{csv}");
    assert!(dir.join("out/spec.ron").exists() && dir.join("out/accuracy.png").exists());
    let episodes = std::fs::read_to_string(dir.join("out/episodes.csv")).unwrap();
    assert!(episodes.starts_with("agent,seed,phase,episode,step,length,reward,reached\n"));
    assert_eq!(
        episodes.lines().filter(|l| l.starts_with("quick,0,pretrain,")).count(),
        5
    );
    assert!(dir.join("ckpt/quick-seed1.safetensors").exists() && dir.join("ckpt/quick-seed1.ron").exists());
}

#[test]
fn an_unwritable_output_fails_before_training() {
    let dir = temp_dir("unwritable");
    std::fs::write(dir.join("out"), "a file, not a directory").unwrap();
    write_script(&dir, SCRIPT);
    let out = reach()
        .current_dir(&dir)
        .args(["run", "small.reach", "-q"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("cannot create the output directory out"), "{stderr}");
}

#[test]
fn an_unknown_experiment_lists_the_ones_there_are() {
    let dir = temp_dir("unknown");
    write_script(&dir, SCRIPT);
    let out = reach()
        .current_dir(&dir)
        .args(["run", "small.reach", "big"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr.contains("has no experiment `big`; it has: small"), "{stderr}");
}

#[test]
fn a_script_with_errors_is_not_run() {
    let dir = temp_dir("bad");
    write_script(&dir, &SCRIPT.replace("batch: 16", "batch: -16"));
    let out = reach().current_dir(&dir).args(["run", "small.reach"]).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(!dir.join("out").exists(), "nothing ran");
}

/// Two rooms joined by a door: a wall the value function cannot see.
const PLANNING: &str = r#"
use std::rewards::{sparse}
maze rooms {
  map: """
    #############
    #S....#.....#
    #.....#.....#
    #...........#
    #.....#.....#
    #.....#.....#
    #############
  """
}
env maze = grid_maze(rooms) {
  start: from_map
  goals: uniform_free
  max_steps: 40
}
env field = playground(12, 12) {
  motion: grid
  max_steps: 30
}
agent rgl {
  policy: dqn(batch: 32, buffer: 10_000, updates_per_step: 2, her: future(4), relabel: rgl_ratio)
  pretrain: 40 episodes in field
  planner: rgl(eta_node: 0.1, eta_edge: 0.2, eta_reach: 1.0, reach_steps: 15,
               explore_steps: 30, explore_range: 3)
}
experiment plan {
  env: maze
  rewards: sparse
  agents: [rgl]
  seeds: 0..1
  budget: 3000 steps
  every 500 steps: evaluate accuracy(goals: 10)
  every 1500 steps: snapshot graph
  output: "out"
}
"#;

#[test]
fn a_planner_runs_end_to_end_and_its_spec_ron_reproduces_the_metrics_byte_for_byte() {
    let dir = temp_dir("planner");
    write_script(&dir, PLANNING);
    let run = |args: &[&str]| {
        let out = reach().current_dir(&dir).args(args).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    };
    run(&["run", "small.reach", "-q"]);
    let metrics = std::fs::read_to_string(dir.join("out/metrics.csv")).unwrap();
    let value = |metric: &str, step: u64| -> f64 {
        let row = format!("plan,maze,rgl,0,{step},{metric},");
        let line = metrics
            .lines()
            .find(|l| l.starts_with(&row))
            .unwrap_or_else(|| panic!("no {metric} at {step}:\n{metrics}"));
        line.rsplit(',').next().unwrap().parse().unwrap()
    };
    // graph statistics at every evaluation; the graph grows in the planning phase
    assert_eq!(value("nodes", 0), 0.0);
    assert!(value("nodes", 3000) >= 4.0, "{metrics}");
    assert!(value("finite_edges", 3000) >= value("nodes", 3000) - 1.0, "{metrics}");
    assert!(value("edges", 3000) >= value("finite_edges", 3000));
    assert!(metrics.contains(",phase_plan,"), "{metrics}");
    assert!(value("accuracy", 3000) >= 0.5, "{metrics}");
    for f in [
        "accuracy.png",
        "accuracy.svg",
        "graph_size.png",
        "graphs/rgl-seed0-step3000.png",
        "graphs/rgl-seed0-step3000.svg",
        "spec.ron",
    ] {
        assert!(dir.join("out").join(f).exists(), "{f} missing");
    }
    // the same spec and seed again, from the run's own spec.ron: the same bytes
    run(&["run", "out/spec.ron", "--out", "again", "-q", "--no-plots"]);
    let again = std::fs::read_to_string(dir.join("again/metrics.csv")).unwrap();
    assert_eq!(metrics, again, "same spec, same seed, same metrics.csv");
    // --seeds picks other seeds
    run(&[
        "run",
        "small.reach",
        "--experiment",
        "plan",
        "--seeds",
        "3..5",
        "--out",
        "seeds",
        "-q",
        "--no-plots",
    ]);
    let seeds = std::fs::read_to_string(dir.join("seeds/metrics.csv")).unwrap();
    assert!(
        seeds.contains("plan,maze,rgl,3,0,") && seeds.contains("plan,maze,rgl,4,0,") && !seeds.contains("rgl,0,0,")
    );
}

#[test]
fn a_bad_seed_range_is_a_usage_error() {
    let dir = temp_dir("seeds");
    write_script(&dir, SCRIPT);
    let out = reach()
        .current_dir(&dir)
        .args(["run", "small.reach", "--seeds", "3..x"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("is not a seed range"), "{stderr}");
}

#[test]
fn a_goal_curriculum_starts_pretraining_on_near_goals() {
    let dir = temp_dir("curriculum");
    let base = SCRIPT
        .replace("playground(8, 8)", "playground(30, 30)")
        .replace("max_steps: 20", "max_steps: 60")
        .replace("pretrain: 5 episodes in field", "pretrain: 30 episodes in field")
        .replace("agents: [quick, coin]", "agents: [quick]")
        .replace("budget: 600 steps", "budget: 3000 steps");
    let with = base.replace(
        "pretrain: 30 episodes in field",
        "pretrain: 30 episodes in field\n  curriculum: goal_disc(start: 1, step: 0.5, max: 3)",
    );
    let pretraining = |text: &str, name: &str| -> (f64, f64) {
        let d = dir.join(name);
        std::fs::create_dir_all(&d).unwrap();
        write_script(&d, text);
        let out = reach()
            .current_dir(&d)
            .args(["run", "small.reach", "-q"])
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let csv = std::fs::read_to_string(d.join("out/episodes.csv")).unwrap();
        let lengths: Vec<f64> = csv
            .lines()
            .filter(|l| l.contains(",pretrain,"))
            .map(|l| l.split(',').nth(5).unwrap().parse().unwrap())
            .collect();
        assert_eq!(lengths.len(), 60, "30 pretraining episodes per seed");
        let reached = csv
            .lines()
            .filter(|l| l.contains(",pretrain,") && l.ends_with(",true"))
            .count();
        (
            lengths.iter().sum::<f64>() / lengths.len() as f64,
            reached as f64 / 60.0,
        )
    };
    let (near, near_hits) = pretraining(&with, "with");
    let (far, far_hits) = pretraining(&base, "without");
    // mostly random moves this early: a goal within 3 tiles is found far more often
    assert!(
        near < 0.7 * far && near_hits > far_hits + 0.3,
        "goals within 3 tiles: {near:.1} steps per episode, {near_hits:.2} reached; \
         uniform goals: {far:.1} steps, {far_hits:.2} reached"
    );
}

/// A courier on a small city: a PPO navigator fed by an ant-colony order.
const COURIER: &str = r#"
use std::rewards::{traffic_rules_probabilistic}
road city = grid(4, 4) {
  targets: random(p: 0.2, at_least: 2)
  lights: random(p: 0.5, green: 5, red: 5)
  start: random_free
}
env deliveries = road_env(city) { observation: direction  max_steps: 40 }
agent courier {
  navigator: ppo(n_steps: 256, batch: 64, input: state)
  order: aco(ants: 8, iterations: 20)
}
agent coin {
  policy: random
}
experiment rounds {
  env: deliveries
  rewards: traffic_rules_probabilistic
  agents: [courier, coin]
  seeds: [0]
  budget: 4_000 steps
  every 2_000 steps: evaluate score(episodes: 50)
  output: "out"
}
"#;

#[test]
fn a_courier_learns_to_deliver_and_its_run_repeats_byte_for_byte() {
    let dir = temp_dir("courier");
    write_script(&dir, COURIER);
    let run = |args: &[&str]| {
        let out = reach().current_dir(&dir).args(args).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    };
    run(&["run", "small.reach", "-q"]);
    let metrics = std::fs::read_to_string(dir.join("out/metrics.csv")).unwrap();
    let score = |agent: &str| -> f64 {
        let row = format!("rounds,deliveries,{agent},0,4000,score,");
        let line = metrics
            .lines()
            .find(|l| l.starts_with(&row))
            .unwrap_or_else(|| panic!("no score for {agent}:\n{metrics}"));
        line.rsplit(',').next().unwrap().parse().unwrap()
    };
    // random actions leave the road or run red lights; the courier delivers
    assert!(score("coin") < 0.0, "{metrics}");
    assert!(score("courier") > 100.0, "{metrics}");
    for f in [
        "routes/courier-seed0.png",
        "routes/courier-seed0.svg",
        "routes/coin-seed0.png",
    ] {
        assert!(dir.join("out").join(f).exists(), "{f} missing");
    }
    run(&["run", "out/spec.ron", "--out", "again", "-q", "--no-plots"]);
    let again = std::fs::read_to_string(dir.join("again/metrics.csv")).unwrap();
    assert_eq!(metrics, again, "same spec, same seed, same metrics.csv");
}

#[test]
fn a_cancelled_run_stops_every_job_and_keeps_its_rows() {
    use std::sync::atomic::AtomicBool;
    use std::sync::Arc;
    let checked = reach::check::check_source("run.reach", SCRIPT, &reach::check::MemoryLoader::new());
    let spec = checked.spec.expect("the script checks");
    let dir = temp_dir("cancel");
    let opts = reach::results::Options {
        run: reach::run::RunOptions {
            jobs: 1,
            cancel: Some(Arc::new(AtomicBool::new(true))),
            ..reach::run::RunOptions::new(".")
        },
        output: Some(dir.clone()),
        plots: false,
        ..reach::results::Options::new(".")
    };
    let report = reach::results::run(&spec, "small", &opts).expect("the run starts");
    assert_eq!(report.jobs.len(), 4);
    for job in &report.jobs {
        assert!(job.cancelled && job.error.is_none(), "{job:?}");
        assert!(job.steps < 600, "{job:?}");
    }
    // cancelled before any began: none is started, one fault names them all
    assert_eq!(report.errors.len(), 1, "{:?}", report.errors);
    assert!(
        report.errors[0].code == "E1004"
            && report.errors[0].message
                == "4 jobs cancelled before they started: `quick` seed 0, `quick` seed 1, `coin` seed 0, `coin` seed 1",
        "{:?}",
        report.errors
    );
    assert!(report.jobs.iter().all(|j| j.steps == 0 && j.evals.is_empty()));
    // nothing to keep: both tables are their headers alone, alike
    let metrics = std::fs::read_to_string(dir.join("metrics.csv")).expect("metrics.csv");
    let episodes = std::fs::read_to_string(dir.join("episodes.csv")).expect("episodes.csv");
    assert_eq!(metrics.lines().count(), 1, "{metrics}");
    assert_eq!(episodes.lines().count(), 1, "{episodes}");
    // without the flag, the same options run to the budget
    let mut full = opts;
    full.run.cancel = None;
    let report = reach::results::run(&spec, "small", &full).expect("the run");
    assert!(report.jobs.iter().all(|j| !j.cancelled && j.steps == 600));
}

#[test]
fn closed_stdout_and_stderr_do_not_stop_a_run() {
    // `reach run … 2>&1 | head -1`: the reader goes away at once; the run
    // still trains, writes its results and exits 0 without a panic.
    let dir = temp_dir("pipe");
    write_script(&dir, SCRIPT);
    let mut child = reach()
        .current_dir(&dir)
        .args(["run", "small.reach"])
        .env("RUST_BACKTRACE", "1")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    drop(child.stderr.take());
    let status = child.wait().unwrap();
    assert!(status.success(), "{status}");
    let metrics = std::fs::read_to_string(dir.join("out/metrics.csv")).unwrap();
    let evaluations = metrics.lines().filter(|l| l.contains(",accuracy,")).count();
    assert_eq!(evaluations, 16, "every job evaluated at 0, 200, 400, 600:\n{metrics}");
}

/// Issue 17's comb: a thin-wall maze of 40 cells, RGL pretrained in a small
/// playground. Its exploration revisits the same cells, which d^π (never
/// trained on V(g, g)) did not call redundant: the graph grew to thousands of
/// copies of the cells, near-completely linked, and every grow was slower
/// than the last, so the run never ended. A node per cell at most, and the
/// run ends.
#[test]
fn rgl_on_a_small_thin_wall_comb_ends_with_at_most_a_node_per_cell() {
    let dir = temp_dir("comb");
    let script = r#"
use std::rewards::{sparse}
maze comb { thin: """
  +--+--+--+--+--+--+--+--+
  |S |     |              |
  +  +  +  +  +--+--+--+  +
  |  |  |  |  |        |  |
  +  +  +  +  +  +--+  +  +
  |     |     |  |G |     |
  +--+--+--+  +  +  +--+  +
  |           |  |        |
  +  +--+--+--+  +--+--+  +
  |                       |
  +--+--+--+--+--+--+--+--+
""" }
env comb_grid = grid_maze(comb) { start: from_map  goals: uniform_free  max_steps: 60 }
env field = playground(10, 10) { motion: grid  max_steps: 40 }
agent rgl { policy: dqn(hidden: [64, 64], buffer: 50_000, updates_per_step: 2, her: future(4), relabel: rgl_ratio)
  pretrain: 100 episodes in field  freeze: true
  planner: rgl(eta_node: 0.1, eta_edge: 0.2, eta_reach: 1.0, explore_range: 2, explore_patience: 8, explore_around: last_goal) }
experiment comb_run {
  env: comb_grid
  rewards: sparse
  agents: [rgl]
  seeds: [0]
  budget: 20_000 steps
  every 1_000 steps: evaluate accuracy(goals: 30)
  output: "out"
}
"#;
    write_script(&dir, script);
    let mut child = reach()
        .current_dir(&dir)
        .args(["run", "small.reach", "--no-plots", "-q"])
        .spawn()
        .unwrap();
    // the release build takes under a second, this debug one a few
    let until = std::time::Instant::now() + std::time::Duration::from_secs(300);
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if std::time::Instant::now() > until {
            let _ = child.kill();
            panic!("RGL on the comb did not end in 300 s");
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
    };
    assert!(status.success());
    let metrics = std::fs::read_to_string(dir.join("out/metrics.csv")).unwrap();
    let sizes: Vec<u64> = metrics
        .lines()
        .filter(|l| l.contains(",nodes,"))
        .map(|l| l.rsplit(',').next().unwrap().parse::<f64>().unwrap() as u64)
        .collect();
    assert_eq!(sizes.len(), 21, "a graph size at every evaluation: {metrics}");
    assert!(sizes.iter().all(|&n| n <= 40), "a node per cell at most: {sizes:?}");
    assert!(sizes.last().is_some_and(|&n| n >= 2), "the graph grew: {sizes:?}");
}

/// Issue 17, item 3: on a generated 11 x 11 spiral (one 1-wide corridor of
/// 49 tiles), RGL with the paper's rule stalls: the edge round the first
/// corner fails (the greedy policy, told the corner is reached one tile
/// early, pushes into the wall), nothing else joins the two sides, and the
/// graph stops at a handful of nodes. With `bridge` (and waypoints reached
/// on their own tile) the graph follows the corridor to its end.
#[test]
fn rgl_with_bridge_follows_a_generated_spiral_where_the_paper_rule_stalls() {
    let dir = temp_dir("spiral_bridge");
    let script = r#"
use std::rewards::{sparse}
maze coil = spiral(size: 11, seed: 0)
env coil_grid = grid_maze(coil) { start: from_map  goals: uniform_free  max_steps: 100 }
env field = playground(10, 10) { motion: grid  max_steps: 40 }
let tilo = dqn(hidden: [64, 64], buffer: 50_000, updates_per_step: 2, her: future(4), relabel: rgl_ratio)
agent paper { policy: tilo
  pretrain: 100 episodes in field  freeze: true
  planner: rgl(eta_node: 0.1, eta_edge: 0.2, eta_reach: 1.0, explore_range: 2, explore_patience: 8, explore_around: last_goal) }
agent bridged { policy: tilo
  pretrain: 100 episodes in field  freeze: true
  planner: rgl(eta_node: 0.1, eta_edge: 0.2, eta_reach: 0.5, explore_range: 2, explore_patience: 8, explore_around: last_goal, bridge: true) }
experiment coil_run {
  env: coil_grid
  rewards: sparse
  agents: [paper, bridged]
  seeds: [0]
  budget: 20_000 steps
  every 5_000 steps: evaluate accuracy(goals: 30)
  output: "out"
}
"#;
    write_script(&dir, script);
    let out = reach()
        .current_dir(&dir)
        .args(["run", "small.reach", "--no-plots", "-q"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let metrics = std::fs::read_to_string(dir.join("out/metrics.csv")).unwrap();
    let last = |agent: &str, metric: &str| -> f64 {
        metrics
            .lines()
            .filter(|l| l.contains(&format!(",{agent},")) && l.contains(&format!(",20000,{metric},")))
            .map(|l| l.rsplit(',').next().unwrap().parse::<f64>().unwrap())
            .next()
            .unwrap_or_else(|| panic!("no {metric} of {agent} at 20000: {metrics}"))
    };
    let (paper, bridged) = (last("paper", "accuracy"), last("bridged", "accuracy"));
    let (paper_nodes, bridged_nodes) = (last("paper", "nodes"), last("bridged", "nodes"));
    assert!(
        paper <= 0.5 && paper_nodes <= 12.0,
        "the paper's rule stalls: {paper} with {paper_nodes} nodes"
    );
    assert!(
        bridged >= 0.9,
        "bridged RGL reaches the corridor's goals: {bridged} with {bridged_nodes} nodes"
    );
    assert!(
        bridged_nodes > paper_nodes && bridged_nodes <= 49.0,
        "{bridged_nodes} nodes, at most a node per tile"
    );
}
