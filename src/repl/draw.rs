//! Marks over a maze's text map (the agent, its goal, a plan's waypoints,
//! a graph's nodes), and the conversions between an env's goal frame and
//! map coordinates they need.

use crate::spec::{self, Layout};
use crate::world::{Frame, Point};

/// A glyph on a tile.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Mark {
    pub col: u32,
    pub row: u32,
    pub glyph: char,
}

/// The maze's map text with `marks` drawn over it (later marks win).
pub(super) fn overlay(maze: &spec::Maze, marks: &[Mark]) -> String {
    let text = crate::render::ascii(maze).text;
    let mut lines: Vec<Vec<char>> = text.lines().map(|l| l.chars().collect()).collect();
    let thin = matches!(maze.layout, Layout::Walls { .. });
    for m in marks {
        if m.col >= maze.width || m.row >= maze.height {
            continue;
        }
        let (line, col) = if thin {
            (2 * m.row as usize + 1, 3 * m.col as usize + 1)
        } else {
            (m.row as usize, m.col as usize)
        };
        if let Some(l) = lines.get_mut(line) {
            if l.len() <= col {
                l.resize(col + 1, ' ');
            }
            l[col] = m.glyph;
        }
    }
    let mut out = String::with_capacity(text.len());
    for l in lines {
        out.extend(l);
        out.push('\n');
    }
    out
}

/// A goal-space point of an env in `frame` → map coordinates.
pub(super) fn to_map(frame: Frame, maze: &spec::Maze, goal: &[f64]) -> (f64, f64) {
    let p = Point::new(
        goal.first().copied().unwrap_or(0.0),
        goal.get(1).copied().unwrap_or(0.0),
    );
    let m = frame.from_frame(p, f64::from(maze.width), f64::from(maze.height));
    (m.x, m.y)
}

/// Map coordinates → the env's frame.
pub(super) fn to_frame(frame: Frame, maze: &spec::Maze, (x, y): (f64, f64)) -> [f64; 2] {
    let p = frame.to_frame(Point::new(x, y), f64::from(maze.width), f64::from(maze.height));
    [p.x, p.y]
}

/// The tile a map point lies in, if it is inside the maze.
pub(super) fn tile_of(maze: &spec::Maze, (x, y): (f64, f64)) -> Option<(u32, u32)> {
    let inside = x.is_finite() && y.is_finite() && x >= 0.0 && y >= 0.0;
    let (c, r) = (x.floor(), y.floor());
    (inside && c < f64::from(maze.width) && r < f64::from(maze.height)).then_some((c as u32, r as u32))
}

/// Whether tile (col, row) is a wall tile of a block maze.
pub(super) fn is_wall(maze: &spec::Maze, (col, row): (u32, u32)) -> bool {
    match &maze.layout {
        Layout::Blocks { rows } => rows
            .get(row as usize)
            .and_then(|r| r.as_bytes().get(col as usize))
            .is_none_or(|b| *b == b'#'),
        Layout::Walls { .. } => col >= maze.width || row >= maze.height,
    }
}

/// The glyph of waypoint `k`: 1–9, then a–z, then `+`.
pub(super) fn waypoint_glyph(k: usize) -> char {
    const GLYPHS: &[u8] = b"123456789abcdefghijklmnopqrstuvwxyz";
    GLYPHS.get(k).map_or('+', |&b| b as char)
}

/// `(2.5, 1.5)` as a tile when it is a tile centre, `(2.31, 1.07)` otherwise.
pub(super) fn position_text(maze: &spec::Maze, (x, y): (f64, f64)) -> String {
    let centre = (x - 0.5).fract().abs() < 1e-9 && (y - 0.5).fract().abs() < 1e-9;
    match tile_of(maze, (x, y)) {
        Some((c, r)) if centre => format!("({c}, {r})"),
        Some((c, r)) => format!("({x:.2}, {y:.2}) in tile ({c}, {r})"),
        None => format!("({x:.2}, {y:.2}) outside the maze"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::{Maze, Point as P, Segment, Tile};

    fn blocks() -> Maze {
        Maze {
            doc: None,
            width: 4,
            height: 3,
            layout: Layout::Blocks {
                rows: vec!["####".into(), "#..#".into(), "####".into()],
            },
            starts: vec![Tile { col: 1, row: 1 }],
            goals: Vec::new(),
            generator: None,
            objects: Vec::new(),
            passenger: None,
        }
    }

    #[test]
    fn marks_land_on_their_tiles_in_block_and_thin_maps() {
        let maze = blocks();
        let marks = [
            Mark {
                col: 2,
                row: 1,
                glyph: '*',
            },
            Mark {
                col: 1,
                row: 1,
                glyph: '@',
            },
            Mark {
                col: 9,
                row: 9,
                glyph: '!',
            },
        ];
        assert_eq!(overlay(&maze, &marks), "####\n#@*#\n####\n");
        let thin = Maze {
            doc: None,
            width: 2,
            height: 1,
            layout: Layout::Walls {
                segments: vec![Segment {
                    from: P { x: 1.0, y: 0.0 },
                    to: P { x: 1.0, y: 1.0 },
                }],
            },
            starts: Vec::new(),
            goals: Vec::new(),
            generator: None,
            objects: Vec::new(),
            passenger: None,
        };
        assert_eq!(
            overlay(
                &thin,
                &[Mark {
                    col: 1,
                    row: 0,
                    glyph: '@'
                }]
            ),
            "+  +  +\n   |@\n+  +  +\n"
        );
        assert!(is_wall(&maze, (0, 0)) && !is_wall(&maze, (1, 1)) && is_wall(&maze, (7, 7)));
    }

    #[test]
    fn frames_round_trip_through_map_coordinates() {
        let maze = blocks();
        for frame in [Frame::Centered, Frame::RowCol] {
            let g = to_frame(frame, &maze, (2.5, 1.5));
            assert_eq!(to_map(frame, &maze, &g), (2.5, 1.5));
        }
        assert_eq!(tile_of(&maze, (2.5, 1.5)), Some((2, 1)));
        assert_eq!(tile_of(&maze, (-0.5, 1.5)), None);
        assert_eq!(position_text(&maze, (2.5, 1.5)), "(2, 1)");
        assert_eq!(position_text(&maze, (2.25, 1.5)), "(2.25, 1.50) in tile (2, 1)");
        assert_eq!(
            (waypoint_glyph(0), waypoint_glyph(9), waypoint_glyph(99)),
            ('1', 'a', '+')
        );
    }
}
