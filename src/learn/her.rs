//! Hindsight experience replay: relabel sampled transitions with goals the
//! agent achieved, so that failures teach how to reach something.
//!
//! Relabelling works on a sampled [`Batch`] in place, looking up achieved
//! goals of other transitions of the same episode in the [`Replay`].

use rand::Rng as _;

use super::replay::{Batch, Replay};
use crate::rng::Rng;

/// Which achieved goals replace the original one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Strategy {
    /// No relabelling.
    None,
    /// With probability k/(k+1), a goal achieved at a uniformly drawn later
    /// step of the same episode (this step included): HER's `future`.
    Future(u32),
    /// With probability k/(k+1), a goal achieved anywhere in the episode.
    Episode(u32),
    /// With probability 1/2, the goal achieved at the episode's last step.
    Final,
}

/// The reward a relabelled transition gets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reward {
    /// −1 per step, 0 and terminal when the relabelled goal is within
    /// `threshold` of the achieved goal P(s') (Euclidean, strictly less, as the point env tests).
    Reached { threshold: f32 },
    /// The RGL code's rule (`her.py`): relabelling the transition at episode
    /// position t with the goal achieved at position `goal_idx` − 1 gives
    /// reward (t + 1) / goal_idx − 1, which is 0 (and terminal) exactly when
    /// the goal is the very next state.
    RglRatio,
}

/// Relabel the rows of `batch` in place.
pub fn relabel(batch: &mut Batch, replay: &Replay, strategy: Strategy, reward: Reward, rng: &mut Rng) {
    let probability = match strategy {
        Strategy::None => return,
        Strategy::Future(k) | Strategy::Episode(k) => f64::from(k) / (f64::from(k) + 1.0),
        Strategy::Final => 0.5,
    };
    let g = batch.dims().goal;
    for k in 0..batch.rows {
        if !rng.random_bool(probability) {
            continue;
        }
        let (index, start, end) = (batch.index[k], batch.episode_start[k], batch.episode_end[k]);
        let pick = match strategy {
            Strategy::Future(_) => rng.random_range(index..=end.max(index)),
            Strategy::Episode(_) => rng.random_range(start..=end.max(start)),
            Strategy::Final | Strategy::None => end,
        };
        // An overwritten transition (the ring moved on) keeps its goal.
        let Some(achieved) = replay.achieved_at(pick) else {
            continue;
        };
        batch.goal_mut(k).copy_from_slice(achieved);
        let (r, terminal) = match reward {
            Reward::Reached { threshold } => {
                let now = batch.achieved_next_row(k);
                let d2: f32 = (0..g).map(|i| (now[i] - achieved[i]).powi(2)).sum();
                if d2.sqrt() < threshold {
                    (0.0, true)
                } else {
                    (-1.0, false)
                }
            }
            Reward::RglRatio => {
                if pick < index {
                    // An earlier goal (`episode`, `final` of a running episode): no ratio applies.
                    (-1.0, false)
                } else {
                    let t = (index - start) as f32;
                    let goal_idx = (pick - start + 1) as f32;
                    ((t + 1.0) / goal_idx - 1.0, pick == index)
                }
            }
        };
        batch.reward[k] = r;
        batch.terminal[k] = terminal;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::replay::{Dims, Transition};
    use rand::SeedableRng;

    /// One episode along a line: observation i, achieved i + 1, goal 100.
    fn line(steps: usize) -> Replay {
        let dims = Dims {
            observation: 1,
            goal: 1,
            action: 1,
        };
        let mut replay = Replay::new(dims, 64);
        for i in 0..steps {
            replay.push(Transition {
                observation: &[i as f32],
                achieved_next: &[i as f32 + 1.0],
                next_observation: &[i as f32 + 1.0],
                goal: &[100.0],
                action: &[0.0],
                reward: -1.0,
                terminal: false,
            });
        }
        replay.end_episode();
        replay
    }

    #[test]
    fn future_goals_come_from_later_in_the_same_episode() {
        let replay = line(10);
        let mut batch = Batch::new(replay.dims(), 256);
        let mut rng = Rng::seed_from_u64(1);
        replay.sample(&mut batch, &mut rng);
        relabel(
            &mut batch,
            &replay,
            Strategy::Future(4),
            Reward::Reached { threshold: 0.1 },
            &mut rng,
        );
        let mut relabelled = 0;
        for k in 0..batch.rows {
            let (i, goal) = (batch.index[k] as f32, batch.goal[k]);
            if goal == 100.0 {
                assert_eq!(batch.reward[k], -1.0);
                continue;
            }
            relabelled += 1;
            assert!(goal >= i + 1.0 && goal <= 10.0, "goal {goal} for transition {i}");
            let reached = goal == i + 1.0;
            assert_eq!(batch.terminal[k], reached);
            assert_eq!(batch.reward[k], if reached { 0.0 } else { -1.0 });
        }
        // k = 4: about 4/5 of 256 rows.
        assert!((170..240).contains(&relabelled), "{relabelled}");
    }

    #[test]
    fn rgl_ratio_is_zero_only_for_the_next_state() {
        let replay = line(10);
        let mut batch = Batch::new(replay.dims(), 512);
        let mut rng = Rng::seed_from_u64(2);
        replay.sample(&mut batch, &mut rng);
        relabel(
            &mut batch,
            &replay,
            Strategy::Future(1_000_000),
            Reward::RglRatio,
            &mut rng,
        );
        for k in 0..batch.rows {
            let t = batch.index[k] as f32;
            let goal_idx = batch.goal[k]; // achieved at position goal_idx - 1, so goal value = goal_idx
            let expected = (t + 1.0) / goal_idx - 1.0;
            assert!((batch.reward[k] - expected).abs() < 1e-6, "t {t} goal_idx {goal_idx}");
            assert_eq!(batch.terminal[k], goal_idx == t + 1.0);
        }
    }

    #[test]
    fn final_uses_the_last_achieved_goal_and_none_changes_nothing() {
        let replay = line(6);
        let mut batch = Batch::new(replay.dims(), 128);
        let mut rng = Rng::seed_from_u64(3);
        replay.sample(&mut batch, &mut rng);
        let before = batch.goal.clone();
        relabel(&mut batch, &replay, Strategy::None, Reward::RglRatio, &mut rng);
        assert_eq!(batch.goal, before);
        relabel(
            &mut batch,
            &replay,
            Strategy::Final,
            Reward::Reached { threshold: 0.1 },
            &mut rng,
        );
        assert!(batch.goal.iter().all(|&g| g == 100.0 || g == 6.0));
        assert!(batch.goal.contains(&6.0));
    }

    #[test]
    fn a_huge_k_relabels_almost_always_without_overflow() {
        let replay = line(10);
        let mut batch = Batch::new(replay.dims(), 64);
        let mut rng = Rng::seed_from_u64(2);
        replay.sample(&mut batch, &mut rng);
        relabel(
            &mut batch,
            &replay,
            Strategy::Future(u32::MAX),
            Reward::RglRatio,
            &mut rng,
        );
        assert!(batch.goal.iter().all(|&g| g != 100.0), "every row relabelled");
    }
}
