#!/usr/bin/env python3
"""Instruction counts of two builds' env benchmarks, paired, under callgrind.

Wall time on a shared two-core machine moves by more than the 3 % a
refactoring may cost; the number of instructions a workload executes does
not (callgrind counts the same total twice for the same binary and input,
whatever else the machine runs). This script runs every benchmark of
`benches/envs.rs` once (`--bench --test` with criterion's name filter) from
a "before" and an "after" envs bench binary, one after the other in one
run, and prints the ratio per benchmark:

    python3 benches/instructions.py --before A/envs-HASH --after B/envs-HASH

It needs valgrind. Counts include each process's start-up (reading the
maps), which is the same for both builds. Whole training is not counted
here: a learner trains on its own compute thread, and under valgrind's
serialised threads 2,000 DQN steps took over ten minutes; `benches/train.rs`
is paired natively instead (both binaries alternately, three times).
"""

import argparse
import os
import re
import subprocess
import sys
import tempfile

# the envs benches read `experiments/` from the repository's root
REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))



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
    ap.add_argument("--before", required=True, help="the envs bench binary before")
    ap.add_argument("--after", required=True, help="the envs bench binary after")
    ap.add_argument("--only", help="run only the workloads whose name contains this")
    args = ap.parse_args()
    before, after = os.path.abspath(args.before), os.path.abspath(args.after)
    workloads = []
    for name in bench_names(before):
        # criterion's filter is a regex: the exact name, anchored
        pattern = "^" + re.escape(name) + "$"
        workloads.append((f"envs: {name}", lambda b, p=pattern: [b, "--bench", "--test", p], REPO))
    if args.only:
        workloads = [w for w in workloads if args.only in w[0]]

    print(f"instructions (callgrind Ir), before = {args.before}, after = {args.after}; cores: {os.cpu_count()}")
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
