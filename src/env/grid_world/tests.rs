//! Conformance of `grid_world` with MiniGrid, gym Taxi and Sokoban: scripted
//! action sequences on DoorKey-5x5, KeyCorridorS3R1, Taxi and a Sokoban
//! level against hand-derived outcomes, and the generators' layouts.

use std::sync::Arc;

use super::event as ev;
use super::generators::{self, Generator};
use super::layout::{Cell, Layout, Task};
use super::observe::{self, Observation};
use super::{GoalEnv, GridWorld, Motion, Rider, Source};
use crate::spec::{Colour, DoorState};

const YELLOW_LOCKED: Cell = Cell::Door(Colour::Yellow, DoorState::Locked);

/// Egocentric actions.
const LEFT: usize = 0;
const RIGHT: usize = 1;
const FORWARD: usize = 2;
const PICKUP: usize = 3;
const DROP: usize = 4;
const TOGGLE: usize = 5;
const DONE: usize = 6;

/// Compass actions.
const UP: usize = 0;
const DOWN: usize = 1;
const WEST: usize = 2;
const EAST: usize = 3;
const C_PICKUP: usize = 4;
const C_DROP: usize = 5;

/// A layout from rows: `#` wall, `.` floor, `K` yellow key, `D` yellow locked
/// door, `G` goal, `$` box, `T` target, `*` box on a target, `L` lava.
fn rows(rows: &[&str], task: Task) -> Layout {
    let (w, h) = (rows[0].len(), rows.len());
    let mut l = Layout::open(w, h, task);
    for (r, row) in rows.iter().enumerate() {
        for (c, b) in row.bytes().enumerate() {
            let i = l.index(c, r);
            l.cells[i] = match b {
                b'#' => Cell::Wall,
                b'K' => Cell::Key(Colour::Yellow),
                b'D' => YELLOW_LOCKED,
                b'G' => Cell::Goal,
                b'$' | b'*' => Cell::Box,
                b'L' => Cell::Lava,
                _ => Cell::Empty,
            };
            l.target[i] = b == b'T' || b == b'*';
        }
    }
    l
}

fn world(layout: Layout, motion: Motion, start: (usize, usize), dir: u8) -> GridWorld {
    let mut env = GridWorld::new(
        Source::Fixed(Arc::new(layout)),
        motion,
        Observation::Symbolic,
        Some(250),
    );
    env.place(start, dir);
    env
}

/// DoorKey-5x5 as MiniGrid lays it out with splitIdx 2, the door in row 2,
/// the key at (1, 3) and the agent at (1, 1).
fn door_key_5() -> Layout {
    rows(&["#####", "#.#.#", "#.D.#", "#K.G#", "#####"], Task::ReachGoal)
}

#[test]
fn door_key_locked_door_stays_shut_without_the_key() {
    let mut env = world(door_key_5(), Motion::Egocentric, (1, 1), 1);
    assert!(!env.step_action(FORWARD).events.has(ev::INVALID));
    assert_eq!(env.agent(), ((1, 2), 1));
    // Facing south, `left` turns east: towards the door.
    env.step_action(LEFT);
    assert_eq!(env.agent().1, 0);
    let out = env.step_action(TOGGLE);
    assert!(out.events.has(ev::INVALID) && !out.events.has(ev::OPEN_DOOR));
    assert_eq!(env.cell(env.layout().index(2, 2)), YELLOW_LOCKED);
    let out = env.step_action(FORWARD);
    assert!(out.events.has(ev::HIT_WALL));
    assert_eq!(env.agent().0, (1, 2), "a locked door is not walked through");
}

#[test]
fn door_key_solved_by_its_script() {
    let mut env = world(door_key_5(), Motion::Egocentric, (1, 1), 1);
    let script = [
        (FORWARD, None),
        (PICKUP, Some(ev::PICKUP_KEY)),
        (LEFT, None),
        (TOGGLE, Some(ev::OPEN_DOOR)),
        (FORWARD, None),
        (FORWARD, None),
        (RIGHT, None),
        (FORWARD, Some(ev::REACH_GOAL)),
    ];
    for (k, (action, event)) in script.iter().enumerate() {
        let out = env.step_action(*action);
        if let Some(e) = event {
            assert!(out.events.has(*e), "step {k}: expected event {e}, got {:?}", out.events);
        }
        assert!(
            !out.events.has(ev::INVALID),
            "step {k}: action {action} changed nothing"
        );
        assert_eq!(out.done, k == script.len() - 1, "step {k}");
    }
    assert_eq!(env.agent().0, (3, 3));
    assert_eq!(env.carrying(), Some(Cell::Key(Colour::Yellow)));
    assert_eq!(
        env.cell(env.layout().index(2, 2)),
        Cell::Door(Colour::Yellow, DoorState::Open)
    );
    // MiniGrid's success reward reads these signals: 1 - 0.9 · 8 / 250.
    assert_eq!((env.signal(5), env.signal(6)), (8.0, 250.0));
    assert_eq!(env.signal(0), 5.0, "carrying a key (MiniGrid type 5)");
}

#[test]
fn pickup_fails_facing_a_wall_and_drop_needs_an_empty_tile() {
    let mut env = world(door_key_5(), Motion::Egocentric, (1, 1), 3);
    let out = env.step_action(PICKUP);
    assert!(out.events.has(ev::INVALID));
    assert_eq!(env.carrying(), None);
    let out = env.step_action(DROP);
    assert!(out.events.has(ev::INVALID), "nothing to drop");
    assert!(env.step_action(DONE).events.has(ev::INVALID));
    // Pick the key up from (1, 2) facing south, then drop it back in front.
    env.place((1, 2), 1);
    assert!(env.step_action(PICKUP).events.has(ev::PICKUP_KEY));
    assert!(env.step_action(PICKUP).events.has(ev::INVALID), "one object carried");
    env.step_action(RIGHT); // west: a wall
    assert!(env.step_action(DROP).events.has(ev::INVALID), "no drop into a wall");
    env.step_action(LEFT); // south again
    assert!(env.step_action(DROP).events.has(ev::DROP_KEY));
    assert_eq!(env.cell(env.layout().index(1, 3)), Cell::Key(Colour::Yellow));
}

#[test]
fn a_key_of_another_colour_does_not_unlock() {
    let mut layout = door_key_5();
    let key = layout.index(1, 3);
    layout.cells[key] = Cell::Key(Colour::Red);
    let mut env = world(layout, Motion::Egocentric, (1, 2), 1);
    assert!(env.step_action(PICKUP).events.has(ev::PICKUP_KEY));
    env.step_action(LEFT);
    assert!(env.step_action(TOGGLE).events.has(ev::INVALID));
    assert_eq!(env.cell(env.layout().index(2, 2)), YELLOW_LOCKED);
}

#[test]
fn lava_ends_the_episode() {
    let layout = rows(&["#####", "#.L.#", "#####"], Task::ReachGoal);
    let mut env = world(layout, Motion::Egocentric, (1, 1), 0);
    let out = env.step_action(FORWARD);
    assert!(out.events.has(ev::LAVA) && out.done);
}

#[test]
fn key_corridor_s3r1_by_script() {
    let mut rng = crate::rng::stream(7, 0);
    let layout = generators::key_corridor(3, 1, &mut rng);
    assert_eq!((layout.width, layout.height), (7, 3));
    let at = |c, r| layout.index(c, r);
    let (Cell::Key(key), Cell::Ball(ball)) = (layout.cells[at(1, 1)], layout.cells[at(5, 1)]) else {
        panic!("key and ball where S3R1 puts them: {:?}", layout.cells);
    };
    assert_eq!(layout.cells[at(4, 1)], Cell::Door(key, DoorState::Locked));
    assert!(matches!(layout.cells[at(2, 1)], Cell::Door(_, DoorState::Closed)));
    assert_eq!(layout.start, vec![at(3, 1)]);
    assert!(matches!(layout.start_dir, Some(1 | 3)), "facing a wall, not a door");
    assert_eq!(layout.task, Task::PickupBall(ball));
    let mut env = GridWorld::new(
        Source::Fixed(Arc::new(layout)),
        Motion::Egocentric,
        Observation::Symbolic,
        None,
    );
    env.place((3, 1), 3);
    let script = [
        (RIGHT, None),                 // east, the locked door
        (TOGGLE, Some(ev::INVALID)),   // no key
        (LEFT, None),                  // north
        (LEFT, None),                  // west, the closed door
        (TOGGLE, Some(ev::OPEN_DOOR)), //
        (FORWARD, None),               // onto the door tile (2, 1)
        (FORWARD, Some(ev::HIT_WALL)), // the key blocks the way
        (PICKUP, Some(ev::PICKUP_KEY)),
        (RIGHT, None),
        (RIGHT, None), // east
        (FORWARD, None),
        (TOGGLE, Some(ev::OPEN_DOOR)),
        (FORWARD, None),                // onto the unlocked door (4, 1)
        (PICKUP, Some(ev::INVALID)),    // still holding the key
        (LEFT, None),                   // north: a wall
        (DROP, Some(ev::INVALID)),      // no drop into a wall
        (LEFT, None),                   // west: (3, 1) is free
        (DROP, Some(ev::DROP_KEY)),     //
        (RIGHT, None),                  //
        (RIGHT, None),                  // east: the ball
        (PICKUP, Some(ev::REACH_GOAL)), // the task
    ];
    for (k, (action, event)) in script.iter().enumerate() {
        let out = env.step_action(*action);
        if let Some(e) = event {
            assert!(out.events.has(*e), "step {k}: expected event {e}, got {:?}", out.events);
        }
        assert_eq!(out.done, k == script.len() - 1, "step {k}");
    }
    assert_eq!(env.carrying(), Some(Cell::Ball(ball)));
    assert_eq!(
        Generator::KeyCorridor { room: 3, rows: 1 }.max_steps(),
        270,
        "MiniGrid's 30 · s²"
    );
}

/// Taxi with the passenger at R going to G.
fn taxi_at(tile: (usize, usize)) -> GridWorld {
    let mut env = world(generators::taxi(), Motion::Compass, tile, 0);
    env.set_passenger(Rider::At(0), 1);
    env
}

#[test]
fn taxi_walls_are_gyms() {
    let mut env = taxi_at((1, 0));
    assert!(
        env.step_action(EAST).events.has(ev::HIT_WALL),
        "| between columns 1 and 2 of row 0"
    );
    assert_eq!(env.agent().0, (1, 0));
    env.place((0, 3), 0);
    assert!(env.step_action(EAST).events.has(ev::HIT_WALL));
    env.place((0, 2), 0);
    assert!(!env.step_action(EAST).events.has(ev::HIT_WALL));
    assert_eq!(env.agent().0, (1, 2));
    env.place((4, 4), 0);
    assert!(env.step_action(DOWN).events.has(ev::HIT_WALL));
    assert!(env.step_action(EAST).events.has(ev::HIT_WALL));
}

#[test]
fn taxi_pickup_only_on_the_passengers_depot() {
    let mut env = taxi_at((0, 4)); // Y, not the passenger's R
    assert!(env.step_action(C_PICKUP).events.has(ev::INVALID));
    assert_eq!(env.rider(), Rider::At(0));
    env.place((1, 0), 0); // next to R, not on it
    assert!(env.step_action(C_PICKUP).events.has(ev::INVALID));
    assert!(env.step_action(C_DROP).events.has(ev::INVALID), "nobody to drop");
    env.step_action(WEST);
    let out = env.step_action(C_PICKUP);
    assert!(out.events.has(ev::PICKUP_PASSENGER));
    assert_eq!(env.rider(), Rider::InTaxi);
    assert_eq!(env.signal(3), 1.0);
    assert!(env.step_action(C_PICKUP).events.has(ev::INVALID), "already aboard");
    // R → G: down, down, 4 × east, up, up.
    for a in [DOWN, DOWN, EAST, EAST, EAST, EAST, UP, UP] {
        let out = env.step_action(a);
        assert!(!out.events.has(ev::HIT_WALL), "{:?}", env.agent());
    }
    assert_eq!(env.agent().0, (4, 0));
    let out = env.step_action(C_DROP);
    assert!(out.events.has(ev::DROPOFF_PASSENGER) && out.events.has(ev::REACH_GOAL) && out.done);
}

#[test]
fn taxi_dropoff_at_another_depot_leaves_the_passenger_there() {
    let mut env = taxi_at((0, 0));
    env.step_action(C_PICKUP);
    env.place((0, 4), 0); // Y
    let out = env.step_action(C_DROP);
    assert!(out.events.has(ev::DROPOFF_PASSENGER) && !out.events.has(ev::REACH_GOAL) && !out.done);
    assert_eq!(env.rider(), Rider::At(2));
    env.place((2, 2), 0);
    env.step_action(C_PICKUP);
    assert!(env.step_action(C_DROP).events.has(ev::INVALID), "not a depot");
}

#[test]
fn taxi_draws_two_different_depots() {
    let mut env = GridWorld::new(
        Source::Generated(Generator::Taxi),
        Motion::Compass,
        Observation::Symbolic,
        None,
    );
    let mut rng = crate::rng::stream(3, 0);
    let mut pairs = std::collections::BTreeSet::new();
    for _ in 0..500 {
        env.reset(&mut rng);
        let Rider::At(from) = env.rider() else {
            panic!("no passenger")
        };
        assert_ne!(from, env.destination);
        pairs.insert((from, env.destination));
    }
    assert_eq!(pairs.len(), 12, "every ordered pair of the 4 depots");
}

/// A Sokoban level: boxes at (2, 2) and (3, 2), targets at (4, 2) and (5, 3).
fn sokoban_level() -> Layout {
    rows(&["#######", "#.....#", "#.$$T.#", "#....T#", "#######"], Task::Solve)
}

#[test]
fn sokoban_a_box_is_not_pushed_into_a_box_or_a_wall() {
    let mut env = world(sokoban_level(), Motion::Compass, (1, 2), 0);
    let out = env.step_action(EAST);
    assert!(out.events.has(ev::HIT_WALL) && !out.events.has(ev::PUSH_BOX));
    assert_eq!(env.agent().0, (1, 2));
    let l = env.layout().clone();
    assert_eq!(env.cell(l.index(2, 2)), Cell::Box);
    assert_eq!(env.cell(l.index(3, 2)), Cell::Box);
    // Push (2, 2) up against the top wall, then once more: it stays.
    env.place((2, 3), 0);
    assert!(env.step_action(UP).events.has(ev::PUSH_BOX));
    assert_eq!(env.cell(l.index(2, 1)), Cell::Box);
    let out = env.step_action(UP);
    assert!(out.events.has(ev::HIT_WALL));
    assert_eq!(env.agent().0, (2, 2));
}

#[test]
fn sokoban_boxes_on_and_off_targets_and_the_solution() {
    // (2, 2) down out of the way, (3, 2) east onto its target.
    let mut env = world(sokoban_level(), Motion::Compass, (1, 2), 0);
    for a in [UP, EAST] {
        assert!(!env.step_action(a).events.has(ev::PUSH_BOX));
    }
    assert!(env.step_action(DOWN).events.has(ev::PUSH_BOX)); // (2, 2) → (2, 3)
    let out = env.step_action(EAST); // (3, 2) → (4, 2)
    assert!(out.events.has(ev::PLACE_BOX) && !out.done, "{:?}", out.events);
    assert_eq!((env.signal(1), env.signal(2)), (1.0, 2.0));
    let mut off = env.clone();
    let out = off.step_action(EAST); // (4, 2) → (5, 2): off its target
    assert!(out.events.has(ev::UNPLACE_BOX) && out.events.has(ev::PUSH_BOX));
    assert_eq!(off.signal(1), 0.0);
    // Round to (1, 3), then push (2, 3) east three times onto (5, 3).
    for a in [WEST, WEST, DOWN] {
        assert!(!env.step_action(a).events.has(ev::PUSH_BOX), "{:?}", env.agent());
    }
    assert_eq!(env.agent().0, (1, 3));
    for k in 0..3 {
        let out = env.step_action(EAST);
        assert!(out.events.has(ev::PUSH_BOX));
        assert_eq!(out.events.has(ev::REACH_GOAL), k == 2);
        assert_eq!(out.done, k == 2);
    }
    assert_eq!(env.signal(1), 2.0);
}

#[test]
fn door_key_layouts_are_minigrids() {
    let mut rng = crate::rng::stream(11, 0);
    for size in [5, 6, 8, 16] {
        let mut doors = std::collections::BTreeSet::new();
        for _ in 0..3000 {
            let l = generators::door_key(size, &mut rng);
            let at = |c, r| l.cells[l.index(c, r)];
            assert_eq!(at(size - 2, size - 2), Cell::Goal);
            let split = (2..size - 2)
                .find(|&c| (0..size).all(|r| matches!(at(c, r), Cell::Wall | Cell::Door(..))))
                .unwrap();
            let door = (1..size - 2)
                .find(|&r| at(split, r) == YELLOW_LOCKED)
                .expect("a locked yellow door");
            doors.insert((split, door));
            for r in 0..size {
                assert!(r == door || at(split, r) == Cell::Wall, "a wall column with one door");
            }
            let key = (0..l.cells.len())
                .find(|&i| l.cells[i] == Cell::Key(Colour::Yellow))
                .unwrap();
            let (start, dir) = (l.start[0], l.start_dir.unwrap());
            assert!(key % size < split && start % size < split && key != start && dir < 4);
            assert_eq!(l.cells[start], Cell::Empty);
        }
        let expected = (size - 4) * (size - 3);
        assert_eq!(
            doors.len(),
            expected,
            "every split column and door row of DoorKey-{size}"
        );
    }
}

#[test]
fn key_corridor_layouts_connect_every_room() {
    let mut rng = crate::rng::stream(5, 0);
    for (s, r) in [(3, 1), (3, 2), (4, 3), (5, 3), (6, 3)] {
        for _ in 0..50 {
            let l = generators::key_corridor(s, r, &mut rng);
            assert_eq!((l.width, l.height), (2 * (s - 1) + s, (s - 1) * r + 1));
            let counts = l.counts();
            assert_eq!((counts[0], counts[1]), (1, 1));
            assert!(counts[2] <= Generator::KeyCorridor { room: s, rows: r }.capacity()[2]);
            let locked = l
                .cells
                .iter()
                .filter(|c| matches!(c, Cell::Door(_, DoorState::Locked)))
                .count();
            assert_eq!(locked, 1);
            // Every floor tile is reached from the start through doors.
            let mut seen = vec![false; l.cells.len()];
            let mut stack = vec![l.start[0]];
            while let Some(i) = stack.pop() {
                if std::mem::replace(&mut seen[i], true) {
                    continue;
                }
                for d in [1isize, -1, l.width as isize, -(l.width as isize)] {
                    let j = i.wrapping_add_signed(d);
                    if j < l.cells.len() && !matches!(l.cells[j], Cell::Wall) {
                        stack.push(j);
                    }
                }
            }
            assert!((0..l.cells.len()).all(|i| seen[i] || l.cells[i] == Cell::Wall));
        }
    }
}

#[test]
fn sokoban_levels_are_unsolved_with_a_target_per_box() {
    let mut rng = crate::rng::stream(9, 0);
    for _ in 0..200 {
        let l = generators::sokoban(7, 7, 2, &mut rng);
        let boxes: Vec<usize> = (0..l.cells.len()).filter(|&i| l.cells[i] == Cell::Box).collect();
        assert_eq!(boxes.len(), 2);
        assert_eq!(l.target.iter().filter(|&&t| t).count(), 2);
        assert!(boxes.iter().any(|&b| !l.target[b]));
        assert_eq!(l.cells[l.start[0]], Cell::Empty);
    }
}

#[test]
fn generated_layouts_repeat_for_a_seed() {
    for g in [
        Generator::DoorKey { size: 8 },
        Generator::KeyCorridor { room: 4, rows: 3 },
        Generator::Sokoban {
            width: 8,
            height: 8,
            boxes: 3,
        },
    ] {
        let a = g.generate(&mut crate::rng::stream(4, 1));
        let b = g.generate(&mut crate::rng::stream(4, 1));
        assert_eq!(a, b);
        assert_ne!(a, g.generate(&mut crate::rng::stream(5, 1)));
    }
}

#[test]
fn egocentric_view_of_door_key_by_hand() {
    let env = world(door_key_5(), Motion::Egocentric, (1, 1), 1);
    let mut view = [0u8; 7 * 7 * 3];
    observe::egocentric(&env, 7, &mut view);
    let cell = |x: usize, y: usize| {
        [
            view[(x * 7 + y) * 3],
            view[(x * 7 + y) * 3 + 1],
            view[(x * 7 + y) * 3 + 2],
        ]
    };
    assert_eq!(cell(3, 6), [1, 0, 0], "the agent's own tile, nothing carried");
    assert_eq!(cell(3, 5), [1, 0, 0], "the tile in front");
    assert_eq!(cell(3, 4), [5, 4, 0], "the yellow key two ahead");
    assert_eq!(
        cell(2, 5),
        [4, 4, 2],
        "the locked yellow door ahead-left (east of a south-facing agent)"
    );
    assert_eq!(cell(4, 6), [2, 5, 0], "the wall on the agent's right (west)");
    assert_eq!(cell(1, 5), [0, 0, 0], "hidden behind the wall column");
    assert_eq!(cell(3, 3), [2, 5, 0], "the bottom wall three ahead");
    assert_eq!(cell(3, 2), [0, 0, 0], "nothing is seen past a wall");
}

#[test]
fn symbolic_observation_tracks_objects() {
    let mut env = world(door_key_5(), Motion::Egocentric, (1, 2), 1);
    assert_eq!(env.observation_dim(), observe::HEAD + 2 * observe::SLOT);
    let mut obs = vec![0.0; env.observation_dim()];
    env.observe(&mut obs);
    assert_eq!(&obs[..2], &[0.3, 0.5]);
    assert_eq!(obs[3], 1.0, "facing south");
    assert_eq!(obs[6], 1.0, "carrying nothing");
    assert_eq!(&obs[11..16], &[1.0, 0.3, 0.7, 0.0, 0.8], "the key on (1, 3), yellow");
    assert_eq!(&obs[16..21], &[1.0, 0.5, 0.5, 1.0, 0.8], "the locked door");
    env.step_action(PICKUP);
    env.observe(&mut obs);
    assert_eq!(obs[7], 1.0, "carrying a key");
    assert_eq!(
        &obs[11..16],
        &[1.0, 0.3, 0.5, 1.0, 0.8],
        "the key carried, at the agent"
    );
}

#[test]
fn pixels_draw_the_agent_and_the_walls() {
    let mut env = GridWorld::new(
        Source::Fixed(Arc::new(door_key_5())),
        Motion::Egocentric,
        Observation::Pixels { width: 50, height: 50 },
        None,
    );
    env.place((1, 1), 0);
    let mut img = vec![0.0; env.observation_dim()];
    env.observe(&mut img);
    let px = |x: usize, y: usize| {
        [
            img[(y * 50 + x) * 3],
            img[(y * 50 + x) * 3 + 1],
            img[(y * 50 + x) * 3 + 2],
        ]
    };
    let grey = 100.0 / 255.0;
    assert_eq!(px(5, 5), [grey, grey, grey], "wall tile (0, 0)");
    assert_eq!(px(15, 15), [1.0, 0.0, 0.0], "the agent's centre");
    assert_eq!(
        px(10, 10),
        [0.0, 0.0, 0.0],
        "the corner of the agent's tile, outside its triangle"
    );
    assert_eq!(px(35, 35), [0.0, 1.0, 0.0], "the goal");
}

#[test]
fn kept_observations_equal_the_reference_drawn_from_scratch() {
    use rand::Rng as _;
    let kinds = [
        Observation::Symbolic,
        Observation::Egocentric { size: 7 },
        Observation::Egocentric { size: 5 },
        Observation::Pixels { width: 64, height: 64 },
        // tiles of unequal pixel sizes
        Observation::Pixels { width: 45, height: 31 },
    ];
    let layouts = [
        (Generator::DoorKey { size: 8 }, Motion::Egocentric),
        (Generator::KeyCorridor { room: 3, rows: 2 }, Motion::Egocentric),
        (Generator::Taxi, Motion::Compass),
        (
            Generator::Sokoban {
                width: 7,
                height: 7,
                boxes: 2,
            },
            Motion::Compass,
        ),
    ];
    for (g, motion) in layouts {
        for kind in kinds {
            let mut env = GridWorld::new(Source::Generated(g), motion, kind, Some(300));
            let mut rng = crate::rng::stream(11, 0);
            env.reset(&mut rng);
            let (mut kept, mut fresh) = (vec![0.0; env.observation_dim()], vec![0.0; env.observation_dim()]);
            for step in 0..10_000 {
                let out = env.step_action(rng.random_range(0..7));
                env.observe(&mut kept);
                observe::write(&env, &mut fresh);
                assert!(
                    kept.iter().zip(&fresh).all(|(a, b)| a.to_bits() == b.to_bits()),
                    "{g:?} {kind:?}: step {step} differs from the reference"
                );
                if out.done || out.truncated {
                    env.reset(&mut rng);
                    env.observe(&mut kept);
                    observe::write(&env, &mut fresh);
                    assert_eq!(kept, fresh, "{g:?} {kind:?}: after the reset at step {step}");
                }
            }
        }
    }
}

/// The scripted solutions above, each as an env at its start and its actions.
fn solutions(kind: Observation) -> Vec<(&'static str, GridWorld, Vec<usize>)> {
    let make = |layout: Layout, motion, start, dir| {
        let mut env = GridWorld::new(Source::Fixed(Arc::new(layout)), motion, kind, Some(250))
            .with_goal(super::GoalKind::Observation);
        env.place(start, dir);
        env
    };
    let door_key = make(door_key_5(), Motion::Egocentric, (1, 1), 1);
    let corridor = make(
        generators::key_corridor(3, 1, &mut crate::rng::stream(7, 0)),
        Motion::Egocentric,
        (3, 1),
        3,
    );
    let mut taxi = make(generators::taxi(), Motion::Compass, (0, 0), 0);
    taxi.set_passenger(Rider::At(0), 1);
    let sokoban = make(sokoban_level(), Motion::Compass, (1, 2), 0);
    vec![
        (
            "door_key",
            door_key,
            vec![FORWARD, PICKUP, LEFT, TOGGLE, FORWARD, FORWARD, RIGHT, FORWARD],
        ),
        (
            "key_corridor",
            corridor,
            vec![
                RIGHT, TOGGLE, LEFT, LEFT, TOGGLE, FORWARD, FORWARD, PICKUP, RIGHT, RIGHT, FORWARD, TOGGLE, FORWARD,
                PICKUP, LEFT, DROP, LEFT, DROP, RIGHT, RIGHT, PICKUP,
            ],
        ),
        (
            "taxi",
            taxi,
            vec![C_PICKUP, DOWN, DOWN, EAST, EAST, EAST, EAST, UP, UP, C_DROP],
        ),
        (
            "sokoban",
            sokoban,
            vec![UP, EAST, DOWN, EAST, WEST, WEST, DOWN, EAST, EAST, EAST],
        ),
    ]
}

/// Whether `env`'s observation reaches its goal.
fn at_goal(env: &GridWorld) -> bool {
    let (mut g, mut a) = (vec![0.0; env.goal_dim()], vec![0.0; env.goal_dim()]);
    env.goal(&mut g);
    env.achieved(&mut a);
    super::goal::within(&a, &g, env.reach_threshold())
}

#[test]
fn observation_goals_are_reached_exactly_when_the_task_is_done() {
    use rand::Rng as _;
    let kinds = [
        Observation::Symbolic,
        Observation::Pixels { width: 64, height: 64 },
        Observation::Egocentric { size: 7 },
    ];
    for kind in kinds {
        // Every symbolic vector and (at 64 × 64) every image tells states
        // apart; a view only shows what the agent sees, so only one way holds.
        let exact = !matches!(kind, Observation::Egocentric { .. });
        for (name, mut env, actions) in solutions(kind) {
            assert_eq!(env.goal_dim(), env.observation_dim());
            assert!(!at_goal(&env), "{name} {kind:?}: at the goal before the first step");
            for (k, &a) in actions.iter().enumerate() {
                let out = env.step_action(a);
                let last = k == actions.len() - 1;
                assert_eq!(out.events.has(ev::REACH_GOAL), last, "{name} {kind:?} step {k}");
                if exact || last {
                    assert_eq!(at_goal(&env), last, "{name} {kind:?}: step {k}");
                }
            }
        }
        // Random play on the generators: the goal observation is reached
        // exactly on the steps that do the task.
        let layouts = [
            (Generator::DoorKey { size: 5 }, Motion::Egocentric),
            (Generator::KeyCorridor { room: 3, rows: 1 }, Motion::Egocentric),
            (Generator::Taxi, Motion::Compass),
            (
                Generator::Sokoban {
                    width: 6,
                    height: 6,
                    boxes: 1,
                },
                Motion::Compass,
            ),
        ];
        for (g, motion) in layouts {
            let mut env =
                GridWorld::new(Source::Generated(g), motion, kind, None).with_goal(super::GoalKind::Observation);
            let mut rng = crate::rng::stream(21, 0);
            env.reset(&mut rng);
            let mut reached = 0;
            for step in 0..20_000 {
                let out = env.step_action(rng.random_range(0..7));
                let done = out.events.has(ev::REACH_GOAL);
                reached += usize::from(done);
                if exact || done {
                    assert_eq!(at_goal(&env), done, "{g:?} {kind:?}: step {step}");
                }
                if out.done || out.truncated {
                    env.reset(&mut rng);
                }
            }
            assert!(reached > 0, "{g:?} {kind:?}: random play never did the task");
        }
    }
}

#[test]
fn set_goal_takes_any_observation() {
    for kind in [
        Observation::Symbolic,
        Observation::Pixels { width: 20, height: 20 },
        Observation::Egocentric { size: 5 },
    ] {
        let (_, start, actions) = solutions(kind).swap_remove(0);
        // The state after `forward, pickup`: below the start, the key in hand.
        let mut ahead = start.clone();
        ahead.step_action(actions[0]);
        ahead.step_action(actions[1]);
        let mut want = vec![0.0; ahead.observation_dim()];
        ahead.observe(&mut want);
        let mut env = start.clone();
        env.set_goal(&want);
        let mut goal = vec![0.0; env.goal_dim()];
        env.goal(&mut goal);
        assert_eq!(goal, want, "{kind:?}: the goal is the vector given");
        assert!(!at_goal(&env));
        let out = env.step_action(actions[0]);
        assert!(!out.events.has(ev::REACH_GOAL) && !out.done, "{kind:?}");
        let out = env.step_action(actions[1]);
        assert!(out.events.has(ev::PICKUP_KEY), "{kind:?}");
        assert!(
            out.events.has(ev::REACH_GOAL) && out.done,
            "{kind:?}: the observation is the goal"
        );
        assert!(at_goal(&env));
        // The task alone no longer counts: the set goal is elsewhere.
        let mut env = start.clone();
        env.set_goal(&vec![0.5; env.goal_dim()]);
        for (k, &a) in actions.iter().enumerate() {
            assert!(!env.step_action(a).events.has(ev::REACH_GOAL), "{kind:?}: step {k}");
        }
        // A reset restores the task's goal.
        env.reset(&mut crate::rng::stream(0, 0));
        env.goal(&mut goal);
        let mut task = vec![0.0; env.goal_dim()];
        super::goal::task_goal(&env, &mut task);
        assert_eq!(goal, task);
    }
}

#[test]
fn position_goals_are_unchanged() {
    let mut env = world(door_key_5(), Motion::Egocentric, (1, 1), 1);
    assert_eq!(env.goal_dim(), 2);
    let (mut g, mut a) = ([0.0; 2], [0.0; 2]);
    env.goal(&mut g);
    env.achieved(&mut a);
    assert_eq!((g, a), ([0.7, 0.7], [0.3, 0.3]));
    assert_eq!(env.reach_threshold(), 0.1);
    env.set_goal(&[0.5, 0.3]);
    env.goal(&mut g);
    assert_eq!(g, [0.5, 0.3]);
}
