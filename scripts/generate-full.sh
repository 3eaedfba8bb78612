#!/usr/bin/env bash
# Generates the full-size benchmark (the paper's 1178 train / 157 test scans, plus 78 validation
# scans) at low priority, then prints its statistics, wall time and size on disk.
#
#   scripts/generate-full.sh [BUILD_DIR] [OUT_DIR] [SEED]
#
# Defaults: build, out/bench-full, seed 1 (PRESET=tiny|small in the environment for a quick
# check of the script). Writes OUT_DIR/../<name>-stats.md and -stats.json and
# OUT_DIR/../<name>-generate.log next to the benchmark (docs/benchmark-data.md).
set -euo pipefail

build=${1:-build}
out=${2:-out/bench-full}
seed=${3:-1}
preset=${PRESET:-full}
sgalign="$build/client/sgalign"
if [[ ! -x "$sgalign" ]]; then
  echo "generate-full: $sgalign not found; build the 'sgalign' target first" >&2
  exit 1
fi
name=$(basename "$out")
parent=$(dirname "$out")
mkdir -p "$parent"

start=$(date +%s)
nice "$sgalign" generate --preset "$preset" --seed "$seed" --out "$out" --overwrite 2>&1 | tee "$parent/$name-generate.log"
end=$(date +%s)

nice "$sgalign" stats "$out" --json "$parent/$name-stats.json" > "$parent/$name-stats.md"
echo "wall time: $((end - start)) s"
echo "size: $(du -sh "$out" | cut -f1) in $(find "$out" -type f | wc -l) files"
echo "statistics: $parent/$name-stats.md"
