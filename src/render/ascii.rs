//! Mazes back to text, in the language's own map syntax: a block map prints
//! as `#` `.` `S` `G` rows, a thin-wall maze as `+--+` corner lines and `|`
//! cell lines. Pasted into `map: """…"""` or `thin: """…"""`, the text checks
//! back to the same maze.

use crate::spec::{Colour, DoorState, Layout, Maze, ObjectKind, Segment, Tile};

/// The block-map glyph of the objects on one tile (a box on a target is `*`),
/// and whether the glyph says all of it (default colours, no depot).
fn object_glyph(kinds: &[&ObjectKind]) -> Option<(char, bool)> {
    let boxed = kinds.iter().any(|k| matches!(k, ObjectKind::Box));
    let target = kinds.iter().any(|k| matches!(k, ObjectKind::Target));
    if boxed && target {
        return Some(('*', kinds.len() == 2));
    }
    let k = kinds.iter().find(|k| !k.is_floor_mark()).or(kinds.first())?;
    let whole = kinds.len() == 1;
    Some(match k {
        ObjectKind::Key { colour } => ('K', whole && *colour == Colour::Yellow),
        ObjectKind::Door { colour, state } => (
            match state {
                DoorState::Locked => 'D',
                DoorState::Closed => 'd',
                DoorState::Open => '_',
            },
            whole && *colour == Colour::Yellow,
        ),
        ObjectKind::Ball { colour } => ('O', whole && *colour == Colour::Blue),
        ObjectKind::Box => ('$', whole),
        ObjectKind::Target => ('T', whole),
        ObjectKind::Lava => ('L', whole),
        ObjectKind::Depot { .. } => ('.', false),
    })
}

/// A maze as text, and what the text could not show.
#[derive(Clone, Debug, PartialEq)]
pub struct Ascii {
    /// One line per map line, each ending in a newline.
    pub text: String,
    /// Walls off the tile grid, start and goal on one block tile, and the
    /// like: one sentence each, for a warning.
    pub notes: Vec<String>,
}

/// Print `maze` in map syntax.
pub fn ascii(maze: &Maze) -> Ascii {
    let (w, h) = (maze.width as usize, maze.height as usize);
    let mut notes = Vec::new();
    let mut starts = vec![false; w * h];
    let mut goals = vec![false; w * h];
    for (list, marks, what) in [(&maze.starts, &mut starts, "start"), (&maze.goals, &mut goals, "goal")] {
        for p in list {
            match tile(p, w, h) {
                Some((c, r)) => marks[r * w + c] = true,
                None => notes.push(format!("the {what} ({}, {}) is not a tile of the map", p.col, p.row)),
            }
        }
    }
    let mut objects: Vec<Vec<&ObjectKind>> = vec![Vec::new(); w * h];
    for o in &maze.objects {
        match tile(&o.at, w, h) {
            Some((c, r)) => objects[r * w + c].push(&o.kind),
            None => notes.push(format!(
                "the {} ({}, {}) is not a tile of the map",
                o.kind.word(),
                o.at.col,
                o.at.row
            )),
        }
    }
    let text = match &maze.layout {
        Layout::Blocks { rows } => {
            let mut text = String::with_capacity((w + 1) * h);
            for r in 0..h {
                let row = rows.get(r).map(|s| s.as_bytes()).unwrap_or(&[]);
                for c in 0..w {
                    let i = r * w + c;
                    let glyph = match (starts[i], goals[i]) {
                        (true, true) => {
                            notes.push(format!(
                                "tile ({c}, {r}) is both a start and a goal; a block map shows it as `S`"
                            ));
                            'S'
                        }
                        (true, false) => 'S',
                        (false, true) => 'G',
                        (false, false) if row.get(c) == Some(&b'#') => '#',
                        (false, false) => match object_glyph(&objects[i]) {
                            Some((glyph, whole)) => {
                                if !whole {
                                    notes.push(format!(
                                        "tile ({c}, {r}) holds {}; a block map shows `{glyph}`, keep the `objects:` entries",
                                        objects[i].iter().map(|k| describe(k)).collect::<Vec<_>>().join(" and ")
                                    ));
                                }
                                glyph
                            }
                            None => '.',
                        },
                    };
                    text.push(glyph);
                }
                text.push('\n');
            }
            text
        }
        Layout::Walls { segments } => {
            if !maze.objects.is_empty() {
                let n = maze.objects.len();
                notes.push(format!(
                    "a thin-wall map shows no objects: its {n} object{} are not shown, keep the `objects:` entries",
                    if n == 1 { "" } else { "s" }
                ));
            }
            thin(w, h, segments, &starts, &goals, &mut notes)
        }
    };
    Ascii { text, notes }
}

/// An object as a note names it: `a red key`, `depot "R"`.
fn describe(k: &ObjectKind) -> String {
    match k {
        ObjectKind::Key { colour } => format!("a {} key", colour.name()),
        ObjectKind::Ball { colour } => format!("a {} ball", colour.name()),
        ObjectKind::Door { colour, state } => format!("a {} {} door", state.name(), colour.name()),
        ObjectKind::Depot { name } => format!("depot {name:?}"),
        other => format!("a {}", other.word()),
    }
}

/// The tile `(col, row)` a point names, when it is a whole tile of the map.
fn tile(t: &Tile, w: usize, h: usize) -> Option<(usize, usize)> {
    let (c, r) = (t.col as usize, t.row as usize);
    (c < w && r < h).then_some((c, r))
}

fn thin(w: usize, h: usize, segments: &[Segment], starts: &[bool], goals: &[bool], notes: &mut Vec<String>) -> String {
    // horizontal[y * w + k]: the edge from (k, y) to (k + 1, y), y in 0..=h.
    // vertical[r * (w + 1) + x]: the edge from (x, r) to (x, r + 1), x in 0..=w.
    let mut horizontal = vec![false; w * (h + 1)];
    let mut vertical = vec![false; (w + 1) * h];
    let grid = |v: f64, n: usize| v.is_finite() && v.fract() == 0.0 && v >= 0.0 && v <= n as f64;
    for s in segments {
        let (a, b) = (s.from, s.to);
        let on_grid = grid(a.x, w) && grid(b.x, w) && grid(a.y, h) && grid(b.y, h);
        if on_grid && a.y == b.y && a.x != b.x {
            let y = a.y as usize;
            for k in a.x.min(b.x) as usize..a.x.max(b.x) as usize {
                horizontal[y * w + k] = true;
            }
        } else if on_grid && a.x == b.x && a.y != b.y {
            let x = a.x as usize;
            for r in a.y.min(b.y) as usize..a.y.max(b.y) as usize {
                vertical[r * (w + 1) + x] = true;
            }
        } else {
            notes.push(format!(
                "the wall ({}, {}) -> ({}, {}) does not run along tile edges and is left out",
                a.x, a.y, b.x, b.y
            ));
        }
    }
    let mut text = String::with_capacity((3 * w + 2) * (2 * h + 1));
    for y in 0..=h {
        let mut line = String::with_capacity(3 * w + 1);
        line.push('+');
        for k in 0..w {
            line.push_str(if horizontal[y * w + k] { "--+" } else { "  +" });
        }
        text.push_str(&line);
        text.push('\n');
        if y == h {
            break;
        }
        line.clear();
        for x in 0..=w {
            line.push(if vertical[y * (w + 1) + x] { '|' } else { ' ' });
            if x < w {
                let i = y * w + x;
                line.push_str(match (starts[i], goals[i]) {
                    (true, true) => "SG",
                    (true, false) => "S ",
                    (false, true) => "G ",
                    (false, false) => "  ",
                });
            }
        }
        text.push_str(line.trim_end());
        text.push('\n');
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64, y: f64) -> crate::spec::Point {
        crate::spec::Point { x, y }
    }

    #[test]
    fn block_maps_print_their_glyphs() {
        let maze = Maze {
            doc: None,
            width: 4,
            height: 2,
            layout: Layout::Blocks {
                rows: vec!["#..#".into(), "...".into()],
            },
            starts: vec![Tile { col: 1, row: 0 }],
            goals: vec![Tile { col: 2, row: 1 }, Tile { col: 9, row: 9 }],
            generator: None,
            objects: Vec::new(),
            passenger: None,
        };
        let out = ascii(&maze);
        assert_eq!(out.text, "#S.#\n..G.\n");
        assert_eq!(out.notes.len(), 1, "{:?}", out.notes);
    }

    #[test]
    fn objects_print_as_their_glyphs() {
        let rows = ["#####", "#...#", "#####"];
        let mut maze = Maze {
            doc: None,
            width: 5,
            height: 3,
            layout: Layout::Blocks {
                rows: rows.iter().map(|r| r.to_string()).collect(),
            },
            starts: vec![],
            goals: vec![],
            generator: None,
            objects: Vec::new(),
            passenger: None,
        };
        let at = |col| Tile { col, row: 1 };
        maze.objects = vec![
            crate::spec::Object {
                kind: ObjectKind::Key { colour: Colour::Yellow },
                at: at(1),
            },
            crate::spec::Object {
                kind: ObjectKind::Target,
                at: at(2),
            },
            crate::spec::Object {
                kind: ObjectKind::Box,
                at: at(2),
            },
            crate::spec::Object {
                kind: ObjectKind::Ball { colour: Colour::Red },
                at: at(3),
            },
        ];
        let a = ascii(&maze);
        assert_eq!(a.text, "#####\n#K*O#\n#####\n");
        assert_eq!(
            a.notes,
            vec!["tile (3, 1) holds a red ball; a block map shows `O`, keep the `objects:` entries"]
        );
    }

    #[test]
    fn thin_walls_print_as_corners_and_bars() {
        let seg = |a: (f64, f64), b: (f64, f64)| Segment {
            from: p(a.0, a.1),
            to: p(b.0, b.1),
        };
        let maze = Maze {
            doc: None,
            width: 2,
            height: 2,
            layout: Layout::Walls {
                segments: vec![
                    seg((0.0, 0.0), (2.0, 0.0)),
                    seg((2.0, 0.0), (2.0, 2.0)),
                    seg((1.0, 1.0), (2.0, 1.0)),
                    seg((0.5, 0.0), (1.5, 2.0)),
                ],
            },
            starts: vec![Tile { col: 0, row: 0 }],
            goals: vec![Tile { col: 0, row: 0 }, Tile { col: 1, row: 1 }],
            generator: None,
            objects: Vec::new(),
            passenger: None,
        };
        let out = ascii(&maze);
        assert_eq!(out.text, "+--+--+\n SG   |\n+  +--+\n    G |\n+  +  +\n");
        assert_eq!(out.notes.len(), 1, "the diagonal wall: {:?}", out.notes);
    }
}
