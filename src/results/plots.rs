//! The plots of a run, drawn from its results: each evaluation metric
//! against interactions (mean ± std over seeds, one line per agent,
//! pretraining marked), a planner's graph size against interactions, the
//! graph snapshots over the maze (`graphs/`), test trajectories over the
//! maze or arena (`trajectories/`), and on road envs one test episode's
//! route (`routes/`). Each picture over a world has a title (experiment,
//! agent, seed, step) and a legend of what its colours and marks mean.
//!
//! Over an arena the trajectory picture also draws the LiDAR rays of the
//! first test episode's middle step, and `episodes/` holds that episode as
//! an animated PNG (one frame per point: the reset and every step, 5 frames
//! a second, the env's 0.2 s steps in real time). An experiment budgeted in
//! episodes also gets `training.png` / `.svg`: its training episodes'
//! goal rate and mean reward over the last [`WINDOW`] episodes and the
//! cumulative goals, against episodes (paper 003's figures 10-12), mean and
//! band over seeds.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::render::plot::{curves, panels, CurvePlot, Series};
use crate::render::road::RoadScene;
use crate::render::{self, captioned, ArenaScene, Edge, Graph, Key, Mark, Options, Picture, Scene, Trajectory};
use crate::run::{is_graph_metric, GraphSnapshot, JobOutput, Route, TestPath, TrajectorySnapshot, GRAPH_METRICS};
use crate::spec::{self, Spec};
use crate::world::Point;

/// Training episodes a point of `training.png`'s goal rate and mean reward
/// averages over (fewer at the start).
pub const WINDOW: usize = 100;

/// The most points a `training.png` series has per seed: every k-th episode
/// beyond that, the last always.
const TRAINING_POINTS: usize = 500;

/// The long side of an episode animation's frames (pixels).
const ANIMATION_SIDE: f64 = 400.0;

/// `training.png`'s three panels from the jobs' training episodes.
fn training_plots(id: &str, jobs: &[JobOutput], band: crate::spec::Band) -> Vec<CurvePlot> {
    let mut rate: Vec<Series> = Vec::new();
    let mut goals: Vec<Series> = Vec::new();
    let mut reward: Vec<Series> = Vec::new();
    for j in jobs {
        let train: Vec<_> = j.episodes.iter().filter(|e| e.phase == "train").collect();
        if train.is_empty() {
            continue;
        }
        let every = train.len().div_ceil(TRAINING_POINTS).max(1);
        let (mut r, mut g, mut m) = (Vec::new(), Vec::new(), Vec::new());
        let mut cumulative = 0u64;
        for (k, e) in train.iter().enumerate() {
            cumulative += u64::from(e.reached);
            if (k + 1) % every != 0 && k + 1 != train.len() {
                continue;
            }
            let window = &train[(k + 1).saturating_sub(WINDOW)..=k];
            let n = window.len() as f64;
            let x = (k + 1) as u64;
            r.push((j.seed, x, window.iter().filter(|e| e.reached).count() as f64 / n));
            g.push((j.seed, x, cumulative as f64));
            m.push((j.seed, x, window.iter().map(|e| e.reward).sum::<f64>() / n));
        }
        for (all, points) in [(&mut rate, r), (&mut goals, g), (&mut reward, m)] {
            match all.iter_mut().find(|s| s.label == j.name()) {
                Some(s) => s.points.extend(points),
                None => all.push(Series {
                    label: j.name().to_string(),
                    points,
                }),
            }
        }
    }
    if rate.is_empty() {
        return Vec::new();
    }
    let plot = |title: &str, y: &str, series: Vec<Series>, y_range| CurvePlot {
        title: format!("{id}: {title}"),
        x_label: "training episodes".into(),
        y_label: y.into(),
        series,
        marks: Vec::new(),
        y_range,
        log_y: false,
        band,
    };
    vec![
        plot(
            &format!("goal rate, last {WINDOW} episodes"),
            "goal rate",
            rate,
            Some((0.0, 1.0)),
        ),
        plot("cumulative goals", "episodes that reached the goal", goals, None),
        plot(
            &format!("mean reward, last {WINDOW} episodes"),
            "mean episode reward",
            reward,
            None,
        ),
    ]
}

/// The arena scene of one test episode at point `k`: the path so far, the
/// robot at its pose and its noiseless LiDAR rays.
fn episode_frame(
    arena: &spec::Arena,
    world: &crate::world::ArenaWorld,
    path: &TestPath,
    k: usize,
    scale: Option<f64>,
) -> ArenaScene {
    let mut scene = ArenaScene::from_spec(arena);
    scene.scale = scale;
    let (x, y) = path.points[k];
    let theta = path.headings.get(k).copied().unwrap_or(0.0);
    scene.trajectories = vec![Trajectory {
        points: path.points[..=k].iter().map(|&(x, y)| spec::Point { x, y }).collect(),
        goal: Some(spec::Point {
            x: path.goal.0,
            y: path.goal.1,
        }),
    }];
    scene.rays = Some(render::arena::Rays::cast(
        world,
        (x, y, theta),
        arena.lidar.beams,
        arena.lidar.range_max,
    ));
    scene.robot = Some(((x, y, theta), arena.robot.radius));
    scene
}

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
            if !order.contains(&j.name()) {
                order.push(j.name());
            }
            ends.entry(j.name()).or_default().push(*step);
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
    series_in(jobs, metric, None, label)
}

/// [`series`] of the rows measured in `env` (`None`: the experiment's own).
fn series_in(jobs: &[JobOutput], metric: &str, env: Option<&str>, label: impl Fn(&str) -> String) -> Vec<Series> {
    let mut out: Vec<Series> = Vec::new();
    for j in jobs {
        let points = j
            .evals
            .iter()
            .filter(|e| e.metric == metric && e.env.as_deref() == env)
            .map(|e| (j.seed, e.step, e.value));
        let name = label(j.name());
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
    let own = spec.experiments.get(id).map(|e| e.env.as_str()).unwrap_or_default();
    let band = spec.experiments.get(id).map_or(crate::spec::Band::Std, |e| e.band);
    for metric in metrics {
        // `evaluate … in [ENV, …]`: a panel per env, in order of first measurement
        let mut envs: Vec<Option<&str>> = Vec::new();
        for j in jobs {
            for e in j.evals.iter().filter(|e| e.metric == metric) {
                if !envs.contains(&e.env.as_deref()) {
                    envs.push(e.env.as_deref());
                }
            }
        }
        if envs.iter().any(Option::is_some) {
            let plots: Vec<CurvePlot> = envs
                .iter()
                .map(|env| CurvePlot {
                    title: format!("{id}: {metric} in {}", env.unwrap_or(own)),
                    x_label: "interactions".into(),
                    y_label: metric.replace('_', " "),
                    series: series_in(jobs, metric, *env, str::to_string),
                    marks: marks.clone(),
                    y_range: crate::registry::Registry::get().metric(metric).and_then(|d| d.bounds),
                    log_y: false,
                    band,
                })
                .collect();
            for ext in ["png", "svg"] {
                let path = dir.join(format!("{metric}.{ext}"));
                panels(&plots, plots.len().min(3), &path).map_err(|e| format!("{}: {e}", path.display()))?;
                files.push(path);
            }
            continue;
        }
        let plot = CurvePlot {
            title: format!("{id}: {metric}"),
            x_label: "interactions".into(),
            y_label: metric.replace('_', " "),
            series: series(jobs, metric, str::to_string),
            marks: marks.clone(),
            y_range: crate::registry::Registry::get().metric(metric).and_then(|d| d.bounds),
            log_y: false,
            band,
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
            band,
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
    if spec.experiments.get(id).is_some_and(|e| e.budget_episodes.is_some()) {
        let plots = training_plots(id, jobs, band);
        if !plots.is_empty() {
            for ext in ["png", "svg"] {
                let path = dir.join(format!("training.{ext}"));
                panels(&plots, plots.len(), &path).map_err(|e| format!("{}: {e}", path.display()))?;
                files.push(path);
            }
        }
    }
    let mut animated: Vec<PathBuf> = Vec::new();
    let mut put = |sub: &str, name: &str, picture: &Picture| -> Result<(), String> {
        let under = dir.join(sub);
        std::fs::create_dir_all(&under).map_err(|e| format!("{}: {e}", under.display()))?;
        for ext in ["png", "svg"] {
            let path = under.join(format!("{name}.{ext}"));
            render::write_picture(picture, &path).map_err(|e| format!("{}: {e}", path.display()))?;
            files.push(path);
        }
        Ok(())
    };
    let drawn = |e: render::RenderError| e.to_string();
    if let Some((maze, frame)) = crate::build::maze_of(spec, env) {
        let (w, h) = (f64::from(maze.width), f64::from(maze.height));
        let to_map = |x: f64, y: f64| {
            let p = frame.from_frame(Point::new(x, y), w, h);
            spec::Point { x: p.x, y: p.y }
        };
        let options = run_options(&maze);
        for j in jobs {
            for snap in &j.snapshots {
                let nodes = snap
                    .nodes
                    .iter()
                    .map(|g| to_map(f64::from(g[0]), f64::from(g.get(1).copied().unwrap_or(0.0))))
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
                let title = format!("{id}: {} seed {}, graph at step {}", j.name(), j.seed, snap.step);
                let picture = render::layout(&scene, &options).map_err(drawn)?;
                let picture = captioned(picture, Some(&title), &graph_keys(snap, &maze), &[]).map_err(drawn)?;
                put("graphs", &snapshot_name(j, snap.step), &picture)?;
            }
            for snap in &j.trajectories {
                let mut scene = Scene::new(maze.clone());
                scene.trajectories = drawn_paths(snap, |(x, y)| to_map(x, y));
                let picture = render::layout(&scene, &options).map_err(drawn)?;
                let mut keys = maze_keys(&maze);
                keys.extend(trajectory_keys(&snap.episodes));
                let picture = captioned(picture, Some(&trajectory_title(id, j, snap)), &keys, &[]).map_err(drawn)?;
                put("trajectories", &snapshot_name(j, snap.step), &picture)?;
            }
        }
    } else if let Some(arena) = crate::build::arena_of(spec, env) {
        let world = crate::world::ArenaWorld::new(arena).map_err(|e| format!("arena of `{env}`: {e}"))?;
        for j in jobs {
            for snap in &j.trajectories {
                let mut scene = ArenaScene::from_spec(arena);
                scene.trajectories = drawn_paths(snap, |(x, y)| spec::Point { x, y });
                // the first episode's middle step: its rays, and the episode animated
                if let Some(path) = snap.episodes.first().filter(|p| p.headings.len() == p.points.len()) {
                    let middle = episode_frame(arena, &world, path, path.points.len() / 2, None);
                    scene.rays = middle.rays;
                    let scale = Some(ANIMATION_SIDE / arena.width.max(arena.height));
                    let frames = (0..path.points.len())
                        .map(|k| render::arena::arena_layout(&episode_frame(arena, &world, path, k, scale)))
                        .collect::<Result<Vec<_>, _>>()
                        .map_err(drawn)?;
                    let under = dir.join("episodes");
                    std::fs::create_dir_all(&under).map_err(|e| format!("{}: {e}", under.display()))?;
                    let file = under.join(format!("{}.png", snapshot_name(j, snap.step)));
                    let frame_seconds = (1, (1.0 / crate::env::CONTROL_PERIOD).round() as u16);
                    render::animation::write_apng(&frames, frame_seconds, &file)
                        .map_err(|e| format!("{}: {e}", file.display()))?;
                    animated.push(file);
                }
                let picture = render::arena::arena_layout(&scene).map_err(drawn)?;
                let mut keys = vec![Key::new(Mark::Square(render::WALL), "obstacle")];
                if scene.rays.is_some() {
                    keys.push(Key::new(
                        Mark::Line {
                            color: render::arena::RAY,
                            width: 2,
                        },
                        "LiDAR beams, episode 1's middle step",
                    ));
                }
                if arena.start.is_some() {
                    keys.push(Key::new(Mark::Square(render::START), "fixed start"));
                }
                if matches!(arena.goals, spec::ArenaGoals::Fixed(_)) {
                    keys.push(Key::new(Mark::Dot(render::GOAL), "fixed goal"));
                }
                keys.extend(trajectory_keys(&snap.episodes));
                let picture = captioned(picture, Some(&trajectory_title(id, j, snap)), &keys, &[]).map_err(drawn)?;
                put("trajectories", &snapshot_name(j, snap.step), &picture)?;
            }
        }
    }
    for j in jobs {
        if let Some(route) = &j.route {
            let scene = road_scene(route, id, j.name(), j.seed);
            let picture = render::road::road_picture(&scene).map_err(drawn)?;
            let (keys, notes) = route_keys(route);
            let picture = captioned(picture, None, &keys, &notes).map_err(drawn)?;
            put("routes", &format!("{}-seed{}", j.name(), j.seed), &picture)?;
        }
    }
    files.extend(animated);
    Ok(files)
}

/// The scale of a run's maze pictures: 12 px a tile or more, so that a
/// small maze is at least 480 px on its long side (at most 48 px a tile).
fn run_options(maze: &spec::Maze) -> Options {
    let long = maze.width.max(maze.height).max(1);
    Options {
        tile_px: (480 / long).clamp(12, 48),
        ..Options::default()
    }
}

/// The keys of a maze's own marks: walls, start and goal tiles.
fn maze_keys(maze: &spec::Maze) -> Vec<Key> {
    let walls = match &maze.layout {
        spec::Layout::Blocks { rows } => rows.iter().any(|r| r.contains('#')),
        spec::Layout::Walls { segments } => !segments.is_empty(),
    };
    let mut keys = Vec::new();
    if walls {
        keys.push(Key::new(Mark::Square(render::WALL), "wall"));
    }
    if !maze.starts.is_empty() {
        keys.push(Key::new(Mark::Square(render::START), "start tile"));
    }
    if !maze.goals.is_empty() {
        keys.push(Key::new(Mark::Dot(render::GOAL), "goal tile"));
    }
    keys
}

/// A graph snapshot's legend: each mark with its count.
fn graph_keys(snap: &GraphSnapshot, maze: &spec::Maze) -> Vec<Key> {
    let plural = |n: usize, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
    let finite = snap.finite_edge_count();
    let pruned = snap.edges.len() - finite;
    let mut keys = vec![
        Key::new(Mark::Dot(render::NODE), plural(snap.nodes.len(), "node", "nodes")),
        Key::new(
            Mark::Line {
                color: render::GRAPH_EDGE,
                width: 2,
            },
            plural(finite, "finite edge", "finite edges"),
        ),
        Key::new(
            Mark::Line {
                color: render::FAILED_EDGE,
                width: 2,
            },
            format!(
                "{} (weight +inf)",
                plural(pruned, "pruned or failed edge", "pruned or failed edges")
            ),
        ),
    ];
    if snap.plan.len() > 1 {
        keys.push(Key::new(
            Mark::Line {
                color: render::PLAN,
                width: 4,
            },
            format!(
                "training task's plan ({})",
                plural(snap.plan.len(), "waypoint", "waypoints")
            ),
        ));
    }
    keys.extend(maze_keys(maze));
    keys
}

/// A snapshot picture's file name: `AGENT-seedK-stepN`.
fn snapshot_name(j: &JobOutput, step: u64) -> String {
    format!("{}-seed{}-step{}", j.name(), j.seed, step)
}

/// A snapshot's test paths as drawn trajectories, every point (and goal)
/// through `at` into the picture's coordinates.
fn drawn_paths(snap: &TrajectorySnapshot, at: impl Fn((f64, f64)) -> spec::Point) -> Vec<Trajectory> {
    snap.episodes
        .iter()
        .map(|path| Trajectory {
            points: path.points.iter().copied().map(&at).collect(),
            goal: Some(at(path.goal)),
        })
        .collect()
}

fn trajectory_title(id: &str, j: &JobOutput, snap: &TrajectorySnapshot) -> String {
    let reached = snap.episodes.iter().filter(|p| p.reached).count();
    format!(
        "{id}: {} seed {}, test episodes at step {} ({reached} of {} reached the goal)",
        j.name(),
        j.seed,
        snap.step,
        snap.episodes.len()
    )
}

/// One key per test episode in its colour, then the start and goal marks.
fn trajectory_keys(paths: &[TestPath]) -> Vec<Key> {
    let mut keys: Vec<Key> = paths
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let steps = p.points.len().saturating_sub(1);
            let outcome = if p.reached {
                "reached its goal"
            } else {
                "did not reach its goal"
            };
            Key::new(
                Mark::Line {
                    color: render::TRAJECTORY[k % render::TRAJECTORY.len()],
                    width: 3,
                },
                format!(
                    "episode {}: {outcome}, {steps} step{}",
                    k + 1,
                    if steps == 1 { "" } else { "s" }
                ),
            )
        })
        .collect();
    if !paths.is_empty() {
        keys.push(Key::new(Mark::Dot(render::road::ARROW), "where an episode began"));
        keys.push(Key::new(Mark::Diamond(render::road::ARROW), "its goal"));
    }
    keys
}

/// A route picture's legend, and a note when no test episode collected a target.
fn route_keys(route: &Route) -> (Vec<Key>, Vec<String>) {
    use render::road;
    let mut keys = vec![
        Key::new(
            Mark::Line {
                color: road::ROAD,
                width: 3,
            },
            "road",
        ),
        Key::new(
            Mark::Line {
                color: road::ROUTE,
                width: 3,
            },
            "route taken",
        ),
        Key::new(
            Mark::Disc {
                fill: road::TARGET,
                rim: road::TARGET_RIM,
            },
            "target at the start",
        ),
        Key::new(Mark::Square(road::START), "start"),
        Key::new(Mark::Dot(road::AGENT), "where the episode ended"),
    ];
    if route.lights.iter().any(Option::is_some) {
        keys.push(Key::new(Mark::Ring(road::RED_LIGHT), "light, red at the start"));
        keys.push(Key::new(Mark::Ring(road::GREEN_LIGHT), "light, green at the start"));
    }
    if !route.order.is_empty() {
        keys.push(Key::new(Mark::Dashed(road::ORDER), "planned order (numbered)"));
    }
    let collected = route.targets.len().saturating_sub(route.left);
    let (n, step) = (route.tried, route.step);
    let note = match (collected, n) {
        (0, 1) => format!("no target was collected in the one test episode of the evaluation at step {step}"),
        (0, _) => format!(
            "no target was collected in any of the {n} test episodes of the evaluation at step {step}: the first is shown"
        ),
        (_, 1) => format!("the one test episode of the evaluation at step {step}"),
        _ => format!("of the {n} test episodes of the evaluation at step {step}, the first that collected the most targets"),
    };
    let notes = vec![note];
    (keys, notes)
}

/// A test episode's route, drawn over the network: the lights and targets
/// at its start, the route, the courier's order and a title.
fn road_scene(route: &Route, id: &str, agent: &str, seed: u64) -> RoadScene {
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
        scale: None,
        title: Some(format!(
            "{id}: {agent} seed {seed}, test at step {}: {} of {} targets collected, return {}",
            route.step,
            route.targets.len() - route.left,
            route.targets.len(),
            route.episode_return
        )),
    }
}
