//! Tidy CSV output: one row per observation, sorted, byte-for-byte
//! reproducible.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::{JobOutput, RunError};

/// Quote a field if it needs it (RFC 4180).
fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn write(path: &Path, text: &str) -> Result<(), RunError> {
    std::fs::write(path, text).map_err(|e| RunError(format!("cannot write {}: {e}", path.display())))
}

/// `evaluations.csv` (agent, seed, step, metric, value) and `episodes.csv`
/// (agent, seed, phase, episode, step, length, reward, reached).
pub(super) fn write_all(dir: &Path, jobs: &[JobOutput]) -> Result<Vec<PathBuf>, RunError> {
    let mut evals = String::from("agent,seed,step,metric,value\n");
    let mut episodes = String::from("agent,seed,phase,episode,step,length,reward,reached\n");
    for j in jobs {
        let agent = field(&j.agent);
        for e in &j.evals {
            let _ = writeln!(evals, "{agent},{},{},{},{}", j.seed, e.step, field(&e.metric), e.value);
        }
        for e in &j.episodes {
            let _ = writeln!(
                episodes,
                "{agent},{},{},{},{},{},{},{}",
                j.seed, e.phase, e.episode, e.step, e.length, e.reward, e.reached
            );
        }
    }
    let a = dir.join("evaluations.csv");
    let b = dir.join("episodes.csv");
    write(&a, &evals)?;
    write(&b, &episodes)?;
    Ok(vec![a, b])
}
