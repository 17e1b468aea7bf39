//! The interface every learner implements, and what flows through it.
//!
//! A learner sees `f32` observations and goals, answers with an action, and
//! is told what happened ([`Experience`]); off-policy learners store it and
//! update from replay, on-policy learners collect rollouts. Planners query
//! the goal-conditioned value V(s, g) for many pairs at once through
//! [`Learner::values`].

use std::fmt;

use candle_core::Tensor;

use super::input::Layout;
use crate::rng::Rng;
use crate::space::ActionSpace;

/// Shapes a learner is built for.
#[derive(Clone, Debug, PartialEq)]
pub struct Spaces {
    pub layout: Layout,
    pub action: ActionSpace,
}

impl Spaces {
    pub fn observation_dim(&self) -> usize {
        self.layout.state_dim
    }

    pub fn goal_dim(&self) -> usize {
        self.layout.goal_dim()
    }

    /// Floats per stored action: 1 for a discrete index, n for a box.
    pub fn action_width(&self) -> usize {
        match self.action {
            ActionSpace::Discrete(_) => 1,
            ActionSpace::Continuous(n) => n,
        }
    }
}

/// A chosen action: an index, or a vector in `[-1, 1]^n`.
#[derive(Clone, Debug, PartialEq)]
pub struct ActionBuf {
    pub discrete: usize,
    pub continuous: Vec<f64>,
}

impl ActionBuf {
    pub fn new(space: ActionSpace) -> ActionBuf {
        let n = match space {
            ActionSpace::Discrete(_) => 0,
            ActionSpace::Continuous(n) => n,
        };
        ActionBuf {
            discrete: 0,
            continuous: vec![0.0; n],
        }
    }

    /// The action as the floats a replay buffer stores.
    pub fn stored(&self, space: ActionSpace, out: &mut [f32]) {
        match space {
            ActionSpace::Discrete(_) => out[0] = self.discrete as f32,
            ActionSpace::Continuous(_) => {
                for (o, a) in out.iter_mut().zip(&self.continuous) {
                    *o = *a as f32;
                }
            }
        }
    }
}

/// One step as the learner is told it.
#[derive(Clone, Copy, Debug)]
pub struct Experience<'a> {
    pub observation: &'a [f32],
    pub goal: &'a [f32],
    /// The action as stored floats (see [`ActionBuf::stored`]).
    pub action: &'a [f32],
    pub reward: f32,
    pub next_observation: &'a [f32],
    /// P(s'), the achieved goal after the step.
    pub achieved_next: &'a [f32],
    /// The episode ended by a rule (no bootstrapping from s').
    pub terminal: bool,
    /// The episode was cut by `max_steps` (bootstrap from s').
    pub truncated: bool,
}

impl<'a> From<&Experience<'a>> for super::replay::Transition<'a> {
    fn from(e: &Experience<'a>) -> Self {
        super::replay::Transition {
            observation: e.observation,
            achieved_next: e.achieved_next,
            next_observation: e.next_observation,
            goal: e.goal,
            action: e.action,
            reward: e.reward,
            terminal: e.terminal,
        }
    }
}

/// What goes wrong while learning.
#[derive(Debug)]
pub enum LearnError {
    /// A loss became NaN or infinite.
    NonFinite {
        learner: String,
        update: u64,
        loss: &'static str,
        value: f32,
    },
    /// A checkpoint does not fit this learner.
    Checkpoint(String),
    /// candle failed (a bug, reported rather than panicking).
    Candle(candle_core::Error),
    /// A buffer could not be allocated.
    OutOfMemory(String),
    /// A checkpoint holds a NaN or infinite weight.
    NonFiniteWeights(String),
    /// A checkpoint's tensors do not match its header's checksum (or it lacks one).
    Checksum(String),
}

impl fmt::Display for LearnError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LearnError::NonFinite {
                learner,
                update,
                loss,
                value,
            } => write!(
                f,
                "learner `{learner}`: the {loss} loss became {value} at update {update}; \
                 training stopped (lower the learning rate, scale the rewards down, or clip gradients)"
            ),
            LearnError::Checkpoint(m) => f.write_str(m),
            LearnError::Candle(e) => write!(f, "network computation failed: {e}"),
            LearnError::OutOfMemory(m) | LearnError::NonFiniteWeights(m) | LearnError::Checksum(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for LearnError {}

impl From<candle_core::Error> for LearnError {
    fn from(e: candle_core::Error) -> LearnError {
        LearnError::Candle(e)
    }
}

pub type LearnResult<T> = Result<T, LearnError>;

/// Read a scalar loss and stop on NaN/inf.
pub(crate) fn finite_loss(loss: &Tensor, learner: &str, update: u64, name: &'static str) -> LearnResult<f32> {
    finite_value(loss.to_scalar::<f32>()?, learner, update, name)
}

/// [`finite_loss`] for a loss computed outside candle (fused steps).
pub(crate) fn finite_value(value: f32, learner: &str, update: u64, name: &'static str) -> LearnResult<f32> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(LearnError::NonFinite {
            learner: learner.to_string(),
            update,
            loss: name,
            value,
        })
    }
}

/// A named tensor of a learner's state, for checkpoints.
pub type Named = (String, Tensor);

/// The interface the runtime and the planners use.
pub trait Learner: Send {
    /// The registry name (`dqn`, `sac`, …).
    fn algorithm(&self) -> &'static str;

    fn spaces(&self) -> &Spaces;

    /// Choose an action. `explore: false` is the greedy (evaluation) action.
    fn act(&mut self, observation: &[f32], goal: &[f32], explore: bool, rng: &mut Rng, out: &mut ActionBuf);

    /// Learn from one step taken with the last `act(explore: true)`. Frozen
    /// learners ignore it.
    fn observe(&mut self, step: &Experience<'_>, rng: &mut Rng) -> LearnResult<()>;

    /// The episode ended (after its last `observe`).
    fn end_episode(&mut self);

    /// GSRL's related experience (paper 004, Algorithm 1 line 13, eq. 6):
    /// draw the minibatches of the updates at the end of the running
    /// trajectory only from stored episodes holding a state whose P(s)
    /// satisfies `related`. Returns whether this learner does so (`ddpg`);
    /// the others draw from the whole buffer and return false.
    fn relate(&mut self, related: &dyn Fn(&[f32]) -> bool) -> bool {
        let _ = related;
        false
    }

    /// V(s, g) for `n` pairs (row-major `observations` and `goals`) in one pass.
    fn values(&mut self, observations: &[f32], goals: &[f32], n: usize, out: &mut [f32]);

    /// Gradient updates performed so far.
    fn updates(&self) -> u64;

    /// Stop (or resume) learning; acting and values are unaffected.
    fn set_frozen(&mut self, frozen: bool);

    fn frozen(&self) -> bool;

    /// Every network weight, by stable name (checkpoints).
    fn weights(&self) -> Vec<Named>;

    /// Replace the weights with `weights` (same names and shapes).
    fn load_weights(&mut self, weights: &[Named]) -> LearnResult<()>;
}

/// Write the named tensors of `weights` into the learner's variables,
/// checking names and shapes (shared by every learner's `load_weights`).
pub(crate) fn assign(algorithm: &str, vars: &[(String, candle_core::Var)], weights: &[Named]) -> LearnResult<()> {
    for (name, var) in vars {
        let Some((_, t)) = weights.iter().find(|(n, _)| n == name) else {
            return Err(LearnError::Checkpoint(format!(
                "the checkpoint has no tensor `{name}` that a `{algorithm}` learner needs"
            )));
        };
        if t.dims() != var.dims() {
            return Err(LearnError::Checkpoint(format!(
                "checkpoint tensor `{name}` has shape {:?} but this `{algorithm}` learner's is {:?} \
                 (different hidden sizes, input or action space?)",
                t.dims(),
                var.dims()
            )));
        }
        var.set(&t.to_dtype(candle_core::DType::F32)?)?;
    }
    Ok(())
}

/// `q.0.w1`: network, ensemble member, layer and kind.
pub(crate) fn param_name(net: &str, member: usize, k: usize) -> String {
    let kind = if k % 2 == 0 { "w" } else { "b" };
    format!("{net}.{member}.{kind}{}", k / 2)
}

/// An MLP's variables under their checkpoint names.
pub(crate) fn named(net: &str, member: usize, mlp: &super::net::Mlp) -> Vec<(String, candle_core::Var)> {
    mlp.vars()
        .into_iter()
        .enumerate()
        .map(|(k, v)| (param_name(net, member, k), v))
        .collect()
}

/// The current values of named variables.
pub(crate) fn snapshot(vars: Vec<(String, candle_core::Var)>) -> Vec<Named> {
    vars.into_iter().map(|(n, v)| (n, v.as_tensor().clone())).collect()
}

/// A 64-bit fingerprint of every weight of a frozen `learner` (names, shapes
/// and bits), or `None` while it learns. A planner keeps distances read from
/// a learner's values only while this stays the same, so loading other
/// weights (a checkpoint in the REPL) or learning again starts afresh.
pub fn frozen_fingerprint(learner: &dyn Learner) -> Option<u64> {
    use std::hash::{Hash, Hasher};
    if !learner.frozen() {
        return None;
    }
    let mut h = std::collections::hash_map::DefaultHasher::new();
    learner.updates().hash(&mut h);
    for (name, t) in learner.weights() {
        name.hash(&mut h);
        t.dims().hash(&mut h);
        let values = t
            .to_dtype(candle_core::DType::F32)
            .and_then(|t| t.flatten_all())
            .and_then(|t| t.to_vec1::<f32>())
            .ok()?;
        for v in values {
            v.to_bits().hash(&mut h);
        }
    }
    Some(h.finish())
}

/// A plain-f32 target network's weights under their checkpoint names.
pub(crate) fn named_target(net: &str, member: usize, target: &super::net::FastMlp) -> Vec<Named> {
    target
        .tensors()
        .map(|ts| {
            ts.into_iter()
                .enumerate()
                .map(|(k, t)| (param_name(net, member, k), t))
                .collect()
        })
        .unwrap_or_default()
}

/// The target network `net.member` from `weights`, layer by layer; a layer
/// the checkpoint lacks starts from the online network's.
pub(crate) fn target_from(weights: &[Named], net: &str, member: usize, online: &super::net::Mlp) -> Vec<Tensor> {
    online
        .vars()
        .iter()
        .enumerate()
        .map(|(k, v)| {
            let key = param_name(net, member, k);
            weights
                .iter()
                .find(|(n, _)| *n == key)
                .map_or_else(|| v.as_tensor().clone(), |(_, t)| t.clone())
        })
        .collect()
}

/// 300 transitions of random 2-D observations, goals and next observations
/// in [-3, 3) (stream seed 2), cycling 2-D actions in [-1, 1], reward -1 and
/// an episode end every 20: the replay a continuous learner's unit tests
/// update from.
#[cfg(test)]
pub(crate) fn fill_continuous(mut remember: impl FnMut(&Experience<'_>)) {
    use rand::{Rng as _, SeedableRng};
    let mut r = Rng::seed_from_u64(2);
    for k in 0..300 {
        let mut v = || r.random_range(-3.0f32..3.0);
        let (o, o2, g) = ([v(), v()], [v(), v()], [v(), v()]);
        let a = [(k % 7) as f32 / 3.5 - 1.0, ((k + 3) % 5) as f32 / 2.5 - 1.0];
        remember(&Experience {
            observation: &o,
            goal: &g,
            action: &a,
            reward: -1.0,
            next_observation: &o2,
            achieved_next: &o2,
            terminal: k % 20 == 19,
            truncated: false,
        });
    }
}
