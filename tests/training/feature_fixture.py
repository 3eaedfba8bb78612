"""Test fixture: writes a small synthetic feature directory in the format of
`sgalign features` (index.json + .npy arrays), for the Python unit tests of training/.

It is NOT a second pre-processing path: the values are random stand-ins with the right shapes
and a learnable signal (the same object looks alike in two sub-scenes of one room); the real
features come from the C++ exporter, which the integration tests use.
"""

import json
import os

import numpy as np


def write_feature_fixture(out_dir: str, seed: int = 0, num_rooms: int = 4,
                          scenes_per_room: int = 3, num_points: int = 32,
                          vocab_size: int = 12) -> str:
    rng = np.random.default_rng(seed)
    os.makedirs(out_dir, exist_ok=True)
    scenes, pairs = [], []
    arrays = {k: [] for k in ("points", "centres", "structure", "relationships", "attributes",
                              "object_ids", "edges")}
    obj_offset = edge_offset = 0
    for room in range(num_rooms):
        n = int(rng.integers(8, 14))
        centre = rng.uniform(-3, 3, size=(n, 3))
        size = rng.uniform(0.2, 1.0, size=(n, 3))
        attrs = (rng.random((n, vocab_size)) < 0.25).astype(np.float32)
        rels = rng.integers(0, 3, size=(n, 41)).astype(np.float32)
        members = []
        for _ in range(scenes_per_room):
            keep = np.sort(rng.permutation(n)[:max(3, int(0.75 * n))])
            members.append(keep)
            k = keep.size
            pts = centre[keep, None, :] + size[keep, None, :] * rng.uniform(
                -0.5, 0.5, size=(k, num_points, 3)) + rng.normal(0, 0.01, (k, num_points, 3))
            arrays["points"].append(pts.astype(np.float32))
            arrays["centres"].append(pts.reshape(-1, 3).mean(0).astype(np.float32))
            arrays["structure"].append((centre[keep[0]] - centre[keep]).astype(np.float32))
            arrays["relationships"].append(rels[keep])
            arrays["attributes"].append(attrs[keep])
            arrays["object_ids"].append(keep.astype(np.int32) + 1)
            m = 2 * k
            e = np.stack([rng.integers(0, k, m), rng.integers(0, k, m)], 1).astype(np.int32)
            arrays["edges"].append(e)
            scenes.append({"id": f"room{room}_{len(members) - 1}", "object_offset": obj_offset,
                           "num_objects": int(k), "edge_offset": edge_offset, "num_edges": m})
            obj_offset += k
            edge_offset += m
        first = len(scenes) - scenes_per_room
        for i in range(scenes_per_room):
            for j in range(i + 1, scenes_per_room):
                a, b = members[i], members[j]
                common = np.intersect1d(a, b)
                anchors = [[int(np.searchsorted(a, o)), int(np.searchsorted(b, o))] for o in common]
                pairs.append({"src": first + i, "ref": first + j,
                              "overlap": len(common) / len(a), "anchors": anchors})
    for name in ("points", "structure", "relationships", "attributes", "object_ids", "edges"):
        np.save(os.path.join(out_dir, f"{name}.npy"), np.concatenate(arrays[name]))
    np.save(os.path.join(out_dir, "centres.npy"), np.stack(arrays["centres"]))
    index = {"format": "sgalign-features", "version": 1, "num_points": num_points,
             "vocabulary": "fixture-vocabulary.txt", "vocab_size": vocab_size,
             "options": {"structure_edges": "relationships", "preset": "fixture"},
             "scenes": scenes, "pairs": pairs}
    with open(os.path.join(out_dir, "index.json"), "w", encoding="utf-8") as f:
        json.dump(index, f)
    return out_dir
