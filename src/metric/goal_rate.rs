//! `goal_rate(episodes:)`: the TurtleBot paper's goal rate.

use super::{count, hit_rate, MetricDescriptor};
use crate::signature::params::{component, p, positive_int};
use crate::signature::{Default as D, Family};

pub static GOAL_RATE: MetricDescriptor = MetricDescriptor {
    episodes: |p| super::episodes_of(&p, "episodes"),
    unit: "episodes",
    bounds: Some((0.0, 1.0)),
    signature: || {
        component(
            "goal_rate",
            Family::Metric,
            "fraction of test episodes that end at the goal",
            vec![p("episodes", positive_int(), D::Int(100), "test episodes")],
        )
    },
    measure: |p, tester| hit_rate(count(&p, "episodes")?, tester),
};
