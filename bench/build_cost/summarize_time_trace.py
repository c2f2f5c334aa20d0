#!/usr/bin/env python3
"""Summarises a Clang -ftime-trace JSON file: time per phase, the headers that cost most to parse (inclusive,
counted at their outermost inclusion), the templates whose instantiation costs most (outermost instantiations,
summed per template with the arguments stripped), the functions that cost most to optimise, and per function
(template and parameter lists stripped, so the instantiations and overloads of one name are one row) what it
costs in every phase the trace attributes to a function: instantiating it (self time, without the templates it
instantiates in turn), generating its IR ("CodeGen Function") and optimising it (every LLVM pass run on it or on
one of its loops), with the same rows summed per namespace. Machine code generation ("CodeGenPasses") and the
inliner's per-SCC work are not attributed to functions by the trace; their totals are printed. Events shorter
than the trace's granularity are not in it: trace with `-ftime-trace-granularity=50` (microseconds) or less for
the per-function view.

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


def function_key(name):
    """`ns::f<float>(int) const` and the trace's other spellings of it -> `ns::f`: lambdas become `{lambda}`."""
    name = re.sub(r"\(lambda at [^)]*\)", "{lambda}", name)
    name = re.sub(r"\{lambda\([^{}]*\)#\d+\}", "{lambda}", name)
    out, depth = [], 0
    for i, ch in enumerate(name):
        if ch in "<(":
            if depth == 0 and ch == "(" and "".join(out).endswith("operator") and name[i:i + 2] == "()":
                out.append("()")
            depth += 1
        elif ch in ">)":
            depth = max(depth - 1, 0)
        elif depth == 0:
            out.append(ch)
    name = re.sub(r"\s+const\b", "", "".join(out)).strip()
    return name.split(" ")[-1]  # without the return type that c++filt prints for templates


def demangled(names):
    names = list(names)
    try:  # demangle when binutils is there
        out = subprocess.run(["c++filt"], input="\n".join(names), capture_output=True, text=True, check=True)
        return dict(zip(names, out.stdout.splitlines()))
    except (OSError, subprocess.CalledProcessError):
        return {n: n for n in names}


def self_times(events):
    """Each event's duration minus its children's (events of one thread nest), with its parent's index."""
    order = sorted(range(len(events)), key=lambda i: (events[i]["tid"], events[i]["ts"], -events[i]["dur"]))
    self_time, parent, stack = [e["dur"] for e in events], [None] * len(events), []
    for i in order:
        e = events[i]
        while stack and (events[stack[-1]]["tid"] != e["tid"] or
                         events[stack[-1]]["ts"] + events[stack[-1]]["dur"] <= e["ts"]):
            stack.pop()
        if stack:
            parent[i] = stack[-1]
            self_time[stack[-1]] -= e["dur"]
        stack.append(i)
    return self_time, parent


def per_function(events, top):
    """Per function: instantiation (self), IR generation and optimisation seconds, largest total first."""
    self_time, parent = self_times(events)
    frontend_phase = {"InstantiateFunction": "instantiate", "CodeGen Function": "irgen"}
    source_file = {e["args"].get("detail") for e in events if e["name"] == "OptModule"}
    in_backend = [False] * len(events)
    for i in sorted(range(len(events)), key=lambda i: (events[i]["tid"], events[i]["ts"], -events[i]["dur"])):
        in_backend[i] = events[i]["name"] == "Backend" or (parent[i] is not None and in_backend[parent[i]])

    def function_of(i):
        """The function the optimisation event i (or the nearest enclosing one) runs on, or None."""
        while i is not None:
            detail = events[i].get("args", {}).get("detail", "")
            # Machine code passes ("RunPass", under the function's "OptFunction") name the pass, not the function.
            if events[i]["name"] not in ("RunPass", "RunLoopPass") and \
                    re.fullmatch(r"[A-Za-z_][\w.$]*", detail) and detail not in source_file:
                return detail
            i = parent[i]
        return None

    cost = collections.defaultdict(collections.Counter)
    unattributed = collections.Counter()
    for i, e in enumerate(events):
        sec = self_time[i] / 1e6
        if e["name"] in frontend_phase:
            cost[("plain", e["args"]["detail"])][frontend_phase[e["name"]]] += sec
        elif in_backend[i]:
            name = function_of(i)
            if name is None:
                outer = [events[j]["name"] for j in ancestors(parent, i)]
                unattributed[next((n for n in ("CodeGenPasses", "InlinerPass") if n in outer or e["name"] == n),
                                  e["name"])] += sec
            else:
                cost[("mangled", name)]["optimise"] += sec
    pretty = demangled(n for kind, n in cost if kind == "mangled")
    rows = collections.defaultdict(collections.Counter)
    for (kind, name), c in cost.items():
        rows[function_key(pretty[name] if kind == "mangled" else name)].update(c)
    columns = ("instantiate", "irgen", "optimise")
    total = {name: sum(c[k] for k in columns) for name, c in rows.items()}
    print(f"\ntop {top} functions by total time (instantiate self + IR generation + optimisation), seconds")
    print(f"{'total':>7s} {'inst':>6s} {'irgen':>6s} {'opt':>6s}  function")
    for name in sorted(total, key=total.get, reverse=True)[:top]:
        c = rows[name]
        print(f"{total[name]:7.2f} {c['instantiate']:6.2f} {c['irgen']:6.2f} {c['optimise']:6.2f}  {name[:120]}")
    by_namespace = collections.Counter()
    for name, sec in total.items():
        parts = [p for p in name.split("::") if p]
        by_namespace["::".join(parts[:2] if parts[:1] == ["dyngraph"] and len(parts) > 2 else parts[:1])] += sec
    sums = {k: sum(c[k] for c in rows.values()) for k in columns}
    print(f"{sum(total.values()):7.2f} {sums['instantiate']:6.2f} {sums['irgen']:6.2f} {sums['optimise']:6.2f}  "
          f"(all {len(rows)} functions)")
    print(f"\ntop {top} namespaces (dyngraph's by module) by the same total, seconds")
    for name, sec in by_namespace.most_common(top):
        print(f"{sec:7.2f}  {name}")
    print("not attributed to a function: " +
          ", ".join(f"{k} {v:.2f} s" for k, v in unattributed.most_common()))


def ancestors(parent, i):
    while parent[i] is not None:
        i = parent[i]
        yield i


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
    pretty = demangled(opt)
    print(f"\ntop {top} functions by optimisation time, seconds")
    for name, sec in opt.most_common(top):
        print(f"{sec:7.2f}  {template_name(pretty[name])[:150]}")

    per_function(events, top)


if __name__ == "__main__":
    main()
