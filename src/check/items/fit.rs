//! Cross-item checks: a learner's actions against its env's, an `order:`
//! against an env with targets, an `exact` order against the targets of its
//! road, `snapshot trajectories` against the env's kind.

use crate::check::{Binding, Checker};
use crate::diag::Diagnostic;
use crate::span::Span;
use crate::spec::{self, Component, Value};

/// Whether a learner acts in discrete or continuous action spaces.
fn learner_actions(name: &str) -> Option<bool> {
    crate::registry::Registry::get().learner(name).and_then(|d| d.discrete)
}

/// `Some(true)` for discrete envs, `Some(false)` for continuous ones.
fn env_discrete(env: &spec::Env) -> Option<bool> {
    let descriptor = crate::registry::Registry::get().env(&env.kind.name)?;
    (descriptor.discrete)(spec::Params::new("", &env.kind))
}

impl Checker<'_> {
    /// A discrete learner in a continuous env (or the reverse) is an error.
    pub(super) fn actions_fit(&mut self, learner: &Component, env: Binding, span: Span, verb: &str) -> bool {
        let Some(Some(e)) = self.lowered.envs.get(&env).cloned() else {
            return true;
        };
        let (Some(wants), Some(has)) = (learner_actions(&learner.name), env_discrete(&e)) else {
            return true;
        };
        if wants == has {
            return true;
        }
        let kind = |d: bool| if d { "discrete" } else { "continuous" };
        let env_name = self.item(env).name().map(|n| n.name.clone()).unwrap_or_default();
        let fix = if wants {
            "use `sac`, `ddpg`, `ppo` or `a2c`"
        } else {
            "use `dqn`, `c51`, `ppo` or `a2c`"
        };
        self.report(
            Diagnostic::error(
                "E0601",
                format!(
                    "`{}` needs {} actions, but env `{env_name}` ({}) has {} actions",
                    learner.name,
                    kind(wants),
                    e.kind.name,
                    kind(has)
                ),
            )
            .at(span, format!("{verb} `{env_name}`"))
            .help(format!("for a {} env, {fix}", kind(has))),
        );
        false
    }

    /// A novelty module that counts observations must be able to read the
    /// env's: `cfn` is an MLP over vectors, and an env observing
    /// `pixels(w, h)` gives it images (E0530).
    pub(super) fn novelty_fits(&mut self, agent: Binding, env: Binding, span: Span, env_field: Span) -> bool {
        let Some(Some(novelty)) = self
            .lowered
            .agents
            .get(&agent)
            .map(|a| a.as_ref().and_then(|a| a.novelty.clone()))
        else {
            return true;
        };
        let Some(Some(e)) = self.lowered.envs.get(&env).cloned() else {
            return true;
        };
        let Some(descriptor) = crate::registry::Registry::get().novelty(&novelty.name) else {
            return true;
        };
        let counts_observation = matches!(novelty.params.get("over"), Some(Value::Word(w)) if w == "observation")
            || matches!(novelty.params.get("over"), Some(Value::Call(c)) if c.name == "observation");
        let image = match e.kind.params.get("observation") {
            Some(Value::Call(c)) => c.name == "pixels",
            Some(Value::Word(w)) => w == "pixels",
            _ => false,
        };
        if descriptor.reads_images || !counts_observation || !image {
            return true;
        }
        let agent_name = self.item(agent).name().map(|n| n.name.clone()).unwrap_or_default();
        let env_name = self.item(env).name().map(|n| n.name.clone()).unwrap_or_default();
        // the agent's own `novelty:` field, where the module is chosen
        let field = match &self.item(agent).kind {
            crate::syntax::ast::ItemKind::Def(def) => def.body.iter().find_map(|entry| match &entry.kind {
                crate::syntax::ast::EntryKind::Field { key, value } if key.name == "novelty" => Some(value.span),
                _ => None,
            }),
            _ => None,
        };
        let mut d = Diagnostic::error(
            "E0530",
            format!(
                "`{}` cannot read the observations of env `{env_name}`: they are images (`pixels`), and `{}` is an MLP over vectors",
                novelty.name, novelty.name
            ),
        );
        d = match field {
            Some(f) => d
                .at(
                    f,
                    format!("agent `{agent_name}` counts observations with `{}`", novelty.name),
                )
                .also(span, format!("runs in `{env_name}`")),
            None => d.at(span, format!("agent `{agent_name}` runs in `{env_name}`")),
        };
        self.report(
            d.also(env_field, format!("`{env_name}` observes `pixels`"))
                .help(format!(
                    "count what it can read: `{}(over: goal)` counts P(s), or use `count(...)`, which counts images exactly; or give the env a vector observation",
                    novelty.name
                )),
        );
        false
    }

    /// Rewards that read `novelty` in an experiment none of whose agents has
    /// a `novelty:` stage read 0 every step (W0530).
    pub(super) fn novelty_read(&mut self, rewards: Binding, agents: &[(Binding, Span)], use_span: Span) {
        let Some(Some(r)) = self.lowered.rewards.get(&rewards) else {
            return;
        };
        let Some(&(_, read)) = r.signals.iter().find(|(s, _)| s == crate::registry::NOVELTY_SIGNAL) else {
            return;
        };
        // an agent that failed to check may have one: say nothing then
        let any = agents.iter().any(|(a, _)| {
            self.lowered
                .agents
                .get(a)
                .is_some_and(|a| a.as_ref().is_none_or(|a| a.novelty.is_some()))
        });
        if any || agents.is_empty() {
            return;
        }
        let rewards_name = self.item(rewards).name().map(|n| n.name.clone()).unwrap_or_default();
        self.report(
            Diagnostic::warning(
                "W0530",
                format!(
                    "rewards `{rewards_name}` read `novelty`, but no agent of this experiment has a `novelty:` stage"
                ),
            )
            .at(read, "0 at every step for an agent without one")
            .also(use_span, "used here")
            .help("give an agent a novelty module, e.g. `novelty: count()` or `novelty: cfn()`"),
        );
    }

    /// An `exact` order refuses more targets than Held–Karp can take.
    /// `snapshot trajectories` (at `span`) draws test episodes over the
    /// env's maze or arena: an env kind without one is an error.
    pub(super) fn trajectories_fit(&mut self, env: Binding, span: Span, env_field: Span) -> bool {
        let Some(Some(e)) = self.lowered.envs.get(&env).cloned() else {
            return true;
        };
        let Some(descriptor) = self.registry.env(&e.kind.name) else {
            return true;
        };
        if descriptor.trajectories {
            return true;
        }
        let env_name = self.item(env).name().map(|n| n.name.clone()).unwrap_or_default();
        let drawable: Vec<&str> = crate::registry::ENVS
            .iter()
            .filter(|d| d.trajectories)
            .map(|d| (d.signature)().name)
            .collect();
        self.report(
            Diagnostic::error(
                "E0608",
                format!(
                    "`snapshot trajectories` cannot draw the test episodes of env `{env_name}`: a `{}` has no maze or arena to draw them over",
                    e.kind.name
                ),
            )
            .at(span, "asked for here")
            .also(env_field, format!("`{env_name}` is a `{}`", e.kind.name))
            .help(format!(
                "trajectories are drawn only in {} envs",
                crate::diag::one_of(&drawable)
            )),
        );
        false
    }

    /// A `skill_graph` planner's nodes are goals its policy pursues: an env
    /// with no goal space (no `reach goal`) is an error (E0531).
    pub(super) fn skill_fits(&mut self, agent: Binding, env: Binding, span: Span, env_field: Span) -> bool {
        let Some(Some(planner)) = self
            .lowered
            .agents
            .get(&agent)
            .map(|a| a.as_ref().and_then(|a| a.planner.clone()))
        else {
            return true;
        };
        if planner.name != "skill_graph" {
            return true;
        }
        let Some(Some(e)) = self.lowered.envs.get(&env).cloned() else {
            return true;
        };
        let Some(descriptor) = crate::registry::Registry::get().env(&e.kind.name) else {
            return true;
        };
        if (descriptor.signature)().has_goal() {
            return true;
        }
        let agent_name = self.item(agent).name().map(|n| n.name.clone()).unwrap_or_default();
        let env_name = self.item(env).name().map(|n| n.name.clone()).unwrap_or_default();
        self.report(
            Diagnostic::error(
                "E0531",
                format!(
                    "agent `{agent_name}` plans with `skill_graph`, but env `{env_name}` ({}) has no goal space for its options' subgoals",
                    e.kind.name
                ),
            )
            .at(span, format!("runs in `{env_name}`"))
            .also(env_field, format!("`{env_name}` is a `{}`, which has no `reach goal`", e.kind.name))
            .help("a skill graph's nodes are goals its goal-conditioned policy pursues: run it in an env with goals (`grid_world`, `grid_maze`, `point_maze`, `pinball`), or use a flat agent"),
        );
        false
    }

    /// A `goals:` generator discretises the env's goal space: an env whose
    /// goals have no box (`GoalEnv::goal_bounds`: the point envs have one) is
    /// an error.
    pub(super) fn goals_fit(&mut self, agent: Binding, env: Binding, span: Span, env_field: Span) -> bool {
        let Some(Some(goals)) = self
            .lowered
            .agents
            .get(&agent)
            .map(|a| a.as_ref().and_then(|a| a.goals.clone()))
        else {
            return true;
        };
        let Some(Some(e)) = self.lowered.envs.get(&env).cloned() else {
            return true;
        };
        // the kinds whose built env answers `goal_bounds` (src/env/point.rs)
        let boxed = match e.kind.name.as_str() {
            "point_maze" => true,
            "playground" => matches!(e.kind.params.get("motion"), Some(Value::Call(m)) if m.name == "point"),
            _ => false,
        };
        if boxed {
            return true;
        }
        let agent_name = self.item(agent).name().map(|n| n.name.clone()).unwrap_or_default();
        let env_name = self.item(env).name().map(|n| n.name.clone()).unwrap_or_default();
        self.report(
            Diagnostic::error(
                "E0520",
                format!(
                    "agent `{agent_name}` draws its goals with `{}`, but env `{env_name}` ({}) has no continuous goal space to discretise",
                    goals.name, e.kind.name
                ),
            )
            .at(span, format!("runs in `{env_name}`"))
            .also(env_field, format!("`{env_name}` is a `{}`", e.kind.name))
            .help("goal generators work on the position goals of `point_maze` and `playground` with `motion: point`; run this agent there, or drop its `goals:`"),
        );
        false
    }

    pub(super) fn order_fits(&mut self, agent: Binding, env: Binding, span: Span) -> bool {
        let Some(Some(order)) = self
            .lowered
            .agents
            .get(&agent)
            .map(|a| a.as_ref().and_then(|a| a.order.clone()))
        else {
            return true;
        };
        let Some(Some(e)) = self.lowered.envs.get(&env).cloned() else {
            return true;
        };
        let has_targets = crate::registry::Registry::get()
            .env(&e.kind.name)
            .is_none_or(|d| d.targets);
        if !has_targets {
            let agent_name = self.item(agent).name().map(|n| n.name.clone()).unwrap_or_default();
            let env_name = self.item(env).name().map(|n| n.name.clone()).unwrap_or_default();
            self.report(
                Diagnostic::error(
                    "E0607",
                    format!(
                        "agent `{agent_name}` has an `order:` stage, but env `{env_name}` ({}) has no targets to order",
                        e.kind.name
                    ),
                )
                .at(span, format!("runs in `{env_name}`"))
                .help("an `order:` stage picks which of a road_env's targets to visit next: run this agent in a road_env, or drop its `order:`"),
            );
            return false;
        }
        if order.name != "exact" {
            return true;
        }
        let Some(Value::Ref(world)) = e.kind.params.get("world") else {
            return true;
        };
        let road = self
            .lowered
            .roads
            .iter()
            .find(|(b, _)| self.id(**b) == *world)
            .and_then(|(b, r)| r.clone().map(|r| (*b, r)));
        let Some((road_binding, road)) = road else {
            return true;
        };
        let count = match &road.targets {
            spec::RoadTargets::Nodes(names) => names.len(),
            spec::RoadTargets::Pick(n) => *n as usize,
            spec::RoadTargets::Random { .. } => 0,
        };
        let max = spec::MAX_EXACT;
        let agent_name = self.item(agent).name().map(|n| n.name.clone()).unwrap_or_default();
        let road_name = self
            .item(road_binding)
            .name()
            .map(|n| n.name.clone())
            .unwrap_or_default();
        // random(p:): the count is binomial; warn when more than `max` is within 4σ of the mean
        if let spec::RoadTargets::Random { p, .. } = &road.targets {
            let n = road.nodes.len() as f64;
            let (mean, sd) = (n * p, (n * p * (1.0 - p)).sqrt());
            if mean + 4.0 * sd > max as f64 {
                self.report(
                    Diagnostic::warning(
                        "W0601",
                        format!(
                            "agent `{agent_name}` orders targets with `exact`, which takes at most {max}; \
                             road `{road_name}` draws each of its {} nodes as a target with p {p}",
                            road.nodes.len()
                        ),
                    )
                    .at(span, format!("about {mean:.0} ± {sd:.0} targets an episode"))
                    .help(
                        "an episode with more stops the job with an error; \
                         use `aco(...)` or `nearest_neighbour(two_opt: true)`",
                    ),
                );
            }
        }
        if count <= max {
            return true;
        }
        self.report(
            Diagnostic::error(
                "E0606",
                format!(
                    "agent `{agent_name}` orders targets with `exact`, which takes at most {max}; \
                     road `{road_name}` has {count}"
                ),
            )
            .at(span, format!("runs on road `{road_name}` with {count} targets"))
            .help("use `aco(ants: 20, iterations: 100)` or `nearest_neighbour(two_opt: true)` for many targets"),
        );
        false
    }
}
