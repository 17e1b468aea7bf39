//! What publishing live state costs a run: the same job (seed 0) with
//! publishing off and on, alternately, 9 times each, in one process; a
//! subscriber in this process receives every message over loopback TCP
//! (multicast scouting off). Prints the median wall time of each and the
//! overhead, with the machine's core count, and apart from it the
//! publisher's fixed cost per run (opening zenoh, declaring the snapshot
//! queryable; draining and closing at the end). `cargo bench --bench publish`.
//!
//! Workloads: one RGL seed as the paper runs it (100k interactions, the
//! planning phase steps fast, so per-step costs show most), and flat
//! DQN+HER (20k steps, an update every step). State goes out every 100
//! steps (the default), graphs every 1,000 and at every evaluation.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

use reach::check::{check_source, MemoryLoader};
use reach::live::publish::{PublishOptions, Publisher};
use reach::live::ZenohOptions;
use reach::run::{self, RunOptions};
use zenoh::Wait;

const SCRIPT: &str = r#"
use std::mazes::{four_rooms}
use std::rewards::{sparse}
env maze = grid_maze(four_rooms) { start: from_map  goals: uniform_free  max_steps: 100 }
env field = playground(40, 40) { motion: grid  max_steps: 70 }
agent rgl {
  policy: dqn(hidden: [64, 64], lr: 1e-3, gamma: 0.95, tau: 1e-3, buffer: 100_000, batch: 100,
              updates_per_step: 2, her: future(4), relabel: rgl_ratio)
  pretrain: 100 episodes in field
  freeze: true
  planner: rgl(eta_node: 0.1, eta_edge: 0.2, eta_reach: 1.0, reach_steps: 50, explore_steps: 90,
               explore_range: 5, explore_patience: 8, explore_around: last_goal)
}
agent dqn_her {
  policy: dqn(hidden: [64, 64], batch: 100, buffer: 100_000, her: future(4), input: tilo)
}
experiment rgl_seed {
  env: maze  rewards: sparse  agents: [rgl]  seeds: [0]  budget: 100_000 steps
  every 1_000 steps: evaluate accuracy(goals: 30)
  publish: "reach/bench/rgl"
}
experiment dqn {
  env: maze  rewards: sparse  agents: [dqn_her]  seeds: [0]  budget: 20_000 steps
  every 1_000 steps: evaluate accuracy(goals: 30)
  publish: "reach/bench/dqn"
}
"#;

/// Runs of each kind, alternating.
const RUNS: usize = 9;

const NO_SCOUTING: &str = r#"{ scouting: { multicast: { enabled: false }, gossip: { enabled: false } } }"#;

fn main() {
    let filter: Option<String> = std::env::args().skip(1).find(|a| !a.starts_with("--"));
    let checked = check_source("publish.reach", SCRIPT, &MemoryLoader::default());
    let spec = checked.spec.expect("the bench script checks");
    let opts = RunOptions {
        jobs: 1,
        ..RunOptions::new(".")
    };
    let dir = std::env::temp_dir().join(format!("reach-bench-publish-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temp dir");
    let config = dir.join("z.json5");
    std::fs::write(&config, NO_SCOUTING).expect("the zenoh config is written");
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free port");
    // the subscriber: listens; every publisher connects to it
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let sub_options = ZenohOptions {
        listen: vec![endpoint.clone()],
        config: Some(config.clone()),
        ..ZenohOptions::default()
    };
    let session = reach::live::open(&sub_options).expect("the subscriber's session opens");
    let received = Arc::new(AtomicU64::new(0));
    let counter = received.clone();
    let _sub = session
        .declare_subscriber("reach/**")
        .callback(move |_| {
            counter.fetch_add(1, Ordering::Relaxed);
        })
        .wait()
        .expect("subscribed");
    println!(
        "publishing overhead, 1 job, same seed, off/on alternately x{RUNS}; cores: {}",
        reach::learn::threads::cores()
    );
    for (exp, agent) in [("rgl_seed", "rgl"), ("dqn", "dqn_her")] {
        if filter.as_ref().is_some_and(|f| !exp.contains(f.as_str())) {
            continue;
        }
        let live = PublishOptions::of(
            &spec.experiments[exp],
            None,
            ZenohOptions {
                connect: vec![endpoint.clone()],
                config: Some(config.clone()),
                ..ZenohOptions::default()
            },
        )
        .expect("the experiment publishes");
        // off: the run alone; on: the same run publishing, and separately the
        // publisher's fixed cost (zenoh session and queryable up, then the
        // drain and close at the end), which does not grow with the run
        let (mut off, mut on, mut fixed) = (Vec::new(), Vec::new(), Vec::new());
        let before = received.load(Ordering::Relaxed);
        for _ in 0..RUNS {
            let t = Instant::now();
            let plain = run::run(&spec, exp, &opts).expect("the run runs");
            off.push(t.elapsed().as_secs_f64());
            let t = Instant::now();
            let publisher = Publisher::start(&spec, exp, &[0], &live).expect("publishing starts");
            let started = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let published = run::run_with(&spec, exp, &opts, &publisher).expect("the run runs");
            on.push(t.elapsed().as_secs_f64());
            let t = Instant::now();
            publisher.finish();
            fixed.push(started + t.elapsed().as_secs_f64());
            let evals = |r: &run::Report| r.jobs[0].evals.clone();
            assert_eq!(evals(&plain), evals(&published), "publishing changed the results");
        }
        let messages = (received.load(Ordering::Relaxed) - before) / RUNS as u64;
        let median = |v: &[f64]| {
            let mut v = v.to_vec();
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let fmt = |v: &[f64]| v.iter().map(|s| format!("{s:.3}")).collect::<Vec<_>>().join(", ");
        let (m_off, m_on, m_fixed) = (median(&off), median(&on), median(&fixed));
        // each round's own ratio: an on run against the off run just before
        // it, so drifts of the machine's speed over the bench cancel
        let paired: Vec<f64> = on.iter().zip(&off).map(|(n, f)| n / f).collect();
        println!(
            "{agent:>8}: off median {m_off:.3} s ({}); on median {m_on:.3} s ({}); overhead {:+.2} % \
             of run time (median of the {RUNS} paired ratios {:+.2} %); publisher start + finish \
             {:.0} ms median ({:+.2} % of this run with it); {messages} messages received per run",
            fmt(&off),
            fmt(&on),
            100.0 * (m_on / m_off - 1.0),
            100.0 * (median(&paired) - 1.0),
            1000.0 * m_fixed,
            100.0 * ((m_on + m_fixed) / m_off - 1.0),
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
