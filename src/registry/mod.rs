//! The registry: the one list of every component's descriptor.
//!
//! A component of reach (an env kind, learner, planner, orderer, road or
//! maze generator, metric, curriculum, snapshot kind or novelty module) lives in its own module, which exports
//! one descriptor: its [`Signature`] (parameters with types, ranges,
//! defaults and docs; an env's events and signals) and how it is built from
//! its checked parameters. This module only lists them. The checker,
//! `reach help`, the REPL's `:help` and completion read the signatures; the
//! runtime builds through the descriptors; the docs' tables come from the
//! same list. Adding a component is its own file plus one line here.

pub mod cost;
pub mod items;

use std::sync::LazyLock;

pub use crate::env::Positions;
pub use crate::signature::*;
pub use items::{describe_syntax, Catalogue, Form, Item, Syntax, SyntaxKind};

use crate::env::curriculum::{self, CurriculumDescriptor};
use crate::env::{grid, lidar, pinball, playground, point, road, EnvDescriptor};
use crate::learn::gsrl::{self, GoalsDescriptor};
use crate::learn::novelty::{cfn, count, NoveltyDescriptor};
use crate::learn::{ddpg, dqn, pg, random, sac, LearnerDescriptor};
use crate::metric::snapshot::{self, SnapshotDescriptor};
use crate::metric::{accuracy, goal_rate, mean_reward, score, MetricDescriptor};
use crate::plan::kinds::PlannerDescriptor;
use crate::plan::orderers::{self, OrdererDescriptor};
use crate::plan::{po_rgl, rgl, sgm, skill_planner, sorb, tc_rgl};
use crate::world::generators::{self, RoadGeneratorDescriptor};
use crate::world::maze_generators::{self, MazeGeneratorDescriptor};

/// Environment kinds: `env NAME = KIND(world) { … }`.
pub static ENVS: &[&EnvDescriptor] = &[
    &grid::GRID_MAZE,
    &crate::env::grid_world::GRID_WORLD,
    &point::POINT_MAZE,
    &playground::PLAYGROUND,
    &road::ROAD_ENV,
    &lidar::LIDAR_NAV,
    &pinball::PINBALL,
    &crate::env::corridor::CORRIDOR,
];

/// Learners: `policy:` and `navigator:`.
pub static LEARNERS: &[&LearnerDescriptor] = &[
    &dqn::DQN,
    &dqn::C51,
    &sac::SAC,
    &ddpg::DDPG,
    &pg::PPO,
    &pg::A2C,
    &random::RANDOM,
];

/// Planners: `planner:`.
pub static PLANNERS: &[&PlannerDescriptor] = &[
    &rgl::RGL,
    &po_rgl::PO_RGL,
    &tc_rgl::TC_RGL,
    &sorb::SORB,
    &sgm::SGM,
    &skill_planner::SKILL_GRAPH,
];

/// Target orderers: `order:`.
pub static ORDERERS: &[&OrdererDescriptor] = &[
    &orderers::NEAREST_NEIGHBOUR,
    &orderers::ACO,
    &orderers::EXACT,
    &orderers::TWO_OPT,
];

/// Road generators: `road NAME = GENERATOR(…)`.
pub static ROAD_GENERATORS: &[&RoadGeneratorDescriptor] = &[&generators::GRID];

/// Maze generators: `maze NAME = GENERATOR(size: N, seed: K)`.
pub static MAZE_GENERATORS: &[&MazeGeneratorDescriptor] = &[
    &maze_generators::BACKTRACKER,
    &maze_generators::ROOMS,
    &maze_generators::SPIRAL,
    &maze_generators::COMB,
];

/// Metrics: `every N steps: evaluate METRIC`.
pub static METRICS: &[&MetricDescriptor] = &[
    &accuracy::ACCURACY,
    &goal_rate::GOAL_RATE,
    &score::SCORE,
    &mean_reward::MEAN_REWARD,
];

/// Goal generators of training episodes: `goals:`.
pub static GOAL_GENERATORS: &[&GoalsDescriptor] = &[&gsrl::GSRL, &crate::learn::hgg::HGG];

/// Pretraining curricula: `curriculum:`.
pub static CURRICULA: &[&CurriculumDescriptor] = &[&curriculum::GOAL_DISC];

/// Snapshot kinds: `every N steps: snapshot KIND`.
pub static SNAPSHOTS: &[&SnapshotDescriptor] = &[&snapshot::GRAPH, &snapshot::TRAJECTORIES];

/// Novelty modules: `novelty:`.
pub static NOVELTIES: &[&NoveltyDescriptor] = &[&count::COUNT, &cfn::CFN];

/// What builds or runs a registered component.
#[derive(Clone, Copy)]
pub enum Descriptor {
    Env(&'static EnvDescriptor),
    Learner(&'static LearnerDescriptor),
    Planner(&'static PlannerDescriptor),
    Orderer(&'static OrdererDescriptor),
    RoadGenerator(&'static RoadGeneratorDescriptor),
    MazeGenerator(&'static MazeGeneratorDescriptor),
    Metric(&'static MetricDescriptor),
    Curriculum(&'static CurriculumDescriptor),
    Snapshot(&'static SnapshotDescriptor),
    Goals(&'static GoalsDescriptor),
    Novelty(&'static NoveltyDescriptor),
}

impl Descriptor {
    fn signature(self) -> Signature {
        match self {
            Descriptor::Env(d) => (d.signature)(),
            Descriptor::Learner(d) => (d.signature)(),
            Descriptor::Planner(d) => (d.signature)(),
            Descriptor::Orderer(d) => (d.signature)(),
            Descriptor::RoadGenerator(d) => (d.signature)(),
            Descriptor::MazeGenerator(d) => (d.signature)(),
            Descriptor::Metric(d) => (d.signature)(),
            Descriptor::Curriculum(d) => (d.signature)(),
            Descriptor::Snapshot(d) => (d.signature)(),
            Descriptor::Goals(d) => (d.signature)(),
            Descriptor::Novelty(d) => (d.signature)(),
        }
    }
}

/// Every registered component's signature, with its descriptor.
pub struct Registry {
    pub components: Vec<Signature>,
    descriptors: Vec<Descriptor>,
    /// The items of a script, their statement lines and value forms.
    pub syntax: Catalogue,
}

impl std::fmt::Debug for Registry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Registry")
            .field("components", &self.components)
            .finish()
    }
}

impl Registry {
    pub fn get() -> &'static Registry {
        static REGISTRY: LazyLock<Registry> = LazyLock::new(|| {
            let descriptors: Vec<Descriptor> = ENVS
                .iter()
                .map(|&d| Descriptor::Env(d))
                .chain(LEARNERS.iter().map(|&d| Descriptor::Learner(d)))
                .chain(PLANNERS.iter().map(|&d| Descriptor::Planner(d)))
                .chain(ORDERERS.iter().map(|&d| Descriptor::Orderer(d)))
                .chain(ROAD_GENERATORS.iter().map(|&d| Descriptor::RoadGenerator(d)))
                .chain(MAZE_GENERATORS.iter().map(|&d| Descriptor::MazeGenerator(d)))
                .chain(METRICS.iter().map(|&d| Descriptor::Metric(d)))
                .chain(CURRICULA.iter().map(|&d| Descriptor::Curriculum(d)))
                .chain(SNAPSHOTS.iter().map(|&d| Descriptor::Snapshot(d)))
                .chain(GOAL_GENERATORS.iter().map(|&d| Descriptor::Goals(d)))
                .chain(NOVELTIES.iter().map(|&d| Descriptor::Novelty(d)))
                .collect();
            Registry {
                components: descriptors.iter().map(|d| d.signature()).collect(),
                descriptors,
                syntax: Catalogue::new(),
            }
        });
        &REGISTRY
    }

    pub fn find(&self, family: Family, name: &str) -> Option<&Signature> {
        self.components.iter().find(|c| c.family == family && c.name == name)
    }

    /// The descriptor of component `name` of `family`.
    pub fn descriptor(&self, family: Family, name: &str) -> Option<Descriptor> {
        self.components
            .iter()
            .position(|c| c.family == family && c.name == name)
            .map(|i| self.descriptors[i])
    }

    pub fn env(&self, name: &str) -> Option<&'static EnvDescriptor> {
        match self.descriptor(Family::Env, name)? {
            Descriptor::Env(d) => Some(d),
            _ => None,
        }
    }

    pub fn learner(&self, name: &str) -> Option<&'static LearnerDescriptor> {
        match self.descriptor(Family::Learner, name)? {
            Descriptor::Learner(d) => Some(d),
            _ => None,
        }
    }

    pub fn planner(&self, name: &str) -> Option<&'static PlannerDescriptor> {
        match self.descriptor(Family::Planner, name)? {
            Descriptor::Planner(d) => Some(d),
            _ => None,
        }
    }

    pub fn orderer(&self, name: &str) -> Option<&'static OrdererDescriptor> {
        match self.descriptor(Family::Orderer, name)? {
            Descriptor::Orderer(d) => Some(d),
            _ => None,
        }
    }

    pub fn road_generator(&self, name: &str) -> Option<&'static RoadGeneratorDescriptor> {
        match self.descriptor(Family::RoadGenerator, name)? {
            Descriptor::RoadGenerator(d) => Some(d),
            _ => None,
        }
    }

    pub fn maze_generator(&self, name: &str) -> Option<&'static MazeGeneratorDescriptor> {
        match self.descriptor(Family::MazeGenerator, name)? {
            Descriptor::MazeGenerator(d) => Some(d),
            _ => None,
        }
    }

    pub fn metric(&self, name: &str) -> Option<&'static MetricDescriptor> {
        match self.descriptor(Family::Metric, name)? {
            Descriptor::Metric(d) => Some(d),
            _ => None,
        }
    }

    pub fn curriculum(&self, name: &str) -> Option<&'static CurriculumDescriptor> {
        match self.descriptor(Family::Curriculum, name)? {
            Descriptor::Curriculum(d) => Some(d),
            _ => None,
        }
    }

    pub fn goals(&self, name: &str) -> Option<&'static GoalsDescriptor> {
        match self.descriptor(Family::Goals, name)? {
            Descriptor::Goals(d) => Some(d),
            _ => None,
        }
    }

    pub fn snapshot(&self, name: &str) -> Option<&'static SnapshotDescriptor> {
        match self.descriptor(Family::Snapshot, name)? {
            Descriptor::Snapshot(d) => Some(d),
            _ => None,
        }
    }

    pub fn novelty(&self, name: &str) -> Option<&'static NoveltyDescriptor> {
        match self.descriptor(Family::Novelty, name)? {
            Descriptor::Novelty(d) => Some(d),
            _ => None,
        }
    }

    pub fn family(&self, family: Family) -> impl Iterator<Item = &Signature> {
        self.components.iter().filter(move |c| c.family == family)
    }

    /// Every event any environment emits, for checking a rewards block on
    /// its own.
    pub fn all_events(&self) -> impl Iterator<Item = &EventSig> {
        self.family(Family::Env).flat_map(|e| e.events.iter())
    }

    /// The syntax of an item, as the checker reads its fields and lines.
    pub fn item(&self, item: Item) -> &Syntax {
        self.syntax.item(item)
    }

    /// Every name `reach help NAME` knows: items, lines, value forms and
    /// components.
    pub fn help_names(&self) -> impl Iterator<Item = &'static str> + '_ {
        let syntax = self.syntax.entries.iter().flat_map(|s| s.names.iter().copied());
        syntax.chain(self.components.iter().map(|c| c.name))
    }

    /// Every item, statement line and value form, then every component by
    /// family, a line each with its fields or parameters under it, as `reach
    /// help` and the REPL's `:help` list them.
    pub fn listing(&self) -> String {
        let mut out = String::new();
        for kind in [SyntaxKind::Item, SyntaxKind::Statement, SyntaxKind::Value] {
            let heading = match kind {
                SyntaxKind::Item => "items (`reach help ITEM` for its fields and an example)",
                SyntaxKind::Statement => "lines inside items",
                SyntaxKind::Value => "value forms",
            };
            out.push_str(&format!("\n{heading}:\n"));
            for s in self.syntax.entries.iter().filter(|s| s.kind == kind) {
                out.push_str(&format!("  {:<18} {}\n", s.name(), s.form));
                let fields = s.field_names();
                if kind == SyntaxKind::Item && !fields.is_empty() {
                    out.push_str(&format!("  {:<18}   fields: {}\n", "", fields.join(", ")));
                }
            }
        }
        for family in Family::all() {
            out.push_str(&format!("\n{}:\n", family.plural()));
            for sig in self.family(family) {
                out.push_str(&format!("  {:<18} {}\n", sig.name, sig.doc));
                let params: Vec<&str> = sig.params.iter().map(|p| p.name).collect();
                if !params.is_empty() {
                    out.push_str(&format!("  {:<18}   parameters: {}\n", "", params.join(", ")));
                }
            }
        }
        out
    }

    /// The documentation of every item, line, value form and component
    /// named `name` (`None`: there is none).
    pub fn describe(&self, name: &str) -> Option<String> {
        let syntax = self.syntax.find(name).map(describe_syntax);
        let components = self
            .components
            .iter()
            .filter(|c| c.name == name)
            .map(describe_signature);
        let found: Vec<String> = syntax.chain(components).collect();
        (!found.is_empty()).then(|| found.join("\n"))
    }

    /// `docs/components.md`: every component's parameters, and every env
    /// kind's events and signals, as Markdown tables.
    pub fn markdown(&self) -> String {
        let cell = |s: &str| s.replace('|', "\\|");
        let mut out = String::from(
            "# Components\n\n\
             Generated from the registry (`src/registry/`) by \
             `REACH_BLESS=1 cargo test --lib registry`; a test keeps it current. \
             `reach help NAME` prints the same for one item or component.\n",
        );
        for (kind, heading) in [
            (SyntaxKind::Item, "Items"),
            (SyntaxKind::Statement, "Lines inside items"),
            (SyntaxKind::Value, "Value forms"),
        ] {
            out.push_str(&format!("\n## {heading}\n"));
            for s in self.syntax.entries.iter().filter(|s| s.kind == kind) {
                let names: Vec<String> = s.names.iter().map(|n| format!("`{n}`")).collect();
                out.push_str(&format!(
                    "\n### {}\n\n`{}`\n\n{}\n",
                    names.join(", "),
                    s.form,
                    cell(s.doc)
                ));
                if !s.within.is_empty() {
                    out.push_str(&format!("\nIn: {}.\n", s.within));
                }
                if !s.fields.is_empty() {
                    let what = if kind == SyntaxKind::Item { "field" } else { "parameter" };
                    out.push_str(&format!(
                        "\n| {what} | type | default | meaning |\n| --- | --- | --- | --- |\n"
                    ));
                    for param in &s.fields {
                        out.push_str(&param_row(param));
                    }
                }
                if !s.forms.is_empty() {
                    let lines: Vec<String> = s.forms.iter().map(|f| format!("`{}`", f.help_name())).collect();
                    out.push_str(&format!("\nLines: {}.\n", lines.join(", ")));
                }
                out.push_str(&format!("\n```reach\n{}\n```\n", s.example));
            }
        }
        for family in Family::all() {
            out.push_str(&format!("\n## {}\n", family.plural()));
            for sig in self.family(family) {
                out.push_str(&format!("\n### `{}`\n\n{}\n", sig.name, cell(sig.doc)));
                if !sig.params.is_empty() {
                    out.push_str("\n| parameter | type | default | meaning |\n| --- | --- | --- | --- |\n");
                    for param in &sig.params {
                        out.push_str(&param_row(param));
                    }
                }
                if !sig.events.is_empty() {
                    let events: Vec<String> = sig.events.iter().map(|e| format!("`{}`", e.form())).collect();
                    out.push_str(&format!("\nEvents: {}.\n", events.join(", ")));
                }
                if !sig.signals.is_empty() {
                    out.push_str("\n| signal | meaning |\n| --- | --- |\n");
                    for signal in &sig.signals {
                        out.push_str(&format!("| `{}` | {} |\n", signal.name, cell(signal.doc)));
                    }
                }
            }
        }
        out
    }

    pub fn all_signals(&self) -> Vec<&'static str> {
        let mut signals: Vec<&'static str> = self
            .family(Family::Env)
            .flat_map(|e| e.signals.iter().map(|s| s.name))
            .collect();
        // the bonus of an agent's `novelty:` stage, in every env
        signals.push(NOVELTY_SIGNAL);
        signals.sort_unstable();
        signals.dedup();
        signals
    }
}

/// A parameter or field as a row of `docs/components.md`.
fn param_row(param: &Param) -> String {
    let cell = |s: &str| s.replace('|', "\\|");
    let default = match (&param.default, param.optional) {
        (Some(d), _) => format!("`{d}`"),
        (None, true) => "(optional)".to_string(),
        (None, false) => "(required)".to_string(),
    };
    format!(
        "| `{}` | {} | {} | {} |\n",
        param.name,
        cell(&param.ty.describe_with_range()),
        cell(&default),
        cell(param.doc)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn docs_components_md_is_the_registry() {
        let want = Registry::get().markdown();
        let path = std::path::Path::new("docs/components.md");
        if std::env::var_os("REACH_BLESS").is_some() {
            std::fs::write(path, &want).expect("docs/components.md is writable");
        }
        let have = std::fs::read_to_string(path).unwrap_or_default();
        assert!(
            have == want,
            "docs/components.md is stale: run `REACH_BLESS=1 cargo test --lib registry`"
        );
    }

    /// Every default is a valid value of its own parameter's type.
    fn check_param(owner: &str, param: &Param) {
        let at = format!("{owner}.{}", param.name);
        assert!(
            param.default.is_some() || !param.doc.is_empty(),
            "{at} has neither a default nor a doc"
        );
        assert!(!param.doc.is_empty(), "{at} has no doc");
        let Some(default) = &param.default else { return };
        match (&param.ty, default) {
            (Ty::Int { min, max }, Default::Int(n)) => assert!(min <= n && n <= max, "{at} default {n} outside range"),
            (Ty::Float { min, max }, Default::Float(x)) => {
                assert!(*min <= *x && x <= max, "{at} default {x} outside range")
            }
            (Ty::Float { min, max }, Default::Int(n)) => assert!(*min <= *n as f64 && *n as f64 <= *max, "{at}"),
            (Ty::Bool, Default::Bool(_)) | (Ty::Str, Default::Str(_)) => {}
            (Ty::IntList { min_len }, Default::IntList(items)) => assert!(items.len() >= *min_len, "{at}"),
            (Ty::Words(allowed), Default::Words(words)) => assert!(words.iter().all(|w| allowed.contains(w)), "{at}"),
            (Ty::Choice(variants), Default::Word(w)) => {
                let v = variants
                    .iter()
                    .find(|v| v.name == *w)
                    .unwrap_or_else(|| panic!("{at}: no variant {w}"));
                assert!(
                    v.params.iter().all(|p| p.default.is_some() || p.optional),
                    "{at}: variant {w} needs arguments"
                );
            }
            (Ty::Choice(variants), Default::Call(w, args)) => {
                let v = variants
                    .iter()
                    .find(|v| v.name == *w)
                    .unwrap_or_else(|| panic!("{at}: no variant {w}"));
                assert!(args.len() <= v.params.len(), "{at}: too many arguments for {w}");
            }
            (Ty::Component(family), Default::Word(w)) => {
                assert!(Registry::get().find(*family, w).is_some(), "{at}: no component {w}");
            }
            (ty, d) => panic!("{at}: default {d} does not fit {}", ty.describe()),
        }
        if let Ty::Choice(variants) = &param.ty {
            for v in variants {
                assert!(!v.doc.is_empty(), "{at}: variant {} has no doc", v.name);
                for p in &v.params {
                    check_param(&format!("{at}({})", v.name), p);
                }
            }
        }
    }

    #[test]
    fn every_default_fits_its_parameter() {
        let registry = Registry::get();
        assert!(registry.components.len() >= 25);
        for sig in &registry.components {
            assert!(!sig.doc.is_empty(), "{} has no doc", sig.name);
            let mut names: Vec<&str> = sig.params.iter().map(|p| p.name).collect();
            names.sort_unstable();
            names.dedup();
            assert_eq!(names.len(), sig.params.len(), "{} has a duplicated parameter", sig.name);
            for p in &sig.params {
                check_param(sig.name, p);
            }
        }
    }

    #[test]
    fn names_are_unique_within_a_family_and_envs_declare_events() {
        let registry = Registry::get();
        for family in Family::all() {
            let mut names: Vec<&str> = registry.family(family).map(|s| s.name).collect();
            let n = names.len();
            names.sort_unstable();
            names.dedup();
            assert_eq!(names.len(), n, "duplicate {}", family.describe());
        }
        for env in registry.family(Family::Env) {
            assert!(
                !env.events.is_empty() && !env.signals.is_empty(),
                "{} declares no events or signals",
                env.name
            );
        }
    }

    #[test]
    fn ranges_are_shown_in_interval_notation() {
        assert_eq!(
            Ty::Float {
                min: f64::MIN_POSITIVE,
                max: 1.0
            }
            .describe_with_range(),
            "a number in (0, 1]"
        );
        assert_eq!(Ty::Float { min: 0.0, max: 1.0 }.range().as_deref(), Some("in [0, 1]"));
        assert_eq!(
            Ty::Float {
                min: 0.0,
                max: f64::MAX
            }
            .range()
            .as_deref(),
            Some("≥ 0")
        );
        assert_eq!(
            Ty::Float {
                min: f64::MIN_POSITIVE,
                max: f64::MAX
            }
            .range()
            .as_deref(),
            Some("> 0")
        );
        assert_eq!(
            Ty::Float {
                min: f64::MIN,
                max: 5.0
            }
            .range()
            .as_deref(),
            Some("≤ 5")
        );
        assert_eq!(
            Ty::Float {
                min: f64::MIN,
                max: f64::MAX
            }
            .range(),
            None
        );
        assert_eq!(Ty::Int { min: 1, max: 64 }.range().as_deref(), Some("in [1, 64]"));
        assert_eq!(
            Ty::Int {
                min: 1,
                max: i64::from(u32::MAX)
            }
            .range()
            .as_deref(),
            Some("≥ 1")
        );
        assert_eq!(
            Ty::FloatRange { min: 0.0, max: 1000.0 }.range().as_deref(),
            Some("within [0, 1000]")
        );
        assert_eq!(Ty::Bool.range(), None);
    }

    #[test]
    fn docs_components_md_shows_ranges() {
        let md = Registry::get().markdown();
        assert!(md.contains("| `eta_node` | a number in [0, 1] | `0.5` |"), "{md}");
        assert!(md.contains("| `lr` | a number > 0 | `0.001` |"), "{md}");
    }

    #[test]
    fn help_text_shows_defaults_and_variants() {
        let rgl = Registry::get().find(Family::Planner, "rgl").expect("rgl is registered");
        let text = describe_signature(rgl);
        assert!(text.contains("eta_node: a number in [0, 1] = 0.5"), "{text}");
        assert!(text.contains("reach_steps: an integer ≥ 1 = 50"), "{text}");
        assert!(text.contains("replans: an integer in [0, 1000]"), "{text}");
        let dqn = Registry::get().find(Family::Learner, "dqn").expect("dqn is registered");
        let text = describe_signature(dqn);
        assert!(text.contains("lr: a number > 0 = 0.001"), "{text}");
        // a variant's parameters with their ranges
        assert!(
            text.contains("k: an integer ≥ 1 = 4 — relabelled goals per transition"),
            "{text}"
        );
        let grid = Registry::get()
            .find(Family::Env, "grid_maze")
            .expect("grid_maze is registered");
        let text = describe_signature(grid);
        assert!(text.contains("world: the name of a maze (required)"), "{text}");
        assert!(text.contains("on reach goal"), "{text}");
        assert!(text.contains("goal_distance: Euclidean"), "{text}");
        assert!(text.contains("path_distance: shortest path"), "{text}");
    }
}
