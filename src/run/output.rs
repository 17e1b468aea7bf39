//! What a job produces, as plain data: evaluation and episode rows, graph
//! snapshots, test trajectories, a road env's test route. Sinks and the caller of
//! [`super::run`] read these; nothing here knows how they are drawn or
//! written.

use crate::learn::learner::Learner;
use crate::plan::graph::ReachGraph;
use crate::plan::Planner;

/// One evaluation result.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EvalRow {
    /// Environment steps taken when it was measured (pretraining included).
    pub step: u64,
    pub metric: String,
    pub value: f64,
    /// The env it was measured in, for `evaluate … in ENV` (`None`: the
    /// experiment's own env; left out of job records then).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub env: Option<String>,
}

/// Why an episode ended: the `end` column of `episodes.csv`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum EpisodeEnd {
    /// It ended on a step that reached the env's goal (a `reach` event
    /// with an `end` rule, or the env's own end: a road's last target).
    Goal,
    /// The env's `max_steps` truncated it (whatever rule fired on `timeout`).
    Timeout,
    /// An `end` rule on another event (a collision, a red light, a
    /// probabilistic end).
    Event,
    /// A planner task that the planner ended: RGL's exploration done, or a
    /// subgoal (or the goal) not reached in `reach_steps`, no replan left.
    Planner,
    /// The experiment's step budget ran out inside it.
    Budget,
    /// The run was cancelled inside it (Ctrl-C, SIGTERM).
    Cancelled,
}

impl EpisodeEnd {
    /// How `episodes.csv` writes it.
    pub fn name(self) -> &'static str {
        match self {
            EpisodeEnd::Goal => "goal",
            EpisodeEnd::Timeout => "timeout",
            EpisodeEnd::Event => "event",
            EpisodeEnd::Planner => "planner",
            EpisodeEnd::Budget => "budget",
            EpisodeEnd::Cancelled => "cancelled",
        }
    }

    /// The phases a job goes through, as [`EpisodeRow::phase`] and
    /// [`JobOutput::phases`] name them.
    pub const PHASES: [&'static str; 3] = ["pretrain", "train", "plan"];

    /// Every cause, in the order of [`EpisodeEnd::name`]'s table.
    pub const ALL: [EpisodeEnd; 6] = [
        EpisodeEnd::Goal,
        EpisodeEnd::Timeout,
        EpisodeEnd::Event,
        EpisodeEnd::Planner,
        EpisodeEnd::Budget,
        EpisodeEnd::Cancelled,
    ];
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
    pub end: EpisodeEnd,
}

/// A planner's graph at one step, in the env's goal coordinates.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GraphSnapshot {
    pub step: u64,
    /// Node goals, by node index.
    pub nodes: Vec<Vec<f32>>,
    /// Per node: the times it was selected for exploration.
    pub visits: Vec<u32>,
    /// (from, to, cost) by edge index; cost +∞ for pruned edges.
    pub edges: Vec<(usize, usize, f64)>,
    /// Node indices of the training task's plan at that moment.
    pub plan: Vec<usize>,
}

impl GraphSnapshot {
    /// `graph` and `plan` at `step`, copied out.
    pub fn of(step: u64, graph: &ReachGraph, plan: &[usize]) -> GraphSnapshot {
        GraphSnapshot {
            step,
            nodes: graph.nodes().map(|(_, n)| n.goal.clone()).collect(),
            visits: graph.nodes().map(|(_, n)| n.explored).collect(),
            edges: graph.edges().map(|(a, b, c)| (a.index(), b.index(), c)).collect(),
            plan: plan.to_vec(),
        }
    }

    /// Edges that have not been pruned.
    pub fn finite_edge_count(&self) -> usize {
        self.edges.iter().filter(|e| e.2.is_finite()).count()
    }
}

/// Road envs: one test episode over the network, in road coordinates.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Route {
    /// Node positions (x right, y down), names and directed edges.
    pub positions: Vec<(f64, f64)>,
    pub names: Vec<String>,
    pub edges: Vec<(usize, usize)>,
    /// Per node at the start: `None` no light, `Some(true)` red, `Some(false)` green.
    pub lights: Vec<Option<bool>>,
    /// The targets to visit at the start.
    pub targets: Vec<usize>,
    /// The nodes visited, from the start.
    pub route: Vec<usize>,
    /// The courier's visiting order at the start (empty without one).
    pub order: Vec<usize>,
    /// The step of the evaluation it was taken at.
    pub step: u64,
    /// The test episodes of that evaluation it was picked from: the one
    /// that collected the most targets (the first of those).
    pub tried: u64,
    /// Targets still to visit when it ended.
    pub left: usize,
    /// The episode's return.
    pub episode_return: f64,
}

/// `snapshot trajectories`: test episodes at one step, in the env's goal
/// coordinates (a maze env's frame, an arena's metres).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrajectorySnapshot {
    pub step: u64,
    pub episodes: Vec<TestPath>,
}

/// One test episode's path: P(s) at its start and after every step.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TestPath {
    pub points: Vec<(f64, f64)>,
    /// The goal it was given.
    pub goal: (f64, f64),
    pub reached: bool,
    /// `lidar_nav`: the robot's heading at each point (empty elsewhere).
    #[serde(default)]
    pub headings: Vec<f64>,
}

/// Everything a job produced, also when it failed part-way.
#[derive(Clone, Debug, Default)]
pub struct JobOutput {
    pub experiment: String,
    pub env: String,
    pub agent: String,
    pub seed: u64,
    /// The job's stable id ([`super::job_id`]).
    pub id: String,
    /// The agent's label with its sweep point: one series in the plots.
    pub series: String,
    /// Per axis of the experiment's sweep: its name and this job's value as
    /// the tables write it (`None`: the axis does not touch the job).
    pub sweep: Vec<(String, Option<String>)>,
    pub evals: Vec<EvalRow>,
    pub episodes: Vec<EpisodeRow>,
    /// Steps at which a phase began (`pretrain`, `train`, `plan`).
    pub phases: Vec<(&'static str, u64)>,
    pub snapshots: Vec<GraphSnapshot>,
    /// `snapshot trajectories`, one per period.
    pub trajectories: Vec<TrajectorySnapshot>,
    /// Road envs: of the last evaluation's test episodes, the first that
    /// collected the most targets.
    pub route: Option<Route>,
    pub steps: u64,
    pub updates: u64,
    /// Where a sink saved the learner ([`super::Sink::save`]).
    pub checkpoint: Option<std::path::PathBuf>,
    pub error: Option<crate::diag::Diagnostic>,
    /// The job was cancelled ([`super::RunOptions::cancel`]) after `steps` steps.
    pub cancelled: bool,
    /// What the job noticed that makes its results suspect, though it ran
    /// (a policy frozen untrained, a graph that does not grow).
    pub warnings: Vec<crate::diag::Diagnostic>,
}

impl JobOutput {
    /// The job's series: its label with its sweep point (the agent's label
    /// for a job built without one).
    pub fn name(&self) -> &str {
        if self.series.is_empty() {
            &self.agent
        } else {
            &self.series
        }
    }
}

/// What a job trained: its learner and, for an agent with a `planner:`,
/// the planner with its graph.
pub struct Trained {
    pub learner: Box<dyn Learner>,
    pub planner: Option<Planner>,
}
