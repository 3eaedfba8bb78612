#!/usr/bin/python3
"""Diagnostics of a model on a feature export: does each modality tell nodes apart, and how
consistent are the structure inputs of the two scenes of a pair (docs/results-notes.md).

  /usr/bin/python3 training/embedding_stats.py --model models/sgaligner.safetensors \
      --features FEATDIR [--json OUT]

Per modality of the model: the spread of its embeddings over the nodes of a scene (mean over
dimensions of the standard deviation over nodes; median over scenes; unit vectors, so 0 means
every node gets the same embedding) and the smallest cosine between two scenes' mean
embeddings (1 means one vector for all scenes). Per export: how often the structure root (the
row with c_root - c_i = 0) is the same object in both scenes of a pair, the anchors' structure
feature differences, and the structure graph's distinct directed edges per node.
Each scene is embedded with its own centre as origin (as `sgalign embed` does) for the spread.
Per single modality of the model: node-matching MRR / Hits@1 of that modality alone over every
anchor of every pair (as `sgalign eval` ranks them: both scenes with the source centre as origin,
candidates = all other nodes of both graphs), which `sgalign eval` does not report for S, R, A
alone.
"""

import argparse
import json
import os
import sys

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from sgalign_train.export import load_model  # noqa: E402
from sgalign_train.features import FeatureSet, build_graph_batch  # noqa: E402
from sgalign_train.trainer import evaluate, select_pairs  # noqa: E402


def modality_spread(model, features: FeatureSet, num_points: int) -> dict:
    model.eval()
    spreads, means = {}, {}
    with torch.no_grad():
        for scene in range(len(features.scenes)):
            if features.scenes[scene].num_objects < 2:
                continue
            batch = build_graph_batch(features, [scene], [features.centres[scene]], num_points)
            for name, value in model(batch).items():
                if name == "joint":
                    continue
                e = value.numpy()
                spreads.setdefault(name, []).append(float(e.std(0).mean()))
                m = e.mean(0)
                means.setdefault(name, []).append(m / max(np.linalg.norm(m), 1e-12))
    out = {}
    for name in spreads:
        m = np.stack(means[name])
        out[name] = {"node_spread_median": float(np.median(spreads[name])),
                     "node_spread_max": float(np.max(spreads[name])),
                     "min_cosine_between_scene_means": float((m @ m.T).min())}
    return out


def structure_consistency(features: FeatureSet) -> dict:
    same_root, differences = 0, []
    for pair in features.pairs:
        rs, rr = features.scene_rows(pair.src), features.scene_rows(pair.ref)
        s, r = np.asarray(features.structure[rs]), np.asarray(features.structure[rr])
        ids_s, ids_r = np.asarray(features.object_ids[rs]), np.asarray(features.object_ids[rr])
        root_s = ids_s[np.argmin(np.linalg.norm(s, axis=1))]
        root_r = ids_r[np.argmin(np.linalg.norm(r, axis=1))]
        same_root += int(root_s == root_r)
        differences += [float(np.linalg.norm(s[i] - r[j])) for i, j in pair.anchors]
    per_node, density = [], []
    for scene, info in enumerate(features.scenes):
        n = info.num_objects
        if n < 2:
            continue
        distinct = {tuple(e) for e in features.scene_edges(scene).tolist() if e[0] != e[1]}
        per_node.append(len(distinct) / n)
        density.append(len(distinct) / (n * (n - 1)))
    return {"pairs": len(features.pairs), "pairs_with_same_root": same_root,
            "anchor_structure_difference_median_m": float(np.median(differences)) if differences else None,
            "structure_edges": features.structure_edges,
            "edges_per_node_median": float(np.median(per_node)),
            "share_of_complete_graph_median": float(np.median(density))}


def single_modality_ranks(model, features: FeatureSet, num_points: int,
                          batch_pairs: int = 8) -> dict:
    """{modality: {"mrr", "hits@1", ...}} of each of the model's modalities alone (the
    training validation's ranks, trainer.evaluate)."""
    pairs = select_pairs(features, None, 0)
    return {m: evaluate(model, features, pairs, batch_pairs, num_points, [m])
            for m in model.modalities}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--model", required=True)
    p.add_argument("--features", required=True)
    p.add_argument("--json", help="also write the figures here")
    args = p.parse_args(argv)
    torch.set_num_threads(1)
    model, metadata = load_model(args.model)
    features = FeatureSet(args.features)
    num_points = int(metadata.get("num_points", features.num_points))
    report = {"model": args.model, "features": args.features,
              "modalities": modality_spread(model, features, num_points),
              "structure": structure_consistency(features),
              "single_modality_ranks": single_modality_ranks(model, features, num_points)}
    text = json.dumps(report, indent=2)
    print(text)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            f.write(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
