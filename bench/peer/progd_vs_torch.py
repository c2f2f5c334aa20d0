#!/usr/bin/env python3
"""ProgD in C++ (`progd bench`) against its PyTorch twin (progd_torch.py) on the same scenes and weights.

For every scene size, `progd bench --export-inputs --save-weights` writes the synthetic scene's model inputs and
the weights once; then, round after round, the two implementations run interleaved (C++ 1 thread, torch 1
thread, C++ 2 threads, torch 2 threads), each reporting the median of its timed passes after a warm-up. The
table gives the median over rounds of those medians (and the spread over rounds), the peak resident memory of
each process, the CPU time per scenario (process CPU time of a pass, all threads: on a shared machine the steadier
figure), the model's GFLOP per scenario (from progd bench) and GFLOP/s against the single-thread GEMM ceiling
progd bench measures in the same run.

torch runs as a CPU user would run it: Debian's python3-torch on OpenBLAS, with OPENBLAS_CORETYPE and
OPENBLAS_L2_SIZE removed from its environment, intra-op threads = T, and the better of OMP_WAIT_POLICY
PASSIVE / ACTIVE at T = 2. Both run ONE scene on T threads (latency): C++ with `progd bench --threads T`
(intra-op threading of its large operations, dyngraph/parallel/intra_op.hpp), torch with its intra-op threads.
"% of GEMM" divides the achieved GFLOP/s by T times the single-thread GEMM ceiling.

Usage: progd_vs_torch.py --progd build/progd_reference/progd --out DIR [--rounds 3] [--repeat 10] [--quick]
"""
import argparse
import json
import os
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
PAPER = ("paper", 15, 6, 400)
SYNTHETIC = ("synthetic", 23, 21, 232)  # an average synthetic intersection case (bench_progd: 8 cases)
SCALING = [(f"lanes x{m}", 15, 6, 400 * m) for m in (2, 4, 8)] + [(f"agents {a}", a, 6, 400) for a in (30, 60)]


def run(cmd, env=None):
    """(parsed JSON of the last stdout line, peak RSS in MB) of one process."""
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, env=env, text=True)
    out = p.stdout.read()
    _, status, usage = os.wait4(p.pid, 0)
    if os.waitstatus_to_exitcode(status) != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed")
    return json.loads(out.strip().splitlines()[-1]), usage.ru_maxrss / 1024.0


def torch_env(wait_policy):
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")}
    env["OMP_WAIT_POLICY"] = wait_policy
    return env


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--progd", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--python", default=sys.executable)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--repeat", type=int, default=10)
    ap.add_argument("--quick", action="store_true", help="the paper-sized scene only")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    scenes = [PAPER] if a.quick else [PAPER, SYNTHETIC] + SCALING
    rows = []
    for name, agents, targets, lanes in scenes:
        size = ["--agents", str(agents), "--interesting", str(targets), "--lanes", str(lanes)]
        inputs, weights = os.path.join(a.out, f"{agents}_{targets}_{lanes}.inputs"), os.path.join(a.out, "weights")
        first, _ = run([a.progd, "bench", *size, "--repeat", "1", "--export-inputs", inputs, "--save-weights", weights])
        jobs = {"train": [False]} if name != PAPER[0] else {"train": [False, True]}
        for train in jobs["train"]:
            thread_counts = (1, 2)
            results = {}
            for _ in range(a.rounds):
                for t in thread_counts:
                    flag = ["--train"] if train else []
                    ours, ours_rss = run([a.progd, "bench", *size, "--threads", str(t), "--repeat", str(a.repeat),
                                          "--weights", weights, *flag])
                    results.setdefault(("C++", t), []).append((ours, ours_rss))
                    policies = ("PASSIVE", "ACTIVE") if t > 1 else ("PASSIVE",)
                    best = None
                    for policy in policies:
                        peer, peer_rss = run([a.python, os.path.join(HERE, "progd_torch.py"), "bench", "--inputs", inputs,
                                              "--weights", weights, "--threads", str(t), "--repeat", str(a.repeat),
                                              *flag], env=torch_env(policy))
                        peer["wait_policy"] = policy
                        if best is None or peer["median_ms"] < best[0]["median_ms"]:
                            best = (peer, peer_rss)
                    results.setdefault(("torch", t), []).append(best)
            for (impl, t), runs in results.items():
                medians = [r["median_ms"] for r, _ in runs]
                row = {"scene": name, "agents": agents, "targets": targets, "lanes": lanes, "impl": impl,
                       "threads": t, "train": train, "median_ms": statistics.median(medians),
                       "median_cpu_ms": statistics.median(r["median_cpu_ms"] for r, _ in runs),
                       "spread_ms": [min(medians), max(medians)], "peak_rss_mb": max(rss for _, rss in runs),
                       "gflop": first["gflop"] * (3 if train else 1), "gemm_gflops": first["gemm_gflops"]}
                if impl == "torch":
                    row["blas"] = runs[0][0].get("blas")
                    row["wait_policy"] = runs[0][0].get("wait_policy")
                rows.append(row)
                print(json.dumps(row), flush=True)
    with open(os.path.join(a.out, "results.json"), "w") as f:
        json.dump(rows, f, indent=1)
    print("\n| scene | step | threads | C++ ms | torch ms | torch / C++ | CPU ms C++ / torch | CPU torch / C++ | "
          "C++ GFLOP/s | % of GEMM | C++ MB | torch MB |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        if r["impl"] != "C++":
            continue
        peer = next(p for p in rows if p["impl"] == "torch" and p["scene"] == r["scene"] and p["threads"] == r["threads"]
                    and p["train"] == r["train"])
        rate = r["gflop"] / (r["median_ms"] * 1e-3)
        print(f"| {r['scene']} ({r['agents']}/{r['targets']}/{r['lanes']}) | {'train' if r['train'] else 'infer'} | "
              f"{r['threads']} | {r['median_ms']:.1f} ({r['spread_ms'][0]:.1f}-{r['spread_ms'][1]:.1f}) | "
              f"{peer['median_ms']:.1f} ({peer['spread_ms'][0]:.1f}-{peer['spread_ms'][1]:.1f}) | "
              f"{peer['median_ms'] / r['median_ms']:.2f} | {r['median_cpu_ms']:.0f} / {peer['median_cpu_ms']:.0f} | "
              f"{peer['median_cpu_ms'] / r['median_cpu_ms']:.2f} | {rate:.1f} | {100 * rate / (r['gemm_gflops'] * r['threads']):.0f} | "
              f"{r['peak_rss_mb']:.0f} | {peer['peak_rss_mb']:.0f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
