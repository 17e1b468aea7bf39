#!/usr/bin/env python3
"""Byte identity of every shipped experiment at a reduced budget.

Each `experiments/*.reach` is compiled with the given `reach` binary, its
experiments cut to one seed and a short budget (evaluations every 1,000
steps at most), and run one by one. The SHA-256 of each `metrics.csv` and
`episodes.csv` is printed as `SCRIPT EXPERIMENT FILE HASH`.

    benches/byte_identity.py --bin target/debug/reach --record benches/byte_identity.txt
    benches/byte_identity.py --bin target/debug/reach --check benches/byte_identity.txt

`--record` writes the table; `--check` runs again and compares it line by
line, exiting 1 on any difference. A refactoring that claims to change no
behaviour records the table before and checks it after, on one machine:
the learners' matrix products go through gemm, which picks its kernels by
the CPU's SIMD features, so another CPU can round differently. The table
was re-recorded on 2026-12-24 on a 2-core AMD EPYC with AVX-512 (after
`episodes.csv` gained its `end` column); its `metrics.csv` lines, but for the
`thin_walls` ones (whose RGL settings changed), equal the
earlier table's, recorded on a CPU of the same features. The
`rgl_generated` lines were re-recorded the same day when its experiments
gained the `rgl_travel` agent (an opt-in planner option, no default
changed), and the new `rgl_generated_long` script's were added. On
2026-12-24 (evening) all 112 earlier hashes were found unchanged after PPO's
fused step, the AVX-512 element-wise kernels and issue 18's merges, and the
`grid_worlds`, `pinball` and `sweep_small` scripts' 8 were added. On an AVX2-only
EPYC the `rgl_point` and `turtle` `metrics.csv` lines differ (8f8f…, 6d96…,
3132…), for the code before a change and after it alike. `--only SUBSTR`
checks the scripts whose name contains SUBSTR.
"""

import argparse
import hashlib
import pathlib
import re
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent
BUDGET = 6_000
SEED = 0


def shrink(ron: str) -> str:
    """The spec with every experiment cut to one seed and `BUDGET` steps."""
    ron = re.sub(r"budget_steps: \d+", f"budget_steps: {BUDGET}", ron)
    ron = re.sub(r"seeds: \[[^\]]*\]", f"seeds: [{SEED}]", ron)
    ron = re.sub(
        r"every_steps: (\d+)",
        lambda m: f"every_steps: {min(int(m.group(1)), 1_000)}",
        ron,
    )
    ron = re.sub(
        r"every_steps: Some\((\d+)\)",
        lambda m: f"every_steps: Some({min(int(m.group(1)), 1_000)})",
        ron,
    )
    return ron


def experiments(ron: str) -> list[str]:
    block = ron.split("experiments: {", 1)[1]
    return re.findall(r'^    "([^"]+)": Experiment\(', block, flags=re.M)


def table(binary: str, only: str | None = None) -> list[str]:
    lines = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        for script in sorted((ROOT / "experiments").glob("*.reach")):
            if only and only not in script.name:
                continue
            ron = subprocess.run(
                [binary, "compile", str(script)], check=True, capture_output=True, text=True
            ).stdout
            spec = tmp / f"{script.stem}.ron"
            spec.write_text(shrink(ron))
            for exp in experiments(ron):
                out = tmp / script.stem / exp.replace("::", "__")
                run = subprocess.run(
                    [binary, "run", str(spec), exp, "--out", str(out), "--no-plots", "--quiet"],
                    capture_output=True,
                    text=True,
                    cwd=ROOT,
                )
                if run.returncode != 0:
                    sys.stderr.write(run.stderr)
                    lines.append(f"{script.name} {exp} exit {run.returncode}")
                for name in ("metrics.csv", "episodes.csv"):
                    path = out / name
                    digest = hashlib.sha256(path.read_bytes()).hexdigest() if path.exists() else "missing"
                    lines.append(f"{script.name} {exp} {name} {digest}")
                    print(lines[-1], flush=True)
    return lines


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--bin", default=str(ROOT / "target/debug/reach"))
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--record", type=pathlib.Path)
    mode.add_argument("--check", type=pathlib.Path)
    parser.add_argument("--only", help="only the scripts whose file name contains this (not with --record)")
    args = parser.parse_args()
    if args.only and args.record:
        parser.error("--record writes the whole table: drop --only")
    lines = table(args.bin, args.only)
    if args.record:
        args.record.write_text("\n".join(lines) + "\n")
        return 0
    if args.check:
        want = args.check.read_text().splitlines()
        if args.only:
            want = [line for line in want if args.only in line.split(" ", 1)[0]]
        if want == lines:
            print(f"{len(lines)} of {len(want)} hashes identical")
            return 0
        for a, b in zip(want, lines):
            if a != b:
                print(f"before: {a}\nafter:  {b}")
        if len(want) != len(lines):
            print(f"before: {len(want)} lines, after: {len(lines)} lines")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
