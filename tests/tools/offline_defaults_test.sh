#!/usr/bin/env bash
# The offline commands find the shipped models as sgalign-server does: `sgalign eval` and
# `sgalign features` / `sgalign embed` run on a benchmark without --model and --vocab, from a
# folder that holds no models/ (so the binary's own place finds them), and name the files they
# used; a copy of the binary with no models anywhere near stops with a message that names the
# places searched.
#   offline_defaults_test.sh SGALIGN DATASET
set -euo pipefail
cli=$1 data=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
py=/usr/bin/python3

"$cli" eval "$data" --tasks node_matching --sets gt --settings same_frame --threads 2 \
  --json "$work/val.json" > /dev/null
"$py" - "$work/val.json" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))["meta"]
assert m["model"].endswith("/models/sgalign-inv.safetensors"), m["model"]
assert m["model_variant"] == "sgalign-inv", m
assert m["vocabulary"].startswith("attributes-v1.txt"), m["vocabulary"]
PY

"$cli" features "$data" --split val --points 256 --out "$work/feat" > /dev/null
"$cli" embed --features "$work/feat" --out "$work/emb" > /dev/null
"$py" - "$work/emb/index.json" <<'PY'
import json, sys
index = json.load(open(sys.argv[1]))
assert index["model"].endswith("/models/sgaligner.safetensors"), index["model"]  # world-frame features
PY

mkdir -p "$work/elsewhere/bin"
cp "$cli" "$work/elsewhere/bin/sgalign"
if (cd "$work/elsewhere" && ./bin/sgalign eval "$data" --tasks node_matching) 2> "$work/err.txt"; then
  echo "FAIL: eval without any shipped model succeeded"; exit 1
fi
grep -q "no shipped model: none of .*elsewhere/models/sgalign-inv.safetensors.*give --model FILE" \
  "$work/err.txt" || { cat "$work/err.txt"; exit 1; }
echo "offline defaults: eval used the shipped sgalign-inv, embed the shipped sgaligner"
