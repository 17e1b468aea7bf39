//! The formula evaluator: a postfix program over an `f64` stack with the top
//! kept in a register, plus the arithmetic every op and the constant folder
//! share, so folded and evaluated formulas agree to the bit.
//!
//! Ops with a `K` carry a constant operand (`x + 2` is one `AddK(2)`), so the
//! common "signal op constant" shapes cost one dispatch. Jumps are relative
//! to the start of the formula's range. The compiler guarantees that every
//! index is in range and that the stack is deep enough; nothing here checks
//! user data.

/// A unary operation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Un {
    Neg,
    Not,
    Abs,
    Frac,
    Sqrt,
    Exp,
}

/// A binary operation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Bin {
    Add,
    Sub,
    Mul,
    Div,
    Rem,
    Min,
    Max,
    Atan2,
    Round,
    Pow,
    Eq,
    Ne,
    Lt,
    Le,
    Gt,
    Ge,
    And,
    Or,
}

#[inline(always)]
fn truth(b: bool) -> f64 {
    if b {
        1.0
    } else {
        0.0
    }
}

#[inline(always)]
fn holds(x: f64) -> bool {
    x != 0.0
}

#[inline(always)]
fn frac(x: f64) -> f64 {
    x - x.floor()
}

/// The most digits `round(x, digits)` takes: 10^15 and twice it are exact,
/// and so is every step below.
pub(super) const MAX_ROUND_DIGITS: f64 = 15.0;

/// Python's `round(x, digits)` for a whole `digits` in 0..=15: the double
/// nearest the decimal of `digits` places nearest `x`'s exact value, ties to
/// even. `x` is placed between two multiples of 10^-digits exactly by fused
/// multiply-adds (10^digits is exact, so the sign of `p·x − k` is exact);
/// anything else for `digits` gives NaN, as does a NaN `x`; ±inf stays.
/// Allocates nothing.
pub(super) fn round_to(x: f64, digits: f64) -> f64 {
    if !(digits.fract() == 0.0 && (0.0..=MAX_ROUND_DIGITS).contains(&digits)) {
        return f64::NAN;
    }
    if !x.is_finite() {
        return x;
    }
    let p = 10f64.powi(digits as i32);
    let y = x * p;
    if y.abs() >= 4_503_599_627_370_496.0 {
        // 2^52: already a whole number of 10^-digits
        return x;
    }
    // lo·10^-digits <= x < (lo + 1)·10^-digits, exactly
    let mut lo = y.floor();
    if p.mul_add(x, -lo) < 0.0 {
        lo -= 1.0;
    } else if p.mul_add(x, -(lo + 1.0)) >= 0.0 {
        lo += 1.0;
    }
    let above_mid = (2.0 * p).mul_add(x, -(2.0 * lo + 1.0));
    let q = if above_mid < 0.0 {
        lo
    } else if above_mid > 0.0 {
        lo + 1.0
    } else if lo % 2.0 == 0.0 {
        lo
    } else {
        lo + 1.0
    };
    q / p
}

#[inline(always)]
fn rem(a: f64, b: f64) -> f64 {
    a.rem_euclid(b)
}

#[inline(always)]
fn min(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.min(b)
    }
}

#[inline(always)]
fn max(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// `lo` below `lo`, `hi` above `hi`, else `x` (NaN stays NaN; never panics,
/// unlike `f64::clamp`).
#[inline(always)]
pub(super) fn clip(x: f64, lo: f64, hi: f64) -> f64 {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

impl Un {
    #[inline(always)]
    pub(super) fn apply(self, x: f64) -> f64 {
        match self {
            Un::Neg => -x,
            Un::Not => truth(!holds(x)),
            Un::Abs => x.abs(),
            Un::Frac => frac(x),
            Un::Sqrt => x.sqrt(),
            Un::Exp => x.exp(),
        }
    }

    pub(super) fn op(self) -> Op {
        match self {
            Un::Neg => Op::Neg,
            Un::Not => Op::Not,
            Un::Abs => Op::Abs,
            Un::Frac => Op::Frac,
            Un::Sqrt => Op::Sqrt,
            Un::Exp => Op::Exp,
        }
    }
}

impl Bin {
    #[inline(always)]
    pub(super) fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            Bin::Add => a + b,
            Bin::Sub => a - b,
            Bin::Mul => a * b,
            Bin::Div => a / b,
            Bin::Rem => rem(a, b),
            Bin::Min => min(a, b),
            Bin::Max => max(a, b),
            Bin::Atan2 => a.atan2(b),
            Bin::Round => round_to(a, b),
            Bin::Pow => a.powf(b),
            Bin::Eq => truth(a == b),
            Bin::Ne => truth(a != b),
            Bin::Lt => truth(a < b),
            Bin::Le => truth(a <= b),
            Bin::Gt => truth(a > b),
            Bin::Ge => truth(a >= b),
            Bin::And => truth(holds(a) && holds(b)),
            Bin::Or => truth(holds(a) || holds(b)),
        }
    }

    /// The op for two operands on the stack.
    pub(super) fn op(self) -> Op {
        match self {
            Bin::Add => Op::Add,
            Bin::Sub => Op::Sub,
            Bin::Mul => Op::Mul,
            Bin::Div => Op::Div,
            Bin::Rem => Op::Rem,
            Bin::Min => Op::Min,
            Bin::Max => Op::Max,
            Bin::Atan2 => Op::Atan2,
            Bin::Round => Op::Round,
            Bin::Pow => Op::Pow,
            Bin::Eq => Op::Eq,
            Bin::Ne => Op::Ne,
            Bin::Lt => Op::Lt,
            Bin::Le => Op::Le,
            Bin::Gt => Op::Gt,
            Bin::Ge => Op::Ge,
            Bin::And => Op::And,
            Bin::Or => Op::Or,
        }
    }

    /// The op computing `x self k` from `x` on the stack, if there is one.
    pub(super) fn with_right(self, k: f64) -> Option<Op> {
        Some(match self {
            Bin::Add => Op::AddK(k),
            Bin::Sub => Op::SubK(k),
            Bin::Mul => Op::MulK(k),
            Bin::Div => Op::DivK(k),
            Bin::Rem => Op::RemK(k),
            Bin::Eq => Op::EqK(k),
            Bin::Ne => Op::NeK(k),
            Bin::Lt => Op::LtK(k),
            Bin::Le => Op::LeK(k),
            Bin::Gt => Op::GtK(k),
            Bin::Ge => Op::GeK(k),
            Bin::Min | Bin::Max | Bin::Atan2 | Bin::Round | Bin::Pow | Bin::And | Bin::Or => return None,
        })
    }

    /// The op computing `k self x` from `x` on the stack, if there is one.
    /// IEEE `+`, `*`, `==` and `!=` are commutative and a flipped comparison
    /// is the same comparison, NaN included, so these are exact.
    pub(super) fn with_left(self, k: f64) -> Option<Op> {
        Some(match self {
            Bin::Add => Op::AddK(k),
            Bin::Mul => Op::MulK(k),
            Bin::Sub => Op::KSub(k),
            Bin::Div => Op::KDiv(k),
            Bin::Eq => Op::EqK(k),
            Bin::Ne => Op::NeK(k),
            Bin::Lt => Op::GtK(k),
            Bin::Le => Op::GeK(k),
            Bin::Gt => Op::LtK(k),
            Bin::Ge => Op::LeK(k),
            Bin::Rem | Bin::Min | Bin::Max | Bin::Atan2 | Bin::Round | Bin::Pow | Bin::And | Bin::Or => return None,
        })
    }
}

/// One instruction. `Signal`, `Prev` and `Delta` index the step's signal
/// values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Op {
    Const(f64),
    Signal(usize),
    Prev(usize),
    Delta(usize),
    Neg,
    Not,
    Abs,
    Frac,
    Sqrt,
    Exp,
    Add,
    Sub,
    Mul,
    Div,
    Rem,
    Min,
    Max,
    Atan2,
    Round,
    Pow,
    Eq,
    Ne,
    Lt,
    Le,
    Gt,
    Ge,
    And,
    Or,
    AddK(f64),
    SubK(f64),
    MulK(f64),
    DivK(f64),
    RemK(f64),
    /// `k - x`.
    KSub(f64),
    /// `k / x`.
    KDiv(f64),
    EqK(f64),
    NeK(f64),
    LtK(f64),
    LeK(f64),
    GtK(f64),
    GeK(f64),
    /// `clip(x, lo, hi)` with all three on the stack.
    Clip,
    /// Pop a condition; if false, continue at this offset.
    JumpUnless(usize),
    /// Continue at this offset.
    Jump(usize),
}

/// A compiled formula: a constant, or a range of the program's ops whose
/// stack needs are covered by the program's stack.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Code {
    Const(f64),
    Ops { start: usize, len: usize },
}

impl Code {
    #[inline(always)]
    pub(super) fn eval(self, ops: &[Op], stack: &mut [f64], now: &[f64], prev: &[f64]) -> f64 {
        match self {
            Code::Const(k) => k,
            Code::Ops { start, len } => run(&ops[start..start + len], stack, now, prev),
        }
    }
}

/// Run one formula. The top of the stack lives in `top`; `stack[..sp]`
/// holds the values below it (the first slot a placeholder), so a push
/// stores `top` and a binary op reads one slot.
#[inline(never)]
fn run(code: &[Op], stack: &mut [f64], now: &[f64], prev: &[f64]) -> f64 {
    let mut top = 0.0;
    let mut sp = 0usize;
    let mut pc = 0usize;
    macro_rules! push {
        ($value:expr) => {{
            let value = $value;
            stack[sp] = top;
            sp += 1;
            top = value;
        }};
    }
    macro_rules! pop {
        () => {{
            sp -= 1;
            stack[sp]
        }};
    }
    while let Some(&op) = code.get(pc) {
        pc += 1;
        match op {
            Op::Const(k) => push!(k),
            Op::Signal(i) => push!(now[i]),
            Op::Prev(i) => push!(prev[i]),
            Op::Delta(i) => push!(prev[i] - now[i]),
            Op::Neg => top = Un::Neg.apply(top),
            Op::Not => top = Un::Not.apply(top),
            Op::Abs => top = Un::Abs.apply(top),
            Op::Frac => top = Un::Frac.apply(top),
            Op::Sqrt => top = Un::Sqrt.apply(top),
            Op::Exp => top = Un::Exp.apply(top),
            Op::Add => top = Bin::Add.apply(pop!(), top),
            Op::Sub => top = Bin::Sub.apply(pop!(), top),
            Op::Mul => top = Bin::Mul.apply(pop!(), top),
            Op::Div => top = Bin::Div.apply(pop!(), top),
            Op::Rem => top = Bin::Rem.apply(pop!(), top),
            Op::Min => top = Bin::Min.apply(pop!(), top),
            Op::Max => top = Bin::Max.apply(pop!(), top),
            Op::Atan2 => top = Bin::Atan2.apply(pop!(), top),
            Op::Round => top = Bin::Round.apply(pop!(), top),
            Op::Pow => top = Bin::Pow.apply(pop!(), top),
            Op::Eq => top = Bin::Eq.apply(pop!(), top),
            Op::Ne => top = Bin::Ne.apply(pop!(), top),
            Op::Lt => top = Bin::Lt.apply(pop!(), top),
            Op::Le => top = Bin::Le.apply(pop!(), top),
            Op::Gt => top = Bin::Gt.apply(pop!(), top),
            Op::Ge => top = Bin::Ge.apply(pop!(), top),
            Op::And => top = Bin::And.apply(pop!(), top),
            Op::Or => top = Bin::Or.apply(pop!(), top),
            Op::AddK(k) => top = Bin::Add.apply(top, k),
            Op::SubK(k) => top = Bin::Sub.apply(top, k),
            Op::MulK(k) => top = Bin::Mul.apply(top, k),
            Op::DivK(k) => top = Bin::Div.apply(top, k),
            Op::RemK(k) => top = Bin::Rem.apply(top, k),
            Op::KSub(k) => top = Bin::Sub.apply(k, top),
            Op::KDiv(k) => top = Bin::Div.apply(k, top),
            Op::EqK(k) => top = Bin::Eq.apply(top, k),
            Op::NeK(k) => top = Bin::Ne.apply(top, k),
            Op::LtK(k) => top = Bin::Lt.apply(top, k),
            Op::LeK(k) => top = Bin::Le.apply(top, k),
            Op::GtK(k) => top = Bin::Gt.apply(top, k),
            Op::GeK(k) => top = Bin::Ge.apply(top, k),
            Op::Clip => {
                let lo = pop!();
                let x = pop!();
                top = clip(x, lo, top);
            }
            Op::JumpUnless(target) => {
                let condition = top;
                top = pop!();
                if !holds(condition) {
                    pc = target;
                }
            }
            Op::Jump(target) => pc = target,
        }
    }
    top
}
