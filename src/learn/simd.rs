//! Elementwise loops compiled for the widest vector unit the CPU has.
//!
//! The crate is built for baseline x86-64 (SSE2), so a loop that the
//! compiler vectorises runs 4 lanes wide, even on a CPU with AVX-512.
//! [`widest!`] compiles a loop body three times (AVX-512, AVX2, baseline)
//! and picks one at run time. The arithmetic is the same in each: Rust never
//! fuses a multiply and an add, and elementwise IEEE operations (division
//! and square root included) round the same at any vector width, so every
//! version gives the same bits (the tests run each width and compare).

/// `widest! { fn name / name_at(args) { body } }` defines `name(args)`,
/// which runs `body` compiled for the widest vector extension the CPU
/// reports, and `name_at(level, args)`, which runs it at `level` (see
/// [`level`]; a level the CPU lacks falls back to the widest it has).
macro_rules! widest {
    ($(#[$meta:meta])* $vis:vis fn $name:ident / $at:ident($($arg:ident: $ty:ty),* $(,)?) $body:block) => {
        $(#[$meta])*
        #[inline]
        $vis fn $name($($arg: $ty),*) {
            $at($crate::learn::simd::level(), $($arg),*)
        }

        #[allow(dead_code)]
        $vis fn $at(level: u8, $($arg: $ty),*) {
            #[inline(always)]
            fn body($($arg: $ty),*) $body
            let level = level.min($crate::learn::simd::level());
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx512f")]
                fn avx512($($arg: $ty),*) {
                    body($($arg),*)
                }
                #[target_feature(enable = "avx2")]
                fn avx2($($arg: $ty),*) {
                    body($($arg),*)
                }
                if level >= 2 {
                    // SAFETY: `level` is at most what the CPU reports: AVX-512F.
                    return unsafe { avx512($($arg),*) };
                }
                if level == 1 {
                    // SAFETY: `level` is at most what the CPU reports: AVX2.
                    return unsafe { avx2($($arg),*) };
                }
            }
            body($($arg),*)
        }
    };
}
pub(crate) use widest;

/// What the CPU has: 2 AVX-512F, 1 AVX2, 0 neither (detected once).
pub fn level() -> u8 {
    use std::sync::atomic::{AtomicU8, Ordering};
    static LEVEL: AtomicU8 = AtomicU8::new(u8::MAX);
    let l = LEVEL.load(Ordering::Relaxed);
    if l != u8::MAX {
        return l;
    }
    let l = detect();
    LEVEL.store(l, Ordering::Relaxed);
    l
}

fn detect() -> u8 {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx512f") {
        return 2;
    }
    u8::from(avx2())
}

/// Whether the CPU reports AVX2 (what candle's CPU kernels test, so the
/// fused steps can sum in the order candle does).
pub fn avx2() -> bool {
    #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(any(target_arch = "x86", target_arch = "x86_64")))]
    {
        false
    }
}

/// What a [`product`] does with the sum `a · b` of each element of `c`.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Epilogue<'a> {
    /// `c = a · b`.
    Store,
    /// `c = bias + a · b`, the bias per column.
    Bias(&'a [f32]),
    /// `c = max(bias + a · b, 0)`.
    BiasRelu(&'a [f32]),
}

/// The deepest product [`product`] takes: a `k × 64` panel of `b` (32 KB
/// at `k = 128`) stays in L1 while the rows of `a` stream past it.
pub(crate) const PRODUCT_MAX_DEPTH: usize = 128;

/// `c (m × n, row-major) = epilogue(a · b)` for `a(r, j) = a[r·a_rs + j·a_cs]`
/// and `b` row-major `k × n`, with register-blocked AVX-512 tiles (6 rows by
/// 64 columns of accumulators, fewer at the edges) sized for the thin
/// products of small networks, where the gemm crate's packing and dispatch
/// cost more than its microkernels save.
///
/// Each element is summed exactly as gemm's microkernels sum it: an
/// accumulator starting at zero, one fused multiply-add per `j` in order,
/// then added once to the bias (gemm's `dst + 1·acc`, the bias written into
/// `dst` first). So where gemm would run its microkernel
/// on the same product, the bits are the same (`product_matches_gemm`).
///
/// Returns `false`, leaving `c` untouched, where it does not apply: a CPU
/// without AVX-512, `k` above [`PRODUCT_MAX_DEPTH`] or below 3, or `m` or `n`
/// below 2 (gemm's own vector-product paths, which sum in other orders).
///
/// # Panics
/// If a slice is shorter than its shape and strides say (a caller bug).
#[allow(clippy::too_many_arguments)]
pub(crate) fn product(
    m: usize,
    n: usize,
    k: usize,
    a: &[f32],
    a_rs: usize,
    a_cs: usize,
    b: &[f32],
    c: &mut [f32],
    epilogue: Epilogue<'_>,
) -> bool {
    if level() < 2 || !(3..=PRODUCT_MAX_DEPTH).contains(&k) || m < 2 || n < 2 {
        return false;
    }
    assert!(
        a.len() > (m - 1) * a_rs + (k - 1) * a_cs && b.len() >= k * n && c.len() >= m * n,
        "product: short operands"
    );
    if let Epilogue::Bias(bias) | Epilogue::BiasRelu(bias) = epilogue {
        assert!(bias.len() >= n, "product: short bias");
    }
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: the CPU has AVX-512F (`level() >= 2`), and every operand
        // holds its shape at its strides (asserted above).
        unsafe { product_avx512(m, n, k, a.as_ptr(), a_rs, a_cs, b.as_ptr(), c.as_mut_ptr(), epilogue) };
        true
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// [`product`] compiled for AVX-512: column panels of 64, 32, 16, 8, 4 and
/// 1, each over row tiles.
///
/// # Safety
/// The CPU has AVX-512F, and `a`, `b`, `c` (and a bias) address their shapes.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[allow(clippy::too_many_arguments)]
unsafe fn product_avx512(
    m: usize,
    n: usize,
    k: usize,
    a: *const f32,
    a_rs: usize,
    a_cs: usize,
    b: *const f32,
    c: *mut f32,
    epilogue: Epilogue<'_>,
) {
    let p = Panel {
        k,
        a,
        a_rs,
        a_cs,
        b,
        ldb: n,
        c,
        ldc: n,
        epilogue,
    };
    let mut col = 0;
    // SAFETY (all calls): each panel's columns lie inside `n`.
    unsafe {
        while col + 64 <= n {
            p.rows::<6, 64>(m, col);
            col += 64;
        }
        if col + 32 <= n {
            p.rows::<8, 32>(m, col);
            col += 32;
        }
        if col + 16 <= n {
            p.rows::<8, 16>(m, col);
            col += 16;
        }
        if col + 8 <= n {
            p.rows::<8, 8>(m, col);
            col += 8;
        }
        if col + 4 <= n {
            p.rows::<8, 4>(m, col);
            col += 4;
        }
        while col < n {
            p.rows::<8, 1>(m, col);
            col += 1;
        }
    }
}

/// The operands of one [`product`], as raw parts.
#[derive(Clone, Copy)]
struct Panel<'e> {
    k: usize,
    a: *const f32,
    a_rs: usize,
    a_cs: usize,
    b: *const f32,
    ldb: usize,
    c: *mut f32,
    ldc: usize,
    epilogue: Epilogue<'e>,
}

impl Panel<'_> {
    /// Columns `col..col + W` of every row: tiles of `R` rows, then 4, 2, 1.
    ///
    /// # Safety
    /// As [`product_avx512`], with `col + W <= n`.
    #[inline(always)]
    unsafe fn rows<const R: usize, const W: usize>(&self, m: usize, col: usize) {
        let mut row = 0;
        // SAFETY: every tile's rows lie inside `m`, its columns inside `n`.
        unsafe {
            while row + R <= m {
                self.tile::<R, W>(row, col);
                row += R;
            }
            if R > 4 && row + 4 <= m {
                self.tile::<4, W>(row, col);
                row += 4;
            }
            if row + 2 <= m {
                self.tile::<2, W>(row, col);
                row += 2;
            }
            if row < m {
                self.tile::<1, W>(row, col);
            }
        }
    }

    /// One `R × W` tile of `c` from accumulators held in registers.
    ///
    /// # Safety
    /// As [`Panel::rows`], with rows `row..row + R` inside `m`.
    #[inline(always)]
    unsafe fn tile<const R: usize, const W: usize>(&self, row: usize, col: usize) {
        let mut acc = [[0f32; W]; R];
        // SAFETY: the caller keeps every index inside its operand.
        unsafe {
            let a = self.a.add(row * self.a_rs);
            let b = self.b.add(col);
            for j in 0..self.k {
                let bj = *(b.add(j * self.ldb) as *const [f32; W]);
                for (r, acc) in acc.iter_mut().enumerate() {
                    let x = *a.add(r * self.a_rs + j * self.a_cs);
                    for (s, &w) in acc.iter_mut().zip(&bj) {
                        *s = x.mul_add(w, *s);
                    }
                }
            }
            let c = self.c.add(row * self.ldc + col);
            for (r, acc) in acc.iter().enumerate() {
                let out = std::slice::from_raw_parts_mut(c.add(r * self.ldc), W);
                match self.epilogue {
                    Epilogue::Store => out.copy_from_slice(acc),
                    Epilogue::Bias(bias) => {
                        let bias = &bias[col..col + W];
                        out.iter_mut().zip(acc).zip(bias).for_each(|((o, &s), &b)| *o = b + s)
                    }
                    Epilogue::BiasRelu(bias) => {
                        let bias = &bias[col..col + W];
                        out.iter_mut()
                            .zip(acc)
                            .zip(bias)
                            .for_each(|((o, &s), &b)| *o = (b + s).max(0.0))
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{level, product, Epilogue};
    use crate::learn::net::{
        add_row_product_at, column_sums_at, polyak_toward_at, relu_backward_at, relu_in_place_at, tanh_backward_at,
        tanh_in_place_at,
    };
    use crate::learn::optim::{adam_update_at, rms_update_at, AdamStep};
    use rand::{Rng as _, SeedableRng};

    /// Values over many magnitudes, signed zeros, tiny and huge ones, and a
    /// length that leaves a tail after every vector width.
    fn values(seed: u64) -> Vec<f32> {
        let mut rng = crate::rng::Rng::seed_from_u64(seed);
        let mut v: Vec<f32> = (0..1_003)
            .map(|_| rng.random_range(-1.0f32..1.0) * 10f32.powi(rng.random_range(-8..3)))
            .collect();
        v.extend([0.0, -0.0, 1e-38, -1e-38, 8.0, -8.0, 1e30, f32::MIN_POSITIVE]);
        v
    }

    fn bits(v: &[f32]) -> Vec<u32> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    /// `c = epilogue(a · b)` by the gemm crate, as `learn::net` calls it:
    /// row-major `c`, the bias written first and accumulated onto.
    #[allow(clippy::too_many_arguments)]
    fn gemm_reference(
        m: usize,
        n: usize,
        k: usize,
        a: &[f32],
        a_rs: usize,
        a_cs: usize,
        b: &[f32],
        c: &mut [f32],
        epilogue: Epilogue<'_>,
    ) {
        let accumulate = match epilogue {
            Epilogue::Store => false,
            Epilogue::Bias(bias) | Epilogue::BiasRelu(bias) => {
                for row in c.chunks_exact_mut(n) {
                    row.copy_from_slice(&bias[..n]);
                }
                true
            }
        };
        // SAFETY: a, b and c hold their shapes at these strides.
        unsafe {
            gemm::gemm(
                m,
                n,
                k,
                c.as_mut_ptr(),
                1,
                n as isize,
                accumulate,
                a.as_ptr(),
                a_cs as isize,
                a_rs as isize,
                b.as_ptr(),
                1,
                n as isize,
                1.0,
                1.0,
                false,
                false,
                false,
                gemm::Parallelism::None,
            )
        };
        if let Epilogue::BiasRelu(_) = epilogue {
            relu_in_place_at(0, c);
        }
    }

    #[test]
    fn product_matches_gemm() {
        // every column panel and row tile, both layouts of `a` (a layer's
        // input, and its transpose for the weight gradient), each epilogue
        let shapes = [
            (100, 64, 64),
            (100, 4, 64),
            (100, 64, 4),
            (64, 4, 100),
            (4, 64, 100),
            (13, 67, 7),
            (7, 127, 3),
            (2, 2, 128),
            (11, 5, 33),
        ];
        let mut rng = crate::rng::Rng::seed_from_u64(11);
        let mut draw = |len: usize| -> Vec<f32> {
            (0..len)
                .map(|j| match j % 53 {
                    0 => -0.0,
                    1 => 0.0,
                    _ => rng.random_range(-1.0f32..1.0) * 10f32.powi(rng.random_range(-3..3)),
                })
                .collect()
        };
        for (case, &(m, n, k)) in shapes.iter().enumerate() {
            let b = draw(k * n);
            let bias = draw(n);
            let c0 = draw(m * n);
            let a = draw(m * k);
            let transposed = case % 2 == 1;
            let (a_rs, a_cs) = if transposed { (1, m) } else { (k, 1) };
            for epilogue in [Epilogue::Store, Epilogue::Bias(&bias), Epilogue::BiasRelu(&bias)] {
                let mut want = c0.clone();
                gemm_reference(m, n, k, &a, a_rs, a_cs, &b, &mut want, epilogue);
                let mut got = c0.clone();
                let took = product(m, n, k, &a, a_rs, a_cs, &b, &mut got, epilogue);
                assert_eq!(took, level() >= 2, "{m}x{n}x{k}: taken only with AVX-512");
                if took {
                    assert_eq!(bits(&got), bits(&want), "{m}x{n}x{k} {epilogue:?} differs from gemm");
                } else {
                    assert_eq!(got, c0, "an untaken product writes nothing");
                }
            }
        }
        // what gemm sums in other orders is left to it
        let (a, b, mut c) = (draw(400), draw(400), vec![0f32; 400]);
        assert!(!product(1, 4, 4, &a, 4, 1, &b, &mut c, Epilogue::Store));
        assert!(!product(4, 1, 4, &a, 4, 1, &b, &mut c, Epilogue::Store));
        assert!(!product(4, 4, 2, &a, 2, 1, &b, &mut c, Epilogue::Store));
        assert!(!product(2, 2, 129, &a, 129, 1, &b, &mut c, Epilogue::Store));
        assert!(c.iter().all(|&v| v == 0.0));
    }

    #[test]
    fn every_width_gives_the_same_bits() {
        let (g, y0) = (values(1), values(2));
        let mut seen = Vec::new();
        for level in 0..=2u8 {
            let mut y = y0.clone();
            tanh_in_place_at(level, &mut y);
            let mut gz = vec![0.0; g.len()];
            tanh_backward_at(level, &mut gz, &g, &y);
            let (mut p, mut m, mut v) = (
                values(3),
                values(4),
                values(5).iter().map(|x| x.abs()).collect::<Vec<_>>(),
            );
            let c = AdamStep {
                grad_scale: 0.37,
                beta1: 0.9,
                beta2: 0.999,
                decay: 1.0 - 3e-4 * 0.01,
                step: 3e-4 / 0.1,
                inv_sqrt_bc2: 31.6,
                eps: 1e-8,
            };
            adam_update_at(level, &mut p, &g, &mut m, &mut v, c);
            let (mut p2, mut v2) = (values(6), values(7).iter().map(|x| x.abs()).collect::<Vec<_>>());
            rms_update_at(level, &mut p2, &g, &mut v2, [0.5, 0.99, 7e-4, 1e-5]);
            let mut r = values(8);
            relu_in_place_at(level, &mut r);
            // a 7-input, 67-output layer on one row
            let mut row = values(9)[..67].to_vec();
            add_row_product_at(level, &mut row, &g[..7], &values(10)[..7 * 67]);
            let mut gr = vec![0.0; g.len()];
            relu_backward_at(level, &mut gr, &g, &y0);
            // a bias gradient of 17 columns over 59 rows
            let mut db = vec![1.0; 17];
            column_sums_at(level, &mut db, &g[..17 * 59]);
            let mut t = values(12);
            polyak_toward_at(level, &mut t, &values(13), 0.005);
            seen.push([
                bits(&y),
                bits(&gz),
                bits(&p),
                bits(&m),
                bits(&v),
                bits(&p2),
                bits(&v2),
                bits(&r),
                bits(&row),
                bits(&gr),
                bits(&db),
                bits(&t),
            ]);
        }
        assert!(
            seen[0][0].iter().zip(&bits(&y0)).any(|(a, b)| a != b),
            "tanh must change its input"
        );
        for level in 1..=2 {
            assert_eq!(seen[level], seen[0], "level {level} differs from the baseline");
        }
    }
}
