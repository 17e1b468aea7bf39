//! Lowering experiments: env, rewards, agents, seeds, budget, schedules
//! and publishing.

use crate::check::value::Lookup;
use crate::check::{Binding, Checker, Kind};
use crate::diag::{did_you_mean, Diagnostic};
use crate::registry::Family;
use crate::span::Span;
use crate::spec;
use crate::syntax::ast::{self, Def, DefKind, EntryKind, Expr, ExprKind};

/// The unit a count is written in (`steps` unless it says `episodes`).
fn unit_of(e: &Expr) -> ast::Unit {
    match &e.kind {
        ExprKind::Count(_, u) => *u,
        ExprKind::Binary(_, _, b) => unit_of(b),
        _ => ast::Unit::Steps,
    }
}

impl Checker<'_> {
    pub(super) fn experiment(&mut self, m: usize, def: &Def, doc: Option<String>) -> Option<spec::Experiment> {
        let fields = self.fields_of(def);
        let mut ok = true;
        let env = self
            .require(def, &fields, "env", "grid")
            .and_then(|e| self.reference(m, &e, DefKind::Env));
        ok &= env.is_some();
        let rewards = fields.get("rewards").cloned().and_then(|e| {
            let r = self.reference(m, &e, DefKind::Rewards);
            ok &= r.is_some();
            r
        });
        let agents = match self.require(def, &fields, "agents", "[rgl]") {
            Some(e) => self.agent_list(m, &e),
            None => None,
        };
        ok &= agents.is_some();
        let agents = agents.unwrap_or_default();
        let seeds = match fields.get("seeds").cloned() {
            // `seeds: 3` reads as "three seeds" but would run seed 3 alone
            Some(Expr {
                kind: ExprKind::Int(n),
                span,
            }) => {
                self.report(
                    Diagnostic::error(
                        "E0203",
                        format!("`seeds: {n}` is ambiguous: {n} seeds, or seed {n} alone?"),
                    )
                    .at(span, "a range or a list of seeds")
                    .help(format!(
                        "for {n} seeds write `seeds: 0..{n}`; for seed {n} alone, `seeds: [{n}]`"
                    )),
                );
                ok = false;
                Vec::new()
            }
            Some(e) => match self.int_set(m, &e) {
                Some(s) => s.into_iter().map(|n| n as u64).collect(),
                None => {
                    ok = false;
                    Vec::new()
                }
            },
            None => vec![0],
        };
        let mut budget_span = None;
        let budget = self.require(def, &fields, "budget", "100_000 steps").and_then(|e| {
            let unit = unit_of(&e);
            let n = self.count(m, &e, unit)?;
            if n == 0 {
                self.report(
                    Diagnostic::error("E0204", format!("a budget of 0 {} runs nothing", unit.as_str())).at(
                        e.span,
                        format!("must be at least 1 {}", unit.as_str().trim_end_matches('s')),
                    ),
                );
                return None;
            }
            budget_span = Some(e.span);
            Some((n, unit))
        });
        ok &= budget.is_some();
        let band = match fields.get("band").cloned() {
            None => spec::Band::Std,
            Some(e) => match &e.kind {
                ExprKind::Name(n) if n.as_str() == "std" => spec::Band::Std,
                ExprKind::Name(n) if n.as_str() == "ci95" => spec::Band::Ci95,
                _ => {
                    self.report(
                        Diagnostic::error("E0624", "a plot band is `std` or `ci95`")
                            .at(e.span, "not a band")
                            .help("`band: std` shades ± one standard deviation over seeds, `band: ci95` the 95 % confidence interval of the mean"),
                    );
                    ok = false;
                    spec::Band::Std
                }
            },
        };
        let output = fields.get("output").cloned().and_then(|e| {
            let s = self.string(m, &e);
            ok &= s.is_some();
            s
        });
        let mut schedules = Vec::new();
        // periods counted in episodes, and the envs evaluations are measured in
        let mut episode_counts: Vec<Span> = Vec::new();
        let mut eval_in: Vec<(Binding, Span)> = Vec::new();
        // where `snapshot trajectories` is asked for: the env must be drawable
        let mut drawn: Vec<Span> = Vec::new();
        let mut publish = None;
        let mut sweep_entry: Option<(bool, &[ast::SweepAxis], Span)> = None;
        for entry in &def.body {
            match &entry.kind {
                EntryKind::Every { period, action } => {
                    let unit = unit_of(period);
                    let every = self.count(m, period, unit);
                    if every == Some(0) {
                        self.report(
                            Diagnostic::error("E0204", "a schedule period must be at least 1 step")
                                .at(period.span, "zero"),
                        );
                        ok = false;
                    }
                    if unit == ast::Unit::Episodes {
                        episode_counts.push(period.span);
                        if action.verb.name != "evaluate" {
                            self.report(
                                Diagnostic::error("E0623", format!("`{}` cannot be scheduled in episodes", action.verb.name))
                                    .at(period.span, "counted in episodes")
                                    .help("only `evaluate` runs every N episodes; count snapshots in steps (`every 5_000 steps: snapshot graph`)"),
                            );
                            ok = false;
                        }
                    }
                    let action_span = action.span;
                    let eval_envs = match &action.envs {
                        None => Some(Vec::new()),
                        Some(e) if action.verb.name != "evaluate" => {
                            self.report(
                                Diagnostic::error(
                                    "E0622",
                                    format!(
                                        "`{} … in` names envs, which only `evaluate` is measured in",
                                        action.verb.name
                                    ),
                                )
                                .at(e.span, "envs for an action that runs no test episodes")
                                .help("drop `in …`, or write `every N steps: evaluate METRIC in [ENV, …]`"),
                            );
                            None
                        }
                        Some(e) => self.env_list(m, e),
                    };
                    let action = self.action(m, action);
                    if matches!(action, Some(spec::Action::SnapshotTrajectories(_))) {
                        drawn.push(action_span);
                    }
                    match (every, action, eval_envs) {
                        (Some(every), Some(action), Some(envs)) if every > 0 => {
                            let episodes = unit == ast::Unit::Episodes;
                            eval_in.extend(envs.iter().copied());
                            schedules.push(spec::Schedule {
                                every_steps: if episodes { 0 } else { every },
                                action,
                                every_episodes: episodes.then_some(every),
                                envs: envs.iter().map(|(b, _)| self.id(*b)).collect(),
                            })
                        }
                        _ => ok = false,
                    }
                }
                EntryKind::Publish { key, every } => {
                    if publish.is_some() {
                        self.report(
                            Diagnostic::error("E0215", "`publish` is given twice").at(entry.span, "given again here"),
                        );
                        ok = false;
                        continue;
                    }
                    let key_span = key.span;
                    let key = self.string(m, key).and_then(|k| match publish_key_fault(&k) {
                        None => Some(k),
                        Some(fault) => {
                            self.report(
                                Diagnostic::error("E0218", format!("`{k}` cannot be a publishing key: {fault}"))
                                    .at(key_span, "this key")
                                    .help(
                                        "a key is chunks joined by `/`, without wildcards, e.g. \"reach/four_rooms\"",
                                    ),
                            );
                            None
                        }
                    });
                    let every = match every {
                        Some(e) => match self.count(m, e, ast::Unit::Steps) {
                            Some(0) => {
                                self.report(
                                    Diagnostic::error("E0204", "a publishing period must be at least 1 step")
                                        .at(e.span, "zero"),
                                );
                                None
                            }
                            Some(n) => Some(Some(n)),
                            None => None,
                        },
                        None => Some(None),
                    };
                    match (key, every) {
                        (Some(key), Some(every_steps)) => publish = Some(spec::Publish { key, every_steps }),
                        _ => ok = false,
                    }
                }
                EntryKind::Sweep { zip, axes } => {
                    if sweep_entry.is_some() {
                        self.report(
                            Diagnostic::error("E0215", "`sweep` is given twice")
                                .at(entry.span, "given again here")
                                .help("put every swept parameter in one `sweep { … }`"),
                        );
                        ok = false;
                        continue;
                    }
                    sweep_entry = Some((*zip, axes, entry.span));
                }
                _ => {}
            }
        }
        let sweep = match (sweep_entry, env) {
            (Some((zip, axes, span)), Some(env)) => {
                let s = self.sweep(m, zip, axes, span, env, &agents);
                ok &= s.is_some();
                s
            }
            _ => None,
        };
        // Cross-item checks against the env's kind.
        if let Some(env) = env {
            let env_field = fields.key_span("env").unwrap_or(def.name.span);
            match rewards {
                Some(r) => ok &= self.rewards_fit(r, env, fields.key_span("rewards").unwrap_or(def.name.span)),
                None => ok &= self.default_rewards_fit(env, def.name.span, env_field),
            }
            if let Some(r) = rewards {
                self.novelty_read(r, &agents, fields.key_span("rewards").unwrap_or(def.name.span));
            }
            for (agent, span) in &agents {
                let learner = match self.lowered.agents.get(agent) {
                    Some(Some(a)) => a.policy.clone().or(a.navigator.clone()),
                    _ => None,
                };
                if let Some(learner) = learner {
                    let _ = env_field;
                    ok &= self.actions_fit(&learner, env, *span, "runs in the experiment's env");
                }
                ok &= self.order_fits(*agent, env, *span);
                ok &= self.goals_fit(*agent, env, *span, env_field);
                ok &= self.novelty_fits(*agent, env, *span, env_field);
                ok &= self.skill_fits(*agent, env, *span, env_field);
            }
            for span in &drawn {
                ok &= self.trajectories_fit(env, *span, env_field);
            }
            let in_episodes = budget.is_some_and(|(_, u)| u == ast::Unit::Episodes);
            let counted: Vec<Span> = budget_span
                .filter(|_| in_episodes)
                .into_iter()
                .chain(episode_counts.iter().copied())
                .collect();
            for span in counted {
                ok &= self.episodes_end(env, span, env_field);
            }
            for (other, span) in &eval_in {
                ok &= self.shapes_fit(env, *other, *span, env_field);
            }
        }
        // an episode budget bounds the steps by the env's `max_steps`
        // (a `grid_world` without `max_steps` ends its episodes at its
        // generator's length, which only the env knows)
        let budget_steps = match (budget, env.and_then(|e| self.max_steps_of(e))) {
            (Some((n, ast::Unit::Episodes)), Some(max)) => n.saturating_mul(max),
            (Some((_, ast::Unit::Episodes)), None) => u64::MAX / 2,
            (Some((n, _)), _) => n,
            (None, _) => 0,
        };
        let env = env?;
        ok.then(|| spec::Experiment {
            doc,
            env: self.id(env),
            rewards: rewards.map_or_else(|| spec::DEFAULT_REWARDS.to_string(), |r| self.id(r)),
            agents: agents.iter().map(|(b, _)| self.id(*b)).collect(),
            seeds,
            band,
            budget_steps,
            budget_episodes: budget.and_then(|(n, u)| (u == ast::Unit::Episodes).then_some(n)),
            schedules,
            output,
            publish,
            sweep,
        })
    }

    /// `in ENV` or `in [ENV, …]`: each an env, in order.
    fn env_list(&mut self, m: usize, e: &Expr) -> Option<Vec<(Binding, Span)>> {
        let items: Vec<Expr> = match &e.kind {
            ExprKind::List(items) => items.clone(),
            _ => vec![e.clone()],
        };
        if items.is_empty() {
            self.report(
                Diagnostic::error("E0622", "`evaluate … in []` names no env")
                    .at(e.span, "an empty list")
                    .help("name at least one env, or drop `in` to evaluate in the experiment's env"),
            );
            return None;
        }
        let mut out = Vec::new();
        let mut ok = true;
        for item in &items {
            match self.reference(m, item, DefKind::Env) {
                Some(b) => out.push((b, item.span)),
                None => ok = false,
            }
        }
        ok.then_some(out)
    }

    /// The `max_steps` of env `env`'s kind, when it has one above 0.
    fn max_steps_of(&self, env: Binding) -> Option<u64> {
        let Some(Some(e)) = self.lowered.envs.get(&env) else {
            return None;
        };
        match e.kind.params.get("max_steps") {
            Some(spec::Value::Int(n)) if *n > 0 => u64::try_from(*n).ok(),
            _ => None,
        }
    }

    /// A count in episodes (at `span`) needs an env whose episodes end.
    fn episodes_end(&mut self, env: Binding, span: Span, env_field: Span) -> bool {
        let Some(Some(e)) = self.lowered.envs.get(&env).cloned() else {
            return true;
        };
        let truncates = self
            .registry
            .find(Family::Env, &e.kind.name)
            .is_some_and(|s| s.params.iter().any(|p| p.name == "max_steps"));
        if truncates {
            return true;
        }
        let name = self.item(env).name().map(|n| n.name.clone()).unwrap_or_default();
        self.report(
            Diagnostic::error(
                "E0620",
                format!(
                    "env `{name}` ({}) has no episode end, so a count of episodes never ends",
                    e.kind.name
                ),
            )
            .at(span, "counted in episodes")
            .also(env_field, "the experiment's env")
            .help("count in steps (`budget: 100_000 steps`), or give the env a `max_steps`"),
        );
        false
    }

    /// The observation, goal and action shapes of two envs agree, as far as
    /// the checker can tell: the same kind, and for `lidar_nav` the same
    /// beam count and number of actions.
    fn shapes_fit(&mut self, env: Binding, other: Binding, span: Span, env_field: Span) -> bool {
        let (Some(Some(a)), Some(Some(b))) = (
            self.lowered.envs.get(&env).cloned(),
            self.lowered.envs.get(&other).cloned(),
        ) else {
            return true;
        };
        let name = |c: &Self, x: Binding| c.item(x).name().map(|n| n.name.clone()).unwrap_or_default();
        let (an, bn) = (name(self, env), name(self, other));
        let differs = if a.kind.name != b.kind.name {
            Some(format!("`{an}` is a `{}` and `{bn}` a `{}`", a.kind.name, b.kind.name))
        } else if a.kind.name == "lidar_nav" {
            let (sa, sb) = (self.lidar_shape(&a), self.lidar_shape(&b));
            match (sa, sb) {
                (Some((ba, aa)), Some((bb, ab))) if (ba, aa) != (bb, ab) => Some(format!(
                    "`{an}` observes {} entries ({ba} beams) with {aa} actions, `{bn}` {} ({bb} beams) with {ab} actions",
                    ba + 6,
                    bb + 6
                )),
                _ => None,
            }
        } else {
            None
        };
        let Some(why) = differs else {
            return true;
        };
        self.report(
            Diagnostic::error(
                "E0621",
                format!(
                    "the policy trained in `{an}` cannot be evaluated in `{bn}`: their observations or actions differ"
                ),
            )
            .at(span, "evaluated here")
            .also(env_field, "trained here")
            .help(format!(
                "{why}; evaluate only in envs of the training env's kind, LiDAR and actions"
            )),
        );
        false
    }

    /// A `lidar_nav`'s beam count (from its arena) and number of actions.
    fn lidar_shape(&self, e: &spec::Env) -> Option<(u32, usize)> {
        let spec::Value::Ref(world) = e.kind.params.get("world")? else {
            return None;
        };
        let arena = self
            .lowered
            .arenas
            .iter()
            .find(|(b, _)| &self.id(**b) == world)
            .and_then(|(_, a)| a.as_ref())?;
        let actions = match e.kind.params.get("actions")? {
            spec::Value::List(items) => items.len(),
            _ => return None,
        };
        Some((arena.lidar.beams, actions))
    }

    /// `[a, b]` (or one name, or a let holding either) of distinct agents.
    fn agent_list(&mut self, m: usize, e: &Expr) -> Option<Vec<(Binding, Span)>> {
        if let ExprKind::Name(n) = &e.kind {
            if let Lookup::Found(b) = self.lookup(m, n) {
                if self.kind(b) == Kind::Let {
                    return self.through_let(b, e.span, |c, m, x| c.agent_list(m, x));
                }
            }
        }
        let items = match &e.kind {
            ExprKind::List(items) if items.is_empty() => {
                self.report(
                    Diagnostic::error("E0604", "an experiment needs at least one agent").at(e.span, "empty list"),
                );
                return None;
            }
            ExprKind::List(items) => items.clone(),
            _ => vec![e.clone()],
        };
        let mut ok = true;
        let mut agents: Vec<(Binding, Span)> = Vec::new();
        for item in &items {
            let Some(b) = self.reference(m, item, DefKind::Agent) else {
                ok = false;
                continue;
            };
            if let Some((_, first)) = agents.iter().find(|(x, _)| *x == b) {
                let first = *first;
                self.report(
                    Diagnostic::error(
                        "E0605",
                        format!("agent `{}` is listed twice", self.sources.text(item.span)),
                    )
                    .at(item.span, "again here")
                    .also(first, "first here"),
                );
                ok = false;
            } else {
                agents.push((b, item.span));
            }
        }
        ok.then_some(agents)
    }

    fn action(&mut self, m: usize, action: &ast::Action) -> Option<spec::Action> {
        match action.verb.name.as_str() {
            "evaluate" => {
                let Some(arg) = &action.argument else {
                    self.report(
                        Diagnostic::error("E0602", "`evaluate` needs a metric")
                            .at(action.span, "evaluate what?")
                            .help("for example `evaluate accuracy(goals: 30)`"),
                    );
                    return None;
                };
                self.component(m, arg, Family::Metric).map(spec::Action::Evaluate)
            }
            "snapshot" => {
                let Some(arg) = &action.argument else {
                    self.report(
                        Diagnostic::error("E0602", "`snapshot` needs a kind")
                            .at(action.span, "snapshot what?")
                            .help("write `snapshot graph` or `snapshot trajectories(episodes: 5)`"),
                    );
                    return None;
                };
                let callee = match &arg.kind {
                    ExprKind::Name(n) => Some(n.as_str()),
                    ExprKind::Call(c) => Some(c.callee.name.as_str()),
                    _ => None,
                };
                let kinds: Vec<&str> = self.registry.family(Family::Snapshot).map(|s| s.name).collect();
                // a let holding the kind is read by `component`
                let through_let = matches!(&arg.kind, ExprKind::Name(n)
                    if matches!(self.lookup(m, n), Lookup::Found(b) if self.kind(b) == Kind::Let));
                if !through_let && !callee.is_some_and(|c| kinds.contains(&c)) {
                    let hint = callee
                        .and_then(|c| did_you_mean(c, kinds.iter().copied()))
                        .unwrap_or_else(|| "the snapshot kinds are `graph` and `trajectories(episodes: N)`".into());
                    self.report(
                        Diagnostic::error("E0602", "`snapshot` takes `graph` or `trajectories`")
                            .at(arg.span, "expected `graph` or `trajectories`")
                            .help(hint),
                    );
                    return None;
                }
                let kind = self.component(m, arg, Family::Snapshot)?;
                Some(match kind.name.as_str() {
                    "graph" => spec::Action::SnapshotGraph,
                    _ => spec::Action::SnapshotTrajectories(kind),
                })
            }
            other => {
                let hint = did_you_mean(other, ["evaluate", "snapshot"]).unwrap_or_else(|| {
                    "the actions are `evaluate METRIC` and `snapshot graph` or `snapshot trajectories`".into()
                });
                self.report(
                    Diagnostic::error("E0603", format!("unknown action `{other}`"))
                        .at(action.verb.span, "not a schedule action")
                        .help(hint),
                );
                None
            }
        }
    }
}

/// Why `key` cannot prefix zenoh keys (its chunks are joined by `/`, none
/// empty, none holding zenoh's wildcard or reserved characters).
pub(in crate::check) fn publish_key_fault(key: &str) -> Option<&'static str> {
    if key.is_empty() {
        return Some("it is empty");
    }
    if key.starts_with('/') || key.ends_with('/') {
        return Some("it starts or ends with `/`");
    }
    if key.split('/').any(str::is_empty) {
        return Some("it has an empty chunk (`//`)");
    }
    if key.contains(['*', '$']) {
        return Some("it holds a wildcard (`*` or `$`)");
    }
    if key.contains(['?', '#']) {
        return Some("zenoh reserves `?` and `#`");
    }
    None
}
