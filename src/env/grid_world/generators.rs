//! The procedural layouts of `grid_world`, drawn per episode from the run's
//! RNG: MiniGrid's DoorKey and KeyCorridor as its `_gen_grid` lays them out
//! (the same distribution of layouts; MiniGrid's own random stream is not
//! reproduced), the classic 5 × 5 Taxi map, and Sokoban levels by reverse
//! play from a solved state with gym-sokoban's room topology.

use rand::Rng as _;

use super::layout::{Cell, Layout, Task, DIR_VEC};
use crate::rng::Rng;
use crate::spec::{Colour, DoorState};

/// A layout generator with its arguments.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Generator {
    DoorKey { size: usize },
    KeyCorridor { room: usize, rows: usize },
    Taxi,
    Sokoban { width: usize, height: usize, boxes: usize },
}

impl Generator {
    pub fn generate(&self, rng: &mut Rng) -> Layout {
        match *self {
            Generator::DoorKey { size } => door_key(size, rng),
            Generator::KeyCorridor { room, rows } => key_corridor(room, rows, rng),
            Generator::Taxi => taxi(),
            Generator::Sokoban { width, height, boxes } => sokoban(width, height, boxes, rng),
        }
    }

    /// The most keys, balls, doors and boxes a layout holds (the symbolic
    /// observation's slots).
    pub fn capacity(&self) -> [usize; 4] {
        match *self {
            Generator::DoorKey { .. } => [1, 0, 1, 0],
            // Every wall between two rooms may get a door but the middle
            // column's, which is open.
            Generator::KeyCorridor { rows, .. } => [1, 1, 2 * rows + 2 * (rows - 1), 0],
            Generator::Taxi => [0, 0, 0, 0],
            Generator::Sokoban { boxes, .. } => [0, 0, 0, boxes],
        }
    }

    /// MiniGrid's default episode length for the layout.
    pub fn max_steps(&self) -> u32 {
        match *self {
            Generator::DoorKey { size } => (10 * size * size) as u32,
            Generator::KeyCorridor { room, .. } => (30 * room * room) as u32,
            Generator::Taxi => 200,
            Generator::Sokoban { .. } => 120,
        }
    }
}

/// MiniGrid's `place_obj`: a uniform tile of the region `top`/`size` that
/// is empty and not `avoid`.
fn place(layout: &Layout, top: (usize, usize), size: (usize, usize), avoid: Option<usize>, rng: &mut Rng) -> usize {
    let x1 = (top.0 + size.0).min(layout.width);
    let y1 = (top.1 + size.1).min(layout.height);
    loop {
        let c = rng.random_range(top.0..x1);
        let r = rng.random_range(top.1..y1);
        let i = layout.index(c, r);
        if layout.cells[i] == Cell::Empty && Some(i) != avoid {
            return i;
        }
    }
}

/// MiniGrid's `DoorKeyEnv._gen_grid`: walls around, the goal in the
/// bottom-right corner, a wall column at a random `splitIdx` with a locked
/// yellow door at a random row, the agent (random direction) and the yellow
/// key on the left.
pub fn door_key(size: usize, rng: &mut Rng) -> Layout {
    let (w, h) = (size, size);
    let mut l = Layout::open(w, h, Task::ReachGoal);
    l.wall_rect(0, 0, w, h);
    let goal = l.index(w - 2, h - 2);
    l.cells[goal] = Cell::Goal;
    let split = rng.random_range(2..w - 2);
    for r in 0..h {
        let i = l.index(split, r);
        l.cells[i] = Cell::Wall;
    }
    let agent = place(&l, (0, 0), (split, h), None, rng);
    let dir = rng.random_range(0..4u8);
    let door_row = rng.random_range(1..w - 2);
    let door = l.index(split, door_row);
    l.cells[door] = Cell::Door(Colour::Yellow, DoorState::Locked);
    let key = place(&l, (0, 0), (split, h), Some(agent), rng);
    l.cells[key] = Cell::Key(Colour::Yellow);
    l.start = vec![agent];
    l.start_dir = Some(dir);
    l
}

/// A room of MiniGrid's `RoomGrid`.
#[derive(Clone, Debug, Default)]
struct Room {
    top: (usize, usize),
    /// Door tiles towards the neighbours: right, down, left, up.
    door_pos: [Option<usize>; 4],
    /// Whether a door (or an opening) joins the neighbour on each side.
    doors: [bool; 4],
    locked: bool,
}

/// MiniGrid's `KeyCorridorEnv` on a `RoomGrid` of 3 columns and `rows`
/// rows of `room`-tile rooms: the middle column opened into a corridor, a
/// locked door of a random colour into a random room of the right column,
/// a ball of a random colour in it, the key of the door's colour in a room
/// of the left column, the agent in the middle room facing a free tile or
/// a wall, and closed doors of random colours until every room is reached.
pub fn key_corridor(room: usize, rows: usize, rng: &mut Rng) -> Layout {
    let cols = 3;
    let (w, h) = ((room - 1) * cols + 1, (room - 1) * rows + 1);
    let mut l = Layout::open(w, h, Task::ReachGoal);
    let mut rooms: Vec<Room> = Vec::with_capacity(rows * cols);
    for j in 0..rows {
        for i in 0..cols {
            let top = (i * (room - 1), j * (room - 1));
            l.wall_rect(top.0, top.1, room, room);
            rooms.push(Room { top, ..Room::default() });
        }
    }
    let at = |i: usize, j: usize| j * cols + i;
    for j in 0..rows {
        for i in 0..cols {
            let (x_l, y_l) = (rooms[at(i, j)].top.0 + 1, rooms[at(i, j)].top.1 + 1);
            let (x_m, y_m) = (rooms[at(i, j)].top.0 + room - 1, rooms[at(i, j)].top.1 + room - 1);
            if i + 1 < cols {
                let y = rng.random_range(y_l..y_m);
                rooms[at(i, j)].door_pos[0] = Some(l.index(x_m, y));
            }
            if j + 1 < rows {
                let x = rng.random_range(x_l..x_m);
                rooms[at(i, j)].door_pos[1] = Some(l.index(x, y_m));
            }
            if i > 0 {
                rooms[at(i, j)].door_pos[2] = rooms[at(i - 1, j)].door_pos[0];
            }
            if j > 0 {
                rooms[at(i, j)].door_pos[3] = rooms[at(i, j - 1)].door_pos[1];
            }
        }
    }
    let neighbour = |i: usize, j: usize, k: usize| -> Option<(usize, usize)> {
        match k {
            0 if i + 1 < cols => Some((i + 1, j)),
            1 if j + 1 < rows => Some((i, j + 1)),
            2 if i > 0 => Some((i - 1, j)),
            3 if j > 0 => Some((i, j - 1)),
            _ => None,
        }
    };
    // The middle column becomes a corridor: `remove_wall(1, j, 3)`.
    for j in 1..rows {
        let top = rooms[at(1, j)].top;
        for x in top.0 + 1..top.0 + room - 1 {
            let i = l.index(x, top.1);
            l.cells[i] = Cell::Empty;
        }
        rooms[at(1, j)].doors[3] = true;
        rooms[at(1, j - 1)].doors[1] = true;
    }
    let random_colour = |rng: &mut Rng| Colour::ALL[rng.random_range(0..Colour::ALL.len())];
    let add_door =
        |l: &mut Layout, rooms: &mut Vec<Room>, i: usize, j: usize, k: usize, colour: Colour, locked: bool| {
            let r = at(i, j);
            rooms[r].locked |= locked;
            if let (Some(pos), Some((ni, nj))) = (rooms[r].door_pos[k], neighbour(i, j, k)) {
                let state = if locked { DoorState::Locked } else { DoorState::Closed };
                l.cells[pos] = Cell::Door(colour, state);
                rooms[r].doors[k] = true;
                rooms[at(ni, nj)].doors[(k + 2) % 4] = true;
            }
        };
    let in_room = |l: &Layout, rooms: &[Room], i: usize, j: usize, avoid: Option<usize>, rng: &mut Rng| {
        place(l, rooms[at(i, j)].top, (room, room), avoid, rng)
    };
    let locked_row = rng.random_range(0..rows);
    let door_colour = random_colour(rng);
    add_door(&mut l, &mut rooms, 2, locked_row, 2, door_colour, true);
    let ball_colour = random_colour(rng);
    let ball = in_room(&l, &rooms, 2, locked_row, None, rng);
    l.cells[ball] = Cell::Ball(ball_colour);
    let key_row = rng.random_range(0..rows);
    let key = in_room(&l, &rooms, 0, key_row, None, rng);
    l.cells[key] = Cell::Key(door_colour);
    // `RoomGrid.place_agent(1, rows // 2)`: a random tile and direction, again
    // until the tile in front is empty or a wall.
    let (agent, dir) = loop {
        let agent = in_room(&l, &rooms, 1, rows / 2, None, rng);
        let dir = rng.random_range(0..4u8);
        let (dx, dy) = DIR_VEC[dir as usize];
        let (fc, fr) = ((agent % w) as isize + dx as isize, (agent / w) as isize + dy as isize);
        let front = (fr * w as isize + fc) as usize;
        if matches!(l.cells.get(front), Some(Cell::Empty | Cell::Wall)) {
            break (agent, dir);
        }
    };
    // `connect_all`: closed doors of random colours between random rooms
    // until every room is reached from the agent's; never into a locked room.
    loop {
        let mut reach = vec![false; rooms.len()];
        let mut stack = vec![(1usize, rows / 2)];
        while let Some((i, j)) = stack.pop() {
            if std::mem::replace(&mut reach[at(i, j)], true) {
                continue;
            }
            for k in 0..4 {
                if rooms[at(i, j)].doors[k] {
                    if let Some(n) = neighbour(i, j, k) {
                        stack.push(n);
                    }
                }
            }
        }
        if reach.iter().all(|&r| r) {
            break;
        }
        let i = rng.random_range(0..cols);
        let j = rng.random_range(0..rows);
        let k = rng.random_range(0..4);
        let r = at(i, j);
        let Some((ni, nj)) = neighbour(i, j, k) else {
            continue;
        };
        if rooms[r].door_pos[k].is_none() || rooms[r].doors[k] || rooms[r].locked || rooms[at(ni, nj)].locked {
            continue;
        }
        let colour = random_colour(rng);
        add_door(&mut l, &mut rooms, i, j, k, colour, false);
    }
    l.task = Task::PickupBall(ball_colour);
    l.start = vec![agent];
    l.start_dir = Some(dir);
    l
}

/// Gym's Taxi-v3 map: 5 × 5 tiles, thin walls `|`, depots R (0, 0), G (4, 0),
/// Y (0, 4), B (3, 4) as (col, row); the passenger's depots are drawn per
/// episode (`Layout::passenger` is `None`) and the taxi starts anywhere.
pub fn taxi() -> Layout {
    const MAP: [&str; 5] = [
        "|R: | : :G|",
        "| : | : : |",
        "| : : : : |",
        "| | : | : |",
        "|Y| : |B: |",
    ];
    let mut l = Layout::open(5, 5, Task::Deliver);
    for (r, line) in MAP.iter().enumerate() {
        let b = line.as_bytes();
        for c in 0..5 {
            let i = l.index(c, r);
            // East is open where gym reads `:` at 2·col + 2, west at 2·col.
            if b[2 * c + 2] != b':' {
                l.moves[i] &= !(1 << 3);
            }
            if b[2 * c] != b':' {
                l.moves[i] &= !(1 << 2);
            }
        }
    }
    for (name, c, r) in [("R", 0, 0), ("G", 4, 0), ("Y", 0, 4), ("B", 3, 4)] {
        let i = l.index(c, r);
        l.depots.push((name.to_string(), i));
    }
    l
}

/// gym-sokoban's `room_topology_generation`: a random walk of `steps`
/// stamping one of five 3 × 3 masks, walls around.
fn sokoban_room(width: usize, height: usize, rng: &mut Rng) -> Vec<bool> {
    const MASKS: [[[u8; 3]; 3]; 5] = [
        [[0, 0, 0], [1, 1, 1], [0, 0, 0]],
        [[0, 1, 0], [0, 1, 0], [0, 1, 0]],
        [[0, 0, 0], [1, 1, 0], [0, 1, 0]],
        [[0, 0, 0], [1, 1, 0], [1, 1, 0]],
        [[0, 0, 0], [0, 1, 1], [0, 1, 0]],
    ];
    let steps = (1.7 * (width + height) as f64) as usize;
    let mut floor = vec![false; width * height];
    let mut dir = DIR_VEC[rng.random_range(0..4)];
    let mut x = rng.random_range(1..width - 1) as i32;
    let mut y = rng.random_range(1..height - 1) as i32;
    for _ in 0..steps {
        if rng.random_bool(0.35) {
            dir = DIR_VEC[rng.random_range(0..4)];
        }
        x = (x + dir.0).clamp(1, width as i32 - 2);
        y = (y + dir.1).clamp(1, height as i32 - 2);
        let mask = &MASKS[rng.random_range(0..MASKS.len())];
        for (dy, row) in mask.iter().enumerate() {
            for (dx, &m) in row.iter().enumerate() {
                let (c, r) = ((x - 1) as usize + dx, (y - 1) as usize + dy);
                if m == 1 && c > 0 && r > 0 && c + 1 < width && r + 1 < height {
                    floor[r * width + c] = true;
                }
            }
        }
    }
    floor
}

/// A Sokoban level: gym-sokoban's room topology, `boxes` boxes on targets
/// (the solved state) and the player on random floor tiles, then reverse
/// play: `5 · (width + height)` random moves of the player, each pulling
/// the box behind it with probability ½. Every pull reverses to a legal
/// push, so the level is solvable. Redrawn until at least one box is off
/// its target.
pub fn sokoban(width: usize, height: usize, boxes: usize, rng: &mut Rng) -> Layout {
    loop {
        let floor = sokoban_room(width, height, rng);
        let tiles: Vec<usize> = (0..floor.len()).filter(|&i| floor[i]).collect();
        if tiles.len() < boxes + 2 {
            continue;
        }
        let mut l = Layout::open(width, height, Task::Solve);
        for (i, &f) in floor.iter().enumerate() {
            if !f {
                l.cells[i] = Cell::Wall;
            }
        }
        let mut free = tiles.clone();
        let mut take = |rng: &mut Rng| free.swap_remove(rng.random_range(0..free.len()));
        for _ in 0..boxes {
            let t = take(rng);
            l.target[t] = true;
            l.cells[t] = Cell::Box;
        }
        let mut player = take(rng);
        for _ in 0..5 * (width + height) {
            let d = rng.random_range(0..4);
            let pull = rng.random_bool(0.5);
            let (dx, dy) = DIR_VEC[d];
            let (c, r) = ((player % width) as i32, (player / width) as i32);
            let to = ((r + dy) as usize) * width + (c + dx) as usize;
            if l.cells[to] != Cell::Empty {
                continue;
            }
            let behind = ((r - dy) as usize) * width + (c - dx) as usize;
            if pull && l.cells[behind] == Cell::Box {
                l.cells[behind] = Cell::Empty;
                l.cells[player] = Cell::Box;
            }
            player = to;
        }
        if (0..l.cells.len()).any(|i| l.cells[i] == Cell::Box && !l.target[i]) {
            l.start = vec![player];
            return l;
        }
    }
}
