#!/usr/bin/env python3
"""ProgD against its PyTorch twin (bench/peer/progd_torch.py) on identical inputs and weights.

For every case of the group: progd_twin_reference writes the batch, the weights and the C++ outputs, loss terms
and parameter gradients; the twin runs forward, the loss and backward on the same files in float32. Pass
criteria (per tensor, relative to the largest magnitude of the twin's tensor):
  joint, coarse, marginal, logits     max |C++ - twin| <= 1e-4 max |twin|
  every loss term                     |C++ - twin| <= 1e-5 max(|twin|, 1)
  every parameter gradient            max |C++ - twin| <= 1e-3 max |twin|  (both exactly 0 if the twin's is 0)
  the selected mode k* of every scenario: equal.
A gradient that is zero in exact arithmetic (a bias added to every key of a softmax, the mode head's last bias
under the cross-entropy: both shift-invariant) is rounding noise on both sides; such a parameter (twin's largest
entry below VANISHING times the largest gradient entry of the model) passes if the C++ gradient is below that
floor as well.
Near-ties of a max aggregation: where the two largest messages of a (destination, channel) differ by less than
NEAR_TIE times the aggregation's largest message, but are not equal, float32 rounding decides which edge gets the
gradient, and the two sides may decide differently (ablation 6 on the generated scenes: a gap of 1.5e-8 where
the exact one, from the twin in float64, is 1.8e-9, a tenth of a float32 step, between two edges of different
lanes). Either edge is a valid subgradient. The same holds at the kink of a ReLU: a pre-activation within NEAR_TIE of
0, relative to the largest of its call, is a sum of terms far larger than itself, and float32 rounding decides its
sign (map_frame in the sanitized build, which has no FMA: a decoder message pre-activation of 5.3e-8 among values
up to 2.0 came out <= 0 in C++, dropping that edge from one channel's bias gradient, 1.6e-2 of its largest entry).
If only gradients fail and such near-ties exist (for max aggregation, between messages that differ elsewhere: rows
more than DISTINCT apart; swapping near-identical rows changes nothing), the twin's backward is repeated with one
of them at a time (the MAX_RETRIES smallest gaps of both kinds) sent the other way: a max's gradient to the
runner-up edge, a ReLU's through the other side of 0 (values unchanged); the case passes if one such routing meets
every gradient bound, and the routed near-ties are printed. Where several near-ties came out the other way (C++
with its products on OpenBLAS, cv_offsets: a max aggregation and two ReLUs, each alone leaving 2-8 of 140 failing
gradients, the three together every gradient within 1.9e-5), they are added greedily: each step routes the
candidate that leaves the fewest failing gradients, while that number falls, up to MAX_ROUTED near-ties.
Rounding of the twin's own float32 backward: where outputs and loss agree but gradients still fail, the twin is
run once more in float64 (the same inputs and weights, upcast) as the judge of exact arithmetic. The case passes
if every C++ gradient meets the same 1e-3 bound against the float64 gradients: then the float32 twin, not the C++
model, is the side that is off (the constant-velocity offsets at the interaction preset's sizes: the C++ float32
gradients agree with the float64 twin to 3e-6 where the float32 twin is off by up to 1.8e-2). The errors of both
float32 sides against the float64 twin are printed.
The files of a passing case are removed. Exit status 1 on any failure.
"""
import argparse
import importlib.util
import json
import math
import os
import subprocess
import sys

import torch

VANISHING = 1e-6
NEAR_TIE, DISTINCT, MAX_RETRIES, MAX_ROUTED = 1e-6, 1e-3, 8, 4
INTERACTION = {"preset": "interaction"}
GROUPS = {
    # the paper's model at the interaction preset's sizes, on generated and on real scenes
    "interaction": [
        ("synthetic", INTERACTION, "synthetic", 2),
        ("real", INTERACTION, "real", 2),
    ],
    # the ablations of the paper's Tables 4-5 and the map-frame geometry at the same sizes, and the small preset
    # (heads offset from constant velocity), generated scenes
    "ablations": [(f"ablation{a}", {"preset": "interaction", "ablation": a}, "synthetic", 2)
                  for a in (2, 3, 4, 6, 7, 8)]
    + [
        ("tau5", {"preset": "interaction", "steps_per_snapshot": 5}, "synthetic", 2),
        ("map_frame", {"preset": "interaction", "geometry": {"receiver_frame": False}}, "synthetic", 2),
        ("cv_offsets", {"preset": "interaction", "decoder": {"constant_velocity_offsets": True}}, "synthetic", 2),
        ("cv_offsets_map_frame", {"preset": "interaction", "geometry": {"receiver_frame": False},
                                  "decoder": {"constant_velocity_offsets": True}}, "synthetic", 2),
        ("small", {"preset": "small"}, "synthetic", 2),
    ],
}


def relative_error(ours, twin):
    scale = float(twin.abs().max()) if twin.numel() else 0.0
    diff = float((ours - twin).abs().max()) if twin.numel() else 0.0
    return diff / scale if scale > 0 else (0.0 if diff == 0 else float("inf"))


class Subgradients:
    """Wraps the twin's scatter_max and relu: counts their calls, records the consequential near-ties of each (see
    the module comment) and sends the gradient of the near-ties in `routed` the other way (values unchanged)."""

    def __init__(self, twin):
        self.plain_max, self.plain_relu = twin.scatter_max, twin.relu
        twin.scatter_max, twin.relu = self.scatter_max, self.relu
        self.reset()

    def reset(self, routed=()):
        self.routed, self.near_ties, self.calls = set(routed), [], {"max": 0, "relu": 0}

    def next_call(self, kind):
        call = self.calls[kind]
        self.calls[kind] += 1
        return call

    def scatter_max(self, messages, dst, n):
        call = self.next_call("max")
        out = self.plain_max(messages, dst, n)
        if messages.shape[0] == 0:
            return out
        with torch.no_grad():
            scale = float(messages.abs().max())
            index = dst[:, None].expand_as(messages)
            top = torch.zeros(n, messages.shape[1]).scatter_reduce(0, index, messages, "amax", include_self=False)
            at_top = messages == top[dst]
            runner_up = torch.full_like(top, -math.inf).scatter_reduce(
                0, index, messages.masked_fill(at_top, -math.inf), "amax", include_self=True)
            gap = top - runner_up
            near = (gap > 0) & (gap <= NEAR_TIE * scale)
        for d, ch in near.nonzero().tolist():
            edges = (dst == d).nonzero().reshape(-1)
            column = messages[edges, ch].detach()
            first, second = int(edges[column == top[d, ch]][0]), int(edges[column == runner_up[d, ch]][0])
            rows = messages[[first, second]].detach()
            if float((rows[0] - rows[1]).abs().max()) > DISTINCT * scale:
                key = ("max", call, d, ch)
                self.near_ties.append((float(gap[d, ch]) / scale, key))
                if key in self.routed:  # the same value, the gradient through the runner-up
                    def moving(e):  # zero in value, the message's gradient path
                        return messages[e, ch] - messages[e, ch].detach()
                    entry = (torch.tensor([d]), torch.tensor([ch]))
                    out = out + torch.zeros_like(out).index_put(entry, (moving(second) - moving(first)).reshape(1))
        return out

    def relu(self, x):
        call = self.next_call("relu")
        out = self.plain_relu(x)
        if x.numel() == 0:
            return out
        with torch.no_grad():
            scale = float(x.abs().max())
            near = (x != 0) & (x.abs() <= NEAR_TIE * scale)  # an exact 0 has gradient 0 on both sides
        for index in near.nonzero().tolist():
            entry = tuple(torch.tensor([i]) for i in index)
            value = x[entry]
            key = ("relu", call, tuple(index))
            self.near_ties.append((float(value.abs()) / scale, key))
            if key in self.routed:  # the same value, the gradient of the other side of 0
                side = -1.0 if float(value) > 0 else 1.0
                out = out + torch.zeros_like(out).index_put(entry, side * (value - value.detach()))
        return out


def describe(gap, key):
    if key[0] == "max":
        return (f"C++ routes the near-tie of max aggregation {key[1]} (destination {key[2]}, channel {key[3]}, gap "
                f"{gap:.2g} of its largest message) to the runner-up")
    return f"C++ puts ReLU {key[1]}'s input at {key[2]} ({gap:.2g} of its largest) on the other side of 0"


def run_twin(twin, routing, params, batch, routed=()):
    """The twin's outputs, loss terms and k* with the parameters' gradients of the total loss."""
    routing.reset(routed)
    for p in params.t.values():
        p.grad = None
    out = twin.forward(params, batch)
    terms, best = twin.loss(batch, out)
    terms["total"].backward()
    return out, terms, best


def route_near_ties(twin, routing, params, batch, ours, candidates, failing):
    """Greedily sends near-ties of `candidates` ((gap, key), smallest gaps first) the other way in the twin's
    backward, one more per step (the one that leaves the fewest failing gradients, if it leaves fewer than before),
    at most MAX_ROUTED of them: ([(gap, key)] routed, the worst gradient error) once every gradient meets its
    bound, else ([], None)."""
    routed = []
    while len(routed) < MAX_ROUTED:
        best = None
        for candidate in candidates:
            if candidate in routed:
                continue
            run_twin(twin, routing, params, batch, [key for _, key in routed + [candidate]])
            retry, error, _ = gradient_failures(ours, params)
            if not retry:
                return routed + [candidate], error
            if best is None or len(retry) < best[0]:
                best = (len(retry), candidate)
        if best is None or best[0] >= failing:
            return [], None
        failing = best[0]
        routed.append(best[1])
    return [], None


def twin_gradients_in_float64(twin, files):
    """The twin's parameter gradients of the total loss in float64 on the case's files (inputs and weights upcast)."""
    def upcast(tensors):
        return {k: (v.double() if v.is_floating_point() else v) for k, v in tensors.items()}
    torch.set_default_dtype(torch.float64)
    try:
        tensors, meta = twin.read_safetensors(files[0])
        weights, _ = twin.read_safetensors(files[1])
        batch, params = twin.Batch(upcast(tensors), json.loads(meta["config"])), twin.Params(upcast(weights))
        out = twin.forward(params, batch)
        terms, _ = twin.loss(batch, out)
        terms["total"].backward()
        return {n: (p.grad if p.grad is not None else torch.zeros_like(p)) for n, p in params.t.items()}
    finally:
        torch.set_default_dtype(torch.float32)


def gradient_failures(ours, params=None, grads=None):
    """(failures, worst relative error, names of vanishing gradients) of the C++ gradients against the twin's
    (the gradients of `params`, or `grads` by parameter name)."""
    if grads is None:
        grads = {n: (p.grad if p.grad is not None else torch.zeros_like(p)) for n, p in params.t.items()}
    grads = {n: g for n, g in grads.items() if "grad." + n in ours}
    floor = VANISHING * max(float(g.abs().max()) for g in grads.values())
    failures, worst, vanishing = [], 0.0, []
    for n, g in grads.items():
        mine = ours["grad." + n].reshape(g.shape).to(g.dtype)
        if float(g.abs().max()) < floor:  # zero in exact arithmetic: both sides must be rounding noise
            vanishing.append(n)
            if not float(mine.abs().max()) < floor:
                failures.append(f"grad.{n}: twin {float(g.abs().max()):.3g}, C++ {float(mine.abs().max()):.3g}, "
                                f"expected both below {floor:.3g}")
            continue
        error = relative_error(mine, g)
        worst = max(worst, error)
        if not error <= 1e-3:
            failures.append(f"grad.{n}: relative error {error:.3g} > 0.001")
    return failures, worst, vanishing


def check_case(twin, routing, reference, work, name, config, source, scenes):
    prefix = os.path.join(work, name)
    subprocess.run([reference, json.dumps(config), source, str(scenes), prefix], check=True)
    files = [prefix + s for s in (".inputs.safetensors", ".weights.safetensors", ".outputs.safetensors")]
    batch, params = twin.load(files[0], files[1])
    ours, _ = twin.read_safetensors(files[2])
    out, terms, best = run_twin(twin, routing, params, batch)
    near_ties = sorted(routing.near_ties)
    failures, worst = [], {}

    def expect(label, error, bound):
        worst[label.split(".")[0]] = max(worst.get(label.split(".")[0], 0.0), error)
        if not error <= bound:
            failures.append(f"{label}: relative error {error:.3g} > {bound:g}")

    for key in ("joint", "coarse", "marginal", "logits"):
        if (out[key] is None) != (key not in ours):
            failures.append(f"{key}: present on one side only")
        elif out[key] is not None:
            expect(key, relative_error(ours[key], out[key].detach()), 1e-4)
    for term, value in terms.items():
        mine = float(ours["loss." + term].reshape(-1)[0])
        expect("loss." + term, abs(mine - float(value)) / max(abs(float(value)), 1.0), 1e-5)
    if ours["best_mode"].tolist() != best:
        failures.append(f"best mode: C++ {ours['best_mode'].tolist()}, twin {best}")
    missing = [n for n in params.t if "grad." + n not in ours]
    if missing:
        failures.append(f"parameters without a C++ gradient: {missing[:5]}")
    gradients, worst["grad"], vanishing = gradient_failures(ours, params)
    twin32 = {n: (p.grad if p.grad is not None else torch.zeros_like(p)).double() for n, p in params.t.items()}
    routed_note = ""
    if gradients and not failures:  # outputs and loss agree: near-ties sent the other way?
        routed, error_routed = route_near_ties(twin, routing, params, batch, ours, near_ties[:MAX_RETRIES],
                                               len(gradients))
        if routed:
            gradients, worst["grad"] = [], error_routed
            routed_note = "".join("; " + describe(gap, key) for gap, key in routed)
    if gradients and not failures:  # the float32 twin's own rounding? exact arithmetic decides
        routing.reset()
        exact = twin_gradients_in_float64(twin, files)
        retry, error, _ = gradient_failures(ours, grads=exact)
        _, twin32_error, _ = gradient_failures({"grad." + n: g for n, g in twin32.items()}, grads=exact)
        routed_note = (f"; against the twin in float64: C++ gradients {error:.2e}, the float32 twin's {twin32_error:.2e}"
                       + ("" if retry else " (the float32 twin is the side that is off)"))
        if not retry:
            gradients, worst["grad"] = [], error
    failures += gradients
    summary = ", ".join(f"{k} {v:.2e}" for k, v in worst.items())
    print(f"{name}: {len(params.t)} parameters; worst relative errors: {summary}; {len(vanishing)} vanishing gradients"
          + (f" ({', '.join(vanishing)})" if len(vanishing) <= 6 else "") + routed_note)
    for f in failures[:20]:
        print(f"  FAIL {name} {f}")
    if not failures:
        for f in files:
            os.remove(f)
    return not failures


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--reference", required=True)
    ap.add_argument("--twin", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--group", choices=sorted(GROUPS), required=True)
    a = ap.parse_args()
    spec = importlib.util.spec_from_file_location("progd_torch", a.twin)
    twin = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(twin)
    torch.set_num_threads(1)
    os.makedirs(a.work, exist_ok=True)
    routing = Subgradients(twin)
    ok = [check_case(twin, routing, a.reference, a.work, *case) for case in GROUPS[a.group]]
    print(f"{sum(ok)} of {len(ok)} cases agree")
    return 0 if all(ok) else 1


if __name__ == "__main__":
    sys.exit(main())
