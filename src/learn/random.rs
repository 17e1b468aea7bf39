//! Uniformly random actions: the floor every learning curve is compared with.

use rand::Rng as _;

use super::learner::{ActionBuf, Experience, LearnError, LearnResult, Learner, Named, Spaces};
use crate::rng::Rng;
use crate::space::ActionSpace;

pub struct RandomLearner {
    spaces: Spaces,
}

impl RandomLearner {
    pub fn new(spaces: Spaces) -> RandomLearner {
        RandomLearner { spaces }
    }
}

impl Learner for RandomLearner {
    fn algorithm(&self) -> &'static str {
        "random"
    }

    fn spaces(&self) -> &Spaces {
        &self.spaces
    }

    fn act(&mut self, _: &[f32], _: &[f32], _: bool, rng: &mut Rng, out: &mut ActionBuf) {
        match self.spaces.action {
            ActionSpace::Discrete(n) => out.discrete = rng.random_range(0..n),
            ActionSpace::Continuous(_) => out
                .continuous
                .iter_mut()
                .for_each(|a| *a = rng.random_range(-1.0..=1.0)),
        }
    }

    fn observe(&mut self, _: &Experience<'_>, _: &mut Rng) -> LearnResult<()> {
        Ok(())
    }

    fn end_episode(&mut self) {}

    /// A random policy has no value estimate; every pair gets the same value.
    fn values(&mut self, _: &[f32], _: &[f32], n: usize, out: &mut [f32]) {
        out[..n].fill(0.0);
    }

    fn updates(&self) -> u64 {
        0
    }

    fn set_frozen(&mut self, _: bool) {}

    fn frozen(&self) -> bool {
        true
    }

    fn weights(&self) -> Vec<Named> {
        Vec::new()
    }

    fn load_weights(&mut self, weights: &[Named]) -> LearnResult<()> {
        if weights.is_empty() {
            Ok(())
        } else {
            Err(LearnError::Checkpoint(
                "a `random` learner has no weights to load".into(),
            ))
        }
    }
}

/// `random`: uniform actions.
pub static RANDOM: super::LearnerDescriptor = super::LearnerDescriptor {
    signature,
    discrete: None,
    learns: false,
    build: |_, spaces, _, _| Ok(Box::new(RandomLearner::new(spaces))),
};

fn signature() -> crate::signature::Signature {
    use crate::signature::params::component;
    use crate::signature::Family;
    component(
        "random",
        Family::Learner,
        "uniformly random actions: the baseline every table compares against",
        vec![],
    )
}
