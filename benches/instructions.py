#!/usr/bin/env python3
"""Instruction counts of two builds, paired, under valgrind's callgrind.

Wall time on a shared two-core machine moves by more than the 3 % a
refactoring may cost; the number of instructions a workload executes does
not (callgrind counts the same total twice for the same binary and input,
whatever else the machine runs). This script runs the same workloads on a
"before" and an "after" build, one after the other in one run, and prints
the ratio per workload:

- every benchmark of `benches/envs.rs`, each run once (`--bench --test`
  with criterion's name filter) from the two `envs` bench binaries;
- whole training as `benches/train.rs` does it (the same agents and
  settings on four_rooms), at budgets small enough for callgrind, through
  the two `reach` binaries with one job and one compute thread.

    python3 benches/instructions.py \\
        --before-reach A/reach --before-envs A/envs-HASH \\
        --after-reach B/reach --after-envs B/envs-HASH

It needs valgrind. Counts include each process's start-up (reading the
script, building the maze), which is the same for both builds.
"""

import argparse
import os
import re
import subprocess
import sys
import tempfile

# the envs benches read `experiments/` from the repository's root
REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

TRAIN = r"""
use std::mazes::{four_rooms}
use std::rewards::{sparse}
env maze = grid_maze(four_rooms) {
  actions: nsew
  start: from_map
  goals: uniform_free
  max_steps: 100
}
agent dqn_sb3 {
  policy: dqn(hidden: [64, 64], batch: 100, buffer: 100_000, her: none, input: concat)
}
agent dqn_her {
  policy: dqn(hidden: [64, 64], batch: 100, buffer: 100_000, her: future(4), input: tilo)
}
agent ppo_sb3 {
  policy: ppo(hidden: [64, 64], activation: tanh, n_steps: 2048, batch: 64, epochs: 10)
}
agent a2c_sb3 {
  policy: a2c(hidden: [64, 64], activation: tanh, n_steps: 5)
}
env field = playground(40, 40) {
  motion: grid
  max_steps: 70
}
agent rgl {
  policy: dqn(hidden: [64, 64], lr: 1e-3, gamma: 0.95, tau: 1e-3, buffer: 100_000, batch: 100,
              updates_per_step: 2, her: future(4), relabel: rgl_ratio)
  pretrain: 20 episodes in field
  freeze: true
  planner: rgl(eta_node: 0.1, eta_edge: 0.2, eta_reach: 1.0,
               reach_steps: 50, explore_steps: 90, explore_range: 5,
               explore_patience: 8, explore_around: last_goal)
}
experiment train_dqn_sb3 { env: maze rewards: sparse agents: [dqn_sb3] seeds: [0] budget: 2_000 steps output: "dqn_sb3" }
experiment train_dqn_her { env: maze rewards: sparse agents: [dqn_her] seeds: [0] budget: 2_000 steps output: "dqn_her" }
experiment train_ppo_sb3 { env: maze rewards: sparse agents: [ppo_sb3] seeds: [0] budget: 4_096 steps output: "ppo_sb3" }
experiment train_a2c_sb3 { env: maze rewards: sparse agents: [a2c_sb3] seeds: [0] budget: 4_000 steps output: "a2c_sb3" }
experiment train_rgl {
  env: maze
  rewards: sparse
  agents: [rgl]
  seeds: [0]
  budget: 3_000 steps
  every 1_000 steps: evaluate accuracy(goals: 10)
  output: "rgl"
}
"""


def instructions(cmd, cwd):
    """Total instructions (callgrind's Ir) of one run of `cmd`."""
    with tempfile.NamedTemporaryFile(suffix=".callgrind") as out:
        env = dict(os.environ, RAYON_NUM_THREADS="1")
        done = subprocess.run(
            ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out.name}"] + cmd,
            cwd=cwd,
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
        if done.returncode != 0:
            sys.exit(f"{' '.join(cmd)} failed:\n{done.stderr[-3000:]}")
        # the count of the process started, not of any child it forks
        pid = re.search(r"==(\d+)== Command:", done.stderr)
        found = pid and re.search(rf"=={pid.group(1)}== Collected : (\d+)", done.stderr)
        if not found:
            sys.exit(f"no instruction count from callgrind:\n{done.stderr[-3000:]}")
        return int(found.group(1))


def bench_names(envs):
    listed = subprocess.run([envs, "--bench", "--list"], capture_output=True, text=True, check=True)
    return [line.rsplit(": ", 1)[0] for line in listed.stdout.splitlines() if line.endswith(": benchmark")]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    for side in ["before", "after"]:
        ap.add_argument(f"--{side}-reach", required=True)
        ap.add_argument(f"--{side}-envs", required=True)
    ap.add_argument("--only", help="run only the workloads whose name contains this")
    args = ap.parse_args()
    before = (os.path.abspath(args.before_reach), os.path.abspath(args.before_envs))
    after = (os.path.abspath(args.after_reach), os.path.abspath(args.after_envs))

    work = tempfile.mkdtemp(prefix="reach-instructions-")
    with open(os.path.join(work, "train.reach"), "w") as f:
        f.write(TRAIN)
    workloads = []
    for name in bench_names(before[1]):
        # criterion's filter is a regex: the exact name, anchored
        pattern = "^" + re.escape(name) + "$"
        workloads.append((f"envs: {name}", lambda b, p=pattern: [b[1], "--bench", "--test", p], REPO))
    for exp in ["dqn_sb3", "dqn_her", "ppo_sb3", "a2c_sb3", "rgl"]:
        workloads.append(
            (
                f"train: {exp}",
                lambda b, e=exp: [b[0], "run", "train.reach", "train_" + e, "--jobs", "1", "--no-plots", "-q", "--out", "out"],
                work,
            )
        )
    if args.only:
        workloads = [w for w in workloads if args.only in w[0]]

    print(f"instructions (callgrind Ir), before = {args.before_reach}, after = {args.after_reach}; cores: {os.cpu_count()}")
    ratios = []
    for name, cmd, cwd in workloads:
        b = instructions(cmd(before), cwd)
        a = instructions(cmd(after), cwd)
        ratios.append(a / b)
        print(f"{name:<48} before {b:>15,}  after {a:>15,}  after/before {a / b:.4f}", flush=True)
    worst = max(ratios)
    print(f"worst after/before: {worst:.4f}; geometric mean: {geomean(ratios):.4f}")


def geomean(xs):
    product = 1.0
    for x in xs:
        product *= x
    return product ** (1 / len(xs))


if __name__ == "__main__":
    main()
