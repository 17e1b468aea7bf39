//! The plots of a run, drawn from its results: each evaluation metric
//! against interactions (mean ± std over seeds, one line per agent,
//! pretraining marked), a planner's graph size against interactions, and
//! the graph snapshots over the maze, and on road envs one test
//! episode's route (`routes/`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::render::plot::{curves, panels, CurvePlot, Series};
use crate::render::road::RoadScene;
use crate::render::{self, Edge, Graph, Options, Scene};
use crate::run::{is_graph_metric, JobOutput, Route, GRAPH_METRICS};
use crate::spec::{self, Spec};
use crate::world::Point;

/// Where each agent's policy phase ends: the mean over seeds of the step
/// its `plan` or `train` phase began, for agents that pretrained.
fn pretraining_marks(jobs: &[JobOutput]) -> Vec<(String, u64)> {
    let mut ends: BTreeMap<&str, Vec<u64>> = BTreeMap::new();
    let mut order: Vec<&str> = Vec::new();
    for j in jobs {
        if !j.phases.iter().any(|(p, _)| *p == "pretrain") {
            continue;
        }
        if let Some((_, step)) = j.phases.iter().find(|(p, _)| *p != "pretrain") {
            if !order.contains(&j.agent.as_str()) {
                order.push(&j.agent);
            }
            ends.entry(&j.agent).or_default().push(*step);
        }
    }
    order
        .into_iter()
        .filter_map(|a| {
            let s = ends.get(a)?;
            Some((
                format!("{a} pretraining"),
                s.iter().sum::<u64>() / s.len().max(1) as u64,
            ))
        })
        .collect()
}

/// Agents in experiment order with their rows of `metric`.
fn series(jobs: &[JobOutput], metric: &str, label: impl Fn(&str) -> String) -> Vec<Series> {
    let mut out: Vec<Series> = Vec::new();
    for j in jobs {
        let points = j
            .evals
            .iter()
            .filter(|e| e.metric == metric)
            .map(|e| (j.seed, e.step, e.value));
        let name = label(&j.agent);
        match out.iter_mut().find(|s| s.label == name) {
            Some(s) => s.points.extend(points),
            None => out.push(Series {
                label: name,
                points: points.collect(),
            }),
        }
    }
    out.retain(|s| !s.points.is_empty());
    out
}

/// Draw every plot of experiment `id` into `dir`; returns the files written.
pub fn draw(spec: &Spec, id: &str, dir: &Path, jobs: &[JobOutput]) -> Result<Vec<PathBuf>, String> {
    let mut files = Vec::new();
    let marks = pretraining_marks(jobs);
    let mut metrics: Vec<&str> = Vec::new();
    for j in jobs {
        for e in &j.evals {
            if !is_graph_metric(&e.metric) && !metrics.contains(&e.metric.as_str()) {
                metrics.push(&e.metric);
            }
        }
    }
    for metric in metrics {
        let plot = CurvePlot {
            title: format!("{id}: {metric}"),
            x_label: "interactions".into(),
            y_label: metric.replace('_', " "),
            series: series(jobs, metric, str::to_string),
            marks: marks.clone(),
            y_range: crate::registry::Registry::get().metric(metric).and_then(|d| d.bounds),
            log_y: false,
        };
        for ext in ["png", "svg"] {
            let path = dir.join(format!("{metric}.{ext}"));
            curves(&plot, &path).map_err(|e| format!("{}: {e}", path.display()))?;
            files.push(path);
        }
    }
    // one panel per statistic, one line per agent (the paper's figures 6-11)
    let size: Vec<CurvePlot> = GRAPH_METRICS
        .iter()
        .map(|metric| CurvePlot {
            title: format!("{id}: {}", metric.replace('_', " ")),
            x_label: "interactions".into(),
            y_label: metric.replace('_', " "),
            series: series(jobs, metric, str::to_string),
            marks: marks.clone(),
            y_range: None,
            log_y: true,
        })
        .filter(|p| !p.series.is_empty())
        .collect();
    if !size.is_empty() {
        for ext in ["png", "svg"] {
            let path = dir.join(format!("graph_size.{ext}"));
            panels(&size, size.len(), &path).map_err(|e| format!("{}: {e}", path.display()))?;
            files.push(path);
        }
    }
    let env = spec.experiments.get(id).map(|e| e.env.as_str()).unwrap_or_default();
    if let Some((maze, frame)) = crate::build::maze_of(spec, env) {
        let (w, h) = (f64::from(maze.width), f64::from(maze.height));
        for j in jobs {
            for snap in &j.snapshots {
                let nodes = snap
                    .nodes
                    .iter()
                    .map(|g| {
                        let p = frame.from_frame(
                            Point::new(f64::from(g[0]), f64::from(g.get(1).copied().unwrap_or(0.0))),
                            w,
                            h,
                        );
                        spec::Point { x: p.x, y: p.y }
                    })
                    .collect();
                let edges = snap
                    .edges
                    .iter()
                    .map(|&(from, to, cost)| Edge {
                        from,
                        to,
                        failed: !cost.is_finite(),
                    })
                    .collect();
                let mut scene = Scene::new(maze.clone());
                scene.graph = Some(Graph {
                    nodes,
                    edges,
                    plan: snap.plan.clone(),
                });
                let graphs = dir.join("graphs");
                std::fs::create_dir_all(&graphs).map_err(|e| format!("{}: {e}", graphs.display()))?;
                for ext in ["png", "svg"] {
                    let path = graphs.join(format!("{}-seed{}-step{}.{ext}", j.agent, j.seed, snap.step));
                    render::write(&scene, &Options::default(), &path)
                        .map_err(|e| format!("{}: {e}", path.display()))?;
                    files.push(path);
                }
            }
        }
    }
    for j in jobs {
        if let Some(route) = &j.route {
            let scene = road_scene(route, &j.agent, j.seed);
            let routes = dir.join("routes");
            std::fs::create_dir_all(&routes).map_err(|e| format!("{}: {e}", routes.display()))?;
            for ext in ["png", "svg"] {
                let path = routes.join(format!("{}-seed{}.{ext}", j.agent, j.seed));
                render::road::write_road(&scene, &path).map_err(|e| format!("{}: {e}", path.display()))?;
                files.push(path);
            }
        }
    }
    Ok(files)
}

/// A test episode's route, drawn over the network: the lights and targets
/// at its start, the route, the courier's order and a title.
fn road_scene(route: &Route, agent: &str, seed: u64) -> RoadScene {
    RoadScene {
        positions: route.positions.clone(),
        names: route.names.clone(),
        edges: route.edges.clone(),
        lights: route.lights.clone(),
        targets: route.targets.clone(),
        start: route.route.first().copied(),
        agent: route.route.last().copied(),
        route: route.route.clone(),
        order: route.order.clone(),
        labels: false,
        title: Some(format!(
            "{agent} seed {seed}, test at step {}: {} of {} targets, return {}",
            route.step,
            route.targets.len() - route.left,
            route.targets.len(),
            route.episode_return
        )),
    }
}
