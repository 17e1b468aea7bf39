//! Learner micro-benchmarks: one update of DQN, SAC, DDPG and PPO, forward passes
//! of 1 and 1,000 inputs, batched V(s, g) — each with one compute thread and
//! with two. Run with `cargo bench --bench learn`; the core count is printed.
//!
//! `forward1000/candle_nn_linear` is candle as-is (candle_nn::Linear layers,
//! candle's thread pool as `RAYON_NUM_THREADS` sets it), the anchor for
//! `forward1000/fast` (reach's plain-f32 path) and `forward1000/graph`
//! (reach's fused candle op, as used inside updates).
//!
//! `ddpg_update/3x256 batch 256` is GSRL's DDPG (appendix E.3); the same
//! update in PyTorch (`benches/anchors/bench_torch_ddpg.py`, one thread) is
//! run and printed beside it when a Python with torch is found
//! (`REACH_TORCH_PYTHON`, else `target/py-venv`, else `target/anchors-sb3`).
//! `transition_graph/insert 10^6` inserts a 10^6-transition random walk
//! into GSRL's state-transition graph (K = 20 over a 15 × 15 maze), the
//! boundary kept current at every insert.

use std::hint::black_box;

use candle_core::{DType, Device, Module, Tensor};
use candle_nn::{VarBuilder, VarMap};
use criterion::{criterion_group, criterion_main, Criterion};
use rand::{Rng as _, SeedableRng};
use reach::env::{ActionSpace, Rng};
use reach::learn::ddpg::{Ddpg, DdpgConfig};
use reach::learn::dqn::{Dqn, DqnConfig, TdLoss};
use reach::learn::her::{Reward, Strategy};
use reach::learn::input::{GoalInput, Layout};
use reach::learn::learner::{Experience, Learner, Spaces};
use reach::learn::net::{Activation, Init, Mlp};
use reach::learn::optim::AdamConfig;
use reach::learn::pg::{Pg, PgConfig, PgKind};
use reach::learn::sac::{Sac, SacConfig};
use reach::learn::schedule::Epsilon;
use reach::learn::threads;
use reach::learn::transition_graph::TransitionGraph;

fn spaces(action: ActionSpace) -> Spaces {
    Spaces {
        layout: Layout::position(2),
        action,
    }
}

/// Feed `n` random transitions (2-d positions and goals) to `f`.
fn transitions(n: usize, action_dim: usize, discrete: Option<usize>, mut f: impl FnMut(&Experience<'_>)) {
    let mut rng = Rng::seed_from_u64(1);
    for k in 0..n {
        let mut r = || rng.random_range(-10.0f32..10.0);
        let (o, o2, g) = ([r(), r()], [r(), r()], [r(), r()]);
        let a: Vec<f32> = match discrete {
            Some(na) => vec![(k % na) as f32],
            None => (0..action_dim).map(|j| ((k + j) % 7) as f32 / 3.5 - 1.0).collect(),
        };
        f(&Experience {
            observation: &o,
            goal: &g,
            action: &a,
            reward: -1.0,
            next_observation: &o2,
            achieved_next: &o2,
            terminal: k % 50 == 49,
            truncated: false,
        });
    }
}

fn dqn() -> Dqn {
    let cfg = DqnConfig {
        hidden: vec![64, 64],
        activation: Activation::Relu,
        optimizer: AdamConfig::adam(1e-3),
        gamma: 0.95,
        tau: 1e-3,
        buffer: 100_000,
        batch: 100,
        epsilon: Epsilon {
            start: 1.0,
            end: 0.01,
            delay: 20,
            period: 1000,
        },
        double: true,
        loss: TdLoss::Mse,
        her: Strategy::Future(4),
        relabel: Reward::Reached { threshold: 0.5 },
        input: GoalInput::Concat,
        support: None,
        ensemble: 1,
        updates_per_step: 1,
    };
    let mut rng = Rng::seed_from_u64(0);
    let mut d = Dqn::new(cfg, spaces(ActionSpace::Discrete(4)), &mut rng).unwrap();
    transitions(10_000, 1, Some(4), |e| d.remember(e));
    d
}

/// DQN exactly as `benches/anchors/bench_jax_dqn.py` writes it: 4-64-64-4,
/// ReLU, batch 100, Adam 1e-3, MSE, γ 0.99, a max over the target network (not
/// Double), Polyak τ 0.005.
fn dqn_anchor() -> Dqn {
    let cfg = DqnConfig {
        hidden: vec![64, 64],
        activation: Activation::Relu,
        optimizer: AdamConfig::adam(1e-3),
        gamma: 0.99,
        tau: 5e-3,
        buffer: 100_000,
        batch: 100,
        epsilon: Epsilon {
            start: 1.0,
            end: 0.01,
            delay: 20,
            period: 1000,
        },
        double: false,
        loss: TdLoss::Mse,
        her: Strategy::None,
        relabel: Reward::Reached { threshold: 0.5 },
        input: GoalInput::Concat,
        support: None,
        ensemble: 1,
        updates_per_step: 1,
    };
    let mut rng = Rng::seed_from_u64(0);
    let mut d = Dqn::new(cfg, spaces(ActionSpace::Discrete(4)), &mut rng).unwrap();
    transitions(10_000, 1, Some(4), |e| d.remember(e));
    d
}

/// Multiply-adds per input row of a forward pass through layers `sizes`.
fn macs(sizes: &[usize]) -> f64 {
    sizes.windows(2).map(|w| (w[0] * w[1]) as f64).sum()
}

/// FLOPs of one DQN update without Double: forward passes of the online net
/// on s and the target net on s', then the backward pass (∂W for every
/// layer, ∂x for all but the first).
fn dqn_update_flops(sizes: &[usize], batch: usize) -> f64 {
    let fwd = macs(sizes);
    let dx = fwd - (sizes[0] * sizes[1]) as f64;
    2.0 * batch as f64 * (2.0 * fwd + fwd + dx)
}

/// The host's single-core f32 gemm rate in FLOP/s for `m×k · k×n` products
/// by the gemm crate (candle's own kernels), one thread: the median of 15
/// timed batches of products, each batch long enough to time.
fn gemm_rate(m: usize, n: usize, k: usize) -> f64 {
    let a: Vec<f32> = (0..m * k).map(|j| (j % 17) as f32 * 0.01).collect();
    let b: Vec<f32> = (0..k * n).map(|j| (j % 13) as f32 * 0.01).collect();
    let mut c = vec![0f32; m * n];
    let reps = (50_000_000 / (m * n * k)).max(1);
    let mut times: Vec<f64> = (0..16)
        .map(|_| {
            let t = std::time::Instant::now();
            for _ in 0..reps {
                // SAFETY: a is m×k, b is k×n and c is m×n, all row-major.
                unsafe {
                    gemm::gemm(
                        m,
                        n,
                        k,
                        c.as_mut_ptr(),
                        1,
                        n as isize,
                        false,
                        a.as_ptr(),
                        1,
                        k as isize,
                        b.as_ptr(),
                        1,
                        n as isize,
                        0.0,
                        1.0,
                        false,
                        false,
                        false,
                        gemm::Parallelism::None,
                    )
                };
                black_box(&c);
            }
            t.elapsed().as_secs_f64() / reps as f64
        })
        .skip(1)
        .collect();
    times.sort_by(f64::total_cmp);
    2.0 * (m * n * k) as f64 / times[times.len() / 2]
}

/// This thread's CPU time in seconds: on a loaded machine, time spent
/// waiting for a core is not counted, so figures compare across sittings.
fn thread_cpu_seconds() -> f64 {
    let mut t = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `t` is a valid timespec to write into.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
}

/// The median thread CPU time of `f` in microseconds, over 31 batches of
/// `reps` calls after a warm-up batch.
fn cpu_us(reps: usize, mut f: impl FnMut()) -> f64 {
    let mut times: Vec<f64> = (0..32)
        .map(|_| {
            let t = thread_cpu_seconds();
            for _ in 0..reps {
                f();
            }
            (thread_cpu_seconds() - t) / reps as f64 * 1e6
        })
        .skip(1)
        .collect();
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

fn sac() -> Sac {
    let cfg = SacConfig {
        hidden: vec![64, 64, 64],
        activation: Activation::Relu,
        actor_lr: 5e-4,
        critic_lr: 5e-4,
        alpha_critic: 0.6,
        alpha_actor: 0.05,
        gamma: 0.99,
        tau: 5e-3,
        reward_scale: 15.0,
        buffer: 100_000,
        batch: 100,
        her: Strategy::Future(4),
        relabel: Reward::Reached { threshold: 0.7 },
        input: GoalInput::Tilo,
    };
    let mut rng = Rng::seed_from_u64(0);
    let mut s = Sac::new(cfg, spaces(ActionSpace::Continuous(2)), &mut rng).unwrap();
    transitions(10_000, 2, None, |e| s.remember(e));
    s
}

/// DDPG with GSRL's networks (3 × 256 ReLU, batch 256) over 10,000 stored steps.
fn ddpg() -> Ddpg {
    let cfg = DdpgConfig::paper(GoalInput::Concat, Reward::Reached { threshold: 0.5 });
    let cfg = DdpgConfig { buffer: 100_000, ..cfg };
    let mut rng = Rng::seed_from_u64(0);
    let mut d = Ddpg::new(cfg, spaces(ActionSpace::Continuous(2)), &mut rng).unwrap();
    transitions(10_000, 2, None, |e| d.remember(e));
    d
}

/// The PyTorch DDPG update, when a Python with torch is at hand: its median
/// in microseconds, or why there is none.
fn torch_ddpg() -> Result<f64, String> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let python = std::env::var_os("REACH_TORCH_PYTHON")
        .map(std::path::PathBuf::from)
        .into_iter()
        .chain(["target/py-venv/bin/python", "target/anchors-sb3/bin/python"].map(|p| root.join(p)))
        .find(|p| p.exists())
        .ok_or("no Python with torch (set REACH_TORCH_PYTHON, or make target/py-venv)")?;
    let out = std::process::Command::new(&python)
        .arg(root.join("benches/anchors/bench_torch_ddpg.py"))
        .env("THREADS", "1")
        .output()
        .map_err(|e| format!("could not run {}: {e}", python.display()))?;
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    if !out.status.success() {
        return Err(format!(
            "{} failed: {}",
            python.display(),
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    eprint!("{text}");
    text.lines()
        .find_map(|l| l.strip_prefix("median_update_us "))
        .and_then(|v| v.trim().parse().ok())
        .ok_or_else(|| format!("no median in the script's output:\n{text}"))
}

/// A random walk of `n` steps of at most one unit per axis in [0, 15]².
fn walk(n: usize) -> Vec<[f32; 2]> {
    let mut rng = Rng::seed_from_u64(8);
    let mut p = [7.5f32, 7.5];
    let mut out = Vec::with_capacity(n + 1);
    out.push(p);
    for _ in 0..n {
        for v in p.iter_mut() {
            *v = (*v + rng.random_range(-1.0f32..1.0)).clamp(0.0, 15.0);
        }
        out.push(p);
    }
    out
}

/// PPO with SB3's defaults holding a full rollout of 2,048 steps.
fn ppo() -> Pg {
    let cfg = PgConfig {
        kind: PgKind::Ppo,
        hidden: vec![64, 64],
        activation: Activation::Tanh,
        lr: 3e-4,
        gamma: 0.99,
        gae_lambda: 0.95,
        clip: 0.2,
        // one more than we feed, so that the update is ours to time
        n_steps: 2049,
        epochs: 10,
        batch: 64,
        value_coef: 0.5,
        entropy_coef: 0.0,
        max_grad_norm: 0.5,
        input: GoalInput::Concat,
    };
    let mut rng = Rng::seed_from_u64(0);
    let mut p = Pg::new(cfg, spaces(ActionSpace::Discrete(4)), &mut rng).unwrap();
    let mut act = reach::learn::learner::ActionBuf::new(ActionSpace::Discrete(4));
    let mut r2 = Rng::seed_from_u64(3);
    transitions(2048, 1, Some(4), |e| {
        p.act(e.observation, e.goal, true, &mut r2, &mut act);
        p.observe(e, &mut r2).unwrap();
    });
    assert_eq!(p.rollout_len(), 2048);
    p
}

fn inputs(n: usize) -> Vec<f32> {
    (0..n * 4).map(|k| ((k * 7919) % 1000) as f32 / 100.0 - 5.0).collect()
}

fn bench(c: &mut Criterion) {
    threads::tune_allocator();
    eprintln!(
        "host: {}; candle's own pool: {} threads",
        threads::host(),
        candle_core::utils::get_num_threads()
    );
    let rate = gemm_rate(512, 512, 512);
    let small = gemm_rate(100, 64, 64);
    let flops = dqn_update_flops(&[4, 64, 64, 4], 100);
    eprintln!(
        "single-core gemm rate (512x512x512, gemm crate): {:.1} GFLOP/s; at a layer's shape \
         (100x64 by 64x64): {:.1} GFLOP/s; a DQN update (4-64-64-4, batch 100) is {:.2} MFLOP, \
         so its FLOP bound is {:.1} us ({:.1} us at the layer-shape rate)",
        rate / 1e9,
        small / 1e9,
        flops / 1e6,
        flops / rate * 1e6,
        flops / small * 1e6
    );
    {
        threads::set_compute_threads(1);
        let mut d = dqn_anchor();
        let mut r = Rng::seed_from_u64(9);
        d.update(&mut r).unwrap();
        let step = cpu_us(200, || d.learn_drawn().unwrap());
        eprintln!(
            "dqn_step/anchor 4-64-64-4 batch 100, fixed batch t1, thread CPU time (median of 31 \
             batches of 200): {step:.1} us = {:.2}x the FLOP bound",
            step / (flops / rate * 1e6)
        );
    }
    let mut rng = Rng::seed_from_u64(0);
    let net = Mlp::new(&[4, 64, 64, 4], Activation::Relu, Init::Torch, &mut rng).unwrap();
    let fast = net.to_fast().unwrap();
    let x1000 = inputs(1000);
    let t1000 = Tensor::from_slice(&x1000, (1000, 4), &Device::Cpu).unwrap();
    let mut out = vec![0f32; 4000];

    // candle as-is: candle_nn::Linear layers
    let vm = VarMap::new();
    let vb = VarBuilder::from_varmap(&vm, DType::F32, &Device::Cpu);
    let l1 = candle_nn::linear(4, 64, vb.pp("l1")).unwrap();
    let l2 = candle_nn::linear(64, 64, vb.pp("l2")).unwrap();
    let l3 = candle_nn::linear(64, 4, vb.pp("l3")).unwrap();
    c.bench_function(
        &format!(
            "forward1000/candle_nn_linear ({} candle threads)",
            candle_core::utils::get_num_threads()
        ),
        |b| {
            b.iter(|| {
                let h = l1.forward(&t1000).unwrap().relu().unwrap();
                let h = l2.forward(&h).unwrap().relu().unwrap();
                black_box(l3.forward(&h).unwrap())
            })
        },
    );

    for t in [1, 2] {
        threads::set_compute_threads(t);
        c.bench_function(&format!("forward1000/fast t{t}"), |b| {
            b.iter(|| fast.forward_batch(black_box(&x1000), 1000, &mut out))
        });
        c.bench_function(&format!("forward1000/graph t{t}"), |b| {
            b.iter(|| black_box(net.forward(&t1000).unwrap()))
        });
        c.bench_function(&format!("forward1/fast t{t}"), |b| {
            let mut o = [0f32; 4];
            b.iter(|| fast.forward1(black_box(&x1000[..4]), &mut o))
        });
        let mut d = dqn();
        let mut r = Rng::seed_from_u64(9);
        c.bench_function(&format!("dqn_update/4-64-64-4 batch 100 t{t}"), |b| {
            b.iter(|| d.update(&mut r).unwrap())
        });
        let mut d = dqn_anchor();
        d.update(&mut r).unwrap();
        c.bench_function(&format!("dqn_step/anchor 4-64-64-4 batch 100, fixed batch t{t}"), |b| {
            b.iter(|| d.learn_drawn().unwrap())
        });
        let states: Vec<f32> = x1000[..2000].to_vec();
        let goals: Vec<f32> = x1000[2000..].to_vec();
        let mut v = vec![0f32; 1000];
        c.bench_function(&format!("values1000/dqn t{t}"), |b| {
            b.iter(|| d.values(black_box(&states), &goals, 1000, &mut v))
        });
        let mut s = sac();
        c.bench_function(&format!("sac_update/64-64-64 batch 100 t{t}"), |b| {
            b.iter(|| s.update(&mut r).unwrap())
        });
    }
    threads::set_compute_threads(1);
    let mut g = c.benchmark_group("ddpg");
    g.sample_size(10);
    let mut d = ddpg();
    let mut r = Rng::seed_from_u64(9);
    let mut median = 0.0;
    g.bench_function("ddpg_update/3x256 batch 256 t1", |b| {
        b.iter_custom(|iters| {
            let t = std::time::Instant::now();
            for _ in 0..iters {
                d.update(&mut r).unwrap();
            }
            let e = t.elapsed();
            median = e.as_secs_f64() / iters as f64 * 1e6;
            e
        })
    });
    g.finish();
    let args: Vec<String> = std::env::args().collect();
    if !args.iter().any(|a| a == "--list" || a == "--test") {
        match torch_ddpg() {
            Ok(us) => eprintln!(
                "ddpg update (3x256, batch 256, one thread): reach {median:.0} us (its last sample), PyTorch {us:.0} us (median), on {}",
                threads::host()
            ),
            Err(why) => eprintln!("ddpg update, PyTorch: skipped, {why}"),
        }
    }
    let mut g = c.benchmark_group("transition_graph");
    g.sample_size(10);
    let steps = walk(1_000_000);
    g.throughput(criterion::Throughput::Elements(1_000_000));
    g.bench_function("insert 10^6, K = 20", |b| {
        b.iter(|| {
            let mut graph = TransitionGraph::new(&[0.0, 0.0], &[15.0, 15.0], 20).unwrap();
            graph.insert_state(&steps[0]);
            for w in steps.windows(2) {
                graph.insert(&w[0], &w[1]);
            }
            black_box((graph.node_count(), graph.boundary().len()))
        })
    });
    g.finish();
    let mut g = c.benchmark_group("ppo");
    g.sample_size(10);
    for t in [1, 2] {
        threads::set_compute_threads(t);
        let mut p = ppo();
        let mut r = Rng::seed_from_u64(9);
        g.bench_function(format!("ppo_update/2048 steps, 10 epochs, minibatch 64 t{t}"), |b| {
            b.iter(|| p.update(0.0, &mut r).unwrap())
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
