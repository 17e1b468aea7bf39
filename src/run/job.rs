//! One (agent, seed) job: its state, and the driver that takes it through
//! its phases — pretraining, then training or planning to the budget —
//! with the scheduled evaluations falling due inside. Building the job is
//! in `assemble.rs`, its episodes in `episode.rs`, evaluations in
//! `evaluate.rs`.

use super::assemble::{self, Assembled};
use super::courier::Courier;
use super::events::{Event, JobId, Ready, Sink};
use super::fault::JobFault;
use super::output::{JobOutput, Trained};
use super::rewarded::Envs;
use super::stall::Beat;
use super::RunOptions;
use crate::env::{ActionSpace, Rng};
use crate::learn::learner::{ActionBuf, Learner};
use crate::plan::Planner;
use crate::spec::{Component, Spec};
use std::sync::Arc;

pub(crate) struct Job {
    pub experiment: String,
    pub env: String,
    pub agent: String,
    /// The agent's name in results (its id without the module path when unique).
    pub label: String,
    pub seed: u64,
    /// The job's stable id ([`super::job_id`]).
    pub id: String,
    /// The label and the sweep point's values (`rgl[planner.eta_node=0.1]`):
    /// what progress, checkpoints and the live publisher call the job.
    pub series: String,
    /// Per axis of the experiment's sweep: its name and this job's value
    /// (`None`: the axis does not touch the job's agent or env).
    pub sweep: Vec<(String, Option<crate::spec::Value>)>,
}

impl Job {
    /// The sweep point as the tables write it.
    pub fn shown_sweep(&self) -> Vec<(String, Option<String>)> {
        self.sweep
            .iter()
            .map(|(name, v)| (name.clone(), v.as_ref().map(crate::spec::Value::show)))
            .collect()
    }

    /// `spec` with this job's sweep point applied to its agent and env
    /// (`None`: the job has no point, so `spec` is run as it is).
    pub fn point_spec(&self, spec: &Spec) -> Option<Spec> {
        let sweep = spec.experiments.get(&self.experiment)?.sweep.as_ref()?;
        if self.sweep.iter().all(|(_, v)| v.is_none()) {
            return None;
        }
        let mut owned = spec.clone();
        for (axis, (_, value)) in sweep.axes.iter().zip(&self.sweep) {
            if let (Some(v), Some(c)) = (value, owned.swept_component(axis)) {
                c.params.insert(axis.param.clone(), v.clone());
            }
        }
        Some(owned)
    }
}

/// One scheduled evaluation.
#[derive(Clone, Debug)]
pub(super) struct Scheduled<'a> {
    pub every: u64,
    pub episodes: bool,
    pub metric: &'a Component,
    /// Indices into [`JobState::eval_in`]; empty: the job's own eval env.
    pub envs: Vec<usize>,
}

/// The state of one running job.
pub(super) struct JobState<'a> {
    pub learner: Box<dyn Learner>,
    /// The stall guard's pulse of this job.
    pub beat: Arc<Beat>,
    /// Whether the graph's growth was checked (after a quarter of its planning steps).
    pub growth_checked: bool,
    pub space: ActionSpace,
    /// The env of test episodes (its own, so training episodes survive an evaluation).
    pub eval: super::rewarded::RewardedEnv,
    /// The scheduled evaluations: period, whether it is counted in
    /// episodes, the metric, and indices into `eval_in` (empty: `eval`).
    pub metrics: Vec<Scheduled<'a>>,
    /// The envs of `evaluate … in ENV`, by id, each with its own rewards.
    pub eval_in: Vec<(String, super::rewarded::RewardedEnv)>,
    /// `budget: N episodes`.
    pub budget_episodes: Option<u64>,
    /// Every how many steps the planner's graph is kept for drawing.
    pub snapshot_every: Option<u64>,
    /// `snapshot trajectories`: every how many steps, and how many test
    /// episodes, drawn from `rng_paths`.
    pub trajectories: Option<(u64, u64)>,
    pub planner: Option<Planner>,
    /// The agent's `goals:` generator, which picks training episodes' goals.
    pub goals: Option<Box<dyn crate::learn::gsrl::GoalGenerator>>,
    /// The order stage of a courier, for training and for evaluation
    /// episodes (which may fall inside a training episode).
    pub courier: Option<Courier>,
    pub eval_courier: Option<Courier>,
    /// The plan of the running training task (for snapshots).
    pub plan: Vec<usize>,
    /// The evaluation under way: its metric, test episodes done, of how
    /// many, and what they are called.
    pub evaluating: Option<(String, u64, u64, &'static str)>,
    pub sink: &'a dyn Sink,
    /// Every how many steps the sink wants the live state (`u64::MAX`: never).
    pub state_every: u64,
    /// Whether the sink wants whole graphs.
    pub graphs: bool,
    pub id: JobId<'a>,
    pub opts: &'a RunOptions,
    pub budget: u64,
    pub step: u64,
    pub episode: u64,
    pub rng_learn: Rng,
    pub rng_env: Rng,
    pub rng_eval: Rng,
    /// Stream 9: the test episodes of `snapshot trajectories`, apart from
    /// every other stream, so drawing them changes no result.
    pub rng_paths: Rng,
    pub out: &'a mut JobOutput,
    // step buffers
    pub obs: Vec<f64>,
    pub goal: Vec<f64>,
    pub achieved: Vec<f64>,
    pub obs32: Vec<f32>,
    pub next32: Vec<f32>,
    pub goal32: Vec<f32>,
    pub achieved32: Vec<f32>,
    pub stored: Vec<f32>,
    pub action: ActionBuf,
}

pub(super) fn to_f32(from: &[f64], to: &mut [f32]) {
    for (t, f) in to.iter_mut().zip(from) {
        *t = *f as f32;
    }
}

impl JobState<'_> {
    /// Whether the job was asked to stop ([`RunOptions::cancel`]), or the
    /// stall guard stopped it.
    pub fn cancelled(&self) -> bool {
        self.opts.cancelled() || self.beat.stalled()
    }

    /// Keep a warning about the job's results, and tell the sinks now.
    pub fn warn(&mut self, warning: crate::diag::Diagnostic) {
        let text = format!("agent `{}` seed {}: {}", self.id.agent, self.id.seed, warning.message);
        self.sink.event(&self.id, &Event::Note(&text));
        self.out.warnings.push(warning);
    }

    /// A planner whose graph has no finite edge after a quarter of its
    /// planning steps cannot plan: say so, once.
    pub fn check_growth(&mut self) {
        if self.growth_checked {
            return;
        }
        let began = self
            .out
            .phases
            .iter()
            .find(|(p, _)| *p == "plan")
            .map_or(0, |&(_, s)| s);
        if self.step < began + self.budget.saturating_sub(began) / 4 {
            return;
        }
        self.growth_checked = true;
        let Some(p) = &self.planner else { return };
        let g = p.graph();
        if g.finite_edge_count() > 0 {
            return;
        }
        let (name, nodes) = (p.kind().name(), g.node_count());
        let hint = if p.grows() {
            "its policy cannot link the states it explores within `eta_edge`: train it better \
             (more pretraining, `updates_per_step: 2`), or raise `eta_edge`; graph_size.png shows the graph over time"
        } else {
            "its policy links none of the graph's nodes within `eta_edge`: train it better, or raise `eta_edge`"
        };
        self.warn(
            crate::diag::Diagnostic::warning(
                crate::diag::codes::GRAPH_NOT_GROWING,
                format!(
                    "after a quarter of its planning steps (step {}), planner {name}'s graph has {nodes} node{} \
                     and no finite edge: the agent acts as its bare policy",
                    self.step,
                    if nodes == 1 { "" } else { "s" }
                ),
            )
            .help(hint),
        );
    }

    /// The stall guard's fault: where the job was when it stopped.
    fn stalled(&self, limit: std::time::Duration, doing: Option<&str>) -> JobFault {
        let phase = self.out.phases.last().map_or("setup", |(p, _)| *p);
        let mut at = match doing {
            Some(what) => format!("{what}, at step {} of {}", self.step, self.budget),
            None => format!("in phase `{phase}` at step {} of {}", self.step, self.budget),
        };
        if let Some((metric, done, of, what)) = &self.evaluating {
            at.push_str(&format!(", evaluating {metric} ({done} of {of} {what} done)"));
        }
        if let Some(p) = &self.planner {
            let g = p.graph();
            at.push_str(&format!(
                ", planner {} with {} nodes and {} finite edges",
                p.kind().name(),
                g.node_count(),
                g.finite_edge_count()
            ));
        }
        JobFault(
            crate::diag::Diagnostic::error(
                crate::diag::codes::STALLED,
                format!(
                    "no env step for {}: stopped {at}",
                    super::stall::describe(limit)
                ),
            )
            .help("its results so far are kept; a planner whose graph grows without bound, or an evaluation or update too large for its budget, stalls a job (`--stall-limit SECS` sets the limit, 0 turns the guard off)"),
        )
    }

    pub fn phase(&mut self, phase: &'static str) {
        self.out.phases.push((phase, self.step));
        self.sink.event(&self.id, &Event::Phase { phase, step: self.step });
    }
}

/// Run one job; the learner comes back too when it could be built.
pub(crate) fn run_job(
    spec: &Spec,
    job: &Job,
    opts: &RunOptions,
    sink: &dyn Sink,
    beat: &Arc<Beat>,
) -> (JobOutput, Option<Trained>) {
    let mut out = JobOutput {
        experiment: job.experiment.clone(),
        env: job.env.clone(),
        agent: job.label.clone(),
        seed: job.seed,
        id: job.id.clone(),
        series: job.series.clone(),
        sweep: job.shown_sweep(),
        ..JobOutput::default()
    };
    let id = JobId {
        agent: &job.series,
        seed: job.seed,
    };
    let budget = spec.experiments.get(&job.experiment).map_or(0, |e| e.budget_steps);
    sink.event(&id, &Event::Start { budget });
    let mut learner = None;
    beat.set_running(true);
    if let Err(e) = run_inner(spec, job, opts, sink, &mut out, &mut learner, beat) {
        out.error = Some(e.0);
    }
    beat.set_running(false);
    sink.event(
        &id,
        &Event::End {
            steps: out.steps,
            error: out.error.as_ref().map(|e| e.message.as_str()),
            cancelled: out.cancelled,
        },
    );
    (out, learner)
}

fn run_inner(
    spec: &Spec,
    job: &Job,
    opts: &RunOptions,
    sink: &dyn Sink,
    out: &mut JobOutput,
    keep: &mut Option<Trained>,
    beat: &Arc<Beat>,
) -> Result<(), JobFault> {
    let exp = &spec.experiments[&job.experiment];
    let agent = &spec.agents[&job.agent];
    let mut envs = Envs::new(spec, exp, beat)?;
    let Assembled {
        state: mut t,
        mut main,
        spaces,
        spec_hash,
    } = assemble::assemble(spec, job, opts, sink, out, &mut envs)?;
    let result = (|| -> Result<(), JobFault> {
        t.evaluate_due()?;
        if let Some(pre) = &agent.pretrain {
            t.phase("pretrain");
            let mut stage = envs.build(&pre.env)?;
            let pspaces = crate::build::spaces(stage.env.as_ref());
            if pspaces != spaces {
                return Err(format!(
                    "agent `{}` pretrains in `{}`, whose observations, goals or actions ({:?}) differ from \
                     those of the experiment's env `{}` ({:?})",
                    job.agent, pre.env, pspaces, exp.env, spaces
                )
                .into());
            }
            let mut curriculum = match &pre.curriculum {
                Some(c) => Some(assemble::curriculum_of(c)?),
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
        let fixes = t.planner.as_ref().is_some_and(|p| !p.learns());
        if agent.freeze || fixes {
            if agent.pretrain.is_some() && agent.load.is_none() && t.learner.updates() == 0 {
                t.warn(
                    crate::diag::Diagnostic::warning(
                        crate::diag::codes::FROZEN_UNTRAINED,
                        format!(
                            "its policy is frozen after pretraining that made no update ({} steps): it acts as initialised",
                            t.step
                        ),
                    )
                    .help("pretrain for more episodes than it takes to fill one batch, or lower the learner's `batch`"),
                );
            }
            t.learner.set_frozen(true);
        }
        if t.planner.is_some() {
            let mut scratch = envs.build(&exp.env)?;
            t.prepare_planner(&mut scratch, job.seed)?;
            if let (true, Some(limit)) = (t.beat.stalled(), opts.stall_limit) {
                return Err(t.stalled(limit, Some("while the planner built its first graph")));
            }
            t.phase("plan");
            let learns = t.planner.as_ref().is_some_and(Planner::learns);
            while t.step < t.budget && !t.cancelled() {
                if learns {
                    t.skill_episode(&mut main)?;
                } else {
                    t.plan_episode(&mut main)?;
                }
            }
            // the graph as planning left it, whatever a sink thinned before
            t.graph_state(true);
        } else {
            t.phase("train");
            while t.step < t.budget && !t.cancelled() && t.budget_episodes.is_none_or(|n| t.episode < n) {
                t.episode(&mut main, "train", None)?;
                t.evaluate_episodes_due()?;
            }
        }
        Ok(())
    })();
    // stopped by the stall guard: a fault that says where (the results so far are kept)
    let result = result.and_then(|()| match (t.beat.stalled(), opts.stall_limit) {
        (true, Some(limit)) => Err(t.stalled(limit, None)),
        _ => Ok(()),
    });
    t.out.steps = t.step;
    t.out.updates = t.learner.updates();
    t.out.cancelled = t.opts.cancelled() && t.step < t.budget;
    // A failed job saves nothing: its weights may be NaN.
    let saved = match &result {
        Ok(()) => sink
            .save(
                &t.id,
                &Ready {
                    learner: t.learner.as_ref(),
                    spec_hash: &spec_hash,
                    steps: t.step,
                },
            )
            .map(|path| t.out.checkpoint = path)
            .map_err(JobFault),
        Err(_) => Ok(()),
    };
    *keep = Some(Trained {
        learner: t.learner,
        planner: t.planner,
    });
    result?;
    saved
}
