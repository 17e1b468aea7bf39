//! Constant numbers: literals, `pi`, lets and arithmetic on them; ranges,
//! points, strings and counts.

use super::text::{float_range_text, int_range_text};
use super::Lookup;
use crate::check::{Checker, Kind};
use crate::diag::Diagnostic;
use crate::syntax::ast::{self, BinaryOp, Expr, ExprKind, UnaryOp};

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

impl Checker<'_> {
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
}
