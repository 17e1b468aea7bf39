//! `reach run --slurm`: an experiment's jobs as a Slurm job array.
//!
//! [`prepare`] decides which jobs the array runs (all of them, or with
//! `--resume` those without a complete, fault-free job file for this very
//! spec) and deals them to array tasks; [`script`] writes the sbatch script,
//! in which task K runs `reach run FILE --experiment E --out OUT --job ID…`
//! with the same binary; [`submit`] hands it to `sbatch --parsable`;
//! [`wait`] polls `squeue` until the array has ended and asks `sacct` how
//! each task ended; [`failed`] names the tasks that did not finish, with
//! their logs. The results directory is the unit throughout: every task
//! writes only its jobs' files under `OUT/jobs/`, and `reach merge OUT`
//! (or `--wait`) gathers them into the tables and plots, the bytes of a run
//! in one process. Slurm's own files go under `OUT/slurm/`: the script as
//! submitted (`ARRAY.sbatch`) and one log per task (`logs/ARRAY_TASK.out`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use crate::diag::{codes, Diagnostic};
use crate::results::{csv, jobs, lock};
use crate::run::{Plan, RunOptions};
use crate::spec::Spec;

/// Slurm's files in a results directory.
pub const SLURM_DIR: &str = "slurm";

/// How the array is asked for.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// `--partition`.
    pub partition: Option<String>,
    /// `--time`: each task's limit, in any form sbatch takes.
    pub time: Option<String>,
    /// `--cpus-per-task`; each task runs this many of its jobs at once.
    pub cpus_per_task: Option<usize>,
    /// More `#SBATCH` lines, as written (`--account=x`, `--mem=4G`).
    pub sbatch_args: Vec<String>,
    /// Shell lines every task runs before reach (`module load …`).
    pub prelude: Vec<String>,
    /// At most this many tasks, the jobs dealt round-robin; one task per job without it.
    pub tasks: Option<usize>,
    /// Submit only the jobs without a complete file (`--resume`).
    pub resume: bool,
}

/// What each array task runs: this binary on this script, from the
/// directory it was submitted from, with the options of the command line
/// that concern a job (`--seeds`, `--publish`, `--connect`, …) in `forward`.
#[derive(Clone, Debug)]
pub struct TaskCommand {
    /// The reach binary (absolute).
    pub exe: PathBuf,
    /// The directory the task runs in (absolute): the one `reach run --slurm`
    /// ran in, so that `file`, as given there, names the same script and its
    /// spec (which records the path) hashes the same.
    pub workdir: PathBuf,
    /// The script or `spec.ron`, as given on the command line.
    pub file: PathBuf,
    /// Options passed on to `reach run` as they are.
    pub forward: Vec<String>,
}

/// An experiment's jobs dealt to the tasks of one array.
#[derive(Clone, Debug)]
pub struct Array {
    pub experiment: String,
    /// The results directory (absolute).
    pub dir: PathBuf,
    /// Each task's job ids, task 0 first.
    pub tasks: Vec<Vec<String>>,
    /// The experiment's jobs in all.
    pub total: usize,
    /// Jobs whose files were complete already (`--resume`), not submitted.
    pub kept: usize,
}

impl Array {
    /// The jobs submitted.
    pub fn submitted(&self) -> usize {
        self.tasks.iter().map(Vec::len).sum()
    }
}

/// Deal `ids` to at most `tasks` tasks: job k to task k mod n, as
/// `--shard K/N` deals a run's jobs.
pub fn deal(ids: &[String], tasks: Option<usize>) -> Vec<Vec<String>> {
    // at least one task for any job, never more tasks than jobs
    let n = tasks.unwrap_or(ids.len()).max(1).min(ids.len());
    let mut dealt = vec![Vec::new(); n];
    for (k, id) in ids.iter().enumerate() {
        dealt[k % n].push(id.clone());
    }
    dealt
}

/// Get experiment `id`'s results directory `dir` ready for an array and
/// say which jobs it runs: `dir` is created and briefly locked (no whole
/// run may hold it), its `spec.ron` written (so it is a results directory
/// before the first task starts), and, unless `opts.resume`, its old job
/// files removed, as a fresh run removes them. With `opts.resume`, results
/// of another spec are refused (E1010, naming both hashes) and the jobs
/// with complete, fault-free files are left out.
pub fn prepare(spec: &Spec, id: &str, seeds: Option<&[u64]>, dir: &Path, opts: &Options) -> Result<Array, Diagnostic> {
    let run = RunOptions {
        seeds: seeds.map(<[u64]>::to_vec),
        ..RunOptions::new(dir)
    };
    let plan = Plan::new(spec, id, &run)?;
    let order: Vec<String> = plan.jobs().into_iter().map(|j| j.id).collect();
    let (text, hash) = jobs::spec_text(spec, id, seeds)?;
    let logs = dir.join(SLURM_DIR).join("logs");
    std::fs::create_dir_all(&logs).map_err(|e| {
        Diagnostic::error(codes::RUN, format!("cannot create {}: {e}", logs.display()))
            .help("--slurm writes its script and the tasks' logs under OUT/slurm/, on a file system the nodes share")
    })?;
    let held = lock::DirLock::acquire(dir)?;
    let mut done: Vec<String> = Vec::new();
    if opts.resume {
        for r in jobs::load(dir, &hash)? {
            if r.error.is_none() && order.contains(&r.id) && !done.contains(&r.id) {
                done.push(r.id);
            }
        }
    } else {
        jobs::clear(dir);
    }
    csv::write_atomic(&dir.join("spec.ron"), text.as_bytes())?;
    drop(held);
    let todo: Vec<String> = order.iter().filter(|i| !done.contains(i)).cloned().collect();
    Ok(Array {
        experiment: id.to_string(),
        dir: dir.to_path_buf(),
        tasks: deal(&todo, opts.tasks),
        total: order.len(),
        kept: done.len(),
    })
}

/// A word of the task's command line, quoted for the shell.
fn quoted(word: &str) -> Result<String, Diagnostic> {
    shlex::try_quote(word).map(|q| q.into_owned()).map_err(|e| {
        Diagnostic::error(
            codes::BAD_ARGUMENT,
            format!("`{}` cannot be written in an sbatch script: {e}", word.escape_debug()),
        )
    })
}

fn path_word(p: &Path) -> Result<String, Diagnostic> {
    let text = p.to_str().ok_or_else(|| {
        Diagnostic::error(
            codes::BAD_ARGUMENT,
            format!(
                "{} is not UTF-8, so it cannot be written in an sbatch script",
                p.display()
            ),
        )
    })?;
    quoted(text)
}

/// One `#SBATCH` line: sbatch reads it up to its end, so no line break.
fn directive(option: &str) -> Result<String, Diagnostic> {
    if option.contains(['\n', '\r']) {
        return Err(Diagnostic::error(
            codes::BAD_ARGUMENT,
            format!("--sbatch-arg `{}` holds a line break", option.escape_debug()),
        )
        .help("give one sbatch option per --sbatch-arg, e.g. `--sbatch-arg=--mem=4G`"));
    }
    Ok(format!("#SBATCH {option}\n"))
}

/// A path as an `#SBATCH` line can hold it, in double quotes.
fn sbatch_path(p: &Path) -> Result<&str, Diagnostic> {
    p.to_str().filter(|l| !l.contains(['"', '\n', '\r'])).ok_or_else(|| {
        Diagnostic::error(
            codes::BAD_ARGUMENT,
            format!(
                "{} cannot be named in an #SBATCH line (not UTF-8, or a quote or line break in it)",
                p.display()
            ),
        )
    })
}

/// Where task `task` of array `array` logs.
pub fn log_path(dir: &Path, array: &str, task: usize) -> PathBuf {
    dir.join(SLURM_DIR).join("logs").join(format!("{array}_{task}.out"))
}

/// The sbatch script of `array`: task K runs `cmd` on task K's jobs.
pub fn script(array: &Array, cmd: &TaskCommand, opts: &Options) -> Result<String, Diagnostic> {
    let logs = array.dir.join(SLURM_DIR).join("logs").join("%A_%a.out");
    let logs = sbatch_path(&logs)?;
    let workdir = sbatch_path(&cmd.workdir)?;
    let mut s = String::from("#!/bin/bash\n");
    s.push_str(&format!(
        "# Written by `reach run --slurm` for experiment `{}`: array task K runs the\n\
         # jobs listed for K below (ids as `reach jobs` lists them), each writing its\n\
         # file under {}/jobs/; `reach merge` gathers them into the tables and plots.\n",
        array.experiment,
        array.dir.display()
    ));
    s.push_str(&directive(&format!("--job-name=reach-{}", array.experiment))?);
    s.push_str(&directive(&format!(
        "--array=0-{}",
        array.tasks.len().saturating_sub(1)
    ))?);
    s.push_str(&directive(&format!("--output=\"{logs}\""))?);
    s.push_str(&directive(&format!("--chdir=\"{workdir}\""))?);
    if let Some(p) = &opts.partition {
        s.push_str(&directive(&format!("--partition={p}"))?);
    }
    if let Some(t) = &opts.time {
        s.push_str(&directive(&format!("--time={t}"))?);
    }
    if let Some(c) = opts.cpus_per_task {
        s.push_str(&directive(&format!("--cpus-per-task={c}"))?);
    }
    for a in &opts.sbatch_args {
        s.push_str(&directive(a)?);
    }
    for line in &opts.prelude {
        s.push_str(line);
        s.push('\n');
    }
    s.push_str("case \"${SLURM_ARRAY_TASK_ID:?this script is run by sbatch as an array}\" in\n");
    for (k, ids) in array.tasks.iter().enumerate() {
        let words = ids.iter().map(|i| quoted(i)).collect::<Result<Vec<_>, _>>()?;
        s.push_str(&format!("  {k}) set -- {} ;;\n", words.join(" ")));
    }
    s.push_str("  *) echo \"array task $SLURM_ARRAY_TASK_ID has no jobs in this script\" >&2; exit 2 ;;\nesac\n");
    let mut words = vec![
        path_word(&cmd.exe)?,
        "run".to_string(),
        path_word(&cmd.file)?,
        "--experiment".to_string(),
        quoted(&array.experiment)?,
        "--out".to_string(),
        path_word(&array.dir)?,
    ];
    for f in &cmd.forward {
        words.push(quoted(f)?);
    }
    words.push("--job".to_string());
    words.push("\"$@\"".to_string());
    s.push_str(&format!("exec {}\n", words.join(" ")));
    Ok(s)
}

/// Where a command is on `PATH`, if it is.
fn on_path(command: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path).map(|d| d.join(command)).find(|p| {
        std::fs::metadata(p).is_ok_and(|m| {
            use std::os::unix::fs::PermissionsExt;
            m.is_file() && m.permissions().mode() & 0o111 != 0
        })
    })
}

/// A Slurm command that is not installed: E1012, naming it.
fn missing(command: &str, why: &str) -> Diagnostic {
    Diagnostic::error(
        codes::SLURM_MISSING,
        format!("`{command}` was not found on PATH: {why}"),
    )
    .help("run on a machine with Slurm's client commands (a cluster's login node), or install them (Debian: `apt-get install slurm-client`)")
}

/// Check that the Slurm commands `--slurm` (and `--wait`) call are installed,
/// before anything is written.
pub fn check_commands(wait: bool) -> Result<(), Diagnostic> {
    if on_path("sbatch").is_none() {
        return Err(missing("sbatch", "--slurm submits the jobs as a job array with sbatch"));
    }
    if wait && on_path("squeue").is_none() {
        return Err(missing("squeue", "--wait asks squeue whether the array has ended"));
    }
    Ok(())
}

/// Run a Slurm command and return its stdout; a failure is E1013 with its stderr.
fn call(command: &str, args: &[&str]) -> Result<String, Diagnostic> {
    let out = Command::new(command).args(args).output().map_err(|e| {
        if e.kind() == std::io::ErrorKind::NotFound {
            missing(command, "reach run --slurm calls it")
        } else {
            Diagnostic::error(codes::SLURM_FAILED, format!("cannot run `{command}`: {e}"))
        }
    })?;
    if !out.status.success() {
        let stderr = String::from_utf8_lossy(&out.stderr);
        let mut fault = Diagnostic::error(
            codes::SLURM_FAILED,
            format!("`{command} {}` failed ({})", args.join(" "), out.status),
        );
        if !stderr.trim().is_empty() {
            fault = fault.note(format!("{command} said: {}", stderr.trim()));
        }
        return Err(fault);
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// An array handed to Slurm.
#[derive(Clone, Debug)]
pub struct Submitted {
    /// Slurm's job id of the array.
    pub id: String,
    /// The script as submitted: `OUT/slurm/ID.sbatch`.
    pub script: PathBuf,
}

/// Write `text` as `array`'s script under `OUT/slurm/` and submit it with
/// `sbatch --parsable`; the script is then kept as `OUT/slurm/ID.sbatch`.
pub fn submit(array: &Array, text: &str) -> Result<Submitted, Diagnostic> {
    let dir = array.dir.join(SLURM_DIR);
    let staged = dir.join(format!("submit-{}.sbatch", std::process::id()));
    csv::write_atomic(&staged, text.as_bytes())?;
    let staged_text = staged.to_string_lossy().into_owned();
    let said = call("sbatch", &["--parsable", &staged_text]);
    let said = match said {
        Ok(s) => s,
        Err(e) => {
            let e = e.help(
                "sbatch refused the script: check --partition, --time and --sbatch-arg against the cluster (`sinfo`); \
                 an array larger than its MaxArraySize needs --tasks N",
            );
            // kept for a look at what sbatch refused
            let kept = dir.join("rejected.sbatch");
            let _ = std::fs::rename(&staged, &kept);
            return Err(e.note(format!("the script sbatch was given is kept as {}", kept.display())));
        }
    };
    // `--parsable`: `ID` or `ID;CLUSTER`
    let id = said.trim().split(';').next().unwrap_or_default().to_string();
    if id.is_empty() || !id.bytes().all(|b| b.is_ascii_digit()) {
        return Err(Diagnostic::error(
            codes::SLURM_FAILED,
            format!(
                "sbatch --parsable printed `{}`, not a job id",
                said.trim().escape_debug()
            ),
        ));
    }
    let script = dir.join(format!("{id}.sbatch"));
    std::fs::rename(&staged, &script)
        .map_err(|e| Diagnostic::error(codes::CANNOT_WRITE, format!("{}: {e}", script.display())))?;
    Ok(Submitted { id, script })
}

/// How one array task ended, as `sacct` says.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TaskEnd {
    pub task: usize,
    /// `COMPLETED`, `FAILED`, `TIMEOUT`, `CANCELLED`, `OUT_OF_MEMORY`, …
    pub state: String,
    /// `EXIT:SIGNAL`.
    pub exit: String,
}

/// Slurm states after which a job does not run again.
const ENDED: [&str; 10] = [
    "COMPLETED",
    "FAILED",
    "CANCELLED",
    "TIMEOUT",
    "OUT_OF_MEMORY",
    "NODE_FAIL",
    "PREEMPTED",
    "BOOT_FAIL",
    "DEADLINE",
    "REVOKED",
];

/// The task numbers a `sacct` job id of array `array` names: `ARRAY_3`, or
/// tasks that never started, `ARRAY_[0-2,5]` (a throttle `%N` ignored).
fn tasks_named(array: &str, job: &str) -> Vec<usize> {
    let Some(rest) = job.strip_prefix(array).and_then(|t| t.strip_prefix('_')) else {
        return Vec::new();
    };
    if let Ok(task) = rest.parse::<usize>() {
        return vec![task];
    }
    let Some(inner) = rest.strip_prefix('[').and_then(|r| r.split(']').next()) else {
        return Vec::new();
    };
    let inner = inner.split('%').next().unwrap_or_default();
    let mut tasks = Vec::new();
    for part in inner.split(',') {
        let bounds = match part.split_once('-') {
            Some((a, b)) => a.parse::<usize>().ok().zip(b.parse::<usize>().ok()),
            None => part.parse::<usize>().ok().map(|a| (a, a)),
        };
        // a range no array of ours can have is not read
        if let Some((a, b)) = bounds.filter(|(a, b)| a <= b && b - a < 1 << 20) {
            tasks.extend(a..=b);
        }
    }
    tasks
}

/// The array's tasks in `sacct -X -n -P -o JobID,State,ExitCode` lines
/// (`ARRAY_TASK|STATE|EXIT`, or `ARRAY_[0-5]|…` for tasks that never started).
pub fn parse_sacct(array: &str, text: &str) -> Vec<TaskEnd> {
    let mut found = BTreeMap::new();
    for line in text.lines() {
        let mut fields = line.trim().split('|');
        let (Some(job), Some(state), Some(exit)) = (fields.next(), fields.next(), fields.next()) else {
            continue;
        };
        // `CANCELLED by 0`
        let state = state.split_whitespace().next().unwrap_or_default().to_string();
        for task in tasks_named(array, job) {
            found.insert(
                task,
                TaskEnd {
                    task,
                    state: state.clone(),
                    exit: exit.to_string(),
                },
            );
        }
    }
    found.into_values().collect()
}

/// `squeue -h -r -j ID -o %T` once: the states of the array's tasks still
/// queued or running; none once it has ended (Slurm forgets an ended
/// array after `MinJobAge`, and then calls the id invalid: ended too).
fn queued(array: &str) -> Result<Vec<String>, Diagnostic> {
    match call("squeue", &["-h", "-r", "-j", array, "-o", "%T"]) {
        Ok(text) => Ok(text
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .map(String::from)
            .collect()),
        Err(e) if e.notes.iter().any(|n| n.contains("Invalid job id")) => Ok(Vec::new()),
        Err(e) => Err(e),
    }
}

/// Wait until array `array` of `tasks` tasks has ended, polling `squeue`
/// (a second apart at first, then up to 30 s), then ask `sacct` how each
/// task ended, until it knows them all (accounting lags the controller by
/// a moment) or a minute has passed. `None` when `sacct` cannot say (not
/// installed, or the cluster keeps no accounting): the job files then tell
/// which tasks failed. `progress` prints the counts as they change.
pub fn wait(array: &str, tasks: usize, progress: bool) -> Result<Option<Vec<TaskEnd>>, Diagnostic> {
    let mut pause = Duration::from_secs(1);
    let mut last = String::new();
    let mut faults = 0;
    loop {
        match queued(array) {
            Ok(states) if states.is_empty() => break,
            Ok(states) => {
                faults = 0;
                let mut counts: BTreeMap<String, usize> = BTreeMap::new();
                for s in states {
                    *counts.entry(s.to_lowercase()).or_default() += 1;
                }
                let line: Vec<String> = counts.iter().map(|(s, n)| format!("{n} {s}")).collect();
                let line = line.join(", ");
                if progress && line != last {
                    crate::errln!("array {array}: {line}");
                }
                last = line;
            }
            // a controller that does not answer for a while is a fault; once is not
            Err(e) => {
                faults += 1;
                if faults >= 5 {
                    return Err(e);
                }
            }
        }
        std::thread::sleep(pause);
        pause = (pause * 3 / 2).min(Duration::from_secs(30));
    }
    if on_path("sacct").is_none() {
        return Ok(None);
    }
    let started = Instant::now();
    loop {
        let ends = match call("sacct", &["-j", array, "-X", "-n", "-P", "-o", "JobID,State,ExitCode"]) {
            Ok(text) => parse_sacct(array, &text),
            Err(_) => return Ok(None),
        };
        let known = ends.iter().filter(|e| ENDED.contains(&e.state.as_str())).count();
        if known >= tasks || started.elapsed() > Duration::from_secs(60) {
            return Ok(Some(ends));
        }
        std::thread::sleep(Duration::from_millis(500));
    }
}

/// A task that did not finish its jobs.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Failed {
    pub task: usize,
    /// Its jobs without a complete, fault-free file.
    pub jobs: Vec<String>,
    /// How Slurm says it ended, if `sacct` said.
    pub end: Option<TaskEnd>,
    /// Its log.
    pub log: PathBuf,
}

/// The tasks of `array` (submitted as `id`) that failed: `sacct` says they
/// did not complete, or a job of theirs has no complete, fault-free file
/// (the results directory is the judge where `sacct` cannot say).
pub fn failed(array: &Array, id: &str, ends: Option<&[TaskEnd]>) -> Vec<Failed> {
    let good: Vec<String> = std::fs::read_to_string(array.dir.join("spec.ron"))
        .ok()
        .and_then(|text| {
            let hash = jobs::spec_hash(&text);
            jobs::load(&array.dir, &hash).ok()
        })
        .unwrap_or_default()
        .into_iter()
        .filter(|r| r.error.is_none())
        .map(|r| r.id)
        .collect();
    let mut out = Vec::new();
    for (k, ids) in array.tasks.iter().enumerate() {
        let end = ends.and_then(|e| e.iter().find(|e| e.task == k)).cloned();
        let lacking: Vec<String> = ids.iter().filter(|i| !good.contains(i)).cloned().collect();
        let slurm_failed = end.as_ref().is_some_and(|e| e.state != "COMPLETED");
        if slurm_failed || !lacking.is_empty() {
            out.push(Failed {
                task: k,
                jobs: lacking,
                end,
                log: log_path(&array.dir, id, k),
            });
        }
    }
    out
}

/// E1014: the failed tasks of array `id`, each with its state and log.
pub fn failed_diagnostic(array: &Array, id: &str, failed: &[Failed]) -> Diagnostic {
    let n = failed.len();
    let mut d = Diagnostic::error(
        codes::SLURM_TASKS_FAILED,
        format!(
            "experiment `{}`: {n} of the {} task{} of Slurm array {id} failed",
            array.experiment,
            array.tasks.len(),
            if array.tasks.len() == 1 { "" } else { "s" }
        ),
    );
    for f in failed {
        let how = match &f.end {
            Some(e) => format!("{} (exit {})", e.state, e.exit),
            None => "ended".to_string(),
        };
        let jobs = if f.jobs.is_empty() {
            String::new()
        } else {
            format!(
                ", no complete fault-free result for job{} {}",
                if f.jobs.len() == 1 { "" } else { "s" },
                f.jobs.join(", ")
            )
        };
        d = d.note(format!("task {}: {how}{jobs}; log {}", f.task, f.log.display()));
    }
    d.help("read the logs; `reach run FILE --slurm --resume` submits again only the jobs whose results are missing")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ids(n: usize) -> Vec<String> {
        (0..n).map(|k| format!("j{k}")).collect()
    }

    #[test]
    fn jobs_are_dealt_round_robin_to_at_most_the_tasks_asked_for() {
        assert_eq!(deal(&ids(3), None), vec![vec!["j0"], vec!["j1"], vec!["j2"]]);
        assert_eq!(deal(&ids(5), Some(2)), vec![vec!["j0", "j2", "j4"], vec!["j1", "j3"]]);
        // more tasks than jobs: one job each
        assert_eq!(deal(&ids(2), Some(8)).len(), 2);
        assert!(deal(&[], None).is_empty());
    }

    #[test]
    fn sacct_lines_are_read_per_task_and_ranges_of_tasks_that_never_started() {
        let text = "41_0|COMPLETED|0:0\n41_1|FAILED|3:0\n41_2|CANCELLED by 0|0:15\n410_0|COMPLETED|0:0\n";
        let ends = parse_sacct("41", text);
        assert_eq!(
            ends,
            vec![
                TaskEnd {
                    task: 0,
                    state: "COMPLETED".into(),
                    exit: "0:0".into()
                },
                TaskEnd {
                    task: 1,
                    state: "FAILED".into(),
                    exit: "3:0".into()
                },
                TaskEnd {
                    task: 2,
                    state: "CANCELLED".into(),
                    exit: "0:15".into()
                },
            ]
        );
        let pending = parse_sacct("41", "41_[3-5,7%2]|CANCELLED by 0|0:0\n41_x|FAILED|1:0\n");
        let tasks: Vec<usize> = pending.iter().map(|e| e.task).collect();
        assert_eq!(tasks, [3, 4, 5, 7]);
        assert!(pending.iter().all(|e| e.state == "CANCELLED"));
    }

    #[test]
    fn the_script_runs_each_tasks_jobs_with_every_option_in_place() {
        let array = Array {
            experiment: "e".into(),
            dir: PathBuf::from("/r/out dir"),
            tasks: vec![vec!["a1".into()], vec!["b2".into(), "c3".into()]],
            total: 3,
            kept: 0,
        };
        let cmd = TaskCommand {
            exe: PathBuf::from("/bin/reach"),
            workdir: PathBuf::from("/s"),
            file: PathBuf::from("x.reach"),
            forward: vec!["--seeds".into(), "0,1".into(), "--publish".into(), "reach/it's".into()],
        };
        let opts = Options {
            partition: Some("gpu".into()),
            time: Some("1:00:00".into()),
            cpus_per_task: Some(4),
            sbatch_args: vec!["--mem=4G".into()],
            prelude: vec!["module load rust".into()],
            ..Options::default()
        };
        let s = script(&array, &cmd, &opts).expect("script");
        for line in [
            "#SBATCH --array=0-1\n",
            "#SBATCH --output=\"/r/out dir/slurm/logs/%A_%a.out\"\n",
            "#SBATCH --chdir=\"/s\"\n",
            "#SBATCH --partition=gpu\n",
            "#SBATCH --time=1:00:00\n",
            "#SBATCH --cpus-per-task=4\n",
            "#SBATCH --mem=4G\n",
            "module load rust\n",
            "  0) set -- a1 ;;\n",
            "  1) set -- b2 c3 ;;\n",
        ] {
            assert!(s.contains(line), "no {line:?} in\n{s}");
        }
        assert!(
            s.ends_with("exec /bin/reach run x.reach --experiment e --out '/r/out dir' --seeds '0,1' --publish \"reach/it's\" --job \"$@\"\n"),
            "{s}"
        );
        // every #SBATCH line comes before the first command, or sbatch ignores it
        let first_command = s.find("module load").expect("prelude");
        assert!(s.rfind("#SBATCH").expect("directives") < first_command);
        let broken = Options {
            sbatch_args: vec!["--mem=4G\necho hi".into()],
            ..Options::default()
        };
        let e = script(&array, &cmd, &broken).expect_err("a line break");
        assert_eq!(e.code, codes::BAD_ARGUMENT);
    }
}
