"""reach's learner benches and their JAX anchors, measured one after the other on this host, in one
sitting: the only way a ratio between them means anything (issue 25).

    python3 -m venv target/anchors && target/anchors/bin/pip install jax optax
    python3 benches/side_by_side.py            # runs `cargo bench --bench learn`, then the anchors

JAX runs with its default threading (both cores); reach's rows say their compute threads (`t1`
is what a run uses: one learner per core).

Prints the host (CPU model, flags, cores, load average), reach's criterion medians, the anchors'
medians (each the median of its timed trials), their ratios, and the FLOP bound the bench computes
from this host's measured single-core gemm rate. Run it on a quiet machine: under load the XLA
runtime slows far more than reach does (seen here: 12x at a load average of 9)."""
import glob, json, os, re, subprocess, sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PY = os.path.join(ROOT, "target", "anchors", "bin", "python")
SB3 = os.path.join(ROOT, "target", "anchors-sb3", "bin", "python")

def host():
    info = open("/proc/cpuinfo").read()
    model = re.search(r"model name\s*:\s*(.*)", info)
    flags = re.search(r"flags\s*:\s*(.*)", info)
    have = [f for f in ("avx2", "fma", "avx512f", "avx512vl", "avx512_bf16") if flags and f in flags.group(1).split()]
    return f"{model.group(1) if model else '?'}; {os.cpu_count()} cores; flags {' '.join(have)}; load {os.getloadavg()[0]:.2f}"

def reach_bench(filters):
    out = subprocess.run(["cargo", "bench", "--locked", "--bench", "learn", "--", *filters],
                         cwd=ROOT, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(out.stdout + out.stderr)
    medians = {}
    for path in glob.glob(os.path.join(ROOT, "target", "criterion", "**", "new", "benchmark.json"), recursive=True):
        bench = json.load(open(path))
        est = json.load(open(os.path.join(os.path.dirname(path), "estimates.json")))
        medians[bench["full_id"]] = est["median"]["point_estimate"] / 1e3  # ns -> us
    bound = re.search(r"FLOP bound is ([0-9.]+) us", out.stderr)
    rate = re.search(r"gemm rate .*?: ([0-9.]+) GFLOP/s; at a layer's shape .*?: ([0-9.]+) GFLOP/s", out.stderr)
    return medians, float(bound.group(1)) if bound else None, " / ".join(rate.groups()) if rate else "?"

def anchor(script, *flags, py=PY):
    if not os.path.exists(py):
        return {}
    out = subprocess.run([py, os.path.join(ROOT, "benches", "anchors", script), *flags],
                         capture_output=True, text=True)
    return {k: float(v) for k, v in re.findall(r"^(\w+_(?:us|per_s)) ([0-9.]+)$", out.stdout, re.M)}

def train_bench():
    out = subprocess.run(["cargo", "bench", "--locked", "--bench", "train"], cwd=ROOT, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(out.stdout + out.stderr)
    rates = {a: float(r) for a, r in re.findall(r"^\s*(\w+): median\s+([0-9.]+) env steps/s", out.stdout, re.M)}
    rgl = re.search(r"rgl: median ([0-9.]+) s per seed.*", out.stdout)
    turtle = re.search(r"turtle: median ([0-9.]+) env steps/s a job.*", out.stdout)
    return rates, (rgl.group(0) if rgl else "rgl: not run") + "\n" + (turtle.group(0) if turtle else "turtle: not run")

def main():
    print(f"host: {host()}")
    medians, bound, rate = reach_bench(["dqn_step|dqn_update|forward1|sac_update|ppo_update"])
    print(f"load after reach's benches: {os.getloadavg()[0]:.2f}")
    jax = {**anchor("bench_jax_dqn.py"), **anchor("bench_jax_sac.py"), **anchor("bench_jax_ppo.py")}
    print(f"load after the anchors: {os.getloadavg()[0]:.2f}")
    print(f"single-core gemm rate (512^3 / 100x64x64) {rate} GFLOP/s; DQN update FLOP bound {bound} us\n")
    rows = [
        ("DQN update (no Double, fixed batch)", "dqn_step/anchor 4-64-64-4 batch 100, fixed batch t1", "jax_dqn_update_us"),
        ("DQN update incl. replay draw + HER (Double)", "dqn_update/4-64-64-4 batch 100 t1", None),
        ("forward, 1,000 inputs (1 thread)", "forward1000/fast t1", "jax_fwd1000_us"),
        ("forward, 1,000 inputs (2 threads)", "forward1000/fast t2", "jax_fwd1000_us"),
        ("forward, 1 input", "forward1/fast t1", "jax_fwd1_us"),
        ("SAC update 64-64-64, batch 100 (incl. draw)", "sac_update/64-64-64 batch 100 t1", "jax_sac_update_us"),
        ("SAC update (2 threads)", "sac_update/64-64-64 batch 100 t2", "jax_sac_update_us"),
        ("PPO update 2,048 x 10 epochs, minibatch 64", "ppo/ppo_update/2048 steps, 10 epochs, minibatch 64 t1", "jax_ppo_update_us"),
    ]
    print("| workload | reach median (us) | JAX jit (us) | reach / JAX | reach / FLOP bound |")
    print("| --- | --- | --- | --- | --- |")
    for label, name, key in rows:
        r = medians.get(name)
        j = jax.get(key) if key else None
        ratio = f"{r / j:.2f}" if r and j else "-"
        fb = f"{r / bound:.2f}" if r and bound and name.startswith("dqn_step") else "-"
        print(f"| {label} | {r:.1f} | {j if j else '-'} | {ratio} | {fb} |" if r else f"| {label} | not run | | | |")
    rates, rgl = train_bench()
    sb3 = anchor("bench_sb3.py", py=SB3)
    print(f"\nload after the training benches and SB3: {os.getloadavg()[0]:.2f}")
    print("\n| training, four_rooms, 1 job | reach (env steps/s) | SB3, same host | reach / SB3 |")
    print("| --- | --- | --- | --- |")
    for agent, key in [("dqn_sb3", "sb3_dqn_steps_per_s"), ("dqn_her", None), ("ppo_sb3", "sb3_ppo_steps_per_s"), ("a2c_sb3", None)]:
        r, a = rates.get(agent), sb3.get(key) if key else None
        print(f"| {agent} | {r:.0f} | {a:.0f} | {r / a:.1f}x |" if r and a else f"| {agent} | {r:.0f} | - | - |" if r else f"| {agent} | not run | | |")
    print(f"\n{rgl.strip()}")

if __name__ == "__main__":
    main()
