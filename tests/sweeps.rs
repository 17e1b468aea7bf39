//! Sweeps, jobs as the unit, merging and resuming (issue 22), end to end
//! through the `reach` binary.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn reach() -> Command {
    Command::new(env!("CARGO_BIN_EXE_reach"))
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("reach-sweeps-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run_in(dir: &Path, args: &[&str]) -> Output {
    let out = reach().current_dir(dir).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "reach {args:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn read(path: impl AsRef<Path>) -> String {
    std::fs::read_to_string(path.as_ref()).unwrap_or_else(|e| panic!("{}: {e}", path.as_ref().display()))
}

const HEAD: &str = r#"
use std::rewards::{sparse}
env field = playground(8, 8) {
  motion: grid
  max_steps: 20
}
agent coin {
  policy: random
}
"#;

/// A 2 × 3 sweep of `quick`'s learning rate and batch, besides `coin`.
fn swept() -> String {
    format!(
        r#"{HEAD}
agent quick {{
  policy: dqn(batch: 16, her: future(4), input: tilo)
  pretrain: 5 episodes in field
}}
experiment small {{
  env: field
  rewards: sparse
  agents: [quick, coin]
  seeds: 0..2
  budget: 400 steps
  every 200 steps: evaluate accuracy(goals: 5)
  output: "out"
  sweep {{
    quick.policy.lr: [1e-3, 3e-3]
    quick.policy.batch: [8, 16, 32]
  }}
}}
"#
    )
}

const POINTS: [(&str, &str); 6] = [
    ("0.001", "8"),
    ("0.001", "16"),
    ("0.001", "32"),
    ("0.003", "8"),
    ("0.003", "16"),
    ("0.003", "32"),
];

/// The same six points as six agents written by hand.
fn by_hand() -> String {
    let mut agents = String::new();
    let mut names = Vec::new();
    for (k, (lr, batch)) in POINTS.iter().enumerate() {
        agents.push_str(&format!(
            "agent quick{k} {{\n  policy: dqn(batch: {batch}, lr: {lr}, her: future(4), input: tilo)\n  pretrain: 5 episodes in field\n}}\n"
        ));
        names.push(format!("quick{k}"));
    }
    format!(
        r#"{HEAD}
{agents}
experiment small {{
  env: field
  rewards: sparse
  agents: [{}, coin]
  seeds: 0..2
  budget: 400 steps
  every 200 steps: evaluate accuracy(goals: 5)
  output: "out"
}}
"#,
        names.join(", ")
    )
}

/// Rows of a table whose `agent`-and-sweep columns (at `at`, `width` of
/// them) match `key`, with those columns removed.
fn rows(table: &str, at: usize, width: usize, key: &[&str]) -> Vec<String> {
    table
        .lines()
        .skip(1)
        .filter_map(|line| {
            let fields: Vec<&str> = line.split(',').collect();
            (fields[at..at + width] == *key).then(|| {
                let mut rest = fields[..at].to_vec();
                rest.extend(&fields[at + width..]);
                rest.join(",")
            })
        })
        .collect()
}

#[test]
fn a_two_by_three_sweep_equals_six_hand_written_agents_byte_for_byte() {
    let dir = temp_dir("sweep");
    std::fs::create_dir_all(dir.join("a")).unwrap();
    std::fs::create_dir_all(dir.join("b")).unwrap();
    std::fs::write(dir.join("a/s.reach"), swept()).unwrap();
    std::fs::write(dir.join("b/s.reach"), by_hand()).unwrap();
    run_in(&dir.join("a"), &["run", "s.reach", "-q"]);
    run_in(&dir.join("b"), &["run", "s.reach", "-q"]);
    let metrics = read(dir.join("a/out/metrics.csv"));
    let episodes = read(dir.join("a/out/episodes.csv"));
    let hand_metrics = read(dir.join("b/out/metrics.csv"));
    let hand_episodes = read(dir.join("b/out/episodes.csv"));
    assert_eq!(
        metrics.lines().next(),
        Some("experiment,env,agent,quick.policy.lr,quick.policy.batch,seed,step,metric,value")
    );
    assert_eq!(
        episodes.lines().next(),
        Some("agent,quick.policy.lr,quick.policy.batch,seed,phase,episode,step,length,reward,reached,end")
    );
    // six labelled series of quick, and coin once with empty sweep columns
    let mut series: Vec<String> = metrics
        .lines()
        .skip(1)
        .map(|l| l.split(',').skip(2).take(3).collect::<Vec<_>>().join(","))
        .collect();
    series.dedup();
    let mut expected: Vec<String> = POINTS.iter().map(|(lr, b)| format!("quick,{lr},{b}")).collect();
    expected.push("coin,,".into());
    assert_eq!(series, expected);
    for (k, (lr, batch)) in POINTS.iter().enumerate() {
        let name = format!("quick{k}");
        let swept_rows = rows(&metrics, 2, 3, &["quick", lr, batch]);
        assert!(swept_rows.len() >= 8, "point {k}: {swept_rows:?}");
        assert_eq!(swept_rows, rows(&hand_metrics, 2, 1, &[&name]), "metrics of point {k}");
        let swept_eps = rows(&episodes, 0, 3, &["quick", lr, batch]);
        assert!(!swept_eps.is_empty());
        assert_eq!(swept_eps, rows(&hand_episodes, 0, 1, &[&name]), "episodes of point {k}");
    }
    assert_eq!(
        rows(&metrics, 2, 3, &["coin", "", ""]),
        rows(&hand_metrics, 2, 1, &["coin"])
    );
    // the rows differ between points: the sweep did change the learner
    assert_ne!(
        rows(&metrics, 2, 3, &["quick", "0.001", "8"]),
        rows(&metrics, 2, 3, &["quick", "0.003", "32"])
    );
    // spec.ron holds the sweep's values
    let spec = read(dir.join("a/out/spec.ron"));
    assert!(spec.contains("name: \"quick.policy.lr\""), "{spec}");
    assert!(spec.contains("values: [\n") || spec.contains("values: ["), "{spec}");
}
