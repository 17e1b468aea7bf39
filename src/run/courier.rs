//! The `order:` stage of a courier agent: which remaining target of a
//! `road_env` its navigator pursues.
//!
//! After every reset and every step the courier looks at the env: when the
//! set of remaining targets changed (or, with `distance: value`, a light
//! changed, since the navigator's value sees the lights), it orders them
//! again from the agent's node with its [`Orderer`] and points the env at the
//! first target of the order (`RoadEnv::set_active_target`). The navigator
//! then sees that target in its observation (`observation: direction`) and
//! as its goal. Costs are shortest-path hop counts in the road graph
//! (`distance: graph`) or how much lower than the best pair the navigator
//! values heading for the target from the node, with no heading and the
//! lights as they are now (`distance: value`).

use crate::env::{GoalEnv, Rng, RoadEnv};
use crate::learn::learner::Learner;
use crate::plan::order::{order, Costs, Orderer};

pub use crate::plan::orderers::Distance;

pub struct Courier {
    orderer: Orderer,
    distance: Distance,
    rng: Rng,
    /// The targets the current order was made for.
    ordered_for: Vec<usize>,
    /// The agent's node when it was made.
    planned_at: usize,
    /// Red lights of that node and the targets then (value distances only).
    red: Vec<bool>,
    order: Vec<usize>,
    /// Orders made so far.
    pub plans: u64,
    // scratch
    remaining: Vec<usize>,
    obs: Vec<f64>,
    obs32: Vec<f32>,
    goals32: Vec<f32>,
    values: Vec<f32>,
}

impl Courier {
    pub fn new(orderer: Orderer, distance: Distance, rng: Rng) -> Courier {
        Courier {
            orderer,
            distance,
            rng,
            ordered_for: Vec::new(),
            planned_at: 0,
            red: Vec::new(),
            order: Vec::new(),
            plans: 0,
            remaining: Vec::new(),
            obs: Vec::new(),
            obs32: Vec::new(),
            goals32: Vec::new(),
            values: Vec::new(),
        }
    }

    /// The visiting order of the remaining targets, as last planned.
    pub fn order(&self) -> &[usize] {
        &self.order
    }

    /// A new episode: forget the last order.
    pub fn reset(&mut self) {
        self.ordered_for.clear();
        self.order.clear();
        self.red.clear();
    }

    /// Re-plan if needed and point `env` at the next target of the order.
    pub fn steer(&mut self, env: &mut dyn GoalEnv, learner: &mut dyn Learner) -> Result<(), String> {
        let Some(road) = env.as_road_mut() else {
            return Err("an `order:` stage needs a road_env (its targets are what it orders)".into());
        };
        self.remaining.clear();
        self.remaining.extend(road.remaining_targets());
        // the values see the light of the node they are asked about: the
        // agent's node (as planned) and the targets
        let lights_changed = self.distance == Distance::Value
            && (self.red.len() != self.remaining.len() + 1
                || std::iter::once(self.planned_at)
                    .chain(self.remaining.iter().copied())
                    .zip(&self.red)
                    .any(|(v, &red)| road.is_red(v) != red));
        if self.remaining != self.ordered_for || lights_changed {
            self.plan(road, learner)?;
        }
        if let Some(&t) = self.order.iter().find(|t| self.remaining.contains(t)) {
            road.set_active_target(t);
        }
        Ok(())
    }

    fn plan(&mut self, road: &mut RoadEnv, learner: &mut dyn Learner) -> Result<(), String> {
        let here = road.node();
        // index 0 is the agent's node, 1.. the remaining targets
        let mut nodes = vec![here];
        nodes.extend_from_slice(&self.remaining);
        let k = nodes.len();
        let mut d = vec![0.0; k * k];
        match self.distance {
            Distance::Graph => {
                let world = road.world().clone();
                for (i, &a) in nodes.iter().enumerate() {
                    for (j, &b) in nodes.iter().enumerate() {
                        d[i * k + j] = world.hops(a, b).map_or(f64::INFINITY, f64::from);
                    }
                }
            }
            Distance::Value => {
                let dim = road.observation_dim();
                let pairs = k * k;
                self.obs.resize(dim, 0.0);
                self.obs32.resize(pairs * dim, 0.0);
                self.goals32.resize(pairs * 2, 0.0);
                self.values.resize(pairs, 0.0);
                for (i, &a) in nodes.iter().enumerate() {
                    for (j, &b) in nodes.iter().enumerate() {
                        let row = i * k + j;
                        road.observe_at(a, a, Some(b), &mut self.obs);
                        for (o, x) in self.obs32[row * dim..(row + 1) * dim].iter_mut().zip(&self.obs) {
                            *o = *x as f32;
                        }
                        let p = road.world().position(b);
                        self.goals32[row * 2] = p.x as f32;
                        self.goals32[row * 2 + 1] = p.y as f32;
                    }
                }
                learner.values(&self.obs32, &self.goals32, pairs, &mut self.values);
                // a higher value is a nearer target; shifted so that costs are ≥ 0
                let top = self.values.iter().copied().fold(f32::NEG_INFINITY, f32::max);
                for (c, v) in d.iter_mut().zip(&self.values) {
                    *c = f64::from(top - *v);
                }
                self.red.clear();
                self.red.extend(nodes.iter().map(|&v| road.is_red(v)));
            }
        }
        let targets: Vec<usize> = (1..k).collect();
        let costs = Costs::new(k, d).map_err(|e| e.to_string())?;
        let ordered = order(&self.orderer, &costs, 0, &targets, &mut self.rng).map_err(|e| e.to_string())?;
        self.order = ordered.into_iter().map(|i| nodes[i]).collect();
        self.ordered_for.clone_from(&self.remaining);
        self.planned_at = here;
        self.plans += 1;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;
    use crate::build::{self, Worlds};
    use crate::check::{check_source, MemoryLoader};
    use crate::learn::random::RandomLearner;

    /// A line a - b - c - d - e - f of two-way roads, targets on a, d and f,
    /// the start on c. The best open tour from c is a, d, f (2 + 3 + 2 hops);
    /// nearest-first goes d, f, a (1 + 2 + 5).
    const LINE: &str = "
road line {
  node a (0, 0)
  node b (1, 0)
  node c (2, 0)
  node d (3, 0)
  node e (4, 0)
  node f (5, 0)
  a <-> b
  b <-> c
  c <-> d
  d <-> e
  e <-> f
  targets: [a, d, f]
  start: c
}
env deliveries = road_env(line) { observation: direction  max_steps: 50 }
";

    fn env() -> Box<dyn GoalEnv + Send> {
        let out = check_source("t.reach", LINE, &MemoryLoader::new());
        let spec = out.spec.expect("the script checks");
        build::env(&spec, "deliveries", &mut Worlds::default()).expect("the env builds")
    }

    fn learner(env: &dyn GoalEnv) -> RandomLearner {
        RandomLearner::new(build::spaces(env))
    }

    #[test]
    fn the_env_pursues_the_first_target_of_the_order_and_replans_when_one_is_collected() {
        let mut env = env();
        let mut l = learner(env.as_ref());
        let mut rng = Rng::seed_from_u64(0);
        env.reset(&mut rng);
        let mut c = Courier::new(Orderer::Exact, Distance::Graph, Rng::seed_from_u64(1));
        c.steer(env.as_mut(), &mut l).expect("a road env");
        let (a, d, f) = (0, 3, 5);
        assert_eq!(c.order(), &[a, d, f], "the shortest open tour from c");
        assert_eq!(env.as_road_mut().expect("road").active_target(), Some(a));
        assert_eq!(c.plans, 1);
        // nothing changed: no new plan
        c.steer(env.as_mut(), &mut l).expect("steer");
        assert_eq!(c.plans, 1);
        // the agent steps to d (+x is action 2) and collects it on the way: from d,
        // f then a (2 + 5 hops) beats a then f (3 + 5)
        let out = env.step(crate::env::Action::Discrete(2), &mut rng);
        assert!(out.events.has(0), "reach target");
        c.steer(env.as_mut(), &mut l).expect("steer");
        assert_eq!(c.plans, 2, "a target was collected: re-planned");
        assert_eq!(c.order(), &[f, a]);
        assert_eq!(env.as_road_mut().expect("road").active_target(), Some(f));
        let mut goal = [0.0; 2];
        env.goal(&mut goal);
        assert_eq!(goal, [5.0, 0.0], "the env's goal is the active target");
    }

    #[test]
    fn nearest_neighbour_goes_nearest_first_and_aco_finds_the_shorter_tour() {
        let mut env = env();
        let mut l = learner(env.as_ref());
        env.reset(&mut Rng::seed_from_u64(0));
        let mut nn = Courier::new(
            Orderer::NearestNeighbour { two_opt: false },
            Distance::Graph,
            Rng::seed_from_u64(1),
        );
        nn.steer(env.as_mut(), &mut l).expect("steer");
        assert_eq!(nn.order(), &[3, 5, 0], "d, f, a: eight hops");
        let mut aco = Courier::new(
            Orderer::Aco {
                ants: 10,
                iterations: 20,
                alpha: 1.0,
                beta: 2.0,
                rho: 0.5,
                two_opt: false,
            },
            Distance::Graph,
            Rng::seed_from_u64(1),
        );
        aco.steer(env.as_mut(), &mut l).expect("steer");
        assert_eq!(aco.order(), &[0, 3, 5], "a, d, f: seven hops");
    }

    #[test]
    fn an_order_stage_outside_a_road_env_is_a_clear_error() {
        let text = "use std::mazes::{four_rooms}\nenv g = grid_maze(four_rooms)\n";
        let spec = check_source("t.reach", text, &MemoryLoader::new())
            .spec
            .expect("checks");
        let mut env = build::env(&spec, "g", &mut Worlds::default()).expect("builds");
        let mut l = learner(env.as_ref());
        env.reset(&mut Rng::seed_from_u64(0));
        let mut c = Courier::new(Orderer::Exact, Distance::Graph, Rng::seed_from_u64(1));
        let err = c.steer(env.as_mut(), &mut l).expect_err("not a road");
        assert!(err.contains("road_env"), "{err}");
    }
}
