//! TC-RGL: RGL measured with a temporal-correlation network instead of
//! d^π. The network learns from the pretraining trajectories (pairs of one
//! trajectory are far when `edge_length` steps apart) and is trained once
//! the policy is final; tasks, exploration and growth are RGL's.

use super::distance::TcDistance;
use super::graph::Distance;
use super::kinds::{rgl_params, PlannerDescriptor};
use super::planner::PlannerKind;
use super::rgl::Rgl;
use super::variant::{Shared, Variant};
use crate::learn::learner::{LearnError, Learner};
use crate::learn::params::hidden;
use crate::learn::tc::TcNet;
use crate::signature::params::{component, p, positive, positive_int};
use crate::signature::{Default as D, Family};

/// The temporal-correlation network of TC-RGL.
#[derive(Clone, Debug, PartialEq)]
pub struct TcSettings {
    pub hidden: Vec<usize>,
    pub lr: f64,
    pub batch: usize,
    pub edge_length: usize,
    /// Updates after pretraining.
    pub updates: usize,
}

/// TC-RGL: RGL, and the network (without settings for one, d^π).
pub(crate) struct TcRgl {
    rgl: Rgl,
    settings: Option<TcSettings>,
    net: Option<TcDistance>,
    /// Pretraining trajectories, P(s) row-major, and the one being recorded.
    trajectories: Vec<Vec<f32>>,
    current: Vec<f32>,
}

impl TcRgl {
    pub fn new(settings: Option<TcSettings>) -> TcRgl {
        TcRgl {
            rgl: Rgl,
            settings,
            net: None,
            trajectories: Vec::new(),
            current: Vec::new(),
        }
    }
}

impl Variant for TcRgl {
    fn grows(&self) -> bool {
        self.rgl.grows()
    }

    fn prunes(&self) -> bool {
        self.rgl.prunes()
    }

    fn record(&mut self, _shared: &mut Shared, achieved: &[f32], first: bool) {
        if first && !self.current.is_empty() {
            self.trajectories.push(std::mem::take(&mut self.current));
        }
        self.current.extend_from_slice(achieved);
    }

    fn prepare(&mut self, shared: &mut Shared, learner: &mut dyn Learner, uniform: &[f32]) -> Result<(), LearnError> {
        if let Some(tc) = &self.settings {
            let mut net = TcNet::new(
                shared.goal_dim,
                &tc.hidden,
                tc.lr,
                tc.batch,
                tc.edge_length,
                &mut shared.rng,
            )?;
            if !self.current.is_empty() {
                self.trajectories.push(std::mem::take(&mut self.current));
            }
            for t in &self.trajectories {
                net.add_trajectory(t);
            }
            net.train(tc.updates, &mut shared.rng)?;
            self.net = Some(TcDistance(net));
        }
        self.rgl.prepare(shared, learner, uniform)
    }

    fn distance(&mut self) -> Option<&mut dyn Distance> {
        self.net.as_mut().map(|d| d as &mut dyn Distance)
    }
}

/// The planner as the registry lists it.
pub static TC_RGL: PlannerDescriptor = PlannerDescriptor {
    signature: || {
        let mut tc = vec![
            hidden(&[125, 100]),
            p(
                "lr",
                positive(),
                D::Float(1e-3),
                "learning rate of the temporal-correlation network",
            ),
            p("batch", positive_int(), D::Int(250), "minibatch size"),
            p(
                "edge_length",
                positive_int(),
                D::Int(20),
                "targeted edge length: states at least this many steps apart in a trajectory are a `far` pair",
            ),
            p(
                "updates",
                positive_int(),
                D::Int(2000),
                "network updates on the pretraining trajectories before the graph is built (reach's choice; the paper does not give it)",
            ),
        ];
        tc.extend(rgl_params());
        component(
            "tc_rgl",
            Family::Planner,
            "RGL with a temporal-correlation network in place of the value distance",
            tc,
        )
    },
    kind: PlannerKind::TcRgl,
};
