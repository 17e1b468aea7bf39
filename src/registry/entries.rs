//! The registered components and their parameters.
//!
//! Defaults are the values of the papers' tables and of the authors' code as
//! recorded in `shared/REFERENCE.md`; where neither gives one, the doc says
//! that the value is reach's own choice.

use super::Default as D;
use super::{EventSig, Family, ItemRef, Param, Registry, Signature, Ty, Variant};

fn p(name: &'static str, ty: Ty, default: D, doc: &'static str) -> Param {
    Param {
        name,
        ty,
        default: Some(default),
        optional: false,
        doc,
    }
}

fn required(name: &'static str, ty: Ty, doc: &'static str) -> Param {
    Param {
        name,
        ty,
        default: None,
        optional: false,
        doc,
    }
}

fn int(min: i64, max: i64) -> Ty {
    Ty::Int { min, max }
}

fn positive_int() -> Ty {
    int(1, i64::from(u32::MAX))
}

fn float(min: f64, max: f64) -> Ty {
    Ty::Float { min, max }
}

fn positive() -> Ty {
    float(f64::MIN_POSITIVE, f64::MAX)
}

fn non_negative() -> Ty {
    float(0.0, f64::MAX)
}

fn unit_interval() -> Ty {
    float(0.0, 1.0)
}

fn v(name: &'static str, doc: &'static str, params: Vec<Param>) -> Variant {
    Variant { name, doc, params }
}

fn choice(variants: Vec<Variant>) -> Ty {
    Ty::Choice(variants)
}

fn component(name: &'static str, family: Family, doc: &'static str, params: Vec<Param>) -> Signature {
    Signature {
        name,
        family,
        doc,
        params,
        events: Vec::new(),
        signals: Vec::new(),
        less_than: Vec::new(),
    }
}

fn event(name: &'static str, doc: &'static str) -> EventSig {
    EventSig {
        name,
        objects: &[],
        args: &[],
        at: &[],
        doc,
    }
}

fn event_on(name: &'static str, object: &'static [&'static str], doc: &'static str) -> EventSig {
    EventSig {
        name,
        objects: object,
        args: &[],
        at: &[],
        doc,
    }
}

fn max_steps(default: i64) -> Param {
    p(
        "max_steps",
        positive_int(),
        D::Int(default),
        "episode length; the episode is truncated after this many steps",
    )
}

fn frame() -> Param {
    p(
        "frame",
        choice(vec![
            v(
                "centered",
                "RGL frame: tile size 1, origin at the maze centre, y up",
                vec![],
            ),
            v("row_col", "SoRB frame: (row, col) from the top-left corner", vec![]),
        ]),
        D::Word("centered"),
        "coordinate frame of observations and goals",
    )
}

fn maze_events() -> Vec<EventSig> {
    vec![
        event_on("reach", &["goal"], "`reach goal`: the agent reached the goal"),
        event_on("hit", &["wall"], "`hit wall`: a move was blocked by a wall"),
        event("timeout", "the episode reached `max_steps`"),
    ]
}

fn her() -> Param {
    p(
        "her",
        choice(vec![
            v(
                "future",
                "relabel with k goals achieved later in the episode",
                vec![p("k", positive_int(), D::Int(4), "relabelled goals per transition")],
            ),
            v("final", "relabel with the episode's final achieved goal", vec![]),
            v(
                "episode",
                "relabel with k goals achieved anywhere in the episode",
                vec![p("k", positive_int(), D::Int(4), "relabelled goals per transition")],
            ),
            v("none", "no hindsight relabelling", vec![]),
        ]),
        D::Call("future", &[4.0]),
        "hindsight experience replay strategy (RGL: 4 future relabels)",
    )
}

fn relabel() -> Param {
    p(
        "relabel",
        choice(vec![
            v(
                "reached",
                "-1 per step, 0 and terminal when P(s') is within the env's goal threshold of the new goal",
                vec![],
            ),
            v(
                "rgl_ratio",
                "the RGL code's rule (her.py): (t + 1) / goal_index - 1, 0 and terminal only for the next state",
                vec![],
            ),
        ]),
        D::Word("reached"),
        "reward of relabelled transitions",
    )
}

fn weight_decay() -> Param {
    p(
        "weight_decay",
        non_negative(),
        D::Float(0.0),
        "decoupled weight decay: above 0 the optimiser is AdamW (PyTorch's AdamW default is 0.01)",
    )
}

fn goal_input(default: &'static str) -> Param {
    p(
        "input",
        choice(vec![
            v(
                "tilo",
                "translation-invariant input: goal dims replaced by g - P(s) (RGL's TILO)",
                vec![],
            ),
            v("concat", "state and goal concatenated", vec![]),
            v(
                "state",
                "the observation alone, for envs whose observation already holds the task (road_env)",
                vec![],
            ),
        ]),
        D::Word(default),
        "how the goal enters the network",
    )
}

fn hidden(default: &'static [i64]) -> Param {
    p(
        "hidden",
        Ty::IntList { min_len: 1 },
        D::IntList(default),
        "hidden layer sizes",
    )
}

fn activation(default: &'static str) -> Param {
    p(
        "activation",
        choice(vec![
            v("relu", "rectified linear", vec![]),
            v("tanh", "hyperbolic tangent", vec![]),
        ]),
        D::Word(default),
        "hidden-layer activation (the value head is always linear)",
    )
}

fn updates_per_step() -> Param {
    p(
        "updates_per_step",
        int(1, 64),
        D::Int(1),
        "gradient updates per env step once the buffer holds a batch (SB3's gradient_steps; the RGL code's wrapper and inner agent both learn from every step, i.e. 2)",
    )
}

fn gamma(default: f64) -> Param {
    p("gamma", unit_interval(), D::Float(default), "discount factor")
}

fn replans() -> Param {
    p(
        "replans",
        int(0, 1000),
        D::Int(3),
        "evaluation: replans after a failed subgoal before giving up, avoiding what failed (reach's addition; 0 = the paper's give up at the first failure)",
    )
}

fn rgl_params() -> Vec<Param> {
    vec![
        p("eta_node", unit_interval(), D::Float(0.5), "normalised distance beyond which an explored state becomes a node (code default 0.5; paper table 6 grid: 0.1)"),
        p("eta_edge", unit_interval(), D::Float(0.7), "normalised distance below which two nodes are linked (code default 0.7; table 6 grid: 0.2)"),
        p("eta_reach", positive(), D::Float(0.8), "distance at which a subgoal counts as reached (code tolerance_radius 0.8; table 6 grid: 1)"),
        p("reach_steps", positive_int(), D::Int(50), "steps allowed per subgoal before the edge fails"),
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
    ]
}

pub(super) fn build() -> Registry {
    let mut c = Vec::new();

    // ------------------------------------------------------------ environments
    let mut grid = component(
        "grid_maze",
        Family::Env,
        "discrete maze: 4 moves (TOP, BOTTOM, LEFT, RIGHT), blocked moves stay, goal reached on the exact tile",
        vec![
            required("world", Ty::Ref(ItemRef::Maze), "the maze to move in"),
            p(
                "actions",
                choice(vec![v("nsew", "TOP, BOTTOM, LEFT, RIGHT (RGL order)", vec![])]),
                D::Word("nsew"),
                "action set",
            ),
            p(
                "start",
                choice(vec![
                    v("from_map", "the maze's `S` tile or `start:` point", vec![]),
                    v(
                        "fixed",
                        "a given tile (col, row)",
                        vec![
                            required("x", int(0, i64::from(u32::MAX)), "column"),
                            required("y", int(0, i64::from(u32::MAX)), "row"),
                        ],
                    ),
                    v("uniform_free", "a uniformly drawn free tile", vec![]),
                ]),
                D::Word("from_map"),
                "where episodes start",
            ),
            p(
                "goals",
                choice(vec![
                    v("uniform_free", "uniform over free tiles", vec![]),
                    v("from_map", "the maze's `G` tiles or `goal:` point", vec![]),
                    v(
                        "fixed",
                        "a given tile (col, row)",
                        vec![
                            required("x", int(0, i64::from(u32::MAX)), "column"),
                            required("y", int(0, i64::from(u32::MAX)), "row"),
                        ],
                    ),
                ]),
                D::Word("uniform_free"),
                "how goals are drawn",
            ),
            max_steps(100),
            frame(),
        ],
    );
    grid.events = maze_events();
    grid.signals = vec!["goal_distance", "step"];
    c.push(grid);

    let mut point = component(
        "point_maze",
        Family::Env,
        "continuous point in a maze: actions in [-1, 1]^2, Gaussian action noise, 10 substeps of 0.1",
        vec![
            required("world", Ty::Ref(ItemRef::Maze), "the maze to move in"),
            p(
                "action_noise",
                choice(vec![
                    v(
                        "gaussian",
                        "add N(0, sigma) to the action, then clip to [-1, 1]",
                        vec![p("sigma", non_negative(), D::Float(1.0), "standard deviation")],
                    ),
                    v("none", "no action noise", vec![]),
                ]),
                D::Call("gaussian", &[1.0]),
                "action noise (RGL and SGM: sigma 1.0)",
            ),
            p(
                "noise",
                choice(vec![
                    v(
                        "scalar",
                        "one sample added to both axes, as both reference codes do",
                        vec![],
                    ),
                    v("per_axis", "an independent sample per axis", vec![]),
                ]),
                D::Word("scalar"),
                "how the noise sample is shared between axes",
            ),
            p(
                "dynamics",
                choice(vec![
                    v("reject", "RGL: a substep into a wall is rejected, no sliding", vec![]),
                    v("slide", "SGM: each axis moved separately, sliding along walls", vec![]),
                ]),
                D::Word("reject"),
                "what happens when a substep meets a wall",
            ),
            p(
                "substeps",
                positive_int(),
                D::Int(10),
                "integration substeps per action",
            ),
            p("dt", positive(), D::Float(0.1), "length of one substep"),
            p(
                "start",
                choice(vec![
                    v(
                        "uniform_free",
                        "reset anywhere: a uniform free tile plus U(-0.5, 0.5)^2",
                        vec![],
                    ),
                    v("from_map", "the maze's `S` tile or `start:` point", vec![]),
                    v(
                        "fixed",
                        "a given point",
                        vec![
                            required("x", float(f64::MIN, f64::MAX), "x"),
                            required("y", float(f64::MIN, f64::MAX), "y"),
                        ],
                    ),
                ]),
                D::Word("uniform_free"),
                "where episodes start",
            ),
            p(
                "goals",
                choice(vec![
                    v("uniform_free", "a uniform free tile plus U(-0.5, 0.5)^2", vec![]),
                    v("from_map", "the maze's `G` tiles or `goal:` point", vec![]),
                    v(
                        "fixed",
                        "a given point",
                        vec![
                            required("x", float(f64::MIN, f64::MAX), "x"),
                            required("y", float(f64::MIN, f64::MAX), "y"),
                        ],
                    ),
                ]),
                D::Word("uniform_free"),
                "how goals are drawn",
            ),
            p(
                "goal_threshold",
                positive(),
                D::Float(0.7),
                "distance at which the goal is reached (RGL env 0.7, SGM 1.0)",
            ),
            max_steps(500),
            frame(),
        ],
    );
    point.events = maze_events();
    point.signals = vec!["goal_distance", "step"];
    c.push(point);

    let mut playground = component(
        "playground",
        Family::Env,
        "obstacle-free field for pretraining local policies",
        vec![
            required("width", positive_int(), "width in tiles"),
            required("height", positive_int(), "height in tiles"),
            p(
                "motion",
                choice(vec![
                    v("grid", "grid-maze moves", vec![]),
                    v("point", "point-maze dynamics", vec![]),
                ]),
                D::Word("grid"),
                "which dynamics the field uses",
            ),
            max_steps(70),
        ],
    );
    playground.events = maze_events();
    playground.signals = vec!["goal_distance", "step"];
    c.push(playground);

    let mut road = component(
        "road_env",
        Family::Env,
        "a road network with traffic lights and several targets; actions are the outgoing edges in compass order plus `stay`",
        vec![
            required("world", Ty::Ref(ItemRef::Road), "the road network"),
            p(
                "observation",
                choice(vec![
                    v("one_hot", "one-hot current node, previous node, targets and lights", vec![]),
                    v("tuple", "the paper's 4-tuple (node, previous, targets, lights)", vec![]),
                    v("direction", "relative direction to a single target", vec![]),
                ]),
                D::Word("one_hot"),
                "observation encoding",
            ),
            max_steps(100),
        ],
    );
    road.events = vec![
        event_on("reach", &["target"], "`reach target`: a target node was collected"),
        EventSig {
            name: "stop",
            objects: &[],
            args: &[],
            at: &["red", "green"],
            doc: "`stop at red|green`: stayed at a node with that light",
        },
        event_on("leave", &["road"], "`leave road`: moved off the network"),
        event(
            "u_turn",
            "turned back: 135 degrees or more from the heading (on a grid, back along the road just taken)",
        ),
        EventSig {
            name: "run_red",
            objects: &[],
            args: &["right", "left", "straight", "back"],
            at: &[],
            doc: "crossed a red light, by turn class",
        },
        event("idle", "stayed where there is no light"),
        event("timeout", "the episode reached `max_steps`"),
    ];
    road.signals = vec!["remaining_targets", "target_distance", "step"];
    c.push(road);

    let mut lidar = component(
        "lidar_nav",
        Family::Env,
        "differential-drive robot with a 2-D LiDAR in an arena (TurtleBot goal seeking)",
        vec![
            required("world", Ty::Ref(ItemRef::Arena), "the arena"),
            p(
                "actions",
                Ty::Words(&["stop", "cw", "ccw", "forward"]),
                D::Words(&["stop", "cw", "ccw", "forward"]),
                "discrete action set",
            ),
            p(
                "goal_threshold",
                positive(),
                D::Float(0.2),
                "distance at which the goal is reached (metres)",
            ),
            p(
                "collision_distance",
                positive(),
                D::Float(0.13),
                "minimum LiDAR range that counts as a collision (metres)",
            ),
            max_steps(500),
        ],
    );
    lidar.events = vec![
        event_on("reach", &["goal"], "`reach goal`: within `goal_threshold` of the goal"),
        event("collide", "a LiDAR beam reads less than `collision_distance`"),
        event("timeout", "the episode reached `max_steps`"),
    ];
    lidar.signals = vec![
        "goal_distance",
        "goal_heading",
        "obstacle_distance",
        "obstacle_heading",
        "step",
    ];
    c.push(lidar);

    // ------------------------------------------------------------ learners
    c.push(component(
        "dqn",
        Family::Learner,
        "DQN / Double DQN with a linear value head (discrete actions)",
        vec![
            hidden(&[64, 64]),
            activation("relu"),
            p("lr", positive(), D::Float(1e-3), "Adam learning rate"),
            weight_decay(),
            gamma(0.95),
            p(
                "tau",
                unit_interval(),
                D::Float(1e-3),
                "Polyak factor of the target network",
            ),
            p("buffer", positive_int(), D::Int(1_000_000), "replay buffer capacity"),
            p("batch", positive_int(), D::Int(100), "minibatch size"),
            updates_per_step(),
            p(
                "epsilon_start",
                unit_interval(),
                D::Float(1.0),
                "initial exploration rate",
            ),
            p("epsilon_end", unit_interval(), D::Float(0.01), "final exploration rate"),
            p(
                "epsilon_delay",
                int(0, i64::from(u32::MAX)),
                D::Int(20),
                "interactions before epsilon starts to decay",
            ),
            p(
                "epsilon_period",
                positive_int(),
                D::Int(1000),
                "interactions over which epsilon decays (the RGL code counts steps)",
            ),
            p("double", Ty::Bool, D::Bool(true), "Double-DQN targets"),
            p(
                "loss",
                choice(vec![
                    v("mse", "mean squared error", vec![]),
                    v("huber", "Huber (smooth L1)", vec![]),
                ]),
                D::Word("mse"),
                "TD loss",
            ),
            her(),
            relabel(),
            goal_input("tilo"),
        ],
    ));
    let mut c51 = component(
        "c51",
        Family::Learner,
        "distributional DQN over a fixed support (SGM's base agent)",
        vec![
            p("atoms", int(2, 1001), D::Int(20), "number of support atoms"),
            p(
                "v_min",
                float(f64::MIN, f64::MAX),
                D::Float(-20.0),
                "lowest return of the support",
            ),
            p(
                "v_max",
                float(f64::MIN, f64::MAX),
                D::Float(0.0),
                "highest return of the support",
            ),
            hidden(&[64, 64]),
            activation("relu"),
            p("lr", positive(), D::Float(3e-4), "Adam learning rate (SGM: 3e-4)"),
            weight_decay(),
            gamma(1.0),
            p(
                "tau",
                unit_interval(),
                D::Float(0.05),
                "Polyak factor of the target network (SGM: 0.05)",
            ),
            p(
                "ensemble",
                positive_int(),
                D::Int(3),
                "critics in the ensemble (SGM: 3)",
            ),
            p("buffer", positive_int(), D::Int(100_000), "replay buffer capacity"),
            p("batch", positive_int(), D::Int(64), "minibatch size"),
            updates_per_step(),
            her(),
            relabel(),
            goal_input("tilo"),
        ],
    );
    c51.less_than = vec![("v_min", "v_max")];
    c.push(c51);
    c.push(component(
        "sac",
        Family::Learner,
        "soft actor-critic (continuous actions), RGL table 3",
        vec![
            hidden(&[64, 64, 64]),
            activation("relu"),
            p("actor_lr", positive(), D::Float(5e-4), "actor learning rate"),
            p("critic_lr", positive(), D::Float(5e-4), "critic learning rate"),
            p(
                "alpha_critic",
                non_negative(),
                D::Float(0.6),
                "entropy coefficient in the critic target",
            ),
            p(
                "alpha_actor",
                non_negative(),
                D::Float(0.05),
                "entropy coefficient in the actor loss",
            ),
            gamma(0.99),
            p(
                "tau",
                unit_interval(),
                D::Float(0.005),
                "Polyak factor of the target critics",
            ),
            p("reward_scale", positive(), D::Float(15.0), "multiplier on rewards"),
            p("buffer", positive_int(), D::Int(1_000_000), "replay buffer capacity"),
            p("batch", positive_int(), D::Int(100), "minibatch size"),
            her(),
            relabel(),
            goal_input("tilo"),
        ],
    ));
    c.push(component(
        "ppo",
        Family::Learner,
        "proximal policy optimisation with GAE (defaults of Stable-Baselines3, which the road paper used)",
        vec![
            hidden(&[64, 64]),
            activation("tanh"),
            p("lr", positive(), D::Float(3e-4), "Adam learning rate"),
            gamma(0.99),
            p("gae_lambda", unit_interval(), D::Float(0.95), "GAE lambda"),
            p("clip", positive(), D::Float(0.2), "ratio clip range"),
            p("n_steps", positive_int(), D::Int(2048), "steps collected per update"),
            p("epochs", positive_int(), D::Int(10), "optimisation epochs per update"),
            p("batch", positive_int(), D::Int(64), "minibatch size"),
            p("value_coef", non_negative(), D::Float(0.5), "value loss coefficient"),
            p(
                "entropy_coef",
                non_negative(),
                D::Float(0.0),
                "entropy bonus coefficient",
            ),
            p("max_grad_norm", positive(), D::Float(0.5), "gradient clipping norm"),
            goal_input("concat"),
        ],
    ));
    c.push(component(
        "a2c",
        Family::Learner,
        "advantage actor-critic (defaults of Stable-Baselines3)",
        vec![
            hidden(&[64, 64]),
            activation("tanh"),
            p("lr", positive(), D::Float(7e-4), "learning rate"),
            gamma(0.99),
            p(
                "gae_lambda",
                unit_interval(),
                D::Float(1.0),
                "GAE lambda (1 = plain n-step returns)",
            ),
            p("n_steps", positive_int(), D::Int(5), "steps collected per update"),
            p("value_coef", non_negative(), D::Float(0.5), "value loss coefficient"),
            p(
                "entropy_coef",
                non_negative(),
                D::Float(0.0),
                "entropy bonus coefficient",
            ),
            p("max_grad_norm", positive(), D::Float(0.5), "gradient clipping norm"),
            goal_input("concat"),
        ],
    ));
    c.push(component(
        "random",
        Family::Learner,
        "uniformly random actions: the baseline every table compares against",
        vec![],
    ));

    // ------------------------------------------------------------ planners
    c.push(component(
        "rgl",
        Family::Planner,
        "reachability graph learning (RGL, Algorithm 1)",
        rgl_params(),
    ));
    let mut po = vec![p(
        "nodes",
        positive_int(),
        D::Int(200),
        "initial nodes drawn uniformly over free space (reach's choice; not in the code)",
    )];
    po.extend(rgl_params());
    c.push(component(
        "po_rgl",
        Family::Planner,
        "pruning-only RGL: N nodes drawn over free space, edges only pruned",
        po,
    ));
    let mut tc = vec![
        hidden(&[125, 100]),
        p(
            "lr",
            positive(),
            D::Float(1e-3),
            "learning rate of the temporal-correlation network",
        ),
        p("batch", positive_int(), D::Int(250), "minibatch size"),
        p(
            "edge_length",
            positive_int(),
            D::Int(20),
            "targeted edge length: states at least this many steps apart in a trajectory are a `far` pair",
        ),
        p(
            "updates",
            positive_int(),
            D::Int(2000),
            "network updates on the pretraining trajectories before the graph is built (reach's choice; the paper does not give it)",
        ),
    ];
    tc.extend(rgl_params());
    c.push(component(
        "tc_rgl",
        Family::Planner,
        "RGL with a temporal-correlation network in place of the value distance",
        tc,
    ));
    c.push(component(
        "sorb",
        Family::Planner,
        "search on the replay buffer: a graph over random buffer states",
        vec![
            p("nodes", positive_int(), D::Int(1000), "buffer states in the graph"),
            p(
                "max_edge",
                positive(),
                D::Float(5.0),
                "longest edge, in predicted steps",
            ),
            p("reach_steps", positive_int(), D::Int(20), "steps allowed per subgoal"),
            replans(),
        ],
    ));
    c.push(component(
        "sgm",
        Family::Planner,
        "sparse graphical memory: SoRB with two-way-consistency pruning and edge cleanup",
        vec![
            p("nodes", positive_int(), D::Int(1000), "candidate buffer states"),
            p(
                "prune",
                positive(),
                D::Float(2.0),
                "two-way consistency threshold for merging nodes",
            ),
            p(
                "max_edge",
                positive(),
                D::Float(9.0),
                "longest edge, in predicted steps",
            ),
            p("reach_steps", positive_int(), D::Int(20), "steps allowed per subgoal"),
            replans(),
        ],
    ));

    // ------------------------------------------------------------ orderers
    let distance = || {
        p(
            "distance",
            choice(vec![
                v("graph", "shortest-path length in the road graph", vec![]),
                v("value", "the navigator's learned value", vec![]),
            ]),
            D::Word("graph"),
            "what distance between targets the order minimises",
        )
    };
    let refine = || p("two_opt", Ty::Bool, D::Bool(false), "refine the tour with 2-opt");
    c.push(component(
        "nearest_neighbour",
        Family::Orderer,
        "visit the nearest remaining target next",
        vec![distance(), refine()],
    ));
    c.push(component(
        "aco",
        Family::Orderer,
        "ant colony optimisation over the targets",
        vec![
            p("ants", positive_int(), D::Int(20), "ants per iteration"),
            p("iterations", positive_int(), D::Int(100), "iterations"),
            p("alpha", non_negative(), D::Float(1.0), "pheromone weight"),
            p("beta", non_negative(), D::Float(2.0), "distance weight"),
            p("rho", unit_interval(), D::Float(0.5), "evaporation rate"),
            distance(),
            refine(),
        ],
    ));
    c.push(component(
        "exact",
        Family::Orderer,
        "exact shortest tour (Held-Karp); refuses more than 15 targets",
        vec![distance()],
    ));
    c.push(component(
        "two_opt",
        Family::Orderer,
        "nearest-neighbour tour refined with 2-opt",
        vec![distance()],
    ));

    // ------------------------------------------------------------ road generators
    c.push(component(
        "grid",
        Family::RoadGenerator,
        "a w x h grid of nodes with two-way roads between neighbours (the paper's 5x5 city)",
        vec![
            required("width", positive_int(), "nodes per row"),
            required("height", positive_int(), "nodes per column"),
        ],
    ));

    // ------------------------------------------------------------ metrics
    c.push(component(
        "accuracy",
        Family::Metric,
        "fraction of uniformly drawn goals the agent reaches within its step limit",
        vec![p("goals", positive_int(), D::Int(30), "goals per evaluation (RGL: 30)")],
    ));
    c.push(component(
        "score",
        Family::Metric,
        "the road paper's score: per-episode mean non-zero reward, summed over test episodes",
        vec![p("episodes", positive_int(), D::Int(100), "test episodes (paper: 100)")],
    ));
    c.push(component(
        "goal_rate",
        Family::Metric,
        "fraction of test episodes that end at the goal",
        vec![p("episodes", positive_int(), D::Int(100), "test episodes")],
    ));
    c.push(component(
        "mean_reward",
        Family::Metric,
        "mean undiscounted episode return over test episodes",
        vec![p("episodes", positive_int(), D::Int(10), "test episodes")],
    ));

    // ------------------------------------------------------------ curricula
    c.push(component(
        "goal_disc",
        Family::Curriculum,
        "RGL appendix F: pretraining goals uniform in a disc around the agent; the radius grows by `step` \
         after each reached goal and shrinks by `step` after each miss",
        vec![
            p("start", non_negative(), D::Float(0.0), "initial radius"),
            p(
                "step",
                positive(),
                D::Float(0.1),
                "radius change per episode (RGL: 0.1)",
            ),
            p("max", positive(), D::Float(6.0), "largest radius (RGL: 6)"),
        ],
    ));

    Registry { components: c }
}
