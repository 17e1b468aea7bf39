//! Registered components: a bare name or a call matched against its
//! signature, arguments checked and defaults filled.

use std::collections::BTreeMap;

use super::a;
use crate::check::Checker;
use crate::diag::{did_you_mean, one_of, Diagnostic};
use crate::registry::{Default as D, Family, Param, Ty};
use crate::span::Span;
use crate::spec::{Component, Value};
use crate::syntax::ast::{self, Expr, ExprKind};

impl Checker<'_> {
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
        for (small, big) in &signature.at_most {
            if let (Some(a), Some(b)) = (as_f64(params.get(*small)), as_f64(params.get(*big))) {
                if a > b {
                    let at = args
                        .iter()
                        .find(|x| x.name.as_ref().is_some_and(|n| n.name == *small || n.name == *big))
                        .map(|x| x.span())
                        .unwrap_or(span);
                    self.report(
                        Diagnostic::error(
                            "E0204",
                            format!(
                                "`{}` needs `{small}` at most `{big}`, found {a} and {b}",
                                signature.name
                            ),
                        )
                        .at(at, format!("`{small}` must not exceed `{big}`"))
                        .help(format!(
                            "a `{small}` larger than the `{big}` never fills: the learner would never learn"
                        )),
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
pub(super) fn callee_of(e: &Expr) -> Option<(ast::Ident, &[ast::Arg], Span)> {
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
