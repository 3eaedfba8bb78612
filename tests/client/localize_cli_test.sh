#!/usr/bin/env bash
# `sgalign localize` against a real sgalign-server (the shipped models) on the tiny benchmark:
# a sub-scene's data.npy in its scan (3DSSG objects.json with --map-scan), as a table and as
# JSON; a file with several scenes and no --map-scan, and an unknown mosaic job, fail with the
# reason on stderr.
#
#   localize_cli_test.sh SGALIGN_SERVER SGALIGN TINY_DATASET
set -euo pipefail
server_bin=$1
cli=$2
data=$3
work=$(mktemp -d)
server_pid=""
cleanup() {
  if [[ -n $server_pid ]]; then kill "$server_pid" 2>/dev/null || true; wait "$server_pid" 2>/dev/null || true; fi
  rm -rf "$work"
}
trap cleanup EXIT

"$server_bin" --listen 127.0.0.1:0 --rest-listen off --port-file "$work/ports" \
  > "$work/server.log" 2>&1 &
server_pid=$!
for _ in $(seq 1 300); do
  [[ -s $work/ports ]] && grep -q '^grpc ' "$work/ports" && break
  sleep 0.1
done
port=$(awk '$1 == "grpc" { print $2 }' "$work/ports")
[[ -n $port ]] || { echo "localize cli: the server did not start"; cat "$work/server.log"; exit 1; }

sub=$(head -1 "$data/subscenes/val_subscenes.txt")
scan=${sub%_*}
scan_file=$data/subscenes/scenes/$sub/data.npy
map_file=$data/3DSSG/objects_val.json

"$cli" localize "$scan_file" "$map_file" --map-scan "$scan" --server "127.0.0.1:$port" \
  > "$work/table.txt"
grep -q '^localized in scene sha256:' "$work/table.txt" ||
  { echo "localize cli: no pose in the table"; cat "$work/table.txt"; exit 1; }
grep -q 'pose (scan -> map):' "$work/table.txt"

"$cli" localize "$scan_file" "$map_file" --map-scan "$scan" --server "127.0.0.1:$port" --json \
  > "$work/job.json"
/usr/bin/python3 - "$work/job.json" <<'EOF'
import json, sys
job = json.load(open(sys.argv[1]))
assert job["kind"] == "JOB_KIND_LOCALIZE", job["kind"]
r = job["result"]["localize"]
assert r["localized"], r
assert len(r["pose"]["m"]) == 16
# The sub-scene lies in its scan's frame: the pose is close to the identity.
m = r["pose"]["m"]
assert abs(m[3]) < 0.1 and abs(m[7]) < 0.1 and abs(m[11]) < 0.1, m
assert r["scanObjects"] > 0 and r["mapObjects"] >= r["scanObjects"]
EOF

if "$cli" localize "$scan_file" "$map_file" --server "127.0.0.1:$port" 2> "$work/err.txt"; then
  echo "localize cli: a file of several scenes without --map-scan was accepted"; exit 1
fi
grep -q -- '--map-scan' "$work/err.txt"
if "$cli" localize "$scan_file" job:job-unknown --server "127.0.0.1:$port" 2> "$work/err.txt"; then
  echo "localize cli: an unknown mosaic job was accepted"; exit 1
fi
grep -q 'NOT_FOUND' "$work/err.txt"
echo "localize cli: localised $sub in $scan, errors named"
