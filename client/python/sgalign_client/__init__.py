"""Python client of the sgalign service (docs/service.md, "Python client").

The gRPC stubs (package `sgalign.v1`) are generated from proto/sgalign/v1/sgalign.proto by the
build (target sgalign_python_stubs, into <build>/client/python) with Debian's protoc and
grpc_python_plugin; put that folder and client/python on PYTHONPATH, or install both
(`cmake --install`).
"""

try:
    from sgalign.v1 import sgalign_pb2  # noqa: F401  (generated at build time)
except ImportError as e:  # pragma: no cover - a message for a missing build step
    raise ImportError(
        "sgalign_client needs the generated stubs (sgalign.v1.sgalign_pb2): build the target "
        "sgalign_python_stubs and add <build>/client/python to PYTHONPATH") from e

from sgalign_client.client import (Alignment, Client, JobProgress, Mosaic, OverlapDecision,
                                   Registration, SgalignError)
from sgalign_client.client import Changes, ObjectChange
from sgalign_client.client import Localization
from sgalign_client.scenes import (SceneGraph, arrays_from_subscan_npy, graph_from_arrays,
                                   points_of, read_scene_json, scene_from_arrays,
                                   write_scene_json)

__all__ = ["Alignment", "Changes", "Localization", "ObjectChange", "Client",
           "JobProgress", "Mosaic", "OverlapDecision", "Registration",
           "SgalignError", "SceneGraph", "arrays_from_subscan_npy", "graph_from_arrays",
           "points_of",
           "read_scene_json", "scene_from_arrays", "write_scene_json", "sgalign_pb2"]
