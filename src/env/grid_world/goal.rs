//! A `grid_world` env's `goal:`: a tile position (`position`, the default)
//! or an observation of the same kind as the env's `observation:`
//! (`observation`), so that a goal or a planner's subgoal can be an image.
//!
//! With `goal: observation`, `achieved` is the env's observation of its
//! current state and the goal is the same observation of the task's goal
//! state, derived from the current state by the fewest changes that do the
//! task (the agent keeps its direction):
//! - stand on the goal (DoorKey, a maze's goal): the agent on the goal tile;
//! - pick up the ball (KeyCorridor): the ball off its tile and in the
//!   agent's hands (in place of anything it holds);
//! - deliver the passenger (Taxi): the taxi on the destination depot with
//!   the passenger set down there;
//! - solve (Sokoban): every box off the floor and one on each target.
//!
//! The goal moves on as the world changes (a door opened shows in it), so a
//! learner reads it every step, as it does a road's. A goal is reached when
//! the Euclidean distance between goal and `achieved` is below
//! [`threshold`]: half the smallest difference two observations of the
//! kind can show, so observations reach each other exactly when they are
//! equal. `set_goal` takes any vector (HER's relabelled goals, a planner's
//! subgoal); `reach goal` then means the observation is that vector, and
//! `reset` restores the task's goal.
//!
//! Equal observations of different states count as the same goal: the
//! symbolic vector tells every state apart, an image does while every tile
//! shows some of the agent's triangle (about 3 pixels a tile or more), and
//! an egocentric view is only what the agent sees, so two places that look
//! alike from where it stands are one goal.

use super::layout::{Cell, Task};
use super::observe::{self, Observation, State};
use super::{GridWorld, Rider};

/// An env's `goal:`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GoalKind {
    /// A tile's centre, `(x, y)` in [0, 1].
    Position,
    /// An observation of the env's `observation:` kind.
    Observation,
}

/// Half the smallest nonzero difference between two observations of `kind`
/// in a `width` × `height` world: positions step by a tile (1/width,
/// 1/height), colours by 1/5, door states by 1/2, one-hot entries by 1
/// (symbolic); codes by 1 (egocentric); channels by 1/255 (pixels).
pub fn threshold(kind: Observation, width: usize, height: usize) -> f64 {
    match kind {
        Observation::Symbolic => 0.5 * (1.0 / width.max(height) as f64).min(0.2),
        Observation::Egocentric { .. } => 0.5,
        Observation::Pixels { .. } => 0.5 / 255.0,
    }
}

/// Whether `a` is within `threshold` of `b` (Euclidean).
pub fn within(a: &[f64], b: &[f64], threshold: f64) -> bool {
    a.len() == b.len() && a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt() < threshold
}

/// Write the observation of `env`'s task goal state (see the module's
/// documentation) into `out`.
pub fn task_goal(env: &GridWorld, out: &mut [f64]) {
    let s = env.state();
    let kind = env.observation;
    let l = s.layout;
    match l.task {
        Task::ReachGoal => observe::draw(kind, &State { pos: s.goal, ..s }, out),
        Task::Deliver if s.rider != Rider::None => {
            let pos = l.depots[s.destination].1;
            let rider = Rider::At(s.destination);
            observe::draw(kind, &State { pos, rider, ..s }, out)
        }
        Task::Deliver => observe::draw(kind, &s, out),
        Task::PickupBall(colour) => {
            let ball = Cell::Ball(colour);
            match s.cells.iter().position(|&c| c == ball) {
                Some(i) => {
                    let mut cells = s.cells.to_vec();
                    cells[i] = Cell::Empty;
                    let carrying = Some(ball);
                    observe::draw(
                        kind,
                        &State {
                            cells: &cells,
                            carrying,
                            ..s
                        },
                        out,
                    )
                }
                None => observe::draw(kind, &s, out),
            }
        }
        Task::Solve => {
            let cells: Vec<Cell> = s
                .cells
                .iter()
                .zip(&l.target)
                .map(|(&c, &t)| match (c, t) {
                    (_, true) => Cell::Box,
                    (Cell::Box, false) => Cell::Empty,
                    (c, false) => c,
                })
                .collect();
            observe::draw(kind, &State { cells: &cells, ..s }, out)
        }
    }
}
