//! The run's random streams.
//!
//! Every env, learner, rule and planner draws from a [`Rng`] that the
//! runtime derives from a job's seed; nothing holds randomness of its own.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The run's random stream type: every env, learner and rule draws from one.
pub type Rng = ChaCha8Rng;

/// Stream `k` of `seed`. A job's env, learner, evaluation and planner each
/// draw from their own stream, so that adding draws to one never shifts
/// another.
pub fn stream(seed: u64, k: u64) -> Rng {
    let mut r = Rng::seed_from_u64(seed);
    r.set_stream(k);
    r
}
