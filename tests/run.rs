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
    assert!(episodes.starts_with("agent,seed,phase,episode,step,length,reward,reached,end\n"));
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
  max_steps: 30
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
    // episodes.csv says why each episode ended. Pretraining episodes end at
    // the goal or at the field's max_steps (30); the planner's tasks end when
    // the planner ends them (reach_steps per subgoal, explore_steps), not at
    // the maze's max_steps (30), as in the RGL paper's protocol
    let episodes = std::fs::read_to_string(dir.join("out/episodes.csv")).unwrap();
    let rows: Vec<Vec<&str>> = episodes.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert!(episodes.starts_with("agent,seed,phase,episode,step,length,reward,reached,end\n"));
    for r in &rows {
        let (phase, length, reached, end) = (r[2], r[5].parse::<u32>().unwrap(), r[7], r[8]);
        match phase {
            "pretrain" => assert!(
                (end == "goal" && reached == "true") || (end == "timeout" && length == 30),
                "{r:?}"
            ),
            "plan" => assert!(end == "planner" || end == "budget", "{r:?}"),
            _ => panic!("a phase of its own: {r:?}"),
        }
    }
    assert!(rows.iter().any(|r| r[8] == "goal") && rows.iter().any(|r| r[8] == "timeout"));
    let planned: Vec<&Vec<&str>> = rows.iter().filter(|r| r[2] == "plan").collect();
    assert!(planned.len() > 10, "{episodes}");
    assert_eq!(planned.last().unwrap()[8], "budget", "the budget ends the last task");
    assert!(
        planned
            .iter()
            .any(|r| r[8] == "planner" && r[5].parse::<u32>().unwrap() > 30),
        "a task outlasts the env's max_steps:\n{episodes}"
    );
    // so the maze's max_steps changes nothing for this planner agent (its
    // test episodes, too, end when the planner gives up)
    let longer = dir.join("longer");
    std::fs::create_dir_all(&longer).unwrap();
    write_script(
        &longer,
        &PLANNING.replace("max_steps: 30\n}\nenv field", "max_steps: 300\n}\nenv field"),
    );
    let out = reach()
        .current_dir(&longer)
        .args(["run", "small.reach", "-q", "--no-plots"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let spec = std::fs::read_to_string(longer.join("out/spec.ron")).unwrap();
    assert!(spec.contains("\"max_steps\": Int(300)"), "{spec}");
    assert_eq!(
        std::fs::read_to_string(longer.join("out/metrics.csv")).unwrap(),
        metrics
    );
    assert_eq!(
        std::fs::read_to_string(longer.join("out/episodes.csv")).unwrap(),
        episodes
    );
    // the same spec and seed again, from the run's own spec.ron: the same bytes
    run(&["run", "out/spec.ron", "--out", "again", "-q", "--no-plots"]);
    let again = std::fs::read_to_string(dir.join("again/metrics.csv")).unwrap();
    assert_eq!(metrics, again, "same spec, same seed, same metrics.csv");
    let again = std::fs::read_to_string(dir.join("again/episodes.csv")).unwrap();
    assert_eq!(episodes, again, "same spec, same seed, same episodes.csv");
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
fn trajectories_are_drawn_over_the_maze_and_change_no_metric() {
    let dir = temp_dir("trajectories");
    let with = PLANNING.replace(
        "  every 1500 steps: snapshot graph\n",
        "  every 1500 steps: snapshot graph\n  every 1500 steps: snapshot trajectories(episodes: 3)\n",
    );
    assert_ne!(with, PLANNING);
    write_script(&dir, &with);
    let run = |args: &[&str]| {
        let out = reach().current_dir(&dir).args(args).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    };
    run(&["run", "small.reach", "-q"]);
    std::fs::write(dir.join("without.reach"), PLANNING).unwrap();
    run(&["run", "without.reach", "--out", "without", "-q"]);
    let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
    // the test episodes draw from a stream of their own: every result is as without them
    assert_eq!(read("out/metrics.csv"), read("without/metrics.csv"));
    assert_eq!(read("out/episodes.csv"), read("without/episodes.csv"));
    assert!(!dir.join("without/trajectories").exists());
    for step in [0, 1500, 3000] {
        for ext in ["png", "svg"] {
            let f = format!("out/trajectories/rgl-seed0-step{step}.{ext}");
            assert!(dir.join(&f).exists(), "{f} missing");
        }
    }
    let svg = read("out/trajectories/rgl-seed0-step3000.svg");
    assert!(svg.contains("plan: rgl seed 0, test episodes at step 3000"), "{svg}");
    for (k, colour) in ["#1E88E5", "#8E24AA", "#00ACC1"].iter().enumerate() {
        // each episode's path is a polyline of its colour, and a key names it
        let path = svg
            .split("<polyline")
            .filter(|p| p.contains(&format!("stroke=\"{colour}\"")))
            .map(|p| {
                p.split("points=\"")
                    .nth(1)
                    .unwrap_or("")
                    .split('"')
                    .next()
                    .unwrap_or("")
                    .split_whitespace()
                    .count()
            })
            .max()
            .unwrap_or(0);
        assert!(
            path > 2,
            "episode {} is a path of its colour {colour} ({path} points)",
            k + 1
        );
        assert!(svg.contains(&format!("episode {}: ", k + 1)), "{svg}");
    }
    assert!(!svg.contains("episode 4: "), "three episodes asked for");
    assert!(
        svg.contains("where an episode began") && svg.contains("start tile"),
        "{svg}"
    );
    // the graph snapshot's title and legend
    let graph = read("out/graphs/rgl-seed0-step3000.svg");
    for text in [
        "plan: rgl seed 0, graph at step 3000",
        " nodes",
        " finite edges",
        "pruned or failed edge",
        "(weight +inf)",
        "wall",
        "start tile",
    ] {
        assert!(graph.contains(text), "the graph picture lacks `{text}`:\n{graph}");
    }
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
            .filter(|l| l.contains(",pretrain,") && l.split(',').nth(7) == Some("true"))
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

/// A random agent on a small city, measured in one test episode and in 30.
const ROUTES: &str = r#"
use std::rewards::{traffic_rules_probabilistic}
road city = grid(4, 4) {
  targets: pick(3)
  start: random_free
}
env deliveries = road_env(city) { observation: direction  max_steps: 12 }
agent coin {
  policy: random
}
experiment one {
  env: deliveries
  rewards: traffic_rules_probabilistic
  agents: [coin]
  seeds: [0]
  budget: 100 steps
  every 100 steps: evaluate score(episodes: 1)
  output: "one"
}
experiment many {
  env: deliveries
  rewards: traffic_rules_probabilistic
  agents: [coin]
  seeds: [0]
  budget: 100 steps
  every 100 steps: evaluate score(episodes: 30)
  output: "many"
}
"#;

#[test]
fn a_route_picture_shows_a_test_episode_that_collected_targets_and_a_legend() {
    let dir = temp_dir("routes");
    write_script(&dir, ROUTES);
    let out = reach()
        .current_dir(&dir)
        .args(["run", "small.reach", "-q"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
    // both evaluations begin with the same episode (one seed, one stream): it collects nothing
    let one = read("one/routes/coin-seed0.svg");
    assert!(
        one.contains("one: coin seed 0, test at step 100: 0 of 3 targets collected"),
        "{one}"
    );
    assert!(
        one.contains("no target was collected in the one test episode of the evaluation at step 100"),
        "{one}"
    );
    // of 30 episodes, one that collected a target is drawn
    let many = read("many/routes/coin-seed0.svg");
    let title = many
        .split("many: coin seed 0, test at step 100: ")
        .nth(1)
        .unwrap_or_else(|| panic!("no title:\n{many}"));
    let collected: u32 = title.split(' ').next().unwrap_or("").parse().unwrap_or(0);
    assert!(
        collected > 0,
        "a test episode that collected a target: {}",
        &title[..40.min(title.len())]
    );
    assert!(
        many.contains(
            "of the 30 test episodes of the evaluation at step 100, the first that collected the most targets"
        ),
        "{many}"
    );
    for key in [
        "road",
        "route taken",
        "target at the start",
        "start",
        "where the episode ended",
    ] {
        assert!(many.contains(&format!("\n{key}\n</text>")), "no key `{key}`:\n{many}");
    }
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

#[test]
fn a_job_that_stops_stepping_is_stopped_by_the_stall_guard_and_keeps_its_rows() {
    let dir = temp_dir("stall_guard");
    // PO-RGL's first graph on 3,000 goals: 9 M distances without an env step
    let script = r#"
use std::mazes::{four_rooms}
env g = grid_maze(four_rooms) { start: from_map  goals: uniform_free  max_steps: 50 }
agent po {
  policy: dqn(hidden: [16], buffer: 1000, batch: 16)
  planner: po_rgl(nodes: 3000)
}
agent flat { policy: dqn(hidden: [16], buffer: 1000, batch: 16) }
experiment s {
  env: g
  agents: [po, flat]
  seeds: [0]
  budget: 400 steps
  every 200 steps: evaluate accuracy(goals: 2)
  output: "out"
}
"#;
    let path = write_script(&dir, script);
    let started = std::time::Instant::now();
    let out = reach()
        .current_dir(&dir)
        .arg("run")
        .arg(&path)
        .args(["--no-plots", "-q", "--jobs", "2", "--stall-limit", "1"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        started.elapsed() < std::time::Duration::from_secs(60),
        "stopped soon after the limit"
    );
    assert!(stderr.contains("error[E1009]"), "{stderr}");
    assert!(
        stderr.contains("agent `po` seed 0: no env step for 1 s: stopped"),
        "{stderr}"
    );
    assert!(stderr.contains("planner po_rgl with"), "where it was: {stderr}");
    assert!(!stderr.contains("agent `flat` seed 0: no env step"), "{stderr}");
    // the stalled job's rows so far, and the other job's whole run, are kept
    let metrics = std::fs::read_to_string(dir.join("out/metrics.csv")).unwrap();
    assert!(metrics.contains("s,g,po,0,0,accuracy,"), "{metrics}");
    for step in [0, 200, 400] {
        assert!(metrics.contains(&format!("s,g,flat,0,{step},accuracy,")), "{metrics}");
    }
    let episodes = std::fs::read_to_string(dir.join("out/episodes.csv")).unwrap();
    assert!(episodes.lines().any(|l| l.starts_with("flat,0,train,")), "{episodes}");
}

#[test]
fn a_policy_frozen_untrained_and_a_graph_that_never_grows_are_warned_at_run_time() {
    let dir = temp_dir("run_warnings");
    // two pretraining episodes of 10 steps never fill a batch of 100: no update
    let script = r#"
use std::mazes::{four_rooms}
env g = grid_maze(four_rooms) { start: from_map  goals: uniform_free  max_steps: 50 }
env field = playground(10, 10) { motion: grid  max_steps: 10 }
agent rgl {
  policy: dqn(hidden: [16], buffer: 1000, batch: 100)
  pretrain: 2 episodes in field
  freeze: true
  planner: rgl(eta_node: 0.1, eta_edge: 0.2)
}
experiment w {
  env: g
  agents: [rgl]
  seeds: [0]
  budget: 2000 steps
  every 1000 steps: evaluate accuracy(goals: 2)
  output: "out"
}
"#;
    let path = write_script(&dir, script);
    let out = reach()
        .current_dir(&dir)
        .arg("run")
        .arg(&path)
        .args(["--no-plots", "-q"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "warnings do not fail the run: {stderr}");
    assert!(
        stderr.contains("warning[W1004]: experiment `w`: agent `rgl` seed 0: its policy is frozen after pretraining that made no update (20 steps)"),
        "{stderr}"
    );
    assert!(
        stderr.contains(
            "warning[W1005]: experiment `w`: agent `rgl` seed 0: after a quarter of its planning steps (step 5"
        ),
        "{stderr}"
    );
    assert!(stderr.contains("graph has 1 node and no finite edge"), "{stderr}");
    assert!(
        stderr.contains(&format!("{}:5:7", path.display())),
        "located at the agent: {stderr}"
    );
}
/// Random walks in a field whose border ends the episode.
const BUMPY: &str = r#"
rewards bumpy {
  each step: -1
  on reach goal: 0, end
  on hit wall: -1, end
}
env field = playground(6, 6) {
  motion: grid
  max_steps: 8
}
agent coin {
  policy: random
}
experiment walk {
  env: field
  rewards: bumpy
  agents: [coin]
  seeds: [0, 1]
  budget: 2_000 steps
}
"#;

/// Cancels the run (its flag) at step `at` of the first job.
struct CancelAt {
    flag: std::sync::Arc<std::sync::atomic::AtomicBool>,
    at: u64,
}

impl reach::run::Sink for CancelAt {
    fn event(&self, _: &reach::run::JobId<'_>, event: &reach::run::Event<'_>) {
        if matches!(event, reach::run::Event::Step { step } if *step == self.at) {
            self.flag.store(true, std::sync::atomic::Ordering::SeqCst);
        }
    }
}

#[test]
fn episodes_csv_says_why_each_episode_ended() {
    use std::sync::atomic::AtomicBool;
    use std::sync::Arc;
    let checked = reach::check::check_source("walk.reach", BUMPY, &reach::check::MemoryLoader::new());
    let spec = checked.spec.expect("the script checks");
    let ends = |dir: &Path, cancel_at: Option<u64>| -> Vec<Vec<String>> {
        let flag = Arc::new(AtomicBool::new(false));
        let opts = reach::results::Options {
            run: reach::run::RunOptions {
                jobs: 1,
                cancel: Some(flag.clone()),
                ..reach::run::RunOptions::new(".")
            },
            output: Some(dir.to_path_buf()),
            plots: false,
            progress: false,
            ..reach::results::Options::new(".")
        };
        let sink = CancelAt {
            flag,
            at: cancel_at.unwrap_or(u64::MAX),
        };
        reach::results::run_with(&spec, "walk", &opts, &sink).expect("the run");
        let csv = std::fs::read_to_string(dir.join("episodes.csv")).expect("episodes.csv");
        assert!(csv.starts_with("agent,seed,phase,episode,step,length,reward,reached,end\n"));
        csv.lines()
            .skip(1)
            .map(|l| l.split(',').map(str::to_string).collect())
            .collect()
    };
    let rows = ends(&temp_dir("ends"), None);
    for r in &rows {
        let (length, reached, end) = (r[5].parse::<u32>().unwrap(), r[7].as_str(), r[8].as_str());
        match end {
            "goal" => assert_eq!(reached, "true", "{r:?}"),
            // the border ends an episode by a rule: an event, not the goal
            "event" => assert_eq!(reached, "false", "{r:?}"),
            "timeout" => assert_eq!(length, 8, "{r:?}"),
            "budget" => assert_eq!(r[4], "2000", "{r:?}"),
            _ => panic!("{r:?}"),
        }
    }
    for end in ["goal", "event", "timeout"] {
        assert!(rows.iter().any(|r| r[8] == end), "no `{end}` row: {rows:?}");
    }
    // the last episode of each seed is cut by the budget, unless it ended by itself there
    for seed in ["0", "1"] {
        let last = rows.iter().rev().find(|r| r[1] == seed).unwrap();
        assert!(last[4] == "2000" && ["budget", "goal", "event", "timeout"].contains(&last[8].as_str()));
    }
    // cancelled inside an episode of the first seed (one step before a long
    // one ends): that episode says so, and the second seed, never begun, is
    // left out
    let inside = rows
        .iter()
        .find(|r| r[1] == "0" && r[5].parse::<u32>().unwrap() >= 3 && r[4].parse::<u64>().unwrap() > 500)
        .map(|r| r[4].parse::<u64>().unwrap() - 1)
        .expect("a long episode");
    let cut = ends(&temp_dir("ends-cancelled"), Some(inside));
    let last = cut.last().unwrap();
    assert!(cut.iter().all(|r| r[1] == "0"), "{cut:?}");
    assert_eq!(
        (last[4].as_str(), last[8].as_str()),
        (inside.to_string().as_str(), "cancelled"),
        "{last:?}"
    );
    assert_eq!(
        cut[..cut.len() - 1],
        rows[..cut.len() - 1],
        "the rows before are the whole run's"
    );
}

#[test]
fn output_is_relative_to_the_script_and_a_spec_ron_repeats_its_run_in_place() {
    let dir = temp_dir("relative");
    let sub = dir.join("sub");
    std::fs::create_dir_all(&sub).unwrap();
    write_script(&sub, SCRIPT);
    let run = |cwd: &Path, args: &[&str]| {
        let out = reach().current_dir(cwd).args(args).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    // `output: "out"` is next to the script, wherever reach runs from
    let said = run(&dir, &["run", "sub/small.reach", "--no-plots"]);
    assert!(said.contains("wrote sub/out/metrics.csv"), "{said}");
    assert!(sub.join("out/metrics.csv").is_file());
    assert!(!dir.join("out").exists(), "written relative to the working directory");
    // --out is a path of the command line: relative to the working directory
    run(&dir, &["run", "sub/small.reach", "--out", "here", "-q", "--no-plots"]);
    assert!(dir.join("here/metrics.csv").is_file() && !sub.join("here").exists());
    // the spec.ron of a run names its own directory as the output, so running
    // it repeats the run in place: the same bytes, nothing nested
    let results = sub.join("out");
    let spec = std::fs::read_to_string(results.join("spec.ron")).unwrap();
    assert!(spec.contains("output: Some(\".\")"), "{spec}");
    let tables = || ["metrics.csv", "episodes.csv", "spec.ron"].map(|f| std::fs::read(results.join(f)).unwrap());
    let before = tables();
    run(&dir, &["run", "sub/out/spec.ron", "-q", "--no-plots"]);
    assert_eq!(tables(), before, "the repeat wrote other bytes");
    run(&results, &["run", "spec.ron", "-q", "--no-plots"]);
    assert_eq!(tables(), before, "the repeat from its own directory wrote other bytes");
    for nested in ["out", "sub", "here"] {
        assert!(!results.join(nested).exists(), "{nested} nested in the results");
    }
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
