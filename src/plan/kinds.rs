//! What the planners' descriptors share: [`PlannerDescriptor`], the
//! parameters common to several variants, and how a planner's parameters
//! become the [`Planner`]'s [`Settings`]. Each variant's descriptor is in
//! its own file (`rgl.rs`, `po_rgl.rs`, `tc_rgl.rs`, `sorb.rs`, `sgm.rs`).

use super::planner::{planner_rng, Planner, PlannerKind, Settings};
use super::tc_rgl::TcSettings;
use crate::signature::params::{choice, int, p, positive, positive_int, unit_interval, v};
use crate::signature::{Default as D, Param, Signature, Ty};
use crate::spec::{BuildError, Component, Params, Value};

/// A planner as the registry lists it.
pub struct PlannerDescriptor {
    pub signature: fn() -> Signature,
    pub kind: PlannerKind,
}

impl PlannerDescriptor {
    /// The planner of `planner:` component `p`, for a `policy` (whose
    /// discount SoRB and SGM need) in an env with these goals.
    pub fn build(
        &self,
        p: Params<'_>,
        policy: &Component,
        goal_dim: usize,
        reach_threshold: f64,
        seed: u64,
    ) -> Result<Planner, BuildError> {
        Ok(Planner::new(
            settings(self.kind, p, policy, reach_threshold)?,
            goal_dim,
            planner_rng(seed),
        ))
    }
}

/// `replans`, shared by every planner.
pub(super) fn replans() -> Param {
    p(
        "replans",
        int(0, 1000),
        D::Int(3),
        "evaluation: replans after a failed subgoal before giving up, avoiding what failed (reach's addition; 0 = the paper's give up at the first failure)",
    )
}

/// The parameters of RGL, shared by its variants.
pub(super) fn rgl_params() -> Vec<Param> {
    vec![
        p("eta_node", unit_interval(), D::Float(0.5), "normalised distance beyond which an explored state becomes a node (code default 0.5; paper table 6 grid: 0.1)"),
        p("eta_edge", unit_interval(), D::Float(0.7), "normalised distance below which two nodes are linked (code default 0.7; table 6 grid: 0.2)"),
        p("eta_reach", positive(), D::Float(0.8), "distance at which a subgoal counts as reached (code tolerance_radius 0.8; table 6 grid: 1)"),
        p("reach_steps", positive_int(), D::Int(50), "steps allowed per subgoal (and for the final goal) before the edge fails; the planner's tasks end by these, not by the env's `max_steps`"),
        replans(),
        p("explore_steps", positive_int(), D::Int(90), "exploration steps from the selected node"),
        p("explore_range", positive(), D::Float(2.0), "radius of exploration goals around the node (code and table 6 grid: 2; the authors' grid runner: 5)"),
        p("explore_patience", int(0, i64::from(u32::MAX)), D::Int(0), "steps spent on one exploration goal before another is drawn; 0 waits until it is reached or the exploration ends"),
        p(
            "explore_around",
            choice(vec![
                v("node", "every exploration goal is drawn around the exploration node (the code's reading)", vec![]),
                v("last_goal", "after reaching one, the next is drawn around where the agent is, so exploration can leave the node's neighbourhood (reach's option)", vec![]),
            ]),
            D::Word("node"),
            "where exploration goals are drawn",
        ),
        Param {
            name: "bridge",
            ty: Ty::Bool,
            default: None,
            optional: true,
            doc: "grow keeps a candidate near a node when it links two nodes that no finite path joins: a failed edge round a corner of a 1-wide corridor otherwise cuts the graph for good (reach's addition; absent = false, the paper's rule)",
        },
        Param {
            name: "travelled",
            ty: positive(),
            default: None,
            optional: true,
            doc: "a goal-space radius: grow calls a candidate near a node (eta_node both ways) redundant only if the agent travelled between them, that is the exploration trail reached the candidate from within this radius of the node without leaving the node's eta_node neighbourhood. d^pi cannot see walls, so parallel 1-wide corridors (comb teeth, spiral rings) otherwise merge and the graph never enters the next one. Keep it below the distance between two corridors (2 in a block maze, whose walls are a tile thick; 1 would merge the cells of a thin-wall maze) (reach's addition; absent = the paper's rule)",
        },
    ]
}

fn settings(
    kind: PlannerKind,
    p: Params<'_>,
    policy: &Component,
    reach_threshold: f64,
) -> Result<Settings, BuildError> {
    let component = p.c;
    let opt = |key: &str| component.params.contains_key(key);
    let float = |key: &str, default: f64| if opt(key) { p.float(key) } else { Ok(default) };
    let gamma = match policy.params.get("gamma") {
        Some(Value::Float(g)) => *g as f32,
        _ => 0.99,
    };
    let tc = if kind == PlannerKind::TcRgl {
        Some(TcSettings {
            hidden: p.ints("hidden")?,
            lr: p.float("lr")?,
            batch: p.size("batch")?,
            edge_length: p.size("edge_length")?,
            updates: p.size("updates")?,
        })
    } else {
        None
    };
    let skill = if kind == PlannerKind::SkillGraph {
        Some(super::skill_planner::settings(&p, f64::from(gamma))?)
    } else {
        None
    };
    let settings = Settings {
        kind,
        eta_node: float("eta_node", 0.0)? as f32,
        eta_edge: float("eta_edge", 0.0)? as f32,
        // SoRB and SGM subgoals are reached as the env reaches goals
        eta_reach: float("eta_reach", reach_threshold)? as f32,
        reach_steps: if opt("reach_steps") { p.uint("reach_steps")? } else { 0 },
        replans: if opt("replans") { p.uint("replans")? } else { 0 },
        explore_steps: if opt("explore_steps") {
            p.uint("explore_steps")?
        } else {
            0
        },
        explore_range: float("explore_range", 0.0)? as f32,
        explore_chain: match component.params.get("explore_around") {
            Some(Value::Word(w)) => w == "last_goal",
            Some(Value::Call(c)) => c.name == "last_goal",
            _ => false,
        },
        explore_patience: if opt("explore_patience") {
            p.uint("explore_patience")?
        } else {
            0
        },
        bridge: opt("bridge") && p.boolean("bridge")?,
        travelled: if opt("travelled") {
            Some(p.float("travelled")? as f32)
        } else {
            None
        },
        nodes: if opt("nodes") { p.size("nodes")? } else { 0 },
        prune: float("prune", 0.0)? as f32,
        max_edge: float("max_edge", 0.0)? as f32,
        gamma,
        tc,
        skill,
    };
    Ok(settings)
}
