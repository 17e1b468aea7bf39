"""MiniGrid's own DoorKey-8x8 stepping speed, the anchor `cargo bench --bench grid_world` prints
beside reach's: MiniGrid-DoorKey-8x8-v0 (gymnasium.make, MiniGrid's default wrappers: its
dict observation with the 7 x 7 x 3 `image`), random actions over the 7 drawn before timing,
reset on termination or truncation (640 steps), the image read after every step (summed, so
the array is touched as reach's benches read theirs). One process, one thread; the median
steps/s of --runs runs of --steps steps each. The last line is `median_steps_per_s N`.
    python3 -m venv target/minigrid-venv && target/minigrid-venv/bin/pip install 'minigrid==3.3.*'
usage: bench_minigrid.py [--runs 5] [--steps 20000]"""
import argparse, statistics, time

ap = argparse.ArgumentParser()
ap.add_argument("--runs", type=int, default=5)
ap.add_argument("--steps", type=int, default=20000)
args = ap.parse_args()

import gymnasium as gym  # noqa: E402
import minigrid  # noqa: E402,F401  (registers the MiniGrid envs)
import numpy as np  # noqa: E402

env = gym.make("MiniGrid-DoorKey-8x8-v0")
rng = np.random.default_rng(1)
actions = rng.integers(0, 7, size=args.steps).tolist()
rates = []
for run in range(args.runs):
    obs, _ = env.reset(seed=2 + run)
    total = 0
    t = time.perf_counter()
    for a in actions:
        obs, _, terminated, truncated, _ = env.step(a)
        total += int(obs["image"].sum())
        if terminated or truncated:
            obs, _ = env.reset()
    dt = time.perf_counter() - t
    rates.append(args.steps / dt)
    print(f"run {run}: {args.steps / dt:.0f} steps/s (checksum {total})")
print(f"median_steps_per_s {statistics.median(rates):.0f}")
