//! Spec → runtime components, in one place.
//!
//! The checker guarantees that every parameter is present and well typed, so
//! reading a spec here can only fail if the spec was edited by hand (a RON
//! file given to `reach run`); such faults are reported as [`BuildError`]s
//! naming the item and parameter, never as panics.

use std::collections::HashMap;
use std::sync::Arc;

use crate::env::{Dynamics, GoalEnv, GridMaze, Noise, PointMaze, PointRule, PointSettings, TileRule};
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
}

impl Worlds {
    pub fn maze(&mut self, spec: &Spec, id: &str) -> Result<Arc<MazeWorld>, BuildError> {
        if let Some(w) = self.mazes.get(id) {
            return Ok(w.clone());
        }
        let maze = spec
            .mazes
            .get(id)
            .ok_or_else(|| fault(id, "no such maze in the spec"))?;
        validate_maze(maze).map_err(|e| fault(id, e))?;
        let world = Arc::new(MazeWorld::new(maze, 0.0));
        self.mazes.insert(id.to_string(), world.clone());
        Ok(world)
    }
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
        other => Err(fault(
            id,
            format!("env kind `{other}` cannot be built yet by this version of reach"),
        )),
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
