//! Tidy CSV output: one row per observation, in job order, byte-for-byte
//! reproducible, and `spec.ron`. Every file is written atomically (a
//! temporary file in the same directory, then a rename), so a reader or a
//! killed run never sees half a file. [`Tables`] is the sink that rewrites
//! the tables after every job, so a killed run keeps complete files with
//! every finished job.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::run::{Event, JobId, JobOutput, RunError, Sink};
use crate::spec::Spec;

/// Quote a field if it needs it (RFC 4180).
fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Write `bytes` to `path` through a temporary file and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), RunError> {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let tmp = path.with_file_name(format!(".{name}.tmp"));
    std::fs::write(&tmp, bytes)
        .and_then(|()| std::fs::rename(&tmp, path))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            RunError(format!("cannot write {}: {e}", path.display()))
        })
}

/// `metrics.csv` (experiment, env, agent, seed, step, metric, value) and
/// `episodes.csv` (agent, seed, phase, episode, step, length, reward,
/// reached). Metrics are the scheduled evaluations, a planner's graph
/// statistics (`nodes`, `edges`, `finite_edges`) at each evaluation, and
/// the step each phase began (`phase_pretrain`, `phase_train`,
/// `phase_plan`, value = that step).
pub fn write_all(dir: &Path, jobs: &[&JobOutput]) -> Result<Vec<PathBuf>, RunError> {
    let mut metrics = String::from("experiment,env,agent,seed,step,metric,value\n");
    let mut episodes = String::from("agent,seed,phase,episode,step,length,reward,reached\n");
    for j in jobs {
        let agent = field(&j.agent);
        let head = format!("{},{},{agent},{}", field(&j.experiment), field(&j.env), j.seed);
        for (phase, step) in &j.phases {
            let _ = writeln!(metrics, "{head},{step},phase_{phase},{step}");
        }
        for e in &j.evals {
            let _ = writeln!(metrics, "{head},{},{},{}", e.step, field(&e.metric), e.value);
        }
        for e in &j.episodes {
            let _ = writeln!(
                episodes,
                "{agent},{},{},{},{},{},{},{}",
                j.seed, e.phase, e.episode, e.step, e.length, e.reward, e.reached
            );
        }
    }
    let a = dir.join("metrics.csv");
    let b = dir.join("episodes.csv");
    write_atomic(&a, metrics.as_bytes())?;
    write_atomic(&b, episodes.as_bytes())?;
    Ok(vec![a, b])
}

/// `spec.ron`: the spec that was run.
pub fn write_spec(dir: &Path, spec: &Spec) -> Result<PathBuf, RunError> {
    let text = spec
        .to_ron()
        .map_err(|e| RunError(format!("cannot serialise the spec: {e}")))?;
    let path = dir.join("spec.ron");
    write_atomic(&path, text.as_bytes())?;
    Ok(path)
}

/// A sink that rewrites `metrics.csv` and `episodes.csv` in `dir` after
/// every job ([`Event::Finished`]), keeping the first fault.
pub struct Tables {
    dir: PathBuf,
    fault: Mutex<Option<RunError>>,
}

impl Tables {
    pub fn new(dir: impl Into<PathBuf>) -> Tables {
        Tables {
            dir: dir.into(),
            fault: Mutex::new(None),
        }
    }

    /// The first write that failed, if one did.
    pub fn fault(self) -> Option<RunError> {
        self.fault.into_inner().ok().flatten()
    }
}

impl Sink for Tables {
    fn event(&self, _: &JobId<'_>, event: &Event<'_>) {
        if let Event::Finished(jobs) = event {
            if let Err(e) = write_all(&self.dir, jobs) {
                if let Ok(mut f) = self.fault.lock() {
                    f.get_or_insert(e);
                }
            }
        }
    }
}
