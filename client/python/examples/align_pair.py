#!/usr/bin/env python3
"""Aligns, checks the overlap of and registers two 3RScan sub-scans through a running
sgalign-server, then mosaics all the scans given; prints the results (numpy arrays).

    PYTHONPATH=client/python:build/client/python /usr/bin/python3 \\
        client/python/examples/align_pair.py --server 127.0.0.1:50051 \\
        --objects out/demo/data/subscenes/objects_test.json \\
        --relationships out/demo/data/subscenes/relationships_test.json \\
        out/demo/data/subscenes/scenes/<scan>_0/data.npy out/demo/data/subscenes/scenes/<scan>_1/data.npy

Each data.npy is a sub-scan dump (docs/file-formats.md); --objects and --relationships (3DSSG
files, as `sgalign generate` writes them) give the objects their labels, attribute words and
relationships.
"""

import argparse
import json
import os
import sys

import numpy as np

from sgalign_client import Client, arrays_from_subscan_npy, scene_from_arrays


def load_scene(path: str, objects_json: dict, relationships_json: dict):
    """A scene from a data.npy; the scan id is the folder's name (3RScan's layout)."""
    scan = os.path.basename(os.path.dirname(os.path.abspath(path)))
    columns = arrays_from_subscan_npy(path)
    entry = next((s for s in objects_json.get("scans", []) if s["scan"] == scan), None)
    labels, attributes = {}, {}
    for o in (entry or {}).get("objects", []):
        labels[int(o["id"])] = o["label"]
        attributes[int(o["id"])] = {k: v if isinstance(v, list) else [v]
                                    for k, v in o.get("attributes", {}).items()}
    triples = [r[:3] for s in relationships_json.get("scans", []) if s["scan"] == scan
               for r in s["relationships"]]
    return scene_from_arrays(columns["points"], columns["object_ids"], labels=labels or "object",
                             rgb=columns.get("rgb"), attributes=attributes,
                             relationships=np.array(triples, dtype=np.int64).reshape(-1, 3),
                             scene_id=scan)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scans", nargs="+", help="data.npy files; the first two are the pair")
    parser.add_argument("--server", default=os.environ.get("SGALIGN_SERVER", "127.0.0.1:50051"))
    parser.add_argument("--token", default=os.environ.get("SGALIGN_TOKEN"))
    parser.add_argument("--objects", help="3DSSG objects.json with the scans' labels")
    parser.add_argument("--relationships", help="3DSSG relationships.json of the scans")
    parser.add_argument("--top-k", type=int, default=3)
    args = parser.parse_args()
    if len(args.scans) < 2:
        parser.error("give at least two scans")
    objects_json = json.load(open(args.objects)) if args.objects else {}
    relationships_json = json.load(open(args.relationships)) if args.relationships else {}

    np.set_printoptions(precision=3, suppress=True)
    with Client(args.server, token=args.token) as client:
        refs = [client.upload(load_scene(p, objects_json, relationships_json)) for p in args.scans]
        print("uploaded:", *refs, sep="\n  ")
        src, ref = refs[0], refs[1]

        alignment = client.align(src, ref, top_k=args.top_k)
        print(f"\nalign: xi = {alignment.alignment_score:.3f}, overlapping = "
              f"{alignment.overlapping}, {len(alignment.src_ids)} assigned pairs")
        for s, r, score in zip(alignment.src_ids, alignment.ref_ids, alignment.scores):
            print(f"  {s:4d} -> {r:4d}  {score:.3f}")

        decision = client.overlap(src, ref)
        print(f"\noverlap: {decision.overlapping} (xi {decision.alignment_score:.3f}, "
              f"threshold {decision.threshold:.2f}, verified {decision.verified})")

        registration = client.register(src, ref)
        print(f"\nregister: success = {registration.success} (seed {registration.seed}, "
              f"fitness {registration.fitness:.3f}, rmse {registration.rmse:.4f} m)")
        print(registration.transform)

        mosaic = client.mosaic(refs, progress=lambda p: print(
            f"  mosaic {p.state.lower()}: {p.done}/{p.total} pairs", file=sys.stderr))
        print(f"\nmosaic: {int(mosaic.placed.sum())} of {len(refs)} scans placed")
        for i, pose in enumerate(mosaic.poses):
            print(f"  scan {i}: translation {pose[:3, 3]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
