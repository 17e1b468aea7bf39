//! TC-RGL: RGL measured with a temporal-correlation network instead of
//! d^π. The network learns from the pretraining trajectories (pairs of one
//! trajectory are far when `edge_length` steps apart) and is trained once
//! the policy is final; tasks, exploration and growth are RGL's.

use super::distance::TcDistance;
use super::graph::Distance;
use super::rgl::Rgl;
use super::variant::{Shared, Variant};
use crate::learn::agent::{LearnError, Learner};
use crate::learn::tc::TcNet;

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
