//! The `skill_graph` planner (IM-DSG) through whole jobs on a tiny grid
//! world: its graph grows from novelty, its policy learns as it plans, and
//! the same seed writes the same CSV bytes.

use std::path::PathBuf;
use std::process::Command;

use reach::check::{check_source, MemoryLoader};
use reach::run::{self, RunOptions};
use reach::spec::Spec;

const SCRIPT: &str = r#"
use std::rewards::{minigrid_novelty}
env keys = grid_world(door_key(5)) { goal: observation, max_steps: 40 }
agent dsg {
  policy: dqn(hidden: [32], batch: 16, buffer: 5000, input: concat, her: none, epsilon_period: 1000)
  novelty: count()
  planner: skill_graph(horizon: 20)
}
experiment e {
  env: keys
  rewards: minigrid_novelty
  agents: [dsg]
  budget: 1200 steps
  every 600 steps: evaluate goal_rate(episodes: 3)
  output: "out"
}
"#;

fn spec() -> Spec {
    let checked = check_source("skill.reach", SCRIPT, &MemoryLoader::default());
    assert!(checked.diagnostics.is_empty(), "{:#?}", checked.diagnostics);
    checked.spec.expect("the script checks")
}

#[test]
fn the_skill_graph_grows_nodes_from_novelty_and_its_policy_learns_as_it_plans() {
    let opts = RunOptions {
        jobs: 1,
        ..RunOptions::new(".")
    };
    let (out, trained) = run::train_with(&spec(), "e", "dsg", 0, &opts, &run::events::Quiet).expect("training runs");
    assert!(out.error.is_none(), "{:?}", out.error);
    assert_eq!(out.steps, 1200);
    let planner = trained.planner.expect("a planner");
    let skill = planner.skill().expect("a skill_graph planner");
    let graph = &skill.graph;
    // the start's node, then at most one node per task by eq. 8
    let tasks = out.episodes.iter().filter(|e| e.phase == "plan").count();
    assert!(tasks >= 1200 / 40, "{tasks} tasks");
    assert!(graph.len() >= 5, "{} nodes after {tasks} tasks", graph.len());
    assert!(graph.len() <= tasks + 1, "{} nodes after {tasks} tasks", graph.len());
    // every node is a distinct state: no classifier accepts another node's subgoal
    for (i, a) in graph.nodes.iter().enumerate() {
        for (j, b) in graph.nodes.iter().enumerate() {
            assert_eq!(a.classifier.accepts(&b.goal), i == j, "nodes {i} and {j}");
        }
    }
    // the agent walks through its nodes: visits counted, transitions made edges
    assert!(graph.nodes.iter().any(|n| n.visits > 0));
    let edges = (0..graph.len())
        .flat_map(|i| (0..graph.len()).map(move |j| (i, j)))
        .filter(|&(i, j)| graph.has_edge(i, j))
        .count();
    assert!(edges > 0, "no edge among {} nodes", graph.len());
    // the published mirror holds the same nodes and edges
    assert_eq!(planner.graph().node_count(), graph.len());
    assert_eq!(planner.graph().edge_count(), edges);
    // the policy learnt while planning (it is not frozen, as other planners' are)
    assert!(out.updates > 0, "no update");
    // expansion probabilities of eq. 4 sum to 1 over the last candidates
    let total: f64 = skill.expansion.iter().sum();
    assert!((total - 1.0).abs() < 1e-9, "{:?}", skill.expansion);
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("reach-skill-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    dir
}

#[test]
fn the_same_seed_writes_the_same_csv_bytes() {
    let dir = temp_dir("bytes");
    std::fs::write(dir.join("skill.reach"), SCRIPT).expect("the script is written");
    let run = |out: &str| {
        let status = Command::new(env!("CARGO_BIN_EXE_reach"))
            .current_dir(&dir)
            .args(["run", "skill.reach", "-q", "--out", out])
            .output()
            .expect("reach runs");
        assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    };
    run("a");
    run("b");
    for file in ["metrics.csv", "episodes.csv"] {
        let a = std::fs::read(dir.join("a").join(file)).expect("written");
        let b = std::fs::read(dir.join("b").join(file)).expect("written");
        assert!(!a.is_empty());
        assert_eq!(a, b, "{file} differs between two runs of one seed");
    }
    let metrics = std::fs::read_to_string(dir.join("a/metrics.csv")).expect("written");
    let nodes = metrics
        .lines()
        .find(|l| l.contains(",1200,nodes,"))
        .and_then(|l| l.rsplit(',').next())
        .and_then(|v| v.parse::<f64>().ok())
        .expect("a node count at the last evaluation");
    assert!(nodes >= 5.0, "{metrics}");
    let _ = std::fs::remove_dir_all(&dir);
}
