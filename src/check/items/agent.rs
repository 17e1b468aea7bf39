//! Lowering agents: the stages and how they combine.

use crate::check::Checker;
use crate::diag::Diagnostic;
use crate::registry::{Family, Ty};
use crate::spec::{self, Component, Value};
use crate::syntax::ast::{self, Def, DefKind, EntryKind};

impl Checker<'_> {
    pub(super) fn agent(&mut self, m: usize, def: &Def, doc: Option<String>) -> Option<spec::Agent> {
        let fields = self.fields_of(def);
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
        let goals = component(self, "goals", Family::Goals);
        let novelty = component(self, "novelty", Family::Novelty);
        let load = match fields.get("load").cloned() {
            Some(e) => {
                let s = self.string(m, &e);
                ok &= s.is_some();
                s
            }
            None => None,
        };
        let freeze_given = fields.get("freeze").cloned();
        let freeze = match freeze_given.clone() {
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
        if let Some(g) = goals.as_ref().filter(|g| g.name == "hgg") {
            ok &= self.hgg_pool_fits(g, fields.get("goals"), key("goals"));
        }
        if let Some((p, _, _)) = &mut pretrain {
            p.curriculum = curriculum;
        }
        // The learner must be able to act in its pretraining env.
        let learner = policy.as_ref().or(navigator.as_ref());
        if let (Some(learner), Some((_, env, span))) = (learner, &pretrain) {
            ok &= self.actions_fit(learner, *env, *span, "pretrains in");
        }
        // `skill_graph`: its options are the policy, trained as it plans; it
        // needs a novelty module (eq. 8) and an option horizon of a step or more.
        let skill = planner.as_ref().is_some_and(|c| c.name == "skill_graph");
        if let Some(c) = planner.as_ref().filter(|_| skill) {
            if matches!(c.params.get("horizon"), Some(Value::Int(0))) {
                // the `horizon:` argument itself, when written in the agent
                let at = match fields.get("planner").map(|e| &e.kind) {
                    Some(ast::ExprKind::Call(call)) => call
                        .args
                        .iter()
                        .find(|a| a.name.as_ref().is_some_and(|n| n.name == "horizon"))
                        .map(ast::Arg::span),
                    _ => None,
                };
                self.report(
                    Diagnostic::error("E0532", format!("agent `{name}`'s skill graph has an option horizon of 0"))
                        .at(at.unwrap_or(key("planner")), "an option must be allowed at least one step")
                        .help("the horizon H is the steps an option may take to reach its subgoal (Table 3 of IM-DSG: DoorKey 200, KeyCorridor 400, Taxi 50, Sokoban 50)"),
                );
                ok = false;
            }
            if novelty.is_none() {
                self.report(
                    Diagnostic::error(
                        "E0533",
                        format!("agent `{name}` plans with `skill_graph` but has no `novelty:` stage"),
                    )
                    .at(key("planner"), "the skill graph finds its new nodes by novelty (eq. 8)")
                    .help("add `novelty: cfn()` (a coin-flip network) or `novelty: count()` to the agent"),
                );
                ok = false;
            }
        }
        // A planner uses its policy as it is: one that learns but is neither
        // pretrained nor loaded plans with its initial weights.
        let untrained = policy
            .as_ref()
            .and_then(|c| crate::registry::Registry::get().learner(&c.name))
            .is_some_and(|d| d.learns);
        if planner.is_some() && !skill && pretrain.is_none() && load.is_none() && untrained {
            self.report(
                Diagnostic::warning(
                    "W0505",
                    format!("agent `{name}` plans with a policy that is never trained"),
                )
                .at(key("planner"), "the planner fixes the policy as it is: untrained")
                .help("pretrain it (`pretrain: 100 episodes in field`) or `load:` a trained checkpoint"),
            );
        } else if freeze && pretrain.is_none() && load.is_none() && untrained {
            self.report(
                Diagnostic::warning(
                    "W0505",
                    format!("agent `{name}` freezes a policy that is never trained"),
                )
                .at(key("freeze"), "the policy acts as initialised, and never learns")
                .help(
                    "pretrain it (`pretrain: 100 episodes in field`), `load:` a trained checkpoint, or drop `freeze:`",
                ),
            );
        }
        // A planner always fixes its policy after pretraining: `freeze: false`
        // would read as fine-tuning while it plans, which no planner does.
        if planner.is_some() && !skill && freeze_given.is_some() && !freeze {
            self.report(
                Diagnostic::warning(
                    "W0506",
                    format!("agent `{name}` says `freeze: false`, but its planner fixes the policy anyway"),
                )
                .at(key("freeze"), "has no effect: planners use the policy as pretraining left it")
                .help("drop `freeze: false` (or write `freeze: true`); to keep learning in the env, use a flat agent without `planner:`"),
            );
        }
        ok.then(|| spec::Agent {
            doc,
            policy,
            navigator,
            pretrain: pretrain.map(|(p, _, _)| p),
            planner,
            order,
            novelty,
            load,
            freeze,
            goals,
        })
    }
}

impl Checker<'_> {
    /// `hgg` matches each of a cycle's `batch` tasks to a distinct
    /// trajectory of its pool: a pool smaller than the batch can never be
    /// matched (E0521).
    fn hgg_pool_fits(&mut self, g: &Component, expr: Option<&ast::Expr>, field: crate::span::Span) -> bool {
        let int = |k: &str| match g.params.get(k) {
            Some(Value::Int(v)) => Some(*v),
            _ => None,
        };
        let (Some(pool), Some(batch)) = (int("pool"), int("batch")) else {
            return true;
        };
        if batch <= pool {
            return true;
        }
        // the `pool:` argument when written, else the call
        let at = expr
            .and_then(|e| match &e.kind {
                ast::ExprKind::Call(c) => c
                    .args
                    .iter()
                    .find(|a| a.name.as_ref().is_some_and(|n| n.name == "pool"))
                    .map(|a| a.span()),
                _ => None,
            })
            .or(expr.map(|e| e.span))
            .unwrap_or(field);
        self.report(
            Diagnostic::error(
                "E0521",
                format!("`hgg` has a pool of {pool} trajectories for a batch of {batch} episodes"),
            )
            .at(at, format!("a pool of {pool} cannot give {batch} tasks distinct trajectories"))
            .help(format!(
                "each episode of a cycle is matched to its own trajectory of the pool: make `pool` at least {batch} (the paper's is 1000 for 50), or `batch` at most {pool}"
            )),
        );
        false
    }
}
