//! Jobs as the unit of results: every finished job of a run is kept in its
//! own file, `DIR/jobs/ID.ron` (a [`JobRecord`]: the spec hash of the run,
//! the job's id, and everything it produced), written whole or not at all
//! through [`crate::durable`]. The tidy tables and plots are gathered from
//! job outputs in job order, so a run in one process, shards run apart and
//! [`merge`]d, and a run resumed after a kill ([`load`]) write the same bytes.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use serde::{Deserialize, Serialize};

use crate::diag::{codes, Diagnostic};
use crate::run::{
    EpisodeEnd, EpisodeRow, EvalRow, Event, GraphSnapshot, JobId, JobOutput, Route, Sink, TrajectorySnapshot,
};
use crate::spec::Spec;

/// The directory of job files in a results directory.
pub const JOBS_DIR: &str = "jobs";

/// Bumped whenever a field of [`JobRecord`] changes meaning.
pub const RECORD_VERSION: u32 = 1;

/// The spec hash of a run: FNV-1a of its `spec.ron` text.
pub fn spec_hash(spec_ron: &str) -> String {
    format!("fnv1a64:{}", crate::learn::checkpoint::fnv1a(spec_ron))
}

/// A diagnostic as a job file keeps it: code and message.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fault {
    pub code: String,
    pub message: String,
}

/// One training episode, as a job file keeps it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Episode {
    pub phase: String,
    pub episode: u64,
    pub step: u64,
    pub length: u32,
    pub reward: f64,
    pub reached: bool,
    pub end: EpisodeEnd,
}

/// One finished job: `DIR/jobs/ID.ron`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JobRecord {
    pub version: u32,
    /// [`spec_hash`] of the run's `spec.ron`.
    pub spec_hash: String,
    pub id: String,
    pub experiment: String,
    pub env: String,
    pub agent: String,
    pub series: String,
    pub sweep: Vec<(String, Option<String>)>,
    pub seed: u64,
    pub steps: u64,
    pub updates: u64,
    pub phases: Vec<(String, u64)>,
    pub evals: Vec<EvalRow>,
    pub episodes: Vec<Episode>,
    pub snapshots: Vec<GraphSnapshot>,
    pub trajectories: Vec<TrajectorySnapshot>,
    pub route: Option<Route>,
    pub checkpoint: Option<PathBuf>,
    pub error: Option<Fault>,
    pub warnings: Vec<Fault>,
}

fn fault(d: &Diagnostic) -> Fault {
    Fault {
        code: d.code.to_string(),
        message: d.message.clone(),
    }
}

/// The phase names are the runtime's own (`&'static str`); one read back is
/// mapped onto them.
fn phase(name: &str) -> Option<&'static str> {
    EpisodeEnd::PHASES.iter().copied().find(|p| *p == name)
}

/// The codes a job's fault or warning can have.
const JOB_CODES: [&str; 15] = [
    codes::BUILD,
    codes::RUN,
    codes::JOB,
    codes::CANCELLED,
    codes::OUT_OF_MEMORY,
    codes::STALLED,
    codes::MEMORY_ESTIMATE,
    codes::TIME_ESTIMATE,
    codes::FROZEN_UNTRAINED,
    codes::GRAPH_NOT_GROWING,
    codes::CHECKPOINT_LOAD,
    codes::CHECKPOINT_SAVE,
    codes::CHECKPOINT_NON_FINITE,
    codes::CHECKPOINT_CHECKSUM,
    codes::INTERNAL,
];

/// A code read back, mapped onto the known one of that name.
fn code(name: &str) -> &'static str {
    JOB_CODES.iter().copied().find(|c| *c == name).unwrap_or(codes::JOB)
}

/// The largest job file read back (a job's rows and snapshots).
const MAX_RECORD: u64 = 1 << 30;

fn is_regular(p: &Path) -> bool {
    std::fs::symlink_metadata(p).is_ok_and(|m| m.is_file())
}

fn read_capped(p: &Path) -> Result<String, String> {
    let len = std::fs::metadata(p).map_err(|e| e.to_string())?.len();
    if len > MAX_RECORD {
        return Err(format!("{len} bytes is larger than a job file can be"));
    }
    std::fs::read_to_string(p).map_err(|e| e.to_string())
}

impl JobRecord {
    /// The record of a finished job of the run whose spec hash is `hash`.
    pub fn of(job: &JobOutput, hash: &str) -> JobRecord {
        JobRecord {
            version: RECORD_VERSION,
            spec_hash: hash.to_string(),
            id: job.id.clone(),
            experiment: job.experiment.clone(),
            env: job.env.clone(),
            agent: job.agent.clone(),
            series: job.series.clone(),
            sweep: job.sweep.clone(),
            seed: job.seed,
            steps: job.steps,
            updates: job.updates,
            phases: job.phases.iter().map(|(p, s)| (p.to_string(), *s)).collect(),
            evals: job.evals.clone(),
            episodes: job
                .episodes
                .iter()
                .map(|e| Episode {
                    phase: e.phase.to_string(),
                    episode: e.episode,
                    step: e.step,
                    length: e.length,
                    reward: e.reward,
                    reached: e.reached,
                    end: e.end,
                })
                .collect(),
            snapshots: job.snapshots.clone(),
            trajectories: job.trajectories.clone(),
            route: job.route.clone(),
            checkpoint: job.checkpoint.clone(),
            error: job.error.as_ref().map(fault),
            warnings: job.warnings.iter().map(fault).collect(),
        }
    }

    /// The job's output again; `None` if a phase is not one the runtime has.
    pub fn output(&self) -> Option<JobOutput> {
        let phases = self
            .phases
            .iter()
            .map(|(p, s)| Some((phase(p)?, *s)))
            .collect::<Option<Vec<_>>>()?;
        let episodes = self
            .episodes
            .iter()
            .map(|e| {
                Some(EpisodeRow {
                    phase: phase(&e.phase)?,
                    episode: e.episode,
                    step: e.step,
                    length: e.length,
                    reward: e.reward,
                    reached: e.reached,
                    end: e.end,
                })
            })
            .collect::<Option<Vec<_>>>()?;
        let diag = |f: &Fault, warning: bool| {
            if warning {
                Diagnostic::warning(code(&f.code), f.message.clone())
            } else {
                Diagnostic::error(code(&f.code), f.message.clone())
            }
        };
        Some(JobOutput {
            experiment: self.experiment.clone(),
            env: self.env.clone(),
            agent: self.agent.clone(),
            seed: self.seed,
            id: self.id.clone(),
            series: self.series.clone(),
            sweep: self.sweep.clone(),
            evals: self.evals.clone(),
            episodes,
            phases,
            snapshots: self.snapshots.clone(),
            trajectories: self.trajectories.clone(),
            route: self.route.clone(),
            steps: self.steps,
            updates: self.updates,
            checkpoint: self.checkpoint.clone(),
            error: self.error.as_ref().map(|f| diag(f, false)),
            cancelled: false,
            warnings: self.warnings.iter().map(|f| diag(f, true)).collect(),
        })
    }

    fn to_ron(&self) -> Result<String, ron::Error> {
        let config = ron::ser::PrettyConfig::new()
            .indentor(" ".to_string())
            .struct_names(true);
        ron::Options::default()
            .without_recursion_limit()
            .to_string_pretty(self, config)
    }
}

/// Where job `id`'s file is in results directory `dir`.
pub fn path_of(dir: &Path, id: &str) -> PathBuf {
    dir.join(JOBS_DIR).join(format!("{id}.ron"))
}

/// Write job `job`'s file into `dir` (whole or not at all).
pub fn write(dir: &Path, job: &JobOutput, hash: &str) -> Result<PathBuf, String> {
    let text = JobRecord::of(job, hash)
        .to_ron()
        .map_err(|e| format!("cannot serialise job {}: {e}", job.id))?;
    let path = path_of(dir, &job.id);
    std::fs::create_dir_all(dir.join(JOBS_DIR)).map_err(|e| format!("{}: {e}", dir.join(JOBS_DIR).display()))?;
    crate::durable::write_atomic(&path, text.as_bytes()).map_err(|e| e.to_string())?;
    Ok(path)
}

/// What a results directory's job files hold.
#[derive(Debug, Default)]
pub struct Found {
    /// Complete records read, by file name order.
    pub records: Vec<JobRecord>,
    /// Files that are not job records (cut, edited, of another version).
    pub unreadable: Vec<(PathBuf, String)>,
}

/// Read every job file of `dir` (none when it has no `jobs/`).
pub fn read_all(dir: &Path) -> Found {
    let mut found = Found::default();
    let Ok(entries) = std::fs::read_dir(dir.join(JOBS_DIR)) else {
        return found;
    };
    let mut paths: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "ron") && is_regular(p))
        .collect();
    paths.sort();
    for path in paths {
        let text = match read_capped(&path) {
            Ok(t) => t,
            Err(e) => {
                found.unreadable.push((path, e));
                continue;
            }
        };
        match ron::Options::default()
            .without_recursion_limit()
            .from_str::<JobRecord>(&text)
        {
            Ok(r) if r.version == RECORD_VERSION && path.file_stem().is_some_and(|s| s == r.id.as_str()) => {
                found.records.push(r)
            }
            Ok(r) => found.unreadable.push((
                path,
                format!(
                    "record of job {} (version {}) under another name or version",
                    r.id, r.version
                ),
            )),
            Err(e) => found.unreadable.push((path, e.to_string())),
        }
    }
    found
}

/// A resume or merge over job files of another run: refused, naming both hashes.
pub fn other_spec(dir: &Path, ours: &str, theirs: &str) -> Diagnostic {
    Diagnostic::error(
        codes::OTHER_RUN,
        format!(
            "{} holds results of another spec: its hash is {theirs}, this run's is {ours}",
            dir.display()
        ),
    )
    .help("the script, its seeds or a parameter changed since those results were written: run into another --out, or without --resume to replace them")
}

/// The job files of `dir` for a run whose spec hash is `hash`, checked:
/// any record (or `spec.ron`) of another spec hash refuses the lot.
pub fn load(dir: &Path, hash: &str) -> Result<Vec<JobRecord>, Diagnostic> {
    if let Ok(text) = std::fs::read_to_string(dir.join("spec.ron")) {
        let theirs = spec_hash(&text);
        if theirs != hash {
            return Err(other_spec(dir, hash, &theirs));
        }
    }
    let found = read_all(dir);
    if let Some(r) = found.records.iter().find(|r| r.spec_hash != hash) {
        return Err(other_spec(dir, hash, &r.spec_hash));
    }
    Ok(found.records)
}

/// Remove the job files of `dir` (a fresh run replaces them all).
pub fn clear(dir: &Path) {
    if let Ok(entries) = std::fs::read_dir(dir.join(JOBS_DIR)) {
        for e in entries.flatten() {
            let p = e.path();
            if p.extension().is_some_and(|x| x == "ron") && is_regular(&p) {
                let _ = std::fs::remove_file(p);
            }
        }
    }
}

/// A sink that writes each job's file as the job finishes; a job cut by
/// cancellation is not complete and gets none.
pub struct JobFiles {
    dir: PathBuf,
    hash: String,
    written: Mutex<BTreeSet<String>>,
    fault: Mutex<Option<String>>,
}

impl JobFiles {
    pub fn new(dir: impl Into<PathBuf>, hash: impl Into<String>) -> JobFiles {
        JobFiles {
            dir: dir.into(),
            hash: hash.into(),
            written: Mutex::new(BTreeSet::new()),
            fault: Mutex::new(None),
        }
    }

    /// The first write that failed, if one did.
    pub fn fault(self) -> Option<String> {
        self.fault.into_inner().ok().flatten()
    }
}

impl Sink for JobFiles {
    fn event(&self, _: &JobId<'_>, event: &Event<'_>) {
        let Event::Finished(jobs) = event else { return };
        let Ok(mut written) = self.written.lock() else { return };
        for j in jobs.iter() {
            if j.cancelled || j.id.is_empty() || written.contains(&j.id) {
                continue;
            }
            written.insert(j.id.clone());
            if let Err(e) = write(&self.dir, j, &self.hash) {
                if let Ok(mut f) = self.fault.lock() {
                    f.get_or_insert(e);
                }
            }
        }
    }
}

/// `spec.ron`'s text for experiment `id` run with `seeds`, and its hash.
pub fn spec_text(spec: &Spec, id: &str, seeds: Option<&[u64]>) -> Result<(String, String), Diagnostic> {
    let ran = super::spec_in_results(spec, id, seeds);
    let text = ran
        .to_ron()
        .map_err(|e| Diagnostic::error(codes::RUN, format!("cannot serialise the spec: {e}")))?;
    let hash = spec_hash(&text);
    Ok((text, hash))
}
