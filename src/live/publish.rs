//! The publisher: a [`Sink`] that puts a run's live state on zenoh.
//!
//! Jobs never wait for the network. A job thread turns an event into a JSON
//! payload and hands it to one publishing thread through a channel; state
//! messages are dropped while [`MAX_PENDING_STATE`] of them wait (the
//! network or a subscriber is slow), metrics, graphs and events always queue
//! and go out with `CongestionControl::Block`, on the publishing thread only.
//! That is as reliable as zenoh makes it: a subscriber that reads nothing for
//! zenoh's `wait_before_close` (5 s by default) is disconnected and loses
//! what was sent meanwhile. So every message carries a `seq` — its place in
//! its job's stream of reliable messages (a state message: how many came
//! before it) — and each job's latest state, whole graph (as last
//! published), metric history and `seq` are kept for the snapshot queryable:
//! a reader that sees a gap asks it and goes on from the snapshot's `seq`.
//! After `run_end` the queryable stays up for `--linger` seconds, so a reader
//! that was away still learns how the run ended.

use std::collections::{HashMap, VecDeque};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use zenoh::qos::{CongestionControl, Priority};
use zenoh::Wait;

use super::schema::{self, Graph, GraphEdge, GraphNode, Metric, RunEvent, RunSummary, Snapshot, State, World};
use super::{LiveError, ZenohOptions};
use crate::run::events::{Event, JobId, Sink};
use crate::run::GraphSnapshot;
use crate::spec::{self, Spec};
use crate::world::Frame;

/// State messages waiting to be sent at most; more are dropped.
pub const MAX_PENDING_STATE: usize = 64;
/// How long the publishing thread sleeps when it has sent all it had.
const TICK: Duration = Duration::from_millis(5);
/// A job's graph changes leave at most this often, besides the graphs of
/// evaluations and the last one (a message carries every change since the
/// one before it, so none is lost).
pub const GRAPH_GAP: Duration = Duration::from_millis(100);
/// Steps between state messages when the script gives no `every`.
pub const DEFAULT_STATE_EVERY: u64 = 100;
/// How long `finish` waits for queued messages to leave.
const DRAIN: Duration = Duration::from_secs(3);

/// What to publish, and where.
#[derive(Clone, Debug)]
pub struct PublishOptions {
    /// The key prefix, e.g. `reach/four_rooms`.
    pub prefix: String,
    /// Steps between state messages.
    pub state_every: u64,
    /// Steps between graph messages at least (a graph also goes out at every evaluation).
    pub graph_every: u64,
    /// How long the snapshot queryable stays up after the run's end.
    pub linger: Duration,
    pub zenoh: ZenohOptions,
}

impl PublishOptions {
    /// The experiment's `publish:` settings, or `prefix` from the command line.
    pub fn of(exp: &spec::Experiment, prefix: Option<&str>, zenoh: ZenohOptions) -> Option<PublishOptions> {
        let key = prefix
            .map(str::to_string)
            .or_else(|| exp.publish.as_ref().map(|p| p.key.clone()))?;
        let every = exp
            .publish
            .as_ref()
            .and_then(|p| p.every_steps)
            .unwrap_or(DEFAULT_STATE_EVERY);
        Some(PublishOptions {
            prefix: key.trim_end_matches('/').to_string(),
            state_every: every,
            graph_every: every.saturating_mul(10).max(1),
            linger: Duration::ZERO,
            zenoh,
        })
    }
}

/// One message for the publishing thread.
struct Out {
    key: String,
    payload: Vec<u8>,
    /// Metrics and events: block (on that thread) rather than drop.
    reliable: bool,
}

/// The live side of one job.
#[derive(Default, Clone)]
struct JobLive {
    budget: u64,
    step: u64,
    phase: Option<String>,
    done: bool,
    error: Option<String>,
    state: Option<State>,
    graph: Option<Arc<GraphTrack>>,
    metrics: VecDeque<Metric>,
    last_return: Option<f64>,
    /// Reliable messages of the job published so far (the next one's `seq`).
    seq: u64,
}

/// The graph as subscribers have it after message `seq` (nodes and edges
/// indexed by id; those left out by the bound are not here yet).
struct GraphTrack {
    /// When it went out.
    sent: Instant,
    seq: u64,
    step: u64,
    /// The planner's graph's size then (it may hold more than was sent).
    node_count: usize,
    edge_count: usize,
    nodes: Vec<GraphNode>,
    edges: Vec<GraphEdge>,
    plan: Vec<usize>,
}

struct Shared {
    prefix: String,
    experiment: String,
    run: RunSummary,
    /// Maze envs of the spec: the frame their goals are in, and the maze's size.
    frames: HashMap<String, (Frame, f64, f64)>,
    state_every: u64,
    graph_every: u64,
    jobs: Mutex<HashMap<(String, u64), JobLive>>,
    pending_state: AtomicUsize,
    /// Run events published so far (`run_start` is 0, `run_end` 1).
    run_seq: AtomicU64,
    /// `run_end` was published.
    ended: AtomicBool,
}

/// Publishes one experiment's run; give it to `results::run_with` (or `run::run_with`) as the sink.
pub struct Publisher {
    shared: Arc<Shared>,
    tx: Mutex<Option<Sender<Out>>>,
    finished: Mutex<Receiver<()>>,
    linger: Duration,
}

impl Publisher {
    /// Open zenoh, declare the snapshot queryable and announce the run.
    pub fn start(spec: &Spec, id: &str, seeds: &[u64], options: &PublishOptions) -> Result<Publisher, LiveError> {
        super::check_prefix(&options.prefix)?;
        let exp = spec
            .experiments
            .get(id)
            .ok_or_else(|| LiveError(format!("the spec has no experiment `{id}`")))?;
        let session = super::open(&options.zenoh)?;
        let frames = spec
            .envs
            .keys()
            .filter_map(|env| {
                let (m, f) = crate::build::maze_of(spec, env)?;
                Some((env.clone(), (f, m.width as f64, m.height as f64)))
            })
            .collect();
        // a sweep's jobs publish under their series' names, so those are announced
        let agents = crate::run::series_labels(exp);
        let shared = Arc::new(Shared {
            prefix: options.prefix.clone(),
            experiment: id.to_string(),
            run: RunSummary {
                experiment: id.to_string(),
                env: exp.env.clone(),
                env_kind: spec.envs.get(&exp.env).map(|e| e.kind.name.clone()).unwrap_or_default(),
                agents,
                seeds: seeds.to_vec(),
                budget: exp.budget_steps,
                state_every: options.state_every,
                world: world(spec, &exp.env),
            },
            frames,
            state_every: options.state_every.max(1),
            graph_every: options.graph_every.max(1),
            jobs: Mutex::new(HashMap::new()),
            pending_state: AtomicUsize::new(0),
            run_seq: AtomicU64::new(0),
            ended: AtomicBool::new(false),
        });
        let queryable = {
            let shared = shared.clone();
            session
                .declare_queryable(format!("{}/*/*/snapshot", shared.prefix))
                .callback(move |query| answer(&shared, &query))
                .wait()
                .map_err(|e| {
                    LiveError(format!(
                        "zenoh: cannot declare the snapshot queryable: {}",
                        super::clean(e)
                    ))
                })?
        };
        let (tx, rx) = mpsc::channel::<Out>();
        let (done_tx, finished) = mpsc::channel();
        let worker = shared.clone();
        let linger = options.linger;
        std::thread::Builder::new()
            .name("reach-publish".into())
            .spawn(move || {
                // what is queued goes out together, then the thread sleeps a
                // tick: a job's send then never wakes it, and zenoh batches
                // the puts (a wake-up a message cost a run with a subscriber
                // a sixth of its CPU time at `every 10 steps`)
                let mut next = rx.recv().ok();
                while let Some(out) = next.take() {
                    let put = session
                        .put(&out.key, out.payload)
                        .congestion_control(if out.reliable {
                            CongestionControl::Block
                        } else {
                            CongestionControl::Drop
                        })
                        .priority(if out.reliable {
                            Priority::Data
                        } else {
                            Priority::DataLow
                        })
                        .wait();
                    if !out.reliable {
                        worker.pending_state.fetch_sub(1, Ordering::Relaxed);
                    }
                    // a put only fails on a closed session or a bad key; neither stops the run
                    drop(put);
                    next = match rx.try_recv() {
                        Ok(out) => Some(out),
                        Err(mpsc::TryRecvError::Empty) => {
                            std::thread::sleep(TICK);
                            rx.recv().ok()
                        }
                        Err(mpsc::TryRecvError::Disconnected) => None,
                    };
                }
                // the channel closed after `run_end`: late readers may still ask
                std::thread::sleep(linger);
                drop(queryable);
                let _ = session.close().wait();
                let _ = done_tx.send(());
            })
            .map_err(|e| LiveError(format!("cannot start the publishing thread: {e}")))?;
        let publisher = Publisher {
            shared,
            tx: Mutex::new(Some(tx)),
            finished: Mutex::new(finished),
            linger,
        };
        publisher.run_event("run_start");
        Ok(publisher)
    }

    /// Announce the end of the run, let queued messages leave (waiting at
    /// most a few seconds: a vanished network must not hold the run), and
    /// keep answering snapshot queries for the linger time.
    pub fn finish(self) {
        self.shared.ended.store(true, Ordering::SeqCst);
        self.run_event("run_end");
        if let Ok(mut tx) = self.tx.lock() {
            tx.take();
        }
        if let Ok(finished) = self.finished.lock() {
            let _ = finished.recv_timeout(DRAIN + self.linger);
        }
    }

    fn send(&self, key: String, payload: Vec<u8>, reliable: bool) {
        if !reliable {
            if self.shared.pending_state.load(Ordering::Relaxed) >= MAX_PENDING_STATE {
                return;
            }
            self.shared.pending_state.fetch_add(1, Ordering::Relaxed);
        }
        let sent = self
            .tx
            .lock()
            .ok()
            .and_then(|tx| tx.as_ref().map(|tx| tx.send(Out { key, payload, reliable }).is_ok()));
        if !reliable && sent != Some(true) {
            self.shared.pending_state.fetch_sub(1, Ordering::Relaxed);
        }
    }

    fn key(&self, job: &JobId<'_>, leaf: &str) -> String {
        format!(
            "{}/{}/{}/{leaf}",
            self.shared.prefix,
            schema::key_chunk(job.agent),
            job.seed
        )
    }

    fn run_event(&self, event: &str) {
        let e = RunEvent {
            schema: schema::SCHEMA.into(),
            kind: "event".into(),
            experiment: self.shared.experiment.clone(),
            event: event.into(),
            agent: None,
            seed: None,
            step: None,
            phase: None,
            budget: None,
            error: None,
            run: (event == "run_start").then(|| self.shared.run.clone()),
            seq: self.shared.run_seq.fetch_add(1, Ordering::SeqCst),
        };
        if let Ok(payload) = serde_json::to_vec(&e) {
            self.send(format!("{}/run/events", self.shared.prefix), payload, true);
        }
    }

    /// Publish a job event, after `live` updated what the snapshot holds
    /// (both under the job's lock, so a snapshot and the stream agree on `seq`).
    fn job_event(
        &self,
        job: &JobId<'_>,
        event: &str,
        step: u64,
        f: impl FnOnce(&mut RunEvent),
        live: impl FnOnce(&mut JobLive),
    ) {
        let mut e = RunEvent {
            schema: schema::SCHEMA.into(),
            kind: "event".into(),
            experiment: self.shared.experiment.clone(),
            event: event.into(),
            agent: Some(job.agent.to_string()),
            seed: Some(job.seed),
            step: Some(step),
            phase: None,
            budget: None,
            error: None,
            run: None,
            seq: 0,
        };
        f(&mut e);
        let payload = self.with_job(job, |j| {
            live(j);
            e.seq = j.seq;
            let payload = serde_json::to_vec(&e).ok()?;
            j.seq += 1;
            Some(payload)
        });
        if let Some(Some(payload)) = payload {
            self.send(self.key(job, "events"), payload, true);
        }
    }

    fn with_job<R>(&self, job: &JobId<'_>, f: impl FnOnce(&mut JobLive) -> R) -> Option<R> {
        let mut jobs = self.shared.jobs.lock().ok()?;
        Some(f(jobs.entry((job.agent.to_string(), job.seed)).or_default()))
    }

    /// A point in env `env`'s frame → map coordinates of that env's maze (finite).
    fn to_map(&self, env: &str, p: &[f64]) -> Vec<f64> {
        match (self.shared.frames.get(env), p) {
            (Some(&(frame, w, h)), [x, y]) => {
                let m = frame.from_frame(nalgebra::Point2::new(*x, *y), w, h);
                vec![finite(m.x), finite(m.y)]
            }
            _ => p.iter().map(|&x| finite(x)).collect(),
        }
    }

    fn state(&self, job: &JobId<'_>, s: &crate::run::events::State<'_>) {
        let msg = State {
            schema: schema::SCHEMA.into(),
            kind: "state".into(),
            experiment: self.shared.experiment.clone(),
            agent: job.agent.to_string(),
            seed: job.seed,
            step: s.step,
            episode: s.episode,
            phase: s.phase.to_string(),
            episode_step: s.episode_step,
            env: s.env.to_string(),
            position: self.to_map(s.env, s.achieved),
            goal: self.to_map(s.env, s.goal),
            subgoal: s
                .subgoal
                .map(|g| self.to_map(s.env, &g.iter().map(|&x| x as f64).collect::<Vec<_>>())),
            reward: finite(s.reward),
            episode_return: finite(s.episode_return),
            last_return: None,
            seq: 0,
            grid: s.scene.grid.as_ref().map(|g| Box::new(schema::Grid::from(g))),
            lidar: s.scene.lidar.as_ref().map(schema::Lidar::from),
            road: s.scene.road.as_ref().map(schema::Road::from),
        };
        let payload = self.with_job(job, |j| {
            let msg = State {
                last_return: j.last_return,
                seq: j.seq,
                ..msg
            };
            let payload = serde_json::to_vec(&msg).ok();
            j.step = s.step;
            j.state = Some(msg);
            payload
        });
        if let Some(Some(payload)) = payload {
            self.send(self.key(job, "state"), payload, false);
        }
    }

    fn graph(&self, job: &JobId<'_>, graph: &GraphSnapshot, always: bool) {
        let (step, plan) = (graph.step, &graph.plan);
        // under the lock only the cheap part: is a message due, and what was sent before
        let every = self.shared.graph_every;
        let Some(Some(prev)) = self.with_job(job, |j| match &j.graph {
            None => Some(None),
            Some(t) if always || (step >= t.step.saturating_add(every) && t.sent.elapsed() >= GRAPH_GAP) => {
                Some(Some(t.clone()))
            }
            Some(_) => None,
        }) else {
            return;
        };
        let nodes = graph
            .nodes
            .iter()
            .zip(&graph.visits)
            .enumerate()
            .map(|(id, (goal, &visits))| GraphNode {
                id,
                position: self.to_map(
                    self.shared.run.env.as_str(),
                    &goal.iter().map(|&x| x as f64).collect::<Vec<_>>(),
                ),
                visits,
            });
        let edges = graph.edges.iter().enumerate().map(|(id, &(from, to, cost))| GraphEdge {
            id,
            from,
            to,
            weight: cost.is_finite().then_some(cost),
            finite: cost.is_finite(),
            pruned: !cost.is_finite(),
        });
        // what changed since the last message (everything, the first time), in id order
        let (mut sent_nodes, mut sent_edges): (Vec<GraphNode>, Vec<GraphEdge>) = match &prev {
            None => (nodes.collect(), edges.collect()),
            Some(t) => (
                nodes.filter(|n| t.nodes.get(n.id) != Some(n)).collect(),
                edges.filter(|e| t.edges.get(e.id) != Some(e)).collect(),
            ),
        };
        let truncated = sent_nodes.len() > schema::MAX_GRAPH_NODES || sent_edges.len() > schema::MAX_GRAPH_EDGES;
        sent_nodes.truncate(schema::MAX_GRAPH_NODES);
        sent_edges.truncate(schema::MAX_GRAPH_EDGES);
        // the graph as readers now have it: what they had, with what is sent
        // (left-out items stay unsent, so a later message carries them)
        let (mut seen_nodes, mut seen_edges) = match &prev {
            None => (Vec::new(), Vec::new()),
            Some(t) => (t.nodes.clone(), t.edges.clone()),
        };
        for n in &sent_nodes {
            match seen_nodes.get_mut(n.id) {
                Some(old) => *old = n.clone(),
                None => seen_nodes.push(n.clone()),
            }
        }
        for e in &sent_edges {
            match seen_edges.get_mut(e.id) {
                Some(old) => *old = e.clone(),
                None => seen_edges.push(e.clone()),
            }
        }
        let mut msg = Graph {
            schema: schema::SCHEMA.into(),
            kind: "graph".into(),
            experiment: self.shared.experiment.clone(),
            agent: job.agent.to_string(),
            seed: job.seed,
            step,
            seq: 0,
            base: prev.as_ref().map(|t| t.seq),
            full: prev.is_none(),
            node_count: graph.nodes.len(),
            edge_count: graph.edges.len(),
            nodes: sent_nodes,
            edges: sent_edges,
            plan: plan.to_vec(),
            truncated,
        };
        let (node_count, edge_count) = (graph.nodes.len(), graph.edges.len());
        let payload = self.with_job(job, |j| {
            msg.seq = j.seq;
            let payload = serde_json::to_vec(&msg).ok()?;
            j.seq += 1;
            j.graph = Some(Arc::new(GraphTrack {
                sent: Instant::now(),
                seq: msg.seq,
                step,
                node_count,
                edge_count,
                nodes: seen_nodes,
                edges: seen_edges,
                plan: plan.to_vec(),
            }));
            Some(payload)
        });
        if let Some(Some(payload)) = payload {
            self.send(self.key(job, "graph"), payload, true);
        }
    }
}

impl Sink for Publisher {
    fn event(&self, job: &JobId<'_>, event: &Event<'_>) {
        match event {
            Event::Step { .. }
            | Event::Graph { .. }
            | Event::Note(_)
            | Event::Finished(_)
            | Event::Evaluating { .. } => {}
            Event::Episode(row) => {
                self.with_job(job, |j| j.last_return = Some(finite(row.reward)));
            }
            Event::State(s) => self.state(job, s),
            Event::GraphState { graph, always } => self.graph(job, graph, *always),
            Event::Start { budget } => {
                self.job_event(
                    job,
                    "job_start",
                    0,
                    |e| {
                        e.budget = Some(*budget);
                        e.run = Some(self.shared.run.clone());
                    },
                    |j| j.budget = *budget,
                );
            }
            Event::Phase { phase, step } => {
                self.job_event(
                    job,
                    "phase",
                    *step,
                    |e| e.phase = Some(phase.to_string()),
                    |j| {
                        j.phase = Some(phase.to_string());
                        j.step = *step;
                    },
                );
            }
            Event::Metric { step, metric, value } => {
                let mut m = Metric {
                    schema: schema::SCHEMA.into(),
                    kind: "metric".into(),
                    experiment: self.shared.experiment.clone(),
                    agent: job.agent.to_string(),
                    seed: job.seed,
                    step: *step,
                    metric: metric.to_string(),
                    // NaN as null; infinities as the largest finite numbers
                    value: (!value.is_nan()).then(|| finite(*value)),
                    seq: 0,
                };
                let payload = self.with_job(job, |j| {
                    m.seq = j.seq;
                    let payload = serde_json::to_vec(&m).ok()?;
                    j.seq += 1;
                    if j.metrics.len() == schema::METRIC_HISTORY {
                        j.metrics.pop_front();
                    }
                    j.metrics.push_back(m);
                    Some(payload)
                });
                if let Some(Some(payload)) = payload {
                    self.send(self.key(job, "metrics"), payload, true);
                }
            }
            Event::End { steps, error, .. } => {
                self.job_event(
                    job,
                    "job_end",
                    *steps,
                    |e| e.error = error.map(str::to_string),
                    |j| {
                        j.step = *steps;
                        j.done = true;
                        j.error = error.map(str::to_string);
                    },
                );
            }
        }
    }

    fn state_every(&self) -> Option<u64> {
        Some(self.shared.state_every)
    }

    fn wants_graphs(&self) -> bool {
        true
    }
}

/// JSON has no infinities: a non-finite number goes out as the largest finite one of its sign.
fn finite(x: f64) -> f64 {
    if x.is_nan() {
        0.0
    } else {
        x.clamp(f64::MIN, f64::MAX)
    }
}

/// Answer a snapshot query: one reply per job whose key the query matches.
/// The payloads are built under the lock and sent after it is released, so
/// a slow network never holds up a job.
fn answer(shared: &Shared, query: &zenoh::query::Query) {
    let replies = snapshots(shared, query);
    for (key, payload) in replies {
        let _ = query.reply(key, payload).wait();
    }
}

fn snapshots(shared: &Shared, query: &zenoh::query::Query) -> Vec<(zenoh::key_expr::KeyExpr<'static>, Vec<u8>)> {
    // under the lock: a copy of each job's fields (the graph is a shared
    // handle); JSON after
    let taken: Vec<(zenoh::key_expr::KeyExpr<'static>, String, u64, JobLive)> = {
        let Ok(jobs) = shared.jobs.lock() else {
            return Vec::new();
        };
        let mut keys: Vec<&(String, u64)> = jobs.keys().collect();
        keys.sort();
        keys.into_iter()
            .filter_map(|k| {
                let key = format!("{}/{}/{}/snapshot", shared.prefix, schema::key_chunk(&k.0), k.1);
                let ke = zenoh::key_expr::KeyExpr::try_from(key).ok()?;
                query
                    .key_expr()
                    .intersects(&ke)
                    .then(|| (ke, k.0.clone(), k.1, jobs[k].clone()))
            })
            .collect()
    };
    taken
        .into_iter()
        .filter_map(|(key, agent, seed, job)| {
            let graph = job.graph.as_ref().map(|g| Graph {
                schema: schema::SCHEMA.into(),
                kind: "graph".into(),
                experiment: shared.experiment.clone(),
                agent: agent.clone(),
                seed,
                step: g.step,
                seq: g.seq,
                base: None,
                full: true,
                node_count: g.node_count,
                edge_count: g.edge_count,
                truncated: g.nodes.len() < g.node_count || g.edges.len() < g.edge_count,
                nodes: g.nodes.clone(),
                edges: g.edges.clone(),
                plan: g.plan.clone(),
            });
            let snap = Snapshot {
                schema: schema::SCHEMA.into(),
                kind: "snapshot".into(),
                experiment: shared.experiment.clone(),
                agent,
                seed,
                run: shared.run.clone(),
                budget: job.budget,
                step: job.step,
                phase: job.phase,
                done: job.done,
                error: job.error,
                state: job.state,
                graph,
                metrics: job.metrics.into(),
                seq: job.seq,
                run_ended: shared.ended.load(Ordering::SeqCst),
            };
            Some((key, serde_json::to_vec(&snap).ok()?))
        })
        .collect()
}

/// The static world of env `env`, for drawing.
fn world(spec: &Spec, env: &str) -> Option<World> {
    if let Some((maze, _)) = crate::build::maze_of(spec, env) {
        return Some(World::of_maze(&maze));
    }
    if let Some(arena) = crate::build::arena_of(spec, env) {
        let (mut boxes, mut segments, mut cylinders) = (Vec::new(), Vec::new(), Vec::new());
        for o in &arena.obstacles {
            match o {
                spec::Obstacle::Box { centre, size } => boxes.push([centre.x, centre.y, size.x, size.y]),
                spec::Obstacle::Wall(w) => segments.push([w.from.x, w.from.y, w.to.x, w.to.y]),
                spec::Obstacle::Cylinder { centre, radius } | spec::Obstacle::Moving { centre, radius, .. } => {
                    cylinders.push([centre.x, centre.y, *radius])
                }
            }
        }
        return Some(World::Arena {
            size: [arena.width, arena.height],
            boxes,
            segments,
            cylinders,
        });
    }
    let road = crate::build::road_of(spec, env)?;
    Some(World::Roads {
        names: road.nodes.iter().map(|n| n.name.clone()).collect(),
        positions: road.nodes.iter().map(|n| [n.position.x, n.position.y]).collect(),
        roads: road.edges.iter().map(|&(a, b)| [a, b]).collect(),
    })
}

/// An agent's name in results (as `run` labels it).
#[cfg(test)]
mod tests {
    use super::*;
    use crate::check::{check_source, MemoryLoader};

    #[test]
    fn an_arena_world_carries_its_obstacles_in_metres() {
        let script = "arena room {\n  size: (4.0, 2.0)\n  box (2.0, 1.0) size (0.4, 0.6)\n  \
                      wall (3.0, 0.0) -> (3.0, 1.0)\n  cylinder (1.0, 1.5) radius 0.2\n}\n\
                      env robot = lidar_nav(room)\n";
        let checked = check_source("a.reach", script, &MemoryLoader::default());
        let spec = checked.spec.expect("the script checks");
        let world = world(&spec, "robot").expect("an arena world");
        assert_eq!(
            world,
            World::Arena {
                size: [4.0, 2.0],
                boxes: vec![[2.0, 1.0, 0.4, 0.6]],
                segments: vec![[3.0, 0.0, 3.0, 1.0]],
                cylinders: vec![[1.0, 1.5, 0.2]],
            }
        );
        assert!(!world.y_down());
        let json = serde_json::to_value(&world).expect("serialises");
        assert_eq!(json["kind"], "arena");
    }

    #[test]
    fn a_sweep_announces_its_series() {
        let script = "env field = playground(6, 6) { motion: grid  max_steps: 20 }\n\
                      agent dqn { policy: dqn(batch: 8) }\n\
                      agent coin { policy: random }\n\
                      experiment e { env: field  agents: [dqn, coin]  seeds: 0..1  budget: 100 steps\n\
                      sweep { dqn.policy.lr: [1e-3, 3e-3]  field.max_steps: [10, 20] } }\n";
        let checked = check_source("a.reach", script, &MemoryLoader::default());
        let spec = checked.spec.expect("the script checks");
        let series = crate::run::series_labels(&spec.experiments["e"]);
        assert_eq!(series.len(), 6, "{series:?}");
        assert_eq!(series[0], "dqn[policy.lr=0.001,field.max_steps=10]");
        assert!(series.iter().any(|s| s == "coin[field.max_steps=20]"), "{series:?}");
        let plan = crate::run::Plan::new(&spec, "e", &crate::run::RunOptions::new(".")).expect("a plan");
        let jobs: Vec<String> = plan.jobs().iter().map(|j| j.series.clone()).collect();
        assert_eq!(jobs, series, "the summary names what the jobs publish under");
    }
}
