//! A grid world's current state as plain data ([`GridState`]): the maze as
//! it stands now and the agent, for `reach render`, the REPL's `:state` and
//! `:step`, and the live state messages. Read-only: it only reads the
//! world through its accessors.

use super::layout::Cell;
use super::{GridWorld, Motion, Rider};
use crate::spec::{self, GridAgent, GridState, Object, ObjectKind, Passenger, Point, Segment, Tile};

/// The object a cell holds, if any (walls, goals and empty floor hold none).
fn object_of(cell: Cell) -> Option<ObjectKind> {
    match cell {
        Cell::Key(colour) => Some(ObjectKind::Key { colour }),
        Cell::Ball(colour) => Some(ObjectKind::Ball { colour }),
        Cell::Door(colour, state) => Some(ObjectKind::Door { colour, state }),
        Cell::Box => Some(ObjectKind::Box),
        Cell::Lava => Some(ObjectKind::Lava),
        Cell::Empty | Cell::Wall | Cell::Goal => None,
    }
}

/// `world` as it stands now.
pub fn state(world: &GridWorld) -> GridState {
    let layout = world.layout();
    let (w, h) = (layout.width, layout.height);
    let tile = |i: usize| Tile {
        col: (i % w) as u32,
        row: (i / w) as u32,
    };
    let cells: Vec<Cell> = (0..w * h).map(|i| world.cell(i)).collect();
    let mut objects = Vec::new();
    let mut goals = Vec::new();
    for (i, &cell) in cells.iter().enumerate() {
        if cell == Cell::Goal {
            goals.push(tile(i));
        }
        if let Some(kind) = object_of(cell) {
            objects.push(Object { kind, at: tile(i) });
        }
        if layout.target[i] {
            objects.push(Object {
                kind: ObjectKind::Target,
                at: tile(i),
            });
        }
    }
    for (name, i) in &layout.depots {
        objects.push(Object {
            kind: ObjectKind::Depot { name: name.clone() },
            at: tile(*i),
        });
    }
    let depot_at = |t: usize| layout.depots.iter().find(|(_, i)| *i == t).map(|(n, _)| n.clone());
    let to = world.destination_tile().and_then(depot_at);
    let (passenger, riding_to) = match (world.rider(), to) {
        (Rider::At(d), Some(to)) => (
            layout
                .depots
                .get(d)
                .map(|(from, _)| Passenger { from: from.clone(), to }),
            None,
        ),
        (Rider::InTaxi, Some(to)) => (None, Some(to)),
        _ => (None, None),
    };
    let ((col, row), dir) = world.agent();
    let agent = GridAgent {
        at: Tile {
            col: col as u32,
            row: row as u32,
        },
        dir: (world.motion() == Motion::Egocentric).then_some(dir),
        carrying: world.carrying().and_then(object_of),
        riding_to,
    };
    GridState {
        maze: spec::Maze {
            doc: None,
            width: w as u32,
            height: h as u32,
            layout: walls(layout, &cells),
            starts: Vec::new(),
            goals,
            generator: None,
            objects,
            passenger,
        },
        agent,
    }
}

/// Wall tiles as a block map; a layout whose tiles are closed off by thin
/// walls too (Taxi) as segments: every closed side between two floor
/// tiles, the outline of each wall tile, and the border.
fn walls(layout: &super::Layout, cells: &[Cell]) -> spec::Layout {
    let (w, h) = (layout.width, layout.height);
    let wall = |c: usize, r: usize| cells[r * w + c] == Cell::Wall;
    // bits of `moves`: up, down, left, right
    let thin_right =
        |c: usize, r: usize| c + 1 < w && !wall(c, r) && !wall(c + 1, r) && layout.moves[r * w + c] & 8 == 0;
    let thin_down =
        |c: usize, r: usize| r + 1 < h && !wall(c, r) && !wall(c, r + 1) && layout.moves[r * w + c] & 2 == 0;
    let thin = (0..h).any(|r| (0..w).any(|c| thin_right(c, r) || thin_down(c, r)));
    if !thin {
        let rows = (0..h)
            .map(|r| (0..w).map(|c| if wall(c, r) { '#' } else { '.' }).collect())
            .collect();
        return spec::Layout::Blocks { rows };
    }
    let seg = |x0: usize, y0: usize, x1: usize, y1: usize| Segment {
        from: Point {
            x: x0 as f64,
            y: y0 as f64,
        },
        to: Point {
            x: x1 as f64,
            y: y1 as f64,
        },
    };
    let mut segments = vec![seg(0, 0, w, 0), seg(w, 0, w, h), seg(0, h, w, h), seg(0, 0, 0, h)];
    for r in 0..h {
        for c in 0..w {
            if thin_right(c, r) {
                segments.push(seg(c + 1, r, c + 1, r + 1));
            }
            if thin_down(c, r) {
                segments.push(seg(c, r + 1, c + 1, r + 1));
            }
            if wall(c, r) {
                segments.extend([
                    seg(c, r, c + 1, r),
                    seg(c + 1, r, c + 1, r + 1),
                    seg(c, r + 1, c + 1, r + 1),
                    seg(c, r, c, r + 1),
                ]);
            }
        }
    }
    spec::Layout::Walls { segments }
}
