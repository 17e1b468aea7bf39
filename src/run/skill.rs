//! The training task of a planner whose policy keeps learning
//! (`skill_graph`, IM-DSG's Algorithm 1): one env episode in which the
//! planner picks what the goal-conditioned policy pursues, and the policy
//! learns from every step — an option's steps under the option's pseudo
//! reward β_o (1 and the end of the option at its subgoal, else 0) with the
//! subgoal as goal, the exploration's steps (πnovelty) under the
//! experiment's rewards (R + b·r_novelty) with the env's goal.

use super::events::Event;
use super::job::{to_f32, JobState};
use super::output::EpisodeEnd;
use super::rewarded::RewardedEnv;
use crate::diag::{codes, Diagnostic};
use crate::learn::learner::Experience;
use crate::learn::novelty::Welford;
use crate::plan::Target;

impl JobState<'_> {
    /// One skill-graph training task in `stage`, recorded as an episode of
    /// phase `plan`. It ends with the env's episode (its goal, an end rule,
    /// `max_steps`), or when the planner's exploration is spent.
    pub(super) fn skill_episode(&mut self, stage: &mut RewardedEnv) -> Result<(), super::fault::JobFault> {
        if self.planner.is_none() {
            return Ok(());
        }
        if stage.novelty.is_none() {
            return Err(super::fault::JobFault(
                Diagnostic::error(
                    codes::SKILL_NO_NOVELTY,
                    format!(
                        "agent `{}`: planner `skill_graph` has no novelty module to find new nodes with (eq. 8)",
                        self.id.agent
                    ),
                )
                .help("give the agent a `novelty:` stage, e.g. `novelty: cfn()`"),
            ));
        }
        stage.env.reset(&mut self.rng_env);
        stage.read_signals();
        stage.rewards.begin_episode(&stage.signals);
        stage.env.observe(&mut self.obs);
        stage.env.goal(&mut self.goal);
        stage.env.achieved(&mut self.achieved);
        to_f32(&self.obs, &mut self.obs32);
        to_f32(&self.goal, &mut self.goal32);
        to_f32(&self.achieved, &mut self.achieved32);
        let mut task = match self.planner.as_mut() {
            Some(p) => p.begin(&self.achieved32, Some(&self.goal32), true, self.learner.as_mut()),
            None => return Ok(()),
        };
        self.plan = task.path().iter().map(|v| v.index()).collect();
        self.graph_state(false);
        let mut target = vec![0f32; self.goal32.len()];
        let (mut length, mut total, mut reached) = (0u32, 0.0, false);
        let mut end = EpisodeEnd::Planner;
        let none = Welford::default();
        while let Some(mode) = self
            .planner
            .as_mut()
            .and_then(|p| p.next(&mut task, &self.achieved32, &mut target, self.learner.as_mut()))
        {
            self.learner
                .act(&self.obs32, &target, true, &mut self.rng_learn, &mut self.action);
            let (out, o) = stage.act(&self.action, self.space, &mut self.rng_env, None, self.learner.as_mut())?;
            stage.env.observe(&mut self.obs);
            stage.env.achieved(&mut self.achieved);
            stage.env.goal(&mut self.goal);
            to_f32(&self.obs, &mut self.next32);
            to_f32(&self.achieved, &mut self.achieved32);
            to_f32(&self.goal, &mut self.goal32);
            let (reward, terminal) = match mode {
                Target::Explore => (o.reward as f32, o.end),
                Target::Reach => {
                    let at = self
                        .planner
                        .as_ref()
                        .is_some_and(|p| p.option_reached(&task, &self.achieved32));
                    (if at { 1.0 } else { 0.0 }, at || o.end)
                }
            };
            self.action.stored(self.space, &mut self.stored);
            self.learner
                .observe(
                    &Experience {
                        observation: &self.obs32,
                        goal: &target,
                        action: &self.stored,
                        reward,
                        next_observation: &self.next32,
                        achieved_next: &self.achieved32,
                        terminal,
                        truncated: out.truncated && !terminal,
                    },
                    &mut self.rng_learn,
                )
                .map_err(|e| format!("at env step {} (plan): {e}", self.step + 1))?;
            std::mem::swap(&mut self.obs32, &mut self.next32);
            let bonus = stage.signals.last().copied().unwrap_or(0.0);
            let stats = stage.novelty.as_ref().map_or(&none, |n| n.stats());
            if let Some(p) = self.planner.as_mut() {
                p.stepped(&mut task, &self.achieved32, o.reward, bonus, stats);
            }
            length += 1;
            total += o.reward;
            let hit = stage.reached(&out);
            reached |= hit;
            self.step += 1;
            self.sink.event(&self.id, &Event::Step { step: self.step });
            if self.step % self.state_every == 0 {
                let scene = stage.env.scene();
                self.live(&stage.env_id, "plan", length, (o.reward, total), Some(&target), &scene);
            }
            self.evaluate_due()?;
            let cut = self.step_end(o.end, hit, out.done, out.truncated);
            if let Some(cut) = cut {
                end = cut;
                break;
            }
        }
        self.learner.end_episode();
        if let Some(planner) = self.planner.as_mut() {
            let change = planner.finish(task, self.learner.as_mut());
            if change.any() {
                self.sink.event(&self.id, &Event::graph(self.step, planner.graph()));
                self.graph_state(false);
            }
        }
        self.end_episode("plan", length, total, reached, end);
        self.check_growth();
        Ok(())
    }
}
