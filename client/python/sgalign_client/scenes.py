"""Scene graphs for the service from numpy arrays or files.

A scene graph (proto message ``sgalign.v1.SceneGraph``) is a list of objects, each with a label,
attribute words and its own points, plus directed relationships between objects. The service
validates every scene (docs/api.md, "Errors"); these helpers only pack arrays into the message.
"""

from __future__ import annotations

import json
from typing import Dict, Mapping, Optional, Sequence, Union

import numpy as np
from google.protobuf import json_format

from sgalign.v1 import sgalign_pb2

SceneGraph = sgalign_pb2.SceneGraph
Attributes = Mapping[str, Sequence[str]]  # kind -> words, e.g. {"color": ["white"]}


def _add_attributes(obj: sgalign_pb2.SceneObject, attributes: Attributes) -> None:
    for kind, words in attributes.items():
        obj.attributes.add(kind=kind, words=list(words))


def _add_relationships(scene: SceneGraph, relationships: Optional[np.ndarray]) -> None:
    """(M, 3) rows of (subject_id, object_id, predicate index); None for none."""
    for subject, target, predicate in np.asarray(
            relationships if relationships is not None else np.zeros((0, 3)), dtype=np.int64):
        scene.relationships.add(subject_id=int(subject), object_id=int(target),
                                predicate=int(predicate))


def scene_from_arrays(points: np.ndarray,
                      object_ids: np.ndarray,
                      labels: Union[Mapping[int, str], str] = "object",
                      rgb: Optional[np.ndarray] = None,
                      relationships: Optional[np.ndarray] = None,
                      attributes: Optional[Mapping[int, Attributes]] = None,
                      scene_id: str = "",
                      keep_scan_cloud: bool = False) -> SceneGraph:
    """A scene graph from one labelled point cloud.

    points: (N, 3) float array, metres. object_ids: (N,) integer array, the object (instance) of
    each point; 0 means "in no object" (such points are only kept in the scan cloud).
    labels: object id -> semantic label, or one label for every object. rgb: (N, 3) uint8.
    relationships: (M, 3) integer array of (subject_id, object_id, predicate index into the 41
    3DSSG predicates). attributes: object id -> {kind: [words]}. keep_scan_cloud: also send the
    whole cloud with its ids (the full-cloud registration baseline uses it).

    One object per distinct non-zero id, in ascending id order.
    """
    points = np.asarray(points, dtype=np.float32)
    object_ids = np.asarray(object_ids).astype(np.int64, copy=False)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"points must have shape (N, 3), not {points.shape}")
    if object_ids.shape != (points.shape[0],):
        raise ValueError(f"object_ids must have shape ({points.shape[0]},), not {object_ids.shape}")
    if rgb is not None:
        rgb = np.asarray(rgb)
        if rgb.shape != points.shape:
            raise ValueError(f"rgb must have shape {points.shape}, not {rgb.shape}")
        rgb = np.clip(rgb, 0, 255).astype(np.uint8)
    scene = SceneGraph(scene_id=scene_id)
    for object_id in np.unique(object_ids):
        if object_id == 0:
            continue
        rows = object_ids == object_id
        obj = scene.objects.add(id=int(object_id))
        obj.label = labels if isinstance(labels, str) else labels.get(int(object_id), "object")
        obj.points.xyz.extend(points[rows].ravel().tolist())
        if rgb is not None:
            obj.points.rgb = rgb[rows].tobytes()
        _add_attributes(obj, (attributes or {}).get(int(object_id), {}))
    _add_relationships(scene, relationships)
    if keep_scan_cloud:
        scene.scan_cloud.points.xyz.extend(points.ravel().tolist())
        if rgb is not None:
            scene.scan_cloud.points.rgb = rgb.tobytes()
        scene.scan_cloud.object_ids.extend(object_ids.tolist())
    return scene


def graph_from_arrays(object_ids: Sequence[int],
                      labels: Union[Mapping[int, str], Sequence[str], str] = "object",
                      centroids: Optional[np.ndarray] = None,
                      box_sizes: Optional[np.ndarray] = None,
                      relationships: Optional[np.ndarray] = None,
                      attributes: Optional[Mapping[int, Attributes]] = None,
                      scene_id: str = "") -> SceneGraph:
    """A graph-only scene graph (objects without points), as a scene-graph builder reports it.

    object_ids: (K,) integer ids. labels: id -> label, a sequence in the order of object_ids, or
    one label for all. centroids: (K, 3) metres, or None for a graph without positions (matched
    on relationships and attributes only). box_sizes: (K, 3) full extents of axis-aligned boxes
    about the centroids, or None. relationships and attributes as in scene_from_arrays. The
    service aligns such scenes with its graph-only model (AlignResult.modalities_used says which
    modalities it used) and registers them from the matched centroids (seed "object_centres").
    """
    ids = np.asarray(object_ids).astype(np.int64, copy=False)
    if ids.ndim != 1:
        raise ValueError(f"object_ids must have shape (K,), not {ids.shape}")
    for name, array in (("centroids", centroids), ("box_sizes", box_sizes)):
        if array is not None and np.asarray(array).shape != (ids.shape[0], 3):
            raise ValueError(f"{name} must have shape ({ids.shape[0]}, 3), "
                             f"not {np.asarray(array).shape}")
    if box_sizes is not None and centroids is None:
        raise ValueError("box_sizes need centroids (the boxes' centres)")
    scene = SceneGraph(scene_id=scene_id)
    for k, object_id in enumerate(ids.tolist()):
        obj = scene.objects.add(id=int(object_id))
        if isinstance(labels, str):
            obj.label = labels
        elif isinstance(labels, Mapping):
            obj.label = labels.get(int(object_id), "object")
        else:
            obj.label = labels[k]
        if centroids is not None:
            x, y, z = (float(v) for v in np.asarray(centroids, dtype=np.float64)[k])
            obj.centroid.x, obj.centroid.y, obj.centroid.z = x, y, z
            if box_sizes is not None:
                obj.box.centre.CopyFrom(obj.centroid)
                sx, sy, sz = (float(v) for v in np.asarray(box_sizes, dtype=np.float64)[k])
                obj.box.size.x, obj.box.size.y, obj.box.size.z = sx, sy, sz
        _add_attributes(obj, (attributes or {}).get(int(object_id), {}))
    _add_relationships(scene, relationships)
    return scene


def arrays_from_subscan_npy(path: str) -> Dict[str, np.ndarray]:
    """The columns of a 3RScan sub-scan dump (data.npy, docs/file-formats.md) as plain arrays:
    "points" (N, 3) float32, "object_ids" (N,), and "rgb" (N, 3) uint8, "global_id", "nyu40",
    "eigen13", "rio27" where the file has them. Feed them to scene_from_arrays."""
    table = np.load(path, allow_pickle=False)
    if table.dtype.names is None:
        raise ValueError(f"{path}: not a structured array (a data.npy has named fields)")
    fields = {name.lower(): name for name in table.dtype.names}
    for required in ("x", "y", "z", "objectid"):
        if required not in fields:
            raise ValueError(f"{path}: no field {required!r}")
    out = {
        "points": np.stack([table[fields[c]] for c in "xyz"], axis=1).astype(np.float32),
        "object_ids": table[fields["objectid"]].astype(np.int32),
    }
    if all(c in fields for c in ("red", "green", "blue")):
        out["rgb"] = np.stack([table[fields[c]] for c in ("red", "green", "blue")],
                              axis=1).astype(np.uint8)
    for key, name in (("global_id", "globalid"), ("nyu40", "nyu40"), ("eigen13", "eigen13"),
                      ("rio27", "rio27")):
        if name in fields:
            out[key] = table[fields[name]].astype(np.int32)
    return out


def read_scene_json(path: str) -> SceneGraph:
    """A scene from a JSON file in the proto JSON mapping (docs/api.md): a SceneGraph message or
    an UploadSceneRequest (the body of REST POST /v1/scenes). Unknown fields are an error.

    The other file formats (the project's scene-graph JSON, 3DSSG, PLY) are read by the C++
    loaders (`sgalign upload FILE` prints the scene refs); data.npy sub-scans load with
    arrays_from_subscan_npy."""
    with open(path, encoding="utf-8") as f:
        doc = json.load(f)
    if not isinstance(doc, dict):
        raise ValueError(f"{path}: not a JSON object")
    if set(doc) == {"scene"}:
        doc = doc["scene"]
    try:
        return json_format.ParseDict(doc, SceneGraph())
    except json_format.ParseError as e:
        raise ValueError(f"{path}: not a sgalign.v1.SceneGraph in the proto JSON mapping: {e}") from e


def write_scene_json(scene: SceneGraph, path: str) -> None:
    """Writes a scene as the proto JSON mapping of an UploadSceneRequest, the body that
    `curl -X POST .../v1/scenes -d @FILE` sends."""
    body = json_format.MessageToDict(sgalign_pb2.UploadSceneRequest(scene=scene))
    with open(path, "w", encoding="utf-8") as f:
        json.dump(body, f)


def points_of(cloud: sgalign_pb2.PointCloud) -> np.ndarray:
    """A packed PointCloud's points as an (N, 3) float32 array."""
    return np.asarray(cloud.xyz, dtype=np.float32).reshape(-1, 3)


__all__ = ["SceneGraph", "scene_from_arrays", "graph_from_arrays", "arrays_from_subscan_npy",
           "read_scene_json", "write_scene_json", "points_of"]
