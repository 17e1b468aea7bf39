//! One (agent, seed) job: pretraining, training for the budget, scheduled
//! evaluations.

use rand::SeedableRng;

use super::courier::Courier;
use super::{resolve, Event, RunOptions};
use crate::build::{self, Worlds};
use crate::env::{Action, ActionSpace, GoalEnv, Rng, StepOut};
use crate::learn::agent::{ActionBuf, Experience, Learner};
use crate::learn::checkpoint;
use crate::plan::{Planner, Target};
use crate::reward::{Outcome, RewardProgram};
use crate::spec::{self, Component, Spec};

pub(crate) struct Job {
    pub experiment: String,
    pub env: String,
    pub agent: String,
    /// The agent's name in results (its id without the module path when unique).
    pub label: String,
    pub seed: u64,
}

/// One evaluation result.
#[derive(Clone, Debug, PartialEq)]
pub struct EvalRow {
    /// Environment steps taken when it was measured (pretraining included).
    pub step: u64,
    pub metric: String,
    pub value: f64,
}

/// One training episode.
#[derive(Clone, Debug, PartialEq)]
pub struct EpisodeRow {
    pub phase: &'static str,
    pub episode: u64,
    /// Environment steps taken when the episode ended.
    pub step: u64,
    pub length: u32,
    pub reward: f64,
    pub reached: bool,
}

/// A planner's graph at one step, in the env's goal coordinates.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GraphSnapshot {
    pub step: u64,
    pub nodes: Vec<Vec<f32>>,
    /// (from, to, cost); cost +∞ for pruned edges.
    pub edges: Vec<(usize, usize, f64)>,
    /// Node indices of the training task's plan at that moment.
    pub plan: Vec<usize>,
}

/// Everything a job produced, also when it failed part-way.
#[derive(Clone, Debug, Default)]
pub struct JobOutput {
    pub experiment: String,
    pub env: String,
    pub agent: String,
    pub seed: u64,
    pub evals: Vec<EvalRow>,
    pub episodes: Vec<EpisodeRow>,
    /// Steps at which a phase began (`pretrain`, `train`, `plan`).
    pub phases: Vec<(&'static str, u64)>,
    pub snapshots: Vec<GraphSnapshot>,
    /// Road envs: the first test episode of the last evaluation, drawn
    /// over the network (start lights and targets, route, the courier's order).
    pub route: Option<crate::render::road::RoadScene>,
    pub steps: u64,
    pub updates: u64,
    pub checkpoint: Option<std::path::PathBuf>,
    pub error: Option<crate::diag::Diagnostic>,
    /// The job was cancelled ([`RunOptions::cancel`]) after `steps` steps.
    pub cancelled: bool,
}

/// What a job trained: its learner and, for an agent with a `planner:`,
/// the planner with its graph.
pub struct Trained {
    pub learner: Box<dyn Learner>,
    pub planner: Option<Planner>,
}

pub use crate::env::curriculum::Curriculum;

/// Random streams of a job, all from its seed.
fn stream(seed: u64, k: u64) -> Rng {
    let mut r = Rng::seed_from_u64(seed);
    r.set_stream(k);
    r
}

/// An env with its compiled rewards and step buffers.
struct Stage {
    env: Box<dyn GoalEnv + Send>,
    env_id: String,
    rewards: RewardProgram,
    rewards_id: String,
    reach_bit: Option<u32>,
    signals: Vec<f64>,
}

impl Stage {
    fn new(
        spec: &Spec,
        env_id: &str,
        rewards: &spec::Rewards,
        rewards_id: &str,
        worlds: &mut Worlds,
    ) -> Result<Stage, String> {
        let env = build::env(spec, env_id, worlds).map_err(|e| e.to_string())?;
        let program = RewardProgram::compile(rewards, env.event_names(), env.signal_names())
            .map_err(|e| format!("rewards `{rewards_id}` in env `{env_id}`: {e}"))?;
        let reach_bit = env
            .event_names()
            .iter()
            .position(|n| n.starts_with("reach"))
            .map(|b| b as u32);
        let signals = vec![0.0; env.signal_names().len()];
        Ok(Stage {
            env,
            env_id: env_id.to_string(),
            rewards: program,
            rewards_id: rewards_id.to_string(),
            reach_bit,
            signals,
        })
    }

    fn read_signals(&mut self) {
        for (i, s) in self.signals.iter_mut().enumerate() {
            *s = self.env.signal(i);
        }
    }

    /// Apply the learner's `chosen` action, let a courier pick the next
    /// target (before the signals are read, so `target_distance` measures
    /// to the courier's pick), and score the step with the rewards.
    fn act(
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
    fn reached(&self, out: &StepOut) -> bool {
        self.reach_bit.is_some_and(|b| out.events.has(b))
    }
}

/// The state of one running job.
struct Trainer<'a> {
    learner: Box<dyn Learner>,
    space: ActionSpace,
    eval: Stage,
    metrics: Vec<(u64, &'a Component)>,
    /// Every how many steps the planner's graph is kept for drawing.
    snapshot_every: Option<u64>,
    planner: Option<Planner>,
    /// The order stage of a courier, for training and for evaluation
    /// episodes (which may fall inside a training episode).
    courier: Option<Courier>,
    eval_courier: Option<Courier>,
    /// The plan of the running training task (for snapshots).
    plan: Vec<usize>,
    sink: &'a dyn super::Sink,
    /// Every how many steps the sink wants the live state (`u64::MAX`: never).
    state_every: u64,
    /// Whether the sink wants whole graphs.
    graphs: bool,
    id: super::JobId<'a>,
    opts: &'a RunOptions,
    budget: u64,
    step: u64,
    episode: u64,
    rng_learn: Rng,
    rng_env: Rng,
    rng_eval: Rng,
    out: &'a mut JobOutput,
    // step buffers
    obs: Vec<f64>,
    goal: Vec<f64>,
    achieved: Vec<f64>,
    obs32: Vec<f32>,
    next32: Vec<f32>,
    goal32: Vec<f32>,
    achieved32: Vec<f32>,
    stored: Vec<f32>,
    action: ActionBuf,
}

fn to_f32(from: &[f64], to: &mut [f32]) {
    for (t, f) in to.iter_mut().zip(from) {
        *t = *f as f32;
    }
}

impl Trainer<'_> {
    /// Whether the job was asked to stop ([`RunOptions::cancel`]).
    fn cancelled(&self) -> bool {
        self.opts.cancelled()
    }

    /// One exploring, learning episode in `stage`, recorded as an [`EpisodeRow`];
    /// evaluations fall due inside it.
    fn episode(
        &mut self,
        stage: &mut Stage,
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
        loop {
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
            reached |= stage.reached(&out);
            self.step += 1;
            self.sink.event(&self.id, &Event::Step { step: self.step });
            if self.step % self.state_every == 0 {
                self.live(&stage.env_id, phase, length, o.reward, total, None);
            }
            self.evaluate_due()?;
            if o.end || out.truncated || self.step >= self.budget || self.cancelled() {
                break;
            }
        }
        self.learner.end_episode();
        if let (Some(p), Some(start), true) = (&mut self.planner, start, reached) {
            p.record_success(&start, &self.goal32);
        }
        if let Some(c) = curriculum {
            let delta = if reached { c.step } else { -c.step };
            c.radius = (c.radius + delta).clamp(0.0, c.max);
        }
        self.end_episode(phase, length, total, reached);
        Ok(())
    }

    fn end_episode(&mut self, phase: &'static str, length: u32, reward: f64, reached: bool) {
        self.episode += 1;
        let row = EpisodeRow {
            phase,
            episode: self.episode,
            step: self.step,
            length,
            reward,
            reached,
        };
        self.sink.event(&self.id, &Event::Episode(&row));
        self.out.episodes.push(row);
    }

    fn phase(&mut self, phase: &'static str) {
        self.out.phases.push((phase, self.step));
        self.sink.event(&self.id, &Event::Phase { phase, step: self.step });
    }

    /// One training task of the planner in `stage`: RGL explores from a
    /// node and grows its graph, the others try to reach the env's goal
    /// through the graph. The planner ends the task; the env's time limit
    /// and end rules do not (they are about the env's goal, which RGL's
    /// tasks do not pursue). The policy is fixed in this phase.
    fn plan_episode(&mut self, stage: &mut Stage) -> Result<(), String> {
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
                self.live(&stage.env_id, "plan", length, o.reward, total, Some(&target));
            }
            self.evaluate_due()?;
            if self.step >= self.budget || (hit && !grows) || self.cancelled() {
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
        self.end_episode("plan", length, total, reached);
        Ok(())
    }

    /// The policy is final: the planner fixes its distance and builds its
    /// first graph. PO-RGL's nodes are goals drawn from the env's own goal
    /// distribution (uniform over free space) on a stream of their own.
    fn prepare_planner(&mut self, scratch: &mut Stage, seed: u64) -> Result<(), String> {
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
    fn live(
        &self,
        env: &str,
        phase: &str,
        episode_step: u32,
        reward: f64,
        episode_return: f64,
        subgoal: Option<&[f32]>,
    ) {
        let state = super::events::State {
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
        };
        self.sink.event(&self.id, &Event::State(&state));
    }

    /// Hand the planner's whole graph to a sink that wants it.
    fn graph_state(&self, evaluation: bool) {
        // an empty graph (before the planner is prepared) says nothing
        if let (true, Some(p)) = (
            self.graphs,
            self.planner.as_ref().filter(|p| p.graph().node_count() > 0),
        ) {
            self.sink.event(
                &self.id,
                &Event::GraphState {
                    step: self.step,
                    graph: p.graph(),
                    plan: &self.plan,
                    evaluation,
                },
            );
        }
    }

    /// Replace the episode's goal by a free one within `radius` of the agent.
    fn curriculum_goal(&mut self, stage: &mut Stage, radius: f64) {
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

    fn evaluate_due(&mut self) -> Result<(), String> {
        let mut evaluated = false;
        for k in 0..self.metrics.len() {
            let (every, metric) = self.metrics[k];
            if self.step % every == 0 {
                let value = self.evaluate(metric)?;
                self.record(&metric.name, value);
                evaluated = true;
            }
        }
        if let Some(p) = &self.planner {
            let g = p.graph();
            let counts = [g.node_count(), g.edge_count(), g.finite_edge_count()];
            if evaluated {
                for (name, n) in super::GRAPH_METRICS.into_iter().zip(counts) {
                    self.record(name, n as f64);
                }
                self.graph_state(true);
            }
        }
        if let Some(p) = &self.planner {
            // an empty graph (before planning) is not worth a picture
            if self.snapshot_every.is_some_and(|every| self.step % every == 0) && p.graph().node_count() > 0 {
                let g = p.graph();
                let snapshot = GraphSnapshot {
                    step: self.step,
                    nodes: g.nodes().map(|(_, n)| n.goal.clone()).collect(),
                    edges: g.edges().map(|(a, b, c)| (a.index(), b.index(), c)).collect(),
                    plan: self.plan.clone(),
                };
                self.out.snapshots.push(snapshot);
            }
        }
        Ok(())
    }

    fn record(&mut self, metric: &str, value: f64) {
        self.sink.event(
            &self.id,
            &Event::Metric {
                step: self.step,
                metric,
                value,
            },
        );
        self.out.evals.push(EvalRow {
            step: self.step,
            metric: metric.to_string(),
            value,
        });
    }

    /// One greedy episode in the evaluation env: whether the goal was
    /// reached; `rewards` receives the step rewards.
    fn test_episode(&mut self, rewards: &mut Vec<f64>, record: bool) -> Result<bool, String> {
        // Own buffers: an evaluation may fall in the middle of a training
        // episode, whose observation and goal must survive it.
        let (mut obs, mut goal) = (vec![0.0; self.obs.len()], vec![0.0; self.goal.len()]);
        let (mut obs32, mut goal32) = (vec![0f32; obs.len()], vec![0f32; goal.len()]);
        let mut chosen = ActionBuf::new(self.space);
        let stage = &mut self.eval;
        stage.env.reset(&mut self.rng_eval);
        if let Some(c) = self.eval_courier.as_mut() {
            c.reset();
            c.steer(stage.env.as_mut(), self.learner.as_mut())?;
        }
        let mut route = match stage.env.as_road_mut() {
            Some(road) if record => Some(road_scene(road, self.eval_courier.as_ref().map(Courier::order))),
            _ => None,
        };
        stage.read_signals();
        stage.rewards.begin_episode(&stage.signals);
        stage.env.goal(&mut goal);
        to_f32(&goal, &mut goal32);
        let mut reached = false;
        rewards.clear();
        // With a planner the policy pursues its subgoals; the env keeps the
        // test goal, so its events say when that is reached, and only the
        // planner gives up (its steps per subgoal), not the env's time limit.
        let mut task = None;
        let (mut achieved, mut achieved32) = (vec![0.0; goal.len()], vec![0f32; goal.len()]);
        let mut target = goal32.clone();
        if let Some(p) = self.planner.as_mut() {
            stage.env.achieved(&mut achieved);
            to_f32(&achieved, &mut achieved32);
            task = Some(p.begin(&achieved32, Some(&goal32), false, self.learner.as_mut()));
        }
        loop {
            stage.env.observe(&mut obs);
            to_f32(&obs, &mut obs32);
            if let (Some(p), Some(task)) = (self.planner.as_mut(), task.as_mut()) {
                stage.env.achieved(&mut achieved);
                to_f32(&achieved, &mut achieved32);
                if p.next(task, &achieved32, &mut target, self.learner.as_mut()).is_none() {
                    return Ok(reached);
                }
            }
            self.learner
                .act(&obs32, &target, false, &mut self.rng_eval, &mut chosen);
            let (out, o) = stage.act(
                &chosen,
                self.space,
                &mut self.rng_eval,
                self.eval_courier.as_mut(),
                self.learner.as_mut(),
            )?;
            if task.is_none() {
                // the goal may move on (road envs: the next target)
                stage.env.goal(&mut goal);
                to_f32(&goal, &mut target);
            }
            rewards.push(o.reward);
            reached |= stage.reached(&out);
            if let (Some(scene), Some(road)) = (route.as_mut(), stage.env.as_road_mut()) {
                scene.route.push(road.node());
                scene.agent = Some(road.node());
            }
            let over = match task {
                Some(_) => reached,
                None => out.truncated,
            };
            if o.end || over {
                if let Some(mut scene) = route {
                    let left = stage.env.as_road_mut().map_or(0, |r| r.remaining_count());
                    scene.title = Some(format!(
                        "{} seed {}, test at step {}: {} of {} targets, return {}",
                        self.id.agent,
                        self.id.seed,
                        self.step,
                        scene.targets.len() - left,
                        scene.targets.len(),
                        rewards.iter().sum::<f64>()
                    ));
                    self.out.route = Some(scene);
                }
                return Ok(reached);
            }
        }
    }

    fn evaluate(&mut self, metric: &Component) -> Result<f64, String> {
        let descriptor = crate::registry::Registry::get()
            .metric(&metric.name)
            .ok_or_else(|| format!("metric `{}` cannot be measured by this version of reach", metric.name))?;
        (descriptor.measure)(crate::spec::Params::new(&metric.name, metric), self)
    }
}

impl crate::metric::Tester for Trainer<'_> {
    fn episode(&mut self, rewards: &mut Vec<f64>, first: bool) -> Result<bool, String> {
        self.test_episode(rewards, first)
    }
}

/// A road env at the start of a test episode, as a picture to fill in.
fn road_scene(road: &mut crate::env::RoadEnv, order: Option<&[usize]>) -> crate::render::road::RoadScene {
    let world = road.world().clone();
    let n = world.node_count();
    let node = road.node();
    crate::render::road::RoadScene {
        positions: (0..n).map(|v| (world.position(v).x, world.position(v).y)).collect(),
        names: (0..n).map(|v| world.name(v).to_string()).collect(),
        edges: world.edges().collect(),
        lights: (0..n).map(|v| road.has_light(v).then(|| road.is_red(v))).collect(),
        targets: road.remaining_targets().collect(),
        start: Some(node),
        agent: Some(node),
        route: vec![node],
        order: order.map(<[usize]>::to_vec).unwrap_or_default(),
        labels: false,
        title: None,
    }
}

fn curriculum_of(c: &Component) -> Result<Curriculum, String> {
    let descriptor = crate::registry::Registry::get()
        .curriculum(&c.name)
        .ok_or_else(|| format!("curriculum `{}` cannot be used by this version of reach", c.name))?;
    (descriptor.build)(crate::spec::Params::new(&c.name, c)).map_err(|e| e.to_string())
}

/// Run one job; the learner comes back too when it could be built.
pub(crate) fn run_job(
    spec: &Spec,
    job: &Job,
    opts: &RunOptions,
    sink: &dyn super::Sink,
) -> (JobOutput, Option<Trained>) {
    let mut out = JobOutput {
        experiment: job.experiment.clone(),
        env: job.env.clone(),
        agent: job.label.clone(),
        seed: job.seed,
        ..JobOutput::default()
    };
    let id = super::JobId {
        agent: &job.label,
        seed: job.seed,
    };
    let budget = spec.experiments.get(&job.experiment).map_or(0, |e| e.budget_steps);
    sink.event(&id, &Event::Start { budget });
    let mut learner = None;
    if let Err(e) = run_inner(spec, job, opts, sink, &mut out, &mut learner) {
        out.error = Some(e.0);
    }
    sink.event(
        &id,
        &Event::End {
            steps: out.steps,
            error: out.error.as_ref().map(|e| e.message.as_str()),
        },
    );
    (out, learner)
}

fn run_inner(
    spec: &Spec,
    job: &Job,
    opts: &RunOptions,
    sink: &dyn super::Sink,
    out: &mut JobOutput,
    keep: &mut Option<Trained>,
) -> Result<(), super::fault::JobFault> {
    let exp = &spec.experiments[&job.experiment];
    let agent = &spec.agents[&job.agent];
    let rewards_id = exp.rewards.clone();
    let rewards = spec
        .rewards
        .get(&rewards_id)
        .cloned()
        .ok_or_else(|| format!("the spec has no rewards `{rewards_id}`"))?;
    let mut worlds = Worlds::default();
    let mut main = Stage::new(spec, &exp.env, &rewards, &rewards_id, &mut worlds)?;
    let eval = Stage::new(spec, &exp.env, &rewards, &rewards_id, &mut worlds)?;
    let component = agent
        .policy
        .as_ref()
        .or(agent.navigator.as_ref())
        .ok_or_else(|| format!("agent `{}` has no learner", job.agent))?;
    let spaces = build::spaces(main.env.as_ref());
    let mut rng_learn = stream(job.seed, 1);
    let mut learner = build::learner(
        &job.agent,
        component,
        spaces.clone(),
        main.env.reach_threshold(),
        &mut rng_learn,
    )
    .map_err(|e| e.to_string())?;
    let learner_ron = ron::to_string(component).unwrap_or_default();
    let spec_hash = checkpoint::fnv1a(&learner_ron);
    if let Some(path) = &agent.load {
        let path = resolve(&opts.base_dir, path);
        let header = checkpoint::load(&path, learner.as_mut()).map_err(super::fault::JobFault::load)?;
        if header.spec_hash != spec_hash && opts.progress {
            crate::errln!(
                "note: {} was saved from a differently configured `{}` learner; its weights fit and are used",
                path.display(),
                header.algorithm
            );
        }
    }
    let metrics = exp
        .schedules
        .iter()
        .filter_map(|s| match &s.action {
            spec::Action::Evaluate(c) if s.every_steps > 0 => Some((s.every_steps, c)),
            _ => None,
        })
        .collect();
    let snapshot_every = exp
        .schedules
        .iter()
        .find(|s| matches!(s.action, spec::Action::SnapshotGraph) && s.every_steps > 0)
        .map(|s| s.every_steps);
    let planner = match &agent.planner {
        Some(c) => {
            let mut p = build::planner(
                &job.agent,
                c,
                component,
                spaces.goal_dim(),
                main.env.reach_threshold(),
                job.seed,
            )
            .map_err(|e| e.to_string())?;
            // P̄(g): an observation of the env with its goal entries set to g
            let mut scratch = Stage::new(spec, &exp.env, &rewards, &rewards_id, &mut worlds)?;
            scratch.env.reset(&mut stream(job.seed, 6));
            let mut obs = vec![0.0; spaces.observation_dim()];
            scratch.env.observe(&mut obs);
            let template: Vec<f32> = obs.iter().map(|&x| x as f32).collect();
            p.set_template(&template, &scratch.env.goal_dims());
            Some(p)
        }
        None => None,
    };
    // streams 7 and 8: the orderers' draws (ant colonies) in training and evaluation
    let courier = |k: u64| -> Result<Option<Courier>, String> {
        match &agent.order {
            Some(c) => {
                let (orderer, distance) = build::orderer(&job.agent, c).map_err(|e| e.to_string())?;
                Ok(Some(Courier::new(orderer, distance, stream(job.seed, k))))
            }
            None => Ok(None),
        }
    };
    let (obs, goal) = (spaces.observation_dim(), spaces.goal_dim());
    let space = spaces.action;
    let mut t = Trainer {
        learner,
        space,
        eval,
        metrics,
        snapshot_every,
        planner,
        courier: courier(7)?,
        eval_courier: courier(8)?,
        plan: Vec::new(),
        sink,
        state_every: sink.state_every().unwrap_or(u64::MAX).max(1),
        graphs: sink.wants_graphs(),
        id: super::JobId {
            agent: &job.label,
            seed: job.seed,
        },
        opts,
        budget: exp.budget_steps,
        step: 0,
        episode: 0,
        rng_learn,
        rng_env: stream(job.seed, 2),
        rng_eval: stream(job.seed, 3),
        out,
        obs: vec![0.0; obs],
        goal: vec![0.0; goal],
        achieved: vec![0.0; goal],
        obs32: vec![0.0; obs],
        next32: vec![0.0; obs],
        goal32: vec![0.0; goal],
        achieved32: vec![0.0; goal],
        stored: vec![0.0; spaces.action_width()],
        action: ActionBuf::new(space),
    };
    let result = (|| -> Result<(), String> {
        t.evaluate_due()?;
        if let Some(pre) = &agent.pretrain {
            t.phase("pretrain");
            let mut stage = Stage::new(spec, &pre.env, &rewards, &rewards_id, &mut worlds)?;
            let pspaces = build::spaces(stage.env.as_ref());
            if pspaces != spaces {
                return Err(format!(
                    "agent `{}` pretrains in `{}`, whose observations, goals or actions ({:?}) differ from \
                     those of the experiment's env `{}` ({:?})",
                    job.agent, pre.env, pspaces, exp.env, spaces
                ));
            }
            let mut curriculum = match &pre.curriculum {
                Some(c) => Some(curriculum_of(c)?),
                None => None,
            };
            for _ in 0..pre.episodes {
                if t.step >= t.budget || t.cancelled() {
                    break;
                }
                t.episode(&mut stage, "pretrain", curriculum.as_mut())?;
            }
        }
        if t.cancelled() {
            return Ok(());
        }
        // frozen after pretraining, or from the start for a loaded policy;
        // planners use the policy as it is after pretraining
        if agent.freeze || t.planner.is_some() {
            t.learner.set_frozen(true);
        }
        if t.planner.is_some() {
            let mut scratch = Stage::new(spec, &exp.env, &rewards, &rewards_id, &mut worlds)?;
            t.prepare_planner(&mut scratch, job.seed)?;
            t.phase("plan");
            while t.step < t.budget && !t.cancelled() {
                t.plan_episode(&mut main)?;
            }
        } else {
            t.phase("train");
            while t.step < t.budget && !t.cancelled() {
                t.episode(&mut main, "train", None)?;
            }
        }
        Ok(())
    })();
    t.out.steps = t.step;
    t.out.updates = t.learner.updates();
    t.out.cancelled = t.cancelled() && t.step < t.budget;
    // A failed job saves nothing: its weights may be NaN.
    let saved = match (&opts.save, &result) {
        (Some(dir), Ok(())) => {
            let path = dir.join(format!("{}-seed{}", job.label, job.seed));
            checkpoint::save(&path, t.learner.as_ref(), &spec_hash, t.step)
                .map(|()| t.out.checkpoint = Some(checkpoint::weights_path(&path)))
                .map_err(super::fault::JobFault::save)
        }
        _ => Ok(()),
    };
    *keep = Some(Trained {
        learner: t.learner,
        planner: t.planner,
    });
    result?;
    saved
}
