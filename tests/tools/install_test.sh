#!/usr/bin/env bash
# `cmake --install` lays out a prefix in which the installed binaries run without being told
# where the models are: the shipped models and their vocabulary in share/sgalign/models, found
# from bin/ (<exe>/../share/sgalign/models), from a folder that holds no models/.
#   install_test.sh BUILD_DIR DATASET
set -euo pipefail
build=$1 data=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
for f in bin/sgalign bin/sgalign-server bin/sgalign-worker share/sgalign/models/sgalign-inv.safetensors \
         share/sgalign/models/sgaligner.safetensors share/sgalign/models/attributes-v1.txt; do
  [[ -e $work/prefix/$f ]] || { echo "FAIL: $f not installed"; cat "$work/install.log"; exit 1; }
done
cd "$work"
"$work/prefix/bin/sgalign" eval "$data" --tasks node_matching --sets gt --settings same_frame \
  --threads 2 --json "$work/val.json" > /dev/null
/usr/bin/python3 - "$work/val.json" "$work/prefix/share/sgalign/models" <<'PY'
import json, os, sys
m = json.load(open(sys.argv[1]))["meta"]
assert os.path.realpath(os.path.dirname(m["model"])) == os.path.realpath(sys.argv[2]), m["model"]
assert m["model_variant"] == "sgalign-inv", m
PY
echo "install: the installed sgalign found the shipped models in share/sgalign/models"
