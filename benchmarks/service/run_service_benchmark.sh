#!/usr/bin/env bash
# The service benchmark as docs/service.md reports it: the tiny preset (seed 1), its first
# overlapping test pair, the shipped model (models/sgaligner.safetensors; random-init when it is
# absent, and the output says which), a redis-server the benchmark starts itself.
#
#   bash benchmarks/service/run_service_benchmark.sh [BUILD_DIR] [extra service_benchmark flags]
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-$root/build}
shift || true
data=${SGALIGN_BENCH_DATA:-$root/out/bench-service/tiny-seed1}
if [ ! -f "$data/manifest.json" ]; then
  "$build/client/sgalign" generate --preset tiny --seed 1 --out "$data" >/dev/null
fi
sub="$data/subscenes"
pair_field() { sed -n 2p "$1" | sed -E "s/.*\"$2\":\"([^\"]+)\".*/\1/"; }
echo "machine: $(nproc) cores, $(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -1)," \
  "load average $(cut -d' ' -f1-3 /proc/loadavg)"
echo "data: preset tiny, seed 1, test pair $(pair_field "$sub/anchors_test.json" src) ->" \
  "$(pair_field "$sub/anchors_test.json" ref)"
exec "$build/benchmarks/service/service_benchmark" \
  --source "$sub/objects_test.json" --source-id "$(pair_field "$sub/anchors_test.json" src)" \
  --reference "$sub/objects_test.json" --reference-id "$(pair_field "$sub/anchors_test.json" ref)" \
  "$@"
