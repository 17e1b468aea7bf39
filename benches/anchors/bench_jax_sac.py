"""JAX (jit, CPU) anchor for one SAC update as reach's `sac_update` bench runs it (src/learn/sac.rs):
input 2 (TILO), actions 2, ReLU MLPs with hidden 64-64-64, batch 100; a tanh-squashed Gaussian actor
with log-std clamped to [-20, 2], twin critics and Polyak targets (tau 5e-3); fixed entropy
coefficients 0.6 in the critic target and 0.05 in the actor loss, reward scale 15, gamma 0.99, Adam
5e-4 for both. One update = critic target from the actor on s' and the target critics, one Adam step
on the sum of the two critics' MSE, one on the actor's loss through the updated critics, and the
Polyak step. Median of --trials timed trials of --iters updates each, after a compile/warm-up.
usage: bench_jax_sac.py [--threads N]"""
import argparse, os, statistics, time

ap = argparse.ArgumentParser()
ap.add_argument("--trials", type=int, default=5)
ap.add_argument("--iters", type=int, default=1000)
ap.add_argument("--threads", type=int, default=0)
args = ap.parse_args()
if args.threads:
    os.environ["XLA_FLAGS"] = f"--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads={args.threads}"
import jax, jax.numpy as jnp, optax  # noqa: E402
if os.environ.get("LOG_COMPILES"):
    jax.config.update("jax_log_compiles", True)

OBS, ACT, HID, B = 2, 2, (64, 64, 64), 100
GAMMA, TAU, ALPHA_C, ALPHA_A, SCALE = 0.99, 5e-3, 0.6, 0.05, 15.0
HALF_LN_2PI = 0.5 * jnp.log(2 * jnp.pi)

def init(key, sizes):
    ps = []
    for a, b in zip(sizes[:-1], sizes[1:]):
        k1, k2, key = jax.random.split(key, 3)
        lim = 1 / a ** 0.5
        ps.append((jax.random.uniform(k1, (a, b), minval=-lim, maxval=lim),
                   jax.random.uniform(k2, (b,), minval=-lim, maxval=lim)))
    return ps

def mlp(ps, x):
    for w, b in ps[:-1]:
        x = jax.nn.relu(x @ w + b)
    w, b = ps[-1]
    return x @ w + b

def sample(actor, s, key):
    out = mlp(actor, s)
    mean, log_std = out[:, :ACT], jnp.clip(out[:, ACT:], -20.0, 2.0)
    eps = jax.random.normal(key, mean.shape)
    a = jnp.tanh(mean + jnp.exp(log_std) * eps)
    logp = jnp.sum(-0.5 * eps ** 2 - log_std - HALF_LN_2PI - jnp.log(1 - a ** 2 + 1e-6), axis=1)
    return a, logp

actor_opt, critic_opt = optax.adam(5e-4), optax.adam(5e-4)

@jax.jit
def update(actor, critics, targets, a_st, c_st, key, s, a, r, s2, d):
    k1, k2, key = jax.random.split(key, 3)
    a2, logp2 = sample(actor, s2, k1)
    sa2 = jnp.concatenate([s2, a2], 1)
    soft = jnp.minimum(mlp(targets[0], sa2), mlp(targets[1], sa2))[:, 0] - ALPHA_C * logp2
    y = jax.lax.stop_gradient(SCALE * r + GAMMA * (1 - d) * soft)
    sa = jnp.concatenate([s, a], 1)
    def critic_loss(cs):
        return sum(jnp.mean((mlp(c, sa)[:, 0] - y) ** 2) for c in cs)
    lc, gc = jax.value_and_grad(critic_loss)(critics)
    up, c_st = critic_opt.update(gc, c_st, critics)
    critics = optax.apply_updates(critics, up)
    def actor_loss(ac):
        an, logp = sample(ac, s, k2)
        san = jnp.concatenate([s, an], 1)
        q = jnp.minimum(mlp(critics[0], san), mlp(critics[1], san))[:, 0]
        return jnp.mean(ALPHA_A * logp - q)
    la, ga = jax.value_and_grad(actor_loss)(actor)
    up, a_st = actor_opt.update(ga, a_st, actor)
    actor = optax.apply_updates(actor, up)
    targets = jax.tree_util.tree_map(lambda t, p: (1 - TAU) * t + TAU * p, targets, critics)
    return actor, critics, targets, a_st, c_st, key, lc + la

key = jax.random.PRNGKey(0)
ka, k1, k2, key = jax.random.split(key, 4)
actor = init(ka, (OBS, *HID, 2 * ACT))
critics = (init(k1, (OBS + ACT, *HID, 1)), init(k2, (OBS + ACT, *HID, 1)))
targets = jax.tree_util.tree_map(lambda t: t, critics)
state = [actor, critics, targets, actor_opt.init(actor), critic_opt.init(critics), key]
s = jax.random.normal(key, (B, OBS)); s2 = s + 0.1
a = jnp.tanh(jax.random.normal(k1, (B, ACT))); r = -jnp.ones(B); d = jnp.zeros(B)

def one_update():
    *rest, l = update(*state, s, a, r, s2, d)
    state[:] = rest
    l.block_until_ready()

one_update()
out = []
for _ in range(args.trials):
    t = time.perf_counter()
    for _ in range(args.iters):
        one_update()
    out.append((time.perf_counter() - t) / args.iters * 1e6)
print(f"jax {jax.__version__} devices {jax.devices()} threads-flag {args.threads or 'default'}")
print(f"jax_sac_update_us {statistics.median(out):.1f}")
