//! Multi-layer perceptrons on candle, shaped for the tiny networks of goal-
//! conditioned RL.
//!
//! Where the time goes, measured on this project's 2-core machine for a
//! 4-64-64-4 MLP on 1,000 inputs: `candle_nn::Linear` spends it on a
//! transposed weight view, a broadcast bias add and one allocation per op
//! (≈ 390 µs); the matrix products alone take ≈ 100 µs. So each layer here is
//! one candle custom op, [`LinearAct`]: weights stored transposed and
//! contiguous, the bias written into the output before a single gemm
//! accumulates onto it, and the activation applied in place, with a hand-
//! written backward pass (two gemms and one fused pass for the activation
//! derivative and the bias gradient). Autodiff, the gradient store and
//! everything around the layers stay candle.
//!
//! [`FastMlp`] is a plain-`f32` copy of the weights for inference outside the
//! autodiff graph: acting on one observation costs about a microsecond
//! instead of the dozen op dispatches of a candle forward pass, and batched
//! calls split rows across cores when the run has more than one compute
//! thread (see [`super::threads`]).

use super::simd::{product, widest, Epilogue};
use super::threads;
use candle_core::{bail, CpuStorage, CustomOp3, Device, Layout, Result, Shape, Storage, Tensor, Var};
use rand::Rng as _;
use rand_distr::{Distribution, StandardNormal};

use crate::rng::Rng;

/// Hidden-layer activation. Output layers are always linear.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Activation {
    /// No activation (output layers).
    Identity,
    Relu,
    Tanh,
}

impl Activation {
    pub fn from_name(name: &str) -> Option<Activation> {
        match name {
            "relu" => Some(Activation::Relu),
            "tanh" => Some(Activation::Tanh),
            _ => None,
        }
    }

    #[inline]
    fn apply(self, y: &mut [f32]) {
        match self {
            Activation::Identity => {}
            Activation::Relu => relu_in_place(y),
            Activation::Tanh => tanh_in_place(y),
        }
    }
}

widest! {
    /// `y ← max(y, 0)`.
    pub(crate) fn relu_in_place / relu_in_place_at(y: &mut [f32]) {
        y.iter_mut().for_each(|v| *v = v.max(0.0));
    }
}

widest! {
    /// `y += x · Wᵀ` for one input row `x` (`Wt` is `x.len() × y.len()`,
    /// row-major): a single input's layer, row by row of `Wt`.
    pub(crate) fn add_row_product / add_row_product_at(y: &mut [f32], x: &[f32], wt: &[f32]) {
        let o = y.len();
        for (xr, row) in x.iter().zip(wt.chunks_exact(o)) {
            for (yy, ww) in y.iter_mut().zip(row) {
                *yy += xr * ww;
            }
        }
    }
}

widest! {
    /// `y ← tanh(y)`, the hidden layers' activation.
    pub(crate) fn tanh_in_place / tanh_in_place_at(y: &mut [f32]) {
        y.iter_mut().for_each(|v| *v = tanh_fast(*v));
    }
}

widest! {
    /// `gz = g ⊙ (1 − y²)`: tanh's backward pass from its output.
    pub(crate) fn tanh_backward / tanh_backward_at(gz: &mut [f32], g: &[f32], y: &[f32]) {
        for ((z, &gv), &yv) in gz.iter_mut().zip(g).zip(y) {
            *z = gv * (1.0 - yv * yv);
        }
    }
}

widest! {
    /// `gz = g` where `y > 0`, else 0: ReLU's backward pass from its output.
    pub(crate) fn relu_backward / relu_backward_at(gz: &mut [f32], g: &[f32], y: &[f32]) {
        for ((z, &gv), &yv) in gz.iter_mut().zip(g).zip(y) {
            *z = if yv > 0.0 { gv } else { 0.0 };
        }
    }
}

widest! {
    /// `db = Σ_rows gz` for rows of `db.len()`, summed row by row from zero
    /// (a bias gradient).
    pub(crate) fn column_sums / column_sums_at(db: &mut [f32], gz: &[f32]) {
        db.fill(0.0);
        for row in gz.chunks_exact(db.len()) {
            for (d, &v) in db.iter_mut().zip(row) {
                *d += v;
            }
        }
    }
}

widest! {
    /// `t ← t + τ (o − t)`, Polyak averaging of plain-f32 weights.
    pub(crate) fn polyak_toward / polyak_toward_at(t: &mut [f32], o: &[f32], tau: f32) {
        for (t, o) in t.iter_mut().zip(o) {
            *t += tau * (o - *t);
        }
    }
}

/// How weights are initialised.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Init {
    /// PyTorch's `nn.Linear` default, which the RGL authors' DQN and SAC use:
    /// weights and biases uniform in ±1/√fan_in.
    Torch,
    /// Stable-Baselines3's actor-critic init: orthogonal weights with gain √2
    /// in hidden layers and `head_gain` in the output layer, zero biases.
    Orthogonal { head_gain: f64 },
}

/// Rational tanh approximation (Eigen's float kernel, |error| < 1e-6),
/// branch-free so that it vectorises; libm's `tanhf` is scalar.
#[inline(always)]
pub fn tanh_fast(x: f32) -> f32 {
    let x = x.clamp(-7.905_311, 7.905_311);
    let x2 = x * x;
    let mut p = -2.760_768_5e-16f32;
    p = p * x2 + 2.000_188e-13;
    p = p * x2 + -8.604_672e-11;
    p = p * x2 + 5.122_297e-8;
    p = p * x2 + 1.485_722_4e-5;
    p = p * x2 + 6.372_619_3e-4;
    p = p * x2 + 4.893_524_6e-3;
    p *= x;
    let mut q = 1.198_258_4e-6f32;
    q = q * x2 + 1.185_347_1e-4;
    q = q * x2 + 2.268_434_6e-3;
    q = q * x2 + 4.893_525e-3;
    p / q
}

fn contiguous<'a>(s: &'a CpuStorage, l: &Layout, what: &str) -> Result<&'a [f32]> {
    match l.contiguous_offsets() {
        Some((a, b)) => Ok(&s.as_slice::<f32>()?[a..b]),
        None => bail!("linear layer: {what} must be contiguous"),
    }
}

/// Run `f` on the contiguous `f32` data of a CPU tensor.
pub fn with_f32<R>(t: &Tensor, f: impl FnOnce(&[f32]) -> R) -> Result<R> {
    let t = if t.is_contiguous() { t.clone() } else { t.contiguous()? };
    let (s, l) = t.storage_and_layout();
    match &*s {
        Storage::Cpu(c) => Ok(f(contiguous(c, l, "tensor")?)),
        _ => bail!("reach runs networks on the CPU only"),
    }
}

/// `dst (m×n, row-major) (+)= a · b`, strides in elements.
///
/// # Safety
/// The pointers must address matrices of the given shapes and strides.
#[allow(clippy::too_many_arguments)]
unsafe fn matmul(
    m: usize,
    n: usize,
    k: usize,
    dst: *mut f32,
    accumulate: bool,
    a: *const f32,
    a_cs: isize,
    a_rs: isize,
    b: *const f32,
    b_cs: isize,
    b_rs: isize,
    parallel: gemm::Parallelism,
) {
    // SAFETY: forwarded from the caller.
    unsafe {
        gemm::gemm(
            m, n, k, dst, 1, n as isize, accumulate, a, a_cs, a_rs, b, b_cs, b_rs, 1.0, 1.0, false, false, false,
            parallel,
        )
    }
}

/// `y = act(x · Wt + b)` for `x (n, i)`, `Wt (i, o)`, `b (o)` into `y (n, o)`:
/// the bias written first, one gemm accumulating onto it, the activation in
/// place. The one forward kernel of [`LinearAct`] and [`Mlp::forward_taped`].
#[allow(clippy::too_many_arguments)]
fn linear_forward(x: &[f32], n: usize, i: usize, wt: &[f32], b: &[f32], o: usize, act: Activation, y: &mut [f32]) {
    assert!(x.len() >= n * i && wt.len() == i * o && b.len() == o && y.len() == n * o);
    let par = threads::gemm_parallelism();
    if small_kernels(par) && small_forward(x, n, i, wt, b, o, act, y) {
        return;
    }
    for row in y.chunks_exact_mut(o) {
        row.copy_from_slice(b);
    }
    // SAFETY: x is n×i, wt is i×o and y is n×o, all row-major and contiguous (asserted).
    unsafe {
        matmul(
            n,
            o,
            i,
            y.as_mut_ptr(),
            true,
            x.as_ptr(),
            1,
            i as isize,
            wt.as_ptr(),
            1,
            o as isize,
            par,
        )
    };
    act.apply(y);
}

/// [`linear_forward`] through `simd::product`, the bias and a ReLU fused
/// into its stores; `false` (nothing written) where that kernel does not
/// apply. The same bits as the gemm path: see `simd::product`.
#[allow(clippy::too_many_arguments)]
fn small_forward(
    x: &[f32],
    n: usize,
    i: usize,
    wt: &[f32],
    b: &[f32],
    o: usize,
    act: Activation,
    y: &mut [f32],
) -> bool {
    let epilogue = match act {
        Activation::Relu => Epilogue::BiasRelu(b),
        Activation::Identity | Activation::Tanh => Epilogue::Bias(b),
    };
    if !product(n, o, i, x, i, 1, wt, y, epilogue) {
        return false;
    }
    if act == Activation::Tanh {
        act.apply(y);
    }
    true
}

/// Whether a layer's products may go through `simd::product`: on one
/// thread (gemm splits larger ones across the compute threads).
fn small_kernels(par: gemm::Parallelism) -> bool {
    #[cfg(test)]
    if GEMM_ONLY.with(std::cell::Cell::get) {
        return false;
    }
    matches!(par, gemm::Parallelism::None)
}

#[cfg(test)]
thread_local! {
    /// Tests set this to run the layers through gemm alone, the reference.
    static GEMM_ONLY: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

thread_local! {
    /// `W` (`out × in`) transposed from a layer's `Wᵀ` for `simd::product`.
    static TRANSPOSED: std::cell::RefCell<Vec<f32>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Where [`linear_backward`] writes: `∂L/∂z` (scratch, `n × o`), `∂L/∂Wᵀ`
/// (`i × o`), `∂L/∂b` (`o`) and, when asked, `∂L/∂x` (`n × i`).
struct LayerGrads<'a> {
    gz: &'a mut [f32],
    /// `None` when only the input gradient is wanted.
    dwt: Option<&'a mut [f32]>,
    db: Option<&'a mut [f32]>,
    dx: Option<&'a mut [f32]>,
}

/// The backward pass of one layer, given its input `x`, weights `Wᵀ`, output
/// `y = act(z)` and `g = ∂L/∂y`: `gz = g ⊙ act'(y)`, `db = Σ_rows gz`,
/// `dWᵀ = xᵀ · gz`, `dx = gz · W`. The one backward kernel of [`LinearAct`]
/// and [`Mlp::backward_taped`], so both give the same bits.
#[allow(clippy::too_many_arguments)]
fn linear_backward(
    x: &[f32],
    n: usize,
    i: usize,
    wt: &[f32],
    o: usize,
    act: Activation,
    y: &[f32],
    g: &[f32],
    out: LayerGrads<'_>,
) {
    let LayerGrads { gz, dwt, db, dx } = out;
    assert!(x.len() >= n * i && wt.len() == i * o && y.len() >= n * o && g.len() >= n * o);
    assert!(gz.len() == n * o);
    let (y, g) = (&y[..n * o], &g[..n * o]);
    match act {
        Activation::Identity => gz.copy_from_slice(g),
        Activation::Relu => relu_backward(gz, g, y),
        Activation::Tanh => tanh_backward(gz, g, y),
    }
    let par = threads::gemm_parallelism();
    if let Some(db) = db {
        assert!(db.len() == o);
        column_sums(db, gz);
    }
    let small = small_kernels(par);
    if let Some(dwt) = dwt {
        assert!(dwt.len() == i * o);
        // dWt(r, c) = Σ_k x[k·i + r] · gz[k·o + c]
        if small && product(i, o, n, x, 1, i, gz, dwt, Epilogue::Store) {
            // done
        } else {
            // SAFETY: dWt (i×o) = xᵀ (i×n) · gz (n×o); xᵀ(r, k) = x[k·i + r]; shapes asserted.
            unsafe {
                matmul(
                    i,
                    o,
                    n,
                    dwt.as_mut_ptr(),
                    false,
                    x.as_ptr(),
                    i as isize,
                    1,
                    gz.as_ptr(),
                    1,
                    o as isize,
                    par,
                )
            };
        }
    }
    if let Some(dx) = dx {
        assert!(dx.len() >= n * i);
        // gemm sums products of at most 16 × 16 outputs whose operands are
        // both contiguous along the sum in another order (its horizontal
        // kernels), so those stay with gemm.
        if small && n * i > 256 && small_input_gradient(n, i, wt, o, gz, dx) {
            return;
        }
        // SAFETY: dx (n×i) = gz (n×o) · Wtᵀ (o×i); Wtᵀ(c, r) = wt[r·o + c]; shapes asserted.
        unsafe {
            matmul(
                n,
                i,
                o,
                dx.as_mut_ptr(),
                false,
                gz.as_ptr(),
                1,
                o as isize,
                wt.as_ptr(),
                o as isize,
                1,
                par,
            )
        };
    }
}

/// `dx (n × i) = gz (n × o) · W` through `simd::product`, `W` transposed
/// from `Wᵀ` into a per-thread buffer first; `false` (nothing written) where
/// that kernel does not apply.
fn small_input_gradient(n: usize, i: usize, wt: &[f32], o: usize, gz: &[f32], dx: &mut [f32]) -> bool {
    TRANSPOSED.with(|t| {
        let mut w = t.borrow_mut();
        w.resize(o * i, 0.0);
        for (r, row) in wt.chunks_exact(o).enumerate() {
            for (c, &v) in row.iter().enumerate() {
                w[c * i + r] = v;
            }
        }
        product(n, i, o, gz, o, 1, &w, &mut dx[..n * i], Epilogue::Store)
    })
}

/// The buffers of one batched pass through an [`Mlp`] outside candle's
/// autodiff graph: each layer's output, kept for [`Mlp::backward_taped`],
/// scratch for the backward pass, and the gradients it writes. Buffers are
/// sized on the first batch and reused, so a training step allocates
/// nothing.
#[derive(Default)]
pub struct Tape {
    rows: usize,
    outs: Vec<Vec<f32>>,
    gz: Vec<f32>,
    carry: [Vec<f32>; 2],
    /// `∂L/∂Wᵀ` and `∂L/∂b` per layer, interleaved like [`Mlp::vars`].
    pub grads: Vec<Vec<f32>>,
}

impl Tape {
    /// The last layer's output of the last [`Mlp::forward_taped`].
    pub fn output(&self) -> &[f32] {
        self.outs.last().map_or(&[], |o| &o[..])
    }

    /// The gradients as slices, in [`Mlp::vars`] order (for the optimiser).
    pub fn grad_slices(&self) -> Vec<&[f32]> {
        self.grads.iter().map(|g| &g[..]).collect()
    }
}

/// `y = act(x · Wt + b)` for `x (n, in)`, `Wt (in, out)`, `b (out)`, as one
/// candle op with its own backward pass.
pub struct LinearAct {
    pub act: Activation,
}

impl CustomOp3 for LinearAct {
    fn name(&self) -> &'static str {
        "reach-linear"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
        s3: &CpuStorage,
        l3: &Layout,
    ) -> Result<(CpuStorage, Shape)> {
        let (n, i) = l1.shape().dims2()?;
        let (i2, o) = l2.shape().dims2()?;
        if i != i2 || l3.shape().elem_count() != o {
            bail!("linear layer: input has {i} features, the weights expect {i2}");
        }
        let x = contiguous(s1, l1, "input")?;
        let wt = contiguous(s2, l2, "weights")?;
        let b = contiguous(s3, l3, "bias")?;
        let mut y = vec![0f32; n * o];
        linear_forward(x, n, i, wt, b, o, self.act, &mut y);
        Ok((CpuStorage::F32(y), Shape::from((n, o))))
    }

    fn bwd(
        &self,
        x: &Tensor,
        wt: &Tensor,
        _b: &Tensor,
        y: &Tensor,
        grad: &Tensor,
    ) -> Result<(Option<Tensor>, Option<Tensor>, Option<Tensor>)> {
        let (n, i) = x.dims2()?;
        let o = wt.dim(1)?;
        let mut gz = vec![0f32; n * o];
        let mut db = vec![0f32; o];
        let mut dwt = vec![0f32; i * o];
        let mut dx = x.track_op().then(|| vec![0f32; n * i]);
        with_f32(x, |xs| {
            with_f32(wt, |w| {
                with_f32(y, |ys| {
                    with_f32(grad, |g| {
                        let grads = LayerGrads {
                            gz: &mut gz,
                            dwt: Some(&mut dwt),
                            db: Some(&mut db),
                            dx: dx.as_deref_mut(),
                        };
                        linear_backward(xs, n, i, w, o, self.act, ys, g, grads)
                    })
                })
            })
        })????;
        let dx = dx.map(|dx| Tensor::from_vec(dx, (n, i), x.device())).transpose()?;
        let dev = x.device();
        Ok((
            dx,
            Some(Tensor::from_vec(dwt, (i, o), dev)?),
            Some(Tensor::from_vec(db, o, dev)?),
        ))
    }
}

/// An MLP whose layers are [`LinearAct`] ops on candle `Var`s.
pub struct Mlp {
    /// Per layer, the transposed weights `(in, out)`.
    pub wt: Vec<Var>,
    pub b: Vec<Var>,
    pub act: Activation,
    pub sizes: Vec<usize>,
}

impl Mlp {
    /// `sizes` = input, hidden…, output.
    pub fn new(sizes: &[usize], act: Activation, init: Init, rng: &mut Rng) -> Result<Mlp> {
        if sizes.len() < 2 || sizes.contains(&0) {
            bail!("an MLP needs an input and an output size, all positive (got {sizes:?})");
        }
        let mut wt = Vec::new();
        let mut b = Vec::new();
        let layers = sizes.len() - 1;
        for k in 0..layers {
            let (i, o) = (sizes[k], sizes[k + 1]);
            let (w, bias) = match init {
                Init::Torch => {
                    let bound = 1.0 / (i as f64).sqrt();
                    let w: Vec<f32> = (0..i * o).map(|_| rng.random_range(-bound..bound) as f32).collect();
                    let bias: Vec<f32> = (0..o).map(|_| rng.random_range(-bound..bound) as f32).collect();
                    (w, bias)
                }
                Init::Orthogonal { head_gain } => {
                    let gain = if k + 1 == layers { head_gain } else { 2f64.sqrt() };
                    (orthogonal(i, o, gain, rng), vec![0.0; o])
                }
            };
            wt.push(Var::from_tensor(&Tensor::from_vec(w, (i, o), &Device::Cpu)?)?);
            b.push(Var::from_tensor(&Tensor::from_vec(bias, o, &Device::Cpu)?)?);
        }
        Ok(Mlp {
            wt,
            b,
            act,
            sizes: sizes.to_vec(),
        })
    }

    pub fn input_dim(&self) -> usize {
        self.sizes[0]
    }

    pub fn output_dim(&self) -> usize {
        self.sizes[self.sizes.len() - 1]
    }

    /// A copy with its own storage (target networks).
    pub fn duplicate(&self) -> Result<Mlp> {
        let copy = |v: &Var| Var::from_tensor(&v.as_tensor().copy()?);
        Ok(Mlp {
            wt: self.wt.iter().map(copy).collect::<Result<_>>()?,
            b: self.b.iter().map(copy).collect::<Result<_>>()?,
            act: self.act,
            sizes: self.sizes.clone(),
        })
    }

    /// Weights and biases interleaved, layer by layer.
    pub fn vars(&self) -> Vec<Var> {
        self.wt
            .iter()
            .zip(&self.b)
            .flat_map(|(w, b)| [w.clone(), b.clone()])
            .collect()
    }

    /// Forward pass through the autodiff graph; `x` is `(n, input)`.
    pub fn forward(&self, x: &Tensor) -> Result<Tensor> {
        let layers = self.wt.len();
        let mut h = if x.is_contiguous() { x.clone() } else { x.contiguous()? };
        for k in 0..layers {
            let act = if k + 1 < layers { self.act } else { Activation::Identity };
            h = h.apply_op3(self.wt[k].as_tensor(), self.b[k].as_tensor(), LinearAct { act })?;
        }
        Ok(h)
    }

    /// Forward pass of `rows` inputs (row-major `x`) outside the autodiff
    /// graph, every layer's output kept in `tape`; returns the output.
    /// Bit for bit what [`Mlp::forward`] computes.
    pub fn forward_taped<'t>(&self, x: &[f32], rows: usize, tape: &'t mut Tape) -> Result<&'t [f32]> {
        let layers = self.wt.len();
        if x.len() != rows * self.input_dim() {
            bail!(
                "forward: {} values are not {rows} rows of {}",
                x.len(),
                self.input_dim()
            );
        }
        if tape.outs.len() != layers || tape.rows != rows {
            tape.rows = rows;
            tape.outs = self.sizes[1..].iter().map(|&o| vec![0f32; rows * o]).collect();
        }
        for k in 0..layers {
            let act = if k + 1 < layers { self.act } else { Activation::Identity };
            let (i, o) = (self.sizes[k], self.sizes[k + 1]);
            let (before, after) = tape.outs.split_at_mut(k);
            let input = if k == 0 { x } else { &before[k - 1][..] };
            let y = &mut after[0][..];
            with_f32(self.wt[k].as_tensor(), |wt| {
                with_f32(self.b[k].as_tensor(), |b| {
                    linear_forward(input, rows, i, wt, b, o, act, y)
                })
            })??;
        }
        Ok(tape.output())
    }

    /// Backward pass of the last [`Mlp::forward_taped`] on the same `x`,
    /// given `dout = ∂L/∂output` (`rows × output`): writes every layer's
    /// gradients into `tape.grads` and, when `dx` is given, `∂L/∂x` into it.
    /// Bit for bit the gradients candle's backward pass gives through
    /// [`Mlp::forward`].
    pub fn backward_taped(&self, x: &[f32], tape: &mut Tape, dout: &[f32], dx: Option<&mut [f32]>) -> Result<()> {
        self.backward_tape(x, tape, dout, dx, true)
    }

    /// [`Mlp::backward_taped`] for `∂L/∂x` alone (a critic differentiated
    /// for its actor): the weight gradients are neither computed nor written.
    pub fn input_gradient_taped(&self, x: &[f32], tape: &mut Tape, dout: &[f32], dx: &mut [f32]) -> Result<()> {
        self.backward_tape(x, tape, dout, Some(dx), false)
    }

    fn backward_tape(
        &self,
        x: &[f32],
        tape: &mut Tape,
        dout: &[f32],
        dx: Option<&mut [f32]>,
        weights: bool,
    ) -> Result<()> {
        let layers = self.wt.len();
        let rows = tape.rows;
        if tape.outs.len() != layers || x.len() != rows * self.input_dim() || dout.len() != rows * self.output_dim() {
            bail!("backward: the tape does not hold a forward pass of this input");
        }
        if tape.grads.len() != 2 * layers {
            tape.grads = (0..layers)
                .flat_map(|k| {
                    [
                        vec![0f32; self.sizes[k] * self.sizes[k + 1]],
                        vec![0f32; self.sizes[k + 1]],
                    ]
                })
                .collect();
        }
        let widest = self.sizes.iter().copied().max().unwrap_or(1);
        if tape.gz.len() < rows * widest {
            tape.gz.resize(rows * widest, 0.0);
            for c in &mut tape.carry {
                c.resize(rows * widest, 0.0);
            }
        }
        let Tape {
            outs, gz, carry, grads, ..
        } = tape;
        let [carry_a, carry_b] = carry;
        let mut dx = dx;
        // `g` is ∂L/∂(layer k's output): dout for the last layer, then carried.
        let mut g_in_a = false;
        for k in (0..layers).rev() {
            let act = if k + 1 < layers { self.act } else { Activation::Identity };
            let (i, o) = (self.sizes[k], self.sizes[k + 1]);
            let input = if k == 0 { x } else { &outs[k - 1][..] };
            let (g, next): (&[f32], &mut [f32]) = if k + 1 == layers {
                (dout, &mut carry_a[..])
            } else if g_in_a {
                (&carry_a[..], &mut carry_b[..])
            } else {
                (&carry_b[..], &mut carry_a[..])
            };
            let into = if k == 0 {
                dx.as_deref_mut()
            } else {
                Some(&mut next[..rows * i])
            };
            let (dw, db) = grads[2 * k..2 * k + 2].split_at_mut(1);
            let out = LayerGrads {
                gz: &mut gz[..rows * o],
                dwt: weights.then_some(&mut dw[0][..]),
                db: weights.then_some(&mut db[0][..]),
                dx: into,
            };
            with_f32(self.wt[k].as_tensor(), |wt| {
                linear_backward(input, rows, i, wt, o, act, &outs[k], g, out)
            })?;
            g_in_a = if k + 1 == layers { true } else { !g_in_a };
        }
        Ok(())
    }

    /// `self ← self + τ (other − self)`, in place.
    pub fn polyak_from(&self, other: &Mlp, tau: f32) -> Result<()> {
        for (t, o) in self.vars().iter().zip(other.vars()) {
            super::optim::polyak(t, &o, tau)?;
        }
        Ok(())
    }

    /// `self ← other`, in place.
    pub fn copy_from(&self, other: &Mlp) -> Result<()> {
        self.polyak_from(other, 1.0)
    }

    /// A plain-f32 inference copy.
    pub fn to_fast(&self) -> Result<FastMlp> {
        let mut layers = Vec::new();
        for (w, b) in self.wt.iter().zip(&self.b) {
            let (i, o) = w.as_tensor().dims2()?;
            layers.push(FastLayer {
                i,
                o,
                wt: with_f32(w.as_tensor(), |s| s.to_vec())?,
                b: with_f32(b.as_tensor(), |s| s.to_vec())?,
            });
        }
        let widest = self.sizes.iter().copied().max().unwrap_or(1);
        Ok(FastMlp {
            layers,
            act: self.act,
            widest,
        })
    }

    /// Copy the current weights into an inference copy of the same shape.
    pub fn refresh(&self, fast: &mut FastMlp) -> Result<()> {
        for (k, l) in fast.layers.iter_mut().enumerate() {
            with_f32(self.wt[k].as_tensor(), |s| l.wt.copy_from_slice(s))?;
            with_f32(self.b[k].as_tensor(), |s| l.b.copy_from_slice(s))?;
        }
        Ok(())
    }
}

/// A random `(rows, cols)` matrix with orthonormal rows or columns, times
/// `gain` (Saxe et al.; what `torch.nn.init.orthogonal_` computes).
fn orthogonal(rows: usize, cols: usize, gain: f64, rng: &mut Rng) -> Vec<f32> {
    let (tall_r, tall_c) = (rows.max(cols), rows.min(cols));
    let a = nalgebra::DMatrix::<f64>::from_fn(tall_r, tall_c, |_, _| StandardNormal.sample(rng));
    let qr = a.qr();
    let (mut q, r) = (qr.q(), qr.r());
    // sign correction makes the distribution uniform over orthogonal matrices
    for j in 0..tall_c {
        if r[(j, j)] < 0.0 {
            q.column_mut(j).neg_mut();
        }
    }
    let mut out = vec![0f32; rows * cols];
    for r_ in 0..rows {
        for c in 0..cols {
            let v = if rows >= cols { q[(r_, c)] } else { q[(c, r_)] };
            out[r_ * cols + c] = (gain * v) as f32;
        }
    }
    out
}

/// One layer of a [`FastMlp`].
#[derive(Clone, Debug)]
pub struct FastLayer {
    pub i: usize,
    pub o: usize,
    /// `Wᵀ`, `(in, out)` row-major.
    pub wt: Vec<f32>,
    pub b: Vec<f32>,
}

/// Plain-f32 inference copy of an [`Mlp`].
#[derive(Clone, Debug)]
pub struct FastMlp {
    pub layers: Vec<FastLayer>,
    pub act: Activation,
    widest: usize,
}

thread_local! {
    static SCRATCH: std::cell::RefCell<(Vec<f32>, Vec<f32>)> = const { std::cell::RefCell::new((Vec::new(), Vec::new())) };
}

/// Rows per thread below which splitting a batch costs more than it saves.
const MIN_ROWS_PER_THREAD: usize = 64;

impl FastMlp {
    pub fn input_dim(&self) -> usize {
        self.layers[0].i
    }

    pub fn output_dim(&self) -> usize {
        self.layers[self.layers.len() - 1].o
    }

    /// `self ← self + τ (net − self)`, in place (plain-f32 target networks).
    pub fn polyak_from(&mut self, net: &Mlp, tau: f32) -> Result<()> {
        for (k, l) in self.layers.iter_mut().enumerate() {
            with_f32(net.wt[k].as_tensor(), |s| polyak_toward(&mut l.wt, s, tau))?;
            with_f32(net.b[k].as_tensor(), |s| polyak_toward(&mut l.b, s, tau))?;
        }
        Ok(())
    }

    /// The weights as tensors, interleaved like [`Mlp::vars`].
    pub fn tensors(&self) -> Result<Vec<Tensor>> {
        let mut out = Vec::new();
        for l in &self.layers {
            out.push(Tensor::from_slice(&l.wt, (l.i, l.o), &Device::Cpu)?);
            out.push(Tensor::from_slice(&l.b, l.o, &Device::Cpu)?);
        }
        Ok(out)
    }

    /// Replace the weights from tensors in the order of [`FastMlp::tensors`].
    pub fn load_tensors(&mut self, tensors: &[Tensor]) -> Result<()> {
        if tensors.len() != 2 * self.layers.len() {
            bail!("expected {} tensors, found {}", 2 * self.layers.len(), tensors.len());
        }
        for (k, l) in self.layers.iter_mut().enumerate() {
            let (w, b) = (&tensors[2 * k], &tensors[2 * k + 1]);
            if w.dims() != [l.i, l.o] || b.dims() != [l.o] {
                bail!(
                    "layer {k}: shape {:?}/{:?}, expected [{}, {}]/[{}]",
                    w.dims(),
                    b.dims(),
                    l.i,
                    l.o,
                    l.o
                );
            }
            l.wt = w.to_dtype(candle_core::DType::F32)?.flatten_all()?.to_vec1()?;
            l.b = b.to_dtype(candle_core::DType::F32)?.to_vec1()?;
        }
        Ok(())
    }

    /// One input: axpy over `Wᵀ` rows, which vectorises across outputs.
    pub fn forward1(&self, x: &[f32], out: &mut [f32]) {
        let n = self.layers.len();
        SCRATCH.with(|s| {
            let (a, b) = &mut *s.borrow_mut();
            // grow only: batched calls share these buffers
            if a.len() < self.widest {
                a.resize(self.widest, 0.0);
                b.resize(self.widest, 0.0);
            }
            a[..x.len()].copy_from_slice(x);
            for (li, l) in self.layers.iter().enumerate() {
                let y = &mut b[..l.o];
                y.copy_from_slice(&l.b);
                add_row_product(y, &a[..l.i], &l.wt);
                if li + 1 < n {
                    self.act.apply(y);
                }
                std::mem::swap(a, b);
            }
            out.copy_from_slice(&a[..self.output_dim()]);
        })
    }

    /// `n` inputs (row-major) on the calling thread.
    fn forward_rows(&self, x: &[f32], n: usize, out: &mut [f32]) {
        let layers = self.layers.len();
        SCRATCH.with(|s| {
            let (a, b) = &mut *s.borrow_mut();
            let need = n * self.widest;
            if a.len() < need {
                a.resize(need, 0.0);
                b.resize(need, 0.0);
            }
            let mut src: *const f32 = x.as_ptr();
            let mut into_a = true;
            for (li, l) in self.layers.iter().enumerate() {
                let last = li + 1 == layers;
                let dst: &mut [f32] = if last {
                    &mut out[..n * l.o]
                } else if into_a {
                    &mut a[..n * l.o]
                } else {
                    &mut b[..n * l.o]
                };
                let act = if last { Activation::Identity } else { self.act };
                // SAFETY: src is n×i, x or the other scratch buffer, so disjoint from dst.
                let input = unsafe { std::slice::from_raw_parts(src, n * l.i) };
                if !(small_kernels(gemm::Parallelism::None) && small_forward(input, n, l.i, &l.wt, &l.b, l.o, act, dst))
                {
                    for row in dst.chunks_exact_mut(l.o) {
                        row.copy_from_slice(&l.b);
                    }
                    // SAFETY: src is n×i, wt is i×o, dst is n×o.
                    unsafe {
                        matmul(
                            n,
                            l.o,
                            l.i,
                            dst.as_mut_ptr(),
                            true,
                            src,
                            1,
                            l.i as isize,
                            l.wt.as_ptr(),
                            1,
                            l.o as isize,
                            gemm::Parallelism::None,
                        )
                    };
                    act.apply(dst);
                }
                src = dst.as_ptr();
                into_a = !into_a;
            }
        })
    }

    /// `n` inputs, row-major in `x`; outputs row-major in `out`. Rows are
    /// split across the run's compute threads when there are enough.
    ///
    /// # Panics
    /// If `x` or `out` is shorter than `n` rows (a caller bug).
    pub fn forward_batch(&self, x: &[f32], n: usize, out: &mut [f32]) {
        let (ii, oo) = (self.input_dim(), self.output_dim());
        assert!(x.len() >= n * ii && out.len() >= n * oo, "forward_batch: short buffers");
        let t = threads::compute_threads();
        if t <= 1 || n < 2 * MIN_ROWS_PER_THREAD {
            self.forward_rows(x, n, out);
            return;
        }
        let pool = candle_core::utils::barrier_pool();
        let parts = (pool.n_workers() + 1).min(t).min(n / MIN_ROWS_PER_THREAD).max(1);
        let out_addr = out.as_mut_ptr() as usize;
        pool.execute(|tid| {
            if tid >= parts {
                return;
            }
            let (r0, r1) = (tid * n / parts, (tid + 1) * n / parts);
            // SAFETY: each task writes only its own disjoint row range of `out`,
            // and `execute` returns only after every task has finished.
            let o = unsafe { std::slice::from_raw_parts_mut((out_addr as *mut f32).add(r0 * oo), (r1 - r0) * oo) };
            self.forward_rows(&x[r0 * ii..r1 * ii], r1 - r0, o);
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn rng() -> Rng {
        Rng::seed_from_u64(3)
    }

    #[test]
    fn fused_layers_match_plain_candle_ops_forward_and_backward() {
        let mut r = rng();
        let net = Mlp::new(&[3, 5, 4, 2], Activation::Tanh, Init::Torch, &mut r).unwrap();
        let xs: Vec<f32> = (0..7 * 3).map(|k| (k as f32 * 0.37).sin()).collect();
        let x = Tensor::from_vec(xs, (7, 3), &Device::Cpu).unwrap();
        let y = net.forward(&x).unwrap();
        // the same network with candle's own ops
        let mut h = x.clone();
        for k in 0..3 {
            h = h
                .matmul(net.wt[k].as_tensor())
                .unwrap()
                .broadcast_add(net.b[k].as_tensor())
                .unwrap();
            if k < 2 {
                h = h.tanh().unwrap();
            }
        }
        let d = (&y - &h)
            .unwrap()
            .abs()
            .unwrap()
            .max_all()
            .unwrap()
            .to_scalar::<f32>()
            .unwrap();
        assert!(d < 1e-5, "forward differs by {d}");
        let g1 = y.sqr().unwrap().sum_all().unwrap().backward().unwrap();
        let g2 = h.sqr().unwrap().sum_all().unwrap().backward().unwrap();
        for v in net.vars() {
            let a = g1.get(v.as_tensor()).unwrap();
            let b = g2.get(v.as_tensor()).unwrap();
            let d = (a - b)
                .unwrap()
                .abs()
                .unwrap()
                .max_all()
                .unwrap()
                .to_scalar::<f32>()
                .unwrap();
            assert!(d < 1e-4, "gradient differs by {d}");
        }
    }

    /// Forward and backward passes of a taped network, every output and
    /// gradient as bits, with `simd::product` allowed or gemm alone.
    fn taped_bits(sizes: &[usize], act: Activation, rows: usize, gemm_only: bool) -> Vec<Vec<u32>> {
        GEMM_ONLY.with(|g| g.set(gemm_only));
        let net = Mlp::new(sizes, act, Init::Torch, &mut rng()).unwrap();
        let fast = net.to_fast().unwrap();
        let input = sizes[0];
        let out = sizes[sizes.len() - 1];
        let x: Vec<f32> = (0..rows * input).map(|k| (k as f32 * 0.37).sin() * 3.0).collect();
        let dout: Vec<f32> = (0..rows * out).map(|k| (k as f32 * 0.91).cos()).collect();
        let mut tape = Tape::default();
        let y = net.forward_taped(&x, rows, &mut tape).unwrap().to_vec();
        let mut dx = vec![0f32; rows * input];
        net.backward_taped(&x, &mut tape, &dout, Some(&mut dx)).unwrap();
        let mut fy = vec![0f32; rows * out];
        fast.forward_batch(&x, rows, &mut fy);
        GEMM_ONLY.with(|g| g.set(false));
        let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<u32>>();
        let mut all = vec![bits(&y), bits(&dx), bits(&fy)];
        all.extend(tape.grads.iter().map(|g| bits(g)));
        all.extend(tape.outs.iter().map(|o| bits(o)));
        all
    }

    #[test]
    fn small_kernels_give_gemms_bits() {
        // DQN's network at its batch, SAC's critic head (one output: gemm's
        // vector paths), a tanh network, and a batch too small for them
        for (sizes, act, rows) in [
            (&[4, 64, 64, 4][..], Activation::Relu, 100),
            (&[6, 64, 64, 1][..], Activation::Relu, 100),
            (&[5, 33, 17, 3][..], Activation::Tanh, 37),
            (&[4, 64, 4][..], Activation::Relu, 2),
        ] {
            let reference = taped_bits(sizes, act, rows, true);
            assert_eq!(
                taped_bits(sizes, act, rows, false),
                reference,
                "{sizes:?} {act:?} {rows}"
            );
            assert!(reference[1].iter().any(|&b| b != 0), "the input gradient is computed");
        }
    }

    #[test]
    fn input_gradients_flow_through_fused_layers() {
        let mut r = rng();
        let net = Mlp::new(&[2, 4, 1], Activation::Relu, Init::Torch, &mut r).unwrap();
        let x = Var::from_tensor(&Tensor::new(&[[0.3f32, -0.2]], &Device::Cpu).unwrap()).unwrap();
        let y = net.forward(x.as_tensor()).unwrap().sum_all().unwrap();
        let g = y.backward().unwrap();
        let gx = g.get(x.as_tensor()).unwrap().to_vec2::<f32>().unwrap();
        // finite differences
        let f = |a: f32, b: f32| {
            let t = Tensor::new(&[[a, b]], &Device::Cpu).unwrap();
            net.forward(&t).unwrap().sum_all().unwrap().to_scalar::<f32>().unwrap()
        };
        let e = 1e-3;
        let fd0 = (f(0.3 + e, -0.2) - f(0.3 - e, -0.2)) / (2.0 * e);
        let fd1 = (f(0.3, -0.2 + e) - f(0.3, -0.2 - e)) / (2.0 * e);
        assert!(
            (gx[0][0] - fd0).abs() < 1e-2 && (gx[0][1] - fd1).abs() < 1e-2,
            "{gx:?} vs {fd0} {fd1}"
        );
    }

    #[test]
    fn fast_copy_matches_the_graph_forward() {
        let mut r = rng();
        let net = Mlp::new(
            &[4, 64, 64, 4],
            Activation::Relu,
            Init::Orthogonal { head_gain: 1.0 },
            &mut r,
        )
        .unwrap();
        let fast = net.to_fast().unwrap();
        let n = 300;
        let xs: Vec<f32> = (0..n * 4).map(|k| (k as f32 * 0.11).cos()).collect();
        let y = net
            .forward(&Tensor::from_vec(xs.clone(), (n, 4), &Device::Cpu).unwrap())
            .unwrap()
            .flatten_all()
            .unwrap()
            .to_vec1::<f32>()
            .unwrap();
        let mut out = vec![0f32; n * 4];
        fast.forward_batch(&xs, n, &mut out);
        let mut one = [0f32; 4];
        for k in 0..n {
            fast.forward1(&xs[k * 4..k * 4 + 4], &mut one);
            for j in 0..4 {
                assert!((one[j] - y[k * 4 + j]).abs() < 1e-4);
                assert!((out[k * 4 + j] - y[k * 4 + j]).abs() < 1e-4);
            }
        }
    }

    #[test]
    fn orthogonal_init_is_orthogonal_with_gain() {
        let mut r = rng();
        let w = orthogonal(8, 3, 2.0, &mut r);
        // columns orthogonal, norm = gain
        for a in 0..3 {
            for b in 0..3 {
                let dot: f32 = (0..8).map(|k| w[k * 3 + a] * w[k * 3 + b]).sum();
                let want = if a == b { 4.0 } else { 0.0 };
                assert!((dot - want).abs() < 1e-4, "{a},{b}: {dot}");
            }
        }
    }

    #[test]
    fn tanh_approximation_is_close() {
        for k in -1000..1000 {
            let x = k as f32 * 0.01;
            assert!((tanh_fast(x) - x.tanh()).abs() < 2e-6, "{x}");
        }
    }
}
