//! Pretraining curricula: how a pretraining stage draws its goals.

use crate::signature::params::{component, non_negative, p, positive};
use crate::signature::{Default as D, Family, Signature};
use crate::spec::{BuildError, Params};

/// RGL-style goal curriculum for pretraining (RGL appendix F): goals drawn
/// uniformly in a disc around the agent whose radius grows by `step` after
/// each reached goal and shrinks by `step` after each miss, up to `max`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Curriculum {
    pub radius: f64,
    pub step: f64,
    pub max: f64,
}

/// A curriculum as the registry lists it.
pub struct CurriculumDescriptor {
    pub signature: fn() -> Signature,
    pub build: fn(Params<'_>) -> Result<Curriculum, BuildError>,
}

/// `goal_disc(start:, step:, max:)`.
pub static GOAL_DISC: CurriculumDescriptor = CurriculumDescriptor {
    signature: || {
        component(
            "goal_disc",
            Family::Curriculum,
            "RGL appendix F: pretraining goals uniform in a disc around the agent; the radius grows by `step` \
             after each reached goal and shrinks by `step` after each miss",
            vec![
                p("start", non_negative(), D::Float(0.0), "initial radius"),
                p(
                    "step",
                    positive(),
                    D::Float(0.1),
                    "radius change per episode (RGL: 0.1)",
                ),
                p("max", positive(), D::Float(6.0), "largest radius (RGL: 6)"),
            ],
        )
    },
    build: |p| {
        Ok(Curriculum {
            radius: p.float("start")?,
            step: p.float("step")?,
            max: p.float("max")?,
        })
    },
};
