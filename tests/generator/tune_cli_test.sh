#!/usr/bin/env bash
# `sgalign tune` follows its rule on the tiny benchmark: every pass reads validation only, a
# parameter moves only to a value whose paired gain interval lies above 0 (the best such), the
# passes stop at a fixed point, and the result says whether the shipped values are that point.
#   tune_cli_test.sh SGALIGN DATASET MODEL VOCAB
set -euo pipefail
cli=$1 data=$2 model=$3 vocab=$4
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
py=/usr/bin/python3
ledger=$data/test-runs.jsonl
lines() { if [[ -f $ledger ]]; then wc -l < "$ledger"; else echo 0; fi; }
before=$(lines)

if "$cli" tune "$data" --model "$model" --vocab "$vocab" --parameters no_such_field \
    > /dev/null 2> "$out/bad.txt"; then
  echo "FAIL: an unknown parameter was accepted"; exit 1
fi

for start in prior shipped; do
  "$cli" tune "$data" --model "$model" --vocab "$vocab" --threads 2 --start "$start" \
      --parameters min_similarity,consistency_bonus,min_coverage,overlap_threshold \
      --overlap-pairs 6 --max-passes 3 --json "$out/$start.json" --markdown "$out/$start.md" \
      > /dev/null 2> "$out/$start.log"
  grep -q "### Pass 1" "$out/$start.md" || { echo "FAIL: no pass table"; exit 1; }
done
[[ $(lines) == "$before" ]] || { echo "FAIL: tune touched the test ledger"; exit 1; }

"$py" - "$out/prior.json" "$out/shipped.json" <<'PY'
import json, sys
for path in sys.argv[1:]:
    t = json.load(open(path))
    assert t["split"] == "val", t["split"]
    passes = t["passes"]
    assert 1 <= len(passes) == t["passes_run"] <= 3
    point = None
    for k, p in enumerate(passes):
        assert set(p) == {"min_similarity", "consistency_bonus", "min_coverage",
                          "overlap_threshold"}, sorted(p)
        if point is not None:
            for name, q in p.items():
                assert abs(q["from"] - point[name]) < 1e-6, (name, q["from"], point[name])
        point = {}
        for name, q in p.items():
            grid = {float(v): g for v, g in q["grid"].items()}
            cur = grid[min(grid, key=lambda v: abs(v - q["from"]))]
            assert abs(cur["gain_ci"][0]) < 1e-12 and abs(cur["gain_ci"][1]) < 1e-12, cur
            significant = [v for v, g in grid.items()
                           if g["gain_ci"][0] > 0 and g["criterion"] > cur["criterion"]]
            if significant:
                best = max(significant, key=lambda v: grid[v]["criterion"])
                assert abs(q["chosen"] - best) < 1e-6, (name, q["chosen"], best)
            else:
                assert abs(q["chosen"] - q["from"]) < 1e-6, (name, q)
            point[name] = q["chosen"]
    moved_last = any(abs(q["chosen"] - q["from"]) > 1e-6 for q in passes[-1].values())
    assert t["converged"] == (not moved_last), t["converged"]
    for name, v in t["chosen"].items():
        assert abs(v - point[name]) < 1e-6
    same = all(abs(t["chosen"][n] - t["shipped"][n]) < 1e-6 for n in t["chosen"])
    assert t["reproduces_shipped"] == (t["converged"] and same)
shipped = json.load(open(sys.argv[2]))
for name, q in shipped["passes"][0].items():
    assert abs(q["from"] - shipped["shipped"][name]) < 1e-6, name
print("tune rule:", {n: t for n, t in json.load(open(sys.argv[1]))["chosen"].items()})
PY
echo "tune: the rule holds on every pass, validation only"
