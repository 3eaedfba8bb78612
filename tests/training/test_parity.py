"""Parity of the exported model: the same weights file on the same features gives the same
embeddings in PyTorch (training/) and in the C++ inference (`sgalign embed`).

Features come from the real pipeline (`sgalign generate --preset tiny`, `sgalign features`).
Weights: a few optimiser steps of real training, exported to safetensors and read back from
that file on the PyTorch side too. Each scene uses its own centre as origin (what `sgalign
embed` does). Required: max |difference| <= 1e-4 on the joint embedding and on every modality,
for all four modalities and for subsets.

Run: /usr/bin/python3 tests/training/test_parity.py SGALIGN_BINARY SOURCE_ROOT
"""

import os
import sys
import tempfile
import unittest

SGALIGN, SOURCE_ROOT = sys.argv[1], sys.argv[2]
del sys.argv[1:3]
sys.path.insert(0, os.path.join(SOURCE_ROOT, "training"))
sys.path.insert(0, os.path.join(SOURCE_ROOT, "tests", "training"))

import numpy as np  # noqa: E402
import torch  # noqa: E402

from cli_pipeline import embed_with_cli, generate_features  # noqa: E402
from sgalign_train.export import load_model  # noqa: E402
from sgalign_train.features import FeatureSet  # noqa: E402
from sgalign_train.model import parse_modalities  # noqa: E402
from sgalign_train.trainer import TrainConfig, Trainer, embed_scenes  # noqa: E402

TOLERANCE = 1e-4


class ParityTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        torch.set_num_threads(2)
        cls.tmp = tempfile.TemporaryDirectory()
        cls.features = generate_features(SGALIGN, cls.tmp.name, preset="tiny", seed=3)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def trained_model(self, name: str, modalities: str, structure_root: str = "most-related",
                      features: str = None) -> str:
        out = os.path.join(self.tmp.name, name)
        Trainer(TrainConfig(features=features or self.features, out_dir=out, epochs=1, max_steps=3,
                            batch_pairs=2, seed=5, modalities=parse_modalities(modalities),
                            structure_root=structure_root, command=["test_parity"])).run()
        return os.path.join(out, "model.safetensors")

    def assert_parity(self, model_path: str, modalities: str, label: str,
                      features: str = None) -> None:
        features = features or self.features
        model, _ = load_model(model_path)
        expected = embed_scenes(model, FeatureSet(features), parse_modalities(modalities))
        got = embed_with_cli(SGALIGN, model_path, features,
                             os.path.join(self.tmp.name, f"embed-{label}"), modalities)
        for name in ["joint", *parse_modalities(modalities)]:
            self.assertIn(name, got, f"{label}: sgalign embed wrote no {name}.npy")
            self.assertEqual(got[name].shape, expected[name].shape, f"{label}: {name} shape")
            diff = float(np.max(np.abs(got[name].astype(np.float64) - expected[name])))
            print(f"{label} {name}: max |C++ - PyTorch| = {diff:.3g}")
            self.assertLessEqual(diff, TOLERANCE, f"{label}: {name} differs by {diff}")

    def test_all_modalities_match(self):
        self.assert_parity(self.trained_model("all", "P,S,R,A"), "P,S,R,A", "all")

    def test_subset_of_a_full_model_matches(self):
        self.assert_parity(self.trained_model("all-for-subset", "P,S,R,A"), "P,S", "P,S-of-all")

    def test_model_trained_on_a_subset_matches(self):
        self.assert_parity(self.trained_model("psr", "P,S,R"), "P,S,R", "P,S,R-trained")

    def test_centroid_structure_root_matches(self):
        self.assert_parity(self.trained_model("ps-centroid", "P,S", "centroid"), "P,S",
                           "P,S-centroid")

    def test_relationship_edges_with_centroid_root_match(self):
        # The shipped paper-faithful model's structure graph: each node attends over its own
        # incoming relationship edges (in-degrees differ), not over the whole scene.
        features = generate_features(SGALIGN, self.tmp.name, preset="tiny", seed=3,
                                     edges="relationships")
        edges = np.load(os.path.join(features, "edges.npy"))
        self.assertGreater(len(edges), 0)
        self.assertLess(len(edges), len(np.load(os.path.join(self.features, "edges.npy"))))
        model = self.trained_model("all-relationships", "P,S,R,A", "centroid", features)
        self.assert_parity(model, "P,S,R,A", "all-relationships-centroid", features)


if __name__ == "__main__":
    unittest.main(verbosity=2)
