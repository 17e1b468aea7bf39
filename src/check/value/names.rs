//! Names in value positions: scope lookups, lets expanded at their use,
//! and references to items of a kind.

use super::a;
use super::describe_expr;
use crate::check::{Binding, Checker, Kind};
use crate::diag::{did_you_mean, Diagnostic};
use crate::span::Span;
use crate::syntax::ast::{self, DefKind, Expr, ExprKind};

/// How a name in a value position resolved.
pub enum Lookup {
    Found(Binding),
    /// Defined by an item that did not parse: already reported.
    Broken,
    Missing,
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
    pub(super) fn let_of(&self, m: usize, e: &Expr) -> Option<Binding> {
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
}
