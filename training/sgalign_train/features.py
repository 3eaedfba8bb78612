"""Reads a feature export directory (`sgalign features DATASET --split S --out DIR`).

Layout (written by the C++ pre-processing, method.md section 2):
  index.json          {"format": "sgalign-features", "version": 1, "num_points": P,
                       "vocabulary": ..., "vocab_size": V, "options": {...},
                       "scenes": [{"id", "object_offset", "num_objects", "edge_offset",
                                   "num_edges"}],
                       "pairs": [{"src", "ref", "overlap", "anchors": [[src_row, ref_row]]}]}
  points.npy          float32 [total_objects, P, 3]   world frame of each scene
  centres.npy         float32 [num_scenes, 3]
  structure.npy       float32 [total_objects, 3]
  relationships.npy   float32 [total_objects, 41]
  attributes.npy      float32 [total_objects, V]
  object_ids.npy      int32   [total_objects]
  edges.npy           int32   [total_edges, 2]        rows local to the scene

Training never recomputes any of these features: this module only reads, checks and batches.
A malformed directory raises FeatureFormatError naming the file and the problem; nothing is
returned half-read.
"""

import json
import os
from dataclasses import dataclass
from typing import Dict, List, Optional, Sequence

import numpy as np
import torch

NUM_PREDICATES = 41


class FeatureFormatError(ValueError):
    """The feature directory does not follow the format above."""


@dataclass(frozen=True)
class SceneSlice:
    """Where one scene's rows live in the concatenated arrays."""
    scene_id: str
    object_offset: int
    num_objects: int
    edge_offset: int
    num_edges: int


@dataclass(frozen=True)
class ScenePair:
    """A (source, reference) pair of scenes with its ground-truth node correspondences."""
    src: int                # scene index
    ref: int                # scene index
    overlap: float
    anchors: np.ndarray     # int64 [k, 2]: (source row, reference row), rows local to each scene


def _require(cond: bool, message: str) -> None:
    if not cond:
        raise FeatureFormatError(message)


class FeatureSet:
    """An opened feature directory. Arrays are memory-mapped, read-only; safe to share."""

    def __init__(self, root: str):
        self.root = root
        index_path = os.path.join(root, "index.json")
        try:
            with open(index_path, "r", encoding="utf-8") as f:
                index = json.load(f)
        except FileNotFoundError as e:
            raise FeatureFormatError(f"{index_path}: no such file (not a feature directory)") from e
        except json.JSONDecodeError as e:
            raise FeatureFormatError(f"{index_path}: invalid JSON: {e}") from e
        _require(isinstance(index, dict) and index.get("format") == "sgalign-features",
                 f"{index_path}: 'format' is not 'sgalign-features'")
        _require(index.get("version") == 1,
                 f"{index_path}: unsupported version {index.get('version')!r} (expected 1)")
        self.index = index
        try:
            self.num_points = int(index["num_points"])
            self.vocab_size = int(index["vocab_size"])
            self.vocabulary = index.get("vocabulary", "")
            self.options: Dict = dict(index.get("options", {}))
            self.scenes: List[SceneSlice] = [
                SceneSlice(str(s["id"]), int(s["object_offset"]), int(s["num_objects"]),
                           int(s["edge_offset"]), int(s["num_edges"])) for s in index["scenes"]]
            pairs = []
            for p in index["pairs"]:
                anchors = np.asarray(p["anchors"], dtype=np.int64).reshape(-1, 2)
                pairs.append(ScenePair(int(p["src"]), int(p["ref"]), float(p.get("overlap", 0.0)),
                                       anchors))
            self.pairs: List[ScenePair] = pairs
        except (KeyError, TypeError, ValueError) as e:
            raise FeatureFormatError(f"{index_path}: missing or malformed field: {e}") from e

        self.points = self._load("points.npy", np.float32, 3)
        self.centres = self._load("centres.npy", np.float32, 2)
        self.structure = self._load("structure.npy", np.float32, 2)
        self.relationships = self._load("relationships.npy", np.float32, 2)
        self.attributes = self._load("attributes.npy", np.float32, 2)
        self.object_ids = self._load("object_ids.npy", np.int32, 1)
        self.edges = self._load("edges.npy", np.int32, 2)
        self._check_shapes()

    def _load(self, name: str, dtype, ndim: int) -> np.ndarray:
        path = os.path.join(self.root, name)
        try:
            array = np.load(path, mmap_mode="r", allow_pickle=False)
        except FileNotFoundError as e:
            raise FeatureFormatError(f"{path}: no such file") from e
        except ValueError as e:
            raise FeatureFormatError(f"{path}: not a NumPy array file: {e}") from e
        _require(array.dtype == dtype, f"{path}: dtype {array.dtype}, expected {np.dtype(dtype)}")
        _require(array.ndim == ndim, f"{path}: {array.ndim} dimensions, expected {ndim}")
        return array

    def _check_shapes(self) -> None:
        n = self.total_objects
        _require(self.points.shape == (n, self.num_points, 3),
                 f"points.npy: shape {self.points.shape}, expected ({n}, {self.num_points}, 3)")
        _require(self.centres.shape == (len(self.scenes), 3),
                 f"centres.npy: shape {self.centres.shape}, expected ({len(self.scenes)}, 3)")
        _require(self.structure.shape == (n, 3), f"structure.npy: shape {self.structure.shape}")
        _require(self.relationships.shape == (n, NUM_PREDICATES),
                 f"relationships.npy: shape {self.relationships.shape}, expected ({n}, 41)")
        _require(self.attributes.shape == (n, self.vocab_size),
                 f"attributes.npy: shape {self.attributes.shape}, expected ({n}, {self.vocab_size})")
        _require(self.object_ids.shape == (n,), f"object_ids.npy: shape {self.object_ids.shape}")
        _require(self.edges.ndim == 2 and self.edges.shape[1] == 2,
                 f"edges.npy: shape {self.edges.shape}, expected (E, 2)")
        next_object, next_edge = 0, 0
        for i, s in enumerate(self.scenes):
            _require(s.object_offset == next_object and s.edge_offset == next_edge,
                     f"index.json: scene {i} ({s.scene_id}) offsets are not contiguous")
            next_object += s.num_objects
            next_edge += s.num_edges
            e = self.edges[s.edge_offset:s.edge_offset + s.num_edges]
            _require(e.size == 0 or (e.min() >= 0 and e.max() < s.num_objects),
                     f"edges.npy: scene {i} ({s.scene_id}) has an edge row outside [0, {s.num_objects})")
        _require(next_edge == self.edges.shape[0],
                 f"edges.npy: {self.edges.shape[0]} rows, index.json accounts for {next_edge}")
        for j, p in enumerate(self.pairs):
            _require(0 <= p.src < len(self.scenes) and 0 <= p.ref < len(self.scenes),
                     f"index.json: pair {j} names a scene index out of range")
            ns, nr = self.scenes[p.src].num_objects, self.scenes[p.ref].num_objects
            a = p.anchors
            _require(a.size == 0 or (a[:, 0].min() >= 0 and a[:, 0].max() < ns and
                                     a[:, 1].min() >= 0 and a[:, 1].max() < nr),
                     f"index.json: pair {j} has an anchor row out of range")

    @property
    def total_objects(self) -> int:
        return sum(s.num_objects for s in self.scenes)

    @property
    def structure_edges(self) -> str:
        """Which edges the structure graph uses ("relationships" or "complete")."""
        return str(self.options.get("structure_edges", "relationships"))

    @property
    def frame(self) -> str:
        """The frame of the inputs: "world" (the paper's), "invariant" (sgalign-inv), or "graph"
        (an invariant-frame export of object positions without points, sgalign-graph)."""
        if self.options.get("geometry") == "centres":
            return "graph"
        return str(self.options.get("frame", "world"))

    def scene_rows(self, scene: int) -> slice:
        s = self.scenes[scene]
        return slice(s.object_offset, s.object_offset + s.num_objects)

    def scene_edges(self, scene: int) -> np.ndarray:
        s = self.scenes[scene]
        return np.asarray(self.edges[s.edge_offset:s.edge_offset + s.num_edges], dtype=np.int64)


@dataclass
class GraphBatch:
    """Model inputs for several scene graphs laid out one after another (a disjoint union).

    edge_index holds the structure edges of all graphs as global rows [2, E] (source, target),
    self-loops already removed and one self-loop per node added (GATConv semantics), so both
    GAT layers share it.
    """
    points: torch.Tensor          # [N, P, 3], origin already subtracted
    structure: torch.Tensor       # [N, 3]
    relationships: torch.Tensor   # [N, 41]
    attributes: torch.Tensor      # [N, V]
    edge_index: torch.Tensor      # [2, E] int64
    graph_of_node: Optional[torch.Tensor] = None   # [N] int64: which graph node i belongs to

    @property
    def num_nodes(self) -> int:
        return self.structure.shape[0]


@dataclass
class PairBatch:
    """A batch of scene pairs: graphs (src_0, ref_0, src_1, ref_1, ...) plus alignment labels.

    pair_of_node[i] = which pair node i belongs to; the candidates of a node are the other nodes
    of its own pair (both graphs, method.md sections 4 and 5). positives [K, 2] = global rows
    (a_i, b_i) used as positives by the losses; eval_anchors = all ground-truth anchors.
    is_source[i] tells whether node i is in its pair's source graph.
    """
    graphs: GraphBatch
    pair_of_node: torch.Tensor    # [N] int64
    is_source: torch.Tensor       # [N] bool
    positives: torch.Tensor       # [K, 2] int64
    eval_anchors: torch.Tensor    # [K', 2] int64


def add_self_loops(edges: np.ndarray, num_nodes: int) -> np.ndarray:
    """Edges [E, 2] (source, target) -> [2, E'] without existing self-loops, plus one per node."""
    edges = edges[edges[:, 0] != edges[:, 1]]
    loops = np.arange(num_nodes, dtype=np.int64)
    src = np.concatenate([edges[:, 0], loops])
    dst = np.concatenate([edges[:, 1], loops])
    return np.stack([src, dst])


def build_graph_batch(features: FeatureSet, scenes: Sequence[int],
                      origins: Sequence[np.ndarray],
                      num_points: Optional[int] = None) -> GraphBatch:
    """Stacks the given scenes; scene k's points are shifted by -origins[k].

    num_points < features.num_points keeps the first num_points samples of each object
    (the prefix of a farthest-point sample is itself a farthest-point sample).
    """
    points, structure, rels, attrs, edges, graph_of_node = [], [], [], [], [], []
    offset = 0
    for k, (scene, origin) in enumerate(zip(scenes, origins)):
        rows = features.scene_rows(scene)
        p = np.asarray(features.points[rows])
        if num_points is not None and num_points < p.shape[1]:
            p = p[:, :num_points]
        points.append(p - np.asarray(origin, dtype=np.float32).reshape(1, 1, 3))
        structure.append(np.asarray(features.structure[rows]))
        rels.append(np.asarray(features.relationships[rows]))
        attrs.append(np.asarray(features.attributes[rows]))
        n = rows.stop - rows.start
        graph_of_node.append(np.full(n, k, dtype=np.int64))
        edges.append(add_self_loops(features.scene_edges(scene), n) + offset)
        offset += n
    return GraphBatch(
        points=torch.from_numpy(np.ascontiguousarray(np.concatenate(points), dtype=np.float32)),
        structure=torch.from_numpy(np.concatenate(structure).astype(np.float32, copy=False)),
        relationships=torch.from_numpy(np.concatenate(rels).astype(np.float32, copy=False)),
        attributes=torch.from_numpy(np.concatenate(attrs).astype(np.float32, copy=False)),
        edge_index=torch.from_numpy(np.concatenate(edges, axis=1)),
        graph_of_node=torch.from_numpy(np.concatenate(graph_of_node)))


def build_pair_batch(features: FeatureSet, pair_indices: Sequence[int],
                     positives_per_pair: Sequence[np.ndarray],
                     num_points: Optional[int] = None) -> PairBatch:
    """Graphs of the given pairs; both scenes of a pair use the SOURCE scene's centre as origin
    (method.md section 2, "Frame"). positives_per_pair[j] = anchor rows [k, 2] local to the
    scenes of pair_indices[j]."""
    scenes, origins = [], []
    pair_of_node, is_source, positives, anchors = [], [], [], []
    offset = 0
    for j, (pi, pos) in enumerate(zip(pair_indices, positives_per_pair)):
        pair = features.pairs[pi]
        origin = features.centres[pair.src]
        scenes += [pair.src, pair.ref]
        origins += [origin, origin]
        ns = features.scenes[pair.src].num_objects
        nr = features.scenes[pair.ref].num_objects
        pair_of_node.append(np.full(ns + nr, j, dtype=np.int64))
        is_source.append(np.concatenate([np.ones(ns, bool), np.zeros(nr, bool)]))
        shift = np.array([offset, offset + ns], dtype=np.int64)
        positives.append(np.asarray(pos, dtype=np.int64).reshape(-1, 2) + shift)
        anchors.append(pair.anchors + shift)
        offset += ns + nr
    return PairBatch(
        graphs=build_graph_batch(features, scenes, origins, num_points),
        pair_of_node=torch.from_numpy(np.concatenate(pair_of_node)),
        is_source=torch.from_numpy(np.concatenate(is_source)),
        positives=torch.from_numpy(np.concatenate(positives)),
        eval_anchors=torch.from_numpy(np.concatenate(anchors)))


def choose_positives(features: FeatureSet, fraction: float, seed: int) -> List[np.ndarray]:
    """The seed-aligned pairs E of the paper (section 3.3): per pair a fixed random subset of
    round(fraction * k) of its k anchors, at least one when the pair has any; deterministic in
    seed."""
    if not 0.0 < fraction <= 1.0:
        raise ValueError(f"anchor fraction must be in (0, 1], got {fraction}")
    rng = np.random.default_rng(seed)
    chosen = []
    for pair in features.pairs:
        k = pair.anchors.shape[0]
        take = 0 if k == 0 else max(1, int(round(fraction * k)))
        rows = np.sort(rng.permutation(k)[:take])
        chosen.append(pair.anchors[rows])
    return chosen
