//! Typed values: an expression checked against a registry [`Ty`], with
//! `let`s expanded and constant arithmetic evaluated.
//!
//! Names and lets are resolved in [`names`], constant numbers and counts
//! evaluated in [`number`], registered components and their arguments
//! matched in [`component`]; [`text`] words the messages.

mod component;
mod names;
mod number;
mod text;

pub use names::Lookup;
pub use number::Num;
pub use text::{a, describe_expr};

use component::callee_of;

use super::Checker;
use crate::diag::{did_you_mean, one_of, Diagnostic};
use crate::registry::{ItemRef, Ty, Variant};
use crate::spec::{Component, Unit, Value};
use crate::syntax::ast::{self, DefKind, Expr, ExprKind};

pub fn item_ref_kind(r: ItemRef) -> DefKind {
    match r {
        ItemRef::Maze => DefKind::Maze,
        ItemRef::Road => DefKind::Road,
        ItemRef::Arena => DefKind::Arena,
        ItemRef::Table => DefKind::Table,
        ItemRef::Env => DefKind::Env,
        ItemRef::Rewards => DefKind::Rewards,
        ItemRef::Agent => DefKind::Agent,
    }
}

pub fn unit_of(unit: ast::Unit) -> Unit {
    match unit {
        ast::Unit::Steps => Unit::Steps,
        ast::Unit::Episodes => Unit::Episodes,
    }
}

impl Checker<'_> {
    /// Check `e` against `ty` and lower it.
    pub fn value(&mut self, m: usize, e: &Expr, ty: &Ty) -> Option<Value> {
        // Names are words for word-like types; elsewhere they are lets.
        let wordy = matches!(
            ty,
            Ty::Choice(_) | Ty::Component(_) | Ty::Words(_) | Ty::Names | Ty::Ref(_) | Ty::RefList(_) | Ty::Either(..)
        );
        if let Some(b) = self.let_of(m, e) {
            let word_match = match (ty, &e.kind) {
                (Ty::Choice(vs), ExprKind::Name(n)) => vs.iter().any(|v| v.name == n),
                (Ty::Component(f), ExprKind::Name(n)) => self.registry.find(*f, n).is_some(),
                _ => false,
            };
            if !wordy || !word_match {
                return self.through_let(b, e.span, |c, m, x| c.value(m, x, ty));
            }
        }
        match ty {
            Ty::Int { min, max } => self.int_in(m, e, *min, *max).map(Value::Int),
            Ty::Float { min, max } => self.float_in(m, e, *min, *max).map(Value::Float),
            Ty::Bool => match &e.kind {
                ExprKind::Bool(b) => Some(Value::Bool(*b)),
                _ => {
                    self.mismatch(e, "`true` or `false`");
                    None
                }
            },
            Ty::Str => self.string(m, e).map(Value::Str),
            Ty::Point => self.point(m, e).map(|(x, y)| Value::Point(x, y)),
            Ty::Size => {
                let (w, h) = self.point(m, e)?;
                if w <= 0.0 || h <= 0.0 {
                    self.report(
                        Diagnostic::error("E0204", format!("a size must be positive, found ({w}, {h})"))
                            .at(e.span, "not a positive size"),
                    );
                    return None;
                }
                Some(Value::Point(w, h))
            }
            Ty::Disc => {
                let ExprKind::Tuple(items) = &e.kind else {
                    self.mismatch(e, "a disc `(x, y, radius)`");
                    return None;
                };
                if items.len() != 3 {
                    self.mismatch(e, "a disc `(x, y, radius)`");
                    return None;
                }
                let x = self.number(m, &items[0]);
                let y = self.number(m, &items[1]);
                let r = self.float_in(m, &items[2], f64::MIN_POSITIVE, f64::MAX);
                let (x, y, r) = (x?.as_f64(), y?.as_f64(), r?);
                Some(Value::List(vec![Value::Float(x), Value::Float(y), Value::Float(r)]))
            }
            Ty::PointList { min_len } => {
                let ExprKind::List(items) = &e.kind else {
                    self.mismatch(e, "a list of points `[(x, y), …]`");
                    return None;
                };
                if items.len() < *min_len {
                    self.report(
                        Diagnostic::error(
                            "E0204",
                            format!("expected at least {min_len} point(s), found {}", items.len()),
                        )
                        .at(e.span, "too short"),
                    );
                    return None;
                }
                let points: Vec<Option<Value>> = items
                    .iter()
                    .map(|x| self.point(m, x).map(|(x, y)| Value::Point(x, y)))
                    .collect();
                points.into_iter().collect::<Option<Vec<_>>>().map(Value::List)
            }
            Ty::IntList { min_len } => {
                let ExprKind::List(items) = &e.kind else {
                    self.mismatch(e, "a list of integers such as `[64, 64]`");
                    return None;
                };
                if items.len() < *min_len {
                    self.report(
                        Diagnostic::error("E0204", format!("expected at least {min_len} element(s)"))
                            .at(e.span, "too short"),
                    );
                    return None;
                }
                let values: Vec<Option<Value>> = items
                    .iter()
                    .map(|x| self.int_in(m, x, 1, 1 << 20).map(Value::Int))
                    .collect();
                values.into_iter().collect::<Option<Vec<_>>>().map(Value::List)
            }
            Ty::Count(unit) => self.count(m, e, ast_unit(*unit)).map(|n| Value::Count(n, *unit)),
            Ty::FloatRange { min, max } => {
                let ExprKind::Range(a, b) = &e.kind else {
                    self.mismatch(e, "a range `a..b`");
                    return None;
                };
                let lo = self.float_in(m, a, *min, *max);
                let hi = self.float_in(m, b, *min, *max);
                let (lo, hi) = (lo?, hi?);
                if lo >= hi {
                    self.report(
                        Diagnostic::error("E0204", format!("empty range {lo}..{hi}"))
                            .at(e.span, "the start must be below the end"),
                    );
                    return None;
                }
                Some(Value::Range(lo, hi))
            }
            Ty::IntSet => self
                .int_set(m, e)
                .map(|v| Value::List(v.into_iter().map(Value::Int).collect())),
            Ty::Ref(r) => self.reference(m, e, item_ref_kind(*r)).map(|b| Value::Ref(self.id(b))),
            Ty::RefList(r) => {
                let ExprKind::List(items) = &e.kind else {
                    self.mismatch(e, &format!("a list of {} names", r.describe()));
                    return None;
                };
                let refs: Vec<Option<Value>> = items
                    .iter()
                    .map(|x| self.reference(m, x, item_ref_kind(*r)).map(|b| Value::Ref(self.id(b))))
                    .collect();
                refs.into_iter().collect::<Option<Vec<_>>>().map(Value::List)
            }
            Ty::Words(allowed) => {
                let ExprKind::List(items) = &e.kind else {
                    self.mismatch(e, &ty.describe());
                    return None;
                };
                let mut out = Vec::new();
                let mut ok = true;
                for x in items {
                    match &x.kind {
                        ExprKind::Name(n) if allowed.contains(&n.as_str()) => out.push(Value::Word(n.clone())),
                        ExprKind::Name(n) => {
                            let hint = did_you_mean(n, allowed.iter().copied());
                            self.report(
                                Diagnostic::error("E0203", format!("unknown word `{n}`"))
                                    .at(x.span, format!("expected {}", one_of(allowed)))
                                    .maybe_help(hint),
                            );
                            ok = false;
                        }
                        _ => {
                            self.mismatch(x, &one_of(allowed));
                            ok = false;
                        }
                    }
                }
                ok.then_some(Value::List(out))
            }
            Ty::Names => {
                let ExprKind::List(items) = &e.kind else {
                    self.mismatch(e, "a list of names");
                    return None;
                };
                let mut out = Vec::new();
                for x in items {
                    match &x.kind {
                        ExprKind::Name(n) => out.push(Value::Word(n.clone())),
                        _ => {
                            self.mismatch(x, "a name");
                            return None;
                        }
                    }
                }
                Some(Value::List(out))
            }
            Ty::Choice(variants) => self.choice(m, e, variants),
            Ty::Component(family) => self.component(m, e, *family).map(Value::Call),
            Ty::Either(a, b) => {
                let first = if shape_fits(a, e) { a } else { b };
                self.value(m, e, first)
            }
            Ty::List(inner) => {
                let ExprKind::List(items) = &e.kind else {
                    self.mismatch(e, &ty.describe());
                    return None;
                };
                let values: Vec<Option<Value>> = items.iter().map(|x| self.value(m, x, inner)).collect();
                values.into_iter().collect::<Option<Vec<Value>>>().map(Value::List)
            }
        }
    }

    /// `0..10` or `[1, 2, 3]`.
    pub fn int_set(&mut self, m: usize, e: &Expr) -> Option<Vec<i64>> {
        if let Some(b) = self.let_of(m, e) {
            return self.through_let(b, e.span, |c, m, x| c.int_set(m, x));
        }
        match &e.kind {
            ExprKind::Range(a, b) => {
                let lo = self.int_in(m, a, 0, i64::from(u32::MAX));
                let hi = self.int_in(m, b, 0, i64::from(u32::MAX));
                let (lo, hi) = (lo?, hi?);
                if lo >= hi {
                    self.report(
                        Diagnostic::error("E0204", format!("empty range {lo}..{hi}"))
                            .at(e.span, "the end is exclusive: `0..10` is 0 to 9"),
                    );
                    return None;
                }
                if hi - lo > 100_000 {
                    self.report(
                        Diagnostic::error("E0204", format!("{} seeds is too many", hi - lo))
                            .at(e.span, "at most 100000"),
                    );
                    return None;
                }
                Some((lo..hi).collect())
            }
            ExprKind::List(items) if !items.is_empty() => {
                let values: Vec<Option<i64>> = items
                    .iter()
                    .map(|x| self.int_in(m, x, 0, i64::from(u32::MAX)))
                    .collect();
                values.into_iter().collect()
            }
            ExprKind::Int(_) => self.int_in(m, e, 0, i64::from(u32::MAX)).map(|n| vec![n]),
            _ => {
                self.mismatch(e, "a range `0..10` or a list of integers");
                None
            }
        }
    }

    fn choice(&mut self, m: usize, e: &Expr, variants: &[Variant]) -> Option<Value> {
        let names: Vec<&str> = variants.iter().map(|v| v.name).collect();
        let Some((callee, args, span)) = callee_of(e) else {
            self.mismatch(e, &format!("one of {}", one_of(&names)));
            return None;
        };
        let Some(variant) = variants.iter().find(|v| v.name == callee.name) else {
            let hint = did_you_mean(&callee.name, names.iter().copied());
            self.report(
                Diagnostic::error("E0203", format!("unknown option `{}`", callee.name))
                    .at(callee.span, format!("expected {}", one_of(&names)))
                    .maybe_help(hint),
            );
            return None;
        };
        let params = self.args(m, &variant.params, args, span, variant.name)?;
        Some(Value::Call(Component {
            name: variant.name.to_string(),
            params,
        }))
    }
}

/// Whether `e` has the outward shape of `ty` (for [`Ty::Either`]).
fn shape_fits(ty: &Ty, e: &Expr) -> bool {
    match ty {
        Ty::Names | Ty::RefList(_) | Ty::Words(_) | Ty::IntList { .. } | Ty::PointList { .. } | Ty::List(_) => {
            matches!(e.kind, ExprKind::List(_))
        }
        Ty::Choice(_) | Ty::Component(_) => matches!(e.kind, ExprKind::Name(_) | ExprKind::Call(_)),
        Ty::Ref(_) => matches!(e.kind, ExprKind::Name(_)),
        Ty::Point | Ty::Size | Ty::Disc => matches!(e.kind, ExprKind::Tuple(_)),
        Ty::Int { .. } | Ty::Float { .. } => matches!(
            e.kind,
            ExprKind::Int(_) | ExprKind::Float(_) | ExprKind::Unary(..) | ExprKind::Binary(..)
        ),
        Ty::Str => matches!(e.kind, ExprKind::Str(_) | ExprKind::Text(_)),
        Ty::Bool => matches!(e.kind, ExprKind::Bool(_)),
        Ty::Count(_) => matches!(e.kind, ExprKind::Count(..)),
        Ty::FloatRange { .. } | Ty::IntSet => {
            matches!(e.kind, ExprKind::Range(..) | ExprKind::List(_))
        }
        Ty::Either(a, b) => shape_fits(a, e) || shape_fits(b, e),
    }
}

/// The script's spelling of a spec unit.
fn ast_unit(unit: Unit) -> ast::Unit {
    match unit {
        Unit::Steps => ast::Unit::Steps,
        Unit::Episodes => ast::Unit::Episodes,
    }
}
