//! `pinball`: the Pinball domain (Konidaris & Barto 2009) on a table of
//! polygons, with the reference dynamics of RLPy's `PinballModel`.
//!
//! The state is the ball's position and velocity `(x, y, ẋ, ẏ)` in the unit
//! square, y down. Five actions: impulses +x, −y, −x, +y (the velocity
//! changes by 1/5 on that axis and is clipped to [−2, 2]) and none. With
//! probability `noise` a uniformly drawn action replaces the chosen one,
//! drawn from the run's RNG. A step is 20 substeps of `position += velocity
//! · radius / 20`; after each, every polygon the ball hits is found
//! ([`PinballWorld::hits`]): one polygon hit on one edge reflects the
//! velocity about that edge, computed with the reference's angles (atan2,
//! cos, sin) so trajectories agree with it bit for bit; a polygon hit on two
//! edges (a corner), or two polygons, reverse it. One polygon hit at the
//! last substep moves the ball once more. The step ends early when the ball
//! is inside the goal disc; otherwise the velocity is multiplied by the drag
//! 0.995. Then a coordinate above 1 becomes 0.95 and one below 0 becomes
//! 0.05, as the reference's bounds check does.
//!
//! The goal is a disc: its centre is the goal (the table's target unless a
//! planner or evaluation sets another) and its radius the table's target
//! radius.

use std::sync::Arc;

use rand::Rng as _;

use super::{Action, ActionSpace, Events, GoalEnv, Rng, StepOut};
use crate::spec::{BuildError, Params, Spec};
use crate::world::pinball::{angle_between, Hit};
use crate::world::PinballWorld;

/// Event bits of `pinball`, in the order of [`PINBALL_EVENTS`].
pub mod pinball_event {
    pub const REACH_GOAL: u32 = 0;
    pub const BOUNCE: u32 = 1;
    pub const THRUST: u32 = 2;
    pub const TIMEOUT: u32 = 3;
}

/// The events `pinball` emits, as reward rules name them.
pub const PINBALL_EVENTS: [&str; 4] = ["reach goal", "bounce", "thrust", "timeout"];

/// The signals `pinball` provides, in signal-index order.
pub const PINBALL_SIGNALS: [&str; 3] = ["goal_distance", "speed", "step"];

/// The velocity change of each action, in the reference's order: +x, −y,
/// −x, +y, none.
pub const EFFECTS: [(f64, f64); 5] = [(1.0, 0.0), (0.0, -1.0), (-1.0, 0.0), (0.0, 1.0), (0.0, 0.0)];

/// The action that changes nothing (no thrust).
pub const NONE: usize = 4;

/// Substeps per step.
pub const SUBSTEPS: u32 = 20;

/// The velocity factor of a step that does not reach the goal.
pub const DRAG: f64 = 0.995;

/// Where goals come from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GoalRule {
    /// The table's target.
    Target,
    /// A uniform point of the table whose disc of the ball's radius is clear
    /// of every polygon (held-out goals, goal-conditioned training).
    UniformFree,
}

/// The settings of a `pinball` env.
#[derive(Clone, Debug)]
pub struct PinballSettings {
    pub starts: Vec<[f64; 2]>,
    pub target: [f64; 2],
    pub target_radius: f64,
    pub goals: GoalRule,
    pub noise: f64,
    pub max_steps: u32,
}

/// The ball on a table.
#[derive(Clone, Debug)]
pub struct PinballEnv {
    world: Arc<PinballWorld>,
    s: PinballSettings,
    pub pos: [f64; 2],
    pub vel: [f64; 2],
    goal: [f64; 2],
    t: u32,
}

/// The reference's `collision_effect` for one edge: the velocity reflected
/// about the edge direction `e` (x ≥ 0), through the angles it uses.
#[inline]
pub fn reflect(v: [f64; 2], e: [f64; 2]) -> [f64; 2] {
    use std::f64::consts::PI;
    let mut theta = angle_between(v, e) - PI;
    if theta < 0.0 {
        theta += 2.0 * PI;
    }
    theta += angle_between([-1.0, 0.0], e);
    if theta > 2.0 * PI {
        theta -= 2.0 * PI;
    }
    let speed = (v[0] * v[0] + v[1] * v[1]).sqrt();
    [speed * theta.cos(), speed * theta.sin()]
}

/// The reference's clip to [−2, 2].
#[inline]
fn clip(x: f64) -> f64 {
    x.clamp(-2.0, 2.0)
}

#[inline]
fn bound(x: f64) -> f64 {
    if x > 1.0 {
        0.95
    } else if x < 0.0 {
        0.05
    } else {
        x
    }
}

/// What one step of the reference dynamics did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Moved {
    /// The ball entered the goal disc (the step ended there).
    pub reached: bool,
    /// Some substep hit a polygon.
    pub bounced: bool,
}

/// One step of the reference dynamics from `pos`, `vel` with action
/// `action` (an index of [`EFFECTS`]), the goal disc at `goal` with radius
/// `goal_radius`.
#[inline]
pub fn advance(
    world: &PinballWorld,
    pos: &mut [f64; 2],
    vel: &mut [f64; 2],
    action: usize,
    goal: [f64; 2],
    goal_radius: f64,
) -> Moved {
    let r = world.radius;
    let (dx, dy) = EFFECTS[action.min(NONE)];
    let mut moved = Moved::default();
    vel[0] = clip(vel[0] + dx / 5.0);
    vel[1] = clip(vel[1] + dy / 5.0);
    // The step's broad phase. Bounces keep the speed (up to rounding), so
    // the ball moves at most 21 substeps of `speed · r / 20` along an axis:
    // only the polygons and edges near that box can be hit, and the goal
    // test can only pass when the goal disc comes that near. Both are
    // conservative, so the substeps below compute what testing everything
    // at every substep would, bit for bit.
    let speed = (vel[0] * vel[0] + vel[1] * vel[1]).sqrt();
    let reach = speed * r * (21.0 / 20.0) * (1.0 + 1e-6) + 1e-12;
    let near = world.near(*pos, reach);
    let free = near.is_empty();
    let (gx, gy) = (pos[0] - goal[0], pos[1] - goal[1]);
    let goal_near = (gx * gx + gy * gy).sqrt() <= goal_radius * (1.0 + 1e-9) + std::f64::consts::SQRT_2 * reach + 1e-9;
    for i in 0..SUBSTEPS {
        pos[0] += vel[0] * r / 20.0;
        pos[1] += vel[1] * r / 20.0;
        let v = *vel;
        let mut effect = [0.0, 0.0];
        let n = if free {
            0
        } else {
            world.hits_near(&near, *pos, v, |h| {
                effect = match h {
                    Hit::Edge(e) => reflect(v, e),
                    Hit::Corner => [-v[0], -v[1]],
                }
            })
        };
        if n == 1 {
            *vel = effect;
            if i == SUBSTEPS - 1 {
                pos[0] += vel[0] * r / 20.0;
                pos[1] += vel[1] * r / 20.0;
            }
        } else if n > 1 {
            *vel = [-v[0], -v[1]];
        }
        moved.bounced |= n > 0;
        let (gx, gy) = (pos[0] - goal[0], pos[1] - goal[1]);
        if goal_near && (gx * gx + gy * gy).sqrt() < goal_radius {
            moved.reached = true;
            break;
        }
    }
    if !moved.reached {
        vel[0] *= DRAG;
        vel[1] *= DRAG;
    }
    pos[0] = bound(pos[0]);
    pos[1] = bound(pos[1]);
    moved
}

impl PinballEnv {
    pub fn new(world: Arc<PinballWorld>, s: PinballSettings) -> Result<PinballEnv, String> {
        if s.starts.is_empty() {
            return Err("a table with no start".into());
        }
        if !(0.0..=1.0).contains(&s.noise) {
            return Err(format!("noise {} is not a probability", s.noise));
        }
        let pos = s.starts[0];
        let goal = s.target;
        Ok(PinballEnv {
            world,
            s,
            pos,
            vel: [0.0, 0.0],
            goal,
            t: 0,
        })
    }

    pub fn world(&self) -> &Arc<PinballWorld> {
        &self.world
    }

    /// Put the ball at `pos` with velocity `vel`.
    pub fn place(&mut self, pos: [f64; 2], vel: [f64; 2]) {
        self.pos = pos;
        self.vel = vel;
    }

    /// The executed action: `action`, or with probability `noise` a uniform
    /// one drawn from `rng` (nothing is drawn when `noise` is 0).
    #[inline]
    pub fn executed(&self, action: usize, rng: &mut Rng) -> usize {
        if self.s.noise > 0.0 && rng.random::<f64>() < self.s.noise {
            rng.random_range(0..EFFECTS.len())
        } else {
            action
        }
    }

    /// One step with a discrete action index.
    #[inline]
    pub fn step_index(&mut self, action: usize, rng: &mut Rng) -> StepOut {
        let a = self.executed(action, rng);
        let moved = advance(
            &self.world,
            &mut self.pos,
            &mut self.vel,
            a,
            self.goal,
            self.s.target_radius,
        );
        self.t += 1;
        let mut events = Events::NONE;
        if moved.reached {
            events = events.with(pinball_event::REACH_GOAL);
        }
        if moved.bounced {
            events = events.with(pinball_event::BOUNCE);
        }
        if a != NONE {
            events = events.with(pinball_event::THRUST);
        }
        let truncated = self.t >= self.s.max_steps;
        if truncated {
            events = events.with(pinball_event::TIMEOUT);
        }
        StepOut {
            events,
            truncated,
            done: false,
        }
    }

    fn free_point(&self, rng: &mut Rng) -> [f64; 2] {
        let r = self.world.radius;
        loop {
            let p = [rng.random_range(r..1.0 - r), rng.random_range(r..1.0 - r)];
            if !self.world.inside(p, r) {
                return p;
            }
        }
    }
}

impl GoalEnv for PinballEnv {
    fn action_space(&self) -> ActionSpace {
        ActionSpace::Discrete(EFFECTS.len())
    }

    fn observation_dim(&self) -> usize {
        4
    }

    fn goal_dim(&self) -> usize {
        2
    }

    fn reset(&mut self, rng: &mut Rng) {
        let k = if self.s.starts.len() > 1 {
            rng.random_range(0..self.s.starts.len())
        } else {
            0
        };
        self.pos = self.s.starts[k];
        self.vel = [0.0, 0.0];
        self.goal = match self.s.goals {
            GoalRule::Target => self.s.target,
            GoalRule::UniformFree => self.free_point(rng),
        };
        self.t = 0;
    }

    fn step(&mut self, action: Action<'_>, rng: &mut Rng) -> StepOut {
        match action {
            Action::Discrete(a) if a < EFFECTS.len() => self.step_index(a, rng),
            _ => StepOut {
                events: Events::NONE,
                truncated: false,
                done: false,
            },
        }
    }

    fn observe(&self, out: &mut [f64]) {
        out[0] = self.pos[0];
        out[1] = self.pos[1];
        out[2] = self.vel[0];
        out[3] = self.vel[1];
    }

    fn goal(&self, out: &mut [f64]) {
        out[0] = self.goal[0];
        out[1] = self.goal[1];
    }

    fn achieved(&self, out: &mut [f64]) {
        out[0] = self.pos[0];
        out[1] = self.pos[1];
    }

    fn set_goal(&mut self, goal: &[f64]) {
        if let [x, y, ..] = goal {
            self.goal = [*x, *y];
        }
    }

    fn reach_threshold(&self) -> f64 {
        self.s.target_radius
    }

    fn goal_is_free(&self, goal: &[f64]) -> bool {
        match goal {
            [x, y, ..] => (0.0..=1.0).contains(x) && (0.0..=1.0).contains(y) && !self.world.inside([*x, *y], 0.0),
            _ => false,
        }
    }

    fn event_names(&self) -> &'static [&'static str] {
        &PINBALL_EVENTS
    }

    fn signal_names(&self) -> &'static [&'static str] {
        &PINBALL_SIGNALS
    }

    fn signal(&self, index: usize) -> f64 {
        match index {
            0 => (self.pos[0] - self.goal[0]).hypot(self.pos[1] - self.goal[1]),
            1 => self.vel[0].hypot(self.vel[1]),
            _ => f64::from(self.t),
        }
    }

    fn steps(&self) -> u32 {
        self.t
    }

    fn action_names(&self) -> Vec<(usize, &'static str)> {
        vec![(0, "right"), (1, "up"), (2, "left"), (3, "down"), (4, "none")]
    }
}

/// `pinball(table)`.
pub static PINBALL: super::EnvDescriptor = super::EnvDescriptor {
    signature,
    discrete: |_| Some(true),
    positions: super::Positions::None,
    build,
    maze: super::params::no_maze,
    targets: false,
    trajectories: false,
};

fn signature() -> crate::signature::Signature {
    use super::params::max_steps;
    use crate::signature::params::{choice, component, event, event_on, p, required, signal, unit_interval, v};
    use crate::signature::{Default as D, Family, ItemRef, Ty};
    let mut pinball = component(
        "pinball",
        Family::Env,
        "the Pinball domain (Konidaris & Barto 2009): a ball on a table of polygons, 5 impulse actions, \
         RLPy's dynamics (20 substeps, reflection about the hit edge, corners reverse, drag 0.995, velocity \
         clipped to [-2, 2]); observations (x, y, xdot, ydot), goals a position disc of the target's radius",
        vec![
            required("world", Ty::Ref(ItemRef::Table), "the table"),
            p(
                "noise",
                unit_interval(),
                D::Float(0.1),
                "probability that a uniformly drawn action replaces the chosen one (RLPy: 0.1)",
            ),
            p(
                "goals",
                choice(vec![
                    v("target", "the table's target disc", vec![]),
                    v(
                        "uniform_free",
                        "a uniform point of the table whose ball-sized disc is clear of every polygon",
                        vec![],
                    ),
                ]),
                D::Word("target"),
                "where goals lie; the goal disc has the target's radius",
            ),
            max_steps(1000),
        ],
    );
    pinball.events = vec![
        event_on(
            "reach",
            &["goal"],
            "`reach goal`: the ball entered the goal disc (the step ends there)",
        ),
        event("bounce", "the ball hit a polygon during the step"),
        event(
            "thrust",
            "the executed action was an impulse (not `none`): RLPy charges -5 for it, -1 otherwise",
        ),
        event("timeout", "the episode reached `max_steps`"),
    ];
    pinball.signals = vec![
        signal("goal_distance", "Euclidean distance from the ball's centre to the goal"),
        signal("speed", "the ball's speed"),
        signal("step", "steps taken in this episode"),
    ];
    pinball
}

fn build(spec: &Spec, p: Params<'_>, worlds: &mut crate::world::Worlds) -> Result<Box<dyn GoalEnv + Send>, BuildError> {
    let id = p.reference("world")?;
    let world = worlds.table(spec, id)?;
    let table = spec
        .tables
        .get(id)
        .ok_or_else(|| crate::spec::fault(id, "no such table in the spec"))?;
    let goals = match p.call("goals")?.name.as_str() {
        "target" => GoalRule::Target,
        "uniform_free" => GoalRule::UniformFree,
        other => return Err(p.fault(format!("unknown `goals` rule `{other}`"))),
    };
    let settings = PinballSettings {
        starts: table.starts.iter().map(|s| [s.x, s.y]).collect(),
        target: [table.target.x, table.target.y],
        target_radius: table.target_radius,
        goals,
        noise: p.float("noise")?,
        max_steps: p.uint("max_steps")?,
    };
    let env = PinballEnv::new(world, settings).map_err(|e| p.fault(format!("(in table `{id}`) {e}")))?;
    Ok(Box::new(env))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec;
    use rand::SeedableRng;

    fn table() -> Arc<PinballWorld> {
        let pt = |x, y| spec::Point { x, y };
        let t = spec::Table {
            doc: None,
            ball: 0.02,
            target: pt(0.9, 0.2),
            target_radius: 0.04,
            starts: vec![pt(0.2, 0.9)],
            polygons: vec![
                vec![pt(0.0, 0.0), pt(0.0, 0.01), pt(1.0, 0.01), pt(1.0, 0.0)],
                vec![pt(0.45, 0.45), pt(0.55, 0.45), pt(0.55, 0.55), pt(0.45, 0.55)],
            ],
        };
        Arc::new(PinballWorld::new(&t).expect("a table"))
    }

    fn env(noise: f64) -> PinballEnv {
        let s = PinballSettings {
            starts: vec![[0.2, 0.9]],
            target: [0.9, 0.2],
            target_radius: 0.04,
            goals: GoalRule::Target,
            noise,
            max_steps: 1000,
        };
        PinballEnv::new(table(), s).expect("an env")
    }

    #[test]
    fn the_reference_reflection_is_the_mirror_image_about_the_edge() {
        let cases: [([f64; 2], [f64; 2]); 3] = [
            ([1.0, 0.5], [1.0, 0.0]),
            ([-0.3, 1.2], [0.6, 0.8]),
            ([0.7, -1.9], [0.0, 1.0]),
        ];
        for (v, e) in cases {
            let n = (e[0] * e[0] + e[1] * e[1]).sqrt();
            let u = [e[0] / n, e[1] / n];
            let d = v[0] * u[0] + v[1] * u[1];
            let mirror = [2.0 * d * u[0] - v[0], 2.0 * d * u[1] - v[1]];
            let got = reflect(v, e);
            assert!(
                (got[0] - mirror[0]).abs() < 1e-12 && (got[1] - mirror[1]).abs() < 1e-12,
                "{v:?} about {e:?}: {got:?} vs {mirror:?}"
            );
        }
    }

    #[test]
    fn impulses_clip_drag_and_bounce() {
        let mut e = env(0.0);
        let mut rng = Rng::seed_from_u64(0);
        e.reset(&mut rng);
        let out = e.step_index(0, &mut rng);
        // +x: 1/5, then drag
        assert_eq!(e.vel, [0.2 * DRAG, 0.0]);
        assert!(out.events.has(pinball_event::THRUST));
        let out = e.step_index(NONE, &mut rng);
        assert!(!out.events.has(pinball_event::THRUST));
        for _ in 0..30 {
            e.step_index(0, &mut rng);
        }
        assert!(e.vel[0] <= 2.0, "clipped: {:?}", e.vel);
        // straight up (−y) into the top border: the ball comes back down
        e.place([0.3, 0.05], [0.0, -1.0]);
        let out = e.step_index(NONE, &mut rng);
        assert!(out.events.has(pinball_event::BOUNCE));
        assert!(e.vel[1] > 0.0 && e.vel[0].abs() < 1e-12, "{:?}", e.vel);
    }

    #[test]
    fn noise_draws_from_the_run_rng_only() {
        let run = |noise: f64, seed: u64| {
            let mut e = env(noise);
            let mut rng = Rng::seed_from_u64(seed);
            e.reset(&mut rng);
            (0..200).map(|_| e.executed(NONE, &mut rng)).collect::<Vec<_>>()
        };
        assert!(run(0.0, 1).iter().all(|&a| a == NONE));
        assert_eq!(run(0.5, 3), run(0.5, 3));
        let replaced = run(0.5, 3).iter().filter(|&&a| a != NONE).count();
        // half the actions are redrawn, and 4 in 5 of those are not `none`
        assert!((50..110).contains(&replaced), "{replaced}");
    }
}
