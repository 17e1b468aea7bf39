//! On-policy actor-critics: PPO (clipped surrogate, GAE, epochs of shuffled
//! minibatches) and A2C (one RMSprop step per n-step rollout), with the
//! defaults and conventions of Stable-Baselines3, which the road-network
//! paper used: separate policy and value MLPs with tanh, orthogonal init
//! (gain √2, policy head 0.01, value head 1), advantage normalisation per
//! minibatch for PPO, gradient clipping at 0.5, and bootstrapping from
//! V(s') when an episode is cut by its step limit.
//!
//! Discrete actions use a categorical policy; continuous actions a Gaussian
//! with a state-independent log-std, clipped to `[-1, 1]` when applied.

use candle_core::{Device, Tensor, Var, D};
use rand::seq::SliceRandom;
use rand::Rng as _;
use rand_distr::{Distribution, StandardNormal};

use super::input::GoalInput;
use super::learner::{
    assign, finite_loss, finite_value, named, snapshot, ActionBuf, Experience, LearnResult, Learner, Named, Spaces,
};
use super::net::{Activation, FastMlp, Init, Mlp, Tape};
use super::optim::{Adam, AdamConfig, RmsProp};
use crate::rng::Rng;
use crate::space::ActionSpace;

const HALF_LN_2PI: f32 = 0.918_938_5;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PgKind {
    Ppo,
    A2c,
}

#[derive(Clone, Debug, PartialEq)]
pub struct PgConfig {
    pub kind: PgKind,
    pub hidden: Vec<usize>,
    pub activation: Activation,
    pub lr: f64,
    pub gamma: f32,
    pub gae_lambda: f32,
    /// PPO's ratio clip.
    pub clip: f32,
    pub n_steps: usize,
    /// PPO only (A2C: one pass).
    pub epochs: usize,
    /// PPO minibatch size (A2C: the whole rollout).
    pub batch: usize,
    pub value_coef: f32,
    pub entropy_coef: f32,
    pub max_grad_norm: f64,
    /// How the goal enters both networks.
    pub input: GoalInput,
}

enum Optimizer {
    Adam(Adam),
    RmsProp(RmsProp),
}

/// One step of the rollout.
#[derive(Default)]
struct Rollout {
    x: Vec<f32>,
    actions: Vec<f32>,
    logp: Vec<f32>,
    values: Vec<f32>,
    rewards: Vec<f32>,
    /// The episode ended after this step (terminal or cut).
    dones: Vec<bool>,
    len: usize,
}

/// One minibatch's loss, its inputs, and the networks' outputs as graph
/// leaves (none when the networks ran through the graph).
struct Minibatch {
    loss: Tensor,
    x: Vec<f32>,
    leaves: Option<(Var, Var)>,
}

/// The fused discrete step's buffers, reused across minibatches.
#[derive(Default)]
struct Work {
    x: Vec<f32>,
    act: Vec<usize>,
    old: Vec<f32>,
    adv: Vec<f32>,
    ret: Vec<f32>,
    /// ∂L/∂logits (accumulated in place), then ∂L/∂values.
    g_out: Vec<f32>,
    g_v: Vec<f32>,
    /// One row's diff, exp, log-probabilities and their exp.
    row: Vec<f32>,
}

pub struct Pg {
    cfg: PgConfig,
    spaces: Spaces,
    discrete: bool,
    /// Actions (discrete) or action dimensions (continuous).
    width: usize,
    pi: Mlp,
    vf: Mlp,
    log_std: Option<Var>,
    pi_fast: FastMlp,
    vf_fast: FastMlp,
    opt: Optimizer,
    /// The policy's and the value's passes of one minibatch, outside the graph.
    tapes: [Tape; 2],
    work: Work,
    rollout: Rollout,
    /// What the last exploring `act` computed: log-prob and value.
    pending: (f32, f32),
    input_row: Vec<f32>,
    /// The unclipped Gaussian sample of the last `act` (continuous).
    sample: Vec<f32>,
    out_row: Vec<f32>,
    updates: u64,
    frozen: bool,
}

impl Pg {
    pub fn new(cfg: PgConfig, spaces: Spaces, rng: &mut Rng) -> LearnResult<Pg> {
        let (discrete, width) = match spaces.action {
            ActionSpace::Discrete(n) => (true, n),
            ActionSpace::Continuous(n) => (false, n),
        };
        let input = spaces.layout.input_dim(cfg.input);
        let sizes = |o: usize| {
            let mut s = vec![input];
            s.extend(&cfg.hidden);
            s.push(o);
            s
        };
        let pi = Mlp::new(&sizes(width), cfg.activation, Init::Orthogonal { head_gain: 0.01 }, rng)?;
        let vf = Mlp::new(&sizes(1), cfg.activation, Init::Orthogonal { head_gain: 1.0 }, rng)?;
        let log_std = if discrete {
            None
        } else {
            Some(Var::from_tensor(&Tensor::zeros(
                width,
                candle_core::DType::F32,
                &Device::Cpu,
            )?)?)
        };
        let mut vars: Vec<Var> = pi.vars().into_iter().chain(vf.vars()).collect();
        vars.extend(log_std.clone());
        let opt = match cfg.kind {
            PgKind::Ppo => {
                let mut c = AdamConfig::adam(cfg.lr);
                c.eps = 1e-5;
                c.max_grad_norm = Some(cfg.max_grad_norm);
                Optimizer::Adam(Adam::new(vars, c))
            }
            PgKind::A2c => Optimizer::RmsProp(RmsProp::new(vars, cfg.lr, Some(cfg.max_grad_norm))),
        };
        Ok(Pg {
            pi_fast: pi.to_fast()?,
            vf_fast: vf.to_fast()?,
            pi,
            vf,
            log_std,
            opt,
            tapes: [Tape::default(), Tape::default()],
            work: Work::default(),
            rollout: Rollout::default(),
            pending: (0.0, 0.0),
            input_row: vec![0.0; input],
            sample: vec![0.0; width],
            out_row: vec![0.0; width],
            discrete,
            width,
            cfg,
            spaces,
            updates: 0,
            frozen: false,
        })
    }

    fn name(&self) -> &'static str {
        match self.cfg.kind {
            PgKind::Ppo => "ppo",
            PgKind::A2c => "a2c",
        }
    }

    /// The policy's and value's variables under their checkpoint names.
    fn trainable(&self) -> Vec<(String, Var)> {
        let mut vars = named("pi", 0, &self.pi);
        vars.extend(named("vf", 0, &self.vf));
        vars.extend(self.log_std.iter().map(|v| ("pi.log_std".to_string(), v.clone())));
        vars
    }

    fn log_std_host(&self) -> Vec<f32> {
        match &self.log_std {
            Some(v) => v.as_tensor().to_vec1::<f32>().unwrap_or_else(|_| vec![0.0; self.width]),
            None => Vec::new(),
        }
    }

    fn value1(&self, row: &[f32]) -> f32 {
        let mut v = [0f32];
        self.vf_fast.forward1(row, &mut v);
        v[0]
    }

    /// GAE advantages and returns of the full rollout, bootstrapping the
    /// last step from `last_value`.
    fn advantages(&self, last_value: f32) -> (Vec<f32>, Vec<f32>) {
        let r = &self.rollout;
        let n = r.len;
        let mut adv = vec![0f32; n];
        let mut gae = 0.0;
        for t in (0..n).rev() {
            let (next_value, cont) = if r.dones[t] {
                (0.0, 0.0)
            } else if t + 1 == n {
                (last_value, 1.0)
            } else {
                (r.values[t + 1], 1.0)
            };
            let delta = r.rewards[t] + self.cfg.gamma * next_value * cont - r.values[t];
            gae = delta + self.cfg.gamma * self.cfg.gae_lambda * cont * gae;
            adv[t] = gae;
        }
        let ret = adv.iter().zip(&r.values).map(|(a, v)| a + v).collect();
        (adv, ret)
    }

    /// The loss of the rows `idx` of the rollout.
    /// The loss of one minibatch. The two networks run on their tapes; their
    /// outputs enter candle's graph as leaves, so the graph holds only the
    /// loss's own ops and gives `∂L/∂outputs`, which `update` takes back
    /// through the networks with the same kernels (the same bits as the
    /// whole graph; `taped_networks_match_the_whole_graph` checks it).
    ///
    /// With `whole_graph` the networks run through candle's graph instead
    /// (`LinearAct` ops): the tests' reference.
    fn loss(
        &mut self,
        idx: &[usize],
        adv: &[f32],
        ret: &[f32],
        normalize: bool,
        whole_graph: bool,
    ) -> candle_core::Result<Minibatch> {
        let m = idx.len();
        let input = self.input_row.len();
        let r = &self.rollout;
        let aw = if self.discrete { 1 } else { self.width };
        let mut x = Vec::with_capacity(m * input);
        let mut act = Vec::with_capacity(m * aw);
        let mut old = Vec::with_capacity(m);
        let mut a = Vec::with_capacity(m);
        let mut rt = Vec::with_capacity(m);
        for &k in idx {
            x.extend_from_slice(&r.x[k * input..(k + 1) * input]);
            act.extend_from_slice(&r.actions[k * aw..(k + 1) * aw]);
            old.push(r.logp[k]);
            a.push(adv[k]);
            rt.push(ret[k]);
        }
        if normalize && m > 1 {
            normalise(&mut a);
        }
        let dev = &Device::Cpu;
        let adv = Tensor::from_vec(a, (m, 1), dev)?;
        let ret = Tensor::from_vec(rt, (m, 1), dev)?;
        let (out, v, leaves) = if whole_graph {
            let xt = Tensor::from_slice(&x, (m, input), dev)?;
            (self.pi.forward(&xt)?, self.vf.forward(&xt)?, None)
        } else {
            let [pi_tape, vf_tape] = &mut self.tapes;
            let out = Var::from_slice(self.pi.forward_taped(&x, m, pi_tape)?, (m, self.width), dev)?;
            let v = Var::from_slice(self.vf.forward_taped(&x, m, vf_tape)?, (m, 1), dev)?;
            (out.as_tensor().clone(), v.as_tensor().clone(), Some((out, v)))
        };
        let out = &out;
        let (logp, entropy) = if self.discrete {
            let idx: Vec<u32> = act.iter().map(|&v| v as u32).collect();
            let idx = Tensor::from_vec(idx, (m, 1), dev)?;
            let all = candle_nn::ops::log_softmax(out, D::Minus1)?;
            let logp = all.gather(&idx, 1)?;
            let ent = (all.exp()? * &all)?.sum_keepdim(1)?.neg()?;
            (logp, ent)
        } else {
            let log_std = match &self.log_std {
                Some(v) => v.as_tensor().unsqueeze(0)?,
                None => candle_core::bail!("continuous policy without log-std"),
            };
            let a = Tensor::from_vec(act, (m, self.width), dev)?;
            let z = ((a - out)?.broadcast_div(&log_std.exp()?))?;
            let per = ((z.sqr()? * -0.5)?
                .broadcast_sub(&log_std)?
                .affine(1.0, -f64::from(HALF_LN_2PI)))?;
            let logp = per.sum_keepdim(1)?;
            let ent = log_std
                .affine(1.0, 0.5 + f64::from(HALF_LN_2PI))?
                .sum_keepdim(1)?
                .broadcast_as((m, 1))?;
            (logp, ent.contiguous()?)
        };
        let policy_loss = match self.cfg.kind {
            PgKind::Ppo => {
                let old = Tensor::from_vec(old, (m, 1), dev)?;
                let ratio = (&logp - old)?.exp()?;
                let s1 = (&ratio * &adv)?;
                let c = f64::from(self.cfg.clip);
                let s2 = (ratio.clamp(1.0 - c, 1.0 + c)? * &adv)?;
                s1.minimum(&s2)?.mean_all()?.neg()?
            }
            PgKind::A2c => (&logp * &adv)?.mean_all()?.neg()?,
        };
        let value_loss = candle_nn::loss::mse(&v, &ret)?;
        let loss = ((policy_loss + (value_loss * f64::from(self.cfg.value_coef))?)?
            - (entropy.mean_all()? * f64::from(self.cfg.entropy_coef))?)?;
        Ok(Minibatch { loss, x, leaves })
    }

    /// One discrete minibatch step outside candle's graph: the networks on
    /// their tapes, the loss (PPO's clipped surrogate or A2C's, the value's
    /// MSE and the entropy) and its gradient by hand, then one optimiser
    /// step over the slices. Every op is candle's, in the order candle's
    /// backward pass takes it: the gradient into the log-probabilities
    /// gathers the entropy's product term, then its `exp` term, then the
    /// taken action's term; row sums run in `vec_sum`'s order; `minimum` and
    /// `maximum` (the clip) split ties. So the bits are the graph's
    /// (`taped_networks_match_the_whole_graph`).
    fn fused_discrete(&mut self, idx: &[usize], adv: &[f32], ret: &[f32], normalize: bool) -> LearnResult<Option<f64>> {
        let m = idx.len();
        let input = self.input_row.len();
        let a_n = self.width;
        let name = self.name();
        let w = &mut self.work;
        let r = &self.rollout;
        w.x.clear();
        w.act.clear();
        w.old.clear();
        w.adv.clear();
        w.ret.clear();
        for &k in idx {
            w.x.extend_from_slice(&r.x[k * input..(k + 1) * input]);
            w.act.push(r.actions[k] as usize);
            w.old.push(r.logp[k]);
            w.adv.push(adv[k]);
            w.ret.push(ret[k]);
        }
        if normalize && m > 1 {
            normalise(&mut w.adv);
        }
        let inv_m = (1.0 / m as f64) as f32;
        let (vc, ec) = (self.cfg.value_coef, self.cfg.entropy_coef);
        // the loss's seeds: d/d(policy term) = -1/m, d/d(value mean) = vc/m,
        // d/d(entropy mean) = -ec/m, each through candle's affine ops
        let g_policy = -inv_m + 0.0;
        let g_value = (vc + 0.0) * inv_m + 0.0;
        let g_entropy = (-ec + 0.0) * inv_m + 0.0;
        let lo = (1.0 - f64::from(self.cfg.clip)) as f32;
        let hi = (1.0 + f64::from(self.cfg.clip)) as f32;

        let [pi_tape, vf_tape] = &mut self.tapes;
        let out = self.pi.forward_taped(&w.x, m, pi_tape)?;
        let v = self.vf.forward_taped(&w.x, m, vf_tape)?;
        w.g_out.resize(m * a_n, 0.0);
        w.g_v.resize(m, 0.0);
        w.row.resize(4 * a_n, 0.0);
        let (mut policy_sum, mut value_sum, mut entropy_sum) = (0f32, 0f32, 0f32);
        for k in 0..m {
            let o = &out[k * a_n..(k + 1) * a_n];
            let (diff, rest) = w.row.split_at_mut(a_n);
            let (e, rest) = rest.split_at_mut(a_n);
            let (all, ea) = rest.split_at_mut(a_n);
            // log_softmax: max, diff, exp, sum, log, all
            let max = o.iter().copied().fold(o[0], |a, b| if b > a { b } else { a });
            for j in 0..a_n {
                diff[j] = o[j] - max;
                e[j] = diff[j].exp();
            }
            let sum_exp = candle_sum(e);
            let lse = sum_exp.ln();
            for j in 0..a_n {
                all[j] = diff[j] - lse;
                ea[j] = all[j].exp();
            }
            // the entropy's gradient: Neg, Sum, Mul, Exp (all's first two terms)
            let g_ent_row = 0.0 - g_entropy;
            let g_all = &mut w.g_out[k * a_n..(k + 1) * a_n];
            let mut ent = 0f32;
            for j in 0..a_n {
                ent += ea[j] * all[j];
            }
            entropy_sum += -ent;
            let g_mul = 0.0 + g_ent_row;
            for j in 0..a_n {
                let g_ea = 0.0 + g_mul * all[j];
                g_all[j] = (0.0 + g_mul * ea[j]) + g_ea * ea[j];
            }
            // the policy term
            let a = w.act[k];
            let logp = all[a];
            let adv_k = w.adv[k];
            let g_logp = match self.cfg.kind {
                PgKind::Ppo => {
                    let ratio = (logp - w.old[k]).exp();
                    let s1 = ratio * adv_k;
                    let mx = if ratio < lo { lo } else { ratio };
                    let mn = if mx > hi { hi } else { mx };
                    let s2 = mn * adv_k;
                    let node = if s1 > s2 { s2 } else { s1 };
                    policy_sum += node;
                    let g_node = 0.0 + g_policy;
                    let g_s1 = 0.0 + tie(node, s1, s2, g_node);
                    let g_s2 = 0.0 + tie(node, s2, s1, g_node);
                    let g_mn = 0.0 + g_s2 * adv_k;
                    let g_mx = 0.0 + tie(mn, mx, hi, g_mn);
                    let g_ratio = (0.0 + tie(mx, ratio, lo, g_mx)) + g_s1 * adv_k;
                    let g_sub = 0.0 + g_ratio * ratio;
                    0.0 + g_sub
                }
                PgKind::A2c => {
                    policy_sum += logp * adv_k;
                    let g_mul = 0.0 + g_policy;
                    0.0 + g_mul * adv_k
                }
            };
            g_all[a] += g_logp;
            // back through log_softmax: all = diff - lse, lse = log(sum exp diff)
            for j in 0..a_n {
                diff[j] = 0.0 - g_all[j]; // the broadcast lse's gradient, per column
            }
            let g_lse = 0.0 + candle_sum(diff);
            let g_sum_exp = 0.0 + g_lse / sum_exp;
            for j in 0..a_n {
                // diff's gradient: from all, then from exp; then out's from diff
                g_all[j] = 0.0 + ((0.0 + g_all[j]) + (0.0 + g_sum_exp) * e[j]);
            }
            // the broadcast max's gradient, then max's own (to the argmax ties)
            for j in 0..a_n {
                diff[j] = 0.0 - g_all[j];
            }
            let g_max = 0.0 + candle_sum(diff);
            for j in 0..a_n {
                g_all[j] += f32::from(u8::from(o[j] == max)) * g_max;
            }
            // the value: mse(v, ret) = mean((v - ret)²)
            let err = v[k] - w.ret[k];
            value_sum += err * err;
            w.g_v[k] = 0.0 + (err * (0.0 + g_value)) * 2.0 + 0.0;
        }
        let loss = -(policy_sum * inv_m) + value_sum * inv_m * vc - entropy_sum * inv_m * ec;
        finite_value(loss, name, self.updates, "actor-critic")?;
        self.pi.backward_taped(&w.x, pi_tape, &w.g_out, None)?;
        self.vf.backward_taped(&w.x, vf_tape, &w.g_v, None)?;
        let mut slices: Vec<&[f32]> = pi_tape.grad_slices();
        slices.extend(vf_tape.grad_slices());
        Ok(match &mut self.opt {
            Optimizer::Adam(o) => o.step_slices(&slices)?,
            Optimizer::RmsProp(o) => o.step_slices(&slices)?,
        })
    }

    /// Steps collected towards the next update.
    pub fn rollout_len(&self) -> usize {
        self.rollout.len
    }

    /// Run the update on the collected rollout without discarding it
    /// (benches); `train` is this followed by a fresh rollout.
    pub fn update(&mut self, last_value: f32, rng: &mut Rng) -> LearnResult<()> {
        self.update_with(last_value, rng, false)
    }

    /// ∂L/∂outputs from the graph taken back through both networks' tapes,
    /// then one optimiser step over the slices (policy, value, log-std).
    fn step_taped(
        &mut self,
        x: &[f32],
        grads: &candle_core::backprop::GradStore,
        out: &Var,
        v: &Var,
    ) -> LearnResult<Option<f64>> {
        let leaf = |v: &Var| -> LearnResult<Vec<f32>> {
            let g = grads
                .get(v.as_tensor())
                .ok_or_else(|| candle_core::Error::Msg("the loss does not reach a network".into()))?;
            Ok(g.flatten_all()?.to_vec1::<f32>()?)
        };
        let (g_out, g_v) = (leaf(out)?, leaf(v)?);
        let log_std = self.log_std.as_ref().map(leaf).transpose()?;
        let [pi_tape, vf_tape] = &mut self.tapes;
        self.pi.backward_taped(x, pi_tape, &g_out, None)?;
        self.vf.backward_taped(x, vf_tape, &g_v, None)?;
        let mut slices: Vec<&[f32]> = pi_tape.grad_slices();
        slices.extend(vf_tape.grad_slices());
        slices.extend(log_std.as_deref());
        Ok(match &mut self.opt {
            Optimizer::Adam(o) => o.step_slices(&slices)?,
            Optimizer::RmsProp(o) => o.step_slices(&slices)?,
        })
    }

    fn update_with(&mut self, last_value: f32, rng: &mut Rng, whole_graph: bool) -> LearnResult<()> {
        let (adv, ret) = self.advantages(last_value);
        let n = self.rollout.len;
        let name = self.name();
        let mut order: Vec<usize> = (0..n).collect();
        let (epochs, mb, normalize) = match self.cfg.kind {
            PgKind::Ppo => (self.cfg.epochs, self.cfg.batch.min(n), true),
            PgKind::A2c => (1, n, false),
        };
        for _ in 0..epochs {
            if self.cfg.kind == PgKind::Ppo {
                order.shuffle(rng);
            }
            for chunk in order.chunks(mb) {
                if self.discrete && !whole_graph {
                    self.fused_discrete(chunk, &adv, &ret, normalize)?;
                    self.updates += 1;
                    continue;
                }
                let batch = self.loss(chunk, &adv, &ret, normalize, whole_graph)?;
                finite_loss(&batch.loss, name, self.updates, "actor-critic")?;
                let grads = batch.loss.backward()?;
                match batch.leaves {
                    None => match &mut self.opt {
                        Optimizer::Adam(o) => o.step(&grads).map(Some)?,
                        Optimizer::RmsProp(o) => o.step(&grads).map(Some)?,
                    },
                    Some((out, v)) => self.step_taped(&batch.x, &grads, &out, &v)?,
                };
                self.updates += 1;
            }
        }
        self.pi.refresh(&mut self.pi_fast)?;
        self.vf.refresh(&mut self.vf_fast)?;
        Ok(())
    }

    fn train(&mut self, last_value: f32, rng: &mut Rng) -> LearnResult<()> {
        self.update(last_value, rng)?;
        self.rollout = Rollout::default();
        Ok(())
    }
}

impl Learner for Pg {
    fn algorithm(&self) -> &'static str {
        self.name()
    }

    fn spaces(&self) -> &Spaces {
        &self.spaces
    }

    fn act(&mut self, observation: &[f32], goal: &[f32], explore: bool, rng: &mut Rng, out: &mut ActionBuf) {
        self.spaces
            .layout
            .write(self.cfg.input, observation, goal, &mut self.input_row);
        self.pi_fast.forward1(&self.input_row, &mut self.out_row);
        let o = &self.out_row;
        let logp = if self.discrete {
            let mx = o.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            let z: f32 = o.iter().map(|v| (v - mx).exp()).sum();
            let a = if explore {
                let mut u = rng.random::<f32>() * z;
                let mut pick = o.len() - 1;
                for (k, v) in o.iter().enumerate() {
                    u -= (v - mx).exp();
                    if u <= 0.0 {
                        pick = k;
                        break;
                    }
                }
                pick
            } else {
                let mut best = 0;
                for (k, v) in o.iter().enumerate() {
                    if *v > o[best] {
                        best = k;
                    }
                }
                best
            };
            out.discrete = a;
            o[a] - mx - z.ln()
        } else {
            let log_std = self.log_std_host();
            let mut lp = 0.0;
            for j in 0..self.width {
                let a = if explore {
                    let eps: f32 = StandardNormal.sample(rng);
                    lp += -0.5 * eps * eps - log_std[j] - HALF_LN_2PI;
                    o[j] + log_std[j].exp() * eps
                } else {
                    o[j]
                };
                out.continuous[j] = f64::from(a.clamp(-1.0, 1.0));
                // the rollout stores the unclipped sample
                self.sample[j] = a;
            }
            lp
        };
        if explore {
            self.pending = (logp, self.value1(&self.input_row));
        }
    }

    fn observe(&mut self, step: &Experience<'_>, rng: &mut Rng) -> LearnResult<()> {
        if self.frozen {
            return Ok(());
        }
        let input = self.input_row.len();
        self.spaces
            .layout
            .write(self.cfg.input, step.observation, step.goal, &mut self.input_row);
        let mut reward = step.reward;
        if step.truncated && !step.terminal {
            // a cut episode did not end: bootstrap from V(s') as SB3 does
            let mut row = vec![0f32; input];
            self.spaces
                .layout
                .write(self.cfg.input, step.next_observation, step.goal, &mut row);
            reward += self.cfg.gamma * self.value1(&row);
        }
        let r = &mut self.rollout;
        r.x.extend_from_slice(&self.input_row);
        if self.discrete {
            r.actions.push(step.action[0]);
        } else {
            // the unclipped Gaussian sample drawn by `act`
            r.actions.extend_from_slice(&self.sample);
        }
        r.logp.push(self.pending.0);
        r.values.push(self.pending.1);
        r.rewards.push(reward);
        r.dones.push(step.terminal || step.truncated);
        r.len += 1;
        if r.len >= self.cfg.n_steps {
            let mut row = vec![0f32; input];
            self.spaces
                .layout
                .write(self.cfg.input, step.next_observation, step.goal, &mut row);
            let last = self.value1(&row);
            self.train(last, rng)?;
        }
        Ok(())
    }

    fn end_episode(&mut self) {}

    fn values(&mut self, observations: &[f32], goals: &[f32], n: usize, out: &mut [f32]) {
        let input = self.input_row.len();
        let mut x = vec![0f32; n * input];
        self.spaces
            .layout
            .write_batch(self.cfg.input, observations, goals, &mut x);
        self.vf_fast.forward_batch(&x, n, out);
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
        snapshot(self.trainable())
    }

    fn load_weights(&mut self, weights: &[Named]) -> LearnResult<()> {
        assign(self.name(), &self.trainable(), weights)?;
        self.pi.refresh(&mut self.pi_fast)?;
        self.vf.refresh(&mut self.vf_fast)?;
        Ok(())
    }
}

/// `ppo`: proximal policy optimisation.
pub static PPO: super::LearnerDescriptor = super::LearnerDescriptor {
    signature: ppo_signature,
    discrete: None,
    learns: true,
    build,
};

/// `a2c`: advantage actor-critic.
pub static A2C: super::LearnerDescriptor = super::LearnerDescriptor {
    signature: a2c_signature,
    discrete: None,
    learns: true,
    build,
};

fn ppo_signature() -> crate::signature::Signature {
    use super::params::{activation, gamma, goal_input, hidden};
    use crate::signature::params::{component, non_negative, p, positive, positive_int, unit_interval};
    use crate::signature::{Default as D, Family};
    component(
        "ppo",
        Family::Learner,
        "proximal policy optimisation with GAE (defaults of Stable-Baselines3, which the road paper used)",
        vec![
            hidden(&[64, 64]),
            activation("tanh"),
            p("lr", positive(), D::Float(3e-4), "Adam learning rate"),
            gamma(0.99),
            p("gae_lambda", unit_interval(), D::Float(0.95), "GAE lambda"),
            p("clip", positive(), D::Float(0.2), "ratio clip range"),
            p("n_steps", positive_int(), D::Int(2048), "steps collected per update"),
            p("epochs", positive_int(), D::Int(10), "optimisation epochs per update"),
            p("batch", positive_int(), D::Int(64), "minibatch size"),
            p("value_coef", non_negative(), D::Float(0.5), "value loss coefficient"),
            p(
                "entropy_coef",
                non_negative(),
                D::Float(0.0),
                "entropy bonus coefficient",
            ),
            p("max_grad_norm", positive(), D::Float(0.5), "gradient clipping norm"),
            goal_input("concat"),
        ],
    )
}

fn a2c_signature() -> crate::signature::Signature {
    use super::params::{activation, gamma, goal_input, hidden};
    use crate::signature::params::{component, non_negative, p, positive, positive_int, unit_interval};
    use crate::signature::{Default as D, Family};
    component(
        "a2c",
        Family::Learner,
        "advantage actor-critic (defaults of Stable-Baselines3)",
        vec![
            hidden(&[64, 64]),
            activation("tanh"),
            p("lr", positive(), D::Float(7e-4), "learning rate"),
            gamma(0.99),
            p(
                "gae_lambda",
                unit_interval(),
                D::Float(1.0),
                "GAE lambda (1 = plain n-step returns)",
            ),
            p("n_steps", positive_int(), D::Int(5), "steps collected per update"),
            p("value_coef", non_negative(), D::Float(0.5), "value loss coefficient"),
            p(
                "entropy_coef",
                non_negative(),
                D::Float(0.0),
                "entropy bonus coefficient",
            ),
            p("max_grad_norm", positive(), D::Float(0.5), "gradient clipping norm"),
            goal_input("concat"),
        ],
    )
}

fn build(
    p: crate::spec::Params<'_>,
    spaces: super::learner::Spaces,
    _: f64,
    rng: &mut crate::rng::Rng,
) -> Result<Box<dyn super::learner::Learner>, crate::spec::BuildError> {
    use super::params::{read_activation, read_goal_input};
    let ppo = p.name() == "ppo";
    let cfg = PgConfig {
        kind: if ppo { PgKind::Ppo } else { PgKind::A2c },
        hidden: p.ints("hidden")?,
        activation: read_activation(&p)?,
        lr: p.float("lr")?,
        gamma: p.float("gamma")? as f32,
        gae_lambda: p.float("gae_lambda")? as f32,
        clip: if ppo { p.float("clip")? as f32 } else { 0.0 },
        n_steps: p.size("n_steps")?,
        epochs: if ppo { p.size("epochs")? } else { 1 },
        batch: if ppo { p.size("batch")? } else { p.size("n_steps")? },
        value_coef: p.float("value_coef")? as f32,
        entropy_coef: p.float("entropy_coef")? as f32,
        max_grad_norm: p.float("max_grad_norm")?,
        input: read_goal_input(&p)?,
    };
    Ok(Box::new(Pg::new(cfg, spaces, rng).map_err(|e| p.fault(e))?))
}

/// PPO's per-minibatch advantage normalisation (SB3's: the sample std).
fn normalise(a: &mut [f32]) {
    let m = a.len();
    let mean = a.iter().sum::<f32>() / m as f32;
    let var = a.iter().map(|v| (v - mean) * (v - mean)).sum::<f32>() / (m - 1) as f32;
    let sd = var.sqrt() + 1e-8;
    a.iter_mut().for_each(|v| *v = (*v - mean) / sd);
}

/// A row sum in the order candle's CPU reduction takes it (`vec_sum`: with
/// AVX2, four 8-lane accumulators over each 32-element block, reduced as a
/// tree, then the tail one by one; without, one by one), so that the fused
/// step gives the graph's bits.
fn candle_sum(row: &[f32]) -> f32 {
    let blocks = if super::simd::avx2() { row.len() & !31 } else { 0 };
    let mut s = 0f32;
    if blocks > 0 {
        let mut lanes = [[0f32; 8]; 4];
        for block in row[..blocks].chunks_exact(32) {
            for (j, lane) in lanes.iter_mut().enumerate() {
                for (l, v) in lane.iter_mut().enumerate() {
                    *v += block[j * 8 + l];
                }
            }
        }
        let mut x = [0f32; 8];
        for l in 0..8 {
            x[l] = (lanes[0][l] + lanes[1][l]) + (lanes[2][l] + lanes[3][l]);
        }
        let t: [f32; 4] = std::array::from_fn(|l| x[l] + x[l + 4]);
        s = (t[0] + t[1]) + (t[2] + t[3]);
    }
    for v in &row[blocks..] {
        s += v;
    }
    s
}

/// Candle's `minimum`/`maximum` gradient: to the side the result equals,
/// halved where both do.
fn tie(node: f32, this: f32, other: f32, grad: f32) -> f32 {
    let (a, b) = (f32::from(u8::from(node == this)), f32::from(u8::from(node == other)));
    (a * grad) / (b * 1.0 + 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::input::Layout;
    use rand::SeedableRng;

    fn pg(kind: PgKind, action: ActionSpace, entropy_coef: f32, batch: usize) -> Pg {
        let cfg = PgConfig {
            kind,
            hidden: vec![16, 16],
            activation: Activation::Tanh,
            lr: 3e-3,
            gamma: 0.99,
            gae_lambda: 0.95,
            clip: 0.2,
            n_steps: 257,
            epochs: 3,
            batch,
            value_coef: 0.5,
            entropy_coef,
            max_grad_norm: 0.5,
            input: GoalInput::Concat,
        };
        let spaces = Spaces {
            layout: Layout::position(2),
            action,
        };
        let mut p = Pg::new(cfg, spaces, &mut Rng::seed_from_u64(4)).unwrap();
        let (mut r, mut act) = (Rng::seed_from_u64(8), ActionBuf::new(action));
        for k in 0..256 {
            let v = |j: usize| ((k * 7 + j * 13) % 23) as f32 / 4.0 - 3.0;
            let (o, o2, g) = ([v(0), v(1)], [v(2), v(3)], [v(4), v(5)]);
            p.act(&o, &g, true, &mut r, &mut act);
            let a: Vec<f32> = match action {
                ActionSpace::Discrete(_) => vec![act.discrete as f32],
                ActionSpace::Continuous(n) => act.continuous[..n].iter().map(|&x| x as f32).collect(),
            };
            p.observe(
                &Experience {
                    observation: &o,
                    goal: &g,
                    action: &a,
                    reward: if k % 9 == 0 { 1.0 } else { -0.1 },
                    next_observation: &o2,
                    achieved_next: &o2,
                    terminal: k % 40 == 39,
                    truncated: false,
                },
                &mut r,
            )
            .unwrap();
        }
        assert_eq!(p.rollout_len(), 256);
        p
    }

    fn bits(p: &Pg) -> Vec<u32> {
        p.weights()
            .iter()
            .flat_map(|(_, t)| t.flatten_all().unwrap().to_vec1::<f32>().unwrap())
            .map(f32::to_bits)
            .collect()
    }

    #[test]
    fn taped_networks_match_the_whole_graph() {
        let cases = [
            (PgKind::Ppo, ActionSpace::Discrete(4), 0.0, 64),
            (PgKind::Ppo, ActionSpace::Discrete(3), 0.01, 64),
            // minibatches of 60 and a last one of 16: 1/m is not a power of 2
            (PgKind::Ppo, ActionSpace::Discrete(4), 0.01, 60),
            (PgKind::Ppo, ActionSpace::Continuous(2), 0.01, 64),
            (PgKind::A2c, ActionSpace::Discrete(4), 0.01, 64),
            (PgKind::A2c, ActionSpace::Discrete(5), 0.0, 64),
            // ≥ 32 actions: the row sums take candle's 8-lane order
            (PgKind::Ppo, ActionSpace::Discrete(37), 0.01, 64),
        ];
        for (kind, action, entropy, batch) in cases {
            let (mut taped, mut graph) = (pg(kind, action, entropy, batch), pg(kind, action, entropy, batch));
            let before = bits(&taped);
            assert_eq!(before, bits(&graph));
            for round in 0..2 {
                taped.update_with(0.5, &mut Rng::seed_from_u64(round), false).unwrap();
                graph.update_with(0.5, &mut Rng::seed_from_u64(round), true).unwrap();
                let (t, g) = (bits(&taped), bits(&graph));
                let differ = t.iter().zip(&g).filter(|(a, b)| a != b).count();
                assert_eq!(
                    differ, 0,
                    "{kind:?} {action:?}: {differ} weights differ after round {round}"
                );
            }
            assert_ne!(bits(&taped), before, "{kind:?}: the updates must move the weights");
        }
    }
}
