//! Parameters and events shared by the env kinds' signatures, and what the
//! maze kinds share when they are built.

use crate::signature::params::{choice, event, event_on, p, positive_int, signal, v};
use crate::signature::{Default as D, EventSig, Param, SignalSig};
use crate::spec::{self, BuildError, Params, Spec};
use crate::world::Frame;

pub fn max_steps(default: i64) -> Param {
    p(
        "max_steps",
        positive_int(),
        D::Int(default),
        "episode length: an episode is truncated (`timeout`) after this many steps; a planner agent's \
         tasks and test episodes are not, its planner ends them (`reach_steps` per subgoal)",
    )
}

pub fn frame() -> Param {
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

pub fn maze_events() -> Vec<EventSig> {
    vec![
        event_on("reach", &["goal"], "`reach goal`: the agent reached the goal"),
        event_on("hit", &["wall"], "`hit wall`: a move was blocked by a wall"),
        event("timeout", "the episode reached `max_steps`"),
    ]
}

/// The signals of a maze kind, in the order of [`super::MAZE_SIGNALS`]:
/// what its `goal_distance` and `path_distance` measure, and `step`.
pub fn maze_signals(goal_distance: &'static str, path_distance: &'static str) -> Vec<SignalSig> {
    let signals = vec![
        signal("goal_distance", goal_distance),
        signal("path_distance", path_distance),
        signal("step", "steps taken in this episode"),
    ];
    debug_assert!(signals.iter().map(|s| s.name).eq(super::MAZE_SIGNALS));
    signals
}

/// An env's `frame:`.
pub fn read_frame(p: &Params<'_>) -> Result<Frame, BuildError> {
    let name = &p.call("frame")?.name;
    Frame::from_name(name).ok_or_else(|| p.fault(format!("unknown frame `{name}`")))
}

/// The maze of a kind that moves in its `world:` maze, and its frame.
pub fn world_maze(spec: &Spec, p: Params<'_>) -> Option<(spec::Maze, Frame)> {
    let maze = spec.mazes.get(p.reference("world").ok()?)?.clone();
    Some((maze, read_frame(&p).ok()?))
}

/// No maze to draw.
pub fn no_maze(_: &Spec, _: Params<'_>) -> Option<(spec::Maze, Frame)> {
    None
}
