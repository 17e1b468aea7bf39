//! The checked program as plain data: the one contract between the front end
//! and the runtime.
//!
//! Everything here is resolved: references are item ids, every parameter of
//! every component is present (defaults filled in), maps are validated, and
//! reward formulas name only known signals and functions. A spec serialises to
//! RON (`reach compile`) and reads back to the same value; results folders
//! keep the spec they ran. Nothing in this module knows the AST or pest.

mod objects;
mod read;

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

pub use objects::{
    Colour, DoorState, GridAgent, GridState, LidarScan, Object, ObjectKind, Passenger, RoadScene, Scene,
};
pub use read::{fault, BuildError, Cause, Params};

/// The most tiles a maze may have: the world model keeps per-tile tables.
pub const MAX_MAZE_TILES: u64 = 4_000_000;

/// The rewards of an experiment that names none: `std::rewards::sparse`,
/// -1 per step, 0 and the end on `reach goal` (the maze envs' own reward).
pub const DEFAULT_REWARDS: &str = "std::rewards::sparse";

/// The most targets an `exact` order (`plan::order::Orderer::Exact`)
/// accepts: Held–Karp is O(2^k k^2) in time and O(2^k k) in memory.
pub const MAX_EXACT: usize = 15;

/// Bumped whenever a field changes meaning.
pub const SPEC_VERSION: u32 = 3;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    pub version: u32,
    /// The script this spec was compiled from, as given on the command line.
    pub source: String,
    pub mazes: BTreeMap<String, Maze>,
    pub roads: BTreeMap<String, Road>,
    pub arenas: BTreeMap<String, Arena>,
    /// Pinball tables; left out of a spec that has none, so specs without
    /// tables read and write as before.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub tables: BTreeMap<String, Table>,
    pub envs: BTreeMap<String, Env>,
    pub rewards: BTreeMap<String, Rewards>,
    pub agents: BTreeMap<String, Agent>,
    pub experiments: BTreeMap<String, Experiment>,
    /// Where each item was defined in the checked sources, so that a fault
    /// at run time can point at the script line. Empty for a spec read
    /// from RON; never serialised.
    #[serde(skip)]
    pub origins: Origins,
}

/// Item id → the span of the item's name in the sources it was checked
/// from. Not part of a spec's meaning: two specs are equal whatever their
/// origins.
#[derive(Clone, Debug, Default)]
pub struct Origins(pub BTreeMap<String, crate::span::Span>);

impl PartialEq for Origins {
    fn eq(&self, _: &Origins) -> bool {
        true
    }
}

impl Origins {
    /// Where item `id` was defined, if the spec came from a script.
    pub fn of(&self, id: &str) -> Option<crate::span::Span> {
        self.0.get(id).copied()
    }
}

/// A resolved parameter value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Value {
    Int(i64),
    Float(f64),
    Bool(bool),
    Str(String),
    Point(f64, f64),
    List(Vec<Value>),
    Range(f64, f64),
    Count(u64, Unit),
    /// A bare word from a fixed set (`uniform_free`, `stop`).
    Word(String),
    /// A variant or component with all its parameters.
    Call(Component),
    /// The id of another item.
    Ref(String),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Unit {
    Steps,
    Episodes,
}

impl Unit {
    /// The word a script writes after a count.
    pub fn as_str(self) -> &'static str {
        match self {
            Unit::Steps => "steps",
            Unit::Episodes => "episodes",
        }
    }
}

/// A registered component or variant with every parameter filled in.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Component {
    pub name: String,
    pub params: BTreeMap<String, Value>,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Point {
    pub x: f64,
    pub y: f64,
}

/// A tile of a maze: column from the left, row from the top, from 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tile {
    pub col: u32,
    pub row: u32,
}

/// A wall segment between two points.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Segment {
    pub from: Point,
    pub to: Point,
}

/// A maze in map coordinates: x grows to the right, y grows downwards from
/// the top-left corner, one unit per tile. The environment converts to its
/// own frame (`frame: centered | row_col`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Maze {
    pub doc: Option<String>,
    pub width: u32,
    pub height: u32,
    pub layout: Layout,
    /// Start tiles (`S` glyphs or `start:`), in reading order.
    pub starts: Vec<Tile>,
    /// Goal tiles (`G` glyphs or `goal:`), in reading order.
    pub goals: Vec<Tile>,
    /// The generator the layout came from (`maze m = backtracker(…)`), if
    /// any; the layout holds its output, so nothing downstream reruns it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub generator: Option<Component>,
    /// Objects (map glyphs and `objects:` entries), in reading order, glyphs first.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub objects: Vec<Object>,
    /// Taxi's passenger, when the maze fixes one (`passenger: (from, to)`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub passenger: Option<Passenger>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Layout {
    /// Walls fill tiles: one string per row, `#` wall and `.` free.
    Blocks { rows: Vec<String> },
    /// Walls sit between tiles (and, for `size` mazes, anywhere).
    Walls { segments: Vec<Segment> },
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Road {
    pub doc: Option<String>,
    pub nodes: Vec<RoadNode>,
    /// Directed edges as indices into `nodes`.
    pub edges: Vec<(usize, usize)>,
    /// The generator the nodes came from, if any.
    pub generator: Option<Component>,
    /// Which nodes are an episode's targets (`pick(1)` when the script
    /// says nothing).
    pub targets: RoadTargets,
    /// Lights drawn per episode besides those on nodes (none by default).
    pub lights: RoadLights,
    /// Where an episode starts (a random node by default).
    pub start: RoadStart,
}

/// A road's `targets:`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum RoadTargets {
    /// These nodes, by name, every episode.
    Nodes(Vec<String>),
    /// Each node with probability `p`, at least `at_least` of them.
    Random { p: f64, at_least: u32 },
    /// Exactly `n` distinct nodes drawn uniformly.
    Pick(u32),
}

impl RoadTargets {
    /// One target drawn per episode: the single-target task.
    pub const DEFAULT: RoadTargets = RoadTargets::Pick(1);
}

/// A road's `lights:` drawn per episode.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum RoadLights {
    /// Only the lights written on nodes.
    None,
    /// Each node gets a light with probability `p`, `green` and `red` steps.
    Random { p: f64, green: u32, red: u32 },
}

/// A road's `start:`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum RoadStart {
    /// A uniformly drawn node that is not a target.
    RandomFree,
    /// This node, by name.
    Node(String),
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoadNode {
    pub name: String,
    pub position: Point,
    pub light: Option<Light>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Light {
    pub green: u32,
    pub red: u32,
    pub offset: u32,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Arena {
    pub doc: Option<String>,
    pub width: f64,
    pub height: f64,
    pub obstacles: Vec<Obstacle>,
    pub robot: Robot,
    pub lidar: Lidar,
    pub goals: ArenaGoals,
    /// A fixed start; `None`: uniform over free space.
    pub start: Option<Point>,
}

/// A pinball table (Konidaris & Barto 2009): the unit square, x right and
/// y down from the top-left corner, with polygon obstacles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table {
    pub doc: Option<String>,
    /// The ball's radius.
    pub ball: f64,
    /// The target disc's centre.
    pub target: Point,
    pub target_radius: f64,
    /// Start positions; an episode starts at one drawn uniformly.
    pub starts: Vec<Point>,
    /// The obstacles, each a simple polygon of at least 3 points, in order.
    pub polygons: Vec<Vec<Point>>,
}

/// An arena's robot: `robot: diff_drive(…)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Robot {
    /// Maximum wheel speed (m/s).
    pub wheel_speed: f64,
    /// Body radius (m).
    pub radius: f64,
    /// Distance between the wheels (m).
    pub track: f64,
    /// σ of the Gaussian added to each driven wheel's speed per step (m/s).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub wheel_noise: f64,
    /// The largest fraction of a wheel's speed lost to slip per step.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub slip: f64,
}

/// Noise options left at 0 are not written, so specs without noise keep
/// their bytes.
fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

impl Robot {
    /// A TurtleBot3 Burger, the robot of an arena that names none.
    pub const BURGER: Robot = Robot {
        wheel_speed: 0.4,
        radius: 0.105,
        track: 0.16,
        wheel_noise: 0.0,
        slip: 0.0,
    };
}

/// An arena's LiDAR: `lidar: beams(count, range: lo..hi)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Lidar {
    pub beams: u32,
    /// Readings are clipped to `range_min..=range_max` (m).
    pub range_min: f64,
    pub range_max: f64,
    /// σ of the Gaussian added to each beam (m).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub noise: f64,
    /// The probability that a beam is dropped (reads `range_max`).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub dropout: f64,
}

impl Lidar {
    /// An LDS-01, the LiDAR of an arena that names none.
    pub const LDS_01: Lidar = Lidar {
        beams: 360,
        range_min: 0.12,
        range_max: 3.5,
        noise: 0.0,
        dropout: 0.0,
    };
}

/// Where an arena's goals lie: `goals:`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ArenaGoals {
    /// Uniform over free space, at least `clearance` (m) from obstacles.
    UniformFree { clearance: f64 },
    /// One point.
    Fixed(Point),
    /// Uniform over a rectangle with the reference's rejections.
    Region(GoalRegion),
}

/// `region(x: lo..hi, y: lo..hi, …)`: goals uniform over the rectangle,
/// redrawn until at least `clearance` from every obstacle, at least
/// `from_start` from the episode's start and at least `avoid_radius` from
/// each of the `avoid` points (Autonav-RL-Gym's `module_sim_to_real`).
/// With `independent_flags` the last two tests are the reference's loop:
/// each is remembered once a draw has passed it, and the draw that
/// completes the pair is kept even if it fails the other.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoalRegion {
    pub x: (f64, f64),
    pub y: (f64, f64),
    pub clearance: f64,
    pub from_start: f64,
    pub avoid: Vec<Point>,
    pub avoid_radius: f64,
    pub independent_flags: bool,
}

impl ArenaGoals {
    /// The clearance of `uniform_free` goals when none is given (m).
    pub const CLEARANCE: f64 = 0.3;
    /// The goals of an arena that names none.
    pub const DEFAULT: ArenaGoals = ArenaGoals::UniformFree {
        clearance: ArenaGoals::CLEARANCE,
    };
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Obstacle {
    Box {
        centre: Point,
        size: Point,
    },
    Wall(Segment),
    Cylinder {
        centre: Point,
        radius: f64,
    },
    /// A cylinder that moves: `centre` is where it is at the start of every
    /// episode.
    Moving {
        centre: Point,
        radius: f64,
        motion: Motion,
    },
}

/// How a moving cylinder moves (arena metres and seconds).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Motion {
    /// About `centre` at `rate` rad/s, counter-clockwise when positive.
    Orbit { centre: Point, rate: f64 },
    /// Along the closed loop from the cylinder's start through `points` and
    /// back, at `speed` m/s.
    Path { points: Vec<Point>, speed: f64 },
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Env {
    pub doc: Option<String>,
    /// The environment kind with all its parameters (the world is `Ref`).
    pub kind: Component,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rewards {
    pub doc: Option<String>,
    /// Summed on every step where no event rule fires.
    pub each_step: Vec<Formula>,
    /// On a step where rules fire, the reward is the sum of theirs and
    /// replaces the `each step` formulas (so `sparse` gives 0 at the goal,
    /// as the RGL code does, and a collision gives exactly its penalty).
    pub rules: Vec<RewardRule>,
}

impl Rewards {
    /// Whether any formula of the block reads signal `name`.
    pub fn uses_signal(&self, name: &str) -> bool {
        let rewards = self.rules.iter().map(|r| &r.reward);
        self.each_step.iter().chain(rewards).any(|f| f.uses_signal(name))
    }

    /// [`DEFAULT_REWARDS`]: -1 per step, 0 and the end on reaching the goal,
    /// as `std::rewards::sparse` is written (a test keeps the two equal).
    pub fn sparse() -> Rewards {
        Rewards {
            doc: None,
            each_step: vec![Formula::Neg(Box::new(Formula::Number(1.0)))],
            rules: vec![RewardRule {
                event: EventSpec {
                    name: "reach".into(),
                    object: Some("goal".into()),
                    arg: None,
                    at: None,
                },
                reward: Formula::Number(0.0),
                end: Some(1.0),
            }],
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RewardRule {
    pub event: EventSpec,
    pub reward: Formula,
    /// `end` (probability 1) or `end with p P`.
    pub end: Option<f64>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EventSpec {
    pub name: String,
    pub object: Option<String>,
    pub arg: Option<String>,
    pub at: Option<String>,
}

/// The deepest nesting of a formula the checker accepts and the reward
/// compiler runs.
pub const MAX_FORMULA_DEPTH: usize = 256;

/// A reward formula over the environment's signals.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Formula {
    Number(f64),
    Bool(bool),
    Signal(String),
    Neg(Box<Formula>),
    Not(Box<Formula>),
    Binary(BinaryOp, Box<Formula>, Box<Formula>),
    If(Box<Formula>, Box<Formula>, Box<Formula>),
    Call(Function, Vec<Formula>),
}

impl Formula {
    /// Whether the formula reads signal `name` (itself, or its `prev` or `delta`).
    pub fn uses_signal(&self, name: &str) -> bool {
        let mut stack: Vec<&Formula> = vec![self];
        while let Some(f) = stack.pop() {
            match f {
                Formula::Signal(s) if s == name => return true,
                Formula::Number(_) | Formula::Bool(_) | Formula::Signal(_) => {}
                Formula::Neg(a) | Formula::Not(a) => stack.push(a),
                Formula::Binary(_, a, b) => stack.extend([&**a, &**b]),
                Formula::If(a, b, c) => stack.extend([&**a, &**b, &**c]),
                Formula::Call(_, args) => stack.extend(args),
            }
        }
        false
    }

    /// How deeply the formula nests (a number or signal is 1).
    pub fn depth(&self) -> usize {
        let mut deepest = 0;
        let mut stack: Vec<(&Formula, usize)> = vec![(self, 1)];
        while let Some((f, d)) = stack.pop() {
            deepest = deepest.max(d);
            match f {
                Formula::Number(_) | Formula::Bool(_) | Formula::Signal(_) => {}
                Formula::Neg(a) | Formula::Not(a) => stack.push((a, d + 1)),
                Formula::Binary(_, a, b) => {
                    stack.push((a, d + 1));
                    stack.push((b, d + 1));
                }
                Formula::If(a, b, c) => {
                    stack.push((a, d + 1));
                    stack.push((b, d + 1));
                    stack.push((c, d + 1));
                }
                Formula::Call(_, args) => stack.extend(args.iter().map(|x| (x, d + 1))),
            }
        }
        deepest
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum BinaryOp {
    Or,
    And,
    Eq,
    Ne,
    Lt,
    Le,
    Gt,
    Ge,
    Add,
    Sub,
    Mul,
    Div,
    Rem,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Function {
    Abs,
    Min,
    Max,
    Clip,
    Frac,
    Sqrt,
    Exp,
    Atan2,
    /// `round(x, digits)`: Python's `round(x, digits)`, `digits` a whole
    /// number in 0..=15.
    Round,
    /// `pow(x, y)`: x to the power y (`f64::powf`, Python's `x ** y`).
    Pow,
    /// Previous value of a signal minus its current value.
    Delta,
    /// Previous value of a signal.
    Prev,
}

impl Function {
    pub const ALL: [(&'static str, Function, usize); 12] = [
        ("abs", Function::Abs, 1),
        ("min", Function::Min, 2),
        ("max", Function::Max, 2),
        ("clip", Function::Clip, 3),
        ("frac", Function::Frac, 1),
        ("sqrt", Function::Sqrt, 1),
        ("exp", Function::Exp, 1),
        ("atan2", Function::Atan2, 2),
        ("round", Function::Round, 2),
        ("pow", Function::Pow, 2),
        ("delta", Function::Delta, 1),
        ("prev", Function::Prev, 1),
    ];
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Agent {
    pub doc: Option<String>,
    pub policy: Option<Component>,
    pub navigator: Option<Component>,
    pub pretrain: Option<Pretrain>,
    pub planner: Option<Component>,
    pub order: Option<Component>,
    /// A novelty module (`novelty:`), whose bonus is the rewards' signal
    /// `novelty`; absent in older specs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub novelty: Option<Component>,
    /// A checkpoint to start from.
    pub load: Option<String>,
    /// Whether the policy stops learning after pretraining (from the start when there is none).
    pub freeze: bool,
    /// The goals of its training episodes (`goals: gsrl(…)`); the env's when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goals: Option<Component>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pretrain {
    pub episodes: u64,
    pub env: String,
    /// A goal curriculum (`curriculum: goal_disc(…)`).
    pub curriculum: Option<Component>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    pub doc: Option<String>,
    pub env: String,
    /// The rewards block; an experiment that names none runs
    /// [`DEFAULT_REWARDS`], which the checker puts in the spec.
    pub rewards: String,
    pub agents: Vec<String>,
    pub seeds: Vec<u64>,
    /// The budget in env steps; with `budget_episodes`, an upper bound:
    /// the episodes times the env's `max_steps`.
    pub budget_steps: u64,
    /// `budget: N episodes`: training ends after N training episodes (left
    /// out of specs budgeted in steps).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub budget_episodes: Option<u64>,
    pub schedules: Vec<Schedule>,
    pub output: Option<String>,
    pub publish: Option<Publish>,
    /// `sweep { … }`: parameters varied over points; left out of a spec
    /// that has none, so specs without sweeps read and write as before.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sweep: Option<Sweep>,
    /// `band: ci95`: the plots' band (left out of specs with the default).
    #[serde(default, skip_serializing_if = "Band::is_std")]
    pub band: Band,
}

/// The band around a plotted mean over seeds: an experiment's `band: std |
/// ci95`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Band {
    /// ± one population standard deviation.
    #[default]
    Std,
    /// The 95 % confidence interval of the mean: ± t(0.975, n − 1) · s / √n,
    /// s the sample standard deviation of the n seeds (Student's t).
    Ci95,
}

impl Band {
    fn is_std(&self) -> bool {
        *self == Band::Std
    }
}

/// An experiment's sweep: the axes and how they combine into points.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sweep {
    /// `zip`: the k-th values of every axis together (all as long);
    /// otherwise every combination, the first axis slowest.
    pub zip: bool,
    pub axes: Vec<SweepAxis>,
}

/// One swept parameter with its checked values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepAxis {
    /// The path as the script writes it (`rgl.planner.eta_node`): the
    /// column name in the tables.
    pub name: String,
    /// The item id of the agent or env whose parameter varies.
    pub item: String,
    /// For an agent: which component (`policy`, `navigator`, `planner`,
    /// `order`, `curriculum`); `None` for the env's kind.
    pub field: Option<String>,
    pub param: String,
    pub values: Vec<Value>,
}

/// The agent fields a sweep can reach into.
pub const SWEEP_FIELDS: [&str; 6] = ["policy", "navigator", "planner", "order", "curriculum", "novelty"];

impl Sweep {
    /// The points: per point, one value index per axis.
    pub fn points(&self) -> Vec<Vec<usize>> {
        if self.zip {
            let n = self.axes.iter().map(|a| a.values.len()).min().unwrap_or(0);
            return (0..n).map(|k| vec![k; self.axes.len()]).collect();
        }
        let mut points: Vec<Vec<usize>> = vec![Vec::new()];
        for axis in &self.axes {
            points = points
                .into_iter()
                .flat_map(|p| {
                    (0..axis.values.len()).map(move |k| {
                        let mut q = p.clone();
                        q.push(k);
                        q
                    })
                })
                .collect();
        }
        points
    }

    /// How many points, without listing them (saturating).
    pub fn len(&self) -> u64 {
        if self.zip {
            return self.axes.iter().map(|a| a.values.len() as u64).min().unwrap_or(0);
        }
        self.axes
            .iter()
            .fold(1u64, |n, a| n.saturating_mul(a.values.len() as u64))
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl SweepAxis {
    /// Whether the axis varies something the job of `agent` in `env` uses.
    pub fn touches(&self, agent: &str, env: &str) -> bool {
        match self.field {
            Some(_) => self.item == agent,
            None => self.item == env,
        }
    }
}

impl Spec {
    /// The component an axis varies, to read or replace its parameter.
    pub fn swept_component(&mut self, axis: &SweepAxis) -> Option<&mut Component> {
        match axis.field.as_deref() {
            None => self.envs.get_mut(&axis.item).map(|e| &mut e.kind),
            Some(field) => {
                let agent = self.agents.get_mut(&axis.item)?;
                match field {
                    "policy" => agent.policy.as_mut(),
                    "navigator" => agent.navigator.as_mut(),
                    "planner" => agent.planner.as_mut(),
                    "order" => agent.order.as_mut(),
                    "curriculum" => agent.pretrain.as_mut().and_then(|p| p.curriculum.as_mut()),
                    "novelty" => agent.novelty.as_mut(),
                    _ => None,
                }
            }
        }
    }
}

impl Value {
    /// How a value is written in the tables' sweep columns and series
    /// labels: numbers as Rust prints them (shortest round trip), words,
    /// strings and ids bare, calls as the script writes them.
    pub fn show(&self) -> String {
        match self {
            Value::Int(n) => n.to_string(),
            Value::Float(x) => x.to_string(),
            Value::Bool(b) => b.to_string(),
            Value::Str(s) | Value::Word(s) | Value::Ref(s) => s.clone(),
            Value::Point(x, y) => format!("({x}, {y})"),
            Value::List(items) => format!("[{}]", items.iter().map(Value::show).collect::<Vec<_>>().join(", ")),
            Value::Range(a, b) => format!("{a}..{b}"),
            Value::Count(n, unit) => format!("{n} {}", unit.as_str()),
            Value::Call(c) => format!(
                "{}({})",
                c.name,
                c.params
                    .iter()
                    .map(|(k, v)| format!("{k}: {}", v.show()))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    }

    /// The value as a number, for plotting it (`None`: not a number).
    pub fn as_number(&self) -> Option<f64> {
        match self {
            Value::Int(n) => Some(*n as f64),
            Value::Float(x) => Some(*x),
            Value::Count(n, _) => Some(*n as f64),
            _ => None,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Schedule {
    /// The period in env steps; 0 when it is counted in episodes.
    pub every_steps: u64,
    pub action: Action,
    /// `every N episodes`: the period in training episodes (left out of
    /// specs counted in steps, so they read and write as before).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub every_episodes: Option<u64>,
    /// `evaluate … in [ENV, …]`: the env ids it is measured in, in order;
    /// empty: the experiment's own env, as before.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub envs: Vec<String>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Action {
    Evaluate(Component),
    SnapshotGraph,
    /// `snapshot trajectories(episodes: N)`: test episodes drawn over the world.
    SnapshotTrajectories(Component),
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Publish {
    pub key: String,
    pub every_steps: Option<u64>,
}

/// The world an env moves in, with its item id.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum World<'s> {
    Maze(&'s str, &'s Maze),
    Road(&'s str, &'s Road),
    Arena(&'s str, &'s Arena),
    Table(&'s str, &'s Table),
}

impl Spec {
    /// The world item env `env_id` names as its `world:` (`None` for an
    /// unknown env or a kind without one, such as `playground`).
    pub fn world_of(&self, env_id: &str) -> Option<World<'_>> {
        let Value::Ref(id) = self.envs.get(env_id)?.kind.params.get("world")? else {
            return None;
        };
        if let Some((id, maze)) = self.mazes.get_key_value(id) {
            return Some(World::Maze(id, maze));
        }
        if let Some((id, road)) = self.roads.get_key_value(id) {
            return Some(World::Road(id, road));
        }
        if let Some((id, table)) = self.tables.get_key_value(id) {
            return Some(World::Table(id, table));
        }
        let (id, arena) = self.arenas.get_key_value(id)?;
        Some(World::Arena(id, arena))
    }

    /// The id of the default rewards, put in the spec if it lacks them.
    pub fn default_rewards(&mut self) -> String {
        self.rewards
            .entry(DEFAULT_REWARDS.to_string())
            .or_insert_with(Rewards::sparse);
        DEFAULT_REWARDS.to_string()
    }

    /// A spec with nothing in it yet, compiled from `source`.
    pub fn empty(source: impl Into<String>) -> Spec {
        Spec {
            version: SPEC_VERSION,
            source: source.into(),
            mazes: BTreeMap::new(),
            roads: BTreeMap::new(),
            arenas: BTreeMap::new(),
            tables: BTreeMap::new(),
            envs: BTreeMap::new(),
            rewards: BTreeMap::new(),
            agents: BTreeMap::new(),
            experiments: BTreeMap::new(),
            origins: Origins::default(),
        }
    }

    pub fn to_ron(&self) -> Result<String, ron::Error> {
        let config = ron::ser::PrettyConfig::new()
            .indentor("  ".to_string())
            .struct_names(true);
        // Formulas nest up to `MAX_FORMULA_DEPTH`, deeper than ron's default limit.
        ron::Options::default()
            .without_recursion_limit()
            .to_string_pretty(self, config)
    }

    pub fn to_json(&self) -> Result<String, serde_json::Error> {
        serde_json::to_string_pretty(self)
    }

    pub fn from_ron(text: &str) -> Result<Spec, ron::error::SpannedError> {
        ron::Options::default().without_recursion_limit().from_str(text)
    }
}
