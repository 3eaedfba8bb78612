#!/usr/bin/python3
"""Trains the paper-faithful SGAligner model on a feature export (`sgalign features`).

  /usr/bin/python3 training/train.py --features FEAT_TRAIN --val-features FEAT_VAL \
      --epochs 50 --batch-pairs 4 --anchor-fraction 1.0 --modalities P,S,R,A --out-dir OUT

Writes OUT/checkpoint.pt, OUT/log.jsonl, OUT/model.safetensors, OUT/training_record.json
(see sgalign_train/trainer.py). --resume continues from OUT/checkpoint.pt up to --epochs.
Exit status: 0 done, 1 failure (reason on stderr), 2 bad usage.
"""

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from sgalign_train.features import FeatureFormatError  # noqa: E402
from sgalign_train.model import STRUCTURE_ROOTS, parse_modalities  # noqa: E402
from sgalign_train.trainer import TrainConfig, Trainer  # noqa: E402


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--features", required=True, help="training feature directory")
    p.add_argument("--val-features", help="validation feature directory (MRR/Hits@K per epoch)")
    p.add_argument("--out-dir", required=True)
    p.add_argument("--epochs", type=int, default=50)
    p.add_argument("--batch-pairs", type=int, default=4, help="scene pairs per optimiser step")
    p.add_argument("--anchor-fraction", type=float, default=1.0,
                   help="share of each pair's anchors used as positives (reference: 0.3)")
    p.add_argument("--modalities", default="P,S,R,A", help="subset of P,S,R,A, e.g. P,S")
    p.add_argument("--lr", type=float, default=1e-3)
    p.add_argument("--weight-decay", type=float, default=1e-6)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=2, help="torch intra-op threads")
    p.add_argument("--num-points", type=int, help="train on the first N of each object's samples")
    p.add_argument("--max-pairs", type=int, help="train on a seeded random subset of the pairs")
    p.add_argument("--max-val-pairs", type=int, help="validate on a subset of the pairs")
    p.add_argument("--attention-dropout", type=float, default=0.0)
    p.add_argument("--structure-root", choices=STRUCTURE_ROOTS, default="most-related",
                   help="root of the structure feature: the exported one (the object in the most "
                        "relationships) or the centroid of the graph's barycentres")
    p.add_argument("--max-steps", type=int, help="stop after this many optimiser steps")
    p.add_argument("--data-preset", default="", help="recorded in the training record")
    p.add_argument("--resume", action="store_true", help="continue from OUT/checkpoint.pt")
    args = p.parse_args(argv)
    try:
        modalities = parse_modalities(args.modalities)
    except ValueError as e:
        p.error(str(e))
    if args.epochs < 1 or args.batch_pairs < 1 or args.threads < 1:
        p.error("--epochs, --batch-pairs and --threads must be at least 1")
    if not 0.0 < args.anchor_fraction <= 1.0:
        p.error("--anchor-fraction must be in (0, 1]")
    return args, modalities


def main(argv=None) -> int:
    args, modalities = parse_args(sys.argv[1:] if argv is None else argv)
    config = TrainConfig(
        features=args.features, val_features=args.val_features, out_dir=args.out_dir,
        epochs=args.epochs, batch_pairs=args.batch_pairs, anchor_fraction=args.anchor_fraction,
        modalities=modalities, lr=args.lr, weight_decay=args.weight_decay, seed=args.seed,
        threads=args.threads, num_points=args.num_points, max_pairs=args.max_pairs,
        max_val_pairs=args.max_val_pairs, attention_dropout=args.attention_dropout,
        structure_root=args.structure_root,
        max_steps=args.max_steps, data_preset=args.data_preset,
        command=["/usr/bin/python3"] + sys.argv)
    try:
        trainer = Trainer(config)
        if args.resume:
            trainer.resume()
        record = trainer.run()
    except (FeatureFormatError, ValueError, OSError) as e:
        print(f"train.py: error: {e}", file=sys.stderr)
        return 1
    print(f"wrote {record['model']} ({record['epochs']} epochs, {record['wall_seconds']} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
