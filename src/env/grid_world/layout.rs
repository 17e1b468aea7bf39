//! A `grid_world` episode's layout: what stands on each tile, the thin walls
//! between tiles, the floor marks (targets, depots), the start and the task.

use crate::spec::{self, Colour, DoorState, ObjectKind};
use crate::world::MazeWorld;

/// What stands on a tile. Floor marks (targets, depots) are kept apart, in
/// [`Layout::target`] and [`Layout::depots`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cell {
    Empty,
    Wall,
    Key(Colour),
    Ball(Colour),
    Door(Colour, DoorState),
    Box,
    Goal,
    Lava,
}

impl Cell {
    /// Whether the agent may stand on it (MiniGrid's `can_overlap`).
    #[inline]
    pub fn passable(self) -> bool {
        matches!(
            self,
            Cell::Empty | Cell::Goal | Cell::Lava | Cell::Door(_, DoorState::Open)
        )
    }

    /// MiniGrid's `encode()`: (type, colour, state).
    #[inline]
    pub fn encode(self) -> [u8; 3] {
        match self {
            Cell::Empty => [1, 0, 0],
            Cell::Wall => [2, Colour::Grey.index(), 0],
            Cell::Door(c, s) => [
                4,
                c.index(),
                match s {
                    DoorState::Open => 0,
                    DoorState::Closed => 1,
                    DoorState::Locked => 2,
                },
            ],
            Cell::Key(c) => [5, c.index(), 0],
            Cell::Ball(c) => [6, c.index(), 0],
            Cell::Box => [7, Colour::Yellow.index(), 0],
            Cell::Goal => [8, Colour::Green.index(), 0],
            Cell::Lava => [9, Colour::Red.index(), 0],
        }
    }

    /// Whether the agent sees past it (MiniGrid's `see_behind`).
    #[inline]
    pub fn see_behind(self) -> bool {
        !matches!(
            self,
            Cell::Wall | Cell::Door(_, DoorState::Closed) | Cell::Door(_, DoorState::Locked)
        )
    }
}

/// What `reach goal` means in a layout (and when the env ends the episode).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Task {
    /// Stand on a goal tile (MiniGrid DoorKey).
    ReachGoal,
    /// Pick up the ball of this colour (MiniGrid KeyCorridor).
    PickupBall(Colour),
    /// Drop the passenger at its destination (Taxi).
    Deliver,
    /// Every box on a target (Sokoban).
    Solve,
}

/// Directions as MiniGrid numbers them: 0 east, 1 south, 2 west, 3 north.
pub const DIR_VEC: [(i32, i32); 4] = [(1, 0), (0, 1), (-1, 0), (0, -1)];

/// The move-mask bit (of [`crate::world::MOVES`]: up, down, left, right) of
/// a MiniGrid direction.
pub const DIR_MOVE_BIT: [u8; 4] = [3, 1, 2, 0];

/// One episode's layout.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    pub width: usize,
    pub height: usize,
    pub cells: Vec<Cell>,
    /// Per tile, the open sides as bits of [`crate::world::MOVES`] (up,
    /// down, left, right): thin walls and the border close sides.
    pub moves: Vec<u8>,
    /// Per tile: a box target.
    pub target: Vec<bool>,
    /// Taxi's depots: name and tile.
    pub depots: Vec<(String, usize)>,
    /// The start tile and direction (`None`: drawn at reset).
    pub start: Vec<usize>,
    pub start_dir: Option<u8>,
    /// Taxi: the passenger's depots (from, to), or `None` to draw them.
    pub passenger: Option<(usize, usize)>,
    pub task: Task,
}

impl Layout {
    /// An empty `width` × `height` layout: every side open but the border's.
    pub fn open(width: usize, height: usize, task: Task) -> Layout {
        let mut moves = vec![0u8; width * height];
        for (i, m) in moves.iter_mut().enumerate() {
            let (c, r) = (i % width, i / width);
            *m = u8::from(r > 0) | u8::from(r + 1 < height) << 1 | u8::from(c > 0) << 2 | u8::from(c + 1 < width) << 3;
        }
        Layout {
            width,
            height,
            cells: vec![Cell::Empty; width * height],
            moves,
            target: vec![false; width * height],
            depots: Vec::new(),
            start: Vec::new(),
            start_dir: None,
            passenger: None,
            task,
        }
    }

    #[inline]
    pub fn index(&self, c: usize, r: usize) -> usize {
        r * self.width + c
    }

    /// The walls of a rectangle's outline (MiniGrid's `wall_rect`).
    pub fn wall_rect(&mut self, x: usize, y: usize, w: usize, h: usize) {
        for c in x..x + w {
            let (top, bottom) = (self.index(c, y), self.index(c, y + h - 1));
            self.cells[top] = Cell::Wall;
            self.cells[bottom] = Cell::Wall;
        }
        for r in y..y + h {
            let (left, right) = (self.index(x, r), self.index(x + w - 1, r));
            self.cells[left] = Cell::Wall;
            self.cells[right] = Cell::Wall;
        }
    }

    /// A maze world's layout: its walls, thin walls, objects, goals and start.
    pub fn from_maze(maze: &spec::Maze, world: &MazeWorld) -> Layout {
        let (w, h) = (maze.width as usize, maze.height as usize);
        let has = |f: fn(&ObjectKind) -> bool| maze.objects.iter().any(|o| f(&o.kind));
        let task = if has(|k| matches!(k, ObjectKind::Depot { .. })) {
            Task::Deliver
        } else if has(|k| matches!(k, ObjectKind::Box)) {
            Task::Solve
        } else if maze.goals.is_empty() {
            match maze.objects.iter().find_map(|o| match o.kind {
                ObjectKind::Ball { colour } => Some(colour),
                _ => None,
            }) {
                Some(colour) => Task::PickupBall(colour),
                None => Task::ReachGoal,
            }
        } else {
            Task::ReachGoal
        };
        let mut layout = Layout::open(w, h, task);
        for i in 0..w * h {
            let (c, r) = ((i % w) as u32, (i / w) as u32);
            if world.is_wall_tile(c, r) {
                layout.cells[i] = Cell::Wall;
            }
            layout.moves[i] = world.moves(i);
        }
        for g in &maze.goals {
            let i = layout.index(g.col as usize, g.row as usize);
            layout.cells[i] = Cell::Goal;
        }
        for o in &maze.objects {
            let i = layout.index(o.at.col as usize, o.at.row as usize);
            match &o.kind {
                ObjectKind::Key { colour } => layout.cells[i] = Cell::Key(*colour),
                ObjectKind::Ball { colour } => layout.cells[i] = Cell::Ball(*colour),
                ObjectKind::Door { colour, state } => layout.cells[i] = Cell::Door(*colour, *state),
                ObjectKind::Box => layout.cells[i] = Cell::Box,
                ObjectKind::Lava => layout.cells[i] = Cell::Lava,
                ObjectKind::Target => layout.target[i] = true,
                ObjectKind::Depot { name } => layout.depots.push((name.clone(), i)),
            }
        }
        layout.start = maze
            .starts
            .iter()
            .map(|t| t.row as usize * w + t.col as usize)
            .collect();
        layout.passenger = maze.passenger.as_ref().and_then(|p| {
            let find = |n: &str| layout.depots.iter().position(|(d, _)| d == n);
            Some((find(&p.from)?, find(&p.to)?))
        });
        layout
    }

    /// Counts of the kinds the symbolic observation lists: keys, balls, doors, boxes.
    pub fn counts(&self) -> [usize; 4] {
        let mut n = [0; 4];
        for c in &self.cells {
            match c {
                Cell::Key(_) => n[0] += 1,
                Cell::Ball(_) => n[1] += 1,
                Cell::Door(..) => n[2] += 1,
                Cell::Box => n[3] += 1,
                _ => {}
            }
        }
        n
    }

    /// The free tiles (nothing on them) an agent may start on.
    pub fn empty_tiles(&self) -> Vec<usize> {
        (0..self.cells.len())
            .filter(|&i| self.cells[i] == Cell::Empty)
            .collect()
    }
}
