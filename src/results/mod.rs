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
pub mod jobs;
pub mod lock;
pub mod plots;
pub mod progress;
pub mod sensitivity;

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
    /// Run only these jobs (`--job`, `--shard`): each writes its job file,
    /// and the tables wait for `reach merge`.
    pub select: Option<Select>,
    /// Keep the jobs whose files are complete for this spec and run the
    /// rest (`--resume`).
    pub resume: bool,
}

/// A subset of a run's jobs.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Select {
    /// These job ids (`reach jobs` lists them).
    Jobs(Vec<String>),
    /// `--shard K/N`: the jobs whose place in the run, from 0, is K-1 modulo N.
    Shard { k: usize, n: usize },
}

impl Select {
    /// Whether the job at `place` (from 0) with id `id` is selected.
    pub fn holds(&self, place: usize, id: &str) -> bool {
        match self {
            Select::Jobs(ids) => ids.iter().any(|i| i == id),
            Select::Shard { k, n } => place % n == k - 1,
        }
    }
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
            select: None,
            resume: false,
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
    /// Of `jobs`, how many were kept from an earlier process (`--resume`).
    pub resumed: usize,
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
    let plan = Plan::new(spec, id, &opts.run)?;
    if let Some(Select::Jobs(ids)) = &opts.select {
        let known: Vec<String> = plan.jobs().into_iter().map(|j| j.id).collect();
        if let Some(bad) = ids.iter().find(|i| !known.contains(i)) {
            return Err(Diagnostic::error(
                codes::BAD_ARGUMENT,
                format!("--job {bad}: experiment `{id}` has no such job"),
            )
            .maybe_help(crate::diag::did_you_mean(bad, known.iter().map(String::as_str)))
            .note("`reach jobs FILE` lists the jobs with their ids"));
        }
    }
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
        // a subset writes only its own job files (and the same spec.ron),
        // so shards may share a directory; whole runs hold it
        if opts.select.is_none() {
            claimed.lock = Some(lock::DirLock::acquire(&dir)?);
        }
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
    let mut plan = Plan::new(spec, id, &opts.run)?;
    let order: Vec<String> = plan.jobs().into_iter().map(|j| j.id).collect();
    if let Some(select) = &opts.select {
        let chosen: Vec<&String> = order
            .iter()
            .enumerate()
            .filter(|(k, i)| select.holds(*k, i))
            .map(|(_, i)| i)
            .collect();
        plan.retain(|i| chosen.iter().any(|c| *c == i));
    }
    let output = output_dir(spec, id, opts);
    let held = if claimed.experiment == id && output.as_deref() == claimed.dir() {
        claimed
    } else {
        // claimed for another experiment or directory: claim this one
        drop(claimed);
        preflight(spec, id, opts)?
    };
    let (spec_text, hash) = jobs::spec_text(spec, id, opts.run.seeds.as_deref())?;
    let mut files = Vec::new();
    // jobs finished by an earlier process, kept (`--resume`)
    let mut prior: Vec<JobOutput> = Vec::new();
    if let Some(dir) = &output {
        if opts.resume || opts.select.is_some() {
            // another spec's results are never mixed with these
            let records = jobs::load(dir, &hash)?;
            if opts.resume {
                for r in records {
                    if r.error.is_none() && order.contains(&r.id) {
                        if let Some(out) = r.output() {
                            prior.push(out);
                        }
                    }
                }
                in_order(&mut prior, &order);
                prior.dedup_by(|a, b| a.id == b.id);
                plan.retain(|i| !prior.iter().any(|p| p.id == i));
            }
        } else {
            // a fresh run replaces every job file
            jobs::clear(dir);
        }
        // the exact spec run, so that `reach run DIR/spec.ron` repeats it
        let path = dir.join("spec.ron");
        csv::write_atomic(&path, spec_text.as_bytes())?;
        files.push(path);
    }
    let display = progress::Show::new(opts.progress);
    let columns = csv::sweep_columns(spec, id);
    // a subset leaves the tables to `reach merge`
    let tables = match (&output, &opts.select) {
        (Some(d), None) => Some(csv::Tables::new(d, columns.clone()).with_prior(prior.clone(), order.clone())),
        _ => None,
    };
    let job_files = output.as_ref().map(|d| jobs::JobFiles::new(d, hash.clone()));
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
    if let Some(j) = &job_files {
        sinks.push(j);
    }
    sinks.push(listener);
    let ran = run::run_plan(spec, &plan, &opts.run, &Fanout(sinks));
    let kept = prior.len();
    let mut all = prior;
    all.extend(ran.jobs);
    in_order(&mut all, &order);
    let mut report = Report {
        output: output.clone(),
        files,
        jobs: all,
        errors: ran.errors,
        warnings: ran.warnings,
        resumed: kept,
    };
    if let Some(e) = job_files.and_then(jobs::JobFiles::fault) {
        report.errors.push(Diagnostic::error(
            codes::INTERMEDIATE_WRITE,
            format!("a job file could not be written: {e}"),
        ));
    }
    if let Some(dir) = output.as_ref().filter(|_| opts.select.is_none()) {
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
            let (mut drawn, faults) = draw_plots(spec, id, dir, &report.jobs);
            report.files.append(&mut drawn);
            report.errors.extend(faults);
        }
    }
    drop(held);
    Ok(report)
}

/// The plots of the jobs the tables keep, and no others.
fn draw_plots(spec: &Spec, id: &str, dir: &Path, jobs: &[JobOutput]) -> (Vec<PathBuf>, Vec<Diagnostic>) {
    let kept: Vec<JobOutput>;
    let drawn_jobs = if jobs.iter().all(csv::kept) {
        jobs
    } else {
        kept = jobs.iter().filter(|j| csv::kept(j)).cloned().collect();
        &kept[..]
    };
    let mut files = Vec::new();
    let mut errors = Vec::new();
    match plots::draw(spec, id, dir, drawn_jobs) {
        Ok(mut drawn) => files.append(&mut drawn),
        Err(e) => errors.push(Diagnostic::error(codes::PLOTS, format!("plots: {e}"))),
    }
    match sensitivity::draw(spec, id, dir, drawn_jobs) {
        Ok(mut drawn) => files.append(&mut drawn),
        Err(e) => errors.push(Diagnostic::error(codes::PLOTS, format!("sensitivity plot: {e}"))),
    }
    (files, errors)
}

/// Sort `jobs` into the order of the ids in `order` (unknown ids last).
fn in_order(jobs: &mut [JobOutput], order: &[String]) {
    let place: std::collections::HashMap<&str, usize> =
        order.iter().enumerate().map(|(k, i)| (i.as_str(), k)).collect();
    jobs.sort_by_key(|j| place.get(j.id.as_str()).copied().unwrap_or(usize::MAX));
}

/// What [`merge`] gathered.
#[derive(Debug, Default)]
pub struct Merged {
    /// Every file written.
    pub files: Vec<PathBuf>,
    /// The jobs gathered, in job order.
    pub jobs: usize,
    /// Ids of the run's jobs that no directory had a complete file for.
    pub missing: Vec<String>,
    /// Faults of the merged jobs and of drawing.
    pub errors: Vec<Diagnostic>,
}

/// `reach merge`: gather the job files of results directories `dirs` (each
/// holding the `spec.ron` of one run, `spec`, and its `jobs/`) into the
/// tables and plots of `out`, in job order: the same bytes as a run in one
/// process. Files of another spec are refused, naming both hashes.
pub fn merge(spec: &Spec, spec_text: &str, dirs: &[PathBuf], out: &Path, plots: bool) -> Result<Merged, Diagnostic> {
    let id = spec
        .experiments
        .keys()
        .next()
        .cloned()
        .ok_or_else(|| Diagnostic::error(codes::NO_EXPERIMENT, "the spec.ron has no experiment to merge"))?;
    let hash = jobs::spec_hash(spec_text);
    let plan = Plan::new(spec, &id, &RunOptions::new(out))?;
    let order: Vec<String> = plan.jobs().into_iter().map(|j| j.id).collect();
    let mut gathered: Vec<JobOutput> = Vec::new();
    for dir in dirs {
        for r in jobs::load(dir, &hash)? {
            if order.contains(&r.id) && !gathered.iter().any(|g| g.id == r.id) {
                if let Some(o) = r.output() {
                    gathered.push(o);
                }
            }
        }
    }
    in_order(&mut gathered, &order);
    writable(out).map_err(|e| output_unwritable(out, e))?;
    let lock = lock::DirLock::acquire(out)?;
    let mut merged = Merged {
        missing: order
            .iter()
            .filter(|i| !gathered.iter().any(|g| g.id == **i))
            .cloned()
            .collect(),
        jobs: gathered.len(),
        ..Merged::default()
    };
    for j in &gathered {
        if let Some(e) = &j.error {
            merged
                .errors
                .push(e.clone().context(format_args!("agent `{}` seed {}", j.name(), j.seed)));
        }
    }
    let spec_path = out.join("spec.ron");
    if std::fs::read_to_string(&spec_path).ok().as_deref() != Some(spec_text) {
        csv::write_atomic(&spec_path, spec_text.as_bytes())?;
        merged.files.push(spec_path);
    }
    // every job file into `out` too, so it can be resumed or merged again
    for j in &gathered {
        if !jobs::path_of(out, &j.id).exists() {
            jobs::write(out, j, &hash).map_err(|e| Diagnostic::error(codes::CANNOT_WRITE, e))?;
        }
    }
    let outs: Vec<&JobOutput> = gathered.iter().collect();
    merged
        .files
        .extend(csv::write_all(out, &csv::sweep_columns(spec, &id), &outs)?);
    if plots {
        let (mut drawn, faults) = draw_plots(spec, &id, out, &gathered);
        merged.files.append(&mut drawn);
        merged.errors.extend(faults);
    }
    drop(lock);
    Ok(merged)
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
