//! The cost model: what one (agent, seed) job of an experiment will need,
//! estimated from the spec before anything runs, so the checker can warn
//! about a run that would exhaust memory or never finish.
//!
//! Memory counts the buffers a job allocates up front: the replay ring
//! (`buffer` rows of observation, next observation, goal, achieved goal,
//! action, reward and episode bounds), a rollout (`n_steps` rows), the
//! minibatch, and the networks (weights, gradients, two Adam moments, the
//! plain-f32 acting copy and a target copy: six floats per parameter).
//! Time counts network arithmetic (a forward and backward pass is six
//! multiply-adds per parameter and row) at [`FLOPS`] for thin products and
//! up to [`WIDE_SPEEDUP`] times that for a layer both of whose sides are
//! wide (see [`layer_speedup`]), plus [`STEP_SECONDS`] per env step,
//! training and evaluation alike. Both are estimates: right
//! within a small factor, which is what a warning needs.

use super::Registry;
use crate::spec::{Action, Component, Params, Spec, Value};
use crate::world::Worlds;

/// Network arithmetic one job's core does per second (small gemms, f32).
pub const FLOPS: f64 = 2.0e9;
/// How much faster than [`FLOPS`] a batched layer runs when both of its
/// sides are 256 wide or more: the matrix product then fills the vector
/// units (the TurtleBot study's 366-256-256 PPO updates at about 95 GFLOP/s
/// a core, 2.5 times this bound's 32).
pub const WIDE_SPEEDUP: f64 = 16.0;
/// Time of one env step besides the networks (stepping, rewards, bookkeeping).
pub const STEP_SECONDS: f64 = 1.0e-6;

/// The estimate for one job of an experiment's agent.
#[derive(Clone, Debug, PartialEq)]
pub struct JobCost {
    /// Bytes allocated for buffers and networks.
    pub bytes: f64,
    /// What the bytes are, largest first: (`replay buffer`, bytes).
    pub memory: Vec<(String, f64)>,
    /// Seconds per training env step (network updates included).
    pub step_seconds: f64,
    /// Seconds of the whole job: training to the budget and every evaluation.
    pub seconds: f64,
    /// Per scheduled evaluation: the metric, env steps of one measurement
    /// (at most), measurements over the budget, and seconds of them all.
    pub evaluations: Vec<EvalCost>,
    /// Network parameters of the learner.
    pub parameters: f64,
}

/// The cost of one scheduled evaluation.
#[derive(Clone, Debug, PartialEq)]
pub struct EvalCost {
    /// Which schedule of the experiment (index).
    pub schedule: usize,
    pub metric: String,
    /// Test episodes per measurement (`goals`, `episodes`).
    pub episodes: u64,
    pub unit: &'static str,
    /// Env steps of one measurement, at most (episodes × the env's step limit).
    pub steps: f64,
    /// Measurements over the budget.
    pub count: f64,
    pub seconds: f64,
}

/// The shapes of an env, as a learner sees them.
#[derive(Clone, Copy, Debug)]
struct Shape {
    observation: f64,
    goal: f64,
    /// Floats per stored action.
    action: f64,
    /// Network outputs per action head (actions of a discrete space, the
    /// dimensions of a continuous one).
    outputs: f64,
    max_steps: f64,
}

/// The estimate for agent `agent` of experiment `experiment`; `None` when
/// the spec does not say enough (an env that cannot be built is reported
/// when the job runs).
pub fn job_cost(spec: &Spec, experiment: &str, agent: &str) -> Option<JobCost> {
    let exp = spec.experiments.get(experiment)?;
    let a = spec.agents.get(agent)?;
    let learner = a.policy.as_ref().or(a.navigator.as_ref())?;
    let shape = shape(spec, &exp.env)?;
    let budget = exp.budget_steps as f64;
    let int = |key: &str| match learner.params.get(key) {
        Some(Value::Int(n)) => Some(*n as f64),
        _ => None,
    };
    let hidden: Vec<f64> = match learner.params.get("hidden") {
        Some(Value::List(items)) => items
            .iter()
            .filter_map(|v| match v {
                Value::Int(n) => Some(*n as f64),
                _ => None,
            })
            .collect(),
        _ => Vec::new(),
    };
    let input = shape.observation + shape.goal;
    // (networks of this input width, outputs per network) per learner kind
    let nets: Vec<(f64, f64)> = match learner.name.as_str() {
        "dqn" => vec![(input, shape.outputs)],
        "c51" => {
            let atoms = int("atoms").unwrap_or(1.0);
            let ensemble = int("ensemble").unwrap_or(1.0);
            vec![(input, shape.outputs * atoms); ensemble.max(1.0) as usize]
        }
        "sac" => vec![
            (input, 2.0 * shape.outputs),
            (input + shape.action, 1.0),
            (input + shape.action, 1.0),
        ],
        "ddpg" => vec![(input, shape.outputs), (input + shape.action, 1.0)],
        "ppo" | "a2c" => vec![(input, 2.0 * shape.outputs), (input, 1.0)],
        _ => Vec::new(),
    };
    let parameters: f64 = nets.iter().map(|(i, o)| mlp_parameters(*i, &hidden, *o)).sum();
    let acting = nets.first().map_or(0.0, |(i, o)| mlp_parameters(*i, &hidden, *o));
    let widest: f64 = hidden.iter().sum::<f64>() + input + shape.outputs;
    let batch = int("batch").unwrap_or(0.0);
    let mut memory = Vec::new();
    if let Some(buffer) = int("buffer") {
        let row = (2.0 * shape.observation + 2.0 * shape.goal + shape.action + 1.0) * 4.0 + 1.0 + 16.0;
        memory.push(("replay buffer".to_string(), buffer * row));
    }
    if let Some(n) = int("n_steps") {
        memory.push(("rollout".to_string(), n * (input + shape.action + 4.0) * 4.0));
    }
    memory.push(("networks".to_string(), parameters * 6.0 * 4.0));
    memory.push(("minibatch".to_string(), batch * widest * 4.0 * 4.0 * nets.len() as f64));
    memory.sort_by(|a, b| b.1.total_cmp(&a.1));
    let bytes = memory.iter().map(|(_, b)| b).sum();
    // a gradient update: forward and backward over a batch
    let updates_per_step = match learner.name.as_str() {
        "ppo" => int("epochs").unwrap_or(1.0),
        "a2c" => 1.0,
        // `batches` after each trajectory of at most `max_steps`
        "ddpg" => int("batches").unwrap_or(50.0) / shape.max_steps.max(1.0),
        _ => int("updates_per_step").unwrap_or(1.0),
    };
    let work: f64 = nets.iter().map(|(i, o)| mlp_work(*i, &hidden, *o)).sum();
    let update_flops = 6.0
        * work
        * if learner.name == "ppo" || learner.name == "a2c" {
            1.0
        } else {
            batch
        };
    let step_seconds = (2.0 * acting + updates_per_step * update_flops) / FLOPS + STEP_SECONDS;
    let mut seconds = budget * step_seconds;
    let mut evaluations = Vec::new();
    for (k, s) in exp.schedules.iter().enumerate() {
        let metric = match &s.action {
            Action::Evaluate(metric) => metric,
            // its test episodes take time like an evaluation's, and warn with the job's whole time
            Action::SnapshotTrajectories(kind) => {
                if let Some(d) = Registry::get().snapshot(&kind.name) {
                    let count = (budget / s.every_steps.max(1) as f64).floor() + 1.0;
                    let episodes = (d.episodes)(Params::new(&kind.name, kind)) as f64;
                    seconds += count * episodes * shape.max_steps * (2.0 * acting / FLOPS + STEP_SECONDS);
                }
                continue;
            }
            Action::SnapshotGraph => continue,
        };
        let Some((episodes, unit)) = metric_episodes(metric) else {
            continue;
        };
        // every N episodes: at most the budget's episodes (or its steps as
        // episodes of `max_steps`) over N
        let count = match s.every_episodes {
            Some(n) => {
                let total = exp
                    .budget_episodes
                    .map_or(budget / shape.max_steps.max(1.0), |e| e as f64);
                (total / n.max(1) as f64).floor() + 1.0
            }
            None => (budget / s.every_steps.max(1) as f64).floor() + 1.0,
        };
        // each of the envs it is measured in
        let count = count * s.envs.len().max(1) as f64;
        let steps = episodes as f64 * shape.max_steps;
        let each = steps * (2.0 * acting / FLOPS + STEP_SECONDS);
        seconds += count * each;
        evaluations.push(EvalCost {
            schedule: k,
            metric: metric.name.clone(),
            episodes,
            unit,
            steps,
            count,
            seconds: count * each,
        });
    }
    Some(JobCost {
        bytes,
        memory,
        step_seconds,
        seconds,
        evaluations,
        parameters,
    })
}

/// Weights and biases of an MLP `input → hidden… → output`.
/// How much faster than [`FLOPS`] a batched layer with these sides runs: a
/// product with a thin side (up to 64) is overhead-bound, a wider one gains
/// with the square of its narrower side, up to [`WIDE_SPEEDUP`].
fn layer_speedup(inputs: f64, outputs: f64) -> f64 {
    (inputs.min(outputs) / 64.0).powi(2).clamp(1.0, WIDE_SPEEDUP)
}

/// A network's parameters, each layer's divided by its [`layer_speedup`]:
/// the parameters as a batched pass costs them at [`FLOPS`].
fn mlp_work(input: f64, hidden: &[f64], output: f64) -> f64 {
    let mut sizes = vec![input];
    sizes.extend_from_slice(hidden);
    sizes.push(output);
    sizes
        .windows(2)
        .map(|w| (w[0] * w[1] + w[1]) / layer_speedup(w[0], w[1]))
        .sum()
}

fn mlp_parameters(input: f64, hidden: &[f64], output: f64) -> f64 {
    let mut sizes = vec![input];
    sizes.extend_from_slice(hidden);
    sizes.push(output);
    sizes.windows(2).map(|w| w[0] * w[1] + w[1]).sum()
}

/// Test episodes per measurement of `metric`, through its descriptor.
fn metric_episodes(metric: &Component) -> Option<(u64, &'static str)> {
    let descriptor = Registry::get().metric(&metric.name)?;
    Some((
        (descriptor.episodes)(Params::new(&metric.name, metric)),
        descriptor.unit,
    ))
}

/// The shapes of env `env_id`, from the env itself: its kind's descriptor
/// builds it (no I/O; worlds are built once).
fn shape(spec: &Spec, env_id: &str) -> Option<Shape> {
    let env = spec.envs.get(env_id)?;
    let descriptor = Registry::get().env(&env.kind.name)?;
    let built = (descriptor.build)(spec, Params::new(env_id, &env.kind), &mut Worlds::default()).ok()?;
    let (action, outputs) = match built.action_space() {
        crate::env::ActionSpace::Discrete(n) => (1.0, n as f64),
        crate::env::ActionSpace::Continuous(n) => (n as f64, n as f64),
    };
    let max_steps = match env.kind.params.get("max_steps") {
        Some(Value::Int(n)) => *n as f64,
        _ => 1000.0,
    };
    Some(Shape {
        observation: built.observation_dim() as f64,
        goal: built.goal_dim() as f64,
        action,
        outputs,
        max_steps,
    })
}
