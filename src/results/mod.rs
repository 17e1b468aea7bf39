//! A run's results outside the runtime: the sinks that keep what the jobs
//! report, on equal terms with the live publisher.
//!
//! [`csv::Tables`] rewrites `metrics.csv` and `episodes.csv` after every
//! job, `spec.ron` is the exact spec run ([`csv::write_spec`]),
//! [`plots::draw`] draws the plots, graph snapshots and routes from the
//! report, [`checkpoints::Checkpoints`] saves the learners (`--save`), and
//! [`progress`] shows bars or lines. [`run`] puts them around
//! [`crate::run::run_plan`], holding the output directory's
//! [`lock::DirLock`] throughout, after [`preflight`] has checked that every
//! directory it writes can be written.

pub mod checkpoints;
pub mod csv;
pub mod lock;
pub mod plots;
pub mod progress;

use std::path::{Path, PathBuf};

use crate::diag::{codes, Diagnostic};
use crate::learn::learner::Learner;
use crate::run::{self, Fanout, JobOutput, Plan, RunError, RunOptions, Sink};
use crate::spec::Spec;

/// How to run an experiment and what to keep of it.
#[derive(Clone, Debug)]
pub struct Options {
    /// How the runtime runs the jobs.
    pub run: RunOptions,
    /// Where results go; overrides the experiment's `output:`.
    pub output: Option<PathBuf>,
    /// Save each job's learner here as a checkpoint.
    pub save: Option<PathBuf>,
    /// Report progress on stderr: a bar per job on a terminal, log lines otherwise.
    pub progress: bool,
    /// Draw the plots (PNG and SVG) next to the CSV files.
    pub plots: bool,
}

impl Options {
    /// Defaults for a script in `base_dir`: no output override, no
    /// checkpoints, progress off, plots on (see [`RunOptions::new`]).
    pub fn new(base_dir: impl Into<PathBuf>) -> Options {
        Options {
            run: RunOptions::new(base_dir),
            output: None,
            save: None,
            progress: false,
            plots: true,
        }
    }
}

/// What a run produced and where it was written.
#[derive(Debug, Default)]
pub struct Report {
    /// The directory written, if any (`output:` or `--out`).
    pub output: Option<PathBuf>,
    /// Every file written, in order.
    pub files: Vec<PathBuf>,
    /// Every job's output, in job order.
    pub jobs: Vec<JobOutput>,
    /// Faults of failed jobs, in job order, then faults in writing.
    pub errors: Vec<Diagnostic>,
    /// What jobs that ran noticed about their results, in job order.
    pub warnings: Vec<Diagnostic>,
}

/// Run experiment `id` of `spec` and keep its results.
pub fn run(spec: &Spec, id: &str, opts: &Options) -> Result<Report, Diagnostic> {
    run_with(spec, id, opts, &run::Quiet)
}

/// Where experiment `id`'s results go: `opts.output` (`--out`, a path of
/// the command line, as given), else its `output:`, which is relative to
/// the file it is written in (as `use` paths are): resolved against
/// `opts.run.base_dir`, the directory of the script or `spec.ron`.
pub fn output_dir(spec: &Spec, id: &str, opts: &Options) -> Option<PathBuf> {
    let exp = spec.experiments.get(id)?;
    opts.output
        .clone()
        .or_else(|| exp.output.as_deref().map(|o| run::resolve(&opts.run.base_dir, o)))
}

/// The `spec.ron` written into a run's results directory `dir`: the spec of
/// the run, its `output:` that directory itself (`"."`, relative to the
/// `spec.ron`), so that `reach run DIR/spec.ron` repeats the run in place.
pub fn spec_in_results(spec: &Spec, id: &str, seeds: Option<&[u64]>) -> Spec {
    let mut ran = run::spec_of_run(spec, id, seeds);
    if let Some(exp) = ran.experiments.get_mut(id) {
        exp.output = Some(".".to_string());
    }
    ran
}

/// Why a directory cannot take a run's files.
enum Unwritable {
    Create(std::io::Error),
    Write(std::io::Error),
}

/// Create `dir` and write (and remove) a file in it, under a name no other
/// writer uses: an unwritable directory fails now, not after the training.
fn writable(dir: &Path) -> Result<(), Unwritable> {
    std::fs::create_dir_all(dir).map_err(Unwritable::Create)?;
    let probe = crate::durable::temp_path(&dir.join(".reach-write-test"));
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
        .and_then(|_| std::fs::remove_file(&probe))
        .map_err(Unwritable::Write)
}

fn output_unwritable(dir: &Path, e: Unwritable) -> Diagnostic {
    let message = match e {
        Unwritable::Create(e) => format!("cannot create the output directory {}: {e}", dir.display()),
        Unwritable::Write(e) => format!("cannot write to the output directory {}: {e}", dir.display()),
    };
    Diagnostic::error(codes::RUN, message)
}

fn save_unwritable(dir: &Path, e: Unwritable) -> Diagnostic {
    let (Unwritable::Create(e) | Unwritable::Write(e)) = e;
    Diagnostic::error(
        codes::CHECKPOINT_SAVE,
        format!("cannot write checkpoints to {}: {e}", dir.display()),
    )
    .help("--save needs a directory this run can create and write")
}

/// Everything [`run`] would refuse before training, checked without
/// running: the experiment and its jobs, the output directory (created,
/// writable, and held by no other run) and the `--save` directory (created
/// and writable). The output directory stays held while the [`Claim`]
/// lives: give it to [`run_claimed`]. The command line claims every
/// experiment it will run before the first one trains.
pub fn preflight(spec: &Spec, id: &str, opts: &Options) -> Result<Claim, Diagnostic> {
    claim(spec, id, opts, &[])
}

/// The output directory of one experiment, checked and held from
/// [`claim`] until its run has written its last file: no other run can
/// take it in between.
#[derive(Debug)]
pub struct Claim {
    /// The experiment claimed for.
    experiment: String,
    /// The directory as given, and as the file system names it.
    dir: Option<(PathBuf, PathBuf)>,
    lock: Option<lock::DirLock>,
}

impl Claim {
    /// The output directory held, if the experiment writes one.
    pub fn dir(&self) -> Option<&Path> {
        self.dir.as_ref().map(|(d, _)| d.as_path())
    }
}

/// Check that experiment `id` can run and keep its results, and hold its
/// output directory: every directory it writes must be writable, no other
/// run may hold the output directory, and no experiment claimed before
/// (`held`, in this run) may write to the same one.
pub fn claim(spec: &Spec, id: &str, opts: &Options, held: &[Claim]) -> Result<Claim, Diagnostic> {
    Plan::new(spec, id, &opts.run)?;
    let mut claimed = Claim {
        experiment: id.to_string(),
        dir: None,
        lock: None,
    };
    if let Some(dir) = output_dir(spec, id, opts) {
        writable(&dir).map_err(|e| output_unwritable(&dir, e))?;
        let real = std::fs::canonicalize(&dir).unwrap_or_else(|_| dir.clone());
        if let Some(other) = held.iter().find(|c| c.dir.as_ref().is_some_and(|(_, r)| *r == real)) {
            return Err(Diagnostic::error(
                codes::OUTPUT_LOCKED,
                format!(
                    "experiments `{}` and `{id}` would both write their results to {}: the second would replace the first's",
                    other.experiment,
                    dir.display()
                ),
            )
            .help("give each experiment its own `output:`, or run one at a time (`reach run FILE EXPERIMENT`)"));
        }
        claimed.lock = Some(lock::DirLock::acquire(&dir)?);
        claimed.dir = Some((dir, real));
    }
    if let Some(dir) = &opts.save {
        writable(dir).map_err(|e| save_unwritable(dir, e))?;
    }
    Ok(claimed)
}

/// Run experiment `id` of `spec`, keeping its results and telling
/// `listener` (as well as the progress display) what the jobs do. The
/// output directory is locked before `spec.ron` is written and until the
/// last file is: a second run into it is refused ([`codes::OUTPUT_LOCKED`]).
pub fn run_with(spec: &Spec, id: &str, opts: &Options, listener: &dyn Sink) -> Result<Report, Diagnostic> {
    let claimed = preflight(spec, id, opts)?;
    run_claimed(spec, id, opts, claimed, listener)
}

/// [`run_with`] on a directory already claimed (see [`claim`]), held until
/// the last file is written.
pub fn run_claimed(
    spec: &Spec,
    id: &str,
    opts: &Options,
    claimed: Claim,
    listener: &dyn Sink,
) -> Result<Report, Diagnostic> {
    let plan = Plan::new(spec, id, &opts.run)?;
    let output = output_dir(spec, id, opts);
    let held = if claimed.experiment == id && output.as_deref() == claimed.dir() {
        claimed
    } else {
        // claimed for another experiment or directory: claim this one
        drop(claimed);
        preflight(spec, id, opts)?
    };
    let mut files = Vec::new();
    if let Some(dir) = &output {
        // the exact spec run, so that `reach run DIR/spec.ron` repeats it
        let ran = spec_in_results(spec, id, opts.run.seeds.as_deref());
        files.push(csv::write_spec(dir, &ran)?);
    }
    let display = progress::Show::new(opts.progress);
    let columns = csv::sweep_columns(spec, id);
    let tables = output.as_ref().map(|d| csv::Tables::new(d, columns.clone()));
    let checkpoints = opts.save.as_ref().map(checkpoints::Checkpoints::new);
    let mut sinks: Vec<&dyn Sink> = vec![display.sink()];
    if display.shown() {
        sinks.push(&progress::Notes);
    }
    if let Some(t) = &tables {
        sinks.push(t);
    }
    if let Some(c) = &checkpoints {
        sinks.push(c);
    }
    sinks.push(listener);
    let ran = run::run_plan(spec, &plan, &opts.run, &Fanout(sinks));
    let mut report = Report {
        output: output.clone(),
        files,
        jobs: ran.jobs,
        errors: ran.errors,
        warnings: ran.warnings,
    };
    if let Some(dir) = &output {
        let outs: Vec<&JobOutput> = report.jobs.iter().collect();
        report.files.extend(csv::write_all(dir, &columns, &outs)?);
        if let Some(e) = tables.and_then(csv::Tables::fault) {
            // the last write succeeded, so the files are complete; say what failed before
            report.errors.push(Diagnostic::error(
                codes::INTERMEDIATE_WRITE,
                format!("an intermediate write failed: {e}"),
            ));
        }
        if opts.plots {
            // the jobs the tables keep, and no others
            let kept: Vec<JobOutput>;
            let drawn_jobs = if report.jobs.iter().all(csv::kept) {
                &report.jobs[..]
            } else {
                kept = report.jobs.iter().filter(|j| csv::kept(j)).cloned().collect();
                &kept[..]
            };
            match plots::draw(spec, id, dir, drawn_jobs) {
                Ok(mut drawn) => report.files.append(&mut drawn),
                Err(e) => report
                    .errors
                    .push(Diagnostic::error(codes::PLOTS, format!("plots: {e}"))),
            }
        }
    }
    drop(held);
    Ok(report)
}

/// Train one (agent, seed) job of experiment `id` on the calling thread,
/// saving its learner when `opts.save` is set, and hand it back with the
/// results (tests, benches).
pub fn train(
    spec: &Spec,
    id: &str,
    agent: &str,
    seed: u64,
    opts: &Options,
) -> Result<(JobOutput, Box<dyn Learner>), RunError> {
    let checkpoints = opts.save.as_ref().map(checkpoints::Checkpoints::new);
    // one job on this thread has no bars; notes are shown with progress
    let mut sinks: Vec<&dyn Sink> = Vec::new();
    if opts.progress {
        sinks.push(&progress::Notes);
    }
    if let Some(c) = &checkpoints {
        sinks.push(c);
    }
    run::train_with(spec, id, agent, seed, &opts.run, &Fanout(sinks)).map(|(out, trained)| (out, trained.learner))
}
