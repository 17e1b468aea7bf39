//! `point_maze`: a point moved by clipped, noisy actions in substeps; a
//! substep that would touch a wall is rejected (RGL) or each axis is moved on
//! its own so the point slides along walls (SGM/SoRB).

use std::sync::Arc;

use rand::Rng as _;
use rand_distr::StandardNormal;

use super::{maze_event, Action, ActionSpace, Events, GoalEnv, Rng, StepOut, MAZE_EVENTS, MAZE_SIGNALS};
use crate::world::{Frame, MazeWorld, Point, Vector};

/// Gaussian action noise, and how the sample is shared between axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Noise {
    None,
    /// One N(0, σ) sample added to both axes (both reference codes).
    Scalar(f64),
    /// An independent N(0, σ) sample per axis.
    PerAxis(f64),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dynamics {
    /// RGL: a substep whose movement touches a wall is rejected.
    Reject,
    /// SGM: one frame axis after the other (row, then column, in the
    /// `row_col` frame), each rejected on its own, so the point slides.
    Slide,
}

/// Where a point episode starts or its goal lies.
#[derive(Clone, Debug, PartialEq)]
pub enum PointRule {
    /// The centre of one of these tiles (`S`/`G` tiles).
    TileCentres(Vec<(u32, u32)>),
    /// A uniform free tile plus U(−0.5, 0.5)² (RGL's "reset anywhere").
    UniformFree,
    /// A fixed point in map coordinates.
    Fixed(Point),
}

impl PointRule {
    fn draw(&self, world: &MazeWorld, rng: &mut Rng) -> Point {
        match self {
            PointRule::TileCentres(tiles) => {
                let (c, r) = tiles[rng.random_range(0..tiles.len())];
                Point::new(f64::from(c) + 0.5, f64::from(r) + 0.5)
            }
            PointRule::UniformFree => {
                // Redrawn while it lands inside a wall of some thickness (thin
                // walls drawn as boxes reach into the tiles they separate).
                let free = world.free_tiles();
                loop {
                    let (c, r) = free[rng.random_range(0..free.len())];
                    let dx: f64 = rng.random_range(-0.5..0.5);
                    let dy: f64 = rng.random_range(-0.5..0.5);
                    let p = Point::new(f64::from(c) + 0.5 + dx, f64::from(r) + 0.5 + dy);
                    if !world.inside_wall(p) {
                        return p;
                    }
                }
            }
            PointRule::Fixed(p) => *p,
        }
    }
}

/// Settings of a point maze (the registry's `point_maze` parameters).
#[derive(Clone, Debug)]
pub struct PointSettings {
    pub frame: Frame,
    pub noise: Noise,
    pub dynamics: Dynamics,
    pub substeps: u32,
    pub dt: f64,
    pub start: PointRule,
    pub goals: PointRule,
    pub goal_threshold: f64,
    pub max_steps: u32,
}

#[derive(Clone, Debug)]
pub struct PointMaze {
    world: Arc<MazeWorld>,
    s: PointSettings,
    pos: Point,
    goal: Point,
    steps: u32,
    path: super::PathField,
}

impl PointMaze {
    pub fn new(world: Arc<MazeWorld>, settings: PointSettings) -> PointMaze {
        PointMaze {
            world,
            s: settings,
            pos: Point::origin(),
            goal: Point::origin(),
            steps: 0,
            path: super::PathField::default(),
        }
    }

    pub fn world(&self) -> &Arc<MazeWorld> {
        &self.world
    }

    /// The row-major index of the tile a point (map coordinates) is in; a
    /// point on the map's far edge counts in the last tile.
    fn tile_of(&self, p: Point) -> usize {
        let (w, h) = (self.world.width, self.world.height);
        // truncation saturating at 0 is `floor().max(0.0)` here, without a libm call
        let c = (p.x as u32).min(w - 1);
        let r = (p.y as u32).min(h - 1);
        (r * w + c) as usize
    }

    /// The position in map coordinates.
    pub fn position(&self) -> Point {
        self.pos
    }

    /// Put the point somewhere (map coordinates) and restart the step count.
    pub fn place(&mut self, p: Point) {
        self.pos = p;
        self.steps = 0;
    }

    fn to_frame(&self, p: Point) -> Point {
        self.s
            .frame
            .to_frame(p, f64::from(self.world.width), f64::from(self.world.height))
    }

    /// The dynamics, without the trait's dispatch.
    pub fn step_action(&mut self, action: [f64; 2], rng: &mut Rng) -> StepOut {
        let hit = advance(&self.world, &self.s, &mut self.pos, action, rng);
        self.steps += 1;
        outcome(&self.s, self.pos, self.goal, self.steps, hit)
    }
}

/// Move `pos` by one noisy, clipped action in substeps; whether a wall stopped a substep.
#[inline]
fn advance(world: &MazeWorld, s: &PointSettings, pos: &mut Point, action: [f64; 2], rng: &mut Rng) -> bool {
    let mut a = Vector::new(action[0], action[1]);
    match s.noise {
        Noise::None => {}
        Noise::Scalar(sigma) => {
            let n: f64 = rng.sample(StandardNormal);
            a += Vector::new(sigma * n, sigma * n);
        }
        Noise::PerAxis(sigma) => {
            let nx: f64 = rng.sample(StandardNormal);
            let ny: f64 = rng.sample(StandardNormal);
            a += Vector::new(sigma * nx, sigma * ny);
        }
    }
    // NaN actions move nowhere.
    let clip = |v: f64| if v.is_nan() { 0.0 } else { v.clamp(-1.0, 1.0) };
    let a = Vector::new(clip(a.x), clip(a.y));
    let d = s.frame.vector_to_map(a) * s.dt;
    // Far from walls, the whole step is free: the same additions, no tests.
    let end = *pos + d * f64::from(s.substeps);
    let margin = Vector::new(1e-9, 1e-9);
    let lo = Point::new(pos.x.min(end.x), pos.y.min(end.y)) - margin;
    let hi = Point::new(pos.x.max(end.x), pos.y.max(end.y)) + margin;
    if world.clear_box(lo, hi) {
        for _ in 0..s.substeps {
            *pos += d;
        }
        return false;
    }
    let mut hit = false;
    for _ in 0..s.substeps {
        match s.dynamics {
            Dynamics::Reject => {
                let q = *pos + d;
                if world.blocked(*pos, q) {
                    hit = true;
                } else {
                    *pos = q;
                }
            }
            Dynamics::Slide => {
                // Frame axis 0 first, as SGM's `for axis in range(2)` over
                // (row, col): in the `row_col` frame that is map y.
                let (first, second) = (Vector::new(d.x, 0.0), Vector::new(0.0, d.y));
                let order = match s.frame {
                    crate::world::Frame::RowCol => [second, first],
                    crate::world::Frame::Centered => [first, second],
                };
                for axis in order {
                    let q = *pos + axis;
                    if world.blocked(*pos, q) {
                        hit = true;
                    } else {
                        *pos = q;
                    }
                }
            }
        }
    }
    hit
}

#[inline]
fn outcome(s: &PointSettings, pos: Point, goal: Point, steps: u32, hit: bool) -> StepOut {
    let events = if hit {
        Events::NONE.with(maze_event::HIT_WALL)
    } else {
        Events::NONE
    };
    super::maze_step_end(events, (pos - goal).norm() < s.goal_threshold, steps, s.max_steps)
}

/// N point mazes over one world and one set of settings, stepped together,
/// state as flat arrays (map coordinates).
#[derive(Clone, Debug)]
pub struct PointBatch {
    world: Arc<MazeWorld>,
    s: PointSettings,
    pub pos: Vec<Point>,
    pub goal: Vec<Point>,
    pub steps: Vec<u32>,
}

impl PointBatch {
    pub fn new(world: Arc<MazeWorld>, settings: PointSettings, copies: usize) -> PointBatch {
        PointBatch {
            world,
            s: settings,
            pos: vec![Point::origin(); copies],
            goal: vec![Point::origin(); copies],
            steps: vec![0; copies],
        }
    }

    /// Reset copy `i`.
    pub fn reset(&mut self, i: usize, rng: &mut Rng) {
        self.pos[i] = self.s.start.draw(&self.world, rng);
        self.goal[i] = self.s.goals.draw(&self.world, rng);
        self.steps[i] = 0;
    }

    /// Step every copy with one shared random stream, copies in order; no allocation.
    pub fn step(&mut self, actions: &[[f64; 2]], rng: &mut Rng, out: &mut [StepOut]) {
        for (i, (a, o)) in actions.iter().zip(out.iter_mut()).enumerate() {
            let hit = advance(&self.world, &self.s, &mut self.pos[i], *a, rng);
            self.steps[i] += 1;
            *o = outcome(&self.s, self.pos[i], self.goal[i], self.steps[i], hit);
        }
    }
}

impl GoalEnv for PointMaze {
    fn action_space(&self) -> ActionSpace {
        ActionSpace::Continuous(2)
    }

    fn observation_dim(&self) -> usize {
        2
    }

    fn goal_dim(&self) -> usize {
        2
    }

    fn reset(&mut self, rng: &mut Rng) {
        self.pos = self.s.start.draw(&self.world, rng);
        self.goal = self.s.goals.draw(&self.world, rng);
        self.steps = 0;
    }

    fn step(&mut self, action: Action<'_>, rng: &mut Rng) -> StepOut {
        match action {
            Action::Continuous(&[x, y, ..]) => self.step_action([x, y], rng),
            _ => self.step_action([0.0, 0.0], rng),
        }
    }

    fn observe(&self, out: &mut [f64]) {
        let p = self.to_frame(self.pos);
        out[0] = p.x;
        out[1] = p.y;
    }

    fn goal(&self, out: &mut [f64]) {
        let p = self.to_frame(self.goal);
        out[0] = p.x;
        out[1] = p.y;
    }

    fn achieved(&self, out: &mut [f64]) {
        self.observe(out);
    }

    fn set_goal(&mut self, goal: &[f64]) {
        let (w, h) = (f64::from(self.world.width), f64::from(self.world.height));
        self.goal = self.s.frame.from_frame(Point::new(goal[0], goal[1]), w, h);
    }

    fn reach_threshold(&self) -> f64 {
        self.s.goal_threshold
    }

    fn goal_is_free(&self, goal: &[f64]) -> bool {
        let (w, h) = (f64::from(self.world.width), f64::from(self.world.height));
        let p = self.s.frame.from_frame(Point::new(goal[0], goal[1]), w, h);
        p.x >= 0.0 && p.y >= 0.0 && p.x <= w && p.y <= h && !self.world.inside_wall(p)
    }

    /// The map's rectangle in the env's frame.
    fn goal_bounds(&self) -> Option<(Vec<f64>, Vec<f64>)> {
        let (w, h) = (f64::from(self.world.width), f64::from(self.world.height));
        let a = self.to_frame(Point::new(0.0, 0.0));
        let b = self.to_frame(Point::new(w, h));
        Some((vec![a.x.min(b.x), a.y.min(b.y)], vec![a.x.max(b.x), a.y.max(b.y)]))
    }

    fn event_names(&self) -> &'static [&'static str] {
        &MAZE_EVENTS
    }

    fn signal_names(&self) -> &'static [&'static str] {
        &MAZE_SIGNALS
    }

    fn signal(&self, index: usize) -> f64 {
        match index {
            0 => (self.pos - self.goal).norm(),
            1 => self
                .path
                .distance(&self.world, self.tile_of(self.pos), self.tile_of(self.goal)),
            _ => f64::from(self.steps),
        }
    }

    fn steps(&self) -> u32 {
        self.steps
    }
}

/// `point_maze(maze)`.
pub static POINT_MAZE: super::EnvDescriptor = super::EnvDescriptor {
    signature,
    discrete: |_| Some(false),
    positions: super::Positions::Frame,
    build,
    maze: super::params::world_maze,
    targets: false,
    trajectories: true,
};

fn signature() -> crate::signature::Signature {
    use super::params::{frame, max_steps, maze_events};
    use crate::signature::params::{choice, component, float, non_negative, p, positive, positive_int, required, v};
    use crate::signature::{Default as D, Family, ItemRef, Ty};
    let mut point = component(
        "point_maze",
        Family::Env,
        "continuous point in a maze: actions in [-1, 1]^2, Gaussian action noise, 10 substeps of 0.1",
        vec![
            required("world", Ty::Ref(ItemRef::Maze), "the maze to move in"),
            p(
                "action_noise",
                choice(vec![
                    v(
                        "gaussian",
                        "add N(0, sigma) to the action, then clip to [-1, 1]",
                        vec![p("sigma", non_negative(), D::Float(1.0), "standard deviation")],
                    ),
                    v("none", "no action noise", vec![]),
                ]),
                D::Call("gaussian", &[1.0]),
                "action noise (RGL and SGM: sigma 1.0)",
            ),
            p(
                "noise",
                choice(vec![
                    v(
                        "scalar",
                        "one sample added to both axes, as both reference codes do",
                        vec![],
                    ),
                    v("per_axis", "an independent sample per axis", vec![]),
                ]),
                D::Word("scalar"),
                "how the noise sample is shared between axes",
            ),
            p(
                "dynamics",
                choice(vec![
                    v("reject", "RGL: a substep into a wall is rejected, no sliding", vec![]),
                    v("slide", "SGM: each axis moved separately, sliding along walls", vec![]),
                ]),
                D::Word("reject"),
                "what happens when a substep meets a wall",
            ),
            p(
                "substeps",
                positive_int(),
                D::Int(10),
                "integration substeps per action",
            ),
            p("dt", positive(), D::Float(0.1), "length of one substep"),
            p(
                "start",
                choice(vec![
                    v(
                        "uniform_free",
                        "reset anywhere: a uniform free tile plus U(-0.5, 0.5)^2",
                        vec![],
                    ),
                    v("from_map", "the maze's `S` tile or `start:` point", vec![]),
                    v(
                        "fixed",
                        "a given point",
                        vec![
                            required("x", float(f64::MIN, f64::MAX), "x"),
                            required("y", float(f64::MIN, f64::MAX), "y"),
                        ],
                    ),
                ]),
                D::Word("uniform_free"),
                "where episodes start",
            ),
            p(
                "goals",
                choice(vec![
                    v("uniform_free", "a uniform free tile plus U(-0.5, 0.5)^2", vec![]),
                    v("from_map", "the maze's `G` tiles or `goal:` point", vec![]),
                    v(
                        "fixed",
                        "a given point",
                        vec![
                            required("x", float(f64::MIN, f64::MAX), "x"),
                            required("y", float(f64::MIN, f64::MAX), "y"),
                        ],
                    ),
                ]),
                D::Word("uniform_free"),
                "how goals are drawn",
            ),
            p(
                "goal_threshold",
                positive(),
                D::Float(0.7),
                "distance at which the goal is reached (RGL env 0.7, SGM 1.0)",
            ),
            max_steps(500),
            frame(),
        ],
    );
    point.events = maze_events();
    point.signals = super::params::maze_signals(
        "Euclidean (straight-line) distance between the point and the goal, in tiles; it ignores walls",
        "shortest path over the tile grid the maze is built from, from the tile the point is in to the goal's tile, in tiles (breadth-first search over free tiles, around every wall; 0 inside the goal's tile; a tile with no path reads the maze's number of free tiles)",
    );
    point
}

fn build(
    spec: &crate::spec::Spec,
    p: crate::spec::Params<'_>,
    worlds: &mut crate::world::Worlds,
) -> Result<Box<dyn GoalEnv + Send>, crate::spec::BuildError> {
    let world = worlds.maze(spec, p.reference("world")?)?;
    let settings = settings(&p, &world)?;
    Ok(Box::new(PointMaze::new(world, settings)))
}

fn settings(p: &crate::spec::Params<'_>, world: &MazeWorld) -> Result<PointSettings, crate::spec::BuildError> {
    let frame = super::params::read_frame(p)?;
    let noise_call = p.call("action_noise")?;
    let shared = p.call("noise")?.name == "scalar";
    let noise = match noise_call.name.as_str() {
        "none" => Noise::None,
        _ => {
            let sigma = p.of(noise_call).float("sigma")?;
            if shared {
                Noise::Scalar(sigma)
            } else {
                Noise::PerAxis(sigma)
            }
        }
    };
    let dynamics = match p.call("dynamics")?.name.as_str() {
        "slide" => Dynamics::Slide,
        _ => Dynamics::Reject,
    };
    let rule = |key: &str| -> Result<PointRule, crate::spec::BuildError> {
        let rule = p.call(key)?;
        let from_map = if key == "start" { &world.starts } else { &world.goals };
        match rule.name.as_str() {
            "uniform_free" => Ok(PointRule::UniformFree),
            "from_map" if !from_map.is_empty() => Ok(PointRule::TileCentres(from_map.clone())),
            "from_map" => Err(p.fault(format!("`{key}: from_map` but the maze has no such tile"))),
            "fixed" => {
                let q = p.of(rule);
                let at = Point::new(q.float("x")?, q.float("y")?);
                let (w, h) = (f64::from(world.width), f64::from(world.height));
                let map = frame.from_frame(at, w, h);
                if world.inside_wall(map) {
                    return Err(p.fault(format!(
                        "`{key}: fixed({}, {})` lies in a wall or outside the maze",
                        at.x, at.y
                    )));
                }
                Ok(PointRule::Fixed(map))
            }
            other => Err(p.fault(format!("unknown `{key}` rule `{other}`"))),
        }
    };
    Ok(PointSettings {
        frame,
        noise,
        dynamics,
        substeps: p.uint("substeps")?,
        dt: p.float("dt")?,
        start: rule("start")?,
        goals: rule("goals")?,
        goal_threshold: p.float("goal_threshold")?,
        max_steps: p.uint("max_steps")?,
    })
}
