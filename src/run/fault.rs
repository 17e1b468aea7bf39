//! A job's fault as a diagnostic: the code says what failed (a checkpoint,
//! a NaN loss, a component that does not fit), the message names where.

use crate::diag::{codes, Diagnostic};
use crate::learn::learner::LearnError;

/// What stops one job. Plain text from the job's steps is a [`codes::JOB`]
/// fault; checkpoints get their own codes.
#[derive(Debug)]
pub(crate) struct JobFault(pub Diagnostic);

impl From<String> for JobFault {
    fn from(message: String) -> Self {
        JobFault(Diagnostic::error(codes::JOB, message))
    }
}

impl JobFault {
    /// A checkpoint that cannot be loaded into the job's learner.
    pub(crate) fn load(e: LearnError) -> JobFault {
        JobFault(Diagnostic::error(codes::CHECKPOINT_LOAD, e.to_string()))
    }
}
