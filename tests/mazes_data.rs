//! Every maze of `std::mazes` matches the data file it was converted from,
//! cell by cell, and the RGL mazes land where the authors' code puts them.
//!
//! The data files are copies of the project's shared maze data, kept in
//! `tests/data/mazes/` with their provenance README so a fresh clone runs
//! this test.

use std::collections::BTreeMap;
use std::sync::Arc;

use rand::SeedableRng;
use reach::check::{check_source, MemoryLoader};
use reach::env::{GoalEnv, GridMaze, Rng, TileRule};
use reach::spec::{Layout, Maze};
use reach::world::{Frame, MazeWorld, Point};
use serde_json::Value;

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/mazes");

/// Where a stdlib maze comes from.
enum Source {
    /// A `#` `.` `S` `G` grid file; `true` for the RGL maps (centred frame).
    Grid(&'static str, bool),
    /// A map of `sorb_sgm_walls.json` (0 free, 1 wall).
    Sorb(&'static str),
    /// A map of `d4rl_antmaze_maps.json` (`R` is the start).
    D4rl(&'static str),
}

use Source::{D4rl, Grid, Sorb};

const SOURCES: &[(&str, Source)] = &[
    ("four_rooms", Grid("rgl_four_rooms_41x41.txt", true)),
    ("medium", Grid("rgl_medium_maze_41x41.txt", true)),
    ("hard", Grid("rgl_hard_maze_57x57.txt", true)),
    ("mixed", Grid("rgl_join_rooms_medium_57x57.txt", true)),
    ("four_rooms_sorb", Grid("rgl_four_rooms_sorb_55x55.txt", false)),
    ("thinned_four_rooms", Grid("sgm_thinned_fourrooms_x5_55x55.txt", false)),
    ("sorb_small", Sorb("Small")),
    ("sorb_cross", Sorb("Cross")),
    ("sorb_four_rooms", Sorb("FourRooms")),
    ("sorb_spiral5x5", Sorb("Spiral5x5")),
    ("sorb_spiral7x7", Sorb("Spiral7x7")),
    ("sorb_spiral9x9", Sorb("Spiral9x9")),
    ("sorb_spiral11x11", Sorb("Spiral11x11")),
    ("sorb_maze3x3", Sorb("Maze3x3")),
    ("sorb_maze6x6", Sorb("Maze6x6")),
    ("sorb_maze11x11", Sorb("Maze11x11")),
    ("sorb_tunnel", Sorb("Tunnel")),
    ("sorb_u", Sorb("U")),
    ("sorb_tree", Sorb("Tree")),
    ("sorb_u_multi", Sorb("UMulti")),
    ("sorb_fly_trap_small", Sorb("FlyTrapSmall")),
    ("sorb_fly_trap_big", Sorb("FlyTrapBig")),
    ("sorb_galton", Sorb("Galton")),
    ("u_maze", D4rl("U_MAZE")),
];

fn stdlib_mazes() -> BTreeMap<String, Maze> {
    let (file, text) = reach::stdlib::module("std::mazes").expect("std::mazes exists");
    let checked = check_source(file, text, &MemoryLoader::new());
    let spec = checked.spec.expect("std::mazes checks");
    spec.mazes
}

fn read(name: &str) -> String {
    let path = format!("{DATA}/{name}");
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("cannot read {path}: {e}"))
}

fn json(name: &str) -> Value {
    serde_json::from_str(&read(name)).unwrap_or_else(|e| panic!("{name} is not JSON: {e}"))
}

/// The data grid as rows of `#` `.` `S` `G`.
fn data_grid(source: &Source) -> Vec<String> {
    match source {
        Grid(file, _) => read(file).lines().map(str::to_string).collect(),
        Sorb(name) => {
            let doc = json("sorb_sgm_walls.json");
            let rows = doc["maps"][name]
                .as_array()
                .unwrap_or_else(|| panic!("no SoRB map {name}"));
            rows.iter()
                .map(|row| {
                    let cells = row.as_array().expect("a row is a list");
                    cells
                        .iter()
                        .map(|c| match c.as_i64() {
                            Some(0) => '.',
                            Some(1) => '#',
                            other => panic!("SoRB map {name}: cell {other:?}"),
                        })
                        .collect()
                })
                .collect()
        }
        D4rl(name) => {
            let doc = json("d4rl_antmaze_maps.json");
            let rows = doc["maps"][name]
                .as_array()
                .unwrap_or_else(|| panic!("no D4RL map {name}"));
            rows.iter()
                .map(|row| row.as_str().expect("a row is a string").replace('R', "S"))
                .collect()
        }
    }
}

/// The stdlib maze drawn back as rows of `#` `.` `S` `G`.
fn maze_grid(name: &str, maze: &Maze) -> Vec<String> {
    let Layout::Blocks { rows } = &maze.layout else {
        panic!("{name} is not a block map");
    };
    let mut grid: Vec<Vec<char>> = rows.iter().map(|r| r.chars().collect()).collect();
    for (list, glyph) in [(&maze.starts, 'S'), (&maze.goals, 'G')] {
        for p in list {
            let cell = &mut grid[p.row as usize][p.col as usize];
            assert_eq!(
                *cell, '.',
                "{name}: {glyph} at ({}, {}) is not a free tile",
                p.col, p.row
            );
            *cell = glyph;
        }
    }
    grid.into_iter().map(|r| r.into_iter().collect()).collect()
}

/// `(col, row)` of every `glyph`, in reading order.
fn tiles(grid: &[String], glyph: char) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    for (r, row) in grid.iter().enumerate() {
        for (c, g) in row.chars().enumerate() {
            if g == glyph {
                out.push((c as u32, r as u32));
            }
        }
    }
    out
}

#[test]
fn every_stdlib_maze_has_a_data_source() {
    let mazes = stdlib_mazes();
    let stdlib: Vec<&str> = mazes.keys().map(String::as_str).collect();
    let mut listed: Vec<&str> = SOURCES.iter().map(|(n, _)| *n).collect();
    listed.sort_unstable();
    assert_eq!(stdlib, listed, "add the new maze's data file to SOURCES");
}

#[test]
fn every_stdlib_maze_matches_its_data_file_cell_by_cell() {
    let mazes = stdlib_mazes();
    for (name, source) in SOURCES {
        let maze = &mazes[*name];
        let data = data_grid(source);
        let height = data.len();
        let width = data.first().map(|r| r.chars().count()).unwrap_or(0);
        assert!(
            data.iter().all(|r| r.chars().count() == width),
            "{name}: ragged data rows"
        );
        assert_eq!(
            (maze.width as usize, maze.height as usize),
            (width, height),
            "{name}: size (cols, rows)"
        );
        let ours = maze_grid(name, maze);
        for (r, (a, b)) in ours.iter().zip(&data).enumerate() {
            for (c, (x, y)) in a.chars().zip(b.chars()).enumerate() {
                assert_eq!(
                    x, y,
                    "{name}: tile (col {c}, row {r}) is `{x}` in the stdlib, `{y}` in the data"
                );
            }
        }
        // Starts and goals in reading order, as the spec lists them.
        let spec_tiles =
            |list: &[reach::spec::Tile]| -> Vec<(u32, u32)> { list.iter().map(|t| (t.col, t.row)).collect() };
        assert_eq!(spec_tiles(&maze.starts), tiles(&data, 'S'), "{name}: start tiles");
        assert_eq!(spec_tiles(&maze.goals), tiles(&data, 'G'), "{name}: goal tiles");
    }
}

#[test]
fn rgl_start_tiles_sit_where_the_authors_code_puts_them() {
    let mazes = stdlib_mazes();
    let mut checked = 0;
    for (name, source) in SOURCES {
        let Grid(_, true) = source else { continue };
        let maze = &mazes[*name];
        let data = data_grid(source);
        let (w, h) = (data[0].len() as f64, data.len() as f64);
        let starts = tiles(&data, 'S');
        assert_eq!(starts.len(), 1, "{name}: one S tile");
        let (j, i) = (f64::from(starts[0].0), f64::from(starts[0].1));
        // hbrl: the centre of tile (row i, col j) is x = j + .5 - W/2, y = -(i + .5 - H/2).
        let expected = Point::new(j + 0.5 - w / 2.0, -(i + 0.5 - h / 2.0));

        let world = Arc::new(MazeWorld::new(maze, 0.0));
        assert_eq!(world.starts, starts, "{name}: the world's start tile");
        let (c, r) = world.starts[0];
        let centre = Point::new(f64::from(c) + 0.5, f64::from(r) + 0.5);
        assert_eq!(
            Frame::Centered.to_frame(centre, w, h),
            expected,
            "{name}: S in the centred frame"
        );
        assert_eq!(Frame::Centered.from_frame(expected, w, h), centre, "{name}: and back");

        // The grid env observes the same point after a reset on S.
        let rule = TileRule::OneOf(world.starts.clone());
        let mut env = GridMaze::new(world.clone(), Frame::Centered, rule.clone(), rule, 100);
        env.reset(&mut Rng::seed_from_u64(0));
        let mut obs = vec![0.0; env.observation_dim()];
        env.observe(&mut obs);
        assert_eq!((obs[0], obs[1]), (expected.x, expected.y), "{name}: observed start");
        checked += 1;
    }
    assert_eq!(checked, 4, "four_rooms, medium, hard, mixed");
}
