//! reach's `grid_world` against MiniGrid itself: the egocentric 7 × 7 × 3
//! observation, position and direction after each of 200 random actions
//! on a fixed DoorKey-8x8 layout, as MiniGrid 3.3 recorded them
//! (`tests/data/minigrid/doorkey_trace.py`; `.ci/run` re-records the trace
//! with MiniGrid installed in `target/minigrid-venv` and checks it is the
//! committed one).

use std::sync::Arc;

use reach::env::grid_world::layout::{Cell, Layout, Task};
use reach::env::grid_world::observe::{self, Observation};
use reach::env::grid_world::{GridWorld, Motion, Source};
use reach::env::GoalEnv;
use reach::spec::{Colour, DoorState};

fn fixed_door_key() -> Layout {
    let mut l = Layout::open(8, 8, Task::ReachGoal);
    l.wall_rect(0, 0, 8, 8);
    for r in 0..8 {
        let i = l.index(3, r);
        l.cells[i] = Cell::Wall;
    }
    let (door, key, goal) = (l.index(3, 3), l.index(2, 2), l.index(6, 6));
    l.cells[door] = Cell::Door(Colour::Yellow, DoorState::Locked);
    l.cells[key] = Cell::Key(Colour::Yellow);
    l.cells[goal] = Cell::Goal;
    l.start = vec![l.index(1, 1)];
    l.start_dir = Some(0);
    l
}

#[test]
fn egocentric_observations_match_minigrid_over_200_random_actions() {
    let trace = std::fs::read_to_string("tests/data/minigrid/doorkey_trace.txt").expect("the recorded trace");
    let mut env = GridWorld::new(
        Source::Fixed(Arc::new(fixed_door_key())),
        Motion::Egocentric,
        Observation::Egocentric { size: 7 },
        Some(640),
    );
    let mut rng = reach::rng::stream(0, 0);
    let mut view = [0u8; 147];
    let mut checked = 0;
    let mut seen_tiles = std::collections::BTreeSet::new();
    let mut events = 0u32;
    for (n, line) in trace.lines().filter(|l| !l.starts_with('#')).enumerate() {
        let v: Vec<i64> = line.split_whitespace().map(|x| x.parse().expect("a number")).collect();
        assert_eq!(v.len(), 5 + 147, "line {n}");
        let (action, x, y, dir, terminated) = (v[0], v[1], v[2], v[3], v[4] == 1);
        if action < 0 {
            env.reset(&mut rng);
        } else {
            let out = env.step_action(action as usize);
            events |= out.events.0;
            assert_eq!(out.done, terminated, "line {n}: terminated");
        }
        let ((ax, ay), adir) = env.agent();
        assert_eq!(
            (ax as i64, ay as i64, i64::from(adir)),
            (x, y, dir),
            "line {n}: agent after action {action}"
        );
        observe::egocentric(&env, 7, &mut view);
        let expected: Vec<u8> = v[5..].iter().map(|&k| k as u8).collect();
        assert_eq!(
            view.as_slice(),
            expected.as_slice(),
            "line {n}: view after action {action}"
        );
        let mut obs = vec![0.0; env.observation_dim()];
        env.observe(&mut obs);
        assert!(
            obs.iter().zip(&expected).all(|(&a, &b)| a == f64::from(b)),
            "line {n}: observe()"
        );
        seen_tiles.insert((x, y));
        checked += 1;
    }
    assert_eq!(checked, 201);
    // The walk was not trivial: it went places and picked the key up.
    assert!(seen_tiles.len() >= 4, "{seen_tiles:?}");
    assert!(
        events & (1 << reach::env::grid_world::event::PICKUP_KEY) != 0,
        "the key was picked up"
    );
}
