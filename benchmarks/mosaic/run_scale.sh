#!/usr/bin/env bash
# Global mosaicking at scale (docs/mosaicking.md, "N = 200 through Redis"): the first N
# sub-scenes of a benchmark split (default: out/small, validation, N = 200: sub-scenes of 35+
# scans of 10+ rooms) as ONE global mosaic job, through the Redis backend with the front end and
# two worker processes of one task slot each, the shipped models. Prints the wall time from
# submit to result, the job's figures (pairs screened, registered, kept, rejected, scenes placed,
# components) and the peak resident memory of every process (VmHWM) and of Redis.
#
#   bash benchmarks/mosaic/run_scale.sh [BUILD_DIR] [N]
#   SGALIGN_SCALE_DATA=out/big SGALIGN_SCALE_SPLIT=train bash benchmarks/mosaic/run_scale.sh
#   SGALIGN_SCALE_MOSAIC_ARGS="--mosaic to_origin" bash benchmarks/mosaic/run_scale.sh build 100
#
# It starts its own redis-server on a free loopback port (nothing persisted) and stops every
# process it started, by pid, on exit.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-$root/build}
n=${2:-200}
data=${SGALIGN_SCALE_DATA:-$root/out/small}
split=${SGALIGN_SCALE_SPLIT:-val}
work=$(mktemp -d)
pids=()
cleanup() {
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT

free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
wait_port() {
  for _ in $(seq 1 300); do
    (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null && return 0
    sleep 0.1
  done
  echo "nothing listens on port $1" >&2
  return 1
}
hwm_mib() { awk '/VmHWM/ {printf "%.0f", $2 / 1024}' "/proc/$1/status"; }

redis_port=$(free_port)
grpc_port=$(free_port)
redis-server --port "$redis_port" --bind 127.0.0.1 --save '' --appendonly no --dir "$work" \
  >"$work/redis.log" 2>&1 &
pids+=($!)
redis_pid=$!
wait_port "$redis_port"
url="redis://127.0.0.1:$redis_port"

"$build/service/sgalign-server" --listen "127.0.0.1:$grpc_port" --rest-listen off \
  --metrics-listen off --redis "$url" --workers 0 --max-mosaic-scenes "$n" \
  >"$work/server.log" 2>&1 &
pids+=($!)
server_pid=$!
worker_pids=()
for i in 1 2; do
  "$build/worker/sgalign-worker" --redis "$url" --concurrency 1 --worker-id "scale-$i" \
    --metrics-listen off >"$work/worker-$i.log" 2>&1 &
  pids+=($!)
  worker_pids+=($!)
done
wait_port "$grpc_port"
client=("$build/client/sgalign")
server=(--server "127.0.0.1:$grpc_port" --call-timeout 3600)

# Upload the split's sub-scenes, keep the first N refs (their ids say their scans).
"${client[@]}" upload "$data/subscenes/objects_$split.json" "${server[@]}" >"$work/uploaded.txt"
python3 - "$work/uploaded.txt" "$n" "$data" >"$work/refs.txt" <<'PY'
import json, sys
# The upload table: scene ref, objects, points, stored, scene id (file).
rows = [l.split() for l in open(sys.argv[1]).read().splitlines()[1:] if l.startswith("sha256:")]
rows = [{"sceneRef": r[0], "sceneId": r[4]} for r in rows]
n = int(sys.argv[2])
if len(rows) < n:
    sys.exit(f"the split has {len(rows)} sub-scenes, fewer than N = {n}")
rows = rows[:n]
index = json.load(open(f"{sys.argv[3]}/3RScan/3RScan.json"))
room = {}
for entry in index:
    room[entry["reference"]] = entry["reference"]
    for s in entry.get("scans", []):
        room[s["reference"]] = entry["reference"]
scans = {r["sceneId"].rsplit("_", 1)[0] for r in rows}
rooms = {room.get(s, s) for s in scans}
print(f"# {n} sub-scenes of {len(scans)} scans of {len(rooms)} rooms", file=sys.stderr)
with open(sys.argv[1] + ".rooms", "w") as out:
    for r in rows:
        out.write(room.get(r["sceneId"].rsplit("_", 1)[0], "?") + "\n")
for r in rows:
    print(r["sceneRef"])
PY

echo "machine: $(nproc) cores, $(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -1)," \
  "load average $(cut -d' ' -f1-3 /proc/loadavg)"
echo "data: $data ($split split), first $n sub-scenes"
start=$(date +%s.%N)
mapfile -t refs <"$work/refs.txt"
# SGALIGN_SCALE_MOSAIC_ARGS: more `sgalign mosaic` flags, e.g. "--mosaic to_origin".
read -r -a mosaic_args <<<"${SGALIGN_SCALE_MOSAIC_ARGS:-}"
"${client[@]}" mosaic "${refs[@]}" "${server[@]}" "${mosaic_args[@]}" --json --wait-timeout 3600 \
  >"$work/result.json"
end=$(date +%s.%N)
if [ -n "${SGALIGN_SCALE_OUT:-}" ]; then cp "$work/result.json" "$SGALIGN_SCALE_OUT"; fi
python3 - "$work/result.json" "$start" "$end" "$work/uploaded.txt.rooms" <<'PY'
import collections, json, sys
job = json.load(open(sys.argv[1]))
rooms = open(sys.argv[4]).read().split()
m = job["result"]["mosaic"]
poses = m["poses"]
placed = sum(1 for p in poses if p.get("placed"))
components = {p.get("component", 0) for p in poses}
print(f"wall time: {float(sys.argv[3]) - float(sys.argv[2]):.1f} s (submit to result)")
print(f"pairs screened {m.get('screenedPairs', 0)}, registered {m.get('candidatePairs', 0)} "
      f"(failed {m.get('failedPairs', 0)}), edges kept {len(m.get('edges', []))}, "
      f"rejected {len(m.get('rejectedEdges', []))}")
print(f"scenes {len(poses)}, placed in the origin's frame {placed}, components {len(components)}")
members = collections.defaultdict(list)
for i, p in enumerate(poses):
    members[p.get("component", 0)].append(i)
for c in sorted(members, key=lambda c: -len(members[c])):
    print(f"  component {c}: {len(members[c])} scenes of {len({rooms[i] for i in members[c]})} rooms")
PY
grep -h "screened" "$work"/worker-*.log | sed 's/^.*screened/screened/' || true
echo "peak memory (VmHWM): server $(hwm_mib "$server_pid") MiB, workers" \
  "$(hwm_mib "${worker_pids[0]}") MiB and $(hwm_mib "${worker_pids[1]}") MiB, redis-server" \
  "$(hwm_mib "$redis_pid") MiB ($(redis-cli -p "$redis_port" info memory |
    sed -n 's/^used_memory_peak_human://p' | tr -d '\r') used at peak)"
