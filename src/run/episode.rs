//! A job's exploring episodes: training and pretraining episodes (with a
//! goal curriculum), a planner's training tasks, and the live state and
//! graphs they hand to the sinks.

use super::assemble::{stream, Curriculum};
use super::events::{Event, State};
use super::job::{to_f32, JobState};
use super::output::{EpisodeEnd, EpisodeRow, GraphSnapshot};
use super::rewarded::RewardedEnv;
use crate::learn::learner::Experience;
use crate::plan::Target;

impl JobState<'_> {
    /// One exploring, learning episode in `stage`, recorded as an [`EpisodeRow`];
    /// evaluations fall due inside it.
    pub(super) fn episode(
        &mut self,
        stage: &mut RewardedEnv,
        phase: &'static str,
        curriculum: Option<&mut Curriculum>,
    ) -> Result<(), String> {
        stage.env.reset(&mut self.rng_env);
        if let Some(c) = curriculum.as_deref() {
            self.curriculum_goal(stage, c.radius);
        }
        if let Some(c) = self.courier.as_mut() {
            c.reset();
            c.steer(stage.env.as_mut(), self.learner.as_mut())?;
        }
        let generated = phase == "train" && self.goals.is_some();
        if generated {
            self.generated_goal(stage, phase)?;
        }
        stage.read_signals();
        stage.rewards.begin_episode(&stage.signals);
        stage.env.observe(&mut self.obs);
        stage.env.goal(&mut self.goal);
        to_f32(&self.obs, &mut self.obs32);
        to_f32(&self.goal, &mut self.goal32);
        let start = self.planner.is_some().then(|| self.obs32.clone());
        if let Some(p) = &mut self.planner {
            stage.env.achieved(&mut self.achieved);
            to_f32(&self.achieved, &mut self.achieved32);
            p.record(&self.achieved32, true);
        }
        let (mut length, mut total, mut reached) = (0u32, 0.0, false);
        let end = loop {
            self.learner
                .act(&self.obs32, &self.goal32, true, &mut self.rng_learn, &mut self.action);
            let (out, o) = stage.act(
                &self.action,
                self.space,
                &mut self.rng_env,
                self.courier.as_mut(),
                self.learner.as_mut(),
            )?;
            stage.env.observe(&mut self.obs);
            stage.env.achieved(&mut self.achieved);
            to_f32(&self.obs, &mut self.next32);
            to_f32(&self.achieved, &mut self.achieved32);
            if let Some(p) = &mut self.planner {
                p.record(&self.achieved32, false);
            }
            if let (true, Some(g)) = (generated, self.goals.as_mut()) {
                g.record(&self.achieved32, &self.next32);
                // the trajectory's last step: the learner learns from it next
                if o.end || out.truncated {
                    g.relate(self.learner.as_mut());
                }
            }
            self.action.stored(self.space, &mut self.stored);
            let truncated = out.truncated && !o.end;
            self.learner
                .observe(
                    &Experience {
                        observation: &self.obs32,
                        goal: &self.goal32,
                        action: &self.stored,
                        reward: o.reward as f32,
                        next_observation: &self.next32,
                        achieved_next: &self.achieved32,
                        terminal: o.end,
                        truncated,
                    },
                    &mut self.rng_learn,
                )
                .map_err(|e| format!("at env step {} ({phase}): {e}", self.step + 1))?;
            std::mem::swap(&mut self.obs32, &mut self.next32);
            // the goal may move on (road envs: the next target)
            stage.env.goal(&mut self.goal);
            to_f32(&self.goal, &mut self.goal32);
            length += 1;
            total += o.reward;
            let hit = stage.reached(&out);
            reached |= hit;
            self.step += 1;
            self.sink.event(&self.id, &Event::Step { step: self.step });
            if self.step % self.state_every == 0 {
                let scene = stage.env.scene();
                self.live(&stage.env_id, phase, length, (o.reward, total), None, &scene);
            }
            self.evaluate_due()?;
            let end = self.step_end(o.end, hit, out.done, out.truncated);
            if let Some(end) = end {
                break end;
            }
        };
        self.learner.end_episode();
        if let (true, Some(g)) = (generated, self.goals.as_mut()) {
            g.finish(self.learner.as_mut())
                .map_err(|e| format!("at env step {} ({phase}), the goal generator: {e}", self.step))?;
        }
        if let (Some(p), Some(start), true) = (&mut self.planner, start, reached) {
            p.record_success(&start, &self.goal32);
        }
        if let Some(c) = curriculum {
            let delta = if reached { c.step } else { -c.step };
            c.radius = (c.radius + delta).clamp(0.0, c.max);
        }
        self.end_episode(phase, length, total, reached, end);
        Ok(())
    }

    pub(super) fn end_episode(
        &mut self,
        phase: &'static str,
        length: u32,
        reward: f64,
        reached: bool,
        end: EpisodeEnd,
    ) {
        self.episode += 1;
        let row = EpisodeRow {
            phase,
            episode: self.episode,
            step: self.step,
            length,
            reward,
            reached,
            end,
        };
        self.sink.event(&self.id, &Event::Episode(&row));
        self.out.episodes.push(row);
    }

    /// One training task of the planner in `stage`: RGL explores from a
    /// node and grows its graph, the others try to reach the env's goal
    /// through the graph. The planner ends the task (`end` = `planner`), or
    /// reaching the env's goal does for the planners that pursue it; the
    /// env's `max_steps` and end rules do not (they are about the env's
    /// goal, which RGL's tasks do not pursue, and the RGL paper's protocol
    /// gives a planner `reach_steps` per subgoal until it gives up), so a
    /// task may run longer than `max_steps`. The policy is fixed in this phase.
    pub(super) fn plan_episode(&mut self, stage: &mut RewardedEnv) -> Result<(), String> {
        let Some(planner) = self.planner.as_mut() else {
            return Ok(());
        };
        stage.env.reset(&mut self.rng_env);
        stage.read_signals();
        stage.rewards.begin_episode(&stage.signals);
        stage.env.observe(&mut self.obs);
        stage.env.goal(&mut self.goal);
        stage.env.achieved(&mut self.achieved);
        to_f32(&self.obs, &mut self.obs32);
        to_f32(&self.goal, &mut self.goal32);
        to_f32(&self.achieved, &mut self.achieved32);
        let grows = planner.grows();
        let goal = (!grows).then_some(&self.goal32[..]);
        let mut task = planner.begin(&self.achieved32, goal, true, self.learner.as_mut());
        self.plan = task.path().iter().map(|v| v.index()).collect();
        self.graph_state(false);
        let mut target = vec![0f32; self.goal32.len()];
        let (mut length, mut total, mut reached) = (0u32, 0.0, false);
        let mut end = EpisodeEnd::Planner;
        while let Some(mode) = self
            .planner
            .as_mut()
            .and_then(|p| p.next(&mut task, &self.achieved32, &mut target, self.learner.as_mut()))
        {
            self.learner.act(
                &self.obs32,
                &target,
                mode == Target::Explore,
                &mut self.rng_learn,
                &mut self.action,
            );
            let (out, o) = stage.act(&self.action, self.space, &mut self.rng_env, None, self.learner.as_mut())?;
            stage.env.observe(&mut self.obs);
            stage.env.achieved(&mut self.achieved);
            to_f32(&self.obs, &mut self.obs32);
            to_f32(&self.achieved, &mut self.achieved32);
            length += 1;
            total += o.reward;
            let hit = stage.reached(&out);
            reached |= hit;
            self.step += 1;
            self.sink.event(&self.id, &Event::Step { step: self.step });
            if self.step % self.state_every == 0 {
                // the goal buffer holds the env's goal; the planner's waypoint is `target`
                let scene = stage.env.scene();
                self.live(&stage.env_id, "plan", length, (o.reward, total), Some(&target), &scene);
            }
            self.evaluate_due()?;
            let cut = if hit && !grows {
                Some(EpisodeEnd::Goal)
            } else if self.step >= self.budget {
                Some(EpisodeEnd::Budget)
            } else if self.cancelled() {
                Some(EpisodeEnd::Cancelled)
            } else {
                None
            };
            if let Some(cut) = cut {
                end = cut;
                break;
            }
        }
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

    /// The policy is final: the planner fixes its distance and builds its
    /// first graph. PO-RGL's nodes are goals drawn from the env's own goal
    /// distribution (uniform over free space) on a stream of their own.
    pub(super) fn prepare_planner(&mut self, scratch: &mut RewardedEnv, seed: u64) -> Result<(), String> {
        let Some(planner) = self.planner.as_mut() else {
            return Ok(());
        };
        let mut rng = stream(seed, 5);
        let wanted = planner.uniform_goals();
        let mut uniform = Vec::with_capacity(wanted * self.goal.len());
        let mut g = vec![0.0; self.goal.len()];
        for _ in 0..wanted {
            scratch.env.reset(&mut rng);
            scratch.env.goal(&mut g);
            uniform.extend(g.iter().map(|&x| x as f32));
        }
        planner
            .prepare(self.learner.as_mut(), &uniform)
            .map_err(|e| format!("preparing the planner: {e}"))?;
        self.sink.event(&self.id, &Event::graph(self.step, planner.graph()));
        self.graph_state(false);
        Ok(())
    }

    /// Tell the sink where the agent is (the buffers hold the step's state).
    pub(super) fn live(
        &self,
        env: &str,
        phase: &str,
        episode_step: u32,
        (reward, episode_return): (f64, f64),
        subgoal: Option<&[f32]>,
        scene: &crate::spec::Scene,
    ) {
        let state = State {
            env,
            step: self.step,
            episode: self.episode + 1,
            phase,
            episode_step,
            achieved: &self.achieved,
            goal: &self.goal,
            subgoal,
            reward,
            episode_return,
            scene,
        };
        self.sink.event(&self.id, &Event::State(&state));
    }

    /// Why an episode ends after this step, if it does: a rule's end on
    /// the goal or the env's own end, the env's step limit, a rule's end on
    /// another event, the budget, a cancel (in that order).
    pub(super) fn step_end(&self, rules_end: bool, hit: bool, done: bool, truncated: bool) -> Option<EpisodeEnd> {
        if rules_end && (hit || done) {
            Some(EpisodeEnd::Goal)
        } else if truncated {
            Some(EpisodeEnd::Timeout)
        } else if rules_end {
            Some(EpisodeEnd::Event)
        } else if self.step >= self.budget {
            Some(EpisodeEnd::Budget)
        } else if self.cancelled() {
            Some(EpisodeEnd::Cancelled)
        } else {
            None
        }
    }

    /// Hand the planner's whole graph to a sink that wants it.
    pub(super) fn graph_state(&self, always: bool) {
        // an empty graph (before the planner is prepared) says nothing
        if let (true, Some(p)) = (
            self.graphs,
            self.planner.as_ref().filter(|p| p.graph().node_count() > 0),
        ) {
            let graph = GraphSnapshot::of(self.step, p.graph(), &self.plan);
            self.sink.event(&self.id, &Event::GraphState { graph: &graph, always });
        }
    }

    /// Let the agent's `goals:` generator replace the episode's goal.
    fn generated_goal(&mut self, stage: &mut RewardedEnv, phase: &str) -> Result<(), String> {
        let Some(g) = self.goals.as_mut() else {
            return Ok(());
        };
        stage.env.observe(&mut self.obs);
        stage.env.goal(&mut self.goal);
        stage.env.achieved(&mut self.achieved);
        to_f32(&self.obs, &mut self.obs32);
        to_f32(&self.goal, &mut self.goal32);
        to_f32(&self.achieved, &mut self.achieved32);
        let goal = g
            .begin(&self.achieved32, &self.obs32, &self.goal32, self.learner.as_mut())
            .map_err(|e| format!("at env step {} ({phase}), the goal generator: {e}", self.step))?;
        if let Some(goal) = goal {
            let goal: Vec<f64> = goal.iter().map(|&v| f64::from(v)).collect();
            stage.env.set_goal(&goal);
        }
        Ok(())
    }

    /// Replace the episode's goal by a free one within `radius` of the agent.
    fn curriculum_goal(&mut self, stage: &mut RewardedEnv, radius: f64) {
        use rand::Rng as _;
        stage.env.achieved(&mut self.achieved);
        let mut g = self.achieved.clone();
        for _ in 0..64 {
            let r = radius * self.rng_env.random::<f64>().sqrt();
            let a = self.rng_env.random_range(0.0..std::f64::consts::TAU);
            g[0] = self.achieved[0] + r * a.cos();
            if g.len() > 1 {
                g[1] = self.achieved[1] + r * a.sin();
            }
            if stage.env.goal_is_free(&g) {
                stage.env.set_goal(&g);
                return;
            }
        }
    }
}
