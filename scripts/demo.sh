#!/usr/bin/env bash
# The main job end to end: install what is missing, build, start sgalign-server (embedded queue,
# in-process workers, loopback ports it picks itself), generate a small benchmark of sub-scenes,
# and through the `sgalign` client: upload the test split, align a pair, check overlap on an
# overlapping and a non-overlapping pair, register the pair, mosaic the sub-scenes of one scan
# into a PLY map, print every result; the server is stopped on exit, whatever happens.
#
#   bash scripts/demo.sh            # outputs in out/demo (SGALIGN_DEMO_DIR to change)
#
# The server serves models/sgaligner.safetensors when it exists, else a random-init model (its
# log says so, and the answers are then shape-correct but meaningless).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
start_time=$SECONDS

"$root/scripts/install-deps.sh"
"$root/scripts/build.sh"

sgalign="$root/build/client/sgalign"
server_bin="$root/build/service/sgalign-server"
out=${SGALIGN_DEMO_DIR:-$root/out/demo}
rm -rf "$out"
mkdir -p "$out"
step() { printf '\n== %s\n' "$*"; }

step "generate a small benchmark (preset tiny, seed 1)"
"$sgalign" generate --preset tiny --seed 1 --out "$out/data"
sub="$out/data/subscenes"

step "start sgalign-server (embedded queue, loopback, free ports)"
"$server_bin" --listen 127.0.0.1:0 --rest-listen 127.0.0.1:0 --port-file "$out/ports" \
  >"$out/server.log" 2>&1 &
server_pid=$!
stop_server() {
  if kill -0 "$server_pid" 2>/dev/null; then
    kill -TERM "$server_pid" 2>/dev/null || true
    wait "$server_pid" 2>/dev/null || true
    echo "server stopped (log: $out/server.log)"
  fi
}
trap stop_server EXIT
for _ in $(seq 1 600); do
  [ -s "$out/ports" ] && break
  kill -0 "$server_pid" 2>/dev/null || { cat "$out/server.log"; echo "server failed to start"; exit 1; }
  sleep 0.1
done
[ -s "$out/ports" ] || { cat "$out/server.log"; echo "server did not come up"; exit 1; }
grpc_port=$(awk '$1 == "grpc" { print $2 }' "$out/ports")
rest_port=$(awk '$1 == "rest" { print $2 }' "$out/ports")
export SGALIGN_SERVER="127.0.0.1:$grpc_port"
grep -E "serving" "$out/server.log" || true
echo "gRPC on $SGALIGN_SERVER, REST on 127.0.0.1:$rest_port"
curl -fsS "http://127.0.0.1:$rest_port/readyz" >/dev/null && echo "ready"

step "upload the test split's sub-scenes (3DSSG files)"
"$sgalign" upload "$sub/objects_test.json" | tee "$out/uploaded.txt"
ref_of() { awk -v id="$1" 'NR > 1 && $5 == id { print $1 }' "$out/uploaded.txt"; }
# The first overlapping and the first non-overlapping pair of the test split.
pair_field() { sed -n 2p "$1" | sed -E "s/.*\"$2\":\"([^\"]+)\".*/\1/"; }
src_id=$(pair_field "$sub/anchors_test.json" src)
ref_id=$(pair_field "$sub/anchors_test.json" ref)
far_src_id=$(pair_field "$sub/nonoverlapping_test.json" src)
far_ref_id=$(pair_field "$sub/nonoverlapping_test.json" ref)
src=$(ref_of "$src_id")
ref=$(ref_of "$ref_id")

step "align $src_id -> $ref_id (top 3 candidates per object)"
"$sgalign" align "$src" "$ref" --top-k 3

step "overlap check: an overlapping pair, then $far_src_id -> $far_ref_id (no overlap)"
"$sgalign" overlap "$src" "$ref"
"$sgalign" overlap "$(ref_of "$far_src_id")" "$(ref_of "$far_ref_id")"

step "register $src_id -> $ref_id"
"$sgalign" register "$src" "$ref"

scan=${src_id%_*}
step "mosaic every sub-scene of scan $scan into one map"
mapfile -t batch < <(awk -v scan="$scan" 'NR > 1 && index($5, scan "_") == 1 { print $1 }' \
  "$out/uploaded.txt")
"$sgalign" mosaic "${batch[@]}" --ply "$out/mosaic.ply"

step "done in $((SECONDS - start_time)) s; outputs in $out (mosaic.ply, server.log)"
