//! 10^7 random point-maze steps per dynamics, on the RGL `hard` maze and on
//! a thin-wall maze whose walls are 0.01 thick, with action noise σ = 1: the
//! point is never inside a wall and never crosses one.
//!
//! The walls are checked against tables built here from the maze text, not
//! through the world model under test. Set `REACH_WALL_STEPS` to change the
//! number of steps per (maze, dynamics) pair.

use std::sync::Arc;

use rand::{Rng as _, SeedableRng};
use reach::check::{check_source, MemoryLoader};
use reach::env::{Dynamics, Noise, PointMaze, PointRule, PointSettings, Rng};
use reach::spec::{Layout, Maze};
use reach::world::{Frame, MazeWorld};

fn steps() -> u64 {
    std::env::var("REACH_WALL_STEPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10_000_000)
}

fn stdlib_maze(name: &str) -> Maze {
    let text = format!("use std::mazes::{{{name}}}\nenv e = point_maze({name})\n");
    let checked = check_source("walls.reach", &text, &MemoryLoader::new());
    let spec = checked.spec.expect("the stdlib maze checks");
    spec.mazes.into_values().next().expect("one maze")
}

/// A 12 x 12 thin-wall maze: a spiral of walls with gaps.
const THIN: &str = r#"
maze spiral {
  thin: """
    +--+--+--+--+--+--+--+--+--+--+--+--+
    |                                   |
    +  +--+--+--+--+--+--+--+--+--+--+  +
    |  |                             |  |
    +  +  +--+--+--+--+--+--+--+--+  +  +
    |  |  |                       |  |  |
    +  +  +  +--+--+--+--+--+--+  +  +  +
    |  |  |  |                 |  |  |  |
    +  +  +  +  +--+--+--+--+  +  +  +  +
    |  |  |  |  |           |  |  |  |  |
    +  +  +  +  +  +--+--+  +  +  +  +  +
    |  |  |  |  |  |     |  |  |  |  |  |
    +  +  +  +  +  +  +  +  +  +  +  +  +
    |  |  |  |  |     |  |  |  |  |  |  |
    +  +  +  +  +--+--+  +  +  +  +  +  +
    |  |  |  |           |  |  |  |  |  |
    +  +  +  +--+--+--+--+  +  +  +  +  +
    |  |  |                 |  |  |  |  |
    +  +  +--+--+--+--+--+--+  +  +  +  +
    |  |                       |  |  |  |
    +  +--+--+--+--+--+--+--+--+  +  +  +
    |                             |     |
    +--+--+--+--+--+--+--+--+--+--+--+--+
  """
}
env e = point_maze(spiral)
"#;

fn thin_maze() -> Maze {
    let checked = check_source("thin.reach", THIN, &MemoryLoader::new());
    let spec = checked.spec.expect("the thin maze checks");
    spec.mazes.into_values().next().expect("one maze")
}

/// Independent wall tables: wall tiles, and unit walls on tile edges.
struct Walls {
    w: i64,
    h: i64,
    tiles: Vec<bool>,
    /// `vertical[r][k]`: a wall on x = k for y in r..r+1.
    vertical: Vec<Vec<bool>>,
    /// `horizontal[k][c]`: a wall on y = k for x in c..c+1.
    horizontal: Vec<Vec<bool>>,
}

impl Walls {
    fn new(maze: &Maze) -> Walls {
        let (w, h) = (maze.width as i64, maze.height as i64);
        let mut walls = Walls {
            w,
            h,
            tiles: vec![false; (w * h) as usize],
            vertical: vec![vec![false; w as usize + 1]; h as usize],
            horizontal: vec![vec![false; w as usize]; h as usize + 1],
        };
        match &maze.layout {
            Layout::Blocks { rows } => {
                for (r, row) in rows.iter().enumerate() {
                    for (c, b) in row.bytes().enumerate() {
                        walls.tiles[r * w as usize + c] = b == b'#';
                    }
                }
            }
            Layout::Walls { segments } => {
                for s in segments {
                    let (x0, x1) = (s.from.x.min(s.to.x) as i64, s.from.x.max(s.to.x) as i64);
                    let (y0, y1) = (s.from.y.min(s.to.y) as i64, s.from.y.max(s.to.y) as i64);
                    if x0 == x1 {
                        for r in y0..y1 {
                            walls.vertical[r as usize][x0 as usize] = true;
                        }
                    } else {
                        for c in x0..x1 {
                            walls.horizontal[y0 as usize][c as usize] = true;
                        }
                    }
                }
            }
        }
        walls
    }

    fn tile_wall(&self, c: i64, r: i64) -> bool {
        c < 0 || r < 0 || c >= self.w || r >= self.h || self.tiles[(r * self.w + c) as usize]
    }

    /// Whether a unit move between 4-neighbouring tiles crosses a wall.
    fn edge_blocked(&self, (c, r): (i64, i64), (nc, nr): (i64, i64)) -> bool {
        if self.tile_wall(nc, nr) {
            return true;
        }
        if nc != c {
            self.vertical[r as usize][c.max(nc) as usize]
        } else {
            self.horizontal[r.max(nr) as usize][c as usize]
        }
    }

    /// Whether `p` lies inside a wall of half-thickness `half` (thin walls)
    /// or in a wall tile (block maps).
    fn inside(&self, x: f64, y: f64, half: f64) -> bool {
        if x < 0.0 || y < 0.0 || x > self.w as f64 || y > self.h as f64 {
            return true;
        }
        let (c, r) = ((x.floor() as i64).min(self.w - 1), (y.floor() as i64).min(self.h - 1));
        if self.tile_wall(c, r) {
            return true;
        }
        let near = |v: f64| (v - v.round()).abs() < half;
        let (kx, ky) = (x.round() as i64, y.round() as i64);
        if near(x) && (0..=self.w).contains(&kx) {
            let row = (y.floor() as i64).clamp(0, self.h - 1);
            if self.vertical[row as usize][kx as usize] {
                return true;
            }
        }
        if near(y) && (0..=self.h).contains(&ky) {
            let col = (x.floor() as i64).clamp(0, self.w - 1);
            if self.horizontal[ky as usize][col as usize] {
                return true;
            }
        }
        false
    }

    /// Whether tile `b` can be reached from tile `a` (at most one apart per
    /// axis) without crossing a wall.
    fn reachable(&self, a: (i64, i64), b: (i64, i64)) -> bool {
        let (dc, dr) = (b.0 - a.0, b.1 - a.1);
        match (dc.abs(), dr.abs()) {
            (0, 0) => true,
            (1, 0) | (0, 1) => !self.edge_blocked(a, b),
            (1, 1) => {
                let via_x = (a.0 + dc, a.1);
                let via_y = (a.0, a.1 + dr);
                (!self.edge_blocked(a, via_x) && !self.edge_blocked(via_x, b))
                    || (!self.edge_blocked(a, via_y) && !self.edge_blocked(via_y, b))
            }
            _ => false,
        }
    }
}

fn run(maze: &Maze, thickness: f64, dynamics: Dynamics, seed: u64) {
    let world = Arc::new(MazeWorld::new(maze, thickness));
    let walls = Walls::new(maze);
    let mut env = PointMaze::new(
        world,
        PointSettings {
            frame: Frame::Centered,
            noise: Noise::Scalar(1.0),
            dynamics,
            substeps: 10,
            dt: 0.1,
            start: PointRule::UniformFree,
            goals: PointRule::UniformFree,
            goal_threshold: 0.7,
            max_steps: 500,
        },
    );
    let mut rng = Rng::seed_from_u64(seed);
    let half = thickness / 2.0;
    let tile = |x: f64, y: f64| (x.floor() as i64, y.floor() as i64);
    use reach::env::GoalEnv;
    env.reset(&mut rng);
    let mut p = env.position();
    assert!(!walls.inside(p.x, p.y, half), "reset into a wall at {p:?}");
    for step in 0..steps() {
        let a = [rng.random_range(-1.0..=1.0), rng.random_range(-1.0..=1.0)];
        let out = env.step_action(a, &mut rng);
        let q = env.position();
        assert!(
            !walls.inside(q.x, q.y, half),
            "step {step}: inside a wall at {q:?} (from {p:?})"
        );
        assert!(
            walls.reachable(tile(p.x, p.y), tile(q.x, q.y)),
            "step {step}: crossed a wall from {p:?} to {q:?}"
        );
        p = q;
        if out.truncated {
            env.reset(&mut rng);
            p = env.position();
        }
    }
}

#[test]
fn point_never_enters_or_crosses_walls_in_hard_reject() {
    run(&stdlib_maze("hard"), 0.0, Dynamics::Reject, 1);
}

#[test]
fn point_never_enters_or_crosses_walls_in_hard_slide() {
    run(&stdlib_maze("hard"), 0.0, Dynamics::Slide, 2);
}

#[test]
fn point_never_enters_or_crosses_thin_walls_reject() {
    run(&thin_maze(), 0.01, Dynamics::Reject, 3);
}

#[test]
fn point_never_enters_or_crosses_thin_walls_slide() {
    run(&thin_maze(), 0.01, Dynamics::Slide, 4);
}

#[test]
fn zero_thickness_thin_walls_are_never_crossed_either() {
    run(&thin_maze(), 0.0, Dynamics::Reject, 5);
}
