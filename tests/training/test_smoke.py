"""Training smoke test: training/train.py runs a few epochs on the tiny preset's features
(real pipeline), the loss goes down, the weights file and the training record come out, and
the C++ inference loads the weights and embeds with them (`sgalign embed`).

Run: /usr/bin/python3 tests/training/test_smoke.py SGALIGN_BINARY SOURCE_ROOT
"""

import json
import os
import subprocess
import sys
import tempfile
import unittest

SGALIGN, SOURCE_ROOT = sys.argv[1], sys.argv[2]
del sys.argv[1:3]
sys.path.insert(0, os.path.join(SOURCE_ROOT, "tests", "training"))

from cli_pipeline import embed_with_cli, generate_features, run_cli  # noqa: E402

TRAIN = os.path.join(SOURCE_ROOT, "training", "train.py")


class TrainingSmokeTest(unittest.TestCase):
    def test_short_training_lowers_the_loss_and_its_model_runs_in_cpp(self):
        with tempfile.TemporaryDirectory() as tmp:
            train = generate_features(SGALIGN, tmp, preset="tiny", seed=4, split="train")
            val = generate_features(SGALIGN, tmp, preset="tiny", seed=4, split="val")
            out = os.path.join(tmp, "run")
            run_cli(["/usr/bin/python3", TRAIN, "--features", train, "--val-features", val,
                     "--epochs", "4", "--batch-pairs", "2", "--max-pairs", "8", "--seed", "1",
                     "--out-dir", out, "--data-preset", "tiny --seed 4"])
            with open(os.path.join(out, "log.jsonl"), encoding="utf-8") as f:
                log = [json.loads(line) for line in f]
            losses = [e["loss_total"] for e in log]
            print("loss per epoch:", ", ".join(f"{x:.4f}" for x in losses))
            print("val MRR per epoch:", ", ".join(f"{e.get('val_mrr', float('nan')):.4f}" for e in log))
            self.assertEqual(len(log), 4)
            self.assertLess(losses[-1], losses[0])
            self.assertIn("val_mrr", log[-1])

            with open(os.path.join(out, "training_record.json"), encoding="utf-8") as f:
                record = json.load(f)
            self.assertEqual(record["epochs"], 4)
            self.assertEqual(record["preset"], "tiny --seed 4")
            self.assertIn("train.py", record["command"])
            self.assertGreater(record["wall_seconds"], 0)

            model = os.path.join(out, "model.safetensors")
            emb = embed_with_cli(SGALIGN, model, val, os.path.join(tmp, "embed"))
            with open(os.path.join(val, "index.json"), encoding="utf-8") as f:
                total = sum(s["num_objects"] for s in json.load(f)["scenes"])
            self.assertEqual(emb["joint"].shape, (total, 400))

            resumed = subprocess.run(
                ["/usr/bin/python3", TRAIN, "--features", train, "--epochs", "5", "--batch-pairs",
                 "2", "--max-pairs", "8", "--seed", "1", "--out-dir", out, "--resume"],
                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, check=False)
            self.assertEqual(resumed.returncode, 0, resumed.stdout)
            with open(os.path.join(out, "log.jsonl"), encoding="utf-8") as f:
                self.assertEqual([json.loads(line)["epoch"] for line in f], [1, 2, 3, 4, 5])

    def test_bad_feature_directory_fails_with_a_clear_message(self):
        with tempfile.TemporaryDirectory() as tmp:
            proc = subprocess.run(["/usr/bin/python3", TRAIN, "--features", tmp, "--out-dir",
                                   os.path.join(tmp, "run")], stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, text=True, check=False)
            self.assertEqual(proc.returncode, 1)
            self.assertIn("index.json", proc.stderr)


if __name__ == "__main__":
    unittest.main(verbosity=2)
