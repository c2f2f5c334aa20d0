"""Writes a torch.optim reference run for dyngraph's optimizers, then runs the C++ comparison.

usage: torch_optim_reference.py TOOL WORKDIR
The file WORKDIR/torch_optim.safetensors holds (float32 unless noted):
  init/<p>               initial value of parameter p
  grad/<t>/<p>           gradient of p at step t (absent: p has no gradient in that step, torch's grad=None)
  <config>/final/<p>     the value of p after all steps of optimizer <config>
  __metadata__ "configs" JSON {config: {"kind": ..., hyper-parameters..., "clip": max_norm or null}},
               "steps"   number of steps
TOOL reads the file, runs dyngraph's optimizers on the same gradients and exits non-zero on a mismatch.
"""
import json
import os
import struct
import subprocess
import sys

import torch

STEPS = 6
SHAPES = {"a": (3, 4), "b": (1, 5), "c": (2, 1)}
CONFIGS = {
    "adam": {"kind": "adam", "lr": 0.01, "beta1": 0.9, "beta2": 0.999, "eps": 1e-8, "weight_decay": 0.0, "clip": None},
    "adam_l2": {"kind": "adam", "lr": 0.02, "beta1": 0.9, "beta2": 0.999, "eps": 1e-8, "weight_decay": 0.05,
                "clip": None},
    "adamw": {"kind": "adamw", "lr": 0.01, "beta1": 0.8, "beta2": 0.99, "eps": 1e-6, "weight_decay": 0.1,
              "clip": 0.7},
    "sgd": {"kind": "sgd", "lr": 0.05, "momentum": 0.9, "dampening": 0.0, "weight_decay": 0.0, "nesterov": False,
            "clip": None},
    "sgd_nesterov": {"kind": "sgd", "lr": 0.05, "momentum": 0.9, "dampening": 0.0, "weight_decay": 0.01,
                     "nesterov": True, "clip": 0.5},
    "sgd_damp": {"kind": "sgd", "lr": 0.1, "momentum": 0.5, "dampening": 0.3, "weight_decay": 0.0, "nesterov": False,
                 "clip": None},
}


def make_optimizer(cfg, params):
    if cfg["kind"] in ("adam", "adamw"):
        cls = torch.optim.Adam if cfg["kind"] == "adam" else torch.optim.AdamW
        return cls(params, lr=cfg["lr"], betas=(cfg["beta1"], cfg["beta2"]), eps=cfg["eps"],
                   weight_decay=cfg["weight_decay"], foreach=False)
    return torch.optim.SGD(params, lr=cfg["lr"], momentum=cfg["momentum"], dampening=cfg["dampening"],
                           weight_decay=cfg["weight_decay"], nesterov=cfg["nesterov"], foreach=False)


def save(path, tensors, meta):
    header, blobs, offset = {"__metadata__": meta}, [], 0
    for name in sorted(tensors):
        blob = tensors[name].contiguous().numpy().tobytes()
        header[name] = {"dtype": "F32", "shape": list(tensors[name].shape), "data_offsets": [offset, offset + len(blob)]}
        blobs.append(blob)
        offset += len(blob)
    text = json.dumps(header).encode("utf-8")
    with open(path, "wb") as f:
        f.write(struct.pack("<Q", len(text)) + text + b"".join(blobs))


def main():
    tool, work = sys.argv[1], sys.argv[2]
    os.makedirs(work, exist_ok=True)
    g = torch.Generator().manual_seed(1234)
    init = {p: torch.randn(*s, generator=g) for p, s in SHAPES.items()}
    grads = {}
    for t in range(STEPS):
        for p, s in SHAPES.items():
            if p == "c" and t in (1, 4):
                continue  # no gradient for c in these steps
            grads[(t, p)] = torch.randn(*s, generator=g) * (0.5 + t)
    out = {"init/" + p: v for p, v in init.items()}
    out.update({"grad/%d/%s" % k: v for k, v in grads.items()})
    for name, cfg in CONFIGS.items():
        params = {p: torch.nn.Parameter(v.clone()) for p, v in init.items()}
        opt = make_optimizer(cfg, list(params.values()))
        for t in range(STEPS):
            for p, prm in params.items():
                prm.grad = grads[(t, p)].clone() if (t, p) in grads else None
            if cfg["clip"] is not None:
                torch.nn.utils.clip_grad_norm_([q for q in params.values() if q.grad is not None], cfg["clip"])
            opt.step()
        out.update({"%s/final/%s" % (name, p): prm.detach() for p, prm in params.items()})
    path = os.path.join(work, "torch_optim.safetensors")
    save(path, out, {"configs": json.dumps(CONFIGS), "steps": str(STEPS)})
    subprocess.run([tool, path], check=True)


if __name__ == "__main__":
    main()
