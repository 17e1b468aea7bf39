//! Soft actor-critic for continuous actions with the RGL paper's
//! hyperparameters (table 3): fixed entropy coefficients — one in the critic
//! target (α_critic) and one in the actor loss (α_actor) — and a reward scale.
//! The networks are standard SAC (Haarnoja et al.): a tanh-squashed Gaussian
//! actor with a clamped log-std in [−20, 2], twin critics with Polyak targets.
//! The RGL code (hrl_dev `continuous/sac.py`) differs: one critic, a Polyak
//! target actor, an L2-normalised actor input and tanh-bounded mean and
//! log-std; reach keeps the standard form, which learns the playground tasks
//! of `tests/learn.rs` to 100 %.
//!
//! The critic target is computed outside the autodiff graph on plain-f32
//! copies of the actor and target critics; only the two losses that need
//! gradients run through candle.

use candle_core::{Device, Tensor};
use rand_distr::{Distribution, StandardNormal};

use super::her::{self, Strategy};
use super::input::GoalInput;
use super::learner::{
    assign, finite_loss, named, named_target, snapshot, target_from, ActionBuf, Experience, LearnError, LearnResult,
    Learner, Named, Spaces,
};
use super::net::{Activation, FastMlp, Init, Mlp};
use super::offpolicy::Minibatches;
use super::optim::{Adam, AdamConfig};
use crate::rng::Rng;
use crate::space::ActionSpace;

const LOG_STD_MIN: f32 = -20.0;
const LOG_STD_MAX: f32 = 2.0;
const HALF_LN_2PI: f32 = 0.918_938_5;

#[derive(Clone, Debug, PartialEq)]
pub struct SacConfig {
    pub hidden: Vec<usize>,
    pub activation: Activation,
    pub actor_lr: f64,
    pub critic_lr: f64,
    pub alpha_critic: f32,
    pub alpha_actor: f32,
    pub gamma: f32,
    pub tau: f32,
    pub reward_scale: f32,
    pub buffer: usize,
    pub batch: usize,
    pub her: Strategy,
    pub relabel: her::Reward,
    pub input: GoalInput,
}

pub struct Sac {
    cfg: SacConfig,
    spaces: Spaces,
    act_dim: usize,
    actor: Mlp,
    critics: [Mlp; 2],
    actor_fast: FastMlp,
    critics_fast: [FastMlp; 2],
    targets: [FastMlp; 2],
    actor_opt: Adam,
    critic_opt: Adam,
    data: Minibatches,
    input_row: Vec<f32>,
    out_row: Vec<f32>,
    updates: u64,
    frozen: bool,
}

/// Sample tanh-squashed actions and their log-probabilities from actor
/// outputs `(n, 2·d)` (means, then log-stds), on the host.
fn sample_host(out: &[f32], n: usize, d: usize, rng: &mut Rng, actions: &mut [f32], logp: &mut [f32]) {
    for k in 0..n {
        let row = &out[k * 2 * d..(k + 1) * 2 * d];
        let mut lp = 0.0;
        for j in 0..d {
            let log_std = row[d + j].clamp(LOG_STD_MIN, LOG_STD_MAX);
            let eps: f32 = StandardNormal.sample(rng);
            let a = (row[j] + log_std.exp() * eps).tanh();
            lp += -0.5 * eps * eps - log_std - HALF_LN_2PI - (1.0 - a * a + 1e-6).ln();
            actions[k * d + j] = a;
        }
        logp[k] = lp;
    }
}

impl Sac {
    pub fn new(cfg: SacConfig, spaces: Spaces, rng: &mut Rng) -> LearnResult<Sac> {
        let ActionSpace::Continuous(act_dim) = spaces.action else {
            return Err(LearnError::Checkpoint("SAC needs a continuous action space".into()));
        };
        let input = spaces.layout.input_dim(cfg.input);
        let sizes = |i: usize, o: usize| {
            let mut s = vec![i];
            s.extend(&cfg.hidden);
            s.push(o);
            s
        };
        let actor = Mlp::new(&sizes(input, 2 * act_dim), cfg.activation, Init::Torch, rng)?;
        let c1 = Mlp::new(&sizes(input + act_dim, 1), cfg.activation, Init::Torch, rng)?;
        let c2 = Mlp::new(&sizes(input + act_dim, 1), cfg.activation, Init::Torch, rng)?;
        let critic_vars = c1.vars().into_iter().chain(c2.vars()).collect();
        Ok(Sac {
            actor_fast: actor.to_fast()?,
            critics_fast: [c1.to_fast()?, c2.to_fast()?],
            targets: [c1.to_fast()?, c2.to_fast()?],
            actor_opt: Adam::new(actor.vars(), AdamConfig::adam(cfg.actor_lr)),
            critic_opt: Adam::new(critic_vars, AdamConfig::adam(cfg.critic_lr)),
            actor,
            critics: [c1, c2],
            data: Minibatches::new(&spaces, cfg.buffer, cfg.batch, cfg.input, cfg.her, cfg.relabel)?,
            input_row: vec![0.0; input],
            out_row: vec![0.0; 2 * act_dim],
            act_dim,
            cfg,
            spaces,
            updates: 0,
            frozen: false,
        })
    }

    /// Rows of `[x | a]`.
    fn join(x: &[f32], a: &[f32], n: usize, d: usize) -> Vec<f32> {
        let i = x.len() / n;
        let mut out = Vec::with_capacity(n * (i + d));
        for k in 0..n {
            out.extend_from_slice(&x[k * i..(k + 1) * i]);
            out.extend_from_slice(&a[k * d..(k + 1) * d]);
        }
        out
    }

    /// Store a step without learning from it (filling replay, benches).
    pub fn remember(&mut self, step: &Experience<'_>) {
        self.data.remember(step);
    }

    /// One critic, actor and target update from a replay minibatch.
    pub fn update(&mut self, rng: &mut Rng) -> LearnResult<()> {
        let n = self.data.draw(rng);
        let b = &self.data.batch;
        let d = self.act_dim;
        let input = self.data.x.len() / n;
        let update = self.updates;

        // critic target, on the host
        let mut out = vec![0f32; n * 2 * d];
        self.actor_fast.forward_batch(&self.data.x2, n, &mut out);
        let mut a2 = vec![0f32; n * d];
        let mut logp2 = vec![0f32; n];
        sample_host(&out, n, d, rng, &mut a2, &mut logp2);
        let xa2 = Self::join(&self.data.x2, &a2, n, d);
        let mut q1 = vec![0f32; n];
        let mut q2 = vec![0f32; n];
        self.targets[0].forward_batch(&xa2, n, &mut q1);
        self.targets[1].forward_batch(&xa2, n, &mut q2);
        let y: Vec<f32> = (0..n)
            .map(|k| {
                let soft = q1[k].min(q2[k]) - self.cfg.alpha_critic * logp2[k];
                let cont = if b.terminal[k] { 0.0 } else { 1.0 };
                self.cfg.reward_scale * b.reward[k] + self.cfg.gamma * cont * soft
            })
            .collect();
        let y = Tensor::from_vec(y, (n, 1), &Device::Cpu)?;
        let xa = Tensor::from_vec(Self::join(&self.data.x, &b.action, n, d), (n, input + d), &Device::Cpu)?;
        let l1 = candle_nn::loss::mse(&self.critics[0].forward(&xa)?, &y)?;
        let l2 = candle_nn::loss::mse(&self.critics[1].forward(&xa)?, &y)?;
        let critic_loss = (l1 + l2)?;
        finite_loss(&critic_loss, "sac", update, "critic")?;
        self.critic_opt.step(&critic_loss.backward()?)?;

        // actor, through the (just updated) critics
        let x = Tensor::from_slice(&self.data.x, (n, input), &Device::Cpu)?;
        let out = self.actor.forward(&x)?;
        let mean = out.narrow(1, 0, d)?;
        let log_std = out.narrow(1, d, d)?.clamp(LOG_STD_MIN, LOG_STD_MAX)?;
        let eps: Vec<f32> = (0..n * d).map(|_| StandardNormal.sample(rng)).collect();
        let eps = Tensor::from_vec(eps, (n, d), &Device::Cpu)?;
        let a = (mean + (log_std.exp()? * &eps)?)?.tanh()?;
        let gauss = ((eps.sqr()? * -0.5)? - &log_std)?.affine(1.0, -f64::from(HALF_LN_2PI))?;
        let squash = a.sqr()?.affine(-1.0, 1.0 + 1e-6)?.log()?;
        let logp = (gauss - squash)?.sum_keepdim(1)?;
        let xa = Tensor::cat(&[&x, &a], 1)?;
        let q = self.critics[0].forward(&xa)?.minimum(&self.critics[1].forward(&xa)?)?;
        let actor_loss = ((logp * f64::from(self.cfg.alpha_actor))? - q)?.mean_all()?;
        finite_loss(&actor_loss, "sac", update, "actor")?;
        self.actor_opt.step(&actor_loss.backward()?)?;

        for k in 0..2 {
            self.targets[k].polyak_from(&self.critics[k], self.cfg.tau)?;
            self.critics[k].refresh(&mut self.critics_fast[k])?;
        }
        self.actor.refresh(&mut self.actor_fast)?;
        self.updates += 1;
        Ok(())
    }

    /// The actor's and critics' variables under their checkpoint names.
    fn trainable(&self) -> Vec<(String, candle_core::Var)> {
        let mut vars = named("actor", 0, &self.actor);
        for (m, c) in self.critics.iter().enumerate() {
            vars.extend(named("critic", m, c));
        }
        vars
    }
}

impl Learner for Sac {
    fn algorithm(&self) -> &'static str {
        "sac"
    }

    fn spaces(&self) -> &Spaces {
        &self.spaces
    }

    fn act(&mut self, observation: &[f32], goal: &[f32], explore: bool, rng: &mut Rng, out: &mut ActionBuf) {
        self.spaces
            .layout
            .write(self.cfg.input, observation, goal, &mut self.input_row);
        self.actor_fast.forward1(&self.input_row, &mut self.out_row);
        let d = self.act_dim;
        for j in 0..d {
            let mean = self.out_row[j];
            let u = if explore {
                let eps: f32 = StandardNormal.sample(rng);
                mean + self.out_row[d + j].clamp(LOG_STD_MIN, LOG_STD_MAX).exp() * eps
            } else {
                mean
            };
            out.continuous[j] = f64::from(u.tanh());
        }
    }

    fn observe(&mut self, step: &Experience<'_>, rng: &mut Rng) -> LearnResult<()> {
        if self.frozen {
            return Ok(());
        }
        self.remember(step);
        if self.data.ready() {
            self.update(rng)?;
        }
        Ok(())
    }

    fn end_episode(&mut self) {
        if !self.frozen {
            self.data.end_episode();
        }
    }

    /// min(Q1, Q2)(s, g, π(s, g)) with the deterministic (mean) action,
    /// divided by the reward scale so that values are in reward units.
    fn values(&mut self, observations: &[f32], goals: &[f32], n: usize, out: &mut [f32]) {
        let input = self.input_row.len();
        let d = self.act_dim;
        let mut x = vec![0f32; n * input];
        self.spaces
            .layout
            .write_batch(self.cfg.input, observations, goals, &mut x);
        let mut a = vec![0f32; n * 2 * d];
        self.actor_fast.forward_batch(&x, n, &mut a);
        let mut act = vec![0f32; n * d];
        for k in 0..n {
            for j in 0..d {
                act[k * d + j] = a[k * 2 * d + j].tanh();
            }
        }
        let xa = Self::join(&x, &act, n, d);
        let mut q2 = vec![0f32; n];
        self.critics_fast[0].forward_batch(&xa, n, out);
        self.critics_fast[1].forward_batch(&xa, n, &mut q2);
        for k in 0..n {
            out[k] = out[k].min(q2[k]) / self.cfg.reward_scale;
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
        for (m, t) in self.targets.iter().enumerate() {
            out.extend(named_target("critic_target", m, t));
        }
        out
    }

    fn load_weights(&mut self, weights: &[Named]) -> LearnResult<()> {
        assign("sac", &self.trainable(), weights)?;
        self.actor.refresh(&mut self.actor_fast)?;
        for m in 0..2 {
            self.critics[m].refresh(&mut self.critics_fast[m])?;
            self.targets[m].load_tensors(&target_from(weights, "critic_target", m, &self.critics[m]))?;
        }
        Ok(())
    }
}

/// `sac`: soft actor-critic.
pub static SAC: super::LearnerDescriptor = super::LearnerDescriptor {
    signature,
    discrete: Some(false),
    learns: true,
    build,
};

fn signature() -> crate::signature::Signature {
    use super::params::{activation, gamma, goal_input, her, hidden, relabel};
    use crate::signature::params::{component, non_negative, p, positive, positive_int, unit_interval};
    use crate::signature::{Default as D, Family};
    let mut sac = component(
        "sac",
        Family::Learner,
        "soft actor-critic (continuous actions), RGL table 3",
        vec![
            hidden(&[64, 64, 64]),
            activation("relu"),
            p("actor_lr", positive(), D::Float(5e-4), "actor learning rate"),
            p("critic_lr", positive(), D::Float(5e-4), "critic learning rate"),
            p(
                "alpha_critic",
                non_negative(),
                D::Float(0.6),
                "entropy coefficient in the critic target",
            ),
            p(
                "alpha_actor",
                non_negative(),
                D::Float(0.05),
                "entropy coefficient in the actor loss",
            ),
            gamma(0.99),
            p(
                "tau",
                unit_interval(),
                D::Float(0.005),
                "Polyak factor of the target critics",
            ),
            p("reward_scale", positive(), D::Float(15.0), "multiplier on rewards"),
            p("buffer", positive_int(), D::Int(1_000_000), "replay buffer capacity"),
            p("batch", positive_int(), D::Int(100), "minibatch size"),
            her(),
            relabel(),
            goal_input("tilo"),
        ],
    );
    sac.at_most = vec![("batch", "buffer")];
    sac
}

fn build(
    p: crate::spec::Params<'_>,
    spaces: super::learner::Spaces,
    reach_threshold: f64,
    rng: &mut crate::rng::Rng,
) -> Result<Box<dyn super::learner::Learner>, crate::spec::BuildError> {
    use super::params::{her_strategy, read_activation, read_goal_input, relabel_reward};
    let cfg = SacConfig {
        hidden: p.ints("hidden")?,
        activation: read_activation(&p)?,
        actor_lr: p.float("actor_lr")?,
        critic_lr: p.float("critic_lr")?,
        alpha_critic: p.float("alpha_critic")? as f32,
        alpha_actor: p.float("alpha_actor")? as f32,
        gamma: p.float("gamma")? as f32,
        tau: p.float("tau")? as f32,
        reward_scale: p.float("reward_scale")? as f32,
        buffer: p.size("buffer")?,
        batch: p.size("batch")?,
        her: her_strategy(&p)?,
        relabel: relabel_reward(&p, reach_threshold)?,
        input: read_goal_input(&p)?,
    };
    Ok(Box::new(
        Sac::new(cfg, spaces, rng).map_err(|e| super::build_fault(&p, e))?,
    ))
}
