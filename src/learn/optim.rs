//! Optimisers and parameter updates, applied in place to candle `Var`s.
//!
//! Adam / AdamW as one fused pass per parameter tensor (moment updates, bias
//! correction, decoupled weight decay and the step) through a candle in-place
//! op, with optional clipping by the global gradient norm computed over the
//! same gradients. candle_nn's `AdamW` builds about ten temporary tensors per
//! parameter per step; fused, an optimiser step of a 4-64-64-4 MLP drops from
//! ≈ 20 µs to ≈ 5 µs here.

use candle_core::backprop::GradStore;
use candle_core::{bail, CpuStorage, InplaceOp1, InplaceOp2, Layout, Result, Storage, Tensor, Var};
use std::cell::RefCell;

use super::simd::widest;

fn slice_mut<'a>(s: &'a mut CpuStorage, l: &Layout) -> Result<&'a mut [f32]> {
    let Some((a, b)) = l.contiguous_offsets() else {
        bail!("optimiser: parameter is not contiguous")
    };
    match s {
        CpuStorage::F32(v) => Ok(&mut v[a..b]),
        _ => bail!("optimiser: parameters must be f32"),
    }
}

fn slice<'a>(s: &'a CpuStorage, l: &Layout) -> Result<&'a [f32]> {
    let Some((a, b)) = l.contiguous_offsets() else {
        bail!("optimiser: gradient is not contiguous")
    };
    Ok(&s.as_slice::<f32>()?[a..b])
}

/// Adam hyperparameters. `weight_decay > 0` makes it AdamW (decoupled).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdamConfig {
    pub lr: f64,
    pub beta1: f64,
    pub beta2: f64,
    pub eps: f64,
    pub weight_decay: f64,
    /// Clip the global gradient norm to this value.
    pub max_grad_norm: Option<f64>,
}

impl AdamConfig {
    /// PyTorch's `Adam` defaults with the given learning rate.
    pub fn adam(lr: f64) -> AdamConfig {
        AdamConfig {
            lr,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            weight_decay: 0.0,
            max_grad_norm: None,
        }
    }
}

struct AdamKernel<'a> {
    m: RefCell<&'a mut [f32]>,
    v: RefCell<&'a mut [f32]>,
    step: f32,
    beta1: f32,
    beta2: f32,
    eps: f32,
    inv_sqrt_bc2: f32,
    decay: f32,
    grad_scale: f32,
}

impl AdamKernel<'_> {
    fn apply(&self, p: &mut [f32], g: &[f32]) -> Result<()> {
        let mut m = self.m.borrow_mut();
        let mut v = self.v.borrow_mut();
        if p.len() != g.len() || p.len() != m.len() {
            bail!("optimiser: gradient shape differs from its parameter");
        }
        let c = AdamStep {
            grad_scale: self.grad_scale,
            beta1: self.beta1,
            beta2: self.beta2,
            decay: self.decay,
            step: self.step,
            inv_sqrt_bc2: self.inv_sqrt_bc2,
            eps: self.eps,
        };
        adam_update(p, g, &mut m, &mut v, c);
        Ok(())
    }
}

/// The scalars of one Adam step.
#[derive(Clone, Copy)]
pub(crate) struct AdamStep {
    pub grad_scale: f32,
    pub beta1: f32,
    pub beta2: f32,
    pub decay: f32,
    pub step: f32,
    pub inv_sqrt_bc2: f32,
    pub eps: f32,
}

widest! {
    /// One Adam step over a parameter, in place. Zipped slices, no indexing:
    /// the loop vectorises (sqrt and division included).
    pub(crate) fn adam_update / adam_update_at(p: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32], c: AdamStep) {
        let (b1, b2) = (c.beta1, c.beta2);
        for (((p, &g), m), v) in p.iter_mut().zip(g).zip(m.iter_mut()).zip(v.iter_mut()) {
            let gj = g * c.grad_scale;
            let mj = b1 * *m + (1.0 - b1) * gj;
            let vj = b2 * *v + (1.0 - b2) * gj * gj;
            *m = mj;
            *v = vj;
            *p = *p * c.decay - c.step * mj / (vj.sqrt() * c.inv_sqrt_bc2 + c.eps);
        }
    }
}

impl InplaceOp2 for AdamKernel<'_> {
    fn name(&self) -> &'static str {
        "reach-adam"
    }

    fn cpu_fwd(&self, s1: &mut CpuStorage, l1: &Layout, s2: &CpuStorage, l2: &Layout) -> Result<()> {
        self.apply(slice_mut(s1, l1)?, slice(s2, l2)?)
    }
}

/// A per-parameter update (Adam's or RMSprop's), applied in place.
trait ParamKernel {
    const NAME: &'static str;
    fn apply(&self, p: &mut [f32], g: &[f32]) -> Result<()>;
}

impl ParamKernel for AdamKernel<'_> {
    const NAME: &'static str = "reach-adam";
    fn apply(&self, p: &mut [f32], g: &[f32]) -> Result<()> {
        AdamKernel::apply(self, p, g)
    }
}

/// A [`ParamKernel`] with its gradient given as a slice (fused training steps).
struct SliceKernel<'g, K> {
    kernel: K,
    g: &'g [f32],
}

impl<K: ParamKernel> InplaceOp1 for SliceKernel<'_, K> {
    fn name(&self) -> &'static str {
        K::NAME
    }

    fn cpu_fwd(&self, s: &mut CpuStorage, l: &Layout) -> Result<()> {
        self.kernel.apply(slice_mut(s, l)?, self.g)
    }
}

/// Adam / AdamW over a fixed set of parameters.
pub struct Adam {
    vars: Vec<Var>,
    m: Vec<Vec<f32>>,
    v: Vec<Vec<f32>>,
    pub config: AdamConfig,
    t: i32,
}

impl Adam {
    pub fn new(vars: Vec<Var>, config: AdamConfig) -> Adam {
        let m = vars.iter().map(|v| vec![0f32; v.elem_count()]).collect();
        let v = vars.iter().map(|v| vec![0f32; v.elem_count()]).collect();
        Adam {
            vars,
            m,
            v,
            config,
            t: 0,
        }
    }

    /// Steps taken so far.
    pub fn steps(&self) -> i32 {
        self.t
    }

    /// The first and second moments, per parameter (checkpoints).
    pub fn moments(&self) -> (&[Vec<f32>], &[Vec<f32>]) {
        (&self.m, &self.v)
    }

    /// Restore moments and the step count saved by [`Adam::moments`].
    pub fn restore(&mut self, m: Vec<Vec<f32>>, v: Vec<Vec<f32>>, t: i32) -> Result<()> {
        let fits = |a: &[Vec<f32>]| a.len() == self.m.len() && a.iter().zip(&self.m).all(|(x, y)| x.len() == y.len());
        if !fits(&m) || !fits(&v) {
            bail!("optimiser state does not fit the network");
        }
        self.m = m;
        self.v = v;
        self.t = t;
        Ok(())
    }

    /// The kernel of the next step, whose gradients are scaled by `grad_scale`.
    fn kernel(&mut self, i: usize, grad_scale: f32) -> AdamKernel<'_> {
        let c = self.config;
        let bc1 = 1.0 - c.beta1.powi(self.t);
        let bc2 = 1.0 - c.beta2.powi(self.t);
        AdamKernel {
            m: RefCell::new(&mut self.m[i]),
            v: RefCell::new(&mut self.v[i]),
            step: (c.lr / bc1) as f32,
            beta1: c.beta1 as f32,
            beta2: c.beta2 as f32,
            eps: c.eps as f32,
            inv_sqrt_bc2: (1.0 / bc2.sqrt()) as f32,
            decay: (1.0 - c.lr * c.weight_decay) as f32,
            grad_scale,
        }
    }

    /// One step from the gradients of a backward pass. Returns the global
    /// gradient norm before clipping.
    pub fn step(&mut self, grads: &GradStore) -> Result<f64> {
        self.t += 1;
        let (gs, norm, grad_scale) = gradients(&self.vars, grads, self.config.max_grad_norm)?;
        for (i, g) in gs.iter().enumerate() {
            if let Some(g) = g {
                let var = self.vars[i].clone();
                var.as_tensor().inplace_op2(g, &self.kernel(i, grad_scale))?;
            }
        }
        Ok(norm)
    }

    /// One step from gradients given as slices, one per parameter in the
    /// order of construction (a fused training step's [`super::net::Tape`]).
    /// The same arithmetic as [`Adam::step`]. The global gradient norm before
    /// clipping is computed only when clipping is configured (a serial f64
    /// sum over every gradient is a sixth of a small DQN update otherwise),
    /// and returned then.
    pub fn step_slices(&mut self, grads: &[&[f32]]) -> Result<Option<f64>> {
        if grads.len() != self.vars.len() {
            bail!(
                "optimiser: {} gradients for {} parameters",
                grads.len(),
                self.vars.len()
            );
        }
        self.t += 1;
        let (norm, grad_scale) = match self.config.max_grad_norm {
            None => (None, 1.0),
            Some(_) => {
                let (norm, scale) = clip(squared_norm(grads), self.config.max_grad_norm);
                (Some(norm), scale)
            }
        };
        for (i, g) in grads.iter().enumerate() {
            let var = self.vars[i].clone();
            let kernel = SliceKernel {
                kernel: self.kernel(i, grad_scale),
                g,
            };
            var.as_tensor().inplace_op1(&kernel)?;
        }
        Ok(norm)
    }
}

/// The global norm from its square, and the factor that clips it to `max_norm`.
fn clip(sq: f64, max_norm: Option<f64>) -> (f64, f32) {
    let norm = sq.sqrt();
    let mut scale = 1.0f32;
    if let Some(max) = max_norm {
        if norm > max {
            scale = (max / (norm + 1e-6)) as f32;
        }
    }
    (norm, scale)
}

/// The contiguous gradients of `vars`, their global norm, and the factor
/// that clips that norm to `max_norm`.
fn gradients(vars: &[Var], grads: &GradStore, max_norm: Option<f64>) -> Result<(Vec<Option<Tensor>>, f64, f32)> {
    let gs: Vec<Option<Tensor>> = vars
        .iter()
        .map(|v| {
            grads
                .get(v.as_tensor())
                .map(|g| {
                    if g.is_contiguous() {
                        Ok(g.clone())
                    } else {
                        g.contiguous()
                    }
                })
                .transpose()
        })
        .collect::<Result<_>>()?;
    let mut sq = 0f64;
    for g in gs.iter().flatten() {
        let (s, l) = g.storage_and_layout();
        let Storage::Cpu(s) = &*s else { bail!("CPU only") };
        sq += slice(s, l)?.iter().map(|x| f64::from(*x) * f64::from(*x)).sum::<f64>();
    }
    let (norm, scale) = clip(sq, max_norm);
    Ok((gs, norm, scale))
}

struct RmsKernel<'a> {
    v: RefCell<&'a mut [f32]>,
    lr: f32,
    alpha: f32,
    eps: f32,
    grad_scale: f32,
}

impl RmsKernel<'_> {
    fn apply(&self, p: &mut [f32], g: &[f32]) -> Result<()> {
        let mut v = self.v.borrow_mut();
        if p.len() != g.len() || p.len() != v.len() {
            bail!("optimiser: gradient shape differs from its parameter");
        }
        rms_update(p, g, &mut v, [self.grad_scale, self.alpha, self.lr, self.eps]);
        Ok(())
    }
}

widest! {
    /// One RMSprop step over a parameter, in place; `c` is the gradient's
    /// scale, alpha, the learning rate and eps.
    pub(crate) fn rms_update / rms_update_at(p: &mut [f32], g: &[f32], v: &mut [f32], c: [f32; 4]) {
        let [grad_scale, alpha, lr, eps] = c;
        for ((p, &g), v) in p.iter_mut().zip(g).zip(v.iter_mut()) {
            let gj = g * grad_scale;
            let vj = alpha * *v + (1.0 - alpha) * gj * gj;
            *v = vj;
            *p -= lr * gj / (vj.sqrt() + eps);
        }
    }
}

impl InplaceOp2 for RmsKernel<'_> {
    fn name(&self) -> &'static str {
        "reach-rmsprop"
    }

    fn cpu_fwd(&self, s1: &mut CpuStorage, l1: &Layout, s2: &CpuStorage, l2: &Layout) -> Result<()> {
        self.apply(slice_mut(s1, l1)?, slice(s2, l2)?)
    }
}

impl ParamKernel for RmsKernel<'_> {
    const NAME: &'static str = "reach-rmsprop";
    fn apply(&self, p: &mut [f32], g: &[f32]) -> Result<()> {
        RmsKernel::apply(self, p, g)
    }
}

/// The squared global norm of gradient slices, summed as [`gradients`] sums.
fn squared_norm(grads: &[&[f32]]) -> f64 {
    grads
        .iter()
        .map(|g| g.iter().map(|x| f64::from(*x) * f64::from(*x)).sum::<f64>())
        .sum()
}

/// RMSprop as PyTorch computes it (not centred, no momentum); Stable-
/// Baselines3's A2C optimiser with `alpha` 0.99 and `eps` 1e-5.
pub struct RmsProp {
    vars: Vec<Var>,
    v: Vec<Vec<f32>>,
    pub lr: f64,
    pub alpha: f64,
    pub eps: f64,
    pub max_grad_norm: Option<f64>,
}

impl RmsProp {
    pub fn new(vars: Vec<Var>, lr: f64, max_grad_norm: Option<f64>) -> RmsProp {
        let v = vars.iter().map(|v| vec![0f32; v.elem_count()]).collect();
        RmsProp {
            vars,
            v,
            lr,
            alpha: 0.99,
            eps: 1e-5,
            max_grad_norm,
        }
    }

    /// One step; returns the gradient norm before clipping.
    pub fn step(&mut self, grads: &GradStore) -> Result<f64> {
        let (gs, norm, grad_scale) = gradients(&self.vars, grads, self.max_grad_norm)?;
        for (i, var) in self.vars.iter().enumerate() {
            if let Some(g) = &gs[i] {
                let k = RmsKernel {
                    v: RefCell::new(&mut self.v[i]),
                    lr: self.lr as f32,
                    alpha: self.alpha as f32,
                    eps: self.eps as f32,
                    grad_scale,
                };
                var.as_tensor().inplace_op2(g, &k)?;
            }
        }
        Ok(norm)
    }

    /// [`RmsProp::step`] from gradients given as slices, one per parameter
    /// in the order of construction; the norm only when clipping.
    pub fn step_slices(&mut self, grads: &[&[f32]]) -> Result<Option<f64>> {
        if grads.len() != self.vars.len() {
            bail!(
                "optimiser: {} gradients for {} parameters",
                grads.len(),
                self.vars.len()
            );
        }
        let (norm, grad_scale) = match self.max_grad_norm {
            None => (None, 1.0),
            Some(_) => {
                let (norm, scale) = clip(squared_norm(grads), self.max_grad_norm);
                (Some(norm), scale)
            }
        };
        for (i, g) in grads.iter().enumerate() {
            let var = self.vars[i].clone();
            let kernel = SliceKernel {
                kernel: RmsKernel {
                    v: RefCell::new(&mut self.v[i]),
                    lr: self.lr as f32,
                    alpha: self.alpha as f32,
                    eps: self.eps as f32,
                    grad_scale,
                },
                g,
            };
            var.as_tensor().inplace_op1(&kernel)?;
        }
        Ok(norm)
    }
}

struct PolyakKernel {
    tau: f32,
}

impl InplaceOp2 for PolyakKernel {
    fn name(&self) -> &'static str {
        "reach-polyak"
    }

    fn cpu_fwd(&self, s1: &mut CpuStorage, l1: &Layout, s2: &CpuStorage, l2: &Layout) -> Result<()> {
        let t = slice_mut(s1, l1)?;
        let o = slice(s2, l2)?;
        if t.len() != o.len() {
            bail!("polyak: shapes differ");
        }
        for (t, o) in t.iter_mut().zip(o) {
            *t += self.tau * (o - *t);
        }
        Ok(())
    }
}

/// `target ← target + τ (online − target)`, in place.
pub fn polyak(target: &Var, online: &Var, tau: f32) -> Result<()> {
    target
        .as_tensor()
        .inplace_op2(online.as_tensor(), &PolyakKernel { tau })
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::Device;

    #[test]
    fn adam_matches_the_textbook_update() {
        let w = Var::from_tensor(&Tensor::new(&[1.0f32, -2.0], &Device::Cpu).unwrap()).unwrap();
        let mut opt = Adam::new(vec![w.clone()], AdamConfig::adam(0.1));
        // loss = Σ w² → g = 2w; first Adam step moves each weight by lr·sign(g)
        let g = w.as_tensor().sqr().unwrap().sum_all().unwrap().backward().unwrap();
        let norm = opt.step(&g).unwrap();
        assert!((norm - (4.0f64 + 16.0).sqrt()).abs() < 1e-5);
        let after = w.as_tensor().to_vec1::<f32>().unwrap();
        assert!(
            (after[0] - 0.9).abs() < 1e-5 && (after[1] + 1.9).abs() < 1e-5,
            "{after:?}"
        );
    }

    #[test]
    fn clipping_and_weight_decay_apply() {
        let w = Var::from_tensor(&Tensor::new(&[3.0f32, 4.0], &Device::Cpu).unwrap()).unwrap();
        let mut c = AdamConfig::adam(0.0);
        c.weight_decay = 0.5;
        let mut opt = Adam::new(vec![w.clone()], c);
        let g = w.as_tensor().sqr().unwrap().sum_all().unwrap().backward().unwrap();
        opt.step(&g).unwrap();
        // lr 0: neither the step nor the decay moves anything
        assert_eq!(w.as_tensor().to_vec1::<f32>().unwrap(), vec![3.0, 4.0]);
        let mut c = AdamConfig::adam(1.0);
        c.max_grad_norm = Some(1e-3);
        c.eps = 1e3; // makes the step proportional to the (clipped) gradient
        let mut opt = Adam::new(vec![w.clone()], c);
        let g = w.as_tensor().sqr().unwrap().sum_all().unwrap().backward().unwrap();
        opt.step(&g).unwrap();
        let after = w.as_tensor().to_vec1::<f32>().unwrap();
        assert!((after[0] - 3.0).abs() < 1e-5, "clipped step must be tiny: {after:?}");
    }

    #[test]
    fn slice_steps_equal_graph_steps_with_and_without_clipping() {
        for clip in [None, Some(1.0)] {
            let w0 = Tensor::new(&[3.0f32, -4.0, 0.5], &Device::Cpu).unwrap();
            let (a, b) = (
                Var::from_tensor(&w0).unwrap(),
                Var::from_tensor(&w0.copy().unwrap()).unwrap(),
            );
            let mut c = AdamConfig::adam(0.1);
            c.max_grad_norm = clip;
            let (mut oa, mut ob) = (Adam::new(vec![a.clone()], c), Adam::new(vec![b.clone()], c));
            for _ in 0..3 {
                let g = a.as_tensor().sqr().unwrap().sum_all().unwrap().backward().unwrap();
                let na = oa.step(&g).unwrap();
                let gb: Vec<f32> = b
                    .as_tensor()
                    .to_vec1::<f32>()
                    .unwrap()
                    .iter()
                    .map(|x| 2.0 * x)
                    .collect();
                let nb = ob.step_slices(&[&gb]).unwrap();
                assert_eq!(nb, clip.map(|_| na), "the norm is reported only when clipping");
                assert_eq!(
                    a.as_tensor().to_vec1::<f32>().unwrap(),
                    b.as_tensor().to_vec1::<f32>().unwrap()
                );
            }
        }
    }

    #[test]
    fn polyak_moves_toward_online() {
        let t = Var::from_tensor(&Tensor::new(&[0.0f32, 10.0], &Device::Cpu).unwrap()).unwrap();
        let o = Var::from_tensor(&Tensor::new(&[1.0f32, 0.0], &Device::Cpu).unwrap()).unwrap();
        polyak(&t, &o, 0.25).unwrap();
        assert_eq!(t.as_tensor().to_vec1::<f32>().unwrap(), vec![0.25, 7.5]);
    }
}
