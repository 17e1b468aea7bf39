//! `lidar_nav`: a differential-drive robot with a planar LiDAR seeking a
//! goal in an arena (paper 003, the TurtleBot3 PPO framework; REFERENCE.md
//! §4).
//!
//! The state is the pose (x, y, θ) in arena metres (see
//! [`crate::world::ArenaWorld`]: x right, y up, θ counter-clockwise from +x).
//! Every step lasts [`CONTROL_PERIOD`]. The actions are the env's `actions:`
//! in the order listed, each a pair of wheel speeds (left, right) with `v` =
//! the robot's `wheel_speed`:
//!
//! - `stop` (0, 0): nothing moves;
//! - `cw` (v, 0) and `ccw` (0, v): one wheel driven, as the paper's
//!   actions 2 and 3 (lws 0.4, rws 0 and the reverse): the robot turns
//!   about the still wheel, by ∓ v·T / track radians while its centre moves
//!   v·T / 2 along the arc;
//! - `forward` (v, v): v·T metres along the heading;
//! - ROBOTIS DQN's five arcs (turtlebot3_machine_learning's
//!   `environment_stage_*.py`: linear 0.15 m/s, angular (2 − a)·0.75 rad/s
//!   for action a): `left_fast` (a = 0, 1.5 rad/s counter-clockwise), `left`,
//!   `straight`, `right`, `right_fast` (a = 4, −1.5 rad/s), each as wheel
//!   speeds 0.15 ∓ ω·track/2.
//!
//! Every move follows the differential-drive kinematics exactly (speed
//! (l + r) / 2, turn rate (r − l) / track, integrated over the step as an
//! arc). The centre's displacement is swept with the robot's disc against
//! every obstacle (parry's shape cast along the arc's chord; for a turn the
//! arc bulges 2.5 mm past it with the Burger's numbers, far inside the
//! collision distance), so the robot never passes through a wall however
//! thin: a move that would touch one stops just short of the contact (the
//! turn is cut in the same proportion) and is a `collide`.
//!
//! After the move the LiDAR is read: `count` beams, beam i at i·2π/count
//! counter-clockwise from the heading (beam 0 straight ahead, as the LDS-01
//! publishes them), each the distance to the nearest obstacle or border by
//! a parry ray cast, clipped to the `range`'s [min, max] (no hit reads max).
//!
//! # Events
//!
//! - `collide`: the smallest beam is below `collision_distance` (as the
//!   reference's `min(scan) < 0.13`), or the forward move was stopped;
//! - `reach goal`: the robot's centre is within `goal_threshold` of the goal
//!   (with `respawn: true` a new goal is then drawn by the goal rule, from
//!   the env stream after the step's LiDAR draws, and the episode goes on:
//!   the step's observation and signals already see the new goal);
//! - `timeout` (and `truncated`): the step count reached `max_steps`.
//!
//! A step may report both `collide` and `reach goal`. The env never ends an
//! episode itself (`done` stays false): the reward rules' `end` does.
//!
//! # Episodes
//!
//! [`GoalEnv::reset`] draws, in this order: the start (a fixed `start:` is
//! used as given with θ = 0, where the reference spawns its robot; otherwise
//! x ~ U(0, w), y ~ U(0, h) redrawn until the robot's disc and the collision
//! distance fit, then θ ~ U(−π, π)); then the goal (`fixed(x, y)` as given;
//! `uniform_free(clearance)`: x, y uniform, redrawn until the point is at
//! least `clearance` from every obstacle and the border and farther than
//! `goal_threshold` from the start). After [`MAX_DRAWS`] failed draws the
//! point found when the env was built is used, so a reset always ends.
//!
//! # Observation
//!
//! `count + 6` entries, in the reference's order (`state_dim` 366 for 360
//! beams; Ac31415/Autonav-RL-Gym-Real @ a805500f `getState`), each scaled
//! to about [−1, 1] where the reference feeds raw values:
//!
//! - `0 .. count`: the beams / the maximum range;
//! - `count`, `count + 1`: the previous step's left and right wheel speeds /
//!   `wheel_speed` (0, 0 after a reset);
//! - `count + 2`: the goal heading / π, in (−1, 1];
//! - `count + 3`: the goal distance / the arena's diagonal;
//! - `count + 4`: the smallest beam / the maximum range;
//! - `count + 5`: the index of the smallest beam (the first, on ties) / count.
//!
//! The observation holds the task (distance and heading to the goal), not
//! P(s): learners use `input: state`, as with `road_env`. Goal space: the
//! goal's (x, y); P(s) is the robot's (x, y).
//!
//! # Signals
//!
//! `goal_distance` (m), `goal_heading` (the goal's bearing minus θ, in
//! (−π, π]), `obstacle_distance` (the smallest beam, m), `obstacle_heading`
//! (that beam's angle from the heading, in (−π, π]), `step`, `obstacle_index`
//! (that beam's index), `action` (the step's index in `actions:`, −1 after a
//! reset), `goal_spawn_distance` (the goal distance when the goal was drawn;
//! ROBOTIS's `self.goal_distance`).

use std::f64::consts::{PI, TAU};
use std::sync::Arc;

use rand::Rng as _;
use rand_distr::StandardNormal;

use super::{Action, ActionSpace, Events, GoalEnv, Rng, StepOut};
use crate::spec::{fault, BuildError, Params, Spec, Value};
use crate::world::{disc_ray, disc_sweep, ArenaWorld, Point, ScanScratch, Vector};

/// Seconds per step. The reference's `step` publishes the wheel command and
/// then waits for the next LiDAR scan (`rospy.wait_for_message('scan')`),
/// and the TurtleBot3 Burger's LDS-01 publishes at 5 Hz, so a step is one
/// scan period. The paper only says steps are "at the millisecond scale",
/// which cannot reach a goal in 500 steps; 0.2 s is reach's reading of the
/// code.
pub const CONTROL_PERIOD: f64 = 0.2;

/// How far short of a contact a stopped forward move ends (m).
pub const CONTACT_GAP: f64 = 1e-6;

/// Draws of a uniform start or goal before the fallback point is used.
pub const MAX_DRAWS: u32 = 10_000;

/// Event bits of `lidar_nav`, in the order of [`LIDAR_EVENTS`].
pub mod lidar_event {
    pub const REACH_GOAL: u32 = 0;
    pub const COLLIDE: u32 = 1;
    pub const TIMEOUT: u32 = 2;
}

/// The events `lidar_nav` emits, as reward rules name them.
pub const LIDAR_EVENTS: [&str; 3] = ["reach goal", "collide", "timeout"];

/// The signals `lidar_nav` provides, in signal-index order.
pub const LIDAR_SIGNALS: [&str; 8] = [
    "goal_distance",
    "goal_heading",
    "obstacle_distance",
    "obstacle_heading",
    "step",
    "obstacle_index",
    "action",
    "goal_spawn_distance",
];

/// The forward speed of the ROBOTIS DQN actions (m/s; turtlebot3_machine_learning
/// `turtlebot3_dqn/environment_stage_*.py`: `vel_cmd.linear.x = 0.15`).
pub const ROBOTIS_LINEAR: f64 = 0.15;

/// The turn rate between two ROBOTIS DQN actions (rad/s): action a turns at
/// (2 − a) · 0.75 (`max_angular_vel` 1.5 over the 5 actions).
pub const ROBOTIS_TURN_STEP: f64 = 0.75;

/// One of the robot's actions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Move {
    Stop,
    Clockwise,
    CounterClockwise,
    Forward,
    /// A ROBOTIS DQN action: [`ROBOTIS_LINEAR`] ahead while turning at
    /// `k` · [`ROBOTIS_TURN_STEP`] counter-clockwise, `k` in −2..=2
    /// (ROBOTIS's action 2 − k).
    Arc(i8),
}

/// The ROBOTIS actions' words, ROBOTIS's action 0 (the fastest left turn)
/// first.
pub const ROBOTIS_ACTIONS: [&str; 5] = ["left_fast", "left", "straight", "right", "right_fast"];

impl Move {
    /// The word of the move in a script's `actions:`.
    pub fn name(self) -> &'static str {
        match self {
            Move::Stop => "stop",
            Move::Clockwise => "cw",
            Move::CounterClockwise => "ccw",
            Move::Forward => "forward",
            Move::Arc(k) => match k {
                2 => ROBOTIS_ACTIONS[0],
                1 => ROBOTIS_ACTIONS[1],
                0 => ROBOTIS_ACTIONS[2],
                -1 => ROBOTIS_ACTIONS[3],
                _ => ROBOTIS_ACTIONS[4],
            },
        }
    }

    /// `stop`, `cw`, `ccw`, `forward`, and the ROBOTIS words `left_fast`,
    /// `left`, `straight`, `right`, `right_fast`.
    pub fn from_name(name: &str) -> Option<Move> {
        Some(match name {
            "stop" => Move::Stop,
            "cw" => Move::Clockwise,
            "ccw" => Move::CounterClockwise,
            "forward" => Move::Forward,
            _ => {
                let a = ROBOTIS_ACTIONS.iter().position(|w| *w == name)?;
                Move::Arc(2 - a as i8)
            }
        })
    }

    /// (left, right) wheel speeds for a wheel speed of `v` (paper 003 §3)
    /// and a track of `track` m: a ROBOTIS arc at linear speed u and turn
    /// rate ω drives the wheels at u ∓ ω · track / 2.
    fn wheels(self, v: f64, track: f64) -> (f64, f64) {
        match self {
            Move::Stop => (0.0, 0.0),
            Move::Clockwise => (v, 0.0),
            Move::CounterClockwise => (0.0, v),
            Move::Forward => (v, v),
            Move::Arc(k) => {
                let half = f64::from(k) * ROBOTIS_TURN_STEP * track / 2.0;
                (ROBOTIS_LINEAR - half, ROBOTIS_LINEAR + half)
            }
        }
    }
}

/// Where an episode starts or its goal lies.
#[derive(Clone, Debug, PartialEq)]
pub enum ArenaRule {
    Fixed(Point),
    /// Uniform over the points at least `clearance` from every obstacle.
    UniformFree {
        clearance: f64,
    },
    /// Uniform over a rectangle with the reference's rejections
    /// ([`crate::spec::GoalRegion`], in arena metres).
    Region(crate::spec::GoalRegion),
}

/// A `lidar_nav`'s settings: the arena's robot, LiDAR, goals and start and
/// the env's parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct LidarSettings {
    pub actions: Vec<Move>,
    pub wheel_speed: f64,
    /// The distance between the wheels (m).
    pub track: f64,
    pub radius: f64,
    pub beams: usize,
    pub range_min: f64,
    pub range_max: f64,
    pub goals: ArenaRule,
    /// `None`: uniform, with room for the robot's disc and the collision
    /// distance.
    pub start: Option<Point>,
    pub goal_threshold: f64,
    pub collision_distance: f64,
    pub max_steps: u32,
    /// Sim-to-real noise of the robot and the LiDAR (all zero: none).
    pub noise: RobotNoise,
    /// A reached goal is replaced by a new one drawn by the goal rule, and
    /// the episode goes on (ROBOTIS's `respawn_goal.getPosition`).
    pub respawn: bool,
}

/// The arena's `robot:` and `lidar:` noise options, drawn from the run's
/// env stream (see the module's "Noise").
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RobotNoise {
    /// σ of the Gaussian added to each driven wheel's speed (m/s).
    pub wheel: f64,
    /// The largest fraction of a wheel's speed lost to slip, each wheel's
    /// loss uniform in [0, slip).
    pub slip: f64,
    /// σ of the Gaussian added to each beam (m), before clipping.
    pub beam: f64,
    /// The probability that a beam is dropped and reads the maximum range.
    pub dropout: f64,
}

/// Wrap an angle into (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI {
        w + TAU
    } else {
        w
    }
}

/// One `lidar_nav` env.
#[derive(Clone, Debug)]
pub struct LidarEnv {
    world: Arc<ArenaWorld>,
    settings: LidarSettings,
    /// Beam angles from the heading.
    beam_angles: Vec<f64>,
    diagonal: f64,
    start_clearance: f64,
    /// Points found at build time that satisfy the start and goal rules.
    fallback_start: Point,
    fallback_goal: Point,
    // Episode state.
    position: Point,
    theta: f64,
    goal: Point,
    t: u32,
    wheels: (f64, f64),
    scan: Vec<f64>,
    min_beam: usize,
    /// The index of the last action in `actions:` (−1 after a reset).
    last_action: f64,
    /// The goal distance when the goal was drawn (a reset or a respawn).
    spawn_distance: f64,
    /// Each moving cylinder's progress and centre, in the arena's order.
    movers: Vec<(f64, Point)>,
    /// Beam directions from the heading (cos, sin), the beams' directions
    /// now, the moving cylinders as discs, and the sweep's scratch.
    relative: Vec<(f64, f64)>,
    dirs: Vec<Vector>,
    discs: Vec<(Point, f64)>,
    scratch: ScanScratch,
    ranges: Vec<f64>,
    /// Read every beam by its own parry ray cast, as before the sweep (for
    /// the test and the bench that compare the two).
    reference_beams: bool,
}

impl LidarEnv {
    /// Fails, naming the setting, for settings no episode can use: no
    /// actions, a non-positive wheel speed, radius or threshold, an empty or
    /// inverted range, or an arena without a point that fits the start or
    /// goal rule.
    pub fn new(world: Arc<ArenaWorld>, settings: LidarSettings) -> Result<LidarEnv, String> {
        let s = &settings;
        if s.actions.is_empty() {
            return Err("`actions` is empty".into());
        }
        let positive = |x: f64| x.is_finite() && x > 0.0;
        for (what, x) in [
            ("wheel_speed", s.wheel_speed),
            ("radius", s.radius),
            ("track", s.track),
            ("goal_threshold", s.goal_threshold),
            ("collision_distance", s.collision_distance),
        ] {
            if !positive(x) {
                return Err(format!("`{what}` = {x} should be a positive number"));
            }
        }
        if s.beams == 0 {
            return Err("the LiDAR has no beams".into());
        }
        if !(s.range_min.is_finite() && s.range_min >= 0.0 && positive(s.range_max) && s.range_min < s.range_max) {
            return Err(format!("the LiDAR range {}..{} is empty", s.range_min, s.range_max));
        }
        if s.respawn && matches!(s.goals, ArenaRule::Fixed(_)) {
            return Err("`respawn: true` needs drawn goals, and the arena's goal is fixed (`goals: fixed(…)`)".into());
        }
        let start_clearance = s.radius.max(s.collision_distance);
        let goal_clearance = match &s.goals {
            ArenaRule::UniformFree { clearance } => {
                if !(clearance.is_finite() && *clearance >= 0.0) {
                    return Err(format!("goals: uniform_free(clearance: {clearance})"));
                }
                *clearance
            }
            ArenaRule::Region(r) => {
                let ok = |x: f64| x.is_finite() && x >= 0.0;
                if !(ok(r.clearance) && ok(r.from_start) && ok(r.avoid_radius) && r.x.0 <= r.x.1 && r.y.0 <= r.y.1) {
                    return Err(format!(
                        "goals: region({:?}..{:?}, {:?}..{:?})",
                        r.x.0, r.x.1, r.y.0, r.y.1
                    ));
                }
                r.clearance
            }
            ArenaRule::Fixed(_) => 0.0,
        };
        let find = |clearance: f64, what: &str| {
            first_free(&world, clearance)
                .ok_or_else(|| format!("the arena has no point {clearance} m from every obstacle for the {what}"))
        };
        let fallback_start = match s.start {
            Some(p) => p,
            None => find(start_clearance, "start")?,
        };
        let fallback_goal = match &s.goals {
            ArenaRule::Fixed(p) => *p,
            ArenaRule::UniformFree { .. } => find(goal_clearance, "goals")?,
            // the region's centre: a reset that never satisfies the rule
            ArenaRule::Region(r) => Point::new((r.x.0 + r.x.1) / 2.0, (r.y.0 + r.y.1) / 2.0),
        };
        let n = s.beams;
        let noise = s.noise;
        for (what, x) in [("wheel_noise", noise.wheel), ("noise", noise.beam)] {
            if !(x.is_finite() && x >= 0.0) {
                return Err(format!("`{what}` = {x} should be 0 or more"));
            }
        }
        for (what, x) in [("slip", noise.slip), ("dropout", noise.dropout)] {
            if !(0.0..=1.0).contains(&x) {
                return Err(format!("`{what}` = {x} should be in 0..1"));
            }
        }
        let beam_angles: Vec<f64> = (0..n).map(|i| i as f64 * TAU / n as f64).collect();
        Ok(LidarEnv {
            relative: beam_angles.iter().map(|a| (a.cos(), a.sin())).collect(),
            dirs: vec![Vector::zeros(); n],
            discs: Vec::new(),
            scratch: ScanScratch::default(),
            ranges: vec![0.0; n],
            reference_beams: false,
            beam_angles,
            diagonal: world.width().hypot(world.height()),
            start_clearance,
            fallback_start,
            fallback_goal,
            position: fallback_start,
            theta: 0.0,
            goal: fallback_goal,
            t: 0,
            wheels: (0.0, 0.0),
            scan: vec![s.range_max; n],
            min_beam: 0,
            last_action: -1.0,
            spawn_distance: (fallback_goal - fallback_start).norm(),
            movers: world.movers().iter().map(|m| (0.0, m.start)).collect(),
            settings,
            world,
        })
    }

    pub fn settings(&self) -> &LidarSettings {
        &self.settings
    }

    pub fn world(&self) -> &Arc<ArenaWorld> {
        &self.world
    }

    /// The pose (x, y, θ).
    pub fn pose(&self) -> (f64, f64, f64) {
        (self.position.x, self.position.y, self.theta)
    }

    /// Put the robot at (x, y) facing `theta` and read the LiDAR (the step
    /// count and the goal are unchanged).
    /// The LiDAR is read without noise.
    pub fn place(&mut self, x: f64, y: f64, theta: f64) {
        self.position = Point::new(x, y);
        self.theta = wrap_angle(theta);
        self.read_lidar(None);
    }

    /// The moving cylinders' centres and radii now.
    pub fn movers(&self) -> impl Iterator<Item = (Point, f64)> + '_ {
        self.movers
            .iter()
            .zip(self.world.movers())
            .map(|(&(_, c), m)| (c, m.radius))
    }

    /// The distance from `p` to the nearest obstacle, the moving cylinders
    /// where they are now included.
    fn clearance(&self, p: Point) -> f64 {
        self.movers()
            .map(|(c, r)| (p - c).norm() - r)
            .fold(self.world.clearance(p), f64::min)
    }

    /// Each moving cylinder one step along its schedule, along the chord
    /// from where it is, stopped short of the robot and of any static
    /// obstacle; a cylinder whose cut move would still end touching one
    /// stays where it is.
    fn move_movers(&mut self) {
        let world = Arc::clone(&self.world);
        let radius = self.settings.radius;
        for (state, m) in self.movers.iter_mut().zip(world.movers()) {
            let (progress, at) = *state;
            let delta = m.rate() * CONTROL_PERIOD;
            let to = m.at(progress + delta);
            let d = to - at;
            let length = d.norm();
            if length == 0.0 {
                *state = (progress + delta, to);
                continue;
            }
            let hit = [
                world.sweep(at, d, m.radius),
                disc_sweep(at, d, m.radius, self.position, radius),
            ]
            .into_iter()
            .flatten()
            .reduce(f64::min);
            *state = match hit {
                None => (progress + delta, to),
                Some(t) => {
                    let f = ((t * length - CONTACT_GAP) / length).max(0.0);
                    let cut = m.at(progress + delta * f);
                    let clear = (cut - self.position).norm() >= m.radius + radius && world.clearance(cut) >= m.radius;
                    if f > 0.0 && clear {
                        (progress + delta * f, cut)
                    } else {
                        (progress, at)
                    }
                }
            };
        }
    }

    /// The current LiDAR ranges (m), beam 0 ahead, counter-clockwise.
    pub fn scan(&self) -> &[f64] {
        &self.scan
    }

    pub fn goal_distance(&self) -> f64 {
        (self.goal - self.position).norm()
    }

    pub fn goal_heading(&self) -> f64 {
        let d = self.goal - self.position;
        wrap_angle(d.y.atan2(d.x) - self.theta)
    }

    pub fn obstacle_distance(&self) -> f64 {
        self.scan[self.min_beam]
    }

    pub fn obstacle_heading(&self) -> f64 {
        wrap_angle(self.beam_angles[self.min_beam])
    }

    /// Read every beam by a parry ray cast each (the reference the sweep
    /// is tested and benchmarked against) instead of the sweep.
    pub fn set_reference_beams(&mut self, on: bool) {
        self.reference_beams = on;
    }

    /// Read every beam; with `rng`, under the LiDAR's noise (per beam: the
    /// dropout draw, then the Gaussian).
    fn read_lidar(&mut self, mut rng: Option<&mut Rng>) {
        let (lo, hi) = (self.settings.range_min, self.settings.range_max);
        let noise = self.settings.noise;
        if self.reference_beams {
            for (i, a) in self.beam_angles.iter().enumerate() {
                let (sin, cos) = (self.theta + a).sin_cos();
                let dir = Vector::new(cos, sin);
                let mut r = self.world.ray(self.position, dir, hi).unwrap_or(hi);
                for (&(_, c), m) in self.movers.iter().zip(self.world.movers()) {
                    if let Some(t) = disc_ray(self.position, dir, r, c, m.radius) {
                        r = r.min(t);
                    }
                }
                self.ranges[i] = r;
            }
        } else {
            let (sin, cos) = self.theta.sin_cos();
            for (d, &(c, s)) in self.dirs.iter_mut().zip(&self.relative) {
                *d = Vector::new(c * cos - s * sin, s * cos + c * sin);
            }
            self.discs.clear();
            let world = &self.world;
            self.discs
                .extend(self.movers.iter().zip(world.movers()).map(|(&(_, c), m)| (c, m.radius)));
            let step = TAU / self.beam_angles.len() as f64;
            world.scan(
                self.position,
                self.theta,
                step,
                &self.dirs,
                hi,
                &self.discs,
                &mut self.scratch,
                &mut self.ranges,
            );
        }
        let mut min_beam = 0;
        for i in 0..self.ranges.len() {
            let mut r = self.ranges[i];
            if let Some(rng) = rng.as_deref_mut() {
                if noise.dropout > 0.0 && rng.random::<f64>() < noise.dropout {
                    r = hi;
                } else if noise.beam > 0.0 {
                    let n: f64 = rng.sample(StandardNormal);
                    r += noise.beam * n;
                }
            }
            let r = r.clamp(lo, hi);
            self.scan[i] = r;
            if r < self.scan[min_beam] {
                min_beam = i;
            }
        }
        self.min_beam = min_beam;
    }

    /// A uniform point with `clearance`, accepted by `also`; the fallback
    /// after [`MAX_DRAWS`] draws.
    fn draw_free(&self, rng: &mut Rng, clearance: f64, fallback: Point, also: impl Fn(Point) -> bool) -> Point {
        let (w, h) = (self.world.width(), self.world.height());
        for _ in 0..MAX_DRAWS {
            let x: f64 = rng.random_range(0.0..w);
            let y: f64 = rng.random_range(0.0..h);
            let p = Point::new(x, y);
            if self.clearance(p) >= clearance && also(p) {
                return p;
            }
        }
        fallback
    }
}

impl LidarEnv {
    /// A goal of a `region(…)` rule: x, y uniform over the rectangle, each
    /// draw tested for clearance, then (each remembered across draws with
    /// `independent_flags`) for its distance from the start and from the
    /// avoided points. The fallback after [`MAX_DRAWS`] draws.
    fn draw_region(&self, rng: &mut Rng, r: &crate::spec::GoalRegion) -> Point {
        let start = self.position;
        let (mut far, mut away) = (false, false);
        for _ in 0..MAX_DRAWS {
            let x = if r.x.0 < r.x.1 {
                rng.random_range(r.x.0..r.x.1)
            } else {
                r.x.0
            };
            let y = if r.y.0 < r.y.1 {
                rng.random_range(r.y.0..r.y.1)
            } else {
                r.y.0
            };
            let p = Point::new(x, y);
            if self.clearance(p) < r.clearance {
                continue;
            }
            let f = (p - start).norm() >= r.from_start;
            let a = r
                .avoid
                .iter()
                .all(|q| (p - Point::new(q.x, q.y)).norm() >= r.avoid_radius);
            if r.independent_flags {
                far |= f;
                away |= a;
            } else {
                (far, away) = (f, a);
            }
            if far && away {
                return p;
            }
        }
        self.fallback_goal
    }
}

impl LidarEnv {
    /// A new goal by the goal rule, away from where the robot is now, and
    /// its distance (`goal_spawn_distance`).
    fn draw_goal(&mut self, rng: &mut Rng) {
        self.goal = match &self.settings.goals {
            ArenaRule::Fixed(p) => *p,
            ArenaRule::Region(r) => {
                let r = r.clone();
                self.draw_region(rng, &r)
            }
            ArenaRule::UniformFree { clearance } => {
                let (start, threshold, clearance) = (self.position, self.settings.goal_threshold, *clearance);
                self.draw_free(rng, clearance, self.fallback_goal, |p| (p - start).norm() > threshold)
            }
        };
        self.spawn_distance = self.goal_distance();
    }
}

/// The first point of a 200 × 200 grid over the arena at least `clearance`
/// from every obstacle and the border.
fn first_free(world: &ArenaWorld, clearance: f64) -> Option<Point> {
    const N: u32 = 200;
    (0..N * N).find_map(|k| {
        let p = Point::new(
            (f64::from(k % N) + 0.5) / f64::from(N) * world.width(),
            (f64::from(k / N) + 0.5) / f64::from(N) * world.height(),
        );
        (world.clearance(p) >= clearance).then_some(p)
    })
}

impl GoalEnv for LidarEnv {
    fn action_space(&self) -> ActionSpace {
        ActionSpace::Discrete(self.settings.actions.len())
    }

    fn lidar_scan(&self) -> Option<crate::spec::LidarScan> {
        Some(crate::spec::LidarScan {
            heading: self.theta,
            ranges: self.scan.clone(),
        })
    }

    fn action_names(&self) -> Vec<(usize, &'static str)> {
        self.settings.actions.iter().map(|m| m.name()).enumerate().collect()
    }

    fn observation_dim(&self) -> usize {
        self.settings.beams + 6
    }

    fn goal_dim(&self) -> usize {
        2
    }

    fn reset(&mut self, rng: &mut Rng) {
        for (state, m) in self.movers.iter_mut().zip(self.world.movers()) {
            *state = (0.0, m.start);
        }
        match self.settings.start {
            Some(p) => {
                self.position = p;
                self.theta = 0.0;
            }
            None => {
                self.position = self.draw_free(rng, self.start_clearance, self.fallback_start, |_| true);
                self.theta = wrap_angle(rng.random_range(-PI..PI));
            }
        }
        self.draw_goal(rng);
        self.t = 0;
        self.wheels = (0.0, 0.0);
        self.last_action = -1.0;
        self.read_lidar(Some(rng));
    }

    fn step(&mut self, action: Action<'_>, rng: &mut Rng) -> StepOut {
        let unchanged = StepOut {
            events: Events::NONE,
            truncated: false,
            done: false,
        };
        let Action::Discrete(a) = action else {
            return unchanged;
        };
        let Some(&mv) = self.settings.actions.get(a) else {
            return unchanged;
        };
        let commanded = mv.wheels(self.settings.wheel_speed, self.settings.track);
        self.last_action = a as f64;
        let (mut left, mut right) = commanded;
        let noise = self.settings.noise;
        if mv != Move::Stop {
            // draws: the left wheel's noise, the right's, then their slips
            if noise.wheel > 0.0 {
                let (nl, nr): (f64, f64) = (rng.sample(StandardNormal), rng.sample(StandardNormal));
                left += noise.wheel * nl;
                right += noise.wheel * nr;
            }
            if noise.slip > 0.0 {
                left *= 1.0 - rng.random_range(0.0..noise.slip);
                right *= 1.0 - rng.random_range(0.0..noise.slip);
            }
        }
        if !self.movers.is_empty() {
            self.move_movers();
        }
        let s = &self.settings;
        let mut stopped = false;
        if mv != Move::Stop {
            let speed = (left + right) / 2.0;
            let omega = (right - left) / s.track;
            let turn = omega * CONTROL_PERIOD;
            // the centre's displacement over the step, in the robot's frame
            // (x ahead, y to the left), exact for a constant turn rate
            let (ahead, left_of) = if turn.abs() < 1e-12 {
                (speed * CONTROL_PERIOD, 0.0)
            } else {
                let r = speed / omega;
                (r * turn.sin(), r * (1.0 - turn.cos()))
            };
            let (sin, cos) = self.theta.sin_cos();
            let displacement = Vector::new(ahead * cos - left_of * sin, ahead * sin + left_of * cos);
            let mut done = 1.0;
            let length = displacement.norm();
            if length > 0.0 {
                let hit = self.movers().fold(
                    self.world.sweep(self.position, displacement, s.radius),
                    |best, (c, r)| match (best, disc_sweep(self.position, displacement, s.radius, c, r)) {
                        (Some(a), Some(b)) => Some(a.min(b)),
                        (a, b) => a.or(b),
                    },
                );
                if let Some(fraction) = hit {
                    stopped = true;
                    done = ((fraction * length - CONTACT_GAP) / length).max(0.0);
                }
            }
            self.position += displacement * done;
            self.theta = wrap_angle(self.theta + turn * done);
        }
        self.wheels = commanded;
        self.t += 1;
        // a still robot sees the same scan, unless something moved or the
        // LiDAR is noisy
        if mv != Move::Stop || !self.movers.is_empty() || noise.beam > 0.0 || noise.dropout > 0.0 {
            self.read_lidar(Some(rng));
        }
        let mut events = Events::NONE;
        if stopped || self.obstacle_distance() < self.settings.collision_distance {
            events = events.with(lidar_event::COLLIDE);
        }
        if self.goal_distance() < self.settings.goal_threshold {
            events = events.with(lidar_event::REACH_GOAL);
        }
        let truncated = self.t >= self.settings.max_steps;
        if truncated {
            events = events.with(lidar_event::TIMEOUT);
        }
        if self.settings.respawn && events.has(lidar_event::REACH_GOAL) {
            self.draw_goal(rng);
        }
        StepOut {
            events,
            truncated,
            done: false,
        }
    }

    fn observe(&self, out: &mut [f64]) {
        let s = &self.settings;
        let n = s.beams;
        for (o, r) in out[..n].iter_mut().zip(&self.scan) {
            *o = r / s.range_max;
        }
        out[n] = self.wheels.0 / s.wheel_speed;
        out[n + 1] = self.wheels.1 / s.wheel_speed;
        out[n + 2] = self.goal_heading() / PI;
        out[n + 3] = self.goal_distance() / self.diagonal;
        out[n + 4] = self.obstacle_distance() / s.range_max;
        out[n + 5] = self.min_beam as f64 / n as f64;
    }

    fn goal(&self, out: &mut [f64]) {
        out[0] = self.goal.x;
        out[1] = self.goal.y;
    }

    fn achieved(&self, out: &mut [f64]) {
        out[0] = self.position.x;
        out[1] = self.position.y;
    }

    fn set_goal(&mut self, goal: &[f64]) {
        if let [x, y, ..] = goal {
            self.goal = Point::new(*x, *y);
        }
    }

    fn reach_threshold(&self) -> f64 {
        self.settings.goal_threshold
    }

    fn goal_is_free(&self, goal: &[f64]) -> bool {
        match goal {
            [x, y, ..] => self.world.clearance(Point::new(*x, *y)) > 0.0,
            _ => false,
        }
    }

    fn event_names(&self) -> &'static [&'static str] {
        &LIDAR_EVENTS
    }

    fn signal_names(&self) -> &'static [&'static str] {
        &LIDAR_SIGNALS
    }

    fn signal(&self, index: usize) -> f64 {
        match index {
            0 => self.goal_distance(),
            1 => self.goal_heading(),
            2 => self.obstacle_distance(),
            3 => self.obstacle_heading(),
            4 => f64::from(self.t),
            5 => self.min_beam as f64,
            6 => self.last_action,
            7 => self.spawn_distance,
            _ => 0.0,
        }
    }

    fn steps(&self) -> u32 {
        self.t
    }

    fn as_lidar(&self) -> Option<&LidarEnv> {
        Some(self)
    }
}

/// `lidar_nav(arena)`.
pub static LIDAR_NAV: super::EnvDescriptor = super::EnvDescriptor {
    signature,
    discrete: |_| Some(true),
    positions: super::Positions::None,
    build,
    maze: super::params::no_maze,
    targets: false,
    trajectories: true,
};

fn signature() -> crate::signature::Signature {
    use super::params::max_steps;
    use crate::signature::params::{component, event, event_on, p, positive, required, signal};
    use crate::signature::{Default as D, Family, ItemRef, Ty};
    let mut lidar = component(
        "lidar_nav",
        Family::Env,
        "differential-drive robot with a 2-D LiDAR in an arena (TurtleBot goal seeking)",
        vec![
            required("world", Ty::Ref(ItemRef::Arena), "the arena"),
            p(
                "actions",
                Ty::Words(&[
                    "stop",
                    "cw",
                    "ccw",
                    "forward",
                    "left_fast",
                    "left",
                    "straight",
                    "right",
                    "right_fast",
                ]),
                D::Words(&["stop", "cw", "ccw", "forward"]),
                "discrete action set: paper 003's wheel commands (stop, one wheel cw or ccw, forward), or ROBOTIS DQN's arcs at 0.15 m/s turning 1.5, 0.75, 0, −0.75, −1.5 rad/s (left_fast … right_fast)",
            ),
            p(
                "respawn",
                Ty::Bool,
                D::Bool(false),
                "a reached goal is replaced by a new one from the arena's goal rule and the episode goes on (ROBOTIS)",
            ),
            p(
                "goal_threshold",
                positive(),
                D::Float(0.2),
                "distance at which the goal is reached (metres)",
            ),
            p(
                "collision_distance",
                positive(),
                D::Float(0.13),
                "minimum LiDAR range that counts as a collision (metres)",
            ),
            max_steps(500),
        ],
    );
    lidar.events = vec![
        event_on("reach", &["goal"], "`reach goal`: within `goal_threshold` of the goal"),
        event("collide", "a LiDAR beam reads less than `collision_distance`"),
        event("timeout", "the episode reached `max_steps`"),
    ];
    lidar.signals = vec![
        signal(
            "goal_distance",
            "Euclidean distance from the robot to the goal (m), through obstacles",
        ),
        signal(
            "goal_heading",
            "the goal's bearing minus the robot's heading, in (−π, π]",
        ),
        signal("obstacle_distance", "the smallest LiDAR beam (m)"),
        signal("obstacle_heading", "that beam's angle from the heading, in (−π, π]"),
        signal("step", "steps taken in this episode"),
        signal(
            "obstacle_index",
            "the index of the smallest LiDAR beam (0 ahead, counter-clockwise; the reference's `state[-1]`)",
        ),
        signal(
            "action",
            "the index in `actions:` of the step's action (−1 after a reset)",
        ),
        signal(
            "goal_spawn_distance",
            "the goal distance when the goal was drawn, at the reset or its respawn (m; ROBOTIS's `goal_distance`)",
        ),
    ];
    lidar
}

fn build(spec: &Spec, p: Params<'_>, worlds: &mut crate::world::Worlds) -> Result<Box<dyn GoalEnv + Send>, BuildError> {
    let arena_id = p.reference("world")?;
    let world = worlds.arena(spec, arena_id)?;
    let settings = settings(&p, spec, arena_id)?;
    // the settings join the arena's robot, LiDAR and goals with the env's
    // own parameters: a fault names both items
    let env = LidarEnv::new(world, settings).map_err(|e| p.fault(format!("(in arena `{arena_id}`) {e}")))?;
    Ok(Box::new(env))
}

/// A `lidar_nav`'s settings: the arena's robot, LiDAR, goals and start
/// (the checker filled their defaults), and the env's `actions`,
/// thresholds and `max_steps`.
fn settings(p: &Params<'_>, spec: &Spec, arena_id: &str) -> Result<LidarSettings, BuildError> {
    let arena = spec
        .arenas
        .get(arena_id)
        .ok_or_else(|| fault(arena_id, "no such arena in the spec"))?;
    let crate::spec::Robot {
        wheel_speed,
        radius,
        track,
        ..
    } = arena.robot;
    let crate::spec::Lidar {
        beams,
        range_min,
        range_max,
        ..
    } = arena.lidar;
    let beams = beams as usize;
    let goals = match &arena.goals {
        crate::spec::ArenaGoals::UniformFree { clearance } => ArenaRule::UniformFree { clearance: *clearance },
        crate::spec::ArenaGoals::Fixed(at) => ArenaRule::Fixed(Point::new(at.x, at.y)),
        crate::spec::ArenaGoals::Region(r) => ArenaRule::Region(r.clone()),
    };
    let actions = match p.get("actions")? {
        Value::List(words) => words
            .iter()
            .map(|w| match w {
                Value::Word(name) => Move::from_name(name).ok_or_else(|| p.fault(format!("unknown action `{name}`"))),
                other => Err(p.fault(format!("`actions` should list words, found {other:?}"))),
            })
            .collect::<Result<Vec<_>, _>>()?,
        other => return Err(p.fault(format!("`actions` should be a list, found {other:?}"))),
    };
    Ok(LidarSettings {
        actions,
        wheel_speed,
        radius,
        track,
        beams,
        range_min,
        range_max,
        goals,
        start: arena.start.map(|s| Point::new(s.x, s.y)),
        goal_threshold: p.float("goal_threshold")?,
        collision_distance: p.float("collision_distance")?,
        max_steps: p.uint("max_steps")?,
        noise: RobotNoise {
            wheel: arena.robot.wheel_noise,
            slip: arena.robot.slip,
            beam: arena.lidar.noise,
            dropout: arena.lidar.dropout,
        },
        respawn: p.boolean("respawn")?,
    })
}
