//! `std::arenas` against the data files it was written from
//! (`tests/data/mazes/autonav_home_physical_maze.json`, `turtlebot3_stages.json`), and the
//! moving cylinders of ROBOTIS stages 3 and 4 driven against a robot taking random actions:
//! they move, and never overlap the robot or a static obstacle.

use rand::{Rng as _, SeedableRng};
use serde_json::Value as Json;

use reach::build::{self, Worlds};
use reach::check::{check_source, MemoryLoader};
use reach::diag::{render_human, ColorMode};
use reach::env::{Action, Rng};
use reach::spec::{Arena, ArenaGoals, Motion, Obstacle, Point, Spec};
use reach::world::ArenaWorld;

const ARENAS: &str = "home_maze, home_maze_reference, maze_1, maze_3, robotis_stage_1, robotis_stage_2, \
                      robotis_stage_3, robotis_stage_4, maze_1_noisy, home_maze_noisy, maze_3_noisy";

fn spec() -> Spec {
    let envs: String = ARENAS
        .split(", ")
        .map(|a| format!("env {a}_env = lidar_nav({a})\n"))
        .collect();
    let text = format!("use std::arenas::{{{ARENAS}}}\n{envs}");
    let checked = check_source("arenas.reach", &text, &MemoryLoader::new());
    match checked.spec {
        Some(spec) => spec,
        None => panic!(
            "does not check:\n{}",
            render_human(&checked.sources, &checked.diagnostics, ColorMode::Never)
        ),
    }
}

fn arena<'a>(spec: &'a Spec, name: &str) -> &'a Arena {
    &spec.arenas[&format!("std::arenas::{name}")]
}

fn data(file: &str) -> Json {
    let text = std::fs::read_to_string(format!("tests/data/mazes/{file}")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn xy(v: &Json) -> (f64, f64) {
    (v[0].as_f64().unwrap(), v[1].as_f64().unwrap())
}

fn near(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-6
}

/// The arena's box for a data wall shifted by `offset`: same centre and, by its yaw, its
/// length along x or y and its thickness across.
fn has_box(arena: &Arena, wall: &Json, offset: (f64, f64)) -> bool {
    let (cx, cy) = xy(&wall["center"]);
    let yaw = wall["yaw"].as_f64().unwrap();
    let (len, th) = (wall["length"].as_f64().unwrap(), wall["thickness"].as_f64().unwrap());
    let (sx, sy) = if yaw.sin().abs() < 1e-3 { (len, th) } else { (th, len) };
    arena.obstacles.iter().any(|o| match o {
        Obstacle::Box { centre, size } => {
            near(centre.x, cx + offset.0) && near(centre.y, cy + offset.1) && near(size.x, sx) && near(size.y, sy)
        }
        _ => false,
    })
}

fn start(arena: &Arena) -> (f64, f64) {
    let s = arena.start.expect("a fixed start");
    (s.x, s.y)
}

#[test]
fn the_home_maze_is_the_data_files_maze() {
    let spec = spec();
    let home = data("autonav_home_physical_maze.json");
    let offset = (2.8, 1.4);
    for name in ["home_maze", "home_maze_reference", "home_maze_noisy"] {
        let a = arena(&spec, name);
        let walls = home["walls"].as_array().unwrap();
        assert_eq!(walls.len(), 22);
        assert_eq!(a.obstacles.len(), walls.len(), "{name}: one box per wall, nothing else");
        for w in walls {
            assert!(has_box(a, w, offset), "{name}: no box for {}", w["link"]);
        }
        // every box inside the arena
        for o in &a.obstacles {
            if let Obstacle::Box { centre, size } = o {
                assert!(
                    centre.x - size.x / 2.0 >= 0.0 && centre.x + size.x / 2.0 <= a.width,
                    "{o:?}"
                );
                assert!(
                    centre.y - size.y / 2.0 >= 0.0 && centre.y + size.y / 2.0 <= a.height,
                    "{o:?}"
                );
            }
        }
        let spawn = xy(&home["robot_spawn"]);
        let s = start(a);
        assert!(near(s.0, spawn.0 + offset.0) && near(s.1, spawn.1 + offset.1), "{s:?}");
        let g = &home["sim_to_real_goal_sampling"];
        let ArenaGoals::Region(r) = &a.goals else {
            panic!("{name}: goals {:?}", a.goals)
        };
        let (x, y) = (xy(&g["goal_x_range"]), xy(&g["goal_y_range"]));
        assert!(near(r.x.0, x.0 + offset.0) && near(r.x.1, x.1 + offset.0), "{:?}", r.x);
        assert!(near(r.y.0, y.0 + offset.1) && near(r.y.1, y.1 + offset.1), "{:?}", r.y);
        assert_eq!(r.from_start, g["min_distance_to_robot"].as_f64().unwrap());
        assert_eq!(r.avoid_radius, g["min_distance_to_each_point"].as_f64().unwrap());
        let avoid = g["avoid_points"].as_array().unwrap();
        assert_eq!(r.avoid.len(), avoid.len());
        for (p, q) in r.avoid.iter().zip(avoid) {
            let q = xy(q);
            assert!(near(p.x, q.0 + offset.0) && near(p.y, q.1 + offset.1), "{p:?} {q:?}");
        }
        assert_eq!(r.independent_flags, name == "home_maze_reference");
    }
}

#[test]
fn the_robotis_stages_are_the_data_files_stages() {
    let spec = spec();
    let d = data("turtlebot3_stages.json");
    for k in 1..=4 {
        let stage = &d["stages"][format!("stage_{k}")];
        let a = arena(&spec, &format!("robotis_stage_{k}"));
        let prims = stage["primitives"].as_array().unwrap();
        // the outer walls are the border: their inner faces at the arena's edges
        let outer: Vec<&Json> = prims
            .iter()
            .filter(|p| p["type"] == "box" && p["length"].as_f64().unwrap() >= 4.0)
            .collect();
        assert_eq!(outer.len(), 4);
        let half = a.width / 2.0;
        assert_eq!(a.width, a.height);
        for w in &outer {
            let (cx, cy) = xy(&w["center"]);
            let face = cx.abs().max(cy.abs()) - w["thickness"].as_f64().unwrap() / 2.0;
            assert!(near(face, half), "stage {k}: {} face {face} vs {half}", w["link"]);
        }
        let offset = (half, half);
        let inner: Vec<&Json> = prims
            .iter()
            .filter(|p| p["type"] == "box" && p["length"].as_f64().unwrap() < 4.0)
            .collect();
        for w in &inner {
            assert!(has_box(a, w, offset), "stage {k}: no box for {}", w["link"]);
        }
        let cylinders: Vec<&Json> = prims.iter().filter(|p| p["type"] == "cylinder").collect();
        assert_eq!(a.obstacles.len(), inner.len() + cylinders.len(), "stage {k}");
        for c in &cylinders {
            let (cx, cy) = xy(&c["center"]);
            let (cx, cy) = (cx + offset.0, cy + offset.1);
            let r = c["radius"].as_f64().unwrap();
            let found = a.obstacles.iter().find(|o| match o {
                Obstacle::Cylinder { centre, radius } | Obstacle::Moving { centre, radius, .. } => {
                    near(centre.x, cx) && near(centre.y, cy) && near(*radius, r)
                }
                _ => false,
            });
            let found = found.unwrap_or_else(|| panic!("stage {k}: no cylinder at ({cx}, {cy})"));
            match (k, found) {
                (1 | 2, Obstacle::Cylinder { .. }) => {}
                // stage 3: the whole model turns about the world origin at 0.5 rad/s
                (
                    3,
                    Obstacle::Moving {
                        motion: Motion::Orbit { centre, rate },
                        ..
                    },
                ) => {
                    assert_eq!((centre.x, centre.y, *rate), (offset.0, offset.1, 0.5));
                }
                // stage 4: the waypoints are the legs' `until_near` points in order
                (
                    4,
                    Obstacle::Moving {
                        motion: Motion::Path { points, speed },
                        ..
                    },
                ) => {
                    let legs = stage["dynamics"][c["model"].as_str().unwrap()]["legs"]
                        .as_array()
                        .unwrap();
                    let want: Vec<(f64, f64)> = legs.iter().map(|l| xy(&l["until_near"])).collect();
                    // the last leg returns to the start, which the loop closes by itself
                    assert_eq!(points.len() + 1, want.len());
                    for (p, q) in points.iter().zip(&want) {
                        assert!(near(p.x, q.0 + offset.0) && near(p.y, q.1 + offset.1), "{p:?} {q:?}");
                    }
                    assert!(near(want[want.len() - 1].0 + offset.0, cx) && near(want[want.len() - 1].1 + offset.1, cy));
                    assert!((0.1..0.13).contains(speed), "{speed}");
                }
                other => panic!("stage {k}: {other:?}"),
            }
        }
        let spawn = xy(&d["robot"]["spawn"][format!("stage_{k}")]);
        let s = start(a);
        assert!(
            near(s.0, spawn.0 + offset.0) && near(s.1, spawn.1 + offset.1),
            "stage {k}: {s:?}"
        );
        if k < 4 {
            let ArenaGoals::Region(r) = &a.goals else {
                panic!("stage {k}: {:?}", a.goals)
            };
            assert!(near(r.x.0, -1.2 + half) && near(r.x.1, 1.2 + half) && r.x == r.y);
            let avoid = d["goal_sampling"]["stages_1_to_3"]["reject_if_within_0.4_per_axis_of"]
                .as_array()
                .unwrap();
            let want: Vec<(f64, f64)> = avoid.iter().map(xy).filter(|p| k > 1 || *p == (0.0, 0.0)).collect();
            assert_eq!(r.avoid.len(), want.len(), "stage {k}");
            for q in want {
                assert!(r.avoid.iter().any(|p| near(p.x, q.0 + half) && near(p.y, q.1 + half)));
            }
            assert_eq!(r.avoid_radius, 0.4);
        }
    }
}

#[test]
fn mazes_1_and_3_are_12_5_by_8_metres() {
    let spec = spec();
    let m1 = arena(&spec, "maze_1");
    assert_eq!((m1.width, m1.height), (12.5, 8.0));
    assert!(m1.obstacles.is_empty());
    let m3 = arena(&spec, "maze_3");
    assert_eq!((m3.width, m3.height), (12.5, 8.0));
    assert_eq!(
        m3.obstacles,
        vec![Obstacle::Box {
            centre: Point { x: 6.25, y: 4.0 },
            size: Point { x: 0.15, y: 4.0 }
        }]
    );
    // the noisy copies: the same maze, start and goals, and only the noise differs
    for (quiet, noisy) in [
        ("maze_1", "maze_1_noisy"),
        ("home_maze", "home_maze_noisy"),
        ("maze_3", "maze_3_noisy"),
    ] {
        let (q, n) = (arena(&spec, quiet), arena(&spec, noisy));
        assert_eq!(
            (q.width, q.height, &q.obstacles, &q.goals, q.start),
            (n.width, n.height, &n.obstacles, &n.goals, n.start)
        );
        assert_eq!(
            (q.robot.wheel_noise, q.robot.slip, q.lidar.noise, q.lidar.dropout),
            (0.0, 0.0, 0.0, 0.0)
        );
        assert_eq!(
            (n.robot.wheel_noise, n.robot.slip, n.lidar.noise, n.lidar.dropout),
            (0.02, 0.1, 0.015, 0.01),
            "{noisy}"
        );
        assert_eq!(
            (q.robot.wheel_speed, q.robot.radius, q.lidar.beams),
            (n.robot.wheel_speed, n.robot.radius, n.lidar.beams)
        );
    }
}

/// Random actions in ROBOTIS stages 3 and 4 for 20 episodes of 500 steps: after every step
/// each moving cylinder keeps clear of the robot and of every static obstacle, the robot
/// keeps clear of everything, and the cylinders do move.
#[test]
fn moving_cylinders_never_pass_through_the_robot_or_a_wall() {
    let spec = spec();
    for k in [3, 4] {
        let name = format!("robotis_stage_{k}");
        let world = ArenaWorld::new(arena(&spec, &name)).unwrap();
        let mut env = build::env(&spec, &format!("{name}_env"), &mut Worlds::default()).unwrap();
        let mut rng = Rng::seed_from_u64(k);
        let mut actions = Rng::seed_from_u64(100 + k);
        let radius = 0.105;
        let mut travelled = 0.0;
        let mut contacts = 0;
        for _ in 0..20 {
            env.reset(&mut rng);
            let mut before: Vec<_> = env.as_lidar().unwrap().movers().collect();
            for _ in 0..500 {
                let a = actions.random_range(0..4);
                env.step(Action::Discrete(a), &mut rng);
                let lidar = env.as_lidar().unwrap();
                let (x, y, _) = lidar.pose();
                let robot = nalgebra::Point2::new(x, y);
                assert!(
                    world.clearance(robot) >= radius - 1e-9,
                    "{name}: the robot in a wall at {robot}"
                );
                let now: Vec<_> = lidar.movers().collect();
                for ((c, r), (b, _)) in now.iter().zip(&before) {
                    let gap = (c - robot).norm() - r - radius;
                    assert!(
                        gap >= -1e-9,
                        "{name}: a cylinder at {c} overlaps the robot at {robot} by {}",
                        -gap
                    );
                    assert!(world.clearance(*c) >= r - 1e-9, "{name}: a cylinder at {c} in a wall");
                    travelled += (c - b).norm();
                    if gap < 1e-3 {
                        contacts += 1;
                    }
                }
                before = now;
            }
        }
        // 2 or 4 cylinders, 10,000 steps of 0.2 s each, at 0.11 m/s or more (stage 4, 440 m
        // unhindered) or 0.5 rad/s on a 0.85 m circle (stage 3, 3,400 m)
        assert!(travelled > 300.0, "{name}: the cylinders moved only {travelled} m");
        eprintln!("{name}: cylinders travelled {travelled:.1} m, {contacts} steps touching the robot");
    }
}

const NOISY: &str = r#"
use std::arenas::{home_maze}
arena noisy {
  size: (5.09, 2.94)
  box (1.9456, 0.5723) size (0.15, 1.0)
  robot: diff_drive(wheel_speed: 0.4, radius: 0.105, wheel_noise: 0.02, slip: 0.2)
  lidar: beams(360, range: 0.12..3.5, noise: 0.01, dropout: 0.05)
  goals: uniform_free(clearance: 0.3)
  start: (2.8, 1.4)
}
arena quiet {
  size: (5.09, 2.94)
  box (1.9456, 0.5723) size (0.15, 1.0)
  goals: uniform_free(clearance: 0.3)
  start: (2.8, 1.4)
}
env noisy_env = lidar_nav(noisy)
env quiet_env = lidar_nav(quiet)
"#;

/// One episode of 200 steps of fixed actions from `seed`: every observation's bytes and the
/// final pose.
fn episode(spec: &Spec, env: &str, seed: u64) -> (Vec<u8>, (f64, f64, f64)) {
    let mut env = build::env(spec, env, &mut Worlds::default()).unwrap();
    let mut rng = Rng::seed_from_u64(seed);
    env.reset(&mut rng);
    let mut obs = vec![0.0; env.observation_dim()];
    let mut bytes = Vec::new();
    for t in 0..200u32 {
        // forward mostly, a turn every seventh step
        let a = if t % 7 == 3 { 2 } else { 3 };
        env.step(Action::Discrete(a), &mut rng);
        env.observe(&mut obs);
        bytes.extend(obs.iter().flat_map(|x| x.to_le_bytes()));
    }
    (bytes, env.as_lidar().unwrap().pose())
}

#[test]
fn an_episode_under_noise_repeats_byte_for_byte_from_its_seed() {
    let checked = check_source("noisy.reach", NOISY, &MemoryLoader::new());
    let spec = checked.spec.expect("NOISY checks");
    let (a, pose_a) = episode(&spec, "noisy_env", 7);
    let (b, pose_b) = episode(&spec, "noisy_env", 7);
    assert!(a == b && pose_a == pose_b, "the same seed gave another episode");
    let (c, pose_c) = episode(&spec, "noisy_env", 8);
    assert!(a != c && pose_a != pose_c, "another seed gave the same noise");
    // the noise is there: the quiet arena's scans differ, and some beams were dropped
    let (q, _) = episode(&spec, "quiet_env", 7);
    assert_ne!(a, q);
    let mut env = build::env(&spec, "noisy_env", &mut Worlds::default()).unwrap();
    let mut rng = Rng::seed_from_u64(7);
    env.reset(&mut rng);
    let scan = env.as_lidar().unwrap().scan();
    let dropped = scan.iter().filter(|&&r| r == 3.5).count();
    // from (2.8, 1.4) every wall is nearer than 3.5 m: a beam at the maximum was dropped
    // (5 % of 360 is 18)
    assert!((5..=40).contains(&dropped), "{dropped} beams at the maximum range");
}
