//! Value-based learners for discrete actions: DQN, Double DQN and C51
//! (distributional, with an ensemble of critics as SGM's base agent has).
//! C51 here is Bellemare et al.'s γ-projected target per ensemble member,
//! with values taking the members' minimum; the RGL code's distributional
//! DQN uses SoRB's shifted-bin target (no γ) on the ensemble's mean
//! distribution instead.
//!
//! One update: sample a minibatch from replay, relabel it with hindsight
//! goals, compute TD targets with the target network's plain-f32 copy (no
//! autodiff graph for the target side), take one Adam step on the online
//! network and move the target toward it by Polyak averaging. The value head
//! is linear: the RGL code's tanh output caps Q inside (−1, 1) while every
//! step costs −1, which stops it learning (REFERENCE.md §1).

use candle_core::{Device, Tensor, D};
use rand::Rng as _;

use super::her::{self, Strategy};
use super::input::GoalInput;
use super::learner::{
    assign, finite_loss, finite_value, named, named_target, snapshot, target_from, ActionBuf, Experience, LearnError,
    LearnResult, Learner, Named, Spaces,
};
use super::net::{Activation, FastMlp, Init, Mlp, Tape};
use super::offpolicy::Minibatches;
use super::optim::{Adam, AdamConfig};
use super::replay::zeros;
use super::schedule::Epsilon;
use crate::rng::Rng;
use crate::space::ActionSpace;

/// The TD loss.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TdLoss {
    Mse,
    Huber,
}

/// C51's fixed support.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Support {
    pub atoms: usize,
    pub v_min: f32,
    pub v_max: f32,
}

impl Support {
    fn z(&self, j: usize) -> f32 {
        self.v_min + (self.v_max - self.v_min) * j as f32 / (self.atoms - 1) as f32
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct DqnConfig {
    pub hidden: Vec<usize>,
    pub activation: Activation,
    pub optimizer: AdamConfig,
    pub gamma: f32,
    pub tau: f32,
    pub buffer: usize,
    pub batch: usize,
    pub epsilon: Epsilon,
    pub double: bool,
    pub loss: TdLoss,
    pub her: Strategy,
    pub relabel: her::Reward,
    pub input: GoalInput,
    /// `Some` makes it C51.
    pub support: Option<Support>,
    /// Critics trained side by side (values take the most pessimistic).
    pub ensemble: usize,
    /// Gradient updates per env step once the buffer is ready (SB3's `gradient_steps`).
    pub updates_per_step: usize,
}

struct Member {
    q: Mlp,
    online: FastMlp,
    target: FastMlp,
    opt: Adam,
}

/// DQN, Double DQN or C51 (see [`DqnConfig::support`]).
pub struct Dqn {
    cfg: DqnConfig,
    spaces: Spaces,
    actions: usize,
    atoms: usize,
    members: Vec<Member>,
    data: Minibatches,
    out: Vec<f32>,
    out2: Vec<f32>,
    input_row: Vec<f32>,
    q_row: Vec<f32>,
    /// Per-action expected values and their ensemble sum (acting).
    q_one: Vec<f32>,
    q_sum: Vec<f32>,
    /// The fused training step's buffers (DQN; C51 runs through candle's graph).
    tape: Tape,
    dout: Vec<f32>,
    targets: Vec<f32>,
    /// Exploring interactions so far (the ε schedule's clock).
    steps: u64,
    updates: u64,
    frozen: bool,
}

impl Dqn {
    pub fn new(cfg: DqnConfig, spaces: Spaces, rng: &mut Rng) -> LearnResult<Dqn> {
        let ActionSpace::Discrete(actions) = spaces.action else {
            return Err(LearnError::Checkpoint(
                "DQN and C51 need a discrete action space".into(),
            ));
        };
        let atoms = cfg.support.map_or(1, |s| s.atoms);
        let input = spaces.layout.input_dim(cfg.input);
        let mut sizes = vec![input];
        sizes.extend(&cfg.hidden);
        sizes.push(actions * atoms);
        let mut members = Vec::new();
        for _ in 0..cfg.ensemble.max(1) {
            let q = Mlp::new(&sizes, cfg.activation, Init::Torch, rng)?;
            let online = q.to_fast()?;
            let target = q.to_fast()?;
            let opt = Adam::new(q.vars(), cfg.optimizer);
            members.push(Member { q, online, target, opt });
        }
        let n = cfg.batch;
        Ok(Dqn {
            data: Minibatches::new(&spaces, cfg.buffer, n, cfg.input, cfg.her, cfg.relabel)?,
            out: zeros(n, actions * atoms, "Q outputs").map_err(LearnError::OutOfMemory)?,
            out2: zeros(n, actions * atoms, "Q outputs").map_err(LearnError::OutOfMemory)?,
            input_row: vec![0.0; input],
            q_row: vec![0.0; actions * atoms],
            q_one: vec![0.0; actions],
            q_sum: vec![0.0; actions],
            tape: Tape::default(),
            dout: Vec::new(),
            targets: Vec::new(),
            cfg,
            spaces,
            actions,
            atoms,
            members,
            steps: 0,
            updates: 0,
            frozen: false,
        })
    }

    fn name(&self) -> &'static str {
        if self.cfg.support.is_some() {
            "c51"
        } else {
            "dqn"
        }
    }

    /// Expected Q per action from one output row (logits for C51).
    fn expected(support: Option<Support>, row: &[f32], q: &mut [f32]) {
        match support {
            None => q.copy_from_slice(row),
            Some(s) => {
                for (a, qa) in q.iter_mut().enumerate() {
                    let logits = &row[a * s.atoms..(a + 1) * s.atoms];
                    let m = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
                    let (mut num, mut den) = (0.0, 0.0);
                    for (j, &l) in logits.iter().enumerate() {
                        let e = (l - m).exp();
                        num += e * s.z(j);
                        den += e;
                    }
                    *qa = num / den;
                }
            }
        }
    }

    fn argmax(q: &[f32]) -> usize {
        let mut best = 0;
        for (a, &v) in q.iter().enumerate() {
            if v > q[best] {
                best = a;
            }
        }
        best
    }

    /// The online networks' variables under their checkpoint names.
    fn trainable(&self) -> Vec<(String, candle_core::Var)> {
        self.members
            .iter()
            .enumerate()
            .flat_map(|(m, mb)| named("q", m, &mb.q))
            .collect()
    }

    /// Store a step without learning from it (filling replay, benches).
    pub fn remember(&mut self, step: &Experience<'_>) {
        self.data.remember(step);
    }

    /// One gradient update from a replay minibatch (what `observe` does per step).
    pub fn update(&mut self, rng: &mut Rng) -> LearnResult<()> {
        self.data.draw(rng);
        self.learn_drawn()
    }

    /// One gradient update on the minibatch drawn last (benches time this
    /// alone: the network step without replay sampling and relabelling).
    pub fn learn_drawn(&mut self) -> LearnResult<()> {
        let n = self.data.batch.rows;
        let width = self.actions * self.atoms;
        for m in 0..self.members.len() {
            // next action: argmax of the online net (Double) or the target net
            self.members[m].target.forward_batch(&self.data.x2, n, &mut self.out2);
            if self.cfg.double {
                self.members[m].online.forward_batch(&self.data.x2, n, &mut self.out);
            }
            match self.cfg.support {
                None => self.td_step(m, n)?,
                Some(s) => self.c51_step(m, n, width, s)?,
            }
            let member = &mut self.members[m];
            member.target.polyak_from(&member.q, self.cfg.tau)?;
            member.q.refresh(&mut member.online)?;
        }
        self.updates += 1;
        Ok(())
    }

    /// DQN's TD step on member `m`, fused: a taped forward pass, the loss's
    /// gradient written by hand, a taped backward pass and Adam over slices.
    /// No autodiff graph and no allocation; the same bits as candle's graph
    /// (`candle_nn::loss::mse`/`huber` after a `gather`), which
    /// `fused_td_step_matches_the_candle_graph` checks.
    fn td_step(&mut self, m: usize, n: usize) -> LearnResult<()> {
        let (na, name, update) = (self.actions, self.name(), self.updates);
        let b = &self.data.batch;
        self.targets.resize(n, 0.0);
        for k in 0..n {
            let next = &self.out2[k * na..(k + 1) * na];
            let best = if self.cfg.double {
                next[Self::argmax(&self.out[k * na..(k + 1) * na])]
            } else {
                next.iter().copied().fold(f32::NEG_INFINITY, f32::max)
            };
            let cont = if b.terminal[k] { 0.0 } else { 1.0 };
            self.targets[k] = b.reward[k] + self.cfg.gamma * cont * best;
        }
        let member = &mut self.members[m];
        let q = member.q.forward_taped(&self.data.x, n, &mut self.tape)?;
        self.dout.clear();
        self.dout.resize(n * na, 0.0);
        // candle's `mean_all` is an affine by 1/n in f32, and `mse`'s backward
        // is ((q - y) · 1/n) · 2; Huber's (δ = 1) is (q - y) · 1/n inside the
        // band and ±1/n outside it.
        let inv_n = (1.0 / n as f64) as f32;
        let mut loss = 0f32;
        for k in 0..n {
            let a = b.action[k] as usize;
            let d = q[k * na + a] - self.targets[k];
            self.dout[k * na + a] = match self.cfg.loss {
                TdLoss::Mse => {
                    loss += d * d;
                    (d * inv_n) * 2.0
                }
                TdLoss::Huber if d.abs() <= 1.0 => {
                    loss += 0.5 * d * d;
                    d * inv_n
                }
                TdLoss::Huber => {
                    loss += d.abs() - 0.5;
                    if d >= 0.0 {
                        inv_n
                    } else {
                        -inv_n
                    }
                }
            };
        }
        finite_value(loss * inv_n, name, update, "TD")?;
        member
            .q
            .backward_taped(&self.data.x, &mut self.tape, &self.dout, None)?;
        member.opt.step_slices(&self.tape.grad_slices())?;
        Ok(())
    }

    /// C51's step on member `m`: the projected target distribution, then
    /// cross-entropy through candle's graph.
    fn c51_step(&mut self, m: usize, n: usize, width: usize, s: Support) -> LearnResult<()> {
        let (na, atoms) = (self.actions, self.atoms);
        let b = &self.data.batch;
        let input = self.data.x.len() / n;
        let x = Tensor::from_slice(&self.data.x, (n, input), &Device::Cpu)?;
        let mut q_online = vec![0f32; na];
        // projected target distribution, placed in the taken action's block
        let mut target = vec![0f32; n * width];
        let mut p = vec![0f32; atoms];
        for k in 0..n {
            let next = &self.out2[k * width..(k + 1) * width];
            let pick = if self.cfg.double {
                &self.out[k * width..(k + 1) * width]
            } else {
                next
            };
            Self::expected(self.cfg.support, pick, &mut q_online);
            let a_next = Self::argmax(&q_online);
            let logits = &next[a_next * atoms..(a_next + 1) * atoms];
            let mx = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            let mut den = 0.0;
            for (pj, &l) in p.iter_mut().zip(logits) {
                *pj = (l - mx).exp();
                den += *pj;
            }
            let a = b.action[k] as usize;
            let row = &mut target[k * width + a * atoms..k * width + (a + 1) * atoms];
            let cont = if b.terminal[k] { 0.0 } else { 1.0 };
            let dz = (s.v_max - s.v_min) / (atoms - 1) as f32;
            for (j, &pj) in p.iter().enumerate() {
                let tz = (b.reward[k] + self.cfg.gamma * cont * s.z(j)).clamp(s.v_min, s.v_max);
                let pos = (tz - s.v_min) / dz;
                let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
                let w = pj / den;
                if lo == hi {
                    row[lo] += w;
                } else {
                    row[lo] += w * (hi as f32 - pos);
                    row[hi.min(atoms - 1)] += w * (pos - lo as f32);
                }
            }
        }
        let target = Tensor::from_vec(target, (n, na, atoms), &Device::Cpu)?;
        let logits = self.members[m].q.forward(&x)?.reshape((n, na, atoms))?;
        let logp = candle_nn::ops::log_softmax(&logits, D::Minus1)?;
        let loss = ((target * logp)?.sum_all()? * (-1.0 / n as f64))?;
        finite_loss(&loss, self.name(), self.updates, "TD")?;
        let grads = loss.backward()?;
        self.members[m].opt.step(&grads)?;
        Ok(())
    }
}

impl Learner for Dqn {
    fn algorithm(&self) -> &'static str {
        self.name()
    }

    fn spaces(&self) -> &Spaces {
        &self.spaces
    }

    fn act(&mut self, observation: &[f32], goal: &[f32], explore: bool, rng: &mut Rng, out: &mut ActionBuf) {
        if explore && rng.random_bool(self.cfg.epsilon.at(self.steps).clamp(0.0, 1.0)) {
            out.discrete = rng.random_range(0..self.actions);
            return;
        }
        self.spaces
            .layout
            .write(self.cfg.input, observation, goal, &mut self.input_row);
        self.q_sum.fill(0.0);
        for member in &self.members {
            member.online.forward1(&self.input_row, &mut self.q_row);
            Self::expected(self.cfg.support, &self.q_row, &mut self.q_one);
            for (t, v) in self.q_sum.iter_mut().zip(&self.q_one) {
                *t += v;
            }
        }
        out.discrete = Self::argmax(&self.q_sum);
    }

    fn observe(&mut self, step: &Experience<'_>, rng: &mut Rng) -> LearnResult<()> {
        if self.frozen {
            return Ok(());
        }
        self.remember(step);
        self.steps += 1;
        if self.data.ready() {
            for _ in 0..self.cfg.updates_per_step {
                self.update(rng)?;
            }
        }
        Ok(())
    }

    fn end_episode(&mut self) {
        if !self.frozen {
            self.data.end_episode();
        }
    }

    fn values(&mut self, observations: &[f32], goals: &[f32], n: usize, out: &mut [f32]) {
        let input = self.input_row.len();
        let width = self.actions * self.atoms;
        let mut x = vec![0f32; n * input];
        let mut y = vec![0f32; n * width];
        self.spaces
            .layout
            .write_batch(self.cfg.input, observations, goals, &mut x);
        let mut q = vec![0f32; self.actions];
        out[..n].fill(f32::INFINITY);
        for m in 0..self.members.len() {
            self.members[m].online.forward_batch(&x, n, &mut y);
            for k in 0..n {
                Self::expected(self.cfg.support, &y[k * width..(k + 1) * width], &mut q);
                let v = q.iter().copied().fold(f32::NEG_INFINITY, f32::max);
                out[k] = out[k].min(v);
            }
        }
    }

    fn updates(&self) -> u64 {
        self.updates
    }

    fn set_frozen(&mut self, frozen: bool) {
        self.frozen = frozen;
    }

    fn frozen(&self) -> bool {
        self.frozen
    }

    fn weights(&self) -> Vec<Named> {
        let mut out = snapshot(self.trainable());
        for (m, member) in self.members.iter().enumerate() {
            out.extend(named_target("q_target", m, &member.target));
        }
        out
    }

    fn load_weights(&mut self, weights: &[Named]) -> LearnResult<()> {
        assign(self.name(), &self.trainable(), weights)?;
        for (m, member) in self.members.iter_mut().enumerate() {
            member.q.refresh(&mut member.online)?;
            member
                .target
                .load_tensors(&target_from(weights, "q_target", m, &member.q))?;
        }
        Ok(())
    }
}

/// `dqn`: DQN / Double DQN.
pub static DQN: super::LearnerDescriptor = super::LearnerDescriptor {
    signature: dqn_signature,
    discrete: Some(true),
    learns: true,
    build,
};

/// `c51`: distributional DQN with an ensemble.
pub static C51: super::LearnerDescriptor = super::LearnerDescriptor {
    signature: c51_signature,
    discrete: Some(true),
    learns: true,
    build,
};

fn dqn_signature() -> crate::signature::Signature {
    use super::params::{activation, gamma, goal_input, her, hidden, relabel, updates_per_step, weight_decay};
    use crate::signature::params::{choice, component, int, p, positive, positive_int, unit_interval, v};
    use crate::signature::{Default as D, Family, Ty};
    let mut dqn = component(
        "dqn",
        Family::Learner,
        "DQN / Double DQN with a linear value head (discrete actions)",
        vec![
            hidden(&[64, 64]),
            activation("relu"),
            p("lr", positive(), D::Float(1e-3), "Adam learning rate"),
            weight_decay(),
            gamma(0.95),
            p(
                "tau",
                unit_interval(),
                D::Float(1e-3),
                "Polyak factor of the target network",
            ),
            p("buffer", positive_int(), D::Int(1_000_000), "replay buffer capacity"),
            p("batch", positive_int(), D::Int(100), "minibatch size"),
            updates_per_step(),
            p(
                "epsilon_start",
                unit_interval(),
                D::Float(1.0),
                "initial exploration rate",
            ),
            p("epsilon_end", unit_interval(), D::Float(0.01), "final exploration rate"),
            p(
                "epsilon_delay",
                int(0, i64::from(u32::MAX)),
                D::Int(20),
                "interactions before epsilon starts to decay",
            ),
            p(
                "epsilon_period",
                positive_int(),
                D::Int(1000),
                "interactions over which epsilon decays (the RGL code counts steps)",
            ),
            p("double", Ty::Bool, D::Bool(true), "Double-DQN targets"),
            p(
                "loss",
                choice(vec![
                    v("mse", "mean squared error", vec![]),
                    v("huber", "Huber (smooth L1)", vec![]),
                ]),
                D::Word("mse"),
                "TD loss",
            ),
            her(),
            relabel(),
            goal_input("tilo"),
        ],
    );
    dqn.at_most = vec![("batch", "buffer")];
    dqn
}

fn c51_signature() -> crate::signature::Signature {
    use super::params::{activation, gamma, goal_input, her, hidden, relabel, updates_per_step, weight_decay};
    use crate::signature::params::{component, float, int, p, positive, positive_int, unit_interval};
    use crate::signature::{Default as D, Family};
    let mut c51 = component(
        "c51",
        Family::Learner,
        "distributional DQN over a fixed support (SGM's base agent)",
        vec![
            p("atoms", int(2, 1001), D::Int(20), "number of support atoms"),
            p(
                "v_min",
                float(f64::MIN, f64::MAX),
                D::Float(-20.0),
                "lowest return of the support",
            ),
            p(
                "v_max",
                float(f64::MIN, f64::MAX),
                D::Float(0.0),
                "highest return of the support",
            ),
            hidden(&[64, 64]),
            activation("relu"),
            p("lr", positive(), D::Float(3e-4), "Adam learning rate (SGM: 3e-4)"),
            weight_decay(),
            gamma(1.0),
            p(
                "tau",
                unit_interval(),
                D::Float(0.05),
                "Polyak factor of the target network (SGM: 0.05)",
            ),
            p(
                "ensemble",
                positive_int(),
                D::Int(3),
                "critics in the ensemble (SGM: 3)",
            ),
            p("buffer", positive_int(), D::Int(100_000), "replay buffer capacity"),
            p("batch", positive_int(), D::Int(64), "minibatch size"),
            updates_per_step(),
            her(),
            relabel(),
            goal_input("tilo"),
        ],
    );
    c51.less_than = vec![("v_min", "v_max")];
    c51.at_most = vec![("batch", "buffer")];
    c51
}

fn build(
    p: crate::spec::Params<'_>,
    spaces: super::learner::Spaces,
    reach_threshold: f64,
    rng: &mut crate::rng::Rng,
) -> Result<Box<dyn super::learner::Learner>, crate::spec::BuildError> {
    use super::optim::AdamConfig;
    use super::params::{her_strategy, read_activation, read_goal_input, relabel_reward};
    use super::schedule::Epsilon;
    let c51 = p.name() == "c51";
    let mut optimizer = AdamConfig::adam(p.float("lr")?);
    optimizer.weight_decay = p.float("weight_decay")?;
    let cfg = DqnConfig {
        hidden: p.ints("hidden")?,
        activation: read_activation(&p)?,
        optimizer,
        gamma: p.float("gamma")? as f32,
        tau: p.float("tau")? as f32,
        buffer: p.size("buffer")?,
        batch: p.size("batch")?,
        epsilon: if c51 {
            // hrl_dev's distributional DQN: the same schedule as its DQN (steps).
            Epsilon {
                start: 1.0,
                end: 0.01,
                delay: 20,
                period: 1000,
            }
        } else {
            Epsilon {
                start: p.float("epsilon_start")?,
                end: p.float("epsilon_end")?,
                delay: p.uint("epsilon_delay")?,
                period: p.uint("epsilon_period")?,
            }
        },
        double: if c51 { false } else { p.boolean("double")? },
        loss: if !c51 && p.word("loss")? == "huber" {
            TdLoss::Huber
        } else {
            TdLoss::Mse
        },
        her: her_strategy(&p)?,
        relabel: relabel_reward(&p, reach_threshold)?,
        input: read_goal_input(&p)?,
        support: if c51 {
            Some(Support {
                atoms: p.size("atoms")?,
                v_min: p.float("v_min")? as f32,
                v_max: p.float("v_max")? as f32,
            })
        } else {
            None
        },
        ensemble: if c51 { p.size("ensemble")? } else { 1 },
        updates_per_step: p.size("updates_per_step")?,
    };
    Ok(Box::new(
        Dqn::new(cfg, spaces, rng).map_err(|e| super::build_fault(&p, e))?,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::input::Layout;
    use rand::SeedableRng;

    fn dqn(loss: TdLoss, double: bool) -> Dqn {
        let cfg = DqnConfig {
            hidden: vec![16, 16],
            activation: Activation::Relu,
            optimizer: AdamConfig::adam(1e-2),
            gamma: 0.9,
            tau: 0.05,
            buffer: 1_000,
            batch: 32,
            epsilon: Epsilon {
                start: 1.0,
                end: 0.01,
                delay: 0,
                period: 100,
            },
            double,
            loss,
            her: Strategy::Future(4),
            relabel: her::Reward::Reached { threshold: 0.5 },
            input: GoalInput::Concat,
            support: None,
            ensemble: 2,
            updates_per_step: 1,
        };
        let spaces = Spaces {
            layout: Layout::position(2),
            action: ActionSpace::Discrete(3),
        };
        let mut d = Dqn::new(cfg, spaces, &mut Rng::seed_from_u64(7)).unwrap();
        let mut r = Rng::seed_from_u64(1);
        for k in 0..300 {
            // large rewards put Huber's errors on both sides of its band
            let mut v = || r.random_range(-3.0f32..3.0);
            let (o, o2, g) = ([v(), v()], [v(), v()], [v(), v()]);
            d.remember(&Experience {
                observation: &o,
                goal: &g,
                action: &[(k % 3) as f32],
                reward: if k % 5 == 0 { 4.0 } else { -1.0 },
                next_observation: &o2,
                achieved_next: &o2,
                terminal: k % 20 == 19,
                truncated: false,
            });
        }
        d
    }

    /// The update as candle's autodiff graph computes it: what `td_step` replaced.
    fn graph_update(d: &mut Dqn, rng: &mut Rng) {
        let n = d.data.draw(rng);
        let na = d.actions;
        let input = d.data.x.len() / n;
        let x = Tensor::from_slice(&d.data.x, (n, input), &Device::Cpu).unwrap();
        for m in 0..d.members.len() {
            d.members[m].target.forward_batch(&d.data.x2, n, &mut d.out2);
            d.members[m].online.forward_batch(&d.data.x2, n, &mut d.out);
            let b = &d.data.batch;
            let mut y = vec![0f32; n];
            let mut chosen = vec![0u32; n];
            for k in 0..n {
                let next = &d.out2[k * na..(k + 1) * na];
                let best = if d.cfg.double {
                    next[Dqn::argmax(&d.out[k * na..(k + 1) * na])]
                } else {
                    next.iter().copied().fold(f32::NEG_INFINITY, f32::max)
                };
                let cont = if b.terminal[k] { 0.0 } else { 1.0 };
                y[k] = b.reward[k] + d.cfg.gamma * cont * best;
                chosen[k] = b.action[k] as u32;
            }
            let a = Tensor::from_vec(chosen, (n, 1), &Device::Cpu).unwrap();
            let y = Tensor::from_vec(y, (n, 1), &Device::Cpu).unwrap();
            let q_sa = d.members[m].q.forward(&x).unwrap().gather(&a, 1).unwrap();
            let loss = match d.cfg.loss {
                TdLoss::Mse => candle_nn::loss::mse(&q_sa, &y).unwrap(),
                TdLoss::Huber => candle_nn::loss::huber(&q_sa, &y, 1.0).unwrap(),
            };
            let grads = loss.backward().unwrap();
            let member = &mut d.members[m];
            member.opt.step(&grads).unwrap();
            member.target.polyak_from(&member.q, d.cfg.tau).unwrap();
            member.q.refresh(&mut member.online).unwrap();
        }
        d.updates += 1;
    }

    fn bits(d: &Dqn) -> Vec<u32> {
        d.weights()
            .iter()
            .flat_map(|(_, t)| t.flatten_all().unwrap().to_vec1::<f32>().unwrap())
            .map(f32::to_bits)
            .collect()
    }

    #[test]
    fn fused_td_step_matches_the_candle_graph() {
        for loss in [TdLoss::Mse, TdLoss::Huber] {
            for double in [false, true] {
                let (mut fused, mut graph) = (dqn(loss, double), dqn(loss, double));
                assert_eq!(bits(&fused), bits(&graph));
                for step in 0..20 {
                    fused.update(&mut Rng::seed_from_u64(step)).unwrap();
                    graph_update(&mut graph, &mut Rng::seed_from_u64(step));
                    assert_eq!(
                        bits(&fused),
                        bits(&graph),
                        "{loss:?}, double {double}: weights differ after update {step}"
                    );
                }
                let start = dqn(loss, double);
                assert_ne!(bits(&fused), bits(&start), "the updates must move the weights");
            }
        }
    }

    #[test]
    fn a_non_finite_td_error_is_an_error_naming_the_update() {
        let mut d = dqn(TdLoss::Mse, true);
        d.update(&mut Rng::seed_from_u64(0)).unwrap();
        d.members[0].q.b[2]
            .set(&Tensor::new(&[f32::NAN; 3], &Device::Cpu).unwrap())
            .unwrap();
        let e = d.update(&mut Rng::seed_from_u64(1)).unwrap_err().to_string();
        assert!(e.contains("update 1") && e.contains("TD"), "{e}");
    }
}
