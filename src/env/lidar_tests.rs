//! `lidar_nav` against hand-computed geometry: beam ranges, turning, the
//! forward sweep at thin walls, goals, and determinism.

use std::f64::consts::{FRAC_PI_2, PI};
use std::sync::Arc;

use rand::{Rng as _, SeedableRng};

use super::lidar::{lidar_event, wrap_angle, ArenaRule, LidarEnv, LidarSettings, Move, CONTROL_PERIOD};
use super::{Action, GoalEnv, Rng};
use crate::spec::{self, Obstacle};
use crate::world::{ArenaWorld, Point};

const FORWARD: usize = 3;
const CW: usize = 1;
const CCW: usize = 2;
const STOP: usize = 0;

fn p(x: f64, y: f64) -> spec::Point {
    spec::Point { x, y }
}

fn world(width: f64, height: f64, obstacles: Vec<Obstacle>) -> Arc<ArenaWorld> {
    Arc::new(
        ArenaWorld::new(&spec::Arena {
            doc: None,
            width,
            height,
            obstacles,
            robot: spec::Robot::BURGER,
            lidar: spec::Lidar::LDS_01,
            goals: spec::ArenaGoals::DEFAULT,
            start: None,
        })
        .expect("a valid arena"),
    )
}

fn settings(beams: usize) -> LidarSettings {
    LidarSettings {
        actions: vec![Move::Stop, Move::Clockwise, Move::CounterClockwise, Move::Forward],
        wheel_speed: 0.4,
        radius: 0.105,
        track: 0.16,
        beams,
        range_min: 0.12,
        range_max: 3.5,
        goals: ArenaRule::UniformFree { clearance: 0.3 },
        start: None,
        goal_threshold: 0.2,
        collision_distance: 0.13,
        max_steps: 500,
        noise: super::lidar::RobotNoise::default(),
        respawn: false,
    }
}

fn env(world: Arc<ArenaWorld>, settings: LidarSettings) -> LidarEnv {
    LidarEnv::new(world, settings).expect("valid settings")
}

fn step(e: &mut LidarEnv, a: usize, rng: &mut Rng) -> super::StepOut {
    e.step(Action::Discrete(a), rng)
}

#[test]
fn beams_read_the_border_at_known_distances_and_max_beyond_range() {
    let mut e = env(world(4.0, 3.0, vec![]), settings(4));
    e.place(1.0, 1.5, 0.0);
    // beam 0 ahead (+x), 1 left (+y), 2 behind, 3 right
    let want = [3.0, 1.5, 1.0, 1.5];
    for (got, want) in e.scan().iter().zip(want) {
        assert!((got - want).abs() < 1e-6, "{:?}", e.scan());
    }
    // beams turn with the robot
    e.place(1.0, 1.5, FRAC_PI_2);
    assert!((e.scan()[0] - 1.5).abs() < 1e-6 && (e.scan()[3] - 3.0).abs() < 1e-6);

    let mut far = env(world(10.0, 10.0, vec![]), settings(4));
    far.place(1.0, 5.0, 0.0);
    assert_eq!(far.scan()[0], 3.5, "9 m away reads the maximum range");
    assert_eq!(far.scan()[1], 3.5);
    assert!((far.scan()[2] - 1.0).abs() < 1e-6);
    // closer than the minimum range reads the minimum
    far.place(0.05, 5.0, PI);
    assert_eq!(far.scan()[0], 0.12);
}

#[test]
fn a_cylinder_and_a_box_are_seen_at_the_right_distance() {
    let obstacles = vec![
        Obstacle::Cylinder {
            centre: p(3.0, 1.5),
            radius: 0.25,
        },
        Obstacle::Box {
            centre: p(1.0, 2.5),
            size: p(1.0, 0.4),
        },
    ];
    let mut e = env(world(5.0, 3.0, obstacles), settings(360));
    e.place(1.0, 1.5, 0.0);
    assert!((e.scan()[0] - 1.75).abs() < 1e-6, "cylinder: {}", e.scan()[0]);
    // the box's lower face is at y = 2.3
    assert!((e.scan()[90] - 0.8).abs() < 1e-6, "box: {}", e.scan()[90]);
    // the beam at 120° meets the box's face near its left corner, (0.538, 2.3)
    let slant = 0.8 / (3f64.sqrt() / 2.0);
    assert!((e.scan()[120] - slant).abs() < 1e-6, "{}", e.scan()[120]);
    // the beam at 45° passes the box's corner (1.5, 2.3) and meets the border at (2.5, 3)
    assert!((e.scan()[45] - 1.5 * 2f64.sqrt()).abs() < 1e-6, "{}", e.scan()[45]);
    assert!((e.obstacle_distance() - 0.8).abs() < 1e-6);
    assert!((e.obstacle_heading() - FRAC_PI_2).abs() < 1e-9);
}

/// Where the left and right wheels touch the floor.
fn wheels_at(e: &LidarEnv) -> ((f64, f64), (f64, f64)) {
    let (x, y, theta) = e.pose();
    let half = e.settings().track / 2.0;
    let (nx, ny) = (-theta.sin() * half, theta.cos() * half);
    ((x + nx, y + ny), (x - nx, y - ny))
}

fn near(a: (f64, f64), b: (f64, f64)) -> bool {
    (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12
}

#[test]
fn a_turn_pivots_about_the_still_wheel_as_in_the_paper_and_stop_changes_nothing() {
    let mut rng = Rng::seed_from_u64(0);
    let mut e = env(world(4.0, 3.0, vec![]), settings(36));
    e.reset(&mut rng);
    e.place(2.0, 1.5, 0.3);
    // paper 003: ccw drives the right wheel only (lws 0, rws 0.4)
    let turn = 0.4 / 0.16 * CONTROL_PERIOD;
    let (left, _) = wheels_at(&e);
    step(&mut e, CCW, &mut rng);
    let (x, y, theta) = e.pose();
    assert!((theta - (0.3 + turn)).abs() < 1e-12, "{theta}");
    assert!(near(wheels_at(&e).0, left), "the left wheel stays where it was");
    let moved = ((x - 2.0).powi(2) + (y - 1.5).powi(2)).sqrt();
    // the centre moves on a circle of radius track / 2 about that wheel
    assert!((moved - 2.0 * 0.08 * (turn / 2.0).sin()).abs() < 1e-12, "{moved}");
    let mut obs = vec![0.0; e.observation_dim()];
    e.observe(&mut obs);
    assert_eq!(&obs[36..38], &[0.0, 1.0], "the past wheel speeds");
    // cw drives the left wheel only: the right one stays
    for _ in 0..2 {
        let (_, right) = wheels_at(&e);
        let before = e.pose().2;
        step(&mut e, CW, &mut rng);
        assert!(near(wheels_at(&e).1, right), "the right wheel stays where it was");
        let after = e.pose().2;
        assert!((before - turn - after).abs() < 1e-12, "{before} -> {after}");
    }

    let before = (e.pose(), e.scan().to_vec(), e.goal_distance());
    let out = step(&mut e, STOP, &mut rng);
    assert_eq!((e.pose(), e.scan().to_vec(), e.goal_distance()), before);
    assert!(!out.events.has(lidar_event::COLLIDE));
    assert_eq!(e.steps(), 4);
}

#[test]
fn forward_moves_wheel_speed_times_the_period_along_the_heading() {
    let mut rng = Rng::seed_from_u64(0);
    let mut e = env(world(4.0, 3.0, vec![]), settings(36));
    e.reset(&mut rng);
    e.place(1.0, 1.0, FRAC_PI_2);
    step(&mut e, FORWARD, &mut rng);
    let (x, y, _) = e.pose();
    assert!((x - 1.0).abs() < 1e-12 && (y - (1.0 + 0.4 * CONTROL_PERIOD)).abs() < 1e-12);
    let mut obs = vec![0.0; e.observation_dim()];
    e.observe(&mut obs);
    assert_eq!(&obs[36..38], &[1.0, 1.0], "the past wheel speeds");
}

/// Drives the robot forward, with some turns, from many random poses (fixed
/// seed) towards a thin wall that splits the arena: every run ends in `collide`, and the
/// robot's disc never crosses or enters the wall or the border.
fn never_through(collision_distance: f64) {
    let wall = Obstacle::Wall(spec::Segment {
        from: p(2.0, 0.0),
        to: p(2.0, 3.0),
    });
    let mut s = settings(72);
    s.collision_distance = collision_distance;
    let mut e = env(world(4.0, 3.0, vec![wall]), s);
    let mut rng = Rng::seed_from_u64(11);
    let mut draw = Rng::seed_from_u64(12);
    for run in 0..300 {
        e.reset(&mut rng);
        let x = draw.random_range(0.3..1.8);
        let y = draw.random_range(0.3..2.7);
        let theta = draw.random_range(-1.2..1.2);
        e.place(x, y, theta);
        let mut collided = false;
        for k in 0..200 {
            // mostly forward; turns move the robot too (about a wheel)
            let a = match draw.random_range(0..4) {
                0 if k % 2 == 0 => CW,
                1 if k % 2 == 0 => CCW,
                _ => FORWARD,
            };
            let out = step(&mut e, a, &mut rng);
            let (x, y, _) = e.pose();
            assert!(
                x + 0.105 <= 2.0 + 1e-9,
                "run {run}: the robot at x = {x} reaches into the wall"
            );
            assert!(
                e.world().clearance(Point::new(x, y)) >= 0.105 - 1e-6,
                "run {run}: overlaps at ({x}, {y})"
            );
            if out.events.has(lidar_event::COLLIDE) {
                collided = true;
                break;
            }
        }
        assert!(collided, "run {run}: driving into the wall never collided");
    }
}

#[test]
fn driving_into_a_thin_wall_collides_and_never_passes_it() {
    never_through(0.13);
}

#[test]
fn the_forward_sweep_stops_at_walls_even_when_the_scan_cannot_see_a_collision() {
    // below the LiDAR's minimum range: only the sweep can report the contact
    never_through(0.01);
}

#[test]
fn reaching_the_goal_fires_reach_goal() {
    let mut s = settings(36);
    s.goals = ArenaRule::Fixed(Point::new(2.01, 1.5));
    s.start = Some(Point::new(1.0, 1.5));
    let mut e = env(world(4.0, 3.0, vec![]), s);
    let mut rng = Rng::seed_from_u64(3);
    e.reset(&mut rng);
    assert_eq!(e.pose(), (1.0, 1.5, 0.0));
    assert!((e.goal_distance() - 1.01).abs() < 1e-12);
    let mut reached_at = None;
    for k in 1..=20 {
        let out = step(&mut e, FORWARD, &mut rng);
        assert!(!out.events.has(lidar_event::COLLIDE));
        if out.events.has(lidar_event::REACH_GOAL) {
            reached_at = Some(k);
            break;
        }
    }
    // 0.08 m a step: 1.01 − 0.08 k < 0.2 first at k = 11
    assert_eq!(reached_at, Some(11));
}

/// ROBOTIS's five actions by name, in its order (action 0 the fastest left turn).
fn robotis(beams: usize) -> LidarSettings {
    let mut s = settings(beams);
    s.actions = super::lidar::ROBOTIS_ACTIONS
        .iter()
        .map(|w| Move::from_name(w).expect("a ROBOTIS word"))
        .collect();
    s
}

#[test]
fn robotis_arcs_drive_at_0_15_m_s_and_turn_at_2_minus_a_times_0_75() {
    let mut rng = Rng::seed_from_u64(0);
    let mut e = env(world(4.0, 3.0, vec![]), robotis(36));
    e.reset(&mut rng);
    assert_eq!(e.signal(6), -1.0, "no action yet");
    for a in 0..5usize {
        let theta0 = 0.3;
        e.place(2.0, 1.5, theta0);
        step(&mut e, a, &mut rng);
        let (x, y, theta) = e.pose();
        let omega = (2.0 - a as f64) * 0.75;
        let turn = omega * CONTROL_PERIOD;
        assert!((theta - (theta0 + turn)).abs() < 1e-12, "a {a}: θ {theta}");
        // the arc's chord: 0.15 T straight, else radius 0.15 / ω
        let (ahead, left) = if omega == 0.0 {
            (0.15 * CONTROL_PERIOD, 0.0)
        } else {
            let r = 0.15 / omega;
            (r * turn.sin(), r * (1.0 - turn.cos()))
        };
        let (dx, dy) = (
            ahead * theta0.cos() - left * theta0.sin(),
            ahead * theta0.sin() + left * theta0.cos(),
        );
        assert!((x - 2.0 - dx).abs() < 1e-12 && (y - 1.5 - dy).abs() < 1e-12, "a {a}");
        assert_eq!(e.signal(6), a as f64, "the action signal");
    }
    // straight: 0.03 m a step exactly
    e.place(1.0, 1.5, 0.0);
    step(&mut e, 2, &mut rng);
    assert!((e.pose().0 - 1.03).abs() < 1e-12);
}

#[test]
fn respawn_draws_a_new_goal_and_the_episode_goes_on() {
    let mut s = robotis(36);
    s.respawn = true;
    let mut e = env(world(4.0, 3.0, vec![]), s.clone());
    let mut rng = Rng::seed_from_u64(5);
    e.reset(&mut rng);
    assert!(
        (e.signal(7) - e.goal_distance()).abs() < 1e-12,
        "spawn distance at the reset"
    );
    let (x, y, _) = e.pose();
    // a goal 0.05 m ahead: the next straight step reaches it
    e.place(x.clamp(1.0, 3.0), y.clamp(1.0, 2.0), 0.0);
    let (x, y, _) = e.pose();
    e.set_goal(&[x + 0.05, y]);
    let out = step(&mut e, 2, &mut rng);
    assert!(out.events.has(lidar_event::REACH_GOAL) && !out.truncated && !out.done);
    let mut goal = [0.0; 2];
    e.goal(&mut goal);
    assert!((goal[0] - (x + 0.05)).abs() + (goal[1] - y).abs() > 1e-9, "a new goal");
    assert!(e.goal_distance() > 0.2, "away from the robot: {}", e.goal_distance());
    assert_eq!(e.signal(7), e.goal_distance(), "its spawn distance");
    // without respawn the goal stays
    s.respawn = false;
    let mut still = env(world(4.0, 3.0, vec![]), s.clone());
    still.reset(&mut rng);
    still.place(2.0, 1.5, 0.0);
    still.set_goal(&[2.05, 1.5]);
    assert!(step(&mut still, 2, &mut rng).events.has(lidar_event::REACH_GOAL));
    still.goal(&mut goal);
    assert_eq!(goal, [2.05, 1.5]);
    // a fixed goal cannot respawn
    s.respawn = true;
    s.goals = ArenaRule::Fixed(Point::new(2.0, 1.5));
    let err = LidarEnv::new(world(4.0, 3.0, vec![]), s).expect_err("refused");
    assert!(err.contains("respawn"), "{err}");
}

#[test]
fn timeout_at_max_steps() {
    let mut s = settings(8);
    s.max_steps = 3;
    let mut e = env(world(4.0, 3.0, vec![]), s);
    let mut rng = Rng::seed_from_u64(3);
    e.reset(&mut rng);
    assert!(!step(&mut e, STOP, &mut rng).truncated);
    assert!(!step(&mut e, STOP, &mut rng).truncated);
    let out = step(&mut e, STOP, &mut rng);
    assert!(out.truncated && out.events.has(lidar_event::TIMEOUT));
    // an action the env does not have changes nothing
    let before = (e.pose(), e.steps());
    assert_eq!(step(&mut e, 9, &mut rng).events, super::Events::NONE);
    assert_eq!((e.pose(), e.steps()), before);
}

#[test]
fn the_observation_follows_the_reference_layout() {
    let mut s = settings(360);
    s.goals = ArenaRule::Fixed(Point::new(1.0, 2.5));
    let mut e = env(world(4.0, 3.0, vec![]), s);
    let mut rng = Rng::seed_from_u64(5);
    e.reset(&mut rng);
    e.place(1.0, 1.5, 0.0);
    assert_eq!(e.observation_dim(), 366);
    let mut obs = vec![f64::NAN; 366];
    e.observe(&mut obs);
    assert!((obs[0] - 3.0 / 3.5).abs() < 1e-9, "beam 0 / max range");
    assert_eq!(&obs[360..362], &[0.0, 0.0], "no past action after a reset");
    assert!((obs[362] - 0.5).abs() < 1e-12, "goal straight left: heading π/2, / π");
    assert!((obs[363] - 1.0 / 5.0).abs() < 1e-12, "1 m over the 5 m diagonal");
    assert!((obs[364] - 1.0 / 3.5).abs() < 1e-9, "nearest: the border 1 m behind");
    assert!((obs[365] - 0.5).abs() < 1e-12, "beam 180 of 360");
    assert!((e.signal(3) - PI).abs() < 1e-12, "obstacle heading π, in (−π, π]");
}

#[test]
fn headings_wrap_into_minus_pi_exclusive_to_pi() {
    for a in [-PI, PI, 3.0 * PI, -3.0 * PI, 0.0, 7.0, -7.0, 1e-300, -1e-300] {
        let w = wrap_angle(a);
        assert!(w > -PI && w <= PI, "{a} -> {w}");
        assert!(((w - a) / (2.0 * PI)).round() * 2.0 * PI - (w - a) < 1e-9);
    }
    assert_eq!(wrap_angle(-PI), PI);
}

fn episode(seed: u64) -> Vec<Vec<f64>> {
    let cylinder = Obstacle::Cylinder {
        centre: p(2.0, 1.5),
        radius: 0.3,
    };
    let mut e = env(world(4.0, 3.0, vec![cylinder]), settings(90));
    let mut rng = Rng::seed_from_u64(seed);
    let mut policy = Rng::seed_from_u64(99);
    e.reset(&mut rng);
    let mut out = Vec::new();
    for _ in 0..120 {
        let mut obs = vec![0.0; e.observation_dim()];
        e.observe(&mut obs);
        out.push(obs);
        let a = policy.random_range(0..4);
        if step(&mut e, a, &mut rng).events.has(lidar_event::COLLIDE) {
            e.reset(&mut rng);
        }
    }
    out
}

#[test]
fn the_same_seed_gives_the_same_observations() {
    let a = episode(21);
    assert_eq!(a, episode(21));
    let b = episode(22);
    assert_ne!(a[0], b[0], "another seed starts elsewhere");
}

#[test]
fn uniform_starts_and_goals_keep_their_clearance() {
    let obstacles = vec![
        Obstacle::Box {
            centre: p(1.0, 1.0),
            size: p(0.5, 0.5),
        },
        Obstacle::Cylinder {
            centre: p(3.0, 2.0),
            radius: 0.4,
        },
    ];
    let mut e = env(world(4.0, 3.0, obstacles), settings(8));
    let mut rng = Rng::seed_from_u64(1);
    let mut goal = [0.0; 2];
    for _ in 0..200 {
        e.reset(&mut rng);
        let (x, y, theta) = e.pose();
        assert!(e.world().clearance(Point::new(x, y)) >= 0.13);
        assert!(theta > -PI && theta <= PI);
        e.goal(&mut goal);
        assert!(e.world().clearance(Point::new(goal[0], goal[1])) >= 0.3);
        assert!(e.goal_distance() > 0.2);
        assert!(e.goal_is_free(&goal));
    }
}

#[test]
fn settings_no_episode_can_use_are_refused() {
    let mut s = settings(8);
    s.actions.clear();
    assert!(LidarEnv::new(world(4.0, 3.0, vec![]), s).is_err());
    let mut s = settings(8);
    s.range_min = 4.0;
    assert!(LidarEnv::new(world(4.0, 3.0, vec![]), s).is_err());
    let mut s = settings(8);
    s.goals = ArenaRule::UniformFree { clearance: 2.0 };
    assert!(
        LidarEnv::new(world(4.0, 3.0, vec![]), s).is_err(),
        "no point 2 m from a 3 m wide border"
    );
}

/// The LiDAR sweep against one parry ray cast per beam, on 3,000 random poses (inside
/// obstacles too) in an arena of boxes, thin walls, cylinders and moving cylinders, for 360
/// and 37 beams: every beam agrees to 1e-9 m.
#[test]
fn the_beam_sweep_matches_parry_ray_casts() {
    let obstacles = vec![
        Obstacle::Box {
            centre: p(1.9, 0.6),
            size: p(0.15, 1.0),
        },
        Obstacle::Box {
            centre: p(3.2, 0.15),
            size: p(2.75, 0.15),
        },
        Obstacle::Box {
            centre: p(4.0, 2.0),
            size: p(0.6, 0.6),
        },
        Obstacle::Wall(spec::Segment {
            from: p(0.5, 2.5),
            to: p(2.5, 1.5),
        }),
        Obstacle::Wall(spec::Segment {
            from: p(4.5, 0.2),
            to: p(4.5, 1.4),
        }),
        Obstacle::Cylinder {
            centre: p(3.0, 2.2),
            radius: 0.15,
        },
        Obstacle::Moving {
            centre: p(1.0, 1.0),
            radius: 0.12,
            motion: spec::Motion::Orbit {
                centre: p(2.5, 1.5),
                rate: 0.5,
            },
        },
    ];
    let w = world(5.09, 2.94, obstacles);
    let mut rng = Rng::seed_from_u64(21);
    for beams in [360, 37] {
        let mut fast = env(w.clone(), settings(beams));
        let mut slow = env(w.clone(), settings(beams));
        slow.set_reference_beams(true);
        fast.reset(&mut Rng::seed_from_u64(0));
        slow.reset(&mut Rng::seed_from_u64(0));
        let mut worst: f64 = 0.0;
        for _ in 0..3_000 {
            let (x, y, th) = (
                rng.random_range(0.0..5.09),
                rng.random_range(0.0..2.94),
                rng.random_range(-PI..PI),
            );
            fast.place(x, y, th);
            slow.place(x, y, th);
            for (a, b) in fast.scan().iter().zip(slow.scan()) {
                worst = worst.max((a - b).abs());
            }
            assert!((fast.obstacle_distance() - slow.obstacle_distance()).abs() < 1e-9);
        }
        assert!(worst < 1e-9, "{beams} beams: the sweep differs from parry by {worst}");
    }
}
