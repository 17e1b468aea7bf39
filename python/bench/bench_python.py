"""Speed from Python: reach's envs stepped from Python against the Python
anchors, measured in the same run.

    python python/bench/bench_python.py [--repeats 5] [--seconds 1.0]

Prints steps per second (medians of the repeats) for:
  - reach.make single env step() on grid mazes (four-rooms; the U maze);
  - reach.make_vec(64) on the same grid mazes and on the RGL point maze;
  - the anchors: a hand-written pure-Python grid env on the U maze of `small`,
    with its moves and goal test, and Gymnasium's SyncVectorEnv of 8 of them.
Actions are drawn before timing (one array per vector step), so the rates are
the envs' and the call's, not the action sampling's. The machine's core
count is printed; other processes running at the same time slow every line
alike."""

import argparse
import os
import pathlib
import statistics
import time

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import reach

SCRIPT = pathlib.Path(__file__).resolve().parent.parent / "tests" / "data" / "envs.reach"


class PyGrid(gym.Env):
    """A hand-written grid maze in pure Python: 4 moves, a blocked move
    stays, -1 a step, 0 and the end on the goal tile, 100 steps. Plain ints
    and tuples (the fastest Python can be), an int observation."""

    def __init__(self, free, width, start, max_steps=100):
        self.free = free
        self.width = width
        self.start = start
        self.max_steps = max_steps
        self.moves = (-width, width, -1, 1)
        self.tiles = sorted(free)
        self.observation_space = gym.spaces.Discrete(width * width * 4)
        self.action_space = gym.spaces.Discrete(4)
        self.pos = start
        self.goal = start
        self.t = 0
        self.k = 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.pos = self.start
        self.k = (self.k + 7) % len(self.tiles)
        self.goal = self.tiles[self.k]
        self.t = 0
        return self.pos, {}

    def step(self, action):
        nxt = self.pos + self.moves[action]
        if nxt in self.free:
            self.pos = nxt
        self.t += 1
        if self.pos == self.goal:
            return self.pos, 0.0, True, False, {}
        return self.pos, -1.0, False, self.t >= self.max_steps, {}


def rate(fn, steps_per_call, seconds, repeats):
    """Median env steps per second over `repeats` timings of about `seconds` each."""
    # calibrate the number of calls to about `seconds`
    calls = 1
    while True:
        t0 = time.perf_counter()
        fn(calls)
        dt = time.perf_counter() - t0
        if dt > 0.2:
            break
        calls *= 4
    calls = max(1, int(calls * seconds / dt))
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn(calls)
        rates.append(calls * steps_per_call / (time.perf_counter() - t0))
    return statistics.median(rates), rates


def single(env, actions):
    step = env.step
    reset = env.reset
    n = len(actions)

    def run(calls):
        i = 0
        for _ in range(calls):
            _, _, term, trunc, _ = step(actions[i])
            if term or trunc:
                reset()
            i += 1
            if i == n:
                i = 0

    return run


def vector(env, batches):
    step = env.step
    n = len(batches)

    def run(calls):
        i = 0
        for _ in range(calls):
            step(batches[i])
            i += 1
            if i == n:
                i = 0

    return run


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--seconds", type=float, default=1.0)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    print(f"reach {reach.__version__}, {os.cpu_count()} cores (shared with whatever else runs), "
          f"medians of {args.repeats} repeats of ~{args.seconds} s")

    lines = []

    def report(name, goal, result):
        median, all_ = result
        lines.append((name, median))
        mark = "" if goal is None else ("  (goal ≥ %s: %s)" % (goal[0], "met" if median >= goal[1] else "NOT met"))
        spread = ", ".join(f"{r / 1e6:.3g}" for r in all_)
        print(f"{name:<52} {median / 1e6:10.3f} M steps/s  [{spread}]{mark}")

    acts = [int(a) for a in rng.integers(0, 4, 100_000)]
    for env_name in ("grid", "small"):
        env = reach.make(SCRIPT, env_name, seed=0)
        env.reset(seed=0)
        report(f"reach.make('{env_name}').step()", ("1 M", 1e6), rate(single(env, acts), 1, args.seconds, args.repeats))

    for env_name in ("grid", "small"):
        v = reach.make_vec(SCRIPT, env_name, 64, seed=0)
        v.reset(seed=0)
        batches = [rng.integers(0, 4, 64) for _ in range(1024)]
        report(f"reach.make_vec('{env_name}', 64).step() [fast path {v.fast_path}]", ("100 M", 100e6),
               rate(vector(v, batches), 64, args.seconds, args.repeats))

    v = reach.make_vec(SCRIPT, "point", 64, seed=0)
    v.reset(seed=0)
    batches = [rng.uniform(-1, 1, (64, 2)).astype(np.float32) for _ in range(256)]
    report("reach.make_vec('point', 64).step()", ("5 M", 5e6), rate(vector(v, batches), 64, args.seconds, args.repeats))

    # the anchors: the U maze by hand in Python
    width = 7
    rows = ["#######", "#S....#", "#####.#", "#G....#", "#######"]
    free = {r * width + c for r, row in enumerate(rows) for c, ch in enumerate(row) if ch != "#"}
    py = PyGrid(free, width, 1 * width + 1)
    py.reset(seed=0)
    report("hand-written Python grid env .step()", None, rate(single(py, acts), 1, args.seconds, args.repeats))
    sync = SyncVectorEnv([lambda: PyGrid(free, width, 1 * width + 1) for _ in range(8)],
                         autoreset_mode=AutoresetMode.NEXT_STEP)
    sync.reset(seed=0)
    batches = [rng.integers(0, 4, 8) for _ in range(1024)]
    report("gymnasium SyncVectorEnv(8 Python grid envs).step()", None, rate(vector(sync, batches), 8, args.seconds, args.repeats))


if __name__ == "__main__":
    main()
