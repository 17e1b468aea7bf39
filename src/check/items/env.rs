//! Lowering envs: the kind's arguments, and the checks against the maze
//! an env runs in.

use crate::check::{Binding, Checker};
use crate::diag::Diagnostic;
use crate::registry::Family;
use crate::span::Span;
use crate::spec::{self, Value};
use crate::syntax::ast::{self, Def, EntryKind};

impl Checker<'_> {
    pub(super) fn env(&mut self, m: usize, def: &Def, doc: Option<String>) -> Option<spec::Env> {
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
                        format!("{} cannot appear in an env", crate::check::value::a(&other.describe())),
                    )
                    .at(entry.span, "not allowed here")
                    .help(self.registry.item(crate::registry::Item::Env).hint),
                ),
            }
        }
        let kind = self.component_call(m, &call.callee, &args, call.span, Family::Env)?;
        let env = spec::Env { doc, kind };
        let fits = self.goal_fits(def, &args, &env) & self.view_is_odd(def, &args, &env);
        (self.env_needs(def, &args, &env) && fits).then_some(env)
    }

    /// A goal given as an observation kind needs that observation:
    /// `pinball`'s `goal: pixels` is the image `observation: pixels(…)` draws.
    fn goal_fits(&mut self, def: &Def, args: &[ast::Arg], env: &spec::Env) -> bool {
        let word = |key: &str| match env.kind.params.get(key) {
            Some(Value::Call(c)) => Some(c.name.as_str()),
            _ => None,
        };
        if env.kind.name != "pinball" || word("goal") != Some("pixels") || word("observation") == Some("pixels") {
            return true;
        }
        let goal = arg_span(args, "goal").unwrap_or(def.name.span);
        let mut d = Diagnostic::error(
            "E0219",
            format!(
                "env `{}` has `goal: pixels` but observes `{}`: a pixel goal is an image of the ball, drawn as the pixel observation is",
                def.name.name,
                word("observation").unwrap_or("state")
            ),
        )
        .at(goal, "an image goal");
        if let Some(obs) = arg_span(args, "observation") {
            d = d.also(obs, "not an image");
        }
        self.report(d.help("add `observation: pixels(64, 64)`, or use `goal: position`"));
        false
    }

    /// `grid_world`'s `egocentric_view(size)` is centred on the agent's
    /// column, so its side is odd (MiniGrid's rule).
    fn view_is_odd(&mut self, def: &Def, args: &[ast::Arg], env: &spec::Env) -> bool {
        let Some(Value::Call(view)) = env.kind.params.get("observation") else {
            return true;
        };
        let size = match view.params.get("size") {
            Some(Value::Int(n)) => *n,
            _ => return true,
        };
        if env.kind.name != "grid_world" || view.name != "egocentric_view" || size % 2 == 1 {
            return true;
        }
        let at = arg_span(args, "observation").unwrap_or(def.name.span);
        self.report(
            Diagnostic::error(
                "E0220",
                format!(
                    "env `{}` has `egocentric_view({size})`: the view's side must be odd",
                    def.name.name
                ),
            )
            .at(at, "an even side")
            .help(format!(
                "the view is centred on the agent's column; use `egocentric_view({})` or `egocentric_view({})`",
                size - 1,
                size + 1
            )),
        );
        false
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
        let span_of = |key: &str| -> Span { arg_span(args, key).unwrap_or(def.name.span) };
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
            let tiles = crate::registry::Registry::get()
                .env(&env.kind.name)
                .is_some_and(|d| d.positions == crate::registry::Positions::Tiles);
            let (mx, my, what) = if tiles {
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

/// The span of the named argument `key` among an env's arguments.
fn arg_span(args: &[ast::Arg], key: &str) -> Option<Span> {
    args.iter()
        .find(|a| a.name.as_ref().is_some_and(|n| n.name == key))
        .map(|a| a.span())
}
