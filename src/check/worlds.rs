//! Lowering worlds: mazes (block, thin-wall and `size` + `wall`), roads and arenas.

use std::collections::{HashMap, HashSet};

use super::items::{Fields, Form};
use super::maps::{self, MapOut};
use super::Checker;
use crate::diag::{did_you_mean, Diagnostic};
use crate::registry::{Default as D, Family, Param, Ty, Variant};
use crate::span::Span;
use crate::spec::{self, Point, Segment, Tile, Value};
use crate::syntax::ast::{self, Def, Entry, EntryKind, Expr, ExprKind};

fn light_params() -> Vec<Param> {
    let int = |min| Ty::Int { min, max: 1_000_000 };
    vec![
        Param {
            name: "green",
            ty: int(1),
            default: None,
            optional: false,
            doc: "steps the light stays green",
        },
        Param {
            name: "red",
            ty: int(1),
            default: None,
            optional: false,
            doc: "steps the light stays red",
        },
        Param {
            name: "offset",
            ty: int(0),
            default: Some(D::Int(0)),
            optional: false,
            doc: "phase offset in steps",
        },
    ]
}

fn param(name: &'static str, ty: Ty, default: Option<D>, doc: &'static str) -> Param {
    Param {
        name,
        ty,
        default,
        optional: false,
        doc,
    }
}

fn unit_interval() -> Ty {
    Ty::Float { min: 0.0, max: 1.0 }
}

fn positive() -> Ty {
    Ty::Float {
        min: f64::MIN_POSITIVE,
        max: f64::MAX,
    }
}

/// Road `targets:` — node names, `random(p:, at_least:)` or `pick(n)`.
fn road_targets_ty() -> Ty {
    Ty::Either(
        Box::new(Ty::Names),
        Box::new(Ty::Choice(vec![
            Variant {
                name: "random",
                doc: "each node is a target with probability p",
                params: vec![
                    param("p", unit_interval(), None, "probability that a node is a target"),
                    param(
                        "at_least",
                        Ty::Int { min: 0, max: 1_000_000 },
                        Some(D::Int(1)),
                        "minimum number of targets",
                    ),
                ],
            },
            Variant {
                name: "pick",
                doc: "exactly n distinct nodes drawn uniformly (`pick(1)`: the single-target task)",
                params: vec![param(
                    "n",
                    Ty::Int { min: 1, max: 1_000_000 },
                    None,
                    "number of targets",
                )],
            },
        ])),
    )
}

fn road_lights_ty() -> Ty {
    let int = Ty::Int { min: 1, max: 1_000_000 };
    Ty::Choice(vec![
        Variant {
            name: "random",
            doc: "each node gets a light with probability p",
            params: vec![
                param("p", unit_interval(), None, "probability that a node has a light"),
                param("green", int.clone(), Some(D::Int(3)), "steps green"),
                param("red", int, Some(D::Int(3)), "steps red"),
            ],
        },
        Variant {
            name: "none",
            doc: "no lights besides those given on nodes",
            params: vec![],
        },
    ])
}

/// A number of a checked variant (`0.0` cannot happen: the checker filled it).
fn number(c: &spec::Component, key: &str) -> f64 {
    match c.params.get(key) {
        Some(Value::Float(x)) => *x,
        Some(Value::Int(n)) => *n as f64,
        _ => 0.0,
    }
}

/// The typed robot of a checked `robot:` value.
fn robot_of(v: &Value) -> spec::Robot {
    match v {
        Value::Call(c) => spec::Robot {
            wheel_speed: number(c, "wheel_speed"),
            radius: number(c, "radius"),
            track: number(c, "track"),
        },
        _ => spec::Robot::BURGER,
    }
}

/// The typed LiDAR of a checked `lidar:` value.
fn lidar_of(v: &Value) -> spec::Lidar {
    match v {
        Value::Call(c) => {
            let (range_min, range_max) = match c.params.get("range") {
                Some(Value::Range(lo, hi)) => (*lo, *hi),
                _ => (spec::Lidar::LDS_01.range_min, spec::Lidar::LDS_01.range_max),
            };
            spec::Lidar {
                beams: number(c, "count") as u32,
                range_min,
                range_max,
            }
        }
        _ => spec::Lidar::LDS_01,
    }
}

/// The typed goals of a checked `goals:` value.
fn arena_goals_of(v: &Value) -> spec::ArenaGoals {
    match v {
        Value::Call(c) if c.name == "fixed" => spec::ArenaGoals::Fixed(Point {
            x: number(c, "x"),
            y: number(c, "y"),
        }),
        Value::Call(c) => spec::ArenaGoals::UniformFree {
            clearance: number(c, "clearance"),
        },
        _ => spec::ArenaGoals::DEFAULT,
    }
}

fn arena_robot_ty() -> Ty {
    Ty::Choice(vec![Variant {
        name: "diff_drive",
        doc: "differential-drive robot (TurtleBot3 Burger)",
        params: vec![
            param(
                "wheel_speed",
                positive(),
                Some(D::Float(spec::Robot::BURGER.wheel_speed)),
                "maximum wheel speed (m/s)",
            ),
            param(
                "radius",
                positive(),
                Some(D::Float(spec::Robot::BURGER.radius)),
                "body radius (m)",
            ),
            param(
                "track",
                positive(),
                Some(D::Float(spec::Robot::BURGER.track)),
                "distance between the wheels (m; the Burger's wheel separation is 0.160)",
            ),
        ],
    }])
}

fn arena_lidar_ty() -> Ty {
    Ty::Choice(vec![Variant {
        name: "beams",
        doc: "a planar LiDAR with evenly spaced beams",
        params: vec![
            param(
                "count",
                Ty::Int { min: 1, max: 4096 },
                Some(D::Int(i64::from(spec::Lidar::LDS_01.beams))),
                "number of beams",
            ),
            param(
                "range",
                Ty::FloatRange { min: 0.0, max: 1000.0 },
                None,
                "minimum..maximum range (m)",
            ),
        ],
    }])
}

fn arena_goals_ty() -> Ty {
    Ty::Choice(vec![
        Variant {
            name: "uniform_free",
            doc: "uniform over free space",
            params: vec![param(
                "clearance",
                Ty::Float {
                    min: 0.0,
                    max: f64::MAX,
                },
                Some(D::Float(spec::ArenaGoals::CLEARANCE)),
                "minimum distance from obstacles (m)",
            )],
        },
        Variant {
            name: "fixed",
            doc: "a given point",
            params: vec![
                param(
                    "x",
                    Ty::Float {
                        min: f64::MIN,
                        max: f64::MAX,
                    },
                    None,
                    "x (m)",
                ),
                param(
                    "y",
                    Ty::Float {
                        min: f64::MIN,
                        max: f64::MAX,
                    },
                    None,
                    "y (m)",
                ),
            ],
        },
    ])
}

impl Checker<'_> {
    // ------------------------------------------------------------ mazes

    pub(super) fn maze(&mut self, m: usize, def: &Def, doc: Option<String>) -> Option<spec::Maze> {
        let name = def.name.name.clone();
        let fields = self.fields(
            def,
            &["map", "thin", "size", "start", "goal"],
            &[Form::Wall],
            "a maze has `map:`, `thin:` or `size:` with `wall (x, y) -> (x, y)` lines, and optionally `start:` and `goal:`",
        );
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
        let lowered: Option<MapOut> = match layouts.first().copied() {
            None => {
                self.report(
                    Diagnostic::error("E0216", format!("maze `{name}` has no layout"))
                        .at(def.name.span, "nothing to draw")
                        .help("give `map: \"\"\"…\"\"\"` (block walls), `thin: \"\"\"…\"\"\"` (thin walls) or `size: (w, h)` with `wall` lines"),
                );
                return None;
            }
            Some(key @ ("map" | "thin")) => {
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
            Some(_) => self.size_maze(m, &name, &fields, &walls),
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
            if let Some((_, glyph)) = from_map.first() {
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
        })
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
        })
    }

    // ------------------------------------------------------------ roads

    /// Warn about targets that episodes cannot reach: from the fixed start,
    /// or (with random starts) from some node an episode may start on.
    #[allow(clippy::too_many_arguments)]
    fn unreachable_targets(
        &mut self,
        name: &str,
        nodes: &[spec::RoadNode],
        edges: &[(usize, usize)],
        node_span: &[Span],
        targets: &Option<Value>,
        start: &Option<Value>,
        fields: &Fields,
    ) {
        let Some(Value::List(words)) = targets else {
            return;
        };
        let by_name: HashMap<&str, usize> = nodes.iter().enumerate().map(|(i, n)| (n.name.as_str(), i)).collect();
        let wanted: Vec<usize> = words
            .iter()
            .filter_map(|w| match w {
                Value::Word(n) => by_name.get(n.as_str()).copied(),
                _ => None,
            })
            .collect();
        let mut into: Vec<Vec<usize>> = vec![Vec::new(); nodes.len()];
        for &(a, b) in edges {
            into[b].push(a);
        }
        // The nodes from which `t` can be entered by at least one road: a
        // search backwards from its predecessors (a start on `t` must leave
        // and come back, since staying never collects).
        let enters = |t: usize| {
            let mut seen = vec![false; nodes.len()];
            let mut stack: Vec<usize> = into[t].clone();
            for &v in &stack {
                seen[v] = true;
            }
            while let Some(v) = stack.pop() {
                for &w in &into[v] {
                    if !seen[w] {
                        seen[w] = true;
                        stack.push(w);
                    }
                }
            }
            seen
        };
        let Some(span) = fields.key_span("targets") else {
            return;
        };
        let starts: Vec<usize> = match start {
            Some(Value::Word(n)) => by_name.get(n.as_str()).copied().into_iter().collect(),
            // random_free: any node that is not a target (checked for the first few thousand)
            _ if nodes.len() <= 4096 => (0..nodes.len()).filter(|i| !wanted.contains(i)).collect(),
            _ => Vec::new(),
        };
        let fixed = matches!(start, Some(Value::Word(_)));
        for &t in &wanted {
            let from_here = enters(t);
            let blocked: Vec<usize> = starts.iter().copied().filter(|&s| !from_here[s]).collect();
            let Some(&first) = blocked.first() else {
                continue;
            };
            let from = if fixed {
                format!("the start `{}`", nodes[first].name)
            } else if blocked.len() == 1 {
                format!("node `{}`, where an episode may start", nodes[first].name)
            } else {
                format!(
                    "node `{}` and {} other nodes where episodes may start",
                    nodes[first].name,
                    blocked.len() - 1
                )
            };
            self.report(
                Diagnostic::warning(
                    "W0701",
                    format!(
                        "target `{}` of road `{name}` cannot be reached from {from}",
                        nodes[t].name
                    ),
                )
                .at(span, "targets listed here")
                .also(node_span[t], format!("`{}` is defined here", nodes[t].name))
                .help("add a road into the target (`a -> target`), or make the roads two-way with `<->`"),
            );
        }
    }

    pub(super) fn road(&mut self, m: usize, def: &Def, doc: Option<String>) -> Option<spec::Road> {
        let name = def.name.name.clone();
        let fields = self.fields(
            def,
            &["targets", "lights", "start"],
            &[Form::Node, Form::Edge],
            "a road has `node NAME (x, y)` and `a -> b` / `a <-> b` lines, and `targets:`, `lights:`, `start:`",
        );
        let mut ok = true;
        let mut nodes: Vec<spec::RoadNode> = Vec::new();
        let mut index: HashMap<String, (usize, Span)> = HashMap::new();
        let mut edges: Vec<(usize, usize)> = Vec::new();
        let mut generator = None;
        if let Some(call) = &def.init {
            match self.component_call(m, &call.callee, &call.args, call.span, Family::RoadGenerator) {
                Some(g) => {
                    let int = |k: &str| match g.params.get(k) {
                        Some(Value::Int(n)) => *n as usize,
                        _ => 0,
                    };
                    let (w, h) = (int("width"), int("height"));
                    if w * h > 100_000 {
                        self.report(
                            Diagnostic::error("E0705", format!("grid({w}, {h}) has {} nodes; at most 100000", w * h))
                                .at(call.span, "too large"),
                        );
                        ok = false;
                    } else {
                        for y in 0..h {
                            for x in 0..w {
                                let node = format!("n{x}_{y}");
                                index.insert(node.clone(), (nodes.len(), call.span));
                                nodes.push(spec::RoadNode {
                                    name: node,
                                    position: Point {
                                        x: x as f64,
                                        y: y as f64,
                                    },
                                    light: None,
                                });
                            }
                        }
                        for y in 0..h {
                            for x in 0..w {
                                let i = y * w + x;
                                if x + 1 < w {
                                    edges.push((i, i + 1));
                                    edges.push((i + 1, i));
                                }
                                if y + 1 < h {
                                    edges.push((i, i + w));
                                    edges.push((i + w, i));
                                }
                            }
                        }
                    }
                    generator = Some(g);
                }
                None => ok = false,
            }
        }
        for entry in &def.body {
            let EntryKind::Node { name: node, at, light } = &entry.kind else {
                continue;
            };
            if let Some((_, first)) = index.get(&node.name) {
                self.report(
                    Diagnostic::error(
                        "E0702",
                        format!("node `{}` is defined twice in road `{name}`", node.name),
                    )
                    .at(node.span, "defined again here")
                    .also(*first, "first defined here"),
                );
                ok = false;
                continue;
            }
            let position = self.point(m, at);
            let light = match light {
                Some(call) if call.callee.name == "light" => {
                    let params = self.args(m, &light_params(), &call.args, call.span, "light");
                    params.map(|p| {
                        let get = |k: &str| match p.get(k) {
                            Some(Value::Int(n)) => *n as u32,
                            _ => 0,
                        };
                        spec::Light {
                            green: get("green"),
                            red: get("red"),
                            offset: get("offset"),
                        }
                    })
                }
                Some(call) => {
                    self.report(
                        Diagnostic::error("E0203", format!("expected `light(...)`, found `{}`", call.callee.name))
                            .at(call.callee.span, "a node takes only a light")
                            .help("write `node b (100, 0) light(green: 4, red: 2)`"),
                    );
                    ok = false;
                    None
                }
                None => None,
            };
            let Some((x, y)) = position else {
                ok = false;
                continue;
            };
            index.insert(node.name.clone(), (nodes.len(), node.span));
            nodes.push(spec::RoadNode {
                name: node.name.clone(),
                position: Point { x, y },
                light,
            });
        }
        let names: Vec<String> = {
            let mut n: Vec<String> = index.keys().cloned().collect();
            n.sort();
            n
        };
        let node_of = |checker: &mut Self, ident: &ast::Ident| -> Option<usize> {
            match index.get(&ident.name) {
                Some((i, _)) => Some(*i),
                None => {
                    let hint = did_you_mean(&ident.name, names.iter().map(String::as_str));
                    checker.report(
                        Diagnostic::error("E0701", format!("road `{name}` has no node `{}`", ident.name))
                            .at(ident.span, "unknown node")
                            .maybe_help(hint.or_else(|| Some(format!("define it with `node {} (x, y)`", ident.name)))),
                    );
                    None
                }
            }
        };
        for entry in &def.body {
            let EntryKind::Edge { from, to, both_ways } = &entry.kind else {
                continue;
            };
            let (a, b) = (node_of(self, from), node_of(self, to));
            let (Some(a), Some(b)) = (a, b) else {
                ok = false;
                continue;
            };
            if a == b {
                self.report(
                    Diagnostic::error("E0703", format!("road edge from `{}` to itself", from.name))
                        .at(entry.span, "a self-loop"),
                );
                ok = false;
                continue;
            }
            edges.push((a, b));
            if *both_ways {
                edges.push((b, a));
            }
        }
        if nodes.is_empty() && def.init.is_none() {
            self.report(
                Diagnostic::error("E0704", format!("road `{name}` has no nodes"))
                    .at(def.name.span, "empty road")
                    .help("use a generator (`road city = grid(5, 5)`) or add `node a (0, 0)` lines"),
            );
            return None;
        }
        let mut seen = HashSet::new();
        edges.retain(|e| seen.insert(*e));
        // Where each node was written (generated nodes: at the generator).
        let mut node_span = vec![def.name.span; nodes.len()];
        for (i, span) in index.values() {
            node_span[*i] = *span;
        }
        let mut degree = vec![0usize; nodes.len()];
        for &(a, b) in &edges {
            degree[a] += 1;
            degree[b] += 1;
        }
        for (i, node) in nodes.iter().enumerate() {
            if node.light.is_some() && degree[i] == 0 {
                self.report(
                    Diagnostic::error(
                        "E0706",
                        format!("node `{}` of road `{name}` has a light but no roads", node.name),
                    )
                    .at(node_span[i], "a light with no edge to control")
                    .help(format!(
                        "connect it (`{0} <-> other`) or drop its `light(...)`",
                        node.name
                    )),
                );
                ok = false;
            }
        }
        let targets = match fields.get("targets").cloned() {
            Some(e) => match self.value(m, &e, &road_targets_ty()) {
                Some(Value::List(words)) => {
                    // The names, wherever they were written (a list here or in a let).
                    let spans: Vec<Span> = match &e.kind {
                        ExprKind::List(items) => items.iter().map(|i| i.span).collect(),
                        _ => vec![e.span; words.len()],
                    };
                    for (word, span) in words.iter().zip(spans) {
                        if let Value::Word(n) = word {
                            if node_of(self, &ast::Ident { name: n.clone(), span }).is_none() {
                                ok = false;
                            }
                        }
                    }
                    Some(Value::List(words))
                }
                Some(v) => Some(v),
                None => {
                    ok = false;
                    None
                }
            },
            None => None,
        };
        let needed = match &targets {
            Some(Value::Call(c)) => match (c.name.as_str(), c.params.get("n"), c.params.get("at_least")) {
                ("pick", Some(Value::Int(n)), _) | ("random", _, Some(Value::Int(n))) => Some(*n as usize),
                _ => None,
            },
            _ => None,
        };
        if let (Some(n), Some(e)) = (needed, fields.get("targets")) {
            if n > nodes.len() && !nodes.is_empty() {
                self.report(
                    Diagnostic::error(
                        "E0204",
                        format!("road `{name}` has {} nodes, too few for {n} targets", nodes.len()),
                    )
                    .at(e.span, format!("needs {n} distinct target nodes")),
                );
                ok = false;
            }
        }
        let lights = match fields.get("lights").cloned() {
            Some(e) => {
                let v = self.value(m, &e, &road_lights_ty());
                ok &= v.is_some();
                v
            }
            None => None,
        };
        let start = match fields.get("start").cloned() {
            Some(e) => match &e.kind {
                ExprKind::Name(n) if index.contains_key(n) => Some(Value::Word(n.clone())),
                ExprKind::Name(n) if n != "random_free" => {
                    let hint = did_you_mean(n, names.iter().map(String::as_str).chain(["random_free"]));
                    self.report(
                        Diagnostic::error("E0701", format!("road `{name}` has no node `{n}`"))
                            .at(e.span, "expected a node name or `random_free`")
                            .maybe_help(hint),
                    );
                    ok = false;
                    None
                }
                _ => {
                    let ty = Ty::Choice(vec![Variant {
                        name: "random_free",
                        doc: "a uniformly drawn node",
                        params: vec![],
                    }]);
                    let v = self.value(m, &e, &ty);
                    ok &= v.is_some();
                    v
                }
            },
            None => None,
        };
        if ok {
            self.unreachable_targets(&name, &nodes, &edges, &node_span, &targets, &start, &fields);
        }
        ok.then_some(spec::Road {
            doc,
            nodes,
            edges,
            generator,
            targets,
            lights,
            start,
        })
    }

    // ------------------------------------------------------------ arenas

    pub(super) fn arena(&mut self, m: usize, def: &Def, doc: Option<String>) -> Option<spec::Arena> {
        let name = def.name.name.clone();
        let fields = self.fields(
            def,
            &["size", "robot", "lidar", "goals", "start"],
            &[Form::Box, Form::Wall, Form::Cylinder],
            "an arena has `size:`, `box`, `wall` and `cylinder` lines, `robot:`, `lidar:`, `goals:` and `start:`",
        );
        let size = self.require(def, &fields, "size", "(12.5, 8.0)");
        let (w, h) = match size {
            Some(e) => match self.value(m, &e, &Ty::Size)? {
                Value::Point(w, h) => (w, h),
                _ => return None,
            },
            None => return None,
        };
        let mut ok = true;
        let inside = |checker: &mut Self, p: (f64, f64), e: &Expr| {
            if p.0 < 0.0 || p.1 < 0.0 || p.0 > w || p.1 > h {
                checker.report(
                    Diagnostic::error(
                        "E0307",
                        format!("({}, {}) lies outside arena `{name}` ({w} x {h})", p.0, p.1),
                    )
                    .at(e.span, "outside the arena"),
                );
                false
            } else {
                true
            }
        };
        let mut obstacles = Vec::new();
        for entry in &def.body {
            match &entry.kind {
                EntryKind::Box { at, size } => {
                    let c = self.point(m, at);
                    let s = self.value(m, size, &Ty::Size);
                    if let (Some(c), Some(Value::Point(sw, sh))) = (c, s) {
                        ok &= inside(self, c, at);
                        obstacles.push(spec::Obstacle::Box {
                            centre: Point { x: c.0, y: c.1 },
                            size: Point { x: sw, y: sh },
                        });
                    } else {
                        ok = false;
                    }
                }
                EntryKind::Wall { from, to } => {
                    let (a, b) = (self.point(m, from), self.point(m, to));
                    if let (Some(a), Some(b)) = (a, b) {
                        ok &= inside(self, a, from);
                        ok &= inside(self, b, to);
                        if a == b {
                            self.report(
                                Diagnostic::error("E0311", "this wall has no length")
                                    .at(entry.span, "both ends are the same point"),
                            );
                            ok = false;
                        }
                        obstacles.push(spec::Obstacle::Wall(Segment {
                            from: Point { x: a.0, y: a.1 },
                            to: Point { x: b.0, y: b.1 },
                        }));
                    } else {
                        ok = false;
                    }
                }
                EntryKind::Cylinder { at, radius } => {
                    let c = self.point(m, at);
                    let r = self.float_in(m, radius, f64::MIN_POSITIVE, f64::MAX);
                    if let (Some(c), Some(r)) = (c, r) {
                        ok &= inside(self, c, at);
                        obstacles.push(spec::Obstacle::Cylinder {
                            centre: Point { x: c.0, y: c.1 },
                            radius: r,
                        });
                    } else {
                        ok = false;
                    }
                }
                _ => {}
            }
        }
        let mut opt = |checker: &mut Self, key: &str, ty: Ty| -> Option<Value> {
            let e = fields.get(key)?.clone();
            let v = checker.value(m, &e, &ty);
            ok &= v.is_some();
            v
        };
        let robot = opt(self, "robot", arena_robot_ty());
        let lidar = opt(self, "lidar", arena_lidar_ty());
        let goals = opt(self, "goals", arena_goals_ty());
        if let (Some(Value::Call(c)), Some(e)) = (&goals, fields.get("goals")) {
            if c.name == "fixed" {
                let get = |k: &str| match c.params.get(k) {
                    Some(Value::Float(x)) => *x,
                    Some(Value::Int(n)) => *n as f64,
                    _ => 0.0,
                };
                ok &= inside(self, (get("x"), get("y")), e);
            }
        }
        let start = match fields.get("start").cloned() {
            Some(e) => match self.point(m, &e) {
                Some(p) => {
                    ok &= inside(self, p, &e);
                    Some(Point { x: p.0, y: p.1 })
                }
                None => {
                    ok = false;
                    None
                }
            },
            None => None,
        };
        ok.then_some(spec::Arena {
            doc,
            width: w,
            height: h,
            obstacles,
            robot: robot.map_or(spec::Robot::BURGER, |v| robot_of(&v)),
            lidar: lidar.map_or(spec::Lidar::LDS_01, |v| lidar_of(&v)),
            goals: goals.map_or(spec::ArenaGoals::DEFAULT, |v| arena_goals_of(&v)),
            start,
        })
    }
}
