//! Lets on their own: definition cycles, reported once, and lets nothing
//! uses, still checked.

use std::collections::HashMap;

use crate::check::value::Lookup;
use crate::check::{Binding, Checker, Kind};
use crate::diag::Diagnostic;
use crate::syntax::ast::{self, Expr, ExprKind};

impl Checker<'_> {
    /// Lets nothing uses are still checked: their constant arithmetic must
    /// evaluate (a typo in an unused `let` is still a typo).
    pub(super) fn check_unused_lets(&mut self) {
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
    pub(super) fn find_let_cycles(&mut self) {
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
