//! Lowering items: worlds, envs, rewards, agents, experiments.

use std::collections::{HashMap, HashSet};

use super::maps::{self, MapOut};
use super::value::Lookup;
use super::{Binding, Checker, Kind};
use crate::diag::{did_you_mean, one_of, Diagnostic};
use crate::registry::{Default as D, EventSig, Family, Param, Ty, Variant};
use crate::span::Span;
use crate::spec::{self, Component, Formula, Function, Point, Segment, Value};
use crate::syntax::ast::{self, BinaryOp, Def, DefKind, Entry, EntryKind, Expr, ExprKind, UnaryOp};

/// A rewards item with where each event and signal was used, so an
/// experiment can check them against its env's kind.
#[derive(Clone)]
pub struct CheckedRewards {
    pub rewards: spec::Rewards,
    pub events: Vec<(spec::EventSpec, Span)>,
    pub signals: Vec<(String, Span)>,
}

/// The fields of an item body, checked for duplicates and unknown keys.
struct Fields {
    map: HashMap<String, (Span, Expr)>,
}

impl Fields {
    fn get(&self, key: &str) -> Option<&Expr> {
        self.map.get(key).map(|(_, e)| e)
    }

    fn key_span(&self, key: &str) -> Option<Span> {
        self.map.get(key).map(|(s, _)| *s)
    }
}

/// Which statement forms an item allows, for "cannot appear here" errors.
#[derive(Clone, Copy, PartialEq)]
enum Form {
    Wall,
    Box,
    Cylinder,
    Node,
    Edge,
    Each,
    On,
    Every,
    Pretrain,
    Publish,
}

fn form_of(kind: &EntryKind) -> Option<Form> {
    Some(match kind {
        EntryKind::Field { .. } => return None,
        EntryKind::Wall { .. } => Form::Wall,
        EntryKind::Box { .. } => Form::Box,
        EntryKind::Cylinder { .. } => Form::Cylinder,
        EntryKind::Node { .. } => Form::Node,
        EntryKind::Edge { .. } => Form::Edge,
        EntryKind::Each { .. } => Form::Each,
        EntryKind::On { .. } => Form::On,
        EntryKind::Every { .. } => Form::Every,
        EntryKind::Pretrain { .. } => Form::Pretrain,
        EntryKind::Publish { .. } => Form::Publish,
    })
}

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

/// Road `targets:` — node names or `random(p:, at_least:)`.
fn road_targets_ty() -> Ty {
    Ty::Either(
        Box::new(Ty::Names),
        Box::new(Ty::Choice(vec![Variant {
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
        }])),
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

fn arena_robot_ty() -> Ty {
    Ty::Choice(vec![Variant {
        name: "diff_drive",
        doc: "differential-drive robot (TurtleBot3 Burger)",
        params: vec![
            param(
                "wheel_speed",
                positive(),
                Some(D::Float(0.4)),
                "maximum wheel speed (m/s)",
            ),
            param("radius", positive(), Some(D::Float(0.105)), "body radius (m)"),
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
                Some(D::Int(360)),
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
                Some(D::Float(0.3)),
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

/// Whether a learner acts in discrete or continuous action spaces.
fn learner_actions(name: &str) -> Option<bool> {
    match name {
        "dqn" | "c51" => Some(true),
        "sac" => Some(false),
        _ => None,
    }
}

/// `Some(true)` for discrete envs, `Some(false)` for continuous ones.
fn env_discrete(env: &spec::Env) -> Option<bool> {
    match env.kind.name.as_str() {
        "grid_maze" | "road_env" | "lidar_nav" => Some(true),
        "point_maze" => Some(false),
        "playground" => match env.kind.params.get("motion") {
            Some(Value::Call(c)) => Some(c.name == "grid"),
            _ => None,
        },
        _ => None,
    }
}

impl Checker<'_> {
    pub(super) fn check_items(&mut self) {
        self.find_let_cycles();
        let order = [
            DefKind::Maze,
            DefKind::Road,
            DefKind::Arena,
            DefKind::Env,
            DefKind::Rewards,
            DefKind::Agent,
            DefKind::Experiment,
        ];
        for kind in order {
            for m in 0..self.modules.len() {
                for i in 0..self.modules[m].items.len() {
                    let ast::ItemKind::Def(def) = &self.modules[m].items[i].kind else {
                        continue;
                    };
                    if def.kind != kind {
                        continue;
                    }
                    let def = def.clone();
                    let doc = self.modules[m].items[i].doc.clone();
                    let b = Binding { module: m, item: i };
                    self.current = Some(b);
                    match kind {
                        DefKind::Maze => {
                            let x = self.maze(m, &def, doc);
                            self.lowered.mazes.insert(b, x);
                        }
                        DefKind::Road => {
                            let x = self.road(m, &def, doc);
                            self.lowered.roads.insert(b, x);
                        }
                        DefKind::Arena => {
                            let x = self.arena(m, &def, doc);
                            self.lowered.arenas.insert(b, x);
                        }
                        DefKind::Env => {
                            let x = self.env(m, &def, doc);
                            self.lowered.envs.insert(b, x);
                        }
                        DefKind::Rewards => {
                            let x = self.rewards(m, &def, doc);
                            self.lowered.rewards.insert(b, x);
                        }
                        DefKind::Agent => {
                            let x = self.agent(m, &def, doc);
                            self.lowered.agents.insert(b, x);
                        }
                        DefKind::Experiment => {
                            let x = self.experiment(m, &def, doc);
                            self.lowered.experiments.insert(b, x);
                        }
                    }
                    self.current = None;
                }
            }
        }
    }

    /// Report each cycle of lets once, at definition, and silence its uses.
    fn find_let_cycles(&mut self) {
        let mut lets: Vec<Binding> = Vec::new();
        for (m, module) in self.modules.iter().enumerate() {
            for (i, item) in module.items.iter().enumerate() {
                if matches!(item.kind, ast::ItemKind::Let { .. }) {
                    lets.push(Binding { module: m, item: i });
                }
            }
        }
        let mut edges: HashMap<Binding, Vec<Binding>> = HashMap::new();
        for &b in &lets {
            let ast::ItemKind::Let { value, .. } = &self.item(b).kind else {
                continue;
            };
            let mut names = Vec::new();
            collect_names(value, &mut names);
            let targets = names
                .iter()
                .filter_map(|n| match self.lookup(b.module, n) {
                    Lookup::Found(t) if self.kind(t) == Kind::Let => Some(t),
                    _ => None,
                })
                .collect();
            edges.insert(b, targets);
        }
        // Depth-first search with colours; every back edge closes a cycle.
        let mut colour: HashMap<Binding, u8> = HashMap::new();
        let mut cycles: Vec<Vec<Binding>> = Vec::new();
        for &start in &lets {
            if colour.contains_key(&start) {
                continue;
            }
            let mut path: Vec<Binding> = Vec::new();
            let mut stack: Vec<(Binding, usize)> = vec![(start, 0)];
            colour.insert(start, 1);
            path.push(start);
            while let Some((node, next)) = stack.pop() {
                let targets = edges.get(&node).cloned().unwrap_or_default();
                if next < targets.len() {
                    stack.push((node, next + 1));
                    let t = targets[next];
                    match colour.get(&t) {
                        None => {
                            colour.insert(t, 1);
                            path.push(t);
                            stack.push((t, 0));
                        }
                        Some(1) => {
                            if let Some(p) = path.iter().position(|x| *x == t) {
                                cycles.push(path[p..].to_vec());
                            }
                        }
                        _ => {}
                    }
                } else {
                    colour.insert(node, 2);
                    path.pop();
                }
            }
        }
        for cycle in cycles {
            let names: Vec<String> = cycle
                .iter()
                .map(|b| self.item(*b).name().map(|n| n.name.clone()).unwrap_or_default())
                .collect();
            let mut chain = names.clone();
            chain.push(names[0].clone());
            let span = self.item(cycle[0]).name().map(|n| n.span);
            if let Some(span) = span {
                self.report(
                    Diagnostic::error("E0212", format!("`let {}` is defined in terms of itself", names[0]))
                        .at(span, "this let")
                        .note(format!("the cycle: {}", chain.join(" → ")))
                        .help("give one of them a constant value"),
                );
            }
            self.cyclic_lets.extend(cycle);
        }
    }

    /// Split a body into fields (checked against `allowed`) and statements
    /// (checked against `forms`).
    fn fields(&mut self, def: &Def, allowed: &[&str], forms: &[Form], hint: &str) -> Fields {
        let mut map: HashMap<String, (Span, Expr)> = HashMap::new();
        let what = format!("{} `{}`", def.kind.keyword(), def.name.name);
        for entry in &def.body {
            match &entry.kind {
                EntryKind::Field { key, value } => {
                    if !allowed.contains(&key.name.as_str()) {
                        let help = did_you_mean(&key.name, allowed.iter().copied()).or_else(|| {
                            Some(if allowed.is_empty() {
                                format!("{what} takes no fields; {hint}")
                            } else {
                                format!(
                                    "the fields of {} are {}",
                                    super::value::a(def.kind.keyword()),
                                    one_of(allowed)
                                )
                            })
                        });
                        self.report(
                            Diagnostic::error("E0214", format!("{what} has no field `{}`", key.name))
                                .at(key.span, "unknown field")
                                .maybe_help(help),
                        );
                        continue;
                    }
                    if let Some((first, _)) = map.get(&key.name) {
                        self.report(
                            Diagnostic::error("E0215", format!("field `{}` is given twice in {what}", key.name))
                                .at(key.span, "given again here")
                                .also(*first, "first given here"),
                        );
                        continue;
                    }
                    map.insert(key.name.clone(), (key.span, value.clone()));
                }
                other => {
                    let form = form_of(other);
                    if form.is_some_and(|f| !forms.contains(&f)) {
                        self.report(
                            Diagnostic::error(
                                "E0217",
                                format!(
                                    "{} cannot appear in {}",
                                    super::value::a(&other.describe()),
                                    super::value::a(def.kind.keyword())
                                ),
                            )
                            .at(entry.span, "not allowed here")
                            .help(hint.to_string()),
                        );
                    }
                }
            }
        }
        Fields { map }
    }

    fn require(&mut self, def: &Def, fields: &Fields, key: &str, example: &str) -> Option<Expr> {
        match fields.get(key) {
            Some(e) => Some(e.clone()),
            None => {
                self.report(
                    Diagnostic::error(
                        "E0216",
                        format!("{} `{}` has no `{key}`", def.kind.keyword(), def.name.name),
                    )
                    .at(def.name.span, format!("needs `{key}: …`"))
                    .help(format!("add `{key}: {example}`")),
                );
                None
            }
        }
    }

    // ------------------------------------------------------------ mazes

    fn maze(&mut self, m: usize, def: &Def, doc: Option<String>) -> Option<spec::Maze> {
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
        let mut starts: Vec<Point> = map.starts.iter().map(|(p, _)| *p).collect();
        let mut goals: Vec<Point> = map.goals.iter().map(|(p, _)| *p).collect();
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
    fn tile(&mut self, m: usize, name: &str, map: &MapOut, e: &Expr, what: &str) -> Option<Point> {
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
        Some(Point { x, y })
    }

    fn size_maze(&mut self, m: usize, name: &str, fields: &Fields, walls: &[&Entry]) -> Option<MapOut> {
        let e = fields.get("size")?.clone();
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

    fn road(&mut self, m: usize, def: &Def, doc: Option<String>) -> Option<spec::Road> {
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
        let targets = match fields.get("targets").cloned() {
            Some(e) => match self.value(m, &e, &road_targets_ty()) {
                Some(Value::List(words)) => {
                    let ExprKind::List(items) = &e.kind else {
                        return None;
                    };
                    for item in items {
                        if let ExprKind::Name(n) = &item.kind {
                            if node_of(
                                self,
                                &ast::Ident {
                                    name: n.clone(),
                                    span: item.span,
                                },
                            )
                            .is_none()
                            {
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

    fn arena(&mut self, m: usize, def: &Def, doc: Option<String>) -> Option<spec::Arena> {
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
            robot,
            lidar,
            goals,
            start,
        })
    }

    // ------------------------------------------------------------ envs

    fn env(&mut self, m: usize, def: &Def, doc: Option<String>) -> Option<spec::Env> {
        let Some(call) = &def.init else {
            self.report(
                Diagnostic::error("E0216", format!("env `{}` has no kind", def.name.name))
                    .at(def.name.span, "expected `= KIND(world)`")
                    .help("write `env grid = grid_maze(four_rooms) { … }`"),
            );
            return None;
        };
        // Body fields are named arguments of the kind.
        let mut args = call.args.clone();
        for entry in &def.body {
            match &entry.kind {
                EntryKind::Field { key, value } => args.push(ast::Arg {
                    name: Some(key.clone()),
                    value: value.clone(),
                }),
                other => self.report(
                    Diagnostic::error(
                        "E0217",
                        format!("{} cannot appear in an env", super::value::a(&other.describe())),
                    )
                    .at(entry.span, "not allowed here")
                    .help("an env block holds the kind's parameters as `name: value`"),
                ),
            }
        }
        let kind = self.component_call(m, &call.callee, &args, call.span, Family::Env)?;
        let env = spec::Env { doc, kind };
        self.env_needs(m, def, &args, &env).then_some(env)
    }

    /// Map-dependent env checks: `from_map` needs S/G tiles; `fixed` tiles
    /// lie in the maze.
    fn env_needs(&mut self, m: usize, def: &Def, args: &[ast::Arg], env: &spec::Env) -> bool {
        let Some(Value::Ref(world)) = env.kind.params.get("world") else {
            return true;
        };
        let Some(b) = self.binding_of_id(world) else {
            return true;
        };
        let Some(Some(maze)) = self.lowered.mazes.get(&b).cloned() else {
            return true;
        };
        let span_of = |key: &str| -> Span {
            args.iter()
                .find(|a| a.name.as_ref().is_some_and(|n| n.name == key))
                .map(|a| a.span())
                .unwrap_or(def.name.span)
        };
        let mut ok = true;
        for (key, glyph, have) in [
            ("start", "S", !maze.starts.is_empty()),
            ("goals", "G", !maze.goals.is_empty()),
        ] {
            match env.kind.params.get(key) {
                Some(Value::Call(c)) if c.name == "from_map" && !have => {
                    let defaulted = !args.iter().any(|a| a.name.as_ref().is_some_and(|n| n.name == key));
                    let field = if key == "start" { "start" } else { "goal" };
                    let mut d = Diagnostic::error(
                        "E0310",
                        format!(
                            "env `{}` takes its {field} from maze `{world}`, which has none",
                            def.name.name
                        ),
                    )
                    .at(
                        span_of(key),
                        if defaulted {
                            format!("`{key}: from_map` is the default")
                        } else {
                            format!("`{key}: from_map`")
                        },
                    );
                    d = d.help(format!("draw a `{glyph}` tile or give `{field}: (x, y)` in the maze, or set `{key}: uniform_free` here"));
                    self.report(d);
                    ok = false;
                }
                Some(Value::Call(c)) if c.name == "fixed" && env.kind.name == "grid_maze" => {
                    let get = |k: &str| match c.params.get(k) {
                        Some(Value::Int(n)) => *n as f64,
                        Some(Value::Float(x)) => *x,
                        _ => 0.0,
                    };
                    let (x, y) = (get("x"), get("y"));
                    let outside = x >= f64::from(maze.width) || y >= f64::from(maze.height);
                    let wall = match &maze.layout {
                        spec::Layout::Blocks { rows } => {
                            rows.get(y as usize).and_then(|r| r.as_bytes().get(x as usize)) == Some(&b'#')
                        }
                        spec::Layout::Walls { .. } => false,
                    };
                    if outside || wall {
                        let why = if outside {
                            format!("lies outside maze `{world}` ({} x {})", maze.width, maze.height)
                        } else {
                            format!("is a wall tile of maze `{world}`")
                        };
                        self.report(
                            Diagnostic::error(
                                if outside { "E0307" } else { "E0308" },
                                format!("{key} ({x}, {y}) {why}"),
                            )
                            .at(span_of(key), "here")
                            .help("tiles are (column, row) from 0, and must be free"),
                        );
                        ok = false;
                    }
                }
                _ => {}
            }
        }
        let _ = m;
        ok
    }

    /// The binding of a spec id (the inverse of [`Checker::id`]).
    pub fn binding_of_id(&self, id: &str) -> Option<Binding> {
        for (m, module) in self.modules.iter().enumerate() {
            for (i, item) in module.items.iter().enumerate() {
                let b = Binding { module: m, item: i };
                if item.name().is_some() && self.id(b) == id {
                    return Some(b);
                }
            }
        }
        None
    }

    // ------------------------------------------------------------ rewards

    fn rewards(&mut self, m: usize, def: &Def, doc: Option<String>) -> Option<CheckedRewards> {
        self.fields(
            def,
            &[],
            &[Form::Each, Form::On],
            "a rewards block holds `each step: EXPR` and `on EVENT: EXPR[, end [with p P]]` rules",
        );
        let registry = self.registry;
        let mut ok = true;
        let mut each_step = Vec::new();
        let mut rules = Vec::new();
        let mut events = Vec::new();
        let mut signals = Vec::new();
        for entry in &def.body {
            match &entry.kind {
                EntryKind::Each { value } => match self.numeric_formula(m, value, &mut signals) {
                    Some(f) => each_step.push(f),
                    None => ok = false,
                },
                EntryKind::On { event, value, end } => {
                    let e = self.event(event, registry.all_events().collect());
                    let reward = self.numeric_formula(m, value, &mut signals);
                    let end = match end {
                        None => Some(None),
                        Some(ast::End { probability: None, .. }) => Some(Some(1.0)),
                        Some(ast::End {
                            probability: Some(p), ..
                        }) => self.float_in(m, p, 0.0, 1.0).map(Some),
                    };
                    match (e, reward, end) {
                        (Some(e), Some(reward), Some(end)) => {
                            events.push((e.clone(), event.span));
                            rules.push(spec::RewardRule { event: e, reward, end });
                        }
                        _ => ok = false,
                    }
                }
                _ => {}
            }
        }
        ok.then_some(CheckedRewards {
            rewards: spec::Rewards { doc, each_step, rules },
            events,
            signals,
        })
    }

    fn event(&mut self, event: &ast::Event, sigs: Vec<&EventSig>) -> Option<spec::EventSpec> {
        let name = &event.words[0];
        let matching: Vec<&EventSig> = sigs.iter().copied().filter(|s| s.name == name.name).collect();
        if matching.is_empty() {
            let mut names: Vec<&str> = sigs.iter().map(|s| s.name).collect();
            names.sort_unstable();
            names.dedup();
            let hint = did_you_mean(&name.name, names.iter().copied())
                .unwrap_or_else(|| format!("the events are {}", one_of(&names)));
            self.report(
                Diagnostic::error("E0401", format!("unknown event `{}`", name.name))
                    .at(name.span, "no environment emits this")
                    .help(hint),
            );
            return None;
        }
        let mut objects: Vec<&str> = matching.iter().flat_map(|s| s.objects.iter().copied()).collect();
        objects.sort_unstable();
        objects.dedup();
        let object = event.words.get(1);
        match object {
            Some(o) if !objects.contains(&o.name.as_str()) => {
                let expected = if objects.is_empty() {
                    format!("`{}` takes no object", name.name)
                } else {
                    format!("expected {}", one_of(&objects))
                };
                self.report(
                    Diagnostic::error("E0402", format!("`{} {}` is not an event", name.name, o.name))
                        .at(o.span, expected)
                        .maybe_help(did_you_mean(&o.name, objects.iter().copied())),
                );
                return None;
            }
            None if !objects.is_empty() => {
                self.report(
                    Diagnostic::error("E0402", format!("`{}` needs an object", name.name))
                        .at(name.span, format!("write `{} {}`", name.name, objects[0]))
                        .help(format!(
                            "the forms are {}",
                            one_of(&objects.iter().map(|o| format!("{} {o}", name.name)).collect::<Vec<_>>())
                        )),
                );
                return None;
            }
            _ => {}
        }
        let mut args: Vec<&str> = matching.iter().flat_map(|s| s.args.iter().copied()).collect();
        args.dedup();
        let arg = match (event.args.as_slice(), args.is_empty()) {
            ([], true) => None,
            ([], false) => {
                self.report(
                    Diagnostic::error("E0402", format!("`{}` needs an argument", name.name)).at(
                        event.span,
                        format!("expected `{}(…)` with one of {}", name.name, one_of(&args)),
                    ),
                );
                return None;
            }
            ([a], false) if args.contains(&a.name.as_str()) => Some(a.name.clone()),
            ([a], false) => {
                let hint = did_you_mean(&a.name, args.iter().copied());
                self.report(
                    Diagnostic::error("E0402", format!("`{}` has no case `{}`", name.name, a.name))
                        .at(a.span, format!("expected {}", one_of(&args)))
                        .maybe_help(hint),
                );
                return None;
            }
            ([a, ..], true) => {
                self.report(
                    Diagnostic::error("E0402", format!("`{}` takes no argument", name.name))
                        .at(a.span, "unexpected argument"),
                );
                return None;
            }
            ([_, b, ..], false) => {
                self.report(
                    Diagnostic::error("E0402", format!("`{}` takes one argument", name.name))
                        .at(b.span, "extra argument"),
                );
                return None;
            }
        };
        let mut ats: Vec<&str> = matching.iter().flat_map(|s| s.at.iter().copied()).collect();
        ats.dedup();
        let at = match (&event.at, ats.is_empty()) {
            (None, true) => None,
            (None, false) => {
                self.report(
                    Diagnostic::error("E0402", format!("`{}` needs `at`", name.name))
                        .at(event.span, format!("write `{} at {}`", name.name, ats[0]))
                        .help(format!("the cases are {}", one_of(&ats))),
                );
                return None;
            }
            (Some(a), _) if ats.contains(&a.name.as_str()) => Some(a.name.clone()),
            (Some(a), _) => {
                let expected = if ats.is_empty() {
                    format!("`{}` takes no `at`", name.name)
                } else {
                    format!("expected {}", one_of(&ats))
                };
                self.report(
                    Diagnostic::error("E0402", format!("`{} at {}` is not an event", name.name, a.name))
                        .at(a.span, expected)
                        .maybe_help(did_you_mean(&a.name, ats.iter().copied())),
                );
                return None;
            }
        };
        Some(spec::EventSpec {
            name: name.name.clone(),
            object: object.map(|o| o.name.clone()),
            arg,
            at,
        })
    }

    fn numeric_formula(&mut self, m: usize, e: &Expr, signals: &mut Vec<(String, Span)>) -> Option<Formula> {
        let (f, ty) = self.formula(m, e, signals)?;
        if ty == FTy::Bool {
            self.report(
                Diagnostic::error("E0405", "a reward must be a number, found a condition")
                    .at(e.span, "this is true or false")
                    .help("use `if CONDITION then A else B` to turn a condition into a reward"),
            );
            return None;
        }
        Some(f)
    }

    fn formula(&mut self, m: usize, e: &Expr, signals: &mut Vec<(String, Span)>) -> Option<(Formula, FTy)> {
        match &e.kind {
            ExprKind::Int(n) => Some((Formula::Number(*n as f64), FTy::Num)),
            ExprKind::Float(x) => Some((Formula::Number(*x), FTy::Num)),
            ExprKind::Bool(b) => Some((Formula::Bool(*b), FTy::Bool)),
            ExprKind::Name(name) => match self.lookup(m, name) {
                Lookup::Found(b) if self.kind(b) == Kind::Let => {
                    self.number(m, e).map(|n| (Formula::Number(n.as_f64()), FTy::Num))
                }
                Lookup::Broken => None,
                _ if name == "pi" => Some((Formula::Number(std::f64::consts::PI), FTy::Num)),
                _ => {
                    let known = self.registry.all_signals();
                    if known.contains(&name.as_str()) {
                        signals.push((name.clone(), e.span));
                        Some((Formula::Signal(name.clone()), FTy::Num))
                    } else {
                        let mut candidates: Vec<String> = known.iter().map(|s| s.to_string()).collect();
                        candidates.extend(self.names_of(m, Some(Kind::Let)));
                        candidates.push("pi".into());
                        let hint = did_you_mean(name, candidates.iter().map(String::as_str))
                            .unwrap_or_else(|| format!("the signals are {}", one_of(&known)));
                        self.report(
                            Diagnostic::error("E0404", format!("unknown signal `{name}`"))
                                .at(e.span, "not a signal, constant or let")
                                .help(hint),
                        );
                        None
                    }
                }
            },
            ExprKind::Unary(op, inner) => {
                let (f, ty) = self.formula(m, inner, signals)?;
                match op {
                    UnaryOp::Pos => self.expect_ty(inner, ty, FTy::Num, "`+`").then_some((f, FTy::Num)),
                    UnaryOp::Neg => self
                        .expect_ty(inner, ty, FTy::Num, "`-`")
                        .then(|| (Formula::Neg(Box::new(f)), FTy::Num)),
                    UnaryOp::Not => self
                        .expect_ty(inner, ty, FTy::Bool, "`not`")
                        .then(|| (Formula::Not(Box::new(f)), FTy::Bool)),
                }
            }
            ExprKind::Binary(op, a, b) => {
                let fa = self.formula(m, a, signals);
                let fb = self.formula(m, b, signals);
                let ((fa, ta), (fb, tb)) = (fa?, fb?);
                let what = format!("`{}`", op.symbol());
                let (operand, result) = match op {
                    BinaryOp::Or | BinaryOp::And => (FTy::Bool, FTy::Bool),
                    BinaryOp::Eq | BinaryOp::Ne if ta == FTy::Bool => (FTy::Bool, FTy::Bool),
                    BinaryOp::Eq | BinaryOp::Ne | BinaryOp::Lt | BinaryOp::Le | BinaryOp::Gt | BinaryOp::Ge => {
                        (FTy::Num, FTy::Bool)
                    }
                    _ => (FTy::Num, FTy::Num),
                };
                let ok_a = self.expect_ty(a, ta, operand, &what);
                let ok_b = self.expect_ty(b, tb, operand, &what);
                (ok_a && ok_b).then(|| (Formula::Binary(spec_op(*op), Box::new(fa), Box::new(fb)), result))
            }
            ExprKind::If(c, t, f) => {
                let fc = self.formula(m, c, signals);
                let ft = self.formula(m, t, signals);
                let ff = self.formula(m, f, signals);
                let ((fc, tc), (ft, tt), (ff, tf)) = (fc?, ft?, ff?);
                let ok_c = self.expect_ty(c, tc, FTy::Bool, "`if`");
                if tt != tf {
                    self.report(
                        Diagnostic::error("E0405", "the branches of this `if` have different types")
                            .at(t.span, tt.describe())
                            .also(f.span, tf.describe()),
                    );
                    return None;
                }
                ok_c.then(|| (Formula::If(Box::new(fc), Box::new(ft), Box::new(ff)), tt))
            }
            ExprKind::Call(call) => {
                let Some((_, function, arity)) = Function::ALL.iter().find(|(n, _, _)| *n == call.callee.name).copied()
                else {
                    let names: Vec<&str> = Function::ALL.iter().map(|(n, _, _)| *n).collect();
                    let hint = did_you_mean(&call.callee.name, names.iter().copied())
                        .unwrap_or_else(|| format!("the functions are {}", one_of(&names)));
                    self.report(
                        Diagnostic::error("E0409", format!("unknown function `{}`", call.callee.name))
                            .at(call.callee.span, "not a formula function")
                            .help(hint),
                    );
                    return None;
                };
                if call.args.len() != arity {
                    let s = if arity == 1 { "" } else { "s" };
                    self.report(
                        Diagnostic::error(
                            "E0406",
                            format!(
                                "`{}` takes {arity} argument{s}, found {}",
                                call.callee.name,
                                call.args.len()
                            ),
                        )
                        .at(call.span, format!("expected {arity} argument{s}")),
                    );
                    return None;
                }
                if let Some(named) = call.args.iter().find_map(|a| a.name.as_ref()) {
                    self.report(
                        Diagnostic::error("E0406", format!("`{}` takes positional arguments", call.callee.name))
                            .at(named.span, "no names here"),
                    );
                    return None;
                }
                if matches!(function, Function::Delta | Function::Prev) {
                    let arg = &call.args[0].value;
                    let is_signal =
                        matches!(&arg.kind, ExprKind::Name(n) if self.registry.all_signals().contains(&n.as_str()));
                    if !is_signal {
                        self.report(
                            Diagnostic::error("E0405", format!("`{}` needs a signal", call.callee.name))
                                .at(arg.span, "not a signal name")
                                .help(format!("for example `{}(goal_distance)`", call.callee.name)),
                        );
                        return None;
                    }
                }
                let mut args = Vec::new();
                let mut ok = true;
                for a in &call.args {
                    match self.formula(m, &a.value, signals) {
                        Some((f, ty)) => {
                            ok &= self.expect_ty(&a.value, ty, FTy::Num, &format!("`{}`", call.callee.name));
                            args.push(f);
                        }
                        None => ok = false,
                    }
                }
                ok.then_some((Formula::Call(function, args), FTy::Num))
            }
            _ => {
                self.report(
                    Diagnostic::error("E0405", format!("{} cannot appear in a reward formula", super::value::describe_expr(e)))
                        .at(e.span, "not a number or condition")
                        .help("formulas use numbers, signals, arithmetic, comparisons, `and`/`or`/`not`, `if … then … else` and functions"),
                );
                None
            }
        }
    }

    fn expect_ty(&mut self, e: &Expr, found: FTy, expected: FTy, context: &str) -> bool {
        if found == expected {
            return true;
        }
        self.report(
            Diagnostic::error(
                "E0405",
                format!("{context} needs {}, found {}", expected.describe(), found.describe()),
            )
            .at(e.span, format!("this is {}", found.describe())),
        );
        false
    }

    // ------------------------------------------------------------ agents

    fn agent(&mut self, m: usize, def: &Def, doc: Option<String>) -> Option<spec::Agent> {
        let fields = self.fields(
            def,
            &["policy", "navigator", "planner", "order", "load", "freeze"],
            &[Form::Pretrain],
            "an agent has the stages `policy:` or `navigator:`, `pretrain:`, `planner:`, `order:`, and `load:`, `freeze:`",
        );
        let mut ok = true;
        let mut component = |checker: &mut Self, key: &str, family: Family| -> Option<Component> {
            let e = fields.get(key)?.clone();
            let c = checker.component(m, &e, family);
            ok &= c.is_some();
            c
        };
        let policy = component(self, "policy", Family::Learner);
        let navigator = component(self, "navigator", Family::Learner);
        let planner = component(self, "planner", Family::Planner);
        let order = component(self, "order", Family::Orderer);
        let load = match fields.get("load").cloned() {
            Some(e) => {
                let s = self.string(m, &e);
                ok &= s.is_some();
                s
            }
            None => None,
        };
        let freeze = match fields.get("freeze").cloned() {
            Some(e) => match self.value(m, &e, &Ty::Bool) {
                Some(Value::Bool(b)) => b,
                _ => {
                    ok = false;
                    false
                }
            },
            None => false,
        };
        let mut pretrain = None;
        let mut pretrain_span = None;
        for entry in &def.body {
            let EntryKind::Pretrain { amount, env } = &entry.kind else {
                continue;
            };
            if let Some(first) = pretrain_span {
                self.report(
                    Diagnostic::error("E0215", "`pretrain` is given twice")
                        .at(entry.span, "given again here")
                        .also(first, "first given here"),
                );
                ok = false;
                continue;
            }
            pretrain_span = Some(entry.span);
            let episodes = self.count(m, amount, ast::Unit::Episodes);
            let env = self.reference(m, env, DefKind::Env);
            match (episodes, env) {
                (Some(episodes), Some(env)) => {
                    pretrain = Some((
                        spec::Pretrain {
                            episodes,
                            env: self.id(env),
                        },
                        env,
                        entry.span,
                    ))
                }
                _ => ok = false,
            }
        }
        let key = |k: &str| fields.key_span(k).unwrap_or(def.name.span);
        let name = &def.name.name;
        match (fields.get("policy").is_some(), fields.get("navigator").is_some()) {
            (true, true) => {
                self.report(
                    Diagnostic::error("E0501", format!("agent `{name}` has both `policy` and `navigator`"))
                        .at(key("navigator"), "navigator")
                        .also(key("policy"), "policy")
                        .help("`policy` is chained by a `planner`; `navigator` reaches targets in the order an `order:` stage picks; keep one"),
                );
                ok = false;
            }
            (false, false) => {
                self.report(
                    Diagnostic::error("E0501", format!("agent `{name}` has no learner"))
                        .at(def.name.span, "needs `policy:` or `navigator:`")
                        .help("add e.g. `policy: dqn(hidden: [64, 64])`"),
                );
                ok = false;
            }
            _ => {}
        }
        if fields.get("planner").is_some() && fields.get("policy").is_none() && fields.get("navigator").is_some() {
            self.report(
                Diagnostic::error("E0502", format!("agent `{name}` has a planner but no `policy`"))
                    .at(key("planner"), "a planner chains a `policy`")
                    .help("rename `navigator:` to `policy:`"),
            );
            ok = false;
        }
        if fields.get("order").is_some() && fields.get("navigator").is_none() && fields.get("policy").is_some() {
            self.report(
                Diagnostic::error("E0503", format!("agent `{name}` has an order but no `navigator`"))
                    .at(key("order"), "an order stage drives a `navigator`")
                    .help("rename `policy:` to `navigator:`"),
            );
            ok = false;
        }
        // The learner must be able to act in its pretraining env.
        let learner = policy.as_ref().or(navigator.as_ref());
        if let (Some(learner), Some((_, env, span))) = (learner, &pretrain) {
            ok &= self.actions_fit(learner, *env, *span, "pretrains in");
        }
        ok.then(|| spec::Agent {
            doc,
            policy,
            navigator,
            pretrain: pretrain.map(|(p, _, _)| p),
            planner,
            order,
            load,
            freeze,
        })
    }

    /// A discrete learner in a continuous env (or the reverse) is an error.
    fn actions_fit(&mut self, learner: &Component, env: Binding, span: Span, verb: &str) -> bool {
        let Some(Some(e)) = self.lowered.envs.get(&env).cloned() else {
            return true;
        };
        let (Some(wants), Some(has)) = (learner_actions(&learner.name), env_discrete(&e)) else {
            return true;
        };
        if wants == has {
            return true;
        }
        let kind = |d: bool| if d { "discrete" } else { "continuous" };
        let env_name = self.item(env).name().map(|n| n.name.clone()).unwrap_or_default();
        let fix = if wants {
            "use `sac`, `ppo` or `a2c`"
        } else {
            "use `dqn`, `c51`, `ppo` or `a2c`"
        };
        self.report(
            Diagnostic::error(
                "E0601",
                format!(
                    "`{}` needs {} actions, but env `{env_name}` ({}) has {} actions",
                    learner.name,
                    kind(wants),
                    e.kind.name,
                    kind(has)
                ),
            )
            .at(span, format!("{verb} `{env_name}`"))
            .help(format!("for a {} env, {fix}", kind(has))),
        );
        false
    }

    // ------------------------------------------------------------ experiments

    fn experiment(&mut self, m: usize, def: &Def, doc: Option<String>) -> Option<spec::Experiment> {
        let fields = self.fields(
            def,
            &["env", "rewards", "agents", "seeds", "budget", "output"],
            &[Form::Every, Form::Publish],
            "an experiment has `env:`, `rewards:`, `agents:`, `seeds:`, `budget:`, `every N steps: …`, `output:` and `publish:`",
        );
        let mut ok = true;
        let env = self
            .require(def, &fields, "env", "grid")
            .and_then(|e| self.reference(m, &e, DefKind::Env));
        ok &= env.is_some();
        let rewards = fields.get("rewards").cloned().and_then(|e| {
            let r = self.reference(m, &e, DefKind::Rewards);
            ok &= r.is_some();
            r
        });
        let mut agents = Vec::new();
        match self.require(def, &fields, "agents", "[rgl]") {
            Some(e) => match &e.kind {
                ExprKind::List(items) if !items.is_empty() => {
                    let mut seen: HashMap<Binding, Span> = HashMap::new();
                    for item in items {
                        match self.reference(m, item, DefKind::Agent) {
                            Some(b) => {
                                if let Some(first) = seen.get(&b) {
                                    self.report(
                                        Diagnostic::error(
                                            "E0605",
                                            format!("agent `{}` is listed twice", self.sources.text(item.span)),
                                        )
                                        .at(item.span, "again here")
                                        .also(*first, "first here"),
                                    );
                                    ok = false;
                                } else {
                                    seen.insert(b, item.span);
                                    agents.push((b, item.span));
                                }
                            }
                            None => ok = false,
                        }
                    }
                }
                ExprKind::List(_) => {
                    self.report(
                        Diagnostic::error("E0604", "an experiment needs at least one agent").at(e.span, "empty list"),
                    );
                    ok = false;
                }
                _ => {
                    if let Some(b) = self.reference(m, &e, DefKind::Agent) {
                        agents.push((b, e.span));
                    } else {
                        ok = false;
                    }
                }
            },
            None => ok = false,
        }
        let seeds = match fields.get("seeds").cloned() {
            Some(e) => match self.int_set(m, &e) {
                Some(s) => s.into_iter().map(|n| n as u64).collect(),
                None => {
                    ok = false;
                    Vec::new()
                }
            },
            None => vec![0],
        };
        let budget = self
            .require(def, &fields, "budget", "100_000 steps")
            .and_then(|e| self.count(m, &e, ast::Unit::Steps));
        ok &= budget.is_some();
        let output = fields.get("output").cloned().and_then(|e| {
            let s = self.string(m, &e);
            ok &= s.is_some();
            s
        });
        let mut schedules = Vec::new();
        let mut publish = None;
        for entry in &def.body {
            match &entry.kind {
                EntryKind::Every { period, action } => {
                    let every = self.count(m, period, ast::Unit::Steps);
                    if every == Some(0) {
                        self.report(
                            Diagnostic::error("E0204", "a schedule period must be at least 1 step")
                                .at(period.span, "zero"),
                        );
                        ok = false;
                    }
                    let action = self.action(m, action);
                    match (every, action) {
                        (Some(every), Some(action)) if every > 0 => schedules.push(spec::Schedule {
                            every_steps: every,
                            action,
                        }),
                        _ => ok = false,
                    }
                }
                EntryKind::Publish { key, every } => {
                    if publish.is_some() {
                        self.report(
                            Diagnostic::error("E0215", "`publish` is given twice").at(entry.span, "given again here"),
                        );
                        ok = false;
                        continue;
                    }
                    let key = self.string(m, key);
                    let every = match every {
                        Some(e) => match self.count(m, e, ast::Unit::Steps) {
                            Some(0) => {
                                self.report(
                                    Diagnostic::error("E0204", "a publishing period must be at least 1 step")
                                        .at(e.span, "zero"),
                                );
                                None
                            }
                            Some(n) => Some(Some(n)),
                            None => None,
                        },
                        None => Some(None),
                    };
                    match (key, every) {
                        (Some(key), Some(every_steps)) => publish = Some(spec::Publish { key, every_steps }),
                        _ => ok = false,
                    }
                }
                _ => {}
            }
        }
        // Cross-item checks against the env's kind.
        if let Some(env) = env {
            let env_field = fields.key_span("env").unwrap_or(def.name.span);
            if let Some(r) = rewards {
                ok &= self.rewards_fit(r, env, fields.key_span("rewards").unwrap_or(def.name.span));
            }
            for (agent, span) in &agents {
                let learner = match self.lowered.agents.get(agent) {
                    Some(Some(a)) => a.policy.clone().or(a.navigator.clone()),
                    _ => None,
                };
                if let Some(learner) = learner {
                    let _ = env_field;
                    ok &= self.actions_fit(&learner, env, *span, "runs in the experiment's env");
                }
            }
        }
        let env = env?;
        ok.then(|| spec::Experiment {
            doc,
            env: self.id(env),
            rewards: rewards.map(|r| self.id(r)),
            agents: agents.iter().map(|(b, _)| self.id(*b)).collect(),
            seeds,
            budget_steps: budget.unwrap_or(0),
            schedules,
            output,
            publish,
        })
    }

    fn action(&mut self, m: usize, action: &ast::Action) -> Option<spec::Action> {
        match action.verb.name.as_str() {
            "evaluate" => {
                let Some(arg) = &action.argument else {
                    self.report(
                        Diagnostic::error("E0602", "`evaluate` needs a metric")
                            .at(action.span, "evaluate what?")
                            .help("for example `evaluate accuracy(goals: 30)`"),
                    );
                    return None;
                };
                self.component(m, arg, Family::Metric).map(spec::Action::Evaluate)
            }
            "snapshot" => match &action.argument {
                Some(Expr {
                    kind: ExprKind::Name(n),
                    ..
                }) if n == "graph" => Some(spec::Action::SnapshotGraph),
                Some(arg) => {
                    self.report(
                        Diagnostic::error("E0602", "`snapshot` takes `graph`").at(arg.span, "expected `graph`"),
                    );
                    None
                }
                None => {
                    self.report(
                        Diagnostic::error("E0602", "`snapshot` needs `graph`")
                            .at(action.span, "write `snapshot graph`"),
                    );
                    None
                }
            },
            other => {
                let hint = did_you_mean(other, ["evaluate", "snapshot"])
                    .unwrap_or_else(|| "the actions are `evaluate METRIC` and `snapshot graph`".into());
                self.report(
                    Diagnostic::error("E0603", format!("unknown action `{other}`"))
                        .at(action.verb.span, "not a schedule action")
                        .help(hint),
                );
                None
            }
        }
    }

    /// Every event and signal a rewards item uses must come from the env's kind.
    fn rewards_fit(&mut self, rewards: Binding, env: Binding, use_span: Span) -> bool {
        let (Some(Some(r)), Some(Some(e))) = (
            self.lowered.rewards.get(&rewards).cloned(),
            self.lowered.envs.get(&env).cloned(),
        ) else {
            return true;
        };
        let registry = self.registry;
        let Some(signature) = registry.find(Family::Env, &e.kind.name) else {
            return true;
        };
        let env_name = self.item(env).name().map(|n| n.name.clone()).unwrap_or_default();
        let mut ok = true;
        for (event, span) in &r.events {
            let fits = signature.events.iter().any(|s| {
                s.name == event.name
                    && event.object.as_deref().is_none_or(|o| s.objects.contains(&o))
                    && event.arg.as_deref().is_none_or(|a| s.args.contains(&a))
                    && event.at.as_deref().is_none_or(|a| s.at.contains(&a))
            });
            if !fits {
                let text = self.sources.text(*span).to_string();
                let forms: Vec<String> = signature.events.iter().map(event_form).collect();
                self.report(
                    Diagnostic::error("E0403", format!("`{}` envs never emit `{text}`", e.kind.name))
                        .at(*span, "this rule would never fire")
                        .also(use_span, format!("these rewards are used with env `{env_name}`"))
                        .help(format!("`{}` emits {}", e.kind.name, one_of(&forms))),
                );
                ok = false;
            }
        }
        for (signal, span) in &r.signals {
            if !signature.signals.contains(&signal.as_str()) {
                self.report(
                    Diagnostic::error("E0408", format!("`{}` envs have no signal `{signal}`", e.kind.name))
                        .at(*span, "not provided by this env")
                        .also(use_span, format!("these rewards are used with env `{env_name}`"))
                        .help(format!("`{}` provides {}", e.kind.name, one_of(&signature.signals))),
                );
                ok = false;
            }
        }
        ok
    }
}

fn event_form(s: &EventSig) -> String {
    let mut form = s.name.to_string();
    if !s.objects.is_empty() {
        form.push(' ');
        form.push_str(&s.objects.join("|"));
    }
    if !s.args.is_empty() {
        form.push_str(&format!("({})", s.args.join("|")));
    }
    if !s.at.is_empty() {
        form.push_str(&format!(" at {}", s.at.join("|")));
    }
    form
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum FTy {
    Num,
    Bool,
}

impl FTy {
    fn describe(self) -> &'static str {
        match self {
            FTy::Num => "a number",
            FTy::Bool => "a condition",
        }
    }
}

fn spec_op(op: BinaryOp) -> spec::BinaryOp {
    match op {
        BinaryOp::Or => spec::BinaryOp::Or,
        BinaryOp::And => spec::BinaryOp::And,
        BinaryOp::Eq => spec::BinaryOp::Eq,
        BinaryOp::Ne => spec::BinaryOp::Ne,
        BinaryOp::Lt => spec::BinaryOp::Lt,
        BinaryOp::Le => spec::BinaryOp::Le,
        BinaryOp::Gt => spec::BinaryOp::Gt,
        BinaryOp::Ge => spec::BinaryOp::Ge,
        BinaryOp::Add => spec::BinaryOp::Add,
        BinaryOp::Sub => spec::BinaryOp::Sub,
        BinaryOp::Mul => spec::BinaryOp::Mul,
        BinaryOp::Div => spec::BinaryOp::Div,
        BinaryOp::Rem => spec::BinaryOp::Rem,
    }
}

/// Every name an expression mentions (for the let graph).
fn collect_names(e: &Expr, out: &mut Vec<String>) {
    let mut stack = vec![e];
    while let Some(e) = stack.pop() {
        match &e.kind {
            ExprKind::Name(n) => out.push(n.clone()),
            ExprKind::List(items) | ExprKind::Tuple(items) => stack.extend(items),
            ExprKind::Call(c) => stack.extend(c.args.iter().map(|a| &a.value)),
            ExprKind::Unary(_, a) | ExprKind::Count(a, _) => stack.push(a),
            ExprKind::Binary(_, a, b) | ExprKind::Range(a, b) => {
                stack.push(a);
                stack.push(b);
            }
            ExprKind::If(a, b, c) => {
                stack.push(a);
                stack.push(b);
                stack.push(c);
            }
            _ => {}
        }
    }
}
