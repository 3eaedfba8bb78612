#!/usr/bin/env bash
# The reports of docs/ from scratch, in the order the evaluation discipline asks for
# (docs/results-notes.md): the thresholds chosen on validation (sgalign tune, docs/tune/), then
# ONE final run of each shipped model on the test split (each appended to
# DATA/test-runs.jsonl and counted in its report), then docs/results.md assembled from the
# paper-faithful report, the notes and the side-by-side with the invariant model.
#
#   bash scripts/final-reports.sh [DATA=out/small] [WORK=out]
#
# Takes about 2.5 hours on 2 shared cores (the invariant model's report most of it). Needs a built
# tree (scripts/build.sh) and the benchmark (`sgalign generate --preset small --seed 1`).
# The tuning step fails when the shipped thresholds are not its fixed point: the final runs
# then do not start.
set -euo pipefail
cd "$(dirname "$0")/.."
data=${1:-out/small}
work=${2:-out}
cli=${SGALIGN_CLI:-build/client/sgalign}  # a copy of the binary, so a rebuild cannot change it mid-run
py=/usr/bin/python3
vocab=data/vocab/attributes-v1.txt
[[ -x $cli ]] || { echo "final-reports: build first ($cli missing)" >&2; exit 1; }
[[ -f $data/manifest.json ]] || { echo "final-reports: no benchmark in $data" >&2; exit 1; }
mkdir -p "$work"

# 1. Validation only: the shipped thresholds must be the tuning's fixed points.
"$cli" tune "$data" --model models/sgalign-inv.safetensors --vocab "$vocab" --threads 2 \
  --json "$work/tune-inv.json" --markdown "$work/tune-inv.md" > /dev/null
"$cli" tune "$data" --model models/sgaligner.safetensors --vocab "$vocab" --threads 2 \
  --parameters min_similarity --json "$work/tune-pf.json" --markdown "$work/tune-pf.md" > /dev/null
for t in "$work/tune-inv.json" "$work/tune-pf.json"; do
  "$py" -c 'import json,sys; sys.exit(0 if json.load(open(sys.argv[1]))["reproduces_shipped"] else 1)' "$t" ||
    { echo "final-reports: the shipped thresholds are not the fixed point of $t; no test run" >&2; exit 1; }
done

# 2. The final runs on test.
geometry=(--tasks node_matching,geometry --geometry-pairs 20 --geometry-scans 4 --threads 2)
"$cli" eval "$data" --split test --final --model models/sgaligner.safetensors --vocab "$vocab" \
  "${geometry[@]}" --json "$work/results-paper.json" --markdown "$work/results-paper.md"
"$cli" eval "$data" --split test --final --model models/sgalign-inv.safetensors --vocab "$vocab" \
  --refine-model models/sgaligner.safetensors "${geometry[@]}" \
  --json "$work/results-inv.json" --markdown "$work/results-inv.md"
# Localisation in a prior map (docs/localization.md), the service's pairing of the models: the
# paper's Table 7 rows (i) to (iii) in one report (the rows with changes were first run on their
# own, into docs/results-localization-changes.*).
"$cli" eval "$data" --split test --final --model models/sgalign-inv.safetensors --vocab "$vocab" \
  --refine-model models/sgaligner.safetensors --tasks localization --threads 2 \
  --json docs/results-localization.json --markdown docs/results-localization.md

# Change detection's one test run (docs/change-detection.md; thresholds from its validation grid,
# docs/tune/changes-val-pass*.md), with the pipeline the server runs (the invariant model and the
# paper-faithful one for the pose search).
"$cli" eval "$data" --split test --final --model models/sgalign-inv.safetensors --vocab "$vocab" \
  --refine-model models/sgaligner.safetensors --tasks changes --threads 2 \
  --json "$work/results-changes.json" --markdown "$work/results-changes.md"
# 3. docs/: the reports, the side-by-side (with the reports before the realistic benchmark).
git show d2c7c60:docs/results.json > "$work/earlier-paper.json"
git show d2c7c60:docs/results-inv.json > "$work/earlier-inv.json"
"$py" scripts/compare-results.py "$work/results-paper.json" "$work/results-inv.json" \
  --earlier "$work/earlier-paper.json" "$work/earlier-inv.json" --out "$work/compare.md"
cp "$work/results-paper.json" docs/results.json
cp "$work/results-inv.json" docs/results-inv.json
cp "$work/results-inv.md" docs/results-inv.md
cp "$work/results-changes.json" docs/results-changes.json
{ cat "$work/results-paper.md" docs/results-notes.md "$work/compare.md"
  sed '1s/.*/# Change detection on the test split/' "$work/results-changes.md"; } > docs/results.md
echo "final-reports: docs/results.md, results.json, results-inv.md, results-inv.json," \
  "results-changes.json written"
