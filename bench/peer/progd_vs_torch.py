#!/usr/bin/env python3
"""ProgD in C++ (`progd bench`) against its PyTorch twin (progd_torch.py) on the same scenes and weights.

Three tables, every figure measured with the two implementations interleaved (each C++ run directly followed by
the torch run of the same job, round after round):

  * inference on the paper-sized scene (15 agents, 6 to predict, 400 lane nodes) at 1 and 2 threads (and, without
    --quick, on a scene of the synthetic set's average size);
  * a training step (forward, loss, backward, gradient-norm clip, AdamW step) on the paper-sized scene at 1 and 2
    threads, and the wall and CPU time of its phases (forward + loss, backward, zeroing + clip + AdamW);
  * scaling at 1 thread: lane nodes x1, x2, x4, x8 (400 .. 3200, 15 agents, 6 to predict) and agents 15, 30, 60
    (6 to predict, 400 lane nodes), with the edge counts of the scene's graphs, the model's GFLOP per pass, the
    CPU ms per GFLOP of each size (flat if the cost grows linearly with the work) and a least-squares line of CPU
    time against size per series.

For every scene `progd bench --export-inputs` writes the model inputs once (and the weights, with the first scene);
both sides then read the same inputs and weights. Each run reports the median of its timed passes after a warm-up
and the median process CPU time of a pass (all threads; on a shared machine the figure the load disturbs least).
A table gives the median over rounds of those medians, the spread over rounds of the wall-time medians, the peak
resident memory of each process and the 1-minute load average seen during its runs. The number of passes of a run
falls with the scene's GFLOP (at least 3), so that every run takes about as long as one on the paper-sized scene.

torch runs as a CPU user would run it: Debian's python3-torch on OpenBLAS, with OPENBLAS_CORETYPE and
OPENBLAS_L2_SIZE removed from its environment, intra-op threads = T, OMP_WAIT_POLICY PASSIVE (--wait-policies
PASSIVE,ACTIVE also tries ACTIVE at T > 1 and keeps the faster per round). Both run ONE scene on T threads
(latency): C++ with `progd bench --threads T` (dyngraph/parallel/intra_op.hpp), torch with its intra-op threads.

Why the threads are pinned twice: torch.set_num_threads(T) sizes only torch's OpenMP pool. OpenBLAS's pthread
build (libopenblas0-pthread) starts one worker per core of its own when torch loads it and splits each large GEMM
over them, so "torch at 1 thread" ran on both cores (309 ms of CPU in 155 ms of wall on the quiet machine). torch's
environment therefore sets OPENBLAS_NUM_THREADS = OMP_NUM_THREADS = T, and progd_torch.py sets OpenBLAS's count
through its API as well. Each run is checked: the table shows each side's cores (CPU / wall over the timed passes)
and busy threads (those with 5 % or more of the process's CPU, sampled from /proc), and the script stops if a run
used clearly more than T cores, or more than one busy thread at T = 1.
"% of GEMM" divides the C++ model's GFLOP/s (wall) by T times the single-thread GEMM ceiling that progd bench
measures in the same run.

Usage: progd_vs_torch.py --progd build/progd_reference/progd --out DIR [--rounds 3] [--repeat 10] [--quick]
                         [--tables inference,training,scaling] [--wait-policies PASSIVE[,ACTIVE]]
  --quick: without the synthetic-set scene, 2 rounds and 5 passes unless given (a few minutes);
  --tables: measure only these tables.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
PAPER = ("paper", 15, 6, 400)
SYNTHETIC = ("synthetic", 23, 21, 232)  # an average synthetic intersection case (bench_progd: 8 cases)
LANE_SERIES = [(f"lanes x{m}", 15, 6, 400 * m) for m in (1, 2, 4, 8)]
AGENT_SERIES = [(f"agents {a}", a, 6, 400) for a in (15, 30, 60)]


def thread_cpu(pid):
    """CPU seconds (user + system) of each thread of process pid so far, by thread id (empty once it has ended)."""
    ticks = os.sysconf("SC_CLK_TCK")
    cpu = {}
    try:
        tids = os.listdir(f"/proc/{pid}/task")
    except FileNotFoundError:
        return cpu
    for tid in tids:
        try:
            with open(f"/proc/{pid}/task/{tid}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except (FileNotFoundError, ProcessLookupError):
            continue
        cpu[tid] = (int(fields[11]) + int(fields[12])) / ticks
    return cpu


def run(cmd, env=None):
    """(parsed JSON of the last stdout line, peak RSS in MB, 1-minute load average before the run). The JSON gains
    "busy_threads": how many of the process's threads used 5 % or more of its CPU time (sampled every 50 ms)."""
    load = os.getloadavg()[0]
    cpu = {}
    with tempfile.TemporaryFile("w+") as out:
        p = subprocess.Popen(cmd, stdout=out, env=env, text=True)
        while True:
            pid, status, usage = os.wait4(p.pid, os.WNOHANG)
            if pid:
                break
            cpu.update(thread_cpu(p.pid))
            time.sleep(0.05)
        p.returncode = os.waitstatus_to_exitcode(status)
        if p.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} failed")
        out.seek(0)
        result = json.loads(out.read().strip().splitlines()[-1])
    total = sum(cpu.values())
    result["busy_threads"] = sum(1 for c in cpu.values() if c >= 0.05 * total)
    return result, usage.ru_maxrss / 1024.0, load


def cores_used(result):
    """A run's CPU time per wall time over its timed passes (medians): about the number of cores it kept busy."""
    return result["median_cpu_ms"] / result["median_ms"]


def check_threads(side, result, threads):
    """Fails loudly if a run on `threads` threads clearly used more cores than that (or, at 1 thread, more than one
    thread did work): the comparison would no longer be like for like."""
    if cores_used(result) > threads + 0.1 or (threads == 1 and result["busy_threads"] > 1):
        raise RuntimeError(f"{side} at --threads {threads} used {cores_used(result):.2f} cores (CPU / wall) with "
                           f"{result['busy_threads']} busy threads")


def torch_env(wait_policy, threads):
    """torch's environment: OpenBLAS's own pthread pool and the OpenMP pool sized to `threads` before torch loads
    them (progd_torch.py sets both again through their APIs), OPENBLAS_CORETYPE and OPENBLAS_L2_SIZE removed."""
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")}
    env.update(OMP_WAIT_POLICY=wait_policy, OPENBLAS_NUM_THREADS=str(threads), OMP_NUM_THREADS=str(threads))
    return env


def size_args(agents, targets, lanes):
    return ["--agents", str(agents), "--interesting", str(targets), "--lanes", str(lanes)]


def summary(runs):
    """Median over rounds of a job's runs [(json, rss, load)] of one implementation."""
    medians = [r["median_ms"] for r, _, _ in runs]
    return {"median_ms": statistics.median(medians), "spread_ms": [min(medians), max(medians)],
            "median_cpu_ms": statistics.median(r["median_cpu_ms"] for r, _, _ in runs),
            "cores": statistics.median(cores_used(r) for r, _, _ in runs),
            "busy_threads": max(r["busy_threads"] for r, _, _ in runs),
            "peak_rss_mb": max(rss for _, rss, _ in runs), "load": [min(l for *_, l in runs), max(l for *_, l in runs)],
            "wait_policy": runs[0][0].get("wait_policy"), "blas": runs[0][0].get("blas"),
            "phases": {k: statistics.median(r["phases"][k] for r, _, _ in runs) for k in runs[0][0]["phases"]}
            if runs[0][0].get("phases") else None}


PHASES = ("forward", "backward", "update")


def print_phase_table(rows):
    print("\nWhere a training step's time goes (medians over rounds, wall ms / CPU ms): forward = forward pass and "
          "loss, backward = the backward pass, update = zeroing the gradients, the gradient-norm clip, the AdamW step\n")
    print("| threads | " + " | ".join(f"C++ {p}" for p in PHASES) + " | " + " | ".join(f"torch {p}" for p in PHASES) + " |")
    print("|---:|" + "---:|" * 6)
    for r in rows:
        if not r["train"] or r["scene"] != PAPER[0]:
            continue
        cells = [f"{side['phases'][p + '_ms']:.1f} / {side['phases'][p + '_cpu_ms']:.1f}"
                 for side in (r["C++"], r["torch"]) for p in PHASES]
        print(f"| {r['threads']} | " + " | ".join(cells) + " |")


def fit_line(xs, ys):
    """Least-squares (intercept, slope) of ys against xs and the largest |residual| / y."""
    mx, my = statistics.fmean(xs), statistics.fmean(ys)
    slope = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)
    intercept = my - slope * mx
    return intercept, slope, max(abs(y - intercept - slope * x) / y for x, y in zip(xs, ys))


def ms(s):
    return f"{s['median_ms']:.1f} ({s['spread_ms'][0]:.1f}-{s['spread_ms'][1]:.1f})"


def load_range(*summaries):
    lo, hi = min(s["load"][0] for s in summaries), max(s["load"][1] for s in summaries)
    return f"{lo:.1f}-{hi:.1f}"


def print_step_table(rows, train):
    step = "Training step (forward, loss, backward, gradient-norm clip, AdamW step)" if train else "Inference"
    print(f"\n{step}, one scene on T threads; ms per scenario, median over rounds (spread of the rounds' medians)\n")
    print("cores = CPU / wall of the timed passes, (busy threads) = the process's threads with 5 % or more of its CPU\n")
    print("| scene | threads | C++ ms | C++ CPU ms | torch ms | torch CPU ms | torch / C++ | CPU torch / C++ | "
          "C++ cores | torch cores | C++ GFLOP/s | % of GEMM | C++ MB | torch MB | load |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        if r["train"] != train or r["scene"] not in (PAPER[0], SYNTHETIC[0]):
            continue
        c, t = r["C++"], r["torch"]
        rate = r["gflop"] / (c["median_ms"] * 1e-3)
        print(f"| {r['scene']} ({r['agents']}/{r['targets']}/{r['lanes']}) | {r['threads']} | {ms(c)} | "
              f"{c['median_cpu_ms']:.1f} | {ms(t)} | {t['median_cpu_ms']:.1f} | {t['median_ms'] / c['median_ms']:.2f} | "
              f"{t['median_cpu_ms'] / c['median_cpu_ms']:.2f} | {c['cores']:.2f} ({c['busy_threads']}) | "
              f"{t['cores']:.2f} ({t['busy_threads']}) | {rate:.1f} | "
              f"{100 * rate / (r['gemm_gflops'] * r['threads']):.0f} | {c['peak_rss_mb']:.0f} | {t['peak_rss_mb']:.0f} | "
              f"{load_range(c, t)} |")


def print_scaling_table(rows, series):
    print("\nScaling at 1 thread (inference): lane graph = its edges (4 road relations), fusion = agent->agent / "
          "lane->agent candidate edges of the FusionGCN's graph, decoder = agent->agent / lane->agent edges over "
          "its snapshots\n")
    print("| series | agents/interesting/lanes | edges: lane graph, fusion, decoder | GFLOP | C++ ms | C++ CPU ms | "
          "C++ CPU ms / GFLOP | torch ms | torch CPU ms | torch CPU ms / GFLOP | torch / C++ | CPU torch / C++ | load |")
    print("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name, scenes in series:
        for scene in scenes:
            r = next(r for r in rows if r["scene"] == scene[0] and not r["train"] and r["threads"] == 1)
            c, t, e = r["C++"], r["torch"], r["edges"]
            fusion, decoder = e["fusion_graph"], e["decoder_snapshots"]
            edges = (f"{sum(e['lane_graph'].values())}, {fusion['agent->near->agent']} / "
                     f"{fusion['lane->candidate->agent']}, {decoder['agent->near->agent']} / "
                     f"{decoder['lane->candidate->agent']}")
            print(f"| {name} | {r['agents']}/{r['targets']}/{r['lanes']} | {edges} | {r['gflop']:.2f} | {ms(c)} | "
                  f"{c['median_cpu_ms']:.1f} | {c['median_cpu_ms'] / r['gflop']:.2f} | {ms(t)} | "
                  f"{t['median_cpu_ms']:.1f} | {t['median_cpu_ms'] / r['gflop']:.2f} | "
                  f"{t['median_ms'] / c['median_ms']:.2f} | {t['median_cpu_ms'] / c['median_cpu_ms']:.2f} | "
                  f"{load_range(c, t)} |")
    print()
    for name, scenes, unit, size in series_fits(series):
        picked = [next(r for r in rows if r["scene"] == s[0] and not r["train"] and r["threads"] == 1) for s in scenes]
        xs = [size(r) for r in picked]
        for label, ys in (("GFLOP", [r["gflop"] for r in picked]),
                          ("C++ CPU ms", [r["C++"]["median_cpu_ms"] for r in picked]),
                          ("torch CPU ms", [r["torch"]["median_cpu_ms"] for r in picked])):
            a, b, worst = fit_line(xs, ys)
            print(f"{name}: {label} = {a:.2f} + {b:.3f} per {unit} (largest deviation from the line {100 * worst:.1f} %)")


def series_fits(series):
    units = {"lanes": ("400 lane nodes", lambda r: r["lanes"] / 400), "agents": ("15 agents", lambda r: r["agents"] / 15)}
    return [(name, scenes, *units[name]) for name, scenes in series]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--progd", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--python", default=sys.executable)
    ap.add_argument("--rounds", type=int, help="rounds of interleaved runs (default 3, --quick 2)")
    ap.add_argument("--repeat", type=int, help="timed passes per run on the paper-sized scene (default 10, --quick 5)")
    ap.add_argument("--wait-policies", default="PASSIVE", help="torch's OMP_WAIT_POLICY values tried at T > 1")
    ap.add_argument("--quick", action="store_true", help="without the synthetic-set scene, fewer rounds and passes")
    ap.add_argument("--tables", default="inference,training,scaling", help="which tables to measure")
    a = ap.parse_args()
    rounds = a.rounds or (2 if a.quick else 3)
    repeat = a.repeat or (5 if a.quick else 10)
    policies = a.wait_policies.split(",")
    os.makedirs(a.out, exist_ok=True)
    weights = os.path.join(a.out, "weights")
    series = [("lanes", LANE_SERIES), ("agents", AGENT_SERIES)]
    # The scenes by size, each with the names it has in the tables (the paper-sized scene is also lanes x1 and
    # agents 15) and its inputs, exported once.
    scenes = {}
    tables = a.tables.split(",")
    wanted = [PAPER] + ([SYNTHETIC] if "inference" in tables and not a.quick else [])
    for scene in wanted + (LANE_SERIES + AGENT_SERIES if "scaling" in tables else []):
        key = tuple(scene[1:])
        if key in scenes:
            scenes[key]["names"].append(scene[0])
            continue
        inputs = os.path.join(a.out, "{}_{}_{}.inputs".format(*key))
        keep = ["--weights", weights] if scenes else ["--save-weights", weights]
        first, _, _ = run([a.progd, "bench", *size_args(*key), "--repeat", "1", "--export-inputs", inputs, *keep])
        scenes[key] = {"names": [scene[0]], "inputs": inputs, "first": first}
    paper, synthetic = PAPER[1:], SYNTHETIC[1:]
    jobs = []
    if "inference" in tables:
        jobs += [(key, False, t) for key in (paper, synthetic) if key in scenes for t in (1, 2)]
    if "training" in tables:
        jobs += [(paper, True, t) for t in (1, 2)]
    if "scaling" in tables:
        jobs += [(key, False, 1) for key in scenes if key != synthetic and (key, False, 1) not in jobs]
    paper_gflop = scenes[paper]["first"]["gflop"]
    results = {}
    for _ in range(rounds):
        for key, train, t in jobs:
            s = scenes[key]
            gflop = s["first"]["gflop"] * (3 if train else 1)
            passes = str(max(3, round(repeat * paper_gflop / gflop)))
            flag = ["--train"] if train else []
            ours = run([a.progd, "bench", *size_args(*key), "--threads", str(t), "--repeat", passes, "--weights", weights, *flag])
            check_threads("C++", ours[0], t)
            best = None
            for policy in (policies if t > 1 else ["PASSIVE"]):
                peer = run([a.python, os.path.join(HERE, "progd_torch.py"), "bench", "--inputs", s["inputs"],
                            "--weights", weights, "--threads", str(t), "--repeat", passes, *flag], env=torch_env(policy, t))
                check_threads("torch", peer[0], t)
                peer[0]["wait_policy"] = policy
                if best is None or peer[0]["median_ms"] < best[0]["median_ms"]:
                    best = peer
            results.setdefault((key, train, t), {"C++": [], "torch": []})
            results[(key, train, t)]["C++"].append(ours)
            results[(key, train, t)]["torch"].append(best)
            print(json.dumps({"agents": key[0], "targets": key[1], "lanes": key[2], "train": train, "threads": t,
                              "C++": ours[0]["median_ms"], "torch": best[0]["median_ms"]}), flush=True)
    rows = []
    for (key, train, t), runs in results.items():
        s = scenes[key]
        for name in s["names"]:
            rows.append({"scene": name, "agents": key[0], "targets": key[1], "lanes": key[2], "train": train,
                         "threads": t, "gflop": s["first"]["gflop"] * (3 if train else 1),
                         "gemm_gflops": statistics.median(r["gemm_gflops"] for r, _, _ in runs["C++"]),
                         "products": runs["C++"][0][0]["products"],
                         "edges": s["first"]["edges"],
                         "C++": summary(runs["C++"]), "torch": summary(runs["torch"])})
    with open(os.path.join(a.out, "results.json"), "w") as f:
        json.dump(rows, f, indent=1)
    print(f"\n{rounds} rounds, {repeat} timed passes per run on the paper-sized scene; C++ products on "
          f"{rows[0]['products']}, torch on {rows[0]['torch']['blas']}, OMP_WAIT_POLICY {a.wait_policies} at T > 1")
    if "inference" in tables:
        print_step_table(rows, train=False)
    if "training" in tables:
        print_step_table(rows, train=True)
        print_phase_table(rows)
    if "scaling" in tables:
        print_scaling_table(rows, series)
    return 0


if __name__ == "__main__":
    sys.exit(main())
