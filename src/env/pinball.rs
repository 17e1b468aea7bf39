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
//!
//! `observation: state` is `(x, y, ẋ, ẏ)`; `observation: pixels(w, h)` an
//! RGB image of the table and the ball ([`super::pinball_pixels`]).
//! `goal: position` makes goals and P(s) the ball's `(x, y)`; `goal: pixels`
//! (with pixel observations) makes them images: the goal the table with the
//! ball drawn at the goal's centre, P(s) the current observation. The
//! `reach goal` test stays on positions either way (the ball's centre
//! within the disc); an image handed to [`GoalEnv::set_goal`] is kept as
//! the goal the agent sees, and the disc is centred where the ball is drawn
//! in it ([`Raster::decode`]).

use std::sync::Arc;

use rand::Rng as _;

use super::pinball_pixels::{Raster, SAME_IMAGE};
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

/// What a `pinball` agent sees (`observation:`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Observation {
    /// `(x, y, ẋ, ẏ)`.
    State,
    /// An RGB image of the table, `width × height × 3`.
    Pixels { width: usize, height: usize },
}

/// What a `pinball` goal is (`goal:`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GoalKind {
    /// The goal disc's centre `(x, y)`.
    Position,
    /// The pixel observation of the ball at the goal's centre.
    Pixels,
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
    pub observation: Observation,
    pub goal: GoalKind,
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
    /// The table rasterised, for pixel observations.
    raster: Option<Arc<Raster>>,
    /// The goal as the agent sees it, for `goal: pixels`.
    goal_image: Vec<f64>,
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
    // a substep moves the ball at most `speed · r / 20`, and a step at most
    // 21 of those: only the polygons and edges that near can be hit (each
    // from the substep that can first bring it within the radius), and the
    // goal test can only pass when the goal disc comes that near. Both are
    // conservative, so the substeps below compute what testing everything
    // at every substep would, bit for bit.
    let speed = (vel[0] * vel[0] + vel[1] * vel[1]).sqrt();
    let step = speed * r / 20.0 * (1.0 + 1e-6) + 1e-15;
    let near = world.near(*pos, step);
    let free = near.is_empty();
    let (gx, gy) = (pos[0] - goal[0], pos[1] - goal[1]);
    let goal_near = (gx * gx + gy * gy).sqrt() <= goal_radius * (1.0 + 1e-9) + 21.0 * step + 1e-9;
    for i in 0..SUBSTEPS {
        pos[0] += vel[0] * r / 20.0;
        pos[1] += vel[1] * r / 20.0;
        let v = *vel;
        let mut effect = [0.0, 0.0];
        let n = if free {
            0
        } else {
            world.hits_near(&near, i, *pos, v, |h| {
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
        let raster = match s.observation {
            Observation::State => {
                if s.goal == GoalKind::Pixels {
                    return Err("`goal: pixels` needs `observation: pixels(width, height)`".into());
                }
                None
            }
            Observation::Pixels { width, height } => {
                if width == 0 || height == 0 {
                    return Err(format!("a {width} x {height} image has no pixels"));
                }
                Some(Arc::new(Raster::new(&world, s.target, s.target_radius, width, height)))
            }
        };
        let pos = s.starts[0];
        let goal = s.target;
        let mut env = PinballEnv {
            world,
            s,
            pos,
            vel: [0.0, 0.0],
            goal,
            t: 0,
            raster,
            goal_image: Vec::new(),
        };
        env.place_goal(goal);
        Ok(env)
    }

    /// Centre the goal disc at `goal` (and draw the goal image).
    fn place_goal(&mut self, goal: [f64; 2]) {
        self.goal = goal;
        if let (GoalKind::Pixels, Some(raster)) = (self.s.goal, &self.raster) {
            self.goal_image.resize(raster.len(), 0.0);
            raster.draw(goal, &mut self.goal_image);
        }
    }

    /// The goal disc's centre, whatever the goal's kind.
    pub fn goal_position(&self) -> [f64; 2] {
        self.goal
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
        match &self.raster {
            Some(raster) => raster.len(),
            None => 4,
        }
    }

    fn goal_dim(&self) -> usize {
        match (self.s.goal, &self.raster) {
            (GoalKind::Pixels, Some(raster)) => raster.len(),
            _ => 2,
        }
    }

    fn goal_dims(&self) -> Vec<usize> {
        // a pixel goal is the observation itself; a position is the state's
        // first two entries (with pixel observations it is in none of them,
        // see `goal:`'s help)
        (0..self.goal_dim()).collect()
    }

    fn reset(&mut self, rng: &mut Rng) {
        let k = if self.s.starts.len() > 1 {
            rng.random_range(0..self.s.starts.len())
        } else {
            0
        };
        self.pos = self.s.starts[k];
        self.vel = [0.0, 0.0];
        let goal = match self.s.goals {
            GoalRule::Target => self.s.target,
            GoalRule::UniformFree => self.free_point(rng),
        };
        self.place_goal(goal);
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
        match &self.raster {
            Some(raster) => raster.draw(self.pos, out),
            None => {
                out[0] = self.pos[0];
                out[1] = self.pos[1];
                out[2] = self.vel[0];
                out[3] = self.vel[1];
            }
        }
    }

    fn goal(&self, out: &mut [f64]) {
        match self.s.goal {
            GoalKind::Pixels => out.copy_from_slice(&self.goal_image),
            GoalKind::Position => {
                out[0] = self.goal[0];
                out[1] = self.goal[1];
            }
        }
    }

    fn achieved(&self, out: &mut [f64]) {
        match (self.s.goal, &self.raster) {
            (GoalKind::Pixels, Some(raster)) => raster.draw(self.pos, out),
            _ => {
                out[0] = self.pos[0];
                out[1] = self.pos[1];
            }
        }
    }

    /// A position `(x, y)` centres the goal disc there (with `goal: pixels`
    /// the goal image is drawn from it). An image of the goal's size is kept
    /// as the goal as it is, the disc centred where it shows the ball
    /// ([`Raster::decode`]); an image with no ball in it, or a vector of any
    /// other length, leaves the goal as it was.
    fn set_goal(&mut self, goal: &[f64]) {
        match (goal, self.s.goal, &self.raster) {
            ([x, y], _, _) => self.place_goal([*x, *y]),
            (_, GoalKind::Pixels, Some(raster)) if goal.len() == raster.len() => {
                if let Some(centre) = raster.decode(goal) {
                    self.goal = centre;
                    self.goal_image.copy_from_slice(goal);
                }
            }
            ([x, y, ..], GoalKind::Position, _) => self.place_goal([*x, *y]),
            _ => {}
        }
    }

    /// The goal disc's radius for positions; for images, the distance
    /// below which two images show the ball on the same pixels (HER and the
    /// planners compare goals by distance, and the ball is a few pixels).
    fn reach_threshold(&self) -> f64 {
        match self.s.goal {
            GoalKind::Position => self.s.target_radius,
            GoalKind::Pixels => SAME_IMAGE,
        }
    }

    fn goal_is_free(&self, goal: &[f64]) -> bool {
        let free =
            |x: f64, y: f64| (0.0..=1.0).contains(&x) && (0.0..=1.0).contains(&y) && !self.world.inside([x, y], 0.0);
        match (goal, self.s.goal, &self.raster) {
            ([x, y], _, _) => free(*x, *y),
            (_, GoalKind::Pixels, Some(raster)) => raster.decode(goal).is_some_and(|[x, y]| free(x, y)),
            ([x, y, ..], GoalKind::Position, _) => free(*x, *y),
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
    use crate::signature::params::{choice, component, event, event_on, int, p, required, signal, unit_interval, v};
    use crate::signature::{Default as D, Family, ItemRef, Ty};
    let mut pinball = component(
        "pinball",
        Family::Env,
        "the Pinball domain (Konidaris & Barto 2009): a ball on a table of polygons, 5 impulse actions, \
         RLPy's dynamics (20 substeps, reflection about the hit edge, corners reverse, drag 0.995, velocity \
         clipped to [-2, 2]); observations (x, y, xdot, ydot) or an RGB image of the table, goals a position disc of \
         the target's radius, given to the agent as a position or as an image of the ball there",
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
            p(
                "observation",
                choice(vec![
                    v(
                        "state",
                        "the ball's position and velocity (x, y, xdot, ydot), y down",
                        vec![],
                    ),
                    v(
                        "pixels",
                        "an RGB image of the table, values in [0, 1], width × height × 3, rows from the top: \
                         each pixel what lies under its centre (polygons #263238, the table's target disc \
                         #F57C00, the free table white), the ball #1E88E5 over them (every pixel whose centre \
                         is within its radius, and the pixel of its centre)",
                        vec![
                            p("width", int(8, 512), D::Int(64), "pixels across"),
                            p("height", int(8, 512), D::Int(64), "pixels down"),
                        ],
                    ),
                ]),
                D::Word("state"),
                "what the agent sees",
            ),
            p(
                "goal",
                choice(vec![
                    v(
                        "position",
                        "the goal disc's centre (x, y); P(s) is the ball's (x, y), HER and planners count a goal \
                         reached within the target's radius (with `observation: pixels` the position is in no \
                         entry of the image: give the learner `input: concat`)",
                        vec![],
                    ),
                    v(
                        "pixels",
                        "the table with the ball drawn at the goal's centre, as `observation: pixels` draws it \
                         (which it needs); P(s) is the current image, HER and planners count two images the same \
                         goal below distance 0.5 (the ball on the same pixels); `reach goal` stays the position \
                         disc; an image set as a goal is kept as it is, its disc centred at the mean of its ball \
                         pixels",
                        vec![],
                    ),
                ]),
                D::Word("position"),
                "what a goal and P(s) are",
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
    let observation = {
        let c = p.call("observation")?;
        let q = p.of(c);
        match c.name.as_str() {
            "state" => Observation::State,
            "pixels" => Observation::Pixels {
                width: q.uint("width")? as usize,
                height: q.uint("height")? as usize,
            },
            other => return Err(p.fault(format!("unknown `observation` `{other}`"))),
        }
    };
    let goal = match p.call("goal")?.name.as_str() {
        "position" => GoalKind::Position,
        "pixels" => GoalKind::Pixels,
        other => return Err(p.fault(format!("unknown `goal` kind `{other}`"))),
    };
    if goal == GoalKind::Pixels && observation == Observation::State {
        // the checker's E0219, for a hand-edited spec
        return Err(p.fault("`goal: pixels` needs `observation: pixels(width, height)` [E0219]"));
    }
    let settings = PinballSettings {
        starts: table.starts.iter().map(|s| [s.x, s.y]).collect(),
        target: [table.target.x, table.target.y],
        target_radius: table.target_radius,
        goals,
        noise: p.float("noise")?,
        max_steps: p.uint("max_steps")?,
        observation,
        goal,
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
            observation: Observation::State,
            goal: GoalKind::Position,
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

    fn pixel_env(goal: GoalKind) -> PinballEnv {
        let s = PinballSettings {
            starts: vec![[0.2, 0.9]],
            target: [0.9, 0.2],
            target_radius: 0.04,
            goals: GoalRule::UniformFree,
            noise: 0.1,
            max_steps: 1000,
            observation: Observation::Pixels { width: 50, height: 40 },
            goal,
        };
        PinballEnv::new(table(), s).expect("an env")
    }

    fn rgb(image: &[f64], width: usize, x: f64, y: f64, height: usize) -> [f64; 3] {
        let (col, row) = ((x * width as f64) as usize, (y * height as f64) as usize);
        let o = (row * width + col) * 3;
        [image[o], image[o + 1], image[o + 2]]
    }

    #[test]
    fn pixels_show_the_polygons_the_target_and_the_ball() {
        use super::super::pinball_pixels::{BALL, FREE, POLYGON, TARGET};
        let mut e = pixel_env(GoalKind::Position);
        assert_eq!(e.observation_dim(), 50 * 40 * 3);
        let mut rng = Rng::seed_from_u64(3);
        e.reset(&mut rng);
        for _ in 0..37 {
            e.step_index(rng.random_range(0..5), &mut rng);
        }
        let mut image = vec![0.0; e.observation_dim()];
        e.observe(&mut image);
        assert!(image.iter().all(|v| (0.0..=1.0).contains(v)));
        let [x, y] = e.pos;
        assert_eq!(rgb(&image, 50, x, y, 40), BALL, "the ball's centre at {:?}", e.pos);
        // the middle square (the top border, 0.01 deep, lies above the first
        // row's centres), the target and the free table
        assert_eq!(rgb(&image, 50, 0.5, 0.5, 40), POLYGON);
        assert_eq!(rgb(&image, 50, 0.46, 0.54, 40), POLYGON);
        assert_eq!(rgb(&image, 50, 0.3, 0.005, 40), FREE);
        assert_eq!(rgb(&image, 50, 0.9, 0.2, 40), TARGET);
        let far = if x < 0.5 { 0.8 } else { 0.2 };
        assert_eq!(rgb(&image, 50, far, 0.8, 40), FREE);
        // the ball is the only thing of its colour, a few pixels of it
        let ball = image.chunks_exact(3).filter(|p| *p == BALL).count();
        assert!((1..=6).contains(&ball), "{ball} ball pixels");
        // the same seed and actions give the same bytes
        let mut again = pixel_env(GoalKind::Position);
        let mut rng = Rng::seed_from_u64(3);
        again.reset(&mut rng);
        for _ in 0..37 {
            again.step_index(rng.random_range(0..5), &mut rng);
        }
        let mut second = vec![1.0; again.observation_dim()];
        again.observe(&mut second);
        let bytes = |v: &[f64]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
        assert_eq!(bytes(&image), bytes(&second));
        // a position goal stays a position
        assert_eq!((e.goal_dim(), e.reach_threshold()), (2, 0.04));
    }

    #[test]
    fn pixel_goals_are_images_reached_on_the_position_disc() {
        let mut e = pixel_env(GoalKind::Pixels);
        let n = e.observation_dim();
        assert_eq!((e.goal_dim(), e.goal_dims().len(), e.reach_threshold()), (n, n, 0.5));
        let mut rng = Rng::seed_from_u64(8);
        e.reset(&mut rng);
        let centre = e.goal_position();
        let (mut goal, mut now) = (vec![0.0; n], vec![0.0; n]);
        e.goal(&mut goal);
        // the goal image is the observation of the ball at the goal
        e.place(centre, [0.0, 0.0]);
        e.achieved(&mut now);
        assert_eq!(goal, now);
        let mut seen = vec![0.0; n];
        e.observe(&mut seen);
        assert_eq!(seen, now, "P(s) is the observation");
        // the ball elsewhere: the images differ by more than the threshold
        e.place([0.2, 0.9], [0.0, 0.0]);
        e.achieved(&mut now);
        let d: f64 = goal
            .iter()
            .zip(&now)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            .sqrt();
        assert!(d > e.reach_threshold(), "{d}");
        // an image handed over is kept, its disc centred where it shows the ball
        e.set_goal(&now);
        e.goal(&mut goal);
        assert_eq!(goal, now);
        let [gx, gy] = e.goal_position();
        assert!(
            (gx - 0.2).abs() <= 1.0 / 50.0 && (gy - 0.9).abs() <= 1.0 / 40.0,
            "{gx}, {gy}"
        );
        assert!(e.goal_is_free(&now));
        // reaching is on positions: a step into the disc is `reach goal`
        e.place([gx - 0.05, gy], [1.0, 0.0]);
        let out = e.step_index(NONE, &mut Rng::seed_from_u64(0));
        assert!(out.events.has(pinball_event::REACH_GOAL), "{:?}", e.pos);
        // an image without the ball leaves the goal alone; a position moves it
        let blank = vec![1.0; n];
        e.set_goal(&blank);
        assert!(!e.goal_is_free(&blank));
        assert_eq!(e.goal_position(), [gx, gy]);
        e.set_goal(&[0.7, 0.3]);
        assert_eq!(e.goal_position(), [0.7, 0.3]);
        e.goal(&mut goal);
        e.place([0.7, 0.3], [0.0, 0.0]);
        e.achieved(&mut now);
        assert_eq!(goal, now, "a position goal is drawn as the image");
    }

    #[test]
    fn a_pixel_goal_needs_pixel_observations() {
        let s = PinballSettings {
            starts: vec![[0.2, 0.9]],
            target: [0.9, 0.2],
            target_radius: 0.04,
            goals: GoalRule::Target,
            noise: 0.0,
            max_steps: 10,
            observation: Observation::State,
            goal: GoalKind::Pixels,
        };
        assert!(PinballEnv::new(table(), s).unwrap_err().contains("observation: pixels"));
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
