//! Lowering items: the driver (phase order, let cycles, item bodies) and
//! the pipeline items — envs, agents, experiments. Worlds are in
//! [`super::worlds`], rewards in [`super::rewards`].

use std::collections::HashMap;

use super::value::Lookup;
use super::{Binding, Checker, Kind};
use crate::diag::{did_you_mean, one_of, Diagnostic};
use crate::registry::{Family, Ty};
use crate::span::Span;
use crate::spec::{self, Component, Value};
use crate::syntax::ast::{self, Def, DefKind, EntryKind, Expr, ExprKind};

/// The fields of an item body, checked for duplicates and unknown keys.
pub(super) struct Fields {
    map: HashMap<String, (Span, Expr)>,
}

impl Fields {
    pub fn get(&self, key: &str) -> Option<&Expr> {
        self.map.get(key).map(|(_, e)| e)
    }

    pub fn key_span(&self, key: &str) -> Option<Span> {
        self.map.get(key).map(|(s, _)| *s)
    }
}

/// Which statement forms an item allows, for "cannot appear here" errors.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum Form {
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
        self.check_unused_lets();
    }

    /// Lets nothing uses are still checked: their constant arithmetic must
    /// evaluate (a typo in an unused `let` is still a typo).
    fn check_unused_lets(&mut self) {
        let mut roots: Vec<(usize, Expr)> = Vec::new();
        for (m, module) in self.modules.iter().enumerate() {
            for (i, item) in module.items.iter().enumerate() {
                let b = Binding { module: m, item: i };
                let ast::ItemKind::Let { value, .. } = &item.kind else {
                    continue;
                };
                if self.used_lets.contains(&b) || self.cyclic_lets.contains(&b) {
                    continue;
                }
                let mut stack = vec![value];
                while let Some(e) = stack.pop() {
                    match &e.kind {
                        // `2 * n steps` is a count of the product `2 * n`
                        ExprKind::Binary(op, a, b) if op.is_arithmetic() && matches!(b.kind, ExprKind::Count(..)) => {
                            if let ExprKind::Count(inner, _) = &b.kind {
                                let product = Expr {
                                    kind: ExprKind::Binary(*op, a.clone(), inner.clone()),
                                    span: a.span.to(inner.span),
                                };
                                roots.push((m, product));
                            }
                        }
                        ExprKind::Binary(op, ..) if op.is_arithmetic() => roots.push((m, e.clone())),
                        ExprKind::Unary(ast::UnaryOp::Neg | ast::UnaryOp::Pos, _) => roots.push((m, e.clone())),
                        ExprKind::List(items) | ExprKind::Tuple(items) => stack.extend(items),
                        ExprKind::Call(c) => stack.extend(c.args.iter().map(|a| &a.value)),
                        ExprKind::Count(inner, _) => stack.push(inner),
                        ExprKind::Range(a, b) => {
                            stack.push(a);
                            stack.push(b);
                        }
                        _ => {}
                    }
                }
            }
        }
        for (m, e) in roots {
            self.number(m, &e);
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
    pub(super) fn fields(&mut self, def: &Def, allowed: &[&str], forms: &[Form], hint: &str) -> Fields {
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
                                    super::value::a(def.kind.noun()),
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
                                    super::value::a(def.kind.noun())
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

    pub(super) fn require(&mut self, def: &Def, fields: &Fields, key: &str, example: &str) -> Option<Expr> {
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
        self.env_needs(def, &args, &env).then_some(env)
    }

    /// Map-dependent env checks: `from_map` needs S/G tiles; `fixed` tiles
    /// lie in the maze.
    fn env_needs(&mut self, def: &Def, args: &[ast::Arg], env: &spec::Env) -> bool {
        let Some(Value::Ref(world)) = env.kind.params.get("world") else {
            return true;
        };
        let Some(b) = self.binding_of_id(world) else {
            return true;
        };
        let Some(Some(maze)) = self.lowered.mazes.get(&b).cloned() else {
            return true;
        };
        let world = self.item(b).name().map(|n| n.name.clone()).unwrap_or_default();
        let span_of = |key: &str| -> Span {
            args.iter()
                .find(|a| a.name.as_ref().is_some_and(|n| n.name == key))
                .map(|a| a.span())
                .unwrap_or(def.name.span)
        };
        let frame = match env.kind.params.get("frame") {
            Some(Value::Call(c)) => c.name.clone(),
            _ => "centered".to_string(),
        };
        let (w, h) = (f64::from(maze.width), f64::from(maze.height));
        let mut ok = true;
        for (key, glyph, have) in [
            ("start", "an `S`", !maze.starts.is_empty()),
            ("goals", "a `G`", !maze.goals.is_empty()),
        ] {
            let Some(Value::Call(c)) = env.kind.params.get(key) else {
                continue;
            };
            let field = if key == "start" { "start" } else { "goal" };
            if c.name == "from_map" && !have {
                let defaulted = !args.iter().any(|a| a.name.as_ref().is_some_and(|n| n.name == key));
                let label = if defaulted {
                    format!("`{key}: from_map` is the default")
                } else {
                    format!("`{key}: from_map`")
                };
                self.report(
                    Diagnostic::error(
                        "E0310",
                        format!(
                            "env `{}` takes its {field} from maze `{world}`, which has none",
                            def.name.name
                        ),
                    )
                    .at(span_of(key), label)
                    .help(format!(
                        "draw {glyph} tile or give `{field}: (x, y)` in the maze, or set `{key}: uniform_free` here"
                    )),
                );
                ok = false;
                continue;
            }
            if c.name != "fixed" {
                continue;
            }
            let get = |k: &str| match c.params.get(k) {
                Some(Value::Int(n)) => *n as f64,
                Some(Value::Float(x)) => *x,
                _ => 0.0,
            };
            let (x, y) = (get("x"), get("y"));
            // Grid envs name tiles (col, row); point envs name points in their frame.
            let (mx, my, what) = if env.kind.name == "grid_maze" {
                (x + 0.5, y + 0.5, "tiles are (column, row) from 0")
            } else if frame == "row_col" {
                (y, x, "points are (row, col) in the `row_col` frame")
            } else {
                (
                    x + w / 2.0,
                    h / 2.0 - y,
                    "points are in the centred frame: origin at the maze centre, y up",
                )
            };
            // Strictly inside the map, off every wall: a point on a wall or
            // the border could never move.
            let outside = !(mx > 0.0 && mx < w && my > 0.0 && my < h);
            let wall = !outside
                && match &maze.layout {
                    spec::Layout::Blocks { rows } => {
                        rows.get(my as usize).and_then(|r| r.as_bytes().get(mx as usize)) == Some(&b'#')
                    }
                    spec::Layout::Walls { segments } => segments.iter().any(|s| on_segment(mx, my, s)),
                };
            if outside || wall {
                let (code, why) = if outside {
                    (
                        "E0307",
                        format!("lies outside maze `{world}` ({} x {})", maze.width, maze.height),
                    )
                } else {
                    ("E0308", format!("is in a wall of maze `{world}`"))
                };
                self.report(
                    Diagnostic::error(code, format!("{field} ({x}, {y}) {why}"))
                        .at(span_of(key), "here")
                        .help(format!("{what}, and must be free")),
                );
                ok = false;
            }
        }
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

    // ------------------------------------------------------------ agents

    fn agent(&mut self, m: usize, def: &Def, doc: Option<String>) -> Option<spec::Agent> {
        let fields = self.fields(
            def,
            &["policy", "navigator", "planner", "order", "load", "freeze", "curriculum"],
            &[Form::Pretrain],
            "an agent has the stages `policy:` or `navigator:`, `pretrain:` (with `curriculum:`), `planner:`, `order:`, and `load:`, `freeze:`",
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
        let curriculum = component(self, "curriculum", Family::Curriculum);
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
                            curriculum: None,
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
        if curriculum.is_some() && pretrain.is_none() {
            self.report(
                Diagnostic::error("E0504", format!("agent `{name}` has a curriculum but no `pretrain:`"))
                    .at(key("curriculum"), "a curriculum shapes the pretraining goals")
                    .help("add e.g. `pretrain: 150 episodes in field`, or remove `curriculum:`"),
            );
            ok = false;
        }
        if let Some((p, _, _)) = &mut pretrain {
            p.curriculum = curriculum;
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

    /// An `exact` order refuses more targets than Held–Karp can take.
    fn order_fits(&mut self, agent: Binding, env: Binding, span: Span) -> bool {
        let Some(Some(order)) = self
            .lowered
            .agents
            .get(&agent)
            .map(|a| a.as_ref().and_then(|a| a.order.clone()))
        else {
            return true;
        };
        if order.name != "exact" {
            return true;
        }
        let Some(Some(e)) = self.lowered.envs.get(&env).cloned() else {
            return true;
        };
        let Some(Value::Ref(world)) = e.kind.params.get("world") else {
            return true;
        };
        let road = self
            .lowered
            .roads
            .iter()
            .find(|(b, _)| self.id(**b) == *world)
            .and_then(|(b, r)| r.clone().map(|r| (*b, r)));
        let Some((road_binding, road)) = road else {
            return true;
        };
        let count = match &road.targets {
            Some(Value::List(names)) => names.len(),
            Some(Value::Call(c)) if c.name == "pick" => match c.params.get("n") {
                Some(Value::Int(n)) => *n as usize,
                _ => 0,
            },
            _ => 0,
        };
        let max = crate::spec::MAX_EXACT;
        let agent_name = self.item(agent).name().map(|n| n.name.clone()).unwrap_or_default();
        let road_name = self
            .item(road_binding)
            .name()
            .map(|n| n.name.clone())
            .unwrap_or_default();
        // random(p:): the count is binomial; warn when more than `max` is within 4σ of the mean
        if let Some(Value::Call(c)) = &road.targets {
            if let (true, Some(Value::Float(p))) = (c.name == "random", c.params.get("p")) {
                let n = road.nodes.len() as f64;
                let (mean, sd) = (n * p, (n * p * (1.0 - p)).sqrt());
                if mean + 4.0 * sd > max as f64 {
                    self.report(
                        Diagnostic::warning(
                            "W0601",
                            format!(
                                "agent `{agent_name}` orders targets with `exact`, which takes at most {max}; \
                                 road `{road_name}` draws each of its {} nodes as a target with p {p}",
                                road.nodes.len()
                            ),
                        )
                        .at(span, format!("about {mean:.0} ± {sd:.0} targets an episode"))
                        .help(
                            "an episode with more stops the job with an error; \
                             use `aco(...)` or `nearest_neighbour(two_opt: true)`",
                        ),
                    );
                }
            }
        }
        if count <= max {
            return true;
        }
        self.report(
            Diagnostic::error(
                "E0606",
                format!(
                    "agent `{agent_name}` orders targets with `exact`, which takes at most {max}; \
                     road `{road_name}` has {count}"
                ),
            )
            .at(span, format!("runs on road `{road_name}` with {count} targets"))
            .help("use `aco(ants: 20, iterations: 100)` or `nearest_neighbour(two_opt: true)` for many targets"),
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
        let agents = match self.require(def, &fields, "agents", "[rgl]") {
            Some(e) => self.agent_list(m, &e),
            None => None,
        };
        ok &= agents.is_some();
        let agents = agents.unwrap_or_default();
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
        let budget = self.require(def, &fields, "budget", "100_000 steps").and_then(|e| {
            let n = self.count(m, &e, ast::Unit::Steps)?;
            if n == 0 {
                self.report(
                    Diagnostic::error("E0204", "a budget of 0 steps runs nothing")
                        .at(e.span, "must be at least 1 step"),
                );
                return None;
            }
            Some(n)
        });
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
                    let key_span = key.span;
                    let key = self.string(m, key).and_then(|k| match publish_key_fault(&k) {
                        None => Some(k),
                        Some(fault) => {
                            self.report(
                                Diagnostic::error("E0218", format!("`{k}` cannot be a publishing key: {fault}"))
                                    .at(key_span, "this key")
                                    .help(
                                        "a key is chunks joined by `/`, without wildcards, e.g. \"reach/four_rooms\"",
                                    ),
                            );
                            None
                        }
                    });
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
            match rewards {
                Some(r) => ok &= self.rewards_fit(r, env, fields.key_span("rewards").unwrap_or(def.name.span)),
                None => ok &= self.default_rewards_fit(env, def.name.span, env_field),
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
                ok &= self.order_fits(*agent, env, *span);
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

    /// `[a, b]` (or one name, or a let holding either) of distinct agents.
    fn agent_list(&mut self, m: usize, e: &Expr) -> Option<Vec<(Binding, Span)>> {
        if let ExprKind::Name(n) = &e.kind {
            if let Lookup::Found(b) = self.lookup(m, n) {
                if self.kind(b) == Kind::Let {
                    return self.through_let(b, e.span, |c, m, x| c.agent_list(m, x));
                }
            }
        }
        let items = match &e.kind {
            ExprKind::List(items) if items.is_empty() => {
                self.report(
                    Diagnostic::error("E0604", "an experiment needs at least one agent").at(e.span, "empty list"),
                );
                return None;
            }
            ExprKind::List(items) => items.clone(),
            _ => vec![e.clone()],
        };
        let mut ok = true;
        let mut agents: Vec<(Binding, Span)> = Vec::new();
        for item in &items {
            let Some(b) = self.reference(m, item, DefKind::Agent) else {
                ok = false;
                continue;
            };
            if let Some((_, first)) = agents.iter().find(|(x, _)| *x == b) {
                let first = *first;
                self.report(
                    Diagnostic::error(
                        "E0605",
                        format!("agent `{}` is listed twice", self.sources.text(item.span)),
                    )
                    .at(item.span, "again here")
                    .also(first, "first here"),
                );
                ok = false;
            } else {
                agents.push((b, item.span));
            }
        }
        ok.then_some(agents)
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
}

/// Whether (x, y) lies on the segment (within rounding).
fn on_segment(x: f64, y: f64, s: &spec::Segment) -> bool {
    let (ax, ay, bx, by) = (s.from.x, s.from.y, s.to.x, s.to.y);
    let (dx, dy) = (bx - ax, by - ay);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((x - ax) * dx + (y - ay) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (px, py) = (ax + t * dx - x, ay + t * dy - y);
    px * px + py * py < 1e-18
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

/// Why `key` cannot prefix zenoh keys (its chunks are joined by `/`, none
/// empty, none holding zenoh's wildcard or reserved characters).
fn publish_key_fault(key: &str) -> Option<&'static str> {
    if key.is_empty() {
        return Some("it is empty");
    }
    if key.starts_with('/') || key.ends_with('/') {
        return Some("it starts or ends with `/`");
    }
    if key.split('/').any(str::is_empty) {
        return Some("it has an empty chunk (`//`)");
    }
    if key.contains(['*', '$']) {
        return Some("it holds a wildcard (`*` or `$`)");
    }
    if key.contains(['?', '#']) {
        return Some("zenoh reserves `?` and `#`");
    }
    None
}
