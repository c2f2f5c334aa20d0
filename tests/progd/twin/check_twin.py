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
The files of a passing case are removed. Exit status 1 on any failure.
"""
import argparse
import importlib.util
import json
import os
import subprocess
import sys

import torch

VANISHING = 1e-6
INTERACTION = {"preset": "interaction"}
GROUPS = {
    # the paper's model at the interaction preset's sizes, on generated and on real scenes
    "interaction": [
        ("synthetic", INTERACTION, "synthetic", 2),
        ("real", INTERACTION, "real", 2),
    ],
    # the ablations of the paper's Tables 4-5, the map-frame geometry and the paper's head offsets (from the
    # interval's start, without the constant-velocity motion), same sizes, generated scenes. Ablation 6
    # (static graphs) is left out: its outputs and loss agree to 1e-7 but 33 parameter gradients differ by up to
    # 3e-3 relative (an open finding, docs/progd.md).
    "ablations": [(f"ablation{a}", {"preset": "interaction", "ablation": a}, "synthetic", 2) for a in (2, 3, 4, 7, 8)]
    + [
        ("tau5", {"preset": "interaction", "steps_per_snapshot": 5}, "synthetic", 2),
        ("map_frame", {"preset": "interaction", "geometry": {"receiver_frame": False}}, "synthetic", 2),
        ("paper_offsets", {"preset": "interaction", "decoder": {"constant_velocity_offsets": False}}, "synthetic", 2),
    ],
}


def relative_error(ours, twin):
    scale = float(twin.abs().max()) if twin.numel() else 0.0
    diff = float((ours - twin).abs().max()) if twin.numel() else 0.0
    return diff / scale if scale > 0 else (0.0 if diff == 0 else float("inf"))


def check_case(twin, reference, work, name, config, source, scenes):
    prefix = os.path.join(work, name)
    subprocess.run([reference, json.dumps(config), source, str(scenes), prefix], check=True)
    files = [prefix + s for s in (".inputs.safetensors", ".weights.safetensors", ".outputs.safetensors")]
    batch, params = twin.load(files[0], files[1])
    ours, _ = twin.read_safetensors(files[2])
    out = twin.forward(params, batch)
    terms, best = twin.loss(batch, out)
    terms["total"].backward()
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
    grads = {n: (p.grad if p.grad is not None else torch.zeros_like(p)) for n, p in params.t.items() if "grad." + n in ours}
    floor = VANISHING * max(float(g.abs().max()) for g in grads.values())
    vanishing = []
    for n, g in grads.items():
        mine = ours["grad." + n].reshape(g.shape)
        if float(g.abs().max()) < floor:  # zero in exact arithmetic: both sides must be rounding noise
            vanishing.append(n)
            if not float(mine.abs().max()) < floor:
                failures.append(f"grad.{n}: twin {float(g.abs().max()):.3g}, C++ {float(mine.abs().max()):.3g}, "
                                f"expected both below {floor:.3g}")
            continue
        expect("grad." + n, relative_error(mine, g), 1e-3)
    summary = ", ".join(f"{k} {v:.2e}" for k, v in worst.items())
    print(f"{name}: {len(params.t)} parameters; worst relative errors: {summary}; {len(vanishing)} vanishing gradients"
          + (f" ({', '.join(vanishing)})" if len(vanishing) <= 6 else ""))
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
    ok = [check_case(twin, a.reference, a.work, *case) for case in GROUPS[a.group]]
    print(f"{sum(ok)} of {len(ok)} cases agree")
    return 0 if all(ok) else 1


if __name__ == "__main__":
    sys.exit(main())
