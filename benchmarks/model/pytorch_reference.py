"""The SGAligner model of docs/model-format.md written inline in PyTorch, for two jobs:

1. parity: run it on the inputs that `model_benchmark --export-inputs=DIR` wrote (the same
   weights file and scene) and compare with the C++ embeddings in DIR/cpp (max |difference|);
2. speed: time one scene's embedding with one thread, the object encoder written two ways:
   "addmm"  - the per-point MLP as 2-D GEMMs on (objects*points, channels), how the training
              code writes it (build-notes.md: about five times faster than Conv1d in torch 1.13);
   "conv1d" - Conv1d(kernel_size=1) layers on (objects, channels, points), how PointNet is
              usually written (the reference implementation's form).

Run: /usr/bin/python3 benchmarks/model/pytorch_reference.py --inputs DIR [--reps N] [--check]
Prints one JSON object. --check exits 1 when the parity is worse than --tolerance (1e-4).
The object encoder's points are points - origin with origin = the scene's centre, as in the
C++ export.
"""

import argparse
import json
import os
import statistics
import struct
import sys
import time
import warnings

import numpy as np
import torch
import torch.nn.functional as F

MODALITIES = ("P", "S", "R", "A")

# torch 1.13 flags index_reduce as beta; its "amax" reduction is what the softmax needs.
warnings.filterwarnings("ignore", message="index_reduce\\(\\) is in beta")


def read_safetensors(path):
    with open(path, "rb") as f:
        raw = f.read()
    (n,) = struct.unpack("<Q", raw[:8])
    header = json.loads(raw[8:8 + n].decode("utf-8"))
    body = raw[8 + n:]
    metadata = header.pop("__metadata__", {})
    tensors = {}
    for name, info in header.items():
        assert info["dtype"] == "F32", name
        begin, end = info["data_offsets"]
        tensors[name] = torch.from_numpy(
            np.frombuffer(body[begin:end], dtype="<f4").reshape(info["shape"]).copy())
    return tensors, metadata


class Reference(torch.nn.Module):
    """Inference only; parameters are the file's tensors under their contract names."""

    def __init__(self, t, object_encoder="addmm"):
        super().__init__()
        self.t = t
        self.object_encoder = object_encoder

    def encode_points(self, points, origin):
        t = self.t
        n, p, _ = points.shape
        if self.object_encoder == "addmm":
            h = (points - origin).reshape(n * p, 3)
            for i in range(3):
                h = torch.relu(torch.addmm(t[f"object_encoder.mlp.{i}.bias"], h,
                                           t[f"object_encoder.mlp.{i}.weight"].t()))
            pooled = h.view(n, p, -1).amax(dim=1)
        else:
            h = (points - origin).transpose(1, 2)
            for i in range(3):
                h = torch.relu(F.conv1d(h, t[f"object_encoder.mlp.{i}.weight"].unsqueeze(-1),
                                        t[f"object_encoder.mlp.{i}.bias"]))
            pooled = h.amax(dim=2)
        return torch.addmm(t["object_encoder.head.bias"], pooled,
                           t["object_encoder.head.weight"].t())

    def gat(self, prefix, x, src, dst):
        t = self.t
        n = x.shape[0]
        heads, channels = t[prefix + "att_src"].shape
        xp = (x @ t[prefix + "lin.weight"].t()).view(n, heads, channels)
        alpha_src = (xp * t[prefix + "att_src"]).sum(-1)
        alpha_dst = (xp * t[prefix + "att_dst"]).sum(-1)
        e = F.leaky_relu(alpha_src[src] + alpha_dst[dst], 0.2)          # [E, heads]
        peak = torch.full((n, heads), float("-inf")).index_reduce(0, dst, e, "amax")
        w = torch.exp(e - peak[dst])
        total = torch.zeros((n, heads)).index_add(0, dst, w)
        a = w / total[dst]
        out = torch.zeros((n, heads, channels)).index_add(0, dst, a.unsqueeze(-1) * xp[src])
        return out.reshape(n, heads * channels) + t[prefix + "bias"]

    def encode_structure(self, structure, edges):
        t = self.t
        n = structure.shape[0]
        keep = edges[:, 0] != edges[:, 1]                  # GATConv: drop, then add self-loops
        loops = torch.arange(n)
        src = torch.cat([edges[keep, 0], loops])
        dst = torch.cat([edges[keep, 1], loops])
        h = F.elu(self.gat("structure_encoder.gat1.", structure, src, dst))
        h = self.gat("structure_encoder.gat2.", h, src, dst)
        return torch.addmm(t["structure_encoder.head.bias"], h, t["structure_encoder.head.weight"].t())

    def forward(self, scene, modalities=MODALITIES):
        t = self.t
        out = {}
        if "P" in modalities:
            out["P"] = self.encode_points(scene["points"], scene["centre"])
        if "S" in modalities:
            out["S"] = self.encode_structure(scene["structure"], scene["edges"])
        if "R" in modalities:
            out["R"] = torch.addmm(t["relationship_encoder.bias"], scene["relationships"],
                                   t["relationship_encoder.weight"].t())
        if "A" in modalities:
            out["A"] = torch.addmm(t["attribute_encoder.bias"], scene["attributes"],
                                   t["attribute_encoder.weight"].t())
        for k in out:
            out[k] = F.normalize(out[k], dim=1, eps=1e-12)
        idx = torch.tensor([MODALITIES.index(k) for k in MODALITIES if k in modalities])
        weights = torch.softmax(t["fusion.modality_logits"][idx], dim=0)
        out["joint"] = torch.cat([w * out[k] for w, k in
                                  zip(weights, [k for k in MODALITIES if k in modalities])], dim=1)
        return out


def load_scene(directory):
    scene = {name: torch.from_numpy(np.load(os.path.join(directory, name + ".npy")))
             for name in ("points", "structure", "relationships", "attributes", "centre")}
    scene["edges"] = torch.from_numpy(np.load(os.path.join(directory, "edges.npy")).astype(np.int64))
    return scene


def time_call(fn, reps):
    """Median wall-clock and CPU milliseconds of fn() over reps calls, after warm-up."""
    for _ in range(3):
        fn()
    wall, cpu = [], []
    for _ in range(reps):
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        cpu.append((time.process_time() - c0) * 1e3)
        wall.append((time.perf_counter() - w0) * 1e3)
    return statistics.median(wall), statistics.median(cpu)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--inputs", required=True)
    parser.add_argument("--reps", type=int, default=30)
    parser.add_argument("--check", action="store_true", help="parity only, no timing")
    parser.add_argument("--tolerance", type=float, default=1e-4)
    args = parser.parse_args()

    torch.set_num_threads(1)
    tensors, metadata = read_safetensors(os.path.join(args.inputs, "model.safetensors"))
    scene = load_scene(os.path.join(args.inputs, "scene"))
    result = {"torch": torch.__version__, "threads": torch.get_num_threads(),
              "objects": int(scene["points"].shape[0]), "points": int(scene["points"].shape[1]),
              "OPENBLAS_CORETYPE": os.environ.get("OPENBLAS_CORETYPE"),
              "OPENBLAS_L2_SIZE": os.environ.get("OPENBLAS_L2_SIZE")}

    parity = {}
    with torch.no_grad():
        for form in ("addmm", "conv1d"):
            got = Reference(tensors, form)(scene)
            for k in ("joint",) + MODALITIES:
                cpp = np.load(os.path.join(args.inputs, "cpp", k + ".npy"))
                diff = float(np.max(np.abs(cpp.astype(np.float64) - got[k].numpy())))
                parity[f"{form}.{k}"] = diff
    result["parity_max_abs_diff"] = parity
    worst = max(parity.values())
    result["parity_ok"] = worst <= args.tolerance

    if not args.check:
        flops = 2.0 * result["objects"] * result["points"] * (3 * 64 + 64 * 128 + 128 * 256) \
            + 2.0 * result["objects"] * 256 * 100
        with torch.no_grad():
            for form in ("addmm", "conv1d"):
                model = Reference(tensors, form)
                wall, cpu = time_call(lambda: model(scene), args.reps)
                result[f"embed_{form}_ms"] = {"wall": wall, "cpu": cpu}
                wall, cpu = time_call(lambda: model.encode_points(scene["points"], scene["centre"]),
                                      args.reps)
                result[f"object_encoder_{form}_ms"] = {"wall": wall, "cpu": cpu}
                result[f"object_encoder_{form}_gflops_cpu"] = flops / (cpu * 1e-3) / 1e9
    json.dump(result, sys.stdout, indent=1)
    print()
    if args.check and not result["parity_ok"]:
        print(f"parity: max |C++ - PyTorch| = {worst:g} > {args.tolerance:g}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
