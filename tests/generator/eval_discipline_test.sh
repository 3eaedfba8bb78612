#!/usr/bin/env bash
# `sgalign eval` keeps tuning off the test split: without --final the test split is refused and
# nothing is recorded; each --final run is appended to DATASET/test-runs.jsonl and the report
# counts it; `sgalign tune` reads validation only.
#   eval_discipline_test.sh SGALIGN DATASET MODEL VOCAB
set -euo pipefail
cli=$1 data=$2 model=$3 vocab=$4
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
py=/usr/bin/python3
ledger=$data/test-runs.jsonl
lines() { if [[ -f $ledger ]]; then wc -l < "$ledger"; else echo 0; fi; }
quick=(--tasks node_matching --sets gt --settings same_frame --threads 2)

before=$(lines)
if "$cli" eval "$data" --model "$model" --vocab "$vocab" --split test "${quick[@]}" \
    2> "$out/refused.txt" > /dev/null; then
  echo "FAIL: eval --split test without --final succeeded"; exit 1
fi
grep -q "the test split is for the final run" "$out/refused.txt" || { cat "$out/refused.txt"; exit 1; }
[[ $(lines) == "$before" ]] || { echo "FAIL: a refused run was recorded"; exit 1; }
if "$cli" eval "$data" --model "$model" --vocab "$vocab" --split val --final "${quick[@]}" \
    > /dev/null 2>&1; then
  echo "FAIL: --final on the validation split was accepted"; exit 1
fi

# Validation: allowed, not recorded, the report names the split.
"$cli" eval "$data" --model "$model" --vocab "$vocab" "${quick[@]}" --json "$out/val.json" > /dev/null
[[ $(lines) == "$before" ]] || { echo "FAIL: a validation run was recorded"; exit 1; }
"$py" - "$out/val.json" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))["meta"]
assert m["split"] == "val" and m["final"] is False, m
PY

# Two final runs: recorded before they start, counted per model.
for run in 1 2; do
  "$cli" eval "$data" --model "$model" --vocab "$vocab" --split test --final "${quick[@]}" \
    --json "$out/test$run.json" > /dev/null
done
[[ $(lines) == $((before + 2)) ]] || { echo "FAIL: expected $((before + 2)) ledger lines, got $(lines)"; exit 1; }
"$py" - "$out/test1.json" "$out/test2.json" <<'PY'
import json, sys
a = json.load(open(sys.argv[1]))["meta"]
b = json.load(open(sys.argv[2]))["meta"]
assert a["split"] == "test" and a["final"] is True, a
assert b["test_runs_of_model"] == a["test_runs_of_model"] + 1, (a, b)
assert a["model_fingerprint"].startswith("fnv1a64:") and a["model_fingerprint"] == b["model_fingerprint"]
PY
echo "eval discipline: refused without --final, $((before + 2)) final runs recorded"
