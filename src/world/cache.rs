//! Worlds built once per spec and shared by every env copy, and the checks
//! a hand-edited spec's maze gets again.

use std::collections::HashMap;
use std::sync::Arc;

use super::{ArenaWorld, MazeWorld, PinballWorld, RoadWorld};
use crate::spec::{self, fault, BuildError, Spec};

/// Worlds built once per spec and shared by every env copy.
#[derive(Default)]
pub struct Worlds {
    mazes: HashMap<String, Arc<MazeWorld>>,
    roads: HashMap<String, Arc<RoadWorld>>,
    arenas: HashMap<String, Arc<ArenaWorld>>,
    tables: HashMap<String, Arc<PinballWorld>>,
}

impl Worlds {
    pub fn maze(&mut self, spec: &Spec, id: &str) -> Result<Arc<MazeWorld>, BuildError> {
        cached(&mut self.mazes, &spec.mazes, id, "maze", |maze| {
            validate_maze(maze)?;
            Ok(MazeWorld::new(maze, 0.0))
        })
    }

    pub fn road(&mut self, spec: &Spec, id: &str) -> Result<Arc<RoadWorld>, BuildError> {
        cached(&mut self.roads, &spec.roads, id, "road", RoadWorld::new)
    }

    pub fn arena(&mut self, spec: &Spec, id: &str) -> Result<Arc<ArenaWorld>, BuildError> {
        cached(&mut self.arenas, &spec.arenas, id, "arena", ArenaWorld::new)
    }

    pub fn table(&mut self, spec: &Spec, id: &str) -> Result<Arc<PinballWorld>, BuildError> {
        cached(&mut self.tables, &spec.tables, id, "table", PinballWorld::new)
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
        generator: None,
        objects: Vec::new(),
        passenger: None,
    }
}
