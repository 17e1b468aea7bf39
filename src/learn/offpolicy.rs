//! What DQN, C51 and SAC share: a replay ring, hindsight relabelling and the
//! network inputs of a sampled minibatch.

use super::her::{self, Strategy};
use super::input::{GoalInput, Layout};
use super::learner::{Experience, LearnError, Spaces};
use super::replay::{zeros, Batch, Dims, Replay};
use crate::rng::Rng;

/// Replay plus the buffers of one minibatch, reused between updates.
pub(crate) struct Minibatches {
    replay: Replay,
    /// The last drawn minibatch (relabelled).
    pub batch: Batch,
    /// Network inputs for (s, g) and (s', g) of `batch`, row-major.
    pub x: Vec<f32>,
    pub x2: Vec<f32>,
    layout: Layout,
    input: GoalInput,
    her: Strategy,
    relabel: her::Reward,
    /// Episodes the next draws come from (GSRL's eq. 6); all when `None`.
    related: Option<Vec<(u64, u64)>>,
}

impl Minibatches {
    pub fn new(
        spaces: &Spaces,
        buffer: usize,
        batch: usize,
        input: GoalInput,
        her: Strategy,
        relabel: her::Reward,
    ) -> Result<Minibatches, LearnError> {
        let dims = Dims {
            observation: spaces.observation_dim(),
            goal: spaces.goal_dim(),
            action: spaces.action_width(),
        };
        let width = spaces.layout.input_dim(input);
        Ok(Minibatches {
            replay: Replay::try_new(dims, buffer).map_err(LearnError::OutOfMemory)?,
            batch: Batch::try_new(dims, batch).map_err(LearnError::OutOfMemory)?,
            x: zeros(batch, width, "minibatch inputs").map_err(LearnError::OutOfMemory)?,
            x2: zeros(batch, width, "minibatch inputs").map_err(LearnError::OutOfMemory)?,
            layout: spaces.layout.clone(),
            input,
            her,
            relabel,
            related: None,
        })
    }

    /// Store a step.
    pub fn remember(&mut self, step: &Experience<'_>) {
        self.replay.push(step.into());
    }

    /// Enough is stored for a full minibatch.
    pub fn ready(&self) -> bool {
        self.replay.len() >= self.batch.size()
    }

    pub fn end_episode(&mut self) {
        self.replay.end_episode();
    }

    /// Draw the next minibatches from the stored episodes that hold a
    /// transition whose P(s') satisfies `related` (GSRL's related
    /// experience); returns how many episodes that is. [`Minibatches::unrelate`]
    /// goes back to the whole buffer.
    pub fn relate(&mut self, related: &dyn Fn(&[f32]) -> bool) -> usize {
        let ranges = self.replay.episodes_where(related);
        let n = ranges.len();
        self.related = Some(ranges);
        n
    }

    pub fn unrelate(&mut self) {
        self.related = None;
    }

    /// Draw a minibatch, relabel it, and write its inputs into `x` and `x2`.
    /// Returns the rows drawn.
    pub fn draw(&mut self, rng: &mut Rng) -> usize {
        match &self.related {
            Some(ranges) => self.replay.sample_from(ranges, &mut self.batch, rng),
            None => self.replay.sample(&mut self.batch, rng),
        }
        her::relabel(&mut self.batch, &self.replay, self.her, self.relabel, rng);
        let b = &self.batch;
        self.layout
            .write_batch(self.input, &b.observation, &b.goal, &mut self.x);
        self.layout
            .write_batch(self.input, &b.next_observation, &b.goal, &mut self.x2);
        b.rows
    }
}
