//! The registry: the one list of every component's descriptor.
//!
//! A component of reach (an env kind, learner, planner, orderer, road or
//! maze generator, metric or curriculum) lives in its own module, which exports
//! one descriptor: its [`Signature`] (parameters with types, ranges,
//! defaults and docs; an env's events and signals) and how it is built from
//! its checked parameters. This module only lists them. The checker,
//! `reach help`, the REPL's `:help` and completion read the signatures; the
//! runtime builds through the descriptors; the docs' tables come from the
//! same list. Adding a component is its own file plus one line here.

pub mod cost;

use std::sync::LazyLock;

pub use crate::env::Positions;
pub use crate::signature::*;

use crate::env::curriculum::{self, CurriculumDescriptor};
use crate::env::{grid, lidar, playground, point, road, EnvDescriptor};
use crate::learn::{dqn, pg, random, sac, LearnerDescriptor};
use crate::metric::{accuracy, goal_rate, mean_reward, score, MetricDescriptor};
use crate::plan::kinds::PlannerDescriptor;
use crate::plan::orderers::{self, OrdererDescriptor};
use crate::plan::{po_rgl, rgl, sgm, sorb, tc_rgl};
use crate::world::generators::{self, RoadGeneratorDescriptor};
use crate::world::maze_generators::{self, MazeGeneratorDescriptor};

/// Environment kinds: `env NAME = KIND(world) { … }`.
pub static ENVS: &[&EnvDescriptor] = &[
    &grid::GRID_MAZE,
    &point::POINT_MAZE,
    &playground::PLAYGROUND,
    &road::ROAD_ENV,
    &lidar::LIDAR_NAV,
    &crate::env::corridor::CORRIDOR,
];

/// Learners: `policy:` and `navigator:`.
pub static LEARNERS: &[&LearnerDescriptor] = &[&dqn::DQN, &dqn::C51, &sac::SAC, &pg::PPO, &pg::A2C, &random::RANDOM];

/// Planners: `planner:`.
pub static PLANNERS: &[&PlannerDescriptor] = &[&rgl::RGL, &po_rgl::PO_RGL, &tc_rgl::TC_RGL, &sorb::SORB, &sgm::SGM];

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

/// Pretraining curricula: `curriculum:`.
pub static CURRICULA: &[&CurriculumDescriptor] = &[&curriculum::GOAL_DISC];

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
        }
    }
}

/// Every registered component's signature, with its descriptor.
pub struct Registry {
    pub components: Vec<Signature>,
    descriptors: Vec<Descriptor>,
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
                .collect();
            Registry {
                components: descriptors.iter().map(|d| d.signature()).collect(),
                descriptors,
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

    pub fn family(&self, family: Family) -> impl Iterator<Item = &Signature> {
        self.components.iter().filter(move |c| c.family == family)
    }

    /// Every event any environment emits, for checking a rewards block on
    /// its own.
    pub fn all_events(&self) -> impl Iterator<Item = &EventSig> {
        self.family(Family::Env).flat_map(|e| e.events.iter())
    }

    /// Every component by family, a line each with its parameters' names
    /// under it, as `reach help` and the REPL's `:help` list them.
    pub fn listing(&self) -> String {
        let mut out = String::new();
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

    /// The parameter documentation of every component named `name`
    /// (`None`: there is none).
    pub fn describe(&self, name: &str) -> Option<String> {
        let found: String = self
            .components
            .iter()
            .filter(|c| c.name == name)
            .map(describe_signature)
            .collect();
        (!found.is_empty()).then_some(found)
    }

    /// `docs/components.md`: every component's parameters, and every env
    /// kind's events and signals, as Markdown tables.
    pub fn markdown(&self) -> String {
        let cell = |s: &str| s.replace('|', "\\|");
        let mut out = String::from(
            "# Components\n\n\
             Generated from the registry (`src/registry/`) by \
             `REACH_BLESS=1 cargo test --lib registry`; a test keeps it current. \
             `reach help NAME` prints the same for one component.\n",
        );
        for family in Family::all() {
            out.push_str(&format!("\n## {}\n", family.plural()));
            for sig in self.family(family) {
                out.push_str(&format!("\n### `{}`\n\n{}\n", sig.name, cell(sig.doc)));
                if !sig.params.is_empty() {
                    out.push_str("\n| parameter | type | default | meaning |\n| --- | --- | --- | --- |\n");
                    for param in &sig.params {
                        let default = match (&param.default, param.optional) {
                            (Some(d), _) => format!("`{d}`"),
                            (None, true) => "(optional)".to_string(),
                            (None, false) => "(required)".to_string(),
                        };
                        out.push_str(&format!(
                            "| `{}` | {} | {} | {} |\n",
                            param.name,
                            cell(&param.ty.describe()),
                            cell(&default),
                            cell(param.doc)
                        ));
                    }
                }
                if !sig.events.is_empty() {
                    let events: Vec<String> = sig.events.iter().map(|e| format!("`{}`", e.form())).collect();
                    out.push_str(&format!("\nEvents: {}.\n", events.join(", ")));
                }
                if !sig.signals.is_empty() {
                    let signals: Vec<String> = sig.signals.iter().map(|s| format!("`{s}`")).collect();
                    out.push_str(&format!("\nSignals: {}.\n", signals.join(", ")));
                }
            }
        }
        out
    }

    pub fn all_signals(&self) -> Vec<&'static str> {
        let mut signals: Vec<&'static str> = self
            .family(Family::Env)
            .flat_map(|e| e.signals.iter().copied())
            .collect();
        signals.sort_unstable();
        signals.dedup();
        signals
    }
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
    fn help_text_shows_defaults_and_variants() {
        let rgl = Registry::get().find(Family::Planner, "rgl").expect("rgl is registered");
        let text = describe_signature(rgl);
        assert!(text.contains("eta_node: a number = 0.5"), "{text}");
        let grid = Registry::get()
            .find(Family::Env, "grid_maze")
            .expect("grid_maze is registered");
        let text = describe_signature(grid);
        assert!(text.contains("world: the name of a maze (required)"), "{text}");
        assert!(text.contains("on reach goal"), "{text}");
    }
}
