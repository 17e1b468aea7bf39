//! The experiment runtime: train agents in environments under reward rules,
//! evaluate them on a schedule, and write tidy CSV.
//!
//! One job is one (agent, seed) pair. Jobs are independent and run on
//! separate cores (each learner computes on one thread, see
//! [`crate::learn::threads`]); every random draw of a job comes from streams
//! of its seed, so results do not depend on scheduling and the same script
//! and seed give the same bytes. Results are gathered and written sorted,
//! including the rows of a job that failed part-way.

pub mod courier;
mod csv;
pub mod events;
mod fault;
mod job;
mod plots;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

pub use events::{Event, JobId, Sink};
pub use job::{Curriculum, EpisodeRow, EvalRow, GraphSnapshot, JobOutput, Trained};

use crate::diag::{codes, Diagnostic};
use crate::spec::Spec;

/// The metrics a planner's graph reports at every evaluation.
pub const GRAPH_METRICS: [&str; 3] = ["nodes", "edges", "finite_edges"];

/// Whether `metric` is one of [`GRAPH_METRICS`] (not an evaluation).
pub fn is_graph_metric(metric: &str) -> bool {
    GRAPH_METRICS.contains(&metric)
}

/// How to run an experiment.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Where results go; overrides the experiment's `output:`.
    pub output: Option<PathBuf>,
    /// Save each job's learner here as a checkpoint.
    pub save: Option<PathBuf>,
    /// Directory that relative `load:` paths are resolved against (the script's).
    pub base_dir: PathBuf,
    /// Jobs run at once (default: the machine's cores).
    pub jobs: usize,
    /// Report progress on stderr: a bar per job on a terminal, log lines otherwise.
    pub progress: bool,
    /// Run these seeds instead of the experiment's `seeds:`.
    pub seeds: Option<Vec<u64>>,
    /// Draw the plots (PNG and SVG) next to the CSV files.
    pub plots: bool,
    /// Cooperative cancellation: once set, every job stops at its next env
    /// step (or before its next episode), keeps what it has, and reports
    /// [`JobOutput::cancelled`]. `None`: jobs run to their budget.
    pub cancel: Option<Arc<AtomicBool>>,
}

impl RunOptions {
    /// Defaults for a script in `base_dir`: no output override, progress
    /// off, one job per core, plots on.
    pub fn new(base_dir: impl Into<PathBuf>) -> RunOptions {
        RunOptions {
            output: None,
            save: None,
            base_dir: base_dir.into(),
            jobs: crate::learn::threads::cores(),
            progress: false,
            seeds: None,
            plots: true,
            cancel: None,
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
    pub output: Option<PathBuf>,
    pub files: Vec<PathBuf>,
    pub jobs: Vec<JobOutput>,
    /// Faults of failed jobs, in job order, and of the results' files.
    pub errors: Vec<Diagnostic>,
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

impl From<RunError> for crate::diag::Diagnostic {
    fn from(e: RunError) -> Self {
        crate::diag::Diagnostic::error(crate::diag::codes::RUN, e.0)
    }
}

/// Run experiment `id` of `spec`.
pub fn run(spec: &Spec, id: &str, opts: &RunOptions) -> Result<Report, RunError> {
    run_with(spec, id, opts, &events::Quiet)
}

/// Run experiment `id` of `spec`, telling `listener` (as well as the
/// progress display) what the jobs do.
pub fn run_with(spec: &Spec, id: &str, opts: &RunOptions, listener: &dyn Sink) -> Result<Report, RunError> {
    crate::learn::threads::tune_allocator();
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
        for &seed in opts.seeds.as_ref().unwrap_or(&exp.seeds) {
            jobs.push(job::Job {
                experiment: id.to_string(),
                env: exp.env.clone(),
                agent: agent.clone(),
                label: label(&exp.agents, agent),
                seed,
            });
        }
    }
    let output = opts.output.clone().or_else(|| exp.output.as_ref().map(PathBuf::from));
    if let Some(dir) = &output {
        std::fs::create_dir_all(dir)
            .map_err(|e| RunError(format!("cannot create the output directory {}: {e}", dir.display())))?;
        // Fail now, not after hours of training, if results cannot be written.
        let probe = dir.join(".reach-write-test");
        std::fs::write(&probe, b"")
            .and_then(|()| std::fs::remove_file(&probe))
            .map_err(|e| RunError(format!("cannot write to the output directory {}: {e}", dir.display())))?;
    }

    let mut files = Vec::new();
    if let Some(dir) = &output {
        // the exact spec run, so that `reach run DIR/spec.ron` repeats it
        files.push(csv::write_spec(dir, &spec_of_run(spec, id, opts))?);
    }
    let progress = events::Progress::new();
    let shown: &dyn Sink = if !opts.progress {
        &events::Quiet
    } else if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        &progress
    } else {
        &events::Lines
    };
    let both = events::Fanout(vec![shown, listener]);
    let sink: &dyn Sink = &both;
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<(usize, JobOutput)>> = Mutex::new(Vec::new());
    let write_fault: Mutex<Option<RunError>> = Mutex::new(None);
    let workers = opts.jobs.max(1).min(jobs.len().max(1));
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(j) = jobs.get(k) else { break };
                // a panic (a bug) fails its job, not the run and its results
                let out =
                    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| job::run_job(spec, j, opts, sink).0))
                        .unwrap_or_else(|p| {
                            let what = p
                                .downcast_ref::<&str>()
                                .map(|s| s.to_string())
                                .or_else(|| p.downcast_ref::<String>().cloned())
                                .unwrap_or_default();
                            let error = format!("internal error (please report it): {what}");
                            // the job's own end was never told
                            let id = JobId {
                                agent: &j.label,
                                seed: j.seed,
                            };
                            sink.event(
                                &id,
                                &Event::End {
                                    steps: 0,
                                    error: Some(&error),
                                },
                            );
                            JobOutput {
                                experiment: j.experiment.clone(),
                                env: j.env.clone(),
                                agent: j.label.clone(),
                                seed: j.seed,
                                error: Some(Diagnostic::error(codes::INTERNAL, error)),
                                ..JobOutput::default()
                            }
                        });
                if let Ok(mut r) = results.lock() {
                    r.push((k, out));
                    // Rewrite the tables after every job: a killed run keeps
                    // complete files with every finished job.
                    if let Some(dir) = &output {
                        let mut done: Vec<&(usize, JobOutput)> = r.iter().collect();
                        done.sort_by_key(|(k, _)| *k);
                        let outs: Vec<&JobOutput> = done.iter().map(|(_, o)| o).collect();
                        if let Err(e) = csv::write_all(dir, &outs) {
                            if let Ok(mut f) = write_fault.lock() {
                                f.get_or_insert(e);
                            }
                        }
                    }
                }
            });
        }
    });
    let mut results = results.into_inner().unwrap_or_default();
    results.sort_by_key(|(k, _)| *k);
    let mut report = Report {
        output: output.clone(),
        ..Report::default()
    };
    for (_, out) in results {
        if let Some(e) = &out.error {
            report.errors.push(
                e.clone()
                    .context(format_args!("agent `{}` seed {}", out.agent, out.seed)),
            );
        } else if out.cancelled {
            report.errors.push(Diagnostic::error(
                codes::CANCELLED,
                format!(
                    "agent `{}` seed {}: cancelled after {} steps",
                    out.agent, out.seed, out.steps
                ),
            ));
        }
        report.jobs.push(out);
    }
    if let Some(dir) = &output {
        let outs: Vec<&JobOutput> = report.jobs.iter().collect();
        files.extend(csv::write_all(dir, &outs)?);
        if let Some(e) = write_fault.into_inner().ok().flatten() {
            // the last write succeeded, so the files are complete; say what failed before
            report.errors.push(Diagnostic::error(
                codes::INTERMEDIATE_WRITE,
                format!("an intermediate write failed: {e}"),
            ));
        }
        if opts.plots {
            match plots::draw(spec, id, dir, &report.jobs) {
                Ok(mut drawn) => files.append(&mut drawn),
                Err(e) => report
                    .errors
                    .push(Diagnostic::error(codes::PLOTS, format!("plots: {e}"))),
            }
        }
    }
    report.files = files;
    Ok(report)
}

/// The spec of one run: experiment `id` alone (with the seeds run), and
/// everything else the spec holds.
fn spec_of_run(spec: &Spec, id: &str, opts: &RunOptions) -> Spec {
    let mut run = spec.clone();
    run.experiments.retain(|k, _| k == id);
    if let (Some(exp), Some(seeds)) = (run.experiments.get_mut(id), &opts.seeds) {
        exp.seeds = seeds.clone();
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
) -> Result<(JobOutput, Box<dyn crate::learn::agent::Learner>), RunError> {
    train_with(spec, id, agent, seed, opts, &events::Quiet).map(|(out, trained)| (out, trained.learner))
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
    let j = job::Job {
        experiment: id.to_string(),
        env: exp.env.clone(),
        agent: agent.to_string(),
        label: label(&exp.agents, agent),
        seed,
    };
    match job::run_job(spec, &j, opts, sink) {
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
