//! `accuracy(goals:)`: RGL's accuracy.

use super::{count, hit_rate, MetricDescriptor};
use crate::signature::params::{component, p, positive_int};
use crate::signature::{Default as D, Family};

pub static ACCURACY: MetricDescriptor = MetricDescriptor {
    episodes: |p| super::episodes_of(&p, "goals"),
    unit: "goals",
    bounds: Some((0.0, 1.0)),
    signature: || {
        component(
            "accuracy",
            Family::Metric,
            "fraction of uniformly drawn goals the agent reaches within its step limit (the env's `max_steps`; a planner agent's: until its planner gives up)",
            vec![p("goals", positive_int(), D::Int(30), "goals per evaluation (RGL: 30)")],
        )
    },
    measure: |p, tester| hit_rate(count(&p, "goals")?, tester),
};
