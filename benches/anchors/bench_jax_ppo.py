"""JAX (jit, CPU) anchor for one PPO update as reach's `ppo_update` bench runs it (src/learn/pg.rs,
Stable-Baselines3's defaults): a rollout of 2,048 steps, 10 epochs of minibatches of 64 drawn by a
fresh permutation each epoch, separate policy (4-64-64-4, tanh, categorical) and value (4-64-64-1,
tanh) networks under one Adam (3e-4), advantages normalised per minibatch, clip 0.2, value
coefficient 0.5, entropy coefficient 0, gradients clipped to global norm 0.5. The whole update
(320 minibatch steps) is one jitted function (lax.scan over epochs and minibatches): the fastest
form JAX offers. Median of --trials timed updates after a compile/warm-up. The sizes are options
(defaults: the above); `benches/turtle_ppo.rs` passes the TurtleBot study's (366 inputs, 256-256
ReLU, 500 steps, 50 epochs): when --minibatch does not divide --steps, each epoch ends with one
smaller minibatch of the rest, as SB3's and reach's do.
usage: bench_jax_ppo.py [--threads N] [--steps 2048 --minibatch 64 --epochs 10 --obs 4 --hidden 64
                        --activation tanh]"""
import argparse, os, statistics, time

ap = argparse.ArgumentParser()
ap.add_argument("--trials", type=int, default=7)
ap.add_argument("--threads", type=int, default=0)
ap.add_argument("--steps", type=int, default=2048)
ap.add_argument("--minibatch", type=int, default=64)
ap.add_argument("--epochs", type=int, default=10)
ap.add_argument("--obs", type=int, default=4)
ap.add_argument("--hidden", type=int, default=64)
ap.add_argument("--activation", choices=["tanh", "relu"], default="tanh")
args = ap.parse_args()
if args.threads:
    os.environ["XLA_FLAGS"] = f"--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads={args.threads}"
import jax, jax.numpy as jnp, optax  # noqa: E402

N, MB, EPOCHS, OBS, ACT, H = args.steps, args.minibatch, args.epochs, args.obs, 4, args.hidden
FULL, REST = N // MB, N % MB
CLIP, VF, MAX_NORM = 0.2, 0.5, 0.5

def init(key, sizes):
    ps = []
    for a, b in zip(sizes[:-1], sizes[1:]):
        k1, key = jax.random.split(key)
        ps.append((jax.random.normal(k1, (a, b)) / a ** 0.5, jnp.zeros(b)))
    return ps

def mlp(ps, x):
    for w, b in ps[:-1]:
        x = x @ w + b
        x = jnp.tanh(x) if args.activation == "tanh" else jax.nn.relu(x)
    w, b = ps[-1]
    return x @ w + b

opt = optax.chain(optax.clip_by_global_norm(MAX_NORM), optax.adam(3e-4))

def loss(params, x, a, old_logp, adv, ret):
    pi, vf = params
    logits = jax.nn.log_softmax(mlp(pi, x))
    logp = jnp.take_along_axis(logits, a[:, None], 1)[:, 0]
    adv = (adv - adv.mean()) / (adv.std(ddof=1) + 1e-8)
    ratio = jnp.exp(logp - old_logp)
    pg = -jnp.mean(jnp.minimum(ratio * adv, jnp.clip(ratio, 1 - CLIP, 1 + CLIP) * adv))
    v = mlp(vf, x)[:, 0]
    return pg + VF * jnp.mean((v - ret) ** 2)

@jax.jit
def update(params, st, key, x, a, old_logp, adv, ret):
    def epoch(carry, k):
        params, st = carry
        perm = jax.random.permutation(k, N)
        def step(carry, idx):
            params, st = carry
            l, g = jax.value_and_grad(loss)(params, x[idx], a[idx], old_logp[idx], adv[idx], ret[idx])
            up, st = opt.update(g, st, params)
            return (optax.apply_updates(params, up), st), l
        (params, st), ls = jax.lax.scan(step, (params, st), perm[:FULL * MB].reshape(FULL, MB))
        if REST:
            (params, st), l = step((params, st), perm[FULL * MB:])
            ls = jnp.append(ls, l)
        return (params, st), ls.mean()
    (params, st), ls = jax.lax.scan(epoch, (params, st), jax.random.split(key, EPOCHS))
    return params, st, ls.mean()

key = jax.random.PRNGKey(0)
k1, k2, k3, key = jax.random.split(key, 4)
params = (init(k1, (OBS, H, H, ACT)), init(k2, (OBS, H, H, 1)))
st = opt.init(params)
x = jax.random.uniform(k3, (N, OBS), minval=-10, maxval=10)
a = jnp.arange(N) % ACT
old_logp = jnp.full(N, -jnp.log(ACT))
adv = jax.random.normal(k1, (N,)); ret = jax.random.normal(k2, (N,))
params2, st2, l = update(params, st, key, x, a, old_logp, adv, ret); l.block_until_ready()
out = []
for _ in range(args.trials):
    t = time.perf_counter()
    _, _, l = update(params, st, key, x, a, old_logp, adv, ret)
    l.block_until_ready()
    out.append((time.perf_counter() - t) * 1e6)
print(f"jax {jax.__version__} devices {jax.devices()} threads-flag {args.threads or 'default'}")
print(f"jax_ppo_update_us {statistics.median(out):.1f}")
