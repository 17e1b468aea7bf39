//! Static maze geometry: wall tiles and thin walls as one set of obstacles.
//! (Road networks are in `road.rs`, robot arenas in `arena.rs`, pinball
//! tables in `pinball.rs`.)
//!
//! A [`MazeWorld`] is built once from a [`spec::Maze`] and then only queried.
//! It works in **map coordinates** (tile units, x to the right, y down from
//! the top-left corner, as in the spec); [`Frame`] converts to the frames
//! environments expose (RGL's centred frame with y up, SoRB's (row, col)).
//!
//! Two structures answer two kinds of question in constant time:
//!
//! - `moves`: for each tile, which of the four neighbours a grid step may
//!   enter (the target is free and no wall lies between the tile centres);
//!   a grid-maze step is one table lookup.
//! - obstacles in a uniform grid of tile-sized cells: wall tiles merged
//!   greedily into rectangles (parry [`Aabb`]s), thin walls as parry
//!   [`Segment`]s, and the map border. A movement from `p` to `q` is tested
//!   exactly, as a ray cast against the obstacles of the cells its bounding box
//!   touches, so a step can never pass through a wall, however thin.

use nalgebra::{Point2, Vector2};
use parry2d_f64::bounding_volume::Aabb;
use parry2d_f64::query::{PointQuery, Ray, RayCast};
use parry2d_f64::shape::Segment;

use crate::spec::{self, Layout};

mod arena;
mod cache;
pub mod generators;
pub mod maze_generators;
pub mod pinball;
mod road;
pub use arena::{disc_ray, disc_sweep, ArenaWorld, Mover, ScanScratch};
pub use cache::{open_field, validate_maze, Worlds};
pub use pinball::PinballWorld;
pub use road::{turn_class, RoadWorld, Turn, ALL_PAIRS_MAX_NODES};

pub type Point = Point2<f64>;
pub type Vector = Vector2<f64>;

/// The four grid moves in RGL's order: TOP (row − 1), BOTTOM, LEFT, RIGHT.
pub const MOVES: [(i32, i32); 4] = [(0, -1), (0, 1), (-1, 0), (1, 0)];

/// A wall the continuous dynamics collide with.
#[derive(Clone, Debug)]
pub enum Obstacle {
    /// A rectangle of wall tiles (or a thickened thin wall).
    Block(Aabb),
    /// A wall of zero thickness.
    Thin(Segment),
}

impl Obstacle {
    fn aabb(&self) -> Aabb {
        match self {
            Obstacle::Block(b) => *b,
            Obstacle::Thin(s) => Aabb::from_points([s.a, s.b]),
        }
    }

    /// Whether the segment `p + t·d`, t ∈ [0, 1], touches this obstacle.
    #[inline]
    fn hits(&self, ray: &Ray) -> bool {
        match self {
            Obstacle::Block(b) => b.intersects_local_ray(ray, 1.0),
            Obstacle::Thin(s) => s.intersects_local_ray(ray, 1.0),
        }
    }
}

/// The coordinate frame observations and goals are expressed in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Frame {
    /// RGL: tile size 1, origin at the maze centre, y up.
    Centered,
    /// SoRB/SGM: (row, col) from the top-left corner.
    RowCol,
}

impl Frame {
    pub fn from_name(name: &str) -> Option<Frame> {
        match name {
            "centered" => Some(Frame::Centered),
            "row_col" => Some(Frame::RowCol),
            _ => None,
        }
    }

    /// Map coordinates → this frame, for a maze of `width` × `height` tiles.
    #[inline]
    pub fn to_frame(self, p: Point, width: f64, height: f64) -> Point {
        match self {
            Frame::Centered => Point::new(p.x - width / 2.0, height / 2.0 - p.y),
            Frame::RowCol => Point::new(p.y, p.x),
        }
    }

    /// This frame → map coordinates.
    #[inline]
    pub fn from_frame(self, p: Point, width: f64, height: f64) -> Point {
        match self {
            Frame::Centered => Point::new(p.x + width / 2.0, height / 2.0 - p.y),
            Frame::RowCol => Point::new(p.y, p.x),
        }
    }

    /// A displacement in this frame → a displacement in map coordinates.
    #[inline]
    pub fn vector_to_map(self, v: Vector) -> Vector {
        match self {
            Frame::Centered => Vector::new(v.x, -v.y),
            Frame::RowCol => Vector::new(v.y, v.x),
        }
    }
}

/// What [`MazeWorld::path_steps`] holds for a tile with no path to the goal.
pub const UNREACHABLE: u32 = u32::MAX;

/// A maze ready for queries.
#[derive(Clone, Debug)]
pub struct MazeWorld {
    pub width: u32,
    pub height: u32,
    /// Wall tiles, row-major.
    walls: Vec<bool>,
    /// Free tiles as (col, row), row-major order.
    free: Vec<(u32, u32)>,
    /// Per tile, bit `a` set when grid move `a` (see [`MOVES`]) may be taken.
    moves: Vec<u8>,
    obstacles: Vec<Obstacle>,
    /// Uniform grid over tiles: obstacles of cell `i` are
    /// `cell_items[cell_start[i]..cell_start[i + 1]]`.
    cell_start: Vec<u32>,
    cell_items: Vec<u32>,
    pub starts: Vec<(u32, u32)>,
    pub goals: Vec<(u32, u32)>,
    /// The path fields computed so far, by goal tile.
    paths: PathFields,
}

/// The largest number of tile distances [`MazeWorld::path_field`] keeps
/// (16 MiB of `u32`s): every goal of a maze of up to 2,048 tiles, fewer of a
/// larger one, each computed again when it is not kept.
const PATH_FIELD_BUDGET: usize = 1 << 22;

/// [`MazeWorld::path_steps`] of the goals asked so far, shared by every env
/// over the world (copies of a batch, a job's env and its evaluation env).
#[derive(Default)]
struct PathFields(std::sync::Mutex<std::collections::HashMap<usize, std::sync::Arc<[u32]>>>);

impl Clone for PathFields {
    /// A clone starts empty: the fields are a cache, computed again on demand.
    fn clone(&self) -> Self {
        PathFields::default()
    }
}

impl std::fmt::Debug for PathFields {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("PathFields")
    }
}

impl MazeWorld {
    /// Build from a checked maze. Thin walls become zero-thickness segments,
    /// or boxes of `thickness` when it is positive.
    pub fn new(maze: &spec::Maze, thickness: f64) -> MazeWorld {
        let (w, h) = (maze.width as usize, maze.height as usize);
        let mut walls = vec![false; w * h];
        let mut obstacles = Vec::new();
        match &maze.layout {
            Layout::Blocks { rows } => {
                for (r, row) in rows.iter().enumerate().take(h) {
                    for (c, b) in row.bytes().enumerate().take(w) {
                        walls[r * w + c] = b == b'#';
                    }
                }
                for (x0, y0, x1, y1) in merge_rectangles(&walls, w, h) {
                    let aabb = Aabb::new(
                        parry2d_f64::math::Point::new(x0 as f64, y0 as f64),
                        parry2d_f64::math::Point::new(x1 as f64, y1 as f64),
                    );
                    obstacles.push(Obstacle::Block(aabb));
                }
            }
            Layout::Walls { segments } => {
                for s in segments {
                    obstacles.push(thin_wall(s, thickness));
                }
            }
        }
        // The border is a wall for continuous motion too.
        let (fw, fh) = (w as f64, h as f64);
        for (a, b) in [
            ((0.0, 0.0), (fw, 0.0)),
            ((fw, 0.0), (fw, fh)),
            ((fw, fh), (0.0, fh)),
            ((0.0, fh), (0.0, 0.0)),
        ] {
            obstacles.push(Obstacle::Thin(Segment::new(
                parry2d_f64::math::Point::new(a.0, a.1),
                parry2d_f64::math::Point::new(b.0, b.1),
            )));
        }
        let (cell_start, cell_items) = bucket(&obstacles, w, h);
        let tile = |t: &spec::Tile| (t.col, t.row);
        let mut world = MazeWorld {
            width: maze.width,
            height: maze.height,
            free: Vec::new(),
            walls,
            moves: vec![0; w * h],
            obstacles,
            cell_start,
            cell_items,
            starts: maze.starts.iter().map(tile).collect(),
            goals: maze.goals.iter().map(tile).collect(),
            paths: PathFields::default(),
        };
        for r in 0..h {
            for c in 0..w {
                if world.walls[r * w + c] {
                    continue;
                }
                world.free.push((c as u32, r as u32));
                let centre = Point::new(c as f64 + 0.5, r as f64 + 0.5);
                let mut bits = 0u8;
                for (a, (dx, dy)) in MOVES.iter().enumerate() {
                    let (nc, nr) = (c as i64 + i64::from(*dx), r as i64 + i64::from(*dy));
                    if nc < 0
                        || nr < 0
                        || nc >= w as i64
                        || nr >= h as i64
                        || world.walls[nr as usize * w + nc as usize]
                    {
                        continue;
                    }
                    let target = Point::new(nc as f64 + 0.5, nr as f64 + 0.5);
                    if !world.blocked(centre, target) {
                        bits |= 1 << a;
                    }
                }
                world.moves[r * w + c] = bits;
            }
        }
        world
    }

    pub fn is_wall_tile(&self, col: u32, row: u32) -> bool {
        col >= self.width || row >= self.height || self.walls[(row * self.width + col) as usize]
    }

    /// Free tiles, (col, row), in reading order.
    pub fn free_tiles(&self) -> &[(u32, u32)] {
        &self.free
    }

    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// [`MazeWorld::path_steps`] of `goal`, computed once and kept for every
    /// env over this world while [`PATH_FIELD_BUDGET`] allows: an episode's
    /// new goal is then a lookup, not a breadth-first search.
    pub fn path_field(&self, goal: usize) -> std::sync::Arc<[u32]> {
        let mut fields = self.paths.0.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some(field) = fields.get(&goal) {
            return field.clone();
        }
        let field: std::sync::Arc<[u32]> = self.path_steps(goal).into();
        if (fields.len() + 1) * field.len() <= PATH_FIELD_BUDGET {
            fields.insert(goal, field.clone());
        }
        field
    }

    /// Shortest-path lengths in grid moves from every tile to tile `goal`
    /// (row-major index), by breadth-first search over the free tiles and
    /// the moves between them that no wall (block or thin) blocks: the
    /// `path_distance` signal. Wall tiles, tiles from which `goal` cannot
    /// be reached, and every tile when `goal` is a wall or off the map read
    /// [`UNREACHABLE`].
    pub fn path_steps(&self, goal: usize) -> Vec<u32> {
        let (w, n) = (self.width as usize, self.moves.len());
        let mut dist = vec![UNREACHABLE; n];
        if goal >= n || self.walls[goal] {
            return dist;
        }
        dist[goal] = 0;
        let mut queue = std::collections::VecDeque::from([goal]);
        while let Some(tile) = queue.pop_front() {
            let (c, r) = ((tile % w) as i64, (tile / w) as i64);
            for (a, (dx, dy)) in MOVES.iter().enumerate() {
                let (nc, nr) = (c + i64::from(*dx), r + i64::from(*dy));
                if nc < 0 || nr < 0 || nc >= i64::from(self.width) || nr >= i64::from(self.height) {
                    continue;
                }
                let next = nr as usize * w + nc as usize;
                // the move from `next` back into `tile` (MOVES pairs up/down, left/right)
                let back = a ^ 1;
                if dist[next] == UNREACHABLE && self.moves[next] & (1 << back) != 0 {
                    dist[next] = dist[tile] + 1;
                    queue.push_back(next);
                }
            }
        }
        dist
    }

    /// The move mask of a tile (see [`MOVES`]).
    #[inline]
    pub fn moves(&self, index: usize) -> u8 {
        self.moves[index]
    }

    /// Whether the straight movement `from → to` touches a wall (or leaves the map).
    #[inline]
    pub fn blocked(&self, from: Point, to: Point) -> bool {
        let d = to - from;
        let ray = Ray::new(
            parry2d_f64::math::Point::new(from.x, from.y),
            parry2d_f64::math::Vector::new(d.x, d.y),
        );
        let (w, h) = (self.width as i64, self.height as i64);
        // truncation, not `floor`: the same cell once clamped (a negative
        // coordinate is cell 0 either way), without a libm call (x86-64's
        // baseline has no SSE4.1 rounding)
        let cell = |v: f64, n: i64| (v as i64).clamp(0, n - 1);
        let (c0, c1) = (cell(from.x.min(to.x), w), cell(from.x.max(to.x), w));
        let (r0, r1) = (cell(from.y.min(to.y), h), cell(from.y.max(to.y), h));
        if !(0.0..=w as f64).contains(&to.x) || !(0.0..=h as f64).contains(&to.y) {
            return true;
        }
        for r in r0..=r1 {
            for c in c0..=c1 {
                let i = (r * w + c) as usize;
                let (a, b) = (self.cell_start[i] as usize, self.cell_start[i + 1] as usize);
                for &o in &self.cell_items[a..b] {
                    if self.obstacles[o as usize].hits(&ray) {
                        return true;
                    }
                }
            }
        }
        false
    }

    /// Whether no obstacle can touch the box `[min, max]`: every tile cell it
    /// overlaps has an empty obstacle list and it lies inside the map. A
    /// movement whose path stays in such a box needs no wall tests.
    #[inline]
    pub fn clear_box(&self, min: Point, max: Point) -> bool {
        let (w, h) = (self.width as i64, self.height as i64);
        if min.x <= 0.0 || min.y <= 0.0 || max.x >= w as f64 || max.y >= h as f64 {
            return false;
        }
        // positive here, so truncation is `floor`
        let (c0, c1) = (min.x as i64, max.x as i64);
        let (r0, r1) = (min.y as i64, max.y as i64);
        for r in r0..=r1 {
            for c in c0..=c1 {
                let i = (r * w + c) as usize;
                if self.cell_start[i] != self.cell_start[i + 1] {
                    return false;
                }
            }
        }
        true
    }

    /// Whether a point lies inside a wall (on its boundary counts) or outside the map.
    /// Thin walls and the border count: a point on them could not move.
    pub fn inside_wall(&self, p: Point) -> bool {
        let (w, h) = (f64::from(self.width), f64::from(self.height));
        if !(p.x > 0.0 && p.x < w && p.y > 0.0 && p.y < h) {
            return true;
        }
        let pp = parry2d_f64::math::Point::new(p.x, p.y);
        let c = (p.x as usize).min(self.width as usize - 1);
        let r = (p.y as usize).min(self.height as usize - 1);
        let i = r * self.width as usize + c;
        let (a, b) = (self.cell_start[i] as usize, self.cell_start[i + 1] as usize);
        self.cell_items[a..b]
            .iter()
            .any(|&o| match &self.obstacles[o as usize] {
                Obstacle::Block(bx) => bx.contains_local_point(&pp),
                Obstacle::Thin(s) => s.distance_to_local_point(&pp, true) < 1e-9,
            })
    }
}

fn thin_wall(s: &spec::Segment, thickness: f64) -> Obstacle {
    let a = parry2d_f64::math::Point::new(s.from.x, s.from.y);
    let b = parry2d_f64::math::Point::new(s.to.x, s.to.y);
    let axis_aligned = s.from.x == s.to.x || s.from.y == s.to.y;
    if thickness > 0.0 && axis_aligned {
        let half = thickness / 2.0;
        let mut aabb = Aabb::from_points([a, b]);
        aabb.mins -= parry2d_f64::math::Vector::new(half, half);
        aabb.maxs += parry2d_f64::math::Vector::new(half, half);
        Obstacle::Block(aabb)
    } else {
        Obstacle::Thin(Segment::new(a, b))
    }
}

/// Greedy merge of wall tiles into rectangles: extend each run to the right,
/// then downwards while the whole run continues. Returns (x0, y0, x1, y1).
fn merge_rectangles(walls: &[bool], w: usize, h: usize) -> Vec<(usize, usize, usize, usize)> {
    let mut used = vec![false; walls.len()];
    let mut out = Vec::new();
    for r in 0..h {
        let mut c = 0;
        while c < w {
            if !walls[r * w + c] || used[r * w + c] {
                c += 1;
                continue;
            }
            let mut c1 = c;
            while c1 < w && walls[r * w + c1] && !used[r * w + c1] {
                c1 += 1;
            }
            let mut r1 = r + 1;
            while r1 < h && (c..c1).all(|x| walls[r1 * w + x] && !used[r1 * w + x]) {
                r1 += 1;
            }
            for y in r..r1 {
                for x in c..c1 {
                    used[y * w + x] = true;
                }
            }
            out.push((c, r, c1, r1));
            c = c1;
        }
    }
    out
}

/// Put each obstacle in every tile cell its bounding box touches (CSR layout).
fn bucket(obstacles: &[Obstacle], w: usize, h: usize) -> (Vec<u32>, Vec<u32>) {
    let cells = w * h;
    let mut lists: Vec<Vec<u32>> = vec![Vec::new(); cells];
    for (i, o) in obstacles.iter().enumerate() {
        let aabb = o.aabb();
        // `as` saturates a negative coordinate to 0, as `floor().max(0.0)` did
        let cell = |v: f64, n: usize| (v as usize).min(n - 1);
        // A box ending exactly on a tile edge also touches the next cell, so
        // a movement starting on that edge still sees it.
        let (c0, c1) = (cell(aabb.mins.x - 1e-9, w), cell(aabb.maxs.x + 1e-9, w));
        let (r0, r1) = (cell(aabb.mins.y - 1e-9, h), cell(aabb.maxs.y + 1e-9, h));
        for r in r0..=r1 {
            for c in c0..=c1 {
                lists[r * w + c].push(i as u32);
            }
        }
    }
    let mut start = Vec::with_capacity(cells + 1);
    let mut items = Vec::new();
    start.push(0);
    for list in lists {
        items.extend(list);
        start.push(items.len() as u32);
    }
    (start, items)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::{Maze, Segment as SpecSegment};

    #[test]
    fn cells_by_truncation_are_the_cells_by_floor() {
        // the cell lookups truncate where they floored: the same cell once clamped
        let edge = [
            -1e300,
            -2.0,
            -1.0,
            -0.5,
            -1e-300,
            -0.0,
            0.0,
            1e-300,
            0.5,
            1.0,
            6.999_999_999,
            7.0,
            7.5,
            1e300,
        ];
        let specials = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
        let mut x = -3.0f64;
        let mut values: Vec<f64> = edge.iter().chain(&specials).copied().collect();
        while x < 10.0 {
            values.push(x);
            x += 0.013_7;
        }
        for v in values {
            assert_eq!((v as i64).clamp(0, 6), (v.floor() as i64).clamp(0, 6), "{v}");
            assert_eq!((v as usize).min(6), (v.floor().max(0.0) as usize).min(6), "{v}");
            assert_eq!((v as u32).min(6), (v.floor().max(0.0) as u32).min(6), "{v}");
        }
    }

    fn blocks(rows: &[&str]) -> Maze {
        Maze {
            doc: None,
            width: rows[0].len() as u32,
            height: rows.len() as u32,
            layout: Layout::Blocks {
                rows: rows.iter().map(|r| r.to_string()).collect(),
            },
            starts: vec![],
            goals: vec![],
            generator: None,
            objects: Vec::new(),
            passenger: None,
        }
    }

    #[test]
    fn path_fields_are_the_search_and_are_kept_for_every_env() {
        let maze = blocks(&["#######", "#.....#", "#####.#", "#.....#", "#######"]);
        let world = MazeWorld::new(&maze, 0.0);
        let goal = 3 * 7 + 1;
        let first = world.path_field(goal);
        assert_eq!(&first[..], &world.path_steps(goal)[..]);
        // the start tile (1, 1) is ten moves around the wall from the goal (1, 3)
        assert_eq!(first[7 + 1], 10);
        assert!(
            std::sync::Arc::ptr_eq(&first, &world.path_field(goal)),
            "a second read is the kept field"
        );
        // a clone of the world (a hand-built copy) starts empty and agrees
        let copy = world.clone();
        let again = copy.path_field(goal);
        assert!(!std::sync::Arc::ptr_eq(&first, &again));
        assert_eq!(first, again);
        // a wall goal reads unreachable everywhere, as the search says
        assert!(world.path_field(0).iter().all(|&d| d == UNREACHABLE));
    }

    #[test]
    fn wall_tiles_merge_into_few_rectangles() {
        let maze = blocks(&["#####", "#...#", "#.#.#", "#...#", "#####"]);
        let world = MazeWorld::new(&maze, 0.0);
        // Top row, bottom row, two side columns, the centre tile, plus the 4 border segments.
        assert_eq!(world.obstacles().len(), 5 + 4);
        assert_eq!(world.free_tiles().len(), 8);
    }

    #[test]
    fn movement_is_blocked_by_wall_tiles_and_border() {
        let maze = blocks(&["....", ".#..", "...."]);
        let world = MazeWorld::new(&maze, 0.0);
        assert!(
            world.blocked(Point::new(0.5, 1.5), Point::new(1.2, 1.5)),
            "into the wall tile"
        );
        assert!(!world.blocked(Point::new(0.5, 0.5), Point::new(0.9, 0.5)));
        assert!(
            world.blocked(Point::new(0.5, 0.5), Point::new(-0.1, 0.5)),
            "off the map"
        );
        // Cutting the corner of the wall tile is blocked too.
        assert!(world.blocked(Point::new(0.95, 0.9), Point::new(1.1, 1.05)));
        // Grid moves: from (0,1) RIGHT enters the wall, TOP is free.
        let m = world.moves(4);
        assert_eq!(m & (1 << 3), 0);
        assert_ne!(m & 1, 0);
    }

    #[test]
    fn thin_walls_block_however_long_the_step() {
        let maze = Maze {
            doc: None,
            width: 4,
            height: 4,
            layout: Layout::Walls {
                segments: vec![SpecSegment {
                    from: spec::Point { x: 2.0, y: 0.0 },
                    to: spec::Point { x: 2.0, y: 4.0 },
                }],
            },
            starts: vec![],
            goals: vec![],
            generator: None,
            objects: Vec::new(),
            passenger: None,
        };
        for thickness in [0.0, 0.01] {
            let world = MazeWorld::new(&maze, thickness);
            assert!(
                world.blocked(Point::new(0.5, 1.0), Point::new(3.5, 1.0)),
                "a long step across"
            );
            assert!(
                world.blocked(Point::new(1.999, 1.0), Point::new(2.001, 1.0)),
                "a tiny step across"
            );
            assert!(!world.blocked(Point::new(0.5, 1.0), Point::new(1.5, 3.0)));
            // Grid: tile (1, 0) cannot step RIGHT into (2, 0).
            assert_eq!(world.moves(1) & (1 << 3), 0);
            assert_ne!(world.moves(1) & (1 << 2), 0);
        }
    }

    #[test]
    fn frames_follow_the_reference_conventions() {
        // RGL: tile (col j, row i) centre is x = j + .5 - W/2, y = -(i + .5 - H/2).
        let (w, h) = (41.0, 41.0);
        let centre = Point::new(3.0 + 0.5, 2.0 + 0.5);
        let p = Frame::Centered.to_frame(centre, w, h);
        assert_eq!((p.x, p.y), (3.5 - 20.5, -(2.5 - 20.5)));
        assert_eq!(Frame::Centered.from_frame(p, w, h), centre);
        // SoRB: (row, col).
        let q = Frame::RowCol.to_frame(centre, w, h);
        assert_eq!((q.x, q.y), (2.5, 3.5));
        // Up in the centred frame is row - 1 on the map.
        assert_eq!(
            Frame::Centered.vector_to_map(Vector::new(0.0, 1.0)),
            Vector::new(0.0, -1.0)
        );
    }
}
