//! Distances between goals, measured with what the agent learned.
//!
//! - [`ValueDistance`] is RGL's d^π(g, g') = (V_max − V^π(P̄(g), g')) /
//!   (V_max − V_min): the learner's batched V(s, g) at a state whose goal
//!   dimensions are g. With rewards of −1 per step and 0 on reaching,
//!   V_max = 0; V_max − V_min is the largest distance the policy estimated
//!   between the start and the goal of a pretraining episode it completed
//!   (the reference code's normalisation), so d^π ∈ [0, 1] where the policy
//!   was trained. SoRB and SGM read the same values as a number of steps
//!   instead: V = −(1 − γ^k)/(1 − γ) gives k = ln(1 + (1 − γ)V)/ln γ, at
//!   most the horizon 1/(1 − γ).
//! - [`TcDistance`] is TC-RGL's temporal-correlation score.

use super::graph::Distance;
use crate::learn::learner::{frozen_fingerprint, Learner};
use crate::learn::tc::TcNet;

/// How raw values become distances.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Scale {
    /// d = −V / norm, at least 0.
    Normalised { norm: f32 },
    /// Predicted steps to the goal under discount `gamma`.
    Steps { gamma: f32 },
}

impl Scale {
    #[inline]
    pub fn apply(self, v: f32) -> f32 {
        match self {
            Scale::Normalised { norm } => (-v / norm).max(0.0),
            Scale::Steps { gamma } => {
                // The most negative value the discount allows is −1/(1 − γ).
                // Near it the inverse explodes (a value 1% above the floor
                // reads as 90 steps at γ = 0.95), so distances stop at the
                // horizon 1/(1 − γ), as SoRB's distributional critic stops at
                // its support.
                let horizon = 1.0 / (1.0 - gamma).max(1e-6);
                let x = (1.0 + (1.0 - gamma) * v.min(0.0)).max(1e-6);
                (x.ln() / gamma.ln()).min(horizon)
            }
        }
    }
}

/// d^π from a learner's values.
pub struct ValueDistance<'a> {
    pub learner: &'a mut dyn Learner,
    /// An observation of the env; its goal dimensions are overwritten by g.
    pub template: &'a [f32],
    /// Which observation entries make up P(s).
    pub goal_dims: &'a [usize],
    pub scale: Scale,
}

impl Distance for ValueDistance<'_> {
    fn distances(&mut self, from: &[f32], to: &[f32], n: usize, out: &mut [f32]) {
        let (od, gd) = (self.template.len(), self.goal_dims.len());
        let mut obs = Vec::with_capacity(n * od);
        for k in 0..n {
            obs.extend_from_slice(self.template);
            let row = &mut obs[k * od..];
            for (j, &d) in self.goal_dims.iter().enumerate() {
                row[d] = from[k * gd + j];
            }
        }
        self.learner.values(&obs, &to[..n * gd], n, &mut out[..n]);
        for o in &mut out[..n] {
            *o = self.scale.apply(*o);
        }
    }

    /// A frozen learner's values are a function of their inputs: its
    /// weights' fingerprint, the template and the scale say which one.
    fn stamp(&mut self) -> Option<u64> {
        use std::hash::{Hash, Hasher};
        let weights = frozen_fingerprint(&*self.learner)?;
        let mut h = std::collections::hash_map::DefaultHasher::new();
        weights.hash(&mut h);
        self.template.iter().for_each(|v| v.to_bits().hash(&mut h));
        self.goal_dims.hash(&mut h);
        match self.scale {
            Scale::Normalised { norm } => (0u8, norm.to_bits()).hash(&mut h),
            Scale::Steps { gamma } => (1u8, gamma.to_bits()).hash(&mut h),
        }
        Some(h.finish())
    }
}

/// TC-RGL's learned score that two goals are far apart in time, shifted
/// and scaled as d^π is so that d(g, g) = 0 and d ≤ 1: with s the network's
/// score, d = max(0, s(g' − g) − s(0)) / (1 − s(0)). Without the shift,
/// the score of a zero displacement is well above 0 (the policy's
/// trajectories revisit states, so both labels see small displacements)
/// and every visited state would become a node.
pub struct TcDistance(pub TcNet);

impl Distance for TcDistance {
    fn distances(&mut self, from: &[f32], to: &[f32], n: usize, out: &mut [f32]) {
        let gd = from.len() / n.max(1);
        let zero = vec![0f32; gd];
        let mut base = [0f32];
        self.0.distances(&zero, &zero, 1, &mut base);
        self.0.distances(from, to, n, out);
        let scale = (1.0 - base[0]).max(1e-6);
        for o in &mut out[..n] {
            *o = ((*o - base[0]) / scale).max(0.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_invert_the_discounted_sum() {
        let gamma = 0.95f32;
        let s = Scale::Steps { gamma };
        for k in [0, 1, 5, 20] {
            let v = -(1.0 - gamma.powi(k)) / (1.0 - gamma);
            assert!((s.apply(v) - k as f32).abs() < 1e-3, "k = {k}: {}", s.apply(v));
        }
        // values near or beyond the discount's floor stop at the horizon 1/(1 − γ)
        for v in [-1e9, -19.99] {
            assert!((s.apply(v) - 20.0).abs() < 1e-4, "{v}: {}", s.apply(v));
        }
    }

    #[test]
    fn normalised_distances_are_never_negative() {
        let s = Scale::Normalised { norm: 10.0 };
        assert_eq!(s.apply(-5.0), 0.5);
        assert_eq!(s.apply(0.3), 0.0);
    }
}
