"""Writes (and reads back) the model weights file of the model contract: safetensors.

Layout: 8-byte little-endian u64 N, then an N-byte JSON header
  {"<name>": {"dtype": "F32", "shape": [...], "data_offsets": [begin, end]}, ...,
   "__metadata__": {"<key>": "<string>", ...}}
(padded with spaces to a multiple of 8 bytes), then the raw little-endian row-major tensor
bytes, offsets relative to the first byte after the header. Linear weights keep PyTorch's
[out_features, in_features] layout. Written with struct + json + numpy only.

The file holds exactly the contract's tensors (contract_shapes); the uncertainty weights of
the loss are training state and stay out of it. Writing goes to a temporary file that is
renamed into place, so a failed export leaves no partial file.
"""

import json
import os
import re
import struct
from typing import Dict, Tuple

import numpy as np
import torch

from . import MODALITIES
from .model import SGAligner

FORMAT = "sgalign-model"
FORMAT_VERSION = "1"
# The model variant a feature frame trains (the C++ side picks its pre-processing from it).
# "graph": invariant-frame structure features from object positions, no points (an export
# written with `sgalign features --graph-only`).
VARIANT_OF_FRAME = {"world": "sgaligner", "invariant": "sgalign-inv", "graph": "sgalign-graph"}


class ModelFileError(ValueError):
    """A weights file that does not follow the contract."""


def contract_shapes(vocab_size: int) -> Dict[str, Tuple[int, ...]]:
    """Every tensor of the contract with its shape."""
    shapes = {
        "object_encoder.mlp.0.weight": (64, 3), "object_encoder.mlp.0.bias": (64,),
        "object_encoder.mlp.1.weight": (128, 64), "object_encoder.mlp.1.bias": (128,),
        "object_encoder.mlp.2.weight": (256, 128), "object_encoder.mlp.2.bias": (256,),
        "object_encoder.head.weight": (100, 256), "object_encoder.head.bias": (100,),
    }
    for layer, fan_in in (("gat1", 3), ("gat2", 256)):
        prefix = f"structure_encoder.{layer}."
        shapes[prefix + "lin.weight"] = (256, fan_in)
        shapes[prefix + "att_src"] = (2, 128)
        shapes[prefix + "att_dst"] = (2, 128)
        shapes[prefix + "bias"] = (256,)
    shapes.update({
        "structure_encoder.head.weight": (100, 256), "structure_encoder.head.bias": (100,),
        "relationship_encoder.weight": (100, 41), "relationship_encoder.bias": (100,),
        "attribute_encoder.weight": (100, vocab_size), "attribute_encoder.bias": (100,),
        "fusion.modality_logits": (len(MODALITIES),),
    })
    return shapes


_IDENTITY = re.compile(r"^(?P<name>.+) v\d+ fnv1a64:[0-9a-f]{16}$")


def vocabulary_file_name(vocabulary: str) -> str:
    """The file name in a vocabulary identity ("attributes-v1.txt v1 fnv1a64:<16 hex>", as the
    feature export records it); any other text is returned as it is."""
    match = _IDENTITY.match(vocabulary)
    return match.group("name") if match else vocabulary


def model_metadata(model: SGAligner, num_points: int, vocabulary: str, structure_edges: str,
                   training: Dict, frame: str = "world") -> Dict[str, str]:
    """The contract's __metadata__ (all values strings). `vocabulary` is the feature export's
    vocabulary identity: the file name goes to "vocabulary" (the service looks for that file
    next to the model), the whole identity to "vocabulary_identity"."""
    return {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "variant": VARIANT_OF_FRAME[frame],
        "modalities": ",".join(model.modalities),
        "num_points": str(num_points),
        "vocab_size": str(model.vocab_size),
        "vocabulary": vocabulary_file_name(vocabulary),
        "vocabulary_identity": vocabulary,
        "structure_edges": structure_edges,
        "structure_root": model.structure_root,
        "training": json.dumps(training, sort_keys=True),
    }


def write_safetensors(path: str, tensors: Dict[str, np.ndarray], metadata: Dict[str, str]) -> None:
    """Writes float32 tensors (in the given order) and string metadata as one safetensors file."""
    header: Dict[str, object] = {}
    blobs = []
    offset = 0
    for name, value in tensors.items():
        array = np.ascontiguousarray(value, dtype="<f4")
        data = array.tobytes(order="C")
        header[name] = {"dtype": "F32", "shape": list(array.shape),
                        "data_offsets": [offset, offset + len(data)]}
        blobs.append(data)
        offset += len(data)
    if not all(isinstance(k, str) and isinstance(v, str) for k, v in metadata.items()):
        raise ModelFileError("safetensors metadata keys and values must be strings")
    header["__metadata__"] = dict(metadata)
    text = json.dumps(header, separators=(",", ":")).encode("utf-8")
    text += b" " * (-len(text) % 8)
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        f.write(struct.pack("<Q", len(text)))
        f.write(text)
        for data in blobs:
            f.write(data)
    os.replace(tmp, path)


def read_safetensors(path: str) -> Tuple[Dict[str, np.ndarray], Dict[str, str]]:
    """Reads an F32 safetensors file -> (tensors, metadata); ModelFileError when malformed."""
    with open(path, "rb") as f:
        raw = f.read()
    if len(raw) < 8:
        raise ModelFileError(f"{path}: shorter than the 8-byte header length")
    (n,) = struct.unpack("<Q", raw[:8])
    if 8 + n > len(raw):
        raise ModelFileError(f"{path}: header length {n} exceeds the file size {len(raw)}")
    try:
        header = json.loads(raw[8:8 + n].decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise ModelFileError(f"{path}: header is not JSON: {e}") from e
    body = raw[8 + n:]
    metadata = header.pop("__metadata__", {})
    tensors = {}
    for name, info in header.items():
        if info.get("dtype") != "F32":
            raise ModelFileError(f"{path}: tensor {name} has dtype {info.get('dtype')}, expected F32")
        begin, end = info["data_offsets"]
        shape = tuple(info["shape"])
        if not 0 <= begin <= end <= len(body) or end - begin != 4 * int(np.prod(shape, dtype=np.int64)):
            raise ModelFileError(f"{path}: tensor {name} has inconsistent data offsets")
        tensors[name] = np.frombuffer(body[begin:end], dtype="<f4").reshape(shape).copy()
    return tensors, metadata


def export_model(model: SGAligner, path: str, num_points: int, vocabulary: str,
                 structure_edges: str, training: Dict, frame: str = "world") -> None:
    """Writes the model's contract tensors and metadata to path (safetensors); `frame` is the
    feature export's frame, which names the variant."""
    if frame not in VARIANT_OF_FRAME:
        raise ModelFileError(f"unknown feature frame {frame!r}")
    shapes = contract_shapes(model.vocab_size)
    state = model.state_dict()
    if set(state) != set(shapes):
        raise ModelFileError(f"model parameters {sorted(set(state) ^ set(shapes))} do not match "
                             "the contract")
    tensors = {}
    for name, shape in shapes.items():
        value = state[name].detach().cpu().numpy()
        if value.shape != shape:
            raise ModelFileError(f"{name}: shape {value.shape}, contract says {shape}")
        tensors[name] = value
    write_safetensors(path, tensors,
                      model_metadata(model, num_points, vocabulary, structure_edges, training,
                                     frame))


def load_model(path: str) -> Tuple[SGAligner, Dict[str, str]]:
    """A model with the weights of a contract file, and the file's metadata."""
    tensors, metadata = read_safetensors(path)
    if metadata.get("format") != FORMAT:
        raise ModelFileError(f"{path}: metadata format is {metadata.get('format')!r}, expected {FORMAT!r}")
    vocab_size = int(metadata["vocab_size"])
    modalities = tuple(m for m in metadata.get("modalities", ",".join(MODALITIES)).split(",") if m)
    model = SGAligner(vocab_size, modalities,
                      structure_root=metadata.get("structure_root", "most-related"))
    expected = contract_shapes(vocab_size)
    if set(tensors) != set(expected):
        raise ModelFileError(f"{path}: tensors {sorted(set(tensors) ^ set(expected))} differ from "
                             "the contract")
    model.load_state_dict({k: torch.from_numpy(v) for k, v in tensors.items()})
    return model, metadata
