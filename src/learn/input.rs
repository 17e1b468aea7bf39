//! Goal-conditioned network inputs: the state and the goal concatenated,
//! RGL's translation-invariant local observation (TILO), in which the goal
//! dimensions of the state are replaced by g − P(s), or the state alone for
//! envs whose observation already holds the task (`road_env`).

/// How the goal enters the network (the registry's `input:` parameter).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GoalInput {
    /// `s ⊕ g`.
    Concat,
    /// `s` with its goal dimensions replaced by `g − P(s)`.
    Tilo,
    /// `s` alone: the observation already says where to go (`road_env`'s
    /// targets or direction to the active target). HER relabels nothing
    /// the network sees, so it is pointless with this input.
    State,
}

/// Which entries of the state vector are its goal-space projection P(s):
/// `goal_dims[i]` is the state index of goal dimension `i`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Layout {
    pub state_dim: usize,
    pub goal_dims: Vec<usize>,
}

impl Layout {
    /// Maze envs: the state is the position and is its own projection.
    pub fn position(dim: usize) -> Layout {
        Layout {
            state_dim: dim,
            goal_dims: (0..dim).collect(),
        }
    }

    pub fn goal_dim(&self) -> usize {
        self.goal_dims.len()
    }

    /// Length of the network input.
    pub fn input_dim(&self, input: GoalInput) -> usize {
        match input {
            GoalInput::Concat => self.state_dim + self.goal_dim(),
            GoalInput::Tilo | GoalInput::State => self.state_dim,
        }
    }

    /// Write the input for `state` and `goal` into `out` (length `input_dim`).
    ///
    /// # Panics
    /// If a slice has the wrong length (a caller bug).
    pub fn write(&self, input: GoalInput, state: &[f32], goal: &[f32], out: &mut [f32]) {
        assert_eq!(state.len(), self.state_dim);
        assert_eq!(goal.len(), self.goal_dim());
        match input {
            GoalInput::Concat => {
                out[..self.state_dim].copy_from_slice(state);
                out[self.state_dim..].copy_from_slice(goal);
            }
            GoalInput::Tilo => {
                out.copy_from_slice(state);
                for (i, &d) in self.goal_dims.iter().enumerate() {
                    out[d] = goal[i] - state[d];
                }
            }
            GoalInput::State => out.copy_from_slice(state),
        }
    }

    /// Inputs for a batch: `states` and `goals` row-major, `out` row-major.
    pub fn write_batch(&self, input: GoalInput, states: &[f32], goals: &[f32], out: &mut [f32]) {
        let (s, g, n) = (self.state_dim, self.goal_dim(), self.input_dim(input));
        for ((state, goal), row) in states
            .chunks_exact(s)
            .zip(goals.chunks_exact(g))
            .zip(out.chunks_exact_mut(n))
        {
            self.write(input, state, goal, row);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tilo_is_translation_invariant_and_concat_is_not() {
        let layout = Layout::position(2);
        let mut a = [0.0; 2];
        let mut b = [0.0; 2];
        layout.write(GoalInput::Tilo, &[1.0, 2.0], &[4.0, 6.0], &mut a);
        layout.write(GoalInput::Tilo, &[11.0, -8.0], &[14.0, -4.0], &mut b);
        assert_eq!(a, [3.0, 4.0]);
        assert_eq!(a, b, "the same displacement anywhere gives the same input");
        let mut c = [0.0; 4];
        layout.write(GoalInput::Concat, &[1.0, 2.0], &[4.0, 6.0], &mut c);
        assert_eq!(c, [1.0, 2.0, 4.0, 6.0]);
    }

    #[test]
    fn tilo_keeps_non_goal_dimensions() {
        // State (x, y, heading): goal space is (x, y).
        let layout = Layout {
            state_dim: 3,
            goal_dims: vec![0, 1],
        };
        let mut out = [0.0; 3];
        layout.write(GoalInput::Tilo, &[1.0, 1.0, 0.5], &[3.0, 0.0], &mut out);
        assert_eq!(out, [2.0, -1.0, 0.5]);
        let mut batch = [0.0; 6];
        layout.write_batch(
            GoalInput::Tilo,
            &[1.0, 1.0, 0.5, 0.0, 0.0, 0.1],
            &[3.0, 0.0, 1.0, 1.0],
            &mut batch,
        );
        assert_eq!(batch, [2.0, -1.0, 0.5, 1.0, 1.0, 0.1]);
    }
}
