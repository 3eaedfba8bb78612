"""Unit tests of the training package (training/sgalign_train): layers against direct
reference computations, losses, metrics, the weights file, the feature reader, the loop.

Run: /usr/bin/python3 tests/training/test_units.py SOURCE_ROOT
"""

import json
import math
import os
import struct
import sys
import tempfile
import unittest

import numpy as np

SOURCE_ROOT = sys.argv.pop(1) if len(sys.argv) > 1 else os.path.join(
    os.path.dirname(os.path.abspath(__file__)), "..", "..")
sys.path.insert(0, os.path.join(SOURCE_ROOT, "training"))
sys.path.insert(0, os.path.join(SOURCE_ROOT, "tests", "training"))

import torch  # noqa: E402
import torch.nn.functional as F  # noqa: E402

from feature_fixture import write_feature_fixture  # noqa: E402
from sgalign_train.export import (ModelFileError, contract_shapes, export_model,  # noqa: E402
                                  load_model, read_safetensors)
from sgalign_train.features import (FeatureFormatError, FeatureSet, GraphBatch,  # noqa: E402
                                    add_self_loops, build_pair_batch, choose_positives)
from sgalign_train.losses import AlignmentLoss, ial_loss, icl_loss  # noqa: E402
from sgalign_train.metrics import anchor_ranks, summarise_ranks  # noqa: E402
from sgalign_train.model import GATConv, SGAligner, parse_modalities  # noqa: E402
from sgalign_train.trainer import TrainConfig, Trainer, embed_scenes  # noqa: E402

torch.set_num_threads(1)


def dense_gat(layer: GATConv, x: torch.Tensor, edges: np.ndarray) -> torch.Tensor:
    """GATConv written node by node from its definition, as the reference to test against."""
    n = x.shape[0]
    h, c = layer.heads, layer.out_channels
    xp = (x @ layer.lin.weight.t()).view(n, h, c)
    incoming = {i: [i] for i in range(n)}                  # self-loop of every node
    for s, t in edges:
        if s != t:
            incoming[int(t)].append(int(s))
    out = torch.zeros(n, h, c, dtype=x.dtype)
    for i in range(n):
        for head in range(h):
            logits = torch.stack([F.leaky_relu((xp[j, head] * layer.att_src[head]).sum()
                                               + (xp[i, head] * layer.att_dst[head]).sum(), 0.2)
                                  for j in incoming[i]])
            a = torch.softmax(logits, 0)
            out[i, head] = sum(a[k] * xp[j, head] for k, j in enumerate(incoming[i]))
    return out.reshape(n, h * c) + layer.bias


class LayerTest(unittest.TestCase):
    def test_gat_matches_definition_with_self_loops_and_duplicate_edges(self):
        torch.manual_seed(1)
        layer = GATConv(3).double()
        with torch.no_grad():
            layer.bias.normal_()
        x = torch.randn(6, 3, dtype=torch.float64)
        edges = np.array([[0, 1], [2, 1], [2, 1], [3, 3], [4, 0], [5, 4], [1, 5]], dtype=np.int64)
        got = layer(x, torch.from_numpy(add_self_loops(edges, 6)))
        self.assertLess(float((got - dense_gat(layer, x, edges)).abs().max()), 1e-10)

    def test_gat_isolated_node_attends_only_to_itself(self):
        torch.manual_seed(2)
        layer = GATConv(3)
        x = torch.randn(3, 3)
        got = layer(x, torch.from_numpy(add_self_loops(np.array([[0, 1]]), 3)))
        expected = x[2] @ layer.lin.weight.t() + layer.bias
        self.assertTrue(torch.allclose(got[2], expected, atol=1e-6))

    def test_object_encoder_is_pointwise_mlp_then_max(self):
        torch.manual_seed(3)
        model = SGAligner(5)
        enc = model.object_encoder
        pts = torch.randn(4, 10, 3)
        x = pts
        for layer in enc.mlp:
            x = torch.relu(torch.einsum("npc,oc->npo", x, layer.weight) + layer.bias)
        expected = enc.head(x.max(dim=1).values)
        self.assertTrue(torch.allclose(enc(pts), expected, atol=1e-5))

    def test_joint_of_subset_weights_only_enabled_modalities(self):
        model = SGAligner(5, ("P", "S"))
        with torch.no_grad():
            model.fusion.modality_logits.copy_(torch.tensor([0.0, math.log(3.0), 5.0, 5.0]))
        e = {"P": torch.ones(2, 100), "S": torch.ones(2, 100)}
        joint = model.fusion(e, ("P", "S"))
        self.assertEqual(joint.shape, (2, 200))
        self.assertAlmostEqual(float(joint[0, 0]), 0.25, places=6)
        self.assertAlmostEqual(float(joint[0, 150]), 0.75, places=6)

    def test_centroid_root_centres_the_structure_rows_of_each_graph(self):
        torch.manual_seed(8)
        centroid = SGAligner(5, ("S",), structure_root="centroid")
        exported = SGAligner(5, ("S",))
        exported.load_state_dict(centroid.state_dict())
        sizes = (4, 3)
        graph_of_node = torch.tensor([0] * sizes[0] + [1] * sizes[1])
        edges = np.concatenate([add_self_loops(np.array([[0, 1], [2, 1], [3, 0]]), 4),
                                add_self_loops(np.array([[0, 2], [1, 2]]), 3) + 4], axis=1)

        def batch(structure):
            n = structure.shape[0]
            return GraphBatch(points=torch.zeros(n, 1, 3), structure=structure,
                              relationships=torch.zeros(n, 41), attributes=torch.zeros(n, 5),
                              edge_index=torch.from_numpy(edges), graph_of_node=graph_of_node)

        x = torch.randn(7, 3)
        other_root = x.clone()
        other_root[:4] += torch.tensor([1.5, -0.5, 0.25])   # graph 0 with another root
        centred = torch.cat([x[:4] - x[:4].mean(0), x[4:] - x[4:].mean(0)])
        got = centroid(batch(x))["S"]
        self.assertTrue(torch.allclose(got, centroid(batch(other_root))["S"], atol=1e-6))
        self.assertTrue(torch.allclose(got, exported(batch(centred))["S"], atol=1e-6))
        self.assertFalse(torch.allclose(exported(batch(x))["S"], exported(batch(other_root))["S"],
                                        atol=1e-3))
        with self.assertRaises(ValueError):
            SGAligner(5, structure_root="origin")

    def test_parse_modalities_orders_and_rejects(self):
        self.assertEqual(parse_modalities("S,P"), ("P", "S"))
        self.assertEqual(parse_modalities("all"), ("P", "S", "R", "A"))
        self.assertEqual(parse_modalities("PSR"), ("P", "S", "R"))
        with self.assertRaises(ValueError):
            parse_modalities("P,X")


class LossTest(unittest.TestCase):
    def setUp(self):
        torch.manual_seed(4)
        # Two pairs: nodes 0-2 | 3-4 (pair 0) and 5-6 | 7-9 (pair 1).
        self.pair_of_node = torch.tensor([0, 0, 0, 0, 0, 1, 1, 1, 1, 1])
        self.positives = torch.tensor([[0, 3], [1, 4], [5, 8]])
        self.emb = F.normalize(torch.randn(10, 8, dtype=torch.float64), dim=1)

    def reference_icl(self, z, t=0.1):
        total = []
        for a, b in self.positives.tolist():
            for q, p in ((a, b), (b, a)):
                cands = [c for c in range(10) if self.pair_of_node[c] == self.pair_of_node[q] and c != q]
                s = torch.stack([z[q] @ z[c] for c in cands]) / t
                total.append(-(s[cands.index(p)] - torch.logsumexp(s, 0)))
        n = len(self.positives)
        return (sum(total[0::2]) / n + sum(total[1::2]) / n) / 2

    def test_icl_is_infonce_over_union_of_both_graphs(self):
        got = icl_loss(self.emb, self.positives, self.pair_of_node)
        self.assertAlmostEqual(float(got), float(self.reference_icl(self.emb)), places=9)

    def test_icl_uses_cosine_not_raw_dot_product(self):
        got = icl_loss(3.0 * self.emb, self.positives, self.pair_of_node)
        self.assertAlmostEqual(float(got), float(self.reference_icl(self.emb)), places=9)

    def test_ial_is_zero_for_identical_distributions_and_positive_otherwise(self):
        self.assertAlmostEqual(float(ial_loss(self.emb, self.emb, self.positives, self.pair_of_node)),
                               0.0, places=9)
        other = F.normalize(torch.randn(10, 8, dtype=torch.float64), dim=1)
        self.assertGreater(float(ial_loss(other, self.emb, self.positives, self.pair_of_node)), 1e-4)

    def test_ial_gradient_does_not_reach_the_joint_embedding(self):
        joint = self.emb.clone().requires_grad_(True)
        other = F.normalize(torch.randn(10, 8, dtype=torch.float64), dim=1).requires_grad_(True)
        ial_loss(other, joint, self.positives, self.pair_of_node).backward()
        self.assertIsNone(joint.grad)
        self.assertGreater(float(other.grad.abs().sum()), 0.0)

    def test_total_at_init_is_joint_plus_modal_icl_plus_tenth_of_ial(self):
        loss = AlignmentLoss(("P", "R"))
        emb = {"P": self.emb, "R": self.emb.flip(0), "joint": torch.cat([self.emb, self.emb.flip(0)], 1)}
        parts = loss(emb, self.positives, self.pair_of_node)
        expected = (parts["icl_joint"] + parts["icl_P"] + parts["icl_R"]
                    + 0.1 * (parts["ial_P"] + parts["ial_R"]))
        self.assertAlmostEqual(float(parts["total"]), float(expected), places=6)
        self.assertNotIn("icl_S", parts)


class MetricsTest(unittest.TestCase):
    def test_rank_counts_candidates_of_both_graphs_but_not_itself(self):
        # pair 0: source nodes 0, 1; reference nodes 2, 3. Node 1 is closer to 0 than 2 is.
        joint = torch.tensor([[1.0, 0.0], [0.99, 0.14], [0.9, 0.43], [0.0, 1.0]])
        ranks = anchor_ranks(joint, torch.tensor([[0, 2]]), torch.zeros(4, dtype=torch.long),
                             torch.tensor([True, True, False, False]))
        self.assertEqual(int(ranks["union"][0]), 2)
        self.assertEqual(int(ranks["ref_only"][0]), 1)

    def test_ties_count_against_the_true_counterpart(self):
        # One vector for every node (a collapsed encoder): the truth ties with all 3 others.
        joint = torch.ones(4, 2)
        ranks = anchor_ranks(joint, torch.tensor([[0, 2]]), torch.zeros(4, dtype=torch.long),
                             torch.tensor([True, True, False, False]))
        self.assertEqual(int(ranks["union"][0]), 3)
        self.assertEqual(int(ranks["ref_only"][0]), 2)

    def test_summary_is_micro_average(self):
        s = summarise_ranks([np.array([1, 2]), np.array([4])])
        self.assertAlmostEqual(s["mrr"], (1 + 0.5 + 0.25) / 3)
        self.assertAlmostEqual(s["hits@1"], 1 / 3)
        self.assertAlmostEqual(s["hits@4"], 1.0)
        self.assertEqual(s["anchors"], 3)


class FeatureTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = write_feature_fixture(os.path.join(self.tmp.name, "feat"), seed=5)

    def tearDown(self):
        self.tmp.cleanup()

    def test_pair_batch_uses_source_centre_for_both_scenes(self):
        fs = FeatureSet(self.dir)
        pair = fs.pairs[0]
        batch = build_pair_batch(fs, [0], [pair.anchors])
        ns = fs.scenes[pair.src].num_objects
        ref_rows = fs.scene_rows(pair.ref)
        expected = np.asarray(fs.points[ref_rows]) - fs.centres[pair.src]
        self.assertTrue(np.allclose(batch.graphs.points[ns:].numpy(), expected, atol=1e-6))
        self.assertEqual(int(batch.positives[0, 1]), ns + int(pair.anchors[0, 1]))

    def test_anchor_fraction_keeps_a_fixed_share(self):
        fs = FeatureSet(self.dir)
        chosen = choose_positives(fs, 0.3, seed=1)
        for pair, pos in zip(fs.pairs, chosen):
            self.assertEqual(len(pos), max(1, round(0.3 * len(pair.anchors))))
        again = choose_positives(fs, 0.3, seed=1)
        self.assertTrue(all(np.array_equal(a, b) for a, b in zip(chosen, again)))

    def test_missing_array_is_named_in_the_error(self):
        os.remove(os.path.join(self.dir, "structure.npy"))
        with self.assertRaisesRegex(FeatureFormatError, "structure.npy"):
            FeatureSet(self.dir)

    def test_wrong_shape_is_rejected(self):
        np.save(os.path.join(self.dir, "relationships.npy"), np.zeros((3, 41), np.float32))
        with self.assertRaisesRegex(FeatureFormatError, "relationships.npy"):
            FeatureSet(self.dir)

    def test_edge_outside_its_scene_is_rejected(self):
        edges = np.load(os.path.join(self.dir, "edges.npy"))
        edges[0, 1] = 999
        np.save(os.path.join(self.dir, "edges.npy"), edges)
        with self.assertRaisesRegex(FeatureFormatError, "edge row outside"):
            FeatureSet(self.dir)


class ExportTest(unittest.TestCase):
    def test_file_layout_names_shapes_and_metadata_follow_the_contract(self):
        torch.manual_seed(6)
        model = SGAligner(7, ("P", "S", "R"))
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "m.safetensors")
            export_model(model, path, 512, "vocab.txt", "relationships",
                         {"command": "x", "preset": "tiny", "seed": 3, "epochs": 1})
            with open(path, "rb") as f:
                raw = f.read()
            (n,) = struct.unpack("<Q", raw[:8])
            self.assertEqual(n % 8, 0)
            header = json.loads(raw[8:8 + n])
            meta = header.pop("__metadata__")
            self.assertEqual({k: tuple(v["shape"]) for k, v in header.items()}, contract_shapes(7))
            self.assertEqual(meta["format"], "sgalign-model")
            self.assertEqual(meta["modalities"], "P,S,R")
            self.assertEqual(meta["vocab_size"], "7")
            self.assertEqual(json.loads(meta["training"])["seed"], 3)
            self.assertEqual(len(raw), 8 + n + max(v["data_offsets"][1] for v in header.values()))
            w = header["object_encoder.mlp.1.weight"]
            b0 = 8 + n + w["data_offsets"][0]
            stored = np.frombuffer(raw[b0:b0 + 4 * 128 * 64], "<f4").reshape(128, 64)
            self.assertTrue(np.array_equal(stored, model.object_encoder.mlp[1].weight.detach().numpy()))
            loaded, _ = load_model(path)
            for k, v in model.state_dict().items():
                self.assertTrue(torch.equal(v, loaded.state_dict()[k]), k)

    def test_metadata_names_the_vocabulary_file_and_keeps_its_identity(self):
        identity = "attributes-v1.txt v1 fnv1a64:b060877b5122fd06"
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "m.safetensors")
            export_model(SGAligner(4), path, 256, identity, "complete", {})
            _, meta = read_safetensors(path)
            self.assertEqual(meta["vocabulary"], "attributes-v1.txt")
            self.assertEqual(meta["vocabulary_identity"], identity)
            self.assertEqual(meta["num_points"], "256")

    def test_structure_root_is_recorded_and_restored(self):
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "m.safetensors")
            export_model(SGAligner(4), path, 256, "v", "relationships", {})
            self.assertEqual(read_safetensors(path)[1]["structure_root"], "most-related")
            export_model(SGAligner(4, structure_root="centroid"), path, 256, "v",
                         "relationships", {})
            loaded, meta = load_model(path)
            self.assertEqual(meta["structure_root"], "centroid")
            self.assertEqual(loaded.structure_root, "centroid")

    def test_truncated_file_is_rejected(self):
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "m.safetensors")
            export_model(SGAligner(4), path, 512, "v", "relationships", {})
            with open(path, "rb") as f:
                raw = f.read()
            with open(path, "wb") as f:
                f.write(raw[:-100])
            with self.assertRaises(ModelFileError):
                read_safetensors(path)


class TrainerTest(unittest.TestCase):
    def test_loss_decreases_and_resume_continues_the_same_run(self):
        with tempfile.TemporaryDirectory() as tmp:
            feat = write_feature_fixture(os.path.join(tmp, "feat"), seed=7)
            cfg = dict(features=feat, val_features=feat, epochs=6, batch_pairs=3, seed=11,
                       threads=1, command=["test"])
            full = Trainer(TrainConfig(out_dir=os.path.join(tmp, "full"), **cfg))
            full.run()
            with open(os.path.join(tmp, "full", "log.jsonl"), encoding="utf-8") as f:
                log = [json.loads(line) for line in f]
            self.assertLess(log[-1]["loss_total"], log[0]["loss_total"])
            self.assertGreater(log[-1]["val_mrr"], 0.0)
            self.assertTrue(os.path.exists(os.path.join(tmp, "full", "model.safetensors")))
            with open(os.path.join(tmp, "full", "training_record.json"), encoding="utf-8") as f:
                record = json.load(f)
            self.assertEqual(record["epochs"], 6)
            self.assertIn("cpu", record["machine"])

            part = Trainer(TrainConfig(out_dir=os.path.join(tmp, "part"), **{**cfg, "epochs": 3}))
            part.run()
            resumed = Trainer(TrainConfig(out_dir=os.path.join(tmp, "part"), **cfg))
            resumed.resume()
            resumed.run()
            for k, v in full.model.state_dict().items():
                self.assertTrue(torch.allclose(v, resumed.model.state_dict()[k], atol=1e-5), k)

    def test_embed_scenes_gives_unit_modal_embeddings_of_every_object(self):
        with tempfile.TemporaryDirectory() as tmp:
            fs = FeatureSet(write_feature_fixture(os.path.join(tmp, "feat"), seed=8))
            out = embed_scenes(SGAligner(fs.vocab_size), fs, ("P", "A"))
            self.assertEqual(out["joint"].shape, (fs.total_objects, 200))
            self.assertTrue(np.allclose(np.linalg.norm(out["A"], axis=1), 1.0, atol=1e-5))

    def test_single_modality_ranks_use_each_modality_alone(self):
        # Every object gets the same attribute words: A alone cannot tell any two nodes apart
        # (ties count against the truth), while R alone still can; a joint of all modalities
        # would have ranked A's anchors as well as R's.
        sys.path.insert(0, os.path.join(SOURCE_ROOT, "training"))
        from embedding_stats import single_modality_ranks
        with tempfile.TemporaryDirectory() as tmp:
            feat = write_feature_fixture(os.path.join(tmp, "feat"), seed=9)
            np.save(os.path.join(feat, "attributes.npy"),
                    np.ones_like(np.load(os.path.join(feat, "attributes.npy"))))
            fs = FeatureSet(feat)
            torch.manual_seed(0)
            ranks = single_modality_ranks(SGAligner(fs.vocab_size), fs, fs.num_points)
            self.assertEqual(sorted(ranks), ["A", "P", "R", "S"])
            anchors = sum(len(p.anchors) for p in fs.pairs)
            self.assertEqual(ranks["A"]["anchors"], anchors)
            self.assertLess(ranks["A"]["mrr"], 0.2)
            self.assertGreater(ranks["R"]["mrr"], 0.8)


if __name__ == "__main__":
    unittest.main(verbosity=2)
