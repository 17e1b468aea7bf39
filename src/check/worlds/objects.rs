//! A maze's objects (issue 18): the map's object glyphs and its `objects:`
//! entries, each on a free tile inside the maze, at most one movable object
//! and one floor mark a tile; doors in wall lines; every key with a door of
//! its colour and reachable from the start; no fewer targets than boxes;
//! a passenger between two depots of the maze.

use std::collections::{BTreeMap, BTreeSet, VecDeque};

use crate::check::items::Fields;
use crate::check::maps::MapOut;
use crate::check::Checker;
use crate::diag::Diagnostic;
use crate::span::Span;
use crate::spec::{Colour, DoorState, Object, ObjectKind, Passenger, Tile, Value};
use crate::syntax::ast::ExprKind;

/// The checked objects of a maze and its passenger.
pub(in crate::check) type MazeObjects = (Vec<Object>, Option<Passenger>);

impl Checker<'_> {
    pub(in crate::check) fn maze_objects(
        &mut self,
        m: usize,
        name: &str,
        map: &MapOut,
        fields: &Fields,
        starts: &[Tile],
    ) -> Option<MazeObjects> {
        let mut objects: Vec<(Object, Span)> = map.objects.clone();
        let mut ok = true;
        if let Some(e) = fields.get("objects").cloned() {
            let spans: Vec<Span> = match &e.kind {
                ExprKind::List(items) => items.iter().map(|x| x.span).collect(),
                _ => Vec::new(),
            };
            match self.value(m, &e, &crate::registry::items::objects_ty()) {
                Some(Value::List(values)) => {
                    for (value, span) in values.iter().zip(spans) {
                        match lower(value) {
                            Some(object) => match self.object_tile(name, map, &object, span) {
                                true => objects.push((object, span)),
                                false => ok = false,
                            },
                            None => ok = false,
                        }
                    }
                }
                _ => ok = false,
            }
        }
        ok &= self.overlaps(name, &objects);
        ok &= self.doors(name, map, &objects);
        ok &= self.keys(name, map, &objects, starts);
        ok &= self.boxes(name, &objects);
        let passenger = match fields.get("passenger").cloned() {
            Some(e) => {
                let p = self.passenger(m, name, &objects, &e);
                ok &= p.is_some();
                p
            }
            None => None,
        };
        ok &= self.depot_names(name, &objects);
        ok.then(|| (objects.into_iter().map(|(o, _)| o).collect(), passenger))
    }

    /// An entry's tile lies inside the maze, on a free tile.
    fn object_tile(&mut self, name: &str, map: &MapOut, object: &Object, span: Span) -> bool {
        let Tile { col, row } = object.at;
        if col == u32::MAX {
            self.report(
                Diagnostic::error(
                    "E0203",
                    format!("a {} tile needs whole, non-negative coordinates", object.kind.word()),
                )
                .at(span, "tiles are (column, row) from 0"),
            );
            return false;
        }
        if col >= map.width || row >= map.height {
            self.report(
                Diagnostic::error(
                    "E0307",
                    format!(
                        "{} ({col}, {row}) lies outside maze `{name}` ({} x {})",
                        object.kind.word(),
                        map.width,
                        map.height
                    ),
                )
                .at(span, "outside the maze")
                .help(format!(
                    "tiles are (column, row) from 0: columns 0..{}, rows 0..{}",
                    map.width, map.height
                )),
            );
            return false;
        }
        if wall(map, col as i64, row as i64) {
            self.report(
                Diagnostic::error(
                    "E0308",
                    format!("{} ({col}, {row}) is a wall tile of maze `{name}`", object.kind.word()),
                )
                .at(span, "on a wall")
                .help("objects stand on free `.` tiles; a door stands in a gap of a wall line"),
            );
            return false;
        }
        true
    }

    /// At most one movable or solid object and one floor mark a tile.
    fn overlaps(&mut self, name: &str, objects: &[(Object, Span)]) -> bool {
        let mut seen: BTreeMap<(Tile, bool), Span> = BTreeMap::new();
        let mut ok = true;
        for (o, span) in objects {
            let mark = o.kind.is_floor_mark();
            if let Some(first) = seen.get(&(o.at, mark)) {
                self.report(
                    Diagnostic::error(
                        "E0314",
                        format!(
                            "maze `{name}` has two {} on tile ({}, {})",
                            if mark { "floor marks" } else { "objects" },
                            o.at.col,
                            o.at.row
                        ),
                    )
                    .at(*span, format!("a second {} here", o.kind.word()))
                    .also(*first, "the first")
                    .help("a tile holds at most one key, door, ball, box or lava, and at most one target or depot under it"),
                );
                ok = false;
            } else {
                seen.insert((o.at, mark), *span);
            }
        }
        ok
    }

    /// Every door stands in a wall line: walls left and right, or above and below.
    fn doors(&mut self, name: &str, map: &MapOut, objects: &[(Object, Span)]) -> bool {
        let mut ok = true;
        for (o, span) in objects {
            if !matches!(o.kind, ObjectKind::Door { .. }) {
                continue;
            }
            let (c, r) = (i64::from(o.at.col), i64::from(o.at.row));
            let across = wall(map, c - 1, r) && wall(map, c + 1, r);
            let down = wall(map, c, r - 1) && wall(map, c, r + 1);
            if map.rows.is_empty() || !(across || down) {
                self.report(
                    Diagnostic::error(
                        "E0315",
                        format!("the door at ({c}, {r}) of maze `{name}` is not in a wall line"),
                    )
                    .at(*span, "a door needs wall tiles on both sides")
                    .help(if map.rows.is_empty() {
                        "doors stand in the wall tiles of a block map (`map:`); this maze has thin walls".to_string()
                    } else {
                        "put the door between two `#` tiles, left and right or above and below".to_string()
                    }),
                );
                ok = false;
            }
        }
        ok
    }

    /// Every key has a door of its colour, and can be reached from the start
    /// through free tiles and the doors the keys reached so far open.
    fn keys(&mut self, name: &str, map: &MapOut, objects: &[(Object, Span)], starts: &[Tile]) -> bool {
        let door_colours: BTreeSet<Colour> = objects
            .iter()
            .filter_map(|(o, _)| match o.kind {
                ObjectKind::Door { colour, .. } => Some(colour),
                _ => None,
            })
            .collect();
        let mut ok = true;
        for (o, span) in objects {
            if let ObjectKind::Key { colour } = o.kind {
                if !door_colours.contains(&colour) {
                    self.report(
                        Diagnostic::error(
                            "E0316",
                            format!("maze `{name}` has a {} key and no {} door", colour.name(), colour.name()),
                        )
                        .at(*span, "this key opens nothing")
                        .help(format!(
                            "add a door of this colour (`door({}, locked, (col, row))`), or give the key a door's colour",
                            colour.name()
                        )),
                    );
                    ok = false;
                }
            }
        }
        if starts.is_empty() || map.rows.is_empty() {
            return ok;
        }
        let reached = reachable_keys(map, objects, starts);
        for (i, (o, span)) in objects.iter().enumerate() {
            if matches!(o.kind, ObjectKind::Key { .. }) && !reached.contains(&i) {
                self.report(
                    Diagnostic::error(
                        "E0318",
                        format!(
                            "the key at ({}, {}) of maze `{name}` cannot be reached from the start",
                            o.at.col, o.at.row
                        ),
                    )
                    .at(*span, "unreachable")
                    .help("walls, lava and locked doors whose keys lie behind them cut it off; move the key to the start's side"),
                );
                ok = false;
            }
        }
        ok
    }

    /// A Sokoban level has a target for every box.
    fn boxes(&mut self, name: &str, objects: &[(Object, Span)]) -> bool {
        let boxes: Vec<Span> = objects
            .iter()
            .filter(|(o, _)| o.kind == ObjectKind::Box)
            .map(|(_, s)| *s)
            .collect();
        let targets = objects.iter().filter(|(o, _)| o.kind == ObjectKind::Target).count();
        if boxes.len() > targets {
            let mut d = Diagnostic::error(
                "E0317",
                format!(
                    "maze `{name}` has {} boxes and only {targets} target{}",
                    boxes.len(),
                    if targets == 1 { "" } else { "s" }
                ),
            )
            .at(boxes[targets], "a box with no target left");
            if targets == 0 {
                d = d.note("targets are `T` (or `*`, a box on a target) in the map, or `target((col, row))` entries");
            }
            self.report(d.help("a Sokoban level needs at least one target per box"));
            return false;
        }
        true
    }

    /// `passenger: ["R", "G"]`: two depots of the maze.
    fn passenger(
        &mut self,
        m: usize,
        name: &str,
        objects: &[(Object, Span)],
        e: &crate::syntax::ast::Expr,
    ) -> Option<Passenger> {
        let Some(Value::List(items)) =
            self.value(m, e, &crate::signature::Ty::List(Box::new(crate::signature::Ty::Str)))
        else {
            return None;
        };
        let names: Vec<String> = items
            .into_iter()
            .filter_map(|v| match v {
                Value::Str(s) => Some(s),
                _ => None,
            })
            .collect();
        let depots: Vec<&str> = objects
            .iter()
            .filter_map(|(o, _)| match &o.kind {
                ObjectKind::Depot { name } => Some(name.as_str()),
                _ => None,
            })
            .collect();
        let [from, to] = names.as_slice() else {
            self.report(
                Diagnostic::error(
                    "E0319",
                    format!("the passenger of maze `{name}` needs two depots, found {}", names.len()),
                )
                .at(e.span, "expected `[from, to]`")
                .help("write `passenger: [\"R\", \"G\"]`: where the passenger waits and where it goes"),
            );
            return None;
        };
        for depot in [from, to] {
            if !depots.contains(&depot.as_str()) {
                let hint = crate::diag::did_you_mean(depot, depots.iter().copied());
                self.report(
                    Diagnostic::error("E0319", format!("maze `{name}` has no depot {depot:?}"))
                        .at(e.span, "the passenger names it")
                        .maybe_help(hint.or_else(|| {
                            Some("add it as an `objects:` entry `depot(\"NAME\", (col, row))`".to_string())
                        })),
                );
                return None;
            }
        }
        Some(Passenger {
            from: from.clone(),
            to: to.clone(),
        })
    }

    /// Depot names are unique.
    fn depot_names(&mut self, name: &str, objects: &[(Object, Span)]) -> bool {
        let mut seen: BTreeMap<&str, Span> = BTreeMap::new();
        let mut ok = true;
        for (o, span) in objects {
            if let ObjectKind::Depot { name: depot } = &o.kind {
                if let Some(first) = seen.get(depot.as_str()) {
                    self.report(
                        Diagnostic::error("E0319", format!("maze `{name}` has two depots named {depot:?}"))
                            .at(*span, "the second")
                            .also(*first, "the first")
                            .help("depot names are unique"),
                    );
                    ok = false;
                } else {
                    seen.insert(depot, *span);
                }
            }
        }
        ok
    }
}

/// Whether (c, r) is a wall tile of a block map (outside the map counts as none).
fn wall(map: &MapOut, c: i64, r: i64) -> bool {
    if c < 0 || r < 0 {
        return false;
    }
    map.rows
        .get(r as usize)
        .and_then(|row| row.as_bytes().get(c as usize))
        .is_some_and(|&b| b == b'#')
}

/// The indices (into `objects`) of the keys reachable from the starts: a
/// flood fill over free tiles, blocked by lava and by the locked doors
/// whose key has not been reached, repeated as keys open doors.
fn reachable_keys(map: &MapOut, objects: &[(Object, Span)], starts: &[Tile]) -> BTreeSet<usize> {
    let (w, h) = (map.width as usize, map.height as usize);
    let mut keys_held: BTreeSet<Colour> = BTreeSet::new();
    let mut reached_keys = BTreeSet::new();
    loop {
        let mut blocked = vec![false; w * h];
        for (o, _) in objects {
            let i = o.at.row as usize * w + o.at.col as usize;
            match o.kind {
                ObjectKind::Lava => blocked[i] = true,
                ObjectKind::Door {
                    colour,
                    state: DoorState::Locked,
                } if !keys_held.contains(&colour) => blocked[i] = true,
                _ => {}
            }
        }
        let mut seen = vec![false; w * h];
        let mut queue: VecDeque<(usize, usize)> = VecDeque::new();
        for s in starts {
            let i = s.row as usize * w + s.col as usize;
            if i < seen.len() && !seen[i] {
                seen[i] = true;
                queue.push_back((s.col as usize, s.row as usize));
            }
        }
        while let Some((c, r)) = queue.pop_front() {
            let next = [(c.wrapping_sub(1), r), (c + 1, r), (c, r.wrapping_sub(1)), (c, r + 1)];
            for (nc, nr) in next {
                if nc >= w || nr >= h {
                    continue;
                }
                let i = nr * w + nc;
                if seen[i] || blocked[i] || wall(map, nc as i64, nr as i64) {
                    continue;
                }
                seen[i] = true;
                queue.push_back((nc, nr));
            }
        }
        let before = keys_held.len();
        for (k, (o, _)) in objects.iter().enumerate() {
            if let ObjectKind::Key { colour } = o.kind {
                if seen[o.at.row as usize * w + o.at.col as usize] {
                    reached_keys.insert(k);
                    keys_held.insert(colour);
                }
            }
        }
        if keys_held.len() == before {
            return reached_keys;
        }
    }
}

/// An `objects:` entry as the value checker lowered it.
fn lower(value: &Value) -> Option<Object> {
    let Value::Call(c) = value else {
        return None;
    };
    let word = |key: &str| match c.params.get(key) {
        Some(Value::Call(v)) => Some(v.name.as_str()),
        Some(Value::Word(w)) => Some(w.as_str()),
        _ => None,
    };
    let colour = || word("colour").and_then(Colour::from_name);
    let at = match c.params.get("at") {
        Some(Value::Point(x, y)) if x.fract() == 0.0 && y.fract() == 0.0 && *x >= 0.0 && *y >= 0.0 => Tile {
            col: *x as u32,
            row: *y as u32,
        },
        _ => Tile {
            col: u32::MAX,
            row: u32::MAX,
        },
    };
    let kind = match c.name.as_str() {
        "key" => ObjectKind::Key { colour: colour()? },
        "door" => ObjectKind::Door {
            colour: colour()?,
            state: word("state").and_then(DoorState::from_name)?,
        },
        "ball" => ObjectKind::Ball { colour: colour()? },
        "box" => ObjectKind::Box,
        "target" => ObjectKind::Target,
        "depot" => match c.params.get("name") {
            Some(Value::Str(name)) => ObjectKind::Depot { name: name.clone() },
            _ => return None,
        },
        "lava" => ObjectKind::Lava,
        _ => return None,
    };
    Some(Object { kind, at })
}
