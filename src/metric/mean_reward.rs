//! `mean_reward(episodes:)`: the mean undiscounted return.

use super::{count, MetricDescriptor};
use crate::signature::params::{component, p, positive_int};
use crate::signature::{Default as D, Family};

pub static MEAN_REWARD: MetricDescriptor = MetricDescriptor {
    episodes: |p| super::episodes_of(&p, "episodes"),
    unit: "episodes",
    bounds: None,
    signature: || {
        component(
            "mean_reward",
            Family::Metric,
            "mean undiscounted episode return over test episodes",
            vec![p("episodes", positive_int(), D::Int(10), "test episodes")],
        )
    },
    measure: |p, tester| {
        let n = count(&p, "episodes")?;
        let mut rewards = Vec::new();
        let mut total = 0.0;
        for k in 0..n {
            tester.episode(&mut rewards, k == 0)?;
            total += rewards.iter().sum::<f64>();
        }
        Ok(total / n as f64)
    },
};
