//! Maze generators: `maze NAME = KIND(size: N, seed: K)` draws a block maze.
//!
//! Every kind lays a `size` x `size` block map (odd `size`) on the usual
//! lattice of a perfect maze: cells on odd (column, row) tiles, walls on the
//! even lines between them, a wall border all round. Randomness comes only
//! from the run's RNG type seeded with `seed` ([`crate::rng::stream`]), so one
//! seed gives one maze on any machine. The start tile is the first cell of the
//! layout; the goal is the free tile farthest from it (by grid moves, first in
//! breadth-first order on a tie). The checker puts the result through the
//! checks a hand-drawn map gets.

use std::collections::VecDeque;

use rand::Rng as _;

use crate::rng::{stream, Rng};
use crate::signature::params::{component, int, required};
use crate::signature::{Family, Signature};
use crate::spec::{Params, Tile};

/// The smallest and largest side a generated maze may have.
pub const MIN_SIZE: i64 = 7;
pub const MAX_SIZE: i64 = 201;

/// A generated block map: rows of `#` and `.`, with its start and goal tiles.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GeneratedMaze {
    pub rows: Vec<String>,
    pub start: Tile,
    pub goal: Tile,
}

/// What is wrong with a generator's arguments: the parameter, why, and a hint.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GenerateError {
    pub param: &'static str,
    pub message: String,
    pub help: String,
}

/// A maze generator as the registry lists it.
pub struct MazeGeneratorDescriptor {
    pub signature: fn() -> Signature,
    /// The maze, or what is wrong with the arguments.
    pub generate: fn(Params<'_>) -> Result<GeneratedMaze, GenerateError>,
}

fn signature(name: &'static str, doc: &'static str) -> Signature {
    component(
        name,
        Family::MazeGenerator,
        doc,
        vec![
            required(
                "size",
                int(MIN_SIZE, MAX_SIZE),
                "tiles per side, odd (cells on odd tiles, walls between and round them)",
            ),
            required(
                "seed",
                int(0, i64::from(u32::MAX)),
                "the maze's seed: one seed, one maze",
            ),
        ],
    )
}

/// `backtracker(size, seed)`: a perfect maze by the recursive backtracker.
pub static BACKTRACKER: MazeGeneratorDescriptor = MazeGeneratorDescriptor {
    signature: || {
        signature(
            "backtracker",
            "a perfect maze (one path between any two tiles) carved by the recursive backtracker: long winding 1-wide corridors",
        )
    },
    generate: |p| generate(p, "backtracker", backtracker),
};

/// `rooms(size, seed)`: rooms joined by one-tile doors (recursive division).
pub static ROOMS: MazeGeneratorDescriptor = MazeGeneratorDescriptor {
    signature: || {
        signature(
            "rooms",
            "rooms of 3 to 7 tiles a side, split by 1-thick walls with one door each (recursive division)",
        )
    },
    generate: |p| generate(p, "rooms", rooms),
};

/// `spiral(size, seed)`: one 1-wide corridor spiralling into the centre.
pub static SPIRAL: MazeGeneratorDescriptor = MazeGeneratorDescriptor {
    signature: || {
        signature(
            "spiral",
            "one 1-wide corridor from a corner spiralling into the centre; the seed picks one of the 8 turns and mirrorings",
        )
    },
    generate: |p| generate(p, "spiral", spiral),
};

/// `comb(size, seed)`: a spine corridor with long 1-wide dead-end teeth.
pub static COMB: MazeGeneratorDescriptor = MazeGeneratorDescriptor {
    signature: || {
        signature(
            "comb",
            "a corridor along one side with 1-wide dead-end teeth of random length off it; the seed picks lengths and side",
        )
    },
    generate: |p| generate(p, "comb", comb),
};

/// A carved lattice: `cells` x `cells` cells on a `side` x `side` tile grid.
struct Lattice {
    side: usize,
    cells: usize,
    free: Vec<bool>,
}

impl Lattice {
    fn new(side: usize) -> Lattice {
        Lattice {
            side,
            cells: (side - 1) / 2,
            free: vec![false; side * side],
        }
    }

    fn open(&mut self, x: usize, y: usize) {
        self.free[y * self.side + x] = true;
    }

    /// Open cell (i, j).
    fn cell(&mut self, i: usize, j: usize) {
        self.open(2 * i + 1, 2 * j + 1);
    }

    /// Open cells a and b (neighbours) and the wall tile between them.
    fn join(&mut self, a: (usize, usize), b: (usize, usize)) {
        self.cell(a.0, a.1);
        self.cell(b.0, b.1);
        self.open(a.0 + b.0 + 1, a.1 + b.1 + 1);
    }
}

/// Read `size` and `seed`, check `size` is odd, lay the maze out, find its goal.
fn generate(
    p: Params<'_>,
    kind: &str,
    lay: fn(&mut Lattice, &mut Rng) -> (usize, usize),
) -> Result<GeneratedMaze, GenerateError> {
    let bad = |param: &'static str, message: String, help: String| GenerateError { param, message, help };
    let size = p.int("size").map_err(|e| {
        bad(
            "size",
            e.0,
            format!("give `size:` an odd number in {MIN_SIZE}..={MAX_SIZE}"),
        )
    })?;
    let seed = p
        .int("seed")
        .map_err(|e| bad("seed", e.0, "give `seed:` a whole number from 0".to_string()))?;
    if !(MIN_SIZE..=MAX_SIZE).contains(&size) {
        return Err(bad(
            "size",
            format!("`{kind}` needs a size in {MIN_SIZE}..={MAX_SIZE}, found {size}"),
            format!("give `size:` an odd number in {MIN_SIZE}..={MAX_SIZE}"),
        ));
    }
    if size % 2 == 0 {
        return Err(bad(
            "size",
            format!("`{kind}` needs an odd size, found {size}"),
            format!(
                "cells sit on odd tiles with walls between and round them, so the side is odd: use {} or {}",
                (size - 1).max(MIN_SIZE),
                (size + 1).min(MAX_SIZE)
            ),
        ));
    }
    let seed = u64::try_from(seed).map_err(|_| {
        bad(
            "seed",
            format!("`{kind}` needs a seed of at least 0, found {seed}"),
            "give `seed:` a whole number from 0".to_string(),
        )
    })?;
    let side = size as usize;
    let mut rng = stream(seed, 0);
    let mut lattice = Lattice::new(side);
    let start_cell = lay(&mut lattice, &mut rng);
    Ok(finish(&lattice, start_cell))
}

/// Rows, the start tile on `start_cell`, and the farthest free tile as goal.
fn finish(lattice: &Lattice, start_cell: (usize, usize)) -> GeneratedMaze {
    let side = lattice.side;
    let start = (2 * start_cell.0 + 1, 2 * start_cell.1 + 1);
    let mut dist = vec![usize::MAX; side * side];
    let mut queue = VecDeque::from([start]);
    dist[start.1 * side + start.0] = 0;
    let mut goal = start;
    let mut far = 0;
    while let Some((x, y)) = queue.pop_front() {
        let d = dist[y * side + x];
        if d > far {
            far = d;
            goal = (x, y);
        }
        for (nx, ny) in [(x + 1, y), (x, y + 1), (x.wrapping_sub(1), y), (x, y.wrapping_sub(1))] {
            if nx < side && ny < side && lattice.free[ny * side + nx] && dist[ny * side + nx] == usize::MAX {
                dist[ny * side + nx] = d + 1;
                queue.push_back((nx, ny));
            }
        }
    }
    let rows = (0..side)
        .map(|y| {
            (0..side)
                .map(|x| if lattice.free[y * side + x] { '.' } else { '#' })
                .collect()
        })
        .collect();
    let tile = |(x, y): (usize, usize)| Tile {
        col: x as u32,
        row: y as u32,
    };
    GeneratedMaze {
        rows,
        start: tile(start),
        goal: tile(goal),
    }
}

/// Which of the 8 symmetries of the square `t` names, applied to cell (i, j)
/// of a `k` x `k` lattice: transpose (bit 2), then mirror columns (bit 0) and
/// rows (bit 1).
fn turn(t: u32, k: usize, (i, j): (usize, usize)) -> (usize, usize) {
    let (i, j) = if t & 4 != 0 { (j, i) } else { (i, j) };
    let i = if t & 1 != 0 { k - 1 - i } else { i };
    let j = if t & 2 != 0 { k - 1 - j } else { j };
    (i, j)
}

fn backtracker(l: &mut Lattice, rng: &mut Rng) -> (usize, usize) {
    let k = l.cells;
    let mut seen = vec![false; k * k];
    let mut stack = vec![(0usize, 0usize)];
    seen[0] = true;
    l.cell(0, 0);
    while let Some(&(i, j)) = stack.last() {
        let mut next = Vec::with_capacity(4);
        if j > 0 && !seen[(j - 1) * k + i] {
            next.push((i, j - 1));
        }
        if i + 1 < k && !seen[j * k + i + 1] {
            next.push((i + 1, j));
        }
        if j + 1 < k && !seen[(j + 1) * k + i] {
            next.push((i, j + 1));
        }
        if i > 0 && !seen[j * k + i - 1] {
            next.push((i - 1, j));
        }
        if next.is_empty() {
            stack.pop();
            continue;
        }
        let b = next[rng.random_range(0..next.len())];
        seen[b.1 * k + b.0] = true;
        l.join((i, j), b);
        stack.push(b);
    }
    (0, 0)
}

/// Recursive division: the open interior split by walls on cell boundaries,
/// one door in each, until rooms are 2 or 3 cells (3 to 7 tiles) a side.
fn rooms(l: &mut Lattice, rng: &mut Rng) -> (usize, usize) {
    let k = l.cells;
    let side = l.side;
    for y in 1..side - 1 {
        for x in 1..side - 1 {
            l.open(x, y);
        }
    }
    // Chambers in cells: (i0, j0, i1, j1), inclusive.
    let mut chambers = vec![(0usize, 0usize, k - 1, k - 1)];
    while let Some((i0, j0, i1, j1)) = chambers.pop() {
        let (w, h) = (i1 - i0 + 1, j1 - j0 + 1);
        let (split_x, split_y) = (w >= 4, h >= 4);
        if !split_x && !split_y || (w <= 4 && h <= 4 && rng.random_bool(0.5)) {
            continue;
        }
        let vertical = match (split_x, split_y) {
            (true, false) => true,
            (false, true) => false,
            _ if w != h => w > h,
            _ => rng.random_bool(0.5),
        };
        if vertical {
            // The wall between cell columns c and c + 1, both sides 2 cells or more.
            let c = rng.random_range(i0 + 1..=i1 - 2);
            let door = rng.random_range(j0..=j1);
            for j in 2 * j0 + 1..=2 * j1 + 1 {
                if j != 2 * door + 1 {
                    l.free[j * side + 2 * c + 2] = false;
                }
            }
            chambers.push((i0, j0, c, j1));
            chambers.push((c + 1, j0, i1, j1));
        } else {
            let r = rng.random_range(j0 + 1..=j1 - 2);
            let door = rng.random_range(i0..=i1);
            for i in 2 * i0 + 1..=2 * i1 + 1 {
                if i != 2 * door + 1 {
                    l.free[(2 * r + 2) * side + i] = false;
                }
            }
            chambers.push((i0, j0, i1, r));
            chambers.push((i0, r + 1, i1, j1));
        }
    }
    (0, 0)
}

/// The cells in spiral order (along the top, down the right, back along the
/// bottom, up the left, one ring in), joined one to the next.
fn spiral(l: &mut Lattice, rng: &mut Rng) -> (usize, usize) {
    let k = l.cells;
    let t = rng.random_range(0..8u32);
    let mut order = Vec::with_capacity(k * k);
    let (mut i0, mut j0, mut i1, mut j1) = (0i64, 0i64, k as i64 - 1, k as i64 - 1);
    while i0 <= i1 && j0 <= j1 {
        for i in i0..=i1 {
            order.push((i, j0));
        }
        for j in j0 + 1..=j1 {
            order.push((i1, j));
        }
        if j0 < j1 {
            for i in (i0..i1).rev() {
                order.push((i, j1));
            }
        }
        if i0 < i1 {
            for j in (j0 + 1..j1).rev() {
                order.push((i0, j));
            }
        }
        (i0, j0, i1, j1) = (i0 + 1, j0 + 1, i1 - 1, j1 - 1);
    }
    let cells: Vec<(usize, usize)> = order
        .into_iter()
        .map(|(i, j)| turn(t, k, (i as usize, j as usize)))
        .collect();
    l.cell(cells[0].0, cells[0].1);
    for pair in cells.windows(2) {
        l.join(pair[0], pair[1]);
    }
    cells[0]
}

/// A spine along the first cell row and, off every cell of it, a tooth down
/// the column of between half and all of the remaining cells; turned by one
/// of the 8 symmetries.
fn comb(l: &mut Lattice, rng: &mut Rng) -> (usize, usize) {
    let k = l.cells;
    let t = rng.random_range(0..8u32);
    for i in 0..k {
        if i + 1 < k {
            l.join(turn(t, k, (i, 0)), turn(t, k, (i + 1, 0)));
        }
        let length = rng.random_range(k / 2..k);
        for j in 0..length {
            l.join(turn(t, k, (i, j)), turn(t, k, (i, j + 1)));
        }
    }
    l.cell(turn(t, k, (0, 0)).0, turn(t, k, (0, 0)).1);
    turn(t, k, (0, 0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::{Component, Value};

    fn run(d: &MazeGeneratorDescriptor, size: i64, seed: i64) -> Result<GeneratedMaze, GenerateError> {
        let c = Component {
            name: "g".into(),
            params: [
                ("size".to_string(), Value::Int(size)),
                ("seed".to_string(), Value::Int(seed)),
            ]
            .into_iter()
            .collect(),
        };
        (d.generate)(Params::new("m", &c))
    }

    /// Free tiles reachable from the start by grid moves, and all free tiles.
    fn reach_count(m: &GeneratedMaze) -> (usize, usize) {
        let rows: Vec<&[u8]> = m.rows.iter().map(|r| r.as_bytes()).collect();
        let n = rows.len();
        let mut seen = vec![vec![false; n]; n];
        let mut queue = VecDeque::from([(m.start.col as usize, m.start.row as usize)]);
        seen[m.start.row as usize][m.start.col as usize] = true;
        let mut count = 0;
        while let Some((x, y)) = queue.pop_front() {
            count += 1;
            for (nx, ny) in [(x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)] {
                if rows[ny][nx] == b'.' && !seen[ny][nx] {
                    seen[ny][nx] = true;
                    queue.push_back((nx, ny));
                }
            }
        }
        let free = m.rows.iter().map(|r| r.bytes().filter(|&b| b == b'.').count()).sum();
        (count, free)
    }

    const ALL: [(&str, &MazeGeneratorDescriptor); 4] = [
        ("backtracker", &BACKTRACKER),
        ("rooms", &ROOMS),
        ("spiral", &SPIRAL),
        ("comb", &COMB),
    ];

    #[test]
    fn every_kind_size_and_seed_gives_a_bordered_connected_maze_with_start_and_goal() {
        for (kind, d) in ALL {
            for size in [7, 9, 15, 21, 31, 41, 61] {
                for seed in 0..12 {
                    let m = run(d, size, seed).unwrap();
                    let n = size as usize;
                    assert_eq!(m.rows.len(), n, "{kind} {size} {seed}");
                    assert!(m.rows.iter().all(|r| r.len() == n), "{kind} {size} {seed}");
                    assert!(m.rows[0].bytes().all(|b| b == b'#') && m.rows[n - 1].bytes().all(|b| b == b'#'));
                    assert!(m.rows.iter().all(|r| r.starts_with('#') && r.ends_with('#')));
                    let at = |t: Tile| m.rows[t.row as usize].as_bytes()[t.col as usize];
                    assert_eq!((at(m.start), at(m.goal)), (b'.', b'.'), "{kind} {size} {seed}");
                    assert_ne!(m.start, m.goal, "{kind} {size} {seed}");
                    let (reached, free) = reach_count(&m);
                    assert_eq!(reached, free, "{kind} {size} seed {seed}: every free tile is reachable");
                }
            }
        }
    }

    #[test]
    fn a_seed_fixes_the_maze_and_seeds_differ() {
        for (kind, d) in ALL {
            assert_eq!(run(d, 21, 5), run(d, 21, 5), "{kind}");
            let distinct: std::collections::HashSet<Vec<String>> =
                (0..8).map(|s| run(d, 21, s).unwrap().rows).collect();
            assert!(
                distinct.len() >= 4,
                "{kind}: {} distinct mazes of 8 seeds",
                distinct.len()
            );
        }
    }

    #[test]
    fn the_corridor_kinds_are_one_wide_and_the_spiral_is_one_path() {
        // A perfect lattice maze: free tiles = 2 * cells - 1 (a tree of cells).
        for (kind, d) in [("backtracker", &BACKTRACKER), ("spiral", &SPIRAL)] {
            let m = run(d, 21, 1).unwrap();
            let (_, free) = reach_count(&m);
            assert_eq!(free, 2 * 10 * 10 - 1, "{kind}");
        }
        // The spiral's goal is its far end: the path covers every free tile.
        let m = run(&SPIRAL, 21, 2).unwrap();
        let (_, free) = reach_count(&m);
        let rows: Vec<&[u8]> = m.rows.iter().map(|r| r.as_bytes()).collect();
        let ends = (1..20)
            .flat_map(|y| (1..20).map(move |x| (x, y)))
            .filter(|&(x, y)| {
                rows[y][x] == b'.'
                    && [(x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)]
                        .iter()
                        .filter(|&&(a, b)| rows[b][a] == b'.')
                        .count()
                        == 1
            })
            .count();
        assert_eq!((ends, free), (2, 199), "one corridor with two ends");
        // No 2x2 block of free tiles in a comb: every corridor is 1 wide.
        let m = run(&COMB, 31, 4).unwrap();
        let rows: Vec<&[u8]> = m.rows.iter().map(|r| r.as_bytes()).collect();
        for y in 0..30 {
            for x in 0..30 {
                let block = [rows[y][x], rows[y][x + 1], rows[y + 1][x], rows[y + 1][x + 1]];
                assert!(block.contains(&b'#'), "open 2x2 at ({x}, {y})");
            }
        }
    }

    #[test]
    fn rooms_have_open_areas_and_doors() {
        let m = run(&ROOMS, 31, 3).unwrap();
        let (_, free) = reach_count(&m);
        // Far more open than a perfect maze (2 * 15 * 15 - 1 = 449 tiles).
        assert!(free > 600, "{free} free tiles");
    }

    #[test]
    fn an_even_size_names_the_parameter_and_the_odd_neighbours() {
        let e = run(&SPIRAL, 20, 0).unwrap_err();
        assert_eq!(e.param, "size");
        assert!(e.message.contains("odd size, found 20"), "{}", e.message);
        assert!(e.help.contains("19 or 21"), "{}", e.help);
    }
}
