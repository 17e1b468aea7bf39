//! Spec → runtime components, in one place.
//!
//! The checker guarantees that every parameter is present and well typed, so
//! reading a spec here can only fail if the spec was edited by hand (a RON
//! file given to `reach run`); such faults are reported as [`BuildError`]s
//! naming the item and parameter, never as panics.

use std::collections::HashMap;
use std::sync::Arc;

use crate::env::{ActionSpace, Dynamics, GoalEnv, GridMaze, Noise, PointMaze, PointRule, PointSettings, TileRule};
use crate::learn::agent::{LearnError, Learner, Spaces};
use crate::learn::dqn::{Dqn, DqnConfig, Support, TdLoss};
use crate::learn::her::{self, Strategy};
use crate::learn::input::{GoalInput, Layout};
use crate::learn::net::Activation;
use crate::learn::optim::AdamConfig;
use crate::learn::pg::{Pg, PgConfig, PgKind};
use crate::learn::random::RandomLearner;
use crate::learn::sac::{Sac, SacConfig};
use crate::learn::schedule::Epsilon;
use crate::spec::{self, Component, Spec, Value};
use crate::world::{Frame, MazeWorld, Point};

#[derive(Debug, Clone, PartialEq)]
pub struct BuildError(pub String);

impl std::fmt::Display for BuildError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BuildError {}

impl From<BuildError> for crate::diag::Diagnostic {
    fn from(e: BuildError) -> Self {
        crate::diag::Diagnostic::error(crate::diag::codes::BUILD, e.0)
    }
}

fn fault(item: &str, what: impl std::fmt::Display) -> BuildError {
    BuildError(format!("spec item `{item}`: {what}"))
}

/// Typed reads of a component's parameters.
struct Params<'a> {
    item: &'a str,
    c: &'a Component,
}

impl<'a> Params<'a> {
    fn get(&self, key: &str) -> Result<&'a Value, BuildError> {
        self.c
            .params
            .get(key)
            .ok_or_else(|| fault(self.item, format!("`{}` has no parameter `{key}`", self.c.name)))
    }

    fn int(&self, key: &str) -> Result<i64, BuildError> {
        match self.get(key)? {
            Value::Int(n) => Ok(*n),
            other => Err(fault(
                self.item,
                format!("`{key}` should be an integer, found {other:?}"),
            )),
        }
    }

    fn uint(&self, key: &str) -> Result<u32, BuildError> {
        let n = self.int(key)?;
        u32::try_from(n).map_err(|_| fault(self.item, format!("`{key}` = {n} is out of range")))
    }

    fn float(&self, key: &str) -> Result<f64, BuildError> {
        match self.get(key)? {
            Value::Float(x) => Ok(*x),
            Value::Int(n) => Ok(*n as f64),
            other => Err(fault(self.item, format!("`{key}` should be a number, found {other:?}"))),
        }
    }

    fn call(&self, key: &str) -> Result<&'a Component, BuildError> {
        match self.get(key)? {
            Value::Call(c) => Ok(c),
            other => Err(fault(
                self.item,
                format!("`{key}` should be an option, found {other:?}"),
            )),
        }
    }

    fn reference(&self, key: &str) -> Result<&'a str, BuildError> {
        match self.get(key)? {
            Value::Ref(id) => Ok(id),
            other => Err(fault(
                self.item,
                format!("`{key}` should name an item, found {other:?}"),
            )),
        }
    }
}

/// Worlds built once per spec and shared by every env copy.
#[derive(Default)]
pub struct Worlds {
    mazes: HashMap<String, Arc<MazeWorld>>,
    roads: HashMap<String, Arc<crate::world::RoadWorld>>,
    arenas: HashMap<String, Arc<crate::world::ArenaWorld>>,
}

impl Worlds {
    pub fn maze(&mut self, spec: &Spec, id: &str) -> Result<Arc<MazeWorld>, BuildError> {
        cached(&mut self.mazes, &spec.mazes, id, "maze", |maze| {
            validate_maze(maze)?;
            Ok(MazeWorld::new(maze, 0.0))
        })
    }

    pub fn road(&mut self, spec: &Spec, id: &str) -> Result<Arc<crate::world::RoadWorld>, BuildError> {
        cached(&mut self.roads, &spec.roads, id, "road", crate::world::RoadWorld::new)
    }

    pub fn arena(&mut self, spec: &Spec, id: &str) -> Result<Arc<crate::world::ArenaWorld>, BuildError> {
        cached(
            &mut self.arenas,
            &spec.arenas,
            id,
            "arena",
            crate::world::ArenaWorld::new,
        )
    }
}

/// The world `id` from `cache`, or built from the spec's item `id` (a
/// `what`) and kept there.
fn cached<S, W>(
    cache: &mut HashMap<String, Arc<W>>,
    items: &std::collections::BTreeMap<String, S>,
    id: &str,
    what: &str,
    build: impl FnOnce(&S) -> Result<W, String>,
) -> Result<Arc<W>, BuildError> {
    if let Some(w) = cache.get(id) {
        return Ok(w.clone());
    }
    let item = items
        .get(id)
        .ok_or_else(|| fault(id, format!("no such {what} in the spec")))?;
    let world = Arc::new(build(item).map_err(|e| fault(id, e))?);
    cache.insert(id.to_string(), world.clone());
    Ok(world)
}

/// What the checker guarantees about a maze, checked again for specs read
/// from RON (which may have been edited by hand).
pub fn validate_maze(maze: &spec::Maze) -> Result<(), String> {
    let (w, h) = (maze.width, maze.height);
    if w == 0 || h == 0 || u64::from(w) * u64::from(h) > spec::MAX_MAZE_TILES {
        return Err(format!("a maze of {w} x {h} tiles"));
    }
    let free = |t: &spec::Tile| match &maze.layout {
        spec::Layout::Blocks { rows } => rows[t.row as usize].as_bytes()[t.col as usize] == b'.',
        spec::Layout::Walls { .. } => true,
    };
    match &maze.layout {
        spec::Layout::Blocks { rows } => {
            if rows.len() != h as usize {
                return Err(format!("{} rows for a height of {h}", rows.len()));
            }
            if let Some((r, row)) = rows
                .iter()
                .enumerate()
                .find(|(_, row)| row.len() != w as usize || row.bytes().any(|b| b != b'#' && b != b'.'))
            {
                return Err(format!("row {r} is not {w} tiles of `#` and `.`: {row:?}"));
            }
        }
        spec::Layout::Walls { segments } => {
            let inside = |p: &spec::Point| {
                p.x.is_finite()
                    && p.y.is_finite()
                    && (0.0..=f64::from(w)).contains(&p.x)
                    && (0.0..=f64::from(h)).contains(&p.y)
            };
            if let Some(s) = segments.iter().find(|s| !inside(&s.from) || !inside(&s.to)) {
                return Err(format!("the wall {:?} -> {:?} leaves the maze", s.from, s.to));
            }
        }
    }
    for (what, tiles) in [("start", &maze.starts), ("goal", &maze.goals)] {
        if let Some(t) = tiles.iter().find(|t| t.col >= w || t.row >= h || !free(t)) {
            return Err(format!(
                "the {what} tile ({}, {}) is not a free tile of the maze",
                t.col, t.row
            ));
        }
    }
    Ok(())
}

/// An obstacle-free `width` × `height` maze (the pretraining playground).
pub fn open_field(width: u32, height: u32) -> spec::Maze {
    spec::Maze {
        doc: None,
        width,
        height,
        layout: spec::Layout::Blocks {
            rows: vec![".".repeat(width as usize); height as usize],
        },
        starts: Vec::new(),
        goals: Vec::new(),
    }
}

fn frame(p: &Params<'_>) -> Result<Frame, BuildError> {
    let name = &p.call("frame")?.name;
    Frame::from_name(name).ok_or_else(|| fault(p.item, format!("unknown frame `{name}`")))
}

/// Construct the environment `id` of the spec.
pub fn env(spec: &Spec, id: &str, worlds: &mut Worlds) -> Result<Box<dyn GoalEnv + Send>, BuildError> {
    let env = spec.envs.get(id).ok_or_else(|| fault(id, "no such env in the spec"))?;
    let p = Params { item: id, c: &env.kind };
    match env.kind.name.as_str() {
        "grid_maze" => {
            let world = worlds.maze(spec, p.reference("world")?)?;
            let start = tile_rule(&p, "start", &world)?;
            let goals = tile_rule(&p, "goals", &world)?;
            Ok(Box::new(GridMaze::new(
                world,
                frame(&p)?,
                start,
                goals,
                p.uint("max_steps")?,
            )))
        }
        "point_maze" => {
            let world = worlds.maze(spec, p.reference("world")?)?;
            let settings = point_settings(&p, &world)?;
            Ok(Box::new(PointMaze::new(world, settings)))
        }
        "playground" => {
            let world = Arc::new(MazeWorld::new(&open_field(p.uint("width")?, p.uint("height")?), 0.0));
            let max_steps = p.uint("max_steps")?;
            match p.call("motion")?.name.as_str() {
                "grid" => Ok(Box::new(GridMaze::new(
                    world,
                    Frame::Centered,
                    TileRule::UniformFree,
                    TileRule::UniformFree,
                    max_steps,
                ))),
                _ => Ok(Box::new(PointMaze::new(
                    world,
                    PointSettings {
                        frame: Frame::Centered,
                        noise: Noise::Scalar(1.0),
                        dynamics: Dynamics::Reject,
                        substeps: 10,
                        dt: 0.1,
                        start: PointRule::UniformFree,
                        goals: PointRule::UniformFree,
                        goal_threshold: 0.7,
                        max_steps,
                    },
                ))),
            }
        }
        "road_env" => {
            let road_id = p.reference("world")?;
            let world = worlds.road(spec, road_id)?;
            let settings = road_settings(&p, spec, road_id, &world)?;
            let env = crate::env::RoadEnv::new(world, settings).map_err(|e| fault(id, e))?;
            Ok(Box::new(env))
        }
        "lidar_nav" => {
            let arena_id = p.reference("world")?;
            let world = worlds.arena(spec, arena_id)?;
            let settings = lidar_settings(&p, spec, arena_id)?;
            let env = crate::env::LidarEnv::new(world, settings).map_err(|e| fault(id, e))?;
            Ok(Box::new(env))
        }
        other => Err(fault(
            id,
            format!("env kind `{other}` cannot be built yet by this version of reach"),
        )),
    }
}

/// A `lidar_nav`'s settings: the arena's `robot` (absent: a TurtleBot3
/// Burger, `diff_drive(wheel_speed: 0.4, radius: 0.105, track: 0.16)`), `lidar` (absent:
/// an LDS-01, `beams(360, range: 0.12..3.5)`), `goals` (absent:
/// `uniform_free(clearance: 0.3)`) and `start` (absent: uniform), and the
/// env's `actions`, thresholds and `max_steps`.
fn lidar_settings(p: &Params<'_>, spec: &Spec, arena_id: &str) -> Result<crate::env::LidarSettings, BuildError> {
    use crate::env::{ArenaRule, Move};
    let arena = spec
        .arenas
        .get(arena_id)
        .ok_or_else(|| fault(arena_id, "no such arena in the spec"))?;
    let (wheel_speed, radius, track) = match &arena.robot {
        None => (0.4, 0.105, 0.16),
        Some(Value::Call(c)) if c.name == "diff_drive" => {
            let q = Params { item: arena_id, c };
            (q.float("wheel_speed")?, q.float("radius")?, q.float("track")?)
        }
        Some(other) => return Err(fault(arena_id, format!("unknown `robot` {other:?}"))),
    };
    let (beams, range_min, range_max) = match &arena.lidar {
        None => (360, 0.12, 3.5),
        Some(Value::Call(c)) if c.name == "beams" => {
            let q = Params { item: arena_id, c };
            let (lo, hi) = match q.get("range")? {
                Value::Range(lo, hi) => (*lo, *hi),
                other => return Err(fault(arena_id, format!("`range` should be a range, found {other:?}"))),
            };
            (q.uint("count")? as usize, lo, hi)
        }
        Some(other) => return Err(fault(arena_id, format!("unknown `lidar` {other:?}"))),
    };
    let goals = match &arena.goals {
        None => ArenaRule::UniformFree { clearance: 0.3 },
        Some(Value::Call(c)) if c.name == "uniform_free" => ArenaRule::UniformFree {
            clearance: Params { item: arena_id, c }.float("clearance")?,
        },
        Some(Value::Call(c)) if c.name == "fixed" => {
            let q = Params { item: arena_id, c };
            ArenaRule::Fixed(Point::new(q.float("x")?, q.float("y")?))
        }
        Some(other) => return Err(fault(arena_id, format!("unknown `goals` rule {other:?}"))),
    };
    let actions = match p.get("actions")? {
        Value::List(words) => words
            .iter()
            .map(|w| match w {
                Value::Word(name) => {
                    Move::from_name(name).ok_or_else(|| fault(p.item, format!("unknown action `{name}`")))
                }
                other => Err(fault(p.item, format!("`actions` should list words, found {other:?}"))),
            })
            .collect::<Result<Vec<_>, _>>()?,
        other => return Err(fault(p.item, format!("`actions` should be a list, found {other:?}"))),
    };
    Ok(crate::env::LidarSettings {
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
    })
}

/// A `road_env`'s settings: the road's `targets`, `lights` and `start`
/// (absent: `pick(1)`, no random lights, `random_free`) and the env's
/// `observation` and `max_steps`.
fn road_settings(
    p: &Params<'_>,
    spec: &Spec,
    road_id: &str,
    world: &crate::world::RoadWorld,
) -> Result<crate::env::RoadSettings, BuildError> {
    use crate::env::{LightRule, RoadObservation, StartRule, TargetRule};
    let road = spec
        .roads
        .get(road_id)
        .ok_or_else(|| fault(road_id, "no such road in the spec"))?;
    let node = |name: &str, what: &str| {
        world.index_of(name).ok_or_else(|| {
            fault(
                road_id,
                format!("`{what}` names `{name}`, which is not a node of the road"),
            )
        })
    };
    let targets = match &road.targets {
        None => TargetRule::Pick(1),
        Some(Value::List(names)) => TargetRule::Fixed(
            names
                .iter()
                .map(|v| match v {
                    Value::Word(n) | Value::Str(n) => node(n, "targets"),
                    other => Err(fault(
                        road_id,
                        format!("`targets` should list node names, found {other:?}"),
                    )),
                })
                .collect::<Result<_, _>>()?,
        ),
        Some(Value::Call(c)) => {
            let q = Params { item: road_id, c };
            match c.name.as_str() {
                "random" => TargetRule::Random {
                    p: q.float("p")?,
                    at_least: q.uint("at_least")? as usize,
                },
                "pick" => TargetRule::Pick(q.uint("n")? as usize),
                other => return Err(fault(road_id, format!("unknown `targets` rule `{other}`"))),
            }
        }
        Some(other) => {
            return Err(fault(
                road_id,
                format!("`targets` should be a list or a rule, found {other:?}"),
            ))
        }
    };
    let lights = match &road.lights {
        None => LightRule::None,
        Some(Value::Word(w)) if w == "none" => LightRule::None,
        Some(Value::Call(c)) if c.name == "none" => LightRule::None,
        Some(Value::Call(c)) if c.name == "random" => {
            let q = Params { item: road_id, c };
            LightRule::Random {
                p: q.float("p")?,
                green: q.uint("green")?,
                red: q.uint("red")?,
            }
        }
        Some(other) => return Err(fault(road_id, format!("unknown `lights` rule {other:?}"))),
    };
    let start = match &road.start {
        None => StartRule::RandomFree,
        Some(Value::Word(w)) | Some(Value::Str(w)) if world.index_of(w).is_some() => {
            StartRule::Fixed(node(w, "start")?)
        }
        Some(Value::Word(w)) if w == "random_free" => StartRule::RandomFree,
        Some(Value::Call(c)) if c.name == "random_free" => StartRule::RandomFree,
        Some(other) => {
            return Err(fault(
                road_id,
                format!("`start` should be a node name or `random_free`, found {other:?}"),
            ))
        }
    };
    let observation = match p.word("observation")? {
        "one_hot" => RoadObservation::OneHot,
        "tuple" => RoadObservation::Tuple,
        "direction" => RoadObservation::Direction,
        other => return Err(fault(p.item, format!("unknown `observation` encoding `{other}`"))),
    };
    Ok(crate::env::RoadSettings {
        targets,
        lights,
        start,
        observation,
        max_steps: p.uint("max_steps")?,
    })
}

/// The maze an env moves in and the frame of its coordinates, for
/// drawing (`None` for envs without a maze of the spec).
pub fn maze_of(spec: &Spec, env_id: &str) -> Option<(spec::Maze, Frame)> {
    let env = spec.envs.get(env_id)?;
    let p = Params {
        item: env_id,
        c: &env.kind,
    };
    match env.kind.name.as_str() {
        "grid_maze" | "point_maze" => {
            let maze = spec.mazes.get(p.reference("world").ok()?)?.clone();
            Some((maze, frame(&p).ok()?))
        }
        "playground" => Some((
            open_field(p.uint("width").ok()?, p.uint("height").ok()?),
            Frame::Centered,
        )),
        _ => None,
    }
}

/// The road network of env `env_id`, if it is a road env.
pub fn road_of<'s>(spec: &'s Spec, env_id: &str) -> Option<&'s spec::Road> {
    spec.roads.get(world_of(spec, env_id, "road_env")?)
}

/// The arena env `env_id` runs in, if it is a `lidar_nav`.
pub fn arena_of<'s>(spec: &'s Spec, env_id: &str) -> Option<&'s spec::Arena> {
    spec.arenas.get(world_of(spec, env_id, "lidar_nav")?)
}

/// The `world:` id of env `env_id`, if it is of `kind`.
fn world_of<'s>(spec: &'s Spec, env_id: &str, kind: &str) -> Option<&'s str> {
    let env = spec.envs.get(env_id).filter(|e| e.kind.name == kind)?;
    match env.kind.params.get("world")? {
        Value::Ref(id) => Some(id),
        _ => None,
    }
}

fn tile_rule(p: &Params<'_>, key: &str, world: &MazeWorld) -> Result<TileRule, BuildError> {
    let rule = p.call(key)?;
    let from_map = if key == "start" { &world.starts } else { &world.goals };
    match rule.name.as_str() {
        "uniform_free" => Ok(TileRule::UniformFree),
        "from_map" if !from_map.is_empty() => Ok(TileRule::OneOf(from_map.clone())),
        "from_map" => Err(fault(
            p.item,
            format!("`{key}: from_map` but the maze has no such tile"),
        )),
        "fixed" => {
            let q = Params { item: p.item, c: rule };
            let tile = (q.uint("x")?, q.uint("y")?);
            if world.is_wall_tile(tile.0, tile.1) {
                return Err(fault(p.item, format!("`{key}: fixed{tile:?}` is not a free tile")));
            }
            Ok(TileRule::OneOf(vec![tile]))
        }
        other => Err(fault(p.item, format!("unknown `{key}` rule `{other}`"))),
    }
}

fn point_settings(p: &Params<'_>, world: &MazeWorld) -> Result<PointSettings, BuildError> {
    let frame = frame(p)?;
    let noise_call = p.call("action_noise")?;
    let shared = p.call("noise")?.name == "scalar";
    let noise = match noise_call.name.as_str() {
        "none" => Noise::None,
        _ => {
            let sigma = Params {
                item: p.item,
                c: noise_call,
            }
            .float("sigma")?;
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
    let rule = |key: &str| -> Result<PointRule, BuildError> {
        let rule = p.call(key)?;
        let from_map = if key == "start" { &world.starts } else { &world.goals };
        match rule.name.as_str() {
            "uniform_free" => Ok(PointRule::UniformFree),
            "from_map" if !from_map.is_empty() => Ok(PointRule::TileCentres(from_map.clone())),
            "from_map" => Err(fault(
                p.item,
                format!("`{key}: from_map` but the maze has no such tile"),
            )),
            "fixed" => {
                let q = Params { item: p.item, c: rule };
                let at = Point::new(q.float("x")?, q.float("y")?);
                let (w, h) = (f64::from(world.width), f64::from(world.height));
                let map = frame.from_frame(at, w, h);
                if world.inside_wall(map) {
                    return Err(fault(
                        p.item,
                        format!("`{key}: fixed({}, {})` lies in a wall or outside the maze", at.x, at.y),
                    ));
                }
                Ok(PointRule::Fixed(map))
            }
            other => Err(fault(p.item, format!("unknown `{key}` rule `{other}`"))),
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

// ------------------------------------------------------------ learners

impl<'a> Params<'a> {
    fn boolean(&self, key: &str) -> Result<bool, BuildError> {
        match self.get(key)? {
            Value::Bool(b) => Ok(*b),
            other => Err(fault(
                self.item,
                format!("`{key}` should be true or false, found {other:?}"),
            )),
        }
    }

    fn ints(&self, key: &str) -> Result<Vec<usize>, BuildError> {
        match self.get(key)? {
            Value::List(items) => items
                .iter()
                .map(|v| match v {
                    Value::Int(n) if *n > 0 => Ok(*n as usize),
                    other => Err(fault(
                        self.item,
                        format!("`{key}` should list positive integers, found {other:?}"),
                    )),
                })
                .collect(),
            other => Err(fault(self.item, format!("`{key}` should be a list, found {other:?}"))),
        }
    }

    fn size(&self, key: &str) -> Result<usize, BuildError> {
        let n = self.int(key)?;
        usize::try_from(n)
            .ok()
            .filter(|n| *n > 0)
            .ok_or_else(|| fault(self.item, format!("`{key}` = {n} must be positive")))
    }

    fn word(&self, key: &str) -> Result<&'a str, BuildError> {
        match self.get(key)? {
            Value::Call(c) => Ok(&c.name),
            Value::Word(w) => Ok(w),
            other => Err(fault(
                self.item,
                format!("`{key}` should be an option, found {other:?}"),
            )),
        }
    }
}

/// The shapes a learner acting in `env` needs.
pub fn spaces(env: &dyn GoalEnv) -> Spaces {
    Spaces {
        layout: Layout {
            state_dim: env.observation_dim(),
            goal_dims: env.goal_dims(),
        },
        action: env.action_space(),
    }
}

fn activation(p: &Params<'_>) -> Result<Activation, BuildError> {
    let name = p.word("activation")?;
    Activation::from_name(name).ok_or_else(|| fault(p.item, format!("unknown activation `{name}`")))
}

fn her_strategy(p: &Params<'_>) -> Result<Strategy, BuildError> {
    let c = p.call("her")?;
    let q = Params { item: p.item, c };
    let k = || q.uint("k");
    Ok(match c.name.as_str() {
        "future" => Strategy::Future(k()?),
        "episode" => Strategy::Episode(k()?),
        "final" => Strategy::Final,
        "none" => Strategy::None,
        other => return Err(fault(p.item, format!("unknown `her` strategy `{other}`"))),
    })
}

fn relabel_reward(p: &Params<'_>, threshold: f64) -> Result<her::Reward, BuildError> {
    Ok(match p.word("relabel")? {
        "rgl_ratio" => her::Reward::RglRatio,
        _ => her::Reward::Reached {
            threshold: threshold as f32,
        },
    })
}

fn goal_input(p: &Params<'_>) -> Result<GoalInput, BuildError> {
    Ok(match p.word("input")? {
        "concat" => GoalInput::Concat,
        "state" => GoalInput::State,
        _ => GoalInput::Tilo,
    })
}

/// Construct the learner `component` (of agent `item`) for an env with
/// these spaces and goal threshold, drawing initial weights from `rng`.
pub fn learner(
    item: &str,
    component: &Component,
    spaces: Spaces,
    reach_threshold: f64,
    rng: &mut crate::env::Rng,
) -> Result<Box<dyn Learner>, BuildError> {
    let p = Params { item, c: component };
    let learn = |e: LearnError| fault(item, e);
    let discrete = matches!(spaces.action, ActionSpace::Discrete(_));
    let needs = |want_discrete: bool| -> Result<(), BuildError> {
        if want_discrete == discrete {
            Ok(())
        } else {
            Err(fault(
                item,
                format!(
                    "`{}` needs {} actions but the env's are {}",
                    component.name,
                    if want_discrete { "discrete" } else { "continuous" },
                    if discrete { "discrete" } else { "continuous" }
                ),
            ))
        }
    };
    if let (Some(Value::Int(buffer)), Some(Value::Int(batch))) =
        (component.params.get("buffer"), component.params.get("batch"))
    {
        if buffer < batch {
            return Err(fault(
                item,
                format!("`{}` has a buffer of {buffer} transitions, smaller than its batch of {batch}: it would never learn", component.name),
            ));
        }
    }
    match component.name.as_str() {
        "dqn" | "c51" => {
            needs(true)?;
            let c51 = component.name == "c51";
            let mut optimizer = AdamConfig::adam(p.float("lr")?);
            optimizer.weight_decay = p.float("weight_decay")?;
            let cfg = DqnConfig {
                hidden: p.ints("hidden")?,
                activation: activation(&p)?,
                optimizer,
                gamma: p.float("gamma")? as f32,
                tau: p.float("tau")? as f32,
                buffer: p.size("buffer")?,
                batch: p.size("batch")?,
                epsilon: if c51 {
                    // hrl_dev's distributional DQN: the same schedule as its DQN (steps).
                    Epsilon {
                        start: 1.0,
                        end: 0.01,
                        delay: 20,
                        period: 1000,
                    }
                } else {
                    Epsilon {
                        start: p.float("epsilon_start")?,
                        end: p.float("epsilon_end")?,
                        delay: p.uint("epsilon_delay")?,
                        period: p.uint("epsilon_period")?,
                    }
                },
                double: if c51 { false } else { p.boolean("double")? },
                loss: if !c51 && p.word("loss")? == "huber" {
                    TdLoss::Huber
                } else {
                    TdLoss::Mse
                },
                her: her_strategy(&p)?,
                relabel: relabel_reward(&p, reach_threshold)?,
                input: goal_input(&p)?,
                support: if c51 {
                    Some(Support {
                        atoms: p.size("atoms")?,
                        v_min: p.float("v_min")? as f32,
                        v_max: p.float("v_max")? as f32,
                    })
                } else {
                    None
                },
                ensemble: if c51 { p.size("ensemble")? } else { 1 },
                updates_per_step: p.size("updates_per_step")?,
            };
            Ok(Box::new(Dqn::new(cfg, spaces, rng).map_err(learn)?))
        }
        "sac" => {
            needs(false)?;
            let cfg = SacConfig {
                hidden: p.ints("hidden")?,
                activation: activation(&p)?,
                actor_lr: p.float("actor_lr")?,
                critic_lr: p.float("critic_lr")?,
                alpha_critic: p.float("alpha_critic")? as f32,
                alpha_actor: p.float("alpha_actor")? as f32,
                gamma: p.float("gamma")? as f32,
                tau: p.float("tau")? as f32,
                reward_scale: p.float("reward_scale")? as f32,
                buffer: p.size("buffer")?,
                batch: p.size("batch")?,
                her: her_strategy(&p)?,
                relabel: relabel_reward(&p, reach_threshold)?,
                input: goal_input(&p)?,
            };
            Ok(Box::new(Sac::new(cfg, spaces, rng).map_err(learn)?))
        }
        "ppo" | "a2c" => {
            let ppo = component.name == "ppo";
            let cfg = PgConfig {
                kind: if ppo { PgKind::Ppo } else { PgKind::A2c },
                hidden: p.ints("hidden")?,
                activation: activation(&p)?,
                lr: p.float("lr")?,
                gamma: p.float("gamma")? as f32,
                gae_lambda: p.float("gae_lambda")? as f32,
                clip: if ppo { p.float("clip")? as f32 } else { 0.0 },
                n_steps: p.size("n_steps")?,
                epochs: if ppo { p.size("epochs")? } else { 1 },
                batch: if ppo { p.size("batch")? } else { p.size("n_steps")? },
                value_coef: p.float("value_coef")? as f32,
                entropy_coef: p.float("entropy_coef")? as f32,
                max_grad_norm: p.float("max_grad_norm")?,
                input: goal_input(&p)?,
            };
            Ok(Box::new(Pg::new(cfg, spaces, rng).map_err(learn)?))
        }
        "random" => Ok(Box::new(RandomLearner::new(spaces))),
        other => Err(fault(
            item,
            format!("learner `{other}` cannot be built by this version of reach"),
        )),
    }
}

/// The planner of an agent: `component` is its `planner:`, `policy` its
/// learner (whose discount SoRB and SGM need); `reach_threshold` is the
/// env's.
pub fn planner(
    item: &str,
    component: &Component,
    policy: &Component,
    goal_dim: usize,
    reach_threshold: f64,
    seed: u64,
) -> Result<crate::plan::Planner, BuildError> {
    use crate::plan::{Kind, Settings, TcSettings};
    let p = Params { item, c: component };
    let kind = match component.name.as_str() {
        "rgl" => Kind::Rgl,
        "po_rgl" => Kind::PoRgl,
        "tc_rgl" => Kind::TcRgl,
        "sorb" => Kind::Sorb,
        "sgm" => Kind::Sgm,
        other => return Err(fault(item, format!("`{other}` is not a planner"))),
    };
    let opt = |key: &str| component.params.contains_key(key);
    let float = |key: &str, default: f64| if opt(key) { p.float(key) } else { Ok(default) };
    let gamma = match policy.params.get("gamma") {
        Some(Value::Float(g)) => *g as f32,
        _ => 0.99,
    };
    let tc = if kind == Kind::TcRgl {
        Some(TcSettings {
            hidden: p.ints("hidden")?,
            lr: p.float("lr")?,
            batch: p.size("batch")?,
            edge_length: p.size("edge_length")?,
            updates: p.size("updates")?,
        })
    } else {
        None
    };
    let settings = Settings {
        kind,
        eta_node: float("eta_node", 0.0)? as f32,
        eta_edge: float("eta_edge", 0.0)? as f32,
        // SoRB and SGM subgoals are reached as the env reaches goals
        eta_reach: float("eta_reach", reach_threshold)? as f32,
        reach_steps: p.uint("reach_steps")?,
        replans: p.uint("replans")?,
        explore_steps: if opt("explore_steps") {
            p.uint("explore_steps")?
        } else {
            0
        },
        explore_range: float("explore_range", 0.0)? as f32,
        explore_chain: match component.params.get("explore_around") {
            Some(Value::Word(w)) => w == "last_goal",
            Some(Value::Call(c)) => c.name == "last_goal",
            _ => false,
        },
        explore_patience: if opt("explore_patience") {
            p.uint("explore_patience")?
        } else {
            0
        },
        nodes: if opt("nodes") { p.size("nodes")? } else { 0 },
        prune: float("prune", 0.0)? as f32,
        max_edge: float("max_edge", 0.0)? as f32,
        gamma,
        tc,
    };
    Ok(crate::plan::Planner::new(
        settings,
        goal_dim,
        crate::plan::planner::planner_rng(seed),
    ))
}

/// The `order:` stage `component` of agent `item`: the orderer and where
/// its costs come from.
pub fn orderer(
    item: &str,
    component: &Component,
) -> Result<(crate::plan::order::Orderer, crate::run::courier::Distance), BuildError> {
    use crate::plan::order::Orderer;
    use crate::run::courier::Distance;
    let p = Params { item, c: component };
    let distance = match p.call("distance")?.name.as_str() {
        "value" => Distance::Value,
        _ => Distance::Graph,
    };
    let two_opt = || match component.params.get("two_opt") {
        Some(Value::Bool(b)) => Ok(*b),
        _ => Err(fault(item, format!("`{}` lacks `two_opt`", component.name))),
    };
    let orderer = match component.name.as_str() {
        "nearest_neighbour" => Orderer::NearestNeighbour { two_opt: two_opt()? },
        "aco" => Orderer::Aco {
            ants: p.size("ants")?,
            iterations: p.size("iterations")?,
            alpha: p.float("alpha")?,
            beta: p.float("beta")?,
            rho: p.float("rho")?,
            two_opt: two_opt()?,
        },
        "exact" => Orderer::Exact,
        "two_opt" => Orderer::TwoOpt,
        other => return Err(fault(item, format!("unknown orderer `{other}`"))),
    };
    Ok((orderer, distance))
}
