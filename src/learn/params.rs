//! Parameters shared by the learners' signatures, and their typed reads.

use super::her::{self, Strategy};
use super::input::GoalInput;
use super::net::Activation;
use crate::signature::params::{choice, int, non_negative, p, positive_int, unit_interval, v};
use crate::signature::{Default as D, Param, Ty};
use crate::spec::{BuildError, Params};

pub fn her() -> Param {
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

pub fn relabel() -> Param {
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

pub fn weight_decay() -> Param {
    p(
        "weight_decay",
        non_negative(),
        D::Float(0.0),
        "decoupled weight decay: above 0 the optimiser is AdamW (PyTorch's AdamW default is 0.01)",
    )
}

pub fn goal_input(default: &'static str) -> Param {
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

pub fn hidden(default: &'static [i64]) -> Param {
    p(
        "hidden",
        Ty::IntList { min_len: 1 },
        D::IntList(default),
        "hidden layer sizes",
    )
}

pub fn activation(default: &'static str) -> Param {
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

pub fn updates_per_step() -> Param {
    p(
        "updates_per_step",
        int(1, 64),
        D::Int(1),
        "gradient updates per env step once the buffer holds a batch (SB3's gradient_steps; the RGL code's wrapper and inner agent both learn from every step, i.e. 2)",
    )
}

pub fn gamma(default: f64) -> Param {
    p("gamma", unit_interval(), D::Float(default), "discount factor")
}

pub fn read_activation(p: &Params<'_>) -> Result<Activation, BuildError> {
    let name = p.word("activation")?;
    Activation::from_name(name).ok_or_else(|| p.fault(format!("unknown activation `{name}`")))
}

pub fn her_strategy(p: &Params<'_>) -> Result<Strategy, BuildError> {
    let c = p.call("her")?;
    let q = p.of(c);
    let k = || q.uint("k");
    Ok(match c.name.as_str() {
        "future" => Strategy::Future(k()?),
        "episode" => Strategy::Episode(k()?),
        "final" => Strategy::Final,
        "none" => Strategy::None,
        other => return Err(p.fault(format!("unknown `her` strategy `{other}`"))),
    })
}

pub fn relabel_reward(p: &Params<'_>, threshold: f64) -> Result<her::Reward, BuildError> {
    Ok(match p.word("relabel")? {
        "rgl_ratio" => her::Reward::RglRatio,
        _ => her::Reward::Reached {
            threshold: threshold as f32,
        },
    })
}

pub fn read_goal_input(p: &Params<'_>) -> Result<GoalInput, BuildError> {
    Ok(match p.word("input")? {
        "concat" => GoalInput::Concat,
        "state" => GoalInput::State,
        _ => GoalInput::Tilo,
    })
}
