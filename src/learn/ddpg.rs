//! Deep deterministic policy gradient (Lillicrap et al.) as the HER and GSRL
//! papers run it (OpenAI baselines' `her/ddpg.py`, the defaults of GSRL's
//! appendix E.3): a deterministic tanh actor and one critic, both 3 × 256
//! ReLU; Polyak-averaged target actor and critic; an L2 penalty on the
//! actor's actions; exploration by a random action with probability
//! `random_eps`, otherwise the actor's action plus Gaussian noise of scale
//! `noise_eps`, clipped to [−1, 1]; hindsight relabelling (`future(4)` is
//! HER's replay probability 0.8).
//!
//! Learning follows baselines' cycle, one trajectory long: nothing is
//! learned while an episode runs; on its last step (terminal or cut by
//! `max_steps`) the learner runs `batches` minibatch updates of the critic
//! and actor, then moves both targets once by
//! `target ← polyak · target + (1 − polyak) · online`.
//!
//! As baselines (`her/normalizer.py`, `her/ddpg.py`), with both on by
//! default: the network input is normalised by a running mean and standard
//! deviation per input column (`normalise`: statistics from every stored
//! step's (s, g) input, the std at least 0.01, the result clipped to ±5),
//! and the critic target is clipped to [−1/(1 − γ), 0] (`clip_target`,
//! baselines' `clip_return` with `clip_pos_returns`: it assumes rewards ≤ 0,
//! as `std::rewards::sparse` and HER's relabelling give; turn it off for
//! positive rewards).
//!
//! Every network runs on a [`Tape`] outside candle's autodiff graph with
//! hand-written loss gradients (as `sac.rs` does); Adam steps over slices.

use rand::Rng as _;
use rand_distr::{Distribution, StandardNormal};

use super::her::{self, Strategy};
use super::input::GoalInput;
use super::learner::{
    assign, finite_value, named, named_target, snapshot, target_from, ActionBuf, Experience, LearnError, LearnResult,
    Learner, Named, Spaces,
};
use super::net::{Activation, FastMlp, Init, Mlp, Tape};
use super::offpolicy::Minibatches;
use super::optim::{Adam, AdamConfig};
use crate::rng::Rng;
use crate::space::ActionSpace;

#[derive(Clone, Debug, PartialEq)]
pub struct DdpgConfig {
    pub hidden: Vec<usize>,
    pub activation: Activation,
    pub actor_lr: f64,
    pub critic_lr: f64,
    pub gamma: f32,
    /// Target networks keep this fraction of themselves per move.
    pub polyak: f32,
    /// Weight of mean(π(s, g)²) in the actor loss.
    pub action_l2: f32,
    /// Probability of a uniformly random exploring action.
    pub random_eps: f64,
    /// Standard deviation of the Gaussian noise on exploring actions.
    pub noise_eps: f32,
    pub buffer: usize,
    pub batch: usize,
    /// Minibatch updates after each trajectory.
    pub batches: usize,
    pub her: Strategy,
    pub relabel: her::Reward,
    pub input: GoalInput,
    /// Normalise network inputs by running statistics (baselines' normaliser).
    pub normalise: bool,
    /// Clip the critic target to [−1/(1 − γ), 0].
    pub clip_target: bool,
}

impl DdpgConfig {
    /// GSRL's appendix E.3 for a network input of the given kind.
    pub fn paper(input: GoalInput, relabel: her::Reward) -> DdpgConfig {
        DdpgConfig {
            hidden: vec![256, 256, 256],
            activation: Activation::Relu,
            actor_lr: 5e-4,
            critic_lr: 5e-4,
            gamma: 0.98,
            polyak: 0.98,
            action_l2: 0.5,
            random_eps: 0.2,
            noise_eps: 0.2,
            buffer: 1_000_000,
            batch: 256,
            batches: 50,
            her: Strategy::Future(4),
            relabel,
            input,
            normalise: true,
            clip_target: true,
        }
    }
}

/// baselines' `Normalizer`: running sums per column; (v − mean) / max(std,
/// `EPS`) clipped to ±`CLIP`.
#[derive(Clone, Debug)]
pub struct Normaliser {
    sum: Vec<f64>,
    sumsq: Vec<f64>,
    count: f64,
    mean: Vec<f32>,
    inv_std: Vec<f32>,
}

impl Normaliser {
    pub const EPS: f64 = 0.01;
    pub const CLIP: f32 = 5.0;

    pub fn new(width: usize) -> Normaliser {
        Normaliser {
            sum: vec![0.0; width],
            sumsq: vec![0.0; width],
            count: 0.0,
            mean: vec![0.0; width],
            inv_std: vec![1.0; width],
        }
    }

    /// Add one row to the statistics.
    pub fn add(&mut self, row: &[f32]) {
        for ((s, q), &v) in self.sum.iter_mut().zip(&mut self.sumsq).zip(row) {
            *s += f64::from(v);
            *q += f64::from(v) * f64::from(v);
        }
        self.count += 1.0;
        self.recompute();
    }

    fn recompute(&mut self) {
        let n = self.count.max(1.0);
        for k in 0..self.sum.len() {
            let mean = self.sum[k] / n;
            let var = (self.sumsq[k] / n - mean * mean).max(Self::EPS * Self::EPS);
            self.mean[k] = mean as f32;
            self.inv_std[k] = (1.0 / var.sqrt()) as f32;
        }
    }

    /// Normalise rows of the statistics' width in place.
    pub fn apply(&self, rows: &mut [f32]) {
        let w = self.mean.len();
        for row in rows.chunks_exact_mut(w) {
            for ((v, m), s) in row.iter_mut().zip(&self.mean).zip(&self.inv_std) {
                *v = ((*v - m) * s).clamp(-Self::CLIP, Self::CLIP);
            }
        }
    }

    /// The statistics as tensors for checkpoints: sums, squared sums, count.
    fn named(&self) -> Vec<Named> {
        let t = |v: &[f64]| candle_core::Tensor::from_vec(v.to_vec(), v.len(), &candle_core::Device::Cpu);
        [
            ("norm.sum", t(&self.sum)),
            ("norm.sumsq", t(&self.sumsq)),
            ("norm.count", t(&[self.count])),
        ]
        .into_iter()
        .filter_map(|(n, t)| t.ok().map(|t| (n.to_string(), t)))
        .collect()
    }

    /// Restore what [`Normaliser::named`] wrote; a checkpoint without them
    /// (written before the normaliser existed) leaves the statistics empty.
    fn load(&mut self, weights: &[Named]) -> LearnResult<()> {
        let read = |name: &str| -> LearnResult<Option<Vec<f64>>> {
            match weights.iter().find(|(n, _)| n == name) {
                None => Ok(None),
                Some((_, t)) => Ok(Some(
                    t.to_dtype(candle_core::DType::F64)?.flatten_all()?.to_vec1::<f64>()?,
                )),
            }
        };
        let (Some(sum), Some(sumsq), Some(count)) = (read("norm.sum")?, read("norm.sumsq")?, read("norm.count")?)
        else {
            return Ok(());
        };
        if sum.len() != self.sum.len() || sumsq.len() != self.sum.len() || count.len() != 1 {
            return Err(LearnError::Checkpoint(format!(
                "the checkpoint's normaliser has {} columns where this `ddpg` learner's input has {}",
                sum.len(),
                self.sum.len()
            )));
        }
        self.sum = sum;
        self.sumsq = sumsq;
        self.count = count[0];
        self.recompute();
        Ok(())
    }
}

/// Buffers of one update, reused from batch to batch.
#[derive(Default)]
struct Work {
    actor: Tape,
    critic: Tape,
    /// Target actor outputs on s', its actions, target Q and the targets y.
    out2: Vec<f32>,
    a2: Vec<f32>,
    q2: Vec<f32>,
    y: Vec<f32>,
    /// Rows of `[x | a]`.
    xa: Vec<f32>,
    dq: Vec<f32>,
    dxa: Vec<f32>,
    dout: Vec<f32>,
    /// The actor step's actions tanh(out).
    a: Vec<f32>,
}

pub struct Ddpg {
    cfg: DdpgConfig,
    spaces: Spaces,
    act_dim: usize,
    actor: Mlp,
    critic: Mlp,
    actor_fast: FastMlp,
    critic_fast: FastMlp,
    actor_target: FastMlp,
    critic_target: FastMlp,
    actor_opt: Adam,
    critic_opt: Adam,
    data: Minibatches,
    work: Work,
    input_row: Vec<f32>,
    out_row: Vec<f32>,
    norm: Normaliser,
    updates: u64,
    frozen: bool,
}

/// The critic target r + γ (1 − terminal) q', clipped to [−1/(1 − γ), 0]
/// when `clip` is on.
pub fn critic_target(gamma: f32, clip: bool, reward: f32, terminal: bool, q2: f32) -> f32 {
    let cont = if terminal { 0.0 } else { 1.0 };
    let y = reward + gamma * cont * q2;
    if clip {
        y.clamp(-1.0 / (1.0 - gamma), 0.0)
    } else {
        y
    }
}

/// Rows of `[x | a]` into `out`.
fn join_into(x: &[f32], a: &[f32], n: usize, d: usize, out: &mut [f32]) {
    let i = x.len() / n;
    for k in 0..n {
        out[k * (i + d)..k * (i + d) + i].copy_from_slice(&x[k * i..(k + 1) * i]);
        out[k * (i + d) + i..(k + 1) * (i + d)].copy_from_slice(&a[k * d..(k + 1) * d]);
    }
}

impl Ddpg {
    pub fn new(cfg: DdpgConfig, spaces: Spaces, rng: &mut Rng) -> LearnResult<Ddpg> {
        let ActionSpace::Continuous(act_dim) = spaces.action else {
            return Err(LearnError::Checkpoint("DDPG needs a continuous action space".into()));
        };
        let input = spaces.layout.input_dim(cfg.input);
        let sizes = |i: usize, o: usize| {
            let mut s = vec![i];
            s.extend(&cfg.hidden);
            s.push(o);
            s
        };
        let actor = Mlp::new(&sizes(input, act_dim), cfg.activation, Init::Torch, rng)?;
        let critic = Mlp::new(&sizes(input + act_dim, 1), cfg.activation, Init::Torch, rng)?;
        Ok(Ddpg {
            actor_fast: actor.to_fast()?,
            critic_fast: critic.to_fast()?,
            actor_target: actor.to_fast()?,
            critic_target: critic.to_fast()?,
            actor_opt: Adam::new(actor.vars(), AdamConfig::adam(cfg.actor_lr)),
            critic_opt: Adam::new(critic.vars(), AdamConfig::adam(cfg.critic_lr)),
            actor,
            critic,
            data: Minibatches::new(&spaces, cfg.buffer, cfg.batch, cfg.input, cfg.her, cfg.relabel)?,
            work: Work::default(),
            input_row: vec![0.0; input],
            norm: Normaliser::new(input),
            out_row: vec![0.0; act_dim],
            act_dim,
            cfg,
            spaces,
            updates: 0,
            frozen: false,
        })
    }

    /// Store a step without learning from it (filling replay, benches).
    pub fn remember(&mut self, step: &Experience<'_>) {
        self.data.remember(step);
        if self.cfg.normalise {
            self.spaces
                .layout
                .write(self.cfg.input, step.observation, step.goal, &mut self.input_row);
            self.norm.add(&self.input_row);
        }
    }

    /// Normalise the drawn minibatch's inputs (when `normalise` is on).
    fn normalise_batch(&mut self) {
        if self.cfg.normalise {
            self.norm.apply(&mut self.data.x);
            self.norm.apply(&mut self.data.x2);
        }
    }

    /// One critic and actor update from a replay minibatch (the targets
    /// stay; [`Ddpg::move_targets`] moves them).
    pub fn update(&mut self, rng: &mut Rng) -> LearnResult<()> {
        let n = self.data.draw(rng);
        self.normalise_batch();
        let d = self.act_dim;
        let input = self.data.x.len() / n;
        let update = self.updates;
        let (gamma, clip) = (self.cfg.gamma, self.cfg.clip_target);
        let w = &mut self.work;
        let b = &self.data.batch;
        let x = &self.data.x;
        let inv_n = (1.0 / n as f64) as f32;
        for v in [&mut w.q2, &mut w.y, &mut w.dq] {
            v.resize(n, 0.0);
        }
        w.out2.resize(n * d, 0.0);
        w.a2.resize(n * d, 0.0);
        w.a.resize(n * d, 0.0);
        w.xa.resize(n * (input + d), 0.0);

        // y = r + γ (1 − terminal) Q'(s', tanh(π'(s')))
        self.actor_target.forward_batch(&self.data.x2, n, &mut w.out2);
        for (a, o) in w.a2.iter_mut().zip(&w.out2) {
            *a = o.tanh();
        }
        join_into(&self.data.x2, &w.a2, n, d, &mut w.xa);
        self.critic_target.forward_batch(&w.xa, n, &mut w.q2);
        for k in 0..n {
            w.y[k] = critic_target(gamma, clip, b.reward[k], b.terminal[k], w.q2[k]);
        }

        // critic: mse(Q(s, a), y)
        join_into(x, &b.action, n, d, &mut w.xa);
        let q = self.critic.forward_taped(&w.xa, n, &mut w.critic)?;
        let mut sq = 0f32;
        for ((dq, q), y) in w.dq.iter_mut().zip(q).zip(&w.y) {
            let e = q - y;
            sq += e * e;
            *dq = (e * inv_n) * 2.0;
        }
        finite_value(sq * inv_n, "ddpg", update, "critic")?;
        self.critic.backward_taped(&w.xa, &mut w.critic, &w.dq, None)?;
        self.critic_opt.step_slices(&w.critic.grad_slices())?;

        // actor: −mean Q(s, tanh(π(s))) + action_l2 · mean(tanh(π(s))²),
        // through the just-updated critic
        let out = self.actor.forward_taped(x, n, &mut w.actor)?;
        for (a, o) in w.a.iter_mut().zip(out) {
            *a = o.tanh();
        }
        join_into(x, &w.a, n, d, &mut w.xa);
        let q = self.critic.forward_taped(&w.xa, n, &mut w.critic)?;
        let l2 = self.cfg.action_l2;
        let mut loss = -q.iter().sum::<f32>() * inv_n;
        loss += l2 * w.a.iter().map(|a| a * a).sum::<f32>() / (n * d) as f32;
        finite_value(loss, "ddpg", update, "actor")?;
        w.dq.fill(-inv_n);
        let wide = input + d;
        w.dxa.resize(n * wide, 0.0);
        self.critic
            .input_gradient_taped(&w.xa, &mut w.critic, &w.dq, &mut w.dxa)?;
        w.dout.resize(n * d, 0.0);
        let g_l2 = 2.0 * l2 / (n * d) as f32;
        for k in 0..n {
            for j in 0..d {
                let a = w.a[k * d + j];
                let g_a = w.dxa[k * wide + input + j] + g_l2 * a;
                w.dout[k * d + j] = g_a * (1.0 - a * a);
            }
        }
        self.actor.backward_taped(x, &mut w.actor, &w.dout, None)?;
        self.actor_opt.step_slices(&w.actor.grad_slices())?;
        self.actor.refresh(&mut self.actor_fast)?;
        self.critic.refresh(&mut self.critic_fast)?;
        self.updates += 1;
        Ok(())
    }

    /// `target ← polyak · target + (1 − polyak) · online`, actor and critic.
    pub fn move_targets(&mut self) -> LearnResult<()> {
        let tau = 1.0 - self.cfg.polyak;
        self.actor_target.polyak_from(&self.actor, tau)?;
        self.critic_target.polyak_from(&self.critic, tau)?;
        Ok(())
    }

    /// One trajectory's learning: `batches` updates, then the targets move.
    pub fn train_cycle(&mut self, rng: &mut Rng) -> LearnResult<()> {
        if !self.data.ready() {
            self.data.unrelate();
            return Ok(());
        }
        for _ in 0..self.cfg.batches {
            self.update(rng)?;
        }
        // a related set (eq. 6) serves one trajectory's updates
        self.data.unrelate();
        self.move_targets()
    }

    fn trainable(&self) -> Vec<(String, candle_core::Var)> {
        let mut vars = named("actor", 0, &self.actor);
        vars.extend(named("critic", 0, &self.critic));
        vars
    }
}

impl Learner for Ddpg {
    fn algorithm(&self) -> &'static str {
        "ddpg"
    }

    fn spaces(&self) -> &Spaces {
        &self.spaces
    }

    fn act(&mut self, observation: &[f32], goal: &[f32], explore: bool, rng: &mut Rng, out: &mut ActionBuf) {
        if explore && rng.random_bool(self.cfg.random_eps) {
            for a in out.continuous.iter_mut() {
                *a = rng.random_range(-1.0..=1.0);
            }
            return;
        }
        self.spaces
            .layout
            .write(self.cfg.input, observation, goal, &mut self.input_row);
        if self.cfg.normalise {
            self.norm.apply(&mut self.input_row);
        }
        self.actor_fast.forward1(&self.input_row, &mut self.out_row);
        for (a, o) in out.continuous.iter_mut().zip(&self.out_row) {
            let mut u = o.tanh();
            if explore {
                let eps: f32 = StandardNormal.sample(rng);
                u = (u + self.cfg.noise_eps * eps).clamp(-1.0, 1.0);
            }
            *a = f64::from(u);
        }
    }

    fn observe(&mut self, step: &Experience<'_>, rng: &mut Rng) -> LearnResult<()> {
        if self.frozen {
            return Ok(());
        }
        self.remember(step);
        if step.terminal || step.truncated {
            self.train_cycle(rng)?;
        }
        Ok(())
    }

    fn end_episode(&mut self) {
        if !self.frozen {
            self.data.end_episode();
        }
    }

    fn relate(&mut self, related: &dyn Fn(&[f32]) -> bool) -> bool {
        if !self.frozen {
            self.data.relate(related);
        }
        true
    }

    /// Q(s, g, π(s, g)) with the deterministic action.
    fn values(&mut self, observations: &[f32], goals: &[f32], n: usize, out: &mut [f32]) {
        let input = self.input_row.len();
        let d = self.act_dim;
        let mut x = vec![0f32; n * input];
        self.spaces
            .layout
            .write_batch(self.cfg.input, observations, goals, &mut x);
        if self.cfg.normalise {
            self.norm.apply(&mut x);
        }
        let mut a = vec![0f32; n * d];
        self.actor_fast.forward_batch(&x, n, &mut a);
        for v in a.iter_mut() {
            *v = v.tanh();
        }
        let mut xa = vec![0f32; n * (input + d)];
        join_into(&x, &a, n, d, &mut xa);
        self.critic_fast.forward_batch(&xa, n, out);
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
        out.extend(named_target("actor_target", 0, &self.actor_target));
        out.extend(named_target("critic_target", 0, &self.critic_target));
        out.extend(self.norm.named());
        out
    }

    fn load_weights(&mut self, weights: &[Named]) -> LearnResult<()> {
        assign("ddpg", &self.trainable(), weights)?;
        self.actor.refresh(&mut self.actor_fast)?;
        self.critic.refresh(&mut self.critic_fast)?;
        self.actor_target
            .load_tensors(&target_from(weights, "actor_target", 0, &self.actor))?;
        self.critic_target
            .load_tensors(&target_from(weights, "critic_target", 0, &self.critic))?;
        self.norm.load(weights)
    }
}

/// `ddpg`: deep deterministic policy gradient.
pub static DDPG: super::LearnerDescriptor = super::LearnerDescriptor {
    signature,
    discrete: Some(false),
    learns: true,
    build,
};

fn signature() -> crate::signature::Signature {
    use super::params::{activation, gamma, goal_input, her, hidden, relabel};
    use crate::signature::params::{component, int, non_negative, p, positive, positive_int, unit_interval};
    use crate::signature::{Default as D, Family, Ty};
    let mut ddpg = component(
        "ddpg",
        Family::Learner,
        "deep deterministic policy gradient (continuous actions) as HER's baselines run it, GSRL appendix E.3",
        vec![
            hidden(&[256, 256, 256]),
            activation("relu"),
            p("actor_lr", positive(), D::Float(5e-4), "actor learning rate"),
            p("critic_lr", positive(), D::Float(5e-4), "critic learning rate"),
            gamma(0.98),
            p(
                "polyak",
                unit_interval(),
                D::Float(0.98),
                "the fraction of itself a target network keeps each time it moves (once per trajectory)",
            ),
            p(
                "action_l2",
                non_negative(),
                D::Float(0.5),
                "weight of the mean squared action in the actor loss",
            ),
            p(
                "random_eps",
                unit_interval(),
                D::Float(0.2),
                "probability of a uniformly random exploring action",
            ),
            p(
                "noise_eps",
                non_negative(),
                D::Float(0.2),
                "standard deviation of the Gaussian noise added to the other exploring actions",
            ),
            p("buffer", positive_int(), D::Int(1_000_000), "replay buffer capacity"),
            p("batch", positive_int(), D::Int(256), "minibatch size"),
            p(
                "batches",
                int(1, 10_000),
                D::Int(50),
                "minibatch updates after each trajectory (on its last step)",
            ),
            her(),
            relabel(),
            goal_input("concat"),
            p(
                "normalise",
                Ty::Bool,
                D::Bool(true),
                "normalise network inputs by a running mean and std per input column, clipped to ±5 (baselines)",
            ),
            p(
                "clip_target",
                Ty::Bool,
                D::Bool(true),
                "clip the critic target to [-1/(1 - gamma), 0] (baselines' clip_return; assumes rewards <= 0)",
            ),
        ],
    );
    ddpg.at_most = vec![("batch", "buffer")];
    ddpg
}

fn build(
    p: crate::spec::Params<'_>,
    spaces: Spaces,
    reach_threshold: f64,
    rng: &mut Rng,
) -> Result<Box<dyn Learner>, crate::spec::BuildError> {
    use super::params::{her_strategy, read_activation, read_goal_input, relabel_reward};
    let cfg = DdpgConfig {
        hidden: p.ints("hidden")?,
        activation: read_activation(&p)?,
        actor_lr: p.float("actor_lr")?,
        critic_lr: p.float("critic_lr")?,
        gamma: p.float("gamma")? as f32,
        polyak: p.float("polyak")? as f32,
        action_l2: p.float("action_l2")? as f32,
        random_eps: p.float("random_eps")?,
        noise_eps: p.float("noise_eps")? as f32,
        buffer: p.size("buffer")?,
        batch: p.size("batch")?,
        batches: p.size("batches")?,
        her: her_strategy(&p)?,
        relabel: relabel_reward(&p, reach_threshold)?,
        input: read_goal_input(&p)?,
        normalise: p.boolean("normalise")?,
        clip_target: p.boolean("clip_target")?,
    };
    Ok(Box::new(
        Ddpg::new(cfg, spaces, rng).map_err(|e| super::build_fault(&p, e))?,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::input::Layout;
    use candle_core::{Device, Tensor};
    use rand::SeedableRng;

    fn ddpg() -> Ddpg {
        let cfg = DdpgConfig {
            hidden: vec![16, 16],
            buffer: 1_000,
            batch: 32,
            batches: 3,
            ..DdpgConfig::paper(GoalInput::Concat, her::Reward::Reached { threshold: 0.5 })
        };
        let spaces = Spaces {
            layout: Layout::position(2),
            action: ActionSpace::Continuous(2),
        };
        let mut s = Ddpg::new(cfg, spaces, &mut Rng::seed_from_u64(5)).unwrap();
        crate::learn::learner::fill_continuous(|e| s.remember(e));
        s
    }

    /// The update as candle's autodiff graph computes it, from the same minibatch.
    fn graph_update(s: &mut Ddpg, rng: &mut Rng) {
        let n = s.data.draw(rng);
        s.normalise_batch();
        let b = &s.data.batch;
        let d = s.act_dim;
        let input = s.data.x.len() / n;
        let mut out2 = vec![0f32; n * d];
        s.actor_target.forward_batch(&s.data.x2, n, &mut out2);
        let a2: Vec<f32> = out2.iter().map(|o| o.tanh()).collect();
        let mut xa2 = vec![0f32; n * (input + d)];
        join_into(&s.data.x2, &a2, n, d, &mut xa2);
        let mut q2 = vec![0f32; n];
        s.critic_target.forward_batch(&xa2, n, &mut q2);
        let y: Vec<f32> = (0..n)
            .map(|k| {
                let y = b.reward[k] + s.cfg.gamma * if b.terminal[k] { 0.0 } else { 1.0 } * q2[k];
                y.clamp(-1.0 / (1.0 - s.cfg.gamma), 0.0)
            })
            .collect();
        let dev = &Device::Cpu;
        let y = Tensor::from_vec(y, (n, 1), dev).unwrap();
        let mut xa = vec![0f32; n * (input + d)];
        join_into(&s.data.x, &b.action, n, d, &mut xa);
        let xa = Tensor::from_vec(xa, (n, input + d), dev).unwrap();
        let loss = candle_nn::loss::mse(&s.critic.forward(&xa).unwrap(), &y).unwrap();
        s.critic_opt.step(&loss.backward().unwrap()).unwrap();
        let x = Tensor::from_slice(&s.data.x, (n, input), dev).unwrap();
        let a = s.actor.forward(&x).unwrap().tanh().unwrap();
        let q = s.critic.forward(&Tensor::cat(&[&x, &a], 1).unwrap()).unwrap();
        let loss = (q.mean_all().unwrap().neg().unwrap()
            + (a.sqr().unwrap().mean_all().unwrap() * f64::from(s.cfg.action_l2)).unwrap())
        .unwrap();
        s.actor_opt.step(&loss.backward().unwrap()).unwrap();
        s.actor.refresh(&mut s.actor_fast).unwrap();
        s.critic.refresh(&mut s.critic_fast).unwrap();
        s.updates += 1;
    }

    fn weights(s: &Ddpg) -> Vec<f32> {
        s.weights()
            .iter()
            .flat_map(|(_, t)| {
                t.to_dtype(candle_core::DType::F32)
                    .unwrap()
                    .flatten_all()
                    .unwrap()
                    .to_vec1::<f32>()
                    .unwrap()
            })
            .collect()
    }

    #[test]
    fn the_hand_written_gradients_follow_the_candle_graph() {
        let (mut fused, mut graph) = (ddpg(), ddpg());
        assert_eq!(weights(&fused), weights(&graph));
        for step in 0..20 {
            fused.update(&mut Rng::seed_from_u64(step)).unwrap();
            graph_update(&mut graph, &mut Rng::seed_from_u64(step));
            let (f, g) = (weights(&fused), weights(&graph));
            // the sums run in another order than candle's: equal to rounding
            let worst = f.iter().zip(&g).map(|(a, b)| (a - b).abs()).fold(0f32, f32::max);
            assert!(worst < 1e-4, "update {step}: weights differ by up to {worst}");
        }
        assert!(
            weights(&fused).iter().zip(weights(&ddpg()).iter()).any(|(a, b)| a != b),
            "the updates must move the weights"
        );
    }

    #[test]
    fn targets_move_by_one_minus_polyak_once_per_trajectory() {
        let mut s = ddpg();
        let before = s.critic_target.layers[0].wt[0];
        let mut rng = Rng::seed_from_u64(1);
        let a = [0.0f32, 0.0];
        let (o, g) = ([0.0f32, 0.0], [1.0f32, 1.0]);
        let step = |terminal| Experience {
            observation: &o,
            goal: &g,
            action: &a,
            reward: -1.0,
            next_observation: &o,
            achieved_next: &o,
            terminal,
            truncated: false,
        };
        s.observe(&step(false), &mut rng).unwrap();
        assert_eq!(s.updates(), 0, "no update inside a trajectory");
        assert_eq!(s.critic_target.layers[0].wt[0], before);
        s.observe(&step(true), &mut rng).unwrap();
        assert_eq!(s.updates(), 3, "`batches` updates on the trajectory's last step");
        let online = s.critic_fast.layers[0].wt[0];
        let expected = before + (1.0 - 0.98) * (online - before);
        assert!((s.critic_target.layers[0].wt[0] - expected).abs() < 1e-7);
    }

    #[test]
    fn exploring_actions_stay_in_the_box_and_greedy_ones_are_the_actor_s() {
        let mut s = ddpg();
        let mut rng = Rng::seed_from_u64(3);
        let mut out = ActionBuf::new(ActionSpace::Continuous(2));
        let (o, g) = ([0.5f32, -0.5], [2.0f32, 1.0]);
        let mut random = 0;
        for _ in 0..2_000 {
            s.act(&o, &g, true, &mut rng, &mut out);
            assert!(out.continuous.iter().all(|a| (-1.0..=1.0).contains(a)));
            s.act(&o, &g, false, &mut rng, &mut out);
            let greedy = out.continuous.clone();
            s.act(&o, &g, false, &mut rng, &mut out);
            assert_eq!(greedy, out.continuous, "greedy actions are deterministic");
        }
        // the random-action probability: without noise, an exploring action
        // differs from the greedy one exactly when it was drawn at random
        s.cfg.noise_eps = 0.0;
        let mut greedy = ActionBuf::new(ActionSpace::Continuous(2));
        s.act(&o, &g, false, &mut rng, &mut greedy);
        for _ in 0..10_000 {
            s.act(&o, &g, true, &mut rng, &mut out);
            random += usize::from(out.continuous != greedy.continuous);
        }
        // 0.2 of 10,000 is 2,000, with a standard deviation of 40
        assert!(
            (1_850..2_150).contains(&random),
            "{random} of 10,000 exploring actions were random"
        );
    }

    #[test]
    fn the_normaliser_centres_and_scales_each_column_and_clips() {
        let mut n = Normaliser::new(2);
        for v in [1.0f32, 3.0, 5.0, 7.0] {
            n.add(&[v, 2.0]);
        }
        // column 0: mean 4, std sqrt(5); column 1: constant, std floored at 0.01
        let mut rows = [4.0f32 + 5f32.sqrt(), 2.0, 4.0, 2.5];
        n.apply(&mut rows);
        assert!((rows[0] - 1.0).abs() < 1e-5, "{rows:?}");
        assert_eq!(rows[1], 0.0);
        assert_eq!(rows[2], 0.0);
        assert_eq!(rows[3], Normaliser::CLIP, "0.5 / 0.01 = 50 clips to 5");
    }

    #[test]
    fn critic_targets_clip_to_minus_one_over_one_minus_gamma_and_zero() {
        let floor = -1.0 / (1.0 - 0.98f32);
        assert_eq!(critic_target(0.98, true, -1.0, false, -80.0), floor);
        assert!((floor + 50.0).abs() < 1e-3);
        assert_eq!(critic_target(0.98, true, 0.0, false, 3.0), 0.0);
        assert!((critic_target(0.98, true, -1.0, false, -10.0) - -10.8).abs() < 1e-5);
        assert_eq!(critic_target(0.98, false, 0.0, false, 3.0), 0.98 * 3.0);
        assert_eq!(critic_target(0.98, true, -1.0, true, -80.0), -1.0);
    }

    #[test]
    fn a_checkpoint_keeps_the_normaliser() {
        let s = ddpg();
        let mut other = {
            let cfg = s.cfg.clone();
            Ddpg::new(cfg, s.spaces.clone(), &mut Rng::seed_from_u64(5)).unwrap()
        };
        let (o, g) = ([2.0f32, -1.0], [0.5f32, 0.5]);
        let (mut a, mut b) = (
            ActionBuf::new(ActionSpace::Continuous(2)),
            ActionBuf::new(ActionSpace::Continuous(2)),
        );
        let mut rng = Rng::seed_from_u64(0);
        let mut s = s;
        s.act(&o, &g, false, &mut rng, &mut a);
        other.act(&o, &g, false, &mut rng, &mut b);
        assert_ne!(
            a.continuous, b.continuous,
            "same weights, other statistics: other actions"
        );
        other.load_weights(&s.weights()).unwrap();
        other.act(&o, &g, false, &mut rng, &mut b);
        assert_eq!(a.continuous, b.continuous);
    }

    /// Eq. 6: after `relate`, a trajectory's minibatches come from the
    /// related episodes only, and the next trajectory's from all again.
    #[test]
    fn related_experience_restricts_one_trajectory_s_minibatches() {
        let filled = ddpg();
        let mut s = Ddpg::new(filled.cfg.clone(), filled.spaces.clone(), &mut Rng::seed_from_u64(5)).unwrap();
        // five closed episodes of 20 steps: P(s') = (episode, step)
        let a = [0.0f32, 0.0];
        for e in 0..5 {
            for t in 0..20 {
                let (o, o2) = ([e as f32, t as f32], [e as f32, t as f32 + 1.0]);
                s.remember(&Experience {
                    observation: &o,
                    goal: &[9.0, 9.0],
                    action: &a,
                    reward: -1.0,
                    next_observation: &o2,
                    achieved_next: &o2,
                    terminal: false,
                    truncated: t == 19,
                });
            }
            s.data.end_episode();
        }
        let mut rng = Rng::seed_from_u64(4);
        let target = [2.0f32, 7.0];
        assert!(s.relate(&|g: &[f32]| g == target.as_slice()));
        let drawn_from = |s: &mut Ddpg, rng: &mut Rng| {
            s.data.draw(rng);
            let b = &s.data.batch;
            (b.index.iter().min().copied(), b.index.iter().max().copied())
        };
        let (lo, hi) = drawn_from(&mut s, &mut rng);
        assert!(
            lo >= Some(40) && hi <= Some(59),
            "episode 40..60 alone, drew {lo:?}..={hi:?}"
        );
        s.train_cycle(&mut rng).unwrap();
        let (lo, hi) = drawn_from(&mut s, &mut rng);
        assert!(lo < Some(40) || hi > Some(59), "after the trajectory: the whole buffer");
    }
}
