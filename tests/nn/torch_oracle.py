"""PyTorch oracle for dyngraph::nn layers.

Builds small torch layers with a fixed seed, runs them on random inputs, back-propagates a random cotangent
and writes everything to one safetensors file (written by hand: there is no safetensors package here).

Usage: torch_oracle.py OUTPUT.safetensors

Tensor names, for each case C (the case name is also the parameter prefix on the C++ side):
  C.<param>                    parameter value (torch state_dict name under prefix C)
  grad.C.<param>               d<out, cotangent>/d param
  input.C.<x>, grad.input.C.<x> inputs and their gradients (float32, one row per token)
  output.C, cotangent.C        layer output and the random cotangent
  index.C.<x>, mask.C.<x>      int64 indices and 0/1 boolean masks
  __metadata__ "cases": comma-separated case names; "case.C": a JSON object with the layer's options
"""
import json
import struct
import sys

import torch
import torch.nn as nn


def write_safetensors(path, tensors, metadata):
    header = {"__metadata__": metadata}
    blobs = []
    offset = 0
    for name in sorted(tensors):
        t = tensors[name].detach().contiguous().cpu()
        if t.dtype == torch.float32:
            dtype = "F32"
        elif t.dtype == torch.int64:
            dtype = "I64"
        else:
            raise ValueError(f"{name}: unsupported dtype {t.dtype}")
        data = t.numpy().astype(t.numpy().dtype.newbyteorder("<")).tobytes()
        header[name] = {"dtype": dtype, "shape": list(t.shape), "data_offsets": [offset, offset + len(data)]}
        blobs.append(data)
        offset += len(data)
    h = json.dumps(header, separators=(",", ":")).encode("utf-8")
    h += b" " * ((8 - len(h) % 8) % 8)
    with open(path, "wb") as f:
        f.write(struct.pack("<Q", len(h)))
        f.write(h)
        for b in blobs:
            f.write(b)


class MLP(nn.Module):
    """Same structure and state_dict names as dyngraph::nn::MLP."""

    def __init__(self, d_in, hidden, d_out, depth, act, layer_norm):
        super().__init__()
        dims = [d_in] + [hidden] * (depth - 1) + [d_out]
        self.layers = nn.ModuleList(nn.Linear(dims[i], dims[i + 1]) for i in range(depth))
        self.norms = nn.ModuleList(nn.LayerNorm(hidden) for _ in range(depth - 1)) if layer_norm else None
        self.act = act

    def forward(self, x):
        for i, layer in enumerate(self.layers):
            x = layer(x)
            if i + 1 < len(self.layers):
                if self.norms is not None:
                    x = self.norms[i](x)
                x = self.act(x)
        return x


tensors = {}
cases = {}


def randomise_constants(module):
    # LayerNorm and attention biases start at constants; random values test that they are used.
    for name, p in module.named_parameters():
        if name.endswith("bias") or "norm" in name:
            with torch.no_grad():
                p.copy_(torch.randn_like(p) * 0.5 + (1.0 if name.endswith("weight") else 0.0))


def record(case, module, options, inputs, forward, extra=None):
    xs = {k: v.clone().requires_grad_(True) for k, v in inputs.items()}
    out = forward(**xs)
    cot = torch.randn_like(out)
    (out * cot).sum().backward()
    for n, p in module.named_parameters():
        tensors[f"{case}.{n}"] = p
        tensors[f"grad.{case}.{n}"] = p.grad
    for n, x in xs.items():
        tensors[f"input.{case}.{n}"] = x
        tensors[f"grad.input.{case}.{n}"] = x.grad
    for n, t in (extra or {}).items():
        tensors[n] = t
    tensors[f"output.{case}"] = out
    tensors[f"cotangent.{case}"] = cot
    cases[case] = options


def main():
    torch.manual_seed(20240607)
    torch.set_default_dtype(torch.float32)

    lin = nn.Linear(16, 8)
    record("linear", lin, {"in": 16, "out": 8, "bias": True}, {"x": torch.randn(5, 16)}, lambda x: lin(x))
    lin_nb = nn.Linear(7, 3, bias=False)
    record("linear_nobias", lin_nb, {"in": 7, "out": 3, "bias": False}, {"x": torch.randn(4, 7)},
           lambda x: lin_nb(x))

    ln = nn.LayerNorm(8)
    randomise_constants(ln)
    record("layer_norm", ln, {"dim": 8}, {"x": torch.randn(6, 8) * 3 + 1}, lambda x: ln(x))

    mlp = MLP(6, 10, 3, 3, nn.GELU(), True)
    randomise_constants(mlp)
    record("mlp", mlp, {"in": 6, "hidden": 10, "out": 3, "depth": 3, "activation": "gelu", "layer_norm": True},
           {"x": torch.randn(5, 6)}, lambda x: mlp(x))

    emb = nn.Embedding(10, 4)
    idx = torch.tensor([3, 3, 0, 9, 5], dtype=torch.int64)
    record("embedding", emb, {"num": 10, "dim": 4}, {}, lambda: emb(idx), {"index.embedding.ids": idx})

    conv = nn.Conv1d(6, 3, 1)
    # ours: one position per row (L x C); torch: (batch, C, L)
    record("conv1d", conv, {"in": 6, "out": 3}, {"x": torch.randn(9, 6)},
           lambda x: conv(x.t().unsqueeze(0)).squeeze(0).t())

    B, L, E, H = 3, 4, 8, 2
    mha = nn.MultiheadAttention(E, H, batch_first=True)
    randomise_constants(mha)
    kpm = torch.zeros(B, L, dtype=torch.bool)
    kpm[0, 3] = True
    kpm[2, 2:] = True
    causal = torch.triu(torch.ones(L, L, dtype=torch.bool), diagonal=1)
    record("mha_self", mha, {"embed_dim": E, "heads": H, "batch": B},
           {"x": torch.randn(B * L, E)},
           lambda x: mha(x.view(B, L, E), x.view(B, L, E), x.view(B, L, E), key_padding_mask=kpm,
                         attn_mask=causal, need_weights=False)[0].reshape(B * L, E),
           {"mask.mha_self.key_padding": kpm.to(torch.int64), "mask.mha_self.attention": causal.to(torch.int64)})

    Lq, S = 2, 5
    cross = nn.MultiheadAttention(E, H, batch_first=True)
    randomise_constants(cross)
    kpm2 = torch.zeros(B, S, dtype=torch.bool)
    kpm2[1, 1] = kpm2[1, 4] = True
    record("mha_cross", cross, {"embed_dim": E, "heads": H, "batch": B},
           {"q": torch.randn(B * Lq, E), "k": torch.randn(B * S, E), "v": torch.randn(B * S, E)},
           lambda q, k, v: cross(q.view(B, Lq, E), k.view(B, S, E), v.view(B, S, E), key_padding_mask=kpm2,
                                 need_weights=False)[0].reshape(B * Lq, E),
           {"mask.mha_cross.key_padding": kpm2.to(torch.int64)})

    for case, norm_first, act in (("encoder_post", False, "relu"), ("encoder_pre", True, "gelu")):
        enc = nn.TransformerEncoderLayer(E, H, dim_feedforward=16, dropout=0.1, activation=act,
                                         batch_first=True, norm_first=norm_first)
        randomise_constants(enc)
        enc.eval()  # dropout off: the C++ side compares in eval mode (forward without a dropout generator)
        record(case, enc, {"d_model": E, "heads": H, "ff": 16, "norm_first": norm_first, "activation": act,
                           "batch": B},
               {"x": torch.randn(B * L, E)},
               lambda x, enc=enc: enc(x.view(B, L, E), src_key_padding_mask=kpm).reshape(B * L, E),
               {f"mask.{case}.key_padding": kpm.to(torch.int64)})

    # Functional operations with torch semantics (no parameters).
    none = nn.Module()
    record("smooth_l1", none, {"beta": 0.5}, {"a": torch.randn(6, 3), "b": torch.randn(6, 3)},
           lambda a, b: torch.nn.functional.smooth_l1_loss(a, b, reduction="none", beta=0.5))
    targets = torch.tensor([2, 0, 4, 4, 1], dtype=torch.int64)
    record("cross_entropy", none, {}, {"logits": torch.randn(5, 5) * 2},
           lambda logits: torch.nn.functional.cross_entropy(logits, targets, reduction="none").unsqueeze(1),
           {"index.cross_entropy.targets": targets})
    record("gelu_log_softmax", none, {}, {"x": torch.randn(4, 7) * 2},
           lambda x: torch.log_softmax(torch.nn.functional.gelu(x), dim=-1))

    metadata = {"cases": ",".join(cases), "torch": torch.__version__}
    for c, opt in cases.items():
        metadata[f"case.{c}"] = json.dumps(opt)
    write_safetensors(sys.argv[1], tensors, metadata)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: torch_oracle.py OUTPUT.safetensors")
    main()
