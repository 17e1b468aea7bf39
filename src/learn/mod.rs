//! Learning: the data side of the learners, independent of any network
//! library — replay buffers, hindsight relabelling, goal-conditioned inputs
//! (concatenation or TILO) and exploration schedules. The networks and
//! update rules (candle) build on these.

pub mod checkpoint;
pub mod ddpg;
pub mod dqn;
pub mod gsrl;
pub mod her;
pub mod hgg;
pub mod input;
pub mod learner;
pub mod net;
pub mod novelty;
mod offpolicy;
pub mod optim;
pub mod params;
pub mod pg;
pub mod random;
pub mod replay;
pub mod sac;
pub mod schedule;
pub(crate) mod simd;
pub mod tc;
pub mod threads;
pub mod transition_graph;

use crate::signature::Signature;
use crate::spec::{fault, BuildError, Component, Params, Value};
use learner::{Learner, Spaces};

/// How a learner is built from its checked parameters.
pub type LearnerBuilder = fn(Params<'_>, Spaces, f64, &mut crate::rng::Rng) -> Result<Box<dyn Learner>, BuildError>;

/// A learner as the registry lists it: its signature, the actions it can
/// take, and how to build it from its checked parameters.
pub struct LearnerDescriptor {
    pub signature: fn() -> Signature,
    /// `Some(true)`: discrete actions only; `Some(false)`: continuous only;
    /// `None`: either.
    pub discrete: Option<bool>,
    /// Whether it has anything to train (`random` has not): a planner on a
    /// policy that learns but is never trained is warned about.
    pub learns: bool,
    /// Build for an env with these spaces and goal threshold, drawing the
    /// initial weights from the rng.
    pub build: LearnerBuilder,
}

/// A learner's construction fault as a build fault: a buffer that cannot
/// be allocated keeps its cause.
pub(crate) fn build_fault(p: &Params<'_>, e: learner::LearnError) -> BuildError {
    match e {
        learner::LearnError::OutOfMemory(m) => BuildError::out_of_memory(p.item, m),
        e => p.fault(e),
    }
}

/// Build learner `component` (of agent `item`) with the checks every
/// learner shares: the env's actions are of the kind it takes, and its
/// buffer holds at least a batch.
pub fn build(
    descriptor: &LearnerDescriptor,
    item: &str,
    component: &Component,
    spaces: Spaces,
    reach_threshold: f64,
    rng: &mut crate::rng::Rng,
) -> Result<Box<dyn Learner>, BuildError> {
    let discrete = matches!(spaces.action, crate::space::ActionSpace::Discrete(_));
    if let Some(want_discrete) = descriptor.discrete {
        if want_discrete != discrete {
            return Err(fault(
                item,
                format!(
                    "`{}` needs {} actions but the env's are {}",
                    component.name,
                    if want_discrete { "discrete" } else { "continuous" },
                    if discrete { "discrete" } else { "continuous" }
                ),
            ));
        }
    }
    if let (Some(Value::Int(buffer)), Some(Value::Int(batch))) =
        (component.params.get("buffer"), component.params.get("batch"))
    {
        if buffer < batch {
            return Err(fault(
                item,
                format!("`{}` has a buffer of {buffer} transitions, smaller than its batch of {batch}: it would never learn", component.name),
            ));
        }
    }
    (descriptor.build)(Params::new(item, component), spaces, reach_threshold, rng)
}
