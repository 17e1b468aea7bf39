//! One PPO update at the TurtleBot study's size (`std::agents::turtle_ppo`: 366 inputs, actor
//! and critic 256-256 ReLU, 4 actions; a rollout of 500 steps, 50 epochs of minibatches of 64,
//! Adam 2e-4, clip 0.2, value coefficient 0.5, gradients clipped to norm 0.5), one thread,
//! beside an anchor on the same settings measured in the same run, alternately:
//! `benches/anchors/bench_jax_ppo.py` with the turtle's sizes (jit over the whole update, the
//! fastest form JAX offers), from the Python at `REACH_JAX_PYTHON` or `target/anchors`. Prints
//! the machine (cores, CPU model, load before and after), every timing and the medians' ratio.
//!
//! Run with `cargo bench --bench turtle_ppo` (`-- ROUNDS`, default 3 rounds of 3 updates each).

use std::time::Instant;

use rand::{Rng as _, SeedableRng};

use reach::env::{ActionSpace, Rng};
use reach::learn::input::{GoalInput, Layout};
use reach::learn::learner::{ActionBuf, Experience, Learner, Spaces};
use reach::learn::net::Activation;
use reach::learn::pg::{Pg, PgConfig, PgKind};
use reach::learn::threads;

const OBS: usize = 366;
const STEPS: usize = 500;
const EPOCHS: usize = 50;
const MINIBATCH: usize = 64;

fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|l| l.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

/// `turtle_ppo` holding a full rollout of 500 steps of random observations in [-1, 1].
fn turtle_ppo() -> Pg {
    let cfg = PgConfig {
        kind: PgKind::Ppo,
        hidden: vec![256, 256],
        activation: Activation::Relu,
        lr: 2e-4,
        gamma: 0.99,
        gae_lambda: 0.95,
        clip: 0.2,
        // one more than we feed, so that the update is ours to time
        n_steps: STEPS + 1,
        epochs: EPOCHS,
        batch: MINIBATCH,
        value_coef: 0.5,
        entropy_coef: 0.0,
        max_grad_norm: 0.5,
        input: GoalInput::State,
    };
    let spaces = Spaces {
        layout: Layout {
            state_dim: OBS,
            goal_dims: vec![2],
        },
        action: ActionSpace::Discrete(4),
    };
    let mut rng = Rng::seed_from_u64(0);
    let mut p = Pg::new(cfg, spaces, &mut rng).expect("a PPO learner");
    let mut act = ActionBuf::new(ActionSpace::Discrete(4));
    let mut data = Rng::seed_from_u64(1);
    let mut obs: Vec<f32> = (0..OBS).map(|_| data.random_range(-1.0f32..1.0)).collect();
    let goal = [0.0f32; 2];
    for k in 0..STEPS {
        let next: Vec<f32> = (0..OBS).map(|_| data.random_range(-1.0f32..1.0)).collect();
        p.act(&obs, &goal, true, &mut data, &mut act);
        let mut stored = Vec::new();
        act.stored(ActionSpace::Discrete(4), &mut stored);
        p.observe(
            &Experience {
                observation: &obs,
                goal: &goal,
                action: &stored,
                reward: data.random_range(-10.0f32..10.0),
                next_observation: &next,
                achieved_next: &goal,
                terminal: k % 100 == 99,
                truncated: false,
            },
            &mut data,
        )
        .expect("observed");
        obs = next;
    }
    assert_eq!(p.rollout_len(), STEPS);
    p
}

/// The anchor's median update in milliseconds, or why there is none.
fn jax_update_ms() -> Result<f64, String> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let python = std::env::var_os("REACH_JAX_PYTHON")
        .map(std::path::PathBuf::from)
        .into_iter()
        .chain(["target/anchors/bin/python", "../../main/target/anchors/bin/python"].map(|p| root.join(p)))
        .find(|p| p.exists())
        .ok_or("no Python with JAX (set REACH_JAX_PYTHON, or make target/anchors)")?;
    let out = std::process::Command::new(&python)
        .arg(root.join("benches/anchors/bench_jax_ppo.py"))
        .args(["--threads", "1", "--trials", "3", "--steps", "500", "--minibatch", "64"])
        .args([
            "--epochs",
            "50",
            "--obs",
            "366",
            "--hidden",
            "256",
            "--activation",
            "relu",
        ])
        .output()
        .map_err(|e| format!("could not run {}: {e}", python.display()))?;
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    if !out.status.success() {
        return Err(format!(
            "{} failed: {}",
            python.display(),
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    eprint!("{text}");
    text.lines()
        .find_map(|l| l.strip_prefix("jax_ppo_update_us "))
        .and_then(|v| v.trim().parse::<f64>().ok())
        .map(|us| us / 1e3)
        .ok_or_else(|| format!("no median in the script's output:\n{text}"))
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let rounds: usize = std::env::args().skip(1).find_map(|a| a.parse().ok()).unwrap_or(3);
    threads::set_compute_threads(1);
    eprintln!(
        "turtle PPO update (366-256-256-4, 500 steps x 50 epochs, minibatch 64, one thread) on {}; load {}",
        threads::host(),
        load()
    );
    let mut p = turtle_ppo();
    let mut rng = Rng::seed_from_u64(9);
    p.update(0.0, &mut rng).expect("a warm-up update");
    let (mut ours, mut theirs) = (Vec::new(), Vec::new());
    let mut why = None;
    for round in 0..rounds {
        for _ in 0..3 {
            let t = Instant::now();
            p.update(0.0, &mut rng).expect("an update");
            ours.push(t.elapsed().as_secs_f64() * 1e3);
        }
        match jax_update_ms() {
            Ok(ms) => theirs.push(ms),
            Err(e) => why = Some(e),
        }
        eprintln!(
            "round {round}: reach {:?} ms, anchor {:?} ms",
            &ours[ours.len() - 3..],
            theirs.last()
        );
    }
    let r = median(&mut ours);
    match (theirs.is_empty(), why) {
        (false, _) => {
            let j = median(&mut theirs);
            eprintln!(
                "median: reach {r:.1} ms, JAX {j:.1} ms, ratio {:.2}; load {}",
                r / j,
                load()
            );
        }
        (true, why) => eprintln!(
            "median: reach {r:.1} ms; JAX skipped: {}; load {}",
            why.unwrap_or_default(),
            load()
        ),
    }
}
