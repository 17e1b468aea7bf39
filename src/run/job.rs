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
use super::RunOptions;
use crate::env::{ActionSpace, Rng};
use crate::learn::learner::{ActionBuf, Learner};
use crate::plan::Planner;
use crate::spec::{Component, Spec};

pub(crate) struct Job {
    pub experiment: String,
    pub env: String,
    pub agent: String,
    /// The agent's name in results (its id without the module path when unique).
    pub label: String,
    pub seed: u64,
}

/// The state of one running job.
pub(super) struct JobState<'a> {
    pub learner: Box<dyn Learner>,
    pub space: ActionSpace,
    /// The env of test episodes (its own, so training episodes survive an evaluation).
    pub eval: super::rewarded::RewardedEnv,
    pub metrics: Vec<(u64, &'a Component)>,
    /// Every how many steps the planner's graph is kept for drawing.
    pub snapshot_every: Option<u64>,
    /// `snapshot trajectories`: every how many steps, and how many test
    /// episodes, drawn from `rng_paths`.
    pub trajectories: Option<(u64, u64)>,
    pub planner: Option<Planner>,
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
    /// Whether the job was asked to stop ([`RunOptions::cancel`]).
    pub fn cancelled(&self) -> bool {
        self.opts.cancelled()
    }

    pub fn phase(&mut self, phase: &'static str) {
        self.out.phases.push((phase, self.step));
        self.sink.event(&self.id, &Event::Phase { phase, step: self.step });
    }
}

/// Run one job; the learner comes back too when it could be built.
pub(crate) fn run_job(spec: &Spec, job: &Job, opts: &RunOptions, sink: &dyn Sink) -> (JobOutput, Option<Trained>) {
    let mut out = JobOutput {
        experiment: job.experiment.clone(),
        env: job.env.clone(),
        agent: job.label.clone(),
        seed: job.seed,
        ..JobOutput::default()
    };
    let id = JobId {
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
    sink: &dyn Sink,
    out: &mut JobOutput,
    keep: &mut Option<Trained>,
) -> Result<(), JobFault> {
    let exp = &spec.experiments[&job.experiment];
    let agent = &spec.agents[&job.agent];
    let mut envs = Envs::new(spec, exp)?;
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
        if agent.freeze || t.planner.is_some() {
            t.learner.set_frozen(true);
        }
        if t.planner.is_some() {
            let mut scratch = envs.build(&exp.env)?;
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
