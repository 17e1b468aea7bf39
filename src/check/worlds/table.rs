//! Lowering pinball tables: the ball, target, starts and polygons, checked
//! against the rules of [`crate::world::pinball::table_faults`] (the same
//! rules a hand-edited spec meets), each fault located at its line.

use crate::check::Checker;
use crate::diag::Diagnostic;
use crate::registry::Ty;
use crate::span::Span;
use crate::spec::{self, Point, Value};
use crate::syntax::ast::{Def, EntryKind, Expr, ExprKind};
use crate::world::pinball::{table_faults, Part};

fn number(v: &Value) -> f64 {
    match v {
        Value::Float(x) => *x,
        Value::Int(n) => *n as f64,
        _ => f64::NAN,
    }
}

fn points(v: &Value) -> Vec<Point> {
    match v {
        Value::List(items) => items
            .iter()
            .filter_map(|p| match p {
                Value::Point(x, y) => Some(Point { x: *x, y: *y }),
                _ => None,
            })
            .collect(),
        _ => Vec::new(),
    }
}

/// The span of element `k` of a list literal, else of the whole expression.
fn element_span(e: &Expr, k: usize) -> Span {
    match &e.kind {
        ExprKind::List(items) => items.get(k).map_or(e.span, |x| x.span),
        _ => e.span,
    }
}

impl Checker<'_> {
    pub(in crate::check) fn table(&mut self, m: usize, def: &Def, doc: Option<String>) -> Option<spec::Table> {
        let name = def.name.name.clone();
        let syntax = self.registry.syntax.item(crate::registry::Item::Table).clone();
        let fields = self.fields_of(def);
        let ball_e = self.require(def, &fields, "ball", "0.015");
        let target_e = self.require(def, &fields, "target", "(0.5, 0.06, 0.04)");
        let start_e = self.require(def, &fields, "start", "[(0.055, 0.95)]");
        let ty = |key: &str| syntax.field_ty(key).cloned().unwrap_or(Ty::Point);
        let ball = match &ball_e {
            Some(e) => self.value(m, e, &ty("ball")).map(|v| number(&v)),
            None => None,
        };
        let target = match &target_e {
            Some(e) => self.value(m, e, &ty("target")),
            None => None,
        };
        let starts = match &start_e {
            Some(e) => self.value(m, e, &ty("start")).map(|v| points(&v)),
            None => None,
        };
        let mut ok = true;
        // each polygon with its line and its list of points
        let mut polygons = Vec::new();
        let mut lines: Vec<(Span, Expr)> = Vec::new();
        for entry in &def.body {
            if let EntryKind::Polygon { points: e } = &entry.kind {
                match self.value(m, e, &Ty::PointList { min_len: 0 }) {
                    Some(v) => {
                        polygons.push(points(&v));
                        lines.push((entry.span, e.clone()));
                    }
                    None => ok = false,
                }
            }
        }
        let (Some(ball), Some(Value::List(t)), Some(starts)) = (ball, target, starts) else {
            return None;
        };
        let [x, y, r] = t.as_slice() else {
            return None;
        };
        let table = spec::Table {
            doc,
            ball,
            target: Point {
                x: number(x),
                y: number(y),
            },
            target_radius: number(r),
            starts,
            polygons,
        };
        if !ok {
            return None;
        }
        let faults = table_faults(&table);
        for f in &faults {
            let (span, label) = match f.part {
                Part::Ball => (
                    ball_e.as_ref().map_or(def.name.span, |e| e.span),
                    "the ball".to_string(),
                ),
                Part::Target => (
                    target_e.as_ref().map_or(def.name.span, |e| e.span),
                    "the target".to_string(),
                ),
                Part::Start(k) => (
                    start_e.as_ref().map_or(def.name.span, |e| element_span(e, k)),
                    "this start".to_string(),
                ),
                Part::Polygon(k, point) => match (lines.get(k), point) {
                    (Some((_, e)), Some(i)) => (element_span(e, i), "this point".to_string()),
                    (Some((line, _)), None) => (*line, "this polygon".to_string()),
                    (None, _) => (def.name.span, "a polygon".to_string()),
                },
            };
            let mut d = Diagnostic::error(f.code, format!("table `{name}`: {}", f.message))
                .at(span, label)
                .help(f.help);
            // a start or target against a polygon: show the polygon too
            if let Some(k) = f.against {
                if let Some((line, _)) = lines.get(k) {
                    d = d.also(*line, "this polygon");
                }
            }
            self.report(d);
        }
        faults.is_empty().then_some(table)
    }
}
