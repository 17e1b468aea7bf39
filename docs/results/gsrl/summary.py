"""Median and 60 % band (20th-80th percentile, linear) of goal_rate over seeds,
per agent and step, from a reach run's metrics.csv (standard library only).

    python3 docs/results/gsrl/summary.py docs/results/gsrl/u_maze_short/metrics.csv
"""
import csv
import sys
from collections import defaultdict


def percentile(xs, q):
    xs = sorted(xs)
    if len(xs) == 1:
        return xs[0]
    pos = q * (len(xs) - 1)
    lo = int(pos)
    hi = min(lo + 1, len(xs) - 1)
    return xs[lo] + (xs[hi] - xs[lo]) * (pos - lo)


def main(path):
    rates = defaultdict(dict)
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            if row["metric"] == "goal_rate":
                rates[(row["agent"], int(row["step"]))][int(row["seed"])] = float(row["value"])
    print("| agent | step | seeds | median | 60 % band | per seed |")
    print("| --- | ---: | ---: | ---: | --- | --- |")
    for (agent, step) in sorted(rates, key=lambda k: (k[0], k[1])):
        by_seed = rates[(agent, step)]
        xs = list(by_seed.values())
        seeds = " ".join(f"{by_seed[s]:.2f}" for s in sorted(by_seed))
        print(
            f"| {agent} | {step} | {len(xs)} | {percentile(xs, 0.5):.2f} | "
            f"{percentile(xs, 0.2):.2f}-{percentile(xs, 0.8):.2f} | {seeds} |"
        )


if __name__ == "__main__":
    main(sys.argv[1])
