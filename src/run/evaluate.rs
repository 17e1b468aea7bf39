//! Evaluations: the scheduled metrics, measured in greedy test episodes of
//! the job's own evaluation env, a planner's graph statistics and
//! snapshots, test trajectories, and a road env's test route.

use super::courier::Courier;
use super::events::Event;
use super::job::{to_f32, JobState};
use super::output::{EvalRow, GraphSnapshot, Route, TestPath, TrajectorySnapshot};
use crate::learn::learner::ActionBuf;
use crate::spec::Component;

impl JobState<'_> {
    /// The evaluations due after an env step (and, at step 0, those counted
    /// in episodes too), the graph's size and snapshots.
    pub(super) fn evaluate_due(&mut self) -> Result<(), String> {
        let mut evaluated = false;
        for k in 0..self.metrics.len() {
            let s = &self.metrics[k];
            let due = if s.episodes {
                self.step == 0
            } else {
                self.step % s.every == 0
            };
            if due {
                self.measure(k)?;
                evaluated = true;
            }
        }
        if let Some(p) = &self.planner {
            let g = p.graph();
            let counts = [g.node_count(), g.edge_count(), g.finite_edge_count()];
            if evaluated {
                for (name, n) in super::GRAPH_METRICS.into_iter().zip(counts) {
                    self.record(name, n as f64, None);
                }
                self.graph_state(true);
            }
        }
        if let Some(p) = &self.planner {
            // an empty graph (before planning) is not worth a picture
            if self.snapshot_every.is_some_and(|every| self.step % every == 0) && p.graph().node_count() > 0 {
                let snapshot = GraphSnapshot::of(self.step, p.graph(), &self.plan);
                self.out.snapshots.push(snapshot);
            }
        }
        if let Some((every, episodes)) = self.trajectories {
            if self.step % every == 0 {
                let snapshot = self.trajectory_snapshot(episodes)?;
                self.out.trajectories.push(snapshot);
            }
        }
        Ok(())
    }

    /// The evaluations counted in episodes that are due after a training
    /// episode.
    pub(super) fn evaluate_episodes_due(&mut self) -> Result<(), String> {
        for k in 0..self.metrics.len() {
            let s = &self.metrics[k];
            if s.episodes && self.episode % s.every == 0 {
                self.measure(k)?;
            }
        }
        Ok(())
    }

    /// Scheduled evaluation `k`: in the job's eval env, or in each of its
    /// `in` envs in turn (swapped in for the eval env and back).
    fn measure(&mut self, k: usize) -> Result<(), String> {
        let metric = self.metrics[k].metric;
        if self.metrics[k].envs.is_empty() {
            let value = self.evaluate(metric)?;
            self.record(&metric.name, value, None);
            return Ok(());
        }
        for i in 0..self.metrics[k].envs.len() {
            let e = self.metrics[k].envs[i];
            std::mem::swap(&mut self.eval, &mut self.eval_in[e].1);
            let value = self.evaluate(metric);
            std::mem::swap(&mut self.eval, &mut self.eval_in[e].1);
            let env = self.eval_in[e].0.clone();
            self.record(&metric.name, value?, Some(env));
        }
        Ok(())
    }

    /// `episodes` greedy test episodes with their paths, drawn from the
    /// trajectories' own stream: the evaluation stream is swapped out for
    /// them and back, so no metric or training step sees a difference.
    fn trajectory_snapshot(&mut self, episodes: u64) -> Result<TrajectorySnapshot, String> {
        std::mem::swap(&mut self.rng_eval, &mut self.rng_paths);
        let mut rewards = Vec::new();
        let mut paths = Vec::new();
        let mut result = Ok(());
        for _ in 0..episodes {
            let mut path = TestPath::default();
            match self.test_episode(&mut rewards, false, Some(&mut path)) {
                Ok(reached) => {
                    path.reached = reached;
                    paths.push(path);
                }
                Err(e) => {
                    result = Err(e);
                    break;
                }
            }
        }
        std::mem::swap(&mut self.rng_eval, &mut self.rng_paths);
        result.map(|()| TrajectorySnapshot {
            step: self.step,
            episodes: paths,
        })
    }

    fn record(&mut self, metric: &str, value: f64, env: Option<String>) {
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
            env,
        });
    }

    /// One greedy episode in the evaluation env: whether the goal was
    /// reached; `rewards` receives the step rewards. `first` marks an
    /// evaluation's first episode: on road envs, every episode's route is
    /// kept while it collected more targets than the evaluation's earlier
    /// ones. `path` receives P(s) after the reset and every step, and the goal.
    fn test_episode(
        &mut self,
        rewards: &mut Vec<f64>,
        first: bool,
        mut path: Option<&mut TestPath>,
    ) -> Result<bool, String> {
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
        // trajectories keep no route
        let mut route = match stage.env.as_road_mut() {
            Some(road) if path.is_none() => Some(route_start(road, self.eval_courier.as_ref().map(Courier::order))),
            _ => None,
        };
        stage.read_signals();
        stage.rewards.begin_episode(&stage.signals);
        stage.env.goal(&mut goal);
        to_f32(&goal, &mut goal32);
        let mut at = vec![0.0; goal.len()];
        let xy = |v: &[f64]| (v.first().copied().unwrap_or(0.0), v.get(1).copied().unwrap_or(0.0));
        if let Some(path) = path.as_deref_mut() {
            stage.env.achieved(&mut at);
            path.points.clear();
            path.points.push(xy(&at));
            path.goal = xy(&goal);
            path.headings.clear();
            path.headings.extend(stage.env.as_lidar().map(|l| l.pose().2));
        }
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
            if let Some(path) = path.as_deref_mut() {
                stage.env.achieved(&mut at);
                path.points.push(xy(&at));
                path.headings.extend(stage.env.as_lidar().map(|l| l.pose().2));
            }
            if let (Some(route), Some(road)) = (route.as_mut(), stage.env.as_road_mut()) {
                route.route.push(road.node());
            }
            let over = match task {
                Some(_) => reached,
                None => out.truncated,
            };
            if o.end || over {
                if let Some(mut route) = route {
                    route.left = stage.env.as_road_mut().map_or(0, |r| r.remaining_count());
                    route.step = self.step;
                    route.episode_return = rewards.iter().sum::<f64>();
                    let collected = |r: &Route| r.targets.len().saturating_sub(r.left);
                    match self.out.route.as_mut() {
                        // a later episode of the same evaluation wins only by collecting more
                        Some(kept) if !first && kept.step == self.step => {
                            route.tried = kept.tried + 1;
                            if collected(&route) > collected(kept) {
                                *kept = route;
                            } else {
                                kept.tried = route.tried;
                            }
                        }
                        _ => {
                            route.tried = 1;
                            self.out.route = Some(route);
                        }
                    }
                }
                return Ok(reached);
            }
        }
    }

    fn evaluate(&mut self, metric: &Component) -> Result<f64, String> {
        let descriptor = crate::registry::Registry::get()
            .metric(&metric.name)
            .ok_or_else(|| format!("metric `{}` cannot be measured by this version of reach", metric.name))?;
        let params = crate::spec::Params::new(&metric.name, metric);
        let total = (descriptor.episodes)(params);
        self.evaluating = Some((metric.name.clone(), 0, total, descriptor.unit));
        let value = (descriptor.measure)(params, self);
        self.evaluating = None;
        value
    }
}

impl crate::metric::Tester for JobState<'_> {
    fn episode(&mut self, rewards: &mut Vec<f64>, first: bool) -> Result<bool, String> {
        let reached = self.test_episode(rewards, first, None)?;
        if let Some((metric, done, total, unit)) = &mut self.evaluating {
            *done += 1;
            let event = Event::Evaluating {
                step: self.step,
                metric,
                done: *done,
                total: *total,
                unit,
            };
            self.sink.event(&self.id, &event);
        }
        Ok(reached)
    }
}

/// A road env at the start of a test episode, as a route to fill in.
fn route_start(road: &mut crate::env::RoadEnv, order: Option<&[usize]>) -> Route {
    let world = road.world().clone();
    let n = world.node_count();
    Route {
        positions: (0..n).map(|v| (world.position(v).x, world.position(v).y)).collect(),
        names: (0..n).map(|v| world.name(v).to_string()).collect(),
        edges: world.edges().collect(),
        lights: (0..n).map(|v| road.has_light(v).then(|| road.is_red(v))).collect(),
        targets: road.remaining_targets().collect(),
        route: vec![road.node()],
        order: order.map(<[usize]>::to_vec).unwrap_or_default(),
        ..Route::default()
    }
}
