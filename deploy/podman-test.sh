#!/usr/bin/env bash
# The container deployment, built and run for real with podman (no daemon, no registry, no
# systemd needed):
#   1. deploy/check-manifests.sh (yamllint, Kubernetes, Prometheus, Grafana, compose);
#   2. a Debian 12 base image from debootstrap (--variant=minbase, the machine's apt mirror
#      or SGALIGN_DEBIAN_MIRROR), imported as localhost/debian:bookworm; its rootfs tarball is
#      cached between runs;
#   3. deploy/Dockerfile built on it (--network=host), plus a Debian Redis image: by default
#      the image compiles the binaries itself (over an hour on 2 cores); with
#      SGALIGN_PREBUILT=BUILD_DIR it takes the three binaries of a scripts/build.sh build
#      folder of this Debian 12 host instead (deploy/stage-binaries.sh stages them here:
#      stripped, with the runtime package list from ldd + dpkg -S; the folder is the build
#      context `binaries`), which is what CI does (.ci/run);
#   4. Redis, sgalign-server (front end only) and two sgalign-worker containers on free
#      loopback ports (--network=host), read-only root filesystems, waited for with the
#      image's HEALTHCHECK;
#   5. the image's CLI against them: align, register, a small mosaic written as PLY;
#      /metrics of the front end and both workers scraped and checked;
#   6. a larger mosaic, one worker container killed (SIGKILL) while it runs a task of it: the
#      batch must still succeed with every pair done;
#   7. compose.yaml run with podman-compose on a bridge network: Redis (AOF, the volume), the
#      front end and two worker replicas (Prometheus and Grafana need registry images and are
#      not started), healthy by compose.yaml's checks, an align through the published port,
#      then `podman-compose down -v`;
#   8. the containers, volumes, networks and images it made removed (also on failure).
# Prints the image size and the time of each step.
#
# Environment: SGALIGN_DEPLOY_CACHE (cache folder, default ${XDG_CACHE_HOME:-~/.cache}/sgalign),
# SGALIGN_REFRESH_BASE=1 (rebuild the base rootfs), SGALIGN_PREBUILT (a build folder whose
# service/sgalign-server, worker/sgalign-worker and client/sgalign the image takes instead of
# compiling; built by scripts/build.sh from this checkout on this Debian 12 machine),
# SGALIGN_BUILD_JOBS (compile jobs, default nproc), SGALIGN_HOST_CCACHE=0 (do not lend the
# host's ccache to the image build; both only without SGALIGN_PREBUILT),
# SGALIGN_DEBIAN_MIRROR and SGALIGN_DEBIAN_SECURITY_MIRROR (the Debian and Debian security
# mirrors of step 2, taken from the machine's apt sources when unset; with neither, step 2
# fails naming the variable: docs/deploy.md), SGALIGN_SKIP_MANIFESTS=1 (skip step 1),
# SGALIGN_COMPOSE=1 (also run the compose step, off by
# default: it needs the ports 50051 and 8080 of 127.0.0.1 and podman's bridge network, which
# leaves empty firewall chains on the host, so CI, which runs on the host network only, skips it), SGALIGN_KEEP=1 (keep containers and images),
# SGALIGN_TEST_MODEL_DIR (a folder with sgaligner.safetensors and attributes.txt that the
# workers use instead of the shipped model), SGALIGN_TEST_MOSAIC_SCENES (batch size, 16),
# SGALIGN_TEST_IMAGE (test that image, built before, instead of building one; it is kept).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
export SGALIGN_DEPLOY_CACHE=${SGALIGN_DEPLOY_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/sgalign}
# shellcheck source=deploy/lib/podman-env.sh
source "$root/deploy/lib/podman-env.sh"

step() { printf '== [%4ds] %s\n' "$SECONDS" "$*"; }
fail() { echo "podman-test: FAILED: $*" >&2; exit 1; }

"$root/deploy/install-deps.sh"
command -v curl >/dev/null || fail "curl is needed (scripts/install-deps.sh installs it)"
if [ "${SGALIGN_SKIP_MANIFESTS:-0}" != 1 ]; then
  step "manifest checks"
  bash "$root/deploy/check-manifests.sh"
fi

work=$(mktemp -d "${TMPDIR:-/tmp}/sgalign-podman.XXXXXX")
chmod 755 "$work"
podman_configure "$work"
run_id=sgalign-test-$$
compose_project=sgalign-compose-test-$$
base=localhost/debian:bookworm
image=${SGALIGN_TEST_IMAGE:-localhost/sgalign:$run_id}
redis_image=localhost/sgalign-redis:$run_id
images_before=$(podman images -aq --no-trunc | sort -u)
base_existed=0
podman image exists "$base" && base_existed=1
containers=()

cleanup() {
  local rc=$?
  set +e
  if [ "$rc" -ne 0 ]; then
    for c in "${containers[@]}"; do
      echo "---- logs of $c (last 40 lines)"
      podman logs --tail 40 "$c" 2>&1
    done
  fi
  if [ "${SGALIGN_KEEP:-0}" = 1 ]; then
    echo "kept: containers ${containers[*]}, images $image $redis_image, folder $work"
    exit "$rc"
  fi
  for c in "${containers[@]}"; do podman rm -f -t 2 "$c" >/dev/null 2>&1; done
  # What podman-compose made: containers, volumes, the project's network.
  for c in $(podman ps -aq --filter "label=io.podman.compose.project=$compose_project"); do
    podman rm -f -t 2 "$c" >/dev/null 2>&1
  done
  for v in $(podman volume ls -q --filter "label=io.podman.compose.project=$compose_project"); do
    podman volume rm -f "$v" >/dev/null 2>&1
  done
  if podman network exists "${compose_project}_default" 2>/dev/null; then
    local bridge
    bridge=$(podman network inspect -f '{{.NetworkInterface}}' "${compose_project}_default")
    podman network rm -f "${compose_project}_default" >/dev/null 2>&1
    # The CNI dnsname plugin leaves its rule for the network's DNS server behind.
    if [ -n "$bridge" ] && ! ip link show "$bridge" >/dev/null 2>&1; then
      iptables -D INPUT -i "$bridge" -p udp -m udp --dport 53 -j ACCEPT >/dev/null 2>&1
    fi
  fi
  [ -n "${SGALIGN_TEST_IMAGE:-}" ] || podman rmi -f "$image" >/dev/null 2>&1
  podman rmi -f "$redis_image" >/dev/null 2>&1
  [ "$base_existed" = 1 ] || podman rmi -f "$base" >/dev/null 2>&1
  # Intermediate images of the builds: whatever appeared since the start.
  for id in $(comm -13 <(echo "$images_before") <(podman images -aq --no-trunc | sort -u)); do
    podman rmi -f "$id" >/dev/null 2>&1
  done
  rm -rf "$work"
  exit "$rc"
}
trap cleanup EXIT

free_ports() {
  /usr/bin/python3 - "$1" <<'PY'
import socket, sys
socks = [socket.socket() for _ in range(int(sys.argv[1]))]
for s in socks:
    s.bind(("127.0.0.1", 0))
print(*[s.getsockname()[1] for s in socks])
PY
}

# ---------------------------------------------------------------------------------------------
# podman 4.3 logs an error for every container with a HEALTHCHECK when there is no systemd to
# run its timer; the checks are run by hand here, so its log is kept to fatal errors (the
# errors that fail a command are printed all the same).
prun() { podman --log-level=fatal run "$@"; }

step "base image $base"
if [ "$base_existed" = 1 ]; then
  echo "present already"
else
  base_image_import "$base"
fi

build_args=(--network=host --format docker --layers=false --build-arg "BASE_IMAGE=$base")
if [ -n "${SGALIGN_PREBUILT:-}" ]; then
  [ -z "${SGALIGN_TEST_IMAGE:-}" ] || fail "set SGALIGN_PREBUILT or SGALIGN_TEST_IMAGE, not both"
  step "stage the prebuilt binaries of $SGALIGN_PREBUILT (deploy/stage-binaries.sh)"
  sh "$root/deploy/stage-binaries.sh" "$SGALIGN_PREBUILT" "$work/binaries" ||
    fail "staging the binaries of $SGALIGN_PREBUILT (build them with scripts/build.sh)"
  echo "$(wc -l <"$work/binaries/runtime-packages.txt") runtime packages;" \
       "stripped binaries: $(du -sh "$work/binaries/bin" | cut -f1)"
  # The folder replaces the Dockerfile's `binaries` stage: the build stage is skipped.
  build_args+=(--build-context "binaries=$work/binaries")
else
  build_args+=(--build-arg "BUILD_JOBS=${SGALIGN_BUILD_JOBS:-$(nproc)}")
  host_ccache=""
  if [ "${SGALIGN_HOST_CCACHE:-1}" = 1 ] && command -v ccache >/dev/null; then
    host_ccache=$(ccache --get-config cache_dir 2>/dev/null || true)
  fi
  if [ -n "$host_ccache" ]; then
    # The host build's compiler cache: the image compiles the same sources with the same flags.
    mkdir -p "$host_ccache"
    build_args+=(--volume "$host_ccache:/host-ccache" --build-arg CCACHE_DIR=/host-ccache)
  fi
fi
if [ -n "${SGALIGN_TEST_IMAGE:-}" ]; then
  step "the sgalign image $image"
  podman image exists "$image" || fail "SGALIGN_TEST_IMAGE $image does not exist"
  echo "testing $image (not built here)"
else
  how="binaries compiled in the image"
  [ -z "${SGALIGN_PREBUILT:-}" ] || how="the prebuilt binaries"
  step "build the sgalign image (deploy/Dockerfile, $how)"
  build_start=$SECONDS
  nice podman build "${build_args[@]}" -f deploy/Dockerfile -t "$image" . >"$work/build.log" 2>&1 ||
    { tail -n 60 "$work/build.log"; fail "podman build of deploy/Dockerfile"; }
  grep -E '^\s*(Hits|Misses):' "$work/build.log" | sed 's/^ */ccache (this build) /' || true
  if [ -n "${SGALIGN_PREBUILT:-}" ] && grep -q 'STEP [0-9/]*: FROM .* AS build$' "$work/build.log"; then
    fail "the build stage ran although the binaries were given"
  fi
  echo "image built in $((SECONDS - build_start)) s"
fi
size=$(podman image inspect "$image" --format '{{.Size}}')
echo "image size: $size bytes ($((size / 1000000)) MB)"

step "runtime image: no compiler or -dev package, non-root user, the three binaries"
prun --rm --network=none "$image" sh -c '
  for tool in gcc g++ cc c++ cmake make ld; do
    command -v "$tool" && { echo "compiler tool $tool in the runtime image"; exit 1; }
  done
  if dpkg-query -W -f "\${Package}\n" | grep -E -- "-dev(:|$)"; then
    echo "-dev packages in the runtime image"; exit 1
  fi
  [ "$(id -u)" = 10001 ] || { echo "runs as uid $(id -u)"; exit 1; }
  for b in sgalign-server sgalign-worker sgalign; do "$b" --help >/dev/null || exit 1; done
  echo "packages: $(dpkg-query -W | wc -l)"
  ls /usr/local/share/sgalign/models' >"$work/runtime-check.txt" 2>&1 ||
  { cat "$work/runtime-check.txt"; fail "runtime image contents"; }
echo "runtime image: $(tr '\n' ' ' <"$work/runtime-check.txt")"
# The workers need a model: the shipped one, or SGALIGN_TEST_MODEL_DIR (sgaligner.safetensors
# and attributes.txt) mounted over it.
model_mount=()
if [ -n "${SGALIGN_TEST_MODEL_DIR:-}" ]; then
  [ -f "$SGALIGN_TEST_MODEL_DIR/sgaligner.safetensors" ] ||
    fail "SGALIGN_TEST_MODEL_DIR has no sgaligner.safetensors"
  model_mount=(-v "$(cd "$SGALIGN_TEST_MODEL_DIR" && pwd):/usr/local/share/sgalign/models:ro")
  echo "workers use the model in $SGALIGN_TEST_MODEL_DIR"
elif ! grep -qx 'sgaligner.safetensors' "$work/runtime-check.txt"; then
  fail "the image has no shipped model (models/sgaligner.safetensors in the build context); set SGALIGN_TEST_MODEL_DIR to test with another"
fi

step "build the Redis image (deploy/redis.Containerfile)"
nice podman build --network=host --layers=false --build-arg "BASE_IMAGE=$base" \
  -f deploy/redis.Containerfile -t "$redis_image" . >"$work/redis-build.log" 2>&1 ||
  { tail -n 30 "$work/redis-build.log"; fail "podman build of deploy/redis.Containerfile"; }

# ---------------------------------------------------------------------------------------------
step "start Redis, the front end and two workers (host network, loopback ports)"
read -r p_redis p_grpc p_rest p_front_metrics p_w1 p_w2 < <(free_ports 6)
redis_url=redis://127.0.0.1:$p_redis/0
# The HEALTHCHECK is run with `podman healthcheck run` below (no systemd timer here).
common=(--network=host --read-only --tmpfs /tmp
        -e SGALIGN_REDIS="$redis_url" -e SGALIGN_VISIBILITY_TIMEOUT_S=6 -e SGALIGN_LOG_LEVEL=info)

containers+=("$run_id-redis")
podman run -d --name "$run_id-redis" --network=host "$redis_image" \
  --bind 127.0.0.1 --port "$p_redis" --appendonly yes --save "" --dir /data >/dev/null
for _ in $(seq 50); do
  podman exec "$run_id-redis" redis-cli -p "$p_redis" ping 2>/dev/null | grep -q PONG && break
  sleep 0.2
done
podman exec "$run_id-redis" redis-cli -p "$p_redis" ping | grep -q PONG || fail "Redis does not answer"

containers+=("$run_id-server")
prun -d --name "$run_id-server" "${common[@]}" \
  -e SGALIGN_LISTEN="127.0.0.1:$p_grpc" -e SGALIGN_REST_LISTEN="127.0.0.1:$p_rest" \
  -e SGALIGN_METRICS_LISTEN="127.0.0.1:$p_front_metrics" -e SGALIGN_WORKERS=0 \
  "$image" server >/dev/null
worker_ports=("$p_w1" "$p_w2")
for i in 1 2; do
  containers+=("$run_id-worker-$i")
  # The host network shares the host name and every container is pid 1: name each consumer.
  prun -d --name "$run_id-worker-$i" "${common[@]}" \
    -e SGALIGN_METRICS_LISTEN="127.0.0.1:${worker_ports[$((i - 1))]}" -e SGALIGN_CONCURRENCY=1 \
    -e SGALIGN_HEARTBEAT_S=2 -e SGALIGN_WORKER_ID="worker-$i" "${model_mount[@]}" \
    "$image" worker >/dev/null
done

wait_healthy() {
  local c=$1
  for _ in $(seq 120); do
    podman healthcheck run "$c" >/dev/null 2>&1 && return 0
    [ "$(podman inspect -f '{{.State.Running}}' "$c")" = true ] || fail "$c exited"
    sleep 0.5
  done
  fail "$c not healthy after 60 s"
}
for c in "$run_id-server" "$run_id-worker-1" "$run_id-worker-2"; do wait_healthy "$c"; done
echo "all healthy (HEALTHCHECK: /readyz)"
curl -fsS "http://127.0.0.1:$p_rest/healthz" >/dev/null || fail "front end /healthz on the REST port"

# ---------------------------------------------------------------------------------------------
step "scenes: sgalign generate (the image's CLI)"
mkdir -p "$work/data"
chown 10001:10001 "$work/data" 2>/dev/null || chmod 777 "$work/data"
cli() {
  prun --rm --network=host --read-only -v "$work/data:/data" \
    -e SGALIGN_SERVER="127.0.0.1:$p_grpc" "$image" sgalign "$@"
}
cli generate --preset tiny --seed 1 --out /data/bench --quiet >/dev/null
# Sub-scenes (data.npy); `group` is the scan with the most of them, which overlap one another.
mapfile -t scenes < <(cd "$work/data" && find bench/subscenes/scenes -name data.npy | sort |
                      head -n "${SGALIGN_TEST_MOSAIC_SCENES:-16}")
read -r -a group < <(cd "$work/data" && find bench/subscenes/scenes -name data.npy | sort |
  /usr/bin/python3 -c 'import collections, sys
by_scan = collections.defaultdict(list)
for line in sys.stdin:
    by_scan[line.split("/")[-2].rsplit("_", 1)[0]].append(line.strip())
print(*max(by_scan.values(), key=len))')
[ "${#scenes[@]}" -ge 4 ] && [ "${#group[@]}" -ge 3 ] ||
  fail "the generated benchmark has too few sub-scenes (${#scenes[@]}, ${#group[@]} of one scan)"
echo "${#scenes[@]} sub-scenes for the batch, ${#group[@]} of one scan for the CLI checks"

step "CLI: align, register, a 3-scene mosaic"
# check_job FILE PYTHON: FILE holds a job as JSON (`--json`); PYTHON asserts on it (j) and prints.
check_job() {
  /usr/bin/python3 -c 'import json, sys
j = json.load(open(sys.argv[1]))
assert j.get("state", "").endswith("SUCCEEDED"), "state " + j.get("state", "?")
exec(sys.argv[2])' "$1" "$2"
}
cli align "/data/${group[0]}" "/data/${group[1]}" --json >"$work/align.json" ||
  fail "sgalign align"
check_job "$work/align.json" '
r = j["result"]["align"]
assert r["matches"], "no node matches"
print("align:", len(r["matches"]), "source objects matched, alignment score", r["alignmentScore"])' ||
  fail "align result"
cli register "/data/${group[0]}" "/data/${group[1]}" --json >"$work/register.json" ||
  fail "sgalign register"
check_job "$work/register.json" '
r = j["result"]["registration"]
assert "transform" in r, "no transform"
print("register: success", r["success"], "inliers", r["inliers"], "of", r["correspondences"])' ||
  fail "register result"
cli mosaic "/data/${group[0]}" "/data/${group[1]}" "/data/${group[2]}" --ply /data/map.ply \
  >"$work/mosaic.txt" || fail "sgalign mosaic"
[ -s "$work/data/map.ply" ] || fail "mosaic: no PLY written"
echo "mosaic: 3 scenes, $(stat -c %s "$work/data/map.ply") byte PLY"

step "scrape /metrics"
curl -fsS "http://127.0.0.1:$p_front_metrics/metrics" >"$work/front.prom"
curl -fsS "http://127.0.0.1:$p_w1/metrics" >"$work/w1.prom"
curl -fsS "http://127.0.0.1:$p_w2/metrics" >"$work/w2.prom"
for kind in align register mosaic; do
  grep -Eq "^sgalign_jobs_submitted_total\{kind=\"$kind\"\} [1-9]" "$work/front.prom" ||
    fail "front end: no $kind job counted in sgalign_jobs_submitted_total"
done
grep -q '^sgalign_queue_depth ' "$work/front.prom" || fail "front end: no sgalign_queue_depth"
grep -Eq '^sgalign_requests_total\{.*rpc="SubmitJob"' "$work/front.prom" ||
  fail "front end: no SubmitJob in sgalign_requests_total"
runs=$(cat "$work/w1.prom" "$work/w2.prom" |
       awk '/^sgalign_job_run_seconds_count\{/ { n += $2 } END { print n + 0 }')
[ "$runs" -ge 4 ] || fail "workers ran $runs tasks (align, register, mosaic plan/pairs/combine expected)"
for f in w1 w2; do
  grep -q '^sgalign_workers 1' "$work/$f.prom" || fail "worker $f: sgalign_workers is not 1"
done
echo "front end and workers export the service metrics ($runs tasks run)"

# ---------------------------------------------------------------------------------------------
step "kill a worker mid-mosaic (${#scenes[@]} scenes)"
job=$(cli mosaic "${scenes[@]/#//data/}" --no-wait | tr -d '[:space:]')
[ -n "$job" ] || fail "mosaic --no-wait printed no job id"
echo "job $job"
in_flight() {
  curl -fsS "http://127.0.0.1:$1/metrics" | awk '/^sgalign_jobs_in_flight / { print $2 + 0 }'
}
killed=""
for _ in $(seq 600); do
  state=$(curl -fsS "http://127.0.0.1:$p_rest/v1/jobs/$job" | /usr/bin/python3 -c \
    'import json, sys; j = json.load(sys.stdin); print(j.get("state", ""))')
  case $state in *SUCCEEDED* | *FAILED* | *CANCELLED*) break ;; esac
  if [ "$(in_flight "$p_w1")" = 1 ]; then
    podman kill -s KILL "$run_id-worker-1" >/dev/null
    killed=worker-1
    break
  fi
  sleep 0.1
done
[ -n "$killed" ] || fail "the mosaic ended (state $state) before worker-1 ran a task of it"
echo "killed worker-1 while it ran a task; waiting for the batch"
cli jobs wait "$job" --wait-timeout 300 --json >"$work/killed-mosaic.json" || true
/usr/bin/python3 - "$work/killed-mosaic.json" "${#scenes[@]}" <<'PY' || fail "the mosaic did not complete after a worker was killed"
import json, sys
job = json.load(open(sys.argv[1]))
n = int(sys.argv[2])
state = job.get("state", "")
progress = job.get("progress", {})
done, total = int(progress.get("done", 0)), int(progress.get("total", 0))
mosaic = job.get("result", {}).get("mosaic", {})
# The global method registers the screening's candidate pairs (at least n - 1 to connect n
# scenes), to_origin exactly n - 1; either way every pair task must have run to the end.
expected = int(mosaic.get("candidatePairs", n - 1))
poses = len(mosaic.get("poses", []))
print(f"state {state}, pairs {done}/{total} (candidates {expected}), poses {poses} of {n}, "
      f"attempts {job.get('attempts')}")
sys.exit(0 if state.endswith("SUCCEEDED") and total == expected and done == total and
         total >= n - 1 and poses == n else 1)
PY
after=$(curl -fsS "http://127.0.0.1:$p_w2/metrics" |
        awk '/^sgalign_job_run_seconds_count\{kind="mosaic_pair"\}/ { print $2 + 0 }')
echo "worker-2 ran ${after:-0} mosaic pair tasks in all"

# ---------------------------------------------------------------------------------------------
if [ "${SGALIGN_COMPOSE:-0}" = 1 ]; then
  step "compose.yaml with podman-compose: Redis, the front end, two workers (bridge network)"
  # Stop the containers above first: the stack publishes the fixed ports 50051 and 8080.
  for c in "${containers[@]}"; do podman rm -f -t 2 "$c" >/dev/null 2>&1; done
  containers=()
  /usr/bin/python3 -c 'import socket
for port in (50051, 8080):
    s = socket.socket()
    s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    s.bind(("127.0.0.1", port))
    s.close()' ||
    fail "ports 50051 and 8080 of 127.0.0.1 are taken (leave SGALIGN_COMPOSE unset to skip this step)"
  # Only Redis's image differs from the file (no registry here): the Debian Redis image,
  # without its entry point so that compose's `redis-server ...` command runs as written, and
  # with protected mode off, the default of the official image that compose.yaml names (podman-
  # compose appends the override's command to the file's). The sgalign image is the one under
  # test (SGALIGN_IMAGE). Prometheus and Grafana need their registry images: not started.
  cat >"$work/compose.override.yaml" <<YAML
services:
  redis:
    image: $redis_image
    entrypoint: ["/usr/bin/env"]
    command: ["--protected-mode", "no"]
YAML
  compose() {
    SGALIGN_IMAGE=$image GRAFANA_ADMIN_PASSWORD=not-started-here \
      podman-compose -p "$compose_project" --podman-args=--log-level=fatal \
      -f deploy/compose.yaml -f "$work/compose.override.yaml" "$@"
  }
  compose up -d --no-build redis frontend worker >"$work/compose-up.log" 2>&1 ||
    { cat "$work/compose-up.log"; fail "podman-compose up"; }
  mapfile -t stack < <(podman ps --filter "label=io.podman.compose.project=$compose_project" \
                         --format '{{.Names}}' | sort)
  containers+=("${stack[@]}")
  [ "${#stack[@]}" = 4 ] ||
    { cat "$work/compose-up.log"; fail "compose: ${#stack[@]} containers run (${stack[*]}), not 4"; }
  echo "running: ${stack[*]}"
  # The health checks as compose.yaml defines them (run by hand: no systemd timer here).
  for c in "${stack[@]}"; do wait_healthy "$c"; done
  echo "all healthy (compose.yaml's checks: sgalign-healthcheck /readyz, redis-cli ping)"
  redis_c=${compose_project}_redis_1
  [ "$(podman exec "$redis_c" redis-cli config get appendonly | tail -n 1)" = yes ] ||
    fail "compose: Redis runs without AOF"
  [ "$(podman exec "$redis_c" redis-cli config get maxmemory-policy | tail -n 1)" = noeviction ] ||
    fail "compose: Redis maxmemory-policy is not noeviction"
  podman exec "$redis_c" test -d /data/appendonlydir || fail "compose: no AOF in Redis's /data"
  podman inspect -f '{{range .Mounts}}{{.Name}}:{{.Destination}} {{end}}' "$redis_c" |
    grep -q "_redis-data:/data " || fail "compose: Redis's /data is not the redis-data volume"
  curl -fsS http://127.0.0.1:8080/healthz >/dev/null ||
    fail "compose: front end /healthz on the published 127.0.0.1:8080"
  prun --rm --network=host --read-only -v "$work/data:/data" -e SGALIGN_SERVER=127.0.0.1:50051 \
    "$image" sgalign align "/data/${group[0]}" "/data/${group[2]}" --json \
    >"$work/compose-align.json" || fail "compose: sgalign align through 127.0.0.1:50051"
  check_job "$work/compose-align.json" '
r = j["result"]["align"]
assert r["matches"], "no node matches"
print("compose: align through 127.0.0.1:50051,", len(r["matches"]), "source objects matched")' ||
    fail "compose: align result"
  compose down -v -t 5 >"$work/compose-down.log" 2>&1 ||
    { cat "$work/compose-down.log"; fail "podman-compose down"; }
  left=$(podman ps -aq --filter "label=io.podman.compose.project=$compose_project" | wc -l)
  vols=$(podman volume ls -q --filter "label=io.podman.compose.project=$compose_project" | wc -l)
  podman volume exists "${compose_project}_redis-data" && vols=$((vols + 1))
  [ "$left" = 0 ] && [ "$vols" = 0 ] ||
    fail "compose: podman-compose down -v left $left containers and $vols volumes"
  containers=()
  echo "podman-compose down -v removed its containers and volumes"
fi

step "done"
echo "podman-test: all checks passed in $SECONDS s (image $((size / 1000000)) MB)"
