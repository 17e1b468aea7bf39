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

#[cfg(test)]
mod tests {
    use crate::learn::net::{add_row_product_at, relu_in_place_at, tanh_backward_at, tanh_in_place_at};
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
