//! Typed values: an expression checked against a registry [`Ty`], with
//! `let`s expanded and constant arithmetic evaluated.

use std::collections::BTreeMap;

use super::{Binding, Checker, Kind};
use crate::diag::{did_you_mean, one_of, Diagnostic};
use crate::registry::{Default as D, Family, ItemRef, Param, Ty, Variant};
use crate::span::Span;
use crate::spec::{Component, Unit, Value};
use crate::syntax::ast::{self, BinaryOp, DefKind, Expr, ExprKind, UnaryOp};

/// A constant number.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Num {
    Int(i64),
    Float(f64),
}

impl Num {
    pub fn as_f64(self) -> f64 {
        match self {
            Num::Int(n) => n as f64,
            Num::Float(x) => x,
        }
    }

    /// The integer this number is, if it is one (`2.0` counts).
    pub fn as_int(self) -> Option<i64> {
        match self {
            Num::Int(n) => Some(n),
            Num::Float(x) if x.fract() == 0.0 && x.abs() < 9.0e15 => Some(x as i64),
            Num::Float(_) => None,
        }
    }

    fn show(self) -> String {
        match self {
            Num::Int(n) => n.to_string(),
            Num::Float(x) => format!("{x}"),
        }
    }
}

/// How a name in a value position resolved.
pub enum Lookup {
    Found(Binding),
    /// Defined by an item that did not parse: already reported.
    Broken,
    Missing,
}

pub fn item_ref_kind(r: ItemRef) -> DefKind {
    match r {
        ItemRef::Maze => DefKind::Maze,
        ItemRef::Road => DefKind::Road,
        ItemRef::Arena => DefKind::Arena,
        ItemRef::Env => DefKind::Env,
        ItemRef::Rewards => DefKind::Rewards,
        ItemRef::Agent => DefKind::Agent,
    }
}

/// "a string", "a list", "`foo`" — what the user wrote, for "found …".
pub fn describe_expr(e: &Expr) -> String {
    match &e.kind {
        ExprKind::Int(n) => format!("the integer `{n}`"),
        ExprKind::Float(x) => format!("the number `{x}`"),
        ExprKind::Bool(b) => format!("`{b}`"),
        ExprKind::Str(_) => "a string".into(),
        ExprKind::Text(_) => "a text block".into(),
        ExprKind::Name(n) => format!("`{n}`"),
        ExprKind::List(_) => "a list".into(),
        ExprKind::Tuple(items) => format!("a tuple of {}", items.len()),
        ExprKind::Call(c) => format!("a call of `{}`", c.callee.name),
        ExprKind::Unary(UnaryOp::Not, _) => "a condition".into(),
        ExprKind::Unary(..) => "an expression".into(),
        ExprKind::Binary(op, ..) => match op {
            BinaryOp::Or
            | BinaryOp::And
            | BinaryOp::Eq
            | BinaryOp::Ne
            | BinaryOp::Lt
            | BinaryOp::Le
            | BinaryOp::Gt
            | BinaryOp::Ge => "a condition".into(),
            _ => "an arithmetic expression".into(),
        },
        ExprKind::Range(..) => "a range".into(),
        ExprKind::Count(_, unit) => format!("a count of {}", unit.as_str()),
        ExprKind::If(..) => "an `if` expression".into(),
    }
}

/// "at least 1", "between 0 and 1", "greater than 0".
fn float_range_text(min: f64, max: f64) -> String {
    match (min, max) {
        (lo, hi) if lo == f64::MIN && hi == f64::MAX => "any number".into(),
        (lo, hi) if lo == f64::MIN_POSITIVE && hi == f64::MAX => "greater than 0".into(),
        (lo, hi) if hi == f64::MAX => format!("at least {lo}"),
        (lo, hi) => format!("between {lo} and {hi}"),
    }
}

fn int_range_text(min: i64, max: i64) -> String {
    if max >= i64::from(u32::MAX) {
        format!("at least {min}")
    } else {
        format!("between {min} and {max}")
    }
}

/// "a maze", "an env".
pub fn a(word: &str) -> String {
    let bare = word.trim_start_matches('`');
    // Letters named with a vowel sound: "an `S` tile", "an `every` schedule".
    let vowel =
        bare.starts_with([
            'a', 'e', 'i', 'o', 'u', 'A', 'E', 'F', 'H', 'I', 'L', 'M', 'N', 'O', 'R', 'S', 'X',
        ]) && !(bare.len() > 1 && bare.starts_with(char::is_uppercase) && bare[1..].starts_with(char::is_lowercase));
    format!("{} {word}", if vowel { "an" } else { "a" })
}

pub fn unit_of(unit: ast::Unit) -> Unit {
    match unit {
        ast::Unit::Steps => Unit::Steps,
        ast::Unit::Episodes => Unit::Episodes,
    }
}

/// The script's spelling of a spec unit.
fn ast_unit(unit: Unit) -> ast::Unit {
    match unit {
        Unit::Steps => ast::Unit::Steps,
        Unit::Episodes => ast::Unit::Episodes,
    }
}

impl Checker<'_> {
    pub fn lookup(&self, m: usize, name: &str) -> Lookup {
        let module = &self.modules[m];
        match module.scope.get(name) {
            Some(b) => Lookup::Found(*b),
            None if module.broken.contains(name) => Lookup::Broken,
            None => Lookup::Missing,
        }
    }

    /// Names in scope of a kind, for "did you mean".
    pub fn names_of(&self, m: usize, kind: Option<Kind>) -> Vec<String> {
        let mut names: Vec<String> = self.modules[m]
            .scope
            .iter()
            .filter(|(_, b)| kind.is_none_or(|k| self.kind(**b) == k))
            .map(|(n, _)| n.clone())
            .collect();
        names.sort();
        names
    }

    pub fn mismatch(&mut self, e: &Expr, expected: &str) {
        self.report(
            Diagnostic::error("E0203", format!("expected {expected}, found {}", describe_expr(e)))
                .at(e.span, format!("expected {expected}")),
        );
    }

    /// If `e` is a name bound by a `let`, the let's expression and module.
    fn let_of(&self, m: usize, e: &Expr) -> Option<Binding> {
        if let ExprKind::Name(name) = &e.kind {
            if let Lookup::Found(b) = self.lookup(m, name) {
                if self.kind(b) == Kind::Let {
                    return Some(b);
                }
            }
        }
        None
    }

    /// Evaluate `f` on the value of the let `b`, used at `span`; reports cycles.
    pub fn through_let<T>(
        &mut self,
        b: Binding,
        span: Span,
        f: impl FnOnce(&mut Self, usize, &Expr) -> Option<T>,
    ) -> Option<T> {
        if self.cyclic_lets.contains(&b) {
            return None;
        }
        if let Some(position) = self.let_stack.iter().position(|(x, _)| *x == b) {
            let mut names: Vec<String> = self.let_stack[position..]
                .iter()
                .map(|(x, _)| self.item(*x).name().map(|n| n.name.clone()).unwrap_or_default())
                .collect();
            names.push(names[0].clone());
            let def = self.item(b).name().map(|n| n.span).unwrap_or(span);
            let d = Diagnostic::error("E0212", format!("`let {}` is defined in terms of itself", names[0]))
                .at(def, "this let")
                .note(format!("the cycle: {}", names.join(" → ")));
            let saved = std::mem::take(&mut self.let_stack);
            self.report(d);
            self.let_stack = saved;
            return None;
        }
        let expr = match &self.item(b).kind {
            ast::ItemKind::Let { value, .. } => value.clone(),
            _ => return None,
        };
        self.used_lets.insert(b);
        self.let_stack.push((b, span));
        let out = f(self, b.module, &expr);
        self.let_stack.pop();
        out
    }

    // ------------------------------------------------------------ numbers

    /// A constant number: literals, `pi`, lets and arithmetic on them.
    pub fn number(&mut self, m: usize, e: &Expr) -> Option<Num> {
        match &e.kind {
            ExprKind::Int(n) => Some(Num::Int(*n)),
            ExprKind::Float(x) => Some(Num::Float(*x)),
            ExprKind::Unary(UnaryOp::Pos, inner) => self.number(m, inner),
            ExprKind::Unary(UnaryOp::Neg, inner) => match self.number(m, inner)? {
                Num::Int(n) => match n.checked_neg() {
                    Some(n) => Some(Num::Int(n)),
                    None => self.arith_error(e, "the negation overflows"),
                },
                Num::Float(x) => Some(Num::Float(-x)),
            },
            ExprKind::Binary(
                op @ (BinaryOp::Add | BinaryOp::Sub | BinaryOp::Mul | BinaryOp::Div | BinaryOp::Rem),
                a,
                b,
            ) => {
                let (x, y) = (self.number(m, a), self.number(m, b));
                self.arith(e, *op, x?, y?)
            }
            ExprKind::Name(name) => match self.lookup(m, name) {
                Lookup::Found(b) if self.kind(b) == Kind::Let => {
                    if let Some(known) = self.let_numbers.get(&b) {
                        self.used_lets.insert(b);
                        return *known;
                    }
                    let n = self.through_let(b, e.span, |c, m, x| c.number(m, x));
                    self.let_numbers.insert(b, n);
                    n
                }
                Lookup::Broken => None,
                Lookup::Missing if name == "pi" => Some(Num::Float(std::f64::consts::PI)),
                Lookup::Found(b) => {
                    let kind = self.kind(b).describe();
                    self.report(
                        Diagnostic::error("E0203", format!("expected a number, found the {kind} `{name}`"))
                            .at(e.span, "expected a number"),
                    );
                    None
                }
                Lookup::Missing => {
                    let lets = self.names_of(m, Some(Kind::Let));
                    self.unknown_name(e.span, name, "constant", &lets);
                    None
                }
            },
            _ => {
                self.mismatch(e, "a number");
                None
            }
        }
    }

    fn arith_error<T>(&mut self, e: &Expr, what: &str) -> Option<T> {
        self.report(Diagnostic::error("E0211", what.to_string()).at(e.span, "in this constant expression"));
        None
    }

    fn arith(&mut self, e: &Expr, op: BinaryOp, x: Num, y: Num) -> Option<Num> {
        if let (Num::Int(a), Num::Int(b)) = (x, y) {
            let r = match op {
                BinaryOp::Add => a.checked_add(b),
                BinaryOp::Sub => a.checked_sub(b),
                BinaryOp::Mul => a.checked_mul(b),
                BinaryOp::Rem if b == 0 => return self.arith_error(e, "remainder by zero"),
                BinaryOp::Rem => a.checked_rem_euclid(b),
                BinaryOp::Div if b == 0 => return self.arith_error(e, "division by zero"),
                BinaryOp::Div if a % b == 0 => a.checked_div(b),
                _ => return Some(Num::Float(a as f64 / b as f64)),
            };
            return match r {
                Some(n) => Some(Num::Int(n)),
                None => self.arith_error(e, "the integer arithmetic overflows 64 bits"),
            };
        }
        let (a, b) = (x.as_f64(), y.as_f64());
        let r = match op {
            BinaryOp::Add => a + b,
            BinaryOp::Sub => a - b,
            BinaryOp::Mul => a * b,
            BinaryOp::Div if b == 0.0 => return self.arith_error(e, "division by zero"),
            BinaryOp::Div => a / b,
            BinaryOp::Rem if b == 0.0 => return self.arith_error(e, "remainder by zero"),
            _ => a.rem_euclid(b),
        };
        if r.is_finite() {
            Some(Num::Float(r))
        } else {
            self.arith_error(e, "the result is not a finite number")
        }
    }

    pub fn int_in(&mut self, m: usize, e: &Expr, min: i64, max: i64) -> Option<i64> {
        let n = self.number(m, e)?;
        let Some(i) = n.as_int() else {
            self.report(
                Diagnostic::error("E0203", format!("expected an integer, found `{}`", n.show()))
                    .at(e.span, "expected an integer"),
            );
            return None;
        };
        if i < min || i > max {
            self.report(
                Diagnostic::error("E0204", format!("`{i}` is out of range"))
                    .at(e.span, format!("must be {}", int_range_text(min, max))),
            );
            return None;
        }
        Some(i)
    }

    pub fn float_in(&mut self, m: usize, e: &Expr, min: f64, max: f64) -> Option<f64> {
        let x = self.number(m, e)?.as_f64();
        if !(x >= min && x <= max) {
            self.report(
                Diagnostic::error("E0204", format!("`{x}` is out of range"))
                    .at(e.span, format!("must be {}", float_range_text(min, max))),
            );
            return None;
        }
        Some(x)
    }

    /// `(x, y)` of numbers.
    pub fn point(&mut self, m: usize, e: &Expr) -> Option<(f64, f64)> {
        if let Some(b) = self.let_of(m, e) {
            return self.through_let(b, e.span, |c, m, x| c.point(m, x));
        }
        match &e.kind {
            ExprKind::Tuple(items) if items.len() == 2 => {
                let x = self.number(m, &items[0]);
                let y = self.number(m, &items[1]);
                Some((x?.as_f64(), y?.as_f64()))
            }
            _ => {
                self.mismatch(e, "a point `(x, y)`");
                None
            }
        }
    }

    pub fn string(&mut self, m: usize, e: &Expr) -> Option<String> {
        if let Some(b) = self.let_of(m, e) {
            return self.through_let(b, e.span, |c, m, x| c.string(m, x));
        }
        match &e.kind {
            ExprKind::Str(s) => Some(s.clone()),
            ExprKind::Text(t) => Some(t.lines.iter().map(|l| l.text.as_str()).collect::<Vec<_>>().join("\n")),
            _ => {
                self.mismatch(e, "a string");
                None
            }
        }
    }

    pub fn count(&mut self, m: usize, e: &Expr, unit: ast::Unit) -> Option<u64> {
        if let Some(b) = self.let_of(m, e) {
            return self.through_let(b, e.span, |c, m, x| c.count(m, x, unit));
        }
        match &e.kind {
            ExprKind::Count(n, u) if *u == unit => {
                let n = self.int_in(m, n, 0, i64::MAX)?;
                u64::try_from(n).ok()
            }
            ExprKind::Count(_, u) => {
                self.report(
                    Diagnostic::error(
                        "E0205",
                        format!("expected a count of {}, found {}", unit.as_str(), u.as_str()),
                    )
                    .at(e.span, format!("this is in {}", u.as_str()))
                    .help(format!("write the amount in {}", unit.as_str())),
                );
                None
            }
            // `2 * n steps` parses as `2 * (n steps)`: the unit belongs to the product.
            ExprKind::Binary(op, a, b) if matches!(&b.kind, ExprKind::Count(..)) && op.is_arithmetic() => {
                let ExprKind::Count(inner, u) = &b.kind else {
                    return None;
                };
                let whole = Expr {
                    kind: ExprKind::Count(
                        Box::new(Expr {
                            kind: ExprKind::Binary(*op, a.clone(), inner.clone()),
                            span: a.span.to(inner.span),
                        }),
                        *u,
                    ),
                    span: e.span,
                };
                self.count(m, &whole, unit)
            }
            ExprKind::Int(_) | ExprKind::Float(_) | ExprKind::Binary(..) | ExprKind::Unary(..) => {
                let text = self.sources.text(e.span).to_string();
                let simple = matches!(e.kind, ExprKind::Int(_) | ExprKind::Float(_));
                let fix = if simple {
                    format!("{text} {}", unit.as_str())
                } else {
                    format!("({text}) {}", unit.as_str())
                };
                self.report(
                    Diagnostic::error("E0205", format!("this number needs a unit: {}", unit.as_str()))
                        .at(e.span, "a count without a unit")
                        .help(format!("write `{fix}`")),
                );
                None
            }
            _ => {
                self.mismatch(e, &format!("a count of {}", unit.as_str()));
                None
            }
        }
    }

    pub fn unknown_name(&mut self, span: Span, name: &str, what: &str, candidates: &[String]) {
        let hint = did_you_mean(name, candidates.iter().map(String::as_str));
        self.report(
            Diagnostic::error("E0201", format!("unknown {what} `{name}`"))
                .at(span, format!("no {what} of this name is in scope"))
                .maybe_help(hint),
        );
    }

    /// A name that must refer to an item of `kind`.
    pub fn reference(&mut self, m: usize, e: &Expr, kind: DefKind) -> Option<Binding> {
        let ExprKind::Name(name) = &e.kind else {
            self.mismatch(e, &format!("the name of {}", a(kind.noun())));
            return None;
        };
        match self.lookup(m, name) {
            Lookup::Found(b) => match self.kind(b) {
                Kind::Def(k) if k == kind => {
                    self.depend(b);
                    Some(b)
                }
                Kind::Let => self.through_let(b, e.span, |c, m, x| c.reference(m, x, kind)),
                other => {
                    let def = self.item(b).name().map(|n| n.span);
                    let mut d = Diagnostic::error(
                        "E0202",
                        format!(
                            "`{name}` is {}, but {} is expected here",
                            a(other.describe()),
                            a(kind.noun())
                        ),
                    )
                    .at(e.span, format!("expected {}", a(kind.noun())));
                    if let Some(def) = def {
                        d = d.also(def, format!("`{name}` is defined here"));
                    }
                    let of_kind = self.names_of(m, Some(Kind::Def(kind)));
                    if !of_kind.is_empty() && of_kind.len() <= 8 {
                        d = d.help(format!(
                            "the {} in scope: {}",
                            kind.plural(),
                            of_kind.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ")
                        ));
                    }
                    self.report(d);
                    None
                }
            },
            Lookup::Broken => None,
            Lookup::Missing => {
                let candidates = self.names_of(m, Some(Kind::Def(kind)));
                self.unknown_name(e.span, name, kind.noun(), &candidates);
                None
            }
        }
    }

    // ------------------------------------------------------------ typed values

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

    /// A registered component by bare name or call.
    pub fn component(&mut self, m: usize, e: &Expr, family: Family) -> Option<Component> {
        if let Some(b) = self.let_of(m, e) {
            if !matches!(&e.kind, ExprKind::Name(n) if self.registry.find(family, n).is_some()) {
                return self.through_let(b, e.span, |c, m, x| c.component(m, x, family));
            }
        }
        let Some((callee, args, span)) = callee_of(e) else {
            self.mismatch(e, &a(family.describe()));
            return None;
        };
        self.component_call(m, &callee, args, span, family)
    }

    pub fn component_call(
        &mut self,
        m: usize,
        callee: &ast::Ident,
        args: &[ast::Arg],
        span: Span,
        family: Family,
    ) -> Option<Component> {
        let registry = self.registry;
        let Some(signature) = registry.find(family, &callee.name) else {
            let names: Vec<&str> = registry.family(family).map(|s| s.name).collect();
            let elsewhere = Family::all()
                .into_iter()
                .find(|f| *f != family && registry.find(*f, &callee.name).is_some());
            let d = match elsewhere {
                Some(f) => Diagnostic::error(
                    "E0202",
                    format!(
                        "`{}` is {}, but {} is expected here",
                        callee.name,
                        a(f.describe()),
                        a(family.describe())
                    ),
                )
                .at(callee.span, format!("expected {}", a(family.describe())))
                .help(format!("the {}s are {}", family.describe(), one_of(&names))),
                None => Diagnostic::error("E0213", format!("unknown {} `{}`", family.describe(), callee.name))
                    .at(callee.span, format!("not a registered {}", family.describe()))
                    .help(
                        did_you_mean(&callee.name, names.iter().copied())
                            .unwrap_or_else(|| format!("the {}s are {}", family.describe(), one_of(&names))),
                    ),
            };
            self.report(d);
            return None;
        };
        let params = self.args(m, &signature.params, args, span, signature.name)?;
        for (lo, hi) in &signature.less_than {
            if let (Some(a), Some(b)) = (as_f64(params.get(*lo)), as_f64(params.get(*hi))) {
                if a >= b {
                    let at = args
                        .iter()
                        .find(|x| x.name.as_ref().is_some_and(|n| n.name == *lo || n.name == *hi))
                        .map(|x| x.span())
                        .unwrap_or(span);
                    self.report(
                        Diagnostic::error(
                            "E0204",
                            format!("`{}` needs `{lo}` below `{hi}`, found {a} and {b}", signature.name),
                        )
                        .at(at, format!("`{lo}` must be less than `{hi}`")),
                    );
                    return None;
                }
            }
        }
        Some(Component {
            name: signature.name.to_string(),
            params,
        })
    }

    /// Match arguments to parameters: positional in order, then named; fill
    /// defaults; report every problem.
    pub fn args(
        &mut self,
        m: usize,
        params: &[Param],
        args: &[ast::Arg],
        call: Span,
        what: &str,
    ) -> Option<BTreeMap<String, Value>> {
        let mut given: Vec<Option<&ast::Arg>> = vec![None; params.len()];
        let mut ok = true;
        let mut seen_named = false;
        let mut positional = 0;
        for arg in args {
            match &arg.name {
                None => {
                    if seen_named {
                        self.report(
                            Diagnostic::error("E0210", "positional argument after a named one")
                                .at(arg.value.span, "positional")
                                .help("give positional arguments first, or name this one"),
                        );
                        ok = false;
                        continue;
                    }
                    if positional >= params.len() {
                        let list: Vec<&str> = params.iter().map(|p| p.name).collect();
                        let d = Diagnostic::error(
                            "E0209",
                            format!("`{what}` takes {} argument(s), found more", params.len()),
                        )
                        .at(arg.value.span, "extra argument");
                        let d = if list.is_empty() {
                            d.help(format!("`{what}` takes no arguments"))
                        } else {
                            d.help(format!("its parameters are {}", one_of(&list)))
                        };
                        self.report(d);
                        ok = false;
                        continue;
                    }
                    given[positional] = Some(arg);
                    positional += 1;
                }
                Some(name) => {
                    seen_named = true;
                    let Some(index) = params.iter().position(|p| p.name == name.name) else {
                        let list: Vec<&str> = params.iter().map(|p| p.name).collect();
                        let help = did_you_mean(&name.name, list.iter().copied()).or_else(|| {
                            Some(if list.is_empty() {
                                format!("`{what}` takes no parameters")
                            } else {
                                format!("the parameters of `{what}` are {}", one_of(&list))
                            })
                        });
                        self.report(
                            Diagnostic::error("E0206", format!("`{what}` has no parameter `{}`", name.name))
                                .at(name.span, "unknown parameter")
                                .maybe_help(help),
                        );
                        ok = false;
                        continue;
                    };
                    if let Some(previous) = given[index] {
                        self.report(
                            Diagnostic::error("E0208", format!("parameter `{}` is given twice", name.name))
                                .at(arg.span(), "given again here")
                                .also(previous.span(), "first given here"),
                        );
                        ok = false;
                        continue;
                    }
                    given[index] = Some(arg);
                }
            }
        }
        let mut out = BTreeMap::new();
        let mut missing = Vec::new();
        for (param, arg) in params.iter().zip(given) {
            match arg {
                Some(arg) => match self.value(m, &arg.value, &param.ty) {
                    Some(v) => {
                        out.insert(param.name.to_string(), v);
                    }
                    None => ok = false,
                },
                None => match &param.default {
                    Some(d) => {
                        out.insert(param.name.to_string(), default_value(d, &param.ty));
                    }
                    None if param.optional => {}
                    None => missing.push(param.name),
                },
            }
        }
        if !missing.is_empty() && ok {
            let list = one_of(&missing);
            let s = if missing.len() == 1 { "" } else { "s" };
            self.report(
                Diagnostic::error("E0207", format!("`{what}` is missing required parameter{s} {list}"))
                    .at(call, format!("needs {list}"))
                    .help(format!("add `{}: …`", missing[0])),
            );
            ok = false;
        }
        ok.then_some(out)
    }
}

/// A bare name (`uniform_free`) or a call (`gaussian(1.0)`), as callee,
/// arguments and span.
fn callee_of(e: &Expr) -> Option<(ast::Ident, &[ast::Arg], Span)> {
    match &e.kind {
        ExprKind::Name(n) => Some((
            ast::Ident {
                name: n.clone(),
                span: e.span,
            },
            &[][..],
            e.span,
        )),
        ExprKind::Call(c) => Some((c.callee.clone(), &c.args[..], c.span)),
        _ => None,
    }
}

fn as_f64(v: Option<&Value>) -> Option<f64> {
    match v? {
        Value::Int(n) => Some(*n as f64),
        Value::Float(x) => Some(*x),
        _ => None,
    }
}

/// Whether `e` has the outward shape of `ty` (for [`Ty::Either`]).
fn shape_fits(ty: &Ty, e: &Expr) -> bool {
    match ty {
        Ty::Names | Ty::RefList(_) | Ty::Words(_) | Ty::IntList { .. } => {
            matches!(e.kind, ExprKind::List(_))
        }
        Ty::Choice(_) | Ty::Component(_) => matches!(e.kind, ExprKind::Name(_) | ExprKind::Call(_)),
        Ty::Ref(_) => matches!(e.kind, ExprKind::Name(_)),
        Ty::Point | Ty::Size => matches!(e.kind, ExprKind::Tuple(_)),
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

/// The value a default stands for, with nested defaults filled in.
pub fn default_value(d: &D, ty: &Ty) -> Value {
    match d {
        D::Int(n) => match ty {
            Ty::Float { .. } => Value::Float(*n as f64),
            _ => Value::Int(*n),
        },
        D::Float(x) => Value::Float(*x),
        D::Bool(b) => Value::Bool(*b),
        D::Str(s) => Value::Str(s.to_string()),
        D::IntList(items) => Value::List(items.iter().map(|n| Value::Int(*n)).collect()),
        D::Words(words) => Value::List(words.iter().map(|w| Value::Word(w.to_string())).collect()),
        D::Word(name) | D::Call(name, _) => {
            let positional: &[f64] = if let D::Call(_, args) = d { args } else { &[] };
            let params: &[Param] = match ty {
                Ty::Choice(variants) => variants
                    .iter()
                    .find(|v| v.name == *name)
                    .map(|v| &v.params[..])
                    .unwrap_or(&[]),
                Ty::Component(family) => crate::registry::Registry::get()
                    .find(*family, name)
                    .map(|s| &s.params[..])
                    .unwrap_or(&[]),
                _ => &[],
            };
            let mut out = BTreeMap::new();
            for (i, param) in params.iter().enumerate() {
                let value = match positional.get(i) {
                    Some(x) => match param.ty {
                        Ty::Int { .. } => Value::Int(*x as i64),
                        _ => Value::Float(*x),
                    },
                    None => match &param.default {
                        Some(d) => default_value(d, &param.ty),
                        None => continue,
                    },
                };
                out.insert(param.name.to_string(), value);
            }
            Value::Call(Component {
                name: name.to_string(),
                params: out,
            })
        }
    }
}
