//! Lowering rewards: events checked against the registry, formulas typed
//! (number vs condition) and lowered, and the fit of a rewards item to the
//! env kind an experiment runs it with.

use super::value::Lookup;
use super::{Binding, Checker, Kind};
use crate::diag::{did_you_mean, one_of, Diagnostic};
use crate::registry::{EventSig, Family};
use crate::span::Span;
use crate::spec::{self, Formula, Function};
use crate::syntax::ast::{self, BinaryOp, Def, EntryKind, Expr, ExprKind, UnaryOp};

/// A rewards item with where each event and signal was used, so an
/// experiment can check them against its env's kind.
#[derive(Clone)]
pub struct CheckedRewards {
    pub rewards: spec::Rewards,
    pub events: Vec<(spec::EventSpec, Span)>,
    pub signals: Vec<(String, Span)>,
}

impl Checker<'_> {
    // ------------------------------------------------------------ rewards

    pub(super) fn rewards(&mut self, m: usize, def: &Def, doc: Option<String>) -> Option<CheckedRewards> {
        self.fields_of(def);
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
        let depth = f.depth();
        if depth > spec::MAX_FORMULA_DEPTH {
            self.report(
                Diagnostic::error(
                    "E0410",
                    format!(
                        "this formula nests {depth} deep; at most {} is allowed",
                        spec::MAX_FORMULA_DEPTH
                    ),
                )
                .at(e.span, "too deep")
                .help("name parts of it with `let`s or split it into several `each step` lines, which are summed"),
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
                if matches!(function, Function::Delta | Function::Prev) {
                    // The argument names a signal, even where a let has the same name.
                    let arg = &call.args[0].value;
                    let ExprKind::Name(n) = &arg.kind else { return None };
                    signals.push((n.clone(), arg.span));
                    return Some((Formula::Call(function, vec![Formula::Signal(n.clone())]), FTy::Num));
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
                if ok && function == Function::Round {
                    let whole = matches!(args.get(1), Some(Formula::Number(k))
                        if k.fract() == 0.0 && (0.0..=15.0).contains(k));
                    if !whole {
                        self.report(
                            Diagnostic::error("E0625", "`round`'s digits must be a whole number from 0 to 15")
                                .at(call.args[1].value.span, "not a whole number from 0 to 15")
                                .help("write the places after the point as a number, e.g. `round(5 * x, 2)`"),
                        );
                        return None;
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
    /// An experiment without `rewards:` gets the default (-1 a step, 0 and
    /// the end at `reach goal`), which only an env with a goal can give.
    pub(super) fn default_rewards_fit(&mut self, env: Binding, name_span: Span, env_span: Span) -> bool {
        let Some(Some(e)) = self.lowered.envs.get(&env).cloned() else {
            return true;
        };
        let registry = self.registry;
        let Some(signature) = registry.find(Family::Env, &e.kind.name) else {
            return true;
        };
        if signature.has_goal() {
            return true;
        }
        let kind = &e.kind.name;
        let env_name = self.item(env).name().map(|n| n.name.clone()).unwrap_or_default();
        let suggestion = match signature.stdlib_rewards() {
            Some((r, _)) => format!("add `rewards: {r}` (after `use std::rewards::{{{r}}}`) or rewards of your own"),
            None => {
                let forms: Vec<String> = signature.events.iter().map(event_form).collect();
                format!("add `rewards:` with rules on what `{kind}` emits: {}", one_of(&forms))
            }
        };
        self.report(
            Diagnostic::error("E0411", "this experiment needs `rewards:`")
                .at(name_span, "no `rewards:` here")
                .also(env_span, format!("env `{env_name}` is a `{kind}`, which has no goal"))
                .note("the default rewards are -1 a step, and 0 and the end at `reach goal`")
                .help(suggestion),
        );
        false
    }

    /// Every event and signal a rewards item uses must come from the env's kind.
    pub(super) fn rewards_fit(&mut self, rewards: Binding, env: Binding, use_span: Span) -> bool {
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
        let rewards_name = self.item(rewards).name().map(|n| n.name.clone()).unwrap_or_default();
        let misfits: Vec<Span> = r
            .events
            .iter()
            .filter(|(event, _)| {
                !signature.events.iter().any(|s| {
                    s.name == event.name
                        && event.object.as_deref().is_none_or(|o| s.objects.contains(&o))
                        && event.arg.as_deref().is_none_or(|a| s.args.contains(&a))
                        && event.at.as_deref().is_none_or(|a| s.at.contains(&a))
                })
            })
            .map(|(_, span)| *span)
            .collect();
        let kind = &e.kind.name;
        let forms: Vec<String> = signature.events.iter().map(event_form).collect();
        let used_with = format!("rewards `{rewards_name}` are used with env `{env_name}`, a `{kind}`");
        if let [span] = misfits[..] {
            let text = self.sources.text(span).to_string();
            self.report(
                Diagnostic::error("E0403", format!("`{kind}` envs never emit `{text}`"))
                    .at(span, "this rule would never fire")
                    .also(use_span, used_with.clone())
                    .help(format!("`{kind}` emits {}", one_of(&forms))),
            );
        } else if !misfits.is_empty() {
            // One error where the mismatch was made, not one per rule.
            let mut d = Diagnostic::error(
                "E0403",
                format!(
                    "{} rules of rewards `{rewards_name}` would never fire with a `{kind}` env",
                    misfits.len()
                ),
            )
            .at(use_span, used_with.clone());
            for span in misfits.iter().take(3) {
                d = d.also(*span, "never emitted");
            }
            if misfits.len() > 3 {
                d = d.note(format!("and {} more", misfits.len() - 3));
            }
            self.report(d.help(format!(
                "`{kind}` emits {}; pick rewards written for this env",
                one_of(&forms)
            )));
        }
        let mut ok = misfits.is_empty();
        for (signal, span) in &r.signals {
            // `novelty` is an agent's, not the env's: 0 without a `novelty:` stage
            if signal == crate::registry::NOVELTY_SIGNAL {
                continue;
            }
            if !signature.signal_names().contains(&signal.as_str()) {
                self.report(
                    Diagnostic::error("E0408", format!("`{kind}` envs have no signal `{signal}`"))
                        .at(*span, "not provided by this env")
                        .also(use_span, used_with.clone())
                        .help(format!("`{kind}` provides {}", one_of(&signature.signal_names()))),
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
