//! `score(episodes:)`: the road paper's score.

use super::{count, MetricDescriptor};
use crate::signature::params::{component, p, positive_int};
use crate::signature::{Default as D, Family};

pub static SCORE: MetricDescriptor = MetricDescriptor {
    episodes: |p| super::episodes_of(&p, "episodes"),
    unit: "episodes",
    bounds: None,
    signature: || {
        component(
            "score",
            Family::Metric,
            "the road paper's score: per-episode mean non-zero reward, summed over test episodes",
            vec![p("episodes", positive_int(), D::Int(100), "test episodes (paper: 100)")],
        )
    },
    measure: |p, tester| {
        let n = count(&p, "episodes")?;
        let mut rewards = Vec::new();
        let mut total = 0.0;
        for k in 0..n {
            tester.episode(&mut rewards, k == 0)?;
            let nz: Vec<f64> = rewards.iter().copied().filter(|r| *r != 0.0).collect();
            if !nz.is_empty() {
                total += nz.iter().sum::<f64>() / nz.len() as f64;
            }
        }
        Ok(total)
    },
};
