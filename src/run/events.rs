//! What a running job reports, and the sinks that listen.
//!
//! The runner emits [`Event`]s to one [`Sink`] it knows nothing about:
//! progress bars, CSV tables and checkpoints (the results layer) and the
//! live publisher are all sinks, combined with [`Fanout`].
//! Sinks are shared by the jobs running on every core, so they take `&self`
//! and must be cheap on [`Event::Step`], which comes once per env step.

use std::path::PathBuf;

use super::output::{EpisodeRow, GraphSnapshot, JobOutput};
use crate::diag::Diagnostic;
use crate::learn::learner::Learner;

/// Which job an event comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct JobId<'a> {
    pub agent: &'a str,
    pub seed: u64,
}

/// Something that happened in a job.
#[derive(Clone, Copy, Debug)]
pub enum Event<'a> {
    /// The job starts; it will take `budget` env steps.
    Start {
        budget: u64,
    },
    /// One env step was taken (pretraining, training and planning; not evaluation).
    Step {
        step: u64,
    },
    Episode(&'a EpisodeRow),
    /// A measurement: evaluation metrics and graph statistics.
    Metric {
        step: u64,
        metric: &'a str,
        value: f64,
    },
    /// A planner's graph changed.
    Graph {
        step: u64,
        nodes: usize,
        edges: usize,
        finite_edges: usize,
    },
    /// A test episode of a scheduled evaluation ended: `done` of `total`
    /// (`unit`: `goals` or `episodes`), so a long evaluation shows it moves.
    Evaluating {
        step: u64,
        metric: &'a str,
        done: u64,
        total: u64,
        unit: &'a str,
    },
    /// A phase (`pretrain`, `train`, `plan`) begins.
    Phase {
        phase: &'a str,
        step: u64,
    },
    /// Something the person running the job may want to know (for
    /// example a checkpoint saved from another configuration).
    Note(&'a str),
    /// The job is over, with its fault if it failed; `cancelled`: it was
    /// stopped ([`super::RunOptions::cancel`]) before its budget.
    End {
        steps: u64,
        error: Option<&'a str>,
        cancelled: bool,
    },
    /// After a job of a run ended (its [`Event::End`] told): every finished
    /// job's output so far, in job order. The runner sends these one at a
    /// time, so a sink can rewrite its files from them.
    Finished(&'a [&'a JobOutput]),
    /// Where the agent is, every [`Sink::state_every`] steps (none unless a sink asks).
    State(&'a State<'a>),
    /// A planner's whole graph and the current plan, when a sink wants
    /// graphs ([`Sink::wants_graphs`]): after it is first built, after every
    /// task that changed it or planned anew, and (`always: true`, a graph a
    /// sink must not thin away) at every evaluation and when planning ends.
    GraphState {
        graph: &'a GraphSnapshot,
        always: bool,
    },
}

/// The live state of a job at one step, in the env's own frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State<'a> {
    /// The env stepped (the pretraining env, or the experiment's).
    pub env: &'a str,
    pub step: u64,
    /// The episode under way (from 1).
    pub episode: u64,
    pub phase: &'a str,
    /// Steps into the episode.
    pub episode_step: u32,
    /// The achieved goal P(s) (the position in mazes and on roads).
    pub achieved: &'a [f64],
    pub goal: &'a [f64],
    /// The waypoint a planner pursues, if any.
    pub subgoal: Option<&'a [f32]>,
    /// The step's reward and the episode's return so far.
    pub reward: f64,
    pub episode_return: f64,
    /// What else the env shows now: a grid world's objects and agent, a
    /// robot's LiDAR scan, a road's lights and targets.
    pub scene: &'a crate::spec::Scene,
}

impl Event<'_> {
    /// The size of a planner's graph at `step`.
    pub fn graph(step: u64, g: &crate::plan::graph::ReachGraph) -> Event<'static> {
        Event::Graph {
            step,
            nodes: g.node_count(),
            edges: g.edge_count(),
            finite_edges: g.finite_edge_count(),
        }
    }
}

/// A job's final learner, offered to the sinks once it finished without a fault.
pub struct Ready<'a> {
    pub learner: &'a dyn Learner,
    /// A hash of the learner's configuration in the spec.
    pub spec_hash: &'a str,
    /// Env steps trained.
    pub steps: u64,
}

/// A listener to running jobs.
pub trait Sink: Sync {
    fn event(&self, job: &JobId<'_>, event: &Event<'_>);

    /// Every how many steps this sink wants [`Event::State`]; `None`: never.
    fn state_every(&self) -> Option<u64> {
        None
    }

    /// Whether this sink wants [`Event::GraphState`].
    fn wants_graphs(&self) -> bool {
        false
    }

    /// The job's learner is final: keep it if this sink keeps learners
    /// (checkpoints), and say where. A fault here fails the job.
    fn save(&self, _job: &JobId<'_>, _ready: &Ready<'_>) -> Result<Option<PathBuf>, Diagnostic> {
        Ok(None)
    }
}

/// Ignores everything.
pub struct Quiet;

impl Sink for Quiet {
    fn event(&self, _: &JobId<'_>, _: &Event<'_>) {}
}

/// Every event to each of several sinks.
pub struct Fanout<'a>(pub Vec<&'a dyn Sink>);

impl Sink for Fanout<'_> {
    fn event(&self, job: &JobId<'_>, event: &Event<'_>) {
        for s in &self.0 {
            s.event(job, event);
        }
    }

    fn state_every(&self) -> Option<u64> {
        self.0.iter().filter_map(|s| s.state_every()).min()
    }

    fn wants_graphs(&self) -> bool {
        self.0.iter().any(|s| s.wants_graphs())
    }

    /// Every sink saves; the first fault stops the others.
    fn save(&self, job: &JobId<'_>, ready: &Ready<'_>) -> Result<Option<PathBuf>, Diagnostic> {
        let mut saved = None;
        for s in &self.0 {
            if let Some(path) = s.save(job, ready)? {
                saved = Some(path);
            }
        }
        Ok(saved)
    }
}
