//! Lowering mazes: block and thin-wall maps, `size` + `wall`, and generated
//! mazes (`maze NAME = GENERATOR(size: N, seed: K)`).

use crate::check::items::Fields;
use crate::check::maps::{self, MapOut};
use crate::check::Checker;
use crate::diag::Diagnostic;
use crate::signature::Family;
use crate::span::Span;
use crate::spec::{self, Point, Segment, Tile};
use crate::syntax::ast::{Call, Def, Entry, EntryKind, Expr, ExprKind};

impl Checker<'_> {
    pub(in crate::check) fn maze(&mut self, m: usize, def: &Def, doc: Option<String>) -> Option<spec::Maze> {
        let name = def.name.name.clone();
        let generated = def.init.is_some();
        let fields = if let Some(call) = &def.init {
            // A drawn layout besides the generator's: the second layout.
            let drawn = def.body.iter().find_map(|e| match &e.kind {
                EntryKind::Field { key, .. } if ["map", "thin", "size"].contains(&key.name.as_str()) => Some(key.span),
                EntryKind::Wall { .. } => Some(e.span),
                _ => None,
            });
            if let Some(at) = drawn {
                self.report(
                    Diagnostic::error("E0309", format!("maze `{name}` has more than one layout"))
                        .at(at, "second layout")
                        .also(call.span, "generated here")
                        .help("a generated maze takes its layout from the generator; its body holds only `start:` and `goal:`, in place of the generator's tiles"),
                );
                return None;
            }
            self.fields(
                def,
                &["start", "goal"],
                &[],
                "a generated maze takes its layout from the generator, and optionally `start:` and `goal:` in place of the generator's",
            )
        } else {
            self.fields_of(def)
        };
        let layouts: Vec<&str> = ["map", "thin", "size"]
            .into_iter()
            .filter(|k| fields.get(k).is_some())
            .collect();
        if layouts.len() > 1 {
            let spans: Vec<Span> = layouts.iter().filter_map(|k| fields.key_span(k)).collect();
            let mut d = Diagnostic::error("E0309", format!("maze `{name}` has more than one layout"))
                .at(spans[1], "second layout");
            d = d.also(spans[0], "first layout");
            self.report(d.help("a maze is drawn with exactly one of `map:` (block walls), `thin:` (thin walls) or `size:` plus `wall` lines"));
            return None;
        }
        let walls: Vec<&Entry> = def
            .body
            .iter()
            .filter(|e| matches!(e.kind, EntryKind::Wall { .. }))
            .collect();
        let mut out: Vec<Diagnostic> = Vec::new();
        let file = self.modules[m].file;
        let mut generator = None;
        let lowered: Option<MapOut> = match (&def.init, layouts.first().copied()) {
            (Some(call), _) => {
                let made = self.generate_maze(m, &name, call);
                generator = made.as_ref().map(|(g, _)| g.clone());
                made.map(|(_, map)| map)
            }
            (None, None) => {
                self.report(
                    Diagnostic::error("E0216", format!("maze `{name}` has no layout"))
                        .at(def.name.span, "nothing to draw")
                        .help("give `map: \"\"\"…\"\"\"` (block walls), `thin: \"\"\"…\"\"\"` (thin walls), `size: (w, h)` with `wall` lines, or generate one (`maze m = backtracker(size: 21, seed: 0)`)"),
                );
                return None;
            }
            (None, Some(key @ ("map" | "thin"))) => {
                let e = fields.get(key).cloned()?;
                if let Some(first) = walls.first() {
                    self.report(
                        Diagnostic::error("E0217", "`wall` statements need a `size:` maze")
                            .at(first.span, "a wall line in a drawn map")
                            .help("draw the wall in the map, or use `size: (w, h)` and only `wall` lines"),
                    );
                }
                let ExprKind::Text(block) = &e.kind else {
                    self.mismatch(&e, "a map in triple quotes `\"\"\"…\"\"\"`");
                    return None;
                };
                if key == "map" {
                    maps::block_map(&name, file, block, e.span, &mut out)
                } else {
                    maps::thin_map(&name, file, block, e.span, &mut out)
                }
            }
            (None, Some(_)) => self.size_maze(m, &name, &fields, &walls),
        };
        for d in out {
            self.report(d);
        }
        let map = lowered?;
        let tiles = u64::from(map.width) * u64::from(map.height);
        if tiles > spec::MAX_MAZE_TILES {
            self.report(
                Diagnostic::error(
                    "E0204",
                    format!(
                        "maze `{name}` has {tiles} tiles; at most {} are allowed",
                        spec::MAX_MAZE_TILES
                    ),
                )
                .at(def.name.span, format!("{} x {} tiles", map.width, map.height)),
            );
            return None;
        }
        let mut starts: Vec<Tile> = map.starts.iter().map(|(t, _)| *t).collect();
        let mut goals: Vec<Tile> = map.goals.iter().map(|(t, _)| *t).collect();
        let mut ok = true;
        for (key, from_map, list) in [("start", &map.starts, &mut starts), ("goal", &map.goals, &mut goals)] {
            let Some(e) = fields.get(key).cloned() else {
                continue;
            };
            if generated {
                // `start:` / `goal:` replace the generator's tiles.
                list.clear();
            } else if let Some((_, glyph)) = from_map.first() {
                let glyph_name = if key == "start" { "S" } else { "G" };
                self.report(
                    Diagnostic::error(
                        "E0312",
                        format!("maze `{name}` has both `{glyph_name}` tiles and `{key}:`"),
                    )
                    .at(e.span, format!("`{key}:` given here"))
                    .also(*glyph, format!("`{glyph_name}` drawn here"))
                    .help("keep one of them"),
                );
                ok = false;
                continue;
            }
            let points = match &e.kind {
                ExprKind::List(items) => items.clone(),
                _ => vec![e.clone()],
            };
            for p in points {
                match self.tile(m, &name, &map, &p, key) {
                    Some(t) => list.push(t),
                    None => ok = false,
                }
            }
        }
        let (objects, passenger) = match self.maze_objects(m, &name, &map, &fields, &starts) {
            Some(o) => o,
            None => {
                ok = false;
                (Vec::new(), None)
            }
        };
        ok.then_some(spec::Maze {
            doc,
            width: map.width,
            height: map.height,
            layout: if map.rows.is_empty() {
                spec::Layout::Walls { segments: map.segments }
            } else {
                spec::Layout::Blocks { rows: map.rows }
            },
            starts,
            goals,
            generator,
            objects,
            passenger,
        })
    }

    /// `maze NAME = GENERATOR(size: N, seed: K)`: the generator's block map,
    /// its start and goal tiles (located at the call), and the checked call.
    fn generate_maze(&mut self, m: usize, name: &str, call: &Call) -> Option<(spec::Component, MapOut)> {
        let g = self.component_call(m, &call.callee, &call.args, call.span, Family::MazeGenerator)?;
        let registry = crate::registry::Registry::get();
        let d = registry.maze_generator(&g.name)?;
        match (d.generate)(spec::Params::new(name, &g)) {
            Ok(maze) => {
                let width = maze.rows.first().map_or(0, |r| r.len()) as u32;
                let height = maze.rows.len() as u32;
                let map = MapOut {
                    width,
                    height,
                    rows: maze.rows,
                    segments: Vec::new(),
                    starts: vec![(maze.start, call.span)],
                    goals: vec![(maze.goal, call.span)],
                    objects: Vec::new(),
                };
                Some((g, map))
            }
            Err(e) => {
                // The argument at fault: by name, else by position.
                let position = registry
                    .find(Family::MazeGenerator, &g.name)
                    .and_then(|s| s.params.iter().position(|p| p.name == e.param));
                let at = call
                    .args
                    .iter()
                    .find(|a| a.name.as_ref().is_some_and(|n| n.name == e.param))
                    .or_else(|| position.and_then(|i| call.args.get(i).filter(|a| a.name.is_none())))
                    .map_or(call.span, |a| a.span());
                self.report(
                    Diagnostic::error("E0313", format!("maze `{name}`: {}", e.message))
                        .at(at, format!("`{}` cannot be used by `{}`", e.param, g.name))
                        .help(e.help),
                );
                None
            }
        }
    }

    /// A `start:`/`goal:` tile `(col, row)`: inside the maze and not a wall.
    fn tile(&mut self, m: usize, name: &str, map: &MapOut, e: &Expr, what: &str) -> Option<Tile> {
        let (x, y) = self.point(m, e)?;
        if x.fract() != 0.0 || y.fract() != 0.0 {
            self.report(
                Diagnostic::error(
                    "E0203",
                    format!("a {what} tile needs whole coordinates, found ({x}, {y})"),
                )
                .at(e.span, "tiles are (column, row)"),
            );
            return None;
        }
        if x < 0.0 || y < 0.0 || x >= f64::from(map.width) || y >= f64::from(map.height) {
            self.report(
                Diagnostic::error(
                    "E0307",
                    format!(
                        "{what} ({x}, {y}) lies outside maze `{name}` ({} x {})",
                        map.width, map.height
                    ),
                )
                .at(e.span, "outside the maze")
                .help(format!(
                    "tiles are (column, row) from 0: columns 0..{}, rows 0..{}",
                    map.width, map.height
                )),
            );
            return None;
        }
        if let Some(row) = map.rows.get(y as usize) {
            if row.as_bytes().get(x as usize) == Some(&b'#') {
                self.report(
                    Diagnostic::error("E0308", format!("{what} ({x}, {y}) is a wall tile of maze `{name}`"))
                        .at(e.span, "on a wall")
                        .help("pick a free `.` tile"),
                );
                return None;
            }
        }
        Some(Tile {
            col: x as u32,
            row: y as u32,
        })
    }

    fn size_maze(&mut self, m: usize, name: &str, fields: &Fields, walls: &[&Entry]) -> Option<MapOut> {
        let e = fields.get("size")?.clone();
        if !matches!(e.kind, ExprKind::Tuple(_) | ExprKind::Name(_)) {
            self.mismatch(&e, "a size `(width, height)`");
            return None;
        }
        let (w, h) = self.point(m, &e)?;
        if w.fract() != 0.0 || h.fract() != 0.0 || w < 1.0 || h < 1.0 || w > 10_000.0 || h > 10_000.0 {
            self.report(
                Diagnostic::error(
                    "E0204",
                    format!("maze size ({w}, {h}) must be whole numbers of tiles between 1 and 10000"),
                )
                .at(e.span, "not a maze size"),
            );
            return None;
        }
        let mut segments = Vec::new();
        let mut ok = true;
        for wall in walls {
            let EntryKind::Wall { from, to } = &wall.kind else {
                continue;
            };
            let a = self.point(m, from);
            let b = self.point(m, to);
            let (Some(a), Some(b)) = (a, b) else {
                ok = false;
                continue;
            };
            for (p, expr) in [(a, from), (b, to)] {
                if p.0 < 0.0 || p.1 < 0.0 || p.0 > w || p.1 > h {
                    self.report(
                        Diagnostic::error(
                            "E0307",
                            format!("wall end ({}, {}) lies outside maze `{name}` ({w} x {h})", p.0, p.1),
                        )
                        .at(expr.span, "outside the maze")
                        .help(format!("wall ends lie in 0..={w} x 0..={h}")),
                    );
                    ok = false;
                }
            }
            if a == b {
                self.report(
                    Diagnostic::error("E0311", "this wall has no length").at(wall.span, "both ends are the same point"),
                );
                ok = false;
            }
            segments.push(Segment {
                from: Point { x: a.0, y: a.1 },
                to: Point { x: b.0, y: b.1 },
            });
        }
        ok.then_some(MapOut {
            width: w as u32,
            height: h as u32,
            rows: Vec::new(),
            segments,
            starts: Vec::new(),
            goals: Vec::new(),
            objects: Vec::new(),
        })
    }
}
