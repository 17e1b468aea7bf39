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
    /// A learner that cannot be built: it does not fit its env (a job
    /// fault), or its buffers cannot be allocated.
    pub(crate) fn learner(e: crate::spec::BuildError) -> JobFault {
        let code = match e.1 {
            crate::spec::Cause::Memory => codes::OUT_OF_MEMORY,
            crate::spec::Cause::Spec => codes::JOB,
        };
        JobFault(Diagnostic::error(code, e.0))
    }

    /// A checkpoint that cannot be loaded into the job's learner.
    pub(crate) fn load(e: LearnError) -> JobFault {
        JobFault(checkpoint_fault(&e))
    }
}

/// A checkpoint that cannot be loaded, as a diagnostic: non-finite weights
/// and a checksum mismatch have codes of their own.
pub fn checkpoint_fault(e: &LearnError) -> Diagnostic {
    let code = match e {
        LearnError::NonFiniteWeights(_) => codes::CHECKPOINT_NON_FINITE,
        LearnError::Checksum(_) => codes::CHECKPOINT_CHECKSUM,
        _ => codes::CHECKPOINT_LOAD,
    };
    Diagnostic::error(code, e.to_string())
}
