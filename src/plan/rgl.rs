//! RGL (Algorithm 1 of the RGL paper): the graph starts empty; a training
//! task adds a node at its start when no node is near, follows the plan to
//! the least explored node it can reach (a failed edge becomes +∞), then
//! explores for `explore_steps` steps towards random goals `explore_range`
//! away, and `finish` grows the graph from the states it visited. Distances
//! are d^π.

use rand::Rng as _;

use super::kinds::{rgl_params, PlannerDescriptor};
use super::planner::PlannerKind;
use super::planner::{euclid, Settings, Target};
use super::variant::Variant;
use crate::rng::Rng;
use crate::signature::params::component;
use crate::signature::Family;

/// RGL.
pub(crate) struct Rgl;

impl Variant for Rgl {
    fn grows(&self) -> bool {
        true
    }
}

/// The exploration phase of a training task, once its exploration node is
/// reached (or its plan was empty).
#[derive(Clone, Debug)]
pub(crate) struct Explore {
    center: Vec<f32>,
    target: Vec<f32>,
    taken: u32,
    /// Steps spent on `target`.
    tried: u32,
}

impl Explore {
    /// Exploration around `center`, its first goal drawn from `rng`.
    pub fn around(center: Vec<f32>, s: &Settings, rng: &mut Rng) -> Explore {
        let target = explore_goal(&center, s.explore_range, rng);
        Explore {
            center,
            target,
            taken: 0,
            tried: 0,
        }
    }

    /// The goal to explore towards from P(s) = `achieved`, written to
    /// `goal`; `visited` gets each state the previous step reached. `None`
    /// when the `explore_steps` are spent.
    pub fn step(
        &mut self,
        achieved: &[f32],
        goal: &mut [f32],
        visited: &mut Vec<f32>,
        s: &Settings,
        rng: &mut Rng,
    ) -> Option<Target> {
        if self.taken > 0 {
            visited.extend_from_slice(achieved);
        }
        if self.taken >= s.explore_steps {
            return None;
        }
        if euclid(achieved, &self.target) <= s.eta_reach {
            let center = if s.explore_chain {
                achieved.to_vec()
            } else {
                self.center.clone()
            };
            self.target = explore_goal(&center, s.explore_range, rng);
            self.tried = 0;
        } else if s.explore_patience > 0 && self.tried >= s.explore_patience {
            // out of reach (behind or inside a wall): try another direction
            self.target = explore_goal(&self.center, s.explore_range, rng);
            self.tried = 0;
        }
        self.taken += 1;
        self.tried += 1;
        goal.copy_from_slice(&self.target);
        Some(Target::Explore)
    }
}

/// A goal at distance `range` from `center` in a uniformly random direction.
fn explore_goal(center: &[f32], range: f32, rng: &mut Rng) -> Vec<f32> {
    let mut dir: Vec<f32> = (0..center.len())
        .map(|_| {
            // Box–Muller: isotropic directions in any dimension
            let u1: f32 = rng.random_range(f32::EPSILON..1.0);
            let u2: f32 = rng.random();
            (-2.0 * u1.ln()).sqrt() * (std::f32::consts::TAU * u2).cos()
        })
        .collect();
    let norm = dir.iter().map(|x| x * x).sum::<f32>().sqrt().max(1e-12);
    for (d, c) in dir.iter_mut().zip(center) {
        *d = c + *d / norm * range;
    }
    dir
}

/// The planner as the registry lists it.
pub static RGL: PlannerDescriptor = PlannerDescriptor {
    signature: || {
        component(
            "rgl",
            Family::Planner,
            "reachability graph learning (RGL, Algorithm 1)",
            rgl_params(),
        )
    },
    kind: PlannerKind::Rgl,
};
