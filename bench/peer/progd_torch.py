#!/usr/bin/env python3
"""ProgD in PyTorch: an independent twin of the C++ reference model, used as its oracle and as the speed peer.

Written block by block from the paper and the project's model decisions (the reference notes and
docs/progd.md), not from the C++ code. It reads

  * a batch written by `progd export-inputs` (names and shapes in progd/batch_tensors.hpp): the preprocessed
    scenes (scene frame, lane and polyline graphs, DFS candidates, static fusion edges, targets, ground truth);
  * a checkpoint written by dyngraph::io::save_checkpoint: parameters by name (docs/progd.md, "Parameter names").

The decoder builds its snapshots G_p and G'_p itself from the positions it predicts (fully connected agents per
(scenario, mode), lane->agent from the DFS candidates within an L1 distance), as the paper describes.

Usage:
  progd_torch.py forward --inputs BATCH --weights CKPT [--threads T]      prints the outputs' shapes and the loss
  progd_torch.py bench --inputs BATCH --weights CKPT --threads T --repeat N [--train] --json FILE
    (median_cpu_ms: the process CPU time of a pass, all threads; on a shared machine the steadier figure;
    --train: a training step with the config's gradient-norm clip and AdamW, and the median of its phases)
"""
import argparse
import ctypes
import json
import math
import struct
import sys
import time
import warnings

import torch
import torch.nn.functional as F

# torch 1.13 warns on every call that scatter_reduce's API may change; the twin pins its semantics in tests.
warnings.filterwarnings("ignore", message="scatter_reduce\\(\\) is in beta")

# ----------------------------------------------------------------------------------------------- safetensors

_DTYPES = {"F32": torch.float32, "F64": torch.float64, "I64": torch.int64}


def read_safetensors(path):
    """(tensors by name, metadata) of a safetensors file."""
    with open(path, "rb") as f:
        data = f.read()
    (n,) = struct.unpack("<Q", data[:8])
    header = json.loads(data[8 : 8 + n])
    meta = header.pop("__metadata__", {})
    base = 8 + n
    out = {}
    for name, e in header.items():
        b, end = e["data_offsets"]
        t = torch.frombuffer(bytearray(data[base + b : base + end]), dtype=_DTYPES[e["dtype"]]) if end > b else \
            torch.zeros(0, dtype=_DTYPES[e["dtype"]])
        out[name] = t.reshape(e["shape"])
    return out, meta


def write_safetensors(path, tensors, metadata=None):
    header = {"__metadata__": metadata or {}}
    names = {torch.float32: "F32", torch.float64: "F64", torch.int64: "I64"}
    blobs, offset = [], 0
    for name in sorted(tensors):
        t = tensors[name].detach().contiguous()
        raw = t.numpy().tobytes()
        header[name] = {"dtype": names[t.dtype], "shape": list(t.shape), "data_offsets": [offset, offset + len(raw)]}
        blobs.append(raw)
        offset += len(raw)
    h = json.dumps(header, separators=(",", ":")).encode()
    h += b" " * ((8 - len(h) % 8) % 8)
    with open(path, "wb") as f:
        f.write(struct.pack("<Q", len(h)) + h + b"".join(blobs))


# --------------------------------------------------------------------------------------------------- layers


class Params:
    """The model's parameters by checkpoint name (float32 leaves that collect gradients)."""

    def __init__(self, tensors):
        self.t = {k: v.clone().requires_grad_(True) for k, v in tensors.items() if not k.startswith("optimizer/")}

    def __getitem__(self, name):
        return self.t[name]

    def has(self, name):
        return name in self.t


def relu(x):
    """torch.relu; a module function so that tests/progd/twin/check_twin.py can route the gradient of a
    pre-activation that float32 rounding puts on either side of 0."""
    return torch.relu(x)


def linear(P, x, name):
    y = x @ P[name + ".weight"].t()
    return y + P[name + ".bias"].reshape(-1) if P.has(name + ".bias") else y


def mlp(P, x, name, depth):
    """`depth` Linear layers with ReLU between them (none after the last)."""
    for i in range(depth):
        x = linear(P, x, f"{name}.layers.{i}")
        if i + 1 < depth:
            x = relu(x)
    return x


def layer_norm(P, x, name):
    return F.layer_norm(x, (x.shape[-1],), P[name + ".weight"].reshape(-1), P[name + ".bias"].reshape(-1), 1e-5)


def sinusoid(positions, dim):
    """Row i: sin / cos of positions[i] / 10000^(2j / dim) in columns 2j / 2j + 1 (computed in double)."""
    pos = torch.tensor(positions, dtype=torch.float64)[:, None]
    j = torch.arange(dim)
    angle = pos / torch.pow(10000.0, (j - j % 2).double() / dim)
    return torch.where(j % 2 == 0, torch.sin(angle), torch.cos(angle)).to(torch.get_default_dtype())


def transformer_encoder_layer(P, x, batch, length, name, heads, key_padding=None):
    """torch.nn.TransformerEncoderLayer semantics (post-norm, ReLU), written out so that a sequence whose keys
    are all padded gets a zero attention output instead of NaN. x: (batch * length) x d."""
    d = x.shape[1]
    dh = d // heads
    qkv = x @ P[name + ".self_attn.in_proj_weight"].t() + P[name + ".self_attn.in_proj_bias"].reshape(-1)
    q, k, v = (t.reshape(batch, length, heads, dh).transpose(1, 2) for t in qkv.split(d, dim=1))
    scores = q @ k.transpose(-1, -2) / math.sqrt(dh)  # batch x heads x L x L
    if key_padding is not None:
        blocked = key_padding[:, None, None, :]
        scores = scores.masked_fill(blocked, -1e30)
        alpha = torch.softmax(scores, dim=-1) * (~key_padding.all(dim=1)).float()[:, None, None, None]
    else:
        alpha = torch.softmax(scores, dim=-1)
    attended = (alpha @ v).transpose(1, 2).reshape(batch * length, d)
    x = layer_norm(P, x + linear(P, attended, name + ".self_attn.out_proj"), name + ".norm1")
    ff = linear(P, relu(linear(P, x, name + ".linear1")), name + ".linear2")
    return layer_norm(P, x + ff, name + ".norm2")


def relative_geometry(src_xy, dst_xy, src, dst, dst_heading, scale):
    """Per edge [dx, dy, |d|] / scale of the sender relative to the receiver (float64 arithmetic, float32 out);
    with `dst_heading` (cos, sin per receiver) (dx, dy) is rotated into the receiver's frame."""
    d = src_xy[src] - dst_xy[dst]
    dist = torch.sqrt((d * d).sum(dim=1, keepdim=True))
    if dst_heading is not None:
        h = dst_heading.double()[dst]
        c, s = h[:, :1], h[:, 1:]
        d = torch.cat([c * d[:, :1] + s * d[:, 1:], -s * d[:, :1] + c * d[:, 1:]], dim=1)
    return (torch.cat([d, dist], dim=1) / scale).to(torch.get_default_dtype())


def segment_softmax(scores, dst, n):
    """Softmax of scores (E x H) over the edges of each destination."""
    top = torch.full((n, scores.shape[1]), -math.inf).scatter_reduce(
        0, dst[:, None].expand_as(scores), scores.detach(), "amax", include_self=True)
    e = torch.exp(scores - top[dst])
    total = torch.zeros(n, scores.shape[1]).index_add(0, dst, e)
    return e / total[dst]


def scatter_max(messages, dst, n):
    """Max of the messages per destination and channel (0 for a destination without edges). The gradient goes
    to the first edge attaining the maximum in destination-major order (docs/progd.md: exact ties do occur, e.g.
    between overlapping lanes, and a tie is a choice of subgradient)."""
    e, c = messages.shape
    if e == 0:
        return torch.zeros(n, c)
    index = dst[:, None].expand(e, c)
    with torch.no_grad():
        rank = torch.empty_like(dst)
        rank[torch.argsort(dst, stable=True)] = torch.arange(e)  # position in destination-major order
        top = torch.zeros(n, c).scatter_reduce(0, index, messages, "amax", include_self=False)
        position = torch.where(messages == top[dst], rank[:, None].expand(e, c), torch.full((e, c), e))
        first = torch.full((n, c), e).scatter_reduce(0, index, position, "amin", include_self=True)
        edge_of_rank = torch.argsort(dst, stable=True)
        has_edge = first < e
        winner = edge_of_rank[first.clamp(max=e - 1)]
    return messages.gather(0, winner) * has_edge


class Graph:
    """Node positions/headings per type and edge lists (src, dst, geometry) per relation."""

    def __init__(self):
        self.position, self.heading, self.edges = {}, {}, {}

    def add_relation(self, name, src_type, dst_type, pairs, frame, scale):
        src, dst = pairs[:, 0], pairs[:, 1]
        heading = self.heading[dst_type] if frame == "receiver" else None
        geometry = relative_geometry(self.position[src_type], self.position[dst_type], src, dst, heading, scale)
        self.edges[name] = (src_type, dst_type, src, dst, geometry)


def graph_transformer(P, g, x, dst_type, relations, name, heads):
    """Multi-head attention of the dst nodes over their in-edges of `relations` (edge type = index in the list)
    plus a self-loop (the next type), one softmax over all in-edges, then residual + LN, feed-forward + LN.
    Keys/values: W x_src + P_pos [dx, dy, dist] + type embedding."""
    xd = x[dst_type]
    n, d = xd.shape
    dh = d // heads
    ks, vs, dsts, geos = [], [], [], []
    for r, rel in enumerate(relations + ["self"]):
        if rel == "self":
            src_x, src, dst, geo = xd, torch.arange(n), torch.arange(n), torch.zeros(n, 3)
        else:
            st, _, src, dst, geo = g.edges[rel]
            src_x = x[st]
            if src.numel() == 0:
                continue
        ks.append(linear(P, src_x, name + ".key")[src] + P[name + ".key_type"][r])
        vs.append(linear(P, src_x, name + ".value")[src] + P[name + ".value_type"][r])
        dsts.append(dst)
        geos.append(geo)
    geo = torch.cat(geos)
    k = torch.cat(ks) + linear(P, geo, name + ".key_position")
    v = torch.cat(vs) + linear(P, geo, name + ".value_position")
    dst = torch.cat(dsts)
    q = linear(P, xd, name + ".query")[dst]
    scores = (q * k).reshape(-1, heads, dh).sum(dim=2) / math.sqrt(dh)
    alpha = segment_softmax(scores, dst, n)
    weighted = (v.reshape(-1, heads, dh) * alpha[:, :, None]).reshape(-1, d)
    attended = torch.zeros(n, d).index_add(0, dst, weighted)
    u = layer_norm(P, xd + linear(P, attended, name + ".out"), name + ".norm1")
    y = dict(x)
    y[dst_type] = layer_norm(P, u + mlp(P, u, name + ".ff", 2), name + ".norm2")
    return y


def hetero_conv(P, g, x, updated, relations, name):
    """The paper's heterogeneous operator: z_i = g_T(x_i) + sum over relations r into T of
    f_r(max over in-edges of m_r([x_i, x_j, geometry])), a relation with no in-edge at i contributing 0.
    `relations`: names in order; `updated`: the node types that get an output."""
    z = {t: [mlp(P, x[t], f"{name}.self.{t}", 2)] for t in updated}
    for rel in relations:
        st, dt, src, dst, geo = g.edges[rel]
        if src.numel() == 0:
            continue
        w = P[f"{name}.message.{rel}.layers.0.weight"]
        b = P[f"{name}.message.{rel}.layers.0.bias"].reshape(-1)
        di, si = x[dt].shape[1], x[st].shape[1]
        hidden = relu((x[dt] @ w[:, :di].t())[dst] + (x[st] @ w[:, di : di + si].t())[src]
                            + geo @ w[:, di + si :].t() + b)
        messages = linear(P, hidden, f"{name}.message.{rel}.layers.1")
        n = x[dt].shape[0]
        h = mlp(P, scatter_max(messages, dst, n), f"{name}.update.{rel}", 2)
        has_edge = torch.zeros(n).index_fill(0, dst, 1.0)
        z[dt].append(h * has_edge[:, None])
    out = dict(x)
    for t in updated:
        out[t] = sum(z[t][1:], z[t][0])
    return out


# ---------------------------------------------------------------------------------------------------- model

ROAD = ["predecessor", "successor", "left", "right"]


class Batch:
    """The exported batch as tensors, plus derived index arrays (replication of the targets over K modes)."""

    def __init__(self, tensors, config):
        self.t = tensors
        self.c = config
        K = config["modes"]
        toff = tensors["targets.offsets"].tolist()
        self.B = len(toff) - 1
        self.source, self.mode, self.block = [], [], []
        for b in range(self.B):  # rows in (scenario, mode, target) order
            for k in range(K):
                for i in range(toff[b], toff[b + 1]):
                    self.source.append(i)
                    self.mode.append(k)
                    self.block.append(b * K + k)
        self.source, self.mode, self.block = (torch.tensor(v, dtype=torch.int64) for v in (self.source, self.mode, self.block))
        self.row_index = {}
        for r, (b, k) in enumerate(zip((self.block // K).tolist(), self.mode.tolist())):
            self.row_index.setdefault((b, k), []).append(r)
        coff, lanes = tensors["candidates.offsets"].tolist(), tensors["candidates.lanes"]
        agent_rows = tensors["targets.rows"][self.source].tolist()
        self.cand_src = torch.cat([lanes[coff[a] : coff[a + 1]] for a in agent_rows]) if agent_rows else lanes[:0]
        self.cand_dst = torch.cat([torch.full((coff[a + 1] - coff[a],), r, dtype=torch.int64)
                                   for r, a in enumerate(agent_rows)])

    def road_graph(self, level):
        g = Graph()
        g.position[level] = self.t[f"{level}s.position"]
        g.heading[level] = self.t[f"{level}s.heading"]
        frame, scale = self.frame()
        for r in ROAD:
            g.add_relation(f"{level}__{r}__{level}", level, level, self.t[f"{level}s.edges.{r}"], frame, scale)
        return g

    def frame(self):
        geo = self.c["geometry"]
        return ("receiver" if geo["receiver_frame"] else "map"), geo["position_scale_m"]


def agent_encoder(P, batch):
    t = batch.t
    T = batch.c["observed_steps"]
    pad = t["agents.history_padding"].bool()
    N = pad.shape[0]
    x = mlp(P, t["agents.history"], "agent_encoder.embed", 2)
    x = x + sinusoid([s - (T - 1) for s in range(T)], x.shape[1]).repeat(N, 1)
    for l in range(batch.c["agent_encoder"]["layers"]):
        x = transformer_encoder_layer(P, x, N, T, f"agent_encoder.layers.{l}", batch.c["agent_encoder"]["heads"], pad)
    return x.reshape(N, T, -1)[:, T - 1]


def road_gcn(P, batch):
    heads = batch.c["road_gcn"]["heads"]
    lanes, polylines = batch.road_graph("lane"), batch.road_graph("polyline")
    lane_rel = [f"lane__{r}__lane" for r in ROAD]
    poly_rel = [f"polyline__{r}__polyline" for r in ROAD]
    x = {"lane": mlp(P, batch.t["lanes.features"], "road_gcn.embed", 2)}
    x = graph_transformer(P, lanes, x, "lane", lane_rel, "road_gcn.node_layers.0", heads)
    x = graph_transformer(P, lanes, x, "lane", lane_rel, "road_gcn.node_layers.1", heads)
    group = batch.t["lanes.polyline_of"]
    Q = batch.t["polylines.position"].shape[0]
    pooled = scatter_max(x["lane"], group, Q)
    poly = graph_transformer(P, polylines, {"polyline": pooled}, "polyline", poly_rel, "road_gcn.polyline_layer", heads)
    fused = linear(P, torch.cat([x["lane"], poly["polyline"][group]], dim=1), "road_gcn.fuse")
    return graph_transformer(P, lanes, {"lane": fused}, "lane", lane_rel, "road_gcn.node_layers.2", heads)["lane"]


FUSION = ["agent__near__agent", "lane__candidate__agent", "agent__candidate__lane"] + [f"lane__{r}__lane" for r in ROAD]


def fusion_gcn(P, batch, agents, lanes):
    t = batch.t
    frame, scale = batch.frame()
    g = Graph()
    g.position.update(agent=t["agents.position"], lane=t["lanes.position"])
    g.heading.update(agent=t["agents.heading"], lane=t["lanes.heading"])
    g.add_relation(FUSION[0], "agent", "agent", t["fusion.agent_agent"], frame, scale)
    off = t["candidates.offsets"]
    owner = torch.repeat_interleave(torch.arange(off.numel() - 1), off[1:] - off[:-1])
    lane_agent = torch.stack([t["candidates.lanes"], owner], dim=1)
    g.add_relation(FUSION[1], "lane", "agent", lane_agent, frame, scale)
    g.add_relation(FUSION[2], "agent", "lane", lane_agent.flip(1), frame, scale)
    for r in ROAD:
        g.add_relation(f"lane__{r}__lane", "lane", "lane", t[f"lanes.edges.{r}"], frame, scale)
    x = {"agent": agents, "lane": lanes}
    for l in range(batch.c["fusion"]["layers"]):
        z = hetero_conv(P, g, x, ["agent", "lane"], FUSION, f"fusion.layers.{l}")
        x = {ty: layer_norm(P, x[ty] + z[ty], f"fusion.norms.{l}.{ty}") for ty in ("agent", "lane")}
    return x


def decoder_graph(batch, agents_xy):
    """G_p at agent positions agents_xy (R x 2, float64): agent->agent fully connected within each (scenario, mode)
    block, lane->agent for the candidates within the L1 radius; headings are the targets' present headings."""
    d = batch.c["decoder"]
    frame, scale = batch.frame()
    g = Graph()
    g.position.update(agent=agents_xy, lane=batch.t["lanes.position"])
    g.heading.update(agent=batch.t["agents.heading"][batch.t["targets.rows"][batch.source]], lane=batch.t["lanes.heading"])
    graphs = d["graphs"] != "none"
    pairs = []
    if graphs and d["agent_agent"]:
        for rows in batch.row_index.values():
            for i in rows:
                for j in rows:
                    if i != j:
                        pairs.append((j, i))
        pairs = torch.tensor(pairs, dtype=torch.int64).reshape(-1, 2)
        if d.get("agent_radius_m") is not None:
            dist = (agents_xy[pairs[:, 0]] - agents_xy[pairs[:, 1]]).norm(dim=1)
            pairs = pairs[dist <= d["agent_radius_m"]]
    else:
        pairs = torch.zeros(0, 2, dtype=torch.int64)
    g.add_relation("agent__near__agent", "agent", "agent", pairs, frame, scale)
    if graphs and d["lane_agent"]:
        l1 = (batch.t["lanes.position"][batch.cand_src] - agents_xy[batch.cand_dst]).abs().sum(dim=1)
        keep = l1 <= d["lane_radius_m"] if d["lane_radius_inclusive"] else l1 < d["lane_radius_m"]
        lane_agent = torch.stack([batch.cand_src[keep], batch.cand_dst[keep]], dim=1)
    else:
        lane_agent = torch.zeros(0, 2, dtype=torch.int64)
    g.add_relation("lane__candidate__agent", "lane", "agent", lane_agent, frame, scale)
    return g


def tile_origin(origin, m):
    return origin.repeat(1, m)


def velocity_motion(batch):
    """R x T_f x 2: how far each replicated target moves from its present position by future step t = 1..T_f if
    it keeps the velocity (history vx, vy) of its last observed step, t + g steps of dt after it, g counting the
    missing steps between that step and the present; zeros when the heads predict plain offsets (the paper)."""
    c = batch.c
    T, Tf = c["observed_steps"], c["future_steps"]
    R = batch.source.numel()
    if not c["decoder"]["constant_velocity_offsets"]:
        return torch.zeros(R, Tf, 2)
    rows = batch.t["targets.rows"][batch.source]
    observed = batch.t["agents.history_padding"][rows] == 0  # R x T_o
    history = batch.t["agents.history"].double().reshape(-1, T, batch.t["agents.history"].shape[1])[rows]
    out = torch.zeros(R, Tf, 2, dtype=torch.float64)
    steps = torch.arange(1, Tf + 1, dtype=torch.float64)
    for r in range(R):
        seen = observed[r].nonzero().flatten()
        if seen.numel() == 0:
            continue
        last = int(seen[-1])
        out[r] = history[r, last, 2:4][None, :] * (c["dt"] * (steps + (T - 1 - last)))[:, None]
    return out.to(torch.get_default_dtype())


def motion_between(motion, start, steps):
    """R x 2 len(steps): the motion at the 1-based future `steps` minus the motion at step `start` (0: present)."""
    base = motion[:, start - 1] if start > 0 else torch.zeros_like(motion[:, 0])
    return (motion[:, [t - 1 for t in steps]] - base[:, None, :]).reshape(motion.shape[0], -1)


def decoder(P, batch, h, lanes):
    c, d = batch.c, batch.c["decoder"]
    K, Tf, tau = c["modes"], c["future_steps"], c["steps_per_snapshot"]
    R = batch.source.numel()
    width = h.shape[1]
    h_k = h[batch.source] + P["decoder.mode_embeddings"][batch.mode]
    if d["temporal_module"]:
        tokens = linear(P, h_k, "decoder.temporal.lift").reshape(R * Tf, width)
        tokens = tokens + sinusoid(list(range(1, Tf + 1)), width).repeat(R, 1)
        tokens = transformer_encoder_layer(P, tokens, R, Tf, "decoder.temporal.attention", d["heads"])
    else:
        tokens = h_k.repeat_interleave(Tf, dim=0)
    present = batch.t["agents.position"][batch.t["targets.rows"][batch.source]]  # c_i0, float64
    origin = present.to(torch.get_default_dtype())
    motion = velocity_motion(batch)
    marginal = mlp(P, tokens, "decoder.marginal_head.mlp", 2).reshape(R, 2 * Tf) + \
        motion_between(motion, 0, list(range(1, Tf + 1))) + tile_origin(origin, Tf)
    wide = tokens.reshape(R, Tf * width)
    graphs = d["graphs"] != "none"
    relations = ["agent__near__agent", "lane__candidate__agent"]
    coords = present
    first = decoder_graph(batch, coords) if d["graphs"] == "static" else None
    previous = h_k
    joint, coarse = [], []
    for p in range(Tf // tau):
        s = f"decoder.snapshots.{p}."
        g = first if first is not None else decoder_graph(batch, coords)
        x = linear(P, wide[:, p * tau * width : (p + 1) * tau * width], s + "enter") + previous
        if d["multiscale"]:
            z = hetero_conv(P, g, {"agent": x, "lane": lanes}, ["agent"], relations, s + "coarse_layer")["agent"]
            offsets = mlp(P, z, s + "coarse_head", 2) + \
                motion_between(motion, p * tau, [p * tau + max(tau // 2, 1), (p + 1) * tau])
            points = offsets + tile_origin(origin, 2)
            coarse.append(points)
            g = first if first is not None else decoder_graph(batch, points[:, 2:4].detach().double())
            x = z + mlp(P, offsets, s + "update", 2)
        if graphs:
            x = hetero_conv(P, g, {"agent": x, "lane": lanes}, ["agent"], relations, s + "refine_layer")["agent"]
        interval = list(range(p * tau + 1, (p + 1) * tau + 1))
        points = mlp(P, x, s + "joint_head", 3) + motion_between(motion, p * tau, interval) + tile_origin(origin, tau)
        joint.append(points)
        origin = points[:, 2 * tau - 2 :]
        coords = origin.detach().double()
        previous = x
    pooled = scatter_max(previous, batch.block, batch.B * K)
    logits = mlp(P, pooled, "decoder.mode_head.mlp", 2).reshape(batch.B, K)
    return {"joint": torch.cat(joint, dim=1), "coarse": torch.cat(coarse, dim=1) if coarse else None,
            "marginal": marginal, "logits": logits}


def forward(P, batch):
    agents = agent_encoder(P, batch)
    lanes = road_gcn(P, batch)
    x = fusion_gcn(P, batch, agents, lanes)
    return decoder(P, batch, x["agent"][batch.t["targets.rows"]], x["lane"])


# ----------------------------------------------------------------------------------------------------- loss


def loss(batch, out):
    """L = L_joint + lambda1 L_mid + lambda2 L_marg + lambda3 L_cls (winner-take-all over joint modes by the
    summed final displacement, smooth L1 means over valid entries, cross-entropy of the logits against k*)."""
    c = batch.c
    K, Tf, tau = c["modes"], c["future_steps"], c["steps_per_snapshot"]
    gt = batch.t["targets.future"].double()
    valid = batch.t["targets.future_valid"].bool()
    toff = batch.t["targets.offsets"].tolist()
    joint_v, marg_v = out["joint"].detach().double(), out["marginal"].detach().double()

    def last_valid(i):
        idx = valid[i].nonzero()
        return int(idx[-1]) if idx.numel() else -1

    def fde(pred, row, i, s):
        return float(torch.hypot(pred[row, 2 * s] - gt[i, 2 * s], pred[row, 2 * s + 1] - gt[i, 2 * s + 1]))

    def row_of(b, k, slot):
        return batch.row_index[(b, k)][slot]

    agents, joint_rows, marg_rows, scored, best_modes = [], [], [], [], []
    for b in range(batch.B):
        members = list(range(toff[b], toff[b + 1]))
        steps = [last_valid(i) for i in members]
        if all(s < 0 for s in steps):
            continue
        final = any(s == Tf - 1 for s in steps)
        counted = [(slot, s) for slot, s in enumerate(steps) if (s == Tf - 1 if final else s >= 0)]
        costs = [sum(fde(joint_v, row_of(b, k, slot), members[slot], s) for slot, s in counted) for k in range(K)]
        best = min(range(K), key=lambda k: (costs[k], k))
        scored.append(b)
        best_modes.append(best)
        for slot, s in enumerate(steps):
            if s < 0:
                continue
            agents.append(members[slot])
            joint_rows.append(row_of(b, best, slot))
            own = [fde(marg_v, row_of(b, k, slot), members[slot], s) for k in range(K)]
            marg_rows.append(row_of(b, min(range(K), key=lambda k: (own[k], k)), slot))

    def masked_mean(pred_rows, steps):
        target = torch.stack([gt[agents][:, 2 * s : 2 * s + 2] for s in steps], dim=1).reshape(len(agents), -1)
        ok = torch.stack([valid[agents][:, s] for s in steps], dim=1).repeat_interleave(2, dim=1)
        err = F.smooth_l1_loss(pred_rows, target.to(pred_rows.dtype), reduction="none", beta=1.0)
        count = int(ok.sum())
        return (err * ok.float()).sum() / count if count else err.sum() * 0.0

    steps = list(range(Tf))
    terms = {"joint": masked_mean(out["joint"][joint_rows], steps),
             "marginal": masked_mean(out["marginal"][marg_rows], steps)}
    if out["coarse"] is not None:
        mid = []
        for p in range(Tf // tau):
            mid += [tau * p + max(tau // 2, 1) - 1, tau * (p + 1) - 1]
        terms["mid"] = masked_mean(out["coarse"][joint_rows], mid)
    else:
        terms["mid"] = torch.zeros(())
    terms["classification"] = F.cross_entropy(out["logits"][scored], torch.tensor(best_modes, dtype=torch.int64))
    w = c["loss"]
    terms["total"] = terms["joint"] + w["mid"] * terms["mid"] + w["marginal"] * terms["marginal"] + \
        w["classification"] * terms["classification"]
    return terms, best_modes


# ------------------------------------------------------------------------------------------------------ CLI


def load(inputs, weights):
    tensors, meta = read_safetensors(inputs)
    config = json.loads(meta["config"])
    params, _ = read_safetensors(weights)
    return Batch(tensors, config), Params(params)


def median_spread(times):
    s = sorted(times)
    return s[len(s) // 2], s[0], s[-1]


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("command", choices=["forward", "bench"])
    ap.add_argument("--inputs", required=True)
    ap.add_argument("--weights", required=True)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--repeat", type=int, default=10)
    ap.add_argument("--train", action="store_true",
                    help="bench: time a training step (forward, loss, backward, gradient-norm clip, AdamW step)")
    ap.add_argument("--json", help="bench: write {median_ms, min_ms, max_ms, median_cpu_ms, threads, phases} here")
    a = ap.parse_args(argv)
    set_threads(a.threads)
    batch, P = load(a.inputs, a.weights)
    if a.command == "forward":
        with torch.no_grad():
            out = forward(P, batch)
        for k, v in out.items():
            print(k, None if v is None else tuple(v.shape))
        if "targets.future" in batch.t:
            with torch.no_grad():
                print("loss", float(loss(batch, out)[0]["total"]))
        return 0
    times, cpu_times = [], []
    # A training step as the C++ bench takes one: forward and loss, backward, the gradient-norm clip and an AdamW
    # step with the config's optimizer settings; phases: forward + loss, backward, clip + step (wall and CPU ms).
    o = batch.c["optimizer"]
    leaves = list(P.t.values())
    optimizer = torch.optim.AdamW(leaves, lr=o["learning_rate"], weight_decay=o["weight_decay"])
    phases = {k: [] for k in ("forward_ms", "backward_ms", "update_ms", "forward_cpu_ms", "backward_cpu_ms",
                              "update_cpu_ms")}
    for i in range(a.repeat + 1):
        start, cpu_start = time.perf_counter(), time.process_time()
        if a.train:
            marks = [(start, cpu_start)]
            optimizer.zero_grad(set_to_none=True)
            total = loss(batch, forward(P, batch))[0]["total"]
            marks.append((time.perf_counter(), time.process_time()))
            total.backward()
            marks.append((time.perf_counter(), time.process_time()))
            if o["clip_grad_norm"] > 0:
                torch.nn.utils.clip_grad_norm_(leaves, o["clip_grad_norm"])
            optimizer.step()
            marks.append((time.perf_counter(), time.process_time()))
            if i > 0:
                for k, name in enumerate(("forward", "backward", "update")):
                    phases[name + "_ms"].append((marks[k + 1][0] - marks[k][0]) * 1e3)
                    phases[name + "_cpu_ms"].append((marks[k + 1][1] - marks[k][1]) * 1e3)
        else:
            with torch.no_grad():
                forward(P, batch)
        if i > 0:  # the first pass warms up
            times.append((time.perf_counter() - start) * 1e3)
            cpu_times.append((time.process_time() - cpu_start) * 1e3)
    med, lo, hi = median_spread(times)
    result = {"median_ms": med, "min_ms": lo, "max_ms": hi, "median_cpu_ms": median_spread(cpu_times)[0],
              "threads": a.threads, "blas": blas_backend(),
              "phases": {k: median_spread(v)[0] for k, v in phases.items()} if a.train else None}
    print(json.dumps(result))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(result, f)
    return 0


def set_threads(threads):
    """torch on `threads` cores. torch.set_num_threads sizes only its OpenMP pool (torch 1.13 does not pass it on to
    OpenBLAS), and OpenBLAS's pthread build starts a worker per core of its own when it is loaded and splits every
    large GEMM over them: at 1 thread the process would run on both cores. So OpenBLAS's own count is set too, through
    its API (the environment variable OPENBLAS_NUM_THREADS, read when torch is imported, does it as well)."""
    torch.set_num_threads(threads)
    with open("/proc/self/maps") as f:
        openblas = next((line.split()[-1] for line in f if "libopenblas" in line), None)
    if openblas is not None:
        ctypes.CDLL(openblas).openblas_set_num_threads(threads)


def blas_backend():
    """The BLAS library this process has loaded (torch's generic BLAS resolves through the system's alternatives,
    e.g. to OpenBLAS)."""
    with open("/proc/self/maps") as f:
        libs = {line.split()[-1].rsplit("/", 1)[-1] for line in f if "blas" in line.lower()}
    return ",".join(sorted(libs)) or "none"


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
