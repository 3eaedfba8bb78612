#!/usr/bin/env bash
# Retrains the shipped models from scratch on the generated benchmark (models/README.md):
# generates `small` with seed 1 (unless DATA already holds it), exports the training and
# validation features, trains the paper-faithful, the pose-invariant and the graph-only model
# (each epoch selected on validation) and copies weights, training records and logs into models/.
#
#   bash scripts/train-models.sh [DATA=out/small] [WORK=out]
#
# Takes about 45 minutes on 2 cores (docs/training.md). Needs a built tree (scripts/build.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
data=${1:-out/small}
work=${2:-out}
cli=build/client/sgalign
py=/usr/bin/python3
vocab=data/vocab/attributes-v1.txt
[[ -x $cli ]] || { echo "train-models: build first ($cli missing)" >&2; exit 1; }
if [[ ! -f $data/manifest.json ]]; then
  "$cli" generate --preset small --seed 1 --out "$data"
fi

# Paper-faithful: relationship edges, centroid structure root, 256 of the 512 exported points.
for split in train val; do
  "$cli" features "$data" --split "$split" --edges relationships --vocab "$vocab" \
    --out "$data/feat-rel-$split"
done
"$py" training/train.py --features "$data/feat-rel-train" --val-features "$data/feat-rel-val" \
  --epochs 5 --batch-pairs 4 --num-points 256 --threads 2 --seed 0 --structure-root centroid \
  --data-preset "small --seed 1" --out-dir "$work/train-pf"
cp "$work/train-pf/model.safetensors" models/sgaligner.safetensors
cp "$work/train-pf/training_record.json" models/sgaligner.training.json
cp "$work/train-pf/log.jsonl" models/sgaligner.log.jsonl

# Pose-invariant: invariant frame, every sub-scene in its own random frame, 256 points.
for split in train val; do
  "$cli" features "$data" --split "$split" --moved --frame invariant --points 256 \
    --vocab "$vocab" --out "$data/feat-inv-$split"
done
"$py" training/train.py --features "$data/feat-inv-train" --val-features "$data/feat-inv-val" \
  --epochs 3 --batch-pairs 4 --threads 2 --seed 0 --data-preset "small --seed 1" \
  --out-dir "$work/train-inv"
cp "$work/train-inv/model.safetensors" models/sgalign-inv.safetensors
cp "$work/train-inv/training_record.json" models/sgalign-inv.training.json
cp "$work/train-inv/log.jsonl" models/sgalign-inv.log.jsonl
# Graph-only: the same moved scenes reduced to object positions (no points), S, R and A only.
for split in train val; do
  "$cli" features "$data" --split "$split" --moved --frame invariant --graph-only \
    --vocab "$vocab" --out "$data/feat-graph-$split"
done
"$py" training/train.py --features "$data/feat-graph-train" --val-features "$data/feat-graph-val" \
  --modalities S,R,A --epochs 5 --batch-pairs 4 --threads 2 --seed 0 \
  --data-preset "small --seed 1" --out-dir "$work/train-graph"
cp "$work/train-graph/model.safetensors" models/sgalign-graph.safetensors
cp "$work/train-graph/training_record.json" models/sgalign-graph.training.json
cp "$work/train-graph/log.jsonl" models/sgalign-graph.log.jsonl
echo "train-models: the three models retrained (models/)"
