//! `road_env` on hand-made roads: action table, turns, lights, events,
//! draws and observation encodings.

use std::sync::Arc;

use rand::{Rng as _, SeedableRng};

use super::road_event as ev;
use super::*;
use crate::build::{self, Worlds};
use crate::check::{check_source, MemoryLoader};
use crate::env::{Action, ActionSpace, GoalEnv, Rng};
use crate::spec::Spec;
use crate::world::RoadWorld;

fn spec_of(text: &str) -> Spec {
    let out = check_source("t.reach", text, &MemoryLoader::new());
    match out.spec {
        Some(s) => s,
        None => panic!("script does not check: {:#?}", out.diagnostics),
    }
}

/// The world of the road `id` in `text`.
fn world_of(text: &str, id: &str) -> Arc<RoadWorld> {
    Worlds::default().road(&spec_of(text), id).expect("road builds")
}

fn settings(targets: TargetRule, start: StartRule, max_steps: u32) -> RoadSettings {
    RoadSettings {
        targets,
        lights: LightRule::None,
        start,
        observation: RoadObservation::OneHot,
        max_steps,
    }
}

fn rng(seed: u64) -> Rng {
    Rng::seed_from_u64(seed)
}

const GRID: &str = "road city = grid(5, 5)\nenv e = road_env(city)\n";

/// Every event bit of a step, as names.
fn names(out: StepOut) -> Vec<&'static str> {
    (0..ROAD_EVENTS.len() as u32)
        .filter(|&b| out.events.has(b))
        .map(|b| ROAD_EVENTS[b as usize])
        .collect()
}

#[test]
fn event_and_signal_names_are_the_registry_vocabulary() {
    let env = RoadEnv::new(
        world_of(GRID, "city"),
        settings(TargetRule::Pick(1), StartRule::RandomFree, 100),
    )
    .unwrap();
    assert_eq!(
        env.event_names(),
        [
            "reach target",
            "stop at red",
            "stop at green",
            "leave road",
            "u_turn",
            "run_red(right)",
            "run_red(left)",
            "run_red(straight)",
            "run_red(back)",
            "idle",
            "timeout"
        ]
    );
    assert_eq!(env.signal_names(), ["remaining_targets", "target_distance", "step"]);
    assert_eq!(ev::TIMEOUT as usize, ROAD_EVENTS.len() - 1);
    assert_eq!(ROAD_EVENTS[ev::RUN_RED_BACK as usize], "run_red(back)");
    // The registry's events, as reward rules spell them.
    let entry = crate::registry::Registry::get()
        .find(crate::registry::Family::Env, "road_env")
        .expect("road_env is registered");
    assert_eq!(entry.signal_names(), ROAD_SIGNALS);
    let mut spelled: Vec<String> = Vec::new();
    for e in &entry.events {
        let before = spelled.len();
        spelled.extend(e.objects.iter().map(|o| format!("{} {o}", e.name)));
        spelled.extend(e.args.iter().map(|a| format!("{}({a})", e.name)));
        spelled.extend(e.at.iter().map(|a| format!("{} at {a}", e.name)));
        if spelled.len() == before {
            spelled.push(e.name.to_string());
        }
    }
    let mut ours: Vec<String> = ROAD_EVENTS.iter().map(|s| s.to_string()).collect();
    ours.sort();
    spelled.sort();
    assert_eq!(ours, spelled);
}

#[test]
fn grid_5x5_action_table_is_the_papers() {
    let mut env = RoadEnv::new(
        world_of(GRID, "city"),
        settings(TargetRule::Fixed(vec![]), StartRule::Fixed(0), 1000),
    )
    .unwrap();
    env.reset(&mut rng(0));
    assert_eq!(env.action_space(), ActionSpace::Discrete(5));
    for i in 0..25 {
        let (x, y) = (i % 5, i / 5);
        let expect = [
            if x > 0 { i - 1 } else { i },
            if y > 0 { i - 5 } else { i },
            if x < 4 { i + 1 } else { i },
            if y < 4 { i + 5 } else { i },
            i,
        ];
        for (a, &want) in expect.iter().enumerate() {
            env.place(i);
            let out = env.step_move(a);
            assert_eq!(env.node(), want, "node {i} action {a}");
            let off_road = a < 4 && want == i;
            assert_eq!(out.events.has(ev::LEAVE_ROAD), off_road, "node {i} action {a}");
            assert_eq!(out.events.has(ev::IDLE), a == 4, "node {i} action {a}");
            assert_eq!(env.previous(), i);
        }
    }
}

/// c at the origin with edges at 30° (a), 100° (b) and 200° (d), clockwise on
/// screen from +x (y down), and p to its west; all two-way. c has a light.
fn star(light: &str) -> String {
    let at = |deg: f64| {
        let r = deg.to_radians();
        format!("({:.9}, {:.9})", 2.0 + r.cos(), 2.0 + r.sin())
    };
    format!(
        "road star {{\n  node p (1, 2)\n  node c (2, 2) {light}\n  node a {}\n  node b {}\n  node d {}\n  p <-> c\n  c <-> a\n  c <-> b\n  c <-> d\n}}\nenv e = road_env(star)\n",
        at(30.0),
        at(100.0),
        at(200.0)
    )
}

#[test]
fn slots_on_a_non_grid_node() {
    let w = world_of(&star(""), "star");
    let (p, c, a, b, d) = (0, 1, 2, 3, 4);
    assert_eq!(w.slots(), 4);
    assert_eq!(w.next(c, 0), Some(p), "−x: p, exactly west");
    assert_eq!(
        w.next(c, 1),
        Some(d),
        "−y: d at 200° (70° off −y, 20° off the taken −x)"
    );
    assert_eq!(w.next(c, 2), Some(a), "+x: a at 30°");
    assert_eq!(w.next(c, 3), Some(b), "+y: b at 100°");
}

#[test]
fn run_red_by_turn_class_and_u_turns() {
    // Red at every t < 1000: (t + 1) mod 1001 ≥ 1.
    let w = world_of(&star("light(green: 1, red: 1000, offset: 1)"), "star");
    let (p, c, _a, b, _d) = (0, 1, 2, 3, 4);
    let mut env = RoadEnv::new(
        w.clone(),
        settings(TargetRule::Fixed(vec![]), StartRule::Fixed(p), 1000),
    )
    .unwrap();
    env.reset(&mut rng(0));
    // Arrive p → c (heading east, +x), then take each slot of c.
    let cases = [
        (0, "run_red(back)", true),      // back to p
        (1, "run_red(back)", true),      // d at 200°: 160° from the heading
        (2, "run_red(straight)", false), // a at 30°
        (3, "run_red(right)", false),    // b at 100°, clockwise
    ];
    for (slot, class, u_turn) in cases {
        env.place(p);
        let arrive = env.step_move(2);
        assert!(!arrive.events.has(ev::RUN_RED_STRAIGHT), "p has no light");
        assert_eq!(env.node(), c);
        assert!(env.is_red(c));
        let out = env.step_move(slot);
        let got = names(out);
        assert!(got.contains(&class), "slot {slot}: {got:?}");
        assert_eq!(got.contains(&"u_turn"), u_turn, "slot {slot}: {got:?}");
        assert_eq!(got.iter().filter(|n| n.starts_with("run_red")).count(), 1);
    }
    // Arrive b → c (heading 280°, up the screen): a is right, d and p left, b back.
    let cases = [
        (2, "run_red(right)"),
        (1, "run_red(left)"),
        (0, "run_red(left)"),
        (3, "run_red(back)"),
    ];
    for (slot, class) in cases {
        env.place(b);
        env.step_move(1); // b's edge to c points up: its −y slot
        assert_eq!(env.node(), c);
        let got = names(env.step_move(slot));
        assert!(got.contains(&class), "slot {slot}: {got:?}");
    }
    // Without a heading (placed at c) every move is straight.
    env.place(c);
    assert_eq!(names(env.step_move(0)), ["run_red(straight)"]);
    // After `stay` the heading is lost: going back is no U-turn.
    env.place(p);
    env.step_move(2);
    assert_eq!(names(env.step_move(4)), ["stop at red"]);
    assert_eq!(names(env.step_move(0)), ["run_red(straight)"]);
    assert_eq!(env.node(), p);
}

#[test]
fn u_turn_fires_without_lights() {
    let mut env = RoadEnv::new(
        world_of(GRID, "city"),
        settings(TargetRule::Fixed(vec![]), StartRule::Fixed(0), 100),
    )
    .unwrap();
    env.reset(&mut rng(0));
    assert!(names(env.step_move(2)).is_empty(), "n0_0 → n1_0");
    assert!(
        names(env.step_move(3)).is_empty(),
        "a right turn is fine without a light"
    );
    assert_eq!(env.node(), 6);
    assert_eq!(names(env.step_move(1)), ["u_turn"], "back along the edge just taken");
    assert_eq!(env.node(), 1);
    assert_eq!(env.previous(), 6);
}

#[test]
fn light_phases_green_3_red_2_offset_1() {
    let text = "road r {\n  node a (0, 0) light(green: 3, red: 2, offset: 1)\n  node b (1, 0)\n  a <-> b\n}\nenv e = road_env(r)\n";
    let mut env = RoadEnv::new(
        world_of(text, "r"),
        settings(TargetRule::Fixed(vec![]), StartRule::Fixed(0), 100),
    )
    .unwrap();
    env.reset(&mut rng(0));
    // red iff (t + 1) mod 5 ≥ 3.
    let expect = "GGRRGGGRRGGG";
    let mut seen = String::new();
    for t in 0..12 {
        assert_eq!(env.t(), t);
        let red = env.is_red(0);
        let out = env.step_move(4); // stay
        assert_eq!(out.events.has(ev::STOP_AT_RED), red);
        assert_eq!(out.events.has(ev::STOP_AT_GREEN), !red);
        seen.push(if red { 'R' } else { 'G' });
    }
    assert_eq!(seen, expect);
    assert!(env.has_light(0) && !env.has_light(1));
    // Staying where there is no light is idle.
    env.place(1);
    assert_eq!(names(env.step_move(4)), ["idle"]);
}

#[test]
fn leave_road_stays_in_place() {
    let mut env = RoadEnv::new(
        world_of(GRID, "city"),
        settings(TargetRule::Fixed(vec![]), StartRule::Fixed(6), 100),
    )
    .unwrap();
    env.reset(&mut rng(0));
    env.step_move(1); // n1_1 → n1_0
    assert_eq!((env.node(), env.previous()), (1, 6));
    let out = env.step_move(1); // off the top edge
    assert_eq!(names(out), ["leave road"]);
    assert_eq!((env.node(), env.previous()), (1, 1));
    assert_eq!(env.t(), 2);
}

#[test]
fn targets_are_collected_and_the_last_one_ends_the_episode() {
    let text = "road city = grid(5, 5) {\n  targets: [n1_0, n2_0]\n  start: n0_0\n}\nenv e = road_env(city) { max_steps: 10 }\n";
    let spec = spec_of(text);
    let mut env = build::env(&spec, "e", &mut Worlds::default()).unwrap();
    let mut r = rng(0);
    env.reset(&mut r);
    assert_eq!(env.signal(0), 2.0);
    assert_eq!(env.signal(1), 1.0, "n1_0 is one hop away and active");
    let mut g = [0.0; 2];
    env.goal(&mut g);
    assert_eq!(g, [1.0, 0.0]);
    // Staying never collects; the start is not a target.
    let out = env.step(Action::Discrete(2), &mut r);
    assert_eq!(names(out), ["reach target"]);
    assert!(!out.done && !out.truncated);
    assert_eq!(env.signal(0), 1.0);
    env.goal(&mut g);
    assert_eq!(g, [2.0, 0.0], "the next target becomes active");
    let out = env.step(Action::Discrete(2), &mut r);
    assert_eq!(names(out), ["reach target"]);
    assert!(out.done, "all targets collected");
    assert_eq!(env.signal(0), 0.0);
    assert_eq!(env.signal(1), 0.0);
    assert_eq!(env.signal(2), 2.0);
    // Going back over collected nodes collects nothing.
    assert!(!env.step(Action::Discrete(0), &mut r).events.has(ev::REACH_TARGET));
}

#[test]
fn timeout_truncates_at_max_steps() {
    let mut env = RoadEnv::new(
        world_of(GRID, "city"),
        settings(TargetRule::Fixed(vec![24]), StartRule::Fixed(0), 3),
    )
    .unwrap();
    env.reset(&mut rng(0));
    assert!(!env.step_move(2).truncated);
    assert!(!env.step_move(4).truncated);
    let out = env.step_move(0);
    assert!(out.truncated && !out.done);
    assert!(out.events.has(ev::TIMEOUT));
    assert_eq!(env.steps(), 3);
}

#[test]
fn out_of_range_actions_change_nothing() {
    let mut env = RoadEnv::new(
        world_of(GRID, "city"),
        settings(TargetRule::Fixed(vec![1]), StartRule::Fixed(0), 3),
    )
    .unwrap();
    let mut r = rng(0);
    env.reset(&mut r);
    for out in [
        env.step_move(5),
        env.step(Action::Discrete(99), &mut r),
        env.step(Action::Continuous(&[0.0]), &mut r),
    ] {
        assert_eq!(out.events, Events::NONE);
        assert!(!out.truncated && !out.done);
    }
    assert_eq!((env.node(), env.t(), env.remaining_count()), (0, 0, 1));
}

fn random_city() -> &'static str {
    "road city = grid(5, 5) {\n  targets: random(p: 0.1, at_least: 1)\n  lights: random(p: 0.6, green: 10, red: 10)\n  start: random_free\n}\nenv e = road_env(city) { observation: one_hot }\n"
}

#[test]
fn same_seed_same_episodes() {
    let spec = spec_of(random_city());
    let mut worlds = Worlds::default();
    let mut a = build::env(&spec, "e", &mut worlds).unwrap();
    let mut b = build::env(&spec, "e", &mut worlds).unwrap();
    let dim = a.observation_dim();
    assert_eq!(dim, 100);
    let (mut ra, mut rb) = (rng(7), rng(7));
    let mut acts = rng(8);
    let (mut oa, mut ob) = (vec![0.0; dim], vec![0.0; dim]);
    let mut distinct = std::collections::HashSet::new();
    for _ in 0..20 {
        a.reset(&mut ra);
        b.reset(&mut rb);
        a.observe(&mut oa);
        distinct.insert(oa.iter().map(|x| *x as u8).collect::<Vec<u8>>());
        for _ in 0..30 {
            a.observe(&mut oa);
            b.observe(&mut ob);
            assert_eq!(oa, ob);
            let act = acts.random_range(0..5);
            assert_eq!(
                a.step(Action::Discrete(act), &mut ra),
                b.step(Action::Discrete(act), &mut rb)
            );
        }
    }
    assert!(
        distinct.len() > 15,
        "resets draw different episodes: {}",
        distinct.len()
    );
}

#[test]
fn reset_draws_targets_lights_and_start_deterministically() {
    let world = world_of(random_city(), "city");
    let s = RoadSettings {
        targets: TargetRule::Random { p: 0.1, at_least: 1 },
        lights: LightRule::Random {
            p: 0.6,
            green: 10,
            red: 10,
        },
        start: StartRule::RandomFree,
        observation: RoadObservation::Tuple,
        max_steps: 100,
    };
    let state = |env: &RoadEnv| {
        let targets: Vec<usize> = env.remaining_targets().collect();
        let lights: Vec<bool> = (0..25).map(|i| env.has_light(i)).collect();
        let red: Vec<bool> = (0..25).map(|i| env.is_red(i)).collect();
        (targets, lights, red, env.node(), env.active_target())
    };
    let mut a = RoadEnv::new(world.clone(), s.clone()).unwrap();
    let mut b = RoadEnv::new(world, s).unwrap();
    let (mut ra, mut rb) = (rng(11), rng(11));
    for _ in 0..50 {
        a.reset(&mut ra);
        b.reset(&mut rb);
        assert_eq!(state(&a), state(&b));
        let (targets, lights, _, start, active) = state(&a);
        assert!(!targets.contains(&start), "the start holds no target");
        assert!(targets.iter().all(|&t| !lights[t]), "targets get no random light");
        assert!(active.is_some_and(|t| targets.contains(&t)));
    }
    // The documented draw order, replayed by hand.
    let mut r = rng(12);
    a.reset(&mut r);
    let mut r = rng(12);
    let mut targets: Vec<usize> = (0..25).filter(|_| r.random::<f64>() < 0.1).collect();
    if targets.is_empty() {
        let free: Vec<usize> = (0..25).collect();
        targets.push(free[r.random_range(0..free.len())]);
    }
    let mut lit = Vec::new();
    for i in 0..25 {
        if targets.contains(&i) {
            continue;
        }
        if r.random::<f64>() < 0.6 {
            lit.push((i, r.random_range(0..20u32)));
        }
    }
    let free: Vec<usize> = (0..25).filter(|i| !targets.contains(i)).collect();
    let start = free[r.random_range(0..free.len())];
    assert_eq!(a.remaining_targets().collect::<Vec<_>>(), targets);
    assert_eq!(a.node(), start);
    for i in 0..25 {
        let offset = lit.iter().find(|l| l.0 == i).map(|l| l.1);
        assert_eq!(a.has_light(i), offset.is_some(), "node {i}");
        if let Some(o) = offset {
            assert_eq!(a.is_red(i), o % 20 >= 10, "node {i} offset {o} at t = 0");
        }
    }
}

#[test]
fn random_targets_match_p_and_respect_at_least() {
    let world = world_of(GRID, "city");
    let resets = 20_000;
    let count = |p: f64, at_least: usize| -> (Vec<usize>, usize) {
        let s = settings(TargetRule::Random { p, at_least }, StartRule::RandomFree, 100);
        let mut env = RoadEnv::new(world.clone(), s).unwrap();
        let mut r = rng(21);
        let mut counts = Vec::new();
        let mut fewest = usize::MAX;
        for _ in 0..resets {
            env.reset(&mut r);
            let k = env.remaining_targets().count();
            assert_eq!(k, env.remaining_count());
            fewest = fewest.min(k);
            counts.push(k);
        }
        (counts, fewest)
    };
    let three_sigma = |total: f64, mean: f64, var: f64| {
        let n = resets as f64;
        let sigma = (n * var).sqrt();
        assert!(
            (total - n * mean).abs() <= 3.0 * sigma,
            "total {total} vs expected {} ± {}",
            n * mean,
            3.0 * sigma
        );
    };
    // at_least 0: the count is Binomial(25, p).
    let (counts, _) = count(0.1, 0);
    three_sigma(counts.iter().sum::<usize>() as f64, 2.5, 25.0 * 0.1 * 0.9);
    assert!(counts.contains(&0));
    // at_least 1: K + [K = 0], K ~ Binomial(25, 0.1).
    let (counts, fewest) = count(0.1, 1);
    assert_eq!(fewest, 1);
    let p0 = 0.9f64.powi(25);
    let var = 2.25 + p0 * (1.0 - p0) - 2.0 * 2.5 * p0;
    three_sigma(counts.iter().sum::<usize>() as f64, 2.5 + p0, var);
    // A large at_least tops up to exactly that many.
    let (counts, fewest) = count(0.1, 6);
    assert_eq!(fewest, 6);
    assert!(counts.iter().all(|&k| k >= 6));
}

#[test]
fn random_lights_match_p() {
    let world = world_of(GRID, "city");
    let mut s = settings(TargetRule::Pick(5), StartRule::RandomFree, 100);
    s.lights = LightRule::Random {
        p: 0.4,
        green: 3,
        red: 2,
    };
    let mut env = RoadEnv::new(world, s).unwrap();
    let mut r = rng(5);
    let (mut lit, resets) = (0usize, 5_000);
    let mut offsets_red = 0usize;
    for _ in 0..resets {
        env.reset(&mut r);
        assert_eq!(env.remaining_count(), 5, "pick(5): exactly five distinct targets");
        for i in 0..25 {
            if env.has_light(i) {
                assert!(!env.is_target(i));
                lit += 1;
                offsets_red += usize::from(env.is_red(i));
            }
        }
    }
    let n = (resets * 20) as f64; // 20 eligible nodes per episode
    let sigma = (n * 0.4 * 0.6).sqrt();
    assert!((lit as f64 - 0.4 * n).abs() <= 3.0 * sigma, "{lit} lights of {n}");
    // Offsets are uniform in 0..5: red at t = 0 for 2 of the 5.
    let m = lit as f64;
    assert!((offsets_red as f64 - 0.4 * m).abs() <= 3.0 * (m * 0.24).sqrt());
}

#[test]
fn pick_every_node_starts_anywhere() {
    let text = "road r {\n  node a (0, 0)\n  node b (1, 0)\n  a <-> b\n}\nenv e = road_env(r)\n";
    let mut env = RoadEnv::new(
        world_of(text, "r"),
        settings(TargetRule::Pick(2), StartRule::RandomFree, 100),
    )
    .unwrap();
    let mut r = rng(3);
    let mut starts = [0; 2];
    for _ in 0..200 {
        env.reset(&mut r);
        assert_eq!(env.remaining_count(), 2);
        starts[env.node()] += 1;
    }
    assert!(starts[0] > 50 && starts[1] > 50, "{starts:?}");
}

/// a —— b (light 4/2)
/// |    |
/// d —— c, with c → d → a one way; d has light(3, 3, offset 1).
const SQUARE: &str = "road sq {
  node a (0, 0)
  node b (100, 0)  light(green: 4, red: 2)
  node c (100, 80)
  node d (0, 80)   light(green: 3, red: 3, offset: 1)
  a <-> b
  b <-> c
  c -> d
  d -> a
  targets: [c, d]
  start: a
}
env one_hot = road_env(sq) { observation: one_hot }
env tuple = road_env(sq) { observation: tuple }
env direction = road_env(sq) { observation: direction }
";

/// cur = b, prev = a, t = 3: b green, d red; targets c, d; active c.
fn square_state(env: &mut dyn GoalEnv) {
    let mut r = rng(0);
    env.reset(&mut r);
    for a in [2, 0, 2] {
        env.step(Action::Discrete(a), &mut r);
    }
    assert_eq!(env.steps(), 3);
}

#[test]
fn observation_encodings_on_a_hand_made_state() {
    let spec = spec_of(SQUARE);
    let mut worlds = Worlds::default();
    let obs = |env: &dyn GoalEnv| {
        let mut o = vec![f64::NAN; env.observation_dim()];
        env.observe(&mut o);
        o
    };

    let mut env = build::env(&spec, "one_hot", &mut worlds).unwrap();
    assert_eq!(env.observation_dim(), 16);
    square_state(&mut *env);
    #[rustfmt::skip]
    assert_eq!(obs(&*env), [
        0., 1., 0., 0.,   // current b
        1., 0., 0., 0.,   // previous a
        0., 0., 1., 1.,   // targets c, d
        0., 0., 0., 1.,   // red: d ((3 + 1) mod 6 ≥ 3)
    ]);
    env.step(Action::Discrete(4), &mut rng(0)); // stay at b: t = 4, b red too
    #[rustfmt::skip]
    assert_eq!(obs(&*env), [
        0., 1., 0., 0.,
        0., 1., 0., 0.,
        0., 0., 1., 1.,
        0., 1., 0., 1.,
    ]);

    let mut env = build::env(&spec, "tuple", &mut worlds).unwrap();
    assert_eq!(env.observation_dim(), 13);
    square_state(&mut *env);
    assert_eq!(obs(&*env), [0., 1., 0., 0., 1., 0., 0., 0., 0., 0., 1., 1., 1.]);
    env.step(Action::Discrete(4), &mut rng(0));
    assert_eq!(obs(&*env)[12], 0.0, "Traffic = 0 at a red light");

    let mut env = build::env(&spec, "direction", &mut worlds).unwrap();
    assert_eq!(env.observation_dim(), 11);
    assert_eq!(env.action_space(), ActionSpace::Discrete(5));
    square_state(&mut *env);
    #[rustfmt::skip]
    assert_eq!(obs(&*env), [
        0., 1.,           // to the active target c, straight down
        1., 0.,           // heading a → b, east
        0., 1.,           // b is green, and has a light
        1., 0., 0., 1.,   // b's slots: −x (a) and +y (c)
        1.0 / 3.0,        // one hop of a largest distance of three (c → b)
    ]);
    let (mut g, mut p) = ([0.0; 2], [0.0; 2]);
    env.goal(&mut g);
    env.achieved(&mut p);
    assert_eq!((g, p), ([100.0, 80.0], [100.0, 0.0]));
    assert_eq!([env.signal(0), env.signal(1), env.signal(2)], [2.0, 1.0, 3.0]);
    // A stay loses the heading; red now.
    env.step(Action::Discrete(4), &mut rng(0));
    assert_eq!(&obs(&*env)[..6], [0., 1., 0., 0., 1., 1.]);
}

#[test]
fn active_target_goals_and_free_goals() {
    let spec = spec_of(SQUARE);
    let world = Worlds::default().road(&spec, "sq").unwrap();
    let (a, b, c, d) = (0, 1, 2, 3);
    let mut s = settings(TargetRule::Fixed(vec![c, d]), StartRule::Fixed(a), 100);
    s.observation = RoadObservation::Direction;
    let mut env = RoadEnv::new(world, s).unwrap();
    env.reset(&mut rng(0));
    assert_eq!(env.active_target(), Some(c), "a → c is 2 hops, a → d 3");
    env.set_goal(&[1.0, 79.0]);
    assert_eq!(env.active_target(), Some(d), "nearest remaining target to the goal");
    assert_eq!(env.signal(1), 3.0);
    assert!(!env.set_active_target(b), "b holds no target");
    assert!(env.set_active_target(c));
    assert_eq!(env.active_target(), Some(c));
    assert!(env.goal_is_free(&[100.0, 80.0]));
    assert!(env.goal_is_free(&[100.0 + 1e-10, 80.0]));
    assert!(!env.goal_is_free(&[50.0, 0.0]));
    assert_eq!(env.reach_threshold(), 1e-6);
    // Collecting d (not active) keeps c, now re-chosen by hops.
    env.set_active_target(d);
    env.place(c);
    env.step_move(0); // c → d: its only edge, at −x
    assert_eq!(env.node(), d);
    assert_eq!(env.active_target(), Some(c));
    assert_eq!(env.remaining_targets().collect::<Vec<_>>(), [c]);
    assert_eq!(env.signal(1), 3.0, "d → a → b → c");
}

#[test]
fn networks_without_a_hop_table_use_bfs() {
    let text = "road big = grid(70, 60)\nenv e = road_env(big)\n";
    let world = world_of(text, "big");
    assert!(!world.has_hop_table());
    let mut env = RoadEnv::new(world.clone(), settings(TargetRule::Pick(3), StartRule::RandomFree, 500)).unwrap();
    let mut r = rng(4);
    for _ in 0..5 {
        env.reset(&mut r);
        let cur = env.node();
        let best = env
            .remaining_targets()
            .map(|t| (world.hops(cur, t).unwrap(), t))
            .min()
            .unwrap();
        assert_eq!(env.active_target(), Some(best.1));
        assert_eq!(env.signal(1), f64::from(best.0));
        for _ in 0..20 {
            env.step_move(r.random_range(0..5));
            if let Some(t) = env.active_target() {
                assert_eq!(env.signal(1), f64::from(world.hops(env.node(), t).unwrap()));
            }
        }
    }
}

#[test]
fn bad_settings_are_errors() {
    let world = world_of(GRID, "city");
    let bad = [
        settings(TargetRule::Fixed(vec![25]), StartRule::RandomFree, 10),
        settings(TargetRule::Pick(26), StartRule::RandomFree, 10),
        settings(TargetRule::Random { p: 1.5, at_least: 0 }, StartRule::RandomFree, 10),
        settings(TargetRule::Random { p: 0.1, at_least: 30 }, StartRule::RandomFree, 10),
        settings(TargetRule::Pick(1), StartRule::Fixed(25), 10),
    ];
    for s in bad {
        assert!(RoadEnv::new(world.clone(), s.clone()).is_err(), "{s:?}");
    }
    let mut s = settings(TargetRule::Pick(1), StartRule::RandomFree, 10);
    s.lights = LightRule::Random {
        p: 0.5,
        green: 0,
        red: 3,
    };
    assert!(RoadEnv::new(world, s).is_err());
}

#[test]
fn every_road_env_of_the_scripts_builds_and_is_deterministic() {
    use crate::check::{check_path, DiskLoader};
    let mut built = 0;
    for dir in ["experiments", "tests/good"] {
        for entry in std::fs::read_dir(dir).expect("a scripts folder") {
            let path = entry.expect("entry").path();
            let text = std::fs::read_to_string(&path).unwrap_or_default();
            if path.extension().is_none_or(|e| e != "reach") || !text.contains("road_env") {
                continue;
            }
            let checked = check_path(&path, &DiskLoader).expect("readable");
            let Some(spec) = checked.spec else {
                panic!("{} does not check: {:#?}", path.display(), checked.diagnostics);
            };
            let mut worlds = Worlds::default();
            for (id, env) in &spec.envs {
                if env.kind.name != "road_env" {
                    continue;
                }
                let run = |seed: u64| {
                    let mut env = build::env(&spec, id, &mut Worlds::default())
                        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                    let ActionSpace::Discrete(k) = env.action_space() else {
                        panic!("discrete actions");
                    };
                    let mut r = rng(seed);
                    let mut obs = vec![0.0; env.observation_dim()];
                    let mut trace = Vec::new();
                    env.reset(&mut r);
                    for t in 0..300 {
                        let out = env.step(Action::Discrete((t * 7 + t / 5) % k), &mut r);
                        env.observe(&mut obs);
                        assert!(obs.iter().all(|x| x.is_finite()));
                        trace.push((out, obs.clone(), env.signal(1)));
                        if out.truncated || out.done {
                            env.reset(&mut r);
                        }
                    }
                    trace
                };
                assert!(run(1) == run(1), "{id} is deterministic");
                let Some(crate::spec::Value::Ref(road)) = env.kind.params.get("world") else {
                    panic!("{id} names its road");
                };
                let road = &spec.roads[road];
                let fixed = matches!(road.targets, crate::spec::RoadTargets::Nodes(_))
                    && matches!(road.start, crate::spec::RoadStart::Node(_))
                    && !matches!(road.lights, crate::spec::RoadLights::Random { .. });
                assert!(fixed || run(1) != run(2), "{id} depends on the seed");
                build::env(&spec, id, &mut worlds).expect("builds from the shared worlds");
                built += 1;
            }
        }
    }
    assert!(built >= 4, "built {built} road envs");
}

#[test]
fn a_hand_edited_road_spec_is_a_build_error() {
    let mut spec = spec_of(SQUARE);
    let road = spec.roads.get_mut("sq").expect("road");
    road.targets = crate::spec::RoadTargets::Nodes(vec!["zz".into()]);
    let err = build::env(&spec, "tuple", &mut Worlds::default())
        .err()
        .expect("unknown node");
    assert!(err.to_string().contains("`zz`"), "{err}");
    let mut spec = spec_of(SQUARE);
    spec.roads.get_mut("sq").expect("road").edges.push((0, 9));
    let err = build::env(&spec, "tuple", &mut Worlds::default())
        .err()
        .expect("bad edge");
    assert!(
        err.to_string().contains("sq") && err.to_string().contains("(0, 9)"),
        "{err}"
    );
    let mut spec = spec_of(SQUARE);
    spec.roads.get_mut("sq").expect("road").start = crate::spec::RoadStart::Node("nowhere".into());
    let err = build::env(&spec, "tuple", &mut Worlds::default())
        .err()
        .expect("bad start");
    assert!(err.to_string().contains("start"), "{err}");
    let mut spec = spec_of(SQUARE);
    spec.envs
        .get_mut("tuple")
        .expect("env")
        .kind
        .params
        .remove("observation");
    let err = build::env(&spec, "tuple", &mut Worlds::default())
        .err()
        .expect("missing parameter");
    assert!(err.to_string().contains("observation"), "{err}");
}
