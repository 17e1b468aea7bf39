//! The experiment runtime: train agents in environments under reward rules
//! and evaluate them on a schedule, emitting [`Event`]s to a [`Sink`] and
//! returning a [`Report`]. Writing results (CSV, `spec.ron`, plots,
//! checkpoints) and showing progress are sinks of the results layer; the
//! runtime writes nothing.
//!
//! One job is one (agent, seed) pair. Jobs are independent and run on
//! separate cores (each learner computes on one thread, see
//! [`crate::learn::threads`]); every random draw of a job comes from streams
//! of its seed, so results do not depend on scheduling and the same script
//! and seed give the same bytes. Results are gathered sorted, including the
//! rows of a job that failed part-way.

mod assemble;
pub mod courier;
mod episode;
mod evaluate;
pub mod events;
mod fault;
mod job;
mod output;
mod rewarded;
mod skill;
pub mod stall;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

pub use assemble::Curriculum;
pub use events::{Event, Fanout, JobId, Quiet, Ready, Sink};
pub use fault::checkpoint_fault;
pub use output::{
    EpisodeEnd, EpisodeRow, EvalRow, GraphSnapshot, JobOutput, Route, TestPath, Trained, TrajectorySnapshot,
};

use crate::diag::{codes, Diagnostic};
use crate::spec::Spec;

/// The metrics a planner's graph reports at every evaluation.
pub const GRAPH_METRICS: [&str; 3] = ["nodes", "edges", "finite_edges"];

/// Whether `metric` is one of [`GRAPH_METRICS`] (not an evaluation).
pub fn is_graph_metric(metric: &str) -> bool {
    GRAPH_METRICS.contains(&metric)
}

/// How to run an experiment's jobs.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Directory that relative `load:` paths are resolved against (the script's).
    pub base_dir: PathBuf,
    /// Jobs run at once (default: the machine's cores).
    pub jobs: usize,
    /// Run these seeds instead of the experiment's `seeds:`.
    pub seeds: Option<Vec<u64>>,
    /// Cooperative cancellation: once set, every job stops at its next env
    /// step (or before its next episode), keeps what it has, and reports
    /// [`JobOutput::cancelled`]. `None`: jobs run to their budget.
    pub cancel: Option<Arc<AtomicBool>>,
    /// The stall guard: a job that takes no env step for this long is
    /// stopped with [`codes::STALLED`], keeping its results so far
    /// ([`stall`]). `None`: no guard.
    pub stall_limit: Option<std::time::Duration>,
}

/// The stall guard's default limit: 5 minutes without an env step.
pub const STALL_LIMIT: std::time::Duration = std::time::Duration::from_secs(300);

impl RunOptions {
    /// Defaults for a script in `base_dir`: one job per core, the
    /// experiment's seeds, no cancellation.
    pub fn new(base_dir: impl Into<PathBuf>) -> RunOptions {
        RunOptions {
            base_dir: base_dir.into(),
            jobs: crate::learn::threads::cores(),
            seeds: None,
            cancel: None,
            stall_limit: Some(STALL_LIMIT),
        }
    }

    /// Whether [`RunOptions::cancel`] has been set.
    pub fn cancelled(&self) -> bool {
        self.cancel.as_ref().is_some_and(|c| c.load(Ordering::Relaxed))
    }
}

/// What a run produced.
#[derive(Debug, Default)]
pub struct Report {
    /// Every job's output, in job order.
    pub jobs: Vec<JobOutput>,
    /// Faults of failed jobs, in job order, and of the results' files.
    pub errors: Vec<Diagnostic>,
    /// What jobs that ran noticed about their results, in job order.
    pub warnings: Vec<Diagnostic>,
}

/// A fault that stops the whole run before or after the jobs.
#[derive(Debug, Clone, PartialEq)]
pub struct RunError(pub String);

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for RunError {}

impl From<RunError> for Diagnostic {
    fn from(e: RunError) -> Self {
        Diagnostic::error(codes::RUN, e.0)
    }
}

/// The jobs of one run of an experiment: (agent, seed) pairs in order.
pub struct Plan {
    experiment: String,
    jobs: Vec<job::Job>,
}

impl Plan {
    /// Experiment `id` of `spec` with the seeds of `opts`, checked: the
    /// experiment and its agents exist, and no agent is listed twice.
    pub fn new(spec: &Spec, id: &str, opts: &RunOptions) -> Result<Plan, RunError> {
        let exp = spec
            .experiments
            .get(id)
            .ok_or_else(|| RunError(format!("the spec has no experiment `{id}`")))?;
        let mut jobs = Vec::new();
        for (k, agent) in exp.agents.iter().enumerate() {
            if exp.agents[..k].contains(agent) {
                return Err(RunError(format!(
                    "experiment `{id}` lists agent `{agent}` twice; its results and checkpoints would collide"
                )));
            }
            if !spec.agents.contains_key(agent) {
                return Err(RunError(format!(
                    "experiment `{id}` names agent `{agent}`, which the spec lacks"
                )));
            }
            let label = label(&exp.agents, agent);
            for point in agent_points(exp, agent) {
                let series = series_label(&label, &exp.agents, &point);
                for &seed in opts.seeds.as_ref().unwrap_or(&exp.seeds) {
                    jobs.push(job::Job {
                        experiment: id.to_string(),
                        env: exp.env.clone(),
                        agent: agent.clone(),
                        label: label.clone(),
                        seed,
                        id: job_id(id, agent, &point, seed),
                        series: series.clone(),
                        sweep: point.clone(),
                    });
                }
            }
        }
        Ok(Plan {
            experiment: id.to_string(),
            jobs,
        })
    }

    /// What each job is, in job order (`reach jobs`).
    pub fn jobs(&self) -> Vec<JobInfo> {
        self.jobs
            .iter()
            .map(|j| JobInfo {
                id: j.id.clone(),
                experiment: j.experiment.clone(),
                agent: j.label.clone(),
                series: j.series.clone(),
                sweep: j.shown_sweep(),
                seed: j.seed,
            })
            .collect()
    }

    /// Keep only the jobs `keep` accepts (by id), in order.
    pub fn retain(&mut self, mut keep: impl FnMut(&str) -> bool) {
        self.jobs.retain(|j| keep(&j.id));
    }

    /// The experiment run.
    pub fn experiment(&self) -> &str {
        &self.experiment
    }

    /// How many jobs.
    pub fn len(&self) -> usize {
        self.jobs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.jobs.is_empty()
    }
}

/// One job of a [`Plan`], as `reach jobs` lists it.
#[derive(Clone, Debug, PartialEq)]
pub struct JobInfo {
    pub id: String,
    pub experiment: String,
    /// The agent's label in the tables.
    pub agent: String,
    /// The label with the sweep point.
    pub series: String,
    /// Per sweep axis: its name and this job's value (`None`: not touched).
    pub sweep: Vec<(String, Option<String>)>,
    pub seed: u64,
}

/// A sweep point of one agent: per axis of the experiment's sweep, its
/// value for this agent (`None` where the axis does not touch it).
type Point = Vec<(String, Option<crate::spec::Value>)>;

/// The points agent `agent` runs in `exp`: the distinct values of the axes
/// that touch it (its own parameters and the env's), in the order of the
/// sweep's points; one empty point when no axis does.
fn agent_points(exp: &crate::spec::Experiment, agent: &str) -> Vec<Point> {
    let Some(sweep) = &exp.sweep else {
        return vec![Vec::new()];
    };
    let touches: Vec<bool> = sweep.axes.iter().map(|a| a.touches(agent, &exp.env)).collect();
    let mut points: Vec<Point> = Vec::new();
    for p in sweep.points() {
        let point: Point = sweep
            .axes
            .iter()
            .zip(&p)
            .zip(&touches)
            .map(|((axis, &k), &t)| (axis.name.clone(), t.then(|| axis.values[k].clone())))
            .collect();
        if !points.contains(&point) {
            points.push(point);
        }
    }
    points
}

/// Every series `exp` runs, in job order: each agent's label, with its
/// sweep points (`rgl[planner.eta_node=0.1]`, …) when a sweep touches it.
/// The live run summary announces these, the names its jobs publish under.
pub fn series_labels(exp: &crate::spec::Experiment) -> Vec<String> {
    exp.agents
        .iter()
        .flat_map(|a| {
            let l = label(&exp.agents, a);
            agent_points(exp, a)
                .into_iter()
                .map(move |p| series_label(&l, &exp.agents, &p))
        })
        .collect()
}

/// `rgl[planner.eta_node=0.1,grid.max_steps=50]`: an agent's label with the
/// values of its point, each axis named without the agent's own name.
fn series_label(label: &str, agents: &[String], point: &Point) -> String {
    let shown: Vec<String> = point
        .iter()
        .filter_map(|(name, v)| {
            let v = v.as_ref()?;
            let short = agents
                .iter()
                .find_map(|a| {
                    let head = a.rsplit("::").next().unwrap_or(a);
                    name.strip_prefix(head).and_then(|r| r.strip_prefix('.'))
                })
                .unwrap_or(name);
            Some(format!("{short}={}", v.show()))
        })
        .collect();
    if shown.is_empty() {
        label.to_string()
    } else {
        format!("{label}[{}]", shown.join(","))
    }
}

/// A job's stable id: 12 hex digits of the FNV-1a hash of its experiment,
/// agent, sweep point and seed, so it stays the same when other jobs are
/// added or reordered.
pub fn job_id(experiment: &str, agent: &str, point: &Point, seed: u64) -> String {
    let mut text = format!("{experiment}\0{agent}\0{seed}");
    for (name, v) in point {
        if let Some(v) = v {
            text.push_str(&format!("\0{name}={}", v.show()));
        }
    }
    crate::learn::checkpoint::fnv1a(&text)[..12].to_string()
}

/// Run experiment `id` of `spec`.
pub fn run(spec: &Spec, id: &str, opts: &RunOptions) -> Result<Report, RunError> {
    run_with(spec, id, opts, &Quiet)
}

/// Run experiment `id` of `spec`, telling `sink` what the jobs do.
pub fn run_with(spec: &Spec, id: &str, opts: &RunOptions, sink: &dyn Sink) -> Result<Report, RunError> {
    let plan = Plan::new(spec, id, opts)?;
    Ok(run_plan(spec, &plan, opts, sink))
}

/// Run the jobs of `plan` on `opts.jobs` threads, telling `sink` what they
/// do; after each job, `sink` gets [`Event::Finished`] with every job
/// finished so far. Once [`RunOptions::cancel`] is set, jobs not yet begun
/// are not started: they come back cancelled after 0 steps, with one
/// [`codes::CANCELLED`] fault naming them all.
pub fn run_plan(spec: &Spec, plan: &Plan, opts: &RunOptions, sink: &dyn Sink) -> Report {
    crate::learn::threads::tune_allocator();
    let jobs = &plan.jobs;
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<(usize, JobOutput)>> = Mutex::new(Vec::new());
    let unstarted: Mutex<Vec<usize>> = Mutex::new(Vec::new());
    let workers = opts.jobs.max(1).min(jobs.len().max(1));
    let beats: Vec<Arc<stall::Beat>> = jobs.iter().map(|_| Arc::default()).collect();
    stall::guarded(&beats, opts.stall_limit, || {
        std::thread::scope(|s| {
            for _ in 0..workers {
                s.spawn(|| loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(j) = jobs.get(k) else { break };
                    if opts.cancelled() {
                        // cancelled before it started: nothing to run or keep
                        let out = JobOutput {
                            experiment: j.experiment.clone(),
                            env: j.env.clone(),
                            agent: j.label.clone(),
                            seed: j.seed,
                            id: j.id.clone(),
                            series: j.series.clone(),
                            sweep: j.shown_sweep(),
                            cancelled: true,
                            ..JobOutput::default()
                        };
                        if let Ok(mut r) = results.lock() {
                            r.push((k, out));
                        }
                        if let Ok(mut u) = unstarted.lock() {
                            u.push(k);
                        }
                        continue;
                    }
                    // a panic (a bug) fails its job, not the run and its results
                    let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                        // a sweep point runs on the spec with its values put in
                        let owned = j.point_spec(spec);
                        job::run_job(owned.as_ref().unwrap_or(spec), j, opts, sink, &beats[k]).0
                    }))
                    .unwrap_or_else(|p| {
                        let what = p
                            .downcast_ref::<&str>()
                            .map(|s| s.to_string())
                            .or_else(|| p.downcast_ref::<String>().cloned())
                            .unwrap_or_default();
                        let error = format!("internal error (please report it): {what}");
                        // the job's own end was never told
                        let id = JobId {
                            agent: &j.series,
                            seed: j.seed,
                        };
                        sink.event(
                            &id,
                            &Event::End {
                                steps: 0,
                                error: Some(&error),
                                cancelled: false,
                            },
                        );
                        JobOutput {
                            experiment: j.experiment.clone(),
                            env: j.env.clone(),
                            agent: j.label.clone(),
                            seed: j.seed,
                            id: j.id.clone(),
                            series: j.series.clone(),
                            sweep: j.shown_sweep(),
                            error: Some(Diagnostic::error(codes::INTERNAL, error)),
                            ..JobOutput::default()
                        }
                    });
                    if let Ok(mut r) = results.lock() {
                        r.push((k, out));
                        // under the lock: sinks see the finished jobs one at a time
                        let mut done: Vec<&(usize, JobOutput)> = r.iter().collect();
                        done.sort_by_key(|(k, _)| *k);
                        let outs: Vec<&JobOutput> = done.iter().map(|(_, o)| o).collect();
                        let id = JobId {
                            agent: &j.series,
                            seed: j.seed,
                        };
                        sink.event(&id, &Event::Finished(&outs));
                    }
                });
            }
        })
    });
    let mut results = results.into_inner().unwrap_or_default();
    results.sort_by_key(|(k, _)| *k);
    let unstarted = unstarted.into_inner().unwrap_or_default();
    let mut report = Report::default();
    let mut not_started = Vec::new();
    for (k, out) in results {
        if unstarted.contains(&k) {
            not_started.push(format!("`{}` seed {}", out.series, out.seed));
            report.jobs.push(out);
            continue;
        }
        // a job's faults and warnings point at the agent in the script it
        // came from (a spec read from RON has no origins)
        let located = |d: &Diagnostic| {
            let mut d = d
                .clone()
                .context(format_args!("agent `{}` seed {}", out.series, out.seed));
            if let Some(span) = jobs.get(k).and_then(|j| spec.origins.0.get(&j.agent)) {
                if d.primary_span().is_none() {
                    d = d.at(*span, format!("the job of this agent, seed {}", out.seed));
                }
            }
            d
        };
        report.warnings.extend(out.warnings.iter().map(located));
        if let Some(e) = &out.error {
            report.errors.push(located(e));
        } else if out.cancelled {
            report.errors.push(Diagnostic::error(
                codes::CANCELLED,
                format!(
                    "agent `{}` seed {}: cancelled after {} steps",
                    out.series, out.seed, out.steps
                ),
            ));
        }
        report.jobs.push(out);
    }
    if !not_started.is_empty() {
        let n = not_started.len();
        report.errors.push(Diagnostic::error(
            codes::CANCELLED,
            format!(
                "{n} job{} cancelled before {} started: {}",
                if n == 1 { "" } else { "s" },
                if n == 1 { "it" } else { "they" },
                not_started.join(", ")
            ),
        ));
    }
    report
}

/// The spec of one run: experiment `id` alone (with `seeds` when given),
/// and everything else the spec holds.
pub fn spec_of_run(spec: &Spec, id: &str, seeds: Option<&[u64]>) -> Spec {
    let mut run = spec.clone();
    run.experiments.retain(|k, _| k == id);
    if let (Some(exp), Some(seeds)) = (run.experiments.get_mut(id), seeds) {
        exp.seeds = seeds.to_vec();
    }
    run
}

/// An agent's name in results: `dqn_her` for `std::agents::dqn_her`,
/// unless another agent of the experiment ends the same way.
pub fn label(agents: &[String], id: &str) -> String {
    let short = |a: &str| a.rsplit("::").next().unwrap_or(a).to_string();
    let mine = short(id);
    if agents.iter().filter(|a| short(a) == mine).count() > 1 {
        id.to_string()
    } else {
        mine
    }
}

/// Train one (agent, seed) job of experiment `id` on the calling thread and
/// hand back its learner with the results (tests, the REPL, benches).
pub fn train(
    spec: &Spec,
    id: &str,
    agent: &str,
    seed: u64,
    opts: &RunOptions,
) -> Result<(JobOutput, Box<dyn crate::learn::learner::Learner>), RunError> {
    train_with(spec, id, agent, seed, opts, &Quiet).map(|(out, trained)| (out, trained.learner))
}

/// [`train`], reporting to `sink` and handing back the planner too. A job
/// cancelled through [`RunOptions::cancel`] is not a failure: it comes back
/// with [`JobOutput::cancelled`] set and what it learnt so far.
pub fn train_with(
    spec: &Spec,
    id: &str,
    agent: &str,
    seed: u64,
    opts: &RunOptions,
    sink: &dyn Sink,
) -> Result<(JobOutput, Trained), RunError> {
    crate::learn::threads::tune_allocator();
    let exp = spec
        .experiments
        .get(id)
        .ok_or_else(|| RunError(format!("the spec has no experiment `{id}`")))?;
    if !spec.agents.contains_key(agent) {
        return Err(RunError(format!("the spec has no agent `{agent}`")));
    }
    let label = label(&exp.agents, agent);
    let j = job::Job {
        experiment: id.to_string(),
        env: exp.env.clone(),
        agent: agent.to_string(),
        id: job_id(id, agent, &Vec::new(), seed),
        series: label.clone(),
        label,
        seed,
        sweep: Vec::new(),
    };
    let beat = Arc::new(stall::Beat::default());
    let ran = stall::guarded(std::slice::from_ref(&beat), opts.stall_limit, || {
        job::run_job(spec, &j, opts, sink, &beat)
    });
    match ran {
        (out, Some(trained)) if out.error.is_none() => Ok((out, trained)),
        (out, _) => Err(RunError(
            out.error
                .map_or_else(|| "the job produced no learner".into(), |e| e.message),
        )),
    }
}

/// Resolve a script-relative path.
pub(crate) fn resolve(base: &Path, path: &str) -> PathBuf {
    let p = Path::new(path);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        base.join(p)
    }
}
