//! Evaluation metrics: what `every N steps: evaluate METRIC` measures (and,
//! in [`snapshot`], the kinds of `every N steps: snapshot KIND`).
//!
//! Each metric is its own module exporting a [`MetricDescriptor`]: its
//! signature and how it turns test episodes into a number. The runtime
//! supplies the episodes through [`Tester`], so a metric knows nothing of
//! agents, planners or envs.

pub mod accuracy;
pub mod goal_rate;
pub mod mean_reward;
pub mod score;
pub mod snapshot;

use crate::signature::Signature;
use crate::spec::Params;

/// Runs test episodes for a metric.
pub trait Tester {
    /// One test episode: `rewards` gets its rewards, step by step; the
    /// answer is whether it reached its goal. `first` marks an evaluation's
    /// first episode (the one kept for pictures).
    fn episode(&mut self, rewards: &mut Vec<f64>, first: bool) -> Result<bool, String>;
}

/// A metric as the registry lists it.
pub struct MetricDescriptor {
    pub signature: fn() -> Signature,
    /// The values the metric can take when they are bounded (a rate:
    /// `0..1`), for the axes of plots and dashboards.
    pub bounds: Option<(f64, f64)>,
    pub measure: fn(Params<'_>, &mut dyn Tester) -> Result<f64, String>,
    /// The test episodes one measurement runs, and what they are called
    /// (`goals`, `episodes`): the progress display and the cost model.
    pub episodes: fn(Params<'_>) -> u64,
    pub unit: &'static str,
}

/// Parameter `key` of a metric as a count of episodes (0 if absent).
fn episodes_of(p: &Params<'_>, key: &str) -> u64 {
    p.int(key).ok().and_then(|n| u64::try_from(n).ok()).unwrap_or(0)
}

/// A positive count parameter of a metric.
fn count(p: &Params<'_>, key: &str) -> Result<u64, String> {
    match p.int(key) {
        Ok(n) if n > 0 => Ok(n as u64),
        _ => Err(format!("metric `{}` lacks a positive `{key}`", p.name())),
    }
}

/// The fraction of `n` test episodes that reached their goal.
fn hit_rate(n: u64, tester: &mut dyn Tester) -> Result<f64, String> {
    let mut rewards = Vec::new();
    let mut hits = 0;
    for k in 0..n {
        hits += u64::from(tester.episode(&mut rewards, k == 0)?);
    }
    Ok(hits as f64 / n as f64)
}
