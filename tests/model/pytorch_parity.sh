#!/usr/bin/env bash
# The C++ inference against the model of docs/model-format.md written independently in PyTorch
# (benchmarks/model/pytorch_reference.py): same weights file, same 30-object scene, every
# modality and the joint embedding within 1e-4. Skipped (exit 77) without /usr/bin/python3 and
# torch. Arguments: the model_benchmark binary, the source root.
set -euo pipefail
bin=$1
root=$2
python=/usr/bin/python3
if ! "$python" -c "import torch, numpy" 2>/dev/null; then
  echo "skipped: $python cannot import torch and numpy"
  exit 77
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$bin" --export-inputs="$work"
OMP_NUM_THREADS=1 "$python" "$root/benchmarks/model/pytorch_reference.py" --inputs "$work" --check
