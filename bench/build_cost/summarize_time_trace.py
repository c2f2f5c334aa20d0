#!/usr/bin/env python3
"""Summarises a Clang -ftime-trace JSON file: time per phase, the headers that cost most to parse (inclusive,
counted at their outermost inclusion), the templates whose instantiation costs most (outermost instantiations,
summed per template with the arguments stripped) and the functions that cost most to optimise.

usage: summarize_time_trace.py TRACE.json [--top N]
"""
import collections
import json
import re
import subprocess
import sys


def template_name(detail):
    """`dyngraph::ad::matmul<float>` -> `dyngraph::ad::matmul`: one row per template, not per argument list."""
    out, depth = [], 0
    for ch in detail:
        if ch == "<":
            depth += 1
        elif ch == ">":
            depth -= 1
        elif depth == 0:
            out.append(ch)
    return "".join(out)


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    top = int(sys.argv[sys.argv.index("--top") + 1]) if "--top" in sys.argv else 15
    events = [e for e in json.load(open(sys.argv[1]))["traceEvents"] if e.get("ph") == "X"]
    totals = {e["name"][len("Total "):]: e["dur"] / 1e6 for e in events if e["name"].startswith("Total ")}
    print("phase                                  seconds")
    for name in ("ExecuteCompiler", "Frontend", "Source", "InstantiateFunction", "InstantiateClass",
                 "PerformPendingInstantiations", "Backend", "OptModule", "CodeGenPasses", "OptFunction"):
        if name in totals:
            print(f"{name:38s} {totals[name]:7.2f}")

    # Source events nest; keep the outermost inclusion of each header (its inclusive cost).
    sources = sorted((e for e in events if e["name"] == "Source"), key=lambda e: (e["ts"], -e["dur"]))
    header_cost = collections.Counter()
    open_until = -1
    for e in sources:
        if e["ts"] >= open_until:
            header_cost[e["args"]["detail"]] += e["dur"] / 1e6
            open_until = e["ts"] + e["dur"]
    print(f"\ntop {top} directly included headers by parse time (inclusive), seconds")
    for name, sec in header_cost.most_common(top):
        print(f"{sec:7.2f}  {re.sub(r'^.*?/include/', '', name)}")

    # Instantiations nest too: count each outermost one (its inclusive cost) under its template's name, so the
    # rows do not overlap.
    inst = sorted((e for e in events if e["name"] in ("InstantiateFunction", "InstantiateClass")),
                  key=lambda e: (e["ts"], -e["dur"]))
    inst_cost = collections.Counter()
    open_until = -1
    for e in inst:
        if e["ts"] >= open_until:
            inst_cost[template_name(e["args"]["detail"])] += e["dur"] / 1e6
            open_until = e["ts"] + e["dur"]
    print(f"\ntop {top} templates by instantiation time (outermost instantiations, inclusive), seconds")
    for name, sec in inst_cost.most_common(top):
        print(f"{sec:7.2f}  {name[:150]}")

    opt = collections.Counter()
    for e in events:
        if e["name"] == "OptFunction":
            opt[e["args"]["detail"]] += e["dur"] / 1e6
    names = list(opt)
    try:  # demangle when binutils is there
        out = subprocess.run(["c++filt"], input="\n".join(names), capture_output=True, text=True, check=True)
        pretty = dict(zip(names, out.stdout.splitlines()))
    except (OSError, subprocess.CalledProcessError):
        pretty = {n: n for n in names}
    print(f"\ntop {top} functions by optimisation time, seconds")
    for name, sec in opt.most_common(top):
        print(f"{sec:7.2f}  {template_name(pretty[name])[:150]}")


if __name__ == "__main__":
    main()
