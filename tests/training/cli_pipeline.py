"""Runs the `sgalign` command-line tool for the training integration tests: the real data
generator and feature export (`sgalign generate`, `sgalign features`) and the C++ inference
(`sgalign embed`)."""

import os
import subprocess
import sys
from typing import List, Optional

import numpy as np

# The attribute vocabulary shipped with the model (data/vocab/), as the real pipeline uses it.
VOCABULARY = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "data", "vocab",
                          "attributes-v1.txt")


def run_cli(args: List[str], timeout: int = 600) -> str:
    """Runs a command, returns its stdout; exits the test with the command's output on failure."""
    proc = subprocess.run(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          timeout=timeout, check=False)
    if proc.returncode != 0:
        sys.stderr.write(f"command failed with status {proc.returncode}: {' '.join(args)}\n"
                         f"stdout:\n{proc.stdout}\nstderr:\n{proc.stderr}\n")
        raise RuntimeError(f"{os.path.basename(args[0])} {args[1]} failed ({proc.returncode})")
    return proc.stdout


def generate_features(sgalign: str, work_dir: str, preset: str = "tiny", seed: int = 3,
                      split: str = "train", edges: str = "complete") -> str:
    """Generates a benchmark data set and exports one split's features with the given structure
    edges ("complete" or "relationships"); returns the feature directory."""
    data = os.path.join(work_dir, "data")
    if not os.path.isdir(data):
        run_cli([sgalign, "generate", "--preset", preset, "--seed", str(seed), "--out", data])
    feat = os.path.join(work_dir, f"feat-{split}" if edges == "complete" else f"feat-{split}-{edges}")
    run_cli([sgalign, "features", data, "--split", split, "--vocab", VOCABULARY, "--edges", edges,
             "--out", feat])
    return feat


def embed_with_cli(sgalign: str, model: str, features: str, out_dir: str,
                   modalities: Optional[str] = None) -> dict:
    """`sgalign embed`; returns {"joint": array, "P": array, ...} of the files it wrote."""
    args = [sgalign, "embed", "--model", model, "--features", features, "--out", out_dir]
    if modalities:
        args += ["--modalities", modalities]
    run_cli(args)
    out = {}
    for name in ("joint", "P", "S", "R", "A"):
        path = os.path.join(out_dir, f"{name}.npy")
        if os.path.exists(path):
            out[name] = np.load(path)
    return out
