"""Cross-checks dyngraph's safetensors files against an independent reader and writer built on torch.

usage: check_safetensors.py TOOL WORKDIR
TOOL is the safetensors_tool program. The format is parsed by hand (Debian has no safetensors package):
8-byte little-endian header length, JSON header, raw little-endian row-major data.
"""
import json
import os
import struct
import subprocess
import sys

import torch

DTYPES = {"F32": torch.float32, "F64": torch.float64, "I64": torch.int64}
SIZES = {"F32": 4, "F64": 8, "I64": 8}


def read(path):
    raw = open(path, "rb").read()
    (n,) = struct.unpack("<Q", raw[:8])
    header = json.loads(raw[8:8 + n].decode("utf-8"))
    data = raw[8 + n:]
    meta = header.pop("__metadata__", {})
    tensors, covered = {}, 0
    for name, info in header.items():
        begin, end = info["data_offsets"]
        count = 1
        for d in info["shape"]:
            count *= d
        assert end - begin == count * SIZES[info["dtype"]], name
        covered += end - begin
        buf = bytearray(data[begin:end])
        t = torch.frombuffer(buf, dtype=DTYPES[info["dtype"]]) if buf else torch.empty(0, dtype=DTYPES[info["dtype"]])
        tensors[name] = t.reshape(info["shape"]).clone()
    assert covered == len(data), "data buffer not fully covered"
    return tensors, meta


def write(path, tensors, meta):
    # Deliberately another layout than dyngraph's writer: reverse name order, no alignment sort.
    header, blobs, offset = {"__metadata__": meta}, [], 0
    names = {torch.float32: "F32", torch.float64: "F64", torch.int64: "I64"}
    for name in sorted(tensors, reverse=True):
        t = tensors[name].contiguous()
        blob = t.numpy().tobytes()
        header[name] = {"dtype": names[t.dtype], "shape": list(t.shape), "data_offsets": [offset, offset + len(blob)]}
        blobs.append(blob)
        offset += len(blob)
    text = json.dumps(header).encode("utf-8")
    text += b" " * ((8 - len(text) % 8) % 8)
    with open(path, "wb") as f:
        f.write(struct.pack("<Q", len(text)) + text + b"".join(blobs))


def expect(cond, what):
    if not cond:
        print("FAIL:", what)
        sys.exit(1)


def main():
    tool, work = sys.argv[1], sys.argv[2]
    os.makedirs(work, exist_ok=True)

    cpp_file = os.path.join(work, "from_cpp.safetensors")
    subprocess.run([tool, "write", cpp_file], check=True)
    tensors, meta = read(cpp_file)
    expect(sorted(tensors) == ["d", "n", "s", "w"], "names %s" % sorted(tensors))
    expect(meta == {"epoch": "3", "note": "from c++"}, "metadata %s" % meta)
    w = torch.arange(12, dtype=torch.float32) * 0.5 - 2.0
    expect(tensors["w"].dtype == torch.float32 and torch.equal(tensors["w"], w.reshape(3, 4)), "w")
    d = 1.0 / torch.arange(1, 6, dtype=torch.float64)
    expect(tensors["d"].dtype == torch.float64 and torch.equal(tensors["d"], d), "d")
    n = (torch.arange(4, dtype=torch.int64) - 2) * 1000000000000
    expect(tensors["n"].dtype == torch.int64 and torch.equal(tensors["n"], n.reshape(2, 2)), "n")
    expect(tensors["s"].shape == () and tensors["s"].item() == 3.25, "s")

    py_file = os.path.join(work, "from_python.safetensors")
    write(py_file, {
        "a": (torch.arange(6, dtype=torch.float32) * -0.75).reshape(2, 3),
        "b": torch.arange(4, dtype=torch.float64) * 0.125,
        "c": torch.tensor([-5, 0, 1 << 40], dtype=torch.int64),
    }, {"format": "pt", "who": "python"})
    subprocess.run([tool, "check", py_file], check=True)
    print("safetensors files agree with the torch-based reader and writer")


if __name__ == "__main__":
    main()
