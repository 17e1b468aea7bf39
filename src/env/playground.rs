//! `playground(w, h)`: an obstacle-free field for pretraining local
//! policies, with grid-maze or point-maze motion.

use std::sync::Arc;

use super::params::{max_steps, maze_events};
use super::{
    Dynamics, EnvDescriptor, GoalEnv, GridMaze, Noise, PointMaze, PointRule, PointSettings, Positions, TileRule,
};
use crate::signature::params::{choice, component, p, positive_int, required, v};
use crate::signature::{Default as D, Family, Signature};
use crate::spec::{self, BuildError, Params, Spec};
use crate::world::{open_field, Frame, MazeWorld, Worlds};

pub static PLAYGROUND: EnvDescriptor = EnvDescriptor {
    signature,
    discrete: |p| p.call("motion").ok().map(|c| c.name == "grid"),
    positions: Positions::None,
    build,
    maze,
    targets: false,
    trajectories: true,
};

fn signature() -> Signature {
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
    playground.signals = super::params::maze_signals(
        "Euclidean (straight-line) distance between the agent (a tile centre, or the point) and the goal, in tiles",
        "shortest path in tiles between the agent's tile and the goal's; on the open field, the Manhattan distance",
    );
    playground
}

fn build(_: &Spec, p: Params<'_>, _: &mut Worlds) -> Result<Box<dyn GoalEnv + Send>, BuildError> {
    let world = Arc::new(MazeWorld::new(&open_field(p.uint("width")?, p.uint("height")?), 0.0));
    let max_steps = p.uint("max_steps")?;
    match p.call("motion")?.name.as_str() {
        "grid" => Ok(Box::new(GridMaze::new(
            world,
            Frame::Centered,
            TileRule::UniformFree,
            TileRule::UniformFree,
            max_steps,
        ))),
        _ => Ok(Box::new(PointMaze::new(
            world,
            PointSettings {
                frame: Frame::Centered,
                noise: Noise::Scalar(1.0),
                dynamics: Dynamics::Reject,
                substeps: 10,
                dt: 0.1,
                start: PointRule::UniformFree,
                goals: PointRule::UniformFree,
                goal_threshold: 0.7,
                max_steps,
            },
        ))),
    }
}

fn maze(_: &Spec, p: Params<'_>) -> Option<(spec::Maze, Frame)> {
    Some((
        open_field(p.uint("width").ok()?, p.uint("height").ok()?),
        Frame::Centered,
    ))
}
