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

const SHARDS: [&str; 3] = ["1/3", "2/3", "3/3"];

/// Every file of a results directory a merge writes, with its bytes.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut names = vec![
        "spec.ron",
        "metrics.csv",
        "episodes.csv",
        "accuracy.png",
        "accuracy.svg",
        "sensitivity.png",
        "sensitivity.svg",
    ];
    names.sort();
    names
        .into_iter()
        .map(|n| {
            let bytes = std::fs::read(dir.join(n)).unwrap_or_else(|e| panic!("{}/{n}: {e}", dir.display()));
            (n.to_string(), bytes)
        })
        .collect()
}

#[test]
fn three_shards_merged_equal_the_one_process_run_byte_for_byte() {
    let dir = temp_dir("shards");
    std::fs::write(dir.join("s.reach"), swept()).unwrap();
    run_in(&dir, &["run", "s.reach", "-q", "--out", "whole"]);
    let ids: Vec<String> = String::from_utf8(run_in(&dir, &["jobs", "s.reach"]).stdout)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split('\t').next().unwrap().to_string())
        .collect();
    assert_eq!(ids.len(), 14, "6 points x 2 seeds, and coin's 2 seeds: {ids:?}");
    let mut unique = ids.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), 14, "ids are distinct");
    for (k, shard) in SHARDS.iter().enumerate() {
        let out = format!("shard{k}");
        run_in(&dir, &["run", "s.reach", "-q", "--shard", shard, "--out", &out]);
        // a shard writes its own job files and no tables
        let held: Vec<String> = std::fs::read_dir(dir.join(&out).join("jobs"))
            .unwrap()
            .map(|e| {
                e.unwrap()
                    .file_name()
                    .to_string_lossy()
                    .trim_end_matches(".ron")
                    .to_string()
            })
            .collect();
        let mine: Vec<&String> = ids.iter().skip(k).step_by(3).collect();
        assert_eq!(held.len(), mine.len(), "shard {shard}: {held:?}");
        assert!(
            mine.iter().all(|i| held.contains(i)),
            "shard {shard}: {held:?} vs {mine:?}"
        );
        assert!(!dir.join(&out).join("metrics.csv").exists());
    }
    let merged = run_in(&dir, &["merge", "shard0", "shard1", "shard2", "--out", "merged"]);
    assert!(String::from_utf8_lossy(&merged.stdout).contains("merged 14 jobs"));
    let whole = files(&dir.join("whole"));
    let merged = files(&dir.join("merged"));
    for ((name, a), (_, b)) in whole.iter().zip(&merged) {
        assert!(
            a == b,
            "{name} differs between the one-process run and the merged shards"
        );
    }
    // a merge with a shard missing names the jobs it lacks and exits 1
    let out = reach()
        .current_dir(&dir)
        .args(["merge", "shard0", "shard1", "--out", "partial"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("E1011") && stderr.contains("4 jobs of the run have no complete file"),
        "{stderr}"
    );
    for id in ids.iter().skip(2).step_by(3) {
        assert!(stderr.contains(id.as_str()), "{id} not named: {stderr}");
    }
    // and `--job` runs exactly the jobs named
    run_in(
        &dir,
        &["run", "s.reach", "-q", "--job", &ids[3], &ids[7], "--out", "two"],
    );
    let mut held: Vec<String> = std::fs::read_dir(dir.join("two/jobs"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    held.sort();
    let mut want = vec![format!("{}.ron", ids[3]), format!("{}.ron", ids[7])];
    want.sort();
    assert_eq!(held, want);
}

#[test]
fn bad_shards_and_job_ids_are_refused_clearly() {
    let dir = temp_dir("bad-shard");
    std::fs::write(dir.join("s.reach"), swept()).unwrap();
    for (shard, says) in [
        ("0/3", "K must be between 1 and 3"),
        ("4/3", "K must be between 1 and 3"),
        ("1/0", "cannot be cut into 0 shards"),
        ("1", "write K/N"),
        ("a/b", "write K/N"),
    ] {
        let out = reach()
            .current_dir(&dir)
            .args(["run", "s.reach", "--shard", shard])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "--shard {shard}: {stderr}");
        assert!(stderr.contains(says), "--shard {shard}: {stderr}");
    }
    let out = reach()
        .current_dir(&dir)
        .args(["run", "s.reach", "--job", "0123456789ab"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("E0803") && stderr.contains("--job 0123456789ab"),
        "{stderr}"
    );
    assert!(!dir.join("out").join("jobs").exists(), "nothing ran");
}

#[test]
fn a_resume_over_another_specs_results_is_refused_naming_both_hashes() {
    let dir = temp_dir("other-spec");
    std::fs::write(dir.join("s.reach"), swept()).unwrap();
    run_in(&dir, &["run", "s.reach", "-q", "--shard", "1/3"]);
    let before = read(dir.join("out/spec.ron"));
    std::fs::write(dir.join("s.reach"), swept().replace("[8, 16, 32]", "[8, 16, 64]")).unwrap();
    for args in [
        &["run", "s.reach", "--resume"][..],
        &["run", "s.reach", "--shard", "2/3"][..],
    ] {
        let out = reach().current_dir(&dir).args(args).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains("E1010") && stderr.contains("holds results of another spec"),
            "{stderr}"
        );
        let hashes: Vec<&str> = stderr
            .split_whitespace()
            .filter(|w| w.starts_with("fnv1a64:"))
            .collect();
        assert_eq!(hashes.len(), 2, "{stderr}");
        assert_ne!(
            hashes[0].trim_end_matches(','),
            hashes[1].trim_end_matches(','),
            "{stderr}"
        );
    }
    // nothing was replaced
    assert_eq!(read(dir.join("out/spec.ron")), before);
}

/// A small deterministic generator for the kill moments.
struct Moments(u64);

impl Moments {
    fn next(&mut self) -> f64 {
        // xorshift64*
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn a_run_killed_at_five_random_moments_resumes_to_the_same_bytes() {
    let dir = temp_dir("kill");
    std::fs::write(dir.join("s.reach"), swept()).unwrap();
    let started = std::time::Instant::now();
    run_in(&dir, &["run", "s.reach", "-q", "--jobs", "2", "--out", "whole"]);
    let whole_time = started.elapsed();
    let whole = files(&dir.join("whole"));
    let mut moments = Moments(0x5EED_0022);
    let mut kept_some = false;
    for k in 0..5 {
        let out = format!("killed{k}");
        let wait = whole_time.mul_f64(moments.next());
        let mut child = reach()
            .current_dir(&dir)
            .args(["run", "s.reach", "-q", "--jobs", "2", "--out", &out])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(wait);
        let _ = child.kill(); // SIGKILL
        let _ = child.wait();
        let finished = std::fs::read_dir(dir.join(&out).join("jobs")).map_or(0, |d| d.count());
        kept_some |= finished > 0 && finished < 14;
        let resumed = run_in(&dir, &["run", "s.reach", "--resume", "--jobs", "2", "--out", &out]);
        let said = String::from_utf8_lossy(&resumed.stdout);
        if finished > 0 {
            assert!(
                said.contains("from an earlier run (--resume)"),
                "kill {k} at {wait:?}: {said}"
            );
        }
        let again = files(&dir.join(&out));
        for ((name, a), (_, b)) in whole.iter().zip(&again) {
            assert!(
                a == b,
                "kill {k} at {wait:?} ({finished} jobs kept): {name} differs after resuming"
            );
        }
    }
    assert!(
        kept_some,
        "no kill fell between the first and the last job: the moments test nothing"
    );
}

#[test]
fn zip_pairs_values_and_an_env_axis_reaches_every_agent() {
    let dir = temp_dir("zip");
    let script = format!(
        r#"{HEAD}
agent quick {{
  policy: dqn(batch: 16, her: future(4), input: tilo)
}}
experiment small {{
  env: field
  rewards: sparse
  agents: [quick, coin]
  seeds: [3]
  budget: 200 steps
  every 100 steps: evaluate accuracy(goals: 3)
  output: "out"
  sweep zip {{
    quick.policy.lr: [1e-3, 3e-3]
    field.max_steps: [10, 30]
  }}
}}
"#
    );
    std::fs::write(dir.join("s.reach"), script).unwrap();
    let listed = String::from_utf8(run_in(&dir, &["jobs", "s.reach"]).stdout).unwrap();
    let points: Vec<&str> = listed.lines().skip(1).map(|l| l.split('\t').nth(4).unwrap()).collect();
    // zip: two points for quick; coin is touched by the env axis alone
    assert_eq!(
        points,
        [
            "quick.policy.lr=0.001 field.max_steps=10",
            "quick.policy.lr=0.003 field.max_steps=30",
            "field.max_steps=10",
            "field.max_steps=30",
        ],
        "{listed}"
    );
    run_in(&dir, &["run", "s.reach", "-q"]);
    let episodes = read(dir.join("out/episodes.csv"));
    // the env's max_steps took effect: no episode of a max_steps 10 point is longer
    for line in episodes.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let length: u32 = f[7].parse().unwrap();
        assert!(length <= f[2].parse().unwrap(), "{line}");
    }
    assert!(
        episodes
            .lines()
            .any(|l| l.split(',').nth(2) == Some("30") && l.split(',').nth(7).unwrap().parse::<u32>().unwrap() > 10),
        "a max_steps 30 point has an episode longer than 10 steps:\n{episodes}"
    );
}
