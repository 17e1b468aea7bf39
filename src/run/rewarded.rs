//! An env with its compiled rewards: one step of the env scored by the
//! experiment's reward rules.

use std::sync::Arc;

use super::courier::Courier;
use super::stall::Beat;
use crate::build::{self, Worlds};
use crate::env::{Action, ActionSpace, GoalEnv, Rng, StepOut};
use crate::learn::learner::{ActionBuf, Learner};
use crate::reward::{Outcome, RewardProgram};
use crate::spec::{self, Spec};

/// An env with its compiled rewards and step buffers.
pub(super) struct RewardedEnv {
    pub env: Box<dyn GoalEnv + Send>,
    pub env_id: String,
    pub rewards: RewardProgram,
    rewards_id: String,
    reach_bit: Option<u32>,
    pub signals: Vec<f64>,
    /// The job's pulse for the stall guard: every step beats it.
    beat: Arc<Beat>,
    /// Which of the env's signals the rewards read: only those are read
    /// each step (the others stay 0), so a signal no rule uses, such as
    /// `path_distance`'s search, costs nothing.
    used: Vec<bool>,
}

impl RewardedEnv {
    fn new(
        spec: &Spec,
        env_id: &str,
        rewards: &spec::Rewards,
        rewards_id: &str,
        worlds: &mut Worlds,
        beat: Arc<Beat>,
    ) -> Result<RewardedEnv, String> {
        let env = build::env(spec, env_id, worlds).map_err(|e| e.to_string())?;
        let program = RewardProgram::compile(rewards, env.event_names(), env.signal_names())
            .map_err(|e| format!("rewards `{rewards_id}` in env `{env_id}`: {e}"))?;
        let reach_bit = env
            .event_names()
            .iter()
            .position(|n| n.starts_with("reach"))
            .map(|b| b as u32);
        let signals = vec![0.0; env.signal_names().len()];
        let used = env.signal_names().iter().map(|n| rewards.uses_signal(n)).collect();
        Ok(RewardedEnv {
            env,
            env_id: env_id.to_string(),
            rewards: program,
            rewards_id: rewards_id.to_string(),
            reach_bit,
            signals,
            beat,
            used,
        })
    }

    pub fn read_signals(&mut self) {
        for (i, (s, used)) in self.signals.iter_mut().zip(&self.used).enumerate() {
            if *used {
                *s = self.env.signal(i);
            }
        }
    }

    /// Apply the learner's `chosen` action, let a courier pick the next
    /// target (before the signals are read, so `target_distance` measures
    /// to the courier's pick), and score the step with the rewards.
    pub fn act(
        &mut self,
        chosen: &ActionBuf,
        space: ActionSpace,
        rng: &mut Rng,
        courier: Option<&mut Courier>,
        learner: &mut dyn Learner,
    ) -> Result<(StepOut, Outcome), String> {
        let action = match space {
            ActionSpace::Discrete(_) => Action::Discrete(chosen.discrete),
            ActionSpace::Continuous(_) => Action::Continuous(&chosen.continuous),
        };
        let out = self.env.step(action, rng);
        self.beat.tick();
        if let Some(c) = courier {
            c.steer(self.env.as_mut(), learner)?;
        }
        self.read_signals();
        let mut o = self
            .rewards
            .step(out.events, &self.signals, rng)
            .finite(&self.rewards_id)
            .map_err(|e| e.to_string())?;
        // the env's own end is terminal, as an `end` rule is
        o.end |= out.done;
        Ok((out, o))
    }

    /// Whether the step reached the env's goal.
    pub fn reached(&self, out: &StepOut) -> bool {
        self.reach_bit.is_some_and(|b| out.events.has(b))
    }
}

/// Builds a job's rewarded envs: each env of the spec under the
/// experiment's rewards, sharing the worlds built so far.
pub(super) struct Envs<'a> {
    spec: &'a Spec,
    rewards: spec::Rewards,
    rewards_id: String,
    worlds: Worlds,
    pub beat: Arc<Beat>,
}

impl<'a> Envs<'a> {
    /// The rewards of experiment `exp` (the checker puts `std::rewards::sparse`
    /// there when the script names none).
    pub fn new(spec: &'a Spec, exp: &spec::Experiment, beat: &Arc<Beat>) -> Result<Envs<'a>, String> {
        let rewards_id = exp.rewards.clone();
        let rewards = spec
            .rewards
            .get(&rewards_id)
            .cloned()
            .ok_or_else(|| format!("the spec has no rewards `{rewards_id}`"))?;
        Ok(Envs {
            spec,
            rewards,
            rewards_id,
            worlds: Worlds::default(),
            beat: beat.clone(),
        })
    }

    /// Env `env_id` with the rewards.
    pub fn build(&mut self, env_id: &str) -> Result<RewardedEnv, String> {
        RewardedEnv::new(
            self.spec,
            env_id,
            &self.rewards,
            &self.rewards_id,
            &mut self.worlds,
            self.beat.clone(),
        )
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;
    use crate::check::{check_source, MemoryLoader};

    /// A U-turn maze: the goal two rows below the start, ten moves away.
    const SCRIPT: &str = r#"
maze u {
  map: """
    #######
    #S....#
    #####.#
    #G....#
    #######
  """
}
env e = grid_maze(u) { start: from_map, goals: from_map }
rewards by_path {
  each step: -path_distance
}
"#;

    #[test]
    fn path_distance_shapes_rewards_and_unused_signals_are_not_read() {
        let checked = check_source("t.reach", SCRIPT, &MemoryLoader::new());
        let Some(spec) = checked.spec else {
            panic!("{:?}", checked.diagnostics);
        };
        let rewards = spec.rewards["by_path"].clone();
        let mut env = match RewardedEnv::new(&spec, "e", &rewards, "by_path", &mut Worlds::default(), Arc::default()) {
            Ok(env) => env,
            Err(e) => panic!("{e}"),
        };
        assert_eq!(env.env.signal_names(), ["goal_distance", "path_distance", "step"]);
        env.env.reset(&mut Rng::seed_from_u64(0));
        env.read_signals();
        // path_distance read; goal_distance (2, through the wall) and step are not
        assert_eq!(env.signals, [0.0, 10.0, 0.0]);
        env.rewards.begin_episode(&env.signals);
        let out = env.env.step(Action::Discrete(3), &mut Rng::seed_from_u64(0));
        env.read_signals();
        let o = env.rewards.step(out.events, &env.signals, &mut Rng::seed_from_u64(0));
        assert_eq!(o.reward, -9.0, "one move right, nine to go around the wall");
    }
}
