//! Exact dynamics on hand-computed cases.

use std::sync::Arc;

use rand::{Rng as _, SeedableRng};
use rand_distr::StandardNormal;

use super::*;
use crate::spec::{self, Layout};
use crate::world::{Frame, MazeWorld, Point};

fn maze(rows: &[&str]) -> Arc<MazeWorld> {
    let m = spec::Maze {
        doc: None,
        width: rows[0].len() as u32,
        height: rows.len() as u32,
        layout: Layout::Blocks {
            rows: rows.iter().map(|r| r.to_string()).collect(),
        },
        starts: vec![],
        goals: vec![],
        generator: None,
        objects: Vec::new(),
        passenger: None,
    };
    Arc::new(MazeWorld::new(&m, 0.0))
}

fn rng(seed: u64) -> Rng {
    Rng::seed_from_u64(seed)
}

const ROOM: [&str; 5] = ["#####", "#...#", "#.#.#", "#...#", "#####"];

#[test]
fn grid_moves_follow_rgl_order_and_blocked_moves_stay() {
    let world = maze(&ROOM);
    let mut env = GridMaze::new(
        world,
        Frame::Centered,
        TileRule::OneOf(vec![(1, 1)]),
        TileRule::OneOf(vec![(3, 3)]),
        100,
    );
    env.reset(&mut rng(0));
    assert_eq!(env.tile(), (1, 1));
    // TOP from (1, 1) hits the border wall: stays, `hit wall`.
    let out = env.step_move(0);
    assert_eq!(env.tile(), (1, 1));
    assert!(out.events.has(maze_event::HIT_WALL));
    // LEFT hits too; BOTTOM moves down a row, RIGHT moves right.
    assert!(env.step_move(2).events.has(maze_event::HIT_WALL));
    assert!(!env.step_move(1).events.has(maze_event::HIT_WALL));
    assert_eq!(env.tile(), (1, 2));
    // RIGHT from (1, 2) enters the centre wall: stays.
    assert!(env.step_move(3).events.has(maze_event::HIT_WALL));
    assert_eq!(env.tile(), (1, 2));
    env.step_move(1);
    env.step_move(3);
    let out = env.step_move(3);
    assert_eq!(env.tile(), (3, 3));
    assert!(out.events.has(maze_event::REACH_GOAL), "reached on the exact tile");
    assert_eq!(env.steps(), 7);
}

#[test]
fn grid_observation_is_the_tile_centre_in_the_chosen_frame() {
    let world = maze(&ROOM);
    let mut env = GridMaze::new(
        world.clone(),
        Frame::Centered,
        TileRule::OneOf(vec![(1, 3)]),
        TileRule::UniformFree,
        10,
    );
    env.reset(&mut rng(1));
    let mut obs = [0.0; 2];
    env.observe(&mut obs);
    // x = j + .5 - W/2, y = -(i + .5 - H/2) with j = 1, i = 3, W = H = 5.
    assert_eq!(obs, [1.5 - 2.5, -(3.5 - 2.5)]);
    let mut rc = GridMaze::new(
        world,
        Frame::RowCol,
        TileRule::OneOf(vec![(1, 3)]),
        TileRule::UniformFree,
        10,
    );
    rc.reset(&mut rng(1));
    rc.observe(&mut obs);
    assert_eq!(obs, [3.5, 1.5]);
}

#[test]
fn grid_truncates_at_max_steps() {
    let world = maze(&ROOM);
    let mut env = GridMaze::new(
        world,
        Frame::Centered,
        TileRule::OneOf(vec![(1, 1)]),
        TileRule::OneOf(vec![(3, 3)]),
        3,
    );
    env.reset(&mut rng(0));
    assert!(!env.step_move(0).truncated);
    assert!(!env.step_move(0).truncated);
    let out = env.step_move(0);
    assert!(out.truncated && out.events.has(maze_event::TIMEOUT));
}

#[test]
fn grid_batch_matches_single_envs() {
    let world = maze(&ROOM);
    let mut batch = GridBatch::new(world.clone(), 8, 50);
    let mut singles: Vec<GridMaze> = (0..8)
        .map(|_| {
            GridMaze::new(
                world.clone(),
                Frame::Centered,
                TileRule::UniformFree,
                TileRule::UniformFree,
                50,
            )
        })
        .collect();
    let mut r1 = rng(7);
    let mut r2 = rng(7);
    for (i, s) in singles.iter_mut().enumerate() {
        batch.reset(i, &TileRule::UniformFree, &TileRule::UniformFree, &mut r1);
        s.reset(&mut r2);
    }
    let mut out = vec![
        StepOut {
            events: Events::NONE,
            truncated: false,
            done: false
        };
        8
    ];
    let mut actions = vec![0usize; 8];
    for t in 0..60 {
        for (i, a) in actions.iter_mut().enumerate() {
            *a = (t * 7 + i * 3) % 4;
        }
        batch.step(&actions, &mut out);
        for (i, s) in singles.iter_mut().enumerate() {
            assert_eq!(s.step_move(actions[i]), out[i], "copy {i} at step {t}");
        }
    }
}

fn point_env(world: Arc<MazeWorld>, noise: Noise, dynamics: Dynamics, start: Point) -> PointMaze {
    PointMaze::new(
        world,
        point::PointSettings {
            frame: Frame::Centered,
            noise,
            dynamics,
            substeps: 10,
            dt: 0.1,
            start: PointRule::Fixed(start),
            goals: PointRule::Fixed(Point::new(3.5, 3.5)),
            goal_threshold: 0.7,
            max_steps: 500,
        },
    )
}

fn close(a: Point, b: Point) -> bool {
    (a - b).norm() < 1e-9
}

#[test]
fn point_moves_ten_substeps_of_a_tenth() {
    let world = maze(&ROOM);
    let mut env = point_env(world, Noise::None, Dynamics::Reject, Point::new(1.5, 1.5));
    env.reset(&mut rng(0));
    // Right in the centred frame is +x on the map; 0.5 per axis unit over 10 substeps of 0.1.
    env.step_action([0.5, 0.0], &mut rng(0));
    assert!(close(env.position(), Point::new(2.0, 1.5)), "{:?}", env.position());
    // Up in the centred frame is row - 1 on the map; actions are clipped to
    // [-1, 1]. Four substeps reach y = 1.1; the fifth would touch the top
    // wall (y = 1) and is rejected, as are the rest.
    let out = env.step_action([0.0, 3.0], &mut rng(0));
    assert!(close(env.position(), Point::new(2.0, 1.1)), "{:?}", env.position());
    assert!(out.events.has(maze_event::HIT_WALL));
}

#[test]
fn reject_stops_at_the_wall_and_slide_moves_along_it() {
    // Free row 1 (y in 1..2); wall tiles above (row 0) and the centre wall at (2, 2).
    let world = maze(&ROOM);
    let start = Point::new(1.5, 1.75);
    // Up-right: y decreases on the map. Each substep moves (+0.1, -0.1).
    let mut reject = point_env(world.clone(), Noise::None, Dynamics::Reject, start);
    reject.reset(&mut rng(0));
    reject.step_action([1.0, 1.0], &mut rng(0));
    // Substeps 1..7 take the point to y = 1.05 (x = 2.2); the 8th would reach y = 0.95,
    // inside the top wall (which ends at y = 1): rejected, and so are the rest.
    let p = reject.position();
    assert!(close(p, Point::new(1.5 + 0.7, 1.75 - 0.7)), "reject: {p:?}");
    // Slide: x keeps moving after y is blocked.
    let mut slide = point_env(world, Noise::None, Dynamics::Slide, start);
    slide.reset(&mut rng(0));
    slide.step_action([1.0, 1.0], &mut rng(0));
    let q = slide.position();
    assert!(close(q, Point::new(1.5 + 1.0, 1.75 - 0.7)), "slide: {q:?}");
}

#[test]
fn scalar_noise_adds_one_sample_to_both_axes() {
    let world = maze(&["........", "........", "........", "........"]);
    let start = Point::new(4.0, 2.0);
    let mut env = point_env(world, Noise::Scalar(0.3), Dynamics::Reject, start);
    env.reset(&mut rng(0));
    let mut stream = rng(42);
    let mut copy = rng(42);
    let n: f64 = copy.sample(StandardNormal);
    env.step_action([0.2, -0.1], &mut stream);
    let ax = (0.2 + 0.3 * n).clamp(-1.0, 1.0);
    let ay = (-0.1 + 0.3 * n).clamp(-1.0, 1.0);
    // Map y is the negated frame y.
    let expected = Point::new(4.0 + ax, 2.0 - ay);
    assert!(
        (env.position() - expected).norm() < 1e-9,
        "{:?} vs {expected:?}",
        env.position()
    );
    // The stream advanced by exactly one normal sample.
    let next_env: f64 = stream.random();
    let next_copy: f64 = copy.random();
    assert_eq!(next_env, next_copy);
}

#[test]
fn per_axis_noise_draws_two_samples() {
    let world = maze(&["........", "........", "........", "........"]);
    let mut env = point_env(world, Noise::PerAxis(0.3), Dynamics::Reject, Point::new(4.0, 2.0));
    env.reset(&mut rng(0));
    let mut stream = rng(5);
    let mut copy = rng(5);
    let nx: f64 = copy.sample(StandardNormal);
    let ny: f64 = copy.sample(StandardNormal);
    env.step_action([0.0, 0.0], &mut stream);
    let expected = Point::new(4.0 + (0.3 * nx).clamp(-1.0, 1.0), 2.0 - (0.3 * ny).clamp(-1.0, 1.0));
    assert!((env.position() - expected).norm() < 1e-9);
}

#[test]
fn reset_anywhere_stays_in_free_tiles() {
    let world = maze(&ROOM);
    let mut env = PointMaze::new(
        world.clone(),
        point::PointSettings {
            frame: Frame::Centered,
            noise: Noise::Scalar(1.0),
            dynamics: Dynamics::Reject,
            substeps: 10,
            dt: 0.1,
            start: PointRule::UniformFree,
            goals: PointRule::UniformFree,
            goal_threshold: 0.7,
            max_steps: 500,
        },
    );
    let mut r = rng(3);
    let mut seen = std::collections::HashSet::new();
    for _ in 0..10_000 {
        env.reset(&mut r);
        let p = env.position();
        let tile = (p.x.floor() as u32, p.y.floor() as u32);
        assert!(!world.is_wall_tile(tile.0, tile.1), "{p:?} in a wall tile");
        assert!(!world.inside_wall(p));
        seen.insert(tile);
    }
    assert_eq!(seen.len(), world.free_tiles().len(), "every free tile is drawn");
}

#[test]
fn point_goal_is_reached_within_the_threshold() {
    let world = maze(&["........", "........", "........", "........"]);
    let mut env = point_env(world, Noise::None, Dynamics::Reject, Point::new(3.0, 3.5));
    env.reset(&mut rng(0));
    // Goal (3.5, 3.5): 0.5 away, inside 0.7.
    let out = env.step_action([0.0, 0.0], &mut rng(0));
    assert!(out.events.has(maze_event::REACH_GOAL));
    let mut d = [0.0; 2];
    env.goal(&mut d);
    assert_eq!(d, [3.5 - 4.0, 2.0 - 3.5]);
    assert!((env.signal(0) - 0.5).abs() < 1e-12);
}

#[test]
fn point_batch_matches_single_envs_on_one_stream() {
    let world = maze(&ROOM);
    let settings = point::PointSettings {
        frame: Frame::Centered,
        noise: Noise::Scalar(1.0),
        dynamics: Dynamics::Reject,
        substeps: 10,
        dt: 0.1,
        start: PointRule::UniformFree,
        goals: PointRule::UniformFree,
        goal_threshold: 0.7,
        max_steps: 1000,
    };
    let mut batch = PointBatch::new(world.clone(), settings.clone(), 4);
    let mut singles: Vec<PointMaze> = (0..4)
        .map(|_| PointMaze::new(world.clone(), settings.clone()))
        .collect();
    let (mut r1, mut r2) = (rng(11), rng(11));
    for (i, s) in singles.iter_mut().enumerate() {
        batch.reset(i, &mut r1);
        s.reset(&mut r2);
    }
    let mut out = vec![
        StepOut {
            events: Events::NONE,
            truncated: false,
            done: false
        };
        4
    ];
    for t in 0..200 {
        let actions: Vec<[f64; 2]> = (0..4).map(|i| [((t + i) % 3) as f64 - 1.0, 0.5]).collect();
        batch.step(&actions, &mut r1, &mut out);
        for (i, s) in singles.iter_mut().enumerate() {
            assert_eq!(s.step_action(actions[i], &mut r2), out[i]);
            assert_eq!(s.position(), batch.pos[i], "copy {i} at step {t}");
        }
    }
}

#[test]
fn slide_moves_the_first_frame_axis_first() {
    // SGM moves row then column. Map rows `....`, `..#.`, `....`, `....`;
    // from (row 1.95, col 0.95)... in map coordinates (x 0.95, y 1.95),
    // an action of (+1, +1) in the row_col frame with one substep of 0.1.
    let world = maze(&["....", "..#.", "....", "...."]);
    let settings = |frame| point::PointSettings {
        frame,
        noise: Noise::None,
        dynamics: Dynamics::Slide,
        substeps: 1,
        dt: 0.1,
        start: PointRule::Fixed(Point::new(1.95, 0.95)),
        goals: PointRule::Fixed(Point::new(3.5, 3.5)),
        goal_threshold: 0.1,
        max_steps: 10,
    };
    // row_col: row (map y) first: y 0.95 → 1.05 is free (tile (1, 1)), then
    // x 1.95 → 2.05 enters the wall tile (2, 1) and is rejected.
    let mut env = PointMaze::new(world.clone(), settings(Frame::RowCol));
    env.reset(&mut rng(0));
    env.step_action([1.0, 1.0], &mut rng(0));
    assert!(close(env.position(), Point::new(1.95, 1.05)), "{:?}", env.position());
    // Centred: x first: x 1.95 → 2.05 is free at y 0.95 (tile (2, 0)), then
    // y (down on the map for a negative frame y) 0.95 → 1.05 enters the wall.
    let mut env = PointMaze::new(world, settings(Frame::Centered));
    env.reset(&mut rng(0));
    env.step_action([1.0, -1.0], &mut rng(0));
    assert!(close(env.position(), Point::new(2.05, 0.95)), "{:?}", env.position());
}

/// A U-turn: the goal is two rows below the start, ten moves away.
const U_TURN: [&str; 5] = ["#######", "#S....#", "#####.#", "#G....#", "#######"];

#[test]
fn path_distance_goes_around_walls_where_goal_distance_cuts_through() {
    let mut env = GridMaze::new(
        maze(&U_TURN),
        Frame::Centered,
        TileRule::OneOf(vec![(1, 1)]),
        TileRule::OneOf(vec![(1, 3)]),
        100,
    );
    env.reset(&mut rng(0));
    assert_eq!(env.signal_names(), ["goal_distance", "path_distance", "step"]);
    assert_eq!(env.signal(0), 2.0, "Euclidean: two rows, through the wall");
    assert_eq!(env.signal(1), 10.0, "four right, two down, four left");
    env.step_move(3);
    assert_eq!(env.signal(0), 5f64.sqrt());
    assert_eq!(env.signal(1), 9.0);
    assert_eq!(env.signal(2), 1.0, "step");
    // A planner's subgoal replaces the goal: the distances follow it.
    let mut g = [0.0; 2];
    env.place((5, 1));
    env.goal(&mut g);
    // the tile (5, 3), in the centred frame of a 7 × 5 maze
    env.set_goal(&[5.5 - 3.5, -(3.5 - 2.5)]);
    assert_eq!(env.signal(1), 2.0);
    env.set_goal(&g);
    assert_eq!(env.signal(1), 6.0);
}

#[test]
fn path_distance_without_a_path_is_the_number_of_free_tiles() {
    let world = maze(&["#####", "#.#.#", "#####"]);
    let mut env = GridMaze::new(
        world,
        Frame::Centered,
        TileRule::OneOf(vec![(1, 1)]),
        TileRule::OneOf(vec![(3, 1)]),
        100,
    );
    env.reset(&mut rng(0));
    assert_eq!(env.signal(0), 2.0);
    assert_eq!(env.signal(1), 2.0, "two free tiles, no path between them");
}

#[test]
fn path_distance_respects_thin_walls() {
    // 3 × 2 tiles; a thin wall under the first two tiles of row 0 leaves the
    // way down only at the right.
    let m = spec::Maze {
        doc: None,
        width: 3,
        height: 2,
        layout: Layout::Walls {
            segments: vec![spec::Segment {
                from: spec::Point { x: 0.0, y: 1.0 },
                to: spec::Point { x: 2.0, y: 1.0 },
            }],
        },
        starts: vec![],
        goals: vec![],
        generator: None,
        objects: Vec::new(),
        passenger: None,
    };
    let world = Arc::new(MazeWorld::new(&m, 0.0));
    let mut env = GridMaze::new(
        world,
        Frame::Centered,
        TileRule::OneOf(vec![(0, 0)]),
        TileRule::OneOf(vec![(0, 1)]),
        100,
    );
    env.reset(&mut rng(0));
    assert_eq!(env.signal(0), 1.0);
    assert_eq!(env.signal(1), 5.0, "right, right, down, then left twice");
}

#[test]
fn point_path_distance_is_over_the_tiles_of_the_maze() {
    let mut env = PointMaze::new(
        maze(&U_TURN),
        point::PointSettings {
            frame: Frame::Centered,
            noise: Noise::None,
            dynamics: Dynamics::Reject,
            substeps: 10,
            dt: 0.1,
            start: PointRule::Fixed(Point::new(1.3, 1.7)),
            goals: PointRule::Fixed(Point::new(1.5, 3.5)),
            goal_threshold: 0.7,
            max_steps: 500,
        },
    );
    env.reset(&mut rng(0));
    assert!((env.signal(0) - 0.2f64.hypot(1.8)).abs() < 1e-12, "Euclidean");
    assert_eq!(env.signal(1), 10.0, "from tile (1, 1) to tile (1, 3), around the wall");
    // one step right (no noise): 1.0 further along row 1, into tile (2, 1)
    env.step_action([1.0, 0.0], &mut rng(0));
    assert!((env.position().x - 2.3).abs() < 1e-9);
    assert_eq!(env.signal(1), 9.0);
}
