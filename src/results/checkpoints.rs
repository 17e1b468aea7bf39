//! `--save`: a sink that writes each job's final learner as a checkpoint
//! (safetensors and a RON header) named after the agent and seed.

use std::path::PathBuf;

use crate::diag::{codes, Diagnostic};
use crate::learn::checkpoint;
use crate::run::{Event, JobId, Ready, Sink};

/// Saves every finished job's learner in `dir` as `AGENT-seedN`.
pub struct Checkpoints {
    dir: PathBuf,
}

impl Checkpoints {
    pub fn new(dir: impl Into<PathBuf>) -> Checkpoints {
        Checkpoints { dir: dir.into() }
    }
}

impl Sink for Checkpoints {
    fn event(&self, _: &JobId<'_>, _: &Event<'_>) {}

    fn save(&self, job: &JobId<'_>, ready: &Ready<'_>) -> Result<Option<PathBuf>, Diagnostic> {
        let path = self.dir.join(format!("{}-seed{}", job.agent, job.seed));
        checkpoint::save(&path, ready.learner, ready.spec_hash, ready.steps)
            .map(|()| Some(checkpoint::weights_path(&path)))
            .map_err(|e| Diagnostic::error(codes::CHECKPOINT_SAVE, e.to_string()))
    }
}
